//! Rigid-body relations of the paper: box inertia, net force and yaw torque, Newton's second law
//! and the velocity update (§2.5, §3.3).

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

/// Planar lateral forces of the four tyres and their steer angles, as the paper's §3.3 uses them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarTyreForces {
    /// Lateral force of each tyre in its own wheel frame, positive to the left (N).
    pub lateral: [f32; 4],
    /// Steer angle of each wheel, positive to the left (rad).
    pub steer: [f32; 4],
}

/// Net body-frame planar force (forward, left) from traction, resistances and the tyres' lateral
/// forces, paper eq. 3.1.4 in gripline's frame: the steered front tyres' lateral forces tilt with
/// their wheels, so part of them acts backwards (−F·sin δ) and part sideways (F·cos δ).
pub fn net_planar_force(longitudinal: f32, lateral_other: f32, t: &PlanarTyreForces) -> (f32, f32) {
    let mut fwd = longitudinal;
    let mut left = lateral_other;
    for i in 0..4 {
        fwd -= t.lateral[i] * t.steer[i].sin();
        left += t.lateral[i] * t.steer[i].cos();
    }
    (fwd, left)
}

/// Yaw torque about the centre of gravity (N·m, positive turns left), paper eq. 3.1.5 in
/// gripline's frame and with a track per axle: front lateral forces act b ahead of the centre,
/// rear ones c behind, and the rearward components of the steered front forces act at ±t_f/2.
pub fn yaw_torque(t: &PlanarTyreForces, b: f32, c: f32, track_front: f32) -> f32 {
    let (fl, fr) = (t.lateral[0], t.lateral[1]);
    let front = fl * t.steer[0].cos() + fr * t.steer[1].cos();
    let rear = t.lateral[2] + t.lateral[3];
    // A rearward force at the left wheel (x = −t/2) turns the car left; at the right wheel, right.
    let steer_couple = (fl * t.steer[0].sin() - fr * t.steer[1].sin()) * track_front * 0.5;
    front * b - rear * c + steer_couple
}

/// Linear acceleration from the net force, paper eq. 2.2.2: a = F/M.
pub fn linear_acceleration(force: Vec3, mass: f32) -> Vec3 {
    force / mass
}

/// Angular acceleration from body-frame torque, paper eq. 3.1.8: α = (T_x/I_x, T_y/I_y, T_z/I_z).
pub fn angular_acceleration(torque_body: Vec3, inertia: Vec3) -> Vec3 {
    torque_body / inertia
}

/// Explicit velocity update, paper eqs. 2.2.3 and 3.1.9: v = a·Δt + v₀.
pub fn integrate_velocity(v0: Vec3, acceleration: Vec3, dt: f32) -> Vec3 {
    acceleration * dt + v0
}

/// Position update, paper eq. 2.2.4: X = V·Δt + X₀.
pub fn integrate_position(x0: Vec3, v_world: Vec3, dt: f32) -> Vec3 {
    v_world * dt + x0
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

    #[test]
    fn yaw_torque_by_hand() {
        // 1000 N left on each front tyre (no steer), 800 N left on each rear: b = 1.2, c = 1.4.
        // T = 2000·1.2 − 1600·1.4 = 2400 − 2240 = 160 N·m (turns left).
        let t = PlanarTyreForces {
            lateral: [1000.0, 1000.0, 800.0, 800.0],
            steer: [0.0; 4],
        };
        assert!((yaw_torque(&t, 1.2, 1.4, 1.5) - 160.0).abs() < 1e-3);
        // With 0.2 rad of steer only on the left: the couple adds 1000·sin 0.2·0.75 = 149.0.
        let s = PlanarTyreForces {
            lateral: [1000.0, 0.0, 0.0, 0.0],
            steer: [0.2, 0.0, 0.0, 0.0],
        };
        let expect = 1000.0 * 0.2f32.cos() * 1.2 + 1000.0 * 0.2f32.sin() * 0.75;
        assert!((yaw_torque(&s, 1.2, 1.4, 1.5) - expect).abs() < 1e-3);
        let (fwd, left) = net_planar_force(500.0, 0.0, &s);
        assert!((fwd - (500.0 - 1000.0 * 0.2f32.sin())).abs() < 1e-3);
        assert!((left - 1000.0 * 0.2f32.cos()).abs() < 1e-3);
    }

    #[test]
    fn newton_and_euler_updates() {
        let a = linear_acceleration(Vec3::new(0.0, 0.0, -2800.0), 1400.0);
        assert_eq!(a, Vec3::new(0.0, 0.0, -2.0));
        let v = integrate_velocity(Vec3::new(0.0, 0.0, -10.0), a, 0.5);
        assert_eq!(v, Vec3::new(0.0, 0.0, -11.0));
        assert_eq!(
            integrate_position(Vec3::ZERO, v, 2.0),
            Vec3::new(0.0, 0.0, -22.0)
        );
        let alpha = angular_acceleration(Vec3::new(10.0, 20.0, 30.0), Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(alpha, Vec3::splat(10.0));
    }
}
