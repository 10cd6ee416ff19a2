//! Rough roads (issue 11), every car of `cars/` at 1/30, 1/60 and 1/240 s: symmetric speed bumps
//! crossed square on with each wheel cast, a kerb climbed with one side's wheels (square and at
//! 45°), a pothole under one wheel, washboard gravel, and the wheel loads of steady driving.

mod common;

use common::cars;
use glam::Vec3;
use gripline::DriverInput;
use gripline_rapier::{CarId, CarOptions, WheelCast, World};

const STEPS: [f32; 3] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0];

/// What a run measured, from the car's start to `until_z`.
#[derive(Debug, Default)]
struct Run {
    max_roll_deg: f32,
    max_yaw_deg: f32,
    max_drift_m: f32,
    /// Longest time with all four wheels in the air (s).
    all_air_s: f32,
    /// Share of wheel-steps on the ground.
    grounded: f32,
    /// Largest sideways speed of the body (m/s).
    max_side_speed: f32,
    upright: bool,
    /// Roll at the end (degrees, positive: the left side up).
    final_roll_deg: f32,
    /// Each wheel's lowest compression (m; negative: drooping).
    min_compression: [f32; 4],
    /// Vertical speed of the body, every step.
    heave: Vec<f32>,
    /// Every wheel's load, every step.
    loads: Vec<[f32; 4]>,
}

/// Spawns the car at the origin heading −Z, settles it, and drives it straight (no steering)
/// at `kmh` (the throttle holds the speed) until its centre passes `until_z`.
fn drive(
    w: World,
    spec: &gripline::ValidCarSpec,
    options: CarOptions,
    dt: f32,
    kmh: f32,
    until_z: f32,
) -> Run {
    drive_held(w, spec, options, dt, kmh, until_z, None)
}

/// [`drive`], with the pedal held still from `hold` s on.
fn drive_held(
    mut w: World,
    spec: &gripline::ValidCarSpec,
    options: CarOptions,
    dt: f32,
    kmh: f32,
    until_z: f32,
    hold: Option<f32>,
) -> Run {
    let id: CarId = w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, options);
    w.settle(1.0, dt);
    let target = kmh / 3.6;
    w.set_forward_speed(id, target);
    let x0 = w.body(id).translation().x;
    let mut r = Run {
        min_compression: [f32::MAX; 4],
        ..Default::default()
    };
    let (mut air, mut grounded, mut steps) = (0.0f32, 0u32, 0u32);
    let limit = (until_z.abs() / target * 2.0 + 5.0) / dt;
    // With `hold`, the pedal stays where it was on average over the second before `hold` s.
    let (mut pedal_sum, mut pedal_n, mut held) = (0.0f32, 0u32, None);
    while w.body(id).translation().z > until_z && (steps as f32) < limit {
        let v = -w.body(id).linvel().z;
        let t = steps as f32 * dt;
        let throttle = match (hold, held) {
            (Some(at), None) if t >= at => {
                let p = pedal_sum / pedal_n.max(1) as f32;
                held = Some(p);
                p
            }
            (_, Some(p)) => p,
            _ => {
                let p = ((target - v) * 0.5).clamp(0.0, 1.0);
                if hold.is_some_and(|at| t >= at - 1.0) {
                    pedal_sum += p;
                    pedal_n += 1;
                }
                p
            }
        };
        w.set_input(
            id,
            DriverInput {
                throttle,
                ..Default::default()
            },
        );
        w.step(dt);
        steps += 1;
        let b = w.body(id);
        let rot = *b.rotation();
        let (right, fwd) = (rot * Vec3::X, rot * Vec3::NEG_Z);
        r.max_roll_deg = r.max_roll_deg.max(right.y.asin().to_degrees().abs());
        r.max_yaw_deg = r.max_yaw_deg.max(fwd.x.atan2(-fwd.z).to_degrees().abs());
        r.max_drift_m = r.max_drift_m.max((b.translation().x - x0).abs());
        r.max_side_speed = r.max_side_speed.max(b.linvel().x.abs());
        r.heave.push(b.linvel().y);
        let t = w.car(id).telemetry();
        r.loads.push(t.wheels.map(|w| w.load_n));
        for i in 0..4 {
            r.min_compression[i] = r.min_compression[i].min(t.wheels[i].compression_m);
        }
        grounded += u32::from(t.grounded_wheels);
        if t.grounded_wheels == 0 {
            air += dt;
            r.all_air_s = r.all_air_s.max(air);
        } else {
            air = 0.0;
        }
    }
    assert!(
        w.body(id).translation().z <= until_z,
        "never reached z = {until_z}"
    );
    r.grounded = grounded as f32 / (4 * steps) as f32;
    let rot = *w.body(id).rotation();
    r.upright = (rot * Vec3::Y).y > 0.99;
    r.final_roll_deg = -(rot * Vec3::X).y.asin().to_degrees();
    r
}

fn road(width: f32, length: f32) -> World {
    let mut w = World::new();
    w.add_ground_cuboid(width, length, 2.0);
    w
}

#[test]
fn symmetric_speed_bumps_crossed_square_on_stay_symmetric() {
    let casts = [WheelCast::Ray, WheelCast::Sphere, WheelCast::Cylinder];
    let mut worst = Run::default();
    for (name, spec) in cars() {
        for dt in STEPS {
            for kmh in [20.0, 35.0, 50.0] {
                for cast in casts {
                    let what = format!("{name} at 1/{:.0} s, {kmh} km/h, {cast:?}", 1.0 / dt);
                    // Eight 8 cm bumps, cylinders of 0.6 m radius across the road, 5 m apart.
                    let mut w = road(200.0, 400.0);
                    w.add_speed_bumps(-30.0, 8, 5.0, 0.08, 0.6, 20.0);
                    let options = CarOptions {
                        wheel_cast: cast,
                        ..Default::default()
                    };
                    let r = drive(w, &spec, options, dt, kmh, -75.0);
                    assert!(r.max_roll_deg < 1.0, "{what}: rolled {}°", r.max_roll_deg);
                    assert!(r.max_yaw_deg < 1.0, "{what}: yawed {}°", r.max_yaw_deg);
                    assert!(r.max_drift_m < 0.05, "{what}: drifted {} m", r.max_drift_m);
                    if kmh < 40.0 {
                        assert_eq!(r.all_air_s, 0.0, "{what}: all four wheels in the air");
                    } else {
                        assert!(r.grounded >= 0.8, "{what}: on the ground {}", r.grounded);
                    }
                    assert!(r.upright, "{what}");
                    worst.max_roll_deg = worst.max_roll_deg.max(r.max_roll_deg);
                    worst.max_yaw_deg = worst.max_yaw_deg.max(r.max_yaw_deg);
                    worst.max_drift_m = worst.max_drift_m.max(r.max_drift_m);
                    worst.all_air_s = worst.all_air_s.max(r.all_air_s);
                    worst.grounded = if worst.grounded == 0.0 {
                        r.grounded
                    } else {
                        worst.grounded.min(r.grounded)
                    };
                }
            }
        }
    }
    println!(
        "worst: roll {:.2}°, yaw {:.2}°, drift {:.3} m, all wheels in the air {:.2} s, on the ground {:.2}",
        worst.max_roll_deg, worst.max_yaw_deg, worst.max_drift_m, worst.all_air_s, worst.grounded
    );
}

#[test]
fn a_kerb_climbed_with_one_side_square_and_at_45_degrees_neither_rolls_nor_launches_the_car() {
    for (name, spec) in cars() {
        for dt in STEPS {
            for angle in [0.0, 45.0] {
                for cast in [WheelCast::Ray, WheelCast::Sphere, WheelCast::Cylinder] {
                    let what = format!("{name} at 1/{:.0} s, {angle}°, {cast:?}", 1.0 / dt);
                    // A 10 cm kerb under the left wheels only (left of x = −0.1).
                    let mut w = road(200.0, 400.0);
                    w.add_kerb(-0.1, -20.0, angle, 0.10, 40.0).unwrap();
                    let options = CarOptions {
                        wheel_cast: cast,
                        ..Default::default()
                    };
                    let r = drive(w, &spec, options, dt, 20.0, -45.0);
                    println!(
                        "kerb {what}: roll {:.2}° (ends {:.2}°), side speed {:.3} m/s, drift {:.3} m",
                        r.max_roll_deg, r.final_roll_deg, r.max_side_speed, r.max_drift_m
                    );
                    // Standing with one side 10 cm up rolls the body by atan(0.1/track) ≈ 4°.
                    assert!(r.max_roll_deg < 8.0, "{what}: rolled {}°", r.max_roll_deg);
                    assert!(
                        r.max_side_speed < 0.5,
                        "{what}: launched sideways at {} m/s",
                        r.max_side_speed
                    );
                    assert!(
                        r.max_drift_m < 0.5,
                        "{what}: pushed {} m sideways",
                        r.max_drift_m
                    );
                    assert!(r.upright, "{what}");
                    // It did climb: on the kerb with its left wheels, the body rolled right
                    // by about atan(0.1/track).
                    let track = spec.track(gripline::Axle::Front);
                    let expect = (0.1 / track).atan().to_degrees();
                    assert!(
                        (r.final_roll_deg - expect).abs() < 0.5 * expect,
                        "{what}: ends rolled {}°, on the kerb {expect}°",
                        r.final_roll_deg
                    );
                }
            }
        }
    }
}

#[test]
fn a_15_cm_pothole_under_one_wheel_at_50_kmh_keeps_the_line_within_0_3_m() {
    for (name, spec) in cars() {
        for dt in STEPS {
            for cast in [WheelCast::Ray, WheelCast::Sphere, WheelCast::Cylinder] {
                let what = format!("{name} at 1/{:.0} s, {cast:?}", 1.0 / dt);
                let mut w = World::new();
                // 0.8 m long and 0.6 m wide in the left wheels' track, its far edge square.
                let left = -spec.track(gripline::Axle::Front) * 0.5;
                w.add_ground_with_pothole((200.0, 400.0), (left, -40.0), (0.6, 0.8), 0.15);
                let options = CarOptions {
                    wheel_cast: cast,
                    ..Default::default()
                };
                let r = drive(w, &spec, options, dt, 50.0, -60.0);
                println!(
                    "pothole {what}: drift {:.3} m, roll {:.2}°, front-left droop {:.3} m",
                    r.max_drift_m, r.max_roll_deg, r.min_compression[0]
                );
                assert!(
                    r.max_drift_m < 0.3,
                    "{what}: {} m off its line",
                    r.max_drift_m
                );
                assert!(r.max_roll_deg < 5.0, "{what}: rolled {}°", r.max_roll_deg);
                assert!(r.upright, "{what}");
                // The front-left wheel did drop into it.
                assert!(
                    r.min_compression[0] < -0.015,
                    "{what}: {:?}",
                    r.min_compression
                );
            }
        }
    }
}

#[test]
fn washboard_at_80_kmh_for_200_m_stays_on_the_road_without_a_growing_oscillation() {
    for (name, spec) in cars() {
        for dt in STEPS {
            let what = format!("{name} at 1/{:.0} s", 1.0 / dt);
            // 3 cm ripples every 0.5 m, 200 m of them, from z = −30.
            let mut w = road(200.0, 800.0);
            w.add_washboard(-30.0, 200.0, 8.0, 0.03, 0.5).unwrap();
            let r = drive(w, &spec, CarOptions::default(), dt, 80.0, -230.0);
            assert!(r.upright, "{what}");
            assert!(
                r.max_drift_m < 1.0,
                "{what}: {} m off the road's centre",
                r.max_drift_m
            );
            assert!(r.max_roll_deg < 3.0, "{what}: rolled {}°", r.max_roll_deg);
            // The heave in the last quarter of the strip is no larger than in the second.
            let n = r.heave.len();
            let rms = |s: &[f32]| (s.iter().map(|v| v * v).sum::<f32>() / s.len() as f32).sqrt();
            let (early, late) = (rms(&r.heave[n / 4..n / 2]), rms(&r.heave[3 * n / 4..]));
            println!(
                "washboard {what}: heave {early:.3} -> {late:.3} m/s, drift {:.3} m, roll {:.2}°, all in the air {:.2} s",
                r.max_drift_m, r.max_roll_deg, r.all_air_s
            );
            assert!(
                late <= 1.5 * early + 0.01,
                "{what}: heave grew from {early} to {late} m/s"
            );
            assert!(
                r.all_air_s < 0.1,
                "{what}: {} s with all wheels in the air",
                r.all_air_s
            );
        }
    }
}

#[test]
fn steady_at_100_kmh_on_flat_ground_each_wheel_load_changes_under_half_a_percent_per_step() {
    for (name, spec) in cars() {
        for dt in STEPS {
            let what = format!("{name} at 1/{:.0} s", 1.0 / dt);
            let w = road(60.0, 2000.0);
            // The pedal held still after 4 s (a driver's throttle corrections pitch the body,
            // which is no zig-zag), the loads measured from 5 s on.
            let r = drive_held(
                w,
                &spec,
                CarOptions::default(),
                dt,
                100.0,
                -400.0,
                Some(4.0),
            );
            let skip = (5.0 / dt) as usize;
            let mut worst = 0.0f32;
            for pair in r.loads[skip..].windows(2) {
                for (now, before) in pair[1].iter().zip(&pair[0]) {
                    worst = worst.max((now - before).abs() / before.max(1.0));
                }
            }
            println!(
                "steady {what}: worst load change per step {:.3} %",
                worst * 100.0
            );
            assert!(
                worst < 0.005,
                "{what}: a wheel's load changed {:.2} % in one step",
                worst * 100.0
            );
        }
    }
}
