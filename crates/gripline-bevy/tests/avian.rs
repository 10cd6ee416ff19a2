//! gripline on Avian (avian3d 0.7), headless (MinimalPlugins, a fixed step advanced by hand):
//! the promises of docs/reliability.md that issue 31 asks of the second engine, for the three
//! cars, and a 0–100 km/h beside the Rapier plugin's in the same kind of app.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use avian3d::prelude::*;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use gripline::{load_car_file, DriverInput, ValidCarSpec};
use gripline_bevy::{CarInput, CarTelemetry, GriplineAvianPlugin, GriplineCar, GriplineCarState};

/// The three cars every promise is tested on.
const CARS: [&str; 3] = ["boxster-s-2004", "boxster-s-palmer", "mustang-gt-2015"];

/// A slow frame rate, the usual one and a fast one.
const STEPS: [f32; 3] = [1.0 / 30.0, 1.0 / 60.0, 1.0 / 240.0];

fn car(name: &str) -> ValidCarSpec {
    load_car_file(format!(
        "{}/../../cars/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// A headless Avian app stepping `dt` per update, one fixed step each.
fn app(dt: f32) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, AssetPlugin::default()))
        .insert_resource(Time::<Fixed>::from_seconds(dt as f64))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            dt as f64,
        )))
        .add_plugins(PhysicsPlugins::default())
        .add_plugins(GriplineAvianPlugin::default());
    // What `App::run` does before the first frame (Avian finishes its setup there).
    app.finish();
    app.cleanup();
    // The first update starts the clocks (no fixed step yet).
    app.update();
    app
}

/// Flat static ground (friction 1), its top at y = 0.
fn flat(app: &mut App, size: f32) {
    app.world_mut().spawn((
        RigidBody::Static,
        Collider::cuboid(size, 2.0, size),
        Transform::from_xyz(0.0, -1.0, 0.0),
        Friction::new(1.0),
    ));
}

/// A car of `spec` on the ground point `at`, turned by `rotation`.
fn spawn(app: &mut App, spec: &ValidCarSpec, at: Vec3, rotation: Quat) -> Entity {
    let car = app
        .world_mut()
        .spawn((
            GriplineCar::from_spec(spec.clone()),
            Transform::from_translation(at).with_rotation(rotation),
        ))
        .id();
    app.update();
    assert!(
        app.world().get::<GriplineCarState>(car).is_some(),
        "not built"
    );
    car
}

fn run(app: &mut App, seconds: f32, dt: f32) {
    for _ in 0..(seconds / dt).round() as usize {
        app.update();
    }
}

fn position(app: &App, car: Entity) -> Vec3 {
    app.world().get::<Position>(car).unwrap().0
}

fn velocity(app: &App, car: Entity) -> Vec3 {
    app.world().get::<LinearVelocity>(car).unwrap().0
}

fn rotation(app: &App, car: Entity) -> Quat {
    app.world().get::<Rotation>(car).unwrap().0
}

fn telemetry(app: &App, car: Entity) -> gripline::Telemetry {
    app.world().get::<CarTelemetry>(car).unwrap().0
}

fn set_input(app: &mut App, car: Entity, input: DriverInput) {
    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = input;
}

/// Gives a car forward speed `v` (m/s), its wheels rolling with it (Avian wakes a parked
/// car's body for the changed velocity).
fn set_forward_speed(app: &mut App, car: Entity, v: f32) {
    let fwd = rotation(app, car) * Vec3::NEG_Z;
    app.world_mut().get_mut::<LinearVelocity>(car).unwrap().0 = fwd * v;
    let mut state = app.world_mut().get_mut::<GriplineCarState>(car).unwrap();
    state.roll_wheels(v);
}

#[test]
fn a_car_on_avian_settles_on_its_springs_and_drives() {
    let dt = 1.0 / 60.0;
    let mut app = app(dt);
    flat(&mut app, 400.0);
    let spec = car("mustang-gt-2015");
    let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
    run(&mut app, 2.0, dt);
    let tel = telemetry(&app, car);
    let y = position(&app, car).y;
    println!("settled: y {y:.4} (cg height {:.4})", spec.cg_height());
    assert_eq!(tel.grounded_wheels, 4);
    assert!(velocity(&app, car).length() < 1e-3);
    assert!((y - spec.cg_height()).abs() < 0.05, "y {y}");
    set_input(
        &mut app,
        car,
        DriverInput {
            throttle: 1.0,
            ..Default::default()
        },
    );
    run(&mut app, 3.0, dt);
    let v = velocity(&app, car);
    println!("after 3 s at full throttle: {:.2} m/s", v.length());
    assert!(v.z < -10.0, "{v}");
    assert!((rotation(&app, car) * Vec3::Y).y > 0.99);
}

fn handbrake() -> DriverInput {
    DriverInput {
        handbrake: 1.0,
        ..Default::default()
    }
}

/// A 30 % grade rising toward −Z (friction 1) and a car of `spec` on it heading `yaw` from
/// uphill, settled for 2 s with `input`.
fn on_a_grade(spec: &ValidCarSpec, yaw: f32, dt: f32, input: DriverInput) -> (App, Entity) {
    let mut app = app(dt);
    let rot = Quat::from_rotation_x(0.3f32.atan());
    app.world_mut().spawn((
        RigidBody::Static,
        Collider::cuboid(300.0, 2.0, 300.0),
        Transform::from_translation(rot * Vec3::new(0.0, -1.0, 0.0)).with_rotation(rot),
        Friction::new(1.0),
    ));
    let car = spawn(&mut app, spec, Vec3::ZERO, rot * Quat::from_rotation_y(yaw));
    set_input(&mut app, car, input);
    run(&mut app, 2.0, dt);
    (app, car)
}

#[test]
fn parked_by_handbrake_on_a_30_percent_grade_no_car_creeps_1_cm_in_60_s() {
    let mut worst = 0.0f32;
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            for (facing, yaw) in [("uphill", 0.0), ("downhill", std::f32::consts::PI)] {
                let (mut app, car) = on_a_grade(&spec, yaw, dt, handbrake());
                let start = position(&app, car);
                run(&mut app, 60.0, dt);
                let creep = (position(&app, car) - start).length();
                let state = app.world().get::<GriplineCarState>(car).unwrap();
                println!(
                    "{name} 1/{:.0} s {facing}: crept {:.3} mm, dormant {}",
                    1.0 / dt,
                    creep * 1e3,
                    state.was_dormant()
                );
                worst = worst.max(creep);
                assert!(creep < 0.01, "{name}, dt {dt}, {facing}: crept {creep} m");
                assert!((rotation(&app, car) * Vec3::Y).y > 0.9);
            }
        }
    }
    println!("worst creep over 60 s: {:.3} mm", worst * 1e3);
}

#[test]
fn at_rest_on_flat_ground_a_car_moves_less_than_1_mm_per_s() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 200.0);
            let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
            run(&mut app, 2.0, dt);
            let start = position(&app, car);
            let mut max_speed = 0.0f32;
            for _ in 0..(3.0 / dt).round() as usize {
                app.update();
                max_speed = max_speed.max(velocity(&app, car).length());
            }
            let moved = (position(&app, car) - start).length();
            println!(
                "{name} 1/{:.0} s: at most {:.2e} m/s, moved {:.2e} m",
                1.0 / dt,
                max_speed,
                moved
            );
            assert!(max_speed < 1e-3, "{name} dt {dt}: {max_speed} m/s at rest");
            assert!(moved < 1e-3, "{name} dt {dt}: moved {moved} m at rest");
        }
    }
}

#[test]
fn braking_to_a_standstill_ends_at_rest_without_rolling_back_2_mm() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            let car = spawn(&mut app, &spec, Vec3::new(0.0, 0.0, 150.0), Quat::IDENTITY);
            run(&mut app, 1.0, dt);
            set_forward_speed(&mut app, car, 15.0);
            set_input(
                &mut app,
                car,
                DriverInput {
                    brake: 1.0,
                    ..Default::default()
                },
            );
            let (mut furthest, mut back) = (f32::MAX, 0.0f32);
            for _ in 0..(8.0 / dt).round() as usize {
                app.update();
                let z = position(&app, car).z;
                furthest = furthest.min(z);
                back = back.max(z - furthest);
            }
            let v = velocity(&app, car).length();
            println!(
                "{name} 1/{:.0} s: stopped at {v:.2e} m/s, rolled back {:.3} mm",
                1.0 / dt,
                back * 1e3
            );
            assert!(v < 1e-3, "{name} dt {dt}: still moving at {v} m/s");
            assert!(back < 2e-3, "{name} dt {dt}: rolled back {back} m");
        }
    }
}

/// The heading of a car about +Y (rad).
fn heading(app: &App, car: Entity) -> f32 {
    let f = rotation(app, car) * Vec3::NEG_Z;
    f.x.atan2(-f.z)
}

#[test]
fn a_handbrake_turn_from_50_kmh_yaws_90_degrees_with_30_degrees_of_body_slip() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
            run(&mut app, 1.0, dt);
            set_forward_speed(&mut app, car, 50.0 / 3.6);
            set_input(
                &mut app,
                car,
                DriverInput {
                    steer: 1.0,
                    handbrake: 1.0,
                    clutch: 1.0,
                    assists: gripline::Assists::OFF,
                    ..Default::default()
                },
            );
            let (mut yaw, mut prev, mut slip) = (0.0f32, heading(&app, car), 0.0f32);
            for _ in 0..(2.0 / dt).round() as usize {
                app.update();
                let h = heading(&app, car);
                yaw += (h - prev + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
                    - std::f32::consts::PI;
                prev = h;
                let v = velocity(&app, car);
                let planar = Vec3::new(v.x, 0.0, v.z);
                if planar.length() > 1.0 {
                    let f = rotation(&app, car) * Vec3::NEG_Z;
                    slip = slip.max(Vec3::new(f.x, 0.0, f.z).angle_between(planar));
                }
            }
            let (yaw, slip) = (yaw.to_degrees().abs(), slip.to_degrees());
            println!(
                "{name} 1/{:.0} s: yawed {yaw:.1}°, body slip {slip:.1}°",
                1.0 / dt
            );
            assert!(yaw >= 90.0, "{name} dt {dt}: yawed {yaw}°");
            assert!(slip >= 30.0, "{name} dt {dt}: body slip {slip}°");
            assert!(
                (rotation(&app, car) * Vec3::Y).y > 0.9,
                "{name} dt {dt}: tipped"
            );
        }
    }
}

#[test]
fn eight_symmetric_bumps_crossed_square_on_at_35_kmh_roll_the_car_less_than_1_degree() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            // Eight 8 cm bumps, cylinders of 0.6 m radius across the road, 5 m apart.
            for i in 0..8 {
                let z = -30.0 - 5.0 * i as f32;
                app.world_mut().spawn((
                    RigidBody::Static,
                    Collider::cylinder(0.6, 20.0),
                    Transform::from_xyz(0.0, 0.08 - 0.6, z)
                        .with_rotation(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
                    Friction::new(1.0),
                ));
            }
            let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
            run(&mut app, 1.0, dt);
            let target = 35.0 / 3.6;
            set_forward_speed(&mut app, car, target);
            let (mut roll, mut yaw, mut steps) = (0.0f32, 0.0f32, 0);
            while position(&app, car).z > -75.0 && steps < (20.0 / dt) as usize {
                let v = -velocity(&app, car).z;
                let throttle = ((target - v) * 0.5).clamp(0.0, 1.0);
                set_input(
                    &mut app,
                    car,
                    DriverInput {
                        throttle,
                        ..Default::default()
                    },
                );
                app.update();
                steps += 1;
                let r = rotation(&app, car);
                roll = roll.max((r * Vec3::X).y.asin().to_degrees().abs());
                yaw = yaw.max(heading(&app, car).to_degrees().abs());
            }
            println!("{name} 1/{:.0} s: roll {roll:.3}°, yaw {yaw:.3}°", 1.0 / dt);
            assert!(
                position(&app, car).z <= -75.0,
                "{name} dt {dt}: never got over"
            );
            assert!(roll < 1.0, "{name} dt {dt}: rolled {roll}°");
            assert!(yaw < 1.0, "{name} dt {dt}: yawed {yaw}°");
        }
    }
}

#[test]
fn parked_on_a_kinematic_platform_moving_0_3_m_s_a_car_drifts_less_than_1_cm_in_10_s() {
    let mut worst = 0.0f32;
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            let platform = app
                .world_mut()
                .spawn((
                    RigidBody::Kinematic,
                    Collider::cuboid(12.0, 0.3, 12.0),
                    Transform::from_xyz(0.0, 0.15, 0.0),
                    Friction::new(1.0),
                ))
                .id();
            let car = spawn(&mut app, &spec, Vec3::new(0.0, 0.3, 0.0), Quat::IDENTITY);
            set_input(&mut app, car, handbrake());
            run(&mut app, 2.0, dt);
            let relative = |app: &App| position(app, car) - position(app, platform);
            let start = relative(&app);
            let mut drift = 0.0f32;
            for k in 0..(10.0 / dt).round() as usize {
                // Eased in over 1 s to 0.3 m/s along the car.
                let x = (k as f32 * dt).clamp(0.0, 1.0);
                app.world_mut()
                    .get_mut::<LinearVelocity>(platform)
                    .unwrap()
                    .0 = Vec3::Z * 0.3 * x * x * (3.0 - 2.0 * x);
                app.update();
                drift = drift.max((relative(&app) - start).length());
            }
            println!("{name} 1/{:.0} s: drifted {:.2} mm", 1.0 / dt, drift * 1e3);
            worst = worst.max(drift);
            assert!(
                drift < 0.01,
                "{name} dt {dt}: drifted {drift} m on the platform"
            );
            assert!((rotation(&app, car) * Vec3::Y).y > 0.99);
        }
    }
    println!(
        "worst drift relative to the platform: {:.2} mm",
        worst * 1e3
    );
}

#[test]
fn a_100_kmh_wall_hit_does_not_tunnel() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            app.world_mut().spawn((
                RigidBody::Static,
                Collider::cuboid(40.0, 4.0, 0.5),
                Transform::from_xyz(0.0, 2.0, -40.0),
            ));
            let (half, centre) = gripline::host::chassis_box(&spec, 0.13);
            let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
            run(&mut app, 1.0, dt);
            set_forward_speed(&mut app, car, 100.0 / 3.6);
            let mut deepest = f32::MAX;
            for _ in 0..(3.0 / dt).round() as usize {
                app.update();
                let nose = position(&app, car).z + centre.z - half.z;
                deepest = deepest.min(nose);
                assert!(
                    nose > -40.5,
                    "{name} dt {dt}: tunnelled: the nose reached {nose}"
                );
                assert!(velocity(&app, car).is_finite());
            }
            println!(
                "{name} 1/{:.0} s: the nose reached z = {deepest:.3} (the wall's face at −39.75)",
                1.0 / dt
            );
        }
    }
}

#[test]
fn a_parked_car_sleeps_and_a_300_kg_ball_dropped_on_it_wakes_it() {
    for name in CARS {
        let spec = car(name);
        let dt = 1.0 / 60.0;
        let mut app = app(dt);
        flat(&mut app, 200.0);
        let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
        set_input(&mut app, car, handbrake());
        run(&mut app, 3.0, dt);
        assert!(
            app.world().get::<Sleeping>(car).is_some(),
            "{name}: not asleep"
        );
        assert!(
            app.world()
                .get::<GriplineCarState>(car)
                .unwrap()
                .was_dormant(),
            "{name}: not dormant"
        );
        let at = position(&app, car);
        // A 300 kg ball (0.4 m radius) dropped from 1 m above the roof.
        let top = at.y + spec.spec().chassis.height_m;
        let volume = 4.0 / 3.0 * std::f32::consts::PI * 0.4f32.powi(3);
        app.world_mut().spawn((
            RigidBody::Dynamic,
            Collider::sphere(0.4),
            ColliderDensity(300.0 / volume),
            Transform::from_translation(Vec3::new(at.x, top + 1.4, at.z)),
        ));
        let mut woke = None;
        let mut lowest = f32::MAX;
        for step in 0..120 {
            app.update();
            let state = app.world().get::<GriplineCarState>(car).unwrap();
            if woke.is_none() && !state.core().is_at_rest() {
                woke = Some(step);
            }
            lowest = lowest.min(position(&app, car).y);
        }
        let woke = woke.unwrap_or_else(|| panic!("{name}: the car never woke"));
        println!(
            "{name}: woke at step {woke}, the body pressed {:.1} mm down",
            (at.y - lowest) * 1e3
        );
        // The ball falls 1 m in about 0.45 s (27 steps).
        assert!((20..=40).contains(&woke), "{name}: woke at step {woke}");
        assert!(
            at.y - lowest > 0.002,
            "{name}: the ball did not press the car down"
        );
        assert!((rotation(&app, car) * Vec3::Y).y > 0.95);
    }
}

/// The time (s) a car takes from rest to 100 km/h at full throttle in Drive, sampled by
/// `speed` after each update.
fn zero_to_100(app: &mut App, dt: f32, mut speed: impl FnMut(&App) -> f32) -> f32 {
    let mut t = 0.0;
    while speed(app) < 100.0 / 3.6 {
        assert!(t < 30.0, "not at 100 km/h in 30 s");
        app.update();
        t += dt;
    }
    t
}

fn full_throttle() -> DriverInput {
    DriverInput {
        throttle: 1.0,
        selector: gripline::Selector::Drive,
        ..Default::default()
    }
}

/// The same car's 0–100 km/h in a bevy_rapier app (the Rapier plugin, one substep).
fn zero_to_100_on_rapier(spec: &ValidCarSpec, dt: f32) -> f32 {
    use bevy_rapier3d::prelude as rp;
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, AssetPlugin::default()))
        .insert_resource(Time::<Fixed>::from_seconds(dt as f64))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            dt as f64,
        )))
        .insert_resource(rp::TimestepMode::Fixed { dt, substeps: 1 })
        .add_plugins(rp::RapierPhysicsPlugin::<rp::NoUserData>::default().in_fixed_schedule())
        .add_plugins(gripline_bevy::GriplinePlugin::default());
    app.finish();
    app.cleanup();
    app.update();
    app.world_mut().spawn((
        rp::Collider::cuboid(1000.0, 1.0, 1000.0),
        Transform::from_xyz(0.0, -1.0, 0.0),
        rp::Friction::coefficient(1.0),
    ));
    let car = app
        .world_mut()
        .spawn((GriplineCar::from_spec(spec.clone()), Transform::default()))
        .id();
    run(&mut app, 1.0, dt);
    set_input(&mut app, car, full_throttle());
    zero_to_100(&mut app, dt, |app| {
        -app.world().get::<rp::Velocity>(car).unwrap().linear.z
    })
}

#[test]
fn full_throttle_0_100_kmh_on_avian_is_within_2_percent_of_rapier() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 2000.0);
            let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
            run(&mut app, 1.0, dt);
            set_input(&mut app, car, full_throttle());
            let avian = zero_to_100(&mut app, dt, |app| -velocity(app, car).z);
            let rapier = zero_to_100_on_rapier(&spec, dt);
            let off = (avian - rapier) / rapier;
            println!(
                "{name} 1/{:.0} s: 0–100 km/h {avian:.3} s on Avian, {rapier:.3} s on Rapier ({:+.2} %)",
                1.0 / dt,
                off * 100.0
            );
            assert!(
                off.abs() < 0.02,
                "{name} dt {dt}: {avian} s against {rapier} s"
            );
        }
    }
}

/// The ground reactions reach a dynamic body under the wheels: a car accelerating on a free
/// raft (on frictionless ground) pushes it back, and the two momenta cancel (nothing else acts
/// along the ground) — by hand, m_car·v_car + m_raft·v_raft = 0.
#[test]
fn a_car_accelerating_on_a_free_raft_pushes_it_back_with_equal_momentum() {
    let dt = 1.0 / 60.0;
    let mut app = app(dt);
    app.world_mut().spawn((
        RigidBody::Static,
        Collider::cuboid(400.0, 2.0, 400.0),
        Transform::from_xyz(0.0, -1.0, 0.0),
        Friction::new(0.0).with_combine_rule(CoefficientCombine::Min),
    ));
    let raft_mass = 3000.0;
    let raft = app
        .world_mut()
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(20.0, 0.2, 40.0),
            ColliderDensity(raft_mass / (20.0 * 0.2 * 40.0)),
            Transform::from_xyz(0.0, 0.1, 0.0),
            Friction::new(0.0).with_combine_rule(CoefficientCombine::Min),
        ))
        .id();
    let spec = car("mustang-gt-2015");
    let car = spawn(&mut app, &spec, Vec3::new(0.0, 0.2, 10.0), Quat::IDENTITY);
    run(&mut app, 1.0, dt);
    set_input(&mut app, car, full_throttle());
    run(&mut app, 2.0, dt);
    let raft_v = app.world().get::<LinearVelocity>(raft).unwrap().0;
    let car_v = velocity(&app, car);
    let (p_car, p_raft) = (spec.mass() * car_v.z, raft_mass * raft_v.z);
    println!(
        "car {:.2} m/s forward, raft {:.2} m/s back: momenta {p_car:.0} and {p_raft:.0} kg·m/s",
        -car_v.z, raft_v.z
    );
    assert!(car_v.z < -3.0, "the car did not pull away: {car_v}");
    assert!(raft_v.z > 0.5, "the raft was not pushed back: {raft_v}");
    assert!(
        (p_car + p_raft).abs() < 0.1 * p_car.abs(),
        "momenta {p_car} and {p_raft} do not cancel"
    );
}

/// A user's own force (Avian's `ConstantForce`) adds to gripline's: a car rolling in neutral
/// with 2 kN pushing it gains F/m, less its rolling resistance and drag, by hand.
#[test]
fn a_users_constant_force_adds_to_the_cars_own() {
    let dt = 1.0 / 60.0;
    let mut app = app(dt);
    flat(&mut app, 400.0);
    let spec = car("mustang-gt-2015");
    let car = spawn(&mut app, &spec, Vec3::ZERO, Quat::IDENTITY);
    run(&mut app, 1.0, dt);
    set_input(
        &mut app,
        car,
        DriverInput {
            selector: gripline::Selector::Neutral,
            ..Default::default()
        },
    );
    app.world_mut().entity_mut(car).remove::<Sleeping>();
    app.world_mut()
        .entity_mut(car)
        .insert(ConstantForce::new(0.0, 0.0, -2000.0));
    run(&mut app, 2.0, dt);
    let v = -velocity(&app, car).z;
    let by_hand = 2000.0 / spec.mass() * 2.0;
    println!("after 2 s of 2 kN: {v:.3} m/s (F/m·t = {by_hand:.3})");
    // Rolling resistance (about 1 % of the weight) and the wheels' inertia take a little.
    assert!(v > 0.85 * by_hand && v <= by_hand, "{v} against {by_hand}");
}

/// A car set down on the raised half of a 100 kg seesaw (an 8 × 2.6 m plank hinged 0.65 m up,
/// resting on its +Z end) tips it and parks on it with the handbrake: it does not creep down
/// the plank.
#[test]
fn a_car_set_down_on_a_seesaw_tips_it_and_parks_on_it() {
    for name in CARS {
        let spec = car(name);
        for dt in STEPS {
            let mut app = app(dt);
            flat(&mut app, 400.0);
            let (pivot_y, half_len, half_thick) = (0.65f32, 4.0f32, 0.05f32);
            let tilt = ((pivot_y - half_thick) / half_len).asin();
            let plank = app
                .world_mut()
                .spawn((
                    RigidBody::Dynamic,
                    Collider::cuboid(2.6, 2.0 * half_thick, 2.0 * half_len),
                    ColliderDensity(100.0 / (2.6 * 2.0 * half_thick * 2.0 * half_len)),
                    Friction::new(1.0),
                    Transform::from_xyz(0.0, pivot_y, 0.0)
                        .with_rotation(Quat::from_rotation_x(tilt)),
                ))
                .id();
            let pivot = app
                .world_mut()
                .spawn((RigidBody::Static, Transform::from_xyz(0.0, pivot_y, 0.0)))
                .id();
            app.world_mut()
                .spawn(RevoluteJoint::new(pivot, plank).with_hinge_axis(Vec3::X));
            let car = spawn(&mut app, &spec, Vec3::new(0.0, 1.0, -1.5), Quat::IDENTITY);
            set_input(&mut app, car, handbrake());
            run(&mut app, 10.0, dt);
            let local = |app: &App| {
                let (p, r) = (position(app, plank), rotation(app, plank));
                r.inverse() * (position(app, car) - p)
            };
            let start = local(&app);
            run(&mut app, 20.0, dt);
            let creep = (local(&app) - start).length();
            let tipped = (rotation(&app, plank) * Vec3::Z).y;
            println!(
                "{name} 1/{:.0} s: the seesaw tipped to {tipped:.3}, the car crept {:.3} mm in 20 s, plank at y {:.3}",
                1.0 / dt,
                creep * 1e3,
                position(&app, plank).y
            );
            assert!(
                (position(&app, plank).y - pivot_y).abs() < 0.01,
                "{name} dt {dt}: the plank left its pivot"
            );
            assert!(
                tipped > 0.1,
                "{name} dt {dt}: the seesaw did not tip ({tipped})"
            );
            assert!(
                creep < 0.01,
                "{name} dt {dt}: crept {creep} m down the seesaw"
            );
            assert!(
                (rotation(&app, car) * Vec3::Y).y > 0.95,
                "{name} dt {dt}: tipped"
            );
        }
    }
}
