//! The smallest gripline app: a car on a plane, full throttle, its speed printed once a second.
//! `cargo run -p gripline-bevy --example minimal` (headless: no window needed).

use bevy::prelude::*;
use bevy_rapier3d::prelude::*;
use gripline_bevy::{CarInput, CarTelemetry, GriplineCar, GriplinePlugin, GriplineSet};

fn main() {
    App::new()
        .add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/../..").into(),
            ..default()
        })
        .insert_resource(TimestepMode::Fixed {
            dt: 1.0 / 64.0,
            substeps: 1,
        })
        .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
        .add_plugins(GriplinePlugin::default())
        .add_systems(Startup, setup)
        .add_systems(FixedUpdate, drive.before(GriplineSet::Sense))
        .add_systems(Update, report)
        .run();
}

fn setup(mut commands: Commands, assets: Res<AssetServer>) {
    commands.spawn((
        Collider::cuboid(500.0, 0.5, 500.0),
        Transform::from_xyz(0.0, -0.5, 0.0),
    ));
    commands.spawn((
        GriplineCar::from_asset(assets.load("cars/mustang-gt-2015.toml")),
        Transform::default(),
    ));
}

fn drive(mut cars: Query<&mut CarInput>) {
    for mut input in &mut cars {
        input.0.throttle = 1.0;
    }
}

fn report(
    time: Res<Time>,
    cars: Query<&CarTelemetry>,
    mut next: Local<f32>,
    mut exit: MessageWriter<AppExit>,
) {
    if time.elapsed_secs() < *next {
        return;
    }
    *next += 1.0;
    for t in &cars {
        println!(
            "{:4.1} s  {:5.1} km/h  gear {}",
            time.elapsed_secs(),
            t.0.speed_m_s * 3.6,
            t.0.gear.label()
        );
    }
    if time.elapsed_secs() > 8.0 {
        exit.write(AppExit::Success);
    }
}
