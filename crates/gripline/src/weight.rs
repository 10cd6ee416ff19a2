//! Static wheel loads and weight transfer (paper §4.4).
//!
//! Owns the static loads and the transfer formulas (eqs. 4.1.7–4.1.9). Must not apply them:
//! `step::transfer_stage` does.

/// Static load of one front and one rear wheel (N), paper eq. 4.1.7:
/// W_f = c/(b+c)·W/2, W_r = b/(b+c)·W/2.
///
/// ```
/// let [wf, wr] = gripline::weight::static_wheel_loads(10_000.0, 1.0, 1.5);
/// assert!((wf - 3000.0).abs() < 1e-3 && (wr - 2000.0).abs() < 1e-3);
/// ```
pub fn static_wheel_loads(weight: f32, b: f32, c: f32) -> [f32; 2] {
    let l = b + c;
    [c / l * weight * 0.5, b / l * weight * 0.5]
}

/// Longitudinal weight transfer ΔW_long (N), paper eq. 4.1.8: h/(b+c)·M·a, clamped to ±`max`.
///
/// `a_forward` is the forward acceleration (m/s²). Accelerating forward (positive) moves load to
/// the rear: each front wheel loses ΔW/2 and each rear wheel gains ΔW/2 (the paper's equation
/// has these signs garbled; ERRATA 6).
#[inline]
pub fn longitudinal_transfer(h: f32, wheelbase: f32, mass: f32, a_forward: f32, max: f32) -> f32 {
    (h / wheelbase * mass * a_forward).clamp(-max, max)
}

/// Lateral weight transfer of one axle ΔW_lat (N), paper eq. 4.1.9:
/// (a_x/G)·(W_1+W_2)·h/t, clamped to ±`max`.
///
/// `a_right` is the lateral acceleration toward the car's right (m/s²), `axle_load` the axle's
/// load W_1+W_2 after longitudinal transfer, `track` this axle's own track (ERRATA 3). A positive
/// result moves load from the right wheel to the left one: in a right-hand turn the acceleration
/// points right and the left (outer) wheels are loaded.
#[inline]
pub fn lateral_transfer(
    a_right: f32,
    gravity: f32,
    axle_load: f32,
    h: f32,
    track: f32,
    max: f32,
) -> f32 {
    if gravity <= 0.0 || !gravity.is_finite() {
        return 0.0;
    }
    (a_right / gravity * axle_load * h / track).clamp(-max, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_loads_by_hand() {
        // 1393 kg Boxster, b = 1.305, c = 1.111: W = 13665.3 N;
        // W_f = 1.111/2.416·13665.3/2 = 3141.9 N, W_r = 1.305/2.416·13665.3/2 = 3690.8 N.
        let [wf, wr] = static_wheel_loads(1393.0 * 9.81, 1.305, 1.111);
        assert!((wf - 3141.9).abs() < 0.5, "{wf}");
        assert!((wr - 3690.8).abs() < 0.5, "{wr}");
    }

    #[test]
    fn longitudinal_transfer_by_hand_and_clamped() {
        // h = 0.46, L = 2.416, M = 1393, a = 4 m/s²: 0.46/2.416·1393·4 = 1060.9 N to the rear.
        let d = longitudinal_transfer(0.46, 2.416, 1393.0, 4.0, 1.0e9);
        assert!((d - 1060.9).abs() < 0.5, "{d}");
        assert_eq!(
            longitudinal_transfer(0.46, 2.416, 1393.0, 4.0, 500.0),
            500.0
        );
        assert_eq!(
            longitudinal_transfer(0.46, 2.416, 1393.0, -40.0, 500.0),
            -500.0
        );
    }

    #[test]
    fn lateral_transfer_by_hand() {
        // Right turn, a = 0.8 g, axle load 6000 N, h = 0.5, t = 1.5: 0.8·6000·0.5/1.5 = 1600 N to the left.
        let d = lateral_transfer(0.8 * 9.81, 9.81, 6000.0, 0.5, 1.5, 1.0e9);
        assert!((d - 1600.0).abs() < 0.1, "{d}");
        assert_eq!(lateral_transfer(9.0, 9.81, 6000.0, 0.5, 1.5, 300.0), 300.0);
        assert_eq!(lateral_transfer(9.0, 0.0, 6000.0, 0.5, 1.5, 300.0), 0.0);
    }
}
