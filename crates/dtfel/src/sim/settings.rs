//! The run-level settings every scenario file has, whatever its plant
//! (docs/scenario-format.md): `name`, `steps`, `divergence_limit` and
//! `output.every`, validated in one place for every scenario kind.

use super::spec::RunSettingsSpec;
use crate::error::{Error, Result};

/// Most steps a scenario may run.
pub const MAX_STEPS: u64 = 10_000_000_000;

/// `divergence_limit` when the file gives none.
pub const DEFAULT_DIVERGENCE_LIMIT: f64 = 1e6;

/// A scenario's run-level settings, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// `name` (default `"scenario"`).
    pub name: String,
    /// `steps`, in `1..=MAX_STEPS`.
    pub steps: u64,
    /// `divergence_limit`, a positive number (default 1e6).
    pub divergence_limit: f64,
    /// `output.every`, at least 1 (default 1).
    pub every: u64,
}

/// Validates `name`, `steps`, `divergence_limit` and `output.every`.
pub fn run_settings(spec: &impl RunSettingsSpec) -> Result<RunSettings> {
    let name = spec.name().unwrap_or("scenario").to_string();
    let steps = spec.steps();
    if steps == 0 {
        return Err(Error::invalid("steps", "must be at least 1"));
    }
    if steps > MAX_STEPS {
        return Err(Error::invalid("steps", format!("at most {MAX_STEPS}")));
    }
    let divergence_limit = spec.divergence_limit().unwrap_or(DEFAULT_DIVERGENCE_LIMIT);
    if !divergence_limit.is_finite() || divergence_limit <= 0.0 {
        return Err(Error::invalid(
            "divergence_limit",
            "must be a positive number",
        ));
    }
    let every = spec.output().and_then(|o| o.every).unwrap_or(1);
    if every == 0 {
        return Err(Error::invalid("output.every", "must be at least 1"));
    }
    Ok(RunSettings {
        name,
        steps,
        divergence_limit,
        every,
    })
}
