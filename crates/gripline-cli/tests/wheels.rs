//! Spinning wheels, through the road tests that exercise them: a burnout, a handbrake turn,
//! braking in a turn with and without ABS, an open against a locked differential on split μ,
//! and a launch with and without traction control. Each states the physics it checks.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use gripline_cli::scenarios::{run, Outcome, Scenario};

fn outcome(car: &str, scenario: Scenario, dt: f32) -> Outcome {
    let spec = gripline::load_car_file(format!("{}/../../cars/{car}", env!("CARGO_MANIFEST_DIR")))
        .unwrap();
    let o = run(scenario, &spec, dt, &mut |_| {});
    println!(
        "{car} {} at 1/{:.0} s: {:?}",
        scenario.name(),
        1.0 / dt,
        o.metrics
    );
    o
}

fn m(o: &Outcome, name: &str) -> f64 {
    o.metric(name).unwrap_or(f64::NAN)
}

const CARS: [&str; 2] = ["mustang-gt-2015.toml", "boxster-s-2004.toml"];
const STEPS: [f32; 3] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0];

#[test]
fn a_burnout_spins_the_rear_wheels_past_10_m_s_while_the_car_moves_under_1_m() {
    // Front brakes held (line lock), full throttle: the Mustang's engine turns its rear tyres
    // against their sliding grip while the locked fronts hold the car by static friction.
    for dt in STEPS {
        let o = outcome("mustang-gt-2015.toml", Scenario::Burnout, dt);
        assert!(m(&o, "wheel_surface_speed_m_s") > 10.0, "{:?}", o.metrics);
        assert!(m(&o, "car_travel_m") < 1.0, "{:?}", o.metrics);
    }
}

/// The burnout of a front-wheel-drive car (issue 34): the line lock holds its rear brakes, so
/// its front tyres spin while the car stays put. (It held the front brakes, the driven wheels'
/// own, and nothing spun.)
#[test]
fn a_front_wheel_drive_burnout_spins_the_front_wheels_on_the_rear_brakes() {
    let mut s = gripline::load_car_file(format!(
        "{}/../../cars/mustang-gt-2015.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .spec()
    .clone();
    s.drivetrain.layout = gripline::Layout::Fwd;
    let spec = s.validate().unwrap();
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let o = run(Scenario::Burnout, &spec, dt, &mut |_| {});
        assert!(m(&o, "wheel_surface_speed_m_s") > 10.0, "{:?}", o.metrics);
        assert!(m(&o, "car_travel_m") < 1.0, "{:?}", o.metrics);
    }
}

#[test]
fn a_handbrake_turn_at_60_kmh_swings_the_rear_out_past_90_degrees_in_2_s() {
    // Locked, the rear tyres slide along their travel and keep almost no side grip: the car
    // yaws past 90° within 2 s with its body well sideways to its path.
    for car in CARS {
        for dt in STEPS {
            let o = outcome(car, Scenario::HandbrakeTurn, dt);
            assert!(m(&o, "yaw_change_deg") >= 90.0, "{car}: {:?}", o.metrics);
            assert!(m(&o, "peak_body_slip_deg") > 30.0, "{car}: {:?}", o.metrics);
            // Still rolling when it has turned 90° (the sliding rears scrub speed, they do not
            // stop the car first). The Mustang gets there at 19–20 km/h: rolled onto its
            // outer rear wheel (5 kN), its 1500 N·m of handbrake per wheel cannot lock that
            // wheel (μ·W·r ≈ 2200 N·m), which then brakes instead of sliding.
            assert!(
                m(&o, "speed_at_90_deg_kmh") > 15.0,
                "{car}: {:?}",
                o.metrics
            );
        }
    }
}

#[test]
fn braking_in_a_turn_abs_keeps_the_car_near_the_circle_and_locked_fronts_run_wide() {
    // Full braking from 100 km/h on a 60 m radius. The circle asks 27.8²/60 = 12.9 m/s²
    // (1.31 g) of lateral grip at the start, more than these cars' tyres have (about 1.0 g on a
    // skidpad), so even a perfect driver drifts wide until the speed drops; with ABS the
    // steered fronts keep turning (the Mustang stays within about 2.5 m, the tail-heavy
    // Boxster within 7.5 m), locked they slide straight on (15 m).
    for car in CARS {
        let o = outcome(car, Scenario::AbsBrakeInTurn, 1.0 / 60.0);
        let (with, without) = (m(&o, "deviation_m_abs"), m(&o, "deviation_m_no_abs"));
        assert!(
            without > 10.0 && with < 0.5 * without,
            "{car}: {:?}",
            o.metrics
        );
    }
}

#[test]
fn on_split_mu_an_open_differential_is_at_least_3_times_slower_to_50_than_a_locked_one() {
    // Left wheels on ice (μ 0.1): the open differential gives the asphalt wheel no more torque
    // than the ice wheel can take; the locked one drives on the asphalt wheel.
    for car in [
        "mustang-gt-2015.toml",
        "boxster-s-2004.toml",
        "boxster-s-palmer.toml",
    ] {
        let o = outcome(car, Scenario::SplitMu, 1.0 / 60.0);
        let (open, locked) = (
            m(&o, "zero_to_50_kmh_s_open"),
            m(&o, "zero_to_50_kmh_s_locked"),
        );
        assert!(
            locked.is_finite() && locked < 20.0,
            "{car}: {:?}",
            o.metrics
        );
        // An open diff that never reaches 50 km/h in the 60 s counts as slower still.
        assert!(
            open.is_nan() || open >= 3.0 * locked,
            "{car}: {:?}",
            o.metrics
        );
        // And the driver keeps it near its line (no spin-out).
        assert!(m(&o, "max_off_line_m") < 3.0, "{car}: {:?}", o.metrics);
    }
}

#[test]
fn traction_control_holds_the_launch_near_the_tyres_peak_slip() {
    // Full throttle from rest: without TCS the Mustang's rear tyres spin far past their peak
    // (slip ratio ≫ 1); with it the brakes and the throttle cut hold them near the peak
    // (≈ 0.14) and the car reaches 100 km/h sooner.
    for dt in STEPS {
        let o = outcome("mustang-gt-2015.toml", Scenario::Launch, dt);
        assert!(m(&o, "peak_slip_ratio_tcs_off") > 1.0, "{:?}", o.metrics);
        assert!(m(&o, "peak_slip_ratio_tcs_on") < 0.3, "{:?}", o.metrics);
        assert!(
            m(&o, "zero_to_100_kmh_s") < m(&o, "zero_to_100_kmh_s_tcs_off"),
            "{:?}",
            o.metrics
        );
    }
}

/// The launch scenario reports the engine's speed while the clutch slips and the launch speed
/// it is meant to hold: the Mustang's file gives 4250 rpm; today the clutch holds it near
/// 2600 rpm, above idle and well below the launch speed (issue 34's item 3: the automatic
/// clutch's capacity meets the engine's torque about 60 % of the way from idle).
#[test]
fn the_launch_reports_the_engine_speed_while_the_clutch_slips() {
    let o = outcome("mustang-gt-2015.toml", Scenario::Launch, 1.0 / 60.0);
    assert_eq!(m(&o, "launch_rpm"), 4250.0);
    for key in ["slip_phase_rpm", "slip_phase_rpm_tcs_off"] {
        let rpm = m(&o, key);
        assert!((1500.0..4250.0).contains(&rpm), "{key} {rpm}");
    }
}

#[test]
fn the_automatic_does_not_hunt_between_gears_on_the_skidpad() {
    // The rule: at most one shift per second, shift points that rise with the throttle at once
    // and fall over 0.5 s, and a downshift only below 90 % of the upshift point. On the skidpad
    // the speed controller's throttle swings; the box must not answer each swing with a shift
    // (it shifted 2→3→2 within 0.3 s before).
    for car in CARS {
        for dt in STEPS {
            let o = outcome(car, Scenario::Skidpad, dt);
            let mut changes: Vec<(f32, i32, i32, f32)> = Vec::new();
            for w in o.samples.windows(2) {
                if w[1].gear != w[0].gear {
                    changes.push((w[1].t, w[0].gear, w[1].gear, w[1].speed_kmh));
                }
            }
            for c in changes.windows(2) {
                assert!(
                    c[1].0 - c[0].0 >= 0.99,
                    "{car} at 1/{:.0} s: shifts {:?} and {:?} less than a second apart",
                    1.0 / dt,
                    c[0],
                    c[1]
                );
            }
            // Hunting is a shift and its reverse at about the same speed. (At the end of the
            // pad, past the limit, the car slides wide and slows by 10 km/h, then gathers speed
            // again: the box follows that with a downshift and an upshift, which is right.)
            for c in changes.windows(2) {
                let back = c[0].1 == c[1].2 && c[0].2 == c[1].1;
                let same_speed = (c[1].3 - c[0].3).abs() < 5.0;
                assert!(
                    !(back && same_speed && c[1].0 - c[0].0 < 2.0),
                    "{car}: hunted {:?} then {:?}",
                    c[0],
                    c[1]
                );
            }
        }
    }
}
