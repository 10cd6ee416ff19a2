//! Arcade exactly off (issue 33): with the dial at 0 the step is the build's before the arcade
//! assists existed, bit for bit — scripted 10 s drives at 1/30, 1/60, 1/120, 1/240 and 1/1000 s
//! hash to what that build gave (and the golden reference drive is unchanged, `robustness.rs`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use gripline::sandbox::{Plane, Sandbox};
use gripline::{DriverInput, Selector};

/// A 10 s drive: full throttle, a weave, a brake, the handbrake; its end state's hash.
fn drive(dt: f32, dial: Option<f32>) -> u64 {
    let spec = common::car("mustang-gt-2015");
    let mut sim = Sandbox::new(spec, Plane::default());
    let n = (10.0 / dt).round() as u32;
    for k in 0..n {
        let t = k as f32 * dt;
        let mut input = DriverInput {
            throttle: if t < 5.0 { 1.0 } else { 0.2 },
            brake: if (6.0..7.0).contains(&t) { 0.8 } else { 0.0 },
            steer: if (3.0..8.0).contains(&t) { 0.3 } else { 0.0 },
            handbrake: if (8.0..8.5).contains(&t) { 1.0 } else { 0.0 },
            selector: Selector::Drive,
            ..Default::default()
        };
        set_dial(&mut input, dial);
        sim.step(&input, dt);
    }
    sim.state_hash()
}

fn set_dial(input: &mut DriverInput, dial: Option<f32>) {
    input.arcade = dial;
}

/// The hashes the build before the arcade assists gave (commit ef4d6f8), per time step.
const BEFORE: [(f32, u64); 5] = [
    (1.0 / 30.0, 0xf84f_a254_56dc_87fa),
    (1.0 / 60.0, 0x3d47_63cc_ead0_0179),
    (1.0 / 120.0, 0x651f_0daa_478f_fc0d),
    (1.0 / 240.0, 0xf052_0d76_adbb_d32c),
    (1.0 / 1000.0, 0x20e5_5cf9_d2ba_5a4e),
];

#[test]
fn the_dial_at_0_is_the_simulation_before_the_assists_bit_for_bit() {
    for (dt, before) in BEFORE {
        assert_eq!(drive(dt, None), before, "dt {dt}, the file's dial (0)");
        assert_eq!(
            drive(dt, Some(0.0)),
            before,
            "dt {dt}, the input's dial at 0"
        );
    }
}

/// On flat ground with the wheels down, no arcade assist acts whatever the dial: a car that
/// coasts from 100 km/h with every assist at its maximum loses energy at every step, and the
/// assists' torque is zero throughout.
#[test]
fn at_full_arcade_a_coasting_car_never_gains_energy() {
    let spec = common::car("boxster-s-2004");
    let inertia = spec.inertia();
    let mass = spec.mass();
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        sim.set_forward_speed(100.0 / 3.6);
        let input = DriverInput {
            selector: Selector::Neutral,
            arcade: Some(1.0),
            ..Default::default()
        };
        let energy = |sim: &Sandbox<Plane>| {
            let c = sim.chassis();
            let w = c.rotation.inverse() * c.angular_velocity_world;
            0.5 * mass * c.linear_velocity_world.length_squared()
                + 0.5 * (w * w).dot(inertia)
                + mass * gripline::STANDARD_GRAVITY * c.position_world.y
        };
        // Let the car settle onto its springs first (the placement's own bounce).
        for _ in 0..(1.0 / dt) as u32 {
            sim.step(&input, dt);
        }
        let mut last = energy(&sim);
        for _ in 0..(10.0 / dt) as u32 {
            let out = *sim.step(&input, dt);
            assert_eq!(out.telemetry.arcade_torque_nm, glam::Vec3::ZERO);
            let e = energy(&sim);
            // The body's energy only (the wheels' spin feeds the road): a rise of more than a
            // millijoule per kilogram would be an assist's work.
            assert!(e <= last + 1e-3 * mass, "dt {dt}: {last} J then {e} J");
            last = e;
        }
    }
}

/// 80 km/h, then a keyboard's full lock for two seconds: the front tyres' mean |slip angle| at
/// the end, the speed left (km/h), whether steering help reported acting (telemetry and an
/// event), and the largest steering it added (rad).
fn full_lock_at_speed(help: Option<f32>, dt: f32) -> (f32, f32, bool, bool, f32) {
    let mut s = common::car("mustang-gt-2015").spec().clone();
    s.arcade.steering_help = help;
    let mut sim = Sandbox::new(s.validate().unwrap(), Plane::default());
    let settle = DriverInput::default();
    for _ in 0..(0.5 / dt) as u32 {
        sim.step(&settle, dt);
    }
    sim.set_forward_speed(80.0 / 3.6);
    let (mut acted, mut event, mut most) = (false, false, 0.0f32);
    let input = DriverInput {
        steer: 1.0,
        throttle: 0.25,
        assists: gripline::Assists::OFF,
        ..Default::default()
    };
    for _ in 0..(2.0 / dt) as u32 {
        let out = *sim.step(&input, dt);
        acted |= out.telemetry.arcade.steering_help;
        most = most.max(out.telemetry.arcade.steer_rad.abs());
        event |= out.events.iter().any(|e| {
            matches!(
                e,
                gripline::CarEvent::Assist {
                    kind: gripline::events::AssistKind::SteeringHelp,
                    active: true
                }
            )
        });
    }
    let t = sim.telemetry();
    let front = 0.5 * (t.wheels[0].slip_angle_rad.abs() + t.wheels[1].slip_angle_rad.abs());
    (front, sim.forward_speed() * 3.6, acted, event, most)
}

/// Steering help (issue 33): a keyboard's full lock at 80 km/h ploughs the pure simulation's
/// front tyres far past their peak slip angle and scrubs speed; with steering help at 1 the
/// front wheels are held near the peak (the lock at the limit), the car keeps more speed, the
/// help says it acted (telemetry and an event), and with it off nothing is added.
#[test]
fn steering_help_turns_full_lock_at_speed_into_the_lock_at_the_limit() {
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let (slip_off, speed_off, acted_off, event_off, most_off) = full_lock_at_speed(None, dt);
        let (slip_on, speed_on, acted_on, event_on, most_on) = full_lock_at_speed(Some(1.0), dt);
        // The Mustang's front tyres peak near 0.1 rad at their static load. Measured at 1/30 s
        // (1/240 s): off 0.84 (0.86) rad of front slip, 46 (45) km/h left; on 0.057 (0.072)
        // rad, 65 (62) km/h, up to 0.83 (0.94) rad of steering added (the lock taken off and
        // the slide it started counter-steered).
        assert!(slip_off > 0.3, "dt {dt}: off, front slip {slip_off} rad");
        assert!(slip_on < 0.15, "dt {dt}: on, front slip {slip_on} rad");
        assert!(
            speed_on > speed_off + 2.0,
            "dt {dt}: {speed_on} km/h on, {speed_off} off"
        );
        assert!(acted_on && event_on && most_on > 0.2, "dt {dt}: {most_on}");
        assert!(!acted_off && !event_off && most_off == 0.0);
    }
}

/// Steering help leaves a parking turn alone: full lock at 2 m/s is the driver's, bit for bit.
#[test]
fn steering_help_leaves_a_slow_turn_alone() {
    let spec = common::car("mustang-gt-2015");
    let run = |dial: Option<f32>| {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        sim.set_forward_speed(2.0);
        let input = DriverInput {
            steer: 1.0,
            arcade: dial,
            ..Default::default()
        };
        let mut most = 0.0f32;
        for _ in 0..120 {
            most = most.max(
                sim.step(&input, 1.0 / 60.0)
                    .telemetry
                    .arcade
                    .steer_rad
                    .abs(),
            );
        }
        (sim.state_hash(), most)
    };
    let (off, _) = run(None);
    let (on, added) = run(Some(1.0));
    assert_eq!(added, 0.0);
    assert_eq!(on, off);
}
