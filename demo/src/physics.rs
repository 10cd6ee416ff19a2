//! Which physics engine the demo runs on (`--physics rapier|avian`), and the colliders of its
//! world in each engine's terms. The scene asks for a shape here; the cars are gripline-bevy's,
//! the same on both.
//!
//! The web build has Rapier only (Avian's build is not part of the wasm bundle).

use bevy::ecs::query::QueryData;
use bevy::ecs::system::EntityCommands;
use bevy::prelude::*;
use bevy_rapier3d::prelude as rp;

/// The physics engine of the run.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Physics {
    /// bevy_rapier3d, gripline's `GriplinePlugin` (the default).
    #[default]
    Rapier,
    /// avian3d, gripline's `GriplineAvianPlugin` (native builds).
    #[cfg(not(target_arch = "wasm32"))]
    Avian,
}

impl Physics {
    /// The engine a `--physics` value names.
    pub fn parse(v: &str) -> Result<Self, String> {
        match v {
            "rapier" => Ok(Self::Rapier),
            #[cfg(not(target_arch = "wasm32"))]
            "avian" => Ok(Self::Avian),
            #[cfg(target_arch = "wasm32")]
            "avian" => Err("--physics avian: the web build has Rapier only".into()),
            other => Err(format!("--physics: `{other}` is not rapier or avian")),
        }
    }

    /// The engine's plugins and gripline's plugin for it, both at 60 Hz in the fixed schedule.
    pub fn add_plugins(self, app: &mut App) {
        match self {
            Self::Rapier => {
                app.insert_resource(rp::TimestepMode::Fixed {
                    dt: 1.0 / 60.0,
                    substeps: 1,
                })
                .add_plugins(
                    rp::RapierPhysicsPlugin::<rp::NoUserData>::default().in_fixed_schedule(),
                )
                .add_plugins(gripline_bevy::GriplinePlugin::default());
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                app.add_plugins(avian3d::prelude::PhysicsPlugins::default())
                    .add_plugins(gripline_bevy::GriplineAvianPlugin::default());
            }
        }
    }

    /// A fixed box of half extents `half` with surface friction `friction`.
    pub fn fixed_cuboid(self, e: &mut EntityCommands, half: Vec3, friction: f32) {
        match self {
            Self::Rapier => {
                e.insert((
                    rp::Collider::cuboid(half.x, half.y, half.z),
                    rp::Friction::coefficient(friction),
                ));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                let full = half * 2.0;
                e.insert((
                    av::RigidBody::Static,
                    av::Collider::cuboid(full.x, full.y, full.z),
                    av::Friction::new(friction),
                ));
            }
        }
    }

    /// A fixed ball of `radius` (scaled by the entity's transform).
    pub fn fixed_ball(self, e: &mut EntityCommands, radius: f32) {
        match self {
            Self::Rapier => {
                e.insert(rp::Collider::ball(radius));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                e.insert((av::RigidBody::Static, av::Collider::sphere(radius)));
            }
        }
    }

    /// A fixed cylinder along its local Y.
    pub fn fixed_cylinder(self, e: &mut EntityCommands, half_height: f32, radius: f32) {
        match self {
            Self::Rapier => {
                e.insert(rp::Collider::cylinder(half_height, radius));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                e.insert((
                    av::RigidBody::Static,
                    av::Collider::cylinder(radius, 2.0 * half_height),
                ));
            }
        }
    }

    /// A fixed triangle mesh (world coordinates, the entity at the origin); an error names what
    /// the engine refused.
    pub fn fixed_trimesh(
        self,
        e: &mut EntityCommands,
        verts: Vec<Vec3>,
        idx: Vec<[u32; 3]>,
        friction: f32,
    ) -> Result<(), String> {
        match self {
            Self::Rapier => {
                let c = rp::Collider::trimesh(verts, idx).map_err(|e| e.to_string())?;
                e.insert((c, rp::Friction::coefficient(friction)));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                e.insert((
                    av::RigidBody::Static,
                    av::Collider::trimesh(verts, idx),
                    av::Friction::new(friction),
                ));
            }
        }
        Ok(())
    }

    /// The terrain: `heights[iz * n + ix]` on an `n` × `n` grid of `size` metres, centred on the
    /// origin. Rapier takes it as a heightfield; on Avian it is the same grid as a triangle mesh
    /// (the triangles the terrain's mesh draws), so no convention of rows and columns can turn it.
    pub fn terrain(
        self,
        e: &mut EntityCommands,
        heights: &[f32],
        n: usize,
        size: f32,
        friction: f32,
    ) {
        match self {
            Self::Rapier => {
                // Rapier's heightfield is column-major, rows along z.
                let mut hf = vec![0.0f32; n * n];
                for iz in 0..n {
                    for ix in 0..n {
                        hf[ix * n + iz] = heights[iz * n + ix];
                    }
                }
                e.insert((
                    rp::Collider::heightfield(hf, n, n, Vec3::new(size, 1.0, size)),
                    rp::Friction::coefficient(friction),
                ));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                let cell = size / (n - 1) as f32;
                let verts = (0..n * n)
                    .map(|k| {
                        let (iz, ix) = (k / n, k % n);
                        Vec3::new(
                            -size / 2.0 + ix as f32 * cell,
                            heights[k],
                            -size / 2.0 + iz as f32 * cell,
                        )
                    })
                    .collect();
                let mut idx = Vec::with_capacity(2 * (n - 1) * (n - 1));
                for iz in 0..n - 1 {
                    for ix in 0..n - 1 {
                        let a = (iz * n + ix) as u32;
                        let (b, c) = (a + 1, a + n as u32);
                        idx.push([a, c, b]);
                        idx.push([b, c, c + 1]);
                    }
                }
                // (A trimesh never fails on Avian.)
                let _ = self.fixed_trimesh(e, verts, idx, friction);
            }
        }
    }

    /// A dynamic box of half extents `half` and `mass` (kg).
    pub fn dynamic_cuboid(self, e: &mut EntityCommands, half: Vec3, mass: f32) {
        match self {
            Self::Rapier => {
                e.insert((
                    rp::RigidBody::Dynamic,
                    rp::Collider::cuboid(half.x, half.y, half.z),
                    rp::ColliderMassProperties::Mass(mass),
                ));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                let full = half * 2.0;
                e.insert((
                    av::RigidBody::Dynamic,
                    av::Collider::cuboid(full.x, full.y, full.z),
                    av::ColliderDensity(mass / (full.x * full.y * full.z)),
                ));
            }
        }
    }

    /// A dynamic cone (apex up, its base `half_height` below its centre) of `mass` (kg).
    pub fn dynamic_cone(self, e: &mut EntityCommands, half_height: f32, radius: f32, mass: f32) {
        match self {
            Self::Rapier => {
                e.insert((
                    rp::RigidBody::Dynamic,
                    rp::Collider::cone(half_height, radius),
                    rp::ColliderMassProperties::Mass(mass),
                ));
            }
            #[cfg(not(target_arch = "wasm32"))]
            Self::Avian => {
                use avian3d::prelude as av;
                let height = 2.0 * half_height;
                let volume = std::f32::consts::PI * radius * radius * height / 3.0;
                e.insert((
                    av::RigidBody::Dynamic,
                    av::Collider::cone(radius, height),
                    av::ColliderDensity(mass / volume),
                ));
            }
        }
    }
}

/// A body's velocity in whichever engine it is in (for [`stop`]).
#[derive(QueryData)]
#[query_data(mutable)]
pub struct Stoppable {
    rapier: Option<&'static mut rp::Velocity>,
    #[cfg(not(target_arch = "wasm32"))]
    avian: Option<(
        &'static mut avian3d::prelude::LinearVelocity,
        &'static mut avian3d::prelude::AngularVelocity,
    )>,
}

/// Stops a body: what the reset key leaves of a car's velocity, whichever engine it is in.
pub fn stop(v: StoppableItem) {
    if let Some(mut v) = v.rapier {
        *v = rp::Velocity::zero();
    }
    #[cfg(not(target_arch = "wasm32"))]
    if let Some((mut v, mut w)) = v.avian {
        v.0 = Vec3::ZERO;
        w.0 = Vec3::ZERO;
    }
}
