//! # gripline — car physics for games
//!
//! Give gripline the parameters of a real car (mass, dimensions, torque curve, gear ratios,
//! tyres, suspension) and it computes every vehicle force: traction limited by grip, brakes,
//! rolling resistance, aerodynamic drag, slip-angle cornering forces, yaw, engine speed and
//! torque, an automatic gearbox, raycast spring–damper suspension and weight transfer. It
//! implements *3D Car Physics Simulation Focused on Games* (Yetalit, 2025), with the paper's
//! defects fixed (see `docs/paper.md`). Collisions are left to a rigid-body engine: this crate
//! depends on none (`gripline-rapier` connects it to Rapier).
//!
//! ```
//! use gripline::{CarSpec, DriverInput, sandbox::{Plane, Sandbox}};
//!
//! let spec = CarSpec::default().validate()?;
//! let mut sim = Sandbox::new(spec, Plane::default());
//! let input = DriverInput { throttle: 1.0, ..Default::default() };
//! for _ in 0..(5 * 60) {
//!     sim.step(&input, 1.0 / 60.0);
//! }
//! let t = sim.telemetry();
//! assert!(t.speed_m_s > 15.0);
//! assert!(t.gear.number() >= 2);
//! # Ok::<(), gripline::SpecError>(())
//! ```
//!
//! ## The step contract
//!
//! 1. **Sense** (the host): chassis pose and velocities in world space and one optional
//!    [`WheelContact`] per wheel, in a [`Sensed`].
//! 2. **Step** ([`step()`], pure, no allocation): spec + state + [`DriverInput`] + contacts + dt →
//!    [`StepOutput`]: forces at points, the new linear and angular velocity, [`Telemetry`].
//! 3. **Apply** (the host): the forces (or impulses) onto the rigid body, reactions onto
//!    dynamic ground.
//!
//! ## Frame
//!
//! ```text
//!          +Y up
//!           |   -Z forward
//!           |  /
//!           | /
//!           +----- +X right        right-handed; body origin = centre of gravity
//! ```
//!
//! Angles are positive counter-clockwise about their axis: a positive steer turns left. See
//! [`frame`].
//!
//! ## Units
//!
//! | Quantity | Unit inside | In car files |
//! |---|---|---|
//! | length, position | m | `_m` |
//! | mass | kg | `_kg` |
//! | time | s | `_s` |
//! | velocity | m/s | (`_kmh` only in `[published]`) |
//! | force, load | N | `_n` |
//! | torque | N·m | `_nm` |
//! | angle | rad | `_deg` |
//! | engine speed | rad/s | `_rpm` |
//! | pressure | Pa | `_bar` |
//! | spring rate | N/m | `_n_per_m` |
//! | damping | N·s/m | `_n_s_per_m` |
//! | inertia | kg·m² | `_kg_m2` |
#![warn(missing_docs)]

pub mod drivetrain;
pub mod dynamics;
pub mod engine;
mod error;
pub mod events;
pub mod fastmath;
pub mod forces;
pub mod frame;
mod input;
mod load;
mod model;
pub mod sandbox;
pub mod sound;
pub mod spec;
pub mod step;
pub mod suspension;
pub mod tyre;
mod valid;
pub mod weight;

pub use drivetrain::{DrivetrainState, Gear};
pub use error::{LoadError, SpecError};
pub use frame::{Axle, Corner};
pub use input::{Assists, DriverInput, Selector};
pub use load::{load_car_file, load_car_str};
pub use model::{ValidCarSpec, CAST_MARGIN_M, MAX_CAR_FILE_BYTES, RAD_S_PER_RPM, STANDARD_GRAVITY};
pub use spec::CarSpec;
pub use step::{
    step, Anchor, Car, CarState, ChassisState, Faults, ForceAtPoint, Forces, GroundBody, Rest,
    Sensed, StepOutput, Telemetry, WheelContact, WheelState, WheelTelemetry, PUSH_ACCELERATION,
    REST_AFTER_S,
};
