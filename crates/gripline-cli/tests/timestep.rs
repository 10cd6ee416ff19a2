//! Time-step independence: 0–100 km/h, 100–0 km/h braking distance and skidpad lateral g each
//! stay within 3 % across time steps from 1/30 s to 1/1000 s, with the default substepping.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use gripline_cli::scenarios::{run, Scenario};

const STEPS: [f32; 5] = [
    1.0 / 30.0,
    1.0 / 60.0,
    1.0 / 120.0,
    1.0 / 240.0,
    1.0 / 1000.0,
];

fn spread(car: &str, scenario: Scenario, metric: &str) -> (Vec<f64>, f64) {
    let spec = gripline::load_car_file(format!("{}/../../cars/{car}", env!("CARGO_MANIFEST_DIR")))
        .unwrap();
    let values: Vec<f64> = STEPS
        .iter()
        .map(|&dt| {
            run(scenario, &spec, dt, &mut |_| {})
                .metric(metric)
                .unwrap()
        })
        .collect();
    let lo = values.iter().cloned().fold(f64::MAX, f64::min);
    let hi = values.iter().cloned().fold(f64::MIN, f64::max);
    let mid = values[1];
    (values, (hi - lo) / mid * 100.0)
}

#[test]
fn zero_to_100_braking_and_skidpad_hold_within_3_percent_from_1_30_to_1_1000_s() {
    for car in ["mustang-gt-2015.toml", "boxster-s-2004.toml"] {
        for (scenario, metric) in [
            (Scenario::Accel, "zero_to_100_kmh_s"),
            (Scenario::Braking, "braking_100_0_m"),
            (Scenario::Skidpad, "skidpad_g"),
        ] {
            let (values, pct) = spread(car, scenario, metric);
            println!("{car} {metric}: {values:.3?} spread {pct:.2} %");
            assert!(
                pct < 3.0,
                "{car} {metric} varies {pct:.2} % across time steps: {values:?}"
            );
        }
    }
}
