//! The arcade assists (`[arcade]`, [`DriverInput::arcade`]): air control, self-righting, drift
//! assist and stability, each a torque on the body that the step computes, adds to its reported
//! torque ([`Forces::arcade_torque`](super::Forces::arcade_torque),
//! [`Telemetry::arcade_torque_nm`](super::Telemetry::arcade_torque_nm)) and caps in the car's own
//! units (an angular acceleration, or a multiple of the car's weight's moment), so a kart and a
//! truck respond alike; and steering help and drift assist's counter-steer, which turn the front
//! wheels (the tyres then make the force). Each reports when it acts
//! ([`ArcadeTelemetry`](super::ArcadeTelemetry), [`CarEvent::Assist`](crate::CarEvent::Assist)).
//! An assist at strength 0 is never called: the dial at 0 is the pure simulation, bit for bit.
//!
//! Owns the assists' strengths, their torques, the steering they add and the self-righting
//! timer's rule. Must not touch the wheels, the drivetrain or the tyre rows.

use glam::Vec3A;

use super::frames::Body;
use super::output::Accumulated;
use super::state::CarState;
use super::vertical::Suspension;
use super::Substep;
use crate::events::AssistKind;
use crate::input::DriverInput;
use crate::model::ValidCarSpec;

/// Air control's angular acceleration at strength 1 (rad/s²): a car pitched 20° nose down levels
/// to within 2° in 0.6 s (the fall from a 2 m ramp), the pace of a stunt game's air control, and
/// well below what a driver could feel as a jolt (a full-strength landing correction of 1 rad/s
/// takes a tenth of a second).
pub const AIR_CONTROL_MAX_ALPHA: f32 = 10.0;
/// Air control's levelling: a critically damped return to level at this natural frequency
/// (rad/s), before the cap.
const AIR_LEVEL_OMEGA: f32 = 6.0;
/// Air control's yaw rate at full steering, strength 1 (rad/s), and how fast it is reached (1/s).
const AIR_YAW_RATE: f32 = 2.0;
const AIR_YAW_GAIN: f32 = 4.0;

/// Self-righting starts when the body has been tilted past this (rad, 70°: NWH Vehicle Physics'
/// flip-over threshold)...
pub const RIGHTING_TILT: f32 = 70.0 * std::f32::consts::PI / 180.0;
/// ... below this speed (m/s) ...
pub const RIGHTING_MAX_SPEED: f32 = 0.6;
/// ... with fewer than two wheels on the ground, for this long (s).
pub const RIGHTING_WAIT_S: f32 = 1.0;
/// Self-righting's torque at strength 1: this many times the car's weight's moment about a wheel's
/// contact (m·g·track/2): enough to lift it past its tipping point against gravity, and to roll
/// a car off its roof (turning about the roof's edge, a metre from its CoG, against the weight's
/// moment about that edge) fast enough that it is back on its wheels within 3 s of being laid
/// there, the 1 s wait included (2.6–2.9 s measured on the project's cars; twice the moment took
/// 3.1–3.5 s).
pub const RIGHTING_TORQUE_WEIGHTS: f32 = 3.0;
/// Self-righting's roll rate at strength 1 (rad/s): the torque falls to zero as it is reached.
const RIGHTING_RATE: f32 = 4.0;
/// Once started, self-righting lets go when the tilt is below this (rad, 30°) or two wheels touch.
const RIGHTING_DONE_TILT: f32 = 30.0 * std::f32::consts::PI / 180.0;

/// Each arcade assist's strength this step (0..=1; 0: it does not run).
#[derive(Clone, Copy, Default)]
pub(super) struct Strengths {
    pub air: f32,
    pub righting: f32,
    pub drift: f32,
    pub stability: f32,
    pub steer_help: f32,
    /// Drift assist's target body slip angle (rad).
    pub drift_target: f32,
}

impl Strengths {
    /// The file's strengths, or the dial (the input's, else the file's).
    pub fn of(spec: &ValidCarSpec, input: &DriverInput) -> Self {
        let a = &spec.spec().arcade;
        let dial = input.arcade.unwrap_or(a.dial);
        Self {
            air: a.air_control.unwrap_or(dial),
            righting: a.self_righting.unwrap_or(dial),
            drift: a.drift.unwrap_or(dial),
            stability: a.stability.unwrap_or(dial),
            steer_help: a.steering_help.unwrap_or(dial),
            drift_target: a.drift_target_deg.to_radians(),
        }
    }
}

/// The body's tilt from the vertical (rad) under `gravity`.
fn tilt(body: &Body, gravity: Vec3A) -> f32 {
    let world_up = -gravity.normalize_or_zero();
    body.up.dot(world_up).clamp(-1.0, 1.0).acos()
}

/// Before the substeps: the self-righting timer (`CarState::righting_s`) counts the time the car
/// has been tilted past [`RIGHTING_TILT`], slower than [`RIGHTING_MAX_SPEED`] and on fewer than
/// two wheels; once past [`RIGHTING_WAIT_S`] it stays on until the car is nearly upright or two
/// wheels touch. Returns whether self-righting acts this step.
pub(super) fn righting_gate(
    state: &mut CarState,
    body: &Body,
    gravity: Vec3A,
    speed: f32,
    grounded: usize,
    dt: f32,
) -> bool {
    let t = tilt(body, gravity);
    let acting = state.righting_s >= RIGHTING_WAIT_S;
    if acting {
        if t < RIGHTING_DONE_TILT || grounded >= 2 {
            state.righting_s = 0.0;
        }
    } else if t > RIGHTING_TILT && speed < RIGHTING_MAX_SPEED && grounded < 2 {
        state.righting_s += dt;
    } else {
        state.righting_s = 0.0;
    }
    state.righting_s >= RIGHTING_WAIT_S
}

/// A torque that gives the body angular acceleration `alpha` (world), τ = I·α.
fn torque_for(spec: &ValidCarSpec, body: &Body, alpha: Vec3A) -> Vec3A {
    let local = body.r_mat.transpose() * alpha;
    body.r_mat * (local * Vec3A::from(spec.inertia))
}

fn apply(cx: &Substep, kind: AssistKind, tau: Vec3A, wp: &mut Vec3A, acc: &mut Accumulated) {
    *wp += cx.body.inv_i * tau * cx.h;
    acc.imp_torque += tau * cx.h;
    acc.imp_arcade += tau * cx.h;
    acc.arcade_hits[kind.index()] = true;
}

/// Air control, in flight (no wheel on the ground, faster than [`RIGHTING_MAX_SPEED`] and tilted
/// less than [`RIGHTING_TILT`]): level the body (pitch and roll to the horizontal, critically
/// damped) and yaw it with the steering, at up to `s` × [`AIR_CONTROL_MAX_ALPHA`]. Returns
/// whether it acted.
#[allow(clippy::too_many_arguments)]
pub(super) fn air_control(
    cx: &Substep,
    susp: &Suspension,
    s: f32,
    input: &DriverInput,
    gravity: Vec3A,
    v: Vec3A,
    wp: &mut Vec3A,
    acc: &mut Accumulated,
) -> bool {
    let body = cx.body;
    let world_up = -gravity.normalize_or_zero();
    // Flying: no wheel down, moving, and not lying on a side or the roof (a car at rest with no
    // wheel down lies on its body: self-righting's case, not a flight).
    let flying = susp.count == 0
        && v.length() > RIGHTING_MAX_SPEED
        && body.up.dot(world_up) > RIGHTING_TILT.cos();
    if !flying || world_up == Vec3A::ZERO {
        return false;
    }
    // The rotation that takes the body's up to the world's, as an axis times its angle.
    let cross = body.up.cross(world_up);
    let angle = cross.length().atan2(body.up.dot(world_up));
    let error = cross.normalize_or_zero() * angle;
    let yaw_rate = wp.dot(world_up);
    let tilt_rate = *wp - world_up * yaw_rate;
    let level = error * (AIR_LEVEL_OMEGA * AIR_LEVEL_OMEGA) - tilt_rate * (2.0 * AIR_LEVEL_OMEGA);
    let yaw = world_up * (AIR_YAW_GAIN * (input.steer * AIR_YAW_RATE * s - yaw_rate));
    let alpha = (level * s + yaw).clamp_length_max(s * AIR_CONTROL_MAX_ALPHA);
    apply(
        cx,
        AssistKind::AirControl,
        torque_for(cx.spec, body, alpha),
        wp,
        acc,
    );
    true
}

/// Self-righting, while [`righting_gate`] says so: roll the body back toward its wheels about
/// the axis that takes its up to the world's, at up to `s` × [`RIGHTING_TORQUE_WEIGHTS`] × the
/// weight's moment about a wheel's contact.
pub(super) fn self_righting(
    cx: &Substep,
    s: f32,
    gravity: Vec3A,
    wp: &mut Vec3A,
    acc: &mut Accumulated,
) {
    let (spec, body) = (cx.spec, cx.body);
    let world_up = -gravity.normalize_or_zero();
    let cross = body.up.cross(world_up);
    // On its roof the axis is the body's length (either way rights it).
    let axis = if cross.length() > 1e-3 {
        cross.normalize()
    } else {
        body.fwd
    };
    // The full torque while the roll is slower than its target, less as it nears it (the
    // ground and gravity hold a car on its roof: a rate controller alone would not lift it).
    let target = RIGHTING_RATE * s;
    let rate = wp.dot(axis);
    let half_track = 0.25 * (spec.axles[0].track + spec.axles[1].track);
    let cap = s * RIGHTING_TORQUE_WEIGHTS * spec.mass * gravity.length() * half_track;
    let tau = cap * ((target - rate) / target).clamp(-1.0, 1.0);
    apply(cx, AssistKind::SelfRighting, axis * tau, wp, acc);
}

/// Drift assist's yaw acceleration at strength 1 (rad/s²): about a third of what a sports car's
/// tyres give its body at the limit (μ·g·a/(k²) ≈ 10 rad/s²), so it steers a drift the tyres
/// carry rather than carrying the car.
pub const DRIFT_MAX_ALPHA: f32 = 10.0;
/// Drift assist's response: the slip angle's error returns at this natural frequency (rad/s),
/// critically damped.
const DRIFT_OMEGA: f32 = 5.0;
/// Drift assist holds a slide that is one: faster than this (m/s, forward) ...
const DRIFT_MIN_SPEED: f32 = 5.0;
/// Drift assist holds a power-on drift: at least this throttle (0..1) ...
pub const DRIFT_MIN_THROTTLE: f32 = 0.3;
/// ... that the driver has thrown past this body slip (rad, 12°: a hard turn at the limit slips
/// 5–8°, a slide past 10°).
pub const DRIFT_ENGAGE_SLIP: f32 = 12.0 * std::f32::consts::PI / 180.0;
/// Stability's yaw acceleration at strength 1 (rad/s²) and its natural frequency (rad/s): it
/// catches a lift-off slide the way a forgiving arcade car does.
pub const STABILITY_MAX_ALPHA: f32 = 6.0;
const STABILITY_OMEGA: f32 = 4.0;
/// The share of the body slip angle drift assist's counter-steer turns the front wheels by.
const COUNTERSTEER: f32 = 0.5;
/// ... and sliding by more than this body slip angle (rad, 5°).
const DRIFT_MIN_SLIP: f32 = 5.0 * std::f32::consts::PI / 180.0;

/// Steering help fades in between these forward speeds (m/s): below the first the driver's
/// steering is left alone (a parking turn is far from the tyres' limit, and its full lock is
/// kinematic), above the second it acts at full strength.
const STEER_HELP_SPEEDS: (f32, f32) = (5.0, 10.0);

/// What the arcade steering did to the driver's input: the assist that acted (drift assist's
/// counter-steer or steering help) and the road-wheel angle it added (rad, left positive).
#[derive(Clone, Copy, Default)]
pub(super) struct Steered {
    pub by: Option<AssistKind>,
    pub added: f32,
}

/// The arcade steering, before the wheels' frames are built: in a power slide drift assist holds
/// (throttle at least [`DRIFT_MIN_THROTTLE`], body slip past [`DRIFT_ENGAGE_SLIP`], faster than
/// 5 m/s) the front wheels turn `drift` × [`COUNTERSTEER`] of the body slip angle toward the
/// velocity, a drifting driver's counter-steer that keeps the front tyres from scrubbing the
/// slide's speed away; otherwise steering help keeps the front wheels within the front tyres'
/// peak slip angle α_p (at their static load) of the direction the front axle travels, θ_f:
/// δ_help = clamp(δ, θ_f − α_p, θ_f + α_p), blended with the driver's δ by its strength (and
/// faded in over [`STEER_HELP_SPEEDS`]). A keyboard's full lock at speed becomes the lock at
/// the limit, and a slide with the wheel straight is counter-steered; a car going straight, or
/// turning within its grip, is left alone.
pub(super) fn steering(
    spec: &ValidCarSpec,
    body: &Body,
    (v, w): (Vec3A, Vec3A),
    st: &Strengths,
    mut input: DriverInput,
) -> (DriverInput, Steered) {
    let none = Steered::default();
    let front = &spec.axles[0];
    let max = front.max_steer;
    let forward = v.dot(body.fwd);
    if max <= 0.0 || max.is_nan() || forward < DRIFT_MIN_SPEED.min(STEER_HELP_SPEEDS.0) {
        return (input, none);
    }
    let beta = (-v.dot(body.right)).atan2(forward);
    let driver = input.steer * max;
    let (by, wheel) = if st.drift > 0.0
        && input.throttle >= DRIFT_MIN_THROTTLE
        && forward >= DRIFT_MIN_SPEED
        && beta.abs() >= DRIFT_ENGAGE_SLIP
    {
        (AssistKind::Drift, driver + COUNTERSTEER * st.drift * beta)
    } else if st.steer_help > 0.0 {
        let (lo, hi) = STEER_HELP_SPEEDS;
        let fade = ((forward - lo) / (hi - lo)).clamp(0.0, 1.0);
        if fade <= 0.0 {
            return (input, none);
        }
        let vf = v + w.cross(body.fwd * spec.b);
        let theta = (-vf.dot(body.right)).atan2(vf.dot(body.fwd));
        let tyre = &front.tyre;
        let alpha_p = tyre
            .lateral
            .peak_slip(tyre.mu_at(front.static_load), tyre.cornering_stiffness)
            .atan();
        let helped = driver.clamp(theta - alpha_p, theta + alpha_p);
        (
            AssistKind::SteeringHelp,
            driver + st.steer_help * fade * (helped - driver),
        )
    } else {
        return (input, none);
    };
    let wheel = wheel.clamp(-max, max);
    if (wheel - driver).abs() < 1e-4 {
        return (input, none);
    }
    input.steer = (wheel / max).clamp(-1.0, 1.0);
    let added = input.steer * max - driver;
    (
        input,
        Steered {
            by: Some(by),
            added,
        },
    )
}

/// How fast the body's course (its velocity's heading about `up`) turned since the last step's
/// start (rad/s), from the velocity kept then (`CarState::drift_v`, which this updates); 0 on the
/// first step of a slide.
pub(super) fn course_rate(state: &mut CarState, up: Vec3A, v: Vec3A, dt: f32) -> f32 {
    let last = Vec3A::from(state.drift_v);
    state.drift_v = v.into();
    let (a, b) = (last - up * last.dot(up), v - up * v.dot(up));
    if a.length_squared() < 1.0 || b.length_squared() < 1.0 || dt <= 0.0 || dt.is_nan() {
        return 0.0;
    }
    a.cross(b).dot(up).atan2(a.dot(b)) / dt
}

/// Drift assist and stability, with at least two wheels on the ground in a slide (faster than
/// 5 m/s, body slip past 5°): on the throttle (at least [`DRIFT_MIN_THROTTLE`]) a yaw torque that
/// brings the body slip angle β (the velocity's angle from the heading) to `target` on the side
/// the car slides, critically damped, at up to `s` × [`DRIFT_MAX_ALPHA`], once the driver has
/// thrown it past [`DRIFT_ENGAGE_SLIP`]; off the throttle and the handbrake, stability brings β
/// back to 0 at up to `stability` × [`STABILITY_MAX_ALPHA`]. β's rate is the course's turn rate over the last step
/// ([`course_rate`]) less the yaw rate.
#[allow(clippy::too_many_arguments)]
pub(super) fn drift_assist(
    cx: &Substep,
    susp: &Suspension,
    (s, stability): (f32, f32),
    target: f32,
    (throttle, handbrake): (f32, f32),
    v: Vec3A,
    course_rate: f32,
    wp: &mut Vec3A,
    acc: &mut Accumulated,
) {
    let body = cx.body;
    let forward = v.dot(body.fwd);
    let left = -v.dot(body.right);
    if susp.count < 2 || forward < DRIFT_MIN_SPEED {
        return;
    }
    let beta = left.atan2(forward);
    if beta.abs() < DRIFT_MIN_SLIP {
        return;
    }
    // A power-on drift the driver threw (past DRIFT_ENGAGE_SLIP) is held; off the throttle and
    // the handbrake stability takes the slide (if it is on).
    let (kind, target, s, omega, cap) = if throttle >= DRIFT_MIN_THROTTLE {
        if beta.abs() < DRIFT_ENGAGE_SLIP {
            return;
        }
        (
            AssistKind::Drift,
            target,
            s,
            DRIFT_OMEGA,
            s * DRIFT_MAX_ALPHA,
        )
    } else if handbrake <= 0.0 {
        let cap = stability * STABILITY_MAX_ALPHA;
        (AssistKind::Stability, 0.0, stability, STABILITY_OMEGA, cap)
    } else {
        return;
    };
    if s <= 0.0 {
        return;
    }
    let yaw_rate = wp.dot(body.up);
    let beta_rate = course_rate - yaw_rate;
    let error = target.copysign(beta) - beta;
    // β'' = −r' (the course turns slowly): r' = −(ω²·e − 2ω·β').
    let alpha = -(omega * omega * error - 2.0 * omega * beta_rate);
    let alpha = (alpha * s).clamp(-cap, cap);
    apply(
        cx,
        kind,
        torque_for(cx.spec, body, body.up * alpha),
        wp,
        acc,
    );
}
