//! Parsing of command-line values: coefficient lists, ranges, feedthrough.

use crate::exit::usage;
use anyhow::Result;

/// Parses a list of numbers separated by spaces and/or commas (`"-0.5 1"`,
/// `"-0.5,1"`), naming the argument in errors.
pub fn number_list(arg: &str, s: &str) -> Result<Vec<f64>> {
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
    }
}
