//! Save and restore (issue 32): a scripted 10 000-step drive — a launch through the gears, a jump
//! off a 0.8 m ledge, an ABS stop, a handbrake slide, shifts down, parked 10 s until the car
//! rests, and driving off again — where at every step the car is saved, restored into a new
//! car of the same spec, and stepped: it must equal the car that was never interrupted, bit for
//! bit, at 1/30 and 1/240 s. A difference names the first field of the state that differs.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use glam::Vec3;
use gripline::sandbox::{Ground, Sandbox};
use gripline::{Car, CarState, DriverInput, Selector, SnapshotError};

/// Flat ground at y = 0 for z > −60 m, then a 0.8 m drop to y = −0.8 beyond.
#[derive(Debug, Clone, Copy)]
struct Ledge;

const LEDGE_Z: f32 = -60.0;
const DROP: f32 = 0.8;

impl Ground for Ledge {
    fn cast(
        &self,
        origin: Vec3,
        direction: Vec3,
        max_distance: f32,
    ) -> Option<(Vec3, Vec3, f32, f32)> {
        if direction.y >= -1e-6 {
            return None;
        }
        // The height where the ray meets the level under it (the rays are near vertical).
        let h = self.height_at(origin);
        let t = (h - origin.y) / direction.y;
        if !(-0.5..=max_distance).contains(&t) {
            return None;
        }
        let t = t.max(0.0);
        Some((origin + direction * t, Vec3::Y, t, 1.0))
    }
    fn normal_at(&self, _point: Vec3) -> Vec3 {
        Vec3::Y
    }
    fn height_at(&self, point: Vec3) -> f32 {
        if point.z > LEDGE_Z {
            0.0
        } else {
            -DROP
        }
    }
}

/// The driver: the script of one 40 s cycle, repeated.
fn script(t: f32) -> DriverInput {
    let t = t % 40.0;
    let d = DriverInput::default();
    match t {
        // Launch, up through the gears, over the ledge at about 4 s.
        t if t < 8.0 => DriverInput { throttle: 1.0, ..d },
        // An ABS stop from about 150 km/h.
        t if t < 11.0 => DriverInput { brake: 1.0, ..d },
        // Back up to speed, turning.
        t if t < 14.0 => DriverInput {
            throttle: 0.7,
            steer: 0.3,
            ..d
        },
        // A handbrake slide.
        t if t < 16.0 => DriverInput {
            handbrake: 1.0,
            steer: 0.8,
            ..d
        },
        // Gently on, then coasting down through the gears.
        t if t < 20.0 => DriverInput { throttle: 0.3, ..d },
        t if t < 24.0 => DriverInput { brake: 0.3, ..d },
        // Parked: stopped, in Park with the handbrake, until it rests.
        t if t < 34.0 => DriverInput {
            brake: 1.0,
            handbrake: 1.0,
            selector: Selector::Park,
            ..d
        },
        // And off again.
        _ => DriverInput {
            throttle: 0.5,
            steer: -0.2,
            ..d
        },
    }
}

/// The first line of the two states' debug forms that differs: the field's path and values.
fn first_difference(a: &CarState, b: &CarState) -> String {
    let (a, b) = (format!("{a:#?}"), format!("{b:#?}"));
    a.lines()
        .zip(b.lines())
        .find(|(x, y)| x != y)
        .map(|(x, y)| format!("{} against {}", x.trim(), y.trim()))
        .unwrap_or_else(|| "the byte forms differ, not the debug forms (a float's bits)".into())
}

fn drive(dt: f32) {
    let spec = gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap();
    let mut straight = Sandbox::new(spec.clone(), Ledge);
    let mut restored = Sandbox::new(spec.clone(), Ledge);
    let (mut rested, mut jumped, mut abs, mut slid, mut top_gear) = (false, false, false, false, 0);
    let mut down_shifts = 0;
    let mut buf = Vec::new();
    let (mut largest, mut largest_driving) = (0usize, 0usize);
    for k in 0..10_000u32 {
        let input = script(k as f32 * dt);
        // Save, restore into a new car of the same spec, step.
        restored.car().save_into(&mut buf);
        largest = largest.max(buf.len());
        if !restored.car().state().is_at_rest() {
            largest_driving = largest_driving.max(buf.len());
        }
        let mut fresh = Car::new(spec.clone());
        fresh.restore(&buf).unwrap();
        *restored.car_mut() = fresh;
        let a = *straight.step(&input, dt);
        let b = *restored.step(&input, dt);
        let (sa, sb) = (straight.car().state(), restored.car().state());
        assert!(
            sa.to_bytes() == sb.to_bytes(),
            "step {k} at dt {dt}: {}",
            first_difference(sa, sb)
        );
        assert_eq!(a, b, "step {k}: the outputs differ");
        assert_eq!(straight.chassis(), restored.chassis());
        // The script did what it says.
        let tel = &a.telemetry;
        rested |= sa.is_at_rest();
        jumped |= tel.grounded_wheels == 0;
        abs |= tel.wheels.iter().any(|w| w.abs_active);
        slid |= tel.wheels[2].sliding && input.handbrake > 0.0 && tel.speed_m_s > 5.0;
        let g = tel.gear.number();
        if g < top_gear && g > 0 {
            down_shifts += 1;
        }
        top_gear = top_gear.max(g);
        assert!(straight.chassis().position_world.is_finite());
    }
    assert!(jumped, "never in the air");
    assert!(abs, "ABS never acted");
    assert!(slid, "the handbrake never slid the rear");
    assert!(rested, "never at rest");
    assert!(top_gear >= 4, "top gear {top_gear}");
    assert!(down_shifts > 0, "never shifted down");
    // Measured: 444 bytes driving; 1293 at rest, about 870 of them the output the rest returns
    // (1247 before the arcade assists reported their events and steering, format 1).
    assert!(
        largest_driving <= 1024,
        "a driving car's snapshot of {largest_driving} bytes"
    );
    assert!(
        largest <= 1344,
        "a resting car's snapshot of {largest} bytes"
    );
    println!("dt {dt}: largest snapshot {largest} bytes, driving {largest_driving}");
}

#[test]
fn save_restore_step_is_the_uninterrupted_step_at_1_30_s() {
    drive(1.0 / 30.0);
}

#[test]
fn save_restore_step_is_the_uninterrupted_step_at_1_240_s() {
    drive(1.0 / 240.0);
}

/// The state's checksum is the same for equal states and changes with any field; a snapshot
/// of another car's state restores that state exactly.
#[test]
fn the_checksum_sees_every_bit() {
    let spec = gripline::CarSpec::default().validate().unwrap();
    let mut sim = Sandbox::new(spec, gripline::sandbox::Plane::default());
    for _ in 0..60 {
        sim.step(
            &DriverInput {
                throttle: 1.0,
                ..Default::default()
            },
            1.0 / 60.0,
        );
    }
    let s = *sim.car().state();
    let mut t = s;
    assert_eq!(s.checksum(), t.checksum());
    t.set_wheel_spin(
        gripline::Corner::RearRight,
        f32::from_bits(s.wheels()[3].spin.to_bits() ^ 1),
    );
    assert_ne!(s.checksum(), t.checksum());
    assert_eq!(CarState::from_bytes(&s.to_bytes()), Ok(s));
    assert_eq!(
        CarState::from_bytes(&s.to_bytes()[..20]),
        Err(SnapshotError::Checksum)
    );
}
