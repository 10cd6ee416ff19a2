//! Validation: a [`CarSpec`] becomes a [`ValidCarSpec`] in SI units with every derived value
//! computed once, or a [`SpecError`] naming the field.

use glam::Vec3;

use crate::error::SpecError;
use crate::frame::{Axle, Corner};
use crate::spec::{
    CarSpec, DifferentialKind, DifferentialSpec, Layout, SuspensionSpec, TyreModel, TyreSpec,
};
use crate::tyre::CurveShape;

use crate::weight::static_wheel_loads;

/// Standard gravity (m/s²), used for the static loads the spring preload and ride frequency are derived from.
pub const STANDARD_GRAVITY: f32 = 9.81;

/// Default peak longitudinal μ over peak lateral μ: pDx1/pDy1 = 1.1739/1.0489 = 1.12 of the
/// ADAMS-handbook passenger-tyre Magic Formula set, the set the class values of the
/// longitudinal slip stiffness (pKx1) and shape factors (pCx1, pCy1) come from (Pacejka's
/// MF6.1 205/60R15 gives 1.19); see docs/sources.md.
pub const LONGITUDINAL_GRIP_RATIO: f32 = 1.12;

/// Bytes a car file may have at most; a larger file is not a car file.
pub const MAX_CAR_FILE_BYTES: usize = 1 << 20;

/// Engine speed conversion: rad/s per rpm.
pub const RAD_S_PER_RPM: f32 = std::f32::consts::PI / 30.0;

/// A car spec that passed validation, in SI units, with its derived values.
///
/// Built only by [`CarSpec::validate`]; to change a car, change its `CarSpec` and validate again
/// (cheap: no per-step cost).
///
/// ```
/// let car = gripline::CarSpec::default().validate()?;
/// // Static loads sum to the weight (paper eq. 4.1.7).
/// let sum: f32 = car.static_wheel_loads().iter().sum();
/// assert!((sum - car.mass() * 9.81).abs() < 1.0);
/// # Ok::<(), gripline::SpecError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ValidCarSpec {
    pub(crate) spec: CarSpec,
    pub(crate) mass: f32,
    /// 1 / mass.
    pub(crate) inv_mass: f32,
    /// Principal moments in the body frame: x = pitch, y = yaw, z = roll (kg·m²).
    pub(crate) inertia: Vec3,
    /// 1 / inertia, per axis (the step multiplies by it).
    pub(crate) inv_inertia: Vec3,
    pub(crate) b: f32,
    pub(crate) c: f32,
    pub(crate) cg_height: f32,
    pub(crate) max_long_transfer: f32,
    pub(crate) airborne_drop: f32,
    pub(crate) axles: [AxleModel; 2],
    pub(crate) hardpoints: [Vec3; 4],
    pub(crate) engine: EngineModel,
    pub(crate) gearbox: GearboxModel,
    pub(crate) drive_share: [f32; 4],
    pub(crate) brake_torque: [f32; 4],
    pub(crate) handbrake_torque: [f32; 4],
    /// ½·ρ·C_d·A or C_drag (kg/m): drag = −k·v·|v|.
    pub(crate) drag_k: f32,
    /// ½·ρ·C_L·A (kg/m): lift = k·v² along the body's up axis (negative: downforce).
    pub(crate) lift_k: f32,
    /// Share of the lift on the front axle.
    pub(crate) lift_front: f32,
    /// Differentials: front axle, rear axle, centre.
    pub(crate) diffs: [DiffModel; 3],
    pub(crate) assists: AssistModel,
    pub(crate) sim: SimModel,
}

/// Derived differential values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DiffModel {
    pub kind: DifferentialKind,
    /// Locking torque with no input torque (N·m).
    pub preload: f32,
    /// Locking torque per N·m of input torque, driving and coasting.
    pub power_lock: f32,
    pub coast_lock: f32,
}

/// Which assists the car has.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AssistModel {
    pub abs: bool,
    pub tcs: bool,
    pub esc: bool,
    /// Slip ratio ABS and TCS aim at; `None`: the tyre's peak.
    pub target_slip: Option<f32>,
}

/// How much further than a wheel at full droop its cast reaches (m): a falling car (6 m/s
/// after a 2 m drop) covers 0.21 m in a 1/30 s step, and the step must see the ground it will
/// touch (beyond full droop a contact carries no load).
pub const CAST_MARGIN_M: f32 = 0.3;

/// Derived per-axle values.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AxleModel {
    pub track: f32,
    pub radius: f32,
    /// 1 / radius (the step multiplies by it).
    pub inv_radius: f32,
    pub max_steer: f32,
    pub ackermann: f32,
    pub static_load: f32,
    pub spring: f32,
    pub bump_damping: f32,
    pub rebound_damping: f32,
    pub rest_length: f32,
    pub bump_travel: f32,
    pub droop_travel: f32,
    pub bump_stop: f32,
    /// Length of the rubber bump stop's progressive part, before full bump (m).
    pub bump_rubber: f32,
    /// The spring's push at rest: the static load less the unsprung weight (N).
    pub preload: f32,
    /// Unsprung mass of one corner (kg) and its inverse.
    pub unsprung: f32,
    pub inv_unsprung: f32,
    /// Corner mass over corner sprung mass: rows between a wheel and the body see the body
    /// as its sprung mass (its inverse mass and inertia scaled by this).
    pub sprung_scale: f32,
    /// Tyre radial stiffness (N/m) and damping (N·s/m), and its deflection at the static load (m).
    pub tyre_rate: f32,
    pub tyre_damping: f32,
    pub static_deflection: f32,
    pub max_lat_transfer: f32,
    /// Anti-roll bar rate at the wheel (N/m).
    pub anti_roll: f32,
    /// Spin inertia of one wheel (kg·m²) and its inverse.
    pub wheel_inertia: f32,
    pub inv_wheel_inertia: f32,
    pub tyre: TyreModelParams,
}

/// Derived tyre values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TyreModelParams {
    /// Peak lateral μ at the nominal load.
    pub mu: f32,
    /// Peak longitudinal μ over peak lateral μ.
    pub long_ratio: f32,
    /// Lateral stiffness per unit load (1/rad) and the lateral curve.
    pub cornering_stiffness: f32,
    pub lateral: CurveShape,
    /// Longitudinal stiffness per unit load (per unit slip ratio) and the longitudinal curve.
    pub long_stiffness: f32,
    pub longitudinal: CurveShape,
    pub pressure_pa: f32,
    pub model: TyreModel,
    /// Magic Formula shape factor C of the lateral curve (unused by the linear model).
    pub mf_c: f32,
    /// Load-sensitivity exponent and its reference load (N).
    pub load_sensitivity: f32,
    pub nominal_load: f32,
}

impl TyreModelParams {
    /// Peak μ at a load W (N): μ·(W/W₀)^s, before the surface factor.
    #[inline]
    pub fn mu_at(&self, load: f32) -> f32 {
        if self.load_sensitivity == 0.0 {
            return self.mu;
        }
        self.mu
            * crate::fastmath::powf(load.max(1.0) / self.nominal_load, self.load_sensitivity)
                .min(3.0)
    }
}

/// Derived engine values; speeds in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EngineModel {
    pub curve: Vec<(f32, f32)>,
    pub idle: f32,
    pub redline: f32,
    pub hysteresis: f32,
    pub launch: f32,
    pub brake_torque: f32,
    /// Rotating inertia (kg·m²) and its inverse.
    pub inertia: f32,
    pub inv_inertia: f32,
    /// Torque the clutch passes before it slips (N·m).
    pub clutch_torque: f32,
    pub anti_stall: bool,
    /// Highest torque of the curve (N·m).
    pub peak_torque: f32,
    pub cylinders: u32,
}

/// Derived gearbox values; speeds in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GearboxModel {
    pub ratios: Vec<f32>,
    pub reverse: f32,
    pub final_drive: f32,
    pub loss: f32,
    pub automatic: bool,
    pub upshift: f32,
    pub downshift: f32,
    pub part_throttle_scale: f32,
    pub shift_time: f32,
}

/// Derived numerical settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SimModel {
    pub max_substep: f32,
    pub static_speed: f32,
    pub slip_speed: f32,
    /// 1 / (slip_speed − static_speed): the static-to-sliding blend's scale.
    pub inv_blend_band: f32,
    pub iterations: u32,
    /// cos of the steepest contact slope a wheel stands on, and its tangent.
    pub cos_max_slope: f32,
    pub tan_max_slope: f32,
}

fn num(v: f32) -> String {
    format!("{v}")
}

fn finite(path: &str, v: f32) -> Result<f32, SpecError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::new(
            path,
            format!("{} is not a finite number", num(v)),
        ))
    }
}

fn positive(path: &str, v: f32) -> Result<f32, SpecError> {
    finite(path, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(SpecError::new(path, format!("{} must be positive", num(v))))
    }
}

fn non_negative(path: &str, v: f32) -> Result<f32, SpecError> {
    finite(path, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(SpecError::new(
            path,
            format!("{} must not be negative", num(v)),
        ))
    }
}

/// A positive value within what any road vehicle has, named as `what` in the error: it
/// catches a unit slip (grams for kilograms, millimetres for metres) before it gives a car that
/// validates but cannot drive.
fn plausible(path: &str, v: f32, lo: f32, hi: f32, what: &str) -> Result<f32, SpecError> {
    positive(path, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(SpecError::new(
            path,
            format!(
                "{} is not a plausible {what} ({} to {}; check the unit)",
                num(v),
                num(lo),
                num(hi)
            ),
        ))
    }
}

fn in_range(path: &str, v: f32, lo: f32, hi: f32) -> Result<f32, SpecError> {
    finite(path, v)?;
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(SpecError::new(
            path,
            format!("{} is outside {}..={}", num(v), num(lo), num(hi)),
        ))
    }
}

impl CarSpec {
    /// Checks every field and derives the SI model, or names the first bad field.
    ///
    /// ```
    /// let mut spec = gripline::CarSpec::default();
    /// spec.chassis.mass_kg = -5.0;
    /// let err = spec.validate().unwrap_err();
    /// assert_eq!(err.to_string(), "chassis.mass_kg: -5 must be positive");
    /// ```
    pub fn validate(&self) -> Result<ValidCarSpec, SpecError> {
        let s = self;
        if s.name.trim().is_empty() {
            return Err(SpecError::new("name", "must not be empty"));
        }
        let ch = &s.chassis;
        // From a kart with its driver to a loaded 40 t truck, and the body sizes between.
        let mass = plausible(
            "chassis.mass_kg",
            ch.mass_kg,
            50.0,
            60_000.0,
            "vehicle mass in kg",
        )?;
        let length = plausible(
            "chassis.length_m",
            ch.length_m,
            1.0,
            25.0,
            "body length in m",
        )?;
        let width = plausible("chassis.width_m", ch.width_m, 0.5, 3.0, "body width in m")?;
        let height = plausible(
            "chassis.height_m",
            ch.height_m,
            0.5,
            5.0,
            "body height in m",
        )?;
        let (b, c) = axle_positions(s)?;
        let cg_height = positive("chassis.cg_height_m", ch.cg_height_m)?;
        if cg_height >= height.max(0.0) + 1.0 {
            return Err(SpecError::new(
                "chassis.cg_height_m",
                format!(
                    "{} is far above the body height {}",
                    num(cg_height),
                    num(height)
                ),
            ));
        }
        // Paper eq. 3.1.7: the box inertia, overridable per axis.
        let box_i = crate::dynamics::box_inertia(mass, length, width, height);
        let inertia = Vec3::new(
            opt_positive("chassis.pitch_inertia_kg_m2", ch.pitch_inertia_kg_m2)?.unwrap_or(box_i.x),
            opt_positive("chassis.yaw_inertia_kg_m2", ch.yaw_inertia_kg_m2)?.unwrap_or(box_i.y),
            opt_positive("chassis.roll_inertia_kg_m2", ch.roll_inertia_kg_m2)?.unwrap_or(box_i.z),
        );
        let airborne_drop = non_negative("chassis.airborne_cg_drop_m", ch.airborne_cg_drop_m)?;

        let loads = static_wheel_loads(mass * STANDARD_GRAVITY, b, c);
        let max_long_transfer = opt_non_negative(
            "chassis.max_longitudinal_transfer_n",
            ch.max_longitudinal_transfer_n,
        )?
        .unwrap_or(f32::INFINITY);

        let front = axle_model(s, Axle::Front, loads[0])?;
        let rear = axle_model(s, Axle::Rear, loads[1])?;
        let axles = [front, rear];
        let mut hardpoints = [Vec3::ZERO; 4];
        for corner in Corner::ALL {
            let a = &axles[corner.axle().index()];
            // The hard point sits so that at rest (suspension at rest_length) the centre of gravity is
            // cg_height above the ground: y = radius + rest_length − h.
            let y = a.radius + a.rest_length - cg_height;
            let z = match corner.axle() {
                Axle::Front => -b,
                Axle::Rear => c,
            };
            hardpoints[corner.index()] = Vec3::new(corner.side() * a.track * 0.5, y, z);
        }

        let engine = engine_model(s)?;
        let layout = s.drivetrain.layout;
        let gearbox = gearbox_model(s, &engine, layout)?;
        let share = in_range(
            "drivetrain.front_torque_share",
            s.drivetrain.front_torque_share,
            0.0,
            1.0,
        )?;
        let (f, r) = match layout {
            Layout::Rwd => (0.0, 1.0),
            Layout::Fwd => (1.0, 0.0),
            Layout::Awd => (share, 1.0 - share),
        };
        let drive_share = [f * 0.5, f * 0.5, r * 0.5, r * 0.5];

        let br = &s.brakes;
        let max_brake = non_negative("brakes.max_torque_nm", br.max_torque_nm)?;
        let bias = in_range("brakes.front_bias", br.front_bias, 0.0, 1.0)?;
        let hand = non_negative("brakes.handbrake_torque_nm", br.handbrake_torque_nm)?;
        let brake_torque = [
            max_brake * bias * 0.5,
            max_brake * bias * 0.5,
            max_brake * (1.0 - bias) * 0.5,
            max_brake * (1.0 - bias) * 0.5,
        ];
        let handbrake_torque = [0.0, 0.0, hand * 0.5, hand * 0.5];

        let drag_k = drag_constant(s, width, height)?;
        let (lift_k, lift_front) = lift_constant(s, width, height)?;
        let diffs = [
            diff_model(
                "drivetrain.front_differential",
                &s.drivetrain.front_differential,
            )?,
            diff_model(
                "drivetrain.rear_differential",
                &s.drivetrain.rear_differential,
            )?,
            diff_model(
                "drivetrain.centre_differential",
                &s.drivetrain.centre_differential,
            )?,
        ];
        let assists = AssistModel {
            abs: s.assists.abs,
            tcs: s.assists.tcs,
            esc: s.assists.esc,
            target_slip: s
                .assists
                .target_slip
                .map(|v| in_range("assists.target_slip", v, 0.02, 0.5))
                .transpose()?,
        };
        let sim = sim_model(s)?;

        Ok(ValidCarSpec {
            spec: s.clone(),
            mass,
            inv_mass: 1.0 / mass,
            inertia,
            inv_inertia: inertia.recip(),
            b,
            c,
            cg_height,
            max_long_transfer,
            airborne_drop,
            axles,
            hardpoints,
            engine,
            gearbox,
            drive_share,
            brake_torque,
            handbrake_torque,
            drag_k,
            lift_k,
            lift_front,
            diffs,
            assists,
            sim,
        })
    }
}

fn opt_positive(path: &str, v: Option<f32>) -> Result<Option<f32>, SpecError> {
    v.map(|v| positive(path, v)).transpose()
}

fn opt_non_negative(path: &str, v: Option<f32>) -> Result<Option<f32>, SpecError> {
    v.map(|v| non_negative(path, v)).transpose()
}

fn axle_positions(s: &CarSpec) -> Result<(f32, f32), SpecError> {
    let ch = &s.chassis;
    let wb = opt_positive("chassis.wheelbase_m", ch.wheelbase_m)?;
    let b = opt_positive("chassis.cg_to_front_axle_m", ch.cg_to_front_axle_m)?;
    let c = opt_positive("chassis.cg_to_rear_axle_m", ch.cg_to_rear_axle_m)?;
    let f = ch
        .front_weight_fraction
        .map(|f| {
            finite("chassis.front_weight_fraction", f)?;
            if f > 0.0 && f < 1.0 {
                Ok(f)
            } else {
                Err(SpecError::new(
                    "chassis.front_weight_fraction",
                    format!("{} must be between 0 and 1", num(f)),
                ))
            }
        })
        .transpose()?;
    if f.is_some() && (b.is_some() || c.is_some()) {
        return Err(SpecError::new(
            "chassis.front_weight_fraction",
            "is given together with cg_to_front_axle_m or cg_to_rear_axle_m; give one or the other",
        ));
    }
    match (wb, b, c, f) {
        (wb, Some(b), Some(c), None) => {
            if let Some(wb) = wb {
                if (b + c - wb).abs() > 0.005 {
                    return Err(SpecError::new(
                        "chassis.wheelbase_m",
                        format!(
                            "{} does not equal cg_to_front_axle_m + cg_to_rear_axle_m = {}",
                            num(wb),
                            num(b + c)
                        ),
                    ));
                }
            }
            Ok((b, c))
        }
        (Some(wb), Some(b), None, None) => {
            if b >= wb {
                return Err(SpecError::new(
                    "chassis.cg_to_front_axle_m",
                    format!("{} is not shorter than the wheelbase {}", num(b), num(wb)),
                ));
            }
            Ok((b, wb - b))
        }
        (Some(wb), None, Some(c), None) => {
            if c >= wb {
                return Err(SpecError::new(
                    "chassis.cg_to_rear_axle_m",
                    format!("{} is not shorter than the wheelbase {}", num(c), num(wb)),
                ));
            }
            Ok((wb - c, c))
        }
        // W_f = c/L·W, so the front weight fraction is c/L.
        (Some(wb), None, None, Some(f)) => Ok(((1.0 - f) * wb, f * wb)),
        _ => Err(SpecError::new(
            "chassis",
            "needs cg_to_front_axle_m and cg_to_rear_axle_m, or wheelbase_m with one of them or with front_weight_fraction",
        )),
    }
}

fn axle_model(s: &CarSpec, axle: Axle, wheel_load: f32) -> Result<AxleModel, SpecError> {
    let name = axle.name();
    let a = match axle {
        Axle::Front => &s.axles.front,
        Axle::Rear => &s.axles.rear,
    };
    let p = |f: &str| format!("axles.{name}.{f}");
    let track = plausible(&p("track_m"), a.track_m, 0.5, 3.0, "track width in m")?;
    // A kart's 0.13 m wheel to a truck's 0.55 m; 1.2 m leaves room for anything on a road.
    let radius = plausible(
        &p("wheel_radius_m"),
        a.wheel_radius_m,
        0.1,
        1.2,
        "wheel radius in m",
    )?;
    let default_steer = if axle == Axle::Front { 35.0 } else { 0.0 };
    let max_steer_deg = a.max_steer_deg.unwrap_or(default_steer);
    let max_steer = in_range(&p("max_steer_deg"), max_steer_deg, 0.0, 60.0)?.to_radians();
    let ackermann = in_range(&p("ackermann"), a.ackermann, 0.0, 1.0)?;

    let sus: &SuspensionSpec = match axle {
        Axle::Front => &s.suspension.front,
        Axle::Rear => &s.suspension.rear,
    };
    let q = |f: &str| format!("suspension.{name}.{f}");
    let rest_length = positive(&q("rest_length_m"), sus.rest_length_m)?;
    let bump_travel = positive(&q("bump_travel_m"), sus.bump_travel_m)?;
    let droop_travel = positive(&q("droop_travel_m"), sus.droop_travel_m)?;
    if bump_travel >= rest_length {
        return Err(SpecError::new(
            q("bump_travel_m"),
            format!(
                "{} leaves no suspension length: it must be below rest_length_m {}",
                num(bump_travel),
                num(rest_length)
            ),
        ));
    }
    let corner_mass = wheel_load / STANDARD_GRAVITY;
    let spring = match (sus.spring_n_per_m, sus.ride_frequency_hz) {
        (Some(_), Some(_)) => {
            return Err(SpecError::new(
                q("ride_frequency_hz"),
                "is given together with spring_n_per_m; give one or the other",
            ))
        }
        (Some(k), None) => positive(&q("spring_n_per_m"), k)?,
        (None, Some(hz)) => {
            let hz = in_range(&q("ride_frequency_hz"), hz, 0.2, 10.0)?;
            corner_mass * (std::f32::consts::TAU * hz).powi(2)
        }
        (None, None) => {
            // parameters.md: generic road car, rear ≈ 12 % above front.
            let hz = if axle == Axle::Front { 1.2 } else { 1.35 };
            corner_mass * (std::f32::consts::TAU * hz).powi(2)
        }
    };
    let critical = 2.0 * (spring * corner_mass).sqrt();
    let (bump_damping, rebound_damping) = match (
        sus.bump_damping_n_s_per_m,
        sus.rebound_damping_n_s_per_m,
        sus.damping_ratio,
    ) {
        (None, None, Some(z)) => {
            let z = in_range(&q("damping_ratio"), z, 0.0, 2.0)?;
            (z * critical * 2.0 / 3.0, z * critical * 4.0 / 3.0)
        }
        (Some(bd), Some(rd), None) => (
            non_negative(&q("bump_damping_n_s_per_m"), bd)?,
            non_negative(&q("rebound_damping_n_s_per_m"), rd)?,
        ),
        (None, None, None) => (0.3 * critical * 2.0 / 3.0, 0.3 * critical * 4.0 / 3.0),
        (_, _, Some(_)) => {
            return Err(SpecError::new(
                q("damping_ratio"),
                "is given together with a damping rate; give the ratio or both rates",
            ))
        }
        (Some(_), None, None) => {
            return Err(SpecError::new(
                q("rebound_damping_n_s_per_m"),
                "is missing: bump_damping_n_s_per_m needs its rebound partner",
            ))
        }
        (None, Some(_), None) => {
            return Err(SpecError::new(
                q("bump_damping_n_s_per_m"),
                "is missing: rebound_damping_n_s_per_m needs its bump partner",
            ))
        }
    };
    let max_lat_transfer =
        opt_non_negative(&q("max_lateral_transfer_n"), sus.max_lateral_transfer_n)?
            .unwrap_or(f32::INFINITY);
    let anti_roll = non_negative(&q("anti_roll_bar_n_per_m"), sus.anti_roll_bar_n_per_m)?;
    let wheel_inertia = opt_positive(&p("wheel_inertia_kg_m2"), a.wheel_inertia_kg_m2)?
        .unwrap_or(12.5 * radius * radius);
    let bump_stop =
        opt_non_negative(&q("bump_stop_n_per_m"), sus.bump_stop_n_per_m)?.unwrap_or(10.0 * spring);
    let bump_rubber =
        opt_non_negative(&q("bump_rubber_m"), sus.bump_rubber_m)?.unwrap_or(0.3 * bump_travel);
    if bump_rubber > bump_travel {
        return Err(SpecError::new(
            q("bump_rubber_m"),
            format!(
                "{} is longer than the bump travel {}",
                num(bump_rubber),
                num(bump_travel)
            ),
        ));
    }
    // parameters.md: unsprung mass 30–50 kg per corner, about 10 % of a corner's mass in the
    // DOT/CommonRoad sets (33 kg of 275, 32 of 325, 40 of 425).
    let unsprung =
        opt_positive(&p("unsprung_mass_kg"), a.unsprung_mass_kg)?.unwrap_or(0.1 * corner_mass);
    if unsprung > 0.5 * corner_mass {
        return Err(SpecError::new(
            p("unsprung_mass_kg"),
            format!(
                "{} is more than half of the corner's mass {}",
                num(unsprung),
                num(corner_mass)
            ),
        ));
    }

    let tyre: &TyreSpec = match axle {
        Axle::Front => &s.tyres.front,
        Axle::Rear => &s.tyres.rear,
    };
    let t = |f: &str| format!("tyres.{name}.{f}");
    let mu = in_range(&t("max_grip"), tyre.max_grip, 0.01, 5.0)?;
    let cs = in_range(
        &t("cornering_stiffness_per_rad"),
        tyre.cornering_stiffness_per_rad,
        0.1,
        100.0,
    )?;
    let pressure = in_range(&t("pressure_bar"), tyre.pressure_bar, 0.3, 20.0)?;
    let mf_c = in_range(&t("shape_factor"), tyre.shape_factor, 1.0, 1.9)?;
    let mf_e = in_range(&t("curvature"), tyre.curvature, -2.0, 0.9)?;
    let load_sensitivity = in_range(&t("load_sensitivity"), tyre.load_sensitivity, -0.6, 0.0)?;
    let nominal_load =
        opt_positive(&t("nominal_load_n"), tyre.nominal_load_n)?.unwrap_or(wheel_load);
    let long_mu = in_range(
        &t("longitudinal_grip"),
        tyre.longitudinal_grip
            .unwrap_or(LONGITUDINAL_GRIP_RATIO * mu),
        0.01,
        5.0,
    )?;
    let long_stiffness = in_range(
        &t("longitudinal_stiffness_per_unit_slip"),
        tyre.longitudinal_stiffness_per_unit_slip,
        1.0,
        200.0,
    )?;
    let long_c = in_range(
        &t("longitudinal_shape_factor"),
        tyre.longitudinal_shape_factor,
        1.0,
        1.9,
    )?;
    let long_e = in_range(
        &t("longitudinal_curvature"),
        tyre.longitudinal_curvature,
        -2.0,
        0.9,
    )?;
    // parameters.md: tyre vertical stiffness 150–250 kN/m, 190 kN/m typical.
    let tyre_rate = in_range(
        &t("radial_stiffness_n_per_m"),
        tyre.radial_stiffness_n_per_m.unwrap_or(190_000.0),
        10_000.0,
        5.0e6,
    )?;
    let tyre_damping = opt_non_negative(
        &t("radial_damping_n_s_per_m"),
        tyre.radial_damping_n_s_per_m,
    )?
    .unwrap_or(0.1 * (tyre_rate * unsprung).sqrt());
    let lateral = match tyre.model {
        TyreModel::Linear => CurveShape::linear(),
        TyreModel::MagicFormula => CurveShape::magic(mf_c, mf_e),
    };
    Ok(AxleModel {
        track,
        radius,
        inv_radius: 1.0 / radius,
        max_steer,
        ackermann,
        static_load: wheel_load,
        spring,
        bump_damping,
        rebound_damping,
        rest_length,
        bump_travel,
        droop_travel,
        bump_stop,
        bump_rubber,
        preload: wheel_load - unsprung * STANDARD_GRAVITY,
        unsprung,
        inv_unsprung: 1.0 / unsprung,
        sprung_scale: corner_mass / (corner_mass - unsprung),
        tyre_rate,
        tyre_damping,
        static_deflection: wheel_load / tyre_rate,
        max_lat_transfer,
        anti_roll,
        wheel_inertia,
        inv_wheel_inertia: 1.0 / wheel_inertia,
        tyre: TyreModelParams {
            mu,
            long_ratio: long_mu / mu,
            cornering_stiffness: cs,
            lateral,
            long_stiffness,
            longitudinal: CurveShape::magic(long_c, long_e),
            pressure_pa: pressure * 1.0e5,
            model: tyre.model,
            mf_c,
            load_sensitivity,
            nominal_load,
        },
    })
}

fn engine_model(s: &CarSpec) -> Result<EngineModel, SpecError> {
    let e = &s.engine;
    if e.torque_curve.len() < 2 {
        return Err(SpecError::new(
            "engine.torque_curve",
            format!("has {} point(s); it needs at least 2", e.torque_curve.len()),
        ));
    }
    let mut curve = Vec::with_capacity(e.torque_curve.len());
    let mut prev = f32::NEG_INFINITY;
    for (i, [rpm, nm]) in e.torque_curve.iter().copied().enumerate() {
        let path = format!("engine.torque_curve[{i}]");
        if !rpm.is_finite() || rpm < 0.0 {
            return Err(SpecError::new(
                path,
                format!("rpm {} must be a non-negative number", num(rpm)),
            ));
        }
        if !nm.is_finite() || nm < 0.0 {
            return Err(SpecError::new(
                path,
                format!("torque {} N·m must be a non-negative number", num(nm)),
            ));
        }
        if rpm <= prev {
            return Err(SpecError::new(
                path,
                format!(
                    "rpm {} is not above the previous point {}",
                    num(rpm),
                    num(prev)
                ),
            ));
        }
        prev = rpm;
        curve.push((rpm * RAD_S_PER_RPM, nm));
    }
    let first_rpm = e.torque_curve[0][0];
    let last_rpm = prev;
    let idle_rpm = positive("engine.idle_rpm", e.idle_rpm)?;
    let redline_rpm = e.redline_rpm.unwrap_or(last_rpm);
    positive("engine.redline_rpm", redline_rpm)?;
    if redline_rpm <= idle_rpm {
        return Err(SpecError::new(
            "engine.redline_rpm",
            format!(
                "{} is not above idle_rpm {}",
                num(redline_rpm),
                num(idle_rpm)
            ),
        ));
    }
    if redline_rpm > last_rpm + 1.0 {
        return Err(SpecError::new(
            "engine.redline_rpm",
            format!(
                "{} is beyond the torque curve's last point at {} rpm",
                num(redline_rpm),
                num(last_rpm)
            ),
        ));
    }
    if idle_rpm < first_rpm * 0.5 {
        return Err(SpecError::new(
            "engine.idle_rpm",
            format!(
                "{} is far below the torque curve's first point at {} rpm",
                num(idle_rpm),
                num(first_rpm)
            ),
        ));
    }
    let hyst = non_negative("engine.limiter_hysteresis_rpm", e.limiter_hysteresis_rpm)?;
    if hyst >= redline_rpm - idle_rpm {
        return Err(SpecError::new(
            "engine.limiter_hysteresis_rpm",
            format!("{} is not below redline − idle", num(hyst)),
        ));
    }
    let peak_rpm = e
        .torque_curve
        .iter()
        .fold((0.0f32, f32::NEG_INFINITY), |best, p| {
            if p[1] > best.1 {
                (p[0], p[1])
            } else {
                best
            }
        })
        .0;
    let launch_rpm = match e.launch_rpm {
        Some(l) => {
            let l = finite("engine.launch_rpm", l)?;
            if l < idle_rpm || l > redline_rpm {
                return Err(SpecError::new(
                    "engine.launch_rpm",
                    format!(
                        "{} is outside idle_rpm..=redline_rpm ({}..={})",
                        num(l),
                        num(idle_rpm),
                        num(redline_rpm)
                    ),
                ));
            }
            l
        }
        None => peak_rpm.clamp(idle_rpm, redline_rpm - hyst),
    };
    let brake = non_negative("engine.engine_brake_torque_nm", e.engine_brake_torque_nm)?;
    let inertia = in_range("engine.inertia_kg_m2", e.inertia_kg_m2, 0.01, 10.0)?;
    if !(1..=16).contains(&e.cylinders) {
        return Err(SpecError::new(
            "engine.cylinders",
            format!("{} is not an engine's: give 1 to 16 cylinders", e.cylinders),
        ));
    }
    let peak_torque = e.torque_curve.iter().map(|p| p[1]).fold(0.0f32, f32::max);
    let clutch_torque =
        opt_positive("engine.clutch_torque_nm", e.clutch_torque_nm)?.unwrap_or(1.5 * peak_torque);
    Ok(EngineModel {
        curve,
        idle: idle_rpm * RAD_S_PER_RPM,
        redline: redline_rpm * RAD_S_PER_RPM,
        hysteresis: hyst * RAD_S_PER_RPM,
        launch: launch_rpm * RAD_S_PER_RPM,
        brake_torque: brake,
        inertia,
        inv_inertia: 1.0 / inertia,
        clutch_torque,
        anti_stall: e.anti_stall,
        peak_torque,
        cylinders: e.cylinders,
    })
}

fn gearbox_model(
    s: &CarSpec,
    engine: &EngineModel,
    layout: Layout,
) -> Result<GearboxModel, SpecError> {
    let t = &s.transmission;
    if t.gear_ratios.is_empty() {
        return Err(SpecError::new(
            "transmission.gear_ratios",
            "is empty: it needs at least one forward gear",
        ));
    }
    if t.gear_ratios.len() > 32 {
        return Err(SpecError::new(
            "transmission.gear_ratios",
            format!(
                "has {} gears; at most 32 are supported",
                t.gear_ratios.len()
            ),
        ));
    }
    let mut prev = f32::INFINITY;
    for (i, &g) in t.gear_ratios.iter().enumerate() {
        let path = format!("transmission.gear_ratios[{i}]");
        positive(&path, g)?;
        if g >= prev {
            return Err(SpecError::new(
                path,
                format!("{} is not below the previous gear's {}", num(g), num(prev)),
            ));
        }
        prev = g;
    }
    let reverse = positive(
        "transmission.reverse_ratio",
        t.reverse_ratio.unwrap_or(t.gear_ratios[0]),
    )?;
    let final_drive = positive("transmission.final_drive", t.final_drive)?;
    let default_loss = match layout {
        Layout::Fwd => 0.10,
        Layout::Rwd => 0.12,
        Layout::Awd => 0.17,
    };
    let loss = t.drivetrain_loss.unwrap_or(default_loss);
    finite("transmission.drivetrain_loss", loss)?;
    if !(0.0..1.0).contains(&loss) {
        return Err(SpecError::new(
            "transmission.drivetrain_loss",
            format!("{} must be at least 0 and below 1", num(loss)),
        ));
    }
    let rpm = |v: f32| v / RAD_S_PER_RPM;
    let up_rpm = t
        .upshift_rpm
        .unwrap_or(rpm(engine.redline) - rpm(engine.hysteresis));
    finite("transmission.upshift_rpm", up_rpm)?;
    if up_rpm > rpm(engine.redline) + 0.5 || up_rpm <= rpm(engine.idle) {
        return Err(SpecError::new(
            "transmission.upshift_rpm",
            format!(
                "{} is outside idle..=redline ({}..={})",
                num(up_rpm),
                num(rpm(engine.idle)),
                num(rpm(engine.redline))
            ),
        ));
    }
    let min_step = t
        .gear_ratios
        .windows(2)
        .map(|w| w[1] / w[0])
        .fold(1.0f32, f32::min);
    let down_rpm = t
        .downshift_rpm
        .unwrap_or((0.9 * up_rpm * min_step).max(rpm(engine.idle)));
    finite("transmission.downshift_rpm", down_rpm)?;
    if down_rpm >= up_rpm || down_rpm < 0.0 {
        return Err(SpecError::new(
            "transmission.downshift_rpm",
            format!(
                "{} must be below upshift_rpm {}",
                num(down_rpm),
                num(up_rpm)
            ),
        ));
    }
    let scale = in_range(
        "transmission.part_throttle_shift_scale",
        t.part_throttle_shift_scale,
        0.1,
        1.0,
    )?;
    let shift_time = in_range("transmission.shift_time_s", t.shift_time_s, 0.0, 5.0)?;
    Ok(GearboxModel {
        ratios: t.gear_ratios.clone(),
        reverse,
        final_drive,
        loss,
        automatic: t.automatic,
        upshift: up_rpm * RAD_S_PER_RPM,
        downshift: down_rpm * RAD_S_PER_RPM,
        part_throttle_scale: scale,
        shift_time,
    })
}

fn drag_constant(s: &CarSpec, width: f32, height: f32) -> Result<f32, SpecError> {
    let a = &s.aero;
    if let Some(k) = a.drag_constant_kg_per_m {
        if a.drag_coefficient.is_some()
            || a.frontal_area_m2.is_some()
            || a.air_density_kg_m3.is_some()
        {
            return Err(SpecError::new(
                "aero.drag_constant_kg_per_m",
                "is given together with drag_coefficient, frontal_area_m2 or air_density_kg_m3; use one form",
            ));
        }
        return non_negative("aero.drag_constant_kg_per_m", k);
    }
    let cd = non_negative("aero.drag_coefficient", a.drag_coefficient.unwrap_or(0.30))?;
    let (area, rho) = area_and_density(s, width, height)?;
    Ok(crate::forces::drag_constant(cd, area, rho))
}

/// Frontal area (m², default 0.85 × width × height) and air density (kg/m³, default 1.225).
fn area_and_density(s: &CarSpec, width: f32, height: f32) -> Result<(f32, f32), SpecError> {
    let a = &s.aero;
    let area = positive(
        "aero.frontal_area_m2",
        a.frontal_area_m2.unwrap_or(0.85 * width * height),
    )?;
    let rho = non_negative(
        "aero.air_density_kg_m3",
        a.air_density_kg_m3.unwrap_or(1.225),
    )?;
    Ok((area, rho))
}

fn lift_constant(s: &CarSpec, width: f32, height: f32) -> Result<(f32, f32), SpecError> {
    let a = &s.aero;
    let cl = in_range("aero.lift_coefficient", a.lift_coefficient, -5.0, 2.0)?;
    let share = in_range("aero.lift_front_share", a.lift_front_share, 0.0, 1.0)?;
    let (area, rho) = area_and_density(s, width, height)?;
    Ok((0.5 * rho * cl * area, share))
}

fn diff_model(path: &str, d: &DifferentialSpec) -> Result<DiffModel, SpecError> {
    let q = |f: &str| format!("{path}.{f}");
    Ok(DiffModel {
        kind: d.kind,
        preload: non_negative(&q("preload_nm"), d.preload_nm)?,
        power_lock: in_range(&q("power_lock"), d.power_lock, 0.0, 1.0)?,
        coast_lock: in_range(&q("coast_lock"), d.coast_lock, 0.0, 1.0)?,
    })
}

fn sim_model(s: &CarSpec) -> Result<SimModel, SpecError> {
    let m = &s.simulation;
    let max_substep = in_range("simulation.max_substep_s", m.max_substep_s, 1.0e-4, 0.1)?;
    let static_speed = in_range(
        "simulation.static_friction_speed_m_s",
        m.static_friction_speed_m_s,
        0.01,
        5.0,
    )?;
    let slip_speed = in_range("simulation.slip_speed_m_s", m.slip_speed_m_s, 0.05, 20.0)?;
    if slip_speed <= static_speed {
        return Err(SpecError::new(
            "simulation.slip_speed_m_s",
            format!(
                "{} is not above static_friction_speed_m_s {}",
                num(slip_speed),
                num(static_speed)
            ),
        ));
    }
    if m.solver_iterations == 0 || m.solver_iterations > 64 {
        return Err(SpecError::new(
            "simulation.solver_iterations",
            format!("{} is outside 1..=64", m.solver_iterations),
        ));
    }
    let slope = in_range(
        "simulation.max_contact_slope_deg",
        m.max_contact_slope_deg,
        10.0,
        89.0,
    )?
    .to_radians();
    Ok(SimModel {
        cos_max_slope: libm::cosf(slope),
        tan_max_slope: libm::tanf(slope),
        max_substep,
        static_speed,
        slip_speed,
        inv_blend_band: 1.0 / (slip_speed - static_speed),
        iterations: m.solver_iterations,
    })
}

impl ValidCarSpec {
    /// The spec this was validated from.
    pub fn spec(&self) -> &CarSpec {
        &self.spec
    }
    /// The car's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }
    /// Mass (kg).
    pub fn mass(&self) -> f32 {
        self.mass
    }
    /// Principal moments of inertia in the body frame (kg·m²): x = pitch, y = yaw, z = roll.
    pub fn inertia(&self) -> Vec3 {
        self.inertia
    }
    /// b: centre of gravity to front axle (m).
    pub fn cg_to_front_axle(&self) -> f32 {
        self.b
    }
    /// c: centre of gravity to rear axle (m).
    pub fn cg_to_rear_axle(&self) -> f32 {
        self.c
    }
    /// Wheelbase b + c (m).
    pub fn wheelbase(&self) -> f32 {
        self.b + self.c
    }
    /// Height of the centre of gravity above the ground at rest (m).
    pub fn cg_height(&self) -> f32 {
        self.cg_height
    }
    /// Track width of an axle (m).
    pub fn track(&self, axle: Axle) -> f32 {
        self.axles[axle.index()].track
    }
    /// Wheel radius at a corner (m).
    pub fn wheel_radius(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].radius
    }
    /// Suspension hard point of a corner in the body frame, relative to the centre of gravity (m).
    /// The wheel's ray starts here and points along the body's −Y.
    pub fn hardpoint(&self, corner: Corner) -> Vec3 {
        self.hardpoints[corner.index()]
    }
    /// Suspension length at rest (hard point to wheel centre) at a corner (m).
    pub fn rest_length(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].rest_length
    }
    /// Longest suspension length, at full droop (m).
    pub fn max_length(&self, corner: Corner) -> f32 {
        let a = &self.axles[corner.axle().index()];
        a.rest_length + a.droop_travel
    }
    /// Shortest suspension length, at the bump stop (m).
    pub fn min_length(&self, corner: Corner) -> f32 {
        let a = &self.axles[corner.axle().index()];
        a.rest_length - a.bump_travel
    }
    /// How far a wheel's ray reaches below its hard point (m): full droop + the tyre's free
    /// radius + [`CAST_MARGIN_M`], so ground the wheel meets within a step is sensed at its start.
    pub fn ray_length(&self, corner: Corner) -> f32 {
        self.max_length(corner) + self.free_radius(corner) + CAST_MARGIN_M
    }
    /// How far a shape cast moves the wheel below its hard point (m): full droop +
    /// [`CAST_MARGIN_M`].
    pub fn cast_travel(&self, corner: Corner) -> f32 {
        self.max_length(corner) + CAST_MARGIN_M
    }
    /// Radius of a corner's tyre with no load (m): the loaded radius plus its static deflection.
    pub fn free_radius(&self, corner: Corner) -> f32 {
        let a = &self.axles[corner.axle().index()];
        a.radius + a.static_deflection
    }
    /// Unsprung mass of one wheel of a corner (kg).
    pub fn unsprung_mass(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].unsprung
    }
    /// Radial stiffness of a corner's tyre (N/m).
    pub fn tyre_radial_stiffness(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].tyre_rate
    }
    /// Static load of one wheel on flat ground under standard gravity (N), paper eq. 4.1.7.
    pub fn static_wheel_loads(&self) -> [f32; 4] {
        let f = self.axles[0].static_load;
        let r = self.axles[1].static_load;
        [f, f, r, r]
    }
    /// Wheel rate of a corner's spring (N/m).
    pub fn spring_rate(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].spring
    }
    /// Peak tyre friction μ at a corner at the tyre's nominal load, before the surface factor.
    pub fn max_grip(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].tyre.mu
    }
    /// Peak tyre friction μ at a corner under a load (N), with load sensitivity.
    pub fn grip_at_load(&self, corner: Corner, load_n: f32) -> f32 {
        self.axles[corner.axle().index()].tyre.mu_at(load_n)
    }
    /// Slip ratio at the peak of a corner's longitudinal tyre curve under a load (N), on a
    /// surface of friction 1.
    pub fn peak_slip_ratio(&self, corner: Corner, load_n: f32) -> f32 {
        let t = &self.axles[corner.axle().index()].tyre;
        t.longitudinal
            .peak_slip(t.mu_at(load_n) * t.long_ratio, t.long_stiffness)
    }
    /// Pure-slip longitudinal tyre force of a corner (N) at a load (N) and slip ratio, on a
    /// surface of friction 1: the car's own tyre curve.
    pub fn tyre_force_longitudinal(&self, corner: Corner, load_n: f32, slip_ratio: f32) -> f32 {
        let t = &self.axles[corner.axle().index()].tyre;
        let mu = t.mu_at(load_n) * t.long_ratio;
        let kp = t.longitudinal.peak_slip(mu, t.long_stiffness);
        let ap = t.lateral.peak_slip(t.mu_at(load_n), t.cornering_stiffness);
        crate::tyre::combined_force(
            &t.longitudinal,
            &t.lateral,
            slip_ratio,
            0.0,
            kp,
            ap,
            mu,
            t.mu_at(load_n),
        )
        .0 * load_n
    }
    /// Pure-slip lateral tyre force of a corner (N) at a load (N) and slip angle (rad), on a
    /// surface of friction 1.
    pub fn tyre_force_lateral(&self, corner: Corner, load_n: f32, slip_angle_rad: f32) -> f32 {
        let t = &self.axles[corner.axle().index()].tyre;
        let mu = t.mu_at(load_n);
        let kp = t
            .longitudinal
            .peak_slip(mu * t.long_ratio, t.long_stiffness);
        let ap = t.lateral.peak_slip(mu, t.cornering_stiffness);
        crate::tyre::combined_force(
            &t.longitudinal,
            &t.lateral,
            0.0,
            libm::tanf(slip_angle_rad),
            kp,
            ap,
            mu * t.long_ratio,
            mu,
        )
        .1 * load_n
    }
    /// Peak longitudinal tyre friction μ at a corner under a load (N), with load sensitivity.
    pub fn longitudinal_grip_at_load(&self, corner: Corner, load_n: f32) -> f32 {
        let t = &self.axles[corner.axle().index()].tyre;
        t.mu_at(load_n) * t.long_ratio
    }
    /// Torque the clutch passes before it slips (N·m at the engine).
    pub fn clutch_torque(&self) -> f32 {
        self.engine.clutch_torque
    }
    /// Spin inertia of a corner's wheel (kg·m²).
    pub fn wheel_inertia(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].wheel_inertia
    }
    /// Rotating inertia of the engine (kg·m²).
    pub fn engine_inertia(&self) -> f32 {
        self.engine.inertia
    }
    /// Forward gear ratios.
    pub fn gear_ratios(&self) -> &[f32] {
        &self.gearbox.ratios
    }
    /// Final drive ratio.
    pub fn final_drive(&self) -> f32 {
        self.gearbox.final_drive
    }
    /// Drivetrain loss η.
    pub fn drivetrain_loss(&self) -> f32 {
        self.gearbox.loss
    }
    /// Rev limiter speed (rad/s).
    pub fn redline(&self) -> f32 {
        self.engine.redline
    }
    /// Number of cylinders (for an engine sound).
    pub fn cylinders(&self) -> u32 {
        self.engine.cylinders
    }
    /// Highest torque of the full-throttle curve (N·m).
    pub fn peak_torque(&self) -> f32 {
        self.engine.peak_torque
    }
    /// Idle speed (rad/s).
    pub fn idle(&self) -> f32 {
        self.engine.idle
    }
    /// Full-throttle upshift speed (rad/s).
    pub fn upshift_speed(&self) -> f32 {
        self.gearbox.upshift
    }
    /// Full-throttle engine torque at an engine speed (N·m), from the torque curve.
    pub fn engine_torque(&self, engine_speed_rad_s: f32) -> f32 {
        crate::engine::torque_at(&self.engine.curve, engine_speed_rad_s)
    }
    /// Torque-curve points as (rad/s, N·m).
    pub fn torque_curve(&self) -> &[(f32, f32)] {
        &self.engine.curve
    }
    /// Drag constant k of F = −k·v·|v| (kg/m): ½·ρ·C_d·A, or the lumped C_drag.
    pub fn drag_constant(&self) -> f32 {
        self.drag_k
    }
    /// Share of the drive torque each wheel receives.
    pub fn drive_share(&self) -> [f32; 4] {
        self.drive_share
    }
    /// Brake torque of each wheel at full pedal (N·m).
    pub fn brake_torque(&self) -> [f32; 4] {
        self.brake_torque
    }
    /// Handbrake torque of each wheel (N·m).
    pub fn handbrake_torque(&self) -> [f32; 4] {
        self.handbrake_torque
    }
    /// Tyre pressure at a corner (Pa).
    pub fn tyre_pressure(&self, corner: Corner) -> f32 {
        self.axles[corner.axle().index()].tyre.pressure_pa
    }
    /// Longest internal substep (s).
    pub fn max_substep(&self) -> f32 {
        self.sim.max_substep
    }
    /// Steady-state force balance on level ground at speed `v` (m/s) in forward gear index
    /// `gear` (0 = first) at full throttle (N): drive force (eqs. 4.1.1, 4.1.3, 2.1.3) minus
    /// rolling resistance at the static loads (eq. 2.1.7) and drag (eq. 2.1.8). `None` past the
    /// redline or for a gear the box does not have. Its zero is the drag-limited top speed.
    pub fn net_drive_force(&self, gear: usize, v: f32) -> Option<f32> {
        let ratio = self.gearbox.ratios.get(gear)? * self.gearbox.final_drive;
        let driven = Corner::ALL
            .into_iter()
            .find(|c| self.drive_share[c.index()] > 0.0)
            .unwrap_or(Corner::RearLeft);
        let r = self.wheel_radius(driven);
        let w = crate::engine::engine_speed_from_road(v, ratio, 1.0, r);
        if w > self.engine.redline {
            return None;
        }
        let drive =
            crate::engine::wheel_torque(self.engine_torque(w), ratio, 1.0, self.gearbox.loss, 1.0)
                / r;
        let loads = self.static_wheel_loads();
        let rr: f32 = Corner::ALL
            .iter()
            .map(|&c| {
                loads[c.index()]
                    * crate::forces::rolling_resistance_coefficient(self.tyre_pressure(c), v)
            })
            .sum();
        Some(drive - rr - self.drag_k * v * v)
    }
    /// Published figures from the car file, if any.
    pub fn published(&self) -> Option<&crate::spec::PublishedFigures> {
        self.spec.published.as_ref()
    }
}
