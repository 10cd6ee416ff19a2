//! The step: `spec + state + driver input + contacts + dt → forces at points, the new velocities
//! and telemetry`. Pure, allocation-free and total: it never panics and never returns NaN.
//!
//! # How a step works
//!
//! The host senses (chassis pose and velocities, one optional [`WheelContact`] per wheel). The
//! step splits `dt` into substeps of at most `simulation.max_substep_s`, and each substep runs
//! these stages in this order:
//!
//! 1. **Wheels' vertical motion** (`vertical_stage`, paper §4.3 with unsprung masses): after
//!    aerodynamic drag and lift, each wheel's own mass on its tyre (a stiff push-only spring on
//!    the ground) under the spring, damper and anti-roll bar, a rubber bump stop, rigid limits at
//!    full bump and full droop and the tyre's rim, as rows of one implicit solve with the body.
//!    The tyre's deflection force is the wheel's load W.
//! 2. **Tyre kinematics** (`tyre_setup`, §3.1 and the combined-slip tyre): per wheel the slip
//!    ratio from the wheel's own spin ω and the slip angle from the contact velocity, the
//!    combined-slip force they ask for, brake and drive capacities; traction and stability
//!    control act on the throttle and the brakes from these slips.
//! 3. **Drivetrain** (`DrivetrainState::plan`, §4.1–4.2): gear, clutch capacity, engine torque,
//!    and whether the engine's inertia rides on the driven wheels (clutch locked).
//! 4. **Static anchor** (`anchor_stage`, §5.4 at the position level): a car whose tyres all
//!    stand still holds on to its pose.
//! 5. **Solve** (`solve_stage`): one projected Gauss–Seidel solve of the chassis, the four
//!    wheel spins and the differentials. Each tyre has a longitudinal row that couples the
//!    contact patch to the rim (the wheel's inertia, and the engine's through a locked clutch,
//!    are in the row's effective mass) and a lateral row; both are soft constraints whose
//!    compliance is the tyre curve's secant at the substep's slip, so the force is the curve's
//!    at the slip the solve ends on (implicit: stable at 1/30 s, no C_κ·κ applied explicitly),
//!    inside a friction ellipse. Brakes are Coulomb friction on the wheel's spin, solved
//!    together with the tyre row, so a braked wheel locks and a locked wheel holds the car by
//!    static friction up to μ·W. Locked and limited-slip differentials are rows between the
//!    wheels; a slipping clutch is a row between the engine and the driven wheels, solved first
//!    in each pass so that the tyres and brakes have the last word when the solve stops at its
//!    iteration cap.
//! 6. **Spin and engine** (`DrivetrainState::finish`): the wheels keep their solved spin; the
//!    engine follows them or slips.
//! 7. **Weight transfer** (`transfer_stage`, §4.4): the tyre forces act at the centre of
//!    gravity's height; the moment they would have had at the ground is applied as a pure
//!    torque (the moment of a couple of vertical forces at the hard points), so the body squats,
//!    dives and rolls and the springs (and bars) carry the transferred load. The clamps of eqs. 4.1.8–4.1.9 are an optional game
//!    assist, off by default.
//!
//! Gravity is the host's. The result is both the forces at points (for a host that applies
//! forces or impulses) and the final linear and angular velocity (the paper's hand-off, §1.2
//! and §3.3).
//!
//! Owns the step and the car's runtime state (`CarState`, `Car`). Must not read a car file or
//! allocate; everything derived from the spec comes from `ValidCarSpec`.

// Per-wheel loops index several parallel `[_; 4]` arrays (rows, spins, frames, mobility) by the
// wheel's index; iterators over one of them would hide the others.
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use glam::{Mat3A, Quat, Vec3, Vec3A};

use crate::drivetrain::{DrivePlan, DrivetrainState, Gear};
use crate::events::{CarReading, EventState, Events, WheelReading};
use crate::fastmath::{atan, exp, sin_cos, wrap_angle};
use crate::forces::rolling_resistance_coefficient;
use crate::frame::{Axle, Corner, FORWARD, RIGHT, UP};
use crate::input::DriverInput;
use crate::model::ValidCarSpec;
use crate::spec::DifferentialKind;
use crate::tyre::normalised_slip;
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
    /// The body the ground belongs to, when it can move (a platform, a trailer, another car):
    /// a parked car's anchor moves and turns with it, and a dynamic body's response to the
    /// tyre forces is part of the tyre rows. `None`: static ground.
    pub ground_body: Option<GroundBody>,
}

/// The moving body under a wheel, as the host's physics sees it at the start of the step.
/// World space. A kinematic body (a lift, a ferry, a turntable) has zero inverse mass and
/// inertia: the car cannot push it, but rides with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundBody {
    /// The host's key for the body: contacts with the same key are on the same body (their
    /// tyre rows share its response).
    pub key: u64,
    /// The body's angular velocity (rad/s).
    pub angular_velocity_world: Vec3,
    /// The body's centre of mass (m).
    pub center_of_mass_world: Vec3,
    /// Inverse mass (1/kg); 0 for a body the tyres cannot push.
    pub inv_mass: f32,
    /// Inverse inertia tensor in world axes (1/(kg·m²)); zero for a body the tyres cannot turn.
    pub inv_inertia_world: glam::Mat3,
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
            ground_body: None,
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

/// Runtime state of one wheel: read it through [`CarState::wheel`]; the step changes it, and
/// so do [`CarState::set_wheel_spin`] and [`Car::roll_wheels`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelState {
    /// Spin rate ω (rad/s, positive rolling forward): integrated, not derived from the ground.
    pub spin: f32,
    /// Accumulated rotation angle for visuals (rad, wrapped to 0..2π).
    pub rotation: f32,
    /// The tyre solver's last longitudinal force (N, along the wheel's heading): where the
    /// next substep's solve starts (warm start).
    pub(crate) solver_long_n: f32,
    /// The tyre solver's last lateral force (N): where the next substep's solve starts.
    pub(crate) solver_lat_n: f32,
    /// Suspension compression from the static ride position (m, positive in bump): where the
    /// wheel is, integrated (the wheel has its own mass and moves between tyre and spring).
    pub compression: f32,
    /// Rate of `compression` (m/s, positive compressing).
    pub compression_rate: f32,
    /// Last substep's spring-and-damper force (N): where the next substep's vertical solve
    /// starts.
    pub(crate) spring_force: f32,
    /// Last substep's tyre force along the suspension (N), the same for the tyre.
    pub(crate) tyre_force: f32,
    /// Last substep's anti-roll bar force (N), kept on its axle's left wheel.
    pub(crate) bar_force: f32,
    /// Ground normal under the wheel at the last step (world; zero in the air): a ground
    /// whose normal holds from step to step is extrapolated along its plane within a step.
    pub(crate) ground_normal: Vec3,
}

/// Where a standing car holds on to the ground: its pose when every grounded tyre came to rest.
/// The tyres pull the car back toward it, so a parked car cannot creep whatever the host's
/// integrator does. One rigid anchor (not one per tyre) so the tyres never fight each other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Anchor {
    /// Where the centre of gravity is held (m): where it stood when anchored, carried since
    /// with the ground's motion.
    pub position_world: Vec3,
    /// The orientation held, turned since with the ground.
    pub rotation: Quat,
    /// The [`GroundBody::key`] of the ground it holds on to (`None`: static ground).
    pub ground: Option<u64>,
}

/// The car's runtime state. Holds no spec values. Start from `CarState::default()` (a car at
/// idle in neutral, wheels still) or a [`Car`]'s; read it through the getters; the step
/// changes it, and so do the few operations below (and [`Car::reset`], [`Car::roll_wheels`],
/// [`Car::set_spec`], [`Car::wake`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CarState {
    /// Engine and gearbox.
    pub(crate) drivetrain: DrivetrainState,
    /// Wheels in [`Corner`] order.
    pub(crate) wheels: [WheelState; 4],
    /// The static-friction anchor, while the car stands still.
    pub(crate) anchor: Option<Anchor>,
    /// The chassis velocities (linear, angular) the last step handed off. When the host's
    /// next sensed velocities differ from them by more than [`PUSH_ACCELERATION`]·dt,
    /// something outside the car pushed it (a collision, the host's own force): the car lets
    /// go of its anchor and re-parks where the push leaves it.
    pub(crate) handed_off: Option<(Vec3, Vec3)>,
    /// What the event stream remembers between steps (its hysteresis).
    pub(crate) events: EventState,
    /// How long (s) the car has stood still with nothing changing: see `Rest`.
    pub(crate) quiet_s: f32,
    /// The rest state, once the car has stood still for [`REST_AFTER_S`]: the step then only
    /// checks that nothing changed and returns the stored output. See [`Car::is_at_rest`].
    pub(crate) rest: Option<Rest>,
}

impl CarState {
    /// Out of the rest state, the stillness count restarted.
    pub(crate) fn leave_rest(&mut self) {
        self.rest = None;
        self.quiet_s = 0.0;
    }
    /// Engine and gearbox.
    pub fn drivetrain(&self) -> &DrivetrainState {
        &self.drivetrain
    }
    /// The four wheels in [`Corner`] order.
    pub fn wheels(&self) -> &[WheelState; 4] {
        &self.wheels
    }
    /// One wheel.
    pub fn wheel(&self, corner: Corner) -> &WheelState {
        &self.wheels[corner.index()]
    }
    /// Whether a standing car holds on to the ground (its static-friction anchor is set).
    pub fn is_anchored(&self) -> bool {
        self.anchor.is_some()
    }
    /// Whether the car is at rest (see [`Car::is_at_rest`]).
    pub fn is_at_rest(&self) -> bool {
        self.rest.is_some()
    }
    /// Sets one wheel's spin (rad/s, positive rolling forward), e.g. for a car placed already
    /// rolling ([`Car::roll_wheels`] sets all four from a forward speed). A non-finite spin is
    /// taken as 0; a car at rest wakes.
    pub fn set_wheel_spin(&mut self, corner: Corner, spin_rad_s: f32) {
        self.wheels[corner.index()].spin = if spin_rad_s.is_finite() {
            spin_rad_s
        } else {
            0.0
        };
        self.leave_rest();
    }
}

/// What a car at rest keeps: the output it returns while nothing changes, and what "nothing"
/// is (the driver's input, the ground under each wheel, where the body stands, gravity).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rest {
    /// The output of the step that entered the rest, with zero velocities handed off (its
    /// telemetry holds the sanitised input the car rests with: [`Rest::input`]).
    pub output: StepOutput,
    /// Each wheel's contact distance (m) and normal at rest.
    pub contacts: [(f32, Vec3); 4],
    /// Where the centre of gravity stood (m) and the body's rotation.
    pub position_world: Vec3,
    /// The body's rotation at rest.
    pub rotation: Quat,
    /// Gravity at rest.
    pub gravity_world: Vec3,
}

impl Rest {
    /// The (sanitised) input the car rests with: the entering step's.
    fn input(&self) -> &DriverInput {
        &self.output.telemetry.input
    }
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
    /// Slip ratio κ = (ω·r − v)/|v| (positive: the wheel turns faster than the ground moves
    /// under it, driving; −1: locked). Below `simulation.slip_speed_m_s` the divisor is that speed.
    pub slip_ratio: f32,
    /// Tyre force along the wheel's heading (N, positive forward).
    pub longitudinal_force_n: f32,
    /// Tyre force across the wheel (N, positive left).
    pub lateral_force_n: f32,
    /// Share of the tyre's grip in use: the force over its friction ellipse (0..=1).
    pub grip_used: f32,
    /// Compression from rest (m, positive = compressed).
    pub compression_m: f32,
    /// Suspension length, hard point to wheel centre (m).
    pub length_m: f32,
    /// Road-wheel angle (rad, positive left).
    pub steer_rad: f32,
    /// Spin rate ω (rad/s).
    pub spin_rad_s: f32,
    /// Rotation angle for visuals (rad).
    pub rotation_rad: f32,
    /// The tyre is past the peak of its combined slip: it slides (or spins, or is locked).
    pub sliding: bool,
    /// The brake holds the wheel still while the car moves (locked wheel).
    pub locked: bool,
    /// ABS released this wheel's brake this step.
    pub abs_active: bool,
    /// Stability control braked this wheel this step.
    pub esc_active: bool,
    /// How fast the contact patch slips over the road (m/s): along the wheel v − ω·r, across
    /// it the sideways speed. What a squeal's loudness and a skid mark follow.
    pub slide_speed_m_s: f32,
    /// Power the slip dissipates in the tyre (W): |F · v_slip|. What smoke and a skid mark's
    /// darkness follow.
    pub slip_power_w: f32,
}

/// What a step reports.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Telemetry {
    /// Forward speed of the centre of gravity (m/s, negative backwards).
    pub speed_m_s: f32,
    /// Engine speed (rad/s); `engine::rpm` converts.
    pub engine_speed_rad_s: f32,
    /// Net engine torque at the crank (N·m): combustion less friction.
    pub engine_torque_nm: f32,
    /// The engine runs.
    pub engine_running: bool,
    /// Engaged gear.
    pub gear: Gear,
    /// A shift is in progress.
    pub shifting: bool,
    /// The rev limiter cuts fuel.
    pub limiter: bool,
    /// The clutch slips or is open (launch, shift, pedal, idle).
    pub clutch_slipping: bool,
    /// Traction control cut the throttle this step.
    pub tcs_active: bool,
    /// Throttle, brake, steer, handbrake and clutch as used (after clamping).
    pub input: DriverInput,
    /// Body-frame acceleration from tyres and aero (m/s²): x right, y up, z backward.
    pub acceleration_body: Vec3,
    /// Longitudinal weight transfer ΔW_long (N, positive to the rear).
    pub longitudinal_transfer_n: f32,
    /// Lateral weight transfer ΔW_lat per axle (N, positive to the left).
    pub lateral_transfer_n: [f32; 2],
    /// Aerodynamic lift on the car (N, negative: downforce).
    pub lift_n: f32,
    /// Wheels on the ground.
    pub grounded_wheels: u8,
    /// Substeps this step used.
    pub substeps: u32,
    /// Most solver iterations any substep needed (at most `simulation.solver_iterations`).
    pub solver_iterations: u32,
    /// Per-wheel values, in [`Corner`] order.
    pub wheels: [WheelTelemetry; 4],
    /// Faults met this step.
    pub faults: Faults,
}

impl Telemetry {
    /// ABS released some wheel's brake this step.
    pub fn abs_active(&self) -> bool {
        self.wheels.iter().any(|w| w.abs_active)
    }
    /// Stability control braked some wheel this step.
    pub fn esc_active(&self) -> bool {
        self.wheels.iter().any(|w| w.esc_active)
    }
}

/// The tyre solver stops when no row's impulse changed its velocity by more than this in an
/// iteration (m/s): 0.1 mm/s, far below anything a car or a player can notice.
const SOLVER_TOLERANCE: f32 = 1.0e-4;
/// The vertical solve's (m/s per row and iteration): a wheel's or the body's vertical speed
/// 1 mm/s off moves it 17 µm in a 1/60 s substep, and the next substep starts from there.
const VERTICAL_TOLERANCE: f32 = 1.0e-3;
/// Least slope of the linearised lateral tyre curve, as a share of its slope at zero slip: past
/// the peak (where the curve is flat or falls) the row stays this stiff, which keeps the solve
/// converging at the limit of grip; a saturated tyre then sheds this share of its zero-slip
/// slope times the slip angle it sheds within a substep (none in a steady turn).
const LATERAL_SLOPE_FLOOR: f32 = 0.2;
/// The solver also stops only once no wheel's rim speed changed by more than this in an
/// iteration (m/s): 1 mm/s, a slip-ratio change of 10⁻⁴ at 10 m/s.
const RIM_TOLERANCE: f32 = 1.0e-3;
/// Fastest a bump stop or rim pushes an overlap back out (m/s): a 1 cm overlap is gone in
/// 1/50 s, while a car placed 10 cm into its stops rises at walking pace instead of being fired
/// up (the push is energy the car did not have: 0.125 J/kg at 0.5 m/s).
const BUMP_STOP_SPEED: f32 = 0.5;
/// The ground under a wheel is taken as a plane within a step when its normal turned less than
/// 1° since the last step (cosine). Measured over the symmetric bump course: extrapolating every
/// sample along its normal launches a car at 1/30 s (a bump's face predicts a rise past its top),
/// never extrapolating mis-tracks a pitched body over flat ground (8 mm per substep at
/// 100 km/h and 1° of pitch), and a weight blended between the two pumps the body (0.1 s in the
/// air at 35 km/h, 1/240 s, sphere casts); all or nothing keeps every case under 0.11° of roll.
const PLANAR_COS: f32 = 0.999_848;
/// A tyre bottoms out on its rim at this multiple of its static deflection.
const TYRE_BOTTOMING: f32 = 2.0;
/// Time constant of the static-friction anchor (s).
const ANCHOR_TIME: f32 = 0.1;
/// A tyre slower than this (m/s) on still ground takes an anchor.
const ANCHOR_SPEED: f32 = 1.0e-3;
/// A tyre that has slid this far from its anchor lets go of it (m): 5 cm is a thousand times
/// what a held car drifts (docs/reliability.md row 1: under 0.06 mm), so only a real push (a
/// collision, a tow) reaches it, and a car let go there does not visibly jump back.
const ANCHOR_RELEASE: f32 = 0.05;
/// A parked car whose sensed velocity changed between steps by more than this acceleration
/// (m/s²) beyond what its own step handed off (0.05 g) was pushed from outside: it lets go of
/// its anchor (angular changes count at a 1 m lever).
pub const PUSH_ACCELERATION: f32 = 0.5;
/// A car enters its rest state after standing still this long (s) with nothing changing:
/// anchored on all four wheels, no event, the engine and wheels steady.
pub const REST_AFTER_S: f32 = 0.5;
/// "Still" for the rest state: the body's speed (m/s) and turn rate (rad/s) the step hands off,
/// and each wheel's spin (rad/s), below these.
const REST_SPEED: f32 = 0.005;
const REST_SPIN: f32 = 0.01;
/// A resting car wakes when its body moves this far (m) or turns this much (rad) from where it
/// rested, moves faster than this (m/s, rad/s), or a contact's distance changes by this (m):
/// a millimetre is below what a player can see, and far above Rapier's resting jitter.
const REST_WAKE_DISTANCE: f32 = 1.0e-3;
const REST_WAKE_SPEED: f32 = 0.01;
/// ... or a contact's normal turns by more than about 0.05° (1 − cos 0.05° ≈ 4·10⁻⁷).
const REST_WAKE_NORMAL_DOT: f32 = 1.0 - 4.0e-7;
/// ABS and stability control act above this forward speed (m/s): walking pace.
const ASSIST_MIN_SPEED: f32 = 2.0;
/// A bounded impulse within this share of its bound counts as on it (a clutch slipping, a
/// throttle cut): 0.1 % is far above the solve's float rounding and far below any real margin.
const ON_THE_BOUND: f32 = 0.999;
/// ABS counts as acting on a wheel while it holds the brake below 98 % of what the pedal asks:
/// 2 % is above the solve's tolerance on the brake row and below any ABS release, which drops
/// the brake by tens of percent.
const ABS_ACTIVE_SHARE: f32 = 0.98;
/// The inner wheel's Ackermann angle at most this many times the axle's maximum steer: the
/// geometric angle atan(L/(R − t/2)) runs to 90° as the turn radius R nears half the track t
/// (a near-zero-speed full lock on a short car); real steering arms stop the inner wheel about
/// a third to a half beyond the outer one.
const INNER_STEER_LIMIT: f32 = 1.5;
/// Traction control's throttle: its fastest cut and recovery per second, and the share of a
/// driven wheel's torque its brakes may take before the throttle is cut (see
/// [`traction_control`]); the cut never goes below 20 % of the pedal.
const TCS_CUT_RATE: f32 = 3.0;
const TCS_RECOVER_RATE: f32 = 3.0;
const TCS_BRAKE_SHARE: f32 = 0.2;
/// Stability control: yaw-rate error (rad/s) at which the braked wheel gets its full brake
/// torque, the dead band below which it does nothing, and the characteristic speed of the
/// reference yaw rate v·δ/(L·(1 + (v/v_ch)²)) (m/s).
const ESC_FULL_ERROR: f32 = 0.5;
const ESC_DEAD_BAND: f32 = 0.06;
const ESC_CHARACTERISTIC_SPEED: f32 = 25.0;
/// Brake impulse that stands for "holds whatever the tyre can take" (N·m·s): Park.
const HOLD_IMPULSE: f32 = 1.0e9;

/// The forces a step applies, by what makes them. World space; gravity excluded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// Suspension (spring, damper, bar, bump stop) and weight-transfer couple, at the hard points.
    pub suspension: [ForceAtPoint; 4],
    /// Tyre forces at the contact patches (at the hard points for a wheel in the air: zero).
    pub tyres: [ForceAtPoint; 4],
    /// Aerodynamic drag at the centre of gravity.
    pub drag: ForceAtPoint,
    /// Aerodynamic lift or downforce at the front and rear axles.
    pub lift: [ForceAtPoint; 2],
}

impl Forces {
    /// Every force, in a fixed order (suspension, tyres, drag, lift).
    pub fn iter(&self) -> impl Iterator<Item = &ForceAtPoint> {
        self.suspension
            .iter()
            .chain(self.tyres.iter())
            .chain(std::iter::once(&self.drag))
            .chain(self.lift.iter())
    }
}

/// The result of a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepOutput {
    /// Mean forces over the step (gravity excluded; the host applies it).
    pub forces: Forces,
    /// A pure torque besides the forces (N·m): the weight-transfer couple (§4.4) and the
    /// airborne righting torque (paper §6).
    pub torque_world: Vec3,
    /// What each wheel's contact takes from the ground, in [`Corner`] order: the tyre's load
    /// along the ground normal plus its friction force, at the contact point (N). A host pushes
    /// the opposite onto a dynamic ground body; zero for a wheel off the ground.
    pub ground_reactions: [ForceAtPoint; 4],
    /// What happened in the step (gear changes, lock-ups, slides, landings...): see
    /// [`crate::events`].
    pub events: Events,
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
/// use gripline::{Car, CarSpec, DriverInput, sandbox::{Plane, Sandbox}};
/// let mut sim = Sandbox::new(CarSpec::default().validate()?, Plane::default());
/// for _ in 0..120 {
///     sim.step(&DriverInput { throttle: 1.0, ..Default::default() }, 1.0 / 60.0);
/// }
/// assert!(sim.telemetry().speed_m_s > 3.0);
/// # Ok::<(), gripline::SpecError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    /// Shared by every car built from the same `Arc` (e.g. a fleet of one model): one copy
    /// in the caches for all of them.
    spec: Arc<ValidCarSpec>,
    state: CarState,
    /// The last step's output, kept so a step writes it in place. While the state is at rest
    /// it is the rest's stored output, or the output of the step that entered the rest, which
    /// differs from it only in the velocities handed off (nothing else sets the rest).
    output: StepOutput,
}

impl Car {
    /// A car at rest in neutral with the engine idling. Give every car of one model the same
    /// `Arc<ValidCarSpec>` (a `ValidCarSpec` converts into a new one) and they share it.
    pub fn new(spec: impl Into<Arc<ValidCarSpec>>) -> Self {
        Self {
            spec: spec.into(),
            state: CarState::default(),
            output: StepOutput::default(),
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
    /// Replaces the spec (e.g. a tuning change or a reloaded car file), keeping the state
    /// (a resting car wakes).
    pub fn set_spec(&mut self, spec: impl Into<Arc<ValidCarSpec>>) {
        self.spec = spec.into();
        self.state.leave_rest();
    }
    /// Whether the car is in its rest state: parked and still for [`REST_AFTER_S`] with nothing
    /// changing, so its step only checks that nothing has (a few tens of nanoseconds) and
    /// returns the same output. It wakes, within the step, when the input, the ground under a
    /// wheel, the body's pose or velocity or gravity changes; a step of `dt = 0` (a paused host)
    /// leaves it resting, a negative or non-finite `dt` wakes it. A host may put the body to sleep
    /// meanwhile and skip sensing while [`stays_at_rest`](Self::stays_at_rest) holds.
    pub fn is_at_rest(&self) -> bool {
        self.state.rest.is_some()
    }
    /// Leaves the rest state: the next step runs in full. For a host that sees the car
    /// disturbed in ways the step cannot (its physics engine woke the body after a touch).
    pub fn wake(&mut self) {
        self.state.leave_rest();
    }
    /// Whether a step with `input` would keep the car at rest, so far as the input goes (the
    /// host still owes it the body's pose and the contacts, or must know they did not change).
    pub fn stays_at_rest(&self, input: &DriverInput) -> bool {
        self.state
            .rest
            .as_ref()
            .is_some_and(|r| input.sanitized().0 == *r.input())
    }
    /// Back to rest: neutral, idle, wheels still.
    pub fn reset(&mut self) {
        self.state = CarState::default();
    }
    /// Sets every wheel spinning as it would roll without slip at `forward_speed_m_s` (m/s), for
    /// a car put into motion by the host (a teleport, a launch at speed): otherwise its wheels
    /// start still, locked against the moving ground.
    pub fn roll_wheels(&mut self, forward_speed_m_s: f32) {
        let v = if forward_speed_m_s.is_finite() {
            forward_speed_m_s
        } else {
            0.0
        };
        for c in Corner::ALL {
            self.state.wheels[c.index()].spin = v / self.spec.wheel_radius(c);
        }
        // Wheels set turning are no longer a car at rest.
        if self.is_at_rest() {
            self.wake();
        }
    }
    /// One step ([`step`]), its output kept in the car and returned by reference: a parked
    /// car at rest then costs only the check that nothing changed, and a driving one no copy of
    /// its output.
    pub fn update(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> &StepOutput {
        let rest = self.state.rest.is_some();
        if rest {
            // The kept output is the rest's, or the step's that entered it, whose handed-off
            // velocities the rest zeroes (`enter_rest`): zeroed, it is the rest's bit for bit.
            // A step that wakes the car writes its whole output anyway.
            self.output.linear_velocity_world = Vec3::ZERO;
            self.output.angular_velocity_world = Vec3::ZERO;
        }
        step_into(
            &self.spec,
            &mut self.state,
            input,
            sensed,
            dt,
            &mut self.output,
            rest,
        );
        &self.output
    }
    /// The last step's output ([`update`](Self::update) or [`step`](Self::step)).
    pub fn output(&self) -> &StepOutput {
        &self.output
    }
    /// One step, its output returned by value (a copy of [`update`](Self::update)'s).
    pub fn step(&mut self, input: &DriverInput, sensed: &Sensed, dt: f32) -> StepOutput {
        *self.update(input, sensed, dt)
    }
}

/// One velocity row of the tyre solve on the chassis: the contact point's velocity along `dir`.
#[derive(Clone, Copy, Default)]
struct Row {
    /// The row's unit direction (world).
    dir: Vec3A,
    /// r × dir: the angular velocity's lever on the row.
    lever: Vec3A,
    /// dir / mass: the linear velocity change per unit impulse.
    dv: Vec3A,
    /// I⁻¹·(r × dir): the angular velocity change per unit impulse.
    dw: Vec3A,
    /// Inverse effective mass along the row (1/kg), a dynamic ground body's included.
    inv_mass_eff: f32,
    /// The row's target velocity, ground motion included: the row drives dir·v + lever·ω to it.
    target: f32,
}

impl Row {
    fn new(dir: Vec3A, r: Vec3A, inv_mass: f32, inv_i: &Mat3A, ground: Vec3A) -> Self {
        let lever = r.cross(dir);
        let dw = *inv_i * lever;
        let inv_mass_eff = inv_mass + lever.dot(dw);
        Self {
            dir,
            lever,
            dv: dir * inv_mass,
            dw,
            inv_mass_eff,
            target: dir.dot(ground),
        }
    }
    /// Velocity along the row relative to its target.
    #[inline]
    fn velocity(&self, v: Vec3A, w: Vec3A) -> f32 {
        self.dir.dot(v) + self.lever.dot(w) - self.target
    }
    #[inline]
    fn apply(&self, j: f32, v: &mut Vec3A, w: &mut Vec3A) {
        *v += self.dv * j;
        *w += self.dw * j;
    }
}

/// A dynamic ground body under a wheel: its slot among the step's bodies (wheels on the same
/// body share one), inverse mass and world inverse inertia, and the contact relative to its
/// centre of mass.
#[derive(Clone, Copy)]
struct DynGround {
    slot: usize,
    inv_m: f32,
    inv_i: Mat3A,
    r: Vec3A,
}

/// A dynamic ground body in the step: what the tyre impulses have done to its velocity so far
/// (the host applies the impulses; the rows see their effect meanwhile).
#[derive(Clone, Copy, Default)]
struct GroundDelta {
    v: Vec3A,
    w: Vec3A,
}

/// A tyre row's coupling to the dynamic ground body under it: the ground gets −dir·λ at the
/// contact, so its point there moves back by (1/m_g + (r_g × dir)·I_g⁻¹·(r_g × dir))·λ along
/// the row. All zero (slot 0) for a wheel on ground the impulses do not move.
#[derive(Clone, Copy, Default)]
struct GroundCoupling {
    slot: usize,
    /// dir / m_g, the lever r_g × dir and I_g⁻¹·(r_g × dir).
    dv: Vec3A,
    lever: Vec3A,
    dw: Vec3A,
}

impl GroundCoupling {
    /// The coupling of `row` (direction `dir`) to `g`; adds the ground's share to the row's
    /// inverse effective mass.
    fn new(row: &mut Row, g: &DynGround) -> Self {
        let dir = row.dir;
        let mut lever = g.r.cross(dir);
        let mut dw = g.inv_i * lever;
        // An inverse inertia that is not positive along this row (not a real body's) is left
        // out: the ground then only translates.
        let along = lever.dot(dw);
        if along.is_nan() || along < 0.0 {
            lever = Vec3A::ZERO;
            dw = Vec3A::ZERO;
        }
        row.inv_mass_eff += g.inv_m + lever.dot(dw);
        Self {
            slot: g.slot,
            dv: dir * g.inv_m,
            lever,
            dw,
        }
    }
    /// The ground's velocity along the row so far this step.
    #[inline]
    fn velocity(&self, dir: Vec3A, g: &[GroundDelta; 4]) -> f32 {
        let d = &g[self.slot];
        dir.dot(d.v) + self.lever.dot(d.w)
    }
    #[inline]
    fn apply(&self, j: f32, g: &mut [GroundDelta; 4]) {
        let d = &mut g[self.slot];
        d.v -= self.dv * j;
        d.w -= self.dw * j;
    }
}

fn finite3(v: Vec3) -> bool {
    v.is_finite()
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
    /// n/(n·up) − up: the ground's push across the suspension per unit push along it (its
    /// normal force per unit of the wheel's vertical load, less the vertical part), and the
    /// rate the ground's distance changes with the hard point's motion beyond its own.
    slope: Vec3A,
    steer: f32,
    /// 1 when the ground is trusted to continue along its plane within the step (this step's
    /// normal matches the last one's: a road, a ramp, a pitched body over flat ground), 0 on a
    /// new feature (one sample of a bump's face is no plane to extrapolate). See [`PLANAR_COS`].
    planar: f32,
    /// The contact point relative to the centre of gravity at the step's start.
    point: Vec3A,
    /// The moving ground's key and angular velocity.
    ground_key: Option<u64>,
    ground_w: Vec3A,
}

impl WheelFrame {
    /// The velocity of the wheel's hard point on a body moving at `v`, turning at `w`.
    #[inline]
    fn hard_point_velocity(&self, v: Vec3A, w: Vec3A) -> Vec3A {
        v + w.cross(self.r_hp)
    }
    /// The contact point's velocity over the ground's there: what the tyre slides or rolls at.
    #[inline]
    fn contact_velocity(&self, v: Vec3A, w: Vec3A) -> Vec3A {
        v + w.cross(self.r_app) - self.ground_v
    }
}

/// The chassis as the substeps see it: pose, axes and mass properties, constant over a step.
struct Body {
    m: f32,
    inv_m: f32,
    inv_i: Mat3A,
    r_mat: Mat3A,
    rot: Quat,
    up: Vec3A,
    fwd: Vec3A,
    right: Vec3A,
    cog: Vec3A,
    g_mag: f32,
}

/// One wheel's rows in the solve.
#[derive(Clone, Copy, Default)]
struct TyreRows {
    /// Touches the ground: the tyre rows act.
    active: bool,
    long: Row,
    lat: Row,
    /// Compliance of each row (velocity per impulse, 1/kg): V over the curve's slope at this
    /// slip, and the slip velocity each row aims at with no impulse (m/s): u + γ·λ = target.
    gamma_long: f32,
    gamma_lat: f32,
    target_long: f32,
    target_lat: f32,
    /// Friction ellipse's half-axes (impulse, N·s).
    limit_long: f32,
    limit_lat: f32,
    /// Accumulated impulses: tyre along and across, brake on the spin.
    long_imp: f32,
    lat_imp: f32,
    brake_imp: f32,
    /// Brake impulse bounds and the spin it holds the wheel at while it can (rad/s).
    brake_lo: f32,
    brake_hi: f32,
    brake_target: f32,
    radius: f32,
    /// ABS sets the brake's target (and may release it).
    abs: bool,
    /// Traction control brakes this driven wheel at its target slip.
    tcs: bool,
    /// The brakes' own capacity (pedal, handbrake, rolling resistance, holds; N·m·s).
    brake_cap: f32,
    /// Combined slip ρ at the substep's start, in peak slips (> 1: past the peak).
    combined_slip: f32,
    /// The lateral slip in peak slips, |tan α|/tan α_peak.
    lat_share: f32,
    /// Reciprocals the solve uses every iteration (set by `prepare`): of the wheel's own spin
    /// mobility, of the longitudinal row's effective compliance with the wheel held and free,
    /// of the lateral row's, and of the ellipse's half-axes.
    inv_wii: f32,
    inv_held: f32,
    inv_free: f32,
    inv_lat: f32,
    inv_lx: f32,
    inv_ly: f32,
}

impl TyreRows {
    /// Precomputes the solve's reciprocals for the wheel's spin mobility `wii`.
    fn prepare(&mut self, wii: f32) {
        let r = self.radius;
        self.inv_wii = 1.0 / wii;
        self.inv_held = 1.0 / (self.long.inv_mass_eff + self.gamma_long);
        self.inv_free = 1.0 / (self.long.inv_mass_eff + wii * r * r + self.gamma_long);
        self.inv_lat = 1.0 / (self.lat.inv_mass_eff + self.gamma_lat);
        self.inv_lx = 1.0 / self.limit_long.max(1e-12);
        self.inv_ly = 1.0 / self.limit_lat.max(1e-12);
    }
    /// Where the impulses (`x` along, `y` across) sit in the friction ellipse:
    /// (x/Lx)² + (y/Ly)², 1 on its edge (after `prepare`).
    #[inline]
    fn ellipse_ratio(&self, x: f32, y: f32) -> f32 {
        let (qx, qy) = (x * self.inv_lx, y * self.inv_ly);
        qx * qx + qy * qy
    }
}

/// The wheels' spin mobility: Δω = W·τ for a torque impulse τ on the wheels. Diagonal 1/I_w,
/// plus, with the clutch locked, the engine's inertia I_e·G² on the drive shares s:
/// M = diag(I_w) + I_e·G²·s·sᵀ, inverted by Sherman–Morrison. An open differential is exactly
/// this: equal torque to both sides, the engine's inertia only in their mean speed.
fn mobility(spec: &ValidCarSpec, plan: &DrivePlan) -> [[f32; 4]; 4] {
    let mut w = [[0.0f32; 4]; 4];
    let mut q = [0.0f32; 4];
    let mut sq = 0.0;
    for c in Corner::ALL {
        let i = c.index();
        let inv = spec.axles[c.axle().index()].inv_wheel_inertia;
        w[i][i] = inv;
        q[i] = spec.drive_share[i] * inv;
        sq += spec.drive_share[i] * q[i];
    }
    if plan.locked && plan.ratio != 0.0 {
        let c = spec.engine.inertia * plan.ratio * plan.ratio;
        let f = c / (1.0 + c * sq);
        for i in 0..4 {
            for j in 0..4 {
                w[i][j] -= f * q[i] * q[j];
            }
        }
    }
    w
}

#[inline]
fn apply_spin(spins: &mut [f32; 4], w: &[[f32; 4]; 4], coupled: bool, i: usize, tau: f32) {
    if coupled {
        for j in 0..4 {
            spins[j] += w[j][i] * tau;
        }
    } else {
        spins[i] += w[i][i] * tau;
    }
}

/// Which wheels' spins are coupled to others in the mobility (an off-diagonal entry in their
/// column): the driven ones through a locked clutch or a held differential.
fn coupled_columns(w: &[[f32; 4]; 4]) -> [bool; 4] {
    let mut out = [false; 4];
    for (i, c) in out.iter_mut().enumerate() {
        *c = (0..4).any(|j| j != i && w[j][i] != 0.0);
    }
    out
}

fn smoothstep(x: f32) -> f32 {
    let t = x.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// One row of the vertical solve. Its velocity is `ca·u[a] + cb·u[b] + dir·v + lever·ω − bias`
/// (u: the wheels' vertical speeds along the body's up axis); an impulse P raises it by
/// `(a_eff)·P`, acting on the wheels as `ca·P`, `cb·P` and on the body as `dir·P` at its point.
/// Soft rows solve `c' + γ·P = target` (a spring and damper integrated implicitly); rigid rows
/// have γ = 0. P stays within `lo..hi`.
#[derive(Clone, Copy, Default)]
struct VRow {
    a: usize,
    b: usize,
    ca: f32,
    cb: f32,
    dir: Vec3A,
    lever: Vec3A,
    /// Body velocity changes per unit impulse (the body's mobility, scaled for rows that see
    /// the sprung mass).
    dv: Vec3A,
    dw: Vec3A,
    /// The body's impulse per unit row impulse, at the wheel's hard point (one-wheel rows).
    push: Vec3A,
    /// Wheel velocity changes per unit impulse.
    du_a: f32,
    du_b: f32,
    bias: f32,
    gamma: f32,
    target: f32,
    lo: f32,
    hi: f32,
    /// Effective inverse mass along the row (1/kg), and 1 / (it + γ).
    inv_mass_eff: f32,
    inv_den: f32,
    /// Accumulated impulse (N·s).
    p: f32,
}

impl VRow {
    #[allow(clippy::too_many_arguments)]
    fn new(
        (a, ca): (usize, f32),
        (b, cb): (usize, f32),
        dir: Vec3A,
        r: Vec3A,
        body: &Body,
        body_scale: f32,
        inv_mu: &[f32; 4],
    ) -> Self {
        let lever = r.cross(dir);
        let dv = dir * (body.inv_m * body_scale);
        let dw = body.inv_i * lever * body_scale;
        let du_a = ca * inv_mu[a];
        let du_b = cb * inv_mu[b];
        Self {
            a,
            b,
            ca,
            cb,
            dir,
            lever,
            dv,
            dw,
            push: dir * body_scale,
            du_a,
            du_b,
            lo: f32::NEG_INFINITY,
            hi: f32::INFINITY,
            ..Default::default()
        }
    }
    /// Effective inverse mass along the row (1/kg).
    fn a_eff(&self) -> f32 {
        self.ca * self.du_a + self.cb * self.du_b + self.dir.dot(self.dv) + self.lever.dot(self.dw)
    }
    /// A soft row: force = `force` − `rate`·(position change along the row) − `damping`·c.
    fn soft(mut self, force: f32, rate: f32, damping: f32, h: f32) -> Self {
        let d = rate * h + damping;
        if d > 0.0 {
            self.gamma = 1.0 / (h * d);
            self.target = force / d;
        } else {
            // Neither spring nor damper: a constant force.
            self.gamma = 0.0;
            self.lo = force * h;
            self.hi = force * h;
        }
        self.finish()
    }
    /// A rigid push-only limit `gap` (m) away: closes it exactly within the substep, or pushes
    /// an overlap out at `push_out` (m/s).
    fn limit(mut self, gap: f32, push_out: f32, h: f32) -> Self {
        self.lo = 0.0;
        self.target = if gap >= 0.0 { -gap / h } else { push_out };
        self.finish()
    }
    fn finish(mut self) -> Self {
        self.inv_mass_eff = self.a_eff();
        let den = self.inv_mass_eff + self.gamma;
        self.inv_den = if den > 0.0 { 1.0 / den } else { 0.0 };
        self
    }
    #[inline]
    fn velocity(&self, u: &[f32; 4], v: Vec3A, w: Vec3A) -> f32 {
        self.ca * u[self.a] + self.cb * u[self.b] + self.dir.dot(v) + self.lever.dot(w) - self.bias
    }
    #[inline]
    fn apply(&self, d: f32, u: &mut [f32; 4], v: &mut Vec3A, w: &mut Vec3A) {
        u[self.a] += self.du_a * d;
        u[self.b] += self.du_b * d;
        *v += self.dv * d;
        *w += self.dw * d;
    }
}

/// What the vertical stage found this substep.
#[derive(Default)]
struct Suspension {
    /// Tyre normal load (N): the tyre's own deflection force.
    load: [f32; 4],
    grounded: [bool; 4],
    count: u8,
    /// Wheels' travel rates after the solve (m/s, positive compressing).
    rate: [f32; 4],
    /// Spring-and-damper and tyre forces (N), for the next substep's warm start.
    spring: [f32; 4],
    tyre: [f32; 4],
    bar: [f32; 2],
}

/// The rubber bump stop's push (N) and rate (N/m) at compression `x`.
fn rubber(a: &crate::model::AxleModel, x: f32) -> (f32, f32) {
    if a.bump_rubber <= 0.0 {
        return (0.0, 0.0);
    }
    let e = x - (a.bump_travel - a.bump_rubber);
    if e <= 0.0 {
        return (0.0, 0.0);
    }
    // The rate rises from 0 at engagement to bump_stop at full bump: F = k_b·e²/(2L).
    let k = a.bump_stop / a.bump_rubber;
    (0.5 * k * e * e, k * e)
}

/// Stage 1: the wheels' vertical motion (paper §4.3, with unsprung masses). Each wheel is a
/// mass on its tyre (a stiff push-only spring on the ground) under the body's spring, damper,
/// anti-roll bar and bump stops. All of them are rows of one implicit solve with the body, so
/// any stiffness and damping is stable at any substep: the tyre's deflection sets the load that
/// sets the grip, and a bump lifts the wheel before it reaches the body. The rows between a
/// wheel and the body see the body as its sprung mass; the tyre's push along the ground normal
/// that is not along the suspension reaches the body through the links (at the hard point).
#[allow(clippy::too_many_arguments)]
fn vertical_stage(
    spec: &ValidCarSpec,
    body: &Body,
    frames: &[WheelFrame; 4],
    wheels: &[WheelState; 4],
    ground_offset: &[f32; 4],
    vp: &mut Vec3A,
    wp: &mut Vec3A,
    imp_hp: &mut [Vec3A; 4],
    h: f32,
) -> Suspension {
    let mut s = Suspension::default();
    let up = body.up;
    let mut inv_mu = [0.0f32; 4];
    for c in Corner::ALL {
        inv_mu[c.index()] = spec.axles[c.axle().index()].inv_unsprung;
    }
    let mut rows = [VRow::default(); 22];
    let mut rim_row = [usize::MAX; 4];
    // Whether a rigid limit (full bump, full droop, a rim) is in this substep's rows.
    let mut has_limits = false;
    let mut n = 0usize;
    let mut u = [0.0f32; 4];
    let mut tyre_row = [usize::MAX; 4];
    let mut spring_row = [0usize; 4];
    for corner in Corner::ALL {
        let i = corner.index();
        let a = &spec.axles[corner.axle().index()];
        let fr = &frames[i];
        let ws = &wheels[i];
        let x = ws.compression;
        let r = fr.r_hp;
        // The wheel moves with the hard point plus its own travel; gravity is already in vp.
        u[i] = up.dot(fr.hard_point_velocity(*vp, *wp)) + ws.compression_rate;
        // Spring (with the rubber bump stop) and damper, compression positive: c = −ẋ.
        let (f_rub, k_rub) = rubber(a, x);
        let damping = if ws.compression_rate > 0.0 {
            a.bump_damping
        } else {
            a.rebound_damping
        };
        let force = a.preload + crate::suspension::spring_force(a.spring, x) + f_rub;
        let mut row = VRow::new((i, -1.0), (i, 0.0), up, r, body, a.sprung_scale, &inv_mu).soft(
            force,
            a.spring + k_rub,
            damping,
            h,
        );
        row.p = ws.spring_force * h;
        spring_row[i] = n;
        rows[n] = row;
        n += 1;
        // Rigid limits: full bump and full droop, when the wheel may reach them this substep.
        let reach = (ws.compression_rate.abs() + 1.0) * h * 2.0;
        if x + reach > a.bump_travel {
            let gap = a.bump_travel - x;
            let base = VRow::new((i, -1.0), (i, 0.0), up, r, body, a.sprung_scale, &inv_mu);
            let push = (a.bump_stop * (-gap) * h * base.a_eff()).min(BUMP_STOP_SPEED);
            rows[n] = base.limit(gap, push, h);
            has_limits = true;
            n += 1;
        }
        if x - reach < -a.droop_travel {
            let gap = x + a.droop_travel;
            let base = VRow::new((i, 1.0), (i, 0.0), -up, r, body, a.sprung_scale, &inv_mu);
            rows[n] = base.limit(gap, BUMP_STOP_SPEED, h);
            has_limits = true;
            n += 1;
        }
        // Tyre: deflection δ = (suspension length + free radius) − distance to the ground.
        if fr.grounded {
            let deflection =
                a.rest_length - x + a.static_deflection - fr.base_length - ground_offset[i];
            // Separation speed: the wheel's own speed less the ground's rise under it, which
            // is the ground plane's (n·v/n·up) only where the ground is a plane (`planar`);
            // on a new feature the cast's distance holds for the step: one sample of a bump's
            // face would predict a rise far past its top (30° at 50 km/h: 0.27 m in a 1/30 s
            // step against an 8 cm bump) and launch the wheel. The push along n that is not
            // along the suspension goes to the body (at the hard point, through the links).
            // In the solve only the planar share of that push couples (the row stays
            // symmetric, so it adds no energy); the rest follows the solved load (below).
            let mut row = VRow::new(
                (i, 1.0),
                (i, 0.0),
                fr.slope * fr.planar,
                r,
                body,
                1.0,
                &inv_mu,
            );
            row.bias = fr.normal.dot(fr.ground_v) / fr.up_dot_n;
            let rim = row;
            let mut row = row.soft(a.tyre_rate * deflection, a.tyre_rate, a.tyre_damping, h);
            row.lo = 0.0;
            row.p = ws.tyre_force.max(0.0) * h;
            tyre_row[i] = n;
            rows[n] = row;
            n += 1;
            // The rim: past TYRE_BOTTOMING × its static deflection the tyre is a rigid,
            // inelastic stop (a hard landing does not store its energy in the tyre).
            // Reached within the substep if the wheel closes on the ground that fast (a
            // landing car's wheel at full droop closes at its fall speed, not its travel's).
            let gap = TYRE_BOTTOMING * a.static_deflection - deflection;
            let closing = (u[i] - row.bias).abs();
            if gap < reach + closing * h * 2.0 {
                rim_row[i] = n;
                rows[n] = rim.limit(gap, BUMP_STOP_SPEED, h);
                has_limits = true;
                n += 1;
            }
        }
    }
    let mut bar_row = [usize::MAX; 2];
    for k in 0..2 {
        let a = &spec.axles[k];
        if a.anti_roll <= 0.0 {
            continue;
        }
        let (i, j) = (2 * k, 2 * k + 1);
        // Pushes wheel i down and j up by k_bar·(x_i − x_j); the body the other way.
        let mut row = VRow::new(
            (i, -1.0),
            (j, 1.0),
            Vec3A::ZERO,
            Vec3A::ZERO,
            body,
            a.sprung_scale,
            &inv_mu,
        );
        row.lever = frames[i].r_hp.cross(up) - frames[j].r_hp.cross(up);
        row.dw = body.inv_i * row.lever * a.sprung_scale;
        let c = wheels[i].compression - wheels[j].compression;
        let mut row = row.soft(a.anti_roll * c, a.anti_roll, 0.0, h);
        row.p = wheels[i].bar_force * h;
        bar_row[k] = n;
        rows[n] = row;
        n += 1;
    }
    // Warm start, then projected Gauss–Seidel.
    for row in rows[..n].iter_mut() {
        row.p = row.p.clamp(row.lo, row.hi);
        if row.p != 0.0 {
            row.apply(row.p, &mut u, vp, wp);
        }
    }
    // Rigid limits in series (the ground under a rim, the body on a bump stop) pass an impact
    // down the chain one row per iteration: a landing gets more of them.
    let cap = if has_limits { 8 } else { 2 } * spec.sim.iterations;
    for _ in 0..cap {
        let mut change = 0.0f32;
        for row in rows[..n].iter_mut() {
            let c = row.velocity(&u, *vp, *wp);
            let new =
                (row.p + (row.target - c - row.gamma * row.p) * row.inv_den).clamp(row.lo, row.hi);
            let d = new - row.p;
            if d != 0.0 {
                row.apply(d, &mut u, vp, wp);
                row.p = new;
                change = change.max((d * row.inv_mass_eff).abs());
            }
        }
        if change < VERTICAL_TOLERANCE {
            break;
        }
    }
    let inv_h = 1.0 / h;
    for row in rows[..n].iter() {
        if row.p == 0.0 {
            continue;
        }
        // The body's share of each row's impulse, at the wheel's hard point (the bar's at both
        // of its wheels: up where it pushes its wheel down).
        if row.cb != 0.0 {
            let f = up * (row.p * spec.axles[row.a / 2].sprung_scale);
            imp_hp[row.a] += f;
            imp_hp[row.b] -= f;
        } else {
            imp_hp[row.a] += row.push * row.p;
        }
    }
    for i in 0..4 {
        s.spring[i] = rows[spring_row[i]].p * inv_h;
        if tyre_row[i] != usize::MAX {
            let p = rows[tyre_row[i]].p;
            s.tyre[i] = p * inv_h;
            let p = p + rows.get(rim_row[i]).map_or(0.0, |r| r.p);
            // The push along the ground normal the solve left out (on a new feature).
            let fr = &frames[i];
            let rest = fr.slope * ((1.0 - fr.planar) * p);
            if rest != Vec3A::ZERO {
                *vp += rest * body.inv_m;
                *wp += body.inv_i * fr.r_hp.cross(rest);
                imp_hp[i] += rest;
            }
            if p > 0.0 {
                s.load[i] = p * inv_h / frames[i].up_dot_n;
                s.grounded[i] = true;
                s.count += 1;
            }
        }
    }
    for k in 0..2 {
        if bar_row[k] != usize::MAX {
            s.bar[k] = rows[bar_row[k]].p * inv_h;
        }
    }
    // The wheels' travel rates the implicit rows were solved for; the travel moves by them
    // (forces on the body later in the substep reach the wheels in the next one).
    for i in 0..4 {
        s.rate[i] = u[i] - up.dot(frames[i].hard_point_velocity(*vp, *wp));
    }
    s
}

/// Aerodynamic lift (negative: downforce) at the axles, along the body's up axis.
fn lift_forces(spec: &ValidCarSpec, body: &Body, v: Vec3A) -> [(Vec3A, Vec3A); 2] {
    let vf = v.dot(body.fwd);
    let total = spec.lift_k * vf * vf;
    let mid = |a: usize| {
        (body.r_mat * Vec3A::from(spec.hardpoints[2 * a])
            + body.r_mat * Vec3A::from(spec.hardpoints[2 * a + 1]))
            * 0.5
    };
    [
        (body.up * (total * spec.lift_front), mid(0)),
        (body.up * (total * (1.0 - spec.lift_front)), mid(1)),
    ]
}

/// Slip ratio and the tangent of the slip angle of a wheel from its contact velocity (m/s,
/// along and across) and its rim speed ω·r; the divisor never drops below `floor`.
#[inline]
fn slips(v_long: f32, v_lat: f32, rim: f32, floor: f32) -> (f32, f32) {
    let inv = 1.0 / v_long.abs().max(floor);
    // Bounded so that nothing downstream overflows (10⁴ is far past any curve's peak).
    (
        ((rim - v_long) * inv).clamp(-1.0e4, 1.0e4),
        (-v_lat * inv).clamp(-1.0e4, 1.0e4),
    )
}

/// Stage 2: a grounded wheel's tyre rows, written into `rows` (which must be
/// `TyreRows::default()`; returning them was a copy of 5 % of the step): slips from its spin and its contact velocity, the combined-slip force
/// they ask for, and the secant compliances that make the solve end on it. Returns the
/// longitudinal peak slip.
#[allow(clippy::too_many_arguments)]
fn tyre_setup(
    spec: &ValidCarSpec,
    body: &Body,
    fr: &WheelFrame,
    corner: Corner,
    load: f32,
    spin: f32,
    v: Vec3A,
    w: Vec3A,
    h: f32,
    rows: &mut TyreRows,
) -> f32 {
    let a = &spec.axles[corner.axle().index()];
    let tyre = &a.tyre;
    let vc = fr.contact_velocity(v, w);
    let v_long = fr.fwd.dot(vc);
    let v_lat = fr.left.dot(vc);
    let rim = spin * a.radius;
    let floor = spec.sim.slip_floor;
    let (kappa, tan_a) = slips(v_long, v_lat, rim, floor);
    let mu_lat = tyre.mu_at(load) * fr.friction;
    let mu_long = mu_lat * tyre.long_ratio;
    // `rows` arrives as `TyreRows::default()`: set what differs, field by field (a struct
    // literal built the rows on the stack and copied them).
    rows.active = true;
    rows.radius = a.radius;
    rows.long = Row::new(fr.fwd, fr.r_app, body.inv_m, &body.inv_i, fr.ground_v);
    rows.lat = Row::new(fr.left, fr.r_app, body.inv_m, &body.inv_i, fr.ground_v);
    rows.limit_long = mu_long * load * h;
    rows.limit_lat = mu_lat * load * h;
    // No grip to speak of (μ·W below a newton on ice at its thinnest): no tyre force.
    let grip = mu_lat * load;
    if grip.is_nan() || grip <= 1.0e-3 {
        return 0.0;
    }
    let curves = tyre.at_load(mu_lat);
    let (kp, ap) = (curves.kappa_peak, curves.tan_alpha_peak);
    let (fx, fy) = curves.force(kappa, tan_a);
    let (_, sy, rho) = normalised_slip(kappa, tan_a, kp, ap);
    rows.combined_slip = rho;
    rows.lat_share = sy.abs();
    // Across, linearised about this slip (Newton): F ≈ F0 + K·(s − s0), K the curve's slope
    // there (finite difference toward larger slip), never below LATERAL_SLOPE_FLOOR. A slip s = −u/V under
    // that force takes an impulse λ = h·F, so the row reads u + γ·λ = u0 + γ·h·F0 with
    // γ = V/(h·K): the force the solve ends on is the curve's at the slip it ends on, to first
    // order, whatever the time step (no C_κ·κ applied explicitly). Below walking pace both rows
    // stiffen into static friction (u → 0, up to the ellipse), so a standing car holds.
    let da = 0.05 * ap * if tan_a < 0.0 { -1.0 } else { 1.0 };
    // Along the tyre the secant (force over slip at this slip) is stiffer than the slope past
    // the peak and needs no floor: the row is dissipative wherever the curve goes.
    let k_long = if kappa.abs() > 1e-6 {
        fx / kappa
    } else {
        mu_long * tyre.longitudinal.secant(rho) / kp
    }
    .max(1e-6)
        * load;
    let k_lat = if tyre.lateral.is_linear() && rho < 0.95 {
        // Below its clamp the linear curve's slope is its stiffness, whatever κ.
        mu_lat / ap
    } else {
        ((curves.lateral_force(kappa, tan_a + da) - fy) / da)
            .max(LATERAL_SLOPE_FLOOR * mu_lat * tyre.lateral.secant(0.0) / ap)
    } * load;
    let big_v = v_long.abs().max(floor);
    let slip_v = ((v_long - rim) * (v_long - rim) + v_lat * v_lat).sqrt();
    let speed = (v_long * v_long + v_lat * v_lat).sqrt().max(slip_v);
    let blend = smoothstep((speed - spec.sim.static_speed) * spec.sim.inv_blend_band);
    let g_long = big_v / (k_long * h);
    let g_lat = big_v / (k_lat * h);
    // u0 = −V·s0 for the slip velocity along the row (v − ω·r along, v across).
    rows.gamma_long = blend * g_long;
    rows.gamma_lat = blend * g_lat;
    // (The secant's line passes through zero force at zero slip: no offset along.)
    rows.target_long = 0.0;
    rows.target_lat = blend * (v_lat + g_lat * fy * load * h);
    kp
}

/// Where a point `p` moving at `v_p` in a ground turning at `omega` is after `h`: the exact
/// rigid motion over the step (a chord of the arc, not its tangent, so a car parked off a
/// turntable's centre does not spiral out).
fn carried(p: Vec3A, v_p: Vec3A, omega: Vec3A, h: f32) -> Vec3A {
    let rate = omega.length();
    let theta = rate * h;
    if theta.is_nan() || theta <= 1.0e-7 {
        return p + v_p * h;
    }
    let axis = omega / rate;
    let along = axis * axis.dot(v_p);
    let across = v_p - along;
    let half = Quat::from_axis_angle(axis.into(), 0.5 * theta);
    let chord = libm::sinf(0.5 * theta) / (0.5 * theta);
    p + along * h + Vec3A::from(half * Vec3::from(across)) * (h * chord)
}

/// Stage 4: the static anchor. Once every grounded tyre stands still on its ground (all on
/// one ground: static, or one moving body), the rows aim to bring the car back to that pose;
/// the pose moves and turns with the ground, and a tyre that slides ANCHOR_RELEASE away from it
/// lets go (the ground accelerating beyond what the tyres hold, or a push).
#[allow(clippy::too_many_arguments)]
fn anchor_stage(
    spec: &ValidCarSpec,
    state: &mut CarState,
    body: &Body,
    frames: &[WheelFrame; 4],
    rows: &mut [TyreRows; 4],
    cog_now: Vec3A,
    v: Vec3A,
    w: Vec3A,
    anchor_rate: f32,
    h: f32,
) {
    let mut any = false;
    let mut all_still = true;
    let mut any_fast = false;
    let mut reference: Option<&WheelFrame> = None;
    let mut one_ground = true;
    for i in 0..4 {
        if !rows[i].active {
            continue;
        }
        any = true;
        let fr = &frames[i];
        let vc = fr.contact_velocity(v, w);
        let speed = (fr.fwd.dot(vc).powi(2) + fr.left.dot(vc).powi(2)).sqrt();
        all_still &= speed < ANCHOR_SPEED;
        any_fast |= speed > spec.sim.static_speed;
        match reference {
            None => reference = Some(fr),
            Some(r) => one_ground &= r.ground_key == fr.ground_key,
        }
    }
    let (Some(reference), true, false) = (reference, one_ground, !any || any_fast) else {
        state.anchor = None;
        return;
    };
    let mut a = match state.anchor {
        Some(a) if a.ground == reference.ground_key => a,
        Some(_) => {
            state.anchor = None;
            return;
        }
        None if all_still => {
            let mut a = Anchor {
                position_world: cog_now.into(),
                rotation: body.rot,
                ground: reference.ground_key,
            };
            carry_anchor(&mut a, body, reference, h);
            state.anchor = Some(a);
            return;
        }
        None => return,
    };
    let inv_h = 1.0 / h;
    let mut targets = [(0.0f32, 0.0f32); 4];
    for i in 0..4 {
        if !rows[i].active {
            continue;
        }
        let fr = &frames[i];
        // How far this tyre's point has slid along the ground since the anchor: the centre's
        // drift plus the yaw about the ground normal. Pitch and roll (the body rocking on its
        // springs) are left out: they do not slide a tyre, and counting them would make the
        // front and rear tyres pull against each other.
        let n = fr.normal;
        let dq = body.rot * a.rotation.inverse();
        let yaw = 2.0 * libm::atan2f(Vec3A::new(dq.x, dq.y, dq.z).dot(n), dq.w);
        let e = (cog_now - Vec3A::from(a.position_world)) + n.cross(fr.r_app) * yaw;
        if e.length() > ANCHOR_RELEASE {
            state.anchor = None;
            return;
        }
        targets[i] = (
            -anchor_rate * inv_h * fr.fwd.dot(e),
            -anchor_rate * inv_h * fr.left.dot(e),
        );
    }
    for i in 0..4 {
        rows[i].long.target += targets[i].0;
        rows[i].lat.target += targets[i].1;
    }
    // Then carried with the ground to the substep's end, where the next substep compares.
    carry_anchor(&mut a, body, reference, h);
    state.anchor = Some(a);
}

/// Moves an anchor with the ground under `reference` over `h`: the ground's velocity at the
/// anchor is the contact's plus the ground's turn about the contact.
fn carry_anchor(a: &mut Anchor, body: &Body, reference: &WheelFrame, h: f32) {
    if reference.ground_key.is_none() && reference.ground_v == Vec3A::ZERO {
        return;
    }
    let p = Vec3A::from(a.position_world);
    let v_a = reference.ground_v + reference.ground_w.cross(p - (body.cog + reference.point));
    a.position_world = carried(p, v_a, reference.ground_w, h).into();
    let turn = reference.ground_w * h;
    if turn.length_squared() > 0.0 {
        a.rotation = (Quat::from_scaled_axis(turn.into()) * a.rotation).normalize();
    }
}

/// A differential that can lock (limited-slip or locked): the spin difference it resists,
/// J·ω (J = e_L − e_R for an axle, the front mean less the rear mean for the centre), and the
/// most it passes per substep (N·m·s).
#[derive(Clone, Copy, Default)]
struct DiffLock {
    active: bool,
    j: [f32; 4],
    cap: f32,
    /// It holds its two sides together this substep.
    locked: bool,
}

impl DiffLock {
    fn speed(&self, spins: &[f32; 4]) -> f32 {
        (0..4).map(|i| self.j[i] * spins[i]).sum()
    }
}

/// The differentials that can lock, in the order front axle, rear axle, centre, with their
/// capacity this substep and whether they hold (from the last substep's state).
fn diff_locks(
    spec: &ValidCarSpec,
    state: &DrivetrainState,
    plan: &DrivePlan,
    h: f32,
) -> [DiffLock; 3] {
    let mut out = [DiffLock::default(); 3];
    let driven = |a: usize| spec.drive_share[2 * a] > 0.0;
    let t = &plan.wheel_torque;
    let dir = plan.ratio.signum();
    let js = [
        [1.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, -1.0],
        [0.5, 0.5, -0.5, -0.5],
    ];
    let inputs = [t[0] + t[1], t[2] + t[3], t[0] + t[1] + t[2] + t[3]];
    let present = [driven(0), driven(1), driven(0) && driven(1)];
    for k in 0..3 {
        let d = &spec.diffs[k];
        if !present[k] || d.kind == DifferentialKind::Open {
            continue;
        }
        let (cap, locked) = match d.kind {
            DifferentialKind::Locked => (f32::INFINITY, true),
            _ => {
                let lock = if inputs[k] * dir >= 0.0 {
                    d.power_lock
                } else {
                    d.coast_lock
                };
                (
                    (d.preload + lock * inputs[k].abs()) * h,
                    state.diff_locked[k],
                )
            }
        };
        out[k] = DiffLock {
            active: true,
            j: js[k],
            cap,
            locked,
        };
    }
    out
}

/// The impulse (N·m·s, along J) that brings a differential's sides to one speed.
fn lock_impulse(w: &[[f32; 4]; 4], j: &[f32; 4], speed: f32) -> f32 {
    let mut k = 0.0;
    for a in 0..4 {
        for b in 0..4 {
            k += j[a] * w[a][b] * j[b];
        }
    }
    if k <= 1e-12 {
        0.0
    } else {
        -speed / k
    }
}

/// Holds a locked differential's two sides together in the spin mobility: W ← W − (W·J)(W·J)ᵀ/(Jᵀ·W·J),
/// the mobility of the wheels with J·ω held constant.
fn lock_mobility(w: &mut [[f32; 4]; 4], j: &[f32; 4]) {
    let mut wj = [0.0f32; 4];
    for a in 0..4 {
        wj[a] = (0..4).map(|b| w[a][b] * j[b]).sum();
    }
    let k: f32 = (0..4).map(|a| j[a] * wj[a]).sum();
    if k <= 1e-12 {
        return;
    }
    for a in 0..4 {
        for b in 0..4 {
            w[a][b] -= wj[a] * wj[b] / k;
        }
    }
}

/// The longitudinal row of one wheel solved together with its brake, exactly, given the rest:
/// the tyre's soft row u + γ·λ = target (u the contact patch's slip velocity) and the brake as
/// Coulomb friction on the spin toward its target. Returns the new (tyre, brake) impulses.
#[inline]
fn solve_long_and_brake(t: &TyreRows, spin: f32, wii: f32, v_row: f32) -> (f32, f32) {
    let r = t.radius;
    // The spin and the contact velocity without this wheel's own tyre and brake impulses.
    let a = spin + wii * (r * t.long_imp + t.brake_imp);
    if !t.active {
        let y = ((a - t.brake_target) * t.inv_wii).clamp(t.brake_lo, t.brake_hi);
        return (0.0, y);
    }
    let vc0 = v_row - t.long.inv_mass_eff * t.long_imp - t.target_long;
    // The brake holds the wheel at its target...
    let x = (r * t.brake_target - vc0) * t.inv_held;
    let y = (a - t.brake_target) * t.inv_wii - r * x;
    if y >= t.brake_lo && y <= t.brake_hi {
        return (x, y);
    }
    // ...or slips at its capacity and the wheel turns.
    let y = y.clamp(t.brake_lo, t.brake_hi);
    let x = (r * a - vc0 - wii * r * y) * t.inv_free;
    (x, y)
}

/// Stage 5: the projected Gauss–Seidel solve of the tyres and brakes over the chassis velocity
/// and the wheel spins (whose mobility carries the engine and the locked differentials).
/// Returns the iterations used.
#[allow(clippy::too_many_arguments)]
fn solve_stage<const GROUND: bool>(
    spec: &ValidCarSpec,
    rows: &mut [TyreRows; 4],
    clutch: &mut Option<ClutchRow>,
    wm: &[[f32; 4]; 4],
    spins: &mut [f32; 4],
    vp: &mut Vec3A,
    wp: &mut Vec3A,
    (couplings, g): (&[[GroundCoupling; 2]; 4], &mut [GroundDelta; 4]),
) -> u32 {
    let coupled = coupled_columns(wm);
    let mut iterations = 0;
    for _ in 0..spec.sim.iterations {
        iterations += 1;
        let mut change = 0.0f32;
        let mut rim = 0.0f32;
        // The slipping clutch first, the wheels' rows after it: where the solve stops at its
        // cap unconverged, the tyres and brakes, which set the slip, have the last word. (Solved
        // last, the clutch row's unconverged impulse read as held as the launch clutch locked:
        // it locked and slipped in alternate steps, the drive force falling to half.)
        if let Some(c) = clutch.as_mut() {
            // ω_e − Σ jᵢ·ωᵢ → 0 within ±capacity.
            let vel = c.engine - (0..4).map(|i| c.j[i] * spins[i]).sum::<f32>();
            let new = (c.imp + vel * c.inv_k).clamp(-c.cap, c.cap);
            let dp = new - c.imp;
            c.engine -= c.inv_inertia * dp;
            for i in 0..4 {
                if c.j[i] != 0.0 {
                    apply_spin(spins, wm, coupled[i], i, c.j[i] * c.eff * dp);
                }
            }
            c.imp = new;
            // The row's speed change (rad/s), as the rim speed of a 0.1 m lever.
            rim = rim.max((dp / c.inv_k).abs() * 0.1);
        }
        for i in 0..4 {
            let r = &mut rows[i];
            let wii = wm[i][i];
            // Tyre along + brake.
            let v_row = if !r.active {
                0.0
            } else if GROUND {
                r.long.velocity(*vp, *wp) - couplings[i][0].velocity(r.long.dir, g)
            } else {
                r.long.velocity(*vp, *wp)
            };
            let (x, y) = solve_long_and_brake(r, spins[i], wii, v_row);
            let (dx, dy) = (x - r.long_imp, y - r.brake_imp);
            if r.active {
                r.long.apply(dx, vp, wp);
                if GROUND {
                    couplings[i][0].apply(dx, g);
                }
            }
            apply_spin(spins, wm, coupled[i], i, -r.radius * dx - dy);
            r.long_imp = x;
            r.brake_imp = y;
            change = change.max((dx * r.long.inv_mass_eff).abs());
            // The rim's speed change, measured against its own (looser) tolerance.
            rim = rim.max((wii * r.radius * (r.radius * dx + dy)).abs());
            if !r.active {
                continue;
            }
            // Tyre across.
            let vel = if GROUND {
                r.lat.velocity(*vp, *wp) - couplings[i][1].velocity(r.lat.dir, g)
            } else {
                r.lat.velocity(*vp, *wp)
            };
            let new = r.lat_imp - (vel + r.gamma_lat * r.lat_imp - r.target_lat) * r.inv_lat;
            let d = new - r.lat_imp;
            r.lat.apply(d, vp, wp);
            if GROUND {
                couplings[i][1].apply(d, g);
            }
            r.lat_imp = new;
            change = change.max((d * r.lat.inv_mass_eff).abs());
            // Friction ellipse: (λx/Lx)² + (λy/Ly)² ≤ 1.
            let q = r.ellipse_ratio(r.long_imp, r.lat_imp);
            if q > 1.0 {
                let s = 1.0 / q.sqrt();
                let (nx, ny) = (r.long_imp * s, r.lat_imp * s);
                let (ddx, ddy) = (nx - r.long_imp, ny - r.lat_imp);
                r.long.apply(ddx, vp, wp);
                r.lat.apply(ddy, vp, wp);
                if GROUND {
                    couplings[i][0].apply(ddx, g);
                    couplings[i][1].apply(ddy, g);
                }
                apply_spin(spins, wm, coupled[i], i, -r.radius * ddx);
                change = change
                    .max((ddx * r.long.inv_mass_eff).abs())
                    .max((ddy * r.lat.inv_mass_eff).abs());
                rim = rim.max((wii * r.radius * r.radius * ddx).abs());
                r.long_imp = nx;
                r.lat_imp = ny;
                // The brake, for the tyre impulse that is left.
                let a = spins[i] + wii * r.brake_imp;
                let y = ((a - r.brake_target) * r.inv_wii).clamp(r.brake_lo, r.brake_hi);
                apply_spin(spins, wm, coupled[i], i, -(y - r.brake_imp));
                r.brake_imp = y;
            }
        }
        if change < SOLVER_TOLERANCE && rim < RIM_TOLERANCE {
            break;
        }
    }
    iterations
}

/// The slipping clutch between the engine's shaft and the driven wheels: the engine's speed,
/// the wheels' coefficients jᵢ = G·sᵢ, the clutch impulse within ±capacity.
struct ClutchRow {
    engine: f32,
    inv_inertia: f32,
    j: [f32; 4],
    eff: f32,
    inv_k: f32,
    cap: f32,
    imp: f32,
}

impl ClutchRow {
    fn new(
        spec: &ValidCarSpec,
        plan: &DrivePlan,
        wm: &[[f32; 4]; 4],
        engine: f32,
        cap: f32,
    ) -> Self {
        let mut j = [0.0f32; 4];
        for i in 0..4 {
            j[i] = plan.ratio * spec.drive_share[i];
        }
        let eff = 1.0 - spec.gearbox.loss;
        let mut k = spec.engine.inv_inertia;
        for a in 0..4 {
            for b in 0..4 {
                k += eff * j[a] * wm[a][b] * j[b];
            }
        }
        Self {
            engine,
            inv_inertia: spec.engine.inv_inertia,
            j,
            eff,
            inv_k: 1.0 / k,
            cap,
            imp: 0.0,
        }
    }
}

/// Stage 7: the weight-transfer couple (eqs. 4.1.8–4.1.9) from this substep's tyre forces:
/// the moment the forces would have at the ground, as vertical forces at the hard points.
#[allow(clippy::too_many_arguments)]
fn transfer_stage(
    spec: &ValidCarSpec,
    body: &Body,
    frames: &[WheelFrame; 4],
    tyre_force: Vec3A,
    wp: &mut Vec3A,
    imp_torque: &mut Vec3A,
    h: f32,
) -> (f32, [f32; 2]) {
    let m = body.m;
    let a_fwd = tyre_force.dot(body.fwd) / m;
    let a_right = tyre_force.dot(body.right) / m;
    let wl = spec.b + spec.c;
    let dl = longitudinal_transfer(spec.cg_height, wl, m, a_fwd, spec.max_long_transfer);
    let scale = body.g_mag * (1.0 / crate::model::STANDARD_GRAVITY);
    let front_axle = (2.0 * spec.axles[0].static_load * scale - dl).max(0.0);
    let rear_axle = (2.0 * spec.axles[1].static_load * scale + dl).max(0.0);
    let axle_loads = [front_axle, rear_axle];
    let [df, dr] = [0, 1].map(|k| {
        let a = &spec.axles[k];
        lateral_transfer(
            a_right,
            body.g_mag,
            axle_loads[k],
            spec.cg_height,
            a.track,
            a.max_lat_transfer,
        )
    });
    // Extra load per wheel; the body is pushed down where the load grows. Those forces sum to
    // zero: the couple is internal to the car, so it acts as the pure torque it is (never as
    // forces a dynamic ground body would take the reaction of), whichever wheels are down.
    let extra = [-dl * 0.5 + df, -dl * 0.5 - df, dl * 0.5 + dr, dl * 0.5 - dr];
    let mut tau = Vec3A::ZERO;
    for i in 0..4 {
        tau += frames[i].r_hp.cross(-body.up * extra[i]);
    }
    *wp += body.inv_i * tau * h;
    *imp_torque += tau * h;
    (dl, [df, dr])
}

/// Stability control: the extra brake torque per wheel (N·m) against a yaw-rate error.
fn esc_torques(
    spec: &ValidCarSpec,
    body: &Body,
    frames: &[WheelFrame; 4],
    input: &DriverInput,
    v: Vec3A,
    w: Vec3A,
) -> [f32; 4] {
    let mut out = [0.0; 4];
    let vf = v.dot(body.fwd);
    if !(spec.assists.esc && input.assists.esc) || vf < ASSIST_MIN_SPEED * 2.5 {
        return out;
    }
    let l = spec.b + spec.c;
    let delta = 0.5 * (frames[0].steer + frames[1].steer);
    let ratio = vf / ESC_CHARACTERISTIC_SPEED;
    let mu = spec.axles[0].tyre.mu.min(spec.axles[1].tyre.mu);
    let cap = 0.85 * mu * body.g_mag / vf;
    let r_ref = (vf * delta / (l * (1.0 + ratio * ratio))).clamp(-cap, cap);
    let r = w.dot(body.up);
    let err = r - r_ref;
    if err.abs() < ESC_DEAD_BAND + 0.1 * r_ref.abs() {
        return out;
    }
    let over = err.signum() == r.signum() && r.abs() > r_ref.abs();
    // Turning left (r > 0): the outer wheels are the right ones.
    let left_turn = if over { r > 0.0 } else { r_ref > 0.0 };
    let corner = match (over, left_turn) {
        (true, true) => Corner::FrontRight,
        (true, false) => Corner::FrontLeft,
        (false, true) => Corner::RearLeft,
        (false, false) => Corner::RearRight,
    };
    let i = corner.index();
    let full = spec.brake_torque[i].max(spec.brake_torque[i ^ 2]);
    out[i] = full * ((err.abs() - ESC_DEAD_BAND) / ESC_FULL_ERROR).clamp(0.0, 1.0);
    out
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
    let inner = atan(l / (radius - half).max(1e-3)).min(a.max_steer * INNER_STEER_LIMIT);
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
    step_into(spec, state, input, sensed, dt, &mut out, false);
    out
}

/// [`step`] writing its output into `out` (a host's kept output: no 1 kB copy per step). With
/// `out_is_rest` (`out` holds this resting car's stored output already) a car that stays at
/// rest writes nothing at all.
fn step_into(
    spec: &ValidCarSpec,
    state: &mut CarState,
    input: &DriverInput,
    sensed: &Sensed,
    dt: f32,
    out: &mut StepOutput,
    out_is_rest: bool,
) {
    let (input, bad_input) = input.sanitized();
    // At rest, nothing to do while nothing changes (checked first: this is the whole cost of a
    // parked car's step).
    if let Some(rest) = &state.rest {
        // A paused host (dt = 0) leaves a resting car resting: nothing happens in no time.
        let runs = dt == 0.0 || (dt > 0.0 && dt.is_finite());
        if runs && still_at_rest(rest, &input, sensed) {
            if !out_is_rest {
                *out = rest.output;
            }
            return;
        }
        state.leave_rest();
    }
    *out = StepOutput::default();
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
        return;
    }
    out.linear_velocity_world = ch.linear_velocity_world;
    out.angular_velocity_world = ch.angular_velocity_world;
    if !(dt > 0.0 && dt.is_finite()) {
        out.telemetry.faults.dt = dt != 0.0;
        return;
    }
    let gravity = if finite3(sensed.gravity_world) {
        Vec3A::from(sensed.gravity_world)
    } else {
        out.telemetry.faults.gravity = true;
        Vec3A::ZERO
    };
    if !state_is_finite(state) {
        *state = CarState::default();
    }
    let engine_before = state.drivetrain.engine_speed;

    let rot = ch.rotation.normalize();
    // The rotation as a matrix: its columns are the body axes in the world (x right, y up, z
    // back), and rotating a vector by it is cheaper than by the quaternion.
    let r_mat = Mat3A::from_quat(rot);
    let body = Body {
        m: spec.mass,
        inv_m: spec.inv_mass,
        inv_i: r_mat * Mat3A::from_diagonal(spec.inv_inertia) * r_mat.transpose(),
        r_mat,
        rot,
        up: r_mat * Vec3A::from(UP),
        fwd: r_mat * Vec3A::from(FORWARD),
        right: r_mat * Vec3A::from(RIGHT),
        cog: Vec3A::from(ch.position_world),
        g_mag: gravity.length(),
    };
    let (mut frames, dyn_grounds, n_ground) =
        wheel_frames(spec, &body, &input, sensed, &mut out.telemetry.faults);
    for (fr, ws) in frames.iter_mut().zip(state.wheels.iter_mut()) {
        let last = Vec3A::from(ws.ground_normal);
        fr.planar = if fr.grounded && fr.normal.dot(last) > PLANAR_COS {
            1.0
        } else {
            0.0
        };
        ws.ground_normal = if fr.grounded {
            fr.normal.into()
        } else {
            Vec3::ZERO
        };
    }

    let mut ground_delta = [GroundDelta::default(); 4];
    // Pushed from outside since the last step (a collision, a host force): the anchor lets go,
    // so the car stays where the push leaves it instead of springing back.
    if let Some((lin, ang)) = state.handed_off {
        let dv = ch.linear_velocity_world - lin;
        let dw = ch.angular_velocity_world - ang;
        if dv.length().max(dw.length()) > PUSH_ACCELERATION * dt {
            state.anchor = None;
        }
    }

    let n_sub = ((dt / spec.sim.max_substep).ceil() as u32).clamp(1, 64);
    let h = dt / n_sub as f32;
    let inv_h = n_sub as f32 / dt;
    let mut v = Vec3A::from(ch.linear_velocity_world);
    let mut w = Vec3A::from(ch.angular_velocity_world);
    let mut imp_hp = [Vec3A::ZERO; 4];
    let mut imp_tyre = [Vec3A::ZERO; 4];
    let mut imp_contact = [Vec3A::ZERO; 4];
    let mut imp_drag = Vec3A::ZERO;
    let mut imp_lift = [Vec3A::ZERO; 2];
    let mut lift_points = [Vec3A::ZERO; 2];
    let mut imp_torque = Vec3A::ZERO;
    // How far each wheel's ground has moved along its cast within the step (m).
    let mut ground_offset = [0.0f32; 4];
    let mut wheel_tel = [WheelTelemetry::default(); 4];
    // For the event stream: how fast each grounded wheel closed on its ground at the step's
    // start, and each suspension's rate then (a bump stop stops it within the step).
    let mut readings = [WheelReading::default(); 4];
    for i in 0..4 {
        let fr = &frames[i];
        readings[i].compression_rate = state.wheels[i].compression_rate;
        if fr.grounded {
            let v_hp = fr.hard_point_velocity(
                Vec3A::from(ch.linear_velocity_world),
                Vec3A::from(ch.angular_velocity_world),
            );
            readings[i].approach_speed = -(v_hp - fr.ground_v).dot(fr.normal);
        }
    }
    let mut grounded_count = 0u8;
    let mut accel_body = Vec3A::ZERO;
    let mut transfer = (0.0, [0.0; 2]);
    let mut engine_torque = 0.0;
    let mut lift_total = 0.0;
    let mut cog_offset = Vec3A::ZERO;
    let mut max_iterations = 0u32;
    let mut abs_hits = [false; 4];
    let mut esc_hits = [false; 4];
    let mut tcs_hit = false;
    // Static-friction anchors pull a standing tyre back to where it stopped with this time constant.
    let anchor_rate = 1.0 - exp(-h / ANCHOR_TIME);

    for _ in 0..n_sub {
        // 1. Aero, then the wheels' vertical motion: tyres, springs, dampers, bars, bump stops.
        let drag = -spec.drag_k * v * v.length();
        imp_drag += drag * h;
        let mut ext_force = drag;
        let mut ext_torque = Vec3A::ZERO;
        lift_total = 0.0;
        if spec.lift_k != 0.0 {
            for (k, (f, r)) in lift_forces(spec, &body, v).iter().enumerate() {
                ext_force += *f;
                ext_torque += r.cross(*f);
                imp_lift[k] += *f * h;
                lift_points[k] = *r;
                lift_total += f.dot(body.up);
            }
        }
        // Predicted motion without the wheels.
        let mut vp = v + (gravity + ext_force * body.inv_m) * h;
        let mut wp = w + body.inv_i * ext_torque * h;
        let susp = vertical_stage(
            spec,
            &body,
            &frames,
            &state.wheels,
            &ground_offset,
            &mut vp,
            &mut wp,
            &mut imp_hp,
            h,
        );
        for i in 0..4 {
            if susp.load[i] > 0.0 {
                imp_contact[i] += frames[i].normal * (susp.load[i] * h);
            }
        }
        if susp.count == 0 && spec.airborne_drop > 0.0 {
            // Paper §6: gravity acting at a lowered centre of mass rights the car in the air.
            let tau = (-body.up * spec.airborne_drop).cross(gravity * body.m);
            wp += body.inv_i * tau * h;
            imp_torque += tau * h;
        }
        grounded_count = susp.count;

        // 2. Tyre kinematics, and the assists that read them.
        let mut spins = [0.0f32; 4];
        for i in 0..4 {
            spins[i] = state.wheels[i].spin;
        }
        let mut rows = [TyreRows::default(); 4];
        let mut couplings = [[GroundCoupling::default(); 2]; 4];
        let mut peaks = [0.1f32; 4];
        for corner in Corner::ALL {
            let i = corner.index();
            let a = &spec.axles[corner.axle().index()];
            rows[i].radius = a.radius;
            if susp.grounded[i] {
                peaks[i] = tyre_setup(
                    spec,
                    &body,
                    &frames[i],
                    corner,
                    susp.load[i],
                    spins[i],
                    v,
                    w,
                    h,
                    &mut rows[i],
                );
                if let Some(g) = &dyn_grounds[i] {
                    couplings[i] = [
                        GroundCoupling::new(&mut rows[i].long, g),
                        GroundCoupling::new(&mut rows[i].lat, g),
                    ];
                }
            } else {
                wheel_tel[i].slip_ratio = 0.0;
                wheel_tel[i].slip_angle_rad = 0.0;
            }
        }
        let v_forward = v.dot(body.fwd);
        let throttle = traction_control(spec, state, &input, h);
        let esc = esc_torques(spec, &body, &frames, &input, v, w);

        // 3. Drivetrain.
        let mut road_spins = [0.0f32; 4];
        for corner in Corner::ALL {
            let i = corner.index();
            let fr = &frames[i];
            let vc = if rows[i].active {
                fr.fwd.dot(fr.contact_velocity(v, w))
            } else {
                spins[i] * rows[i].radius
            };
            road_spins[i] = vc * spec.axles[corner.axle().index()].inv_radius;
        }
        let plan = state
            .drivetrain
            .plan(spec, &input, throttle, &spins, &road_spins, v_forward, h);
        engine_torque = plan.engine_torque;
        let mut wm = mobility(spec, &plan);
        let mut locks = diff_locks(spec, &state.drivetrain, &plan, h);
        for i in 0..4 {
            apply_spin(&mut spins, &wm, true, i, plan.wheel_torque[i] * h);
        }
        for l in locks.iter_mut().filter(|l| l.active && l.locked) {
            // A held differential first brings its sides to one speed (an inelastic lock, within
            // its capacity), then holds them there.
            let p = lock_impulse(&wm, &l.j, l.speed(&spins));
            if p.abs() > l.cap {
                l.locked = false;
                continue;
            }
            for i in 0..4 {
                apply_spin(&mut spins, &wm, true, i, l.j[i] * p);
            }
            lock_mobility(&mut wm, &l.j);
        }
        // A slipping limited-slip differential drags its faster side back with its capacity.
        let mut lock_speed = [0.0f32; 3];
        for (k, l) in locks.iter().enumerate() {
            lock_speed[k] = l.speed(&spins);
            if l.active && !l.locked && lock_speed[k] != 0.0 {
                let p = -lock_speed[k].signum() * l.cap;
                for i in 0..4 {
                    apply_spin(&mut spins, &wm, true, i, l.j[i] * p);
                }
            }
        }
        brakes(
            spec, &input, &plan, &esc, &susp, &mut rows, &peaks, &frames, v, w, h,
        );

        // 4. Static anchor, unless the engine drives a wheel harder than its brake holds it, or
        // the driver presses the throttle in gear with no brake on (traction control then
        // watches the wheel): then the car is driven away, not parked. (Without the second, a
        // car at rest under part throttle stayed anchored while its clutch, still near idle,
        // passed less than rolling resistance; its wheels crept, traction control read that as
        // wheelspin and cut the throttle, and it never moved off.)
        let driven_away = (0..4).any(|i| {
            rows[i].active && (plan.wheel_torque[i].abs() * h > rows[i].brake_cap || rows[i].tcs)
        });
        if driven_away {
            state.anchor = None;
        } else {
            let cog_now = body.cog + cog_offset;
            anchor_stage(
                spec,
                state,
                &body,
                &frames,
                &mut rows,
                cog_now,
                v,
                w,
                anchor_rate,
                h,
            );
        }

        for (i, r) in rows.iter_mut().enumerate() {
            r.prepare(wm[i][i]);
        }
        // Warm start: the last substep's tyre forces, each clamped to this substep's half-axis
        // (a box around the ellipse: the solve's first pass projects onto the ellipse itself).
        for i in 0..4 {
            let r = &mut rows[i];
            if !r.active {
                continue;
            }
            let ws = &state.wheels[i];
            let x = (ws.solver_long_n * h).clamp(-r.limit_long, r.limit_long);
            let y = (ws.solver_lat_n * h).clamp(-r.limit_lat, r.limit_lat);
            if x.is_finite() && y.is_finite() {
                r.long.apply(x, &mut vp, &mut wp);
                r.lat.apply(y, &mut vp, &mut wp);
                if n_ground > 0 {
                    couplings[i][0].apply(x, &mut ground_delta);
                    couplings[i][1].apply(y, &mut ground_delta);
                }
                apply_spin(&mut spins, &wm, true, i, -r.radius * x);
                r.long_imp = x;
                r.lat_imp = y;
            }
        }

        // 5. Solve.
        let mut clutch = state
            .drivetrain
            .clutch_row(spec, &plan, h)
            .map(|(engine, cap)| ClutchRow::new(spec, &plan, &wm, engine, cap));
        // Compiled with and without the coupling to dynamic ground: static ground pays nothing
        // (a function pointer to either ran slower in criterion: 1.52 against 1.36 µs cruising).
        macro_rules! solve {
            ($ground:literal) => {
                solve_stage::<$ground>(
                    spec,
                    &mut rows,
                    &mut clutch,
                    &wm,
                    &mut spins,
                    &mut vp,
                    &mut wp,
                    (&couplings, &mut ground_delta),
                )
            };
        }
        let iterations = if n_ground > 0 {
            solve!(true)
        } else {
            solve!(false)
        };
        // The ground bodies move as the tyre impulses pushed them (the host applies the
        // impulses after the step; the next substep's rows start from the moved ground).
        if n_ground > 0 {
            for (fr, g) in frames.iter_mut().zip(dyn_grounds.iter()) {
                if let Some(g) = g {
                    let d = &ground_delta[g.slot];
                    fr.ground_v += d.v + d.w.cross(g.r);
                    fr.ground_w += d.w;
                }
            }
            ground_delta = [GroundDelta::default(); 4];
        }
        // Differentials: a held one lets go when its sides ask more than it passes; a slipping
        // one grips again when their speeds meet.
        for (k, l) in locks.iter_mut().enumerate() {
            if !l.active || spec.diffs[k].kind == DifferentialKind::Locked {
                continue;
            }
            if l.locked {
                let mut jt = 0.0;
                let mut jj = 0.0;
                for i in 0..4 {
                    jt += l.j[i] * (-rows[i].radius * rows[i].long_imp - rows[i].brake_imp);
                    jj += l.j[i] * l.j[i];
                }
                l.locked = (jt / jj).abs() <= l.cap;
            } else {
                let now = l.speed(&spins);
                l.locked = now * lock_speed[k] <= 0.0 || now.abs() < 0.05;
            }
            state.drivetrain.diff_locked[k] = l.locked;
        }
        max_iterations = max_iterations.max(iterations);

        // 6. Spins and engine.
        let mut tyre_force = Vec3A::ZERO;
        let mut tcs_share = 0.0f32;
        for corner in Corner::ALL {
            let i = corner.index();
            let r = &rows[i];
            let ws = &mut state.wheels[i];
            ws.spin = if spins[i].is_finite() { spins[i] } else { 0.0 };
            let t = &mut wheel_tel[i];
            if !r.active {
                ws.solver_long_n = 0.0;
                ws.solver_lat_n = 0.0;
                t.longitudinal_force_n = 0.0;
                t.lateral_force_n = 0.0;
                t.sliding = false;
                t.grip_used = 0.0;
                t.slide_speed_m_s = 0.0;
                t.slip_power_w = 0.0;
                readings[i].combined_slip = 0.0;
                t.locked = false;
                continue;
            }
            let fr = &frames[i];
            let j = fr.fwd * r.long_imp + fr.left * r.lat_imp;
            ws.solver_long_n = r.long_imp * inv_h;
            ws.solver_lat_n = r.lat_imp * inv_h;
            imp_tyre[i] += j;
            imp_contact[i] += j;
            tyre_force += j * inv_h;
            t.longitudinal_force_n = r.long_imp * inv_h;
            t.lateral_force_n = r.lat_imp * inv_h;
            t.grip_used = r.ellipse_ratio(r.long_imp, r.lat_imp).sqrt().min(1.0);
            t.sliding = r.combined_slip > 1.0;
            let vc = fr.contact_velocity(vp, wp);
            let v_long = fr.fwd.dot(vc);
            t.locked = ws.spin.abs() < 0.05 && v_long.abs() > 0.5;
            let (slip_long, slip_lat) = (v_long - ws.spin * r.radius, fr.left.dot(vc));
            t.slide_speed_m_s = (slip_long * slip_long + slip_lat * slip_lat).sqrt();
            t.slip_power_w =
                (t.longitudinal_force_n * slip_long + t.lateral_force_n * slip_lat).abs();
            readings[i].combined_slip = r.combined_slip;
            readings[i].ground_speed = v_long;
            // The slips the forces belong to: at the end of the substep.
            let (kappa, tan_a) = slips(
                v_long,
                fr.left.dot(vc),
                ws.spin * r.radius,
                spec.sim.slip_floor,
            );
            t.slip_ratio = kappa;
            t.slip_angle_rad = atan(tan_a);
            abs_hits[i] |= r.abs
                && r.brake_imp.abs() < r.brake_hi.abs().max(r.brake_lo.abs()) * ABS_ACTIVE_SHARE;
            if r.tcs && r.brake_imp.abs() > 1e-6 {
                // The wheel's torque balance: the drive is what the brake and the tyre take.
                let (brake, tyre) = (r.brake_imp.abs(), (r.radius * r.long_imp).abs());
                tcs_share = tcs_share.max(brake / (brake + tyre));
            }
            esc_hits[i] |= esc[i] > 0.0;
        }
        state.drivetrain.tcs_brake_share = tcs_share;
        tcs_hit |= tcs_share > 0.0 || state.drivetrain.tcs_factor < ON_THE_BOUND;
        let clutch = clutch.map(|c| (c.engine, c.imp.abs() < c.cap * ON_THE_BOUND));
        state.drivetrain.finish(spec, &plan, clutch, &spins, h);

        // 7. Weight transfer.
        let a_vec = (tyre_force + drag) * body.inv_m;
        accel_body = body.r_mat.transpose() * a_vec;
        transfer = if grounded_count > 0 {
            transfer_stage(
                spec,
                &body,
                &frames,
                tyre_force,
                &mut wp,
                &mut imp_torque,
                h,
            )
        } else {
            (0.0, [0.0; 2])
        };

        // Wheel rotation and travel, and the ground's distance, at the end of the substep
        // (after springs, tyres and the weight transfer: semi-implicit, as the body moves).
        for i in 0..4 {
            let fr = &frames[i];
            let a = &spec.axles[i / 2];
            let ws = &mut state.wheels[i];
            let v_hp = fr.hard_point_velocity(vp, wp);
            if fr.grounded {
                ground_offset[i] += (body.up.dot(v_hp) + fr.planar * fr.slope.dot(v_hp)
                    - fr.normal.dot(fr.ground_v) / fr.up_dot_n)
                    * h;
            }
            let rate = susp.rate[i];
            ws.compression = (ws.compression + rate * h).clamp(-a.droop_travel, a.bump_travel);
            ws.compression_rate = rate;
            ws.spring_force = susp.spring[i];
            ws.tyre_force = susp.tyre[i];
            if i % 2 == 0 {
                ws.bar_force = susp.bar[i / 2];
            }
            wheel_tel[i].compression_m = ws.compression;
            wheel_tel[i].steer_rad = fr.steer;
            wheel_tel[i].length_m = a.rest_length - ws.compression;
            ws.rotation = wrap_angle(ws.rotation + ws.spin * h);
            wheel_tel[i].grounded = susp.grounded[i];
            wheel_tel[i].load_n = susp.load[i];
            wheel_tel[i].spin_rad_s = ws.spin;
            wheel_tel[i].rotation_rad = ws.rotation;
        }
        cog_offset += vp * h;
        v = vp;
        w = wp;
    }

    // Keep everything finite whatever happened.
    if !(v.is_finite() && w.is_finite() && state_is_finite(state)) {
        out.telemetry.faults.chassis = true;
        v = Vec3A::ZERO;
        w = Vec3A::ZERO;
        imp_hp = [Vec3A::ZERO; 4];
        imp_tyre = [Vec3A::ZERO; 4];
        imp_contact = [Vec3A::ZERO; 4];
        imp_drag = Vec3A::ZERO;
        imp_lift = [Vec3A::ZERO; 2];
        imp_torque = Vec3A::ZERO;
        *state = CarState::default();
    }

    let inv_dt = 1.0 / dt;
    let cog = body.cog;
    for i in 0..4 {
        out.forces.suspension[i] = ForceAtPoint {
            force_world: (imp_hp[i] * inv_dt).into(),
            point_world: (cog + frames[i].r_hp).into(),
        };
        out.forces.tyres[i] = ForceAtPoint {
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
    for i in 0..4 {
        if let (true, Some(c)) = (frames[i].grounded, sensed.contacts[i].as_ref()) {
            out.ground_reactions[i] = ForceAtPoint {
                force_world: (imp_contact[i] * inv_dt).into(),
                point_world: c.point_world,
            };
        }
    }
    out.forces.drag = ForceAtPoint {
        force_world: (imp_drag * inv_dt).into(),
        point_world: cog.into(),
    };
    for k in 0..2 {
        out.forces.lift[k] = ForceAtPoint {
            force_world: (imp_lift[k] * inv_dt).into(),
            point_world: (cog + lift_points[k]).into(),
        };
    }
    out.torque_world = (imp_torque * inv_dt).into();
    out.linear_velocity_world = v.into();
    out.angular_velocity_world = w.into();
    state.handed_off = Some((out.linear_velocity_world, out.angular_velocity_world));
    for i in 0..4 {
        wheel_tel[i].abs_active = abs_hits[i];
        wheel_tel[i].esc_active = esc_hits[i];
    }
    let mut reading = CarReading {
        gear: state.drivetrain.gear,
        limiter: state.drivetrain.limiter_cut,
        assists: [
            abs_hits.iter().any(|&a| a),
            tcs_hit,
            esc_hits.iter().any(|&a| a),
        ],
        wheels: readings,
    };
    for i in 0..4 {
        let a = &spec.axles[i / 2];
        let (t, ws, r) = (&wheel_tel[i], &state.wheels[i], &mut reading.wheels[i]);
        r.grounded = t.grounded;
        r.rim_speed = ws.spin * a.radius;
        r.slip_ratio = t.slip_ratio;
        r.slide_speed = t.slide_speed_m_s;
        r.compression = ws.compression;
        r.compression_rate = r.compression_rate.max(ws.compression_rate);
        r.bump_at = a.bump_travel
            - if a.bump_rubber > 0.0 {
                a.bump_rubber
            } else {
                0.01
            };
    }
    out.events = state.events.detect(&reading, dt);
    let t = &mut out.telemetry;
    t.speed_m_s = v.dot(body.fwd);
    let ds = &state.drivetrain;
    t.engine_speed_rad_s = ds.engine_speed;
    t.engine_torque_nm = engine_torque;
    t.engine_running = ds.running;
    t.gear = ds.gear;
    t.shifting = ds.shift_target.is_some();
    t.limiter = ds.limiter_cut;
    t.clutch_slipping = ds.clutch_slipping;
    t.tcs_active = tcs_hit;
    t.acceleration_body = accel_body.into();
    t.longitudinal_transfer_n = transfer.0;
    t.lateral_transfer_n = transfer.1;
    t.lift_n = lift_total;
    t.grounded_wheels = grounded_count;
    t.substeps = n_sub;
    t.solver_iterations = max_iterations;
    t.wheels = wheel_tel;
    enter_rest(
        state,
        out,
        &frames,
        sensed,
        engine_before,
        [abs_hits, esc_hits].iter().flatten().any(|&a| a) || tcs_hit,
        dt,
    );
}

/// Whether a resting car stays at rest this step: the same input and gravity, the body where it
/// rested and still, every wheel on the same still ground.
fn still_at_rest(rest: &Rest, input: &DriverInput, sensed: &Sensed) -> bool {
    // Written so that a NaN anywhere wakes the car (every comparison with NaN is false).
    let ch = &sensed.chassis;
    let still = input == rest.input()
        && sensed.gravity_world == rest.gravity_world
        && ch.linear_velocity_world.length_squared() <= REST_WAKE_SPEED * REST_WAKE_SPEED
        && ch.angular_velocity_world.length_squared() <= REST_WAKE_SPEED * REST_WAKE_SPEED
        && (ch.position_world - rest.position_world).length_squared()
            <= REST_WAKE_DISTANCE * REST_WAKE_DISTANCE
        && ch.rotation.dot(rest.rotation).abs()
            >= 1.0 - 0.5 * REST_WAKE_DISTANCE * REST_WAKE_DISTANCE;
    still
        && sensed
            .contacts
            .iter()
            .zip(&rest.contacts)
            .all(|(c, &(d, n))| {
                c.as_ref().is_some_and(|c| {
                    (c.distance_m - d).abs() <= REST_WAKE_DISTANCE
                        && c.normal_world.dot(n) >= REST_WAKE_NORMAL_DOT
                        && c.ground_velocity_world == Vec3::ZERO
                        && c.ground_body
                            .as_ref()
                            .is_none_or(|g| g.angular_velocity_world == Vec3::ZERO)
                })
            })
}

/// Counts how long the car has stood still with nothing changing, and enters the rest state
/// after [`REST_AFTER_S`]: anchored with four wheels on still ground, hand-off velocities and
/// wheel spins near zero, the engine's speed unchanged, no event, no assist acting, no shift.
#[allow(clippy::too_many_arguments)]
fn enter_rest(
    state: &mut CarState,
    out: &StepOutput,
    frames: &[WheelFrame; 4],
    sensed: &Sensed,
    engine_before: f32,
    assist_acting: bool,
    dt: f32,
) {
    let d = &state.drivetrain;
    let quiet = state.anchor.is_some()
        && !out.telemetry.faults.any()
        && frames
            .iter()
            .all(|f| f.grounded && f.ground_v == Vec3A::ZERO && f.ground_w == Vec3A::ZERO)
        && out.linear_velocity_world.length() < REST_SPEED
        && out.angular_velocity_world.length() < REST_SPEED
        && state.wheels.iter().all(|w| w.spin.abs() < REST_SPIN)
        && d.engine_speed == engine_before
        && d.shift_target.is_none()
        && !assist_acting
        && out.events.is_empty();
    if !quiet {
        state.quiet_s = 0.0;
        return;
    }
    state.quiet_s += dt;
    if state.quiet_s < REST_AFTER_S {
        return;
    }
    let mut output = *out;
    output.linear_velocity_world = Vec3::ZERO;
    output.angular_velocity_world = Vec3::ZERO;
    state.handed_off = Some((Vec3::ZERO, Vec3::ZERO));
    let mut contacts = [(0.0, Vec3::ZERO); 4];
    for (slot, c) in contacts.iter_mut().zip(&sensed.contacts) {
        if let Some(c) = c {
            *slot = (c.distance_m, c.normal_world);
        }
    }
    state.rest = Some(Rest {
        output,
        contacts,
        position_world: sensed.chassis.position_world,
        rotation: sensed.chassis.rotation,
        gravity_world: sensed.gravity_world,
    });
}

fn state_is_finite(s: &CarState) -> bool {
    s.events.is_finite()
        && s.drivetrain.engine_speed.is_finite()
        && s.drivetrain.tcs_factor.is_finite()
        && s.wheels.iter().all(|w| {
            (w.spin
                + w.rotation
                + w.solver_long_n
                + w.solver_lat_n
                + w.compression
                + w.compression_rate
                + w.spring_force
                + w.tyre_force
                + w.bar_force)
                .is_finite()
                && w.ground_normal.is_finite()
        })
}

/// Per-wheel geometry, constant over the step: where each wheel touches, its heading and steer.
fn wheel_frames(
    spec: &ValidCarSpec,
    body: &Body,
    input: &DriverInput,
    sensed: &Sensed,
    faults: &mut Faults,
) -> ([WheelFrame; 4], [Option<DynGround>; 4], usize) {
    let mut dyn_grounds = [None; 4];
    let mut keys = [0u64; 4];
    let mut n_ground = 0usize;
    let steer_f = axle_steer(spec, Axle::Front, input.steer);
    let steer_r = axle_steer(spec, Axle::Rear, input.steer);
    let steer = [steer_f[0], steer_f[1], steer_r[0], steer_r[1]];
    let (up, fwd_body, right_body) = (body.up, body.fwd, body.right);
    let mut frames = [WheelFrame::default(); 4];
    for corner in Corner::ALL {
        let i = corner.index();
        let r_hp = body.r_mat * Vec3A::from(spec.hardpoints[i]);
        let f = &mut frames[i];
        f.r_hp = r_hp;
        f.steer = steer[i];
        let Some(c) = &sensed.contacts[i] else {
            continue;
        };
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
        let mut up_dot_n = n.dot(up);
        if n == Vec3A::ZERO || up_dot_n <= 0.0 {
            faults.contact |= !ok || n == Vec3A::ZERO;
            continue;
        }
        // The steepest ground a wheel stands on: a steeper normal (a kerb's side, a ramp's
        // end) leans exactly that much, so it lifts the wheel and pushes back at most
        // tan(slope) × the load instead of shoving the car sideways.
        let n = if up_dot_n < spec.sim.cos_max_slope {
            let across = (n - up * up_dot_n).normalize_or_zero();
            up_dot_n = spec.sim.cos_max_slope;
            (up + across * spec.sim.tan_max_slope) * spec.sim.cos_max_slope
        } else {
            n
        };
        let (s, co) = if f.steer == 0.0 {
            (0.0, 1.0)
        } else {
            sin_cos(f.steer)
        };
        // Heading turned left by δ: forward·cos δ − right·sin δ.
        let heading = fwd_body * co - right_body * s;
        let fwd = (heading - n * heading.dot(n)).normalize_or_zero();
        if fwd == Vec3A::ZERO {
            continue;
        }
        // The wheel's body-frame (x, z) at the centre of gravity's height, in the ground
        // plane: pitching and rolling do not move it along the ground.
        let r_c = r_hp - up * spec.hardpoints[i].y;
        f.grounded = true;
        f.normal = n;
        f.fwd = fwd;
        f.left = n.cross(fwd);
        // Tyre forces act there, so a rocking body neither drags its tyres nor moves its
        // static anchors.
        f.r_app = r_c - n * r_c.dot(n);
        f.ground_v = ground_v;
        f.friction = c.friction.clamp(0.0, 10.0);
        f.base_length = (c.distance_m.max(0.0)) - spec.axles[corner.axle().index()].radius;
        f.up_dot_n = up_dot_n;
        f.slope = n * (1.0 / up_dot_n) - up;
        f.point = Vec3A::from(c.point_world) - body.cog;
        if let Some(g) = &c.ground_body {
            let gw = Vec3A::from(g.angular_velocity_world);
            let r = Vec3A::from(c.point_world - g.center_of_mass_world);
            let ii = Mat3A::from(g.inv_inertia_world);
            let fine = gw.is_finite()
                && r.is_finite()
                && r.length_squared() < 1.0e8
                && g.inv_mass.is_finite()
                && g.inv_mass >= 0.0
                && ii.is_finite();
            if fine {
                f.ground_key = Some(g.key);
                f.ground_w = gw;
                if g.inv_mass > 0.0 || ii != Mat3A::ZERO {
                    // One slot per body: wheels on the same one share its response.
                    let slot = match keys[..n_ground].iter().position(|&k| k == g.key) {
                        Some(slot) => slot,
                        None => {
                            keys[n_ground] = g.key;
                            n_ground += 1;
                            n_ground - 1
                        }
                    };
                    dyn_grounds[i] = Some(DynGround {
                        slot,
                        inv_m: g.inv_mass.min(1.0e3),
                        inv_i: ii,
                        r,
                    });
                }
            } else {
                faults.contact = true;
            }
        }
    }
    (frames, dyn_grounds, n_ground)
}

/// Traction control, throttle side: while its brakes hold a driven wheel at the target slip
/// (see [`brakes`]) the throttle is cut, and it comes back once they let go, so the engine does
/// not fight the brakes for long. Returns the throttle the engine gets.
fn traction_control(spec: &ValidCarSpec, state: &mut CarState, input: &DriverInput, h: f32) -> f32 {
    let d = &mut state.drivetrain;
    if !d.tcs_factor.is_finite() || !d.started {
        d.tcs_factor = 1.0;
    }
    if !(spec.assists.tcs && input.assists.tcs) {
        d.tcs_factor = 1.0;
        return input.throttle;
    }
    // An integral controller on the share of the driven wheels' torque that the brakes take
    // (their side holds the slip): the throttle is cut while they take more than
    // TCS_BRAKE_SHARE, the faster the more, and given back as they take less. (A relay — cut
    // while braking, restore while not — kept the throttle swinging between 0.6 and 1 every
    // 0.27 s through a launch, the slipping clutch passing the swings on as ±8 % of the drive.)
    let share = if d.tcs_brake_share.is_finite() {
        d.tcs_brake_share.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let rate = if input.throttle > 0.0 {
        (TCS_RECOVER_RATE * (1.0 - share / TCS_BRAKE_SHARE)).max(-TCS_CUT_RATE)
    } else {
        TCS_RECOVER_RATE
    };
    d.tcs_factor = (d.tcs_factor + rate * h).clamp(0.2, 1.0);
    input.throttle * d.tcs_factor
}

/// Brake capacities and targets per wheel: pedal (with ABS), handbrake, rolling resistance,
/// stability control, and the holds of Park and of a stopped engine in gear.
#[allow(clippy::too_many_arguments)]
fn brakes(
    spec: &ValidCarSpec,
    input: &DriverInput,
    plan: &DrivePlan,
    esc: &[f32; 4],
    susp: &Suspension,
    rows: &mut [TyreRows; 4],
    peaks: &[f32; 4],
    frames: &[WheelFrame; 4],
    v: Vec3A,
    w: Vec3A,
    h: f32,
) {
    let abs_on = spec.assists.abs && input.assists.abs;
    let tcs_on = spec.assists.tcs && input.assists.tcs;
    for corner in Corner::ALL {
        let i = corner.index();
        let a = &spec.axles[corner.axle().index()];
        let r = &mut rows[i];
        let pedal = spec.brake_torque[i] * input.brake + esc[i];
        let hand = spec.handbrake_torque[i] * input.handbrake;
        let mut v_long = 0.0;
        let mut rr = 0.0;
        if r.active {
            let fr = &frames[i];
            let vc = fr.contact_velocity(v, w);
            v_long = fr.fwd.dot(vc);
            rr = rolling_resistance_coefficient(a.tyre.pressure_pa, v_long.abs())
                * susp.load[i]
                * a.radius;
        }
        let torque = pedal + hand + rr;
        let hold = plan.hold_torque[i];
        let cap = if hold == f32::MAX {
            HOLD_IMPULSE
        } else {
            (torque + hold) * h
        };
        r.brake_lo = -cap;
        r.brake_hi = cap;
        r.brake_cap = cap;
        r.brake_target = 0.0;
        r.abs = false;
        // ABS (and stability control, which brakes through it) holds the wheel at the target
        // slip instead of locking it; it never touches the handbrake or a hold.
        if (abs_on || esc[i] > 0.0)
            && pedal > 0.0
            && hand == 0.0
            && hold == 0.0
            && r.active
            && v_long.abs() > ASSIST_MIN_SPEED
        {
            // While the tyre also corners, ABS lets it slip less: it aims at the peak of the
            // combined slip, κ* = κ_peak·√(1 − (tan α/tan α_peak)²) (at least a fifth of it).
            let peak = spec.assists.target_slip.unwrap_or(peaks[i]);
            let sy = r.lat_share.min(1.0);
            let target = peak * (1.0 - sy * sy).sqrt().max(0.2);
            r.brake_target = (1.0 - target) * v_long * a.inv_radius;
            r.abs = true;
            if v_long > 0.0 {
                r.brake_lo = 0.0;
            } else {
                r.brake_hi = 0.0;
            }
        } else if tcs_on
            && spec.drive_share[i] > 0.0
            && plan.ratio != 0.0
            && input.throttle > 0.0
            && pedal == 0.0
            && hand == 0.0
            && hold == 0.0
            && r.active
        {
            // Traction control, brake side: a driven wheel may turn at most at the target slip
            // in the direction the gear drives; past it the brake holds it there.
            let target = spec.assists.target_slip.unwrap_or(peaks[i]);
            let dir = plan.ratio.signum();
            let big_v = v_long.abs().max(spec.sim.slip_floor);
            r.brake_target = (v_long + dir * target * big_v) * a.inv_radius;
            let cap = (spec.engine.clutch_torque * plan.ratio.abs() * spec.drive_share[i] + rr) * h;
            r.tcs = true;
            if dir > 0.0 {
                r.brake_lo = 0.0;
                r.brake_hi = cap;
            } else {
                r.brake_lo = -cap;
                r.brake_hi = 0.0;
            }
        }
    }
}
