//! The paper's helper functions (§5.2), in gripline's frame, with glam types.

use glam::{Quat, Vec3};

/// A body-frame direction in world space (paper `TransformDirection`).
///
/// ```
/// use glam::{Quat, Vec3};
/// let yaw_left = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
/// let fwd = gripline::utils::local_to_world_direction(yaw_left, gripline::frame::FORWARD);
/// assert!((fwd - Vec3::NEG_X).length() < 1e-6); // facing −Z, a left turn faces −X
/// ```
pub fn local_to_world_direction(rotation: Quat, local_direction: Vec3) -> Vec3 {
    rotation * local_direction
}

/// A world direction in the body frame (paper `InverseTransformDirection`).
pub fn world_to_local_direction(rotation: Quat, world_direction: Vec3) -> Vec3 {
    rotation.inverse() * world_direction
}

/// A body-frame point in world space (paper `GetGlobalPosition`); `position` is the body origin.
pub fn local_to_world_point(position: Vec3, rotation: Quat, local_point: Vec3) -> Vec3 {
    position + rotation * local_point
}

/// Velocity of a world point fixed to a rigid body (paper `GetPointVelocity`):
/// v + ω × (p − centre of mass).
pub fn point_velocity(linear: Vec3, angular: Vec3, centre_of_mass: Vec3, point: Vec3) -> Vec3 {
    linear + angular.cross(point - centre_of_mass)
}

/// The component of `v` in the plane with normal `normal` (paper `ProjectOnPlane`); zero for a
/// zero or non-finite normal.
pub fn project_on_plane(v: Vec3, normal: Vec3) -> Vec3 {
    let n = normal.normalize_or_zero();
    if n == Vec3::ZERO {
        return Vec3::ZERO;
    }
    v - n * v.dot(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_round_trip() {
        let q = Quat::from_euler(glam::EulerRot::YXZ, 0.3, -0.2, 0.1);
        let v = Vec3::new(1.0, 2.0, 3.0);
        let back = world_to_local_direction(q, local_to_world_direction(q, v));
        assert!((back - v).length() < 1e-5);
        let p = local_to_world_point(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY, v);
        assert_eq!(p, Vec3::new(11.0, 2.0, 3.0));
    }

    #[test]
    fn point_velocity_of_a_spinning_body() {
        // ω = 2 rad/s about +Y, point 1 m to the right: v = ω × r = (0,2,0) × (1,0,0) = (0,0,−2).
        let v = point_velocity(Vec3::ZERO, Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, Vec3::X);
        assert!((v - Vec3::new(0.0, 0.0, -2.0)).length() < 1e-6);
    }

    #[test]
    fn projection_removes_the_normal_part() {
        let p = project_on_plane(Vec3::new(1.0, 5.0, 2.0), Vec3::new(0.0, 3.0, 0.0));
        assert_eq!(p, Vec3::new(1.0, 0.0, 2.0));
        assert_eq!(project_on_plane(Vec3::ONE, Vec3::ZERO), Vec3::ZERO);
        assert_eq!(
            project_on_plane(Vec3::ONE, Vec3::splat(f32::NAN)),
            Vec3::ZERO
        );
    }
}
