//! One car in a Rapier world.
//!
//! Owns one car's Rapier side: the chassis body and collider, the wheel casts (`sense_wheels`,
//! `QueryCache`), the forces applied (`apply_output`, `GroundForces`) and the runtime both hosts
//! keep (`CarRuntime`). Must not compute a vehicle force: every force comes from the core's step.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Mat3, Quat, Vec3};
use gripline::{
    Car, ChassisState, Corner, DriverInput, GroundBody, Sensed, StepOutput, ValidCarSpec,
    WheelContact,
};
use rapier3d::parry::query::{QueryDispatcher, ShapeCastHit, ShapeCastOptions};
use rapier3d::prelude::*;

/// How a wheel finds the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WheelCast {
    /// One ray from the hard point along the body's −Y (the paper's method).
    #[default]
    Ray,
    /// A sphere of the wheel's radius swept down from the hard point: rides curbs and does not
    /// drop into gaps narrower than the wheel (paper §6).
    Sphere,
    /// A cylinder of the wheel's radius and width, axle along the body's X: like `Sphere` but
    /// with the tyre's real footprint width.
    Cylinder,
}

/// Where a wheel's surface friction factor comes from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum SurfaceFriction {
    /// The hit collider's Rapier friction coefficient is the factor (set 1.0 on asphalt,
    /// 0.55 on gravel, 0.35 on grass). Note that Rapier's default collider friction is 0.5.
    Collider,
    /// A table from collider to factor; colliders not in it give 1.0.
    Table(HashMap<ColliderHandle, f32>),
    /// Every surface is dry asphalt (1.0).
    #[default]
    Uniform,
}

/// How far ahead the chassis' soft CCD predicts contacts while the car drives on all four
/// wheels, with [`CarOptions::ccd`] on, in steps of its own travel (capped at
/// [`SOFT_CCD_MAX_M`]): a chassis whose nose stops just short of a wall in one step does not
/// sink into it in the next (Rapier's hard CCD only acts on motion past the collider's
/// thickness). Only while the car travels more than [`SOFT_CCD_MIN_TRAVEL_M`] per step, and
/// proportional to the travel: predictive contacts widen the body's broad-phase box, which on a
/// heightfield triples Rapier's own step. Off while a wheel is in the air: a landing body's
/// predictive contact with the ground would add its push to the bump stops' and throw the car
/// back up.
pub const SOFT_CCD_PREDICTION: f32 = 1.25;
/// The most the chassis' soft CCD looks ahead (m).
pub const SOFT_CCD_MAX_M: f32 = 2.0;
/// Travel per step (m) below which the chassis needs no soft CCD: a wall closer than that at
/// the start of a step is within a quarter of the body's height of being caught by the
/// discrete contacts.
pub const SOFT_CCD_MIN_TRAVEL_M: f32 = 0.25;

/// How a car is built in the world.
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
    /// at this angle toward the bumpers, as a car's does, so a bump, a kerb or a ramp's foot
    /// passing under an overhang does not catch it. Road cars 12–20°; 0 gives a plain box.
    pub overhang_angle_deg: f32,
    /// Continuous collision detection on the chassis (so a fast car does not tunnel into walls).
    pub ccd: bool,
    /// Collision groups of the chassis collider; wheel casts use the same filter.
    pub groups: InteractionGroups,
    /// Tyre width for [`WheelCast::Cylinder`] (m).
    pub tyre_width: f32,
    /// Temporal coherence of the wheel casts' broad-phase query (PhysX-style): 0 (the default)
    /// queries every step and is exact. N > 0 keeps the colliders found around the car in a
    /// region a little larger than the wheels need and reuses them for up to N steps while the
    /// wheels stay inside it and every one of them is fixed (ground, kerbs, static props); a
    /// dynamic or kinematic collider nearby makes it query every step. The price: a collider
    /// that appears under a wheel (spawned, or a dynamic body rolling in) is felt up to N steps
    /// late. Saves about a third of the sensing on a single ground (README, Speed).
    pub query_reuse_steps: u32,
    /// Let a parked car rest: once the core is at rest its body is put to sleep and its
    /// updates are skipped (no casts, no step) until it is driven, touched, its ground moves or
    /// the world's colliders change ([`RapierCar::is_dormant`]). Default `true`; `false` senses
    /// and steps the car every update (the core's own rest check still makes the step cheap).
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
            groups: InteractionGroups::all(),
            tyre_width: 0.22,
            query_reuse_steps: 0,
            rest: true,
        }
    }
}

/// What a car's sensing keeps from step to step: the fixed colliders around it kept by
/// [`CarOptions::query_reuse_steps`], and the pose of each dynamic body under a wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct QueryCache {
    /// World region the colliders were gathered in; `None` when nothing is kept.
    region: Option<Aabb>,
    handles: [Option<ColliderHandle>; MAX_CANDIDATES],
    len: usize,
    /// Steps the kept colliders have been reused.
    age: u32,
    /// Per wheel: the dynamic body it stood on at the last sense and that body's pose then.
    grounds: [Option<(RigidBodyHandle, Pose)>; 4],
    /// The step between the last sense and the next (s); 0 when unknown.
    step_dt: f32,
}

impl QueryCache {
    /// Forgets everything kept: the next sense queries the world (call after moving fixed
    /// colliders or teleporting the car).
    pub fn clear(&mut self) {
        *self = Self::default();
    }
    /// Tells the cache the time step the car is being stepped with, between this sense and the
    /// next: a dynamic body's velocity under a wheel is then measured from how far it moved
    /// (see [`sense_wheels`]).
    pub fn set_step(&mut self, dt: f32) {
        self.step_dt = if dt > 0.0 && dt.is_finite() { dt } else { 0.0 };
    }
    fn forget_region(&mut self) {
        self.region = None;
        self.handles = [None; MAX_CANDIDATES];
        self.len = 0;
        self.age = 0;
    }
}

/// What a car's apply added to the dynamic bodies under its wheels at the last step, as
/// forces: each apply takes them back before adding the new ones, since Rapier keeps a body's
/// forces until they are reset (and gripline must not reset forces it did not add). Forces,
/// not impulses, so Rapier spreads them over its substeps as it does the chassis': an impulse
/// of a car's landing load (57 kN for 1/30 s) on a light plank's end drove it into the ground,
/// and Rapier's correction threw it back up at the car, which then rocked on a seesaw forever.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundForces {
    added: [Option<(RigidBodyHandle, Vec3, Vec3)>; 4],
}

impl GroundForces {
    /// Takes back what was added (call when the car is removed, so the ground bodies under it
    /// do not keep its last push).
    pub fn release(&mut self, bodies: &mut RigidBodySet) {
        for (handle, force, torque) in self.added.iter_mut().filter_map(Option::take) {
            if let Some(ground) = bodies.get_mut(handle) {
                ground.add_force(-force, false);
                ground.add_torque(-torque, false);
            }
        }
    }
}

/// What a wheel cast hit, kept for applying reactions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelHit {
    /// The collider under the wheel.
    pub collider: ColliderHandle,
    /// The contact handed to the core.
    pub contact: WheelContact,
}

/// What one sense found: one optional hit per wheel, in `Corner` order (index it by the
/// corner's index), and whether a wall stands in the chassis' way within the coming step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelHits {
    /// One optional hit per wheel, in `Corner` order.
    pub wheels: [Option<WheelHit>; 4],
    /// A steep surface (a wall, another car's side) lies in the chassis' path within 1.25 ×
    /// its travel per step: [`apply_output`] turns on the chassis' soft CCD only then (the
    /// ground passing under the body never does).
    pub wall_ahead: bool,
}

impl std::ops::Index<usize> for WheelHits {
    type Output = Option<WheelHit>;
    fn index(&self, i: usize) -> &Self::Output {
        &self.wheels[i]
    }
}

impl std::ops::IndexMut<usize> for WheelHits {
    fn index_mut(&mut self, i: usize) -> &mut Self::Output {
        &mut self.wheels[i]
    }
}

/// What a car keeps from one update to the next, whoever hosts it ([`RapierCar`] here, the
/// Bevy plugin's car component): the core car (with its last step's output), what its wheels
/// hit at the last sense, its query cache and the forces that output left on dynamic ground. Its three
/// methods are the step contract: [`sense`](Self::sense), [`step`](Self::step),
/// [`apply`](Self::apply).
#[derive(Debug, Clone)]
pub struct CarRuntime {
    car: Car,
    hits: WheelHits,
    cache: QueryCache,
    ground_forces: GroundForces,
    /// The last update found the car dormant and skipped it (see [`CarRuntime::is_dormant`]).
    dormant: bool,
    /// The world's colliders changed since the car last sensed: a resting car senses once
    /// more (and wakes if a contact changed).
    recheck: bool,
    /// The core was at rest before this update's step (its output then stays the same).
    rested_before: bool,
}

impl CarRuntime {
    /// A car that has not sensed or stepped yet (cars given one `Arc` share their spec:
    /// [`Car::new`]).
    pub fn new(spec: impl Into<Arc<ValidCarSpec>>) -> Self {
        Self {
            car: Car::new(spec),
            hits: WheelHits::default(),
            cache: QueryCache::default(),
            ground_forces: GroundForces::default(),
            dormant: false,
            recheck: false,
            rested_before: false,
        }
    }
    /// The core car (spec and state).
    pub fn car(&self) -> &Car {
        &self.car
    }
    /// The core car, mutably (e.g. to change the spec live).
    pub fn car_mut(&mut self) -> &mut Car {
        &mut self.car
    }
    /// What each wheel hit at the last sense.
    pub fn hits(&self) -> &WheelHits {
        &self.hits
    }
    /// The last step's output.
    pub fn output(&self) -> &StepOutput {
        self.car.output()
    }
    /// Forgets the colliders the wheels' queries keep between steps (after a cast option, a
    /// teleport or a change of the world's colliders).
    pub fn clear_cache(&mut self) {
        self.cache.clear();
    }
    /// Resets the core state (neutral, idle, wheels still) and the query cache.
    pub fn reset(&mut self) {
        self.car.reset();
        self.cache.clear();
    }
    /// Whether the car of chassis `body` can skip this update altogether: the core is at rest
    /// and stays so with `input`, Rapier has the body asleep (nothing has touched it), and
    /// every wheel stands on a fixed body, a collider without one, or a body that is asleep
    /// too. The body's forces from the last update stay on it, so a touch that wakes it in
    /// the world step finds it held as before; the next update then senses and steps it, and
    /// the core wakes. Changing gravity or moving a fixed collider under a dormant car needs
    /// the car's body woken (`RigidBody::wake_up`) or [`recheck`](Self::recheck).
    pub fn is_dormant(
        &self,
        body: RigidBodyHandle,
        options: &CarOptions,
        input: &DriverInput,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
    ) -> bool {
        if !options.rest || self.recheck || !self.car.stays_at_rest(input) {
            return false;
        }
        if !bodies.get(body).is_some_and(|rb| rb.is_sleeping()) {
            return false;
        }
        self.hits.wheels.iter().all(|h| {
            h.as_ref()
                .is_some_and(|h| ground_is_still(h.collider, bodies, colliders))
        })
    }

    /// Whether the last update skipped the car as dormant ([`is_dormant`](Self::is_dormant)).
    pub fn was_dormant(&self) -> bool {
        self.dormant
    }

    /// The start of an update: whether it skips the car ([`is_dormant`](Self::is_dormant)),
    /// remembered for [`was_dormant`](Self::was_dormant). A resting car whose body Rapier has
    /// woken (a touch, a joint, the user) leaves its rest state, so the update runs in full.
    pub fn begin_update(
        &mut self,
        body: RigidBodyHandle,
        options: &CarOptions,
        input: &DriverInput,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
    ) -> bool {
        self.dormant = self.is_dormant(body, options, input, bodies, colliders);
        if !self.dormant
            && options.rest
            && self.car.is_at_rest()
            && bodies.get(body).is_some_and(|rb| !rb.is_sleeping())
        {
            self.car.wake();
        }
        self.rested_before = self.car.is_at_rest();
        self.dormant
    }

    /// Marks a resting car to sense once more at its next update, with its kept colliders
    /// dropped: the world's colliders changed.
    pub fn recheck(&mut self, options: &CarOptions) {
        if options.rest && self.car.is_at_rest() {
            self.recheck = true;
            self.cache.clear();
        }
    }

    /// After an update's step: whether its forces need applying. A car that was at rest and
    /// stayed so returns the same output, whose forces are already on its body.
    pub fn needs_apply(&self, options: &CarOptions) -> bool {
        !(options.rest && self.rested_before && self.car.is_at_rest())
    }

    /// After an update that left the core at rest: puts the chassis `body` to sleep, so
    /// Rapier stops integrating it and the next updates can skip the car until something
    /// wakes it.
    pub fn sleep_if_at_rest(
        &self,
        body: RigidBodyHandle,
        options: &CarOptions,
        bodies: &mut RigidBodySet,
    ) {
        if options.rest && self.car.is_at_rest() {
            if let Some(rb) = bodies.get_mut(body) {
                if !rb.is_sleeping() {
                    rb.sleep();
                }
            }
        }
    }

    /// Step 1, sense: casts the wheels of the chassis `body` ([`sense_wheels`], through the
    /// cache) and keeps what they hit.
    #[allow(clippy::too_many_arguments)]
    pub fn sense(
        &mut self,
        body: RigidBodyHandle,
        options: &CarOptions,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        query: &QueryPipeline,
        gravity: Vec3,
    ) -> Sensed {
        let (sensed, hits) = sense_wheels(
            self.car.spec(),
            body,
            options,
            bodies,
            colliders,
            query,
            gravity,
            Some(&mut self.cache),
        );
        self.hits = hits;
        self.recheck = false;
        sensed
    }
    /// Step 2: the core step.
    pub fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> &StepOutput {
        self.cache.set_step(dt);
        self.car.update(input, sensed, dt)
    }
    /// Step 3, apply: the last output onto the chassis `body` and the ground ([`apply_output`]).
    pub fn apply(
        &mut self,
        body: RigidBodyHandle,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        dt: f32,
    ) {
        apply_output(
            self.car.output(),
            body,
            &self.hits,
            bodies,
            colliders,
            dt,
            &mut self.ground_forces,
        );
    }
    /// Takes back the forces the last step left on dynamic ground (a car going away).
    pub fn release_ground_forces(&mut self, bodies: &mut RigidBodySet) {
        self.ground_forces.release(bodies);
    }
}

/// Whether a wheel's ground `collider` holds still for a dormant car: it exists and has no
/// body, or a fixed body, or one Rapier has asleep.
fn ground_is_still(
    collider: ColliderHandle,
    bodies: &RigidBodySet,
    colliders: &ColliderSet,
) -> bool {
    colliders.get(collider).is_some_and(|co| {
        co.parent().is_none_or(|p| {
            bodies
                .get(p)
                .is_some_and(|g| g.is_fixed() || g.is_sleeping())
        })
    })
}

/// What a host keeps beside each car so an update can pass over a dormant one without reading
/// the car itself (a [`CarRuntime`] is 5 kB: among 10 000 parked cars, fetching the few flags of
/// each from memory cost more than all else the update did for it): the chassis body, the
/// colliders under its wheels, and whether it was dormant at its last update and nothing has
/// reached it since. [`World`](crate::World) keeps one per car; so does the Bevy plugin.
///
/// The host must [`clear`](Self::clear) it whenever it changes the car (its input, its state,
/// its options) or the car's query cache: [`stays`](Self::stays) checks only what Rapier can
/// change (the body's and the grounds' sleep), which is the rest of
/// [`CarRuntime::is_dormant`].
#[derive(Debug, Clone, Copy)]
pub struct Dormancy {
    dormant: bool,
    body: RigidBodyHandle,
    /// What the wheels stood on at the last sense (all four hit, or the record is not dormant).
    grounds: [ColliderHandle; 4],
}

impl Dormancy {
    /// The record of a car (chassis `body`) as its last update left it: dormant if that
    /// update passed over it ([`CarRuntime::was_dormant`]) with all four wheels on ground.
    pub fn of(rt: &CarRuntime, body: RigidBodyHandle) -> Self {
        let mut grounds = [ColliderHandle::invalid(); 4];
        for (g, h) in grounds.iter_mut().zip(&rt.hits.wheels) {
            if let Some(h) = h {
                *g = h.collider;
            }
        }
        Self {
            dormant: rt.was_dormant() && rt.hits.wheels.iter().all(Option::is_some),
            body,
            grounds,
        }
    }
    /// This record, dormant only if `still` too (after a sense that may have found other
    /// ground).
    pub fn kept_if(mut self, still: bool) -> Self {
        self.dormant &= still;
        self
    }
    /// Whether the car stays dormant in this update: it was, nothing has cleared the record,
    /// Rapier has its body asleep and every wheel's ground is still (fixed, or asleep).
    pub fn stays(&self, bodies: &RigidBodySet, colliders: &ColliderSet) -> bool {
        self.dormant
            && bodies.get(self.body).is_some_and(|rb| rb.is_sleeping())
            && self
                .grounds
                .iter()
                .all(|&g| ground_is_still(g, bodies, colliders))
    }
    /// Something reached the car: its next update checks it in full.
    pub fn clear(&mut self) {
        self.dormant = false;
    }
    /// Whether the record holds the car dormant (until [`stays`](Self::stays) says otherwise).
    pub fn is_dormant(&self) -> bool {
        self.dormant
    }
}

/// A gripline car whose chassis is a Rapier rigid body.
#[derive(Debug, Clone)]
pub struct RapierCar {
    rt: CarRuntime,
    body: RigidBodyHandle,
    collider: ColliderHandle,
    options: CarOptions,
    input: DriverInput,
}

/// Half extents and centre (body frame) of the box that bounds the chassis collider: the body
/// from `clearance` above the ground at rest to its roof, centred between the axles.
pub fn chassis_box(spec: &ValidCarSpec, clearance: f32) -> (Vec3, Vec3) {
    let c = &spec.spec().chassis;
    let h = spec.cg_height();
    let bottom = clearance - h;
    let top = (c.height_m - h).max(bottom + 0.1);
    let half = Vec3::new(c.width_m * 0.5, (top - bottom) * 0.5, c.length_m * 0.5);
    let centre_z = (spec.cg_to_rear_axle() - spec.cg_to_front_axle()) * 0.5;
    (half, Vec3::new(0.0, (top + bottom) * 0.5, centre_z))
}

/// The chassis collider as boxes, each (centre, half extents) in the body frame: [`chassis_box`]
/// when the overhang angle is 0, else three: the body between the axles from the ground
/// clearance up, and each overhang beyond its axle from `overhang·tan(overhang_angle_deg)`
/// above that (never more than half the body's height) up, so a bump or a ramp's foot under a
/// bumper does not catch it. (A step at the axle rather than a slope: as one convex hull
/// Rapier's world step cost 2.5× a box's per car; these three cost 1.6–2×.) The Rapier adapter
/// and the Bevy plugin build the same compound from them.
pub fn chassis_boxes(spec: &ValidCarSpec, options: &CarOptions) -> Vec<(Vec3, Vec3)> {
    let (half, centre) = chassis_box(spec, options.ground_clearance);
    if options.overhang_angle_deg <= 0.0 {
        return vec![(centre, half)];
    }
    let (top, bottom) = (centre.y + half.y, centre.y - half.y);
    let (front, rear) = (centre.z - half.z, centre.z + half.z);
    let (axle_f, axle_r) = (
        (-spec.cg_to_front_axle()).max(front),
        spec.cg_to_rear_axle().min(rear),
    );
    let tan = options
        .overhang_angle_deg
        .clamp(0.0, 60.0)
        .to_radians()
        .tan();
    let lift = |overhang: f32| bottom + (overhang * tan).min(half.y);
    let mut parts = Vec::with_capacity(3);
    for (z0, z1, y0) in [
        (axle_f, axle_r, bottom),
        (front, axle_f, lift(axle_f - front)),
        (axle_r, rear, lift(rear - axle_r)),
    ] {
        if z1 - z0 > 0.01 && top - y0 > 0.01 {
            parts.push((
                Vec3::new(0.0, (top + y0) * 0.5, (z0 + z1) * 0.5),
                Vec3::new(half.x, (top - y0) * 0.5, (z1 - z0) * 0.5),
            ));
        }
    }
    if parts.is_empty() {
        parts.push((centre, half));
    }
    parts
}

fn chassis_shape(spec: &ValidCarSpec, options: &CarOptions) -> ColliderBuilder {
    let boxes = chassis_boxes(spec, options);
    if let [(c, h)] = boxes[..] {
        return ColliderBuilder::cuboid(h.x, h.y, h.z).translation(c);
    }
    let parts = boxes
        .into_iter()
        .map(|(c, h)| {
            (
                Pose::from_translation(c),
                SharedShape::cuboid(h.x, h.y, h.z),
            )
        })
        .collect();
    ColliderBuilder::compound(parts)
}

impl RapierCar {
    /// Builds the chassis body (mass and inertia from the spec, centre of mass at the body
    /// origin) and its collider ([`chassis_boxes`]), with the car resting at ride height on ground at
    /// `ground_point`, oriented by `rotation` (its up axis is the ground's normal there).
    pub fn spawn(
        spec: impl Into<Arc<ValidCarSpec>>,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        ground_point: Vec3,
        rotation: Quat,
        options: CarOptions,
    ) -> Self {
        let spec = spec.into();
        let rot = rotation.normalize();
        let pos = ground_point + rot * Vec3::Y * spec.cg_height();
        let body = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(pos, rot))
            .additional_mass_properties(MassProperties::new(
                Vec3::ZERO,
                spec.mass(),
                spec.inertia(),
            ))
            .ccd_enabled(options.ccd)
            .can_sleep(false)
            .build();
        let body = bodies.insert(body);
        let collider = chassis_shape(&spec, &options)
            .density(0.0)
            .friction(options.body_friction)
            .collision_groups(options.groups)
            .build();
        let collider = colliders.insert_with_parent(collider, body, bodies);
        Self {
            rt: CarRuntime::new(spec),
            body,
            collider,
            options,
            input: DriverInput::default(),
        }
    }

    /// The chassis rigid body.
    pub fn body(&self) -> RigidBodyHandle {
        self.body
    }
    /// The car's runtime (core car, hits, query cache), read-only: change the car through
    /// [`RapierCar`]'s methods.
    pub fn runtime(&self) -> &CarRuntime {
        &self.rt
    }
    /// The chassis collider.
    pub fn collider(&self) -> ColliderHandle {
        self.collider
    }
    /// The core car (spec and state).
    pub fn car(&self) -> &Car {
        self.rt.car()
    }
    /// The core car, mutably (e.g. to change the spec live).
    pub fn car_mut(&mut self) -> &mut Car {
        self.rt.car_mut()
    }
    /// The build options.
    pub fn options(&self) -> &CarOptions {
        &self.options
    }
    /// Changes the wheel cast shape.
    pub fn set_wheel_cast(&mut self, cast: WheelCast) {
        self.options.wheel_cast = cast;
        self.rt.clear_cache();
    }
    /// Changes [`CarOptions::query_reuse_steps`].
    pub fn set_query_reuse_steps(&mut self, steps: u32) {
        self.options.query_reuse_steps = steps;
        self.rt.clear_cache();
    }
    /// Sets the driver input used by [`update`](Self::update).
    pub fn set_input(&mut self, input: DriverInput) {
        self.input = input;
    }
    /// The driver input.
    pub fn input(&self) -> DriverInput {
        self.input
    }
    /// The last step's output.
    pub fn output(&self) -> &StepOutput {
        self.rt.output()
    }
    /// The last step's telemetry.
    pub fn telemetry(&self) -> &gripline::Telemetry {
        &self.rt.output().telemetry
    }

    /// The chassis pose and velocities as the core sees them.
    pub fn chassis(&self, bodies: &RigidBodySet) -> ChassisState {
        chassis_state(bodies, self.body)
    }
    /// What each wheel hit at the last sense.
    pub fn hits(&self) -> &WheelHits {
        self.rt.hits()
    }

    /// Whether the car can skip this update altogether: see [`CarRuntime::is_dormant`].
    pub fn is_dormant(&self, bodies: &RigidBodySet, colliders: &ColliderSet) -> bool {
        self.rt
            .is_dormant(self.body, &self.options, &self.input, bodies, colliders)
    }

    /// Whether the last update skipped the car as dormant ([`is_dormant`](Self::is_dormant)).
    pub fn was_dormant(&self) -> bool {
        self.rt.was_dormant()
    }

    /// The start of an update: see [`CarRuntime::begin_update`].
    pub fn begin_update(&mut self, bodies: &RigidBodySet, colliders: &ColliderSet) -> bool {
        self.rt
            .begin_update(self.body, &self.options, &self.input, bodies, colliders)
    }

    /// Marks a resting car to sense once more at its next update, with its kept colliders
    /// dropped: the world's colliders changed (see [`World::refresh_queries`](crate::World::refresh_queries)).
    pub fn recheck(&mut self) {
        self.rt.recheck(&self.options);
    }

    /// After an update's step: whether its forces need applying ([`CarRuntime::needs_apply`]).
    pub fn needs_apply(&self) -> bool {
        self.rt.needs_apply(&self.options)
    }

    /// After an update that left the core at rest: puts the body to sleep
    /// ([`CarRuntime::sleep_if_at_rest`]).
    pub fn sleep_if_at_rest(&self, bodies: &mut RigidBodySet) {
        self.rt.sleep_if_at_rest(self.body, &self.options, bodies);
    }

    /// Step 1, sense: casts the wheels and returns what the core needs.
    pub fn sense(
        &mut self,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        query: &QueryPipeline,
        gravity: Vec3,
    ) -> Sensed {
        self.rt
            .sense(self.body, &self.options, bodies, colliders, query, gravity)
    }

    /// Step 2: the core step with the stored driver input.
    pub fn step(&mut self, sensed: &Sensed, dt: f32) -> &StepOutput {
        let input = self.input;
        self.rt.step(&input, sensed, dt)
    }

    /// Step 3, apply: see [`apply_output`].
    pub fn apply(&mut self, bodies: &mut RigidBodySet, colliders: &ColliderSet, dt: f32) {
        self.rt.apply(self.body, bodies, colliders, dt);
    }

    /// Sense, step and apply in one call, before the world's own step.
    pub fn update(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        query: &QueryPipeline,
        gravity: Vec3,
        dt: f32,
    ) -> &StepOutput {
        if !(dt > 0.0 && dt.is_finite()) {
            return self.rt.output();
        }
        if self.begin_update(bodies, colliders) {
            return self.rt.output();
        }
        let sensed = self.sense(bodies, colliders, query, gravity);
        self.step(&sensed, dt);
        if self.needs_apply() {
            self.apply(bodies, colliders, dt);
            self.sleep_if_at_rest(bodies);
        }
        self.rt.output()
    }

    /// Puts the car back on its wheels at rest at a ground point, heading `yaw`.
    pub fn reset(&mut self, bodies: &mut RigidBodySet, ground_point: Vec3, yaw: f32) {
        if let Some(rb) = bodies.get_mut(self.body) {
            let pos = ground_point + Vec3::Y * self.rt.car.spec().cg_height();
            rb.set_position(Pose::from_parts(pos, Quat::from_rotation_y(yaw)), true);
            rb.set_linvel(Vec3::ZERO, true);
            rb.set_angvel(Vec3::ZERO, true);
        }
        self.rt.reset();
    }
}

/// The chassis pose and velocities of a Rapier body, as the core sees them (identity at rest if the
/// handle is stale).
pub fn chassis_state(bodies: &RigidBodySet, body: RigidBodyHandle) -> ChassisState {
    match bodies.get(body) {
        Some(rb) => ChassisState {
            position_world: rb.translation(),
            rotation: *rb.rotation(),
            linear_velocity_world: rb.linvel(),
            angular_velocity_world: rb.angvel(),
        },
        None => ChassisState::default(),
    }
}

fn surface_factor(
    surface: &SurfaceFriction,
    handle: ColliderHandle,
    collider: Option<&Collider>,
) -> f32 {
    match surface {
        SurfaceFriction::Uniform => 1.0,
        SurfaceFriction::Collider => collider.map_or(1.0, |c| c.friction()),
        SurfaceFriction::Table(t) => t.get(&handle).copied().unwrap_or(1.0),
    }
}

/// Most colliders one car's query region may hold before sensing falls back to one world
/// query per wheel (a car among more than this many colliders at once is rare: a pile of props).
const MAX_CANDIDATES: usize = 16;

/// The colliders near a car's wheels, found by one broad-phase query and shared by its four
/// wheel casts (instead of four traversals of the world's tree).
struct Candidates<'a> {
    list: [Option<(ColliderHandle, &'a Collider)>; MAX_CANDIDATES],
    len: usize,
}

impl<'a> Candidates<'a> {
    /// The colliders whose broad-phase boxes touch `region`, or `None` if there are more than
    /// [`MAX_CANDIDATES`].
    fn gather(q: &'a QueryPipeline<'a>, region: Aabb) -> Option<Self> {
        let mut c = Self {
            list: [None; MAX_CANDIDATES],
            len: 0,
        };
        for (h, co) in q.intersect_aabb_conservative(region) {
            if c.len == MAX_CANDIDATES {
                return None;
            }
            c.list[c.len] = Some((h, co));
            c.len += 1;
        }
        Some(c)
    }

    /// The kept colliders of a cache, or `None` if one of them is gone.
    fn from_cache(cache: &QueryCache, colliders: &'a ColliderSet) -> Option<Self> {
        let mut c = Self {
            list: [None; MAX_CANDIDATES],
            len: cache.len,
        };
        for (slot, h) in c.list.iter_mut().zip(&cache.handles[..cache.len]) {
            let h = (*h)?;
            *slot = Some((h, colliders.get(h)?));
        }
        Some(c)
    }

    fn iter(&self) -> impl Iterator<Item = (ColliderHandle, &'a Collider)> + '_ {
        self.list[..self.len].iter().flatten().copied()
    }

    /// The nearest hit of a ray among the candidates: (collider, point, normal, distance).
    fn cast_ray(&self, ray: &Ray, max: f32) -> Option<(ColliderHandle, Vec3, Vec3, f32)> {
        let mut best: Option<(ColliderHandle, RayIntersection)> = None;
        for (h, co) in self.iter() {
            let limit = best.map_or(max, |b| b.1.time_of_impact);
            if let Some(hit) = co
                .shape()
                .cast_ray_and_get_normal(co.position(), ray, limit, true)
            {
                if hit.time_of_impact <= limit {
                    best = Some((h, hit));
                }
            }
        }
        best.map(|(h, hit)| {
            (
                h,
                ray.origin + ray.dir * hit.time_of_impact,
                hit.normal,
                hit.time_of_impact,
            )
        })
    }

    /// The first hit of a shape swept along `dir` among the candidates, with the witness point
    /// and normal on the hit collider in world space.
    fn cast_shape(
        &self,
        dispatcher: &dyn QueryDispatcher,
        pose: &Pose,
        dir: Vec3,
        shape: &dyn Shape,
        options: ShapeCastOptions,
    ) -> Option<(ColliderHandle, ShapeCastHit)> {
        let mut best: Option<(ColliderHandle, ShapeCastHit)> = None;
        for (h, co) in self.iter() {
            let opts = ShapeCastOptions {
                max_time_of_impact: best.map_or(options.max_time_of_impact, |b| b.1.time_of_impact),
                ..options
            };
            let co_pose = co.position();
            let hit = dispatcher
                .cast_shapes(
                    &co_pose.inv_mul(pose),
                    co_pose.rotation.inverse() * dir,
                    co.shape(),
                    shape,
                    opts,
                )
                .ok()
                .flatten();
            if let Some(hit) = hit {
                if best.is_none_or(|b| hit.time_of_impact < b.1.time_of_impact) {
                    best = Some((h, hit.transform1_by(co_pose)));
                }
            }
        }
        best
    }
}

/// Step 1 of the contract for any Rapier chassis `body`: casts its wheels (ray, sphere or
/// cylinder, never hitting the body itself or sensors) and returns what the core needs, with the
/// colliders hit (for the reactions of [`apply_output`]).
///
/// The four wheels share one broad-phase query: the colliders whose boxes touch the region the
/// wheels sweep are gathered once, and each wheel is cast against those alone. The result is
/// the same as four world casts (same boxes, same shapes) at about half the cost.
///
/// `cache` is the car's [`QueryCache`] for the temporal coherence of
/// [`CarOptions::query_reuse_steps`] (one per car, kept between calls); with `None` sensing is
/// exact whatever the options say.
#[allow(clippy::too_many_arguments)]
pub fn sense_wheels(
    spec: &ValidCarSpec,
    body: RigidBodyHandle,
    options: &CarOptions,
    bodies: &RigidBodySet,
    colliders: &ColliderSet,
    query: &QueryPipeline,
    gravity: Vec3,
    cache: Option<&mut QueryCache>,
) -> (Sensed, WheelHits) {
    let chassis = chassis_state(bodies, body);
    let mut hits = WheelHits::default();
    let rot = chassis.rotation;
    let down = rot * Vec3::NEG_Y;
    let filter = QueryFilter::default()
        .exclude_rigid_body(body)
        .exclude_sensors()
        .groups(options.groups);
    let q = (*query).with_filter(filter);
    let shaped = options.wheel_cast != WheelCast::Ray;

    // The region every cast can reach: hard points to the end of the longest wheel cast,
    // widened by the wheel for shape casts, and the soft-CCD ray's segment.
    let mut origins = [Vec3::ZERO; 4];
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    let wall_ray = if options.ccd {
        wall_ray(spec, options, &chassis)
    } else {
        None
    };
    if let Some((ray, reach)) = &wall_ray {
        let end = ray.origin + ray.dir * *reach;
        lo = ray.origin.min(end);
        hi = ray.origin.max(end);
    }
    for corner in Corner::ALL {
        let i = corner.index();
        let o = chassis.position_world + rot * spec.hardpoint(corner);
        origins[i] = o;
        let reach = if shaped {
            spec.cast_travel(corner) + spec.wheel_radius(corner)
        } else {
            spec.ray_length(corner)
        };
        let end = o + down * reach;
        let pad = if shaped {
            Vec3::splat(spec.wheel_radius(corner).max(options.tyre_width))
        } else {
            Vec3::ZERO
        };
        lo = lo.min(o.min(end) - pad);
        hi = hi.max(o.max(end) + pad);
    }
    let mut no_cache = QueryCache::default();
    let (cache, reuse) = match cache {
        Some(c) => (c, options.query_reuse_steps),
        None => (&mut no_cache, 0),
    };
    let candidates = if !(lo.is_finite() && hi.is_finite()) {
        cache.forget_region();
        None
    } else {
        let needed = Aabb::new(lo, hi);
        let kept = match cache.region {
            Some(r) if reuse > 0 && cache.age < reuse && r.contains(&needed) => {
                Candidates::from_cache(cache, colliders)
            }
            _ => None,
        };
        match kept {
            Some(c) => {
                cache.age += 1;
                Some(c)
            }
            None if reuse > 0 => {
                // Gather in a region the car will not leave for a while at this speed (over
                // the steps it is kept, at the car's own step; 60 Hz until it has stepped).
                let step = if cache.step_dt > 0.0 {
                    cache.step_dt
                } else {
                    1.0 / 60.0
                };
                let margin = 0.5 + chassis.linear_velocity_world.length() * reuse as f32 * step;
                let region = needed.loosened(margin.min(50.0));
                let found = Candidates::gather(&q, region);
                cache.forget_region();
                if let Some(c) = &found {
                    let fixed = c.iter().all(|(_, co)| {
                        co.parent()
                            .and_then(|p| bodies.get(p))
                            .is_none_or(|b| b.is_fixed())
                    });
                    if fixed {
                        cache.region = Some(region);
                        cache.len = c.len;
                        for (slot, (h, _)) in cache.handles.iter_mut().zip(c.iter()) {
                            *slot = Some(h);
                        }
                    }
                }
                found
            }
            None => Candidates::gather(&q, needed),
        }
    };

    let mut contacts = [None; 4];
    let (grounds_before, dt) = (cache.grounds, cache.step_dt);
    let mut grounds_now = [None; 4];
    for corner in Corner::ALL {
        let i = corner.index();
        let origin = origins[i];
        let radius = spec.wheel_radius(corner);
        let ray = Ray::new(origin, down);
        let cast_ray = || match &candidates {
            Some(c) => c.cast_ray(&ray, spec.ray_length(corner)),
            None => q
                .cast_ray_and_get_normal(&ray, spec.ray_length(corner), true)
                .map(|(h, hit)| {
                    (
                        h,
                        origin + down * hit.time_of_impact,
                        hit.normal,
                        hit.time_of_impact,
                    )
                }),
        };
        let hit = match options.wheel_cast {
            WheelCast::Ray => cast_ray(),
            WheelCast::Sphere | WheelCast::Cylinder => {
                let ball = Ball::new(radius);
                let cyl = Cylinder::new(options.tyre_width * 0.5, radius);
                let (shape, shape_rot): (&dyn Shape, Quat) = match options.wheel_cast {
                    WheelCast::Sphere => (&ball, rot),
                    _ => (
                        &cyl,
                        rot * Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
                    ),
                };
                let opts = ShapeCastOptions {
                    max_time_of_impact: spec.cast_travel(corner),
                    stop_at_penetration: true,
                    compute_impact_geometry_on_penetration: true,
                    ..Default::default()
                };
                let pose = Pose::from_parts(origin, shape_rot);
                match &candidates {
                    Some(c) => c.cast_shape(q.dispatcher, &pose, down, shape, opts),
                    None => q.cast_shape(&pose, down, shape, opts),
                }
                .map(|(h, hit)| {
                    // The wheel centre travelled toi; report it as a ray distance (toi +
                    // radius). Parry's iterative toi is off by up to a few mm, which
                    // jitters a stiff spring at rest; the contact plane (witness point,
                    // normal) is exact, so the travel to it along the suspension axis is
                    // recomputed from that.
                    let n = hit.normal1;
                    let up = -down;
                    let toi = if n.dot(up) > 0.3 {
                        ((n.dot(origin - hit.witness1) - radius) / n.dot(up)).max(0.0)
                    } else {
                        hit.time_of_impact
                    };
                    (h, hit.witness1, n, toi + radius)
                })
                // Parry's shape cast now and then misses ground the wheel's own axis
                // ray hits (seen on a flat cuboid); a wheel never floats over ground
                // its centre line touches.
                .or_else(cast_ray)
            }
        };
        hits[i] = hit.map(|(h, point, normal, distance)| {
            let co = colliders.get(h);
            let normal = co.map_or(normal, |c| exact_normal(c, point, normal));
            let parent = co.and_then(|c| c.parent());
            let ground = parent.and_then(|p| bodies.get(p).map(|b| (p, b)));
            let mut velocity = ground.map_or(Vec3::ZERO, |(_, b)| b.velocity_at_point(point));
            let mut body = ground.and_then(|(p, b)| ground_body(p, b));
            if let (Some((handle, b)), Some(g)) = (ground, body.as_mut()) {
                if b.is_dynamic() {
                    // A dynamic body's velocity as it moved since the last sense: Rapier's
                    // stored velocity of a light body pressed onto its supports by the car
                    // (a seesaw's end on the ground) is its unconverged solver velocity
                    // (measured: 0.035 rad/s on a resting 100 kg seesaw), not its motion.
                    let now = *b.position();
                    if let (Some((was, before)), true) = (grounds_before[i], dt > 0.0) {
                        if was == handle {
                            let local = now.inverse_transform_point(point);
                            velocity = (point - before.transform_point(local)) / dt;
                            let turn = now.rotation * before.rotation.inverse();
                            g.angular_velocity_world = turn.to_scaled_axis() / dt;
                        }
                    }
                    grounds_now[i] = Some((handle, now));
                }
            }
            let contact = WheelContact {
                point_world: point,
                normal_world: normal,
                distance_m: distance,
                ground_velocity_world: velocity,
                friction: surface_factor(&options.surface, h, co),
                ground_body: body,
            };
            WheelHit {
                collider: h,
                contact,
            }
        });
        contacts[i] = hits[i].map(|h| h.contact);
    }
    cache.grounds = grounds_now;
    if let Some((ray, reach)) = wall_ray {
        // Among the same candidates as the wheels (its segment is in their region): a world
        // cast's tree walk for a ray along the ground visits most of the tree (measured: 130
        // nodes, 2000 instructions, among 100 cars) and was 40 % of a fast car's sensing.
        let normal = match &candidates {
            Some(c) => c.cast_ray(&ray, reach).map(|(_, _, n, _)| n),
            None => q
                .cast_ray_and_get_normal(&ray, reach, true)
                .map(|(_, hit)| hit.normal),
        };
        let up = rot * Vec3::Y;
        hits.wall_ahead = normal.is_some_and(|n| n.dot(up).abs() < std::f32::consts::FRAC_1_SQRT_2);
    }
    (
        Sensed {
            chassis,
            contacts,
            gravity_world: gravity,
        },
        hits,
    )
}

/// Makes every dynamic ground body that hangs on joints (a hinged trailer, a seesaw, a
/// bridge) immovable in the car's tyre rows (its reactions are still applied to it): its free
/// mass and inertia would tell the rows it gives way under the tyres far more than its joints
/// let it (measured: a car parked on a 100 kg seesaw slid down it at 0.3 m/s, the rows
/// reading the seesaw as a 100 kg body carried along). Free bodies (a plank, a raft, a loose
/// box) keep their mobility. [`World`](crate::World) calls this after every sense.
pub fn hold_jointed_grounds(
    sensed: &mut Sensed,
    hits: &WheelHits,
    colliders: &ColliderSet,
    impulse_joints: &ImpulseJointSet,
    multibody_joints: &MultibodyJointSet,
) {
    for i in 0..4 {
        let (Some(c), Some(hit)) = (sensed.contacts[i].as_mut(), hits[i]) else {
            continue;
        };
        let Some(g) = c.ground_body.as_mut() else {
            continue;
        };
        let Some(parent) = colliders.get(hit.collider).and_then(|co| co.parent()) else {
            continue;
        };
        let jointed = impulse_joints.attached_joints(parent).next().is_some()
            || multibody_joints.rigid_body_link(parent).is_some();
        if jointed {
            g.inv_mass = 0.0;
            g.inv_inertia_world = Mat3::ZERO;
        }
    }
}

/// A moving body under a wheel as the core sees it (`None` for a fixed body): its handle as the
/// key, its angular velocity, and for a dynamic body its inverse mass and world inverse
/// inertia (locked axes taken into account: a body locked in rotation is only pushed).
fn ground_body(handle: RigidBodyHandle, b: &RigidBody) -> Option<GroundBody> {
    if b.is_fixed() {
        return None;
    }
    let (index, generation) = handle.0.into_raw_parts();
    let mp = b.mass_properties();
    let (inv_mass, inv_inertia) = if b.is_dynamic() {
        let i = mp.effective_world_inv_inertia;
        // A translation lock on some axis only (a rare setup) reads as the body's least
        // mobile axis.
        let inv_m = mp.effective_inv_mass.min_element();
        (
            inv_m,
            Mat3::from_cols(
                Vec3::new(i.m11, i.m12, i.m13),
                Vec3::new(i.m12, i.m22, i.m23),
                Vec3::new(i.m13, i.m23, i.m33),
            ),
        )
    } else {
        (0.0, Mat3::ZERO)
    };
    Some(GroundBody {
        key: (u64::from(generation) << 32) | u64::from(index),
        angular_velocity_world: b.angvel(),
        center_of_mass_world: mp.world_com,
        inv_mass,
        inv_inertia_world: inv_inertia,
    })
}

/// The soft-CCD ray, cast while the chassis is fast: from the centre of gravity along its
/// velocity in the body's ground plane, as long as the body's half-diagonal plus
/// [`SOFT_CCD_MAX_M`]; a steep surface it hits (more than 45° from the body's up axis) is a wall
/// ahead. Below 5 m/s (0.17 m per 1/30 s step, under [`SOFT_CCD_MIN_TRAVEL_M`]) there is none.
fn wall_ray(
    spec: &ValidCarSpec,
    options: &CarOptions,
    chassis: &ChassisState,
) -> Option<(Ray, f32)> {
    let up = chassis.rotation * Vec3::Y;
    let v = chassis.linear_velocity_world;
    let along = v - up * v.dot(up);
    let speed = along.length();
    // (NaN speeds compare false too.)
    if speed.is_nan() || speed <= 5.0 {
        return None;
    }
    let (half, centre) = chassis_box(spec, options.ground_clearance);
    let reach = half.length() + centre.length() + SOFT_CCD_MAX_M;
    let ray = Ray::new(chassis.position_world, along / speed);
    (ray.origin.is_finite() && ray.dir.is_finite()).then_some((ray, reach))
}

/// The surface normal at a cast's hit `point`. Parry casts against cylinders and cones by an
/// iterative support-map method whose normal is off by up to a few degrees, differently for
/// two identical rays a wheel track apart (measured: 4.5° against 2.6° on an 8 cm bump, which
/// rolled a car crossing it square on); their point projection is exact, so the normal is
/// taken from it. Other shapes' casts are exact and pass through.
fn exact_normal(co: &Collider, point: Vec3, normal: Vec3) -> Vec3 {
    use rapier3d::parry::shape::ShapeType;
    let iterative = matches!(
        co.shape().shape_type(),
        ShapeType::Cylinder | ShapeType::Cone
    );
    if !iterative {
        return normal;
    }
    // Project a point just outside the surface: the direction back to it is the normal at
    // the nearest surface point, which is the hit point to within the offset's error.
    let outside = point + normal * 0.01;
    let proj = co.shape().project_point(co.position(), outside, false);
    if proj.is_inside {
        return normal;
    }
    let n = (outside - proj.point).normalize_or_zero();
    if n == Vec3::ZERO {
        normal
    } else {
        n
    }
}

/// Step 3 of the contract: the step's forces onto the chassis `body` as Rapier forces for the
/// coming world step (gravity stays Rapier's; the chassis' user forces are replaced each step),
/// and their reactions as forces on dynamic bodies under the wheels (last step's taken back
/// first: see [`GroundForces`], one per car, kept between calls).
pub fn apply_output(
    out: &StepOutput,
    body: RigidBodyHandle,
    hits: &WheelHits,
    bodies: &mut RigidBodySet,
    colliders: &ColliderSet,
    dt: f32,
    ground_forces: &mut GroundForces,
) {
    if !(dt > 0.0 && dt.is_finite()) {
        return;
    }
    ground_forces.release(bodies);
    if let Some(rb) = bodies.get_mut(body) {
        // As forces, not impulses: Rapier then integrates them over its substeps exactly as
        // it integrates gravity, so the velocity the core predicted is the one Rapier ends
        // with and a car held at rest does not drift by Rapier's substep half-steps.
        rb.reset_forces(false);
        rb.reset_torques(false);
        if rb.is_ccd_enabled() {
            let on = out.telemetry.grounded_wheels == 4 && hits.wall_ahead;
            let travel = rb.linvel().length() * dt;
            let want = if on && travel > SOFT_CCD_MIN_TRAVEL_M {
                (SOFT_CCD_PREDICTION * travel).min(SOFT_CCD_MAX_M)
            } else {
                0.0
            };
            if (rb.soft_ccd_prediction() - want).abs() > 0.01 {
                rb.set_soft_ccd_prediction(want);
            }
        }
        for f in out.forces.iter() {
            if f.force_world != Vec3::ZERO {
                rb.add_force_at_point(f.force_world, f.point_world, true);
            }
        }
        if out.torque_world != Vec3::ZERO {
            rb.add_torque(out.torque_world, true);
        }
    }
    for corner in Corner::ALL {
        let i = corner.index();
        let Some(hit) = hits[i] else { continue };
        let Some(parent) = colliders.get(hit.collider).and_then(|c| c.parent()) else {
            continue;
        };
        if let Some(ground) = bodies.get_mut(parent) {
            let r = &out.ground_reactions[i];
            if ground.is_dynamic() && r.force_world != Vec3::ZERO {
                // What the contact takes from the ground (the tyre's load and friction), at
                // the contact: not the body's suspension force, which carries the wheel's
                // inertia and none of the car's internal weight-transfer couple.
                let force = -r.force_world;
                let torque = (r.point_world - ground.mass_properties().world_com).cross(force);
                ground.add_force(force, true);
                ground.add_torque(torque, true);
                ground_forces.added[i] = Some((parent, force, torque));
            }
        }
    }
}
