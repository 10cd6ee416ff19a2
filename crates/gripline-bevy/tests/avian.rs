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
const CARS: [&str; 3] = ["porsche-boxster-986", "mustang-gt-2015", "palmer-jp-lm"];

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

/// Gives a car forward speed `v` (m/s), its wheels rolling with it.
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
