//! What a step reports: [`StepOutput`] (the forces by what makes them, the pure torque, the
//! ground reactions, the hand-off velocities, the events) and its [`Telemetry`], and what the
//! substeps add up into them (`Accumulated`).
//!
//! Owns the output types and the step's accumulators. Must not compute physics: the stages
//! write into the accumulators, this module turns them into the output at the step's end.

use glam::{Vec3, Vec3A};

use super::frames::{Body, WheelFrame};
use super::io::{ChassisState, ForceAtPoint, Sensed};
use super::state::{CarState, WheelState};
use crate::drivetrain::Gear;
use crate::events::{AssistKind, CarReading, Events, WheelReading, ASSIST_KINDS};
use crate::frame::{MAX_AXLES, MAX_WHEELS};
use crate::input::DriverInput;
use crate::model::ValidCarSpec;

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
    pub lateral_transfer_n: [f32; MAX_AXLES],
    /// Aerodynamic lift on the car (N, negative: downforce).
    pub lift_n: f32,
    /// Wheels on the ground.
    pub grounded_wheels: u8,
    /// Substeps this step used.
    pub substeps: u32,
    /// Most solver iterations any substep needed (at most `simulation.solver_iterations`).
    pub solver_iterations: u32,
    /// Per-wheel values, in [`Corner`](crate::Corner) order.
    pub wheels: [WheelTelemetry; MAX_WHEELS],
    /// Faults met this step.
    pub faults: Faults,
    /// The arcade assists' torque on the body this step (N·m, world; the step's mean, part of
    /// [`StepOutput::torque_world`]): zero with the dial at 0 ([`crate::spec::ArcadeSpec`]).
    pub arcade_torque_nm: Vec3,
    /// Which arcade assists acted this step, and the steering they added.
    pub arcade: ArcadeTelemetry,
}

/// Which arcade assists acted in a step ([`crate::spec::ArcadeSpec`]); each also reports
/// [`CarEvent::Assist`](crate::CarEvent::Assist) when it starts and stops.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArcadeTelemetry {
    /// Air control turned the body in flight.
    pub air_control: bool,
    /// Self-righting rolled the body toward its wheels.
    pub self_righting: bool,
    /// Drift assist held a power slide (its yaw torque or its counter-steer).
    pub drift: bool,
    /// Stability caught a slide off the throttle.
    pub stability: bool,
    /// Steering help limited the lock or counter-steered.
    pub steering_help: bool,
    /// The road-wheel angle the arcade assists added to the driver's this step (rad, left
    /// positive; drift assist's counter-steer and steering help).
    pub steer_rad: f32,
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

/// The forces a step applies, by what makes them. World space; gravity excluded.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Forces {
    /// Suspension (spring, damper, bar, bump stop) and weight-transfer couple, at the hard points.
    pub suspension: [ForceAtPoint; MAX_WHEELS],
    /// Tyre forces at the contact patches (at the hard points for a wheel in the air: zero).
    pub tyres: [ForceAtPoint; MAX_WHEELS],
    /// Aerodynamic drag at the centre of gravity.
    pub drag: ForceAtPoint,
    /// Aerodynamic lift or downforce at the front and rear axles.
    pub lift: [ForceAtPoint; MAX_AXLES],
    /// The arcade assists' pure torque on the body (N·m, world; part of
    /// [`StepOutput::torque_world`]): zero with the dial at 0.
    pub arcade_torque: Vec3,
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
    /// What each wheel's contact takes from the ground, in [`Corner`](crate::Corner) order: the tyre's load
    /// along the ground normal plus its friction force, at the contact point (N). A host pushes
    /// the opposite onto a dynamic ground body; zero for a wheel off the ground.
    pub ground_reactions: [ForceAtPoint; MAX_WHEELS],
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

/// What the substeps of one step add up: impulses by what makes them (N·s), where the lift
/// acts, the wheels' telemetry and event readings, and the step's other reports. Started by
/// [`Accumulated::start`], written into the output at the step's end.
pub(super) struct Accumulated {
    /// Suspension (and weight-transfer couple) impulses at the hard points.
    pub imp_hp: [Vec3A; MAX_WHEELS],
    /// Tyre impulses at the contact patches.
    pub imp_tyre: [Vec3A; MAX_WHEELS],
    /// What each contact takes from the ground: load along the normal plus friction.
    pub imp_contact: [Vec3A; MAX_WHEELS],
    /// Aerodynamic drag.
    pub imp_drag: Vec3A,
    /// Aerodynamic lift at each axle.
    pub imp_lift: [Vec3A; MAX_AXLES],
    /// Where each axle's lift acts (relative to the centre of gravity).
    pub lift_points: [Vec3A; MAX_AXLES],
    /// Pure torque impulse: the weight-transfer couple and the airborne righting.
    pub imp_torque: Vec3A,
    /// How far each wheel's ground has moved along its cast within the step (m).
    pub ground_offset: [f32; MAX_WHEELS],
    /// Per-wheel telemetry as the substeps leave it.
    pub wheel_tel: [WheelTelemetry; MAX_WHEELS],
    /// For the event stream: how fast each grounded wheel closed on its ground at the step's
    /// start, and each suspension's rate then (a bump stop stops it within the step).
    pub readings: [WheelReading; MAX_WHEELS],
    /// Wheels on the ground in the last substep.
    pub grounded_count: u8,
    /// Body-frame acceleration from tyres and aero in the last substep (m/s²).
    pub accel_body: Vec3A,
    /// Longitudinal and per-axle lateral weight transfer (N) of the last substep.
    pub transfer: (f32, [f32; MAX_AXLES]),
    /// Net engine torque of the last substep (N·m).
    pub engine_torque: f32,
    /// Lift of the last substep (N).
    pub lift_total: f32,
    /// How far the centre of gravity has moved within the step (m).
    pub cog_offset: Vec3A,
    /// Most solver iterations a substep used.
    pub max_iterations: u32,
    /// ABS released a wheel's brake in some substep.
    pub abs_hits: [bool; MAX_WHEELS],
    /// Stability control braked a wheel in some substep.
    pub esc_hits: [bool; MAX_WHEELS],
    /// Traction control acted in some substep.
    pub tcs_hit: bool,
    /// The arcade assists' torque impulse (also in `imp_torque`).
    pub imp_arcade: Vec3A,
    /// Each arcade assist acted in some substep (or on the steering), in
    /// [`AssistKind::ALL`]'s order (the car's own three are the hits above).
    pub arcade_hits: [bool; ASSIST_KINDS],
    /// The road-wheel angle the arcade assists added to the driver's (rad, left positive).
    pub arcade_steer: f32,
}

impl Accumulated {
    /// Nothing added yet; each grounded wheel's approach speed and every suspension's rate at
    /// the step's start read for the events.
    pub fn start(
        frames: &[WheelFrame; MAX_WHEELS],
        wheels: &[WheelState; MAX_WHEELS],
        ch: &ChassisState,
    ) -> Self {
        let mut readings = [WheelReading::default(); MAX_WHEELS];
        for i in 0..MAX_WHEELS {
            let fr = &frames[i];
            readings[i].compression_rate = wheels[i].compression_rate;
            if fr.grounded {
                let v_hp = fr.hard_point_velocity(
                    Vec3A::from(ch.linear_velocity_world),
                    Vec3A::from(ch.angular_velocity_world),
                );
                readings[i].approach_speed = -(v_hp - fr.ground_v).dot(fr.normal);
            }
        }
        Self {
            imp_hp: [Vec3A::ZERO; MAX_WHEELS],
            imp_tyre: [Vec3A::ZERO; MAX_WHEELS],
            imp_contact: [Vec3A::ZERO; MAX_WHEELS],
            imp_drag: Vec3A::ZERO,
            imp_lift: [Vec3A::ZERO; MAX_AXLES],
            lift_points: [Vec3A::ZERO; MAX_AXLES],
            imp_torque: Vec3A::ZERO,
            ground_offset: [0.0; MAX_WHEELS],
            wheel_tel: [WheelTelemetry::default(); MAX_WHEELS],
            readings,
            grounded_count: 0,
            accel_body: Vec3A::ZERO,
            transfer: (0.0, [0.0; MAX_AXLES]),
            engine_torque: 0.0,
            lift_total: 0.0,
            cog_offset: Vec3A::ZERO,
            max_iterations: 0,
            abs_hits: [false; MAX_WHEELS],
            esc_hits: [false; MAX_WHEELS],
            tcs_hit: false,
            imp_arcade: Vec3A::ZERO,
            arcade_hits: [false; ASSIST_KINDS],
            arcade_steer: 0.0,
        }
    }

    /// Drops every force added (a step that ended in non-finite values hands off none).
    pub fn drop_forces(&mut self) {
        self.imp_hp = [Vec3A::ZERO; MAX_WHEELS];
        self.imp_tyre = [Vec3A::ZERO; MAX_WHEELS];
        self.imp_contact = [Vec3A::ZERO; MAX_WHEELS];
        self.imp_drag = Vec3A::ZERO;
        self.imp_lift = [Vec3A::ZERO; MAX_AXLES];
        self.imp_torque = Vec3A::ZERO;
    }

    /// Whether an assist acted on some wheel in the step.
    pub fn assist_acted(&self) -> bool {
        [self.abs_hits, self.esc_hits].iter().flatten().any(|&a| a)
            || self.tcs_hit
            || self.arcade_hits.iter().any(|&a| a)
    }

    /// The mean forces over the step, at their points, the pure torque and the velocities
    /// handed off (`v`, `w`), into `out`.
    pub fn write_forces(
        &self,
        body: &Body,
        frames: &[WheelFrame; MAX_WHEELS],
        sensed: &Sensed,
        (v, w): (Vec3A, Vec3A),
        dt: f32,
        out: &mut StepOutput,
    ) {
        let inv_dt = 1.0 / dt;
        let cog = body.cog;
        for i in 0..MAX_WHEELS {
            out.forces.suspension[i] = ForceAtPoint {
                force_world: (self.imp_hp[i] * inv_dt).into(),
                point_world: (cog + frames[i].r_hp).into(),
            };
            out.forces.tyres[i] = ForceAtPoint {
                force_world: (self.imp_tyre[i] * inv_dt).into(),
                point_world: (cog
                    + if frames[i].grounded {
                        frames[i].r_app
                    } else {
                        frames[i].r_hp
                    })
                .into(),
            };
        }
        for i in 0..MAX_WHEELS {
            if let (true, Some(c)) = (frames[i].grounded, sensed.contacts[i].as_ref()) {
                out.ground_reactions[i] = ForceAtPoint {
                    force_world: (self.imp_contact[i] * inv_dt).into(),
                    point_world: c.point_world,
                };
            }
        }
        out.forces.drag = ForceAtPoint {
            force_world: (self.imp_drag * inv_dt).into(),
            point_world: cog.into(),
        };
        for k in 0..MAX_AXLES {
            out.forces.lift[k] = ForceAtPoint {
                force_world: (self.imp_lift[k] * inv_dt).into(),
                point_world: (cog + self.lift_points[k]).into(),
            };
        }
        out.torque_world = (self.imp_torque * inv_dt).into();
        out.forces.arcade_torque = (self.imp_arcade * inv_dt).into();
        out.telemetry.arcade_torque_nm = out.forces.arcade_torque;
        let t = &mut out.telemetry.arcade;
        let hit = |k: AssistKind| self.arcade_hits[k.index()];
        *t = ArcadeTelemetry {
            air_control: hit(AssistKind::AirControl),
            self_righting: hit(AssistKind::SelfRighting),
            drift: hit(AssistKind::Drift),
            stability: hit(AssistKind::Stability),
            steering_help: hit(AssistKind::SteeringHelp),
            steer_rad: self.arcade_steer,
        };
        out.linear_velocity_world = v.into();
        out.angular_velocity_world = w.into();
    }

    /// What the event stream reads of this step: the gear, the limiter, the assists and each
    /// wheel (the assists' flags also go into the wheels' telemetry here).
    pub fn reading(&mut self, spec: &ValidCarSpec, state: &CarState) -> CarReading {
        for i in 0..MAX_WHEELS {
            self.wheel_tel[i].abs_active = self.abs_hits[i];
            self.wheel_tel[i].esc_active = self.esc_hits[i];
        }
        let mut reading = CarReading {
            gear: state.drivetrain.gear,
            limiter: state.drivetrain.limiter_cut,
            assists: {
                let mut a = self.arcade_hits;
                a[AssistKind::Abs.index()] = self.abs_hits.iter().any(|&a| a);
                a[AssistKind::Tcs.index()] = self.tcs_hit;
                a[AssistKind::Esc.index()] = self.esc_hits.iter().any(|&a| a);
                a
            },
            wheels: self.readings,
        };
        for i in 0..MAX_WHEELS {
            let a = &spec.axles[spec.axle_of[i]];
            let (t, ws, r) = (&self.wheel_tel[i], &state.wheels[i], &mut reading.wheels[i]);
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
        reading
    }

    /// The step's telemetry, into `out` (whose input and faults the step set at its start).
    pub fn write_telemetry(
        &self,
        state: &CarState,
        body: &Body,
        v: Vec3A,
        n_sub: u32,
        out: &mut StepOutput,
    ) {
        let t = &mut out.telemetry;
        t.speed_m_s = v.dot(body.fwd);
        let ds = &state.drivetrain;
        t.engine_speed_rad_s = ds.engine_speed;
        t.engine_torque_nm = self.engine_torque;
        t.engine_running = ds.running;
        t.gear = ds.gear;
        t.shifting = ds.shift_target.is_some();
        t.limiter = ds.limiter_cut;
        t.clutch_slipping = ds.clutch_slipping;
        t.tcs_active = self.tcs_hit;
        t.acceleration_body = self.accel_body.into();
        t.longitudinal_transfer_n = self.transfer.0;
        t.lateral_transfer_n = self.transfer.1;
        t.lift_n = self.lift_total;
        t.grounded_wheels = self.grounded_count;
        t.substeps = n_sub;
        t.solver_iterations = self.max_iterations;
        t.wheels = self.wheel_tel;
    }
}

crate::snapshot::snap_struct!(StepOutput {
    forces,
    torque_world,
    ground_reactions,
    events,
    linear_velocity_world,
    angular_velocity_world,
    telemetry
});
crate::snapshot::snap_struct!(Telemetry {
    speed_m_s,
    engine_speed_rad_s,
    engine_torque_nm,
    engine_running,
    gear,
    shifting,
    limiter,
    clutch_slipping,
    tcs_active,
    input,
    acceleration_body,
    longitudinal_transfer_n,
    lateral_transfer_n,
    lift_n,
    grounded_wheels,
    substeps,
    solver_iterations,
    wheels,
    faults,
    arcade_torque_nm,
    arcade
});
crate::snapshot::snap_struct!(ArcadeTelemetry {
    air_control,
    self_righting,
    drift,
    stability,
    steering_help,
    steer_rad
});
crate::snapshot::snap_struct!(WheelTelemetry {
    grounded,
    load_n,
    slip_angle_rad,
    slip_ratio,
    longitudinal_force_n,
    lateral_force_n,
    grip_used,
    compression_m,
    length_m,
    steer_rad,
    spin_rad_s,
    rotation_rad,
    sliding,
    locked,
    abs_active,
    esc_active,
    slide_speed_m_s,
    slip_power_w
});
crate::snapshot::snap_struct!(Faults {
    input,
    chassis,
    contact,
    dt,
    gravity
});
crate::snapshot::snap_struct!(Forces {
    suspension,
    tyres,
    drag,
    lift,
    arcade_torque
});
