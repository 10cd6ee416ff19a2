//! Spring–damper suspension found by one ray per wheel (paper §4.3).
//!
//! Owns the spring law (eq. 4.1.4) the step's vertical solve uses. Must not solve: the rows are
//! `step::vertical_stage`'s.

/// Spring force (N), paper eq. 4.1.4: F_s = k·Δx, Δx the compression.
#[inline]
pub fn spring_force(stiffness: f32, compression: f32) -> f32 {
    stiffness * compression
}
