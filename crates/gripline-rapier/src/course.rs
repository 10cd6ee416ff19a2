//! Rough-road geometry for tests, the CLI's scenarios and demos: speed bumps, kerbs, potholes and
//! washboard gravel, as fixed colliders with friction 1 on a road along −Z. Heights are above
//! the flat ground at y = 0.

use glam::Vec3;
use rapier3d::prelude::*;

use crate::world::World;

impl World {
    /// A kinematic (velocity-driven) platform: a 0.3 m thick box `half_x` × `half_z` (half
    /// sizes, m) whose top face's centre is at `top`, with friction 1 — a ferry deck, a lift, a
    /// turntable. Drive it with `set_linvel` / `set_angvel` on the returned body.
    pub fn add_kinematic_platform(
        &mut self,
        top: Vec3,
        half_x: f32,
        half_z: f32,
    ) -> RigidBodyHandle {
        let body = self
            .physics
            .insert_body(RigidBodyBuilder::kinematic_velocity_based().translation(top));
        self.physics.insert_collider(
            ColliderBuilder::cuboid(half_x, 0.15, half_z)
                .translation(Vec3::new(0.0, -0.15, 0.0))
                .friction(1.0),
            Some(body),
        );
        self.refresh_queries();
        body
    }

    /// `count` speed bumps square across the road, `width` wide: cylinders of `radius` buried
    /// so that their crest is `height` above the ground, the first crest at z = `first_z`, the
    /// next ones every `spacing` toward −Z.
    pub fn add_speed_bumps(
        &mut self,
        first_z: f32,
        count: usize,
        spacing: f32,
        height: f32,
        radius: f32,
        width: f32,
    ) -> Vec<ColliderHandle> {
        (0..count)
            .map(|i| {
                let z = first_z - spacing * i as f32;
                self.add_fixed(
                    ColliderBuilder::cylinder(width * 0.5, radius)
                        .rotation(Vec3::new(0.0, 0.0, std::f32::consts::FRAC_PI_2))
                        .translation(Vec3::new(0.0, height - radius, z))
                        .friction(1.0),
                )
            })
            .collect()
    }

    /// A kerb `height` high covering the road left of x = `inner_x` (toward −X, 10 m of it)
    /// from its face on: the face crosses x = `inner_x` at z = `face_z` and runs at
    /// `angle_deg` to the square (0 = square across the road; positive: farther to the left,
    /// the face is nearer, so a left wheel meets it first), then the kerb runs `length`
    /// toward −Z. `None` if the shape is degenerate.
    pub fn add_kerb(
        &mut self,
        inner_x: f32,
        face_z: f32,
        angle_deg: f32,
        height: f32,
        length: f32,
    ) -> Option<ColliderHandle> {
        let outer_x = inner_x - 10.0;
        let tan = angle_deg.to_radians().tan();
        // Near face: z = face_z + (inner_x − x)·tan.
        let near_outer = face_z + (inner_x - outer_x) * tan;
        let far = face_z.min(near_outer) - length;
        let mut points = Vec::with_capacity(8);
        for y in [-0.5, height] {
            points.push(Vec3::new(inner_x, y, face_z));
            points.push(Vec3::new(outer_x, y, near_outer));
            points.push(Vec3::new(outer_x, y, far));
            points.push(Vec3::new(inner_x, y, far));
        }
        let c = ColliderBuilder::convex_hull(&points)?.friction(1.0);
        Some(self.add_fixed(c))
    }

    /// Flat ground `size_x` × `size_z` (centred on the origin, its top at y = 0) with a pothole
    /// `depth` deep, `hole_x` × `hole_z` in size, centred at (`centre_x`, `centre_z`): four
    /// boxes around the hole and its floor.
    pub fn add_ground_with_pothole(
        &mut self,
        (size_x, size_z): (f32, f32),
        (centre_x, centre_z): (f32, f32),
        (hole_x, hole_z): (f32, f32),
        depth: f32,
    ) -> Vec<ColliderHandle> {
        let t = 2.0;
        let (x0, x1) = (-size_x * 0.5, size_x * 0.5);
        let (z0, z1) = (-size_z * 0.5, size_z * 0.5);
        let (hx0, hx1) = (centre_x - hole_x * 0.5, centre_x + hole_x * 0.5);
        let (hz0, hz1) = (centre_z - hole_z * 0.5, centre_z + hole_z * 0.5);
        // (x range, z range, top)
        let pieces = [
            ((x0, hx0), (z0, z1), 0.0),
            ((hx1, x1), (z0, z1), 0.0),
            ((hx0, hx1), (z0, hz0), 0.0),
            ((hx0, hx1), (hz1, z1), 0.0),
            ((hx0, hx1), (hz0, hz1), -depth),
        ];
        pieces
            .iter()
            .filter(|((a, b), (c, d), _)| b > a && d > c)
            .map(|&((a, b), (c, d), top)| {
                self.add_fixed(
                    ColliderBuilder::cuboid((b - a) * 0.5, t * 0.5, (d - c) * 0.5)
                        .translation(Vec3::new((a + b) * 0.5, top - t * 0.5, (c + d) * 0.5))
                        .friction(1.0),
                )
            })
            .collect()
    }

    /// Washboard: a corrugated strip `width` wide and `length` long from z = `start_z`
    /// toward −Z, its surface y = a·(1 − cos 2πs/λ)/2 above the ground (ripples `amplitude`
    /// high from trough to crest, one every `wavelength`), as a triangle mesh sampled 8 times
    /// per ripple. `None` if Rapier refuses the mesh.
    pub fn add_washboard(
        &mut self,
        start_z: f32,
        length: f32,
        width: f32,
        amplitude: f32,
        wavelength: f32,
    ) -> Option<ColliderHandle> {
        let n = ((length / wavelength) * 8.0).ceil().max(1.0) as u32;
        let step = length / n as f32;
        let mut v = Vec::with_capacity(2 * (n as usize + 1));
        for k in 0..=n {
            let s = k as f32 * step;
            let y = amplitude * 0.5 * (1.0 - (std::f32::consts::TAU * s / wavelength).cos());
            v.push(Vec3::new(-width * 0.5, y, start_z - s));
            v.push(Vec3::new(width * 0.5, y, start_z - s));
        }
        let mut idx = Vec::with_capacity(2 * n as usize);
        for k in 0..n {
            let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
            idx.push([a, b, c]);
            idx.push([b, d, c]);
        }
        let c = ColliderBuilder::trimesh(v, idx).ok()?.friction(1.0);
        Some(self.add_fixed(c))
    }
}
