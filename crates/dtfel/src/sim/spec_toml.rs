//! Scenario text (TOML) to [`ScenarioSpec`]: one parser for every front end
//! (the command line, the Python package), so they refuse the same input
//! with the same message.

use super::spec::ScenarioSpec;
use crate::error::{Error, Result};

impl ScenarioSpec {
    /// Parses scenario TOML text (the scenario file schema of the README).
    ///
    /// A value in the wrong place is [`Error::Invalid`] with its field path
    /// (`controller.gamma`); a syntax error is [`Error::Syntax`] with its line.
    pub fn from_toml_str(text: &str) -> Result<ScenarioSpec> {
        let de = toml::de::Deserializer::parse(text)
            .map_err(|e| Error::Syntax(toml_message(&e, Some(text))))?;
        finish(
            serde_path_to_error::deserialize::<_, ScenarioSpec>(de),
            Some(text),
        )
    }

    /// Builds a spec from an already parsed TOML table (e.g. a Python dict, or
    /// a scenario with one field changed by a study); errors as
    /// [`ScenarioSpec::from_toml_str`] without line numbers.
    pub fn from_toml_table(table: toml::Table) -> Result<ScenarioSpec> {
        finish(
            serde_path_to_error::deserialize::<_, ScenarioSpec>(table),
            None,
        )
    }
}

/// Parses TOML text into a table, with the scenario parser's syntax messages.
pub fn parse_toml_table(text: &str) -> Result<toml::Table> {
    text.parse::<toml::Table>()
        .map_err(|e| Error::Syntax(toml_message(&e, Some(text))))
}

impl super::spec::GeneralScenarioSpec {
    /// Parses a `discrete` or `continuous` plant's scenario file; errors as
    /// [`ScenarioSpec::from_toml_str`].
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let de = toml::de::Deserializer::parse(text)
            .map_err(|e| Error::Syntax(toml_message(&e, Some(text))))?;
        finish(serde_path_to_error::deserialize::<_, Self>(de), Some(text))
    }
}

impl super::spec::ChannelScenarioSpec {
    /// Parses a normal-form scenario file with `p` channels (`plant.order` a
    /// list); errors as [`ScenarioSpec::from_toml_str`].
    pub fn from_toml_str(text: &str) -> Result<Self> {
        let de = toml::de::Deserializer::parse(text)
            .map_err(|e| Error::Syntax(toml_message(&e, Some(text))))?;
        finish(serde_path_to_error::deserialize::<_, Self>(de), Some(text))
    }

    /// Builds the spec from an already parsed TOML table (e.g. a Python
    /// dict); errors as [`Self::from_toml_str`] without line numbers.
    pub fn from_toml_table(table: toml::Table) -> Result<Self> {
        finish(serde_path_to_error::deserialize::<_, Self>(table), None)
    }
}

/// Which scenario type reads a file (docs/scenario-format.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScenarioFamily {
    /// A one-channel normal-form plant (`order` a number): [`ScenarioSpec`].
    NormalForm,
    /// A normal-form plant with `order` a list (one entry per channel), or
    /// a one-channel one whose plant or controller basis has more functions
    /// than the one-channel loop's [`MAX_BASIS`](super::scenario::MAX_BASIS)
    /// (the loop with channels takes up to
    /// [`channels::MAX_BASIS`](super::channels::MAX_BASIS), with the same
    /// trace): [`ChannelScenarioSpec`](super::spec::ChannelScenarioSpec).
    Channels,
    /// A `discrete` or `continuous` plant:
    /// [`GeneralScenarioSpec`](super::spec::GeneralScenarioSpec).
    General,
}

/// The scenario type a text needs (the one-channel normal form when it
/// cannot tell, so that parser reports the problem).
pub fn scenario_family(text: &str) -> ScenarioFamily {
    match text.parse::<toml::Table>() {
        Ok(table) => scenario_family_of_table(&table),
        Err(_) => ScenarioFamily::NormalForm,
    }
}

/// [`scenario_family`] for an already parsed table.
pub fn scenario_family_of_table(table: &toml::Table) -> ScenarioFamily {
    let plant = table.get("plant").and_then(|p| p.as_table());
    match plant.and_then(|p| p.get("kind")).and_then(|k| k.as_str()) {
        Some("discrete" | "continuous") => return ScenarioFamily::General,
        Some("normal-form") | None => {}
        Some(_) => return ScenarioFamily::NormalForm,
    }
    let listed = plant
        .and_then(|p| p.get("order"))
        .is_some_and(|o| o.is_array());
    let controller = table.get("controller").and_then(|c| c.as_table());
    let wide = [plant, controller]
        .into_iter()
        .filter_map(|t| t?.get("basis"))
        .any(|b| basis_functions(b).is_some_and(|n| n > super::scenario::MAX_BASIS));
    if listed || wide {
        ScenarioFamily::Channels
    } else {
        ScenarioFamily::NormalForm
    }
}

/// How many functions a one-channel `basis` list expands to (None when it
/// does not read as one: the scenario's parser then says why).
fn basis_functions(v: &toml::Value) -> Option<usize> {
    let entries: Vec<super::spec::BasisEntry> = v.clone().try_into().ok()?;
    crate::plant::basis::expand("basis", &entries)
        .ok()
        .map(|f| f.len())
}

/// The plant kind a scenario text declares (`[plant] kind`; the normal form
/// when absent or unreadable, so the normal-form parser reports the problem).
pub fn plant_kind_of(text: &str) -> super::spec::PlantKindSpec {
    use super::spec::PlantKindSpec;
    let kind = text.parse::<toml::Table>().ok().and_then(|t| {
        t.get("plant")?
            .as_table()?
            .get("kind")?
            .as_str()
            .map(str::to_string)
    });
    match kind.as_deref() {
        Some("discrete") => PlantKindSpec::Discrete,
        Some("continuous") => PlantKindSpec::Continuous,
        _ => PlantKindSpec::NormalForm,
    }
}

/// Longest field path echoed from a TOML error, in characters.
const MAX_PATH: usize = 60;

fn finish<T>(
    r: std::result::Result<T, serde_path_to_error::Error<toml::de::Error>>,
    text: Option<&str>,
) -> Result<T> {
    match r {
        Ok(spec) => Ok(spec),
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let mut msg = toml_message(&inner, text);
            // serde names an unknown key a second time after the path that
            // ends with it: "controller.kk: unknown field `kk`, expected ..".
            if let Some(rest) = msg.strip_prefix("unknown field `") {
                if let Some((key, tail)) = rest.split_once('`') {
                    if path.rsplit('.').next() == Some(key) {
                        msg = format!("unknown field{tail}");
                    }
                }
            }
            if msg.contains("untagged enum GammaSpec") {
                msg = "expected a number, a list (diagonal) or a matrix (list of rows)".into();
            } else if msg.contains("untagged enum FeedthroughSpec") {
                msg = "expected \"paper\", \"spr\" or a number".into();
            } else if msg.contains("untagged enum BasisEntry") {
                msg = "expected an expression, { rbf = { .. } } or { poly = { .. } } (inputs, lo, hi, n, width / inputs, degree)".into();
            } else if msg.contains("untagged enum GainsSpec") {
                msg = "expected a list of gains, or one list per channel".into();
            } else if msg.contains("untagged enum GainsLike") {
                msg = "expected a row of expressions, or one row per channel".into();
            } else if msg.contains("untagged enum OneOrMany") {
                msg = "expected one value (one channel) or a list with one per channel".into();
            }
            if path.is_empty() || path == "." {
                Err(Error::Syntax(msg))
            } else if path.chars().count() > MAX_PATH {
                // A path of an unknown key as long as the key: cut, so the
                // message stays a line (the list of known keys matters more).
                Err(Error::invalid(crate::text::cut(&path, MAX_PATH), msg))
            } else {
                Err(Error::invalid(path, msg))
            }
        }
    }
}

fn toml_message(e: &toml::de::Error, text: Option<&str>) -> String {
    let mut msg = e.message().trim().replace('\n', " ");
    match (e.span(), text) {
        (Some(span), Some(text)) => {
            // (`get`: a span off a character boundary must not panic.)
            let before = text.get(..span.start.min(text.len())).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            // toml says only "duplicate key": name it (the span is the key).
            if msg.starts_with("duplicate key") {
                if let Some(key) = text.get(span.clone()) {
                    let key = key.trim().trim_matches(['[', ']']).trim();
                    if !key.is_empty() && key.len() <= 80 && !key.contains('\n') {
                        msg = format!("{msg} '{key}'");
                    }
                }
            }
            format!("{msg} (line {line})")
        }
        _ => msg,
    }
}

impl super::spec::GeneralScenarioSpec {
    /// Builds a `discrete` or `continuous` plant's spec from an already parsed
    /// TOML table (e.g. a Python dict); errors as [`Self::from_toml_str`]
    /// without line numbers.
    pub fn from_toml_table(table: toml::Table) -> Result<Self> {
        finish(serde_path_to_error::deserialize::<_, Self>(table), None)
    }
}

/// [`plant_kind_of`] for an already parsed table (e.g. a Python dict).
pub fn plant_kind_of_table(table: &toml::Table) -> super::spec::PlantKindSpec {
    use super::spec::PlantKindSpec;
    let kind = table
        .get("plant")
        .and_then(|p| p.as_table()?.get("kind")?.as_str());
    match kind {
        Some("discrete") => PlantKindSpec::Discrete,
        Some("continuous") => PlantKindSpec::Continuous,
        _ => PlantKindSpec::NormalForm,
    }
}
