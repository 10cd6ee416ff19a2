//! Saving and restoring a car: its whole runtime state ([`CarState`]) as a compact, versioned
//! byte form, for rollback netcode (restore a few frames back, re-simulate), replays and ghost
//! cars. A restored car's next steps are the uninterrupted car's, bit for bit: every value that
//! carries from one step to the next is in [`CarState`] (the engine and gearbox with their shift
//! timers and memory, the wheels' spins, travel and solver warm starts, the static anchor, the
//! rest state with the output it returns, the events' hysteresis), and the byte form keeps each
//! float's bits.
//!
//! ```
//! use gripline::sandbox::{Plane, Sandbox};
//! use gripline::{CarSpec, DriverInput};
//!
//! let mut sim = Sandbox::new(CarSpec::default().validate()?, Plane::default());
//! let input = DriverInput { throttle: 1.0, steer: 0.2, ..Default::default() };
//! let dt = 1.0 / 60.0;
//! for _ in 0..30 {
//!     sim.step(&input, dt);
//! }
//! // Save the car and its body (a host saves its own body, e.g. Rapier's).
//! let (saved, body) = (sim.car().save(), *sim.chassis());
//! for _ in 0..60 {
//!     sim.step(&input, dt);
//! }
//! let ahead = sim.state_hash();
//! // Back a second, and the same second again.
//! sim.car_mut().restore(&saved)?;
//! *sim.chassis_mut() = body;
//! for _ in 0..60 {
//!     sim.step(&input, dt);
//! }
//! assert_eq!(sim.state_hash(), ahead);
//! assert!(saved.len() <= 1024);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The byte form: the bytes `GLS` and the format number (2; 1 before the arcade assists had events), the state's fields in a
//! fixed order (floats as their IEEE bits, little-endian; an `Option` or an enum as a tag byte
//! then its value), and a 64-bit checksum of what came before ([`digest64`]). [`SNAPSHOT_VERSION`] changes
//! whenever that order does; an older or newer snapshot is refused with
//! [`SnapshotError::Version`], never misread. The spec is not in it: restore a snapshot into a
//! car of the same spec (a replay stores the car file's hash for that).

use glam::{Quat, Vec3, Vec3A};

use crate::drivetrain::Gear;
use crate::events::{AssistKind, CarEvent};
use crate::frame::Corner;
use crate::input::{Assists, DriverInput, Selector};
use crate::step::CarState;

/// The byte form's format number (its fourth byte, after `GLS`).
pub const SNAPSHOT_VERSION: u8 = 2;
/// The first three bytes of every snapshot.
const MAGIC: [u8; 3] = *b"GLS";

/// Why a snapshot could not be restored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SnapshotError {
    /// The bytes do not start with `GLS`: not a gripline snapshot.
    #[error("not a gripline snapshot (it does not start with GLS)")]
    NotASnapshot,
    /// A snapshot of another format (the byte after `GLS`).
    #[error("snapshot format {found}, this build reads format {SNAPSHOT_VERSION}")]
    Version {
        /// The format found.
        found: u8,
    },
    /// The checksum at the end does not match the bytes before it (a truncated, corrupted or
    /// hand-edited snapshot).
    #[error("the snapshot's checksum does not match its bytes (truncated or changed)")]
    Checksum,
    /// The bytes end before the state does, go on after it, or hold a value no state has (a
    /// tag out of range); `at` is the byte offset.
    #[error("the snapshot is malformed at byte {at}")]
    Malformed {
        /// Where.
        at: usize,
    },
}

/// FNV-1a, 64 bits, over `bytes` (Fowler, Noll, Vo): fast, dependency-free and the same on
/// every platform; it catches corruption, not tampering.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The snapshot's checksum: FNV-1a's step over 64-bit little-endian words instead of bytes
/// (the last word zero-padded, the length folded in at the end), eight times fewer of FNV's
/// multiplies for the same avalanche per word. Corruption, not tampering.
pub fn digest64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut chunks = bytes.chunks_exact(8);
    for c in &mut chunks {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        h = (h ^ u64::from_le_bytes(w)).wrapping_mul(0x0000_0100_0000_01b3);
        h ^= h >> 29;
    }
    let rest = chunks.remainder();
    let mut w = [0u8; 8];
    w[..rest.len()].copy_from_slice(rest);
    h = (h ^ u64::from_le_bytes(w)).wrapping_mul(0x0000_0100_0000_01b3);
    h ^= h >> 29;
    (h ^ bytes.len() as u64).wrapping_mul(0x0000_0100_0000_01b3)
}

/// Reads a snapshot's fields in order.
pub(crate) struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take_bytes<const N: usize>(&mut self) -> Result<[u8; N], SnapshotError> {
        let end = self.at + N;
        let Some(b) = self.bytes.get(self.at..end) else {
            return Err(SnapshotError::Malformed { at: self.at });
        };
        self.at = end;
        let mut out = [0u8; N];
        out.copy_from_slice(b);
        Ok(out)
    }
    fn bad<T>(&self) -> Result<T, SnapshotError> {
        Err(SnapshotError::Malformed {
            at: self.at.saturating_sub(1),
        })
    }
}

/// A value of the car's state in the byte form: written in a fixed order, read back exactly.
/// Implemented for every type the state holds; a struct's implementation lists all its fields
/// (`snap_struct!`), so a field added to the state without a place in the snapshot does not
/// compile.
pub(crate) trait Snap: Sized {
    /// Appends the value.
    fn put(&self, w: &mut Vec<u8>);
    /// Reads the value.
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError>;
}

/// Implements [`Snap`] for a struct from the list of all its fields.
macro_rules! snap_struct {
    ($t:ty { $($f:ident),* $(,)? }) => {
        impl $crate::snapshot::Snap for $t {
            fn put(&self, w: &mut Vec<u8>) {
                $( $crate::snapshot::Snap::put(&self.$f, w); )*
            }
            fn take(
                r: &mut $crate::snapshot::Reader<'_>,
            ) -> Result<Self, $crate::snapshot::SnapshotError> {
                Ok(Self { $( $f: $crate::snapshot::Snap::take(r)?, )* })
            }
        }
    };
}
pub(crate) use snap_struct;

impl Snap for f32 {
    fn put(&self, w: &mut Vec<u8>) {
        w.extend_from_slice(&self.to_bits().to_le_bytes());
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(f32::from_bits(u32::from_le_bytes(r.take_bytes()?)))
    }
}

impl Snap for u32 {
    fn put(&self, w: &mut Vec<u8>) {
        w.extend_from_slice(&self.to_le_bytes());
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(u32::from_le_bytes(r.take_bytes()?))
    }
}

impl Snap for u64 {
    fn put(&self, w: &mut Vec<u8>) {
        w.extend_from_slice(&self.to_le_bytes());
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(u64::from_le_bytes(r.take_bytes()?))
    }
}

impl Snap for u8 {
    fn put(&self, w: &mut Vec<u8>) {
        w.push(*self);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(r.take_bytes::<1>()?[0])
    }
}

impl Snap for bool {
    fn put(&self, w: &mut Vec<u8>) {
        w.push(u8::from(*self));
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        match u8::take(r)? {
            0 => Ok(false),
            1 => Ok(true),
            _ => r.bad(),
        }
    }
}

impl Snap for Vec3 {
    fn put(&self, w: &mut Vec<u8>) {
        self.to_array().put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(Vec3::from_array(Snap::take(r)?))
    }
}

impl Snap for Vec3A {
    fn put(&self, w: &mut Vec<u8>) {
        self.to_array().put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(Vec3A::from_array(Snap::take(r)?))
    }
}

impl Snap for Quat {
    fn put(&self, w: &mut Vec<u8>) {
        self.to_array().put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(Quat::from_array(Snap::take(r)?))
    }
}

impl<T: Snap + Default + Copy, const N: usize> Snap for [T; N] {
    fn put(&self, w: &mut Vec<u8>) {
        for v in self {
            v.put(w);
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        let mut out = [T::default(); N];
        for slot in &mut out {
            *slot = T::take(r)?;
        }
        Ok(out)
    }
}

impl<T: Snap> Snap for Option<T> {
    fn put(&self, w: &mut Vec<u8>) {
        match self {
            None => w.push(0),
            Some(v) => {
                w.push(1);
                v.put(w);
            }
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        match u8::take(r)? {
            0 => Ok(None),
            1 => Ok(Some(T::take(r)?)),
            _ => r.bad(),
        }
    }
}

impl<A: Snap, B: Snap> Snap for (A, B) {
    fn put(&self, w: &mut Vec<u8>) {
        self.0.put(w);
        self.1.put(w);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok((A::take(r)?, B::take(r)?))
    }
}

impl Snap for Gear {
    fn put(&self, w: &mut Vec<u8>) {
        match self {
            Gear::Reverse => w.push(0),
            Gear::Neutral => w.push(1),
            Gear::Forward(n) => {
                w.push(2);
                w.push(*n);
            }
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        match u8::take(r)? {
            0 => Ok(Gear::Reverse),
            1 => Ok(Gear::Neutral),
            2 => Ok(Gear::Forward(u8::take(r)?)),
            _ => r.bad(),
        }
    }
}

impl Snap for Selector {
    fn put(&self, w: &mut Vec<u8>) {
        match self {
            Selector::Drive => w.push(0),
            Selector::Reverse => w.push(1),
            Selector::Neutral => w.push(2),
            Selector::Park => w.push(3),
            Selector::Manual(n) => {
                w.push(4);
                w.push(*n);
            }
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        match u8::take(r)? {
            0 => Ok(Selector::Drive),
            1 => Ok(Selector::Reverse),
            2 => Ok(Selector::Neutral),
            3 => Ok(Selector::Park),
            4 => Ok(Selector::Manual(u8::take(r)?)),
            _ => r.bad(),
        }
    }
}

impl Snap for Corner {
    fn put(&self, w: &mut Vec<u8>) {
        w.push(self.index() as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        let k = u8::take(r)? as usize;
        match Corner::ALL.get(k) {
            Some(c) => Ok(*c),
            None => r.bad(),
        }
    }
}

impl Snap for AssistKind {
    fn put(&self, w: &mut Vec<u8>) {
        w.push(self.index() as u8);
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        match AssistKind::ALL.get(u8::take(r)? as usize) {
            Some(k) => Ok(*k),
            None => r.bad(),
        }
    }
}

impl Snap for CarEvent {
    fn put(&self, w: &mut Vec<u8>) {
        match *self {
            CarEvent::GearChanged { from, to } => {
                w.push(0);
                from.put(w);
                to.put(w);
            }
            CarEvent::Limiter => w.push(1),
            CarEvent::WheelLocked { wheel } => {
                w.push(2);
                wheel.put(w);
            }
            CarEvent::WheelReleased { wheel } => {
                w.push(3);
                wheel.put(w);
            }
            CarEvent::WheelSpinning { wheel } => {
                w.push(4);
                wheel.put(w);
            }
            CarEvent::WheelGripping { wheel } => {
                w.push(5);
                wheel.put(w);
            }
            CarEvent::SlideStart {
                wheel,
                slide_speed_m_s,
            } => {
                w.push(6);
                wheel.put(w);
                slide_speed_m_s.put(w);
            }
            CarEvent::SlideStop { wheel } => {
                w.push(7);
                wheel.put(w);
            }
            CarEvent::Landed {
                wheel,
                impact_speed_m_s,
            } => {
                w.push(8);
                wheel.put(w);
                impact_speed_m_s.put(w);
            }
            CarEvent::BumpStop { wheel, speed_m_s } => {
                w.push(9);
                wheel.put(w);
                speed_m_s.put(w);
            }
            CarEvent::Assist { kind, active } => {
                w.push(10);
                kind.put(w);
                active.put(w);
            }
        }
    }
    fn take(r: &mut Reader<'_>) -> Result<Self, SnapshotError> {
        Ok(match u8::take(r)? {
            0 => CarEvent::GearChanged {
                from: Snap::take(r)?,
                to: Snap::take(r)?,
            },
            1 => CarEvent::Limiter,
            2 => CarEvent::WheelLocked {
                wheel: Snap::take(r)?,
            },
            3 => CarEvent::WheelReleased {
                wheel: Snap::take(r)?,
            },
            4 => CarEvent::WheelSpinning {
                wheel: Snap::take(r)?,
            },
            5 => CarEvent::WheelGripping {
                wheel: Snap::take(r)?,
            },
            6 => CarEvent::SlideStart {
                wheel: Snap::take(r)?,
                slide_speed_m_s: Snap::take(r)?,
            },
            7 => CarEvent::SlideStop {
                wheel: Snap::take(r)?,
            },
            8 => CarEvent::Landed {
                wheel: Snap::take(r)?,
                impact_speed_m_s: Snap::take(r)?,
            },
            9 => CarEvent::BumpStop {
                wheel: Snap::take(r)?,
                speed_m_s: Snap::take(r)?,
            },
            10 => CarEvent::Assist {
                kind: Snap::take(r)?,
                active: Snap::take(r)?,
            },
            _ => return r.bad(),
        })
    }
}

snap_struct!(Assists {
    abs,
    tcs,
    esc,
    auto_shift
});
snap_struct!(DriverInput {
    throttle,
    brake,
    steer,
    handbrake,
    selector,
    clutch,
    engine_off,
    assists,
    arcade
});

impl CarState {
    /// Appends the state's byte form to `out` (magic, fields, checksum; see the
    /// [module docs](crate::snapshot)). Reusing one buffer, a save allocates nothing.
    pub fn save_into(&self, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&MAGIC);
        out.push(SNAPSHOT_VERSION);
        self.put(out);
        let sum = digest64(&out[start..]);
        out.extend_from_slice(&sum.to_le_bytes());
    }
    /// The state's byte form.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(1024);
        self.save_into(&mut out);
        out
    }
    /// The state a byte form holds, or why it cannot be read.
    pub fn from_bytes(bytes: &[u8]) -> Result<CarState, SnapshotError> {
        if bytes.len() < 3 || bytes[..3] != MAGIC {
            return Err(SnapshotError::NotASnapshot);
        }
        match bytes.get(3) {
            Some(&SNAPSHOT_VERSION) => {}
            Some(&found) => return Err(SnapshotError::Version { found }),
            None => return Err(SnapshotError::Malformed { at: 3 }),
        }
        let Some(body_end) = bytes.len().checked_sub(8).filter(|e| *e >= 4) else {
            return Err(SnapshotError::Malformed { at: bytes.len() });
        };
        let mut sum = [0u8; 8];
        sum.copy_from_slice(&bytes[body_end..]);
        if digest64(&bytes[..body_end]) != u64::from_le_bytes(sum) {
            return Err(SnapshotError::Checksum);
        }
        let mut r = Reader {
            bytes: &bytes[..body_end],
            at: 4,
        };
        let state = CarState::take(&mut r)?;
        if r.at != body_end {
            return Err(SnapshotError::Malformed { at: r.at });
        }
        Ok(state)
    }
    /// A 64-bit digest of the whole state ([`digest64`] of its fields' bytes): equal for states
    /// that are equal bit for bit, for a rollback session's desync check (GGRS) or a replay's end.
    pub fn checksum(&self) -> u64 {
        let mut buf = Vec::with_capacity(1536);
        self.put(&mut buf);
        digest64(&buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_default_state_round_trips_and_bad_bytes_are_refused() {
        let s = CarState::default();
        let b = s.to_bytes();
        assert_eq!(&b[..4], b"GLS\x02");
        assert_eq!(CarState::from_bytes(&b), Ok(s));
        assert_eq!(
            CarState::from_bytes(b"nope"),
            Err(SnapshotError::NotASnapshot)
        );
        let mut v = b.clone();
        v[3] = 9;
        assert_eq!(
            CarState::from_bytes(&v),
            Err(SnapshotError::Version { found: 9 })
        );
        let mut v = b.clone();
        v[10] ^= 1;
        assert_eq!(CarState::from_bytes(&v), Err(SnapshotError::Checksum));
        assert!(CarState::from_bytes(&b[..b.len() - 1]).is_err());
        assert!(CarState::from_bytes(&b[..4]).is_err());
    }

    #[test]
    fn the_digest_sees_every_single_bit_and_the_length() {
        let base: Vec<u8> = (0..101u8).map(|b| b.wrapping_mul(37)).collect();
        let d = digest64(&base);
        for k in 0..base.len() * 8 {
            let mut v = base.clone();
            v[k / 8] ^= 1 << (k % 8);
            assert_ne!(digest64(&v), d, "bit {k}");
        }
        let mut longer = base.clone();
        longer.push(0);
        assert_ne!(digest64(&longer), d);
    }

    #[test]
    fn fnv1a_is_the_published_function() {
        // The FNV test vectors: "" and "a".
        assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
