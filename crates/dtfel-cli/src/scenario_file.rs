//! Reading scenario files (TOML): every field checked, unknown fields
//! rejected, errors on one line naming the file, the field and the line.

use crate::exit::usage;
use anyhow::Result;
use dtfel::sim::spec::{ChannelScenarioSpec, GeneralScenarioSpec};
use dtfel::sim::{
    ChannelScenario, GeneralScenario, Scenario, ScenarioFamily, ScenarioSpec, scenario_family,
};
use std::path::Path;

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario> {
    let spec = load_spec(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let shown = crate::exit::shown_path(path);
    // The file is read here; the library parses it (the Python package shares that).
    let read = |file: &str| dtfel_files::read_csv_bytes(&dir, file);
    Scenario::from_spec_reading(&spec, &read).map_err(|e| {
        match crate::cmd::d_undefined_hint(&e, "d", "d = \"paper\"", "d = \"spr\"") {
            Some(h) => usage(format!("{shown}: {e}; {h}")),
            None => usage(format!("{shown}: {e}")),
        }
    })
}

/// A validated scenario of either plant family.
pub enum Loaded {
    /// A normal-form plant (docs/theory.md).
    Normal(Box<Scenario>),
    /// A `discrete` or `continuous` plant.
    General(Box<GeneralScenario>),
    /// A normal-form plant with `order` a list (one entry per channel).
    Channels(Box<ChannelScenario>),
}

/// Reads, parses and validates a scenario file of any plant kind.
pub fn load_any(path: &Path) -> Result<Loaded> {
    let shown = path.display().to_string();
    let text = read_text(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let loader = dtfel_files::csv_loader(dir);
    match scenario_family(&text) {
        ScenarioFamily::NormalForm => Ok(Loaded::Normal(Box::new(load(path)?))),
        ScenarioFamily::Channels => {
            let spec = ChannelScenarioSpec::from_toml_str(&text)
                .map_err(|e| usage(format!("{shown}: {e}")))?;
            ChannelScenario::from_spec(&spec, &loader)
                .map(|s| Loaded::Channels(Box::new(s)))
                .map_err(|e| usage(format!("{shown}: {e}")))
        }
        ScenarioFamily::General => {
            let spec = GeneralScenarioSpec::from_toml_str(&text)
                .map_err(|e| usage(format!("{shown}: {e}")))?;
            GeneralScenario::from_spec(&spec, &loader)
                .map(|s| Loaded::General(Box::new(s)))
                .map_err(|e| usage(format!("{shown}: {e}")))
        }
    }
}

/// Reads and parses a scenario file without validating the values.
pub fn load_spec(path: &Path) -> Result<ScenarioSpec> {
    let text = read_text(path)?;
    parse_spec(&crate::exit::shown_path(path), &text)
}

/// Reads a scenario file's text (refusing devices, FIFOs, oversized, empty,
/// binary and non-UTF-8 files).
pub fn read_text(path: &Path) -> Result<String> {
    dtfel_files::read_scenario_text(path)
        .map_err(|e| usage(format!("{}: {e}", crate::exit::shown_path(path))))
}

/// The CSV reference loader of a scenario file of any plant kind (files
/// relative to its folder, regular files of bounded size, parsed by the
/// library with the `column` and `header` of the reference that asks).
pub fn csv_loader(
    path: &Path,
) -> impl Fn(&str, Option<&str>, Option<bool>) -> dtfel::Result<Vec<f64>> + Sync + use<> {
    dtfel_files::csv_loader(path.parent().map(Path::to_path_buf).unwrap_or_default())
}

/// Parses scenario TOML text; `shown` names the source in errors.
pub fn parse_spec(shown: &str, text: &str) -> Result<ScenarioSpec> {
    ScenarioSpec::from_toml_str(text).map_err(|e| usage(format!("{shown}: {e}")))
}
