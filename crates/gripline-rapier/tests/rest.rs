//! The rest state (issue 16): a parked car that nothing disturbs stops costing a step, and wakes
//! within one step when it is driven, touched, or its ground moves.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{car, DT};
use glam::Vec3;
use gripline::DriverInput;
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, World};

fn handbrake() -> DriverInput {
    DriverInput {
        handbrake: 1.0,
        ..Default::default()
    }
}

/// A car parked on a flat cuboid with the handbrake on, stepped for `seconds`.
fn parked(seconds: f32) -> (World, CarId) {
    let (w, id, _) = parked_on_ground(seconds);
    (w, id)
}

/// A Mustang on a flat cuboid with `input`, not stepped yet, and the ground's collider.
fn on_flat_ground(input: DriverInput) -> (World, CarId, ColliderHandle) {
    let mut w = World::new();
    let ground = w.add_ground_cuboid(400.0, 400.0, 2.0);
    w.refresh_queries();
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::ZERO,
        0.0,
        CarOptions::default(),
    );
    w.set_input(id, input);
    (w, id, ground)
}

/// [`parked`], with the ground's collider.
fn parked_on_ground(seconds: f32) -> (World, CarId, ColliderHandle) {
    let (mut w, id, ground) = on_flat_ground(handbrake());
    for _ in 0..(seconds / DT) as usize {
        w.step(DT);
    }
    (w, id, ground)
}

#[test]
fn a_parked_car_comes_to_rest_sleeps_and_is_skipped_without_moving() {
    let (mut w, id) = parked(3.0);
    assert!(w.car(id).car().is_at_rest(), "not at rest after 3 s");
    assert!(w.body(id).is_sleeping(), "the body is not asleep");
    let before = *w.body(id).position();
    let telemetry = *w.car(id).telemetry();
    for _ in 0..600 {
        w.step(DT);
        assert!(w.car(id).was_dormant());
    }
    assert_eq!(*w.body(id).position(), before, "a dormant car moved");
    assert_eq!(*w.car(id).telemetry(), telemetry);
    // Resting on its springs at ride height, all four wheels down and loaded.
    assert_eq!(telemetry.grounded_wheels, 4);
    let load: f32 = telemetry.wheels.iter().map(|w| w.load_n).sum();
    let weight = w.car(id).car().spec().mass() * gripline::STANDARD_GRAVITY;
    assert!(
        (load / weight - 1.0).abs() < 0.02,
        "load {load} N, weight {weight} N"
    );
}

#[test]
fn a_resting_car_wakes_within_one_step_when_driven() {
    let (mut w, id) = parked(3.0);
    assert!(w.car(id).car().is_at_rest());
    w.set_input(
        id,
        DriverInput {
            throttle: 0.5,
            selector: gripline::Selector::Drive,
            ..Default::default()
        },
    );
    w.step(DT);
    assert!(!w.car(id).was_dormant() && !w.car(id).car().is_at_rest());
    assert!(!w.body(id).is_sleeping());
    let z0 = w.body(id).translation().z;
    for _ in 0..60 {
        w.step(DT);
    }
    assert!(
        z0 - w.body(id).translation().z > 1.0,
        "the car did not drive off"
    );
}

#[test]
fn a_resting_car_wakes_within_one_step_when_touched() {
    let (mut w, id) = parked(3.0);
    assert!(w.body(id).is_sleeping());
    // A 300 kg ball rolled at the car's side at 5 m/s.
    let p = w.body(id).translation();
    let ball = w.physics.insert_body(
        RigidBodyBuilder::dynamic()
            .translation(p + Vec3::new(3.0, 0.2, 0.0))
            .linvel(Vec3::new(-5.0, 0.0, 0.0)),
    );
    w.physics
        .insert_collider(ColliderBuilder::ball(0.4).density(1100.0), Some(ball));
    w.refresh_queries();
    let mut woke = None;
    for step in 0..120 {
        w.step(DT);
        if !w.car(id).car().is_at_rest() {
            woke.get_or_insert(step);
        }
    }
    let woke = woke.expect("the car never woke");
    eprintln!("woke at step {woke}");
    // The ball reaches the car's side in about (3 − 0.4 − 0.96)/5 s ≈ 20 steps.
    assert!((10..=30).contains(&woke), "woke at step {woke}");
    let moved = (w.body(id).translation() - p).length();
    assert!(moved > 0.002, "the knock moved the car {moved} m");
}

#[test]
fn a_resting_car_wakes_within_one_step_when_its_ground_moves() {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    let platform = w.physics.insert_body(
        RigidBodyBuilder::kinematic_velocity_based().translation(Vec3::new(0.0, 0.3, 0.0)),
    );
    w.physics.insert_collider(
        ColliderBuilder::cuboid(6.0, 0.15, 6.0)
            .translation(Vec3::new(0.0, -0.15, 0.0))
            .friction(1.0),
        Some(platform),
    );
    w.refresh_queries();
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::new(0.0, 0.3, 0.0),
        0.0,
        CarOptions::default(),
    );
    w.set_input(id, handbrake());
    for _ in 0..(3.0 / DT) as usize {
        w.step(DT);
    }
    assert!(
        w.car(id).car().is_at_rest(),
        "not at rest on a still platform"
    );
    assert!(w.physics.bodies[platform].is_sleeping() && w.body(id).is_sleeping());
    assert!(w.car(id).was_dormant());
    w.physics.bodies[platform].set_linvel(Vec3::new(0.0, 0.0, -0.5), true);
    w.step(DT);
    assert!(
        !w.car(id).was_dormant(),
        "still dormant on a moving platform"
    );
    assert!(!w.car(id).car().is_at_rest());
    for _ in 0..120 {
        w.step(DT);
    }
    // It rides along: 2 s at 0.5 m/s.
    let v = w.body(id).linvel();
    assert!((v.z + 0.5).abs() < 0.02, "car velocity {v}");
}

#[test]
fn a_collider_appearing_under_a_resting_car_is_felt_at_the_next_step() {
    let (mut w, id) = parked(3.0);
    assert!(w.car(id).was_dormant());
    let fl = w
        .car(id)
        .car()
        .spec()
        .hardpoint(gripline::Corner::FrontLeft);
    let p = w.body(id).translation();
    // A 3 cm plate under the front-left wheel, added through the world.
    let plate = w.add_fixed(
        ColliderBuilder::cuboid(0.3, 0.015, 0.3).translation(Vec3::new(
            p.x + fl.x,
            0.015,
            p.z + fl.z,
        )),
    );
    w.step(DT);
    assert!(!w.car(id).was_dormant());
    assert!(
        w.car(id).hits()[0].is_some_and(|h| h.collider == plate),
        "the plate was not felt"
    );
    assert!(
        !w.car(id).car().is_at_rest(),
        "a changed contact wakes the car"
    );
    // Elsewhere, a new collider costs a resting car one sense and no wake-up.
    let (mut w, id) = parked(3.0);
    let before = *w.body(id).position();
    w.add_fixed(ColliderBuilder::cuboid(1.0, 1.0, 1.0).translation(Vec3::new(50.0, 1.0, 50.0)));
    w.step(DT);
    assert!(!w.car(id).was_dormant() && w.car(id).car().is_at_rest());
    assert!(w.body(id).is_sleeping(), "a car still at rest stays asleep");
    w.step(DT);
    assert!(w.car(id).was_dormant());
    assert_eq!(*w.body(id).position(), before);
}

#[test]
fn a_dormant_car_in_a_world_wakes_when_changed_through_car_mut_or_its_ground_goes() {
    // The world passes over a dormant car without reading it: the same input sent every step
    // (what a game does) keeps it dormant, a change made through `car_mut` (which the world
    // cannot see) and its ground taken away each end that at the next update.
    let (mut w, id) = parked(3.0);
    assert!(w.car(id).was_dormant());
    for _ in 0..60 {
        w.set_input(id, handbrake());
        w.step(DT);
        assert!(w.car(id).was_dormant(), "the same input woke the car");
    }
    let throttle = DriverInput {
        throttle: 0.6,
        ..Default::default()
    };
    w.car_mut(id).set_input(throttle);
    let z = w.body(id).translation().z;
    w.step(DT);
    assert!(!w.car(id).was_dormant() && !w.car(id).car().is_at_rest());
    for _ in 0..60 {
        w.step(DT);
    }
    assert!(
        w.body(id).translation().z < z - 0.5,
        "driven through car_mut, the car did not move off"
    );

    // The ground removed from the Rapier world directly, without `refresh_queries`.
    let (mut w, id, ground) = parked_on_ground(3.0);
    assert!(w.car(id).was_dormant());
    w.physics.remove_collider(ground);
    w.step(DT);
    assert!(
        !w.car(id).was_dormant(),
        "a car whose ground went stayed dormant"
    );
    for _ in 0..30 {
        w.step(DT);
    }
    assert!(
        w.body(id).translation().y < -0.5,
        "with its ground gone the car did not fall: y = {}",
        w.body(id).translation().y
    );
}

#[test]
fn cars_woken_through_the_world_count_as_awake_before_the_next_update() {
    // A mass wake (every parked car driven at once) must reach the next update's choice of
    // threads: it counted only the cars the last update found awake, so the first update of a
    // city's cars all driven off at once ran on one thread.
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    w.refresh_queries();
    let ids: Vec<CarId> = (0..5)
        .map(|k| {
            let at = Vec3::new(8.0 * k as f32, 0.0, 0.0);
            let id = w.spawn_car(car("mustang-gt-2015"), at, 0.0, CarOptions::default());
            w.set_input(id, handbrake());
            id
        })
        .collect();
    assert_eq!(w.cars_awake(), 5, "spawned cars are awake");
    for _ in 0..(3.0 / DT) as usize {
        w.step(DT);
    }
    assert!(ids.iter().all(|&id| w.car(id).was_dormant()));
    assert_eq!(w.cars_awake(), 0, "parked cars counted awake");
    // The same input keeps them dormant and uncounted; a new one wakes each once.
    for &id in &ids {
        w.set_input(id, handbrake());
    }
    assert_eq!(w.cars_awake(), 0);
    let throttle = DriverInput {
        throttle: 0.5,
        ..Default::default()
    };
    for &id in &ids[..3] {
        w.set_input(id, throttle);
        w.set_input(id, throttle);
    }
    w.car_mut(ids[3]);
    w.car_mut(ids[3]);
    assert_eq!(
        w.cars_awake(),
        4,
        "cars woken through the world not counted"
    );
    w.step(DT);
    // Counted again by the update: the three driven; the one reached through `car_mut` was
    // checked in full, found nothing changed and is dormant again.
    assert_eq!(w.cars_awake(), 3);
    assert!(w.car(ids[3]).was_dormant() && !w.car(ids[0]).was_dormant());
    w.refresh_queries();
    assert_eq!(w.cars_awake(), 5, "a refresh rechecks every car");
}

#[test]
fn settling_the_world_hands_a_resting_car_its_input_back() {
    // `World::settle` steps in neutral and then restores each car's input: a car that came to
    // rest meanwhile must drive off with it, not stay dormant.
    let (mut w, id, _) = on_flat_ground(DriverInput {
        throttle: 0.6,
        ..Default::default()
    });
    w.settle(3.0, DT);
    assert!(w.car(id).car().is_at_rest(), "not at rest after settling");
    let z = w.body(id).translation().z;
    for _ in 0..60 {
        w.step(DT);
    }
    assert!(
        w.body(id).translation().z < z - 0.5,
        "the car did not drive off after settling"
    );
}
