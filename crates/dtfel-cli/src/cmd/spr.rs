//! `dtfel spr --num .. --den .. [--json]`: the exact PR/SPR test of `H = N/D`.

use super::{print_table, verdict_lines};
use crate::cli::SprArgs;
use crate::exit::from_lib;
use crate::parse::number_list;
use anyhow::Result;
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
use dtfel::report::verdict_json;
use serde_json::{Value, json};

/// Runs the command.
pub fn run(args: &SprArgs) -> Result<()> {
    if let Some(file) = &args.batch {
        return batch(file, &args.batch_out);
    }
    let num = number_list("--num", args.num.as_deref().unwrap_or_default())?;
    let den = number_list("--den", args.den.as_deref().unwrap_or_default())?;
    let h = TransferFunction::with_names(&num, &den, "--num", "--den").map_err(|e| match e {
        dtfel::Error::Improper { num, den } => crate::exit::usage(format!(
            "--num: degree {num} exceeds the degree {den} of --den (H must be proper)"
        )),
        other => from_lib(other),
    })?;
    let v = analyse(&h, &SprSettings::default()).map_err(from_lib)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&verdict_json(&v))?);
    } else {
        let mut rows = vec![(
            "H(z)".to_string(),
            format!(
                "({}) / ({})",
                poly_str(h.num().coeffs()),
                poly_str(h.den().coeffs())
            ),
        )];
        rows.extend(verdict_lines(&v));
        print_table(&rows);
    }
    Ok(())
}

/// `s` cut to 200 characters, with an ellipsis when cut.
fn clip(s: &str) -> String {
    if s.chars().count() <= 200 {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(200).collect();
        t.push('…');
        t
    }
}

/// One line of a batch file.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct BatchLine {
    num: Vec<f64>,
    den: Vec<f64>,
}

/// Most lines (systems) one batch may hold, and most bytes a line may have.
const BATCH_MAX_LINES: usize = 1_000_000;
const BATCH_MAX_LINE: usize = 65_536;

/// Lines analysed in parallel at a time (bounds the memory for stdin).
const BATCH_CHUNK: usize = 4096;

/// The result object of one line (an error object for a bad line).
fn batch_line(line_no: usize, text: &str) -> Value {
    let err = |msg: String| json!({"line": line_no, "error": msg});
    if text.len() > BATCH_MAX_LINE {
        return err(format!(
            "line {line_no}: longer than {BATCH_MAX_LINE} bytes"
        ));
    }
    let parsed: BatchLine = match serde_json::from_str(text) {
        Ok(p) => p,
        Err(e) => return err(format!("line {line_no}: {}", clip(&e.to_string()))),
    };
    for (name, v) in [("num", &parsed.num), ("den", &parsed.den)] {
        if v.len() > crate::parse::MAX_LIST {
            return err(format!(
                "line {line_no}: {name}: {} values (at most {})",
                v.len(),
                crate::parse::MAX_LIST
            ));
        }
    }
    let h = match TransferFunction::with_names(&parsed.num, &parsed.den, "num", "den") {
        Ok(h) => h,
        Err(e) => return err(format!("line {line_no}: {e}")),
    };
    match analyse(&h, &SprSettings::default()) {
        Ok(v) => {
            let mut o = verdict_json(&v);
            o.as_object_mut()
                .expect("an object")
                .insert("line".into(), line_no.into());
            o
        }
        Err(e) => err(format!("line {line_no}: {e}")),
    }
}

/// `spr --batch FILE`: JSON lines in, JSON lines out in the same order,
/// analysed in parallel (rayon), a chunk of lines at a time.
fn batch(input: &str, out: &str) -> Result<()> {
    use rayon::prelude::*;
    use std::io::{BufRead, Write};
    let reader: Box<dyn BufRead> = if input == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(input)
            .map_err(|e| crate::exit::usage(format!("--batch: cannot open '{input}': {e}")))?;
        Box::new(std::io::BufReader::new(f))
    };
    let mut results: Vec<u8> = Vec::new();
    let stdout = std::io::stdout();
    let to_stdout = out == "-";
    let (mut bad, mut first_bad, mut count) = (0usize, None, 0usize);
    let mut lines = reader.lines().enumerate();
    loop {
        let mut chunk: Vec<(usize, String)> = Vec::with_capacity(BATCH_CHUNK);
        for (i, line) in lines.by_ref() {
            let line =
                line.map_err(|e| crate::exit::usage(format!("--batch: line {}: {e}", i + 1)))?;
            if line.trim().is_empty() {
                continue;
            }
            count += 1;
            if count > BATCH_MAX_LINES {
                return Err(crate::exit::usage(format!(
                    "--batch: more than {BATCH_MAX_LINES} systems"
                )));
            }
            chunk.push((i + 1, line));
            if chunk.len() == BATCH_CHUNK {
                break;
            }
        }
        if chunk.is_empty() {
            break;
        }
        let objs: Vec<Value> = chunk.par_iter().map(|(n, t)| batch_line(*n, t)).collect();
        let mut buf = Vec::with_capacity(objs.len() * 256);
        for (o, (n, _)) in objs.iter().zip(&chunk) {
            if o.get("error").is_some() {
                bad += 1;
                first_bad.get_or_insert(*n);
            }
            serde_json::to_writer(&mut buf, o)?;
            buf.push(b'\n');
        }
        if to_stdout {
            stdout.lock().write_all(&buf)?;
        } else {
            results.extend_from_slice(&buf);
        }
    }
    if !to_stdout {
        crate::output::write_atomic(std::path::Path::new(out), &results)?;
    }
    if let Some(n) = first_bad {
        eprintln!(
            "dtfel spr --batch: {bad} bad line(s), the first at line {n} (error objects in the output)"
        );
    }
    Ok(())
}

/// `1 z^2 + 0.5 z - 0.3`-style rendering of descending coefficients.
pub fn poly_str(c: &[f64]) -> String {
    let n = c.len() - 1;
    let mut s = String::new();
    for (i, &v) in c.iter().enumerate() {
        let p = n - i;
        if v == 0.0 && n > 0 {
            continue;
        }
        let mag = super::fmt_num(v.abs());
        let sign = if v < 0.0 { "-" } else { "+" };
        if s.is_empty() {
            if v < 0.0 {
                s.push('-');
            }
        } else {
            s.push_str(&format!(" {sign} "));
        }
        s.push_str(&match p {
            0 => mag,
            1 => format!("{mag} z"),
            _ => format!("{mag} z^{p}"),
        });
    }
    if s.is_empty() { "0".into() } else { s }
}
