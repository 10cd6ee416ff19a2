//! Rollback with bevy_ggrs (the `ggrs` feature): [`GriplineRollbackPlugin`] registers with
//! bevy_ggrs every component that gripline and bevy_rapier carry from one step to the next, so
//! that a `SyncTestSession` or a `P2PSession` restores a frame and re-simulates it bit for bit.
//!
//! Run the physics in bevy_ggrs's schedule, with a fixed Rapier time step of one rollback
//! frame:
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_ggrs::prelude::*;
//! use bevy_rapier3d::prelude::*;
//! use gripline_bevy::{rollback::GriplineRollbackPlugin, GriplinePlugin};
//!
//! type Config = GgrsConfig<u8, usize>;
//! let mut app = App::new();
//! app.add_plugins((MinimalPlugins, TransformPlugin, AssetPlugin::default()))
//!     .add_plugins(GgrsPlugin::<Config>::default())
//!     .insert_resource(RollbackFrameRate(60))
//!     .insert_resource(TimestepMode::Fixed { dt: 1.0 / 60.0, substeps: 1 })
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_schedule(GgrsSchedule))
//!     .add_plugins(GriplinePlugin::in_schedule(GgrsSchedule))
//!     .add_plugins(GriplineRollbackPlugin);
//! // ... systems in `ReadInputs` and `GgrsSchedule` (before `GriplineSet::Sense`) that read
//! // and apply the players' inputs, and the session: `examples/rollback.rs`.
//! ```
//!
//! What it registers (docs/rollback.md says why each):
//!
//! - on every car (each [`GriplineCar`] is given bevy_ggrs's `Rollback` marker): the runtime
//!   [`GriplineCarState`] (cloned: the core car with its spins, clutch, gearbox memory, rest
//!   state and caches, and what its last step sensed and produced), its dormancy record, its
//!   [`CarInput`] and [`CarTelemetry`], its `Transform` and `GlobalTransform`, bevy_rapier's
//!   `Velocity`, and a user's `ExternalForce` and `ExternalImpulse` where there are any;
//! - on the Rapier context entity (given the marker too): `RapierRigidBodySet`,
//!   `RapierContextColliders`, `RapierContextJoints`, `SimulationToRenderTime`, and of
//!   `RapierContextSimulation` its islands, broad phase, narrow phase (the contact graph with
//!   its warm starts), CCD solver and integration parameters — the rest of it (the pipeline's
//!   scratch buffers, the event handler, the events waiting to be sent) holds nothing that
//!   carries to the next step;
//! - checksums: every car's [`gripline::CarState::checksum`] and every Rapier body's pose and
//!   velocities, bit for bit (without a registered checksum a `SyncTestSession` compares
//!   nothing but entity counts).
//!
//! Not registered, and what a game must register itself: its own rollback entities'
//! components (other dynamic bodies need `Transform`, `GlobalTransform` and `Velocity`, which
//! this plugin already registers for every rollback entity), and any resource its systems in
//! `GgrsSchedule` read and write. Cars spawned or despawned inside the rollback schedule are
//! not supported: bevy_ggrs would respawn them under new entities, which the Rapier sets'
//! entity maps restored beside them do not know.

use bevy::prelude::*;
use bevy_ggrs::{ComponentSnapshotPlugin, Rollback, RollbackApp, Strategy};
use bevy_rapier3d::plugin::context::{
    RapierContextColliders, RapierContextJoints, RapierContextSimulation, RapierRigidBodySet,
    SimulationToRenderTime,
};
use bevy_rapier3d::prelude::{ExternalForce, ExternalImpulse, Velocity};
use bevy_rapier3d::rapier::prelude::{
    CCDSolver, DefaultBroadPhase, IntegrationParameters, IslandManager, NarrowPhase,
};

use crate::rapier::Parked;
use crate::{CarInput, CarTelemetry, GriplineCar, GriplineCarState};

/// Registers gripline's and bevy_rapier's state with bevy_ggrs (see the [module](self)). Add it
/// after `GgrsPlugin`, with `RapierPhysicsPlugin` and [`GriplinePlugin`](crate::GriplinePlugin)
/// both in `GgrsSchedule`.
#[derive(Debug, Clone, Copy, Default)]
pub struct GriplineRollbackPlugin;

impl Plugin for GriplineRollbackPlugin {
    fn build(&self, app: &mut App) {
        app.register_required_components::<GriplineCar, Rollback>();
        app.register_required_components::<RapierContextSimulation, Rollback>();
        app.rollback_component_with_clone::<GriplineCarState>()
            .rollback_component_with_copy::<Parked>()
            .rollback_component_with_copy::<CarInput>()
            .rollback_component_with_copy::<CarTelemetry>()
            .rollback_component_with_copy::<Transform>()
            .rollback_component_with_copy::<GlobalTransform>()
            .rollback_component_with_copy::<Velocity>()
            .rollback_component_with_copy::<ExternalForce>()
            .rollback_component_with_copy::<ExternalImpulse>()
            .rollback_component_with_clone::<RapierRigidBodySet>()
            .rollback_component_with_clone::<RapierContextColliders>()
            .rollback_component_with_clone::<RapierContextJoints>()
            .rollback_component_with_clone::<SimulationToRenderTime>()
            .add_plugins(ComponentSnapshotPlugin::<SimulationStrategy>::default())
            .checksum_component::<GriplineCarState>(car_checksum)
            .checksum_component::<RapierRigidBodySet>(bodies_checksum);
    }
}

/// What of a `RapierContextSimulation` carries from one step to the next.
#[derive(Clone)]
pub struct SimulationState {
    islands: IslandManager,
    broad_phase: DefaultBroadPhase,
    narrow_phase: NarrowPhase,
    ccd_solver: CCDSolver,
    integration_parameters: IntegrationParameters,
}

/// bevy_ggrs's snapshot strategy for `RapierContextSimulation`, which is not `Clone` (its
/// pipeline and event handler are not): it stores and restores [`SimulationState`] in place.
pub struct SimulationStrategy;

impl Strategy for SimulationStrategy {
    type Target = RapierContextSimulation;
    type Stored = SimulationState;

    fn store(s: &RapierContextSimulation) -> SimulationState {
        SimulationState {
            islands: s.islands.clone(),
            broad_phase: s.broad_phase.clone(),
            narrow_phase: s.narrow_phase.clone(),
            ccd_solver: s.ccd_solver.clone(),
            integration_parameters: s.integration_parameters,
        }
    }

    fn load(stored: &SimulationState) -> RapierContextSimulation {
        let mut s = RapierContextSimulation::default();
        Self::update(&mut s, stored);
        s
    }

    fn update(s: &mut RapierContextSimulation, stored: &SimulationState) {
        s.islands.clone_from(&stored.islands);
        s.broad_phase.clone_from(&stored.broad_phase);
        s.narrow_phase.clone_from(&stored.narrow_phase);
        s.ccd_solver.clone_from(&stored.ccd_solver);
        s.integration_parameters = stored.integration_parameters;
    }
}

/// A car's checksum: its core state's ([`gripline::CarState::checksum`]).
pub fn car_checksum(car: &GriplineCarState) -> u64 {
    car.core().state().checksum()
}

/// Every Rapier body's handle, pose and velocities, bit for bit, in the set's order
/// ([`gripline_rapier::hash_bodies`]).
pub fn bodies_checksum(set: &RapierRigidBodySet) -> u64 {
    gripline_rapier::hash_bodies(gripline::snapshot::fnv1a(&[]), &set.bodies)
}
