//! One module per command.

pub mod design;
pub mod gains;
pub mod merge;
pub mod reproduce;
pub mod simulate;
pub mod simulate_general;
pub mod spr;
pub mod study;
pub mod sweep;

use dtfel::lti::Complex64;
use dtfel::passivity::Verdict;

/// Formats a complex number compactly (each part as [`fmt_num`] writes it:
/// `1e154`, not 155 digits).
pub fn fmt_complex(z: &Complex64) -> String {
    if z.im == 0.0 {
        fmt_num(z.re)
    } else {
        format!(
            "{} {} {}j",
            fmt_num(z.re),
            if z.im < 0.0 { "-" } else { "+" },
            fmt_num(z.im.abs())
        )
    }
}

/// What to do when the feedthrough `d` cannot be computed for the gains:
/// the same advice from `gains --d` and from a scenario's `controller.d`,
/// each in its own spelling (`name` is `--d` or `d`; `paper` and `spr` are
/// how the choices are written there: `--d paper` or `d = "paper"`). `A + I` singular means a
/// pole at `z = -1`, on the unit circle, where `d*` (and so `spr`) is
/// undefined too: only a number is left.
pub fn d_undefined_hint(e: &dtfel::Error, name: &str, paper: &str, spr: &str) -> Option<String> {
    let singular = dtfel::Error::SingularFeedthrough.to_string();
    let reason = match e {
        dtfel::Error::Invalid { field, reason } if field == "controller.d" => reason.clone(),
        other => other.to_string(),
    };
    if reason == singular {
        Some(format!(
            "use a number for {name} ({spr} is undefined too: d* needs every pole off the unit circle, and z = -1 is on it)"
        ))
    } else if matches!(e, dtfel::Error::UnitCirclePoles { .. })
        || (reason.starts_with("d* is undefined") && reason.contains("unit circle"))
    {
        Some(format!("use {paper} or a number"))
    } else {
        None
    }
}

/// A grid coordinate as `regions.csv` (`gains`) and `map.csv` (`sweep`)
/// write it: the point's value ([`dtfel::gains::GridAxis::value`], the
/// nearest `f64` to `LO + i * step`) in shortest round-trip form, so
/// `-1.5:1.5:31` is written `-1.5, -1.4, .., 1.5`. Every grid writer uses
/// this one function, so the files of the same axes agree cell for cell.
pub fn coordinate(x: f64) -> String {
    crate::exit::shortest(x)
}

/// Formats a number for tables (short, but exact enough to read).
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-4 && x.abs() < 1e6 {
        format!("{x:.10}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        format!("{x:.6e}")
    }
}

/// `yes` / `no`.
pub fn yn(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// The table lines describing a verdict's PR/SPR part and certificate.
/// `yes` / `no`, or `undecided` when the verdict is not proven.
fn verdict_word(v: &Verdict, b: bool) -> &'static str {
    if v.certified.is_proven() {
        yn(b)
    } else {
        "undecided"
    }
}

/// How the verdict is proven, in words (docs/analysis.md).
pub fn certified_text(c: &dtfel::passivity::Certified) -> String {
    use dtfel::passivity::Certified;
    match c {
        Certified::Exact => "exact (for the exact value of the coefficients)".into(),
        Certified::Tolerance(t) => {
            format!("up to tolerance {} (see docs/analysis.md)", fmt_num(*t))
        }
        Certified::Undecided(r) => format!("undecided: {r}"),
    }
}

pub fn verdict_lines(v: &Verdict) -> Vec<(String, String)> {
    let mut rows = vec![
        (
            "stable (Schur)".into(),
            format!(
                "{} (spectral radius {})",
                yn(v.stable),
                fmt_num(v.spectral_radius)
            ),
        ),
        (
            "positive real".into(),
            verdict_word(v, v.positive_real).into(),
        ),
        (
            "strictly positive real".into(),
            verdict_word(v, v.strictly_positive_real).into(),
        ),
        ("certified".into(), certified_text(&v.certified)),
    ];
    match (v.min_re, v.theta_at_min) {
        (Some(m), Some(t)) => rows.push((
            "min Re H(e^jθ)".into(),
            format!("{} at θ = {} rad", fmt_num(m), fmt_num(t)),
        )),
        _ => rows.push((
            "min Re H(e^jθ)".into(),
            "undefined (unit-circle poles)".into(),
        )),
    }
    if !v.unit_circle_poles.is_empty() {
        rows.push((
            "unit-circle poles".into(),
            v.unit_circle_poles
                .iter()
                .map(fmt_complex)
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    match &v.certificate {
        Some(c) => {
            rows.push((
                "KYP certificate".into(),
                format!(
                    "P > 0 with M < 0 (Cholesky of -M passed; min eig(-M) {}), Riccati residual {}",
                    fmt_num(c.min_eig_neg_m),
                    fmt_num(c.residual)
                ),
            ));
            rows.push((
                "  P".into(),
                (0..c.p.nrows())
                    .map(|i| {
                        format!(
                            "[{}]",
                            (0..c.p.ncols())
                                .map(|j| fmt_num(c.p[(i, j)]))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(" "),
            ));
            rows.push((
                "  Lemma 2 (P/2)".into(),
                format!(
                    "q = [{}], nu = {}, epsilon = {}, L = I; residual {}",
                    c.lemma2
                        .q
                        .iter()
                        .map(|x| fmt_num(*x))
                        .collect::<Vec<_>>()
                        .join(", "),
                    fmt_num(c.lemma2.nu),
                    fmt_num(c.lemma2.epsilon),
                    fmt_num(c.lemma2.residual)
                ),
            ));
        }
        None => rows.push((
            "KYP certificate".into(),
            if v.strictly_positive_real {
                "none found (ill-conditioned)".into()
            } else {
                "none (not SPR)".into()
            },
        )),
    }
    rows
}

/// Prints aligned `label  value` rows.
pub fn print_table(rows: &[(String, String)]) {
    let w = rows
        .iter()
        .map(|(l, _)| l.chars().count())
        .max()
        .unwrap_or(0);
    for (l, v) in rows {
        let pad = w - l.chars().count();
        println!("{l}{}  {v}", " ".repeat(pad));
    }
}
