//! A car update allocates nothing of its own: sensing and the core step allocate nothing; applying
//! the forces goes through `RigidBodySet::get_mut`, whose modification list Rapier takes (and
//! drops) every world step, so that list regrows by doubling — about log2(cars) allocations per
//! update, whatever each car does. Counted by a counting global allocator.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::Vec3;
use gripline::DriverInput;

mod common;
use gripline_rapier::{CarOptions, WheelCast, World};

#[test]
fn updating_cars_allocates_nothing() {
    for cast in [WheelCast::Ray, WheelCast::Sphere] {
        for reuse in [0, 4] {
            let spec = common::car("mustang-gt-2015");
            let mut w = World::new();
            w.add_ground_cuboid(400.0, 400.0, 2.0);
            for i in 0..20 {
                let id = w.spawn_car(
                    spec.clone(),
                    Vec3::new((i % 5) as f32 * 8.0, 0.0, (i / 5) as f32 * 8.0),
                    0.0,
                    CarOptions {
                        wheel_cast: cast,
                        query_reuse_steps: reuse,
                        ..Default::default()
                    },
                );
                w.set_input(
                    id,
                    DriverInput {
                        throttle: 0.5,
                        steer: 0.2,
                        ..Default::default()
                    },
                );
            }
            for _ in 0..30 {
                w.step(1.0 / 60.0);
            }
            for _ in 0..30 {
                // Sense and step every car (what `update_cars` does before applying), on copies.
                let mut cores: Vec<gripline::Car> =
                    w.cars().iter().map(|c| c.car().clone()).collect();
                let mut caches = vec![gripline_rapier::QueryCache::default(); 20];
                let info = allocation_counter::measure(|| {
                    let p = &w.physics;
                    let q = w.query_pipeline();
                    let (bodies, colliders, g) = (&p.bodies, &p.colliders, p.gravity);
                    for i in 0..20 {
                        let car = &w.cars()[i];
                        let (sensed, _) = gripline_rapier::sense_wheels(
                            car.car().spec(),
                            car.body(),
                            car.options(),
                            bodies,
                            colliders,
                            &q,
                            g,
                            Some(&mut caches[i]),
                        );
                        std::hint::black_box(cores[i].step(&car.input(), &sensed, 1.0 / 60.0));
                    }
                });
                assert_eq!(info.count_total, 0, "{cast:?}, reuse {reuse}: {info:?}");
                // The whole update: only Rapier's modification list, log2(20) + 1 = 5 at most.
                let info = allocation_counter::measure(|| w.update_cars(1.0 / 60.0));
                assert!(info.count_total <= 5, "{cast:?}, reuse {reuse}: {info:?}");
                w.step_physics(common::DT);
            }
        }
    }
}
