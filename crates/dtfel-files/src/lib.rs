//! # dtfel-files
//!
//! How dtfel's front ends (the command line and the Python package) read an
//! input file: only a regular file, only up to a size limit, refusing a
//! device or FIFO before it is opened (so `/dev/zero` is not read until memory
//! runs out and a FIFO does not block forever). The `dtfel` library itself
//! never touches files; this crate is the one place that does it for input.
//!
//! Errors are short texts without the path (`cannot read: it is a directory`):
//! the caller puts the path, as it shows it, in front.
#![warn(missing_docs)]

use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest scenario file, in bytes (docs/limits.md).
pub const MAX_SCENARIO_BYTES: u64 = 16 << 20;

/// Largest CSV reference file, in bytes (docs/limits.md).
pub const MAX_CSV_BYTES: u64 = 256 << 20;

/// Reads a whole input file that must be a regular file of at most `max`
/// bytes; the error says why, without the path.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>, String> {
    let m = std::fs::metadata(path).map_err(|e| format!("cannot read: {e}"))?;
    if m.is_dir() {
        return Err("cannot read: it is a directory".into());
    }
    if !m.is_file() {
        return Err("cannot read: not a regular file (a device, FIFO or socket)".into());
    }
    if m.len() > max {
        return Err(format!(
            "the file has {} bytes, more than the {} allowed",
            m.len(),
            max
        ));
    }
    let f = std::fs::File::open(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut buf = Vec::with_capacity(m.len() as usize);
    // `take`: the file may have grown (or been swapped) since the check.
    f.take(max + 1)
        .read_to_end(&mut buf)
        .map_err(|e| format!("cannot read: {e}"))?;
    if buf.len() as u64 > max {
        return Err(format!("the file has more than the {max} bytes allowed"));
    }
    Ok(buf)
}

/// Reads a scenario file's text: [`read_regular`] within
/// [`MAX_SCENARIO_BYTES`], then refuses an empty (blank), binary (a NUL byte)
/// or non-UTF-8 file, naming the first bad byte.
pub fn read_scenario_text(path: &Path) -> Result<String, String> {
    let bytes = read_regular(path, MAX_SCENARIO_BYTES)?;
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err("the file is empty".into());
    }
    if bytes.contains(&0) {
        return Err("not a text file (binary data)".into());
    }
    String::from_utf8(bytes)
        .map_err(|e| format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to() + 1))
}

/// Reads a CSV reference `file` (relative to `dir`, the scenario's folder)
/// within [`MAX_CSV_BYTES`]; an error is the scenario's `reference.file`
/// field with the file named as given.
pub fn read_csv_bytes(dir: &Path, file: &str) -> dtfel::Result<Vec<u8>> {
    read_regular(&dir.join(file), MAX_CSV_BYTES).map_err(|msg| {
        dtfel::Error::invalid(
            "reference.file",
            format!("{}: {msg}", dtfel::text::echo(file)),
        )
    })
}

/// The CSV reference loader of a scenario whose folder is `dir`: files read
/// by [`read_csv_bytes`], parsed by the library's reader with the section's
/// `header` rule (None: a header when every cell of the first row is text).
pub fn csv_loader(
    dir: PathBuf,
    header: Option<bool>,
) -> impl Fn(&str, Option<&str>) -> dtfel::Result<Vec<f64>> + Sync {
    move |file: &str, column: Option<&str>| -> dtfel::Result<Vec<f64>> {
        let bytes = read_csv_bytes(&dir, file)?;
        dtfel::sim::csv_ref::column(file, &bytes, column, header)
    }
}

/// [`csv_loader`] with the `header` rule of a normal-form scenario's
/// `[reference]` section.
pub fn scenario_csv_loader(
    dir: PathBuf,
    spec: &dtfel::sim::ScenarioSpec,
) -> impl Fn(&str, Option<&str>) -> dtfel::Result<Vec<f64>> + Sync + use<> {
    let header = match &spec.reference {
        Some(dtfel::sim::spec::ReferenceSpec::Csv { header, .. }) => *header,
        _ => None,
    };
    csv_loader(dir, header)
}
