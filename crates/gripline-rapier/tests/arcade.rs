//! The arcade assists in a Rapier world (issue 33): self-righting puts a car on its side or its
//! roof back on its wheels, by a torque and never a jump (no step moves it more than a wheel
//! radius), and never acts on a car that drives; air control lands a car that left a 2 m ledge
//! nose down on its four wheels, level; with both off neither happens. At 1/30 and 1/240 s.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::car;
use glam::{Quat, Vec3};
use gripline::DriverInput;
use gripline_rapier::{CarId, CarOptions, World};

fn arcade(dial: f32) -> DriverInput {
    DriverInput {
        arcade: Some(dial),
        ..Default::default()
    }
}

/// The body's tilt from the vertical (degrees).
fn tilt_deg(w: &World, id: CarId) -> f32 {
    (w.body(id).rotation() * Vec3::Y)
        .y
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees()
}

/// The arcade torque a car reported this step is within the caps of the assists that acted
/// (docs/car-file.md): air control, drift assist and stability at most their angular
/// acceleration times the body's largest principal inertia, self-righting at most three times
/// the weight's moment about a wheel's contact; and no torque when none acted.
fn assert_capped(w: &World, id: CarId, what: &str) {
    use gripline::step::{
        AIR_CONTROL_MAX_ALPHA, DRIFT_MAX_ALPHA, RIGHTING_TORQUE_WEIGHTS, STABILITY_MAX_ALPHA,
    };
    let spec = w.car(id).runtime().car().spec().clone();
    let tel = w.car(id).telemetry();
    let a = tel.arcade;
    let i_max = spec.inertia().max_element();
    let half_track = 0.25 * (spec.track(gripline::Axle::Front) + spec.track(gripline::Axle::Rear));
    let weight_moment = spec.mass() * gripline::STANDARD_GRAVITY * half_track;
    let cap = [
        (a.air_control, i_max * AIR_CONTROL_MAX_ALPHA),
        (a.self_righting, RIGHTING_TORQUE_WEIGHTS * weight_moment),
        (a.drift, i_max * DRIFT_MAX_ALPHA),
        (a.stability, i_max * STABILITY_MAX_ALPHA),
    ]
    .iter()
    .filter(|c| c.0)
    .map(|c| c.1)
    .sum::<f32>();
    let tau = tel.arcade_torque_nm.length();
    assert!(
        tau <= cap * 1.001,
        "{what}: an arcade torque of {tau} N·m over its cap {cap} N·m ({a:?})"
    );
}

/// A Mustang on a flat square, its body then turned to `rotation` with its centre at `height`,
/// moving at `velocity`.
fn posed(rotation: Quat, height: f32, velocity: Vec3) -> (World, CarId) {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::ZERO,
        0.0,
        CarOptions::default(),
    );
    w.set_pose(id, rotation, Vec3::new(0.0, height, 0.0), velocity);
    (w, id)
}

/// A Mustang on flat ground rolled `roll_deg` about its length, dropped from just above its
/// side or roof, with `input` every step for `seconds`; (seconds until it was within 5° of
/// upright with four wheels down, the largest move of its centre in one step).
fn rolled(roll_deg: f32, input: DriverInput, dt: f32, seconds: f32) -> (Option<f32>, f32) {
    let (mut w, id) = posed(
        Quat::from_rotation_z(roll_deg.to_radians()),
        1.2,
        Vec3::ZERO,
    );
    let radius = w
        .car(id)
        .runtime()
        .car()
        .spec()
        .wheel_radius(gripline::Corner::FrontLeft);
    let (mut upright_at, mut largest) = (None, 0.0f32);
    let mut last = w.body(id).translation();
    let mut t = 0.0;
    while t < seconds {
        w.set_input(id, input);
        w.step(dt);
        t += dt;
        let p = w.body(id).translation();
        largest = largest.max((p - last).length());
        last = p;
        assert_capped(&w, id, "self-righting");
        let on_wheels = w.car(id).telemetry().grounded_wheels == 4;
        if upright_at.is_none() && tilt_deg(&w, id) < 5.0 && on_wheels {
            upright_at = Some(t);
        }
        assert!(
            largest < radius,
            "a step moved the car {largest} m (wheel radius {radius} m)"
        );
    }
    (upright_at, largest)
}

#[test]
fn self_righting_puts_a_car_on_its_side_or_roof_back_on_its_wheels() {
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        for roll in [90.0, 180.0] {
            // On: back on its wheels within 3 s of the drop: the fall and its bounce, the second
            // it waits at rest, then the roll (measured 2.0 s from its side, 2.7–2.9 s from its
            // roof).
            let (at, moved) = rolled(roll, arcade(1.0), dt, 6.0);
            let at = at.unwrap_or_else(|| panic!("{roll}° at dt {dt}: never upright"));
            assert!(at < 3.0, "{roll}° at dt {dt}: upright only after {at} s");
            println!("{roll}° at dt {dt}: upright after {at:.2} s, largest step {moved:.3} m");
            // Off: it stays where it fell.
            let (at, _) = rolled(roll, arcade(0.0), dt, 6.0);
            assert_eq!(at, None, "{roll}° at dt {dt}: upright with the assists off");
        }
    }
}

#[test]
fn self_righting_never_acts_on_a_car_that_drives() {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    // Self-righting alone at full strength (the dial, and so drift assist, at 0).
    let mut spec = car("mustang-gt-2015").spec().clone();
    spec.arcade.self_righting = Some(1.0);
    let spec = spec.validate().unwrap();
    let id = w.spawn_car(spec, Vec3::ZERO, 0.0, CarOptions::default());
    for k in 0..600 {
        w.set_input(
            id,
            DriverInput {
                throttle: 0.6,
                steer: if k > 200 { 0.5 } else { 0.0 },
                ..Default::default()
            },
        );
        w.step(1.0 / 60.0);
        assert_eq!(
            w.car(id).telemetry().arcade_torque_nm,
            Vec3::ZERO,
            "step {k}"
        );
    }
}

/// Off a 2 m ledge at 15 m/s, pitched 20° nose down: with air control it lands level (within 5°)
/// and on all four wheels within 0.2 s of the first; without, nose first.
#[test]
fn air_control_lands_a_nose_down_jump_level() {
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let landing = |dial: f32| {
            // Nose down: a negative rotation about +X tips the nose (−Z) down.
            let nose_down = Quat::from_rotation_x(-20f32.to_radians());
            let (mut w, id) = posed(nose_down, 2.6, Vec3::new(0.0, 0.0, -15.0));
            let (mut first, mut all, mut pitch) = (None, None, 0.0f32);
            let mut t = 0.0;
            while t < 3.0 && all.is_none() {
                w.set_input(id, arcade(dial));
                w.step(dt);
                t += dt;
                assert_capped(&w, id, "air control");
                let n = w.car(id).telemetry().grounded_wheels;
                if n > 0 && first.is_none() {
                    first = Some(t);
                    let fwd = w.body(id).rotation() * Vec3::NEG_Z;
                    pitch = fwd.y.asin().to_degrees();
                }
                if n == 4 {
                    all = Some(t);
                }
            }
            (pitch, first.zip(all).map(|(a, b)| b - a))
        };
        let (on, on_gap) = landing(1.0);
        let (off, _) = landing(0.0);
        assert!(on.abs() < 5.0, "dt {dt}: landed at {on}° with air control");
        let gap = on_gap.expect("all four wheels down");
        assert!(
            gap <= 0.2 + dt,
            "dt {dt}: four wheels {gap} s after the first"
        );
        assert!(
            off < -10.0,
            "dt {dt}: without air control it landed at {off}°"
        );
        println!(
            "dt {dt}: landing pitch {on:.1}° with, {off:.1}° without; four wheels in {gap:.3} s"
        );
    }
}

/// A high-CoG J-turn: the Mustang with its CoG raised to 1.1 m (static stability factor
/// track / 2h ≈ 0.73, below its tyres' μ: it tips before it slides) at 60 km/h, then full lock.
/// With self-righting alone at full strength the car still rolls over (the assist never acts
/// while two wheels touch and never starts while the car moves faster than 0.6 m/s), and once it
/// lies still it is put back on its wheels; with the dial at 0 it rolls and stays over.
#[test]
fn a_high_cog_j_turn_still_rolls_the_car_and_self_righting_acts_only_once_it_lies_still() {
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        for righting in [true, false] {
            let mut spec = car("mustang-gt-2015").spec().clone();
            spec.chassis.cg_height_m = 1.1;
            if righting {
                spec.arcade.self_righting = Some(1.0);
            }
            let spec = spec.validate().unwrap();
            let mut w = World::new();
            w.add_ground_cuboid(400.0, 400.0, 2.0);
            let id = w.spawn_car(spec, Vec3::ZERO, 0.0, CarOptions::default());
            w.settle(1.0, dt);
            w.set_forward_speed(id, 60.0 / 3.6);
            let (mut most, mut was_acting) = (0.0f32, false);
            let n = (12.0 / dt) as u32;
            for k in 0..n {
                let t = k as f32 * dt;
                w.set_input(
                    id,
                    DriverInput {
                        steer: if t < 2.0 { 1.0 } else { 0.0 },
                        throttle: if t < 2.0 { 0.3 } else { 0.0 },
                        assists: gripline::Assists::OFF,
                        ..Default::default()
                    },
                );
                let speed = w.body(id).linvel().length();
                w.step(dt);
                assert_capped(&w, id, "J-turn");
                most = most.max(tilt_deg(&w, id));
                let tel = w.car(id).telemetry();
                let acting = tel.arcade.self_righting;
                assert!(
                    !acting || tel.grounded_wheels < 2,
                    "dt {dt} step {k}: acting on {} wheels",
                    tel.grounded_wheels
                );
                assert!(
                    !acting || was_acting || speed < 0.6,
                    "dt {dt} step {k}: started at {speed} m/s"
                );
                assert!(righting || !acting);
                was_acting = acting;
            }
            let end = tilt_deg(&w, id);
            println!("dt {dt}, righting {righting}: tilted up to {most:.0}°, {end:.0}° at the end");
            // Measured: 96° at most (it lands on its side), then 0° righted or 90° left there.
            assert!(most > 90.0, "dt {dt}: it never rolled over ({most}°)");
            if righting {
                assert!(end < 5.0, "dt {dt}: {end}° at the end");
            } else {
                assert!(end > 60.0, "dt {dt}: {end}° at the end");
            }
        }
    }
}

/// Every assist at full strength through a drift, a lift and a spin (a kick of full lock and the
/// handbrake at 60 km/h, half throttle, then off the throttle with the wheel straight): drift
/// assist, stability and steering help all act, and no step's arcade torque exceeds the caps.
#[test]
fn no_arcade_torque_exceeds_its_cap_through_a_drift_and_a_lift() {
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let (mut w, id) = posed(Quat::IDENTITY, 0.9, Vec3::ZERO);
        w.settle(1.0, dt);
        w.set_forward_speed(id, 60.0 / 3.6);
        let mut seen = gripline::ArcadeTelemetry::default();
        for k in 0..(8.0 / dt) as u32 {
            let t = k as f32 * dt;
            let kick = t < 1.2;
            w.set_input(
                id,
                DriverInput {
                    steer: if kick { 1.0 } else { 0.0 },
                    handbrake: if kick { 1.0 } else { 0.0 },
                    throttle: if kick || t > 5.0 { 0.0 } else { 0.5 },
                    arcade: Some(1.0),
                    assists: gripline::Assists::OFF,
                    ..Default::default()
                },
            );
            w.step(dt);
            assert_capped(&w, id, "drift");
            let a = w.car(id).telemetry().arcade;
            seen.drift |= a.drift;
            seen.stability |= a.stability;
            seen.steering_help |= a.steering_help;
        }
        assert!(
            seen.drift && seen.stability && seen.steering_help,
            "dt {dt}: {seen:?}"
        );
    }
}
