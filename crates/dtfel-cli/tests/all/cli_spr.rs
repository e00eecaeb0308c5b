//! Command-line tests of `dtfel spr` (docs/scenario-format.md): the JSON object, verdicts checked
//! against independent computations (dense sampling of `Re H`, a hand-written
//! KYP check of the certificate), values with a leading minus sign, readable
//! output, and bad input (exit 2, one line naming the argument, no files).

use assert_cmd::Command;
use serde_json::Value;
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------------------
// Running the binary

fn dtfel() -> Command {
    Command::cargo_bin("dtfel").expect("the dtfel binary")
}

/// Runs `dtfel spr ARGS --json`, asserts success and parses stdout as one JSON value.
fn spr_json(num: &str, den: &str) -> Value {
    let out = dtfel()
        .args(["spr", "--num", num, "--den", den, "--json"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8(out.stdout).unwrap();
    // `from_str` rejects trailing data: stdout holds exactly one JSON value.
    let v: Value = serde_json::from_str(&s).unwrap_or_else(|e| panic!("{e}: {s}"));
    check_shape(&v);
    v
}

/// The documented keys plus the certification ones (added, never
/// renamed); certificate null or {"p": [[..]], "residual": x}.
fn check_shape(v: &Value) {
    let obj = v.as_object().expect("a JSON object");
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    let mut want = vec![
        "stable",
        "spectral_radius",
        "positive_real",
        "strictly_positive_real",
        "min_re",
        "theta_at_min",
        "certificate",
        "certified",
        "tolerance",
        "undecided_reason",
        "min_re_unproven",
    ];
    want.sort_unstable();
    assert_eq!(keys, want, "{v}");
    let certified = v["certified"].as_str().expect("certified");
    assert!(
        ["exact", "tolerance", "undecided"].contains(&certified),
        "{v}"
    );
    assert_eq!(v["tolerance"].is_f64(), certified == "tolerance", "{v}");
    assert_eq!(
        v["undecided_reason"].is_string(),
        certified == "undecided",
        "{v}"
    );
    assert!(v["stable"].is_boolean(), "{v}");
    for k in ["positive_real", "strictly_positive_real"] {
        // null exactly when undecided.
        assert_eq!(v[k].is_boolean(), certified != "undecided", "{k}: {v}");
    }
    assert!(v["spectral_radius"].as_f64().is_some(), "{v}");
    assert!(
        v["min_re_unproven"].is_null() || v["min_re_unproven"].is_string(),
        "{v}"
    );
    for k in ["min_re", "theta_at_min"] {
        assert!(v[k].is_null() || v[k].is_f64(), "{k}: {v}");
    }
    match &v["certificate"] {
        Value::Null => {}
        Value::Object(c) => {
            let mut ck: Vec<&str> = c.keys().map(|k| k.as_str()).collect();
            ck.sort_unstable();
            assert_eq!(ck, ["p", "residual"], "{v}");
            let p = matrix(&v["certificate"]["p"]);
            assert!(!p.is_empty() && p.iter().all(|r| r.len() == p.len()), "{v}");
            let r = c["residual"].as_f64().expect("residual is a number");
            assert!(r.is_finite() && r >= 0.0, "{v}");
        }
        other => panic!("certificate is neither null nor an object: {other}"),
    }
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("p is an array")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("p's rows are arrays")
                .iter()
                .map(|x| x.as_f64().expect("p's entries are numbers"))
                .collect()
        })
        .collect()
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("{k} is not a number: {v}"))
}

fn b(v: &Value, k: &str) -> bool {
    v[k].as_bool()
        .unwrap_or_else(|| panic!("{k} is not a bool: {v}"))
}

/// Coefficients as a command-line string (shortest round-trip form, spaces).
fn coeffs(c: &[f64]) -> String {
    c.iter()
        .map(|x| format!("{x:?}"))
        .collect::<Vec<_>>()
        .join(" ")
}

// ---------------------------------------------------------------------------
// Independent computations

/// `p(e^{j theta})` for descending coefficients (Horner in complex arithmetic).
fn eval_unit(p: &[f64], theta: f64) -> (f64, f64) {
    let (c, s) = (theta.cos(), theta.sin());
    let (mut re, mut im) = (0.0, 0.0);
    for &a in p {
        let (r2, i2) = (re * c - im * s, re * s + im * c);
        re = r2 + a;
        im = i2;
    }
    (re, im)
}

fn re_h(num: &[f64], den: &[f64], theta: f64) -> f64 {
    let (nr, ni) = eval_unit(num, theta);
    let (dr, di) = eval_unit(den, theta);
    (nr * dr + ni * di) / (dr * dr + di * di)
}

/// Dense sampling of `Re H` on `[0, pi]` (real coefficients: symmetric), then a
/// golden-section refinement around the best sample. Returns (sampled min,
/// its theta, refined min).
fn sampled_min(num: &[f64], den: &[f64]) -> (f64, f64, f64) {
    let n = 200_000;
    let h = PI / n as f64;
    let (mut best, mut arg) = (f64::INFINITY, 0.0);
    for i in 0..=n {
        let t = i as f64 * h;
        let r = re_h(num, den, t);
        if r < best {
            best = r;
            arg = t;
        }
    }
    let (mut lo, mut hi) = ((arg - h).max(0.0), (arg + h).min(PI));
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let a = hi - g * (hi - lo);
        let c = lo + g * (hi - lo);
        if re_h(num, den, a) < re_h(num, den, c) {
            hi = c;
        } else {
            lo = a;
        }
    }
    let refined = re_h(num, den, 0.5 * (lo + hi)).min(best);
    (best, arg, refined)
}

/// Checks the reported min_re and theta_at_min against sampling.
fn check_min_re(v: &Value, num: &[f64], den: &[f64]) -> f64 {
    let (sampled, _, refined) = sampled_min(num, den);
    let m = f(v, "min_re");
    assert!(
        m <= sampled + 1e-12,
        "min_re {m} above sampled min {sampled}"
    );
    assert!(
        (m - refined).abs() <= 1e-9 * (1.0 + refined.abs()),
        "min_re {m}, refined sampled min {refined}"
    );
    let t = f(v, "theta_at_min");
    let at = re_h(num, den, t);
    assert!(
        (at - m).abs() <= 1e-9 * (1.0 + m.abs()),
        "Re H(theta_at_min = {t}) = {at}, min_re {m}"
    );
    m
}

/// Roots of a real polynomial of degree 1 or 2 (descending coefficients), as (re, im).
fn roots_low(p: &[f64]) -> Vec<(f64, f64)> {
    match p.len() {
        2 => vec![(-p[1] / p[0], 0.0)],
        3 => {
            let (a, b, c) = (p[0], p[1], p[2]);
            let disc = b * b - 4.0 * a * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                vec![((-b + s) / (2.0 * a), 0.0), ((-b - s) / (2.0 * a), 0.0)]
            } else {
                let s = (-disc).sqrt();
                vec![
                    (-b / (2.0 * a), s / (2.0 * a)),
                    (-b / (2.0 * a), -s / (2.0 * a)),
                ]
            }
        }
        _ => panic!("only degrees 1 and 2"),
    }
}

fn spectral_radius(den: &[f64]) -> f64 {
    roots_low(den)
        .iter()
        .map(|(r, i)| r.hypot(*i))
        .fold(0.0, f64::max)
}

/// Cholesky of a symmetric matrix: true when it is positive definite.
fn cholesky_ok(m: &[Vec<f64>]) -> bool {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if d.is_nan() || d <= 0.0 {
                    return false;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    true
}

/// The KYP matrix M = [[A^T P A - P, A^T P b - c^T], [b^T P A - c, b^T P b - 2d]]
/// for the controllable canonical realisation of the monic H = num/den, and the
/// checks: P symmetric positive definite, -M positive definite.
fn check_certificate(p: &[Vec<f64>], num: &[f64], den: &[f64]) {
    let n = den.len() - 1;
    assert_eq!(p.len(), n, "P is {0}x{0}, H has order {n}", p.len());
    let a0 = den[0];
    let dm: Vec<f64> = den.iter().map(|x| x / a0).collect();
    let mut nm = vec![0.0; n + 1 - num.len()];
    nm.extend(num.iter().map(|x| x / a0));
    let d = nm[0];
    // c ascending: c[j] = coefficient of z^j in N - d D.
    let c: Vec<f64> = (0..n).map(|j| nm[n - j] - d * dm[n - j]).collect();
    let mut a = vec![vec![0.0; n]; n];
    for (i, row) in a.iter_mut().enumerate().take(n - 1) {
        row[i + 1] = 1.0;
    }
    for j in 0..n {
        a[n - 1][j] = -dm[n - j];
    }
    for i in 0..n {
        for j in 0..n {
            assert!(
                (p[i][j] - p[j][i]).abs() <= 1e-9 * (1.0 + p[i][j].abs()),
                "P not symmetric: {p:?}"
            );
        }
    }
    assert!(cholesky_ok(p), "P is not positive definite: {p:?}");
    // PA = P A, then A^T P A.
    let pa: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).map(|k| p[i][k] * a[k][j]).sum())
                .collect()
        })
        .collect();
    let mut m = vec![vec![0.0; n + 1]; n + 1];
    for i in 0..n {
        for j in 0..n {
            m[i][j] = (0..n).map(|k| a[k][i] * pa[k][j]).sum::<f64>() - p[i][j];
        }
        // (A^T P b)_i with b = e_n: sum_k A[k][i] P[k][n-1].
        let atpb: f64 = (0..n).map(|k| a[k][i] * p[k][n - 1]).sum();
        m[i][n] = atpb - c[i];
        m[n][i] = m[i][n];
    }
    m[n][n] = p[n - 1][n - 1] - 2.0 * d;
    let neg: Vec<Vec<f64>> = m.iter().map(|r| r.iter().map(|x| -x).collect()).collect();
    assert!(cholesky_ok(&neg), "-M is not positive definite: M = {m:?}");
}

// ---------------------------------------------------------------------------
// Verdicts

#[test]
fn spr_example_with_checked_certificate() {
    let (num, den) = ([1.0, 0.5, 0.3], [1.0, 0.2, 0.1]);
    let v = spr_json(&coeffs(&num), &coeffs(&den));
    // Independent: poles of z^2 + 0.2 z + 0.1 (complex, |z| = sqrt(0.1)).
    let rho = spectral_radius(&den);
    assert!((rho - 0.1f64.sqrt()).abs() < 1e-15);
    assert!((f(&v, "spectral_radius") - rho).abs() < 1e-10, "{v}");
    assert!(b(&v, "stable"));
    let m = check_min_re(&v, &num, &den);
    let (sampled, _, _) = sampled_min(&num, &den);
    assert!(
        sampled > 0.5,
        "the example is SPR with a wide margin: {sampled}"
    );
    assert!(m > 0.5);
    assert!(
        b(&v, "positive_real") && b(&v, "strictly_positive_real"),
        "{v}"
    );
    let p = matrix(&v["certificate"]["p"]);
    check_certificate(&p, &num, &den);
    assert!(f(&v["certificate"], "residual") < 1e-8, "{v}");
}

#[test]
fn spr_example_not_monic_gives_the_same_verdict() {
    // 2x both polynomials: the same H.
    let (num, den) = ([2.0, 1.0, 0.6], [2.0, 0.4, 0.2]);
    let v = spr_json("2 1 0.6", "2,0.4,0.2");
    let w = spr_json("1 0.5 0.3", "1 0.2 0.1");
    for k in ["stable", "positive_real", "strictly_positive_real"] {
        assert_eq!(v[k], w[k]);
    }
    assert!((f(&v, "min_re") - f(&w, "min_re")).abs() < 1e-12);
    check_min_re(&v, &num, &den);
    check_certificate(&matrix(&v["certificate"]["p"]), &num, &den);
}

#[test]
fn first_order_spr_and_strictly_proper_not_pr() {
    // (z + 0.5)/(z - 0.5): Re H >= 1/3 (at theta = pi).
    let (num, den) = ([1.0, 0.5], [1.0, -0.5]);
    let v = spr_json("1 0.5", "1 -0.5");
    assert!(b(&v, "stable") && b(&v, "strictly_positive_real") && b(&v, "positive_real"));
    let m = check_min_re(&v, &num, &den);
    assert!((m - 1.0 / 3.0).abs() < 1e-12, "{v}");
    check_certificate(&matrix(&v["certificate"]["p"]), &num, &den);

    // 1/(z + 0.5) is strictly proper: the mean of Re H is 0, so never PR.
    let (num, den) = ([1.0], [1.0, 0.5]);
    let v = spr_json("1", "1 0.5");
    let m = check_min_re(&v, &num, &den);
    assert!(m < 0.0);
    assert!(b(&v, "stable") && !b(&v, "positive_real") && !b(&v, "strictly_positive_real"));
    assert!(v["certificate"].is_null());
}

#[test]
fn paper_feedthrough_is_pr_not_spr() {
    // Error model G = (Kd z + Kp)/(z^2 + Kd z + Kp) with Kp = 0.2, Kd = 0.8 (in the
    // exact PR region), and the paper's d = -G(-1), so that H(-1) = 0.
    let (kp, kd) = (0.2, 0.8);
    let den = [1.0, kd, kp];
    let g = |t: f64| re_h(&[kd, kp], &den, t);
    let d = -(-kd + kp) / (1.0 - kd + kp);
    assert!((g(PI) + d).abs() < 1e-15);
    let num = [d, kd + d * kd, kp + d * kp];
    let v = spr_json(&coeffs(&num), &coeffs(&den));
    assert!(b(&v, "stable"));
    assert!((f(&v, "spectral_radius") - spectral_radius(&den)).abs() < 1e-10);
    // Independently: Re H >= 0 on a dense grid, = 0 at theta = pi.
    let (sampled, arg, _) = sampled_min(&num, &den);
    assert!(sampled > -1e-12 && sampled < 1e-12, "{sampled}");
    assert!((arg - PI).abs() < 1e-3, "{arg}");
    assert!(re_h(&num, &den, PI).abs() < 1e-12);
    let m = f(&v, "min_re");
    assert!(m.abs() < 1e-10, "{v}");
    assert!(m <= sampled + 1e-12);
    let t = f(&v, "theta_at_min");
    assert!((t.abs() - PI).abs() < 1e-6, "theta_at_min {t}");
    assert!(b(&v, "positive_real"), "{v}");
    assert!(!b(&v, "strictly_positive_real"), "{v}");
    assert!(v["certificate"].is_null(), "{v}");
}

#[test]
fn unstable_examples() {
    // (z + 0.5)/(z - 2): pole at 2.
    let (num, den) = ([1.0, 0.5], [1.0, -2.0]);
    let v = spr_json("1 0.5", "1 -2");
    assert!(!b(&v, "stable"));
    assert!((f(&v, "spectral_radius") - 2.0).abs() < 1e-12);
    assert!(!b(&v, "positive_real") && !b(&v, "strictly_positive_real"));
    assert!(v["certificate"].is_null());
    check_min_re(&v, &num, &den);

    // (3z - 5)/(z - 2) = 3 + 1/(z - 2): Re H >= 2 on the circle, but unstable,
    // so neither PR nor SPR.
    let (num, den) = ([3.0, -5.0], [1.0, -2.0]);
    let (sampled, _, _) = sampled_min(&num, &den);
    assert!(sampled > 1.9);
    let v = spr_json("3 -5", "1 -2");
    assert!(!b(&v, "stable"));
    assert!(
        !b(&v, "positive_real") && !b(&v, "strictly_positive_real"),
        "{v}"
    );
    assert!(v["certificate"].is_null());
    let m = check_min_re(&v, &num, &den);
    assert!((m - 2.0).abs() < 1e-12);
}

#[test]
fn marginal_examples() {
    // (z + 1)/(z - 1): Re H = 0 on the circle away from the pole, residue 2 > 0:
    // PR (Definition 1), never SPR.
    let (num, den) = ([1.0, 1.0], [1.0, -1.0]);
    for i in 1..=1000 {
        let t = PI * i as f64 / 1000.0;
        assert!(re_h(&num, &den, t).abs() < 1e-10);
    }
    let v = spr_json("1 1", "1 -1");
    assert!(!b(&v, "stable"), "a pole on the circle is not Schur: {v}");
    assert!((f(&v, "spectral_radius") - 1.0).abs() < 1e-12);
    assert!(b(&v, "positive_real"), "{v}");
    assert!(!b(&v, "strictly_positive_real"), "{v}");
    assert!(v["certificate"].is_null(), "{v}");
    if let Some(m) = v["min_re"].as_f64() {
        assert!(m.abs() < 1e-10, "{v}");
    }

    // 1/(z - 1): Re H = -1/2 on the circle: not PR.
    for i in 1..=100 {
        let t = PI * i as f64 / 100.0;
        assert!((re_h(&[1.0], &den, t) + 0.5).abs() < 1e-12);
    }
    let v = spr_json("1", "1 -1");
    assert!(
        !b(&v, "positive_real") && !b(&v, "strictly_positive_real"),
        "{v}"
    );
    assert!(v["certificate"].is_null());
}

// ---------------------------------------------------------------------------
// Arguments as users type them

#[test]
fn leading_minus_values() {
    let forms: [&[&str]; 4] = [
        &["spr", "--num", "-0.5 1", "--den", "1 0.5", "--json"],
        &["spr", "--num=-0.5,1", "--den=1,0.5", "--json"],
        &["spr", "--num", "-0.5,1", "--den", "1, 0.5", "--json"],
        &["spr", "--den", "1 0.5", "--num", " -0.5  1 ", "--json"],
    ];
    let mut outs = Vec::new();
    for args in forms {
        let out = dtfel().args(args).output().unwrap();
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        check_shape(&v);
        outs.push(v);
    }
    assert!(outs.iter().all(|v| *v == outs[0]), "{outs:?}");
    // (-0.5 z + 1)/(z + 0.5): at theta = pi, H = 1.5 / -0.5 = -3.
    let v = &outs[0];
    let m = check_min_re(v, &[-0.5, 1.0], &[1.0, 0.5]);
    assert!((m + 3.0).abs() < 1e-12);
    assert!(!b(v, "positive_real"));

    // A single negative value and a negative leading denominator coefficient.
    let out = dtfel()
        .args(["spr", "--num", "-1", "--den", "-1 -0.5", "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // -1/(-z - 0.5) = 1/(z + 0.5).
    check_min_re(&v, &[1.0], &[1.0, 0.5]);
}

#[test]
fn readable_output() {
    let out = dtfel()
        .args(["spr", "--num", "1 0.5 0.3", "--den", "1 0.2 0.1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(serde_json::from_str::<Value>(&s).is_err(), "not JSON: {s}");
    for word in [
        "stable",
        "positive real",
        "strictly positive real",
        "min Re H",
        "KYP certificate",
    ] {
        assert!(s.contains(word), "missing '{word}' in:\n{s}");
    }
    let out = dtfel()
        .args(["spr", "--num", "1 0.5", "--den", "1 -2"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("positive real") && s.contains("no"), "{s}");
}

// ---------------------------------------------------------------------------
// Bad input

/// Runs `dtfel ARGS` in an empty temporary directory and asserts: exit 2, one line
/// on stderr containing `name`, no panic message, nothing on stdout, no files.
fn assert_usage_error(args: &[&str], name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dtfel().current_dir(dir.path()).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: not one line: {stderr:?}"
    );
    assert!(stderr.ends_with('\n'));
    assert!(
        stderr.contains(name),
        "{args:?}: '{name}' not in {stderr:?}"
    );
    for s in [&stderr, &stdout] {
        assert!(
            !s.contains("panicked") && !s.contains("internal error"),
            "{args:?}: {s}"
        );
    }
    assert!(stdout.is_empty(), "{args:?}: {stdout}");
    assert_empty(dir.path(), args);
}

fn assert_empty(dir: &Path, args: &[&str]) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{args:?} wrote {left:?}");
}

#[test]
fn bad_coefficients() {
    let cases: &[(&str, &str, &str)] = &[
        ("", "1 2", "--num"),
        ("   ", "1 2", "--num"),
        (" , ,", "1 2", "--num"),
        ("1 x", "1 2", "--num"),
        ("1;2", "1 2", "--num"),
        ("0x10", "1 2", "--num"),
        ("NaN", "1 2", "--num"),
        ("1 nan", "1 2", "--num"),
        ("inf", "1 2", "--num"),
        ("-inf 1", "1 2", "--num"),
        ("1e999", "1 2", "--num"),
        ("1", "", "--den"),
        ("1", "a b", "--den"),
        ("1", "1 NaN", "--den"),
        ("1", "1 -inf", "--den"),
        ("1", "1e999 1", "--den"),
        ("1", "-1e999", "--den"),
    ];
    for (num, den, name) in cases {
        assert_usage_error(&["spr", "--num", num, "--den", den], name);
        assert_usage_error(&["spr", "--num", num, "--den", den, "--json"], name);
    }
}

#[test]
fn zero_leading_denominator_and_improper() {
    for den in ["0 1", "0", "0 0", "0,0,1"] {
        assert_usage_error(&["spr", "--num", "1", "--den", den], "--den");
    }
    // Improper: deg N > deg D.
    assert_usage_error(&["spr", "--num", "1 2 3", "--den", "1 2"], "--num");
    assert_usage_error(&["spr", "--num", "1 0", "--den", "2", "--json"], "--num");
}

#[test]
fn missing_and_unknown_arguments() {
    assert_usage_error(&["spr", "--num", "1"], "--den");
    assert_usage_error(&["spr", "--den", "1 0.5"], "--num");
    assert_usage_error(
        &["spr", "--num", "1", "--den", "1 0.5", "--bogus"],
        "--bogus",
    );
    assert_usage_error(&["spr", "--num", "1", "--num", "2", "--den", "1"], "--num");
    assert_usage_error(&["spr", "--num", "1", "--den", "1 0.5", "extra"], "extra");
    assert_usage_error(&["frobnicate"], "frobnicate");
}

// ---------------------------------------------------------------------------
// Certification (docs/analysis.md) and batch mode

/// Issue 11: a pole pair at radius 1 - 1e-8 was "not PR" with min_re of the
/// wrong sign; it is SPR, exactly, with a positive minimum.
#[test]
fn near_circle_pair_is_spr_exactly() {
    let v = spr_json(
        "894268.9653678215 2781271.6619468024 3242733.9635538952 1269136.8535331062 -410253.23804226075 -370175.58942578663",
        "1.0 3.110107805663607 3.62613103128528 1.4191890543460368 -0.45876181107185665 -0.4139444007222871",
    );
    assert_eq!(v["certified"], "exact", "{v}");
    assert_eq!(v["strictly_positive_real"], true, "{v}");
    assert!(v["min_re"].as_f64().unwrap() > 0.0, "{v}");
}

/// Issue 12: normalising underflowed the numerator to 0 (then "PR").
#[test]
fn tiny_scale_is_not_pr() {
    let v = spr_json("1e-200", "1e200 0.5");
    assert_eq!(v["positive_real"], false, "{v}");
    assert_eq!(v["certified"], "exact", "{v}");
}

/// Runs `spr --batch -` on `input` (exit 0 required): the output objects
/// and stderr.
fn batch(input: String) -> (Vec<Value>, String) {
    let out = dtfel()
        .args(["spr", "--batch", "-"])
        .write_stdin(input)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let lines = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (lines, String::from_utf8_lossy(&out.stderr).into_owned())
}

/// `--batch`: one output line per input line, in order, equal to what
/// `spr --json` prints plus "line"; bad lines give error objects naming
/// the line (exit 0, stderr counts them); `-` reads stdin.
#[test]
fn batch_lines_in_order_with_error_objects() {
    let systems = [
        ("[1, 0.5]", "[1, -0.5]", "1 0.5", "1 -0.5"),
        ("[0, 1]", "[1, 0]", "0 1", "1 0"),
        ("[1, 1]", "[1, 0]", "1 1", "1 0"),
        ("[2, 0.3, 0.1]", "[1, 0.2, 0.05]", "2 0.3 0.1", "1 0.2 0.05"),
    ];
    let mut input = String::new();
    for (i, (n, d, _, _)) in systems.iter().enumerate() {
        input.push_str(&format!("{{\"num\": {n}, \"den\": {d}}}\n"));
        if i == 1 {
            input.push_str("{\"num\": [1], \"den\": [1, 0.5], \"extra\": 1}\n");
            input.push_str("not json\n");
            input.push('\n');
        }
    }
    let (lines, stderr) = batch(input);
    assert!(
        stderr.contains("2 bad line(s)") && stderr.contains("line 3"),
        "{stderr}"
    );
    assert_eq!(lines.len(), 6);
    let line_numbers: Vec<u64> = lines.iter().map(|v| v["line"].as_u64().unwrap()).collect();
    assert_eq!(line_numbers, [1, 2, 3, 4, 6, 7]);
    for bad in [&lines[2], &lines[3]] {
        let e = bad["error"].as_str().expect("an error object");
        assert!(e.starts_with(&format!("line {}", bad["line"])), "{e}");
    }
    assert!(lines[2]["error"].as_str().unwrap().contains("extra"));
    for (v, (_, _, n, d)) in [&lines[0], &lines[1], &lines[4], &lines[5]]
        .iter()
        .zip(&systems)
    {
        let mut single = spr_json(n, d);
        single["line"] = v["line"].clone();
        assert_eq!(**v, single);
    }
}

/// `--batch` with a file that does not exist: exit 2 naming the argument.
#[test]
fn batch_missing_file_is_refused() {
    let out = dtfel()
        .args(["spr", "--batch", "/nonexistent/batch.jsonl"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--batch"));
}

/// `--batch` reads each coefficient as the f64 nearest its decimal, as
/// `--num`/`--den` do, so a verdict "exact for the input" is for the same
/// input in both modes. JSON's fast float parsing can miss by one unit in the
/// last place (this system's `min_re` differed in its last digits, and a
/// verdict near the boundary could differ); each line here must give exactly
/// what the single-system command gives.
#[test]
fn batch_reads_coefficients_as_the_nearest_f64_like_the_arguments() {
    let mut systems = vec![(
        "0.9641532750770685 0.5410462796616011 0.07923489689955754".to_string(),
        "1.0 0.008382927321899878 0.35522371695606736".to_string(),
    )];
    // 17-significant-digit decimals, where a best-effort parser rounds wrongly most often.
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        format!("0.{:017}", state % 100_000_000_000_000_000)
    };
    for _ in 0..24 {
        let num = format!("{} {} {}", next(), next(), next());
        let den = format!("1 {} {}", next(), next());
        systems.push((num, den));
    }
    let as_json = |s: &str| format!("[{}]", s.split(' ').collect::<Vec<_>>().join(", "));
    let input: String = systems
        .iter()
        .map(|(n, d)| format!("{{\"num\": {}, \"den\": {}}}\n", as_json(n), as_json(d)))
        .collect();
    let (lines, _) = batch(input);
    assert_eq!(lines.len(), systems.len());
    for (v, (n, d)) in lines.iter().zip(&systems) {
        let mut single = spr_json(n, d);
        single["line"] = v["line"].clone();
        assert_eq!(*v, single, "num {n} den {d}");
    }
}
