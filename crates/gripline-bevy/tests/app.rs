//! The plugin in a headless Bevy app (MinimalPlugins, manual time step), with bevy_rapier.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use bevy::asset::LoadState;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use gripline::DriverInput;
use gripline_bevy::{
    CarInput, CarLoadError, CarLoadFailed, CarTelemetry, GriplineCar, GriplineCarState,
    GriplinePlugin, WheelVisual,
};

fn app(asset_root: &str) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(AssetPlugin {
            file_path: asset_root.to_string(),
            ..default()
        })
        .insert_resource(Time::<Fixed>::from_hz(60.0))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            1.0 / 60.0,
        )))
        .insert_resource(TimestepMode::Fixed {
            dt: 1.0 / 60.0,
            substeps: 1,
        })
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(GriplinePlugin::default());
    app.world_mut().spawn((
        Collider::cuboid(500.0, 0.5, 500.0),
        Transform::from_xyz(0.0, -0.5, 0.0),
        Friction::coefficient(1.0),
    ));
    app
}

fn workspace() -> String {
    format!("{}/../..", env!("CARGO_MANIFEST_DIR"))
}

/// Loads a car file through the asset server and spawns a car from it at the origin.
fn spawn_car(app: &mut App, path: &str) -> (Handle<gripline_bevy::CarAsset>, Entity) {
    let handle = app.world().resource::<AssetServer>().load(path.to_string());
    let car = app
        .world_mut()
        .spawn((
            GriplineCar::from_asset(handle.clone()),
            Transform::default(),
        ))
        .id();
    (handle, car)
}

fn run(app: &mut App, frames: usize) {
    for _ in 0..frames {
        app.update();
    }
}

/// Updates until `done` holds, for at most 30 s of wall-clock time: what waits on the asset
/// server, which reads files on another thread (how many frames that takes depends on the
/// machine's load and the other tests running: 60 frames were once not enough). Panics naming
/// `what` otherwise.
fn until(app: &mut App, what: &str, mut done: impl FnMut(&App) -> bool) {
    let start = std::time::Instant::now();
    while !done(app) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "{what}: not within 30 s"
        );
        app.update();
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Updates until the car file has loaded and the car is built.
fn until_built(app: &mut App, car: Entity) {
    until(app, "the car was not built", |app| {
        app.world().get::<GriplineCarState>(car).is_some()
    });
}

fn car_state(app: &mut App, e: Entity) -> (Transform, CarTelemetry) {
    let w = app.world();
    (
        *w.get::<Transform>(e).unwrap(),
        *w.get::<CarTelemetry>(e).unwrap(),
    )
}

#[test]
fn a_car_from_a_car_file_settles_accelerates_and_turns() {
    let mut app = app(&workspace());
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    let wheel = app
        .world_mut()
        .spawn((
            WheelVisual(gripline::Corner::FrontLeft),
            Transform::default(),
            ChildOf(car),
        ))
        .id();
    // Load, build and settle.
    until_built(&mut app, car);
    run(&mut app, 120);
    let (t, tel) = car_state(&mut app, car);
    let h = app
        .world()
        .get::<GriplineCarState>(car)
        .expect("built")
        .core()
        .spec()
        .cg_height();
    assert!(
        (t.translation.y - h).abs() < 0.01,
        "settled at {} m, ride height {h} m",
        t.translation.y
    );
    assert_eq!(tel.0.grounded_wheels, 4);
    assert!(tel.0.speed_m_s.abs() < 0.01);
    // The wheel visual hangs at its suspension length below its hard point.
    let wt = app.world().get::<Transform>(wheel).unwrap().translation;
    let spec = app
        .world()
        .get::<GriplineCarState>(car)
        .unwrap()
        .core()
        .spec()
        .clone();
    let hp = spec.hardpoint(gripline::Corner::FrontLeft);
    assert!(
        (wt - (hp - Vec3::Y * spec.rest_length(gripline::Corner::FrontLeft))).length() < 0.01,
        "{wt:?}"
    );

    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = DriverInput {
        throttle: 1.0,
        ..Default::default()
    };
    run(&mut app, 120);
    let (t2, tel2) = car_state(&mut app, car);
    assert!(
        tel2.0.speed_m_s > 8.0,
        "accelerates: {} m/s",
        tel2.0.speed_m_s
    );
    assert!(t2.translation.z < t.translation.z - 5.0, "forward is −Z");

    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = DriverInput {
        throttle: 0.3,
        steer: 0.5,
        ..Default::default()
    };
    run(&mut app, 60);
    let yaw_rate = app.world().get::<Velocity>(car).unwrap().angular.y;
    assert!(yaw_rate > 0.1, "a left steer yaws left: {yaw_rate}");
    assert!(app.world().get::<CarTelemetry>(car).unwrap().0.wheels[0].steer_rad > 0.0);
}

#[test]
fn a_car_built_from_a_spec_drives_too() {
    let mut app = app(&workspace());
    let spec = gripline::CarSpec::default().validate().unwrap();
    let car = app
        .world_mut()
        .spawn((
            GriplineCar::from_spec(spec),
            Transform::from_xyz(5.0, 0.0, 0.0),
            CarInput(DriverInput {
                throttle: 0.5,
                ..Default::default()
            }),
        ))
        .id();
    run(&mut app, 180);
    let (t, tel) = car_state(&mut app, car);
    assert!(tel.0.speed_m_s > 3.0);
    assert!((t.translation.x - 5.0).abs() < 0.2);
}

/// A car whose file loads some frames after it was spawned (the asset server reads files on
/// another thread: under load, or with several apps in one process, that takes a few frames)
/// starts on its springs: it was built from its unlifted pose, its collider 0.5 m in the
/// ground, and thrown 2.9 m up (the cause of these tests' rare failures and of their running
/// one at a time).
#[test]
fn a_car_whose_file_loads_frames_after_its_spawn_starts_on_its_springs() {
    let mut app = app(&workspace());
    let spec =
        gripline::load_car_file(format!("{}/cars/mustang-gt-2015.toml", workspace())).unwrap();
    let h = spec.cg_height();
    let handle = app
        .world()
        .resource::<Assets<gripline_bevy::CarAsset>>()
        .reserve_handle();
    let car = app
        .world_mut()
        .spawn((
            GriplineCar::from_asset(handle.clone()),
            Transform::from_xyz(3.0, 0.0, -2.0),
        ))
        .id();
    // Frames pass with the file "still loading", then it arrives.
    run(&mut app, 5);
    assert!(app.world().get::<GriplineCarState>(car).is_none());
    app.world_mut()
        .resource_mut::<Assets<gripline_bevy::CarAsset>>()
        .insert(handle.id(), gripline_bevy::CarAsset(spec.into()))
        .unwrap();
    until_built(&mut app, car);
    let mut highest = f32::NEG_INFINITY;
    let mut fastest = 0.0f32;
    for _ in 0..120 {
        app.update();
        let y = app.world().get::<Transform>(car).unwrap().translation.y;
        let v = app.world().get::<Velocity>(car).unwrap().linear;
        highest = highest.max(y);
        fastest = fastest.max(v.length());
    }
    let (t, tel) = car_state(&mut app, car);
    println!(
        "built late: highest {highest:.4} m (ride height {h:.4} m), fastest {fastest:.3} m/s, \
         settled at {:.4} m",
        t.translation.y
    );
    assert!(highest < h + 0.02, "rose to {highest} m, ride height {h} m");
    assert!(fastest < 0.5, "moved at up to {fastest} m/s while settling");
    assert!(
        (t.translation.y - h).abs() < 0.01,
        "settled at {}",
        t.translation.y
    );
    assert!((t.translation.x - 3.0).abs() < 0.01 && (t.translation.z + 2.0).abs() < 0.01);
    assert_eq!(tel.0.grounded_wheels, 4);
}

/// Moves a car by 10 m along +X from a system in the physics schedule, once.
#[derive(Resource, Default)]
struct Teleport(Option<Entity>);

fn teleport(mut t: ResMut<Teleport>, mut q: Query<&mut Transform>) {
    if let Some(e) = t.0.take() {
        if let Ok(mut tr) = q.get_mut(e) {
            tr.translation.x += 10.0;
        }
    }
}

/// A car moved through its `Transform` in `FixedUpdate` before the physics (a reset, a
/// teleport) is where it was moved: bevy_rapier took such a move from the `GlobalTransform`,
/// which it did not bring up to date for a hierarchy, and its writeback put the car back.
#[test]
fn a_car_moved_in_the_physics_schedule_stays_where_it_was_moved() {
    let mut app = app(&workspace());
    app.init_resource::<Teleport>().add_systems(
        FixedUpdate,
        teleport.before(gripline_bevy::GriplineSet::Sense),
    );
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    until_built(&mut app, car);
    run(&mut app, 120);
    let before = car_state(&mut app, car).0.translation;
    app.world_mut().resource_mut::<Teleport>().0 = Some(car);
    app.update();
    let body_x = |app: &mut App| {
        let mut ctx = app
            .world_mut()
            .query::<&bevy_rapier3d::plugin::context::RapierRigidBodySet>();
        let set = ctx.single(app.world()).unwrap();
        let h = app.world().get::<RapierRigidBodyHandle>(car).unwrap().0;
        set.bodies[h].translation().x
    };
    let moved_body = body_x(&mut app);
    run(&mut app, 60);
    let (t, tel) = car_state(&mut app, car);
    println!(
        "moved from x = {:.4}: the body at {moved_body:.4} after the step, the car at {:.4} a second later",
        before.x, t.translation.x
    );
    assert!(
        (moved_body - before.x - 10.0).abs() < 0.01,
        "Rapier's body at {moved_body}"
    );
    assert!(
        (t.translation.x - before.x - 10.0).abs() < 0.01,
        "put back to {} (moved from {})",
        t.translation.x,
        before.x
    );
    assert_eq!(tel.0.grounded_wheels, 4);
}

/// Cars built from one car file share its spec (one copy in memory, not one per car), and so
/// do cars given one `Arc` of a spec.
#[test]
fn cars_from_one_car_file_share_its_spec() {
    let mut app = app(&workspace());
    let (handle, a) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    let b = app
        .world_mut()
        .spawn((
            GriplineCar::from_asset(handle),
            Transform::from_xyz(6.0, 0.0, 0.0),
        ))
        .id();
    let spec = std::sync::Arc::new(gripline::CarSpec::default().validate().unwrap());
    let c = app
        .world_mut()
        .spawn((
            GriplineCar::from_spec(spec.clone()),
            Transform::from_xyz(-6.0, 0.0, 0.0),
        ))
        .id();
    let d = app
        .world_mut()
        .spawn((
            GriplineCar::from_spec(spec),
            Transform::from_xyz(-12.0, 0.0, 0.0),
        ))
        .id();
    for car in [a, b, c, d] {
        until_built(&mut app, car);
    }
    let spec_of = |e: Entity| -> *const gripline::ValidCarSpec {
        app.world()
            .get::<GriplineCarState>(e)
            .unwrap()
            .core()
            .spec()
    };
    assert!(
        std::ptr::eq(spec_of(a), spec_of(b)),
        "two copies of one car file"
    );
    assert!(
        std::ptr::eq(spec_of(c), spec_of(d)),
        "two copies of one Arc"
    );
    assert!(!std::ptr::eq(spec_of(a), spec_of(c)));
}

/// Collects the plugin's [`CarLoadFailed`] messages.
#[derive(Resource, Default)]
struct Failures(Vec<CarLoadFailed>);

fn collect_failures(mut r: MessageReader<CarLoadFailed>, mut f: ResMut<Failures>) {
    f.0.extend(r.read().cloned());
}

#[test]
fn a_bad_car_file_leaves_the_entity_with_its_error_and_a_message_and_builds_nothing() {
    let dir = std::env::temp_dir().join(format!("gripline-bevy-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("cars")).unwrap();
    let good =
        std::fs::read_to_string(format!("{}/cars/mustang-gt-2015.toml", workspace())).unwrap();
    std::fs::write(
        dir.join("cars/bad.toml"),
        good.replace("mass_kg = 1761.0", "mass_kg = -5.0"),
    )
    .unwrap();
    let mut app = app(dir.to_str().unwrap());
    app.init_resource::<Failures>()
        .add_systems(Update, collect_failures);
    let (handle, car) = spawn_car(&mut app, "cars/bad.toml");
    until(&mut app, "the bad file's load did not fail", |app| {
        app.world()
            .resource::<AssetServer>()
            .load_state(&handle)
            .is_failed()
    });
    // Frames after the failure: still one message, and nothing built.
    run(&mut app, 60);
    match app.world().resource::<AssetServer>().load_state(&handle) {
        LoadState::Failed(err) => {
            let msg = err.to_string();
            assert!(
                msg.contains("chassis.mass_kg: -5 must be positive"),
                "{msg}"
            );
        }
        other => panic!("expected a failed load, got {other:?}"),
    }
    // The entity stays, with the error on it, and the game got one message naming it.
    let error = app
        .world()
        .get::<CarLoadError>(car)
        .expect("the car entity keeps a CarLoadError");
    assert!(
        error.0.contains("chassis.mass_kg: -5 must be positive"),
        "{}",
        error.0
    );
    let failures = &app.world().resource::<Failures>().0;
    assert_eq!(
        failures.len(),
        1,
        "one message, not one per frame: {failures:?}"
    );
    assert_eq!(failures[0].entity, car);
    assert_eq!(failures[0].error, error.0);
    assert!(app.world().get::<GriplineCarState>(car).is_none());
    assert_eq!(
        app.world_mut()
            .query::<&RigidBody>()
            .iter(app.world())
            .count(),
        0,
        "no body was built"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_users_external_force_adds_to_the_cars_own_forces() {
    let mut app = app(&workspace());
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    until_built(&mut app, car);
    run(&mut app, 120);
    let (t0, _) = car_state(&mut app, car);
    // A tow: 2 kN forward, in neutral with no brakes, for 2 s. Rolling resistance takes
    // about C_rr·m·g ≈ 0.012 × 17.3 kN ≈ 0.2 kN of it.
    let m = 1761.0f32;
    let push = 2000.0f32;
    app.world_mut().entity_mut(car).insert((
        ExternalForce {
            force: Vec3::NEG_Z * push,
            torque: Vec3::ZERO,
        },
        CarInput(DriverInput {
            selector: gripline::Selector::Neutral,
            ..Default::default()
        }),
    ));
    run(&mut app, 120);
    let (t1, tel) = car_state(&mut app, car);
    let v = app.world().get::<Velocity>(car).unwrap().linear;
    let ideal = push / m * 2.0;
    println!(
        "after 2 s of a {push} N tow: {:.3} m/s (frictionless {ideal:.3})",
        -v.z
    );
    // The tow moved the car (it was erased after its first step before)...
    assert!(
        -v.z > 0.8 * ideal && -v.z < ideal,
        "{} m/s after 2 s; the tow alone gives {ideal} m/s",
        -v.z
    );
    // ...and the car's own forces still hold it up on its springs (erased otherwise).
    assert_eq!(tel.0.grounded_wheels, 4);
    assert!(
        (t1.translation.y - t0.translation.y).abs() < 0.02,
        "ride height moved from {} to {}",
        t0.translation.y,
        t1.translation.y
    );
}

#[test]
fn an_edited_car_file_is_re_applied_to_the_running_car_its_mass_and_collider() {
    let mut app = app(&workspace());
    let (handle, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    until_built(&mut app, car);
    run(&mut app, 30);
    let mass = |app: &App| {
        app.world()
            .get::<GriplineCarState>(car)
            .expect("built")
            .core()
            .spec()
            .mass()
    };
    assert_eq!(mass(&app), 1761.0);
    // What the file watcher does when the file changes on disk: the asset is replaced.
    let mut spec = app
        .world()
        .resource::<Assets<gripline_bevy::CarAsset>>()
        .get(&handle)
        .unwrap()
        .0
        .spec()
        .clone();
    let collider_before = app.world().get::<GriplineCarState>(car).unwrap().collider();
    spec.chassis.mass_kg = 1900.0;
    spec.chassis.length_m += 0.5;
    let edited = gripline_bevy::CarAsset(spec.validate().unwrap().into());
    app.world_mut()
        .resource_mut::<Assets<gripline_bevy::CarAsset>>()
        .insert(&handle, edited)
        .unwrap();
    run(&mut app, 3);
    assert_eq!(mass(&app), 1900.0, "the running car took the edited file");
    match app.world().get::<AdditionalMassProperties>(car).unwrap() {
        AdditionalMassProperties::MassProperties(m) => assert_eq!(m.mass, 1900.0),
        other => panic!("{other:?}"),
    }
    // The collider was rebuilt for the longer body: the old child is gone, the new one is
    // half a metre longer.
    let state = app.world().get::<GriplineCarState>(car).unwrap();
    let collider = state.collider();
    assert_ne!(collider, collider_before);
    assert!(app.world().get_entity(collider_before).is_err());
    let extent_z = |app: &App, e: Entity| {
        let c = app.world().get::<Collider>(e).unwrap();
        let aabb = c.raw.compute_local_aabb();
        aabb.maxs.z - aabb.mins.z
    };
    let expected = state.core().spec().spec().chassis.length_m;
    let got = extent_z(&app, collider);
    assert!(
        (got - expected).abs() < 0.05,
        "collider {got} m long for a {expected} m body"
    );
}

#[test]
fn a_users_external_impulse_adds_to_the_cars_own_forces() {
    let mut app = app(&workspace());
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    until_built(&mut app, car);
    app.world_mut()
        .entity_mut(car)
        .insert(CarInput(DriverInput {
            selector: gripline::Selector::Neutral,
            ..Default::default()
        }));
    run(&mut app, 120);
    // A shove of 1 m/s forward, once: the parked car lets go of its anchor and rolls on.
    let m = 1761.0f32;
    app.world_mut().entity_mut(car).insert(ExternalImpulse {
        impulse: Vec3::NEG_Z * m,
        torque_impulse: Vec3::ZERO,
    });
    run(&mut app, 1);
    let v1 = -app.world().get::<Velocity>(car).unwrap().linear.z;
    run(&mut app, 60);
    let v2 = -app.world().get::<Velocity>(car).unwrap().linear.z;
    let tel = app.world().get::<CarTelemetry>(car).unwrap().0;
    println!("shoved: {v1:.3} m/s, 1 s later {v2:.3} m/s");
    assert!(
        (v1 - 1.0).abs() < 0.05,
        "{v1} m/s right after a 1 m/s shove"
    );
    assert!(
        v2 > 0.8 && v2 < v1,
        "{v2} m/s a second later (rolling on, slowing a little)"
    );
    assert_eq!(tel.grounded_wheels, 4);
}

#[test]
fn a_car_on_a_dynamic_deck_pushes_it_and_takes_its_push_back_when_despawned() {
    let mut app = app(&workspace());
    // A 300 kg deck lying on the ground, the car set down on it.
    let deck = app
        .world_mut()
        .spawn((
            RigidBody::Dynamic,
            Collider::cuboid(2.0, 0.05, 4.0),
            ColliderMassProperties::Mass(300.0),
            Friction::coefficient(1.0),
            Transform::from_xyz(0.0, 0.05, 0.0),
        ))
        .id();
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    app.world_mut()
        .get_mut::<Transform>(car)
        .unwrap()
        .translation
        .y = 0.1;
    until_built(&mut app, car);
    run(&mut app, 120);
    let user_force = |app: &mut App| {
        let handle = app.world().get::<RapierRigidBodyHandle>(deck).unwrap().0;
        let mut q = app
            .world_mut()
            .query::<&bevy_rapier3d::plugin::context::RapierRigidBodySet>();
        let set = q.single(app.world()).unwrap();
        set.bodies.get(handle).unwrap().user_force()
    };
    let on = user_force(&mut app);
    let tel = app.world().get::<CarTelemetry>(car).unwrap().0;
    assert_eq!(tel.grounded_wheels, 4, "the car stands on the deck");
    // The car's weight on the deck, as a force Rapier spreads over its substeps.
    let weight = 1761.0 * 9.81;
    assert!(
        (-on.y - weight).abs() < 0.05 * weight,
        "the deck carries {} N of a {weight} N car",
        -on.y
    );
    app.world_mut().entity_mut(car).despawn();
    run(&mut app, 2);
    let off = user_force(&mut app);
    assert!(
        off.length() < 1.0,
        "the deck keeps {off} N of a car that is gone"
    );
}

/// Collects the plugin's car event messages.
#[derive(Resource, Default)]
struct CarEvents(Vec<gripline_bevy::CarEventMessage>);

fn collect_events(mut r: MessageReader<gripline_bevy::CarEventMessage>, mut f: ResMut<CarEvents>) {
    f.0.extend(r.read().copied());
}

#[test]
fn a_cars_events_arrive_as_messages_with_its_entity() {
    let mut app = app(&workspace());
    app.init_resource::<CarEvents>()
        .add_systems(FixedPostUpdate, collect_events);
    let (_, car) = spawn_car(&mut app, "cars/mustang-gt-2015.toml");
    until_built(&mut app, car);
    run(&mut app, 60);
    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = DriverInput {
        throttle: 1.0,
        ..Default::default()
    };
    run(&mut app, 300);
    let events = &app.world().resource::<CarEvents>().0;
    let shifts: Vec<_> = events
        .iter()
        .filter_map(|m| match m.event {
            gripline::events::CarEvent::GearChanged { from, to } => Some((m.entity, from, to)),
            _ => None,
        })
        .collect();
    assert!(
        shifts.contains(&(car, gripline::Gear::Forward(1), gripline::Gear::Forward(2))),
        "no 1→2 shift message for the car in 5 s at full throttle: {events:?}"
    );
    // The per-wheel values for sound and effects are in the telemetry component.
    let tel = app.world().get::<CarTelemetry>(car).unwrap().0;
    assert!(tel
        .wheels
        .iter()
        .all(|w| w.load_n > 0.0 && w.slide_speed_m_s.is_finite()));
}

/// Whether Rapier has the car's chassis body asleep (bevy_rapier writes it back into
/// [`Sleeping`]).
fn asleep(app: &App, car: Entity) -> bool {
    app.world().get::<Sleeping>(car).is_some_and(|s| s.sleeping)
}

/// Whether the plugin skipped the car at the last update ([`GriplineCarState::was_dormant`]).
fn dormant(app: &App, car: Entity) -> bool {
    app.world()
        .get::<GriplineCarState>(car)
        .unwrap()
        .was_dormant()
}

/// The handbrake input a parked car is given.
fn parked_input() -> DriverInput {
    DriverInput {
        handbrake: 1.0,
        ..Default::default()
    }
}

/// A Mustang built from its car file, on its handbrake for 3 s (long enough to rest).
fn parked_mustang(app: &mut App) -> Entity {
    let (_, car) = spawn_car(app, "cars/mustang-gt-2015.toml");
    until_built(app, car);
    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = parked_input();
    run(app, 180);
    car
}

/// How many frames found each car's runtime changed (borrowed mutably) since the last.
#[derive(Resource, Default)]
struct StateChanges(u32);

fn count_state_changes(cars: Query<Ref<GriplineCarState>>, mut n: ResMut<StateChanges>) {
    n.0 += cars.iter().filter(|c| c.is_changed()).count() as u32;
}

#[test]
fn a_dormant_car_is_passed_over_without_touching_its_runtime_and_wakes_when_it_is_touched() {
    //! The plugin's record of a dormant car: while the car stays dormant, no system borrows
    //! its runtime mutably (so none reads it either: the sense goes by the record). The same
    //! input written every frame keeps it so; waking it through its state is seen at once.
    let mut app = app(&workspace());
    app.init_resource::<StateChanges>()
        .add_systems(PostUpdate, count_state_changes);
    let car = parked_mustang(&mut app);
    assert!(dormant(&app, car), "not dormant after 3 s");
    app.world_mut().resource_mut::<StateChanges>().0 = 0;
    let (before, _) = car_state(&mut app, car);
    for _ in 0..120 {
        // What a game's input system does for a parked car: writes the same input.
        app.world_mut().get_mut::<CarInput>(car).unwrap().0 = parked_input();
        app.update();
        assert!(dormant(&app, car));
    }
    let changes = app.world().resource::<StateChanges>().0;
    println!("dormant for 120 frames: runtime changed in {changes} of them");
    assert_eq!(changes, 0, "a dormant car's runtime was borrowed mutably");
    assert_eq!(car_state(&mut app, car).0.translation, before.translation);

    // Woken through its state (what a game does after changing gravity): the next update
    // steps it, and it settles back to rest.
    app.world_mut()
        .get_mut::<GriplineCarState>(car)
        .unwrap()
        .wake();
    app.update();
    assert!(
        !dormant(&app, car),
        "waking the car's state did not update it"
    );
    assert!(app.world().resource::<StateChanges>().0 > 0);
    let mut again = None;
    for frame in 0..120 {
        app.update();
        if dormant(&app, car) {
            again = Some(frame);
            break;
        }
    }
    println!("dormant again {again:?} frames after the wake");
    assert!(again.is_some(), "not dormant again within 2 s of the wake");
    assert!((car_state(&mut app, car).0.translation - before.translation).length() < 0.01);
}

#[test]
fn a_parked_car_sleeps_costs_no_update_and_wakes_when_driven_or_hit() {
    //! Issue 16 in the plugin: a car at rest has its body put to sleep and its sense, step and
    //! apply skipped while nothing disturbs it; a new input wakes it within the frame, and so
    //! does a ball dropped on its roof (Rapier wakes the body, the next update runs in full).
    let mut app = app(&workspace());
    let car = parked_mustang(&mut app);
    assert!(
        app.world()
            .get::<GriplineCarState>(car)
            .unwrap()
            .core()
            .is_at_rest(),
        "not at rest after 3 s"
    );
    assert!(asleep(&app, car), "the body is not asleep");
    let (before, telemetry) = car_state(&mut app, car);
    for _ in 0..300 {
        app.update();
        assert!(dormant(&app, car), "a parked car was updated");
    }
    let (after, telemetry_after) = car_state(&mut app, car);
    assert_eq!(after.translation, before.translation, "a dormant car moved");
    assert_eq!(telemetry_after.0, telemetry.0);
    assert_eq!(telemetry.0.grounded_wheels, 4);

    // A ball of 300 kg dropped onto the roof from 1.35 m above it: Rapier wakes the body when it
    // arrives, the car senses and steps again, and settles back to rest on its wheels.
    let top = before.translation.y + 1.5;
    let ball = app
        .world_mut()
        .spawn((
            RigidBody::Dynamic,
            Collider::ball(0.3),
            ColliderMassProperties::Mass(300.0),
            Transform::from_xyz(before.translation.x, top + 1.0, before.translation.z),
        ))
        .id();
    // The new collider makes the resting car sense once more (it could be under a wheel);
    // nothing changed under it, so it is dormant again at once.
    run(&mut app, 3);
    assert!(dormant(&app, car), "a collider far above woke the car");
    let mut woke = None;
    for frame in 3..120 {
        app.update();
        if !dormant(&app, car) {
            woke = Some(frame);
            break;
        }
    }
    let woke = woke.expect("the ball did not wake the car");
    // Its 1.35 m fall takes 0.52 s: 31 frames.
    println!("woken by the ball at frame {woke}");
    assert!((15..40).contains(&woke), "woken at frame {woke}");
    run(&mut app, 240);
    let (t, tel) = car_state(&mut app, car);
    assert_eq!(tel.0.grounded_wheels, 4, "on its wheels after the hit");
    assert!((t.rotation * Vec3::Y).y > 0.99, "upright after the hit");

    // A fixed plate 3 cm thick slid under the front-left wheel of the dormant car (a collider
    // without a body, as a level editor adds one): the car senses once more, finds the wheel's
    // contact changed and wakes. (The ball is taken away first: resting on the roof, it kept
    // the body awake.)
    app.world_mut().despawn(ball);
    let mut rested = false;
    for _ in 0..300 {
        app.update();
        if dormant(&app, car) {
            rested = true;
            break;
        }
    }
    assert!(rested, "not dormant again after the hit");
    let (t, _) = car_state(&mut app, car);
    let state = app.world().get::<GriplineCarState>(car).unwrap();
    let hp = state.core().spec().hardpoint(gripline::Corner::FrontLeft);
    let under = t.translation + t.rotation * hp;
    app.world_mut().spawn((
        Collider::cuboid(0.3, 0.015, 0.3),
        Transform::from_xyz(under.x, 0.015, under.z),
    ));
    let mut woke = None;
    for frame in 0..5 {
        app.update();
        if !dormant(&app, car) {
            woke = Some(frame);
            break;
        }
    }
    println!("woken by the plate at frame {woke:?}");
    assert!(woke.is_some(), "a plate under a wheel did not wake the car");
    run(&mut app, 180);
    let (t, tel) = car_state(&mut app, car);
    assert_eq!(tel.0.grounded_wheels, 4);
    assert!(tel.0.wheels[0].compression_m > tel.0.wheels[1].compression_m + 0.005);

    // Driven: the first frame with throttle runs the update and the car moves off.
    let z0 = t.translation.z;
    app.world_mut().get_mut::<CarInput>(car).unwrap().0 = DriverInput {
        throttle: 0.5,
        ..Default::default()
    };
    app.update();
    assert!(!dormant(&app, car), "a new input did not wake the car");
    run(&mut app, 60);
    let (t, _) = car_state(&mut app, car);
    assert!(!asleep(&app, car));
    assert!(
        z0 - t.translation.z > 1.0,
        "did not drive off: {} m",
        z0 - t.translation.z
    );
}
