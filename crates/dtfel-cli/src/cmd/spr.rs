//! `dtfel spr --num .. --den .. [--json]`: the exact PR/SPR test of `H = N/D`.

use super::{add_certified_json, certificate_json, print_table, verdict_lines};
use crate::cli::SprArgs;
use crate::exit::from_lib;
use crate::parse::number_list;
use anyhow::Result;
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
use serde_json::json;

/// Runs the command.
pub fn run(args: &SprArgs) -> Result<()> {
    let num = number_list("--num", &args.num)?;
    let den = number_list("--den", &args.den)?;
    let h = TransferFunction::with_names(&num, &den, "--num", "--den").map_err(|e| match e {
        dtfel::Error::Improper { num, den } => crate::exit::usage(format!(
            "--num: degree {num} exceeds the degree {den} of --den (H must be proper)"
        )),
        other => from_lib(other),
    })?;
    let v = analyse(&h, &SprSettings::default()).map_err(from_lib)?;
    if args.json {
        let mut obj = json!({
            "stable": v.stable,
            "spectral_radius": v.spectral_radius,
            "positive_real": v.positive_real,
            "strictly_positive_real": v.strictly_positive_real,
            "min_re": v.min_re,
            "theta_at_min": v.theta_at_min,
            "certificate": v.certificate.as_ref().map(certificate_json),
        });
        add_certified_json(&mut obj, &v);
        println!("{}", serde_json::to_string_pretty(&obj)?);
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
