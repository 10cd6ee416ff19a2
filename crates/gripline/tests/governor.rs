//! The speed governor (`engine.top_speed_limit_kmh`, issue 34): a governed car at full throttle
//! holds just under its limit and never passes it, at 1/30 and 1/240 s; without the governor
//! the same car goes on past it; a limit out of range is refused naming the field.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use gripline::sandbox::{Plane, Sandbox};
use gripline::{CarSpec, DriverInput, Selector};

fn mustang() -> CarSpec {
    gripline::load_car_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cars/mustang-gt-2015.toml"
    ))
    .unwrap()
    .spec()
    .clone()
}

/// From 230 km/h, 30 s of full throttle: (the top speed reached, the speed at the end), km/h.
fn run(spec: CarSpec, dt: f32) -> (f32, f32) {
    let mut sim = Sandbox::new(spec.validate().unwrap(), Plane::default());
    for _ in 0..(0.5 / dt) as u32 {
        sim.step(&DriverInput::default(), dt);
    }
    sim.set_forward_speed(230.0 / 3.6);
    let input = DriverInput {
        throttle: 1.0,
        selector: Selector::Drive,
        ..Default::default()
    };
    let mut top = 0.0f32;
    for _ in 0..(30.0 / dt) as u32 {
        sim.step(&input, dt);
        top = top.max(sim.forward_speed() * 3.6);
    }
    (top, sim.forward_speed() * 3.6)
}

#[test]
fn a_governed_car_holds_just_under_its_limit() {
    let spec = mustang();
    assert_eq!(spec.engine.top_speed_limit_kmh, Some(249.0));
    for dt in [1.0 / 30.0, 1.0 / 240.0] {
        let (top, end) = run(spec.clone(), dt);
        // Measured: it settles 1.6 km/h under (where the drive the band leaves meets the drag).
        assert!(top <= 249.0, "dt {dt}: {top} km/h");
        assert!(end > 249.0 - 2.0, "dt {dt}: {end} km/h at the end");
        let mut free = spec.clone();
        free.engine.top_speed_limit_kmh = None;
        let (top_free, _) = run(free, dt);
        assert!(top_free > 255.0, "dt {dt}: ungoverned {top_free} km/h");
    }
}

#[test]
fn a_limit_out_of_range_is_refused_naming_the_field() {
    for bad in [5.0, 1000.0, f32::NAN] {
        let mut spec = mustang();
        spec.engine.top_speed_limit_kmh = Some(bad);
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("engine.top_speed_limit_kmh"), "{e}");
    }
}
