//! Simulated against published figures.

use gripline::ValidCarSpec;

use crate::scenarios::{run, Outcome, Scenario};

/// One compared figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The `[published]` key.
    pub name: &'static str,
    /// What the simulation measured.
    pub simulated: f64,
    /// What the car file says.
    pub published: f64,
    /// (simulated − published) / published, in percent.
    pub error_pct: f64,
}

/// Which scenario and metric measure each `[published]` key.
pub const MEASURES: [(&str, Scenario); 6] = [
    ("zero_to_100_kmh_s", Scenario::Accel),
    ("zero_to_60_mph_s", Scenario::Accel),
    ("quarter_mile_s", Scenario::Accel),
    ("top_speed_kmh", Scenario::TopSpeed),
    ("braking_100_0_m", Scenario::Braking),
    ("skidpad_g", Scenario::Skidpad),
];

/// Runs the scenarios behind each published figure (each scenario once) and compares.
pub fn validate(
    spec: &ValidCarSpec,
    dt: f32,
    progress: &mut dyn FnMut(&str, f32),
) -> Vec<Comparison> {
    let Some(p) = spec.published() else {
        return Vec::new();
    };
    let published: [(&str, Option<f32>); 6] = [
        ("zero_to_100_kmh_s", p.zero_to_100_kmh_s),
        ("zero_to_60_mph_s", p.zero_to_60_mph_s),
        ("quarter_mile_s", p.quarter_mile_s),
        ("top_speed_kmh", p.top_speed_kmh),
        ("braking_100_0_m", p.braking_100_0_m),
        ("skidpad_g", p.skidpad_g),
    ];
    let mut outcomes: Vec<Outcome> = Vec::new();
    let mut out = Vec::new();
    for ((name, value), (_, scenario)) in published.iter().zip(MEASURES) {
        let Some(value) = value else { continue };
        if !outcomes.iter().any(|o| o.scenario == scenario) {
            let mut cb = |f: f32| progress(scenario.name(), f);
            outcomes.push(run(scenario, spec, dt, &mut cb));
        }
        let o = outcomes.iter().find(|o| o.scenario == scenario);
        let simulated = o.and_then(|o| o.metric(name)).unwrap_or(f64::NAN);
        let published = f64::from(*value);
        out.push(Comparison {
            name,
            simulated,
            published,
            error_pct: (simulated - published) / published * 100.0,
        });
    }
    out
}
