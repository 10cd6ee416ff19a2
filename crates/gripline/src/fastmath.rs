//! The few transcendental functions the step needs, as short polynomials.
//!
//! The step calls `atan` for every wheel's slip angle and `sin_cos` for every steered wheel in
//! every step; the platform's `libm` is an out-of-line call of 40–60 instructions for each and
//! its results differ between platforms. These are written out in plain arithmetic (so they
//! give the same bits wherever IEEE-754 `f32` arithmetic does, with no fused multiply–add),
//! inline, and are accurate far beyond what a tyre model can tell apart: `atan` to 1.2·10⁻⁵
//! rad, `sin_cos` to 10⁻⁶ on the steering range.
//!
//! Owns the step's polynomial functions (crate-private). Must not be used where a car file is
//! derived (that is `libm`'s, once per car).

/// Arc tangent (rad), absolute error below 1.2·10⁻⁵ (Abramowitz & Stegun 4.4.47 on [−1, 1],
/// and atan x = ±π/2 − atan(1/x) outside). NaN in, NaN out.
#[inline]
pub(crate) fn atan(x: f32) -> f32 {
    let ax = x.abs();
    let (t, outer) = if ax > 1.0 {
        (1.0 / ax, true)
    } else {
        (ax, false)
    };
    let t2 = t * t;
    let p = t
        * (0.999_866
            + t2 * (-0.330_299_5 + t2 * (0.180_141 + t2 * (-0.085_133 + t2 * 0.020_835_1))));
    let r = if outer {
        std::f32::consts::FRAC_PI_2 - p
    } else {
        p
    };
    if x < 0.0 {
        -r
    } else if x >= 0.0 {
        r
    } else {
        x
    }
}

/// (sin x, cos x) for |x| ≤ π/2 (absolute error below 10⁻⁶; Taylor series to x¹¹ and x¹²); the
/// argument is clamped to ±π/2 (road-wheel angles never come near it). NaN in, NaN out.
#[inline]
pub(crate) fn sin_cos(x: f32) -> (f32, f32) {
    let x = x.clamp(-std::f32::consts::FRAC_PI_2, std::f32::consts::FRAC_PI_2);
    let x2 = x * x;
    // Horner form of the Taylor series: 1/3!, 1/5!, … and 1/2!, 1/4!, … with alternating signs.
    let s = x
        * (1.0
            + x2 * (-1.666_666_7e-1
                + x2 * (8.333_333e-3
                    + x2 * (-1.984_127e-4 + x2 * (2.755_732e-6 + x2 * -2.505_210_8e-8)))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (4.166_666_8e-2
                + x2 * (-1.388_888_9e-3
                    + x2 * (2.480_158_7e-5 + x2 * (-2.755_732e-7 + x2 * 2.087_675_7e-9)))));
    (s, c)
}

/// e^y for |y| ≤ 80: y = n·ln 2 + t with |t| ≤ ln 2 / 2, e^t by its Taylor series to t⁶
/// (relative error below 2·10⁻⁷), 2ⁿ from the bits.
#[inline]
fn exp_bounded(y: f32) -> f32 {
    let y = y.clamp(-80.0, 80.0);
    // Round to nearest by a truncating cast (a call to `round` is not inlined on baseline x86-64).
    let k = y * std::f32::consts::LOG2_E;
    let n = (k + if k >= 0.0 { 0.5 } else { -0.5 }) as i32 as f32;
    // ln 2 in two parts (Cody–Waite), so n·ln 2 is exact for every n this range gives.
    let t = (y - n * 0.693_145_75) - n * 1.428_606_8e-6;
    let p = 1.0
        + t * (1.0
            + t * (0.5
                + t * (1.0 / 6.0 + t * (1.0 / 24.0 + t * (1.0 / 120.0 + t * (1.0 / 720.0))))));
    p * f32::from_bits(((n as i32 + 127) as u32) << 23)
}

/// e^y (relative error below 2·10⁻⁷ for |y| ≤ 80; clamped outside).
#[inline]
pub(crate) fn exp(y: f32) -> f32 {
    if y.is_nan() {
        return f32::NAN;
    }
    exp_bounded(y)
}

/// ln x for a positive finite x (absolute error below 10⁻⁶): the exponent from the float's
/// bits and ln of the mantissa in [√½, √2) by the atanh series 2·(t + t³/3 + t⁵/5 + t⁷/7),
/// t = (m − 1)/(m + 1). NaN for x ≤ 0 or a non-finite x.
#[inline]
pub(crate) fn ln(x: f32) -> f32 {
    if !(x > 0.0 && x.is_finite()) {
        return f32::NAN;
    }
    // Subnormals: scale up first.
    let (x, bias) = if x < f32::MIN_POSITIVE {
        (x * 16_777_216.0, -24.0)
    } else {
        (x, 0.0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 23) & 0xff) as i32 - 127;
    let mut m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    if m > std::f32::consts::SQRT_2 {
        m *= 0.5;
        e += 1;
    }
    let t = (m - 1.0) / (m + 1.0);
    let t2 = t * t;
    let ln_m = 2.0 * t * (1.0 + t2 * (1.0 / 3.0 + t2 * (0.2 + t2 * (1.0 / 7.0))));
    (e as f32 + bias) * std::f32::consts::LN_2 + ln_m
}

/// x^y for a positive x, as e^(y·ln x) (relative error below 10⁻⁵ for |y·ln x| ≤ 10).
#[inline]
pub(crate) fn powf(x: f32, y: f32) -> f32 {
    exp(y * ln(x))
}

/// sin(x) for |x| ≤ π by the polynomial of [`sin_cos`] (sin(π − x) = sin x).
#[inline]
pub(crate) fn sin_to_pi(x: f32) -> f32 {
    let ax = x.abs();
    let r = if ax > std::f32::consts::FRAC_PI_2 {
        std::f32::consts::PI - ax
    } else {
        ax
    };
    sin_cos(r).0.copysign(x)
}

/// `x` wrapped into [0, 2π) (for a wheel's visual rotation angle); 0 for a non-finite `x`.
#[inline]
pub(crate) fn wrap_angle(x: f32) -> f32 {
    const TAU: f32 = std::f32::consts::TAU;
    if !x.is_finite() {
        return 0.0;
    }
    let turns = x * (1.0 / TAU);
    if turns.abs() > 8.0e6 {
        return 0.0;
    }
    // floor by a truncating cast (exact for |turns| < 2²³).
    let t = turns as i32 as f32;
    let fl = if t > turns { t - 1.0 } else { t };
    let r = x - TAU * fl;
    if (0.0..TAU).contains(&r) {
        r
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn atan_is_within_1_2e_5_of_libm() {
        let x = 0.37f32;
        assert!((super::atan(x) - x.atan()).abs() < 1.2e-5);
    }

    #[test]
    fn sin_cos_is_within_1e_6_of_libm() {
        let (s, c) = super::sin_cos(0.61);
        assert!((s - 0.61f32.sin()).abs() < 1e-6 && (c - 0.61f32.cos()).abs() < 1e-6);
    }

    #[test]
    fn exp_is_within_3e_7_of_libm() {
        assert!((super::exp(-0.3) / (-0.3f32).exp() - 1.0).abs() < 3e-7);
    }

    #[test]
    fn ln_matches_libm() {
        assert!((super::ln(1.7) - 1.7f32.ln()).abs() < 1e-6);
    }

    #[test]
    fn powf_matches_libm() {
        assert!((super::powf(1.7, -0.2) / 1.7f32.powf(-0.2) - 1.0).abs() < 1e-5);
    }

    use super::*;

    #[test]
    fn atan_matches_libm_everywhere() {
        let mut worst = 0.0f32;
        for i in -200_000..=200_000 {
            let x = i as f32 * 1e-4 * (1.0 + (i as f32).abs() * 1e-4);
            worst = worst.max((atan(x) - x.atan()).abs());
        }
        assert!(worst < 1.2e-5, "{worst}");
        assert_eq!(atan(0.0), 0.0);
        assert!((atan(f32::INFINITY) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert!((atan(f32::NEG_INFINITY) + std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert!(atan(f32::NAN).is_nan());
        // Odd and monotonic.
        assert_eq!(atan(-0.3), -atan(0.3));
        let mut last = atan(-50.0);
        for i in -5000..5000 {
            let a = atan(i as f32 * 0.01);
            assert!(a >= last, "not monotonic at {}", i as f32 * 0.01);
            last = a;
        }
    }

    #[test]
    fn sin_cos_matches_libm_on_the_steering_range() {
        for i in -15_707..=15_707 {
            let x = i as f32 * 1e-4;
            let (s, c) = sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-6, "sin {x}");
            assert!((c - x.cos()).abs() < 1e-6, "cos {x}");
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert!(sin_cos(f32::NAN).0.is_nan());
        let (s, c) = sin_cos(10.0);
        assert!((s - 1.0).abs() < 1e-6 && c.abs() < 1e-6);
    }

    #[test]
    fn ln_and_powf_match_libm() {
        for i in 1..20_000 {
            let x = i as f32 * 1.0e-3;
            assert!((ln(x) - x.ln()).abs() < 1.5e-6, "ln {x}");
            let p = powf(x, -0.2);
            assert!((p / x.powf(-0.2) - 1.0).abs() < 1e-5, "powf {x}");
        }
        assert!((ln(1.0e-40) - 1.0e-40f32.ln()).abs() < 1e-4);
        assert!(ln(0.0).is_nan() && ln(-1.0).is_nan() && ln(f32::INFINITY).is_nan());
    }

    #[test]
    fn exp_matches_libm() {
        for i in -8000..8000 {
            let y = i as f32 * 0.01;
            let rel = (exp(y) as f64 / (y as f64).exp() - 1.0).abs();
            assert!(rel < 3e-7, "{y}: {rel}");
        }
        assert!(exp(f32::NAN).is_nan());
        assert!(exp(-1e9) >= 0.0 && exp(1e9).is_finite());
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        let tau = std::f32::consts::TAU;
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!((wrap_angle(tau + 0.5) - 0.5).abs() < 1e-6);
        assert!((wrap_angle(-0.5) - (tau - 0.5)).abs() < 1e-6);
        for x in [1e9f32, -1e9, 3.0e38, -1e-30, f32::NAN, f32::INFINITY] {
            let r = wrap_angle(x);
            assert!((0.0..tau).contains(&r), "{x} → {r}");
        }
    }
}
