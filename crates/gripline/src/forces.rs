//! The coefficients of the paper's chapter 2 the step's forces are made of: rolling resistance
//! (eq. 2.1.7) and the drag constant (eqs. 2.1.8–2.1.9). Traction and braking are the step's
//! solve; their by-hand forms are test oracles (`tests/oracle`).
//!
//! Owns the drag constant and the rolling-resistance coefficient the car file's derivation and the
//! step use. Must not hold a second version of a force the step computes.

/// Rolling-resistance coefficient of a pneumatic tyre on a dry road, paper eq. 2.1.7:
/// 0.005 + (10⁵/P)·(0.01 + 0.0095·(0.036·V)²), P in Pa, V in m/s (0.036·V is km/h / 100).
#[inline]
pub fn rolling_resistance_coefficient(pressure_pa: f32, speed: f32) -> f32 {
    let v = 0.036 * speed;
    0.005 + (1.0e5 / pressure_pa) * (0.01 + 0.0095 * v * v)
}

/// Drag constant ½·C_d·A·ρ (kg/m), so eq. 2.1.8 becomes eq. 2.1.9's C_drag.
pub fn drag_constant(cd: f32, area: f32, air_density: f32) -> f32 {
    0.5 * cd * area * air_density
}
