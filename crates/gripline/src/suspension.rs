//! Spring–damper suspension found by one ray per wheel (paper §4.3).

/// Spring force (N), paper eq. 4.1.4: F_s = k·Δx, Δx the compression.
#[inline]
pub fn spring_force(stiffness: f32, compression: f32) -> f32 {
    stiffness * compression
}
