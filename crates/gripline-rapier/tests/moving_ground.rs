//! Cars on ground that moves (issue 12): kinematic platforms and turntables, dynamic trailers,
//! seesaws and planks, and parked cars pushed by other cars.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{car, cars};
use glam::Vec3;
use gripline::DriverInput;
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, World};

const STEPS: [f32; 3] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0];

fn handbrake() -> DriverInput {
    DriverInput {
        handbrake: 1.0,
        ..Default::default()
    }
}

/// A 12 × 12 m kinematic platform, top at y = 0, with a car parked on it `offset` from its
/// centre (handbrake on), settled.
fn platform_world(
    spec: &gripline::ValidCarSpec,
    offset: Vec3,
    dt: f32,
) -> (World, CarId, RigidBodyHandle) {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    let body = w.physics.insert_body(
        RigidBodyBuilder::kinematic_velocity_based().translation(Vec3::new(0.0, 0.3, 0.0)),
    );
    w.physics.insert_collider(
        ColliderBuilder::cuboid(6.0, 0.15, 6.0)
            .translation(Vec3::new(0.0, -0.15, 0.0))
            .friction(1.0),
        Some(body),
    );
    w.refresh_queries();
    let id = w.spawn_car(
        spec.clone(),
        offset + Vec3::new(0.0, 0.3, 0.0),
        0.0,
        CarOptions::default(),
    );
    w.set_input(id, handbrake());
    for _ in 0..(2.0 / dt) as usize {
        w.step(dt);
    }
    (w, id, body)
}

/// The car's centre of gravity in the platform's frame.
fn on_platform(w: &World, id: CarId, platform: RigidBodyHandle) -> Vec3 {
    let p = w.physics.bodies[platform].position();
    p.inverse_transform_point(w.body(id).translation())
}

/// The worst drift (m) of a parked car relative to a platform over 10 s, the platform moving
/// as `motion(t)` gives (linear, angular velocity) — starting from rest.
fn drift(
    spec: &gripline::ValidCarSpec,
    offset: Vec3,
    dt: f32,
    motion: impl Fn(f32) -> (Vec3, Vec3),
) -> f32 {
    let (mut w, id, platform) = platform_world(spec, offset, dt);
    let start = on_platform(&w, id, platform);
    let mut worst = 0.0f32;
    for k in 0..(10.0 / dt).round() as usize {
        let (v, omega) = motion(k as f32 * dt);
        let b = &mut w.physics.bodies[platform];
        b.set_linvel(v, true);
        b.set_angvel(omega, true);
        w.step(dt);
        worst = worst.max((on_platform(&w, id, platform) - start).length());
    }
    let up = w.body(id).rotation() * Vec3::Y;
    assert!(up.y > 0.99, "the car tipped on the platform: up {up}");
    worst
}

/// A platform speed that ramps from 0 to `v` (m/s) in 1 s (smoothly: at most 1.5·v m/s²),
/// as a ferry or a lift starts.
fn ramp(t: f32, v: f32) -> f32 {
    let x = t.clamp(0.0, 1.0);
    v * x * x * (3.0 - 2.0 * x)
}

#[test]
fn parked_on_a_moving_platform_or_turntable_a_car_rides_along_within_1_cm() {
    let mut worst = 0.0f32;
    for (name, spec) in cars() {
        for dt in STEPS {
            for speed in [0.1f32, 0.3, 1.0] {
                for dir in [Vec3::Z, Vec3::X] {
                    let d = drift(&spec, Vec3::ZERO, dt, |t| {
                        (dir * ramp(t, speed), Vec3::ZERO)
                    });
                    println!(
                        "{name} dt {dt:.4} {speed} m/s along {dir}: {:.2} mm",
                        d * 1e3
                    );
                    worst = worst.max(d);
                    assert!(
                        d < 0.01,
                        "{name}, dt {dt}, {speed} m/s along {dir}: drifted {d} m"
                    );
                }
            }
            // A turntable at 10°/s, the car parked 2 m off its axis.
            let rate = 10f32.to_radians();
            let d = drift(&spec, Vec3::new(2.0, 0.0, 0.0), dt, |t| {
                (Vec3::ZERO, Vec3::Y * ramp(t, rate))
            });
            println!("{name} dt {dt:.4} turntable: {:.2} mm", d * 1e3);
            worst = worst.max(d);
            assert!(d < 0.01, "{name}, dt {dt}, turntable: drifted {d} m");
        }
    }
    println!(
        "worst drift relative to the platform over 10 s: {:.2} mm",
        worst * 1e3
    );
}

#[test]
fn on_a_platform_accelerating_at_0_3_g_a_parked_car_rides_along_and_at_1_5_g_it_slides() {
    let spec = car("mustang-gt-2015");
    for dt in STEPS {
        for (g, slides) in [(0.3f32, false), (1.5, true)] {
            let a = g * 9.81;
            // Along the car, from rest, for 1 s.
            let d = {
                let (mut w, id, platform) = platform_world(&spec, Vec3::ZERO, dt);
                let start = on_platform(&w, id, platform);
                for k in 0..(1.0 / dt).round() as usize {
                    let v = Vec3::NEG_Z * a * (k + 1) as f32 * dt;
                    w.physics.bodies[platform].set_linvel(v, true);
                    w.step(dt);
                }
                (on_platform(&w, id, platform) - start).length()
            };
            println!("dt {dt:.4} {g} g: slid {:.3} m", d);
            if slides {
                assert!(
                    d > 0.5,
                    "dt {dt}: at {g} g the car should slide, moved {d} m"
                );
            } else {
                assert!(
                    d < 0.02,
                    "dt {dt}: at {g} g the car should ride along, slid {d} m"
                );
            }
        }
    }
}
