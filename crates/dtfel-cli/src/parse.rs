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
    let count = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .count();
    if count > MAX_LIST {
        return Err(usage(format!("{arg}: {count} values (at most {MAX_LIST})")));
    }
    let mut out = Vec::new();
    for (i, tok) in s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .enumerate()
    {
        let v: f64 = tok
            .parse()
            .map_err(|_| usage(format!("{arg}: '{tok}' (value {}) is not a number", i + 1)))?;
        if !v.is_finite() {
            return Err(usage(format!(
                "{arg}: '{tok}' (value {}) is not finite",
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists() {
        assert_eq!(number_list("--num", "-0.5 1").unwrap(), vec![-0.5, 1.0]);
        assert_eq!(number_list("--num", "-0.5,1").unwrap(), vec![-0.5, 1.0]);
        assert_eq!(
            number_list("--num", " 1, 2  3 ").unwrap(),
            vec![1.0, 2.0, 3.0]
        );
        assert!(number_list("--num", "").is_err());
        assert!(number_list("--num", "1 x").is_err());
        assert!(number_list("--num", "nan").is_err());
        assert!(number_list("--num", "1 inf").is_err());
        let long = vec!["1"; MAX_LIST + 1].join(" ");
        let e = number_list("--gains", &long).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("--gains: {} values (at most {MAX_LIST})", MAX_LIST + 1)
        );
        assert_eq!(
            number_list("--num", &vec!["1"; MAX_LIST].join(","))
                .unwrap()
                .len(),
            MAX_LIST
        );
    }
}
