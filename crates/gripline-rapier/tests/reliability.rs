//! The game-critical reliability suite in a Rapier world: parked on a 30 % grade, at rest,
//! braking to a standstill, at every time step from 1/30 s to 1/1000 s, for every car file.
//! See docs/reliability.md for what each case promises and what it measured.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{Quat, Vec3};
use gripline::{load_car_file, DriverInput, Selector, ValidCarSpec};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, World};

const STEPS: [f32; 5] = [
    1.0 / 30.0,
    1.0 / 60.0,
    1.0 / 120.0,
    1.0 / 240.0,
    1.0 / 1000.0,
];

fn cars() -> Vec<(String, ValidCarSpec)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cars");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                load_car_file(&p).unwrap(),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

fn slope_world(spec: &ValidCarSpec, yaw: f32) -> (World, CarId) {
    let mut w = World::new();
    let rot = Quat::from_rotation_x(0.3f32.atan());
    w.add_fixed(
        ColliderBuilder::cuboid(150.0, 1.0, 150.0)
            .rotation(rot.to_scaled_axis())
            .translation(rot * Vec3::new(0.0, -1.0, 0.0))
            .friction(1.0),
    );
    let id = w.spawn_car_oriented(
        spec.clone(),
        Vec3::ZERO,
        rot * Quat::from_rotation_y(yaw),
        CarOptions::default(),
    );
    (w, id)
}

fn run(w: &mut World, seconds: f32, dt: f32) {
    for _ in 0..(seconds / dt).round() as usize {
        w.step(dt);
    }
}

#[test]
fn parked_on_a_30_percent_grade_no_car_creeps_1_cm_in_60_s_at_any_time_step() {
    let holds = [
        (
            "handbrake",
            DriverInput {
                handbrake: 1.0,
                ..Default::default()
            },
        ),
        (
            "foot brake",
            DriverInput {
                brake: 1.0,
                ..Default::default()
            },
        ),
        (
            "in gear (park)",
            DriverInput {
                selector: Selector::Park,
                ..Default::default()
            },
        ),
    ];
    let mut worst = 0.0f32;
    for (name, spec) in cars() {
        for dt in STEPS {
            for (hold, input) in holds {
                for (facing, yaw) in [("uphill", 0.0), ("downhill", std::f32::consts::PI)] {
                    let (mut w, id) = slope_world(&spec, yaw);
                    w.set_input(id, input);
                    run(&mut w, 2.0, dt);
                    let start = w.body(id).translation();
                    run(&mut w, 60.0, dt);
                    let creep = (w.body(id).translation() - start).length();
                    worst = worst.max(creep);
                    assert!(
                        creep < 0.01,
                        "{name}, {hold}, facing {facing}, dt {dt}: crept {creep} m"
                    );
                }
            }
        }
    }
    println!("worst creep over 60 s: {worst:.2e} m");
}

#[test]
fn at_rest_on_flat_ground_nothing_moves_or_oscillates_at_any_time_step() {
    for (name, spec) in cars() {
        for dt in STEPS {
            let mut w = World::new();
            w.add_ground_cuboid(200.0, 200.0, 2.0);
            let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
            run(&mut w, 2.0, dt);
            let start = w.body(id).translation();
            let mut max_speed = 0.0f32;
            let mut comp = [(f32::MAX, f32::MIN); 4];
            for _ in 0..(3.0 / dt) as usize {
                w.step(dt);
                max_speed = max_speed.max(w.body(id).linvel().length());
                for (i, wh) in w.car(id).telemetry().wheels.iter().enumerate() {
                    comp[i] = (
                        comp[i].0.min(wh.compression_m),
                        comp[i].1.max(wh.compression_m),
                    );
                }
            }
            assert!(
                max_speed < 1e-3,
                "{name} dt {dt}: chassis speed {max_speed} m/s at rest"
            );
            for (lo, hi) in comp {
                assert!(
                    hi - lo < 1e-4,
                    "{name} dt {dt}: suspension oscillates by {} mm",
                    (hi - lo) * 1000.0
                );
            }
            assert!((w.body(id).translation() - start).length() < 1e-3);
        }
    }
}

#[test]
fn braking_to_a_standstill_ends_at_rest_without_creeping_back() {
    for (name, spec) in cars() {
        for dt in STEPS {
            let mut w = World::new();
            w.add_ground_cuboid(400.0, 400.0, 2.0);
            let id = w.spawn_car(
                spec.clone(),
                Vec3::new(0.0, 0.0, 150.0),
                0.0,
                CarOptions::default(),
            );
            run(&mut w, 1.0, dt);
            let body = w.car(id).body();
            w.physics.bodies[body].set_linvel(Vec3::NEG_Z * 15.0, true);
            w.set_input(
                id,
                DriverInput {
                    brake: 1.0,
                    ..Default::default()
                },
            );
            let mut furthest = f32::MAX;
            let mut back = 0.0f32;
            for _ in 0..(8.0 / dt) as usize {
                w.step(dt);
                let z = w.body(id).translation().z;
                furthest = furthest.min(z);
                back = back.max(z - furthest);
            }
            let v = w.body(id).linvel().length();
            assert!(v < 1e-3, "{name} dt {dt}: still moving at {v} m/s");
            // Measured worst: 1.4 mm at 1/30 s (Rapier integrates within a step while the body rocks).
            assert!(
                back < 2e-3,
                "{name} dt {dt}: rolled back {back} m after stopping"
            );
        }
    }
}
