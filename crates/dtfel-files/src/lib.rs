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
/// by [`read_csv_bytes`], parsed by the library's reader with the `column`
/// and `header` rule of the reference that asks (`header` None: a header when
/// every cell of the first row is text).
pub fn csv_loader(
    dir: PathBuf,
) -> impl Fn(&str, Option<&str>, Option<bool>) -> dtfel::Result<Vec<f64>> + Sync {
    move |file: &str, column: Option<&str>, header: Option<bool>| -> dtfel::Result<Vec<f64>> {
        let bytes = read_csv_bytes(&dir, file)?;
        dtfel::sim::csv_ref::column(file, &bytes, column, header)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh file in the temporary folder with `bytes` (removed on drop).
    struct Temp(PathBuf);
    impl Temp {
        fn new(name: &str, bytes: &[u8]) -> Self {
            let p = std::env::temp_dir().join(format!("dtfel-files-{}-{name}", std::process::id()));
            std::fs::write(&p, bytes).unwrap();
            Temp(p)
        }
    }
    impl Drop for Temp {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }

    #[test]
    fn only_regular_files_within_the_limit_are_read() {
        let dir = std::env::temp_dir();
        assert_eq!(
            read_regular(&dir, 10).unwrap_err(),
            "cannot read: it is a directory"
        );
        #[cfg(unix)]
        assert_eq!(
            read_regular(Path::new("/dev/zero"), 10).unwrap_err(),
            "cannot read: not a regular file (a device, FIFO or socket)"
        );
        let f = Temp::new("eleven", b"0123456789\n");
        assert_eq!(read_regular(&f.0, 11).unwrap(), b"0123456789\n");
        assert_eq!(
            read_regular(&f.0, 10).unwrap_err(),
            "the file has 11 bytes, more than the 10 allowed"
        );
        let missing = dir.join("dtfel-files-no-such-file");
        assert!(
            read_regular(&missing, 10)
                .unwrap_err()
                .starts_with("cannot read: ")
        );
    }

    #[test]
    fn scenario_text_must_be_non_blank_utf8_without_nul() {
        let blank = Temp::new("blank", b" \n\t\n");
        assert_eq!(
            read_scenario_text(&blank.0).unwrap_err(),
            "the file is empty"
        );
        let nul = Temp::new("nul", b"steps = 1\0");
        assert_eq!(
            read_scenario_text(&nul.0).unwrap_err(),
            "not a text file (binary data)"
        );
        let latin1 = Temp::new("latin1", b"name = \"caf\xe9\"");
        assert_eq!(
            read_scenario_text(&latin1.0).unwrap_err(),
            "not UTF-8 text (byte 12)"
        );
        let ok = Temp::new("ok", "name = \"café\"".as_bytes());
        assert_eq!(read_scenario_text(&ok.0).unwrap(), "name = \"café\"");
    }

    #[test]
    fn a_csv_reference_error_is_the_reference_file_field() {
        let dir = std::env::temp_dir();
        let e = read_csv_bytes(&dir, "dtfel-files-no-such.csv").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("reference.file"), "{text}");
        assert!(
            text.contains("dtfel-files-no-such.csv: cannot read"),
            "{text}"
        );
        let f = Temp::new("ref.csv", b"k,xd\n0,1.5\n1,2.5\n");
        let name = f.0.file_name().unwrap().to_str().unwrap().to_string();
        let load = csv_loader(dir);
        assert_eq!(load(&name, Some("xd"), None).unwrap(), vec![1.5, 2.5]);
        // The reference's own header rule: `header = false` reads the first row as data.
        let g = Temp::new("ref-numeric.csv", b"7\n1.5\n2.5\n");
        let name = g.0.file_name().unwrap().to_str().unwrap().to_string();
        assert_eq!(load(&name, None, Some(false)).unwrap(), vec![7.0, 1.5, 2.5]);
        assert_eq!(load(&name, None, Some(true)).unwrap(), vec![1.5, 2.5]);
    }
}
