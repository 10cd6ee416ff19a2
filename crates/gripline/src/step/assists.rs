//! The driver assists that act through the throttle and the brakes: traction control's
//! throttle side (an integral controller on the share of the drive its brakes take) and
//! stability control's yaw-rate controller. ABS and traction control's brake side are brake
//! bounds (`brakes`).
//!
//! Owns the assists' thresholds and controllers. Must not touch the rows or the spins: they
//! return a throttle and brake torques.

use glam::Vec3A;

use super::state::CarState;
use super::Substep;
use crate::frame::{MAX_AXLES, MAX_WHEELS};
use crate::input::DriverInput;
use crate::model::ValidCarSpec;

/// The speed governor's band (km/h): the throttle fades from the pedal's to closed over this
/// much below `engine.top_speed_limit_kmh`, proportionally (no state: nothing to chatter).
pub const GOVERNOR_BAND_KMH: f32 = 2.0;

/// The speed governor, before the stages: above `limit − band` the throttle is scaled down in
/// proportion, to closed at the limit (forward road speed `forward`, m/s). A car without one
/// keeps its input untouched.
pub(super) fn governor(spec: &ValidCarSpec, forward: f32, mut input: DriverInput) -> DriverInput {
    if let Some(limit) = spec.governor {
        let band = GOVERNOR_BAND_KMH / 3.6;
        let share = ((limit - forward) / band).clamp(0.0, 1.0);
        if share < 1.0 {
            input.throttle *= share;
        }
    }
    input
}

/// ABS and stability control act above this forward speed (m/s): walking pace.
pub(super) const ASSIST_MIN_SPEED: f32 = 2.0;
/// A bounded impulse within this share of its bound counts as on it (a clutch slipping, a
/// throttle cut): 0.1 % is far above the solve's float rounding and far below any real margin.
pub(super) const ON_THE_BOUND: f32 = 0.999;
/// Traction control's throttle: its fastest cut and recovery per second, and the share of a
/// driven wheel's torque its brakes may take before the throttle is cut (see
/// `traction_control`); the cut never goes below 20 % of the pedal.
const TCS_CUT_RATE: f32 = 3.0;
const TCS_RECOVER_RATE: f32 = 3.0;
const TCS_BRAKE_SHARE: f32 = 0.2;
/// Stability control: yaw-rate error (rad/s) at which the braked wheel gets its full brake
/// torque, the dead band below which it does nothing, and the characteristic speed of the
/// reference yaw rate v·δ/(L·(1 + (v/v_ch)²)) (m/s).
const ESC_FULL_ERROR: f32 = 0.5;
const ESC_DEAD_BAND: f32 = 0.06;
const ESC_CHARACTERISTIC_SPEED: f32 = 25.0;

/// Traction control, throttle side: while its brakes hold a driven wheel at the target slip
/// (see `brakes`) the throttle is cut, and it comes back once they let go, so the engine does
/// not fight the brakes for long. Returns the throttle the engine gets.
pub(super) fn traction_control(
    spec: &ValidCarSpec,
    state: &mut CarState,
    input: &DriverInput,
    h: f32,
) -> f32 {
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

/// Stability control: the extra brake torque per wheel (N·m) against a yaw-rate error.
pub(super) fn esc_torques(
    cx: &Substep,
    input: &DriverInput,
    v: Vec3A,
    w: Vec3A,
) -> [f32; MAX_WHEELS] {
    let (spec, body, frames) = (cx.spec, cx.body, cx.frames);
    let mut out = [0.0; MAX_WHEELS];
    let vf = v.dot(body.fwd);
    if !(spec.assists.esc && input.assists.esc) || vf < ASSIST_MIN_SPEED * 2.5 {
        return out;
    }
    let l = spec.b + spec.c;
    // The front axle's mean steer, the lower of the axles' μ (the front axle and the rear are
    // the first and the last).
    let (front, rear) = (&spec.axles[0], &spec.axles[MAX_AXLES - 1]);
    let delta = 0.5 * (frames[front.wheels[0]].steer + frames[front.wheels[1]].steer);
    let ratio = vf / ESC_CHARACTERISTIC_SPEED;
    let mu = front.tyre.mu.min(rear.tyre.mu);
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
    // Oversteer: the outer front wheel; understeer: the inner rear one. Its brake is the
    // larger of its own and the same side's on the other axle.
    let side = usize::from(over == left_turn);
    let (i, other) = if over {
        (front.wheels[side], rear.wheels[side])
    } else {
        (rear.wheels[side], front.wheels[side])
    };
    let full = spec.brake_torque[i].max(spec.brake_torque[other]);
    out[i] = full * ((err.abs() - ESC_DEAD_BAND) / ESC_FULL_ERROR).clamp(0.0, 1.0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::testkit::{chassis, geometry, sensed, spec_with};
    use glam::Vec3;

    /// Traction control's throttle is an integral controller: with its brakes idle it gives
    /// the throttle back at TCS_RECOVER_RATE per second, with them taking twice their share it
    /// cuts at TCS_CUT_RATE, never below 20 % of the pedal; off, the pedal passes.
    #[test]
    fn traction_control_integrates_its_brakes_share() {
        let spec = spec_with(|s| s.assists.tcs = true);
        let mut state = CarState::default();
        state.drivetrain.started = true;
        state.drivetrain.tcs_factor = 0.5;
        let input = DriverInput {
            throttle: 0.8,
            ..Default::default()
        };
        let h = 0.01;
        let t = traction_control(&spec, &mut state, &input, h);
        assert!((state.drivetrain.tcs_factor - (0.5 + TCS_RECOVER_RATE * h)).abs() < 1e-6);
        assert!((t - 0.8 * state.drivetrain.tcs_factor).abs() < 1e-6);
        state.drivetrain.tcs_brake_share = 2.0 * TCS_BRAKE_SHARE;
        let before = state.drivetrain.tcs_factor;
        traction_control(&spec, &mut state, &input, h);
        assert!((state.drivetrain.tcs_factor - (before - TCS_CUT_RATE * h)).abs() < 1e-6);
        for _ in 0..1000 {
            traction_control(&spec, &mut state, &input, h);
        }
        assert_eq!(state.drivetrain.tcs_factor, 0.2);
        let off = DriverInput {
            assists: crate::Assists::OFF,
            ..input
        };
        assert_eq!(traction_control(&spec, &mut state, &off, h), 0.8);
    }

    /// Stability control against a yaw rate the steering does not ask for: turning left with
    /// the wheels straight (oversteer) it brakes the outer front wheel (front right), by
    /// (error − dead band)/ESC_FULL_ERROR of the larger brake on that side; turning less than
    /// the steering asks (understeer), the inner rear; below its speed, nothing.
    #[test]
    fn stability_control_brakes_the_wheel_that_turns_the_car_back() {
        let spec = spec_with(|s| s.assists.esc = true);
        let input = DriverInput::default();
        let s = sensed(&spec, chassis(&spec, Vec3::new(0.0, 0.0, -20.0)));
        let (body, frames) = geometry(&spec, &s, &input);
        let cx = Substep::new(&spec, &body, &frames, 1.0 / 60.0);
        let v = Vec3A::new(0.0, 0.0, -20.0);
        let out = esc_torques(&cx, &input, v, Vec3A::new(0.0, 0.5, 0.0));
        let full = spec.brake_torque()[1].max(spec.brake_torque()[3]);
        let expect = full * (0.5 - ESC_DEAD_BAND) / ESC_FULL_ERROR;
        assert!((out[1] - expect).abs() < 1e-3 * expect, "{out:?}");
        assert_eq!((out[0], out[2], out[3]), (0.0, 0.0, 0.0));
        // Steered left but not turning: understeer, the inner (left) rear.
        let left = DriverInput {
            steer: 0.5,
            ..Default::default()
        };
        let (body, frames) = geometry(&spec, &s, &left);
        let cx = Substep::new(&spec, &body, &frames, 1.0 / 60.0);
        let out = esc_torques(&cx, &left, v, Vec3A::ZERO);
        assert!(
            out[2] > 0.0 && out[0] == 0.0 && out[1] == 0.0 && out[3] == 0.0,
            "{out:?}"
        );
        let slow = esc_torques(&cx, &left, v * 0.2, Vec3A::ZERO);
        assert_eq!(slow, [0.0; MAX_WHEELS]);
    }
}
