//! The step: `spec + state + driver input + contacts + dt → forces at points, the new velocities
//! and telemetry`. Pure, allocation-free and total: it never panics and never returns NaN.
//!
//! # How a step works
//!
//! The host senses (chassis pose and velocities, one optional [`WheelContact`] per wheel). The
//! step splits `dt` into substeps of at most `simulation.max_substep_s` and in each:
//!
//! 1. **Suspension** (paper §4.3): spring + damper, measured along the body's up axis and pushing
//!    along the ground normal at each hard point; at full bump a rigid, inelastic bump stop (a
//!    push-only contact row). Their push is the wheel's load W.
//! 2. **Drivetrain** (§4.1–4.2): engine speed from the driven wheels, launch, limiter, gearbox,
//!    torque curve, wheel torque (eq. 4.1.3) split by the layout.
//! 3. **Tyres** (§2.1–2.3, §3.1–3.2, §5.4): per wheel a longitudinal row (drive force T/r, plus
//!    brake and rolling resistance as a resistance that can stop the wheel but never reverse it)
//!    and a lateral row (the slip-angle force of eq. 3.1.2–3.1.3, blended to static friction
//!    below walking speed), solved as velocity constraints against the velocity the car would
//!    have after gravity, springs and drag this substep, inside a friction circle of μ·W, starting
//!    from the last substep's forces. This is the paper's low-speed friction intent made
//!    independent of the time step.
//! 4. **Weight transfer** (§4.4): the tyre forces act at the centre of gravity's height; the
//!    moment they would have had at the ground is applied as the clamped load transfer of eqs.
//!    4.1.8–4.1.9, a couple of vertical forces at the hard points, so the body squats, dives
//!    and rolls and the springs carry the transferred load.
//! 5. **Drag** (§2.4) at the centre of gravity; gravity from the host.
//!
//! The result is both the forces at points (for a host that applies forces or impulses) and
//! the final linear and angular velocity (the paper's hand-off, §1.2 and §3.3).

use glam::{Mat3A, Quat, Vec3, Vec3A};

use crate::drivetrain::{DrivetrainState, Gear};
use crate::fastmath::{atan, exp, sin_cos, wrap_angle};
use crate::forces::rolling_resistance_coefficient;
use crate::frame::{Axle, Corner, FORWARD, RIGHT, UP};
use crate::input::DriverInput;
use crate::tyre::{lateral_mu, slip_angle};
use crate::valid::ValidCarSpec;
use crate::weight::{lateral_transfer, longitudinal_transfer};

/// What one wheel's ray or shape cast found. World space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelContact {
    /// Contact point on the ground (m).
    pub point_world: Vec3,
    /// Ground normal at the contact, pointing away from the ground (unit).
    pub normal_world: Vec3,
    /// Distance from the wheel's hard point along the body's −Y to the ground (m): suspension
    /// length + wheel radius. For a shape cast, the wheel centre's travel + radius.
    pub distance_m: f32,
    /// Velocity of the ground at the contact point (m/s); zero for static ground.
    pub ground_velocity_world: Vec3,
    /// Surface friction factor multiplying the tyre's μ (1 = dry asphalt, 0.55 gravel, 0.35 grass).
    pub friction: f32,
}

impl WheelContact {
    /// A contact on static ground with friction 1.
    pub fn new(point_world: Vec3, normal_world: Vec3, distance_m: f32) -> Self {
        Self {
            point_world,
            normal_world,
            distance_m,
            ground_velocity_world: Vec3::ZERO,
            friction: 1.0,
        }
    }
}

/// Pose and velocities of the chassis. The body origin is the centre of gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChassisState {
    /// Centre of gravity (m).
    pub position_world: Vec3,
    /// Orientation of the body frame (see [`crate::frame`]).
    pub rotation: Quat,
    /// Velocity of the centre of gravity (m/s).
    pub linear_velocity_world: Vec3,
    /// Angular velocity (rad/s).
    pub angular_velocity_world: Vec3,
}

impl Default for ChassisState {
    fn default() -> Self {
        Self {
            position_world: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            linear_velocity_world: Vec3::ZERO,
            angular_velocity_world: Vec3::ZERO,
        }
    }
}

/// Everything the host senses for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensed {
    /// The chassis.
    pub chassis: ChassisState,
    /// One optional contact per wheel, in [`Corner`] order.
    pub contacts: [Option<WheelContact>; 4],
    /// The world's gravity (m/s²), e.g. (0, −9.81, 0).
    pub gravity_world: Vec3,
}

/// A force and the world point it acts at.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceAtPoint {
    /// Force (N).
    pub force_world: Vec3,
    /// Point of application (m).
    pub point_world: Vec3,
}

/// Runtime state of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelState {
    /// Spin rate (rad/s, positive rolling forward).
    pub spin: f32,
    /// Accumulated rotation angle for visuals (rad, wrapped to 0..2π).
    pub rotation: f32,
    /// The tyre solver's last longitudinal resistance force (N, brake + rolling + static
    /// hold, along the wheel's heading): where the next substep's solve starts (warm start).
    pub solver_long_n: f32,
    /// The tyre solver's last lateral force (N): where the next substep's solve starts.
    pub solver_lat_n: f32,
}

/// Where a standing car holds on to the ground: its pose when every grounded tyre came to rest.
/// The tyres pull the car back toward it, so a parked car cannot creep whatever the host's
/// integrator does. One rigid anchor (not one per tyre) so the tyres never fight each other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// Centre of gravity when anchored (m).
    pub position_world: Vec3,
    /// Orientation when anchored.
    pub rotation: Quat,
}

/// The car's runtime state. Holds no spec values.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CarState {
    /// Engine and gearbox.
    pub drivetrain: DrivetrainState,
    /// Wheels in [`Corner`] order.
    pub wheels: [WheelState; 4],
    /// The static-friction anchor, while the car stands still.
    pub anchor: Option<Anchor>,
}

/// Non-finite or out-of-contract values the step met and neutralised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Faults {
    /// A driver input was NaN or infinite (treated as 0).
    pub input: bool,
    /// The chassis pose or velocity was not finite (the step did nothing).
    pub chassis: bool,
    /// A contact was not finite or had a degenerate normal (treated as no contact).
    pub contact: bool,
    /// `dt` was not a positive finite number (the step did nothing).
    pub dt: bool,
    /// Gravity was not finite (treated as zero).
    pub gravity: bool,
}

impl Faults {
    /// Whether any fault was seen.
    pub fn any(&self) -> bool {
        self.input || self.chassis || self.contact || self.dt || self.gravity
    }
}

/// Per-wheel telemetry.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelTelemetry {
    /// The wheel touches the ground and carries load.
    pub grounded: bool,
    /// Normal load W (N).
    pub load_n: f32,
    /// Slip angle α (rad, positive: the wheel points left of its travel).
    pub slip_angle_rad: f32,
    /// Tyre force along the wheel's heading (N, positive forward).
    pub longitudinal_force_n: f32,
    /// Tyre force across the wheel (N, positive left).
    pub lateral_force_n: f32,
    /// Compression from rest (m, positive = compressed).
    pub compression_m: f32,
    /// Suspension length, hard point to wheel centre (m).
    pub length_m: f32,
    /// Road-wheel angle (rad, positive left).
    pub steer_rad: f32,
    /// Spin rate (rad/s).
    pub spin_rad_s: f32,
    /// Rotation angle for visuals (rad).
    pub rotation_rad: f32,
    /// The tyre force is at the friction circle: the tyre slides.
    pub sliding: bool,
}

/// What a step reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Telemetry {
    /// Forward speed of the centre of gravity (m/s, negative backwards).
    pub speed_m_s: f32,
    /// Engine speed (rad/s); `engine::rpm` converts.
    pub engine_speed_rad_s: f32,
    /// Engine torque (N·m).
    pub engine_torque_nm: f32,
    /// Engaged gear.
    pub gear: Gear,
    /// A shift is in progress.
    pub shifting: bool,
    /// The rev limiter cuts fuel.
    pub limiter: bool,
    /// The clutch slips (launch).
    pub clutch_slipping: bool,
    /// Throttle, brake, steer and handbrake as used (after clamping).
    pub input: DriverInput,
    /// Body-frame acceleration from tyres and drag (m/s²): x right, y up, z backward.
    pub acceleration_body: Vec3,
    /// Longitudinal weight transfer ΔW_long (N, positive to the rear).
    pub longitudinal_transfer_n: f32,
    /// Lateral weight transfer ΔW_lat per axle (N, positive to the left).
    pub lateral_transfer_n: [f32; 2],
    /// Wheels on the ground.
    pub grounded_wheels: u8,
    /// Substeps this step used.
    pub substeps: u32,
    /// Most tyre-solver iterations any substep needed (at most `simulation.solver_iterations`).
    pub solver_iterations: u32,
    /// Per-wheel values, in [`Corner`] order.
    pub wheels: [WheelTelemetry; 4],
    /// Faults met this step.
    pub faults: Faults,
}

/// The tyre solver stops when no wheel's impulses changed the contact velocity by more than
/// this in an iteration (m/s): 0.01 mm/s, far below anything a car or a player can notice.
const SOLVER_TOLERANCE: f32 = 1.0e-5;
/// Fastest a bump stop pushes an overlap back out (m/s).
const BUMP_STOP_SPEED: f32 = 0.5;
/// Time constant of the static-friction anchor (s).
const ANCHOR_TIME: f32 = 0.1;
/// A tyre slower than this (m/s) on still ground takes an anchor.
const ANCHOR_SPEED: f32 = 1.0e-3;
/// A tyre that has slid this far from its anchor lets go of it (m).
const ANCHOR_RELEASE: f32 = 0.05;

/// Forces at points: suspension + weight-transfer couple at the four hard points, the four tyre
/// forces, and drag at the centre of gravity.
pub const FORCE_COUNT: usize = 9;

/// The result of a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepOutput {
    /// Mean forces over the step (gravity excluded; the host applies it).
    pub forces: [ForceAtPoint; FORCE_COUNT],
    /// A pure torque besides the forces (N·m): the airborne righting torque (paper §6).
    pub torque_world: Vec3,
    /// Linear velocity after the step, gravity included (m/s): the paper's hand-off.
    pub linear_velocity_world: Vec3,
    /// Angular velocity after the step (rad/s): the paper's hand-off.
    pub angular_velocity_world: Vec3,
    /// What happened.
    pub telemetry: Telemetry,
}

impl StepOutput {
    /// Sum of the forces (N), gravity excluded.
    pub fn total_force(&self) -> Vec3 {
        self.forces.iter().map(|f| f.force_world).sum()
    }
    /// Sum of the torques about `centre_of_mass` (N·m): r × F per force (paper §5.3), plus the pure torque.
    pub fn total_torque(&self, centre_of_mass: Vec3) -> Vec3 {
        self.forces
            .iter()
            .map(|f| (f.point_world - centre_of_mass).cross(f.force_world))
            .sum::<Vec3>()
            + self.torque_world
    }
}

/// A car: its validated spec and its runtime state.
///
/// ```
/// use gripline::{Car, CarSpec, DriverInput, sandbox::{FlatGround, Sandbox}};
/// let mut sim = Sandbox::new(CarSpec::default().validate()?, FlatGround::default());
/// for _ in 0..120 {
///     sim.step(&DriverInput { throttle: 1.0, ..Default::default() }, 1.0 / 60.0);
/// }
/// assert!(sim.telemetry().speed_m_s > 3.0);
/// # Ok::<(), gripline::SpecError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    spec: ValidCarSpec,
    state: CarState,
}

impl Car {
    /// A car at rest in neutral with the engine idling.
    pub fn new(spec: ValidCarSpec) -> Self {
        Self {
            spec,
            state: CarState::default(),
        }
    }
    /// The car's spec.
    pub fn spec(&self) -> &ValidCarSpec {
        &self.spec
    }
    /// The runtime state.
    pub fn state(&self) -> &CarState {
        &self.state
    }
    /// Replaces the spec (e.g. a tuning change or a reloaded car file), keeping the state.
    pub fn set_spec(&mut self, spec: ValidCarSpec) {
        self.spec = spec;
    }
    /// Back to rest: neutral, idle, wheels still.
    pub fn reset(&mut self) {
        self.state = CarState::default();
    }
    /// One step; see [`step`].
    pub fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> StepOutput {
        step(&self.spec, &mut self.state, input, sensed, dt)
    }
}

#[derive(Clone, Copy, Default)]
struct Row {
    dir: Vec3A,
    ang: Vec3A,
    /// dir / mass: the linear velocity change per unit impulse.
    lin: Vec3A,
    /// I⁻¹·(r × dir): the angular velocity change per unit impulse.
    inv_ang: Vec3A,
    /// Inverse effective mass along the row (1/kg).
    k: f32,
    /// Effective mass along the row (kg).
    inv_k: f32,
    /// The row's target velocity, ground motion included: the row drives dir·v + ang·ω to it.
    bias: f32,
}

impl Row {
    fn new(dir: Vec3A, r: Vec3A, inv_mass: f32, inv_i: &Mat3A, ground: Vec3A) -> Self {
        let ang = r.cross(dir);
        let inv_ang = *inv_i * ang;
        let k = inv_mass + ang.dot(inv_ang);
        Self {
            dir,
            ang,
            lin: dir * inv_mass,
            inv_ang,
            k,
            inv_k: if k > 0.0 { 1.0 / k } else { 0.0 },
            bias: dir.dot(ground),
        }
    }
    /// Velocity along the row relative to its target.
    fn velocity(&self, v: Vec3A, w: Vec3A) -> f32 {
        self.dir.dot(v) + self.ang.dot(w) - self.bias
    }
    fn apply(&self, j: f32, v: &mut Vec3A, w: &mut Vec3A) {
        *v += self.lin * j;
        *w += self.inv_ang * j;
    }
}

#[derive(Clone, Copy, Default)]
struct WheelFrame {
    grounded: bool,
    r_hp: Vec3A,
    r_app: Vec3A,
    normal: Vec3A,
    fwd: Vec3A,
    left: Vec3A,
    ground_v: Vec3A,
    friction: f32,
    base_length: f32,
    up_dot_n: f32,
    steer: f32,
}

fn finite3(v: Vec3) -> bool {
    v.is_finite()
}

/// Road-wheel angles of an axle (left, right), positive left; partial Ackermann as in the spec.
#[inline]
fn axle_steer(spec: &ValidCarSpec, axle: Axle, steer_input: f32) -> [f32; 2] {
    let a = &spec.axles[axle.index()];
    let sign = if axle == Axle::Rear { -1.0 } else { 1.0 };
    let d = sign * steer_input * a.max_steer;
    if a.ackermann <= 0.0 || d.abs() < 1e-4 {
        return [d, d];
    }
    let l = spec.b + spec.c;
    let (s, c) = sin_cos(d.abs());
    let radius = l * c / s;
    let half = a.track * 0.5;
    let inner = atan(l / (radius - half).max(1e-3)).min(a.max_steer * 1.5);
    let outer = atan(l / (radius + half));
    let (inner, outer) = (
        d.abs() + a.ackermann * (inner - d.abs()),
        d.abs() + a.ackermann * (outer - d.abs()),
    );
    if d > 0.0 {
        [inner, outer]
    } else {
        [-outer, -inner]
    }
}

/// One step of the car. See the module docs for what happens inside.
///
/// Does nothing (returns the sensed velocities and no forces) for `dt <= 0`, a non-finite `dt`
/// or a non-finite chassis; clamps inputs; ignores broken contacts; flags each in
/// [`Telemetry::faults`].
pub fn step(
    spec: &ValidCarSpec,
    state: &mut CarState,
    input: &DriverInput,
    sensed: &Sensed,
    dt: f32,
) -> StepOutput {
    let mut out = StepOutput::default();
    let (input, bad_input) = input.sanitized();
    out.telemetry.input = input;
    out.telemetry.faults.input = bad_input;
    let ch = sensed.chassis;
    let chassis_ok = finite3(ch.position_world)
        && finite3(ch.linear_velocity_world)
        && finite3(ch.angular_velocity_world)
        && ch.rotation.is_finite()
        && ch.rotation.length_squared() > 1e-6;
    if !chassis_ok {
        out.telemetry.faults.chassis = true;
        return out;
    }
    out.linear_velocity_world = ch.linear_velocity_world;
    out.angular_velocity_world = ch.angular_velocity_world;
    if !(dt > 0.0 && dt.is_finite()) {
        out.telemetry.faults.dt = dt != 0.0;
        return out;
    }
    let gravity = if finite3(sensed.gravity_world) {
        Vec3A::from(sensed.gravity_world)
    } else {
        out.telemetry.faults.gravity = true;
        Vec3A::ZERO
    };
    let g_mag = gravity.length();

    let rot = ch.rotation.normalize();
    // The rotation as a matrix: its columns are the body axes in the world (x right, y up, z
    // back), and rotating a vector by it is cheaper than by the quaternion.
    let r_mat = Mat3A::from_quat(rot);
    let up = r_mat * Vec3A::from(UP);
    let fwd_body = r_mat * Vec3A::from(FORWARD);
    let right_body = r_mat * Vec3A::from(RIGHT);
    let m = spec.mass;
    let inv_m = spec.inv_mass;
    let inv_i = r_mat * Mat3A::from_diagonal(spec.inv_inertia) * r_mat.transpose();
    let cog = Vec3A::from(ch.position_world);

    let steer_f = axle_steer(spec, Axle::Front, input.steer);
    let steer_r = axle_steer(spec, Axle::Rear, input.steer);
    let steer = [steer_f[0], steer_f[1], steer_r[0], steer_r[1]];

    // Per-wheel geometry, constant over the step.
    let mut frames = [WheelFrame::default(); 4];
    for corner in Corner::ALL {
        let i = corner.index();
        let r_hp = r_mat * Vec3A::from(spec.hardpoints[i]);
        let f = &mut frames[i];
        f.r_hp = r_hp;
        f.steer = steer[i];
        if let Some(c) = &sensed.contacts[i] {
            let normal = Vec3A::from(c.normal_world);
            let ground_v = Vec3A::from(c.ground_velocity_world);
            let ok = Vec3A::from(c.point_world).is_finite()
                && normal.is_finite()
                && ground_v.is_finite()
                // One test for both scalars: the sum is finite only if both are (and not
                // absurdly large, which is as broken).
                && (c.distance_m + c.friction).is_finite();
            let n = if !ok {
                Vec3A::ZERO
            } else if (normal.length_squared() - 1.0).abs() < 1e-6 {
                // Already unit (what ray casts return): spare the square root and division.
                normal
            } else {
                normal.normalize_or_zero()
            };
            let up_dot_n = n.dot(up);
            if n == Vec3A::ZERO || up_dot_n < 0.05 {
                out.telemetry.faults.contact |= !ok || n == Vec3A::ZERO;
            } else {
                let (s, co) = if f.steer == 0.0 {
                    (0.0, 1.0)
                } else {
                    sin_cos(f.steer)
                };
                // Heading turned left by δ: forward·cos δ − right·sin δ.
                let heading = fwd_body * co - right_body * s;
                let fwd = (heading - n * heading.dot(n)).normalize_or_zero();
                if fwd != Vec3A::ZERO {
                    // The wheel's body-frame (x, z) at the centre of gravity's height, in the
                    // ground plane: pitching and rolling do not move it along the ground.
                    let r_c = r_hp - up * spec.hardpoints[i].y;
                    f.grounded = true;
                    f.normal = n;
                    f.fwd = fwd;
                    f.left = n.cross(fwd);
                    // Tyre forces act there, so a rocking body neither drags its tyres nor
                    // moves its static anchors.
                    f.r_app = r_c - n * r_c.dot(n);
                    f.ground_v = ground_v;
                    f.friction = c.friction.clamp(0.0, 10.0);
                    f.base_length =
                        (c.distance_m.max(0.0)) - spec.axles[corner.axle().index()].radius;
                    f.up_dot_n = up_dot_n;
                }
            }
        }
    }

    let n_sub = ((dt / spec.sim.max_substep).ceil() as u32).clamp(1, 64);
    let h = dt / n_sub as f32;
    let inv_h = n_sub as f32 / dt;
    let mut v = Vec3A::from(ch.linear_velocity_world);
    let mut w = Vec3A::from(ch.angular_velocity_world);
    let mut imp_hp = [Vec3A::ZERO; 4];
    let mut imp_tyre = [Vec3A::ZERO; 4];
    let mut imp_drag = Vec3A::ZERO;
    let mut imp_torque = Vec3A::ZERO;
    let mut length_offset = [0.0f32; 4];
    let mut wheel_tel = [WheelTelemetry::default(); 4];
    let mut grounded_count = 0u8;
    let mut accel_body = Vec3A::ZERO;
    let mut dl_tel = 0.0;
    let mut dlat_tel = [0.0; 2];
    let mut engine_torque = 0.0;
    let mut cog_offset = Vec3A::ZERO;
    let mut max_iterations = 0u32;
    // Static-friction anchors pull a standing tyre back to where it stopped with this time constant.
    let anchor_rate = 1.0 - exp(-h / ANCHOR_TIME);

    for _ in 0..n_sub {
        // 1. Suspension (eqs. 4.1.4–4.1.6).
        let mut load = [0.0f32; 4];
        let mut susp_force = Vec3A::ZERO;
        let mut susp_torque = Vec3A::ZERO;
        // Suspension length of each wheel in contact this substep.
        let mut lengths = [None; 4];
        let mut grounded = [false; 4];
        grounded_count = 0;
        for corner in Corner::ALL {
            let i = corner.index();
            let fr = &frames[i];
            let a = &spec.axles[corner.axle().index()];
            let length = (fr.base_length + length_offset[i]).max(0.0);
            wheel_tel[i].steer_rad = fr.steer;
            if !fr.grounded || length > a.rest_length + a.droop_travel + 1e-4 {
                wheel_tel[i].length_m = a.rest_length + a.droop_travel;
                wheel_tel[i].compression_m = -a.droop_travel;
                continue;
            }
            let v_hp = v + w.cross(fr.r_hp) - fr.ground_v;
            // Rate of change of the length along the ray: (n·v)/(n·up), positive extending.
            let rate = fr.normal.dot(v_hp) / fr.up_dot_n;
            lengths[i] = Some(length);
            let compression = a.rest_length - length;
            // Past full bump the bump stop below takes over; the spring stops growing there.
            let spring = a.static_load
                + crate::suspension::spring_force(a.spring, compression.min(a.bump_travel));
            let c = if rate > 0.0 {
                a.rebound_damping
            } else {
                a.bump_damping
            };
            let force = crate::suspension::suspension_force(
                spring,
                crate::suspension::damper_force(c, rate),
            )
            .max(0.0);
            load[i] = force;
            grounded[i] = force > 0.0;
            grounded_count += grounded[i] as u8;
            // The ground pushes along its normal: a pitched or rolled body then gets no
            // horizontal push from its own springs (which would make a free-rolling car creep).
            let fv = fr.normal * force;
            susp_force += fv;
            susp_torque += fr.r_hp.cross(fv);
            imp_hp[i] += fv * h;
            wheel_tel[i].length_m = length;
            wheel_tel[i].compression_m = compression;
        }

        // 5. Drag (eq. 2.1.8/2.1.9) at the centre of gravity.
        let drag = -spec.drag_k * v * v.length();
        imp_drag += drag * h;

        // Predicted motion without the tyres.
        let mut vp = v + (gravity + (susp_force + drag) * inv_m) * h;
        let mut wp = w + inv_i * susp_torque * h;
        if grounded_count == 0 && spec.airborne_drop > 0.0 {
            // Paper §6: gravity acting at a lowered centre of mass rights the car in the air.
            let tau = (-up * spec.airborne_drop).cross(gravity * m);
            wp += inv_i * tau * h;
            imp_torque += tau * h;
        }

        // Bump stops: at full bump a wheel's suspension is a rigid, inelastic stop, solved as a
        // push-only contact along the ground normal at the hard point. A wheel that would pass
        // full bump this substep is stopped there (whatever its speed: a 2 m drop at 30 Hz
        // lands like one at 1000 Hz, it does not fire the car back up), and an overlap past
        // it is pushed back out by the bump-stop stiffness, at most at BUMP_STOP_SPEED.
        let mut stops = [Row::default(); 4];
        let mut stop_imp = [0.0f32; 4];
        let mut any_stop = false;
        for corner in Corner::ALL {
            let i = corner.index();
            let a = &spec.axles[corner.axle().index()];
            let min_len = a.rest_length - a.bump_travel;
            let fr = &frames[i];
            let Some(length) = lengths[i] else {
                continue;
            };
            // Speed at which the hard point approaches the stop, from the prediction.
            let rate = fr.normal.dot(vp + wp.cross(fr.r_hp) - fr.ground_v) / fr.up_dot_n;
            if length + rate * h >= min_len {
                continue;
            }
            let mut row = Row::new(fr.normal, fr.r_hp, inv_m, &inv_i, fr.ground_v);
            let overlap = min_len - length;
            // Target separation speed along the normal (m/s): close the gap exactly, or push
            // an overlap out as the stop's spring would in this substep, capped.
            row.bias += if overlap > 0.0 {
                (a.bump_stop * overlap * h * row.k).min(BUMP_STOP_SPEED) * fr.up_dot_n
            } else {
                -(-overlap / h) * fr.up_dot_n
            };
            stops[i] = row;
            any_stop = true;
        }
        if any_stop {
            for _ in 0..spec.sim.iterations {
                let mut change = 0.0f32;
                for i in 0..4 {
                    let row = &stops[i];
                    if row.k == 0.0 {
                        continue;
                    }
                    let new = (stop_imp[i] - row.velocity(vp, wp) * row.inv_k).max(0.0);
                    let d = new - stop_imp[i];
                    row.apply(d, &mut vp, &mut wp);
                    stop_imp[i] = new;
                    change = change.max((d * row.k).abs());
                }
                if change < SOLVER_TOLERANCE {
                    break;
                }
            }
            for i in 0..4 {
                if stop_imp[i] > 0.0 {
                    load[i] += stop_imp[i] * inv_h;
                    imp_hp[i] += frames[i].normal * stop_imp[i];
                    if !grounded[i] {
                        grounded[i] = true;
                        grounded_count += 1;
                    }
                }
            }
        }

        // 2. Drivetrain.
        let mut spin_sum = 0.0;
        let mut share_sum = 0.0;
        for i in 0..4 {
            if spec.drive_share[i] > 0.0 {
                spin_sum += state.wheels[i].spin * spec.drive_share[i];
                share_sum += spec.drive_share[i];
            }
        }
        // The shares of the driven wheels sum to 1 (validation); 0 when nothing is driven.
        let driven_spin = if share_sum > 0.0 { spin_sum } else { 0.0 };
        let v_forward = v.dot(fwd_body);
        let drive = state.drivetrain.update(
            spec,
            input.selector,
            input.throttle,
            driven_spin,
            v_forward,
            h,
        );
        engine_torque = drive.engine_torque;

        // 3. Tyres.
        let mut long_rows = [Row::default(); 4];
        let mut lat_rows = [Row::default(); 4];
        let mut limit = [0.0f32; 4];
        let mut resist = [0.0f32; 4];
        let mut lat_bound = [0.0f32; 4];
        let mut drive_imp = [0.0f32; 4];
        let mut acc_long = [0.0f32; 4];
        let mut acc_lat = [0.0f32; 4];
        let mut target_long = [0.0f32; 4];
        let mut target_lat = [0.0f32; 4];
        let mut speeds = [f32::MAX; 4];
        for corner in Corner::ALL {
            let i = corner.index();
            if !grounded[i] {
                continue;
            }
            let fr = &frames[i];
            let a = &spec.axles[corner.axle().index()];
            let tyre = &a.tyre;
            let inv_r = a.inv_radius;
            let vc = v + w.cross(fr.r_app) - fr.ground_v;
            let v_long = fr.fwd.dot(vc);
            let v_lat = fr.left.dot(vc);
            let alpha = slip_angle(v_long, v_lat, spec.sim.slip_speed);
            wheel_tel[i].slip_angle_rad = alpha;
            let w_load = load[i];
            let mu = tyre.mu_at(w_load) * fr.friction;
            let fmax = mu * w_load;
            limit[i] = fmax * h;
            let slip = lateral_mu(tyre.model, alpha, tyre.cornering_stiffness, mu, tyre.mf_c).abs()
                * w_load;
            let speed = (v_long * v_long + v_lat * v_lat).sqrt();
            let blend = {
                let t = ((speed - spec.sim.static_speed) * spec.sim.inv_blend_band).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            };
            lat_bound[i] = (fmax + (slip.min(fmax) - fmax) * blend) * h;
            let brake_t =
                spec.brake_torque[i] * input.brake + spec.handbrake_torque[i] * input.handbrake;
            let rr = rolling_resistance_coefficient(tyre.pressure_pa, v_long.abs()) * w_load;
            let mut res = brake_t * inv_r + rr;
            if drive.park_lock && spec.drive_share[i] > 0.0 {
                res = fmax;
            }
            resist[i] = res.min(fmax) * h;
            speeds[i] = speed;
            drive_imp[i] =
                (drive.wheel_torque * spec.drive_share[i] * inv_r * h).clamp(-limit[i], limit[i]);
            long_rows[i] = Row::new(fr.fwd, fr.r_app, inv_m, &inv_i, fr.ground_v);
            lat_rows[i] = Row::new(fr.left, fr.r_app, inv_m, &inv_i, fr.ground_v);
            long_rows[i].apply(drive_imp[i], &mut vp, &mut wp);
        }
        // Static anchor (§5.4 at the position level): once every grounded tyre stands still on
        // still ground, the rows aim to bring the car back to that pose.
        let any = grounded.iter().any(|&g| g);
        let mut all_still = any;
        let mut any_fast = false;
        for i in 0..4 {
            if grounded[i] {
                all_still &= speeds[i] < ANCHOR_SPEED && frames[i].ground_v.length_squared() < 1e-6;
                any_fast |= speeds[i] > spec.sim.static_speed;
            }
        }
        let cog_now = cog + cog_offset;
        if !any || any_fast {
            state.anchor = None;
        } else if let Some(a) = state.anchor {
            let mut release = false;
            for i in 0..4 {
                if !grounded[i] {
                    continue;
                }
                let fr = &frames[i];
                // How far this tyre's point has slid along the ground since the anchor: the
                // centre's drift plus the yaw about the ground normal. Pitch and roll (the body
                // rocking on its springs) are left out: they do not slide a tyre, and counting
                // them would make the front and rear tyres pull against each other.
                let n = fr.normal;
                let dq = rot * a.rotation.inverse();
                let yaw = 2.0 * Vec3A::new(dq.x, dq.y, dq.z).dot(n).atan2(dq.w);
                let e = (cog_now - Vec3A::from(a.position_world)) + n.cross(fr.r_app) * yaw;
                release |= e.length() > ANCHOR_RELEASE;
                target_long[i] = -anchor_rate * inv_h * fr.fwd.dot(e);
                target_lat[i] = -anchor_rate * inv_h * fr.left.dot(e);
            }
            if release {
                state.anchor = None;
                target_long = [0.0; 4];
                target_lat = [0.0; 4];
            }
        } else if all_still {
            state.anchor = Some(Anchor {
                position_world: cog_now.into(),
                rotation: rot,
            });
        }
        for i in 0..4 {
            long_rows[i].bias += target_long[i];
            lat_rows[i].bias += target_lat[i];
        }
        // Warm start: the last substep's forces, inside this substep's bounds. A steady car
        // then converges in one iteration instead of two or three.
        for i in 0..4 {
            if !grounded[i] {
                continue;
            }
            let ws = &state.wheels[i];
            let mut l = (ws.solver_long_n * h).clamp(-resist[i], resist[i]);
            let mut t = (ws.solver_lat_n * h).clamp(-lat_bound[i], lat_bound[i]);
            let tot_long = drive_imp[i] + l;
            let mag = (tot_long * tot_long + t * t).sqrt();
            if mag > limit[i] && mag > 0.0 {
                let s = limit[i] / mag;
                l = tot_long * s - drive_imp[i];
                t *= s;
            }
            if l.is_finite() && t.is_finite() {
                long_rows[i].apply(l, &mut vp, &mut wp);
                lat_rows[i].apply(t, &mut vp, &mut wp);
                acc_long[i] = l;
                acc_lat[i] = t;
            }
        }
        let mut iterations = 0;
        for _ in 0..spec.sim.iterations {
            iterations += 1;
            let mut change = 0.0f32;
            for i in 0..4 {
                if !grounded[i] {
                    continue;
                }
                let (lr, tr) = (&long_rows[i], &lat_rows[i]);
                let (before_long, before_lat) = (acc_long[i], acc_lat[i]);
                let vel = lr.velocity(vp, wp);
                let new = (acc_long[i] - vel * lr.inv_k).clamp(-resist[i], resist[i]);
                lr.apply(new - acc_long[i], &mut vp, &mut wp);
                acc_long[i] = new;
                let vel = tr.velocity(vp, wp);
                let new = (acc_lat[i] - vel * tr.inv_k).clamp(-lat_bound[i], lat_bound[i]);
                tr.apply(new - acc_lat[i], &mut vp, &mut wp);
                acc_lat[i] = new;
                // Friction circle: |traction + resistance, lateral| ≤ μ·W.
                // (|a| + |b| ≤ limit already means √(a² + b²) ≤ limit: no square root then.)
                let tot_long = drive_imp[i] + acc_long[i];
                if tot_long.abs() + acc_lat[i].abs() > limit[i] {
                    let mag = (tot_long * tot_long + acc_lat[i] * acc_lat[i]).sqrt();
                    if mag > limit[i] && mag > 0.0 {
                        let s = limit[i] / mag;
                        let nl = tot_long * s - drive_imp[i];
                        let nt = acc_lat[i] * s;
                        lr.apply(nl - acc_long[i], &mut vp, &mut wp);
                        tr.apply(nt - acc_lat[i], &mut vp, &mut wp);
                        acc_long[i] = nl;
                        acc_lat[i] = nt;
                    }
                }
                // Convergence: the velocity change this wheel's impulses made over the whole
                // iteration (a sliding tyre pushed back onto its friction circle every time
                // has converged even though its rows keep asking for more).
                change = change
                    .max(((acc_long[i] - before_long) * lr.k).abs())
                    .max(((acc_lat[i] - before_lat) * tr.k).abs());
            }
            if change < SOLVER_TOLERANCE {
                break;
            }
        }
        max_iterations = max_iterations.max(iterations);

        // 4. Weight transfer couple (eqs. 4.1.8–4.1.9) from this substep's tyre forces.
        let mut tyre_force = Vec3A::ZERO;
        for i in 0..4 {
            if !grounded[i] {
                state.wheels[i].solver_long_n = 0.0;
                state.wheels[i].solver_lat_n = 0.0;
                wheel_tel[i].longitudinal_force_n = 0.0;
                wheel_tel[i].lateral_force_n = 0.0;
                wheel_tel[i].sliding = false;
                continue;
            }
            let fr = &frames[i];
            let jl = drive_imp[i] + acc_long[i];
            let jt = acc_lat[i];
            let j = fr.fwd * jl + fr.left * jt;
            state.wheels[i].solver_long_n = acc_long[i] * inv_h;
            state.wheels[i].solver_lat_n = jt * inv_h;
            imp_tyre[i] += j;
            tyre_force += j * inv_h;
            wheel_tel[i].longitudinal_force_n = jl * inv_h;
            wheel_tel[i].lateral_force_n = jt * inv_h;
            let edge = limit[i] * 0.999;
            wheel_tel[i].sliding = jl * jl + jt * jt >= edge * edge && limit[i] > 0.0;
        }
        let a_vec = (tyre_force + drag) * inv_m;
        accel_body = r_mat.transpose() * a_vec;
        if grounded_count > 0 {
            let a_fwd = tyre_force.dot(fwd_body) * inv_m;
            let a_right = tyre_force.dot(right_body) * inv_m;
            let wl = spec.b + spec.c;
            let dl = longitudinal_transfer(spec.cg_height, wl, m, a_fwd, spec.max_long_transfer);
            let scale = if g_mag > 0.0 {
                g_mag * (1.0 / crate::valid::STANDARD_GRAVITY)
            } else {
                0.0
            };
            let front_axle = (2.0 * spec.axles[0].static_load * scale - dl).max(0.0);
            let rear_axle = (2.0 * spec.axles[1].static_load * scale + dl).max(0.0);
            let df = lateral_transfer(
                a_right,
                g_mag,
                front_axle,
                spec.cg_height,
                spec.axles[0].track,
                spec.axles[0].max_lat_transfer,
            );
            let dr = lateral_transfer(
                a_right,
                g_mag,
                rear_axle,
                spec.cg_height,
                spec.axles[1].track,
                spec.axles[1].max_lat_transfer,
            );
            // Extra load per wheel; the body is pushed down where the load grows.
            let extra = [-dl * 0.5 + df, -dl * 0.5 - df, dl * 0.5 + dr, dl * 0.5 - dr];
            let mut tau = Vec3A::ZERO;
            for i in 0..4 {
                let f = -up * extra[i];
                tau += frames[i].r_hp.cross(f);
                imp_hp[i] += f * h;
            }
            wp += inv_i * tau * h;
            dl_tel = dl;
            dlat_tel = [df, dr];
        } else {
            dl_tel = 0.0;
            dlat_tel = [0.0; 2];
        }

        // Wheel spin and suspension travel within the step.
        for corner in Corner::ALL {
            let i = corner.index();
            let fr = &frames[i];
            let ws = &mut state.wheels[i];
            if grounded[i] {
                let vc = vp + wp.cross(fr.r_app) - fr.ground_v;
                ws.spin = fr.fwd.dot(vc) * spec.axles[corner.axle().index()].inv_radius;
                // The length moves with the hard point's speed at the end of the substep
                // (after springs, stops and tyres: semi-implicit, as the body moves).
                let rate = fr.normal.dot(vp + wp.cross(fr.r_hp) - fr.ground_v) / fr.up_dot_n;
                length_offset[i] += rate * h;
            } else {
                ws.spin *= exp(-h / 2.0);
            }
            ws.rotation = wrap_angle(ws.rotation + ws.spin * h);
            wheel_tel[i].grounded = grounded[i];
            wheel_tel[i].load_n = load[i];
            wheel_tel[i].spin_rad_s = ws.spin;
            wheel_tel[i].rotation_rad = ws.rotation;
        }
        cog_offset += vp * h;
        v = vp;
        w = wp;
    }

    // Keep everything finite whatever happened.
    if !(v.is_finite() && w.is_finite()) {
        out.telemetry.faults.chassis = true;
        v = Vec3A::ZERO;
        w = Vec3A::ZERO;
        imp_hp = [Vec3A::ZERO; 4];
        imp_tyre = [Vec3A::ZERO; 4];
        imp_drag = Vec3A::ZERO;
        imp_torque = Vec3A::ZERO;
        *state = CarState::default();
    }

    let inv_dt = 1.0 / dt;
    for i in 0..4 {
        out.forces[i] = ForceAtPoint {
            force_world: (imp_hp[i] * inv_dt).into(),
            point_world: (cog + frames[i].r_hp).into(),
        };
        out.forces[4 + i] = ForceAtPoint {
            force_world: (imp_tyre[i] * inv_dt).into(),
            point_world: (cog
                + if frames[i].grounded {
                    frames[i].r_app
                } else {
                    frames[i].r_hp
                })
            .into(),
        };
    }
    out.forces[8] = ForceAtPoint {
        force_world: (imp_drag * inv_dt).into(),
        point_world: cog.into(),
    };
    out.torque_world = (imp_torque * inv_dt).into();
    out.linear_velocity_world = v.into();
    out.angular_velocity_world = w.into();
    let t = &mut out.telemetry;
    t.speed_m_s = v.dot(fwd_body);
    let ds = &state.drivetrain;
    t.engine_speed_rad_s = ds.engine_speed;
    t.engine_torque_nm = engine_torque;
    t.gear = ds.gear;
    t.shifting = ds.shift_target.is_some();
    t.limiter = ds.limiter_cut;
    t.clutch_slipping = ds.clutch_slipping;
    t.acceleration_body = accel_body.into();
    t.longitudinal_transfer_n = dl_tel;
    t.lateral_transfer_n = dlat_tel;
    t.grounded_wheels = grounded_count;
    t.substeps = n_sub;
    t.solver_iterations = max_iterations;
    t.wheels = wheel_tel;
    out
}
