//! A full-throttle launch with traction control is smooth: the launch clutch locks once and the
//! rear tyres' drive force holds steady until the first upshift, at every time step.
//!
//! Two defects made the Mustang's launch judder: traction control's throttle was a relay (cut
//! 3/s while its brakes held a wheel, restored 3/s while not), which the slipping clutch passed
//! on as a ±8 % swing of the drive every 0.27 s; and when the clutch locked, the tyre solve,
//! stopped at its iteration cap with the clutch row solved last, read an unconverged clutch
//! impulse as held, so the clutch locked and slipped in alternate steps with the drive force
//! falling to half.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::mustang_on_flat;
use gripline::DriverInput;
use gripline_rapier::CarOptions;

#[test]
fn a_full_throttle_launch_with_traction_control_locks_its_clutch_once_and_pulls_steadily() {
    for dt in [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0] {
        let (mut w, id) = mustang_on_flat(CarOptions::default());
        w.settle(1.0, dt);
        let full = DriverInput {
            throttle: 1.0,
            ..Default::default()
        };
        w.set_input(id, full);
        let (mut locks, mut slipping, mut t, mut tcs) = (0, true, 0.0f32, 0);
        let mut forces = Vec::new();
        loop {
            w.step(dt);
            t += dt;
            let tel = w.car(id).telemetry();
            if tel.shifting || tel.gear != gripline::Gear::Forward(1) || t > 4.0 {
                break;
            }
            if slipping && !tel.clutch_slipping {
                locks += 1;
            }
            slipping = tel.clutch_slipping;
            tcs += tel.tcs_active as u32;
            if t >= 0.4 {
                forces
                    .push(tel.wheels[2].longitudinal_force_n + tel.wheels[3].longitudinal_force_n);
            }
        }
        assert!(
            tcs as f32 * dt > 1.0,
            "traction control acted for {:.2} s",
            tcs as f32 * dt
        );
        let (lo, hi) = forces
            .iter()
            .fold((f32::MAX, 0.0f32), |(a, b), &f| (a.min(f), b.max(f)));
        let mean = forces.iter().sum::<f32>() / forces.len() as f32;
        // Swings of the drive force: turns of direction by more than 2 % of its mean.
        let (mut swings, mut dir, mut anchor) = (0, 0i32, forces[0]);
        for &f in &forces {
            let d = f - anchor;
            if d.abs() > 0.02 * mean {
                let now = d.signum() as i32;
                if dir != 0 && now != dir {
                    swings += 1;
                }
                dir = now;
                anchor = f;
            } else if (dir > 0 && f > anchor) || (dir < 0 && f < anchor) {
                anchor = f;
            }
        }
        println!(
            "dt 1/{:.0}: traction control on for {:.2} s, clutch locked {locks}×, rear drive force {lo:.0}..{hi:.0} N (mean {mean:.0}) from 0.4 s to the first shift at {t:.2} s, {swings} swings",
            1.0 / dt,
            tcs as f32 * dt
        );
        assert_eq!(locks, 1, "the launch clutch locked {locks} times");
        assert!(lo > 0.85 * hi, "drive force {lo:.0}..{hi:.0} N");
        assert!(swings <= 2, "{swings} swings of the drive force");
    }
}
