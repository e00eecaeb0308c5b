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

#[cfg(test)]
mod tests {
    use super::*;

    fn col(text: &str, c: Option<&str>, h: Option<bool>) -> Result<Vec<f64>> {
        column("r.csv", text.as_bytes(), c, h)
    }

    fn msg(r: Result<Vec<f64>>) -> String {
        r.unwrap_err().to_string()
    }

    #[test]
    fn a_row_with_a_number_is_data_not_a_header() {
        // Issue 12: row 1 with one non-numeric cell was taken as a header,
        // shifting the reference by one step.
        assert!(msg(col("x,1\n2,3\n", None, None)).contains("line 1: 'x' is not a number"));
        assert_eq!(col("t,x\n1,2\n3,4\n", None, None).unwrap(), vec![1.0, 3.0]);
        assert_eq!(
            col("t,x\n1,2\n3,4\n", Some("x"), None).unwrap(),
            vec![2.0, 4.0]
        );
        assert_eq!(col("1\n2\n", None, None).unwrap(), vec![1.0, 2.0]);
        // The section decides when it says so.
        assert_eq!(col("7\n2\n", None, Some(true)).unwrap(), vec![2.0]);
        assert!(msg(col("a\n2\n", None, Some(false))).contains("line 1: 'a'"));
        assert!(msg(col("1,2\n", Some("x"), None)).contains("needs a header row"));
        assert!(msg(col("a,b\n1,2\n", Some("c"), None)).contains("no column 'c' (columns: a, b)"));
    }

    #[test]
    fn a_byte_order_mark_is_ignored() {
        assert_eq!(
            column("r.csv", b"\xEF\xBB\xBF0.5\n1\n", None, None).unwrap(),
            vec![0.5, 1.0]
        );
        assert_eq!(
            column("r.csv", b"\xEF\xBB\xBFx\n0.5\n", Some("x"), None).unwrap(),
            vec![0.5]
        );
    }

    #[test]
    fn line_numbers_count_blank_lines() {
        let e = msg(col("1\n\n\n2\nzz\n", None, None));
        assert!(e.contains("line 5: 'zz'"), "{e}");
        let e = msg(col("h\n\n1\n\ninf\n", None, None));
        assert!(e.contains("line 5: 'inf' is not finite"), "{e}");
        let e = msg(col("a,b\n1,2\n3\n", Some("b"), None));
        assert!(e.contains("line 3: no column 2"), "{e}");
        assert_eq!(col("\n\n1\n\n2\n\n", None, None).unwrap(), vec![1.0, 2.0]);
    }

    #[test]
    fn empty_and_malformed() {
        assert!(msg(col("", None, None)).contains("no rows"));
        assert!(msg(col("\n \n", None, None)).contains("no rows"));
        assert!(msg(col("x\n", None, None)).contains("no values"));
        assert!(msg(column("r.csv", b"1\n\xff\n", None, None)).contains("line 2: not UTF-8"));
        let e = msg(col("1\n2\n", None, None).and_then(|_| col("q", None, Some(false))));
        assert!(e.starts_with("reference.file: r.csv: line 1"), "{e}");
    }
}
