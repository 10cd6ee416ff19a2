//! The Rapier backend of the plugin: [`GriplinePlugin`], next to bevy_rapier3d's
//! `RapierPhysicsPlugin`. Owns the bevy_rapier calls (bodies, colliders, casts through
//! `gripline_rapier`, forces, sleep); everything else is the crate's shared half.

use std::collections::HashMap;

use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use bevy::transform::StaticTransformOptimizations;
use bevy_rapier3d::plugin::{
    PhysicsSet, RapierConfiguration, RapierTransformPropagateSet, WriteRapierContext,
};
use bevy_rapier3d::prelude::{
    AdditionalMassProperties, Ccd, Collider, ColliderMassProperties, CollisionGroups,
    ExternalForce, Friction, Group, MassProperties, RapierColliderHandle, RapierRigidBodyHandle,
    RigidBody, Sleeping, Velocity,
};
use bevy_rapier3d::rapier::prelude::{InteractionGroups, InteractionTestMode};
use gripline::{Car, DriverInput, Sensed, StepOutput, ValidCarSpec};
use gripline_rapier::{hold_jointed_grounds, CarRuntime, Dormancy, WheelHits};

use crate::{
    add_shared, built_from, modified_specs, CarAsset, CarHits, CarInput, CarLoadError,
    CarLoadFailed, CarOptions, CarWheelHit, EngineRuntime, EngineSide, GriplineCar,
    GriplineCarState, GriplineSet, SurfaceFriction,
};

/// A car's runtime on Rapier: gripline-rapier's [`CarRuntime`] (the same as a
/// `gripline_rapier::RapierCar`'s) and the car's options in gripline-rapier's terms.
#[derive(Debug, Clone)]
pub(crate) struct RapierSide {
    rt: CarRuntime,
    options: gripline_rapier::CarOptions,
    /// The car's surface table by collider entity ([`SurfaceFriction::Table`]).
    table: Option<HashMap<Entity, f32>>,
}

impl RapierSide {
    fn new(rt: CarRuntime, options: &CarOptions) -> Self {
        let mut side = Self {
            rt,
            options: gripline_rapier::CarOptions::default(),
            table: None,
        };
        side.set_options(options);
        side
    }

    /// Takes the plugin's options, in gripline-rapier's terms.
    fn set_options(&mut self, o: &CarOptions) {
        let (surface, table) = match &o.surface {
            SurfaceFriction::Uniform => (gripline_rapier::SurfaceFriction::Uniform, None),
            SurfaceFriction::Collider => (gripline_rapier::SurfaceFriction::Collider, None),
            // Looked up by the hit collider's entity after each sense (bevy_rapier keeps it in
            // the collider's user data).
            SurfaceFriction::Table(t) => {
                (gripline_rapier::SurfaceFriction::Uniform, Some(t.clone()))
            }
        };
        let options = gripline_rapier::CarOptions {
            wheel_cast: o.wheel_cast,
            surface,
            body_friction: o.body_friction,
            ground_clearance: o.ground_clearance,
            overhang_angle_deg: o.overhang_angle_deg,
            ccd: o.ccd,
            groups: rapier_groups(o),
            tyre_width: o.tyre_width,
            query_reuse_steps: o.query_reuse_steps,
            rest: o.rest,
        };
        if options != self.options {
            self.rt.clear_cache();
            self.options = options;
        }
        self.table = table;
    }

    /// gripline-rapier's hits of the last sense.
    pub(crate) fn rapier_hits(&self) -> &WheelHits {
        self.rt.hits()
    }
}

fn rapier_groups(o: &CarOptions) -> InteractionGroups {
    InteractionGroups::new(
        bevy_rapier3d::rapier::prelude::Group::from_bits_truncate(o.groups.memberships),
        bevy_rapier3d::rapier::prelude::Group::from_bits_truncate(o.groups.filter),
        InteractionTestMode::And,
    )
}

/// The entity bevy_rapier created a collider for (kept in its user data), if it did.
fn collider_entity(co: &bevy_rapier3d::rapier::prelude::Collider) -> Option<Entity> {
    Entity::try_from_bits(co.user_data as u64)
}

impl EngineSide for RapierSide {
    fn car(&self) -> &Car {
        self.rt.car()
    }
    fn car_mut(&mut self) -> &mut Car {
        self.rt.car_mut()
    }
    fn reset(&mut self) {
        self.rt.reset();
    }
    fn was_dormant(&self) -> bool {
        self.rt.was_dormant()
    }
    fn hits(&self) -> CarHits {
        CarHits {
            wheels: self.rt.hits().wheels.map(|h| {
                h.map(|h| CarWheelHit {
                    collider: None,
                    contact: h.contact,
                })
            }),
        }
    }
    fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> &StepOutput {
        self.rt.step(input, sensed, dt)
    }
}

impl GriplineCarState {
    fn rapier(&self) -> Option<&RapierSide> {
        match &self.engine {
            EngineRuntime::Rapier(s) => Some(s),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }
    fn rapier_mut(&mut self) -> Option<&mut RapierSide> {
        match &mut self.engine {
            EngineRuntime::Rapier(s) => Some(s),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }
    /// A Rapier car's hits of the last sense, with gripline-rapier's collider handles (`None`
    /// for a car on another engine).
    pub fn rapier_hits(&self) -> Option<&WheelHits> {
        self.rapier().map(RapierSide::rapier_hits)
    }
}

/// The plugin on bevy_rapier3d. Runs in `FixedUpdate` unless told otherwise; put
/// `RapierPhysicsPlugin` in the same schedule (`.in_fixed_schedule()`).
#[derive(Debug, Clone)]
pub struct GriplinePlugin {
    schedule: InternedScheduleLabel,
}

impl Default for GriplinePlugin {
    fn default() -> Self {
        Self {
            schedule: FixedUpdate.intern(),
        }
    }
}

impl GriplinePlugin {
    /// Runs the car systems in `schedule` (the one bevy_rapier steps in).
    pub fn in_schedule(schedule: impl ScheduleLabel) -> Self {
        Self {
            schedule: schedule.intern(),
        }
    }
}

impl Plugin for GriplinePlugin {
    fn build(&self, app: &mut App) {
        add_shared(app, self.schedule);
        app.configure_sets(
            self.schedule,
            (
                (GriplineSet::Sense, GriplineSet::Step)
                    .chain()
                    .before(PhysicsSet::SyncBackend),
                GriplineSet::Apply
                    .after(GriplineSet::Step)
                    .after(PhysicsSet::SyncBackend)
                    .before(PhysicsSet::StepSimulation),
            ),
        )
        .add_systems(
            self.schedule,
            (
                (build_cars, sense).chain().in_set(GriplineSet::Sense),
                (apply, recheck_resting_cars)
                    .chain()
                    .in_set(GriplineSet::Apply),
            ),
        )
        // bevy_rapier brings `GlobalTransform`s up to date in its `SyncBackend` (it creates
        // and moves bodies from them) without Bevy's `mark_dirty_trees`, and Bevy's parallel
        // propagation skips a hierarchy not marked changed. So a car (its collider is a
        // child) moved in the physics schedule before it (a reset, a teleport) was put back
        // where it was, and one built there in a later frame than it was spawned in (its car
        // file loaded meanwhile) started unlifted, its collider in the ground, and was thrown
        // 2.9 m up. Marking first makes Rapier take the move in the same step.
        .add_systems(
            self.schedule,
            bevy::transform::systems::mark_dirty_trees
                .in_set(PhysicsSet::SyncBackend)
                .before(RapierTransformPropagateSet)
                // (It reads the transforms the character controllers write.)
                .after(bevy_rapier3d::plugin::systems::update_character_controls)
                .run_if(resource_exists::<StaticTransformOptimizations>),
        )
        .add_systems(Update, reload_cars)
        .add_observer(release_ground_forces);
    }
}

/// Beside each built car: what lets an update pass over it while it stays dormant without
/// reading its 5 kB runtime (see [`Dormancy`]), with the input it went dormant with. The
/// record is cleared in effect whenever the car's state or options are changed (Bevy's change
/// detection) or its input differs.
#[derive(Component, Debug, Clone, Copy)]
pub(crate) struct Parked {
    record: Dormancy,
    input: DriverInput,
}

impl Parked {
    /// The record of `rt` (chassis `body`) as the last update left it, with its `input`.
    fn of(
        rt: &CarRuntime,
        body: bevy_rapier3d::rapier::prelude::RigidBodyHandle,
        input: DriverInput,
    ) -> Self {
        Self {
            record: Dormancy::of(rt, body),
            input,
        }
    }
}

fn mass_properties(spec: &ValidCarSpec) -> AdditionalMassProperties {
    AdditionalMassProperties::MassProperties(MassProperties {
        local_center_of_mass: Vec3::ZERO,
        mass: spec.mass(),
        principal_inertia_local_frame: Quat::IDENTITY,
        principal_inertia: spec.inertia(),
    })
}

/// The chassis collider of a car, as a child of `car`: the same boxes as the Rapier adapter's,
/// with the overhangs raised.
fn spawn_collider(
    commands: &mut Commands,
    car: Entity,
    spec: &ValidCarSpec,
    options: &CarOptions,
) -> Entity {
    let shape = Collider::compound(
        options
            .chassis_boxes(spec)
            .into_iter()
            .map(|(c, h)| (c, Quat::IDENTITY, Collider::cuboid(h.x, h.y, h.z)))
            .collect(),
    );
    let groups = CollisionGroups::new(
        Group::from_bits_truncate(options.groups.memberships),
        Group::from_bits_truncate(options.groups.filter),
    );
    commands
        .spawn((
            shape,
            Transform::default(),
            ColliderMassProperties::Density(0.0),
            Friction::coefficient(options.body_friction),
            groups,
            ChildOf(car),
        ))
        .id()
}

/// Builds the bodies of cars whose spec became available; marks cars whose car file failed
/// with a [`CarLoadError`] and sends a [`CarLoadFailed`].
#[allow(clippy::type_complexity)]
fn build_cars(
    mut commands: Commands,
    mut cars: Query<
        (Entity, &GriplineCar, &mut Transform, Option<&CarLoadError>),
        Without<GriplineCarState>,
    >,
    specs: Res<Assets<CarAsset>>,
    server: Res<AssetServer>,
    mut failed: MessageWriter<CarLoadFailed>,
) {
    for (entity, car, mut transform, had_error) in &mut cars {
        let Some(spec) = crate::spec_to_build(
            entity,
            car,
            had_error,
            &specs,
            &server,
            &mut commands,
            &mut failed,
        ) else {
            continue;
        };
        crate::lift_to_ride_height(&mut transform, &spec);
        let collider = spawn_collider(&mut commands, entity, &spec, &car.options);
        let mass = mass_properties(&spec);
        let rt = CarRuntime::new(spec);
        let parked = Parked::of(
            &rt,
            bevy_rapier3d::rapier::prelude::RigidBodyHandle::invalid(),
            DriverInput::default(),
        );
        commands.entity(entity).insert((
            RigidBody::Dynamic,
            mass,
            Velocity::default(),
            Sleeping::disabled(),
            Ccd {
                enabled: car.options.ccd,
            },
            parked,
            GriplineCarState::new(
                EngineRuntime::Rapier(RapierSide::new(rt, &car.options)),
                collider,
            ),
        ));
    }
}

/// [`GriplineSet::Sense`]: wheel casts against the Rapier world.
fn sense(
    mut cars: Query<(
        Ref<GriplineCar>,
        &mut GriplineCarState,
        &RapierRigidBodyHandle,
        &CarInput,
        &mut Parked,
    )>,
    ctx: WriteRapierContext,
    config: Query<&RapierConfiguration>,
) {
    let Ok(ctx) = ctx.single() else {
        return;
    };
    let gravity = config
        .iter()
        .next()
        .map_or(Vec3::new(0.0, -9.81, 0.0), |c| c.gravity);
    let sim = ctx.simulation;
    let bodies = &ctx.rigidbody_set.bodies;
    let colliders = &ctx.colliders.colliders;
    let q = sim.broad_phase.as_query_pipeline(
        sim.narrow_phase.query_dispatcher(),
        bodies,
        colliders,
        bevy_rapier3d::rapier::prelude::QueryFilter::default(),
    );
    for (config, mut state, handle, input, mut parked) in &mut cars {
        // A parked car nothing has disturbed costs nothing: no casts, no step, no apply. While
        // its state and options are untouched (not even borrowed mutably) and its input is the
        // one it went dormant with, its record alone says so: its runtime is not read.
        if parked.record.is_dormant()
            && !state.is_changed()
            && !config.is_changed()
            && input.0 == parked.input
            && parked.record.stays(bodies, colliders)
        {
            continue;
        }
        let state = &mut *state;
        let Some(car) = state.rapier_mut() else {
            continue;
        };
        if config.is_changed() {
            car.set_options(&config.options);
        }
        let dormant = car
            .rt
            .begin_update(handle.0, &car.options, &input.0, bodies, colliders);
        *parked = Parked::of(&car.rt, handle.0, input.0);
        if dormant {
            state.sensed = None;
            continue;
        }
        let mut sensed = car
            .rt
            .sense(handle.0, &car.options, bodies, colliders, &q, gravity);
        hold_jointed_grounds(
            &mut sensed,
            car.rt.hits(),
            colliders,
            &ctx.joints.impulse_joints,
            &ctx.joints.multibody_joints,
        );
        if let Some(table) = &car.table {
            // The table's factor by the hit collider's entity.
            for (contact, hit) in sensed.contacts.iter_mut().zip(car.rt.hits().wheels) {
                if let (Some(c), Some(h)) = (contact.as_mut(), hit) {
                    let entity = colliders.get(h.collider).and_then(collider_entity);
                    c.friction = entity.and_then(|e| table.get(&e)).copied().unwrap_or(1.0);
                }
            }
        }
        state.sensed = Some(sensed);
    }
}

/// [`GriplineSet::Apply`]: forces onto the chassis (with the user's own `ExternalForce`, which
/// bevy_rapier wrote into the body only when it changed, and which gripline's reset would
/// otherwise erase), reactions onto dynamic ground.
fn apply(
    mut cars: Query<(
        &mut GriplineCarState,
        &RapierRigidBodyHandle,
        Option<&ExternalForce>,
        &Parked,
    )>,
    mut ctx: WriteRapierContext,
    time: Res<Time>,
) {
    let Ok(mut ctx) = ctx.single_mut() else {
        return;
    };
    let dt = time.delta_secs();
    let colliders = &ctx.colliders.colliders;
    let bodies = &mut ctx.rigidbody_set.bodies;
    for (mut state, handle, user, parked) in &mut cars {
        // A dormant car, or one that was at rest and stayed so, has its forces (the user's
        // included) on its body already (read without borrowing the state mutably).
        let skip = state
            .rapier()
            .is_none_or(|c| c.rt.was_dormant() || !c.rt.needs_apply(&c.options));
        if parked.record.is_dormant() || skip {
            continue;
        }
        let Some(car) = state.rapier_mut() else {
            continue;
        };
        car.rt.apply(handle.0, bodies, colliders, dt);
        if let (Some(f), Some(rb)) = (user, bodies.get_mut(handle.0)) {
            if f.force != Vec3::ZERO {
                rb.add_force(f.force, true);
            }
            if f.torque != Vec3::ZERO {
                rb.add_torque(f.torque, true);
            }
        }
        // At rest: Rapier stops integrating the body, and the next updates skip the car until
        // something wakes it (a touch, a joint, a new input, the user's velocity or transform).
        car.rt.sleep_if_at_rest(handle.0, &car.options, bodies);
    }
}

/// After bevy_rapier's `SyncBackend` (so Rapier has the new and moved colliders, and the next
/// frame's casts see them): a collider added, reshaped or moved near a resting car makes it
/// sense once more at its next update, where a changed contact wakes it. Colliders of dynamic
/// bodies are left out: one that touches the car wakes it through Rapier, and a wheel standing
/// on an awake dynamic body keeps the car from being dormant. A removed collider needs nothing:
/// a wheel that stood on it finds it gone and the car wakes.
#[allow(clippy::type_complexity)]
fn recheck_resting_cars(
    changed: Query<
        &RapierColliderHandle,
        Or<(
            Added<RapierColliderHandle>,
            Changed<Collider>,
            Changed<GlobalTransform>,
        )>,
    >,
    mut cars: Query<(&mut GriplineCarState, &RapierRigidBodyHandle)>,
    ctx: WriteRapierContext,
) {
    let Ok(ctx) = ctx.single() else {
        return;
    };
    let (bodies, colliders) = (&ctx.rigidbody_set.bodies, &ctx.colliders.colliders);
    let mut boxes = Vec::new();
    for handle in &changed {
        let Some(co) = colliders.get(handle.0) else {
            continue;
        };
        if co
            .parent()
            .and_then(|p| bodies.get(p))
            .is_some_and(|b| b.is_dynamic())
        {
            continue;
        }
        let b = co.compute_aabb();
        boxes.push((b.mins, b.maxs));
    }
    if boxes.is_empty() {
        return;
    }
    for (mut state, body) in &mut cars {
        if !state.core().is_at_rest() {
            continue;
        }
        let Some(rb) = bodies.get(body.0) else {
            continue;
        };
        if crate::near_any(state.core().spec(), rb.translation(), &boxes) {
            if let Some(car) = state.rapier_mut() {
                car.rt.recheck(&car.options);
            }
        }
    }
}

/// A car going away (despawned, or its runtime removed) takes back the forces its last step
/// left on the dynamic bodies under its wheels.
fn release_ground_forces(
    removed: On<Remove, GriplineCarState>,
    mut cars: Query<&mut GriplineCarState>,
    mut ctx: WriteRapierContext,
) {
    let (Ok(mut car), Ok(mut ctx)) = (cars.get_mut(removed.entity), ctx.single_mut()) else {
        return;
    };
    if let Some(car) = car.rapier_mut() {
        car.rt.release_ground_forces(&mut ctx.rigidbody_set.bodies);
    }
}

/// Re-applies an edited car file to the Rapier cars built from it: spec, mass and collider.
fn reload_cars(
    mut commands: Commands,
    mut events: MessageReader<AssetEvent<CarAsset>>,
    specs: Res<Assets<CarAsset>>,
    mut cars: Query<(
        Entity,
        &GriplineCar,
        &mut GriplineCarState,
        &mut AdditionalMassProperties,
    )>,
) {
    for (id, spec) in modified_specs(&mut events, &specs) {
        for (entity, config, mut car, mut mass) in &mut cars {
            if built_from(config, id) {
                info!("gripline: reloaded {}", spec.name());
                car.set_spec(spec.clone());
                *mass = mass_properties(&spec);
                commands.entity(car.collider).despawn();
                car.collider = spawn_collider(&mut commands, entity, &spec, &config.options);
            }
        }
    }
}
