//! The demo's world: mountain terrain, a road with hairpins, crests and banked corners, guard
//! rails and rocks, and a flat test area with cones, ramps, bumps and boxes.

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

use crate::physics::Physics;

/// Terrain size (m) and grid resolution.
const SIZE: f32 = 800.0;
const CELLS: usize = 160;
/// Road half width (m).
pub const ROAD_HALF: f32 = 4.5;

/// The road's centre line, for resets and the autodrive.
#[derive(Resource, Clone)]
pub struct Road {
    /// Centre-line samples (m), every ~2 m, with the road surface height in y.
    pub points: Vec<Vec3>,
}

impl Road {
    /// Nearest sample index to a point (horizontal distance).
    pub fn nearest(&self, p: Vec3) -> usize {
        let mut best = (f32::MAX, 0);
        for (i, q) in self.points.iter().enumerate() {
            let d = (q.x - p.x).powi(2) + (q.z - p.z).powi(2);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }
    /// Tangent (unit, horizontal) at a sample.
    pub fn tangent(&self, i: usize) -> Vec3 {
        let a = self.points[i.saturating_sub(1)];
        let b = self.points[(i + 1).min(self.points.len() - 1)];
        let t = b - a;
        Vec3::new(t.x, 0.0, t.z).normalize_or(Vec3::NEG_Z)
    }
}

/// Where cars start: on the flat test area, facing the road (−Z).
pub const START: Vec3 = Vec3::new(0.0, 0.0, 330.0);
/// The headless lap start begins at the first road point north of this (before the first bend).
pub const ROAD_START: Vec3 = Vec3::new(0.0, 0.0, 205.0);

/// The terrain's height (m) before the road and the test area are cut in. Its maths is the
/// `libm` crate's, as everywhere in gripline's physics: the platform's `sin` (glibc natively,
/// Rust's libm in the browser) gave a heightfield whose digest differed between the two.
fn raw_height(x: f32, z: f32) -> f32 {
    let ridge = 55.0 * libm::sinf(x / 170.0) * libm::cosf(z / 210.0);
    let hills = 18.0 * libm::sinf((x + z) / 70.0) + 9.0 * libm::cosf((x - 2.0 * z) / 45.0);
    let valley = -30.0 * libm::expf(-((x + 120.0) * (x + 120.0)) / 9000.0);
    let bowl = 0.00012 * (x * x + z * z);
    ridge + hills + valley + 40.0 + bowl * 80.0
}

/// Catmull-Rom through the waypoints, sampled about every `step` metres.
fn spline(points: &[Vec2], step: f32) -> Vec<Vec2> {
    let mut out = Vec::new();
    for i in 0..points.len() - 1 {
        let p0 = points[i.saturating_sub(1)];
        let p1 = points[i];
        let p2 = points[i + 1];
        let p3 = points[(i + 2).min(points.len() - 1)];
        let n = ((p2 - p1).length() / step).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f32 / n as f32;
            let t2 = t * t;
            let t3 = t2 * t;
            out.push(
                0.5 * ((2.0 * p1)
                    + (-p0 + p2) * t
                    + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
                    + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t3),
            );
        }
    }
    out.push(*points.last().unwrap_or(&Vec2::ZERO));
    out
}

/// Builds the road centre line: leaves the test area north, climbs the mountain in hairpins.
fn road_line() -> Vec<Vec3> {
    let way: Vec<Vec2> = [
        (0.0, 300.0),
        (0.0, 240.0),
        (10.0, 170.0),
        (60.0, 120.0),
        (150.0, 110.0),
        (210.0, 60.0),
        (200.0, 0.0),
        (120.0, -20.0),
        (40.0, -10.0),
        (-30.0, -40.0),
        (-40.0, -100.0),
        (20.0, -150.0),
        (120.0, -160.0),
        (200.0, -200.0),
        (190.0, -260.0),
        (100.0, -280.0),
        (-20.0, -270.0),
        (-140.0, -230.0),
        (-230.0, -150.0),
        (-260.0, -50.0),
    ]
    .iter()
    .map(|&(x, z)| Vec2::new(x, z))
    .collect();
    let flat = spline(&way, 2.0);
    // Road height: the terrain along the line, smoothed so grades stay drivable.
    let raw: Vec<f32> = flat.iter().map(|p| raw_height(p.x, p.y)).collect();
    let mut h = raw.clone();
    for _ in 0..6 {
        let prev = h.clone();
        for i in 0..h.len() {
            let lo = i.saturating_sub(12);
            let hi = (i + 12).min(h.len() - 1);
            h[i] = prev[lo..=hi].iter().sum::<f32>() / (hi - lo + 1) as f32;
        }
    }
    // The first 60 m stay level with the test area; after that the road follows the smoothed
    // terrain but never steeper than 9 % (the sample spacing is ~2 m).
    let base = h[0];
    let mut prev = base;
    for (i, v) in h.iter_mut().enumerate() {
        let target = if i < 30 { base } else { *v };
        *v = target.clamp(prev - 0.18, prev + 0.18);
        prev = *v;
    }
    flat.iter()
        .zip(h)
        .map(|(p, y)| Vec3::new(p.x, y, p.y))
        .collect()
}

fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Builds everything and returns the road.
pub fn build(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
    physics: Physics,
) -> Road {
    let road = road_line();
    let base = road.first().map_or(0.0, |p| p.y);
    // Shift everything so the test area is at y = 0.
    let road: Vec<Vec3> = road
        .iter()
        .map(|p| Vec3::new(p.x, p.y - base, p.z))
        .collect();

    // Terrain heights on the grid, cut and filled around the road and the test area.
    let n = CELLS + 1;
    let cell = SIZE / CELLS as f32;
    let mut heights = vec![0.0f32; n * n];
    for iz in 0..n {
        for ix in 0..n {
            let x = -SIZE / 2.0 + ix as f32 * cell;
            let z = -SIZE / 2.0 + iz as f32 * cell;
            let mut h = raw_height(x, z) - base;
            // Nearest road sample.
            let mut best = (f32::MAX, 0.0f32);
            for p in road.iter().step_by(2) {
                let d = (p.x - x).powi(2) + (p.z - z).powi(2);
                if d < best.0 {
                    best = (d, p.y);
                }
            }
            let d = best.0.sqrt();
            let w = smoothstep(ROAD_HALF + 2.0, ROAD_HALF + 16.0, d);
            h = (best.1 - 0.4) * (1.0 - w) + h * w;
            // The test area: flat at 0 (a little below) around START.
            let dt = ((x - START.x).abs().max((z - START.z).abs() - 10.0)).max(0.0);
            let wt = smoothstep(60.0, 90.0, dt);
            h = -0.3 * (1.0 - wt) + h * wt;
            heights[iz * n + ix] = h;
        }
    }
    let terrain_mesh = grid_mesh(&heights, n, cell);
    let mut terrain = commands.spawn((
        Mesh3d(meshes.add(terrain_mesh)),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.30, 0.45, 0.22),
            perceptual_roughness: 0.95,
            ..default()
        })),
        Transform::default(),
    ));
    physics.terrain(&mut terrain, &heights, n, SIZE, 0.6);

    // The road ribbon, banked in the corners, as mesh and trimesh collider.
    let (verts, idx) = ribbon(&road);
    let mut mesh = triangle_mesh(&verts, &idx);
    mesh.compute_smooth_normals();
    let mut e = commands.spawn((
        Mesh3d(meshes.add(mesh)),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.16, 0.16, 0.18),
            perceptual_roughness: 0.8,
            ..default()
        })),
        Transform::default(),
    ));
    if let Err(err) = physics.fixed_trimesh(&mut e, verts.clone(), idx.clone(), 1.0) {
        error!("road collider: {err}");
    }

    // Centre-line dashes.
    let dash = meshes.add(Cuboid::new(0.15, 0.02, 3.0));
    let white = materials.add(StandardMaterial {
        base_color: Color::srgb(0.9, 0.9, 0.85),
        unlit: true,
        ..default()
    });
    for i in (0..road.len().saturating_sub(2)).step_by(4) {
        let p = road[i];
        let t = (road[i + 1] - p).normalize_or(Vec3::NEG_Z);
        commands.spawn((
            Mesh3d(dash.clone()),
            MeshMaterial3d(white.clone()),
            Transform::from_translation(p + Vec3::Y * 0.07).looking_to(t, Vec3::Y),
        ));
    }

    // Guard rails on the outside of tight corners, rocks elsewhere along the edge.
    let rail = meshes.add(Cuboid::new(0.2, 0.7, 2.2));
    let rail_mat = materials.add(StandardMaterial {
        base_color: Color::srgb(0.75, 0.75, 0.78),
        metallic: 0.6,
        ..default()
    });
    let rock = meshes.add(
        Sphere::new(1.0)
            .mesh()
            .ico(1)
            .unwrap_or_else(|_| Sphere::new(1.0).mesh().uv(8, 6)),
    );
    let rock_mat = materials.add(StandardMaterial {
        base_color: Color::srgb(0.45, 0.42, 0.4),
        perceptual_roughness: 1.0,
        ..default()
    });
    for i in 2..road.len().saturating_sub(3) {
        let a = road[i - 2];
        let b = road[i];
        let c = road[i + 2];
        let t1 = (b - a).normalize_or(Vec3::NEG_Z);
        let t2 = (c - b).normalize_or(Vec3::NEG_Z);
        let turn = t1.cross(t2).y; // > 0: turning left
        let t = Vec3::new(t1.x, 0.0, t1.z).normalize_or(Vec3::NEG_Z);
        let right = t.cross(Vec3::Y);
        if turn.abs() > 0.02 {
            let side = if turn > 0.0 { right } else { -right };
            let p = b + side * (ROAD_HALF + 0.6) + Vec3::Y * 0.35;
            let mut e = commands.spawn((
                Mesh3d(rail.clone()),
                MeshMaterial3d(rail_mat.clone()),
                Transform::from_translation(p).looking_to(t, Vec3::Y),
            ));
            physics.fixed_cuboid(&mut e, Vec3::new(0.1, 0.35, 1.1), 0.3);
        } else if i % 23 == 0 {
            let s = 0.6 + (i % 7) as f32 * 0.15;
            let side = if i % 2 == 0 { right } else { -right };
            let p = b + side * (ROAD_HALF + 2.5 + s);
            let mut e = commands.spawn((
                Mesh3d(rock.clone()),
                MeshMaterial3d(rock_mat.clone()),
                Transform::from_translation(p).with_scale(Vec3::splat(s)),
            ));
            physics.fixed_ball(&mut e, 1.0);
        }
    }

    test_area(commands, meshes, materials, physics);
    Road { points: road }
}

fn grid_mesh(heights: &[f32], n: usize, cell: f32) -> Mesh {
    let mut pos = Vec::with_capacity(n * n);
    let mut colours = Vec::with_capacity(n * n);
    for iz in 0..n {
        for ix in 0..n {
            let h = heights[iz * n + ix];
            pos.push([
                -SIZE / 2.0 + ix as f32 * cell,
                h,
                -SIZE / 2.0 + iz as f32 * cell,
            ]);
            // Grass low, rock and snow high.
            let c = if h > 55.0 {
                [0.92, 0.93, 0.95, 1.0]
            } else if h > 30.0 {
                [0.50, 0.47, 0.42, 1.0]
            } else {
                [0.34 + 0.002 * h, 0.50, 0.24, 1.0]
            };
            colours.push(c);
        }
    }
    let mut idx = Vec::new();
    for iz in 0..n - 1 {
        for ix in 0..n - 1 {
            let a = (iz * n + ix) as u32;
            let b = a + 1;
            let c = a + n as u32;
            let d = c + 1;
            idx.extend_from_slice(&[a, c, b, b, c, d]);
        }
    }
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    );
    mesh.insert_attribute(Mesh::ATTRIBUTE_POSITION, pos);
    mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
    mesh.insert_indices(Indices::U32(idx));
    mesh.compute_smooth_normals();
    mesh
}

/// A render mesh of the triangles a trimesh collider is built from (normals left to the caller).
fn triangle_mesh(verts: &[Vec3], idx: &[[u32; 3]]) -> Mesh {
    let mut mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    );
    mesh.insert_attribute(
        Mesh::ATTRIBUTE_POSITION,
        verts.iter().map(|v| v.to_array()).collect::<Vec<_>>(),
    );
    mesh.insert_indices(Indices::U32(idx.iter().flatten().copied().collect()));
    mesh
}

/// The road ribbon's vertices and triangles, banked by up to 6° in corners.
fn ribbon(road: &[Vec3]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut v = Vec::with_capacity(road.len() * 2);
    // Bank from the heading change, smoothed along the road so the surface does not wobble.
    let raw_bank: Vec<f32> = (0..road.len())
        .map(|i| {
            let a = road[i.saturating_sub(3)];
            let c = road[(i + 3).min(road.len() - 1)];
            let t0 = (road[i] - a).normalize_or(Vec3::NEG_Z);
            let t1 = (c - road[i]).normalize_or(Vec3::NEG_Z);
            (t0.cross(t1).y * 0.8).clamp(-0.1, 0.1)
        })
        .collect();
    let bank: Vec<f32> = (0..road.len())
        .map(|i| {
            let lo = i.saturating_sub(10);
            let hi = (i + 10).min(road.len() - 1);
            raw_bank[lo..=hi].iter().sum::<f32>() / (hi - lo + 1) as f32
        })
        .collect();
    for i in 0..road.len() {
        let a = road[i.saturating_sub(2)];
        let c = road[(i + 2).min(road.len() - 1)];
        let t = Vec3::new(c.x - a.x, 0.0, c.z - a.z).normalize_or(Vec3::NEG_Z);
        let right = t.cross(Vec3::Y);
        let bank = bank[i]; // rad; a left turn raises the right edge
        let p = road[i] + Vec3::Y * 0.05;
        v.push(p - right * ROAD_HALF + Vec3::Y * (-bank * ROAD_HALF));
        v.push(p + right * ROAD_HALF + Vec3::Y * (bank * ROAD_HALF));
    }
    let mut idx = Vec::new();
    for i in 0..road.len().saturating_sub(1) {
        let a = (2 * i) as u32;
        // Counter-clockwise seen from above, so the faces (and their normals) point up.
        idx.push([a, a + 1, a + 2]);
        idx.push([a + 1, a + 3, a + 2]);
    }
    (v, idx)
}

/// The flat test area: cones, ramps, bumps and boxes to push.
fn test_area(
    commands: &mut Commands,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
    physics: Physics,
) {
    let mut pad = commands.spawn((
        Mesh3d(meshes.add(Cuboid::new(120.0, 0.2, 120.0))),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.42, 0.42, 0.44),
            perceptual_roughness: 0.9,
            ..default()
        })),
        Transform::from_translation(START + Vec3::new(0.0, -0.1, -10.0)),
    ));
    physics.fixed_cuboid(&mut pad, Vec3::new(60.0, 0.1, 60.0), 1.0);
    let cone = meshes.add(Cone::new(0.25, 0.7));
    let orange = materials.add(StandardMaterial {
        base_color: Color::srgb(1.0, 0.45, 0.05),
        ..default()
    });
    for i in 0..8 {
        let p = START + Vec3::new(-25.0, 0.35, -10.0 - 8.0 * i as f32);
        let mut e = commands.spawn((
            Mesh3d(cone.clone()),
            MeshMaterial3d(orange.clone()),
            Transform::from_translation(p),
        ));
        physics.dynamic_cone(&mut e, 0.35, 0.25, 4.0);
    }
    let crate_mesh = meshes.add(Cuboid::new(1.0, 1.0, 1.0));
    let wood = materials.add(StandardMaterial {
        base_color: Color::srgb(0.6, 0.42, 0.2),
        ..default()
    });
    for i in 0..6 {
        let p = START
            + Vec3::new(
                20.0 + (i % 2) as f32 * 1.2,
                0.5 + (i / 2) as f32 * 1.0,
                -30.0,
            );
        let mut e = commands.spawn((
            Mesh3d(crate_mesh.clone()),
            MeshMaterial3d(wood.clone()),
            Transform::from_translation(p),
        ));
        physics.dynamic_cuboid(&mut e, Vec3::splat(0.5), 60.0);
    }
    // Speed bumps across the test area's right lane.
    let bump = meshes.add(Cylinder::new(0.5, 8.0));
    let yellow = materials.add(StandardMaterial {
        base_color: Color::srgb(0.95, 0.8, 0.1),
        ..default()
    });
    for i in 0..4 {
        let p = START + Vec3::new(35.0, -0.42, -5.0 - 6.0 * i as f32);
        let mut e = commands.spawn((
            Mesh3d(bump.clone()),
            MeshMaterial3d(yellow.clone()),
            Transform::from_translation(p)
                .with_rotation(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2)),
        ));
        physics.fixed_cylinder(&mut e, 4.0, 0.5);
    }
    // A ramp to jump.
    let (verts, idx) = gripline_rapier::wedge(START + Vec3::new(-45.0, 0.0, -20.0), 6.0, 10.0, 1.2);
    let mut mesh = triangle_mesh(&verts, &idx);
    mesh.duplicate_vertices();
    mesh.compute_flat_normals();
    let mut e = commands.spawn((
        Mesh3d(meshes.add(mesh)),
        MeshMaterial3d(materials.add(StandardMaterial {
            base_color: Color::srgb(0.7, 0.2, 0.2),
            ..default()
        })),
        Transform::default(),
    ));
    if let Err(err) = physics.fixed_trimesh(&mut e, verts, idx, 1.0) {
        error!("ramp collider: {err}");
    }
}
