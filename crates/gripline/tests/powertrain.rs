//! The engine, gearbox and drivetrain against physics computed by hand (paper §4.1–4.2): shifts, engine speed in gear, idle and launch, layouts, reverse, the limiter.
//! Run on analytic ground without a physics engine.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{car, full_throttle, settle};
use glam::Vec3;
use gripline::engine::{engine_speed_from_road, rpm};
use gripline::forces::rolling_resistance_coefficient;
use gripline::sandbox::{Plane, Sandbox};
use gripline::spec::Layout;
use gripline::{CarSpec, Corner, DriverInput, Gear, Selector, ValidCarSpec};

/// Drive force minus resistance at speed v in a gear, from the car's own curve (for the top-speed solve).
fn net_force(spec: &ValidCarSpec, gear: usize, v: f32) -> f32 {
    let ratio = spec.gear_ratios()[gear] * spec.final_drive();
    let r = spec.wheel_radius(Corner::RearLeft);
    let w = engine_speed_from_road(v, ratio, 1.0, r);
    let drive = spec.engine_torque(w) * ratio * (1.0 - spec.drivetrain_loss()) / r;
    let loads = spec.static_wheel_loads();
    let rr: f32 = Corner::ALL
        .iter()
        .map(|&c| loads[c.index()] * rolling_resistance_coefficient(spec.tyre_pressure(c), v))
        .sum();
    drive - rr - spec.drag_constant() * v * v
}

#[test]
fn full_throttle_boxster_shifts_up_one_by_one_and_reaches_the_drag_limit() {
    let spec = car("boxster-s-2004");
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    settle(&mut sim, 2.0, 1.0 / 120.0);
    let dt = 1.0 / 120.0;
    let mut gear = 0;
    let mut prev_speed = 0.0f32;
    let mut prev_engine = 0.0;
    let mut shift_start_speed = None;
    for _ in 0..(150.0 / dt) as usize {
        sim.step(&full_throttle(), dt);
        let t = sim.telemetry();
        let g = t.gear.number();
        if g != gear {
            assert_eq!(g, gear + 1, "gears go up one at a time");
            if gear >= 1 {
                // The shift began at the set rpm: the engine was at the upshift speed.
                assert!(
                    (prev_engine - spec.upshift_speed()).abs() < 0.02 * spec.upshift_speed(),
                    "shift {gear}->{g} at {} rpm, set {} rpm",
                    rpm(prev_engine),
                    rpm(spec.upshift_speed())
                );
            }
            gear = g;
        }
        if t.shifting {
            // Clutch open: only drag and rolling resistance act, so the car may lose at most
            // (k·v² + 0.02·m·g)/m·dt per step.
            let v = prev_speed;
            let crr = rolling_resistance_coefficient(2.0e5, v).max(rolling_resistance_coefficient(
                spec.tyre_pressure(Corner::FrontLeft),
                v,
            ));
            let max_loss =
                (spec.drag_constant() * v * v + crr * spec.mass() * 9.81) / spec.mass() * dt;
            assert!(
                t.speed_m_s >= prev_speed - max_loss * 1.05,
                "gear {g}: {prev_speed} -> {} m/s while shifting, at most {max_loss} lost",
                t.speed_m_s
            );
            shift_start_speed.get_or_insert(prev_speed);
        } else {
            // At the drag limit the speed is flat; the spinning wheels' slip and the engine
            // settle there within a centimetre per second.
            assert!(
                t.speed_m_s >= prev_speed - 1e-2,
                "speed fell in gear {g}: {prev_speed} -> {}",
                t.speed_m_s
            );
            shift_start_speed = None;
            prev_engine = t.engine_speed_rad_s;
        }
        prev_speed = t.speed_m_s;
    }
    assert_eq!(gear, spec.gear_ratios().len() as i32, "ends in top gear");
    // Solve drive force = rolling resistance + drag in top gear by bisection.
    let top = spec.gear_ratios().len() - 1;
    let (mut lo, mut hi) = (30.0f32, 120.0f32);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if net_force(&spec, top, mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v_eq = 0.5 * (lo + hi);
    // The library's own balance (used by `gripline check`) agrees with this hand solve.
    for v in [20.0f32, 50.0, v_eq] {
        let lib = spec.net_drive_force(top, v).unwrap();
        assert!(
            (lib - net_force(&spec, top, v)).abs() < 1.0,
            "{lib} vs {}",
            net_force(&spec, top, v)
        );
    }
    assert!(
        spec.net_drive_force(0, 100.0).is_none(),
        "first gear at 360 km/h is past the redline"
    );
    let v = sim.telemetry().speed_m_s;
    assert!(
        (v - v_eq).abs() < 0.02 * v_eq,
        "top speed {} km/h vs equilibrium {} km/h",
        v * 3.6,
        v_eq * 3.6
    );
}

#[test]
fn engine_speed_in_gear_follows_eq_4_1_1() {
    let spec = car("boxster-s-2004");
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    for _ in 0..(3.0 * 120.0) as usize {
        sim.step(&full_throttle(), 1.0 / 120.0);
    }
    while sim.telemetry().shifting || sim.telemetry().clutch_slipping {
        sim.step(&full_throttle(), 1.0 / 120.0);
    }
    // A moment in the gear, so the drive torque is on the wheels.
    for _ in 0..12 {
        sim.step(&full_throttle(), 1.0 / 120.0);
    }
    let t = *sim.telemetry();
    assert!(!t.shifting && !t.clutch_slipping);
    let Gear::Forward(k) = t.gear else {
        panic!("not in a forward gear")
    };
    // With the clutch locked the engine turns with the driven (rear) wheels: ω_e = ω·g_k·G_0.
    let ratio = spec.gear_ratios()[k as usize - 1] * spec.final_drive();
    let spin = 0.5 * (t.wheels[2].spin_rad_s + t.wheels[3].spin_rad_s);
    assert!(
        (t.engine_speed_rad_s - spin * ratio).abs() < 1e-3 * t.engine_speed_rad_s,
        "{} rpm vs the wheels' {} rpm",
        rpm(t.engine_speed_rad_s),
        rpm(spin * ratio)
    );
    // And with the road speed as eq. 4.1.1 says, times 1 + the driving slip ratio.
    let v = sim.forward_speed();
    let kappa = 0.5 * (t.wheels[2].slip_ratio + t.wheels[3].slip_ratio);
    assert!(kappa > 0.0 && kappa < 0.2, "driving slip {kappa}");
    let expect = engine_speed_from_road(
        v,
        spec.gear_ratios()[k as usize - 1],
        spec.final_drive(),
        spec.wheel_radius(Corner::RearLeft),
    ) * (1.0 + kappa);
    assert!(
        (t.engine_speed_rad_s - expect).abs() < 0.005 * expect,
        "{} vs {}",
        rpm(t.engine_speed_rad_s),
        rpm(expect)
    );
}

#[test]
fn at_standstill_the_engine_idles_or_holds_launch_speed() {
    let spec = car("boxster-s-2004");
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    let hold = DriverInput {
        brake: 1.0,
        ..Default::default()
    };
    sim.step(&hold, 1.0 / 60.0);
    assert!((sim.telemetry().engine_speed_rad_s - spec.idle()).abs() < 1.0);
    // Full throttle against the brake: the automatic clutch slips, and the engine settles where
    // the clutch passes exactly its torque: C·s(ω) = T(ω), s rising smoothly from idle (0) to
    // the launch speed (1, peak torque at 4600 rpm).
    let both = DriverInput {
        throttle: 1.0,
        brake: 1.0,
        ..Default::default()
    };
    for _ in 0..120 {
        sim.step(&both, 1.0 / 60.0);
    }
    let t = sim.telemetry();
    assert!(t.clutch_slipping);
    let (idle, launch) = (spec.idle(), gripline::engine::from_rpm(4600.0));
    let clutch = |w: f32| {
        let x = ((w - idle) / (launch - idle)).clamp(0.0, 1.0);
        spec.clutch_torque() * x * x * (3.0 - 2.0 * x)
    };
    let (mut lo, mut hi) = (idle, launch);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if clutch(mid) < spec.engine_torque(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(
        (t.engine_speed_rad_s - lo).abs() < 0.01 * lo,
        "{} rpm, balance at {} rpm",
        rpm(t.engine_speed_rad_s),
        rpm(lo)
    );
    assert!(
        sim.forward_speed().abs() < 1e-3,
        "the brakes hold the launch torque"
    );
}

#[test]
fn every_layout_drives_its_own_wheels() {
    for layout in [Layout::Rwd, Layout::Fwd, Layout::Awd] {
        let mut spec = CarSpec::default();
        spec.drivetrain.layout = layout;
        let spec = spec.validate().unwrap();
        let mut sim = Sandbox::new(spec, Plane::default());
        for _ in 0..60 {
            sim.step(&full_throttle(), 1.0 / 60.0);
        }
        let t = sim.telemetry();
        let front = t.wheels[0].longitudinal_force_n;
        let rear = t.wheels[2].longitudinal_force_n;
        match layout {
            Layout::Rwd => assert!(rear > 1000.0 && front < 100.0, "{front} {rear}"),
            Layout::Fwd => assert!(front > 1000.0 && rear < 100.0, "{front} {rear}"),
            Layout::Awd => assert!(front > 500.0 && rear > 500.0, "{front} {rear}"),
        }
        assert!(sim.forward_speed() > 3.0);
    }
}

#[test]
fn reverse_drives_backwards() {
    let spec = car("mustang-gt-2015");
    let mut sim = Sandbox::new(spec, Plane::default());
    let input = DriverInput {
        throttle: 0.5,
        selector: Selector::Reverse,
        ..Default::default()
    };
    for _ in 0..120 {
        sim.step(&input, 1.0 / 60.0);
    }
    assert_eq!(sim.telemetry().gear, Gear::Reverse);
    assert!(sim.forward_speed() < -2.0, "{}", sim.forward_speed());
}

#[test]
fn part_throttle_moves_every_car_off_from_rest() {
    // Regression: at rest under part throttle the car stayed anchored while its automatic clutch,
    // still near idle, passed less than rolling resistance; its wheels crept, traction control
    // read that as wheelspin and cut the throttle, and the Mustang never moved off at 50 %.
    for name in ["mustang-gt-2015", "boxster-s-2004", "boxster-s-palmer"] {
        for throttle in [0.2, 0.5] {
            for tcs in [true, false] {
                let spec = car(name);
                let mut sim = Sandbox::new(spec, Plane::default());
                let input = DriverInput {
                    throttle,
                    assists: gripline::Assists {
                        tcs,
                        ..Default::default()
                    },
                    ..Default::default()
                };
                for _ in 0..(3.0 * 60.0) as usize {
                    sim.step(&input, 1.0 / 60.0);
                }
                assert!(
                    sim.forward_speed() > 2.0,
                    "{name} at {throttle} throttle, tcs {tcs}: {} m/s after 3 s",
                    sim.forward_speed()
                );
            }
        }
    }
}

#[test]
fn a_gear_against_the_motion_waits_in_neutral_until_the_car_is_slow() {
    // Rolling backwards at 4 m/s with Drive selected and the throttle half down: the box stays in
    // neutral (the throttle must not drive the car further backwards) until braking brings it
    // under 1 m/s, then first gear engages and drives it forward. And the same the other way:
    // Reverse selected while rolling forward at 6 m/s.
    let cases = [
        (-4.0f32, Selector::Drive, Gear::Forward(1)),
        (-4.0, Selector::Manual(2), Gear::Forward(2)),
        (6.0, Selector::Reverse, Gear::Reverse),
    ];
    for (v0, selector, engaged) in cases {
        let spec = car("mustang-gt-2015");
        let mut sim = Sandbox::new(spec, Plane::default());
        // First driven the other way in its own gear at half throttle, up to |v0|.
        let before = if v0 < 0.0 {
            Selector::Reverse
        } else {
            Selector::Drive
        };
        for _ in 0..(20.0 * 60.0) as usize {
            if sim.forward_speed() * v0.signum() >= v0.abs() {
                break;
            }
            sim.step(
                &DriverInput {
                    throttle: 0.5,
                    selector: before,
                    ..Default::default()
                },
                1.0 / 60.0,
            );
        }
        assert!(
            sim.forward_speed() * v0.signum() >= v0.abs(),
            "{before:?} reached only {} m/s: {:?}",
            sim.forward_speed(),
            sim.telemetry()
        );
        let mut engaged_at = None;
        for k in 0..(8.0 * 60.0) as usize {
            let v = sim.forward_speed();
            // The driver brakes until the box engages, then only drives.
            let brake = if engaged_at.is_none() { 0.3 } else { 0.0 };
            sim.step(
                &DriverInput {
                    throttle: 0.5,
                    brake,
                    selector,
                    ..Default::default()
                },
                1.0 / 60.0,
            );
            let gear = sim.telemetry().gear;
            if engaged_at.is_none() {
                if v.abs() >= gripline::drivetrain::ENGAGE_SPEED + 0.1 {
                    assert_eq!(
                        gear,
                        Gear::Neutral,
                        "{selector:?} at {v} m/s: engaged {gear:?} against the motion"
                    );
                }
                // Never driven further the wrong way.
                assert!(
                    sim.forward_speed().abs() <= v.abs() + 1e-3,
                    "{selector:?}: sped up the wrong way, {v} → {}",
                    sim.forward_speed()
                );
                if gear == engaged {
                    engaged_at = Some(k);
                    assert!(v.abs() < gripline::drivetrain::ENGAGE_SPEED + 0.1, "{v}");
                }
            }
        }
        assert!(engaged_at.is_some(), "{selector:?} never engaged");
        // And then it drives the chosen way.
        let v = sim.forward_speed();
        assert!(
            v * v0 < 0.0 && v.abs() > 2.0,
            "{selector:?}: ends at {v} m/s from {v0}"
        );
    }
}

#[test]
fn the_rev_limiter_cuts_torque_but_does_not_clamp_speed() {
    let spec = car("boxster-s-2004");
    // Downhill in first: gravity pushes the engine past the redline; the limiter cuts torque.
    let ground = Plane::incline(0.3, Vec3::Z);
    let mut sim = Sandbox::new(spec.clone(), ground);
    let input = DriverInput {
        throttle: 1.0,
        selector: Selector::Manual(1),
        ..Default::default()
    };
    let mut over = false;
    for _ in 0..(20.0 * 60.0) as usize {
        sim.step(&input, 1.0 / 60.0);
        let t = sim.telemetry();
        if t.engine_speed_rad_s > spec.redline() * 1.01 {
            over = true;
            assert!(t.limiter);
            assert!(t.engine_torque_nm <= 0.0);
        }
    }
    assert!(over, "gravity took the engine past the redline");
}

#[test]
fn in_neutral_the_engine_free_revs_at_its_torque_over_its_inertia() {
    // dω/dt = T(ω)/I_e at full throttle with the clutch open (no load, no friction at full
    // throttle): one 1/1000 s step from idle gains T(idle)·dt/I_e; twice the inertia, half.
    for inertia in [0.2f32, 0.4] {
        let mut s = CarSpec::default();
        s.engine.inertia_kg_m2 = Some(inertia);
        let spec = s.validate().unwrap();
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        let neutral = DriverInput {
            selector: Selector::Neutral,
            ..Default::default()
        };
        sim.step(&neutral, 1.0 / 60.0);
        let w0 = sim.telemetry().engine_speed_rad_s;
        assert!((w0 - spec.idle()).abs() < 1e-3, "idles in neutral");
        let dt = 1.0e-3;
        sim.step(
            &DriverInput {
                throttle: 1.0,
                ..neutral
            },
            dt,
        );
        let gained = sim.telemetry().engine_speed_rad_s - w0;
        let expect = spec.engine_torque(w0) / inertia * dt;
        assert!(
            (gained - expect).abs() < 0.01 * expect,
            "I = {inertia}: +{gained} rad/s vs T/I·dt = {expect}"
        );
    }
}

#[test]
fn in_the_air_at_full_throttle_the_engine_reaches_the_limiter_and_the_wheels_turn_with_it() {
    use gripline::{ChassisState, Sensed};
    let spec = car("boxster-s-2004");
    let mut state = gripline::CarState::default();
    let mut chassis = ChassisState::default();
    // Held in second (an automatic would shift up as the wheels spin up in the air).
    let input = DriverInput {
        throttle: 1.0,
        selector: Selector::Manual(2),
        ..Default::default()
    };
    let mut limiter = false;
    let dt = 1.0 / 60.0;
    for _ in 0..(3.0 / dt) as usize {
        let sensed = Sensed {
            chassis,
            contacts: [None; 4],
            gravity_world: Vec3::new(0.0, -9.81, 0.0),
        };
        let out = gripline::step(&spec, &mut state, &input, &sensed, dt);
        chassis.linear_velocity_world = out.linear_velocity_world;
        limiter |= out.telemetry.limiter;
    }
    let t = gripline::step(
        &spec,
        &mut state,
        &input,
        &Sensed {
            chassis,
            contacts: [None; 4],
            gravity_world: Vec3::new(0.0, -9.81, 0.0),
        },
        dt,
    )
    .telemetry;
    assert!(limiter, "the engine reached the limiter");
    assert_eq!(t.grounded_wheels, 0);
    let Gear::Forward(k) = t.gear else {
        panic!("in gear: {:?}", t.gear)
    };
    let g = spec.gear_ratios()[k as usize - 1] * spec.final_drive();
    let spin = 0.5 * (t.wheels[2].spin_rad_s + t.wheels[3].spin_rad_s);
    // The driven wheels turn with the engine (clutch locked): ω_wheel = ω_e / (g_k·G_0), near
    // the redline; the undriven ones stay still.
    assert!(
        spin > 0.9 * spec.redline() / g * (1.0 - 0.05),
        "rear wheels at {spin} rad/s, engine {} rpm",
        rpm(t.engine_speed_rad_s)
    );
    assert!(t.wheels[0].spin_rad_s.abs() < 0.1);
}

/// A manual gearbox (`automatic = false`): with the auto-shift assist (on by default) it shifts
/// in Drive at the best point, where the next gear drives harder at full throttle, which for an
/// engine whose torque falls away above 4500 rpm is well before the limiter; with auto-shift
/// off it holds first gear in Drive up to the limiter, and the driver's `Manual(n)` shifts it.
#[test]
fn a_manual_box_is_shifted_at_the_best_point_or_held_by_the_driver() {
    let mut s = CarSpec::default();
    s.transmission.automatic = false;
    // Traction control keeps the launch from spinning the wheels past the shift point (an
    // automatic's box reads the wheels, so wheelspin above walking pace shifts it up early).
    s.assists.tcs = true;
    s.engine.torque_curve = vec![
        [1000.0, 200.0],
        [4000.0, 300.0],
        [4500.0, 300.0],
        [5500.0, 120.0],
        [6500.0, 60.0],
    ];
    s.engine.redline_rpm = Some(6500.0);
    let spec = s.validate().unwrap();
    let best = spec.best_upshift_speed(1).unwrap();
    assert!(
        rpm(best) < rpm(spec.upshift_speed()) - 500.0,
        "best {} rpm",
        rpm(best)
    );
    // The crossover by hand: T(ω)·g₁ = T(ω·g₂/g₁)·g₂ on the curve.
    let (g1, g2) = (spec.gear_ratios()[0], spec.gear_ratios()[1]);
    let t = |w: f32| spec.engine_torque(w);
    assert!((t(best) * g1 - t(best * g2 / g1) * g2).abs() < 0.02 * t(best) * g1);
    let dt = 1.0 / 60.0;
    let run = |assists: gripline::Assists, selector: Selector| {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        let (mut before_shift, mut gears) = (0.0f32, Vec::new());
        for _ in 0..(12.0 / dt) as usize {
            let input = DriverInput {
                throttle: 1.0,
                selector,
                assists,
                ..Default::default()
            };
            let t = *sim.step(&input, dt);
            let tel = t.telemetry;
            if gears.last() != Some(&tel.gear) {
                gears.push(tel.gear);
            }
            if tel.gear == Gear::Forward(1) && !tel.shifting {
                before_shift = before_shift.max(rpm(tel.engine_speed_rad_s));
            }
        }
        (before_shift, gears)
    };
    let (peak, gears) = run(Default::default(), Selector::Drive);
    // Up one by one, never back down at full throttle.
    assert!(
        gears.windows(2).all(|w| w[1].number() == w[0].number() + 1),
        "{gears:?}"
    );
    assert!(gears.contains(&Gear::Forward(3)), "{gears:?}");
    assert!(
        (peak - rpm(best)).abs() < 250.0,
        "first gear up to {peak} rpm, best point {} rpm",
        rpm(best)
    );
    let off = gripline::Assists {
        auto_shift: false,
        ..Default::default()
    };
    let (peak, gears) = run(off, Selector::Drive);
    assert_eq!(gears.last(), Some(&Gear::Forward(1)), "{gears:?}");
    assert!(
        peak > rpm(spec.upshift_speed()) - 100.0,
        "held first to {peak} rpm"
    );
    let (_, gears) = run(off, Selector::Manual(2));
    assert_eq!(gears.last(), Some(&Gear::Forward(2)), "{gears:?}");
}

/// A dual-clutch gearbox hands the drive from one gear to the next without a gap. The Boxster
/// at full throttle from rest, its own gearbox (0.3 s with the clutch open per shift) against
/// the same car with `dual_clutch`: through the 1→2 shift the manual's rear drive force falls
/// to nothing while the dual clutch's never falls below half of what it was just before the
/// shift; the dual clutch gets to 100 km/h sooner, by about the gaps it does not have (each
/// gap costs the manual its full-throttle acceleration for 0.3 s, less the little its slipping
/// clutch takes back), and its gears still go up one at a time.
#[test]
fn a_dual_clutch_box_shifts_without_a_gap_in_the_drive() {
    let manual = car("boxster-s-2004");
    let mut spec: CarSpec = manual.spec().clone();
    spec.transmission.dual_clutch = true;
    let dct = spec.validate().unwrap();
    for dt in [1.0 / 30.0, 1.0 / 120.0] {
        dual_clutch_against_manual(&manual, &dct, dt);
    }
}

fn dual_clutch_against_manual(manual: &ValidCarSpec, dct: &ValidCarSpec, dt: f32) {
    let drive = |spec: &ValidCarSpec| {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        settle(&mut sim, 2.0, dt);
        let (mut t, mut t100, mut gear, mut shifts) = (0.0f32, None, 1, 0);
        let (mut before, mut lowest) = (0.0f32, f32::MAX);
        let mut window = 0.0f32;
        while t < 12.0 {
            sim.step(&full_throttle(), dt);
            t += dt;
            let tel = sim.telemetry();
            let force = tel.wheels[2].longitudinal_force_n + tel.wheels[3].longitudinal_force_n;
            let g = tel.gear.number();
            if tel.shifting || g != gear {
                if window == 0.0 && gear == 1 {
                    window = 0.5;
                }
                if g != gear {
                    assert_eq!(g, gear + 1, "gears go up one at a time");
                    gear = g;
                    if t100.is_none() {
                        shifts += 1;
                    }
                }
            }
            if window > 0.0 {
                lowest = lowest.min(force);
                window -= dt;
                if window <= 0.0 {
                    window = -1.0;
                }
            } else if window == 0.0 {
                before = force;
            }
            if t100.is_none() && sim.forward_speed() >= 100.0 / 3.6 {
                t100 = Some(t);
            }
        }
        (t100.unwrap(), shifts, before, lowest)
    };
    let (t_manual, n_manual, before_m, lowest_m) = drive(manual);
    let (t_dct, n_dct, before_d, lowest_d) = drive(dct);
    println!(
        "dt {dt:.4}: 0-100: manual {t_manual:.3} s ({n_manual} shifts, drive {before_m:.0} N -> {lowest_m:.0} N), dual clutch {t_dct:.3} s ({n_dct} shifts, {before_d:.0} N -> {lowest_d:.0} N)"
    );
    assert!(
        lowest_m < 0.05 * before_m,
        "the manual's gap: {lowest_m} of {before_m} N"
    );
    assert!(
        lowest_d > 0.5 * before_d,
        "the dual clutch's drive: {lowest_d} of {before_d} N"
    );
    // What the dual clutch saves: the gap itself, and the engine's flywheel energy, which its
    // slipping clutch passes on to the car where the manual's engine loses it in the gap,
    // ½·I·(ω₁² − ω₂²) from the upshift speed to the same road speed in second, over the power
    // the wheels get there.
    assert_eq!((n_manual, n_dct), (1, 1), "one shift before 100 km/h");
    let gap = manual.spec().transmission.shift_time_s;
    let (r1, r2) = (manual.gear_ratios()[0], manual.gear_ratios()[1]);
    let w1 = manual
        .best_upshift_speed(1)
        .unwrap_or(manual.upshift_speed());
    let w2 = w1 * r2 / r1;
    let energy = 0.5 * manual.engine_inertia() * (w1 * w1 - w2 * w2);
    let power = (0..=20)
        .map(|i| {
            let w = w2 + (w1 - w2) * i as f32 / 20.0;
            manual.engine_torque(w) * w * (1.0 - manual.drivetrain_loss())
        })
        .fold(0.0f32, f32::max);
    let expected = gap + energy / power;
    let saved = t_manual - t_dct;
    println!(
        "saved {saved:.3} s: the gap {gap} s and the flywheel's {energy:.0} J at {power:.0} W, {expected:.3} s"
    );
    assert!(
        (saved - expected).abs() < 0.15 * expected,
        "saved {saved:.3} s against {expected:.3} s"
    );
}

/// A dual-clutch box also shifts down: the Boxster with one, up to fourth gear at full
/// throttle, then braked to a stop in Drive, changes one gear at a time with its engine running
/// and every value finite, and stops in first.
#[test]
fn a_dual_clutch_box_shifts_down_as_the_car_brakes_to_a_stop() {
    let mut spec: CarSpec = car("boxster-s-2004").spec().clone();
    spec.transmission.dual_clutch = true;
    let spec = spec.validate().unwrap();
    for dt in [1.0 / 30.0, 1.0 / 120.0] {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        settle(&mut sim, 1.0, dt);
        let mut t = 0.0;
        while sim.telemetry().gear.number() < 4 && t < 30.0 {
            sim.step(&full_throttle(), dt);
            t += dt;
        }
        assert_eq!(sim.telemetry().gear.number(), 4, "reached fourth gear");
        let brake = DriverInput {
            brake: 0.6,
            ..Default::default()
        };
        let mut gear = 4;
        for _ in 0..(20.0 / dt) as usize {
            sim.step(&brake, dt);
            let tel = sim.telemetry();
            assert!(tel.engine_speed_rad_s.is_finite() && tel.speed_m_s.is_finite());
            assert!(
                tel.engine_speed_rad_s >= 0.9 * spec.idle(),
                "the engine ran below idle"
            );
            let g = tel.gear.number();
            // One gear at a time (lifting, the shift map may first take one more up).
            assert!((g - gear).abs() <= 1, "from {gear} to {g}");
            gear = g;
        }
        assert!(sim.forward_speed().abs() < 0.05, "stopped");
        assert_eq!(gear, 1, "stopped in first");
    }
}
