//! The paper's box inertia (eq. 3.1.7, §3.3). Its net force, yaw torque and velocity update
//! (§2.5, §3.3) are the step's solve; their by-hand forms are test oracles (`tests/oracle`).
//!
//! Owns the one rigid-body formula the car file's derivation uses (box inertia). Must not hold step
//! code: the step's motion is `step.rs`'s solve.

use glam::Vec3;

/// Principal moments of inertia of a solid box (kg·m²), paper eq. 3.1.7, in gripline's body
/// frame: x = pitch (about the lateral axis) = m(h²+l²)/12, y = yaw = m(w²+l²)/12,
/// z = roll (about the longitudinal axis) = m(w²+h²)/12.
///
/// ```
/// let i = gripline::dynamics::box_inertia(1200.0, 4.0, 2.0, 1.0);
/// assert_eq!(i.y, 1200.0 * (4.0 + 16.0) / 12.0);
/// ```
pub fn box_inertia(mass: f32, length: f32, width: f32, height: f32) -> Vec3 {
    let k = mass / 12.0;
    Vec3::new(
        k * (height * height + length * length),
        k * (width * width + length * length),
        k * (width * width + height * height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_inertia_by_hand() {
        // 1393 kg, 4.321 × 1.781 × 1.290 m:
        // pitch = 1393/12·(1.290² + 4.321²) = 116.08·(1.6641 + 18.6710) = 2360.6
        // yaw   = 116.08·(3.1720 + 18.6710) = 2535.7
        // roll  = 116.08·(3.1720 + 1.6641) = 561.4
        let i = box_inertia(1393.0, 4.321, 1.781, 1.290);
        assert!((i.x - 2360.6).abs() < 1.0, "{}", i.x);
        assert!((i.y - 2535.7).abs() < 1.0, "{}", i.y);
        assert!((i.z - 561.4).abs() < 1.0, "{}", i.z);
    }
}
