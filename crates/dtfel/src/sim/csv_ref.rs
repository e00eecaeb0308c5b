//! CSV references: the text of a CSV file to one column of samples.
//!
//! The rules (docs/scenario-format.md, `[reference]` of kind `csv`):
//!
//! * the first row is a header when the section says `header = true`, or,
//!   when it says nothing, when every cell of that row is non-numeric (a row
//!   with some numbers is data, and a non-number in it is an error: it is
//!   never dropped silently);
//! * a UTF-8 byte-order mark is ignored;
//! * blank lines are skipped, and line numbers in messages count every line
//!   of the file as a text editor does (blank lines included);
//! * every value must be a finite number.
//!
//! The library reads no files: the caller hands over the bytes.

use crate::error::{Error, Result};

const FIELD: &str = "reference.file";

fn err(source: &str, msg: impl std::fmt::Display) -> Error {
    Error::invalid(FIELD, format!("{source}: {msg}"))
}

/// The column `column` (by header name; the first column when `None`) of the
/// CSV text `bytes`, as numbers. `source` names the file in messages;
/// `header` is the section's `header` (see the module docs).
pub fn column(
    source: &str,
    bytes: &[u8],
    column: Option<&str>,
    header: Option<bool>,
) -> Result<Vec<f64>> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    if let Err(e) = std::str::from_utf8(bytes) {
        let line = bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        return Err(err(source, format!("line {line}: not UTF-8 text")));
    }
    let newlines: Vec<usize> = bytes
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .map(|(i, _)| i)
        .collect();
    let line_of = |r: &csv::StringRecord| line_at(bytes, &newlines, r);
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut records = rdr.records();
    let mut first = None;
    for r in records.by_ref() {
        let r = r.map_err(|e| csv_error(source, &e, &newlines))?;
        if !blank(&r) {
            first = Some(r);
            break;
        }
    }
    let Some(first) = first else {
        return Err(err(source, "no rows"));
    };
    let numeric = |c: &str| c.parse::<f64>().is_ok();
    let is_header = match header {
        Some(h) => h,
        None => first.iter().all(|c| !numeric(c)),
    };
    let col = match (column, is_header) {
        (Some(name), true) => first.iter().position(|c| c == name).ok_or_else(|| {
            let names: Vec<&str> = first.iter().take(20).collect();
            err(
                source,
                format!("no column '{name}' (columns: {})", names.join(", ")),
            )
        })?,
        (Some(name), false) => {
            return Err(err(
                source,
                format!(
                    "column = '{name}' needs a header row, and line {} is data (set header = true if it is a header)",
                    line_of(&first)
                ),
            ));
        }
        (None, _) => 0,
    };
    let mut out = Vec::new();
    let mut take = |r: &csv::StringRecord| -> Result<()> {
        let line = line_of(r);
        let cell = r
            .get(col)
            .ok_or_else(|| err(source, format!("line {line}: no column {}", col + 1)))?;
        let shown: String = cell.chars().take(40).collect();
        let v: f64 = cell
            .parse()
            .map_err(|_| err(source, format!("line {line}: '{shown}' is not a number")))?;
        if !v.is_finite() {
            return Err(err(source, format!("line {line}: '{shown}' is not finite")));
        }
        out.push(v);
        Ok(())
    };
    if !is_header {
        take(&first)?;
    }
    for r in records {
        let r = r.map_err(|e| csv_error(source, &e, &newlines))?;
        if !blank(&r) {
            take(&r)?;
        }
    }
    if out.is_empty() {
        return Err(err(source, "no values (only a header row)"));
    }
    Ok(out)
}

fn blank(r: &csv::StringRecord) -> bool {
    r.iter().all(str::is_empty)
}

/// The line of the file a record starts on, counted from 1, from the
/// record's byte offset (`newlines`: the offsets of every `\n`; the csv
/// crate's own line count misses some blank lines).
fn line_at(bytes: &[u8], newlines: &[usize], r: &csv::StringRecord) -> u64 {
    // The reported offset is where the reader resumed, before any blank
    // lines it skipped: step over them to the record's first character.
    let mut byte = r.position().map_or(0, |p| p.byte() as usize);
    while bytes.get(byte).is_some_and(|b| b.is_ascii_whitespace()) {
        byte += 1;
    }
    newlines.partition_point(|&n| n < byte) as u64 + 1
}

fn csv_error(source: &str, e: &csv::Error, newlines: &[usize]) -> Error {
    match e.position() {
        Some(p) => {
            let line = newlines.partition_point(|&n| n < p.byte() as usize) + 1;
            err(source, format!("line {line}: malformed CSV"))
        }
        None => err(source, "malformed CSV"),
    }
}
