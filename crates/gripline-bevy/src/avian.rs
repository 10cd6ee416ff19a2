//! The Avian backend of the plugin: [`GriplineAvianPlugin`], next to avian3d's
//! `PhysicsPlugins` (feature `avian`, avian3d 0.7).
//!
//! Owns the Avian calls and nothing else: the chassis body and collider (mass and inertia from
//! the spec, centre of mass at the body origin), the wheel casts through Avian's
//! [`SpatialQuery`] (rays, spheres or cylinders, never the car's own colliders or sensors, the
//! collision groups' filter as a layer mask), the ground's velocity at each contact from its
//! body's linear and angular velocity, the step's forces at their points and the ground
//! reactions onto dynamic bodies through Avian's [`Forces`], and a parked car's sleep. What to
//! cast, how far, when a car may rest and every force are the core's (`gripline::host`, the step).
//!
//! ```no_run
//! use avian3d::prelude::*;
//! use bevy::prelude::*;
//! use gripline_bevy::{CarInput, GriplineAvianPlugin, GriplineCar};
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     // Avian's cuboid takes full lengths.
//!     commands.spawn((RigidBody::Static, Collider::cuboid(200.0, 1.0, 200.0), Transform::from_xyz(0.0, -0.5, 0.0)));
//!     commands.spawn((GriplineCar::from_asset(assets.load("cars/mustang-gt-2015.toml")), Transform::default()));
//! }
//!
//! fn drive(mut cars: Query<&mut CarInput>) {
//!     for mut input in &mut cars {
//!         input.0.throttle = 1.0;
//!     }
//! }
//!
//! App::new()
//!     .add_plugins((MinimalPlugins, AssetPlugin::default(), TransformPlugin))
//!     .add_plugins(PhysicsPlugins::default())
//!     .add_plugins(GriplineAvianPlugin::default())
//!     .add_systems(Startup, setup)
//!     .add_systems(FixedUpdate, drive)
//!     .run();
//! ```
//!
//! Both plugins run in `FixedPostUpdate` by default (`PhysicsPlugins::new(schedule)` and
//! [`GriplineAvianPlugin::in_schedule`] move them together). A car is built before Avian's
//! `PhysicsSystems::Prepare` (so Avian takes its lifted transform), and the three
//! [`GriplineSet`]s run between `Prepare` and `StepSimulation`.
//!
//! What differs from the Rapier backend, and why:
//! - Avian clears the forces given through [`Forces`] after every step, so a user's own
//!   forces (through `Forces` or the constant-force components) simply add to gripline's, and a
//!   car going away leaves nothing on the bodies under it.
//! - A parked car's body is put to sleep by inserting Avian's [`Sleeping`] (its island sleeps
//!   with it); Avian never puts a car's body to sleep on its own (its `SleepThreshold` is
//!   negative), since only the core knows when a car is at rest. While the body sleeps Avian does
//!   not integrate it, so it needs no forces; a touch, a changed `Transform` or velocity, or a
//!   force wakes it.
//! - The chassis' speculative margin plays the Rapier backend's soft CCD ([`CarOptions::ccd`]):
//!   a few millimetres ([`MIN_SPECULATIVE_MARGIN`]), unbounded while the car is fast on four
//!   wheels with a wall ahead (the same wall probe). Not Avian's swept CCD (`SweptCcd`): it
//!   made Avian's step cost 31.5 µs a car instead of 2.9 µs (100 Mustangs driving, this
//!   project's 2-core machine) and the margin alone stops a 100 km/h car at a wall's face.
//! - [`CarOptions::query_reuse_steps`] is Rapier's and is ignored. A dynamic body on joints
//!   under a wheel (a seesaw) is held still in the tyre rows, as on Rapier (Avian solves joints
//!   with its `xpbd_joints` feature, in its defaults; without it a joint holds nothing).
//! - As on Rapier, a collider added, reshaped or moved near a resting car (not a dynamic
//!   body's) makes it sense once more at its next update.

use avian3d::dynamics::solver::joint_graph::JointGraph;
use avian3d::prelude::{
    AngularInertia, AngularVelocity, CenterOfMass, Collider, ColliderDensity, ColliderOf,
    CollisionLayers, ComputedAngularInertia, ComputedCenterOfMass, ComputedMass, Forces, Friction,
    Gravity, LayerMask, LinearVelocity, Mass, NoAutoAngularInertia, NoAutoCenterOfMass, NoAutoMass,
    PhysicsSystems, Position, ReadRigidBodyForces, RigidBody, Rotation, Sensor, ShapeCastConfig,
    SleepThreshold, Sleeping, SpatialQuery, SpatialQueryFilter, SpeculativeMargin,
    WriteRigidBodyForces,
};
use bevy::ecs::query::QueryData;
use bevy::ecs::schedule::{InternedScheduleLabel, ScheduleLabel};
use bevy::prelude::*;
use gripline::host::{self, Dormancy, RestGate, WheelCast};
use gripline::{
    Car, ChassisState, DriverInput, GroundBody, Sensed, StepOutput, ValidCarSpec, WheelContact,
    MAX_WHEELS,
};

use crate::{
    add_shared, built_from, lift_to_ride_height, modified_specs, spec_to_build, CarAsset, CarHits,
    CarInput, CarLoadError, CarLoadFailed, CarOptions, CarWheelHit, EngineRuntime, EngineSide,
    GriplineCar, GriplineCarState, GriplineSet, SurfaceFriction,
};

/// The plugin on Avian. Runs in `FixedPostUpdate` (Avian's default) unless told otherwise; put
/// `PhysicsPlugins` in the same schedule.
#[derive(Debug, Clone)]
pub struct GriplineAvianPlugin {
    schedule: InternedScheduleLabel,
}

impl Default for GriplineAvianPlugin {
    fn default() -> Self {
        Self {
            schedule: FixedPostUpdate.intern(),
        }
    }
}

impl GriplineAvianPlugin {
    /// Runs the car systems in `schedule` (the one `PhysicsPlugins::new` was given).
    pub fn in_schedule(schedule: impl ScheduleLabel) -> Self {
        Self {
            schedule: schedule.intern(),
        }
    }
}

impl Plugin for GriplineAvianPlugin {
    fn build(&self, app: &mut App) {
        add_shared(app, self.schedule);
        app.configure_sets(
            self.schedule,
            (GriplineSet::Sense, GriplineSet::Step, GriplineSet::Apply)
                .after(PhysicsSystems::Prepare)
                .before(PhysicsSystems::StepSimulation),
        )
        .add_systems(
            self.schedule,
            (
                build_cars.before(PhysicsSystems::Prepare),
                sense.in_set(GriplineSet::Sense),
                (apply, recheck_resting_cars)
                    .chain()
                    .in_set(GriplineSet::Apply),
            ),
        )
        .add_systems(Update, reload_cars);
    }
}

/// What one wheel's cast hit, kept for the reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AvianHit {
    /// The collider under the wheel.
    collider: Entity,
    /// Its body, if it is dynamic (the one the wheel's reaction pushes).
    dynamic_body: Option<Entity>,
    contact: WheelContact,
}

/// A car's runtime on Avian: the core car, what its wheels hit, its rest machine.
#[derive(Debug, Clone)]
pub(crate) struct AvianSide {
    car: Car,
    hits: [Option<AvianHit>; MAX_WHEELS],
    /// A wall lies in the chassis' path within the coming step (`host::wall_probe`).
    wall_ahead: bool,
    /// Per wheel: the dynamic body it stood on at the last sense, that body's pose then, and
    /// the step since (for `host::ground_motion`).
    grounds: [Option<(Entity, Vec3, Quat)>; MAX_WHEELS],
    step_dt: f32,
    gate: RestGate,
}

impl EngineSide for AvianSide {
    fn car(&self) -> &Car {
        &self.car
    }
    fn car_mut(&mut self) -> &mut Car {
        &mut self.car
    }
    fn reset(&mut self) {
        self.car.reset();
    }
    fn was_dormant(&self) -> bool {
        self.gate.was_dormant()
    }
    fn hits(&self) -> CarHits {
        CarHits {
            wheels: self.hits.map(|h| {
                h.map(|h| CarWheelHit {
                    collider: Some(h.collider),
                    contact: h.contact,
                })
            }),
        }
    }
    fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> &StepOutput {
        self.step_dt = if dt > 0.0 && dt.is_finite() { dt } else { 0.0 };
        self.car.update(input, sensed, dt)
    }
}

impl GriplineCarState {
    fn avian(&self) -> Option<&AvianSide> {
        match &self.engine {
            EngineRuntime::Avian(s) => Some(s),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }
    fn avian_mut(&mut self) -> Option<&mut AvianSide> {
        match &mut self.engine {
            EngineRuntime::Avian(s) => Some(s),
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }
}

/// Beside each Avian car: what lets an update pass over a dormant one without reading its
/// runtime (the core's [`Dormancy`] over entities: the car, the colliders under its wheels),
/// with the input it went dormant with.
#[derive(Component, Debug, Clone, Copy)]
pub(crate) struct AvianParked {
    record: Dormancy<Entity, Entity>,
    input: DriverInput,
}

impl AvianParked {
    fn of(side: &AvianSide, body: Entity, input: DriverInput) -> Self {
        let grounds = side.hits.map(|h| h.map(|h| h.collider));
        Self {
            record: Dormancy::new(side.gate.was_dormant(), body, grounds),
            input,
        }
    }
}

/// The chassis collider of a car, on the car's own entity: the same boxes as the Rapier
/// backend's. (Not a child as on Rapier: Avian 0.7 moves a child collider to its body at the
/// start of its step but sweeps its box for the broad phase from where it was, so the box
/// missed the coming step's travel and a Mustang drove 0.73 m into a wall at 100 km/h at 1/30 s;
/// on the body's entity it stops at the wall's face.)
fn insert_collider(
    commands: &mut Commands,
    car: Entity,
    spec: &ValidCarSpec,
    options: &CarOptions,
) {
    let parts = options
        .chassis_boxes(spec)
        .into_iter()
        .map(|(c, h)| {
            // Avian's cuboid takes full lengths.
            let full = h * 2.0;
            (c, Quat::IDENTITY, Collider::cuboid(full.x, full.y, full.z))
        })
        .collect();
    commands.entity(car).insert((
        Collider::compound(parts),
        ColliderDensity(0.0),
        Friction::new(options.body_friction),
        layers(options),
    ));
}

fn layers(options: &CarOptions) -> CollisionLayers {
    CollisionLayers::from_bits(options.groups.memberships, options.groups.filter)
}

/// The chassis' mass properties from the spec alone (its collider has no density).
fn mass_properties(spec: &ValidCarSpec) -> (Mass, AngularInertia, CenterOfMass) {
    (
        Mass(spec.mass()),
        AngularInertia::new(spec.inertia()),
        CenterOfMass(Vec3::ZERO),
    )
}

/// Builds the bodies of cars whose spec became available (before Avian's `Prepare`, which
/// takes the lifted transform as the body's position).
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
        let Some(spec) = spec_to_build(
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
        lift_to_ride_height(&mut transform, &spec);
        insert_collider(&mut commands, entity, &spec, &car.options);
        let side = AvianSide {
            car: Car::new(spec.clone()),
            hits: [None; MAX_WHEELS],
            wall_ahead: false,
            grounds: [None; MAX_WHEELS],
            step_dt: 0.0,
            gate: RestGate::default(),
        };
        let parked = AvianParked::of(&side, entity, DriverInput::default());
        let mut e = commands.entity(entity);
        e.insert((
            RigidBody::Dynamic,
            mass_properties(&spec),
            (NoAutoMass, NoAutoAngularInertia, NoAutoCenterOfMass),
            Position(transform.translation),
            Rotation(transform.rotation),
            SpeculativeMargin(MIN_SPECULATIVE_MARGIN),
            // Only the core knows when a car is at rest: the plugin puts it to sleep.
            SleepThreshold {
                linear: -1.0,
                angular: -1.0,
            },
            parked,
            GriplineCarState::new(EngineRuntime::Avian(side), entity),
        ));
    }
}

/// What sensing reads of a collider.
#[derive(QueryData)]
struct ColliderView {
    collider: &'static Collider,
    of: Option<&'static ColliderOf>,
    position: &'static Position,
    rotation: &'static Rotation,
    friction: Option<&'static Friction>,
    sensor: Has<Sensor>,
}

/// What sensing reads of a body: the car's chassis or the ground under a wheel.
#[derive(QueryData)]
struct BodyView {
    rb: &'static RigidBody,
    position: &'static Position,
    rotation: &'static Rotation,
    linear: &'static LinearVelocity,
    angular: &'static AngularVelocity,
    mass: &'static ComputedMass,
    inertia: &'static ComputedAngularInertia,
    com: &'static ComputedCenterOfMass,
    sleeping: Has<Sleeping>,
}

impl BodyViewItem<'_, '_> {
    fn com_world(&self) -> Vec3 {
        self.position.0 + self.rotation.0 * self.com.0
    }
    fn velocity_at(&self, point: Vec3) -> Vec3 {
        self.linear.0 + self.angular.0.cross(point - self.com_world())
    }
    /// The body as the core sees ground (`None` for a static body).
    fn ground_body(&self, entity: Entity) -> Option<GroundBody> {
        if self.rb.is_static() {
            return None;
        }
        let (inv_mass, inv_inertia_world) = if self.rb.is_dynamic() {
            (
                self.mass.inverse(),
                self.inertia.rotated(self.rotation.0).inverse().to_mat3(),
            )
        } else {
            (0.0, Mat3::ZERO)
        };
        Some(GroundBody {
            key: entity.to_bits(),
            angular_velocity_world: self.angular.0,
            center_of_mass_world: self.com_world(),
            inv_mass,
            inv_inertia_world,
        })
    }
}

/// Whether the ground collider `e` holds still for a dormant car: it exists and has no body,
/// or a static one, or one Avian has asleep.
fn ground_is_still(e: Entity, colliders: &Query<ColliderView>, bodies: &Query<BodyView>) -> bool {
    colliders.get(e).is_ok_and(|c| {
        c.of.is_none_or(|of| {
            bodies
                .get(of.body)
                .is_ok_and(|b| b.rb.is_static() || b.sleeping)
        })
    })
}

/// [`GriplineSet::Sense`]: wheel casts against the Avian world.
#[allow(clippy::type_complexity)]
fn sense(
    mut cars: Query<(
        Entity,
        Ref<GriplineCar>,
        &mut GriplineCarState,
        &CarInput,
        &mut AvianParked,
    )>,
    spatial: SpatialQuery,
    colliders: Query<ColliderView>,
    bodies: Query<BodyView>,
    gravity: Option<Res<Gravity>>,
    joints: Option<Res<JointGraph>>,
    mut commands: Commands,
) {
    let gravity = gravity.map_or(Vec3::new(0.0, -9.81, 0.0), |g| g.0);
    for (entity, config, mut state, input, mut parked) in &mut cars {
        let Ok(body) = bodies.get(entity) else {
            continue;
        };
        // A parked car nothing has disturbed costs nothing (see the Rapier backend).
        if parked.record.is_dormant()
            && !state.is_changed()
            && !config.is_changed()
            && input.0 == parked.input
            && body.sleeping
            && parked
                .record
                .stays(|_| true, |g| ground_is_still(g, &colliders, &bodies))
        {
            continue;
        }
        let state = &mut *state;
        let Some(car) = state.avian_mut() else {
            continue;
        };
        let options = &config.options;
        let dormant =
            car.gate
                .begin_update(&mut car.car, options.rest, &input.0, body.sleeping, || {
                    car.hits.iter().all(|h| {
                        h.is_some_and(|h| ground_is_still(h.collider, &colliders, &bodies))
                    })
                });
        if dormant {
            *parked = AvianParked::of(car, entity, input.0);
            state.sensed = None;
            continue;
        }
        if body.sleeping {
            // Driven, or its ground moved: awake before Avian's step (see `wake`).
            wake(&mut commands, entity);
        }
        let chassis = ChassisState {
            position_world: body.position.0,
            rotation: body.rotation.0,
            linear_velocity_world: body.linear.0,
            angular_velocity_world: body.angular.0,
        };
        let mut sensed = sense_wheels(
            car, entity, &chassis, options, &spatial, &colliders, &bodies, gravity,
        );
        if let Some(joints) = &joints {
            hold_jointed_grounds(&mut sensed, car, joints);
        }
        car.gate.sensed();
        *parked = AvianParked::of(car, entity, input.0);
        state.sensed = Some(sensed);
    }
}

/// Wakes a car's body (and its island) before Avian's step, by taking its `Sleeping` away:
/// Avian 0.7 wakes a sleeping body that was given forces only at the end of its step, which
/// it does not integrate, so a parked car driven off would lose its first step's forces.
fn wake(commands: &mut Commands, entity: Entity) {
    commands.entity(entity).try_remove::<Sleeping>();
}

/// Puts a car's body to sleep (and its island): at rest, as Rapier's `sleep` leaves a body,
/// with no velocity. The core's rest state has none; the body's last few mm/s are set aside
/// without Avian's change detection, which would read them as a user's and wake the body.
fn sleep(commands: &mut Commands, entity: Entity) {
    commands.queue(move |world: &mut World| {
        let Ok(mut e) = world.get_entity_mut(entity) else {
            return;
        };
        if let Some(mut v) = e.get_mut::<LinearVelocity>() {
            v.bypass_change_detection().0 = Vec3::ZERO;
        }
        if let Some(mut w) = e.get_mut::<AngularVelocity>() {
            w.bypass_change_detection().0 = Vec3::ZERO;
        }
        e.insert(Sleeping);
    });
}

/// Makes every dynamic ground body that hangs on joints (a seesaw, a hinged deck) immovable in
/// the car's tyre rows, its reactions still applied to it: the Rapier adapter's rule
/// (`gripline_rapier::hold_jointed_grounds`, where a car parked on a 100 kg seesaw slid down it
/// when the rows read the seesaw as a free 100 kg body).
fn hold_jointed_grounds(sensed: &mut Sensed, car: &AvianSide, joints: &JointGraph) {
    for (contact, hit) in sensed.contacts.iter_mut().zip(&car.hits) {
        let (Some(c), Some(body)) = (contact.as_mut(), hit.and_then(|h| h.dynamic_body)) else {
            continue;
        };
        if let Some(g) = c.ground_body.as_mut() {
            if joints.joints_of(body).next().is_some() {
                g.inv_mass = 0.0;
                g.inv_inertia_world = Mat3::ZERO;
            }
        }
    }
}

/// Casts a car's wheels (`options.wheel_cast`) and returns what the core needs, keeping the
/// hits for the reactions.
#[allow(clippy::too_many_arguments)]
fn sense_wheels(
    car: &mut AvianSide,
    entity: Entity,
    chassis: &ChassisState,
    options: &CarOptions,
    spatial: &SpatialQuery,
    colliders: &Query<ColliderView>,
    bodies: &Query<BodyView>,
    gravity: Vec3,
) -> Sensed {
    let filter = SpatialQueryFilter::from_mask(LayerMask(options.groups.filter));
    // Never the car's own colliders, never sensors.
    let predicate = |e: Entity| {
        colliders
            .get(e)
            .is_ok_and(|c| !c.sensor && c.of.is_none_or(|of| of.body != entity))
    };
    let spec = car.car.spec();
    let probes = host::wheel_probes(spec, chassis);
    let wall = if options.ccd {
        host::wall_probe(spec, chassis, options.ground_clearance)
    } else {
        None
    };
    let shape = match options.wheel_cast {
        WheelCast::Ray => None,
        WheelCast::Sphere => Some((Collider::sphere(probes[0].radius), chassis.rotation)),
        WheelCast::Cylinder => Some((
            Collider::cylinder(probes[0].radius, options.tyre_width),
            chassis.rotation * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        )),
    };
    let mut contacts = [None; MAX_WHEELS];
    let (grounds_before, dt) = (car.grounds, car.step_dt);
    let mut grounds_now = [None; MAX_WHEELS];
    for (i, probe) in probes.iter().enumerate() {
        let hit = cast_wheel(probe, shape.as_ref(), spatial, &filter, &predicate);
        car.hits[i] = hit.map(|(collider, point, normal, distance)| {
            let co = colliders.get(collider).ok();
            let normal = co
                .as_ref()
                .map_or(normal, |c| exact_normal(c, point, normal));
            let body = co
                .as_ref()
                .and_then(|c| c.of)
                .and_then(|of| bodies.get(of.body).ok().map(|b| (of.body, b)));
            let friction = match &options.surface {
                SurfaceFriction::Uniform => 1.0,
                SurfaceFriction::Collider => co
                    .as_ref()
                    .and_then(|c| c.friction)
                    .map_or(1.0, |f| f.dynamic_coefficient),
                SurfaceFriction::Table(t) => t.get(&collider).copied().unwrap_or(1.0),
            };
            let mut velocity = body
                .as_ref()
                .map_or(Vec3::ZERO, |(_, b)| b.velocity_at(point));
            let mut ground_body = body.as_ref().and_then(|(e, b)| b.ground_body(*e));
            if let (Some((e, b)), Some(g)) = (&body, ground_body.as_mut()) {
                if b.rb.is_dynamic() {
                    // A dynamic body's velocity as it moved since the last sense, as on Rapier
                    // (`host::ground_motion`): Avian's stored velocity of a seesaw pressed onto
                    // its end by a car let the car creep down it at 7.7 mm/s.
                    let now = (b.position.0, b.rotation.0);
                    if let Some((was, p0, r0)) = grounds_before[i] {
                        let motion = host::ground_motion((p0, r0), now, point, dt);
                        if let (true, Some((v, w))) = (was == *e, motion) {
                            velocity = v;
                            g.angular_velocity_world = w;
                        }
                    }
                    grounds_now[i] = Some((*e, now.0, now.1));
                }
            }
            let contact = WheelContact {
                point_world: point,
                normal_world: normal,
                distance_m: distance,
                ground_velocity_world: velocity,
                friction,
                ground_body,
            };
            AvianHit {
                collider,
                dynamic_body: body.filter(|(_, b)| b.rb.is_dynamic()).map(|(e, _)| e),
                contact,
            }
        });
        contacts[i] = car.hits[i].map(|h| h.contact);
    }
    car.grounds = grounds_now;
    car.wall_ahead = wall.is_some_and(|w| {
        Dir3::new(w.dir_world).ok().is_some_and(|dir| {
            spatial
                .cast_ray_predicate(w.origin_world, dir, w.reach, true, &filter, &predicate)
                .is_some_and(|h| host::is_wall(h.normal, chassis.rotation * Vec3::Y))
        })
    });
    Sensed {
        chassis: *chassis,
        contacts,
        gravity_world: gravity,
    }
}

/// The chassis' speculative margin for the coming step (m): the Rapier backend's soft-CCD
/// look-ahead (`host::soft_ccd_prediction`: on four wheels, fast, with a wall ahead), else
/// [`MIN_SPECULATIVE_MARGIN`]. Avian's default margin is unbounded, and its speculative
/// contacts with bumps passing under the body (5 cm below an 8 cm bump's crest) kicked a car
/// crossing them square on into a 7° roll and an 85° yaw at 1/30 s.
fn speculative_margin(car: &AvianSide, speed: f32, dt: f32) -> f32 {
    if host::soft_ccd_prediction(car.car.output(), car.wall_ahead, speed, dt) > 0.0 {
        f32::MAX
    } else {
        MIN_SPECULATIVE_MARGIN
    }
}

/// The chassis' speculative margin when no wall is ahead (m): Rapier's default prediction
/// distance is 2 mm; a few millimetres keep a body resting on its collider steady.
pub const MIN_SPECULATIVE_MARGIN: f32 = 0.005;

/// One wheel's cast: a ray, or the wheel's shape swept along the suspension (falling back to
/// the ray where the shape cast misses ground its axis ray hits): the collider hit, the point,
/// the normal and the distance the step reads.
fn cast_wheel(
    probe: &host::WheelProbe,
    shape: Option<&(Collider, Quat)>,
    spatial: &SpatialQuery,
    filter: &SpatialQueryFilter,
    predicate: &dyn Fn(Entity) -> bool,
) -> Option<(Entity, Vec3, Vec3, f32)> {
    let dir = Dir3::new(probe.dir_world).ok()?;
    let ray = || {
        spatial
            .cast_ray_predicate(
                probe.origin_world,
                dir,
                probe.ray_length,
                true,
                filter,
                predicate,
            )
            .map(|h| {
                (
                    h.entity,
                    probe.origin_world + probe.dir_world * h.distance,
                    h.normal,
                    h.distance,
                )
            })
    };
    let Some((collider, rotation)) = shape else {
        return ray();
    };
    let config = ShapeCastConfig {
        max_distance: probe.cast_travel,
        compute_contact_on_penetration: true,
        ignore_origin_penetration: false,
        ..ShapeCastConfig::DEFAULT
    };
    spatial
        .cast_shape_predicate(
            collider,
            probe.origin_world,
            *rotation,
            dir,
            &config,
            filter,
            predicate,
        )
        .map(|h| {
            let distance = host::shape_hit_distance(probe, h.point1, h.normal1, h.distance);
            (h.entity, h.point1, h.normal1, distance)
        })
        .or_else(ray)
}

/// The surface normal at a cast's hit `point`: parry casts against cylinders and cones by an
/// iterative method whose normal is off by a few degrees (see the Rapier adapter); their
/// point projection is exact, so the normal is taken from it there.
fn exact_normal(c: &ColliderViewItem, point: Vec3, normal: Vec3) -> Vec3 {
    use avian3d::parry::shape::ShapeType;
    let iterative = matches!(
        c.collider.shape_scaled().shape_type(),
        ShapeType::Cylinder | ShapeType::Cone
    );
    if !iterative {
        return normal;
    }
    let outside = point + normal * 0.01;
    let (proj, inside) = c
        .collider
        .project_point(*c.position, *c.rotation, outside, false);
    if inside {
        return normal;
    }
    let n = (outside - proj).normalize_or_zero();
    if n == Vec3::ZERO {
        normal
    } else {
        n
    }
}

/// [`GriplineSet::Apply`]: the step's forces onto the chassis at their points and the
/// reactions onto dynamic bodies under the wheels (Avian clears both after its step), and a
/// car at rest put to sleep.
fn apply(
    mut commands: Commands,
    mut cars: Query<(
        Entity,
        &GriplineCar,
        &GriplineCarState,
        &AvianParked,
        Has<Sleeping>,
    )>,
    mut forces: Query<Forces>,
    mut margins: Query<&mut SpeculativeMargin>,
    time: Res<Time>,
) {
    let dt = time.delta_secs();
    for (entity, config, state, parked, asleep) in &mut cars {
        let Some(car) = state.avian() else {
            continue;
        };
        let rest = config.options.rest;
        if parked.record.is_dormant() || car.gate.was_dormant() {
            continue;
        }
        let out = car.car.output();
        // A car that was at rest and stayed so: asleep already, nothing to integrate.
        if car.gate.needs_apply(&car.car, rest) {
            if let Ok(mut body) = forces.get_mut(entity) {
                let want = speculative_margin(car, body.linear_velocity().length(), dt);
                if let Ok(mut m) = margins.get_mut(entity) {
                    if (m.0 - want).abs() > 0.01 {
                        m.0 = want;
                    }
                }
                // Through Avian's waking forces, except in the step that puts the car to sleep:
                // they reset its sleep timer, which Avian reads as a wake-up in the very step
                // the car would sleep. (Non-waking forces in every step are not an option: a car
                // woken from sleep by a change of its velocity and then driven only by them
                // drove through a wall at 100 km/h, 0.8 m deep at 1/30 s, where with waking
                // forces it stops at the wall's face.)
                let waking = asleep || !car.gate.should_sleep(&car.car, rest);
                let mut push = |f: Vec3, at: Option<Vec3>| match (waking, at) {
                    (true, Some(p)) => body.apply_force_at_point(f, p),
                    (true, None) => body.apply_torque(f),
                    (false, Some(p)) => body.non_waking().apply_force_at_point(f, p),
                    (false, None) => body.non_waking().apply_torque(f),
                };
                for f in out.forces.iter() {
                    if f.force_world != Vec3::ZERO {
                        push(f.force_world, Some(f.point_world));
                    }
                }
                if out.torque_world != Vec3::ZERO {
                    push(out.torque_world, None);
                }
            }
            // What each dynamic body under a wheel takes: `host::ground_push`'s force at the
            // contact (Avian turns it into the torque about the body's centre of mass).
            for (hit, reaction) in car.hits.iter().zip(&out.ground_reactions) {
                let Some(ground) = hit.and_then(|h| h.dynamic_body) else {
                    continue;
                };
                if reaction.force_world == Vec3::ZERO {
                    continue;
                }
                if let Ok(mut g) = forces.get_mut(ground) {
                    g.apply_force_at_point(-reaction.force_world, reaction.point_world);
                }
            }
        }
        if car.gate.should_sleep(&car.car, rest) && !asleep {
            sleep(&mut commands, entity);
        }
    }
}

/// A collider added, reshaped or moved near a resting car (not one of a dynamic body's: those
/// wake it by touching it) makes it sense once more at its next update, where a changed contact
/// wakes it (the Rapier backend's rule).
#[allow(clippy::type_complexity)]
fn recheck_resting_cars(
    changed: Query<
        (&Collider, &Position, &Rotation, Option<&ColliderOf>),
        Or<(
            Added<Collider>,
            Changed<Collider>,
            Changed<Position>,
            Changed<Rotation>,
        )>,
    >,
    rigid: Query<&RigidBody>,
    mut cars: Query<(&mut GriplineCarState, &GriplineCar, &Position)>,
) {
    use avian3d::collision::collider::SimpleCollider;
    let boxes: Vec<(Vec3, Vec3)> = changed
        .iter()
        .filter(|(.., of)| of.is_none_or(|of| rigid.get(of.body).is_ok_and(|rb| !rb.is_dynamic())))
        .map(|(c, p, r, _)| {
            let b = c.aabb(p.0, *r);
            (b.min, b.max)
        })
        .collect();
    if boxes.is_empty() {
        return;
    }
    for (mut state, config, position) in &mut cars {
        if !state.core().is_at_rest() || !crate::near_any(state.core().spec(), position.0, &boxes) {
            continue;
        }
        if let Some(car) = state.avian_mut() {
            car.gate.recheck(&car.car, config.options.rest);
        }
    }
}

/// Re-applies an edited car file to the Avian cars built from it: spec, mass and collider.
fn reload_cars(
    mut commands: Commands,
    mut events: MessageReader<AssetEvent<CarAsset>>,
    specs: Res<Assets<CarAsset>>,
    mut cars: Query<(Entity, &GriplineCar, &mut GriplineCarState), With<AvianParked>>,
) {
    for (id, spec) in modified_specs(&mut events, &specs) {
        for (entity, config, mut car) in &mut cars {
            if built_from(config, id) {
                info!("gripline: reloaded {}", spec.name());
                car.set_spec(spec.clone());
                commands.entity(entity).insert(mass_properties(&spec));
                insert_collider(&mut commands, entity, &spec, &config.options);
            }
        }
    }
}
