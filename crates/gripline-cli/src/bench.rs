//! `gripline bench`: cost per car per step of gripline and of Rapier's own
//! `DynamicRayCastVehicleController`, in the same Rapier version, world, ground and car count,
//! both driving with throttle and steering. Warm-up excluded; median and spread of repetitions.

use std::time::Instant;

use glam::Vec3;
use gripline::{DriverInput, ValidCarSpec};
use gripline_rapier::rapier3d::control::{DynamicRayCastVehicleController, WheelTuning};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarOptions, World};

/// The query reuse the bench's extra column runs with.
pub const REUSE_STEPS: u32 = 4;

/// Ground of a bench world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ground {
    /// One large cuboid.
    Flat,
    /// A 129×129 heightfield with gentle hills.
    Heightfield,
}

impl Ground {
    /// `flat` or `heightfield`.
    pub fn name(self) -> &'static str {
        match self {
            Ground::Flat => "flat",
            Ground::Heightfield => "heightfield",
        }
    }
}

/// What the cars of a bench row do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mix {
    /// Every car drives (half throttle, a little steering).
    Driving,
    /// Every car stands parked with its handbrake on (gripline's at rest, Rapier's asleep).
    Parked,
    /// One car in ten drives, the others stand parked away from them: traffic or a city.
    Mixed,
    /// Three cars in ten drive, the others stand parked: issue 36's traffic, 10 000 cars of
    /// which 200 drive near the camera and 2 800 far from it and 7 000 are parked (without
    /// levels of detail a far car costs what a near one does).
    Traffic,
}

impl Mix {
    /// `driving`, `parked` or `mixed`.
    pub fn name(self) -> &'static str {
        match self {
            Mix::Driving => "driving",
            Mix::Parked => "parked",
            Mix::Mixed => "mixed",
            Mix::Traffic => "traffic",
        }
    }
    /// Whether car `i` of a row drives.
    pub fn drives(self, i: usize) -> bool {
        match self {
            Mix::Driving => true,
            Mix::Parked => false,
            Mix::Mixed => i.is_multiple_of(10),
            Mix::Traffic => i % 10 < 3,
        }
    }
}

/// Medians (and spreads) of one bench row, ns per car per step.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Ground.
    pub ground: Ground,
    /// What the cars do.
    pub mix: Mix,
    /// Number of cars.
    pub cars: usize,
    /// gripline's core step alone, given contacts.
    pub core_ns: f64,
    /// gripline's full car update: casts + step + apply.
    pub full_ns: f64,
    /// Rapier's controller `update_vehicle`.
    pub rapier_controller_ns: f64,
    /// Rapier's world step, per car (in the gripline world).
    pub rapier_world_ns: f64,
    /// gripline's full car update by `World::update_cars_parallel` (on rayon's threads from
    /// `World::parallel_min_awake` cars awake, on this thread below); `None` when built
    /// without the `parallel` feature.
    pub full_parallel_ns: Option<f64>,
    /// gripline's full car update with `CarOptions::query_reuse_steps` = [`REUSE_STEPS`].
    pub full_reuse_ns: f64,
    /// full / Rapier controller.
    pub ratio: f64,
    /// (min, max) of full_ns over the repetitions.
    pub full_spread: (f64, f64),
    /// (min, max) of rapier_controller_ns over the repetitions.
    pub rapier_spread: (f64, f64),
}

fn add_ground(w: &mut PhysicsWorld, ground: Ground, size: f32) {
    let c = match ground {
        Ground::Flat => ColliderBuilder::cuboid(size * 0.5, 1.0, size * 0.5)
            .translation(Vec3::new(0.0, -1.0, 0.0)),
        Ground::Heightfield => {
            let n = 129;
            let mut h = vec![0.0f32; n * n];
            for (i, v) in h.iter_mut().enumerate() {
                let (r, c) = ((i % n) as f32, (i / n) as f32);
                *v = 0.6 * (r * 0.21).sin() * (c * 0.17).cos();
            }
            ColliderBuilder::heightfield(
                gripline_rapier::rapier3d::parry::utils::Array2::new(n, n, h),
                Vec3::new(size, 1.0, size),
            )
        }
    };
    w.insert_collider(c.friction(1.0), None);
}

/// Half the side (m) of the ground a row of `cars` needs: two 8 m grids (the driving cars'
/// and the parked cars') 200 m apart, so the drivers' circles never reach the parked cars.
fn half_size(cars: usize) -> f32 {
    (cars as f32).sqrt() * 8.0 + 300.0
}

/// Car positions: the driving cars on an 8 m grid ahead (−z), the parked ones on another behind
/// (+z), each on the ground (found by a ray down the world's query). In car order.
fn grid(w: &World, n: usize, mix: Mix) -> Vec<Vec3> {
    let q = w.query_pipeline();
    let block = |count: usize, z0: f32| {
        let side = (count as f32).sqrt().ceil().max(1.0) as usize;
        (0..count)
            .map(|i| {
                (
                    (i % side) as f32 * 8.0 - side as f32 * 4.0,
                    z0 + (i / side) as f32 * 8.0,
                )
            })
            .collect::<Vec<_>>()
    };
    let drivers = (0..n).filter(|&i| mix.drives(i)).count();
    let parked = n - drivers;
    let d_side = (drivers as f32).sqrt().ceil() * 8.0;
    let mut ahead = block(drivers, -d_side - 100.0).into_iter();
    let mut behind = block(parked, 100.0).into_iter();
    (0..n)
        .map(|i| {
            let (x, z) = if mix.drives(i) {
                ahead.next()
            } else {
                behind.next()
            }
            .unwrap_or((0.0, 0.0));
            let ray = Ray::new(Vec3::new(x, 50.0, z), Vec3::NEG_Y);
            let y = q.cast_ray(&ray, 100.0, true).map_or(0.0, |(_, t)| 50.0 - t);
            Vec3::new(x, y, z)
        })
        .collect()
}

/// The CPU this runs on (Linux `/proc/cpuinfo` model name), for the bench's headline.
pub fn machine() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// Warm-up steps before measuring: parked cars need to settle and stand still for
/// [`gripline::REST_AFTER_S`] before they rest.
fn warm_up(mix: Mix) -> usize {
    match mix {
        Mix::Driving => 30,
        Mix::Parked | Mix::Mixed | Mix::Traffic => 150,
    }
}

/// Seconds `update` took over `steps` steps, each followed by Rapier's (untimed) world step.
fn timed_updates(w: &mut World, steps: usize, dt: f32, update: fn(&mut World, f32)) -> f64 {
    let mut t = 0.0f64;
    for _ in 0..steps {
        let t0 = Instant::now();
        update(w, dt);
        t += t0.elapsed().as_secs_f64();
        w.step_physics(dt);
    }
    t
}

/// Sets every car's query reuse ([`gripline_rapier::CarOptions::query_reuse_steps`]).
fn set_reuse(w: &mut World, ids: &[gripline_rapier::CarId], steps: u32) {
    for &id in ids {
        w.car_mut(id).set_query_reuse_steps(steps);
    }
}

/// Runs one row: `steps` measured steps per repetition, `reps` repetitions.
pub fn row(
    spec: &ValidCarSpec,
    ground: Ground,
    mix: Mix,
    cars: usize,
    steps: usize,
    reps: usize,
) -> Row {
    let dt = 1.0 / 60.0;
    let size = 2.0 * half_size(cars);
    let driving = DriverInput {
        throttle: 0.5,
        steer: 0.1,
        ..Default::default()
    };
    let parked = DriverInput {
        handbrake: 1.0,
        ..Default::default()
    };
    let input_of = |i: usize| if mix.drives(i) { driving } else { parked };

    // gripline.
    let mut w = World::new();
    add_ground(&mut w.physics, ground, size);
    w.refresh_queries();
    let spots = grid(&w, cars, mix);
    // One model: the cars share its spec, as a game spawning a fleet from one car file would.
    let shared = std::sync::Arc::new(spec.clone());
    let ids: Vec<_> = spots
        .iter()
        .map(|&p| w.spawn_car(shared.clone(), p, 0.0, CarOptions::default()))
        .collect();
    for (i, &id) in ids.iter().enumerate() {
        w.set_input(id, input_of(i));
    }
    for _ in 0..warm_up(mix) {
        w.step(dt);
    }
    let (mut core, mut full, mut world) = (Vec::new(), Vec::new(), Vec::new());
    let mut reuse = Vec::new();
    #[cfg(feature = "parallel")]
    let mut parallel = Vec::new();
    let per = 1e9 / (steps * cars) as f64;
    // Each repetition measures the columns one after another, each over its own `steps` steps
    // of the same drive, so no column pays for another's memory traffic (the core column's
    // copies of every car would push the world's cars out of the caches); the order turns by
    // one column per repetition, so every column is timed early and late in the drive.
    for rep in 0..reps {
        for column in 0..4 {
            match (rep + column) % 4 {
                0 => {
                    // The core step alone, on copies (the world's cars step once per step,
                    // untimed).
                    let mut tc = 0.0f64;
                    for _ in 0..steps {
                        let sensed = w.sense_all();
                        let mut copies: Vec<gripline::Car> =
                            ids.iter().map(|&id| w.car(id).car().clone()).collect();
                        let t0 = Instant::now();
                        for (i, (car, s)) in copies.iter_mut().zip(&sensed).enumerate() {
                            std::hint::black_box(car.update(&input_of(i), s, dt));
                        }
                        tc += t0.elapsed().as_secs_f64();
                        w.step(dt);
                    }
                    core.push(tc * per);
                }
                1 => {
                    // The full update on this thread, and Rapier's world step after it.
                    let (mut tf, mut tw) = (0.0f64, 0.0f64);
                    for _ in 0..steps {
                        let t1 = Instant::now();
                        w.update_cars(dt);
                        tf += t1.elapsed().as_secs_f64();
                        let t2 = Instant::now();
                        w.step_physics(dt);
                        tw += t2.elapsed().as_secs_f64();
                    }
                    full.push(tf * per);
                    world.push(tw * per);
                }
                2 => {
                    // The full update with the query reuse (one untimed step after switching
                    // it on: changing a car through the world has its next update check it in
                    // full).
                    set_reuse(&mut w, &ids, REUSE_STEPS);
                    w.step(dt);
                    reuse.push(timed_updates(&mut w, steps, dt, World::update_cars) * per);
                    set_reuse(&mut w, &ids, 0);
                    w.step(dt);
                }
                _ => {
                    // The parallel update as `World::step` runs it (on rayon's threads from
                    // `World::parallel_min_awake` cars awake, on this thread below).
                    #[cfg(feature = "parallel")]
                    parallel
                        .push(timed_updates(&mut w, steps, dt, World::update_cars_parallel) * per);
                }
            }
        }
    }
    let full_reuse_ns = median(&mut reuse);
    #[cfg(feature = "parallel")]
    let full_parallel_ns = Some(median(&mut parallel));
    #[cfg(not(feature = "parallel"))]
    let full_parallel_ns = None;

    // Rapier's controller, same ground, same cars (mass, size, wheel positions).
    let mut p = PhysicsWorld::new();
    add_ground(&mut p, ground, size);
    let c = &spec.spec().chassis;
    let tuning = WheelTuning::default();
    let mut controllers: Vec<DynamicRayCastVehicleController> = spots
        .iter()
        .map(|&pos| {
            // Parked cars may sleep in Rapier too (a driven one never would).
            let body = p.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(pos + Vec3::Y * spec.cg_height())
                    .can_sleep(mix != Mix::Driving),
            );
            let volume = c.length_m * c.width_m * (c.height_m * 0.5);
            p.insert_collider(
                ColliderBuilder::cuboid(c.width_m * 0.5, c.height_m * 0.25, c.length_m * 0.5)
                    .density(spec.mass() / volume),
                Some(body),
            );
            let mut v = DynamicRayCastVehicleController::new(body);
            v.index_forward_axis = 2;
            for corner in gripline::Corner::ALL {
                v.add_wheel(
                    spec.hardpoint(corner),
                    Vec3::NEG_Y,
                    Vec3::X,
                    spec.rest_length(corner),
                    spec.wheel_radius(corner),
                    &tuning,
                );
            }
            v
        })
        .collect();
    let drive = |v: &mut DynamicRayCastVehicleController, drives: bool| {
        for (i, wheel) in v.wheels_mut().iter_mut().enumerate() {
            if drives {
                wheel.engine_force = if i >= 2 { -500.0 } else { 0.0 };
                wheel.steering = if i < 2 { 0.1 } else { 0.0 };
            } else {
                wheel.engine_force = 0.0;
                wheel.brake = if i >= 2 { 500.0 } else { 0.0 };
            }
        }
    };
    let update_all = |p: &mut PhysicsWorld, controllers: &mut [DynamicRayCastVehicleController]| {
        for (i, v) in controllers.iter_mut().enumerate() {
            drive(v, mix.drives(i));
            let q = p.broad_phase.as_query_pipeline_mut(
                p.narrow_phase.query_dispatcher(),
                &mut p.bodies,
                &mut p.colliders,
                QueryFilter::default().exclude_rigid_body(v.chassis),
            );
            v.update_vehicle(dt, q);
        }
    };
    p.integration_parameters.dt = dt;
    for _ in 0..warm_up(mix) {
        update_all(&mut p, &mut controllers);
        p.step();
    }
    let mut rapier = Vec::new();
    for _ in 0..reps {
        let mut t = 0.0f64;
        for _ in 0..steps {
            let t0 = Instant::now();
            update_all(&mut p, &mut controllers);
            t += t0.elapsed().as_secs_f64();
            p.step();
        }
        rapier.push(t * 1e9 / (steps * cars) as f64);
    }
    let spread = |v: &[f64]| {
        (
            v.iter().cloned().fold(f64::MAX, f64::min),
            v.iter().cloned().fold(f64::MIN, f64::max),
        )
    };
    let (fs, rs) = (spread(&full), spread(&rapier));
    let (core_ns, full_ns, world_ns, rapier_ns) = (
        median(&mut core),
        median(&mut full),
        median(&mut world),
        median(&mut rapier),
    );
    Row {
        ground,
        mix,
        cars,
        core_ns,
        full_ns,
        rapier_controller_ns: rapier_ns,
        rapier_world_ns: world_ns,
        full_parallel_ns,
        full_reuse_ns,
        ratio: full_ns / rapier_ns,
        full_spread: fs,
        rapier_spread: rs,
    }
}
