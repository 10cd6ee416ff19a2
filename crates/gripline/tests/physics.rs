//! The car model against physics computed by hand, run on analytic ground without a physics engine.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod oracle;
use glam::Vec3;
use gripline::engine::{engine_speed_from_road, rpm};
use gripline::forces::rolling_resistance_coefficient;
use gripline::sandbox::{Plane, Sandbox};
use gripline::spec::Layout;
use gripline::{load_car_file, CarSpec, Corner, DriverInput, Gear, Selector, ValidCarSpec};

fn car(name: &str) -> ValidCarSpec {
    load_car_file(format!(
        "{}/../../cars/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn full_throttle() -> DriverInput {
    DriverInput {
        throttle: 1.0,
        ..Default::default()
    }
}

fn settle<G: gripline::sandbox::Ground>(sim: &mut Sandbox<G>, seconds: f32, dt: f32) {
    let n = (seconds / dt) as usize;
    for _ in 0..n {
        sim.step(&DriverInput::default(), dt);
    }
}

#[test]
fn at_rest_the_springs_carry_the_weight_and_the_car_stays_put() {
    for name in ["boxster-s-2004", "mustang-gt-2015"] {
        let spec = car(name);
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        let start = sim.chassis().position_world;
        settle(&mut sim, 10.0, 1.0 / 60.0);
        let up: f32 = sim
            .output()
            .forces
            .suspension
            .iter()
            .map(|f| f.force_world.y)
            .sum();
        let weight = spec.mass() * 9.81;
        assert!(
            (up - weight).abs() < 0.01 * weight,
            "{name}: springs {up} N vs m·g {weight} N"
        );
        let drift = (sim.chassis().position_world - start).length();
        assert!(drift < 1e-3, "{name}: drifted {drift} m");
        assert!(sim.chassis().linear_velocity_world.length() < 1e-3);
        // The centre of gravity rests at the spec's height: CoG height is above the ground, not the world.
        assert!((sim.chassis().position_world.y - spec.cg_height()).abs() < 2e-3);
    }
}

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

/// Braking distance, and how far the car travelled backwards after its furthest point (m).
fn braking_distance(spec: &ValidCarSpec, dt: f32) -> (f32, f32) {
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    settle(&mut sim, 1.0, dt);
    let v0 = 100.0 / 3.6;
    let fwd = sim.chassis().rotation * Vec3::NEG_Z;
    sim.set_forward_speed(v0);
    let start = sim.chassis().position_world;
    let brake = DriverInput {
        brake: 1.0,
        ..Default::default()
    };
    let mut furthest = 0.0f32;
    let mut back = 0.0f32;
    for _ in 0..(15.0 / dt) as usize {
        sim.step(&brake, dt);
        let d = (sim.chassis().position_world - start).dot(fwd);
        furthest = furthest.max(d);
        back = back.max(furthest - d);
    }
    let v = sim.chassis().linear_velocity_world.dot(fwd);
    assert!(v.abs() < 1e-3, "at rest after the stop: {v} m/s");
    ((sim.chassis().position_world - start).dot(fwd), back)
}

/// Threshold braking at the tyres' peak: every wheel at its peak longitudinal μ at its load
/// under the deceleration a it makes, v²/(2·a) with a = Σ μ_x(W_i)·W_i / m and the loads moved
/// forward by eq. 4.1.8, ΔW = h/L·m·a (solved by fixed-point iteration).
fn ideal_braking_distance(spec: &ValidCarSpec, v0: f32) -> f32 {
    let st = spec.static_wheel_loads();
    let mut a = 9.81f32;
    for _ in 0..50 {
        let dw = spec.cg_height() / spec.wheelbase() * spec.mass() * a;
        let force: f32 = Corner::ALL
            .iter()
            .map(|&c| {
                let w = st[c.index()]
                    + if c.axle() == gripline::Axle::Front {
                        0.5 * dw
                    } else {
                        -0.5 * dw
                    };
                spec.longitudinal_grip_at_load(c, w) * w
            })
            .sum();
        a = force / spec.mass();
    }
    v0 * v0 / (2.0 * a)
}

#[test]
fn braking_from_100_with_abs_stops_within_5_percent_of_threshold_braking_and_never_reverses() {
    for name in ["boxster-s-2004", "mustang-gt-2015"] {
        let spec = car(name);
        assert!(spec.spec().assists.abs, "{name} has ABS");
        let v0 = 100.0f32 / 3.6;
        let ideal = ideal_braking_distance(&spec, v0);
        for dt in [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0] {
            let (d, min_speed) = braking_distance(&spec, dt);
            println!("{name} dt {dt}: {d} m, ideal {ideal} m");
            assert!(
                d >= 0.98 * ideal && d < 1.05 * ideal,
                "{name} dt {dt}: {d} m vs {ideal} m"
            );
            assert!(min_speed > -1e-3, "{name} reversed: {min_speed} m/s");
        }
    }
}

#[test]
fn without_abs_the_wheels_lock_and_the_car_stops_later_on_the_sliding_grip() {
    let mut s = gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap()
    .spec()
    .clone();
    s.assists.abs = false;
    let spec = s.validate().unwrap();
    let v0 = 100.0f32 / 3.6;
    let (d, _) = braking_distance(&spec, 1.0 / 60.0);
    let ideal = ideal_braking_distance(&spec, v0);
    // Locked, the tyres slide at the far end of their curve: a locked slip ratio of −1 gives
    // sin(C·atan(B)) of the peak, B = C_κ/(C·μ); about 0.65 for C = 1.65.
    assert!(
        d > 1.2 * ideal && d < 1.8 * ideal,
        "{d} m vs ideal {ideal} m"
    );
}

#[test]
fn a_left_steer_yaws_left() {
    let spec = car("mustang-gt-2015");
    let mut sim = Sandbox::new(spec, Plane::default());
    sim.set_forward_speed(15.0);
    let left = DriverInput {
        steer: 0.3,
        ..Default::default()
    };
    for _ in 0..120 {
        sim.step(&left, 1.0 / 60.0);
    }
    assert!(
        sim.chassis().angular_velocity_world.y > 0.1,
        "yaw rate {}",
        sim.chassis().angular_velocity_world.y
    );
    let heading = sim.chassis().rotation * Vec3::NEG_Z;
    assert!(heading.x < -0.3, "the car faces left of −Z: {heading:?}");
    assert!(sim.chassis().position_world.x < -1.0);
    assert!(sim.telemetry().wheels[0].steer_rad > 0.0);
}

#[test]
fn steady_cornering_never_exceeds_mu_g() {
    // Bounded on both sides: the path's lateral acceleration never exceeds μ·g (the tyres'
    // peak, less what load transfer and load sensitivity take), and the tyres deliver their
    // grip: at every steer the car corners at more than 0.6·μ·g and at its best above 0.8·μ·g
    // (its skidpad figure is 0.94·μ·g). A tyre model with half the grip, or one that ignored
    // the friction limit, fails one side.
    let spec = car("mustang-gt-2015");
    let mu = spec.max_grip(Corner::FrontLeft);
    let mu_g = mu * gripline::STANDARD_GRAVITY;
    let mut best = 0.0f32;
    for steer in [0.1, 0.3, 1.0] {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        sim.set_forward_speed(20.0);
        let input = DriverInput {
            steer,
            throttle: 0.25,
            selector: Selector::Manual(2),
            ..Default::default()
        };
        let mut peak = 0.0f32;
        for i in 0..(12.0 * 120.0) as usize {
            sim.step(&input, 1.0 / 120.0);
            if i > 6 * 120 {
                // Centripetal acceleration of the path: |v × ω| projected on the ground plane.
                let c = sim.chassis();
                let a = c.linear_velocity_world.cross(c.angular_velocity_world);
                peak = peak.max(Vec3::new(a.x, 0.0, a.z).length());
            }
        }
        assert!(
            peak <= mu_g * 1.01,
            "steer {steer}: {peak} m/s² > μ·g = {mu_g}"
        );
        assert!(
            peak > 0.6 * mu_g,
            "steer {steer}: {peak} m/s², under 0.6·μ·g = {}",
            0.6 * mu_g
        );
        best = best.max(peak);
    }
    assert!(
        best > 0.8 * mu_g,
        "at best {best} m/s², under 0.8·μ·g = {}",
        0.8 * mu_g
    );
}

#[test]
fn a_hard_right_then_left_at_50_does_not_spin_the_car() {
    let spec = CarSpec::default().validate().unwrap();
    let mut sim = Sandbox::new(spec, Plane::default());
    sim.set_forward_speed(50.0 / 3.6);
    let dt = 1.0 / 60.0;
    let mut max_slip = 0.0f32;
    for (steer, secs) in [(-1.0, 1.0), (1.0, 1.0), (0.0, 3.0)] {
        let input = DriverInput {
            steer,
            ..Default::default()
        };
        for _ in 0..(secs / dt) as usize {
            sim.step(&input, dt);
            let c = sim.chassis();
            let local = c.rotation.inverse() * c.linear_velocity_world;
            if local.z.abs() > 1.0 {
                max_slip = max_slip.max((local.x / -local.z).atan().abs());
            }
        }
    }
    assert!(
        max_slip.to_degrees() < 15.0,
        "body slip reached {}°",
        max_slip.to_degrees()
    );
    assert!(
        sim.chassis().angular_velocity_world.y.abs() < 0.05,
        "still yawing"
    );
    assert!(sim.forward_speed() > 5.0, "still driving forward");
}

#[test]
fn everything_at_once_at_standstill_stays_finite() {
    let spec = car("boxster-s-2004");
    let mut sim = Sandbox::new(spec, Plane::default());
    let all = DriverInput {
        throttle: 1.0,
        brake: 1.0,
        steer: 1.0,
        handbrake: 1.0,
        selector: Selector::Drive,
        clutch: 0.5,
        ..Default::default()
    };
    for dt in [1.0 / 30.0, 1.0 / 1000.0] {
        for _ in 0..200 {
            let out = sim.step(&all, dt);
            assert!(
                out.linear_velocity_world.is_finite() && out.angular_velocity_world.is_finite()
            );
            for w in out.telemetry.wheels {
                assert!(
                    w.slip_angle_rad.is_finite()
                        && w.load_n.is_finite()
                        && w.lateral_force_n.is_finite()
                );
            }
            assert!(out.forces.iter().all(|f| f.force_world.is_finite()));
        }
    }
    assert!(sim.chassis().position_world.is_finite());
}

#[test]
fn turning_on_the_spot_keeps_slip_angles_finite() {
    let spec = car("boxster-s-2004");
    let mut sim = Sandbox::new(spec, Plane::default());
    sim.chassis_mut().angular_velocity_world = Vec3::new(0.0, 2.0, 0.0);
    let input = DriverInput {
        steer: 1.0,
        ..Default::default()
    };
    for _ in 0..120 {
        let out = sim.step(&input, 1.0 / 60.0);
        assert!(out
            .telemetry
            .wheels
            .iter()
            .all(|w| w.slip_angle_rad.is_finite()));
    }
    // The tyres stop the spin: static friction at low speed, not a singular slip angle.
    assert!(sim.chassis().angular_velocity_world.y.abs() < 0.05);
}

#[test]
fn parked_on_a_30_percent_grade_it_does_not_creep_by_handbrake_foot_brake_park_or_a_dead_engine_in_gear(
) {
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
            "Park",
            DriverInput {
                selector: Selector::Park,
                ..Default::default()
            },
        ),
        (
            "first gear, engine off",
            DriverInput {
                selector: Selector::Manual(1),
                engine_off: true,
                ..Default::default()
            },
        ),
    ];
    for name in ["boxster-s-2004", "mustang-gt-2015"] {
        for (what, park) in holds {
            for dt in [
                1.0 / 30.0,
                1.0 / 60.0,
                1.0 / 120.0,
                1.0 / 240.0,
                1.0 / 1000.0,
            ] {
                for (yaw, facing) in [(0.0, "uphill"), (std::f32::consts::PI, "downhill")] {
                    let ground = Plane::incline(0.3, Vec3::NEG_Z);
                    let mut sim = Sandbox::new(car(name), ground);
                    sim.place(Vec3::ZERO, yaw);
                    for _ in 0..(1.0 / dt) as usize {
                        sim.step(&park, dt);
                    }
                    let start = sim.chassis().position_world;
                    for _ in 0..(60.0 / dt) as usize {
                        sim.step(&park, dt);
                    }
                    let creep = (sim.chassis().position_world - start).length();
                    println!("{name}, {what}, facing {facing}, dt {dt}: crept {creep:.2e} m");
                    assert!(
                        creep < 0.01,
                        "{name}, {what}, facing {facing}, dt {dt}: crept {creep} m in 60 s"
                    );
                }
            }
        }
    }
}

#[test]
fn a_braked_car_on_an_icy_slope_slides_its_locked_wheels_hold_no_more_than_mu_w() {
    // μ 0.1 on a 30 % grade (16.7°): tan θ = 0.3 > μ, so no brake can hold it. It slides
    // downhill with its wheels locked, at g·(sin θ − μ_eff·cos θ) or less.
    let mut ground = Plane::incline(0.3, Vec3::NEG_Z);
    ground.friction = 0.1;
    let mut sim = Sandbox::new(car("mustang-gt-2015"), ground);
    let park = DriverInput {
        brake: 1.0,
        handbrake: 1.0,
        ..Default::default()
    };
    let dt = 1.0 / 60.0;
    for _ in 0..(3.0 / dt) as usize {
        sim.step(&park, dt);
    }
    let v = sim.chassis().linear_velocity_world;
    println!("on ice after 3 s: {:.2} m/s", v.length());
    let theta = 0.3f32.atan();
    // Downhill is +Z here (the plane rises toward −Z).
    assert!(v.z > 0.5, "slides downhill: {v:?}");
    let bound = 9.81 * theta.sin() * 3.0;
    assert!(
        v.length() < bound,
        "{v:?} faster than free sliding ({bound} m/s)"
    );
    // The handbrake's rear wheels are locked (ABS keeps the fronts turning).
    let w = sim.telemetry().wheels;
    assert!(
        w[2].spin_rad_s.abs() < 0.1 && w[3].spin_rad_s.abs() < 0.1,
        "rear wheels locked"
    );
}

#[test]
fn braking_moves_load_to_the_front_as_eq_4_1_8_says() {
    //! Measured from outside the step: the deceleration from the chassis's speed over the last
    //! 0.25 s, the transfer from the tyres' loads against their static loads (eq. 4.1.7), and
    //! eq. 4.1.8 between them. (The step's own `longitudinal_transfer_n` is h/L·M·a of its own
    //! acceleration, so checking it against its own telemetry would check nothing.)
    let spec = car("mustang-gt-2015");
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    let dt = 1.0 / 120.0;
    settle(&mut sim, 1.0, dt);
    sim.set_forward_speed(30.0);
    let brake = DriverInput {
        brake: 0.5,
        ..Default::default()
    };
    let forward = |sim: &Sandbox<Plane>| -sim.chassis().linear_velocity_world.z;
    let (mut front, mut rear, mut samples) = (0.0, 0.0, 0.0);
    let mut v0 = 0.0;
    for k in 0..150 {
        if k == 120 {
            v0 = forward(&sim);
        }
        sim.step(&brake, dt);
        if k >= 120 {
            let w = sim.telemetry().wheels;
            front += w[0].load_n + w[1].load_n;
            rear += w[2].load_n + w[3].load_n;
            samples += 1.0;
        }
    }
    let a_fwd = (forward(&sim) - v0) / (30.0 * dt);
    assert!(a_fwd < -3.0, "decelerating: {a_fwd}");
    let (front, rear) = (front / samples, rear / samples);
    let stat = spec.static_wheel_loads();
    // eq. 4.1.8: ΔW = h/L·M·a moves from the rear axle to the front (a < 0 braking).
    let dw = spec.cg_height() / spec.wheelbase() * spec.mass() * a_fwd;
    let gained = front - (stat[0] + stat[1]);
    let lost = (stat[2] + stat[3]) - rear;
    println!(
        "a {a_fwd:.3} m/s², ΔW {:.0} N, front +{gained:.0} N, rear −{lost:.0} N",
        -dw
    );
    assert!(
        (gained + dw).abs() < 0.05 * dw.abs() && (lost + dw).abs() < 0.05 * dw.abs(),
        "front gained {gained} N, rear lost {lost} N; eq. 4.1.8 gives {} N",
        -dw
    );
    // The loads still carry the weight (no transfer is made out of nothing).
    let weight = spec.mass() * 9.81;
    assert!((front + rear - weight).abs() < 0.01 * weight);
    // The nose dives: the front springs compress more than the rear.
    let t = sim.telemetry();
    assert!(t.wheels[0].compression_m > t.wheels[2].compression_m);
}

#[test]
fn the_yaw_torque_of_the_tyre_forces_is_eq_3_1_5() {
    use gripline::{ChassisState, Sensed, WheelContact};
    // A level car at 20 m/s sliding 1 m/s to the right, yawing 0.1 rad/s left, steering left, on
    // flat ground with every suspension at rest: one step by hand-built contacts.
    let spec = car("mustang-gt-2015");
    let chassis = ChassisState {
        position_world: Vec3::new(0.0, spec.cg_height(), 0.0),
        linear_velocity_world: Vec3::new(1.0, 0.0, -20.0),
        angular_velocity_world: Vec3::new(0.0, 0.1, 0.0),
        ..Default::default()
    };
    let mut contacts = [None; 4];
    for c in Corner::ALL {
        let hp = chassis.position_world + spec.hardpoint(c);
        let d = spec.rest_length(c) + spec.wheel_radius(c);
        contacts[c.index()] = Some(WheelContact::new(hp - Vec3::Y * d, Vec3::Y, d));
    }
    let sensed = Sensed {
        chassis,
        contacts,
        gravity_world: Vec3::new(0.0, -9.81, 0.0),
    };
    // Stability control off: it would brake the inner rear wheel against this yaw.
    let input = DriverInput {
        steer: 0.15,
        assists: gripline::Assists::OFF,
        ..Default::default()
    };
    // The wheels roll freely: each spins at its contact point's speed along its own heading
    // over its radius (the steer angles from a first, throw-away step).
    let first = gripline::step(
        &spec,
        &mut gripline::CarState::default(),
        &input,
        &sensed,
        1.0 / 120.0,
    );
    let mut state = gripline::CarState::default();
    for c in Corner::ALL {
        let r = spec.hardpoint(c);
        let v = chassis.linear_velocity_world + chassis.angular_velocity_world.cross(r);
        let d = first.telemetry.wheels[c.index()].steer_rad;
        let heading = Vec3::new(-d.sin(), 0.0, -d.cos());
        state.set_wheel_spin(c, v.dot(heading) / spec.wheel_radius(c));
    }
    let out = gripline::step(&spec, &mut state, &input, &sensed, 1.0 / 120.0);
    let cog = chassis.position_world;
    // Yaw part of Σ r × F over the four tyre forces (paper §5.3) ...
    let yaw: f32 = out
        .forces
        .tyres
        .iter()
        .map(|f| (f.point_world - cog).cross(f.force_world).y)
        .sum();
    // ... against eq. 3.1.5 from the lateral forces and steer angles.
    let t = out.telemetry;
    let planar = oracle::PlanarTyreForces {
        lateral: t.wheels.map(|w| w.lateral_force_n),
        steer: t.wheels.map(|w| w.steer_rad),
    };
    let eq = oracle::yaw_torque(
        &planar,
        spec.cg_to_front_axle(),
        spec.cg_to_rear_axle(),
        spec.track(gripline::Axle::Front),
    );
    // Eq. 3.1.5 leaves out the couple of the longitudinal (rolling-resistance and wheel-spin)
    // forces: ≤ 2·60 N × 0.8 m.
    assert!((yaw - eq).abs() < 100.0, "r×F {yaw} vs eq. 3.1.5 {eq}");
    assert!(eq.abs() > 1000.0, "a real yaw torque: {eq}");
    // The lateral forces follow eq. 3.1.2–3.1.3 from the slip angles the step ended on (the
    // telemetry's). Below the clamp exactly; at the clamp (the fronts, at twice their peak slip
    // angle here) within what a saturated tyre may shed while its slip shrinks within the
    // step: the solve's slope floor, half the zero-slip slope, times the slip it shed.
    for (c, w) in Corner::ALL.into_iter().zip(t.wheels) {
        // The clamp is μ at this wheel's load (load sensitivity).
        let mu = spec.grip_at_load(c, w.load_n);
        // The car file's cornering stiffness for this axle (C_cs of eq. 3.1.2).
        let tyres = &spec.spec().tyres;
        let cs = match c.axle() {
            gripline::Axle::Front => tyres.front.cornering_stiffness_per_rad,
            gripline::Axle::Rear => tyres.rear.cornering_stiffness_per_rad,
        };
        let expect = oracle::lateral_force(
            oracle::lateral_mu_linear(w.slip_angle_rad, cs, mu),
            w.load_n,
        );
        let start = first.telemetry.wheels[c.index()].slip_angle_rad;
        let saturated = w.slip_angle_rad.abs() * cs >= mu;
        // (In tan α, at this wheel's load, which moved a little within the step: 5 %.)
        let shed = 1.05 * 0.5 * cs * w.load_n * (start.tan() - w.slip_angle_rad.tan()).abs();
        let tolerance = if saturated { shed } else { 0.01 * expect.abs() } + 1.0;
        assert!(
            (w.lateral_force_n - expect).abs() <= tolerance
                && (!saturated || w.lateral_force_n.abs() <= expect.abs() + 1.0),
            "{c:?}: {} vs {} (± {tolerance})",
            w.lateral_force_n,
            expect
        );
    }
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
fn airborne_the_lowered_centre_of_mass_rights_the_car() {
    let mut spec = CarSpec::default();
    spec.chassis.airborne_cg_drop_m = 0.5;
    let spec = spec.validate().unwrap();
    let mut sim = Sandbox::new(spec, Plane::default());
    sim.chassis_mut().position_world.y = 50.0;
    sim.chassis_mut().rotation = glam::Quat::from_rotation_z(0.5);
    for _ in 0..30 {
        sim.step(&DriverInput::default(), 1.0 / 60.0);
    }
    // Rolled right-side-up (positive roll about +Z), the righting torque rolls it back: ω_z < 0.
    assert!(sim.chassis().angular_velocity_world.z < -0.1);
    assert_eq!(sim.telemetry().grounded_wheels, 0);
}

#[test]
fn grip_falls_with_load_as_the_load_sensitivity_says() {
    // μ = μ0·(W/W0)^−0.2: at twice the nominal load, 2^−0.2 = 0.8706 of μ0; at the nominal
    // load, μ0. The nominal load defaults to the axle's static wheel load.
    let spec = CarSpec::default().validate().unwrap();
    let mu0 = spec.max_grip(Corner::FrontLeft);
    let w0 = spec.static_wheel_loads()[0];
    assert!((spec.grip_at_load(Corner::FrontLeft, 2.0 * w0) - mu0 * 0.870_55).abs() < 1e-4);
    assert!((spec.grip_at_load(Corner::FrontLeft, w0) - mu0).abs() < 1e-5);
    let mut given = CarSpec::default();
    given.tyres.front.nominal_load_n = Some(4000.0);
    let given = given.validate().unwrap();
    assert!((given.grip_at_load(Corner::FrontLeft, 8000.0) - mu0 * 0.870_55).abs() < 1e-4);
    let mut paper = CarSpec::default();
    paper.tyres.front.load_sensitivity = 0.0;
    let paper = paper.validate().unwrap();
    assert_eq!(paper.grip_at_load(Corner::FrontLeft, 8000.0), mu0);
}

#[test]
fn a_car_cornering_at_the_limit_gets_the_converged_answer_from_its_solver() {
    //! Regression: the tyre solver's convergence test counted the push of a sliding tyre's rows
    //! that the friction ellipse takes back every iteration, so at the limit it stopped on its
    //! iteration cap with whatever it had. The physics asked of the solve is its solution: the
    //! same turn at the limit with the default cap and with eight times as many iterations
    //! allowed must drive the same. (How many iterations it takes is a cost, shown by the
    //! criterion bench `cargo bench -p gripline`, not asserted here.)
    let drive = |cap: u32| {
        let mut spec = car("mustang-gt-2015").spec().clone();
        spec.simulation.solver_iterations = cap;
        let mut sim = Sandbox::new(spec.validate().unwrap(), Plane::default());
        let dt = 1.0 / 60.0;
        // The tyres alone at their limit: no assist brakes a wheel.
        let assists = gripline::Assists::OFF;
        let straight = DriverInput {
            throttle: 0.6,
            assists,
            ..Default::default()
        };
        for _ in 0..(8.0 / dt) as usize {
            sim.step(&straight, dt);
        }
        let turn = DriverInput {
            throttle: 0.3,
            steer: 0.15,
            assists,
            ..Default::default()
        };
        let (mut sliding, mut steps, mut lateral) = (0, 0, 0.0);
        for _ in 0..(4.0 / dt) as usize {
            sim.step(&turn, dt);
            let t = sim.telemetry();
            steps += 1;
            lateral += t.acceleration_body.x.abs();
            sliding += t.wheels.iter().any(|w| w.sliding) as u32;
        }
        assert!(
            sliding > steps / 2,
            "the turn must be at the limit: {sliding}/{steps} sliding"
        );
        let p = sim.chassis().position_world;
        (lateral / steps as f32, p)
    };
    let default_cap = car("mustang-gt-2015").spec().simulation.solver_iterations;
    let (a, p) = drive(default_cap);
    let (a_more, p_more) = drive(8 * default_cap);
    println!(
        "cap {default_cap}: {a:.3} m/s², at {p}; cap {}: {a_more:.3} m/s², at {p_more}",
        8 * default_cap
    );
    assert!(
        (a - a_more).abs() < 0.01 * a_more,
        "mean lateral acceleration {a} with the default cap against {a_more}"
    );
    // 4 s of a turn at the limit, 60 m travelled: within a quarter of a metre.
    assert!(
        (p - p_more).length() < 0.25,
        "ended at {p} against {p_more}"
    );
}

#[test]
fn a_hard_landing_stops_at_the_bump_stop_without_firing_the_car_back_up() {
    // Regression: the bump stop was a stiff spring, and a wheel that went from the air to far
    // past full bump within one 1/30 s step (a 2 m drop lands at 6.3 m/s) was fired back up by
    // a 100 kN push: the Boxster jumped 1.06 m. Now the stop is an inelastic contact.
    for dt in [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0] {
        let spec = car("boxster-s-2004");
        let ride = spec.cg_height();
        let mut sim = Sandbox::new(spec, Plane::default());
        sim.chassis_mut().position_world.y = ride + 2.0;
        let (mut touched, mut rebound, mut lowest) = (false, 0.0f32, f32::MAX);
        // The rebound: how high it rises once the landing has stopped its fall (the tyres at
        // full droop touch 0.1 m above ride height, on the way down).
        let mut stopped = false;
        for _ in 0..(3.0 / dt) as usize {
            sim.step(&DriverInput::default(), dt);
            let y = sim.chassis().position_world.y;
            touched |= sim.telemetry().grounded_wheels > 0;
            if touched {
                lowest = lowest.min(y);
                stopped |= sim.chassis().linear_velocity_world.y >= 0.0;
            }
            if stopped {
                rebound = rebound.max(y - ride);
            }
        }
        let y = sim.chassis().position_world.y;
        assert!(touched, "dt {dt}");
        assert!(
            rebound < 0.1,
            "dt {dt}: rose {rebound} m above ride height after landing"
        );
        // It stopped at full bump with its tyres on their rims (2× their static deflection),
        // not lower (the sandbox has no chassis collider to catch it).
        let bump = spec_bump_travel("boxster-s-2004");
        let spec = car("boxster-s-2004");
        let tyre = (0..4)
            .map(|i| {
                let c = gripline::Corner::ALL[i];
                spec.static_wheel_loads()[i] / spec.tyre_radial_stiffness(c)
            })
            .fold(0.0f32, f32::max);
        assert!(
            ride - lowest < bump + tyre + 0.01,
            "dt {dt}: sank {} m, bump travel {bump}, tyre to its rim {tyre}",
            ride - lowest
        );
        assert!((y - ride).abs() < 0.01, "dt {dt}: rests at {y}");
    }
}

fn spec_bump_travel(name: &str) -> f32 {
    let s = car(name);
    s.rest_length(Corner::FrontLeft) - s.min_length(Corner::FrontLeft)
}

/// Pure-slip Magic Formula 6.1 at the nominal load, zero camber, nominal pressure: the
/// longitudinal force (N) at slip ratio `k` and the lateral force (N) at slip angle `a` (rad)
/// of Pacejka's 205/60R15 reference tyre (Tire and Vehicle Dynamics, 3rd ed., Table A3.1).
fn mf61(k: f64, a: f64) -> (f64, f64) {
    let fz = 4000.0f64;
    // Longitudinal: PCX1, PDX1, PEX1, PEX4, PKX1, PHX1, PVX1.
    let (cx, mux, pex1, pex4, pkx1, phx1, pvx1) = (
        1.579, 1.0422, 0.11113, 0.001719, 21.687, 2.1615e-4, 2.0283e-5,
    );
    let kx = k + phx1;
    let dx = mux * fz;
    let bx = pkx1 * fz / (cx * dx);
    let ex = pex1 * (1.0 - pex4 * kx.signum());
    let bxk = bx * kx;
    let fx = dx * (cx * (bxk - ex * (bxk - bxk.atan())).atan()).sin() + pvx1 * fz;
    // Lateral: PCY1, PDY1, PEY1, PEY3, PKY1, PKY2, PHY1, PVY1.
    let (cy, muy, pey1, pey3, pky1, pky2, phy1, pvy1) = (
        1.338, 0.8785, -0.8057, 0.09854, 15.324, 1.715, -0.001806, -0.00661,
    );
    let ay = a + phy1;
    let dy = muy * fz;
    let ky = pky1 * fz * (2.0 * (1.0f64 / pky2).atan()).sin();
    let by = ky / (cy * dy);
    let ey = pey1 * (1.0 - pey3 * ay.signum());
    let bya = by * ay;
    let fy = dy * (cy * (bya - ey * (bya - bya.atan())).atan()).sin() + pvy1 * fz;
    (fx, fy)
}

/// (slip at the peak, peak force) of `f` over slips 0..`max`.
fn peak(f: impl Fn(f64) -> f64, max: f64) -> (f64, f64) {
    (1..=20_000)
        .map(|i| {
            let s = max * i as f64 / 20_000.0;
            (s, f(s))
        })
        .fold((0.0, f64::MIN), |b, p| if p.1 > b.1 { p } else { b })
}

#[test]
fn the_magic_formula_tyre_reproduces_the_mf61_peaks() {
    // A gripline tyre set up from the MF6.1 coefficients at their nominal load: its pure-slip
    // curves peak where the MF6.1 equations do (κ ≈ 0.12, μx ≈ 1.04; α ≈ 9.4°, μy ≈ 0.88).
    let mut s = CarSpec::default();
    for t in [&mut s.tyres.front, &mut s.tyres.rear] {
        t.model = gripline::spec::TyreCurve::MagicFormula;
        t.max_grip = 0.8785;
        t.shape_factor = 1.338;
        t.curvature = -0.8057 * (1.0 - 0.09854);
        t.cornering_stiffness_per_rad = 15.324 * (2.0 * (1.0f32 / 1.715).atan()).sin();
        t.longitudinal_grip = Some(1.0422);
        t.longitudinal_stiffness_per_unit_slip = 21.687;
        t.longitudinal_shape_factor = 1.579;
        t.longitudinal_curvature = 0.11113;
        t.load_sensitivity = 0.0;
        t.nominal_load_n = Some(4000.0);
    }
    let spec = s.validate().unwrap();
    let c = Corner::FrontLeft;
    let (k_ref, fx_ref) = peak(|k| mf61(k, 0.0).0, 0.5);
    let (a_ref, fy_ref) = peak(|a| mf61(0.0, a).1, 0.5);
    let (k_ours, fx_ours) = peak(
        |k| f64::from(spec.tyre_force_longitudinal(c, 4000.0, k as f32)),
        0.5,
    );
    let (a_ours, fy_ours) = peak(
        |a| f64::from(spec.tyre_force_lateral(c, 4000.0, a as f32)),
        0.5,
    );
    println!(
        "MF6.1: κ* {k_ref:.4}, μx {:.4}, α* {:.2}°, μy {:.4}; gripline: κ* {k_ours:.4}, μx {:.4}, α* {:.2}°, μy {:.4}",
        fx_ref / 4000.0,
        a_ref.to_degrees(),
        fy_ref / 4000.0,
        fx_ours / 4000.0,
        a_ours.to_degrees(),
        fy_ours / 4000.0
    );
    // The reference figures themselves (derived from the same table in the research notes).
    assert!((k_ref - 0.122).abs() < 0.005 && (fx_ref / 4000.0 - 1.042).abs() < 0.005);
    assert!((a_ref.to_degrees() - 9.4).abs() < 0.3 && (fy_ref / 4000.0 - 0.878).abs() < 0.01);
    for (ours, theirs, what) in [
        (k_ours, k_ref, "peak slip ratio"),
        (fx_ours, fx_ref, "peak longitudinal force"),
        (a_ours, a_ref, "peak slip angle"),
        (fy_ours, fy_ref, "peak lateral force"),
    ] {
        assert!(
            (ours - theirs).abs() < 0.05 * theirs.abs(),
            "{what}: {ours} vs MF6.1 {theirs}"
        );
    }
}

#[test]
fn in_neutral_the_engine_free_revs_at_its_torque_over_its_inertia() {
    // dω/dt = T(ω)/I_e at full throttle with the clutch open (no load, no friction at full
    // throttle): one 1/1000 s step from idle gains T(idle)·dt/I_e; twice the inertia, half.
    for inertia in [0.2f32, 0.4] {
        let mut s = CarSpec::default();
        s.engine.inertia_kg_m2 = inertia;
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

#[test]
fn downforce_loads_the_wheels_by_half_rho_cl_a_v_squared() {
    // C_L = −0.8 on 2 m² at 50 m/s: ½·1.225·0.8·2·50² = 2450 N more on the wheels, split by the
    // front share; with C_L = 0 the wheels carry the weight alone.
    let mut s = CarSpec::default();
    s.aero.lift_coefficient = -0.8;
    s.aero.frontal_area_m2 = Some(2.0);
    s.aero.lift_front_share = 0.4;
    let spec = s.validate().unwrap();
    let mut sim = Sandbox::new(spec.clone(), Plane::default());
    settle(&mut sim, 1.0, 1.0 / 120.0);
    sim.set_forward_speed(50.0);
    for _ in 0..120 {
        sim.step(&full_throttle(), 1.0 / 120.0);
    }
    let t = *sim.telemetry();
    let v = sim.forward_speed();
    let expect = 0.5 * 1.225 * 0.8 * 2.0 * v * v;
    assert!(
        (t.lift_n + expect).abs() < 0.01 * expect,
        "{} vs −{expect}",
        t.lift_n
    );
    let loads: f32 = t.wheels.iter().map(|w| w.load_n).sum();
    let weight = spec.mass() * 9.81;
    assert!(
        (loads - weight - expect).abs() < 0.03 * expect,
        "wheels carry {loads} N: weight {weight} + downforce {expect}"
    );
    let front = t.wheels[0].load_n + t.wheels[1].load_n;
    let static_front = 2.0 * spec.static_wheel_loads()[0];
    assert!(
        (front - static_front - 0.4 * expect).abs() < 0.1 * expect,
        "front gains {} of {}",
        front - static_front,
        0.4 * expect
    );
}

#[test]
fn an_anti_roll_bar_moves_load_transfer_to_its_axle_and_does_nothing_level() {
    // In the same steady turn a front bar makes the front axle take more of the lateral load
    // transfer (its outer wheel more, its inner wheel less); on level ground at rest it does
    // nothing (both sides compress alike).
    let turn = |bar: f32| {
        let mut s = CarSpec::default();
        s.suspension.front.anti_roll_bar_n_per_m = bar;
        let spec = s.validate().unwrap();
        let mut sim = Sandbox::new(spec, Plane::default());
        settle(&mut sim, 1.0, 1.0 / 120.0);
        let rest = sim.telemetry().wheels.map(|w| w.load_n);
        sim.set_forward_speed(20.0);
        for _ in 0..(4.0 * 120.0) as usize {
            sim.step(
                &DriverInput {
                    throttle: 0.3,
                    steer: 0.1,
                    assists: gripline::Assists::OFF,
                    ..Default::default()
                },
                1.0 / 120.0,
            );
        }
        let w = sim.telemetry().wheels;
        (rest, w[1].load_n - w[0].load_n, w[3].load_n - w[2].load_n)
    };
    let (rest0, front0, rear0) = turn(0.0);
    let (rest1, front1, rear1) = turn(30_000.0);
    for i in 0..4 {
        assert!(
            (rest0[i] - rest1[i]).abs() < 1.0,
            "at rest the bar does nothing"
        );
    }
    // Turning left: the right (outer) wheels carry more.
    assert!(
        front0 > 0.0 && front1 > front0 * 1.1,
        "front transfer {front0} → {front1}"
    );
    assert!(rear1 < rear0, "rear transfer {rear0} → {rear1}");
}

/// The rest state in the core (issue 16), with the sandbox as host: a car parked with its
/// handbrake enters it after standing still for half a second, returns the same output while
/// nothing changes, holds the body exactly still (zero velocities handed off), and wakes on a
/// new input or a push.
#[test]
fn a_parked_car_rests_and_wakes_on_input_or_a_push() {
    use gripline::sandbox::{Plane, Sandbox};
    let spec = gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let dt = 1.0 / 60.0;
    let parked = DriverInput {
        handbrake: 1.0,
        ..Default::default()
    };
    let mut sim = Sandbox::new(spec, Plane::default());
    let mut entered = None;
    for i in 0..300 {
        sim.step(&parked, dt);
        if entered.is_none() && sim.car().is_at_rest() {
            entered = Some(i);
        }
    }
    let entered = entered.expect("never came to rest");
    eprintln!(
        "at rest from step {entered} ({:.2} s)",
        (entered + 1) as f32 * dt
    );
    // Settling takes a second or two, then REST_AFTER_S of standing still.
    assert!(
        (30..=240).contains(&entered),
        "entered rest at step {entered}"
    );
    assert!(sim.car().stays_at_rest(&parked));
    let out = *sim.step(&parked, dt);
    let pose = *sim.chassis();
    for _ in 0..600 {
        assert_eq!(*sim.step(&parked, dt), out);
    }
    assert_eq!(out.linear_velocity_world, Vec3::ZERO);
    assert_eq!(*sim.chassis(), pose, "the body moved at rest");
    // The stored forces hold the car up: they carry its weight.
    let up: f32 = out.total_force().y;
    let weight = sim.car().spec().mass() * gripline::STANDARD_GRAVITY;
    assert!(
        (up / weight - 1.0).abs() < 0.01,
        "{up} N against {weight} N"
    );

    // A new input wakes it within the step.
    let go = DriverInput {
        throttle: 0.3,
        selector: gripline::Selector::Drive,
        ..Default::default()
    };
    assert!(!sim.car().stays_at_rest(&go));
    sim.step(&go, dt);
    assert!(!sim.car().is_at_rest());

    // Back at rest, a push (the host's velocity change) wakes it within the step.
    for _ in 0..300 {
        sim.step(&parked, dt);
    }
    assert!(sim.car().is_at_rest());
    sim.chassis_mut().linear_velocity_world.x += 0.05;
    sim.step(&parked, dt);
    assert!(!sim.car().is_at_rest());
}

#[test]
fn a_paused_host_leaves_a_resting_car_resting() {
    // Steps of dt = 0 (a game paused) change nothing: a resting car stays in its rest state
    // with its output, and resumes resting without a new half second of settling.
    use gripline::sandbox::{Plane, Sandbox};
    let spec = car("mustang-gt-2015");
    let dt = 1.0 / 60.0;
    let mut host = Sandbox::new(spec, Plane::default());
    let parked = DriverInput {
        handbrake: 1.0,
        ..Default::default()
    };
    for _ in 0..180 {
        host.step(&parked, dt);
    }
    assert!(host.car().is_at_rest(), "not at rest after 3 s");
    let (state, output) = (*host.car().state(), *host.car().output());
    for i in 0..120 {
        let out = *host.step(&parked, 0.0);
        assert_eq!(out, output, "paused step {i}");
        assert_eq!(host.car().state(), &state, "paused step {i}");
    }
    let out = *host.step(&parked, dt);
    assert!(host.car().is_at_rest(), "the pause woke the car");
    assert_eq!(out, output);
    // Released while paused, it leaves the rest at once.
    host.step(&DriverInput::default(), 0.0);
    assert!(!host.car().is_at_rest());
}

/// `Car::update` keeps the output in the car and, while the car stays at rest, writes nothing:
/// over a drive that parks, rests, is woken and parks again, its outputs and state are the
/// free `step()`'s, bit for bit, step by step.
#[test]
fn car_update_in_place_gives_the_free_steps_outputs_through_a_rest() {
    use gripline::sandbox::{Plane, Sandbox};
    let spec = car("mustang-gt-2015");
    let dt = 1.0 / 60.0;
    let mut host = Sandbox::new(spec.clone(), Plane::default());
    let mut state = gripline::CarState::default();
    let (mut rested, mut woke) = (0, false);
    for i in 0..900 {
        let input = DriverInput {
            handbrake: if (300..330).contains(&i) { 0.0 } else { 1.0 },
            throttle: if (300..330).contains(&i) { 0.4 } else { 0.0 },
            ..Default::default()
        };
        let sensed = host.sense();
        let free = gripline::step(&spec, &mut state, &input, &sensed, dt);
        let kept = *host.step(&input, dt);
        assert_eq!(kept, free, "step {i}");
        assert_eq!(host.car().state(), &state, "step {i}");
        rested += host.car().is_at_rest() as u32;
        woke |= i > 300 && i < 330 && !host.car().is_at_rest();
    }
    assert!(rested > 600 && woke, "rested {rested} steps, woke {woke}");
}

#[test]
fn the_steps_slip_angles_are_eq_3_1_1_at_each_wheel() {
    //! The telemetry's slip angle of each wheel, in a steady left turn (a moderate one and one
    //! at the limit), against eq. 3.1.1 with the track (the oracle's `slip_angles`), from the
    //! chassis as the step leaves it: its velocities at the step's end, in the body frame the
    //! step was given (the step moves the body, not its frame), each wheel with its own steer
    //! (Ackermann) and position. This explains a mismatch noted before (0.040 against 0.046
    //! rad): the bicycle form (no track, the input steer) read with the pose after the step,
    //! which has turned by ω·dt.
    let spec = car("mustang-gt-2015");
    let (fl, rl) = (
        spec.hardpoint(Corner::FrontLeft),
        spec.hardpoint(Corner::RearLeft),
    );
    let rr = spec.hardpoint(Corner::RearRight);
    let fr = spec.hardpoint(Corner::FrontRight);
    let (b, c) = (-fl.z, rl.z);
    let tracks = [fr.x - fl.x, rr.x - rl.x];
    let dt = 1.0 / 60.0;
    for steer in [0.08f32, 0.25] {
        let mut sim = Sandbox::new(spec.clone(), Plane::default());
        let mut throttle = 0.3f32;
        let mut input = DriverInput::default();
        for k in 0..1200 {
            // Held near 14 m/s by the throttle.
            let v = sim.chassis().linear_velocity_world.length();
            throttle = (throttle + 0.02 * (14.0 - v)).clamp(0.0, 1.0);
            input = DriverInput {
                throttle,
                steer: if k < 60 { 0.0 } else { steer },
                ..Default::default()
            };
            sim.step(&input, dt);
        }
        let before = *sim.chassis();
        let out = *sim.step(&input, dt);
        let after = *sim.chassis();
        let tel = out.telemetry;
        let kinematic = |rot: glam::Quat, v: Vec3, w: Vec3| {
            let (up, fwd, left) = (rot * Vec3::Y, rot * Vec3::NEG_Z, rot * Vec3::NEG_X);
            let steers = tel.wheels.map(|w| w.steer_rad);
            oracle::slip_angles(
                fwd.dot(v),
                left.dot(v),
                w.dot(up),
                steers,
                b,
                c,
                tracks,
                0.5,
            )
        };
        let at_end = kinematic(
            before.rotation,
            out.linear_velocity_world,
            out.angular_velocity_world,
        );
        let moved = kinematic(
            after.rotation,
            after.linear_velocity_world,
            after.angular_velocity_world,
        );
        let yaw_step = out.angular_velocity_world.y * dt;
        println!(
            "steer {steer}: {:.2} m/s², yaw {:.4} rad/s (ω·dt = {yaw_step:.5} rad)",
            tel.acceleration_body.x.abs(),
            out.angular_velocity_world.y
        );
        for c in Corner::ALL {
            let i = c.index();
            let a = tel.wheels[i].slip_angle_rad;
            println!(
                "  {c:?}: telemetry {a:.5}, eq. 3.1.1 {:.5}, with the pose after the step {:.5}",
                at_end[i], moved[i]
            );
            assert!(a.abs() > 0.01, "{c:?}: no slip angle in a turn ({a})");
            assert!(
                (a - at_end[i]).abs() < 0.015 * a.abs() + 3e-4,
                "{c:?}: telemetry {a} against eq. 3.1.1's {}",
                at_end[i]
            );
            // The pose after the step has turned by ω·dt: its slip angles differ by about that.
            let lag = (moved[i] - a).abs();
            assert!(
                (lag - yaw_step.abs()).abs() < 0.25 * yaw_step.abs(),
                "{c:?}: after the step {} against {a}, ω·dt = {yaw_step}",
                moved[i]
            );
        }
    }
}
