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

/// The scenario that measures the figure `name` (a `[published]` key), if it is one.
pub fn scenario_of(name: &str) -> Option<Scenario> {
    MEASURES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

/// The `[published]` figures a car file gives, in [`MEASURES`] order.
pub fn published_figures(spec: &ValidCarSpec) -> Vec<(&'static str, f64)> {
    let Some(p) = spec.published() else {
        return Vec::new();
    };
    let given = [
        p.zero_to_100_kmh_s,
        p.zero_to_60_mph_s,
        p.quarter_mile_s,
        p.top_speed_kmh,
        p.braking_100_0_m,
        p.skidpad_g,
    ];
    MEASURES
        .iter()
        .zip(given)
        .filter_map(|((name, _), v)| v.map(|v| (*name, f64::from(v))))
        .collect()
}

/// Simulates the figures `names` (keys of [`MEASURES`]), running each scenario they need once.
/// A figure the run does not reach (a car that never gets to 100 km/h) or an unknown name is NaN.
pub fn measure(
    spec: &ValidCarSpec,
    dt: f32,
    names: &[&str],
    progress: &mut dyn FnMut(&str, f32),
) -> Vec<f64> {
    let mut outcomes: Vec<Outcome> = Vec::new();
    names
        .iter()
        .map(|name| {
            let Some(scenario) = scenario_of(name) else {
                return f64::NAN;
            };
            if !outcomes.iter().any(|o| o.scenario == scenario) {
                let mut cb = |f: f32| progress(scenario.name(), f);
                outcomes.push(run(scenario, spec, dt, &mut cb));
            }
            outcomes
                .iter()
                .find(|o| o.scenario == scenario)
                .and_then(|o| o.metric(name))
                .unwrap_or(f64::NAN)
        })
        .collect()
}

/// Runs the scenarios behind each published figure (each scenario once) and compares.
pub fn validate(
    spec: &ValidCarSpec,
    dt: f32,
    progress: &mut dyn FnMut(&str, f32),
) -> Vec<Comparison> {
    let published = published_figures(spec);
    let names: Vec<&str> = published.iter().map(|(n, _)| *n).collect();
    let simulated = measure(spec, dt, &names, progress);
    published
        .iter()
        .zip(simulated)
        .map(|(&(name, published), simulated)| Comparison {
            name,
            simulated,
            published,
            error_pct: crate::report::percent_error(simulated, published),
        })
        .collect()
}
