//! Spring–damper suspension found by one ray per wheel (paper §4.3).

/// Spring force (N), paper eq. 4.1.4: F_s = k·Δx, Δx the compression.
#[inline]
pub fn spring_force(stiffness: f32, compression: f32) -> f32 {
    stiffness * compression
}

/// Damper force (N), paper eq. 4.1.5: F_d = c·(V_point · U_point). `v_up` is the velocity of the
/// hard point along the suspension axis relative to the ground, positive when extending.
#[inline]
pub fn damper_force(damping: f32, v_up: f32) -> f32 {
    damping * v_up
}

/// Suspension force (N, pushing the body up), paper eq. 4.1.6: F = F_s − F_d.
#[inline]
pub fn suspension_force(spring: f32, damper: f32) -> f32 {
    spring - damper
}

/// Suspension length from a ray hit (m), paper §4.3: hit distance − wheel radius.
pub fn length_from_hit(hit_distance: f32, wheel_radius: f32) -> f32 {
    hit_distance - wheel_radius
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spring_damper_by_hand() {
        // k = 30 000 N/m compressed 0.1 m: 3000 N. c = 2000 N·s/m at 0.5 m/s extending: 1000 N.
        assert_eq!(spring_force(30_000.0, 0.1), 3000.0);
        assert_eq!(damper_force(2000.0, 0.5), 1000.0);
        // Extending reduces the push; compressing (v_up < 0) adds to it.
        assert_eq!(suspension_force(3000.0, damper_force(2000.0, 0.5)), 2000.0);
        assert_eq!(suspension_force(3000.0, damper_force(2000.0, -0.5)), 4000.0);
        // Ray hit 0.62 m below the hard point with 0.32 m wheels: 0.30 m of suspension.
        assert!((length_from_hit(0.62, 0.32) - 0.30).abs() < 1e-6);
    }
}
