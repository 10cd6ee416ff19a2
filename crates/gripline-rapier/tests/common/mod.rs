//! What the integration tests of gripline-rapier share: the car files and the usual time step.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use glam::{Quat, Vec3};
use gripline::{load_car_file, ValidCarSpec};
use gripline_rapier::rapier3d::prelude::*;
use gripline_rapier::{CarId, CarOptions, World};

/// The usual time step (s).
pub const DT: f32 = 1.0 / 60.0;

/// A car of `cars/` by its file stem, e.g. `mustang-gt-2015`.
pub fn car(name: &str) -> ValidCarSpec {
    load_car_file(format!(
        "{}/../../cars/{name}.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Every car of `cars/`, as (file name, spec), sorted by name.
pub fn cars() -> Vec<(String, ValidCarSpec)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../cars");
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                load_car_file(&p).unwrap(),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

/// A Mustang at the origin of a flat 2 km square cuboid, not stepped yet.
pub fn mustang_on_flat(options: CarOptions) -> (World, CarId) {
    let mut w = World::new();
    w.add_ground_cuboid(2000.0, 2000.0, 2.0);
    let id = w.spawn_car(car("mustang-gt-2015"), Vec3::ZERO, 0.0, options);
    (w, id)
}

/// A 30 % grade rising toward −Z (friction 1) with the car resting on it, heading `yaw` from
/// uphill.
pub fn slope_world(spec: &ValidCarSpec, yaw: f32, options: CarOptions) -> (World, CarId) {
    let mut w = World::new();
    let rot = Quat::from_rotation_x(0.3f32.atan());
    w.add_fixed(
        ColliderBuilder::cuboid(150.0, 1.0, 150.0)
            .rotation(rot.to_scaled_axis())
            .translation(rot * Vec3::new(0.0, -1.0, 0.0))
            .friction(1.0),
    );
    let id = w.spawn_car_oriented(
        spec.clone(),
        Vec3::ZERO,
        rot * Quat::from_rotation_y(yaw),
        options,
    );
    (w, id)
}
