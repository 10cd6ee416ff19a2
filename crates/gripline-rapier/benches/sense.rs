//! Criterion benches of sensing: one car's four wheel casts in a world of 1000 cars on flat
//! ground (the shared broad-phase query), standing and at speed (with the soft-CCD ray), against
//! four separate world ray casts. `cargo bench -p gripline-rapier`.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use gripline::{load_car_file, Corner, DriverInput};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{sense_wheels, CarOptions, WheelCast, World};
use std::hint::black_box;

fn world(cast: WheelCast) -> World {
    let spec = load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let mut w = World::new();
    w.add_ground_cuboid(600.0, 600.0, 2.0);
    for i in 0..1000 {
        let p = Vec3::new(
            (i % 32) as f32 * 8.0 - 128.0,
            0.0,
            (i / 32) as f32 * 8.0 - 128.0,
        );
        let id = w.spawn_car(
            spec.clone(),
            p,
            0.0,
            CarOptions {
                wheel_cast: cast,
                ..Default::default()
            },
        );
        w.set_input(
            id,
            DriverInput {
                throttle: 0.4,
                ..Default::default()
            },
        );
    }
    for _ in 0..30 {
        w.step(1.0 / 60.0);
    }
    w
}

/// Times `sense_wheels` for the world's car 500.
fn bench_sense(c: &mut Criterion, name: &str, w: &World) {
    let p = &w.physics;
    let q = w.query_pipeline();
    let car = &w.cars()[500];
    c.bench_function(name, |b| {
        b.iter(|| {
            black_box(sense_wheels(
                car.car().spec(),
                car.body(),
                car.options(),
                &p.bodies,
                &p.colliders,
                &q,
                p.gravity,
                None,
            ))
        })
    });
}

fn sense(c: &mut Criterion) {
    for cast in [WheelCast::Ray, WheelCast::Sphere] {
        let mut w = world(cast);
        bench_sense(c, &format!("sense_wheels/{cast:?}, 1000 cars"), &w);
        if cast != WheelCast::Ray {
            continue;
        }
        let p = &w.physics;
        let car = &w.cars()[500];
        let spec = car.car().spec();
        let rb = &p.bodies[car.body()];
        let q = w
            .query_pipeline()
            .with_filter(QueryFilter::default().exclude_rigid_body(car.body()));
        c.bench_function("four world ray casts (for comparison), 1000 cars", |b| {
            b.iter(|| {
                for corner in Corner::ALL {
                    let o = rb.translation() + *rb.rotation() * spec.hardpoint(corner);
                    let ray = Ray::new(o, *rb.rotation() * Vec3::NEG_Y);
                    black_box(q.cast_ray_and_get_normal(&ray, spec.ray_length(corner), true));
                }
            })
        });
        // The same car at speed: with CCD on (the default) above 5 m/s it also casts the
        // soft-CCD ray along its velocity (`WheelHits::wall_ahead`).
        let body = w.cars()[500].body();
        w.physics.bodies[body].set_linvel(Vec3::new(0.0, 0.0, -25.0), false);
        bench_sense(
            c,
            "sense_wheels/Ray at 25 m/s (with the wall ray), 1000 cars",
            &w,
        );
    }
}

criterion_group!(benches, sense);
criterion_main!(benches);
