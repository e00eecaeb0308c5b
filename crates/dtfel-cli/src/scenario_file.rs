//! Reading scenario files (TOML): every field checked, unknown fields
//! rejected, errors on one line naming the file, the field and the line.

use crate::exit::usage;
use anyhow::Result;
use dtfel::sim::{Scenario, ScenarioSpec};
use std::path::Path;

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario> {
    let spec = load_spec(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let shown = crate::exit::shown_path(path);
    let loader = |file: &str, column: Option<&str>| -> dtfel::Result<Vec<f64>> {
        read_csv_column(&dir.join(file), column)
            .map_err(|msg| dtfel::Error::invalid("reference.file", format!("{file}: {msg}")))
    };
    Scenario::from_spec(&spec, &loader).map_err(|e| usage(format!("{shown}: {e}")))
}

/// Reads and parses a scenario file without validating the values.
pub fn load_spec(path: &Path) -> Result<ScenarioSpec> {
    let shown = crate::exit::shown_path(path);
    let bytes = crate::limits::read_regular(path, crate::limits::MAX_SCENARIO_BYTES)
        .map_err(|e| usage(format!("{shown}: {e}")))?;
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(usage(format!("{shown}: the file is empty")));
    }
    if bytes.contains(&0) {
        return Err(usage(format!("{shown}: not a text file (binary data)")));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        usage(format!(
            "{shown}: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to() + 1
        ))
    })?;
    parse_spec(&shown, &text)
}

/// Parses scenario TOML text; `shown` names the source in errors.
pub fn parse_spec(shown: &str, text: &str) -> Result<ScenarioSpec> {
    ScenarioSpec::from_toml_str(text).map_err(|e| usage(format!("{shown}: {e}")))
}

/// One column of numbers from a CSV file (a header row is skipped if it is not numeric).
fn read_csv_column(path: &Path, column: Option<&str>) -> std::result::Result<Vec<f64>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut rows = text.lines().filter(|l| !l.trim().is_empty());
    let first = rows.next().ok_or("no rows")?;
    let cells = |l: &str| {
        l.split(',')
            .map(|c| c.trim().to_string())
            .collect::<Vec<_>>()
    };
    let head = cells(first);
    let numeric = head.iter().all(|c| c.parse::<f64>().is_ok());
    let col = match column {
        Some(name) => {
            if numeric {
                return Err(format!("no header row to find column '{name}' in"));
            }
            head.iter()
                .position(|c| c == name)
                .ok_or_else(|| format!("no column '{name}' (columns: {})", head.join(", ")))?
        }
        None => 0,
    };
    let mut out = Vec::new();
    let mut parse_row = |l: &str, lineno: usize| -> std::result::Result<(), String> {
        let c = cells(l);
        let cell = c
            .get(col)
            .ok_or_else(|| format!("line {lineno}: no column {}", col + 1))?;
        let v: f64 = cell
            .parse()
            .map_err(|_| format!("line {lineno}: '{cell}' is not a number"))?;
        if !v.is_finite() {
            return Err(format!("line {lineno}: '{cell}' is not finite"));
        }
        out.push(v);
        Ok(())
    };
    if numeric {
        parse_row(first, 1)?;
    }
    for (i, l) in rows.enumerate() {
        parse_row(l, i + 2)?;
    }
    Ok(out)
}
