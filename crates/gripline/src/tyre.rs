//! Slip angles, slip ratios and the tyre's force curves (paper §3.1–3.2, and the combined-slip
//! tyre the paper leaves out: longitudinal force from slip ratio, combined with the lateral
//! force from slip angle inside one friction ellipse).

use crate::fastmath::atan;

/// Magic Formula pure-slip curve (Pacejka): D·sin(C·atan(B·x − E·(B·x − atan(B·x)))).
///
/// `x` is the slip (slip ratio, or slip angle in rad), B the stiffness factor, C the shape
/// factor, D the peak, E the curvature factor. B·C·D is the slope at zero slip.
///
/// ```
/// // At B·x = tan(π/(2C)) with E = 0 the curve peaks at D.
/// let (b, c, d) = (10.0f32, 1.6f32, 1.0f32);
/// let x = (std::f32::consts::PI / (2.0 * c)).tan() / b;
/// assert!((gripline::tyre::magic_formula(x, b, c, d, 0.0) - d).abs() < 1e-4);
/// ```
#[inline]
pub fn magic_formula(x: f32, b: f32, c: f32, d: f32, e: f32) -> f32 {
    let bx = b * x;
    d * libm::sinf(c * atan(bx - e * (bx - atan(bx))))
}

/// The shape of one of a tyre's force curves, normalised so that slip 1 is the peak and the
/// peak is 1: the model scales it by the peak slip and μ·W at the current load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CurveShape {
    /// Clamped linear (the paper's lateral model) instead of a Magic Formula.
    linear: bool,
    /// Magic Formula shape and curvature factors C and E.
    c: f32,
    e: f32,
    /// B·x at the peak: the root of y·(1 − E) + E·atan(y) = tan(π/(2C)).
    y_peak: f32,
    /// Slope of the normalised curve at zero slip (C·y_peak; 1 for the linear curve).
    slope0: f32,
}

impl CurveShape {
    /// The paper's clamped linear curve: the force grows with slip up to μ·W and stays there.
    pub(crate) fn linear() -> Self {
        Self {
            linear: true,
            c: 1.0,
            e: 0.0,
            y_peak: 1.0,
            slope0: 1.0,
        }
    }
    /// A Magic Formula curve with shape factor `c` (1..=1.9) and curvature `e` (< 1).
    pub(crate) fn magic(c: f32, e: f32) -> Self {
        // tan(π/2C) is infinite for C = 1 (no peak): cap it where the curve is within 0.3 % of
        // its asymptote.
        let t = libm::tanf((std::f32::consts::PI / (2.0 * c)).min(1.50));
        // y·(1 − E) + E·atan(y) = t is monotone in y for E < 1: Newton from y = t.
        let mut y = t;
        for _ in 0..30 {
            let f = y * (1.0 - e) + e * libm::atanf(y) - t;
            let df = (1.0 - e) + e / (1.0 + y * y);
            let step = f / df;
            y -= step;
            if step.abs() < 1e-7 * y.abs().max(1.0) {
                break;
            }
        }
        let y_peak = y.max(1e-3);
        Self {
            linear: false,
            c,
            e,
            y_peak,
            slope0: c * y_peak,
        }
    }
    /// Slip at the peak for a peak μ and a stiffness per unit load (the curve's slope at zero
    /// slip, per unit load): μ/k for the linear curve, y_peak·C·μ/k for a Magic Formula
    /// (B·C·D = k·W with D = μ·W).
    #[inline]
    pub(crate) fn peak_slip(&self, mu: f32, stiffness: f32) -> f32 {
        if self.linear {
            mu / stiffness
        } else {
            self.y_peak * self.c * mu / stiffness
        }
    }
    /// at(ρ)/ρ: the curve's secant, with its limit at ρ = 0.
    #[inline]
    pub(crate) fn secant(&self, rho: f32) -> f32 {
        if rho < 1e-4 {
            self.slope0
        } else {
            self.at(rho) / rho
        }
    }
    /// Force over peak force at a slip of `rho` peak slips (rho ≥ 0).
    #[inline]
    pub(crate) fn at(&self, rho: f32) -> f32 {
        if self.linear {
            return rho.min(1.0);
        }
        let y = self.y_peak * rho;
        crate::fastmath::sin_to_pi(self.c * atan(y - self.e * (y - atan(y))))
    }
    /// Whether this is the clamped linear curve.
    #[inline]
    pub(crate) fn is_linear(&self) -> bool {
        self.linear
    }
}

/// The tyre force of a combined slip, per unit load (N/N), along and across the wheel.
///
/// `kappa` is the slip ratio (positive driving), `tan_alpha` the tangent of the slip angle
/// (positive: the force pushes left), `kappa_peak` and `tan_alpha_peak` the pure-slip peaks,
/// `mu_long` and `mu_lat` the peak μ along and across. The slips are normalised by their
/// peaks into one combined slip ρ = |(κ/κ*, tan α/tan α*)|; each direction's force follows its
/// own pure curve at ρ, inside the friction ellipse. While the tyre grips (ρ ≤ 1) the force
/// points along the normalised slip; as it slides (ρ → 3) its direction turns to the slip
/// velocity's (κ, tan α), so a locked or spinning tyre pushes against its slide and keeps
/// little side grip.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn combined_force(
    long: &CurveShape,
    lat: &CurveShape,
    kappa: f32,
    tan_alpha: f32,
    kappa_peak: f32,
    tan_alpha_peak: f32,
    mu_long: f32,
    mu_lat: f32,
) -> (f32, f32) {
    let sx = kappa / kappa_peak;
    let sy = tan_alpha / tan_alpha_peak;
    let rho = (sx * sx + sy * sy).sqrt();
    if rho < 1e-9 {
        return (0.0, 0.0);
    }
    let inv_rho = 1.0 / rho;
    let fx = mu_long * long.at(rho) * sx * inv_rho;
    let fy = mu_lat * lat.at(rho) * sy * inv_rho;
    if rho <= 1.0 {
        return (fx, fy);
    }
    // Sliding: turn toward the slip velocity's direction, keeping the magnitude.
    let w = ((rho - 1.0) * 0.5).min(1.0);
    let mag = (fx * fx + fy * fy).sqrt();
    let vm = (kappa * kappa + tan_alpha * tan_alpha).sqrt();
    let (dx, dy) = (fx / mag, fy / mag);
    let (vx, vy) = (kappa / vm, tan_alpha / vm);
    let (bx, by) = (dx + (vx - dx) * w, dy + (vy - dy) * w);
    let bm = (bx * bx + by * by).sqrt();
    if bm < 1e-9 {
        return (fx, fy);
    }
    (mag * bx / bm, mag * by / bm)
}

/// Slip angle of a wheel (rad) from its contact-patch velocity in the wheel's own frame, positive
/// when the wheel points left of where it travels (so the force it makes pushes left).
///
/// This is paper eq. 3.1.1 written per wheel: for a wheel steered by δ on a body moving with
/// (V_fwd, V_left) and yaw rate ω, `v_forward` and `v_left` here are the wheel-frame components
/// of V + ω × r, and the result equals δ·sgn(V) − atan(V_left,wheel / |V_fwd,wheel|) for small
/// angles. Low-speed fix (ERRATA 2): the divisor never drops below `min_speed`, so the angle
/// stays finite at rest, when creeping and when yawing on the spot.
#[inline]
pub fn slip_angle(v_forward: f32, v_left: f32, min_speed: f32) -> f32 {
    -crate::fastmath::atan(v_left / v_forward.abs().max(min_speed))
}

/// The four slip angles (FL, FR, RL, RR) of a car in planar motion (rad), paper eq. 3.1.1 in
/// gripline's frame with a track per axle (ERRATA 3).
///
/// `v_forward`, `v_left`: body velocity at the centre of gravity (m/s); `yaw_rate`: positive
/// left (rad/s); `steer`: road-wheel angles, positive left (rad); b, c: centre of gravity to
/// front/rear axle (m); `tracks`: front and rear track (m).
///
/// ```
/// // Straight at 20 m/s with 0.05 rad of left steer and no yaw: the fronts see +0.05, rears 0.
/// let a = gripline::tyre::slip_angles(20.0, 0.0, 0.0, [0.05, 0.05, 0.0, 0.0], 1.2, 1.4, [1.5, 1.5], 0.5);
/// assert!((a[0] - 0.05).abs() < 1e-3 && a[2].abs() < 1e-6);
/// ```
#[allow(clippy::too_many_arguments)]
pub fn slip_angles(
    v_forward: f32,
    v_left: f32,
    yaw_rate: f32,
    steer: [f32; 4],
    b: f32,
    c: f32,
    tracks: [f32; 2],
    min_speed: f32,
) -> [f32; 4] {
    // Contact-point velocity v + ω × r with r = (x = ±t/2, z = −b or +c) and ω about +Y:
    // forward part V_fwd + ω·x (in a left turn the left wheel, x < 0, moves slower: the paper's
    // |V_z| − t·ω/2), left part V_left − ω·z (the front, z = −b, moves left: V_left + b·ω).
    let mut out = [0.0; 4];
    let pos = [
        (-tracks[0] * 0.5, -b),
        (tracks[0] * 0.5, -b),
        (-tracks[1] * 0.5, c),
        (tracks[1] * 0.5, c),
    ];
    for i in 0..4 {
        let (x, z) = pos[i];
        let vf = v_forward + yaw_rate * x;
        let vl = v_left - yaw_rate * z;
        let (s, co) = libm::sincosf(steer[i]);
        // Rotate into the wheel frame (heading turned left by δ).
        let wf = vf * co + vl * s;
        let wl = -vf * s + vl * co;
        out[i] = slip_angle(wf, wl, min_speed);
    }
    out
}

/// Lateral friction coefficient from slip angle, paper eq. 3.1.2 clamped at max grip:
/// clamp(α·C_cs, −μ, μ).
#[inline]
pub fn lateral_mu_linear(alpha: f32, cornering_stiffness: f32, max_grip: f32) -> f32 {
    (alpha * cornering_stiffness).clamp(-max_grip, max_grip)
}

/// Lateral friction coefficient of the Magic-Formula shape μ·sin(C·atan(B·α)) (B·C·μ = C_cs, so
/// its initial slope equals the linear model's).
#[inline]
pub fn lateral_mu_magic(alpha: f32, b: f32, c: f32, max_grip: f32) -> f32 {
    magic_formula(alpha, b, c, max_grip, 0.0)
}

/// Lateral force of a wheel (N, positive left), paper eq. 3.1.3: μ_wheel·W_wheel.
pub fn lateral_force(mu_wheel: f32, load: f32) -> f32 {
    mu_wheel * load
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slip_angles_by_hand() {
        // 20 m/s forward, 1 m/s to the left, yaw 0.2 rad/s left, no steer; b = 1.2, c = 1.4, t = 1.5/1.6.
        // FL: vf = 20 − 0.2·0.75 = 19.85, vl = 1 + 0.2·1.2 = 1.24 → α = −atan(1.24/19.85) = −0.062388
        // RR: vf = 20 + 0.2·0.8 = 20.16, vl = 1 − 0.2·1.4 = 0.72 → α = −atan(0.72/20.16) = −0.035699
        let a = slip_angles(20.0, 1.0, 0.2, [0.0; 4], 1.2, 1.4, [1.5, 1.6], 0.5);
        assert!((a[0] + 0.062388).abs() < 1e-5, "{}", a[0]);
        assert!((a[3] + 0.035699).abs() < 1e-5, "{}", a[3]);
        // Left and right differ because of the track (ERRATA 3 uses t_r for the rear).
        assert!(a[2] != a[3]);
    }

    #[test]
    fn paper_form_agrees_for_small_angles() {
        // Paper eq. 3.1.1 (gripline signs): α_11 = δ·sgn(V) − atan((V_left + b·ω)/(|V| − t_f·ω/2)).
        let (v, vl, w, d, b, t) = (25.0f32, 0.5f32, 0.1f32, 0.03f32, 1.3f32, 1.5f32);
        let paper = d - ((vl + b * w) / (v - t * w / 2.0)).atan();
        let ours = slip_angles(v, -vl, w, [d, d, 0.0, 0.0], b, 1.2, [t, t], 0.5)[0];
        // Our v_left argument is the body's left velocity; the paper's V_x is to the right, hence −vl.
        let paper_ours = d - ((-vl + b * w) / (v - t * w / 2.0)).atan();
        assert!(
            (ours - paper_ours).abs() < 2e-3,
            "{ours} vs {paper_ours} ({paper})"
        );
    }

    #[test]
    fn slip_angle_is_finite_at_rest_and_spinning_on_the_spot() {
        let a = slip_angles(0.0, 0.0, 0.0, [0.6; 4], 1.2, 1.4, [1.5, 1.5], 0.5);
        assert!(a.iter().all(|x| x.is_finite()));
        let spin = slip_angles(0.0, 0.0, 3.0, [0.0; 4], 1.2, 1.4, [1.5, 1.5], 0.5);
        assert!(spin
            .iter()
            .all(|x| x.is_finite() && x.abs() <= std::f32::consts::FRAC_PI_2));
        assert!(slip_angle(0.0, 0.0, 0.5) == 0.0);
    }

    #[test]
    fn lateral_force_below_and_above_the_clamp() {
        // C_cs = 15/rad, μ = 1.0, W = 4000 N. α = 0.03: 0.45·4000 = 1800 N. α = 0.2: clamped, 4000 N.
        assert!((lateral_force(lateral_mu_linear(0.03, 15.0, 1.0), 4000.0) - 1800.0).abs() < 1e-2);
        assert_eq!(
            lateral_force(lateral_mu_linear(0.2, 15.0, 1.0), 4000.0),
            4000.0
        );
        assert_eq!(
            lateral_force(lateral_mu_linear(-0.2, 15.0, 1.0), 4000.0),
            -4000.0
        );
    }

    #[test]
    fn magic_formula_has_the_same_slope_and_peak() {
        let (cs, mu, c) = (15.0, 1.0, 1.35);
        let b = cs / (mu * c);
        assert_eq!(
            lateral_mu_magic(0.05, b, c, mu),
            magic_formula(0.05, b, c, mu, 0.0)
        );
        let small = 1e-3;
        assert!((lateral_mu_magic(small, b, c, mu) / small - cs).abs() < 0.01);
        let peak = (0..2000)
            .map(|i| lateral_mu_magic(i as f32 * 1e-3, b, c, mu))
            .fold(0.0, f32::max);
        assert!((peak - mu).abs() < 1e-3);
        // Falls off past the peak: at 90° of slip, sin(C·π/2) = 0.853 of peak.
        assert!(
            (lateral_mu_magic(1.0e6, b, c, mu) - (c * std::f32::consts::FRAC_PI_2).sin()).abs()
                < 1e-3
        );
    }
}
