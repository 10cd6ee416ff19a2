//! The step: `spec + state + driver input + contacts + dt → forces at points, the new velocities
//! and telemetry`. Pure, allocation-free and total: it never panics and never returns NaN.
//!
//! # How a step works
//!
//! The host senses (chassis pose and velocities, one optional [`WheelContact`] per wheel). The
//! step first checks the rest shortcut (`rest.rs`: a parked car at rest only checks that nothing
//! changed) and the fault gate (`guard.rs`), builds the step's geometry (`frames.rs`: the body,
//! each wheel's frame and steer) and lets go of the anchor if something pushed the car
//! (`anchor.rs`). It then splits `dt` into substeps of at most `simulation.max_substep_s`, and
//! each substep runs these stages in this order, each one call:
//!
//! 1. **Wheels' vertical motion** (`vertical.rs`, paper §4.3 with unsprung masses): after
//!    aerodynamic drag and lift (`aero.rs`), each wheel's own mass on its tyre (a stiff
//!    push-only spring on the ground) under the spring, damper and anti-roll bar, a rubber bump
//!    stop, rigid limits at full bump and full droop and the tyre's rim, as rows of one implicit
//!    solve with the body. The tyre's deflection force is the wheel's load W. In the air, the
//!    lowered centre of mass rights the car (`aero.rs`, paper §6).
//! 2. **Tyre kinematics** (`tyres.rs`, §3.1 and the combined-slip tyre): per wheel the slip
//!    ratio from the wheel's own spin ω and the slip angle from the contact velocity, the
//!    combined-slip force they ask for, brake and drive capacities; traction and stability
//!    control act on the throttle and the brakes from these slips (`assists.rs`).
//! 3. **Drivetrain** (`driveline.rs` over `DrivetrainState::plan`, §4.1–4.2): gear, clutch
//!    capacity, engine torque, and whether the engine's inertia rides on the driven wheels
//!    (clutch locked); the lockable differentials (`differential.rs`); then the brakes and ABS
//!    (`brakes.rs`).
//! 4. **Static anchor** (`anchor.rs`, §5.4 at the position level): a car whose tyres all
//!    stand still holds on to its pose.
//! 5. **Solve** (`solve.rs`): one projected Gauss–Seidel solve of the chassis, the wheel
//!    spins and the differentials. Each tyre has a longitudinal row that couples the
//!    contact patch to the rim (the wheel's inertia, and the engine's through a locked clutch,
//!    are in the row's effective mass) and a lateral row; both are soft constraints whose
//!    compliance is the tyre curve's secant at the substep's slip, so the force is the curve's
//!    at the slip the solve ends on (implicit: stable at 1/30 s, no C_κ·κ applied explicitly),
//!    inside a friction ellipse. Brakes are Coulomb friction on the wheel's spin, solved
//!    together with the tyre row, so a braked wheel locks and a locked wheel holds the car by
//!    static friction up to μ·W. Locked and limited-slip differentials are rows between the
//!    wheels; a slipping clutch is a row between the engine and the driven wheels, solved first
//!    in each pass so that the tyres and brakes have the last word when the solve stops at its
//!    iteration cap. Dynamic ground under a wheel moves with the impulses (`ground.rs`).
//! 6. **Spin and engine** (`tyres.rs::finish_rows`, then `DrivetrainState::finish`): the wheels
//!    keep their solved spin and the tyres report their forces and slips; the engine follows
//!    the wheels or slips.
//! 7. **Weight transfer** (`transfer.rs`, §4.4): the tyre forces act at the centre of
//!    gravity's height; the moment they would have had at the ground is applied as a pure
//!    torque (the moment of a couple of vertical forces at the hard points), so the body squats,
//!    dives and rolls and the springs (and bars) carry the transferred load. The clamps of eqs.
//!    4.1.8–4.1.9 are an optional game assist, off by default. Then each wheel's travel
//!    advances (`vertical.rs`).
//!
//! After the substeps the step keeps everything finite (`guard.rs`), writes the forces and the
//! telemetry (`output.rs`), reads its events (`crate::events`) and counts toward the rest state
//! (`rest.rs`). Gravity is the host's. The result is both the forces at points (for a host that
//! applies forces or impulses) and the final linear and angular velocity (the paper's hand-off,
//! §1.2 and §3.3).
//!
//! Owns the step and the car's runtime state (`CarState`, `Car`); each stage's file owns its
//! rows, constants and settings and says what it must not touch. Must not read a car file or
//! allocate; everything derived from the spec comes from `ValidCarSpec`.

// Per-wheel loops index several parallel per-wheel arrays (rows, spins, frames, mobility) by
// the wheel's index; iterators over one of them would hide the others.
#![allow(clippy::needless_range_loop)]

mod aero;
mod anchor;
mod arcade;
mod assists;
mod brakes;
mod car;
mod differential;
mod driveline;
mod frames;
mod ground;
mod guard;
mod io;
mod output;
mod rest;
mod solve;
mod state;
mod transfer;
mod tyres;
mod vertical;

#[cfg(test)]
mod testkit;

use glam::Vec3A;

pub use anchor::PUSH_ACCELERATION;
pub use arcade::{
    AIR_CONTROL_MAX_ALPHA, DRIFT_MAX_ALPHA, DRIFT_MIN_THROTTLE, RIGHTING_MAX_SPEED, RIGHTING_TILT,
    RIGHTING_TORQUE_WEIGHTS, RIGHTING_WAIT_S, STABILITY_MAX_ALPHA,
};
pub use assists::GOVERNOR_BAND_KMH;
pub use car::Car;
pub use io::{ChassisState, ForceAtPoint, GroundBody, Sensed, WheelContact};
pub use output::{ArcadeTelemetry, Faults, Forces, StepOutput, Telemetry, WheelTelemetry};
pub use rest::REST_AFTER_S;
pub use state::{CarState, WheelState};

use crate::frame::MAX_WHEELS;
use crate::input::DriverInput;
use crate::model::ValidCarSpec;
use frames::{Body, WheelFrame};
use ground::GroundDelta;
use output::Accumulated;

/// What every stage of a substep reads and none changes: the car, the body, the wheels' frames
/// and the substep's length (s).
struct Substep<'a> {
    spec: &'a ValidCarSpec,
    body: &'a Body,
    frames: &'a [WheelFrame; MAX_WHEELS],
    h: f32,
}

impl<'a> Substep<'a> {
    fn new(
        spec: &'a ValidCarSpec,
        body: &'a Body,
        frames: &'a [WheelFrame; MAX_WHEELS],
        h: f32,
    ) -> Self {
        Self {
            spec,
            body,
            frames,
            h,
        }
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
/// rest writes nothing at all. The stages in the order of the module docs, each one call.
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
    if rest::stays(state, &input, sensed, dt, out, out_is_rest) {
        return;
    }
    let Some(gravity) = guard::admit(state, &input, bad_input, sensed, dt, out) else {
        return;
    };
    let engine_before = state.drivetrain.engine_speed;
    let ch = &sensed.chassis;
    let body = Body::new(spec, ch, gravity);
    let input = assists::governor(spec, body.fwd.dot(ch.linear_velocity_world.into()), input);
    // The arcade assists this step: none at all with the dial at 0.
    let arcade = arcade::Strengths::of(spec, &input);
    let (input, steered) = if arcade.drift > 0.0 || arcade.steer_help > 0.0 {
        let (v, w) = (ch.linear_velocity_world, ch.angular_velocity_world);
        arcade::steering(spec, &body, (v.into(), w.into()), &arcade, input)
    } else {
        (input, arcade::Steered::default())
    };
    let (mut frames, dyn_grounds, n_ground) =
        frames::wheel_frames(spec, &body, &input, sensed, &mut out.telemetry.faults);
    frames::track_planarity(&mut frames, &mut state.wheels, body.cog, dt);
    anchor::release_if_pushed(state, ch, dt);
    let yaw_assist = arcade.drift > 0.0 || arcade.stability > 0.0;
    let course_rate = if yaw_assist {
        arcade::course_rate(state, body.up, Vec3A::from(ch.linear_velocity_world), dt)
    } else {
        state.drift_v = glam::Vec3::ZERO;
        0.0
    };
    let righting = if arcade.righting > 0.0 {
        let grounded = frames.iter().filter(|f| f.grounded).count();
        let speed = ch.linear_velocity_world.length();
        arcade::righting_gate(state, &body, gravity, speed, grounded, dt)
    } else {
        state.righting_s = 0.0;
        false
    };

    let n_sub = ((dt / spec.sim.max_substep).ceil() as u32).clamp(1, 64);
    let h = dt / n_sub as f32;
    let inv_h = n_sub as f32 / dt;
    let mut v = Vec3A::from(ch.linear_velocity_world);
    let mut w = Vec3A::from(ch.angular_velocity_world);
    let mut acc = Accumulated::start(&frames, &state.wheels, ch);
    if let Some(kind) = steered.by {
        acc.arcade_hits[kind.index()] = true;
        acc.arcade_steer = steered.added;
    }
    let anchor_rate = anchor::rate(h);
    for _ in 0..n_sub {
        let cx = Substep::new(spec, &body, &frames, h);
        // 1. Aero, then the wheels' vertical motion: tyres, springs, dampers, bars, bump stops.
        let (mut vp, mut wp, drag) = aero::predict(&cx, v, w, gravity, &mut acc);
        let susp = vertical::vertical_stage(
            &cx,
            &state.wheels,
            &acc.ground_offset,
            &mut vp,
            &mut wp,
            &mut acc.imp_hp,
        );
        vertical::contact_loads(&cx, &susp, &mut acc);
        // Air control, while it acts, takes the place of the paper's airborne CoG drop (two
        // levellers would overshoot).
        let air = arcade.air > 0.0
            && arcade::air_control(
                &cx, &susp, arcade.air, &input, gravity, v, &mut wp, &mut acc,
            );
        if !air {
            aero::airborne_righting(&cx, &susp, gravity, &mut wp, &mut acc);
        }
        if righting {
            arcade::self_righting(&cx, arcade.righting, gravity, &mut wp, &mut acc);
        }
        if yaw_assist {
            let s = (arcade.drift, arcade.stability);
            let (target, pedals) = (arcade.drift_target, (input.throttle, input.handbrake));
            arcade::drift_assist(
                &cx,
                &susp,
                s,
                target,
                pedals,
                v,
                course_rate,
                &mut wp,
                &mut acc,
            );
        }
        acc.grounded_count = susp.count;

        // 2. Tyre kinematics, and the assists that read them.
        let mut spins = state.wheels.map(|ws| ws.spin);
        let (mut rows, couplings, peaks) =
            tyres::setup_rows(&cx, &susp, &spins, &dyn_grounds, (v, w), &mut acc);
        let throttle = assists::traction_control(spec, state, &input, h);
        let esc = assists::esc_torques(&cx, &input, v, w);

        // 3. Drivetrain, differentials, brakes.
        let mut dl = driveline::plan(&cx, state, &input, throttle, &rows, &mut spins, (v, w));
        acc.engine_torque = dl.plan.engine_torque;
        brakes::brakes(
            &cx,
            &input,
            &dl.plan,
            &esc,
            &susp,
            &mut rows,
            &peaks,
            (v, w),
        );

        // 4. Static anchor.
        anchor::stage(
            &cx,
            state,
            &dl.plan,
            &mut rows,
            acc.cog_offset,
            (v, w),
            anchor_rate,
        );

        // 5. Solve, from the last substep's tyre forces.
        let mut delta = [GroundDelta::default(); MAX_WHEELS];
        let ground = (&couplings, &mut delta, n_ground);
        solve::warm_start(
            &cx,
            &state.wheels,
            &mut rows,
            &dl.wm,
            ground,
            &mut spins,
            (&mut vp, &mut wp),
        );
        let mut clutch = state
            .drivetrain
            .clutch_row(&spec.powertrain, &dl.plan, h)
            .map(|(engine, cap)| driveline::ClutchRow::new(spec, &dl.plan, &dl.wm, engine, cap));
        let iterations = solve::run(
            spec,
            &mut rows,
            &mut clutch,
            &dl.wm,
            &mut spins,
            (&mut vp, &mut wp),
            (&couplings, &mut delta, n_ground),
        );
        if n_ground > 0 {
            ground::carry_grounds(&mut frames, &dyn_grounds, &mut delta);
        }
        differential::relock(
            &spec.powertrain.diffs,
            &mut dl.locks,
            &dl.lock_speed,
            &rows,
            &spins,
            &mut state.drivetrain,
        );
        acc.max_iterations = acc.max_iterations.max(iterations);
        let cx = Substep::new(spec, &body, &frames, h);

        // 6. Spins and engine.
        let tyre_force =
            tyres::finish_rows(&cx, &rows, &spins, &esc, (vp, wp), inv_h, state, &mut acc);
        let clutch = clutch.map(|c| (c.engine, c.imp.abs() < c.cap * assists::ON_THE_BOUND));
        state
            .drivetrain
            .finish(&spec.powertrain, &dl.plan, clutch, &spins, h);

        // 7. Weight transfer, then each wheel's travel.
        transfer::stage(&cx, tyre_force, drag, &mut wp, &mut acc);
        vertical::advance_travel(&cx, &susp, (vp, wp), &mut state.wheels, &mut acc);
        v = vp;
        w = wp;
        // A substep that ended in a value that is not finite (an input far outside anything
        // physical: a step of a second at 100 m/s into the ground) ends the step here: the next
        // substep's rows would be built from it. `keep_finite` then hands off nothing.
        if !(v.is_finite() && w.is_finite() && state::state_is_finite(state)) {
            break;
        }
    }

    guard::keep_finite((&mut v, &mut w), &mut acc, state, out);
    acc.write_forces(&body, &frames, sensed, (v, w), dt, out);
    state.handed_off = Some((out.linear_velocity_world, out.angular_velocity_world));
    let reading = acc.reading(spec, state);
    out.events = state.events.detect(&reading, dt);
    acc.write_telemetry(state, &body, v, n_sub, out);
    rest::enter_rest(
        state,
        out,
        &frames,
        sensed,
        engine_before,
        acc.assist_acted(),
        dt,
    );
}
