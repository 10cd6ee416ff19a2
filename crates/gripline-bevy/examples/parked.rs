//! What parked cars cost in a Bevy app: a grid of cars from one car file comes to rest on its
//! handbrakes (the bodies sleep and the plugin passes over the cars), then frames of that app are
//! timed against the same app without cars, alternately, and the medians compared.
//! `cargo run --release -p gripline-bevy --example parked [-- CARS [FRAMES]]` (default 2000
//! cars, 300 frames per sample; headless).

use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use bevy_rapier3d::prelude::*;
use gripline::DriverInput;
use gripline_bevy::{CarInput, GriplineCar, GriplineCarState, GriplinePlugin};

/// A headless app at a fixed 60 Hz (each `update` is one physics step) with `cars` Mustangs
/// parked on a grid, updated until they are at rest.
fn parked_app(cars: usize) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin))
        .add_plugins(AssetPlugin {
            file_path: concat!(env!("CARGO_MANIFEST_DIR"), "/../..").into(),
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
        Collider::cuboid(1000.0, 0.5, 1000.0),
        Transform::from_xyz(0.0, -0.5, 0.0),
    ));
    let handle = app
        .world()
        .resource::<AssetServer>()
        .load("cars/mustang-gt-2015.toml");
    let side = (cars as f32).sqrt().ceil() as usize;
    for k in 0..cars {
        let (x, z) = ((k % side) as f32 * 6.0, (k / side) as f32 * 8.0);
        app.world_mut().spawn((
            GriplineCar::from_asset(handle.clone()),
            Transform::from_xyz(x - 500.0, 0.0, z - 500.0),
            CarInput(DriverInput {
                handbrake: 1.0,
                ..Default::default()
            }),
        ));
    }
    for _ in 0..600 {
        app.update();
        if dormant(&mut app) == cars && cars_built(&mut app) == cars {
            break;
        }
    }
    app
}

fn cars_built(app: &mut App) -> usize {
    app.world_mut()
        .query::<&GriplineCarState>()
        .iter(app.world())
        .count()
}

fn dormant(app: &mut App) -> usize {
    app.world_mut()
        .query::<&GriplineCarState>()
        .iter(app.world())
        .filter(|c| c.was_dormant())
        .count()
}

/// The mean time of `frames` updates (µs).
fn frame_us(app: &mut App, frames: usize) -> f64 {
    let t = Instant::now();
    for _ in 0..frames {
        app.update();
    }
    t.elapsed().as_secs_f64() * 1e6 / frames as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut args = std::env::args().skip(1);
    let cars: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(2000);
    let frames: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(300);
    let mut empty = parked_app(0);
    let mut full = parked_app(cars);
    let at_rest = dormant(&mut full);
    let (mut e, mut f) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        e.push(frame_us(&mut empty, frames));
        f.push(frame_us(&mut full, frames));
    }
    let (e, f) = (median(e), median(f));
    println!(
        "{cars} parked cars ({at_rest} dormant): {f:.0} µs per frame, {e:.0} µs without cars: \
         {:.0} ns per parked car (median of 5 × {frames} frames)",
        (f - e) * 1e3 / cars.max(1) as f64
    );
    assert_eq!(
        dormant(&mut full),
        cars,
        "a parked car woke while it was timed"
    );
}
