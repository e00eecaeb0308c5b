//! Parsing of command-line values: coefficient lists, ranges, feedthrough.

use crate::exit::usage;
use anyhow::Result;

/// Most numbers one list may hold: coefficient lists and gain vectors of
/// higher degree would take minutes to analyse (the bad-input catalogue's
/// `--gains` with 20 000 values never finished).
pub const MAX_LIST: usize = 200;

/// Parses a list of numbers separated by spaces and/or commas (`"-0.5 1"`,
/// `"-0.5,1"`), naming the argument in errors.
pub fn number_list(arg: &str, s: &str) -> Result<Vec<f64>> {
    // Commas separate values as spaces do, but an empty place between commas
    // ("1,,2", ",1", "1,") is refused: dropping it would shift every later
    // coefficient by one power of z.
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() > 1 {
        if let Some(i) = parts.iter().position(|p| p.trim().is_empty()) {
            return Err(usage(format!(
                "{arg}: an empty value between commas (comma {}); write 0 for a zero coefficient",
                i.max(1)
            )));
        }
    }
    let tokens: Vec<&str> = parts.iter().flat_map(|p| p.split_whitespace()).collect();
    if tokens.len() > MAX_LIST {
        return Err(usage(format!(
            "{arg}: {} values (at most {MAX_LIST})",
            tokens.len()
        )));
    }
    let mut out = Vec::with_capacity(tokens.len());
    for (i, tok) in tokens.iter().enumerate() {
        let shown = crate::exit::echo(tok);
        let v: f64 = tok.parse().map_err(|_| {
            usage(format!(
                "{arg}: '{shown}' (value {}) is not a number",
                i + 1
            ))
        })?;
        if !v.is_finite() {
            return Err(usage(format!(
                "{arg}: '{shown}' (value {}) is not finite",
                i + 1
            )));
        }
        out.push(v);
    }
    if out.is_empty() {
        return Err(usage(format!("{arg}: no numbers given")));
    }
    Ok(out)
}
