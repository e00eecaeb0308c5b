//! The JSON objects of the analysis interfaces (`spr --json`, `gains --json`,
//! `design --json`, docs/analysis.md), built once for every front end: the
//! command line prints them and the Python package returns them, so the two
//! cannot drift apart. Field order is the documented order.

use crate::gains::design::{Design, MarginKind, Requirement};
use crate::gains::{ErrorModel, Feedthrough, GainAnalysis};
use crate::lti::Complex64;
use crate::passivity::{Certificate, Certified, SprSettings, Verdict};
use serde_json::{Value, json};

/// `{"p": [[..]], "residual": x}`: a KYP certificate's `P` by rows and its
/// Riccati residual.
pub fn certificate_json(c: &Certificate) -> Value {
    let rows: Vec<Vec<f64>> = (0..c.p.nrows())
        .map(|i| (0..c.p.ncols()).map(|j| c.p[(i, j)]).collect())
        .collect();
    json!({ "p": rows, "residual": c.residual })
}

/// Complex numbers (poles) as `[[re, im], ..]`.
pub fn complex_list_json(zs: &[Complex64]) -> Value {
    json!(zs.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>())
}

/// Adds how a verdict is proven to a JSON object: `certified` (`exact`,
/// `tolerance`, `undecided`), `tolerance` (with `tolerance`) and
/// `undecided_reason` (with `undecided`), `min_re_unproven` (why `min_re`
/// is only an upper bound, or null when it is proven); `positive_real` and
/// `strictly_positive_real` become null when undecided, so no unproven
/// verdict is ever read as one. A value that is not an object is left alone.
pub fn add_certified_json(obj: &mut Value, v: &Verdict) {
    let Some(o) = obj.as_object_mut() else {
        return;
    };
    o.insert("certified".into(), v.certified.label().into());
    o.insert(
        "tolerance".into(),
        match v.certified {
            Certified::Tolerance(t) => t.into(),
            _ => Value::Null,
        },
    );
    o.insert(
        "undecided_reason".into(),
        match &v.certified {
            Certified::Undecided(r) => r.clone().into(),
            _ => Value::Null,
        },
    );
    o.insert(
        "min_re_unproven".into(),
        v.min_re_unproven.clone().map_or(Value::Null, Value::from),
    );
    if !v.certified.is_proven() {
        o.insert("positive_real".into(), Value::Null);
        o.insert("strictly_positive_real".into(), Value::Null);
    }
}

/// The object of one PR/SPR test of `H(z)` (`dtfel spr --json`):
/// `stable, spectral_radius, positive_real, strictly_positive_real, min_re,
/// theta_at_min, certificate` and the certification fields.
pub fn verdict_json(v: &Verdict) -> Value {
    let mut obj = json!({
        "stable": v.stable,
        "spectral_radius": v.spectral_radius,
        "positive_real": v.positive_real,
        "strictly_positive_real": v.strictly_positive_real,
        "min_re": v.min_re,
        "theta_at_min": v.theta_at_min,
        "certificate": v.certificate.as_ref().map(certificate_json),
    });
    add_certified_json(&mut obj, v);
    obj
}

/// The object of one gain vector's analysis (`dtfel gains --gains .. --json`):
/// gains, Schur, poles, `d`, `d*`, the PR/SPR verdict, the paper's conditions
/// (21)–(24) and Theorem 2 for two taps, the certificate.
pub fn analysis_json(a: &GainAnalysis) -> Value {
    let v = &a.verdict;
    let mut obj = json!({
        "gains": a.gains,
        "schur": a.schur,
        "poles": complex_list_json(&a.poles),
        "spectral_radius": v.spectral_radius,
        "d_choice": a.choice.label(),
        "d": a.d,
        "d_star": a.d_star,
        "positive_real": v.positive_real,
        "strictly_positive_real": v.strictly_positive_real,
        "min_re": v.min_re,
        "theta_at_min": v.theta_at_min,
        "paper_conditions": a.paper.map(|p| json!({
            "kp": p.kp, "kd": p.kd,
            "c21": p.c21, "c22": p.c22, "c23": p.c23, "c24": p.c24,
            "value_23": p.v23, "value_24": p.v24,
            "all": p.all(),
        })),
        "theorem2": a.theorem2.map(|t| json!({
            "d": t.d, "i": t.i_schur, "ii": t.ii, "iii": t.iii,
            "value_ii": t.ii_value, "value_iii": t.iii_value, "all": t.holds(),
        })),
        "certificate": v.certificate.as_ref().map(certificate_json),
    });
    add_certified_json(&mut obj, v);
    obj
}

/// A designed gain vector checked by the same analysis as `dtfel gains`:
/// the analysis and whether the requirement holds for it (a design that
/// fails its own check is a bug the caller reports).
pub fn verify_design(
    found: &Design,
    choice: Feedthrough,
    require: Requirement,
) -> crate::Result<(GainAnalysis, bool)> {
    let analysis =
        ErrorModel::new(&found.gains).and_then(|m| m.analyse(choice, &SprSettings::default()))?;
    let holds = match require {
        Requirement::Schur => analysis.schur,
        Requirement::Pr => analysis.verdict.positive_real,
        Requirement::Spr => analysis.verdict.strictly_positive_real,
    };
    Ok((analysis, holds))
}

/// The object of a design (`dtfel design --json`): the gains, the
/// requirement, `d`, the margin with what it covers, whether the check of
/// [`verify_design`] passed, and that check's [`analysis_json`].
pub fn design_json(
    found: &Design,
    choice: Feedthrough,
    require: Requirement,
    analysis: &GainAnalysis,
    verified: bool,
) -> Value {
    json!({
        "gains": found.gains,
        "require": require.name(),
        "d_choice": choice.label(),
        "d": found.d,
        "margin": found.margin,
        "margin_definition": "radius of the largest ball in gain space around the gains whose points all satisfy the requirement; the reported margin is a proven lower bound of it, never larger",
        "margin_kind": match found.margin_kind {
            MarginKind::SchurDistance => "schur_distance",
            MarginKind::ProvenLowerBound => "proven_lower_bound",
        },
        "margin_covers": found.margin_kind.describe(choice, require),
        "verified": verified,
        "evaluations": found.evaluations,
        "analysis": analysis_json(analysis),
    })
}
