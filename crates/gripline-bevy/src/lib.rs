//! # gripline-bevy — gripline cars in a Bevy physics world: bevy_rapier3d or Avian
//!
//! One API for both engines. Add the plugin for yours — [`GriplinePlugin`] next to bevy_rapier's
//! `RapierPhysicsPlugin` (feature `rapier`, on by default), or
//! `GriplineAvianPlugin` (module `avian`) next to Avian's `PhysicsPlugins` (feature
//! `avian`) — each in its engine's schedule, spawn an entity with a [`GriplineCar`] and a
//! [`Transform`] at the ground point under it, and drive it through its [`CarInput`]. The
//! plugin builds the chassis rigid body and collider from the car file, and every step runs
//! gripline's contract in three public sets: [`GriplineSet::Sense`] (wheel casts in the
//! engine's world), [`GriplineSet::Step`] (the core) and [`GriplineSet::Apply`] (forces onto the
//! chassis, reactions onto dynamic ground), all before the engine's simulation step.
//! [`CarTelemetry`] holds the last step's telemetry; children with a [`WheelVisual`] follow
//! suspension travel, steer and spin. Everything but the two plugins is the same type whichever
//! engine runs: [`GriplineCar`], [`CarOptions`], [`CarInput`], [`CarTelemetry`],
//! [`CarEventMessage`], [`GriplineCarState`], [`CarLoadError`], the asset loader and hot reload.
//!
//! [`GriplineCar`] is what you configure (where the spec comes from, build options); the plugin
//! adds the car's runtime, [`GriplineCarState`] (the core car, its last output and contacts),
//! when it builds the car. Car files are assets ([`CarAsset`], loaded by [`CarFileLoader`] from
//! `.toml`); a file with an error leaves the entity in place with a [`CarLoadError`] (its field
//! path and reason) and sends a [`CarLoadFailed`] message; the car is built once the file loads.
//! Editing a loaded car file re-applies it to the running car, its mass and its collider (with
//! Bevy's `file_watcher` feature). A user's own forces on a car's body add to gripline's
//! (bevy_rapier's `ExternalForce` and `ExternalImpulse`; Avian's `Forces` and constant forces).
//! Every step's events (gear changes, lock-ups, slides, landings, assists:
//! [`gripline::events`]) arrive as [`CarEventMessage`]s with the car's entity, and the per-wheel
//! slide speed, slip power and load for sound and effects are in [`CarTelemetry`]
//! (`examples/events.rs` wires them to sound).
//!
//! A parked car costs nothing: once the core is at rest its body is put to sleep, and while
//! the engine keeps it asleep (nothing touched it), its input stays and its ground is fixed or
//! asleep, the car is skipped ([`GriplineCarState::was_dormant`]). A new input, a touch, or the
//! user setting its velocity or `Transform` wakes it; on Rapier, a collider added, reshaped or
//! moved near it (not one of a dynamic body's: those wake it by touching it) makes it sense once
//! more, and a changed contact wakes it; a wheel's ground removed wakes it. What reaches
//! Rapier in bevy_rapier's `SyncBackend` (a new `Velocity`, `Transform` or `ExternalForce`)
//! comes after the Sense set: the car wakes at the next update, so for one step its body has
//! the forces of its last applied step (with a new `ExternalForce`, the user's force alone).
//! A change of gravity needs the car woken (`GriplineCarState::wake`).
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy_rapier3d::prelude::*;
//! use gripline_bevy::{CarInput, GriplineCar, GriplinePlugin};
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>) {
//!     commands.spawn((Collider::cuboid(100.0, 0.5, 100.0), Transform::from_xyz(0.0, -0.5, 0.0)));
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
//!     .add_plugins(RapierPhysicsPlugin::<NoUserData>::default().in_fixed_schedule())
//!     .add_plugins(GriplinePlugin::default())
//!     .add_systems(Startup, setup)
//!     .add_systems(FixedUpdate, drive.before(gripline_bevy::GriplineSet::Sense))
//!     .run();
//! ```
//!
//! The same app on Avian (`gripline-bevy = { version = "0.1", default-features = false,
//! features = ["avian"] }`): `avian3d::prelude::*`'s `Collider::cuboid(200.0, 1.0, 200.0)` and
//! `RigidBody::Static` for the ground, `PhysicsPlugins::default()` and
//! `GriplineAvianPlugin::default()` in place of the two Rapier plugins (both run in
//! `FixedPostUpdate`, so `drive` can stay in `FixedUpdate`); see the module `avian`.
#![warn(missing_docs)]

#[cfg(not(any(feature = "rapier", feature = "avian")))]
compile_error!(
    "gripline-bevy needs a physics engine: enable the feature `rapier` (the default) or `avian`"
);

use std::collections::HashMap;
use std::sync::Arc;

/// The repository's README and this crate's, compiled as doctests so their Rust and Bevy
/// examples cannot drift from the API.
#[cfg(all(doctest, feature = "rapier", feature = "avian"))]
#[doc = include_str!("../../../README.md")]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, LoadContext};
use bevy::prelude::*;
use gripline::{
    Car, Corner, DriverInput, Sensed, StepOutput, Telemetry, ValidCarSpec, WheelContact,
};

pub use gripline;
pub use gripline::host::WheelCast;
#[cfg(feature = "rapier")]
pub use gripline_rapier;

#[cfg(feature = "avian")]
pub mod avian;
#[cfg(feature = "rapier")]
mod rapier;
#[cfg(feature = "ggrs")]
pub mod rollback;

#[cfg(feature = "avian")]
pub use avian::GriplineAvianPlugin;
#[cfg(feature = "rapier")]
pub use rapier::GriplinePlugin;

/// The three stages of gripline's step contract, in order, in the engine's schedule: sensing
/// and stepping, then applying (on Rapier after bevy_rapier's backend sync, which has written the
/// users' own `ExternalForce`s the apply adds to), all before the engine's simulation step.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GriplineSet {
    /// Build new cars; cast every wheel against the engine's world.
    Sense,
    /// Run the core step of every car.
    Step,
    /// Apply forces to the chassis bodies and reactions to dynamic ground.
    Apply,
}

/// What every engine's plugin adds: the car file assets, the messages, the core step, hot
/// reload's spec half and the wheel visuals.
fn add_shared(app: &mut App, schedule: bevy::ecs::schedule::InternedScheduleLabel) {
    if app.world().contains_resource::<SharedAdded>() {
        return;
    }
    app.insert_resource(SharedAdded)
        .init_asset::<CarAsset>()
        .register_asset_loader(CarFileLoader)
        .add_message::<CarLoadFailed>()
        .add_message::<CarEventMessage>()
        .configure_sets(
            schedule,
            (GriplineSet::Sense, GriplineSet::Step, GriplineSet::Apply).chain(),
        )
        .add_systems(schedule, step.in_set(GriplineSet::Step))
        .add_systems(
            PostUpdate,
            update_wheel_visuals.before(TransformSystems::Propagate),
        );
    // Only where gizmos are set up (a render app), so headless apps with the feature still run.
    #[cfg(feature = "debug-draw")]
    app.add_systems(
        PostUpdate,
        debug_draw.run_if(resource_exists::<bevy::gizmos::config::GizmoConfigStore>),
    );
}

/// Marks that [`add_shared`] ran (an app with both engines' plugins adds it once).
#[derive(Resource)]
struct SharedAdded;

/// A validated car file as a Bevy asset. The cars built from it share its spec (one `Arc`:
/// a fleet of one car file keeps one spec in memory and in the caches).
#[derive(Asset, TypePath, Debug, Clone)]
pub struct CarAsset(pub Arc<ValidCarSpec>);

/// Loads `.toml` car files into [`CarAsset`]s; errors name the file, field path and reason.
#[derive(Default, TypePath)]
pub struct CarFileLoader;

/// Why a car file asset failed to load: the file, the field path and the reason.
#[derive(Debug)]
pub struct CarFileError(pub String);

impl std::error::Error for CarFileError {}

impl std::fmt::Display for CarFileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl AssetLoader for CarFileLoader {
    type Asset = CarAsset;
    type Settings = ();
    type Error = CarFileError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        load_context: &mut LoadContext<'_>,
    ) -> Result<CarAsset, CarFileError> {
        let file = load_context.path().to_string();
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .await
            .map_err(|e| CarFileError(format!("{file}: cannot read the file: {e}")))?;
        if bytes.len() > gripline::MAX_CAR_FILE_BYTES {
            return Err(CarFileError(format!(
                "{file}: is {} bytes; a car file has at most {} bytes",
                bytes.len(),
                gripline::MAX_CAR_FILE_BYTES
            )));
        }
        let text = String::from_utf8(bytes)
            .map_err(|_| CarFileError(format!("{file}: is not UTF-8 text: a car file is TOML")))?;
        let spec = gripline::load_car_str(&text, &file).map_err(|e| CarFileError(e.to_string()))?;
        // A car no real car resembles still loads (a game may want one), but says so.
        for w in spec.warnings() {
            bevy::log::warn!("{file}: {w}");
        }
        Ok(CarAsset(Arc::new(spec)))
    }

    fn extensions(&self) -> &[&str] {
        &["toml"]
    }
}

/// Where a car's spec comes from.
#[derive(Debug, Clone)]
pub enum CarSource {
    /// A car file asset (hot-reloaded when it changes).
    Asset(Handle<CarAsset>),
    /// A spec built in code (shared by the cars given the same `Arc`).
    Spec(Arc<ValidCarSpec>),
}

/// Where a wheel's surface friction factor comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SurfaceFriction {
    /// Every surface is dry asphalt (1.0).
    #[default]
    Uniform,
    /// The hit collider's friction coefficient in the engine is the factor (bevy_rapier's
    /// `Friction::coefficient`, Avian's `Friction::dynamic_coefficient`): set 1.0 on asphalt,
    /// 0.55 on gravel, 0.35 on grass. Note that both engines' default friction is 0.5.
    Collider,
    /// A table from collider entity to factor; colliders not in it give 1.0.
    Table(HashMap<Entity, f32>),
}

/// Collision groups as bit masks (bit i is group i + 1), the same on both engines: a chassis
/// collider is a member of `memberships` and touches colliders in `filter`; its wheel casts
/// see only colliders whose memberships meet `filter`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct CollisionGroups {
    /// The groups the chassis is in.
    pub memberships: u32,
    /// The groups the chassis and its wheels interact with.
    pub filter: u32,
}

impl CollisionGroups {
    /// In every group, interacting with every group.
    pub const ALL: Self = Self {
        memberships: u32::MAX,
        filter: u32::MAX,
    };
}

impl Default for CollisionGroups {
    fn default() -> Self {
        Self::ALL
    }
}

/// How a car is built and senses the ground, whichever engine runs it (the engine-neutral half
/// of `gripline_rapier::CarOptions`, which the Rapier plugin converts it to).
#[derive(Debug, Clone, PartialEq)]
pub struct CarOptions {
    /// Wheel cast shape.
    pub wheel_cast: WheelCast,
    /// Surface friction source.
    pub surface: SurfaceFriction,
    /// Chassis collider friction (the body sliding on the ground or a wall).
    pub body_friction: f32,
    /// Ground clearance under the chassis collider at rest (m).
    pub ground_clearance: f32,
    /// Approach and departure angle (degrees): beyond the axles the collider's underside rises
    /// at this angle toward the bumpers. Road cars 12–20°; 0 gives a plain box.
    pub overhang_angle_deg: f32,
    /// Continuous collision detection on the chassis (so a fast car does not tunnel into walls).
    pub ccd: bool,
    /// Collision groups of the chassis collider; wheel casts use the same filter.
    pub groups: CollisionGroups,
    /// Tyre width for [`WheelCast::Cylinder`] (m).
    pub tyre_width: f32,
    /// Rapier only: steps the wheel casts may reuse the colliders found around the car
    /// (`gripline_rapier::CarOptions::query_reuse_steps`); 0 queries every step.
    pub query_reuse_steps: u32,
    /// Let a parked car rest: once the core is at rest its body is put to sleep and its
    /// updates are skipped until it is driven, touched or its ground moves. Default `true`.
    pub rest: bool,
}

impl Default for CarOptions {
    fn default() -> Self {
        Self {
            wheel_cast: WheelCast::Ray,
            surface: SurfaceFriction::Uniform,
            body_friction: 0.5,
            ground_clearance: 0.13,
            overhang_angle_deg: 15.0,
            ccd: true,
            groups: CollisionGroups::ALL,
            tyre_width: 0.22,
            query_reuse_steps: 0,
            rest: true,
        }
    }
}

impl CarOptions {
    /// The chassis collider as boxes, each (centre, half extents) in the body frame
    /// ([`gripline::host::chassis_boxes`]): both engines' plugins build the same compound.
    pub fn chassis_boxes(&self, spec: &ValidCarSpec) -> Vec<(Vec3, Vec3)> {
        gripline::host::chassis_boxes(spec, self.ground_clearance, self.overhang_angle_deg)
    }
}

/// What one wheel's cast hit at the last sense, whichever engine: the contact the core read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CarWheelHit {
    /// The collider entity under the wheel, where the engine names it (`None` for a Rapier
    /// collider bevy_rapier did not create).
    pub collider: Option<Entity>,
    /// The contact handed to the core.
    pub contact: WheelContact,
}

/// What a car's wheels hit at the last sense: one optional hit per wheel, in `Corner` order
/// (index it by the corner's index).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CarHits {
    /// One optional hit per wheel.
    pub wheels: [Option<CarWheelHit>; gripline::MAX_WHEELS],
}

impl std::ops::Index<usize> for CarHits {
    type Output = Option<CarWheelHit>;
    fn index(&self, i: usize) -> &Self::Output {
        &self.wheels[i]
    }
}

/// A gripline car, as you configure it. Spawn it with a [`Transform`] at the ground point
/// under the car; once its spec is available the plugin lifts it to ride height and adds the
/// rigid body, mass properties, the chassis collider (a child entity) and the car's runtime,
/// [`GriplineCarState`].
#[derive(Component, Debug, Clone)]
#[require(Transform, CarInput, CarTelemetry)]
pub struct GriplineCar {
    /// Where the spec comes from.
    pub source: CarSource,
    /// How the car is built and senses the ground.
    pub options: CarOptions,
}

impl GriplineCar {
    /// A car from a car file asset.
    pub fn from_asset(handle: Handle<CarAsset>) -> Self {
        Self::new(CarSource::Asset(handle))
    }
    /// A car from a spec (a `ValidCarSpec`, or an `Arc` of one that several cars share).
    pub fn from_spec(spec: impl Into<Arc<ValidCarSpec>>) -> Self {
        Self::new(CarSource::Spec(spec.into()))
    }
    fn new(source: CarSource) -> Self {
        Self {
            source,
            options: CarOptions::default(),
        }
    }
    /// With build options (wheel cast, surfaces, ...).
    pub fn with_options(mut self, options: CarOptions) -> Self {
        self.options = options;
        self
    }
}

/// A built car's runtime, added by the plugin next to its [`GriplineCar`]: the core car and
/// what its last step sensed and produced, the same type on either engine.
#[derive(Component, Debug, Clone)]
pub struct GriplineCarState {
    /// The core car with the engine's half of its runtime.
    engine: EngineRuntime,
    /// What the sense stage found, for this update's step.
    sensed: Option<Sensed>,
    collider: Entity,
}

/// The runtime of a car as its engine's plugin keeps it. (Both sides are a few kB, the core
/// car; an app runs its cars on one engine, so nothing is gained by boxing the larger.)
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum EngineRuntime {
    #[cfg(feature = "rapier")]
    Rapier(rapier::RapierSide),
    #[cfg(feature = "avian")]
    Avian(avian::AvianSide),
}

/// What the shared half asks of an engine's runtime.
trait EngineSide {
    fn car(&self) -> &Car;
    fn car_mut(&mut self) -> &mut Car;
    fn reset(&mut self);
    fn was_dormant(&self) -> bool;
    fn hits(&self) -> CarHits;
    fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> &StepOutput;
}

impl EngineRuntime {
    fn side(&self) -> &dyn EngineSide {
        match self {
            #[cfg(feature = "rapier")]
            Self::Rapier(s) => s,
            #[cfg(feature = "avian")]
            Self::Avian(s) => s,
        }
    }
    fn side_mut(&mut self) -> &mut dyn EngineSide {
        match self {
            #[cfg(feature = "rapier")]
            Self::Rapier(s) => s,
            #[cfg(feature = "avian")]
            Self::Avian(s) => s,
        }
    }
}

impl GriplineCarState {
    fn new(engine: EngineRuntime, collider: Entity) -> Self {
        Self {
            engine,
            sensed: None,
            collider,
        }
    }
    /// The core car.
    pub fn core(&self) -> &Car {
        self.engine.side().car()
    }
    /// Replaces the spec of the running car (e.g. from a tuning panel), keeping its state. (Its
    /// mass and collider stay as built; a reloaded car file updates those too.)
    pub fn set_spec(&mut self, spec: impl Into<Arc<ValidCarSpec>>) {
        self.engine.side_mut().car_mut().set_spec(spec);
    }
    /// Resets the core state (neutral, idle, wheels still); move the body yourself.
    pub fn reset_state(&mut self) {
        self.engine.side_mut().reset();
    }
    /// The last step's output (forces at points, velocities, telemetry).
    pub fn output(&self) -> &StepOutput {
        self.engine.side().car().output()
    }
    /// What the wheels hit at the last sense.
    pub fn hits(&self) -> CarHits {
        self.engine.side().hits()
    }
    /// The chassis collider's entity: a child of the car on Rapier, the car's own entity on
    /// Avian.
    pub fn collider(&self) -> Entity {
        self.collider
    }
    /// Whether the last update skipped the car as dormant: at rest, its body asleep, on ground
    /// that is fixed or asleep. On Rapier its body keeps the forces of its last applied step (on
    /// Avian a sleeping body needs none), and [`CarTelemetry`] keeps the telemetry of its last
    /// step.
    pub fn was_dormant(&self) -> bool {
        self.engine.side().was_dormant()
    }
    /// Leaves the rest state: the next update senses and steps the car in full (for what the
    /// plugin cannot see, such as a change of gravity).
    pub fn wake(&mut self) {
        self.engine.side_mut().car_mut().wake();
    }
    /// Sets every wheel rolling at `v` (m/s) forward, for a car whose body you give that speed
    /// (a spawn at speed, a test): otherwise its wheels start still and skid.
    pub fn roll_wheels(&mut self, v: f32) {
        self.engine.side_mut().car_mut().roll_wheels(v);
    }
    /// Which engine runs the car: `"rapier"` or `"avian"`.
    pub fn engine(&self) -> &'static str {
        match self.engine {
            #[cfg(feature = "rapier")]
            EngineRuntime::Rapier(_) => "rapier",
            #[cfg(feature = "avian")]
            EngineRuntime::Avian(_) => "avian",
        }
    }
}

/// One of a car's events (a gear change, a lock-up, a slide, a landing...; see
/// [`gripline::events`]), sent in [`GriplineSet::Step`] for every event of every step.
#[derive(Message, Debug, Clone, Copy, PartialEq)]
pub struct CarEventMessage {
    /// The car's entity.
    pub entity: Entity,
    /// What happened.
    pub event: gripline::events::CarEvent,
}

/// On a car whose car file failed to load: the file, the field path and the reason. The
/// entity stays; the car is built (and this removed) once the file loads, e.g. after a fix
/// with Bevy's file watcher on.
#[derive(Component, Debug, Clone, PartialEq, Eq)]
pub struct CarLoadError(pub String);

/// Sent once when a car's file fails to load (see [`CarLoadError`]).
#[derive(Message, Debug, Clone, PartialEq, Eq)]
pub struct CarLoadFailed {
    /// The car's entity.
    pub entity: Entity,
    /// The file, the field path and the reason.
    pub error: String,
}

/// The driver's input for a car, read every step.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct CarInput(pub DriverInput);

/// The last step's telemetry of a car.
#[derive(Component, Debug, Clone, Copy, Default)]
pub struct CarTelemetry(pub Telemetry);

/// Marks a child entity of a car as the visual of one wheel: its transform follows the wheel's
/// suspension travel, steer angle and spin (attach the wheel mesh to it, axle along X).
#[derive(Component, Debug, Clone, Copy)]
pub struct WheelVisual(pub Corner);

fn spec_of(car: &GriplineCar, specs: &Assets<CarAsset>) -> Option<Arc<ValidCarSpec>> {
    match &car.source {
        CarSource::Spec(s) => Some(s.clone()),
        CarSource::Asset(h) => specs.get(h).map(|a| a.0.clone()),
    }
}

/// [`GriplineSet::Step`]: the core step of every car its engine's Sense set sensed.
fn step(
    mut cars: Query<(Entity, &mut GriplineCarState, &CarInput, &mut CarTelemetry)>,
    time: Res<Time>,
    mut events: MessageWriter<CarEventMessage>,
) {
    let dt = time.delta_secs();
    for (entity, mut car, input, mut telemetry) in &mut cars {
        // (A dormant car was not sensed; passed over without borrowing its state mutably, so
        // the next sense finds it unchanged.)
        if car.sensed.is_none() {
            continue;
        }
        let car = &mut *car;
        let Some(sensed) = car.sensed.take() else {
            continue;
        };
        let out = car.engine.side_mut().step(&input.0, &sensed, dt);
        telemetry.0 = out.telemetry;
        events.write_batch(
            out.events
                .iter()
                .map(|&event| CarEventMessage { entity, event }),
        );
    }
}

/// The spec a car not built yet can be built from, once its source has one; a car whose file
/// failed gets a [`CarLoadError`] and a [`CarLoadFailed`] (once), and loses the error when its
/// file loads.
#[allow(clippy::too_many_arguments)]
fn spec_to_build(
    entity: Entity,
    car: &GriplineCar,
    had_error: Option<&CarLoadError>,
    specs: &Assets<CarAsset>,
    server: &AssetServer,
    commands: &mut Commands,
    failed: &mut MessageWriter<CarLoadFailed>,
) -> Option<Arc<ValidCarSpec>> {
    let Some(spec) = spec_of(car, specs) else {
        if let CarSource::Asset(h) = &car.source {
            if let (bevy::asset::LoadState::Failed(err), None) = (server.load_state(h), had_error) {
                let error = err.to_string();
                error!("gripline: car not built: {error}");
                commands.entity(entity).insert(CarLoadError(error.clone()));
                failed.write(CarLoadFailed { entity, error });
            }
        }
        return None;
    };
    if had_error.is_some() {
        commands.entity(entity).remove::<CarLoadError>();
    }
    Some(spec)
}

/// Lifts a car spawned at the ground point under it to its centre of gravity at ride height.
fn lift_to_ride_height(transform: &mut Transform, spec: &ValidCarSpec) {
    let up = transform.rotation * Vec3::Y;
    transform.translation += up * spec.cg_height();
}

/// Whether any of the world boxes `(lowest, highest)` lies within what a car of `spec` with its
/// centre at `centre` can reach: its body's length and its longest cast, with half a metre to
/// spare (a resting car near a collider that changed senses once more).
fn near_any(spec: &ValidCarSpec, centre: Vec3, boxes: &[(Vec3, Vec3)]) -> bool {
    let chassis = &spec.spec().chassis;
    let reach = 0.5
        + 0.5 * chassis.length_m.max(chassis.width_m)
        + Corner::ALL
            .iter()
            .map(|&c| spec.ray_length(c) + spec.wheel_radius(c))
            .fold(0.0, f32::max);
    boxes.iter().any(|(lo, hi)| {
        let closest = centre.clamp(*lo, *hi);
        (closest - centre).length() <= reach
    })
}

/// The spec of the cars built from an edited car file, for each engine's reload: the asset's
/// id and spec for every `Modified` event.
fn modified_specs(
    events: &mut MessageReader<AssetEvent<CarAsset>>,
    specs: &Assets<CarAsset>,
) -> Vec<(AssetId<CarAsset>, Arc<ValidCarSpec>)> {
    events
        .read()
        .filter_map(|ev| match ev {
            AssetEvent::Modified { id } => specs.get(*id).map(|a| (*id, a.0.clone())),
            _ => None,
        })
        .collect()
}

/// Whether `car` was built from the asset `id`.
fn built_from(car: &GriplineCar, id: AssetId<CarAsset>) -> bool {
    matches!(&car.source, CarSource::Asset(h) if h.id() == id)
}

/// Moves wheel visuals to their suspension length, steer angle and spin.
fn update_wheel_visuals(
    cars: Query<(&GriplineCarState, Ref<CarTelemetry>, Ref<Children>)>,
    mut wheels: Query<(Ref<WheelVisual>, &mut Transform)>,
) {
    for (car, telemetry, children) in &cars {
        // A car whose telemetry and children are as the last frame left them (a dormant car)
        // has its wheels where they were: only a wheel visual added or changed since moves.
        let fresh = telemetry.is_changed() || children.is_changed();
        for child in children.iter() {
            let Ok((wheel, mut t)) = wheels.get_mut(child) else {
                continue;
            };
            if !fresh && !wheel.is_changed() {
                continue;
            }
            let spec = car.core().spec();
            let w = telemetry.0.wheels[wheel.0.index()];
            let length = if w.length_m > 0.0 {
                w.length_m
            } else {
                spec.rest_length(wheel.0)
            };
            // Rolling forward (−Z) turns the wheel about −X. Written only when it moved, so the
            // wheels of a parked car do not count as changed every frame.
            t.set_if_neq(Transform {
                translation: spec.hardpoint(wheel.0) - Vec3::Y * length,
                rotation: Quat::from_rotation_y(w.steer_rad)
                    * Quat::from_rotation_x(-w.rotation_rad),
                scale: t.scale,
            });
        }
    }
}

#[cfg(feature = "debug-draw")]
fn debug_draw(cars: Query<(&GriplineCarState, &GlobalTransform)>, mut gizmos: Gizmos) {
    use bevy::color::palettes::css::{LIME, ORANGE, RED, YELLOW};
    for (car, gt) in &cars {
        let spec = car.core().spec();
        // The probes the Sense set cast, from the same geometry (the core's `host::wheel_probes`).
        let chassis = gripline::ChassisState {
            position_world: gt.translation(),
            rotation: gt.rotation(),
            ..Default::default()
        };
        let probes = gripline::host::wheel_probes(spec, &chassis);
        for (i, probe) in probes.iter().enumerate() {
            let origin = probe.origin_world;
            match car.hits()[i] {
                Some(hit) => {
                    gizmos.line(origin, hit.contact.point_world, LIME);
                    gizmos.sphere(
                        Isometry3d::from_translation(hit.contact.point_world),
                        0.05,
                        YELLOW,
                    );
                }
                None => {
                    gizmos.line(origin, origin + probe.dir_world * probe.ray_length, RED);
                }
            }
            let f = car.output().forces.tyres[i];
            gizmos.arrow(
                f.point_world,
                f.point_world + f.force_world * 2.0e-4,
                ORANGE,
            );
        }
    }
}
