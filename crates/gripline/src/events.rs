//! What happened to a car in a step, as events a game hooks its sound and effects to: a gear
//! change, the limiter, a wheel locking or spinning, a tyre starting to slide, a landing, a
//! bump stop, an assist. Allocation-free: a fixed-capacity list in every [`StepOutput`]
//! (`StepOutput::events`).
//!
//! Each on/off pair has two thresholds (hysteresis), so nothing chatters at 60 Hz; each one-shot
//! event re-arms only after its condition has been clear for a while:
//!
//! | event | fires when | ends / re-arms when |
//! |---|---|---|
//! | [`CarEvent::GearChanged`] | the engaged gear differs from the last step's | — |
//! | [`CarEvent::Limiter`] | the rev limiter cuts | it has not cut for [`LIMITER_REARM_S`] |
//! | [`CarEvent::WheelLocked`] / [`CarEvent::WheelReleased`] | grounded, rolling at > [`LOCK_MIN_SPEED`] with ω·r under [`LOCK_ON`] of the ground's speed | ω·r over [`LOCK_OFF`] of it, below half the speed, or off the ground |
//! | [`CarEvent::WheelSpinning`] / [`CarEvent::WheelGripping`] | slip ratio over [`SPIN_ON`] with a slide speed over [`SLIDE_MIN_SPEED`] | slip ratio under [`SPIN_OFF`] or the slide speed under half of that, or off the ground |
//! | [`CarEvent::SlideStart`] / [`CarEvent::SlideStop`] | combined slip past the tyre's peak ([`SLIDE_ON`]) with a slide speed over [`SLIDE_MIN_SPEED`] | combined slip under [`SLIDE_OFF`] of the peak or the slide speed under half of that, or off the ground |
//! | [`CarEvent::Landed`] | a wheel touches the ground after [`AIR_MIN_S`] or more in the air, closing faster than [`LANDING_MIN_SPEED`] | — |
//! | [`CarEvent::BumpStop`] | the suspension reaches its bump stop (the rubber, or the last 1 cm of travel without one) compressing faster than [`BUMP_MIN_SPEED`] | the travel is back [`BUMP_REARM_M`] below it |
//! | [`CarEvent::Assist`] | ABS, traction or stability control, or an arcade assist acts | it has not acted for [`ASSIST_OFF_S`] (`active: false`) |
//!
//! [`StepOutput`]: crate::StepOutput
//!
//! Owns the event list and the hysteresis between steps (`EventState`). Must not change the
//! physics: it reads what the step measured.

use crate::drivetrain::Gear;
use crate::frame::Corner;

/// Lock: ω·r below this share of the ground's speed under the wheel...
pub const LOCK_ON: f32 = 0.1;
/// ...and released above this share.
pub const LOCK_OFF: f32 = 0.3;
/// A wheel locks only while the ground moves under it faster than this (m/s).
pub const LOCK_MIN_SPEED: f32 = 1.0;
/// Spinning: slip ratio above this...
pub const SPIN_ON: f32 = 0.3;
/// ...and gripping again below this.
pub const SPIN_OFF: f32 = 0.15;
/// Sliding: the combined slip in peak slips (1: at the tyre's peak) above this...
pub const SLIDE_ON: f32 = 1.0;
/// ...and gripping again below this.
pub const SLIDE_OFF: f32 = 0.8;
/// A tyre slides or spins only with the contact patch slipping over the road faster than this
/// (m/s); it stops below half of it.
pub const SLIDE_MIN_SPEED: f32 = 1.0;
/// A landing needs this long in the air first (s)...
pub const AIR_MIN_S: f32 = 0.1;
/// ...and the wheel closing on the ground faster than this (m/s).
pub const LANDING_MIN_SPEED: f32 = 0.3;
/// A bump stop hit needs the wheel compressing faster than this (m/s)...
pub const BUMP_MIN_SPEED: f32 = 0.3;
/// ...and re-arms when the travel is this far back below the stop (m).
pub const BUMP_REARM_M: f32 = 0.01;
/// The limiter event re-arms after the limiter has not cut for this long (s).
pub const LIMITER_REARM_S: f32 = 0.5;
/// An assist is reported inactive after it has not acted for this long (s).
pub const ASSIST_OFF_S: f32 = 0.2;
/// The most events one step reports; more are dropped (and counted in [`Events::dropped`]).
pub const MAX_EVENTS: usize = 32;

/// A driver assist: the car's own (ABS, traction and stability control) or an arcade one
/// ([`crate::spec::ArcadeSpec`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AssistKind {
    /// Anti-lock brakes.
    Abs,
    /// Traction control.
    Tcs,
    /// Stability control.
    Esc,
    /// Arcade air control: an attitude torque in flight.
    AirControl,
    /// Arcade self-righting: a roll torque that puts a car lying on its side or roof back on
    /// its wheels.
    SelfRighting,
    /// Arcade drift assist: a yaw torque that holds a power slide's body slip angle, and its
    /// counter-steer.
    Drift,
    /// Arcade stability: a yaw torque that catches a slide off the throttle.
    Stability,
    /// Arcade steering help: the front wheels kept within the tyres' peak slip of where the
    /// front axle travels (it limits the lock at speed and counter-steers a slide).
    SteeringHelp,
}

impl AssistKind {
    /// All of them, in a fixed order: the car's three, then the arcade ones.
    pub const ALL: [AssistKind; 8] = [
        AssistKind::Abs,
        AssistKind::Tcs,
        AssistKind::Esc,
        AssistKind::AirControl,
        AssistKind::SelfRighting,
        AssistKind::Drift,
        AssistKind::Stability,
        AssistKind::SteeringHelp,
    ];
    /// Its place in [`AssistKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// How many kinds of assist there are.
pub(crate) const ASSIST_KINDS: usize = AssistKind::ALL.len();

/// Something that happened in a step. See the [module docs](self) for what fires each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CarEvent {
    /// The engaged gear changed.
    GearChanged {
        /// The gear before.
        from: Gear,
        /// The gear now.
        to: Gear,
    },
    /// The rev limiter cut in.
    Limiter,
    /// A wheel locked under braking.
    WheelLocked {
        /// Which wheel.
        wheel: Corner,
    },
    /// A locked wheel turns again.
    WheelReleased {
        /// Which wheel.
        wheel: Corner,
    },
    /// A driven wheel spins up (wheelspin).
    WheelSpinning {
        /// Which wheel.
        wheel: Corner,
    },
    /// A spinning wheel grips again.
    WheelGripping {
        /// Which wheel.
        wheel: Corner,
    },
    /// A tyre went past its peak and slides (squeal, skid marks).
    SlideStart {
        /// Which wheel.
        wheel: Corner,
        /// How fast its contact patch slips over the road (m/s).
        slide_speed_m_s: f32,
    },
    /// A sliding tyre grips again.
    SlideStop {
        /// Which wheel.
        wheel: Corner,
    },
    /// A wheel touched down after time in the air.
    Landed {
        /// Which wheel.
        wheel: Corner,
        /// How fast it closed on the ground (m/s).
        impact_speed_m_s: f32,
    },
    /// A suspension reached its bump stop.
    BumpStop {
        /// Which wheel.
        wheel: Corner,
        /// How fast it was compressing (m/s).
        speed_m_s: f32,
    },
    /// An assist started (`active`) or stopped acting.
    Assist {
        /// Which assist.
        kind: AssistKind,
        /// Started (`true`) or stopped.
        active: bool,
    },
}

/// One step's events, in the order they were found (car-wide first, then per wheel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Events {
    list: [CarEvent; MAX_EVENTS],
    len: u8,
    dropped: u8,
}

impl Default for Events {
    fn default() -> Self {
        Self {
            list: [CarEvent::Limiter; MAX_EVENTS],
            len: 0,
            dropped: 0,
        }
    }
}

impl Events {
    /// The events, in order.
    pub fn iter(&self) -> impl Iterator<Item = &CarEvent> {
        self.list[..self.len as usize].iter()
    }
    /// How many there are.
    pub fn len(&self) -> usize {
        self.len as usize
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Events that did not fit in [`MAX_EVENTS`] (none in practice: a step finds at most 27).
    pub fn dropped(&self) -> usize {
        self.dropped as usize
    }
    fn push(&mut self, e: CarEvent) {
        if (self.len as usize) < MAX_EVENTS {
            self.list[self.len as usize] = e;
            self.len += 1;
        } else {
            self.dropped = self.dropped.saturating_add(1);
        }
    }
}

/// What the event detection remembers between steps (its hysteresis), in the car's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventState {
    started: bool,
    gear: Gear,
    limiter_armed: bool,
    limiter_quiet_s: f32,
    assist_on: [bool; ASSIST_KINDS],
    assist_quiet_s: [f32; ASSIST_KINDS],
    wheels: [WheelEvents; 4],
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct WheelEvents {
    locked: bool,
    spinning: bool,
    sliding: bool,
    air_s: f32,
    bump_armed: bool,
}

/// What one wheel did in the step, as the detection reads it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct WheelReading {
    pub grounded: bool,
    /// Speed of the ground under the wheel along its heading (m/s).
    pub ground_speed: f32,
    /// ω·r (m/s).
    pub rim_speed: f32,
    pub slip_ratio: f32,
    /// Combined slip in peak slips.
    pub combined_slip: f32,
    pub slide_speed: f32,
    /// How fast the wheel closed on the ground at the step's start (m/s), when grounded.
    pub approach_speed: f32,
    pub compression: f32,
    /// The suspension's compression rate, the faster of the step's start and end (a bump stop
    /// stops it within the step).
    pub compression_rate: f32,
    /// Where the bump stop starts (m of compression).
    pub bump_at: f32,
}

/// What the whole car did in the step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CarReading {
    pub gear: Gear,
    pub limiter: bool,
    /// Each assist acted this step, in [`AssistKind::ALL`]'s order.
    pub assists: [bool; ASSIST_KINDS],
    pub wheels: [WheelReading; 4],
}

impl EventState {
    /// Forgets everything (a reset car reports its gear again without an event).
    pub fn clear(&mut self) {
        *self = Self::default();
    }
    pub(crate) fn is_finite(&self) -> bool {
        self.limiter_quiet_s.is_finite()
            && self.assist_quiet_s.iter().all(|t| t.is_finite())
            && self.wheels.iter().all(|w| w.air_s.is_finite())
    }
    /// This step's events from what the car did, `dt` after the last.
    pub(crate) fn detect(&mut self, r: &CarReading, dt: f32) -> Events {
        let mut out = Events::default();
        if !self.started {
            self.started = true;
            self.gear = r.gear;
            self.limiter_armed = true;
            for w in &mut self.wheels {
                w.air_s = 0.0;
                w.bump_armed = true;
            }
        }
        if r.gear != self.gear {
            out.push(CarEvent::GearChanged {
                from: self.gear,
                to: r.gear,
            });
            self.gear = r.gear;
        }
        if r.limiter {
            self.limiter_quiet_s = 0.0;
            if self.limiter_armed {
                out.push(CarEvent::Limiter);
                self.limiter_armed = false;
            }
        } else {
            self.limiter_quiet_s = (self.limiter_quiet_s + dt).min(1.0e3);
            if self.limiter_quiet_s >= LIMITER_REARM_S {
                self.limiter_armed = true;
            }
        }
        for (k, kind) in AssistKind::ALL.into_iter().enumerate() {
            if r.assists[k] {
                self.assist_quiet_s[k] = 0.0;
                if !self.assist_on[k] {
                    self.assist_on[k] = true;
                    out.push(CarEvent::Assist { kind, active: true });
                }
            } else if self.assist_on[k] {
                self.assist_quiet_s[k] += dt;
                if self.assist_quiet_s[k] >= ASSIST_OFF_S {
                    self.assist_on[k] = false;
                    out.push(CarEvent::Assist {
                        kind,
                        active: false,
                    });
                }
            }
        }
        for wheel in Corner::ALL {
            let i = wheel.index();
            let w = &r.wheels[i];
            let s = &mut self.wheels[i];
            // Landing, before the air time restarts.
            if w.grounded {
                if s.air_s >= AIR_MIN_S && w.approach_speed > LANDING_MIN_SPEED {
                    out.push(CarEvent::Landed {
                        wheel,
                        impact_speed_m_s: w.approach_speed,
                    });
                }
                s.air_s = 0.0;
            } else {
                s.air_s = (s.air_s + dt).min(1.0e3);
            }
            let v = w.ground_speed.abs();
            let on = w.grounded;
            let locked = if s.locked {
                on && v > 0.5 * LOCK_MIN_SPEED && w.rim_speed.abs() < LOCK_OFF * v
            } else {
                on && v > LOCK_MIN_SPEED && w.rim_speed.abs() < LOCK_ON * v
            };
            let spinning = if s.spinning {
                on && w.slip_ratio > SPIN_OFF && w.slide_speed > 0.5 * SLIDE_MIN_SPEED
            } else {
                on && w.slip_ratio > SPIN_ON && w.slide_speed > SLIDE_MIN_SPEED
            };
            let sliding = if s.sliding {
                on && w.combined_slip > SLIDE_OFF && w.slide_speed > 0.5 * SLIDE_MIN_SPEED
            } else {
                on && w.combined_slip > SLIDE_ON && w.slide_speed > SLIDE_MIN_SPEED
            };
            let slide_start = CarEvent::SlideStart {
                wheel,
                slide_speed_m_s: w.slide_speed,
            };
            for (was, now, start, stop) in [
                (
                    &mut s.locked,
                    locked,
                    CarEvent::WheelLocked { wheel },
                    CarEvent::WheelReleased { wheel },
                ),
                (
                    &mut s.spinning,
                    spinning,
                    CarEvent::WheelSpinning { wheel },
                    CarEvent::WheelGripping { wheel },
                ),
                (
                    &mut s.sliding,
                    sliding,
                    slide_start,
                    CarEvent::SlideStop { wheel },
                ),
            ] {
                if now != *was {
                    *was = now;
                    out.push(if now { start } else { stop });
                }
            }
            if w.compression >= w.bump_at {
                if s.bump_armed && w.compression_rate > BUMP_MIN_SPEED {
                    out.push(CarEvent::BumpStop {
                        wheel,
                        speed_m_s: w.compression_rate,
                    });
                    s.bump_armed = false;
                }
            } else if w.compression < w.bump_at - BUMP_REARM_M {
                s.bump_armed = true;
            }
        }
        out
    }
}

crate::snapshot::snap_struct!(EventState {
    started,
    gear,
    limiter_armed,
    limiter_quiet_s,
    assist_on,
    assist_quiet_s,
    wheels
});
crate::snapshot::snap_struct!(WheelEvents {
    locked,
    spinning,
    sliding,
    air_s,
    bump_armed
});

// Only the events there are: the rest of the list is always the default's (a step's events
// start from `Events::default()`).
impl crate::snapshot::Snap for Events {
    fn put(&self, w: &mut Vec<u8>) {
        self.len.put(w);
        self.dropped.put(w);
        for e in self.iter() {
            e.put(w);
        }
    }
    fn take(r: &mut crate::snapshot::Reader<'_>) -> Result<Self, crate::snapshot::SnapshotError> {
        let mut out = Events {
            len: u8::take(r)?,
            dropped: u8::take(r)?,
            ..Events::default()
        };
        if out.len as usize > MAX_EVENTS {
            return Err(crate::snapshot::SnapshotError::Malformed { at: 0 });
        }
        for slot in &mut out.list[..out.len as usize] {
            *slot = CarEvent::take(r)?;
        }
        Ok(out)
    }
}
