//! The same scene on both engines, headless: 100 and 1000 cars driving in circles on flat
//! ground, and 1000 parked, each at 60 Hz for 5 s after a 2 s warm-up. Prints the frame cost
//! per car of gripline's update (its three sets) and of the engine's own step.
//!
//! `cargo run --release -p gripline-bevy --example engines` (add `-- --quick` for 100 cars
//! only).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use gripline::{DriverInput, ValidCarSpec};
use gripline_bevy::{CarInput, GriplineCar, GriplineSet};

const DT: f64 = 1.0 / 60.0;

/// Time spent in spans of systems, summed over the measured frames: 0 and 1 are gripline's
/// (Sense + Step, Apply), 2 the engine's step.
#[derive(Resource, Clone, Default)]
struct Clock(Arc<Mutex<Spans>>);

#[derive(Default)]
struct Spans {
    started: [Option<Instant>; 3],
    total: [Duration; 3],
    measuring: bool,
}

fn begin<const S: usize>(clock: Res<Clock>) {
    if let Ok(mut s) = clock.0.lock() {
        s.started[S] = Some(Instant::now());
    }
}

fn end<const S: usize>(clock: Res<Clock>) {
    if let Ok(mut s) = clock.0.lock() {
        if let (Some(t), true) = (s.started[S].take(), s.measuring) {
            s.total[S] += t.elapsed();
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Engine {
    Rapier,
    Avian,
}

fn base_app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, TransformPlugin, AssetPlugin::default()))
        .insert_resource(Time::<Fixed>::from_seconds(DT))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f64(
            DT,
        )))
        .init_resource::<Clock>();
    app
}

fn rapier_app() -> App {
    use bevy_rapier3d::plugin::PhysicsSet;
    use bevy_rapier3d::prelude as rp;
    let mut app = base_app();
    app.insert_resource(rp::TimestepMode::Fixed {
        dt: DT as f32,
        substeps: 1,
    })
    .add_plugins(rp::RapierPhysicsPlugin::<rp::NoUserData>::default().in_fixed_schedule())
    .add_plugins(gripline_bevy::GriplinePlugin::default())
    .add_systems(
        FixedUpdate,
        (
            begin::<0>.before(GriplineSet::Sense),
            end::<0>
                .after(GriplineSet::Step)
                .before(PhysicsSet::SyncBackend),
            begin::<1>
                .after(PhysicsSet::SyncBackend)
                .before(GriplineSet::Apply),
            end::<1>
                .after(GriplineSet::Apply)
                .before(PhysicsSet::StepSimulation),
            begin::<2>
                .after(end::<1>)
                .before(PhysicsSet::StepSimulation),
            end::<2>.after(PhysicsSet::StepSimulation),
        ),
    );
    app.world_mut().spawn((
        rp::Collider::cuboid(2000.0, 1.0, 2000.0),
        Transform::from_xyz(0.0, -1.0, 0.0),
        rp::Friction::coefficient(1.0),
    ));
    app
}

fn avian_app() -> App {
    use avian3d::prelude::*;
    let mut app = base_app();
    app.add_plugins(PhysicsPlugins::default())
        .add_plugins(gripline_bevy::GriplineAvianPlugin::default())
        .add_systems(
            FixedPostUpdate,
            (
                begin::<0>
                    .before(GriplineSet::Sense)
                    .after(PhysicsSystems::Prepare),
                end::<0>
                    .after(GriplineSet::Apply)
                    .before(PhysicsSystems::StepSimulation),
                begin::<2>
                    .after(end::<0>)
                    .before(PhysicsSystems::StepSimulation),
                end::<2>.after(PhysicsSystems::StepSimulation),
            ),
        );
    app.world_mut().spawn((
        RigidBody::Static,
        Collider::cuboid(4000.0, 2.0, 4000.0),
        Transform::from_xyz(0.0, -1.0, 0.0),
        Friction::new(1.0),
    ));
    app
}

/// Per car and frame (µs): gripline's update, the engine's step.
fn measure(engine: Engine, spec: &ValidCarSpec, cars: usize, driving: bool) -> (f64, f64) {
    let mut app = match engine {
        Engine::Rapier => rapier_app(),
        Engine::Avian => avian_app(),
    };
    app.finish();
    app.cleanup();
    let side = (cars as f64).sqrt().ceil() as usize;
    let input = if driving {
        DriverInput {
            throttle: 0.3,
            steer: 0.3,
            ..Default::default()
        }
    } else {
        DriverInput {
            handbrake: 1.0,
            ..Default::default()
        }
    };
    for i in 0..cars {
        let (x, z) = ((i % side) as f32 * 30.0, (i / side) as f32 * 30.0);
        app.world_mut().spawn((
            GriplineCar::from_spec(spec.clone()),
            Transform::from_xyz(x, 0.0, z),
            CarInput(input),
        ));
    }
    for _ in 0..(2.0 / DT) as usize {
        app.update();
    }
    let clock = app.world().resource::<Clock>().clone();
    if let Ok(mut s) = clock.0.lock() {
        s.measuring = true;
    }
    let frames = (5.0 / DT) as usize;
    for _ in 0..frames {
        app.update();
    }
    let t = clock.0.lock().map(|s| s.total).unwrap_or_default();
    let per = |d: Duration| d.as_secs_f64() * 1e6 / (frames * cars) as f64;
    (per(t[0] + t[1]), per(t[2]))
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    );
    let spec = match gripline::load_car_file(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let threads = bevy::tasks::available_parallelism();
    println!("Mustangs at 60 Hz on flat ground, 5 s after 2 s, {threads} threads");
    println!("| engine | scene | cars | gripline µs/car/frame | engine step µs/car/frame |");
    println!("|---|---|---|---|---|");
    let scenes: &[(&str, usize, bool)] = if quick {
        &[("driving", 100, true)]
    } else {
        &[
            ("driving", 100, true),
            ("driving", 1000, true),
            ("parked", 1000, false),
        ]
    };
    for &(scene, cars, driving) in scenes {
        for (name, engine) in [("Rapier", Engine::Rapier), ("Avian", Engine::Avian)] {
            let (g, e) = measure(engine, &spec, cars, driving);
            println!("| {name} | {scene} | {cars} | {g:.2} | {e:.2} |");
        }
    }
}
