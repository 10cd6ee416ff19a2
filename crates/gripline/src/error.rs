//! Errors of the car file: each names the field path, the value and the reason.
//!
//! Owns `SpecError` and `LoadError`. Must not validate: `valid.rs` decides what is wrong.

use std::fmt;

/// A car spec that is well-formed TOML but physically or logically invalid.
///
/// Displays as `path: reason`, e.g.
/// `engine.torque_curve[3]: rpm 5000 is not above the previous point 5200`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    /// Dotted path of the offending field, e.g. `axles.front.track_m`.
    pub path: String,
    /// What is wrong, quoting the value.
    pub reason: String,
}

impl SpecError {
    /// A new error at `path`.
    pub fn new(path: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.reason)
    }
}

impl std::error::Error for SpecError {}

/// Why a car file could not be loaded. Every variant's message starts with the file name.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{file}: cannot read the file: {source}")]
    Io {
        /// The file's path as given.
        file: String,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a car file: too large, not UTF-8 text, or not TOML.
    #[error("{file}: {reason}")]
    NotACarFile {
        /// The file's path as given.
        file: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The TOML does not match the car format: unknown key, wrong type, missing field.
    #[error("{file}{}: {path}: {message}", position(*line, *column))]
    Format {
        /// The file's path as given.
        file: String,
        /// 1-based line of the problem (0 when unknown).
        line: usize,
        /// 1-based column of the problem (0 when unknown).
        column: usize,
        /// Dotted path of the field, `.` for the top level.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// The values are invalid.
    #[error("{file}: {error}")]
    Invalid {
        /// The file's path as given.
        file: String,
        /// The field and the reason.
        error: SpecError,
    },
}

/// `:line:column`, or nothing when the position is unknown (0).
fn position(line: usize, column: usize) -> String {
    if line == 0 {
        String::new()
    } else {
        format!(":{line}:{column}")
    }
}
