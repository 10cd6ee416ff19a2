//! How the `gripline` command prints numbers, in its tables and its JSON.

use serde_json::{json, Value};

/// A number for the JSON output: rounded to 6 decimals (so an f32 time step prints as
/// 0.016667, not with its widened digits), `null` when not finite.
pub fn json_number(v: f64) -> Value {
    if v.is_finite() {
        json!((v * 1e6).round() / 1e6)
    } else {
        Value::Null
    }
}

/// A number for a table cell: three decimals, `-` when not finite.
pub fn cell(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.3}")
    } else {
        "-".to_string()
    }
}

/// (simulated − target) / target, in percent: the error `validate` and `fit` report.
pub fn percent_error(simulated: f64, target: f64) -> f64 {
    (simulated - target) / target * 100.0
}
