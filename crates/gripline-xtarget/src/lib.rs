//! The cross-target determinism check (issue 32): digests of scripted drives that must be the
//! same natively (x86_64) and in WebAssembly (wasm32), exported as plain `extern "C"` functions
//! so a bare WebAssembly runtime (Node's) calls them with no glue.
//!
//! - [`core_reference_hash`]: the core's golden reference drive (`gripline::sandbox`), which
//!   must also equal `REFERENCE_DRIVE_HASH`;
//! - [`core_state_digest`]: every saved state (`CarState::checksum`) of a 3600-step drive in the
//!   core's sandbox, folded into one digest;
//! - [`world_digest`]: every step's `World::checksum` of a Rapier world where one car drives
//!   into a crate and another scrapes a wall.
//!
//! Built twice by the test: as it is, and with `rapier-determinism` (Rapier's
//! `enhanced-determinism`, which turns on glam's scalar maths for the whole build, the core's
//! included: the core's results then differ from the default build's, the same on both targets).

use glam::Vec3;
use gripline::sandbox::{Plane, Sandbox};
use gripline::{DriverInput, ValidCarSpec};
use gripline_rapier::rapier3d::prelude::ColliderBuilder;
use gripline_rapier::{CarOptions, World};

fn mustang() -> Option<ValidCarSpec> {
    gripline::load_car_str(
        include_str!("../../../cars/mustang-gt-2015.toml"),
        "cars/mustang-gt-2015.toml",
    )
    .ok()
}

fn boxster() -> Option<ValidCarSpec> {
    gripline::load_car_str(
        include_str!("../../../cars/boxster-s-2004.toml"),
        "cars/boxster-s-2004.toml",
    )
    .ok()
}

/// Folds `x` into the running digest `h` (FNV-1a over its bytes).
fn fold(h: u64, x: u64) -> u64 {
    let mut h = h;
    for b in x.to_le_bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The drive's input at time `t` (s): launch, a weave, an ABS stop, the handbrake, off again.
fn script(t: f32) -> DriverInput {
    DriverInput {
        throttle: if t < 8.0 || (12.0..20.0).contains(&t) {
            1.0
        } else {
            0.0
        },
        brake: if (8.0..11.0).contains(&t) { 1.0 } else { 0.0 },
        // A triangle wave, not a sine: std's sin is the platform's, not the same bits everywhere.
        steer: if (4.0..7.0).contains(&t) {
            let phase = (t - 4.0) % 2.0;
            0.4 * (1.0 - (phase - 1.0).abs() * 2.0)
        } else if (14.0..16.0).contains(&t) {
            0.8
        } else {
            0.0
        },
        handbrake: if (14.5..15.5).contains(&t) { 1.0 } else { 0.0 },
        ..Default::default()
    }
}

/// The core's golden reference drive hash (0 if the car file does not load).
#[no_mangle]
pub extern "C" fn core_reference_hash() -> u64 {
    mustang().map_or(0, gripline::sandbox::reference_drive)
}

/// Every step's saved-state checksum of a 60 s drive at 1/60 s in the core's sandbox, folded.
#[no_mangle]
pub extern "C" fn core_state_digest() -> u64 {
    let Some(spec) = mustang() else { return 0 };
    let mut sim = Sandbox::new(spec, Plane::default());
    let dt = 1.0 / 60.0;
    let mut h = 0xcbf2_9ce4_8422_2325;
    for k in 0..3600u32 {
        sim.step(&script(k as f32 * dt), dt);
        h = fold(h, sim.car().state().checksum());
    }
    h
}

/// Every step's [`World::checksum`] of 20 s at 1/60 s of a Rapier world: a Mustang that drives
/// the script into a 300 kg crate, a Boxster that scrapes a wall with its wheel turned into it,
/// folded.
#[no_mangle]
pub extern "C" fn world_digest() -> u64 {
    let (Some(a), Some(b)) = (mustang(), boxster()) else {
        return 0;
    };
    let mut w = World::new();
    w.add_ground_cuboid(600.0, 600.0, 2.0);
    // A wall along x = 6, from z = 0 to −300.
    w.add_fixed(
        ColliderBuilder::cuboid(0.25, 1.0, 150.0)
            .translation(Vec3::new(6.25, 1.0, -150.0))
            .friction(0.8),
    );
    w.add_dynamic_box(Vec3::new(0.0, 0.6, -60.0), Vec3::new(0.6, 0.6, 0.6), 300.0);
    let one = w.spawn_car(a, Vec3::ZERO, 0.0, CarOptions::default());
    let two = w.spawn_car(b, Vec3::new(4.8, 0.0, 0.0), 0.0, CarOptions::default());
    let dt = 1.0 / 60.0;
    let mut h = 0xcbf2_9ce4_8422_2325;
    for k in 0..1200u32 {
        let t = k as f32 * dt;
        w.set_input(one, script(t));
        w.set_input(
            two,
            DriverInput {
                throttle: 0.5,
                steer: -0.15,
                ..Default::default()
            },
        );
        w.step(dt);
        h = fold(h, w.checksum());
    }
    h
}
