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

/// Drives car `id` forward at `speed` (m/s) by a proportional throttle and brake.
fn cruise(w: &mut World, id: CarId, speed: f32) {
    let v = -w.car(id).telemetry().speed_m_s.min(0.0) + w.car(id).telemetry().speed_m_s.max(0.0);
    let e = speed - v;
    w.set_input(
        id,
        DriverInput {
            throttle: (e * 2.0).clamp(0.0, 1.0),
            brake: (-e * 2.0).clamp(0.0, 1.0),
            ..Default::default()
        },
    );
}

/// Drives `id` toward −Z at `speed` until its centre of gravity passes `z`, then brakes for 1 s
/// (within 40 s, or the test fails naming `what`).
fn drive_to(w: &mut World, id: CarId, speed: f32, z: f32, dt: f32, what: &str) {
    let mut t = 0.0;
    while w.body(id).translation().z > z {
        cruise(w, id, speed);
        w.step(dt);
        t += dt;
        assert!(t < 40.0, "dt {dt}: never got {what}");
    }
    w.set_input(
        id,
        DriverInput {
            brake: 1.0,
            ..Default::default()
        },
    );
    for _ in 0..(1.0 / dt) as usize {
        w.step(dt);
    }
}

#[test]
fn a_parked_car_pushed_a_metre_by_another_car_stays_where_it_was_pushed() {
    let spec = car("mustang-gt-2015");
    for dt in STEPS {
        let mut w = World::new();
        w.add_ground_cuboid(400.0, 400.0, 2.0);
        let parked = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
        let length = spec.spec().chassis.length_m;
        let pusher = w.spawn_car(
            spec.clone(),
            Vec3::new(0.0, 0.0, length + 1.0),
            0.0,
            CarOptions::default(),
        );
        w.set_input(parked, handbrake());
        for _ in 0..(2.0 / dt) as usize {
            w.step(dt);
        }
        let start = w.body(parked).translation();
        // Walking pace until the parked car has moved a metre, then the pusher stops.
        let mut t = 0.0;
        while (w.body(parked).translation() - start).length() < 1.0 {
            cruise(&mut w, pusher, 1.4);
            w.step(dt);
            t += dt;
            assert!(
                t < 30.0,
                "dt {dt}: the push never moved the parked car a metre"
            );
        }
        w.set_input(
            pusher,
            DriverInput {
                brake: 1.0,
                ..Default::default()
            },
        );
        for _ in 0..(1.0 / dt) as usize {
            w.step(dt);
        }
        let pushed = (w.body(parked).translation() - start).length();
        for _ in 0..(5.0 / dt) as usize {
            w.step(dt);
        }
        let later = (w.body(parked).translation() - start).length();
        println!("dt {dt:.4}: pushed {pushed:.3} m, 5 s later {later:.3} m");
        assert!((1.0..1.5).contains(&pushed), "dt {dt}: pushed {pushed} m");
        assert!(
            (later - pushed).abs() < 0.05 && (later - 1.0).abs() < 0.5,
            "dt {dt}: pushed {pushed} m, 5 s later {later} m"
        );
    }
}

#[test]
fn a_parked_car_nudged_a_few_centimetres_stays_there_instead_of_springing_back() {
    for (name, spec) in cars() {
        for dt in STEPS {
            let mut w = World::new();
            w.add_ground_cuboid(400.0, 400.0, 2.0);
            let id = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default());
            w.set_input(id, handbrake());
            for _ in 0..(2.0 / dt) as usize {
                w.step(dt);
            }
            let start = w.body(id).translation();
            // A shove sideways: 0.6 m/s in one step (a player's push, a light collision).
            let m = spec.mass();
            let body = w.car(id).body();
            w.physics.bodies[body].apply_impulse(Vec3::X * (0.6 * m), true);
            for _ in 0..(1.0 / dt) as usize {
                w.step(dt);
            }
            let nudged = w.body(id).translation() - start;
            for _ in 0..(5.0 / dt) as usize {
                w.step(dt);
            }
            let later = w.body(id).translation() - start;
            println!(
                "{name} dt {dt:.4}: nudged {:.1} mm, 5 s later {:.1} mm",
                nudged.x * 1e3,
                later.x * 1e3
            );
            assert!(
                nudged.x > 0.005,
                "{name} dt {dt}: the shove moved it {nudged}"
            );
            assert!(
                (later - nudged).length() < 0.002,
                "{name} dt {dt}: nudged to {nudged}, sprang back to {later}"
            );
        }
    }
}

/// Parks `id` (handbrake), lets it settle for 10 s, and checks over 30 s more that it stays at
/// rest on `ground`: its centre of gravity moves < 1 mm/s in the ground body's frame, measured
/// over each second (a creep), and the step-to-step relative speed does not grow (an
/// oscillation). Returns the worst creep speed. From poses, not Rapier's stored velocities (a
/// light body pressed onto its supports stores an unconverged solver velocity; see
/// `sense_wheels`). Per second, because Rapier alone keeps a hinged deck resting on a foot
/// wobbling at 1/60 and 1/240 s (0.0016 rad/s with nothing on it, 0.035 rad/s under a steady
/// 17 kN force, measured): step to step that reads up to 25 mm/s of the car against the deck
/// (a wobble of a few tenths of a millimetre), though neither goes anywhere.
fn parks_on(w: &mut World, id: CarId, ground: RigidBodyHandle, dt: f32, what: &str) -> f32 {
    w.set_input(id, handbrake());
    for _ in 0..(10.0 / dt) as usize {
        w.step(dt);
    }
    let local = |w: &World| {
        w.physics.bodies[ground]
            .position()
            .inverse_transform_point(w.body(id).translation())
    };
    let per_second = (1.0 / dt).round() as usize;
    let mut step_worst = [0.0f32; 3];
    let mut creep = 0.0f32;
    let mut last = local(w);
    let mut second_start = last;
    for k in 0..30 * per_second {
        w.step(dt);
        let now = local(w);
        let third = (k / (10 * per_second)).min(2);
        step_worst[third] = step_worst[third].max((now - last).length() / dt);
        last = now;
        if (k + 1) % per_second == 0 {
            creep = creep.max((now - second_start).length());
            second_start = now;
        }
    }
    let up = w.body(id).rotation() * Vec3::Y;
    println!(
        "{what} dt {dt:.4}: creep ≤ {:.3} mm/s; step-to-step relative speed per 10 s {:.3} / {:.3} / {:.3} mm/s; up.y {:.3}",
        creep * 1e3,
        step_worst[0] * 1e3,
        step_worst[1] * 1e3,
        step_worst[2] * 1e3,
        up.y
    );
    assert!(up.y > 0.95, "{what} dt {dt}: the car tipped: up {up}");
    assert!(
        creep < 1.0e-3,
        "{what} dt {dt}: creeps {creep} m/s on it after settling"
    );
    assert!(
        // (Below half a mm/s it is noise, not an oscillation.)
        step_worst[2] <= step_worst[0].max(0.5e-3) * 1.5,
        "{what} dt {dt}: the motion grows ({step_worst:?} m/s per 10 s)"
    );
    creep
}

#[test]
fn a_car_driven_onto_a_150_kg_hinged_trailer_parks_there_without_jitter() {
    for dt in STEPS {
        trailer(dt);
    }
}

fn trailer(dt: f32) {
    let spec = car("mustang-gt-2015");
    {
        let mut w = World::new();
        w.add_ground_cuboid(400.0, 400.0, 2.0);
        // The deck: 5.5 × 2.4 m, top 0.3 m up, hinged to a fixed hitch at its front end about
        // the lateral axis; its rear rests on a foot on the ground.
        let (half_len, top) = (2.75f32, 0.3f32);
        let deck = w.physics.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vec3::new(0.0, top - 0.05, 0.0))
                .can_sleep(false),
        );
        w.physics.insert_collider(
            ColliderBuilder::cuboid(1.2, 0.05, half_len)
                .mass(120.0)
                .friction(1.0),
            Some(deck),
        );
        w.physics.insert_collider(
            ColliderBuilder::cuboid(1.2, 0.1, 0.2)
                .translation(Vec3::new(0.0, -0.15, half_len - 0.2))
                .mass(30.0)
                .friction(1.0),
            Some(deck),
        );
        let hitch = w
            .physics
            .insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(
                0.0,
                top - 0.05,
                -half_len,
            )));
        let joint = RevoluteJointBuilder::new(Vec3::X)
            .local_anchor1(Vec3::ZERO)
            .local_anchor2(Vec3::new(0.0, 0.0, -half_len));
        w.physics.impulse_joints.insert(hitch, deck, joint, true);
        w.add_ramp(Vec3::new(0.0, 0.0, half_len + 2.5), 2.6, 2.5, top)
            .unwrap();
        w.refresh_queries();
        let id = w.spawn_car(
            spec.clone(),
            Vec3::new(0.0, 0.0, 14.0),
            0.0,
            CarOptions::default(),
        );
        // Up the ramp at walking pace, stop with the centre of gravity over the deck's middle.
        drive_to(&mut w, id, 2.0, 0.3, dt, "onto the trailer");
        let on_deck = w.car(id).telemetry().wheels.iter().all(|wh| wh.grounded);
        let z = w.body(id).translation().z;
        assert!(
            on_deck && z.abs() < 1.5,
            "dt {dt}: stopped at z {z}, all wheels down {on_deck}"
        );
        parks_on(&mut w, id, deck, dt, "trailer");
    }
}

/// An 8 × 2.6 m, 100 kg plank on a pivot 0.65 m up, resting tipped with its +Z end on the
/// ground, a short ramp up to that end's edge.
fn seesaw_world() -> (World, RigidBodyHandle) {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    let (pivot_y, half_len, half_thick) = (0.65f32, 4.0f32, 0.05f32);
    let tilt = ((pivot_y - half_thick) / half_len).asin();
    let plank = w.physics.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(Vec3::new(0.0, pivot_y, 0.0))
            .rotation(Vec3::X * tilt)
            .can_sleep(false),
    );
    w.physics.insert_collider(
        ColliderBuilder::cuboid(1.3, half_thick, half_len)
            .mass(100.0)
            .friction(1.0),
        Some(plank),
    );
    let pivot = w
        .physics
        .insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(0.0, pivot_y, 0.0)));
    w.physics
        .impulse_joints
        .insert(pivot, plank, RevoluteJointBuilder::new(Vec3::X), true);
    w.add_ramp(Vec3::new(0.0, 0.0, half_len + 1.2), 2.6, 1.2, 0.12)
        .unwrap();
    w.refresh_queries();
    (w, plank)
}

#[test]
fn a_car_driven_over_a_100_kg_seesaw_tips_it_and_parks_on_it_without_jitter() {
    for (name, spec) in cars() {
        for dt in STEPS {
            drive_over_seesaw(&name, &spec, dt);
        }
    }
}

#[test]
fn a_car_set_down_on_a_seesaw_tips_it_and_parks_on_it_without_jitter() {
    for (name, spec) in cars() {
        for dt in STEPS {
            // On the raised half, 1.5 m past the pivot: the seesaw tips under it.
            let (mut w, plank) = seesaw_world();
            let id = w.spawn_car(
                spec.clone(),
                Vec3::new(0.0, 1.0, -1.5),
                0.0,
                CarOptions::default(),
            );
            parks_on(&mut w, id, plank, dt, &format!("{name} set on a seesaw"));
            let tilt = (w.physics.bodies[plank].rotation() * Vec3::Z).y;
            assert!(
                tilt > 0.1,
                "{name} dt {dt}: the seesaw did not tip ({tilt})"
            );
        }
    }
}

fn drive_over_seesaw(name: &str, spec: &gripline::ValidCarSpec, dt: f32) {
    {
        {
            let (mut w, plank) = seesaw_world();
            let id = w.spawn_car(
                spec.clone(),
                Vec3::new(0.0, 0.0, 12.0),
                0.0,
                CarOptions::default(),
            );
            let tilt = |w: &World| (w.physics.bodies[plank].rotation() * Vec3::Z).y;
            assert!(tilt(&w) < -0.1, "the seesaw starts tipped toward the car");
            // Up the plank at walking pace and past the pivot: it tips the other way.
            drive_to(&mut w, id, 1.5, -1.5, dt, &format!("{name} over the pivot"));
            assert!(
                tilt(&w) > 0.1,
                "{name} dt {dt}: the seesaw did not tip under the car ({})",
                tilt(&w)
            );
            let on = w.car(id).telemetry().wheels.iter().all(|wh| wh.grounded);
            assert!(
                on,
                "{name} dt {dt}: not on the seesaw with every wheel: {:?} at z {}",
                w.car(id).telemetry().wheels.map(|wh| wh.grounded),
                w.body(id).translation().z
            );
            parks_on(&mut w, id, plank, dt, &format!("{name} seesaw"));
        }
    }
}

#[test]
fn braking_on_a_loose_plank_gives_the_plank_exactly_what_the_tyres_push_it_with() {
    let spec = car("mustang-gt-2015");
    for dt in STEPS {
        let mut w = World::new();
        // Frictionless ground, so the plank's horizontal momentum and its yaw change only by
        // what the tyres do to it. (Free to roll, a light plank under a car's weight is pressed
        // into the ground on one side every step; Rapier's contacts then keep a spurious roll
        // velocity into the ground, and integrating it with the yaw turns the plank by
        // thousands of N·m·s that no force explains — measured with a 3 m wide 300 kg plank.)
        w.add_fixed(
            ColliderBuilder::cuboid(200.0, 1.0, 200.0)
                .translation(Vec3::new(0.0, -1.0, 0.0))
                .friction(0.0),
        );
        // It may slide and turn flat on the ground, not tip: locked about the horizontal axes
        // (the inverse inertia gripline reads from Rapier says so too).
        let plank = w.physics.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(Vec3::new(0.0, 0.025, 0.0))
                .locked_axes(LockedAxes::ROTATION_LOCKED_X | LockedAxes::ROTATION_LOCKED_Z)
                .can_sleep(false),
        );
        let (lx, lz, m) = (8.0f32, 40.0f32, 300.0f32);
        w.physics.insert_collider(
            ColliderBuilder::cuboid(lx / 2.0, 0.025, lz / 2.0)
                .mass(m)
                .friction(0.0)
                .friction_combine_rule(CoefficientCombineRule::Min),
            Some(plank),
        );
        w.refresh_queries();
        // Heading 10° off the plank's axis, 15 m behind its centre: braking turns the plank.
        let id = w.spawn_car(
            spec.clone(),
            Vec3::new(0.0, 0.05, 15.0),
            10f32.to_radians(),
            CarOptions::default(),
        );
        for _ in 0..(0.5 / dt) as usize {
            w.step(dt);
        }
        w.set_forward_speed(id, 12.0);
        w.step(dt);
        // The plank's momenta from its motion over the last step (poses, not Rapier's stored
        // velocities; see `parks_on`).
        let mut before = *w.physics.bodies[plank].position();
        let momentum = |w: &World, before: &Pose| {
            let now = w.physics.bodies[plank].position();
            let i_yy = m * (lx * lx + lz * lz) / 12.0;
            let v = (now.translation - before.translation) / dt;
            let turn = (now.rotation * before.rotation.inverse()).to_scaled_axis() / dt;
            (v * m, turn.y * i_yy)
        };
        w.step(dt);
        let (p0, l0) = momentum(&w, &before);
        let (mut p_pred, mut l_pred) = (Vec3::ZERO, 0.0f32);
        w.set_input(
            id,
            DriverInput {
                brake: 1.0,
                ..Default::default()
            },
        );
        for _ in 0..(1.5 / dt) as usize {
            before = *w.physics.bodies[plank].position();
            w.step(dt);
            // What the car's tyres took from the ground this step, at the contacts: the plank
            // must get the opposite, nothing more (the car's weight-transfer couple is its own).
            // Rebuilt from the car's side: each tyre's force on the car (friction) plus its
            // load along the contact normal (the plank tilts a little under the car, so the
            // load has a horizontal share too), at the contact.
            let com = w.physics.bodies[plank].center_of_mass();
            let car = w.car(id);
            let out = car.output();
            for i in 0..4 {
                let Some(hit) = car.hits()[i] else { continue };
                let load = out.telemetry.wheels[i].load_n * hit.contact.normal_world;
                let f = -(out.forces.tyres[i].force_world + load) * dt;
                p_pred += Vec3::new(f.x, 0.0, f.z);
                l_pred += (hit.contact.point_world - com).cross(f).y;
            }
        }
        let (p1, l1) = momentum(&w, &before);
        let (dp, dl) = (p1 - p0, l1 - l0);
        let dp_h = Vec3::new(dp.x, 0.0, dp.z);
        assert!(
            w.car(id).telemetry().wheels.iter().all(|wh| wh.grounded),
            "dt {dt}: the car left the plank"
        );
        println!(
            "dt {dt:.4}: plank momentum change {dp_h} (tyres {p_pred}), yaw {dl:.1} (tyres {l_pred:.1}) N·m·s"
        );
        assert!(
            p_pred.length() > 1000.0,
            "dt {dt}: the car hardly braked on the plank"
        );
        assert!(
            (dp_h - p_pred).length() < 0.05 * p_pred.length(),
            "dt {dt}: plank momentum {dp_h}, tyre impulses {p_pred}"
        );
        assert!(
            (dl - l_pred).abs() < 0.05 * l_pred.abs() && l_pred.abs() > 500.0,
            "dt {dt}: plank yaw momentum {dl}, tyre impulses {l_pred} N·m·s"
        );
    }
}
