//! Longitudinal forces of the paper's chapter 2: traction, braking, rolling resistance, drag.

use glam::Vec3;

/// Traction force of a wheel from its torque (N), paper eq. 2.1.3: F = T/r.
pub fn traction_force(wheel_torque: f32, wheel_radius: f32) -> f32 {
    wheel_torque / wheel_radius
}

/// Largest traction force a wheel can transmit (N), paper eq. 2.1.4: μ·W.
pub fn max_traction(mu: f32, load: f32) -> f32 {
    mu * load.max(0.0)
}

/// Traction limited by grip: eq. 2.1.3 clamped to ±eq. 2.1.4. Past the limit the wheel slips.
pub fn limited_traction(wheel_torque: f32, wheel_radius: f32, mu: f32, load: f32) -> f32 {
    let max = max_traction(mu, load);
    traction_force(wheel_torque, wheel_radius).clamp(-max, max)
}

/// Brake force (N), paper eq. 2.1.5: −sgn(V_z)·C_brake. At standstill the step holds the car
/// with up to this force instead (see `docs/paper.md`, §5.4).
pub fn brake_force(v_forward: f32, brake_force_max: f32) -> f32 {
    if v_forward == 0.0 {
        0.0
    } else {
        -v_forward.signum() * brake_force_max
    }
}

/// Rolling-resistance coefficient of a pneumatic tyre on a dry road, paper eq. 2.1.7:
/// 0.005 + (10⁵/P)·(0.01 + 0.0095·(0.036·V)²), P in Pa, V in m/s (0.036·V is km/h / 100).
#[inline]
pub fn rolling_resistance_coefficient(pressure_pa: f32, speed: f32) -> f32 {
    let v = 0.036 * speed;
    0.005 + (1.0e5 / pressure_pa) * (0.01 + 0.0095 * v * v)
}

/// Rolling resistance of a wheel (N), paper eq. 2.1.7: −sgn(V)·W·coefficient.
///
/// ```
/// // 4000 N at 2.3 bar and 100 km/h: 0.005 + (1/2.3)(0.01 + 0.0095) = 0.013478 → 53.9 N.
/// let f = gripline::forces::rolling_resistance(27.778, 4000.0, 2.3e5);
/// assert!((f + 53.9).abs() < 0.1);
/// ```
pub fn rolling_resistance(v: f32, load: f32, pressure_pa: f32) -> f32 {
    if v == 0.0 {
        return 0.0;
    }
    -v.signum() * load.max(0.0) * rolling_resistance_coefficient(pressure_pa, v.abs())
}

/// Drag constant ½·C_d·A·ρ (kg/m), so eq. 2.1.8 becomes eq. 2.1.9's C_drag.
pub fn drag_constant(cd: f32, area: f32, air_density: f32) -> f32 {
    0.5 * cd * area * air_density
}

/// Aerodynamic drag (N), paper eq. 2.1.8: −½·C_d·A·ρ·V·|V|.
pub fn drag(cd: f32, area: f32, air_density: f32, v: Vec3) -> Vec3 {
    lumped_drag(drag_constant(cd, area, air_density), v)
}

/// Aerodynamic drag with the lumped constant (N), paper eq. 2.1.9: −C_drag·V·|V|.
pub fn lumped_drag(c_drag: f32, v: Vec3) -> Vec3 {
    -c_drag * v * v.length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traction_and_its_limit() {
        // 2000 N·m at r = 0.32 m: 6250 N; μ = 1.0, W = 4000 N caps it at 4000 N.
        assert_eq!(traction_force(2000.0, 0.32), 6250.0);
        assert_eq!(limited_traction(2000.0, 0.32, 1.0, 4000.0), 4000.0);
        assert_eq!(limited_traction(-2000.0, 0.32, 1.0, 4000.0), -4000.0);
        assert_eq!(limited_traction(640.0, 0.32, 1.0, 4000.0), 2000.0);
        assert_eq!(max_traction(1.0, -5.0), 0.0);
    }

    #[test]
    fn brake_opposes_motion() {
        assert_eq!(brake_force(10.0, 5000.0), -5000.0);
        assert_eq!(brake_force(-3.0, 5000.0), 5000.0);
        assert_eq!(brake_force(0.0, 5000.0), 0.0);
    }

    #[test]
    fn rolling_resistance_by_hand() {
        // Engineering ToolBox table (parameters.md §4): 2.2 bar at 50 km/h gives 0.0106:
        // 0.005 + (1/2.2)·(0.01 + 0.0095·0.25) = 0.005 + 0.45455·0.012375 = 0.010625.
        let c = rolling_resistance_coefficient(2.2e5, 50.0 / 3.6);
        assert!((c - 0.010625).abs() < 1e-5, "{c}");
        // At rest, 3.0 bar: 0.005 + 0.01/3 = 0.008333 (table: 0.0083).
        assert!((rolling_resistance_coefficient(3.0e5, 0.0) - 0.0083333).abs() < 1e-6);
        // Force opposes motion: 3500 N at 2.5 bar, 130 km/h: 0.005 + 0.4·(0.01 + 0.0095·1.69) = 0.015422.
        let f = rolling_resistance(-130.0 / 3.6, 3500.0, 2.5e5);
        assert!((f - 3500.0 * 0.015422).abs() < 0.05, "{f}");
    }

    #[test]
    fn drag_by_hand() {
        // C_d 0.31, A 1.94 m², ρ 1.2, 50 m/s: ½·0.31·1.94·1.2·2500 = 902.1 N, backwards.
        let f = drag(0.31, 1.94, 1.2, Vec3::new(0.0, 0.0, -50.0));
        assert!((f.z - 902.1).abs() < 0.1, "{}", f.z);
        assert_eq!(f.x, 0.0);
        // Lumped: C_drag = 0.4257, at 30 m/s sideways: 0.4257·900 = 383.1 N.
        let g = lumped_drag(0.4257, Vec3::new(30.0, 0.0, 0.0));
        assert!((g.x + 383.13).abs() < 0.01);
    }
}
