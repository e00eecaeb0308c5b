//! `dtfel design`: the designed gains pass `dtfel gains` with the stated
//! requirement; infeasible requests are refused with the reason.

use assert_cmd::Command;
use serde_json::Value;

fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8(o.stdout).unwrap(),
        String::from_utf8(o.stderr).unwrap(),
    )
}

fn design(args: &[&str]) -> Value {
    let mut all = vec!["design", "--json"];
    all.extend_from_slice(args);
    let (code, out, err) = run(&all);
    assert_eq!(code, Some(0), "{err}");
    serde_json::from_str(&out).unwrap()
}

fn gains_json(k: &[f64], d: &str) -> Value {
    let list = k
        .iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(" ");
    let (code, out, err) = run(&["gains", "--gains", &list, "--d", d, "--json"]);
    assert_eq!(code, Some(0), "{err}");
    serde_json::from_str(&out).unwrap()
}

fn gains_of(v: &Value) -> Vec<f64> {
    v["gains"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn designed_gains_pass_gains_with_the_requirement() {
    for (taps, d, req, field) in [
        ("2", "spr", "spr", "strictly_positive_real"),
        ("3", "spr", "spr", "strictly_positive_real"),
        ("2", "paper", "pr", "positive_real"),
        ("2", "0.5", "spr", "strictly_positive_real"),
        ("4", "paper", "schur", "schur"),
    ] {
        let v = design(&["--taps", taps, "--d", d, "--require", req]);
        let k = gains_of(&v);
        assert_eq!(k.len(), taps.parse::<usize>().unwrap());
        let g = gains_json(&k, d);
        assert_eq!(g[field], true, "{taps} {d} {req}: {g}");
        assert!(v["margin"].as_f64().unwrap() > 0.0);
        assert_eq!(v["verified"], true);
    }
}

#[test]
fn two_tap_schur_margin_is_the_inradius_of_the_stability_triangle() {
    // The Schur region of z^2 + Kd z + Kp is the triangle (-1, 0), (1, 2), (1, -2):
    // area 4, perimeter 4 + 4 sqrt(2), inradius 2 area / perimeter.
    let r = 2.0 * 4.0 / (4.0 + 4.0 * 2f64.sqrt());
    let v = design(&["--taps", "2", "--require", "schur"]);
    let m = v["margin"].as_f64().unwrap();
    assert!((m - r).abs() < 1e-4, "{m} vs {r}");
    let k = gains_of(&v);
    // The incentre: on Kd = 0 where 1 - Kp = (1 + Kp) / sqrt(2).
    let kp = (2f64.sqrt() - 1.0) / (2f64.sqrt() + 1.0);
    assert!((k[0] - kp).abs() < 1e-3 && k[1].abs() < 1e-3, "{k:?}");
}

#[test]
fn infeasible_requests_are_refused_with_the_reason() {
    for (args, needle) in [
        (
            vec!["design", "--taps", "2", "--d", "paper", "--require", "spr"],
            "H(-1) = 0",
        ),
        (
            vec!["design", "--taps", "2", "--d", "0", "--require", "spr"],
            "mean of Re H",
        ),
        (
            vec!["design", "--taps", "2", "--d", "-1", "--require", "pr"],
            "mean of Re H",
        ),
        (vec!["design", "--taps", "0"], "--taps"),
        (vec!["design", "--taps", "9"], "--taps"),
        (
            vec!["design", "--taps", "2", "--require", "stable"],
            "--require",
        ),
        (vec!["design", "--taps", "2", "--d", "nan"], "--d"),
    ] {
        let (code, out, err) = run(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1);
        assert!(out.is_empty());
    }
}

/// Issue 11: `--taps 2 --require spr` claimed "every gain vector within this
/// distance also satisfies spr", true only with d re-chosen per gain vector;
/// the words now say so, and a fixed d says "same d".
#[test]
fn margin_says_what_it_covers() {
    let (code, out, err) = run(&["design", "--taps", "2", "--require", "spr"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(out.contains("re-chosen"), "{out}");
    let v = design(&["--taps", "2", "--require", "spr"]);
    assert_eq!(v["margin_kind"], "schur_distance");
    let v = design(&["--taps", "2", "--require", "pr", "--d", "1"]);
    assert_eq!(v["margin_kind"], "proven_lower_bound");
    assert!(v["margin_covers"].as_str().unwrap().contains("same d"));
}

/// Issue 12: `--d 1e-12 --require spr` was infeasible, though K = [0, 0]
/// (H = 1e-12) is SPR.
#[test]
fn tiny_fixed_d_is_feasible() {
    let v = design(&["--taps", "2", "--d", "1e-12", "--require", "spr"]);
    let m = v["margin"].as_f64().unwrap();
    assert!(m > 0.0 && m < 1e-11, "{v}");
    let g = gains_json(&gains_of(&v), "1e-12");
    assert_eq!(g["strictly_positive_real"], true);
}
