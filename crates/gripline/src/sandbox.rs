//! Run a car without any physics engine: analytic ground (flat or inclined plane) and a
//! rigid-body integration of the step's hand-off velocities. Used by gripline's own tests, and
//! handy for tuning scripts. It models no chassis collisions: only the wheels touch the ground.
//!
//! Owns analytic grounds (`Plane`) and the plain integrator. Must not be needed by the step: a host
//! such as `gripline-rapier` replaces it.

use glam::{Quat, Vec3};

use crate::host::wheel_probes;
use crate::input::DriverInput;
use crate::model::{ValidCarSpec, STANDARD_GRAVITY};
use crate::step::{Car, ChassisState, Sensed, StepOutput, Telemetry, WheelContact};

/// A contact source: where a ray from `origin` along unit `direction` meets the ground within
/// `max_distance`, as (point, normal, distance, surface friction).
pub trait Ground {
    /// Cast one wheel's ray.
    fn cast(
        &self,
        origin: Vec3,
        direction: Vec3,
        max_distance: f32,
    ) -> Option<(Vec3, Vec3, f32, f32)>;
    /// Unit normal of the ground below a point (for placing a car).
    fn normal_at(&self, point: Vec3) -> Vec3;
    /// Height of the ground below a point, along world Y.
    fn height_at(&self, point: Vec3) -> f32;
}

/// An infinite plane through `point` with unit normal `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// A point of the plane (m).
    pub point: Vec3,
    /// Unit normal, pointing up out of the ground.
    pub normal: Vec3,
    /// Surface friction factor.
    pub friction: f32,
}

impl Ground for Plane {
    fn cast(
        &self,
        origin: Vec3,
        direction: Vec3,
        max_distance: f32,
    ) -> Option<(Vec3, Vec3, f32, f32)> {
        let denom = self.normal.dot(direction);
        if denom >= -1e-6 {
            return None;
        }
        let t = self.normal.dot(self.point - origin) / denom;
        if t > max_distance || t < -0.5 {
            return None;
        }
        let t = t.max(0.0);
        Some((origin + direction * t, self.normal, t, self.friction))
    }
    fn normal_at(&self, _point: Vec3) -> Vec3 {
        self.normal
    }
    fn height_at(&self, point: Vec3) -> f32 {
        // Solve n·(p − p0) = 0 for y.
        let n = self.normal;
        if n.y.abs() < 1e-6 {
            return self.point.y;
        }
        self.point.y - (n.x * (point.x - self.point.x) + n.z * (point.z - self.point.z)) / n.y
    }
}

impl Default for Plane {
    /// Flat ground at height 0 with friction 1.
    fn default() -> Self {
        Self {
            point: Vec3::ZERO,
            normal: Vec3::Y,
            friction: 1.0,
        }
    }
}

impl Plane {
    /// Flat ground at height 0 with a surface friction factor.
    pub fn flat_with_friction(friction: f32) -> Self {
        Self {
            friction,
            ..Self::default()
        }
    }
    /// A plane through the origin that rises `grade` (rise over run, 0.3 = 30 %) toward the
    /// horizontal direction `uphill` (projected to horizontal and normalised), friction 1.
    pub fn incline(grade: f32, uphill: Vec3) -> Self {
        let u = Vec3::new(uphill.x, 0.0, uphill.z).normalize_or(Vec3::NEG_Z);
        let theta = libm::atanf(grade);
        let normal = (Vec3::Y * libm::cosf(theta) - u * libm::sinf(theta)).normalize();
        Self {
            normal,
            ..Self::default()
        }
    }
}

/// A car on analytic ground, integrated from the step's hand-off velocities.
#[derive(Debug, Clone)]
pub struct Sandbox<G: Ground> {
    car: Car,
    ground: G,
    chassis: ChassisState,
    gravity: Vec3,
    time: f64,
}

impl<G: Ground> Sandbox<G> {
    /// A car resting on the ground at the origin, facing −Z, under standard gravity.
    pub fn new(spec: ValidCarSpec, ground: G) -> Self {
        let mut s = Self {
            car: Car::new(spec),
            ground,
            chassis: ChassisState::default(),
            gravity: Vec3::new(0.0, -STANDARD_GRAVITY, 0.0),
            time: 0.0,
        };
        s.place(Vec3::ZERO, 0.0);
        s
    }

    /// Puts the car at rest on the ground below `at`, heading `yaw` (rad, positive left of −Z),
    /// aligned with the ground's normal and at its static ride height.
    pub fn place(&mut self, at: Vec3, yaw: f32) {
        let ground = Vec3::new(at.x, self.ground.height_at(at), at.z);
        let n = self.ground.normal_at(ground);
        let rot = Quat::from_rotation_arc(Vec3::Y, n) * Quat::from_rotation_y(yaw);
        self.chassis = ChassisState {
            position_world: ground + n * self.car.spec().cg_height(),
            rotation: rot,
            linear_velocity_world: Vec3::ZERO,
            angular_velocity_world: Vec3::ZERO,
        };
    }

    /// Casts the four wheel rays.
    pub fn sense(&self) -> Sensed {
        let probes = wheel_probes(self.car.spec(), &self.chassis);
        let contacts = probes.map(|p| {
            self.ground
                .cast(p.origin_world, p.dir_world, p.ray_length)
                .map(|(p, n, d, f)| WheelContact {
                    friction: f,
                    ..WheelContact::new(p, n, d)
                })
        });
        Sensed {
            chassis: self.chassis,
            contacts,
            gravity_world: self.gravity,
        }
    }

    /// Sense, step, and integrate the pose with the returned velocities (paper eq. 2.2.4).
    pub fn step(&mut self, input: &DriverInput, dt: f32) -> &StepOutput {
        let sensed = self.sense();
        let out = self.car.update(input, &sensed, dt);
        if dt > 0.0 && dt.is_finite() {
            let c = &mut self.chassis;
            c.linear_velocity_world = out.linear_velocity_world;
            c.angular_velocity_world = out.angular_velocity_world;
            c.position_world += c.linear_velocity_world * dt;
            let dq = Quat::from_scaled_axis(c.angular_velocity_world * dt);
            c.rotation = (dq * c.rotation).normalize();
            self.time += dt as f64;
        }
        self.car.output()
    }

    /// The chassis pose and velocities.
    pub fn chassis(&self) -> &ChassisState {
        &self.chassis
    }
    /// Mutable chassis, e.g. to give the car a starting speed.
    pub fn chassis_mut(&mut self) -> &mut ChassisState {
        &mut self.chassis
    }
    /// The car.
    pub fn car(&self) -> &Car {
        &self.car
    }
    /// The car, mutably (e.g. to change its spec).
    pub fn car_mut(&mut self) -> &mut Car {
        &mut self.car
    }
    /// The last step's output.
    pub fn output(&self) -> &StepOutput {
        self.car.output()
    }
    /// The last step's telemetry.
    pub fn telemetry(&self) -> &Telemetry {
        &self.car.output().telemetry
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Forward speed of the chassis (m/s).
    pub fn forward_speed(&self) -> f32 {
        self.chassis
            .linear_velocity_world
            .dot(self.chassis.rotation * crate::frame::FORWARD)
    }
    /// Sets the chassis moving forward at `v` m/s with its wheels rolling at that speed.
    pub fn set_forward_speed(&mut self, v: f32) {
        let fwd = self.chassis.rotation * crate::frame::FORWARD;
        self.chassis.linear_velocity_world = fwd * v;
        self.car.roll_wheels(v);
    }
    /// Sets the world gravity.
    pub fn set_gravity(&mut self, g: Vec3) {
        self.gravity = g;
    }

    /// FNV-1a over the bits of the chassis pose and velocities and of the car's state (engine
    /// speed, gear, traction control, each wheel's spin, rotation and suspension): equal hashes
    /// mean bit-identical states.
    pub fn state_hash(&self) -> u64 {
        let c = &self.chassis;
        let s = self.car.state();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |v: f32| {
            for b in v.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        for v in [
            c.position_world,
            c.linear_velocity_world,
            c.angular_velocity_world,
        ] {
            v.to_array().into_iter().for_each(&mut eat);
        }
        c.rotation.to_array().into_iter().for_each(&mut eat);
        eat(s.drivetrain.engine_speed);
        eat(s.drivetrain.gear.number() as f32);
        eat(s.drivetrain.tcs_factor);
        for w in s.wheels {
            eat(w.spin);
            eat(w.rotation);
            eat(w.compression);
            eat(w.compression_rate);
        }
        h
    }
}

/// [`reference_drive`] of the Mustang (`cars/mustang-gt-2015.toml`) on x86_64 with Rust 1.95,
/// and in a browser (wasm32 with simd128): the golden hash `gripline/tests/robustness.rs` pins,
/// the demo prints and the docs quote (a test checks they quote this one). A deliberate physics
/// change updates it and says why in its commit.
pub const REFERENCE_DRIVE_HASH: u64 = 0xbe03_5648_18b8_062c;

/// [`reference_drive`] of the Mustang in a build whose glam does its maths without SIMD (its
/// `scalar-math` feature, which Rapier's `enhanced-determinism` turns on for the whole build
/// through `gripline-rapier`'s feature of that name): the same natively and in wasm32, but not
/// [`REFERENCE_DRIVE_HASH`] (glam's SIMD and scalar paths round differently in places).
/// `gripline-rapier/tests/cross_target.rs` checks it.
pub const SCALAR_MATH_REFERENCE_HASH: u64 = 0x2d5a_e43e_e5a5_4914;

/// The determinism check: `spec` driven for 20 s at 60 Hz on flat ground by a fixed script (full
/// throttle for 8 s, then 30 %; a brake from 14 to 16 s; a slow weave of ±40 % steering
/// throughout), then [`Sandbox::state_hash`] of the end state. The same number on two platforms
/// or builds means the same physics, bit for bit: gripline's tests pin it for the Mustang on
/// x86_64 Linux, and the web demo's browser test checks that a browser gives the native number.
/// The script's own sine is plain arithmetic (the crate's own polynomial `fastmath`), so the input does not depend
/// on the platform's maths library.
pub fn reference_drive(spec: ValidCarSpec) -> u64 {
    let mut sim = Sandbox::new(spec, Plane::default());
    let dt = 1.0 / 60.0;
    for i in 0..(20 * 60) {
        let t = i as f32 * dt;
        let input = DriverInput {
            throttle: if t < 8.0 { 1.0 } else { 0.3 },
            brake: if (14.0..16.0).contains(&t) { 0.8 } else { 0.0 },
            steer: weave(t * 0.7) * 0.4,
            handbrake: 0.0,
            selector: crate::input::Selector::Drive,
            ..Default::default()
        };
        sim.step(&input, dt);
    }
    sim.state_hash()
}

/// sin(x) for any finite x from [`crate::fastmath`]: wrapped into [−π, π], then
/// `fastmath::sin_to_pi`.
fn weave(x: f32) -> f32 {
    use std::f32::consts::PI;
    let a = crate::fastmath::wrap_angle(x);
    crate::fastmath::sin_to_pi(if a > PI { a - 2.0 * PI } else { a })
}

#[cfg(test)]
mod tests {
    /// The reference drive's sine is the sine, everywhere on its 14 rad.
    #[test]
    fn the_weave_is_a_sine() {
        for i in 0..=1400 {
            let x = i as f32 * 0.01;
            assert!((super::weave(x) - x.sin()).abs() < 2e-6, "sin({x})");
            assert!((super::weave(-x) + x.sin()).abs() < 2e-6, "sin(-{x})");
        }
    }
}
