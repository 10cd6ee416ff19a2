//! Driver input: pedals and steering, independent of the time step.

/// Gear selector position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Selector {
    /// Forward; an automatic box shifts by itself (a manual one holds its gear).
    #[default]
    Drive,
    /// Reverse; engages below 1 m/s forward.
    Reverse,
    /// Neutral: no drive torque.
    Neutral,
    /// Park: neutral with the driven wheels held (up to their grip).
    Park,
    /// Hold forward gear n (1-based, clamped to the gearbox).
    Manual(u8),
}

/// What the driver does this step. Values are clamped to their range; NaN counts as 0 and is
/// reported as a fault in the telemetry.
///
/// ```
/// let input = gripline::DriverInput { throttle: 1.0, steer: 0.5, ..Default::default() };
/// assert_eq!(input.brake, 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriverInput {
    /// Accelerator pedal, 0..=1.
    pub throttle: f32,
    /// Brake pedal, 0..=1 (1 = the spec's full brake torque).
    pub brake: f32,
    /// Steering, −1..=1, positive turns left (the same sign as the road-wheel angle).
    pub steer: f32,
    /// Handbrake lever, 0..=1 (rear wheels).
    pub handbrake: f32,
    /// Gear selector.
    pub selector: Selector,
}

impl DriverInput {
    /// Clamped copy and whether anything was non-finite.
    pub(crate) fn sanitized(&self) -> (DriverInput, bool) {
        let bad = !(self.throttle.is_finite()
            && self.brake.is_finite()
            && self.steer.is_finite()
            && self.handbrake.is_finite());
        let c = |v: f32, lo: f32| if v.is_finite() { v.clamp(lo, 1.0) } else { 0.0 };
        (
            DriverInput {
                throttle: c(self.throttle, 0.0),
                brake: c(self.brake, 0.0),
                steer: c(self.steer, -1.0),
                handbrake: c(self.handbrake, 0.0),
                selector: self.selector,
            },
            bad,
        )
    }
}
