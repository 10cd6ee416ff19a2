//! Cars in a headless Rapier world: settle, drive, steer, hit a wall, push a box, climb terrain, park.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::Vec3;
use gripline::DriverInput;

mod common;
use common::{car, mustang_on_flat, DT};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, WheelCast, World};

fn flat_world(cast: WheelCast) -> (World, CarId) {
    let (mut w, id) = mustang_on_flat(CarOptions {
        wheel_cast: cast,
        ..Default::default()
    });
    w.settle(2.0, DT);
    (w, id)
}

fn run(w: &mut World, id: CarId, input: DriverInput, seconds: f32) {
    w.set_input(id, input);
    for _ in 0..(seconds / DT) as usize {
        w.step(DT);
    }
}

fn pos(w: &World, id: CarId) -> Vec3 {
    w.body(id).translation()
}

#[test]
fn the_car_settles_at_its_ride_height_and_rests_with_every_wheel_cast() {
    for cast in [WheelCast::Ray, WheelCast::Sphere, WheelCast::Cylinder] {
        let (w, id) = flat_world(cast);
        let spec = w.car(id).car().spec().clone();
        let y = pos(&w, id).y;
        assert!(
            (y - spec.cg_height()).abs() < 1e-3,
            "{cast:?}: CoG at {y} m, spec {} m",
            spec.cg_height()
        );
        let v = w.body(id).linvel().length();
        assert!(v < 1e-3, "{cast:?}: still moving at {v} m/s");
        assert_eq!(w.car(id).telemetry().grounded_wheels, 4);
        let up: f32 = w
            .car(id)
            .output()
            .forces
            .suspension
            .iter()
            .map(|f| f.force_world.y)
            .sum();
        assert!(
            (up - spec.mass() * 9.81).abs() < 0.01 * spec.mass() * 9.81,
            "{cast:?}: {up}"
        );
    }
}

#[test]
fn it_drives_straight_without_pulling() {
    let (mut w, id) = flat_world(WheelCast::Ray);
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.6,
            ..Default::default()
        },
        8.0,
    );
    let p = pos(&w, id);
    assert!(p.z < -60.0, "drove forward: {p:?}");
    assert!(
        p.x.abs() < 0.05 * p.z.abs().max(1.0) && p.x.abs() < 0.5,
        "pulled sideways: {p:?}"
    );
    let heading = *w.body(id).rotation() * Vec3::NEG_Z;
    assert!(heading.x.abs() < 0.01);
}

#[test]
fn a_left_steer_turns_left() {
    let (mut w, id) = flat_world(WheelCast::Ray);
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.4,
            ..Default::default()
        },
        2.0,
    );
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.2,
            steer: 0.5,
            ..Default::default()
        },
        2.0,
    );
    assert!(w.body(id).angvel().y > 0.1);
    assert!(pos(&w, id).x < -1.0, "{:?}", pos(&w, id));
}

#[test]
fn a_wall_at_50_kmh_stops_the_car_without_tunnelling() {
    let (mut w, id) = flat_world(WheelCast::Ray);
    // A 1 m thick wall 30 m ahead (−Z).
    w.add_fixed(ColliderBuilder::cuboid(20.0, 2.0, 0.5).translation(Vec3::new(0.0, 2.0, -30.0)));
    w.set_forward_speed(id, 50.0 / 3.6);
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.3,
            ..Default::default()
        },
        4.0,
    );
    let front = pos(&w, id).z - 4.783 / 2.0;
    assert!(
        front > -29.6,
        "the nose went through the wall face at −29.5: {front}"
    );
    assert!(w.body(id).linvel().length() < 3.0);
}

#[test]
fn it_pushes_a_200_kg_box() {
    let (mut w, id) = flat_world(WheelCast::Ray);
    let b = w.add_dynamic_box(Vec3::new(0.0, 0.5, -8.0), Vec3::splat(0.5), 200.0);
    let start = w.physics.bodies[b].translation();
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.5,
            ..Default::default()
        },
        4.0,
    );
    let moved = w.physics.bodies[b].translation() - start;
    assert!(moved.z < -3.0, "the box moved {moved:?}");
}

fn hill_world() -> World {
    // A 200 × 400 m heightfield with a 4 m high, 60 m long bump across the road at z = −60.
    let (nx, nz) = (41usize, 81usize);
    let mut heights = vec![0.0f32; nx * nz];
    for iz in 0..nz {
        let z = -200.0 + 400.0 * iz as f32 / (nz - 1) as f32;
        let h = if (z + 60.0).abs() < 30.0 {
            2.0 * (1.0 + (std::f32::consts::PI * (z + 60.0) / 30.0).cos())
        } else {
            0.0
        };
        for ix in 0..nx {
            heights[ix * nz + iz] = h; // column-major: rows are z, columns x
        }
    }
    let field = rapier3d::parry::utils::Array2::new(nz, nx, heights);
    let mut w = World::new();
    w.add_fixed(ColliderBuilder::heightfield(field, Vec3::new(200.0, 1.0, 400.0)).friction(1.0));
    w
}

#[test]
fn it_drives_over_a_heightfield_hill() {
    let mut w = hill_world();
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::new(0.0, 0.0, 0.0),
        0.0,
        Default::default(),
    );
    w.settle(1.0, DT);
    let mut max_y = 0.0f32;
    w.set_input(
        id,
        DriverInput {
            throttle: 0.5,
            ..Default::default()
        },
    );
    for _ in 0..(20.0 / DT) as usize {
        w.step(DT);
        max_y = max_y.max(pos(&w, id).y);
        if pos(&w, id).z < -95.0 {
            w.set_input(
                id,
                DriverInput {
                    brake: 1.0,
                    ..Default::default()
                },
            );
        }
    }
    let p = pos(&w, id);
    assert!(
        p.z < -95.0 && p.z > -150.0,
        "crossed the hill and stopped: {p:?}"
    );
    assert!(max_y > 3.5, "went over the top: {max_y}");
    assert!(
        p.y < 1.0 && p.y > 0.2,
        "back on flat ground on its wheels: {p:?}"
    );
    let up = *w.body(id).rotation() * Vec3::Y;
    assert!(up.y > 0.95);
}

#[test]
fn it_climbs_a_trimesh_ramp() {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    // A 10 % ramp from z = −10 to −40 rising 3 m, then a flat top.
    let v = vec![
        Vec3::new(-5.0, 0.0, -10.0),
        Vec3::new(5.0, 0.0, -10.0),
        Vec3::new(-5.0, 3.0, -40.0),
        Vec3::new(5.0, 3.0, -40.0),
        Vec3::new(-5.0, 3.0, -80.0),
        Vec3::new(5.0, 3.0, -80.0),
    ];
    let idx = vec![[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]];
    w.add_fixed(ColliderBuilder::trimesh(v, idx).unwrap().friction(1.0));
    let id = w.spawn_car(car("boxster-s-2004"), Vec3::ZERO, 0.0, Default::default());
    w.settle(1.0, DT);
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.4,
            ..Default::default()
        },
        // At 40 % throttle the clutch launch pulls about 0.23 g (0.4 of the torque curve):
        // eight seconds take it over the 30 m ramp.
        8.0,
    );
    run(
        &mut w,
        id,
        DriverInput {
            brake: 1.0,
            ..Default::default()
        },
        3.0,
    );
    let p = pos(&w, id);
    assert!(p.z < -45.0 && p.z > -80.0, "{p:?}");
    assert!((p.y - (3.0 + 0.46)).abs() < 0.1, "on the ramp's top: {p:?}");
}

#[test]
fn parked_on_a_30_percent_grade_it_creeps_under_1_cm_in_60_s() {
    for cast in [WheelCast::Ray, WheelCast::Sphere] {
        let (mut w, id) = common::slope_world(
            &car("mustang-gt-2015"),
            0.0,
            CarOptions {
                wheel_cast: cast,
                ..Default::default()
            },
        );
        let park = DriverInput {
            handbrake: 1.0,
            ..Default::default()
        };
        run(&mut w, id, park, 2.0);
        let start = pos(&w, id);
        run(&mut w, id, park, 60.0);
        let creep = (pos(&w, id) - start).length();
        assert!(creep < 0.01, "{cast:?}: crept {creep} m");
    }
}

fn braking_distance_on(surface: gripline_rapier::SurfaceFriction, friction: f32) -> f32 {
    let mut w = World::new();
    let ground = w.add_fixed(
        ColliderBuilder::cuboid(50.0, 1.0, 500.0)
            .translation(Vec3::new(0.0, -1.0, -400.0))
            .friction(friction),
    );
    let surface = match surface {
        gripline_rapier::SurfaceFriction::Table(_) => {
            gripline_rapier::SurfaceFriction::Table([(ground, friction)].into_iter().collect())
        }
        s => s,
    };
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::ZERO,
        0.0,
        CarOptions {
            surface,
            ..Default::default()
        },
    );
    w.settle(1.0, DT);
    w.set_forward_speed(id, 20.0);
    let z0 = pos(&w, id).z;
    run(
        &mut w,
        id,
        DriverInput {
            brake: 1.0,
            selector: gripline::Selector::Neutral,
            ..Default::default()
        },
        15.0,
    );
    z0 - pos(&w, id).z
}

#[test]
fn grass_and_gravel_grip_less_than_asphalt() {
    use gripline_rapier::SurfaceFriction;
    let asphalt = braking_distance_on(SurfaceFriction::Collider, 1.0);
    let grass = braking_distance_on(SurfaceFriction::Collider, 0.35);
    let gravel = braking_distance_on(SurfaceFriction::Table(Default::default()), 0.55);
    // d = v²/(2·μ·g): the distance scales with 1/friction (load sensitivity aside).
    assert!(
        (grass / asphalt - 1.0 / 0.35).abs() < 0.15 / 0.35,
        "grass {grass} vs asphalt {asphalt}"
    );
    assert!(
        (gravel / asphalt - 1.0 / 0.55).abs() < 0.15 / 0.55,
        "gravel {gravel} vs asphalt {asphalt}"
    );
    // The uniform default ignores the collider's friction.
    let uniform = braking_distance_on(SurfaceFriction::Uniform, 0.35);
    assert!((uniform - asphalt).abs() < 0.02 * asphalt);
}

#[test]
fn the_tyres_push_a_dynamic_plank_backwards() {
    let mut w = World::new();
    // A slippery floor under a free 1000 kg plank the car stands on.
    w.add_fixed(
        ColliderBuilder::cuboid(200.0, 1.0, 200.0)
            .translation(Vec3::new(0.0, -1.0, 0.0))
            .friction(0.0),
    );
    let plank = w
        .physics
        .insert_body(RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.1, 0.0)));
    // Zero collider friction (Rapier averages the pair); the tyres use the uniform surface factor.
    w.physics.insert_collider(
        ColliderBuilder::cuboid(5.0, 0.1, 20.0)
            .density(1000.0 / 80.0)
            .friction(0.0),
        Some(plank),
    );
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::new(0.0, 0.2, 5.0),
        0.0,
        Default::default(),
    );
    w.settle(1.0, DT);
    run(
        &mut w,
        id,
        DriverInput {
            throttle: 0.5,
            ..Default::default()
        },
        1.5,
    );
    let v = w.physics.bodies[plank].linvel();
    assert!(
        v.z > 0.5,
        "the plank moves backwards (+Z) under the driven wheels: {v:?}"
    );
    assert!(w.body(id).linvel().z < -1.0);
}

#[test]
fn a_trimesh_wound_the_wrong_way_still_carries_the_car() {
    // A road mesh whose triangles face down still gives normals toward the wheels (Rapier casts
    // rays against both faces); a demo road was built that way once.
    let mut w = World::new();
    let v = vec![
        Vec3::new(-20.0, 0.0, 20.0),
        Vec3::new(20.0, 0.0, 20.0),
        Vec3::new(-20.0, 0.0, -20.0),
        Vec3::new(20.0, 0.0, -20.0),
    ];
    // Clockwise seen from above: the face normals point down.
    w.add_fixed(
        ColliderBuilder::trimesh(v, vec![[0, 2, 1], [1, 2, 3]])
            .unwrap()
            .friction(1.0),
    );
    let id = w.spawn_car(car("mustang-gt-2015"), Vec3::ZERO, 0.0, Default::default());
    w.settle(2.0, DT);
    let spec = w.car(id).car().spec().clone();
    assert_eq!(w.car(id).telemetry().grounded_wheels, 4);
    assert!(
        (pos(&w, id).y - spec.cg_height()).abs() < 0.01,
        "{:?}",
        pos(&w, id)
    );
}
