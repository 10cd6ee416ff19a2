//! Criterion benches of rollback (issue 32): eight cars driving and weaving on flat ground with
//! a crate among them; a snapshot of the whole world, and an 8-frame rollback (restore the
//! snapshot of eight frames ago and re-simulate those eight steps at 1/60 s), the work a
//! rollback-netcode game does when a late input arrives. `cargo bench -p gripline-rapier --bench
//! rollback`.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use gripline::{load_car_file, DriverInput};
use gripline_rapier::{CarId, CarOptions, World};
use std::hint::black_box;

const DT: f32 = 1.0 / 60.0;

fn input(k: usize, frame: u32) -> DriverInput {
    let phase = ((frame as usize + k * 7) % 120) as f32 / 120.0;
    DriverInput {
        throttle: 0.6,
        steer: if phase < 0.5 { 0.3 } else { -0.3 },
        ..Default::default()
    }
}

fn world() -> (World, Vec<CarId>) {
    let spec = load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let mut w = World::new();
    w.add_ground_cuboid(600.0, 600.0, 2.0);
    w.add_dynamic_box(Vec3::new(0.0, 0.6, -40.0), Vec3::splat(0.6), 150.0);
    let ids = (0..8)
        .map(|i| {
            let p = Vec3::new(i as f32 * 6.0 - 21.0, 0.0, 0.0);
            w.spawn_car(spec.clone(), p, 0.0, CarOptions::default())
        })
        .collect::<Vec<_>>();
    for frame in 0..120 {
        for (k, id) in ids.iter().enumerate() {
            w.set_input(*id, input(k, frame));
        }
        w.step(DT);
    }
    (w, ids)
}

fn rollback(c: &mut Criterion) {
    let (mut w, ids) = world();
    c.bench_function("World::snapshot, 8 cars driving", |b| {
        b.iter(|| black_box(w.snapshot()))
    });
    let saved = w.snapshot();
    c.bench_function("8-frame rollback of 8 cars: restore + 8 steps", |b| {
        b.iter(|| {
            w.restore(&saved);
            for frame in 0..8 {
                for (k, id) in ids.iter().enumerate() {
                    w.set_input(*id, input(k, 120 + frame));
                }
                w.step(DT);
            }
            black_box(w.checksum())
        })
    });
}

criterion_group!(benches, rollback);
criterion_main!(benches);
