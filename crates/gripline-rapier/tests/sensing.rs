//! The wheel casts share one broad-phase query per car: they must find exactly what four
//! separate world casts find, on every kind of ground, with dynamic props under the wheels and
//! in clutter (where sensing falls back to world casts); and the parallel update must give the
//! same bits as the sequential one.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::{Quat, Vec3};
use gripline::{Corner, DriverInput};

mod common;
use common::{car, DT};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{
    chassis_box, sense_wheels, CarId, CarOptions, WheelHits, World, SOFT_CCD_MAX_M,
};

/// What four independent world ray casts find for a car: (collider, distance, normal) per wheel.
fn reference(w: &World, id: CarId) -> [Option<(ColliderHandle, f32, Vec3)>; 4] {
    let p = &w.physics;
    let c = w.car(id);
    let spec = c.car().spec();
    let rb = &p.bodies[c.body()];
    let rot: Quat = *rb.rotation();
    let q = w.query_pipeline().with_filter(
        QueryFilter::default()
            .exclude_rigid_body(c.body())
            .exclude_sensors(),
    );
    Corner::ALL.map(|corner| {
        let origin = rb.translation() + rot * spec.hardpoint(corner);
        let ray = Ray::new(origin, rot * Vec3::NEG_Y);
        q.cast_ray_and_get_normal(&ray, spec.ray_length(corner), true)
            .map(|(h, hit)| (h, hit.time_of_impact, hit.normal))
    })
}

/// What `sense_wheels` finds for a car now (without a query cache: exact).
fn sense_hits(w: &World, id: CarId) -> WheelHits {
    let p = &w.physics;
    let c = w.car(id);
    let q = w.query_pipeline();
    sense_wheels(
        c.car().spec(),
        c.body(),
        c.options(),
        &p.bodies,
        &p.colliders,
        &q,
        p.gravity,
        None,
    )
    .1
}

fn sensed(w: &World, id: CarId) -> [Option<(ColliderHandle, f32, Vec3)>; 4] {
    sense_hits(w, id)
        .wheels
        .map(|h| h.map(|h| (h.collider, h.contact.distance_m, h.contact.normal_world)))
}

fn assert_same(w: &World, id: CarId, what: &str) {
    let (a, b) = (sensed(w, id), reference(w, id));
    for i in 0..4 {
        match (a[i], b[i]) {
            (None, None) => {}
            (Some(x), Some(y)) => {
                assert_eq!(x.0, y.0, "{what}: wheel {i} hit another collider");
                assert!(
                    (x.1 - y.1).abs() < 1e-6,
                    "{what}: wheel {i} {} vs {}",
                    x.1,
                    y.1
                );
                assert!((x.2 - y.2).length() < 1e-6, "{what}: wheel {i} normal");
            }
            _ => panic!(
                "{what}: wheel {i}: shared query {:?}, world casts {:?}",
                a[i], b[i]
            ),
        }
    }
}

/// An n × n heightfield 40 m square, its heights row by row, at `at`.
fn heightfield(n: usize, heights: Vec<f32>, at: Vec3) -> ColliderBuilder {
    ColliderBuilder::heightfield(
        gripline_rapier::rapier3d::parry::utils::Array2::new(n, n, heights),
        Vec3::new(40.0, 1.0, 40.0),
    )
    .translation(at)
}

/// Eighty thin fixed tiles under and around a car standing at x: more colliders in the region
/// its wheels reach than one shared query keeps.
fn add_tiles(w: &mut World, x0: f32) {
    for i in 0..80 {
        let (x, z) = ((i % 10) as f32 * 0.2 - 1.0, (i / 10) as f32 * 0.5 - 2.0);
        w.add_fixed(
            ColliderBuilder::cuboid(0.09, 0.01, 0.24).translation(Vec3::new(x0 + x, 0.01, z)),
        );
    }
}

#[test]
fn the_shared_query_finds_what_four_world_casts_find() {
    let mut w = World::new();
    w.add_ground_cuboid(400.0, 400.0, 2.0);
    // A heightfield patch, a dynamic plank under one wheel and a sensor that must be ignored.
    let n = 33;
    let h: Vec<f32> = (0..n * n)
        .map(|i| 0.3 * ((i % n) as f32 * 0.4).sin() * ((i / n) as f32 * 0.3).cos() + 0.35)
        .collect();
    w.add_fixed(heightfield(n, h, Vec3::new(60.0, 0.0, 0.0)));
    let plank = w.add_dynamic_box(
        Vec3::new(-40.0, 0.05, -1.3),
        Vec3::new(1.0, 0.05, 0.6),
        30.0,
    );
    w.add_fixed(
        ColliderBuilder::cuboid(3.0, 1.0, 3.0)
            .sensor(true)
            .translation(Vec3::new(0.0, 0.3, 40.0)),
    );
    let spec = car("mustang-gt-2015");
    let ids = [
        w.spawn_car(spec.clone(), Vec3::ZERO, 0.0, CarOptions::default()),
        w.spawn_car(
            spec.clone(),
            Vec3::new(60.0, 0.7, 0.0),
            0.4,
            CarOptions::default(),
        ),
        w.spawn_car(
            spec.clone(),
            Vec3::new(-40.0, 0.1, 0.0),
            0.0,
            CarOptions::default(),
        ),
        w.spawn_car(
            spec.clone(),
            Vec3::new(0.0, 0.0, 40.0),
            0.0,
            CarOptions::default(),
        ),
    ];
    w.settle(1.0, DT);
    let on_plank = sensed(&w, ids[2])
        .iter()
        .flatten()
        .filter(|h| w.physics.colliders[h.0].parent() == Some(plank))
        .count();
    assert_eq!(on_plank, 2, "the front wheels stand on the plank");
    for (k, &id) in ids.iter().enumerate() {
        assert_same(&w, id, &format!("car {k} at rest"));
        w.set_input(
            id,
            DriverInput {
                throttle: 0.4,
                steer: 0.3,
                ..Default::default()
            },
        );
    }
    for step in 0..240 {
        w.step(DT);
        if step % 20 == 0 {
            for (k, &id) in ids.iter().enumerate() {
                assert_same(&w, id, &format!("car {k}, step {step}"));
            }
        }
    }
}

#[test]
fn in_clutter_sensing_falls_back_to_world_casts_and_still_agrees() {
    let mut w = World::new();
    w.add_ground_cuboid(200.0, 200.0, 2.0);
    add_tiles(&mut w, 0.0);
    let id = w.spawn_car(
        car("boxster-s-2004"),
        Vec3::new(0.0, 0.02, 0.0),
        0.0,
        CarOptions::default(),
    );
    w.settle(1.0, DT);
    // The region the wheels reach holds more colliders than the shared query keeps.
    let q = w
        .query_pipeline()
        .with_filter(QueryFilter::default().exclude_rigid_body(w.car(id).body()));
    let region = Aabb::new(Vec3::new(-0.7, -0.5, -1.2), Vec3::new(0.7, 0.4, 1.2));
    assert!(q.intersect_aabb_conservative(region).count() > 16);
    assert_same(&w, id, "cluttered");
    assert_eq!(w.car(id).telemetry().grounded_wheels, 4);
}

#[cfg(feature = "parallel")]
#[test]
fn the_parallel_update_is_bit_identical_to_the_sequential_one() {
    // More cars than the parallel update's runs (`PARALLEL_CHUNKS`), every other one parked,
    // so the runs hold several cars and the dormant ones are passed over on both paths.
    let n = gripline_rapier::PARALLEL_CHUNKS * 2 + 3;
    let build = || {
        let mut w = World::new();
        w.add_ground_cuboid(400.0, 400.0, 2.0);
        let spec = car("boxster-s-2004");
        for i in 0..n {
            let id = w.spawn_car(
                spec.clone(),
                Vec3::new((i % 12) as f32 * 8.0, 0.0, (i / 12) as f32 * 8.0),
                0.0,
                CarOptions::default(),
            );
            w.set_input(
                id,
                if i % 2 == 0 {
                    DriverInput {
                        throttle: 0.6,
                        steer: 0.05 * (i % 5) as f32,
                        ..Default::default()
                    }
                } else {
                    DriverInput {
                        handbrake: 1.0,
                        ..Default::default()
                    }
                },
            );
        }
        w
    };
    let (mut a, mut b) = (build(), build());
    // The parallel path whatever the number of cars awake.
    b.parallel_min_awake = 0;
    for _ in 0..150 {
        a.update_cars(DT);
        a.step_physics(DT);
        b.update_cars_parallel(DT);
        b.step_physics(DT);
    }
    let dormant = b.cars().iter().filter(|c| c.was_dormant()).count();
    assert!(dormant > n / 3, "only {dormant} of {n} cars dormant");
    for (ca, cb) in a.cars().iter().zip(b.cars()) {
        let (pa, pb) = (&a.physics.bodies[ca.body()], &b.physics.bodies[cb.body()]);
        assert_eq!(pa.translation(), pb.translation());
        assert_eq!(pa.linvel(), pb.linvel());
        assert_eq!(ca.car().state(), cb.car().state());
        assert_eq!(ca.was_dormant(), cb.was_dormant());
    }
}

#[test]
fn query_reuse_on_fixed_ground_gives_the_same_drive_bit_for_bit() {
    let build = |reuse: u32| {
        let mut w = World::new();
        w.add_ground_cuboid(600.0, 600.0, 2.0);
        let id = w.spawn_car(
            car("mustang-gt-2015"),
            Vec3::ZERO,
            0.0,
            CarOptions {
                query_reuse_steps: reuse,
                ..Default::default()
            },
        );
        w.set_input(
            id,
            DriverInput {
                throttle: 0.7,
                steer: 0.2,
                ..Default::default()
            },
        );
        (w, id)
    };
    let ((mut a, ia), (mut b, ib)) = (build(0), build(8));
    for _ in 0..600 {
        a.step(DT);
        b.step(DT);
    }
    assert_eq!(a.body(ia).translation(), b.body(ib).translation());
    assert_eq!(a.car(ia).car().state(), b.car(ib).car().state());
    assert!(a.car(ia).telemetry().speed_m_s > 5.0, "the car drove");
}

#[test]
fn with_query_reuse_a_collider_appearing_under_a_wheel_is_felt_after_exactly_the_reuse_steps() {
    const REUSE: u32 = 4;
    let mut w = World::new();
    w.add_ground_cuboid(200.0, 200.0, 2.0);
    let spec = car("mustang-gt-2015");
    let fl = spec.hardpoint(Corner::FrontLeft);
    let id = w.spawn_car(
        spec,
        Vec3::ZERO,
        0.0,
        CarOptions {
            query_reuse_steps: REUSE,
            // Sensing every step, as a car does until it rests (a resting car senses afresh
            // once when colliders change: `rest.rs`).
            rest: false,
            ..Default::default()
        },
    );
    w.settle(1.0, DT);
    // Start the reuse afresh: this step gathers and keeps the colliders around the car.
    w.car_mut(id).set_query_reuse_steps(REUSE);
    w.step(DT);
    // A fixed plate 3 cm thick appears under the front-left wheel. The kept colliders are
    // reused for REUSE more steps (the plate unseen: the reuse really happens), and the query
    // after them finds it (the delay is bounded).
    let plate = w.add_fixed(
        ColliderBuilder::cuboid(0.3, 0.015, 0.3).translation(Vec3::new(fl.x, 0.015, fl.z)),
    );
    let mut felt = None;
    for step in 1..=(REUSE + 3) {
        w.step(DT);
        if w.car(id).hits()[0].is_some_and(|h| h.collider == plate) {
            felt = Some(step);
            break;
        }
    }
    assert_eq!(
        felt,
        Some(REUSE + 1),
        "the plate was first felt at step {felt:?}"
    );
    // And the exact default feels it at the first step.
    let mut w = World::new();
    w.add_ground_cuboid(200.0, 200.0, 2.0);
    let id = w.spawn_car(
        car("mustang-gt-2015"),
        Vec3::ZERO,
        0.0,
        CarOptions::default(),
    );
    w.settle(1.0, DT);
    let plate = w.add_fixed(
        ColliderBuilder::cuboid(0.3, 0.015, 0.3).translation(Vec3::new(fl.x, 0.015, fl.z)),
    );
    w.step(DT);
    assert!(w.car(id).hits()[0].is_some_and(|h| h.collider == plate));
}

/// Whether a world cast finds a wall ahead of a car, as [`WheelHits::wall_ahead`] is defined:
/// a ray from the centre of gravity along the velocity in the body's ground plane, as long as
/// the body's half-diagonal plus `SOFT_CCD_MAX_M`, above 5 m/s, hitting a surface more than
/// 45° from the body's up axis. Also returns whether the ray hit anything.
fn wall_reference(w: &World, id: CarId) -> (bool, bool) {
    let c = w.car(id);
    let rb = &w.physics.bodies[c.body()];
    let up = *rb.rotation() * Vec3::Y;
    let v = rb.linvel();
    let along = v - up * v.dot(up);
    let speed = along.length();
    if speed <= 5.0 {
        return (false, false);
    }
    let (half, centre) = chassis_box(c.car().spec(), c.options().ground_clearance);
    let reach = half.length() + centre.length() + SOFT_CCD_MAX_M;
    let q = w.query_pipeline().with_filter(
        QueryFilter::default()
            .exclude_rigid_body(c.body())
            .exclude_sensors(),
    );
    let hit = q.cast_ray_and_get_normal(&Ray::new(rb.translation(), along / speed), reach, true);
    (
        hit.is_some_and(|(_, h)| h.normal.dot(up).abs() < std::f32::consts::FRAC_1_SQRT_2),
        hit.is_some(),
    )
}

#[test]
fn the_wall_ray_among_the_shared_candidates_finds_what_a_world_cast_finds() {
    // The soft-CCD ray is cast against the colliders gathered for the wheels (its segment is
    // in their region), or by a world cast in clutter: it must find what one world cast finds,
    // before walls of every kind, a slope that is no wall, and nothing.
    let mut w = World::new();
    w.add_ground_cuboid(600.0, 600.0, 2.0);
    // Each site: a car at x heading −Z toward something whose near face is at z = −10.
    let face = -10.0;
    let wall =
        |x: f32| ColliderBuilder::cuboid(3.0, 1.0, 0.3).translation(Vec3::new(x, 1.0, face - 0.3));
    w.add_fixed(wall(0.0));
    // A trimesh box.
    let (lo, hi) = (Vec3::new(57.0, 0.0, face - 0.6), Vec3::new(63.0, 2.0, face));
    let corners: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new(
                if k & 1 == 0 { lo.x } else { hi.x },
                if k & 2 == 0 { lo.y } else { hi.y },
                if k & 4 == 0 { lo.z } else { hi.z },
            )
        })
        .collect();
    let faces = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    w.add_fixed(ColliderBuilder::trimesh(corners, faces).unwrap());
    // A heightfield pit, 2 m deep with 1 m wide sides (63°), the car in it.
    let n = 41;
    let heights: Vec<f32> = (0..n * n)
        .map(|k| {
            let (r, c) = ((k / n) as i32 - 20, (k % n) as i32 - 20);
            if r.abs() <= 10 && c.abs() <= 10 {
                0.0
            } else {
                2.0
            }
        })
        .collect();
    w.add_fixed(heightfield(n, heights, Vec3::new(120.0, 0.001, 0.0)));
    // A dynamic crate, another car broadside, a gentle ramp (hit, but no wall), clutter (the
    // wheels' region holds more colliders than the shared query keeps: world casts) with a wall.
    w.add_dynamic_box(
        Vec3::new(180.0, 1.0, face - 0.5),
        Vec3::new(2.0, 1.0, 0.5),
        400.0,
    );
    let spec = car("mustang-gt-2015");
    w.spawn_car(
        spec.clone(),
        Vec3::new(240.0, 0.0, face - 1.0),
        std::f32::consts::FRAC_PI_2,
        CarOptions::default(),
    );
    w.add_ramp(Vec3::new(300.0, 0.0, face), 6.0, 12.0, 4.0);
    w.add_fixed(wall(360.0));
    add_tiles(&mut w, 360.0);
    let sites = [
        ("cuboid", 0.0),
        ("trimesh", 60.0),
        ("heightfield", 120.0),
        ("dynamic", 180.0),
        ("car", 240.0),
        ("ramp", 300.0),
        ("clutter", 360.0),
    ];
    let ids: Vec<CarId> = sites
        .iter()
        .map(|&(_, x)| {
            w.spawn_car(
                spec.clone(),
                Vec3::new(x, 0.0, 0.0),
                0.0,
                CarOptions::default(),
            )
        })
        .collect();
    w.refresh_queries();
    let ride = w.body(ids[0]).translation().y;
    for (&(name, x), &id) in sites.iter().zip(&ids) {
        let (mut walls, mut clear, mut hits) = (0, 0, 0);
        for k in 0..=16 {
            let z = face + 2.0 + 0.5 * k as f32;
            for speed in [3.0, 15.0, 40.0] {
                let body = w.car(id).body();
                let rb = w.physics.bodies.get_mut(body).unwrap();
                rb.set_translation(Vec3::new(x, ride, z), true);
                rb.set_linvel(Vec3::new(0.3, 0.0, -speed), true);
                w.refresh_queries();
                let sensed = sense_hits(&w, id);
                let (wall_ahead, hit) = wall_reference(&w, id);
                assert_eq!(
                    sensed.wall_ahead,
                    wall_ahead,
                    "{name}: {} m from the face at {speed} m/s",
                    z - face
                );
                walls += wall_ahead as u32;
                clear += (!wall_ahead && speed > 5.0) as u32;
                hits += hit as u32;
            }
        }
        println!("{name}: {walls} walls, {clear} clear, {hits} hits of 51 casts");
        if name == "ramp" {
            assert!(walls == 0 && hits > 0, "ramp: {walls} walls, {hits} hits");
        } else {
            assert!(
                walls > 4 && clear > 4,
                "{name}: {walls} walls, {clear} clear"
            );
        }
    }
}
