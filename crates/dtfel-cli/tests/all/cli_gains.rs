//! Command-line tests of `dtfel gains` (docs/scenario-format.md): one gain vector (JSON fields,
//! d choices, verdicts checked against independent computations, the KYP
//! certificate), the grid form (files, counts, inclusive ranges, fresh output
//! folders), values with a leading minus sign, readable output, and bad input
//! (exit 2, one line naming the argument, no files written).

use assert_cmd::Command;
use serde_json::Value;
use std::f64::consts::PI;
use std::fs;
use std::path::Path;

// ---------------------------------------------------------------------------
// Running the binary

fn dtfel() -> Command {
    Command::cargo_bin("dtfel").expect("the dtfel binary")
}

/// `dtfel ARGS` in `cwd`: asserts exit 0 and returns stdout.
fn run_ok(cwd: &Path, args: &[&str]) -> String {
    let out = dtfel().current_dir(cwd).args(args).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// `dtfel gains --gains G [EXTRA..] --json`, parsed (exactly one JSON value).
fn gains_json(gains: &str, extra: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let mut args = vec!["gains", "--gains", gains];
    args.extend_from_slice(extra);
    args.push("--json");
    let s = run_ok(dir.path(), &args);
    let v: Value = serde_json::from_str(&s).unwrap_or_else(|e| panic!("{e}: {s}"));
    check_single_shape(&v);
    assert_empty(dir.path(), &args);
    v
}

fn check_single_shape(v: &Value) {
    let obj = v.as_object().expect("a JSON object");
    for k in [
        "schur",
        "poles",
        "d",
        "d_star",
        "positive_real",
        "strictly_positive_real",
        "min_re",
        "theta_at_min",
        "paper_conditions",
        "certificate",
        "certified",
    ] {
        assert!(obj.contains_key(k), "missing {k}: {v}");
    }
    for k in ["schur", "positive_real", "strictly_positive_real"] {
        assert!(v[k].is_boolean(), "{k}: {v}");
    }
    assert!(v["d"].is_f64(), "{v}");
    assert!(v["d_star"].is_null() || v["d_star"].is_f64(), "{v}");
    for p in v["poles"].as_array().expect("poles is an array") {
        let p = p.as_array().expect("a pole is [re, im]");
        assert!(p.len() == 2 && p.iter().all(|x| x.is_f64()), "{v}");
    }
    match &v["certificate"] {
        Value::Null => {}
        Value::Object(c) => {
            let mut ck: Vec<&str> = c.keys().map(|k| k.as_str()).collect();
            ck.sort_unstable();
            assert_eq!(ck, ["p", "residual"], "{v}");
            let r = c["residual"].as_f64().expect("residual");
            assert!(r.is_finite() && r >= 0.0);
        }
        other => panic!("certificate: {other}"),
    }
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("{k} is not a number: {v}"))
}

fn b(v: &Value, k: &str) -> bool {
    v[k].as_bool()
        .unwrap_or_else(|| panic!("{k} is not a bool: {v}"))
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("p")
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn assert_empty(dir: &Path, args: &[&str]) {
    let left: Vec<_> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{args:?} wrote {left:?}");
}

// ---------------------------------------------------------------------------
// Independent computations for the error model of K = [K1 .. Km]:
// G(z) = c (zI - A)^-1 b = (Km z^(m-1) + .. + K1) / (z^m + Km z^(m-1) + .. + K1).

fn model(k: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let num: Vec<f64> = k.iter().rev().copied().collect();
    let mut den = vec![1.0];
    den.extend(k.iter().rev());
    (num, den)
}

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

fn re_g(k: &[f64], theta: f64) -> f64 {
    let (num, den) = model(k);
    let (nr, ni) = eval_unit(&num, theta);
    let (dr, di) = eval_unit(&den, theta);
    (nr * dr + ni * di) / (dr * dr + di * di)
}

/// `G(-1)`, real.
fn g_at_minus_one(k: &[f64]) -> f64 {
    let (num, den) = model(k);
    let ev = |p: &[f64]| p.iter().fold(0.0, |acc, &a| -acc + a);
    ev(&num) / ev(&den)
}

/// Sampled then golden-refined minimum of Re G over [0, pi].
fn min_re_g(k: &[f64]) -> f64 {
    let n = 100_000;
    let h = PI / n as f64;
    let (mut best, mut arg) = (f64::INFINITY, 0.0);
    for i in 0..=n {
        let t = i as f64 * h;
        let r = re_g(k, t);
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
        if re_g(k, a) < re_g(k, c) {
            hi = c;
        } else {
            lo = a;
        }
    }
    re_g(k, 0.5 * (lo + hi)).min(best)
}

/// Schur test of z^2 + Kd z + Kp (the stability triangle): Some(verdict) when
/// the point is not within `eps` of the boundary.
fn schur2(kp: f64, kd: f64, eps: f64) -> Option<bool> {
    let margin = (1.0 - kp).min(1.0 + kp - kd).min(1.0 + kp + kd);
    if margin.abs() <= eps {
        None
    } else {
        Some(margin > 0.0)
    }
}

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

/// P > 0 and -M > 0 with M = [[A^T P A - P, A^T P b - c^T], [b^T P A - c, b^T P b - 2d]],
/// A companion with last row [-K1 .. -Km], b = e_m, c = K.
fn check_certificate(p: &[Vec<f64>], k: &[f64], d: f64) {
    let n = k.len();
    assert_eq!(p.len(), n);
    let mut a = vec![vec![0.0; n]; n];
    for (i, row) in a.iter_mut().enumerate().take(n - 1) {
        row[i + 1] = 1.0;
    }
    for j in 0..n {
        a[n - 1][j] = -k[j];
    }
    assert!(cholesky_ok(p), "P not positive definite: {p:?}");
    let pa: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| (0..n).map(|q| p[i][q] * a[q][j]).sum())
                .collect()
        })
        .collect();
    let mut m = vec![vec![0.0; n + 1]; n + 1];
    for i in 0..n {
        for j in 0..n {
            m[i][j] = (0..n).map(|q| a[q][i] * pa[q][j]).sum::<f64>() - p[i][j];
        }
        m[i][n] = (0..n).map(|q| a[q][i] * p[q][n - 1]).sum::<f64>() - k[i];
        m[n][i] = m[i][n];
    }
    m[n][n] = p[n - 1][n - 1] - 2.0 * d;
    let neg: Vec<Vec<f64>> = m.iter().map(|r| r.iter().map(|x| -x).collect()).collect();
    assert!(cholesky_ok(&neg), "-M not positive definite: M = {m:?}");
}

/// Poles as sorted (re, im) pairs.
fn poles(v: &Value) -> Vec<(f64, f64)> {
    let mut p: Vec<(f64, f64)> = v["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| (z[0].as_f64().unwrap(), z[1].as_f64().unwrap()))
        .collect();
    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
    p
}

fn close_poles(got: &[(f64, f64)], want: &[(f64, f64)]) {
    assert_eq!(got.len(), want.len());
    let mut want = want.to_vec();
    want.sort_by(|a, b| a.partial_cmp(b).unwrap());
    for (g, w) in got.iter().zip(&want) {
        assert!(
            (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
            "{got:?} vs {want:?}"
        );
    }
}

// ---------------------------------------------------------------------------
// One gain vector

#[test]
fn paper_gains_with_paper_d() {
    let k = [0.8, 1.0];
    let v = gains_json("0.8 1.0", &["--d", "paper"]);
    // d = c (A + I)^-1 b = -G(-1) = -(K1 - K2)/(1 - K2 + K1) = 0.25.
    let d = -g_at_minus_one(&k);
    assert!((d - 0.25).abs() < 1e-15);
    assert!((f(&v, "d") - d).abs() < 1e-12, "{v}");
    assert!(b(&v, "schur"));
    // Poles of z^2 + z + 0.8: -0.5 +- j sqrt(0.55).
    let s = 0.55f64.sqrt();
    close_poles(&poles(&v), &[(-0.5, s), (-0.5, -s)]);
    // d* = -min Re G; PR iff min Re G + d >= 0 (here far from it).
    let m = min_re_g(&k);
    assert!(
        (f(&v, "d_star") + m).abs() < 1e-9,
        "d* {} vs {}",
        f(&v, "d_star"),
        -m
    );
    assert!((f(&v, "min_re") - (m + d)).abs() < 1e-9, "{v}");
    assert!(m + d < -1.0);
    assert!(!b(&v, "positive_real") && !b(&v, "strictly_positive_real"));
    assert!(v["certificate"].is_null());
    // Paper conditions (m = 2): (21) Kp + Kd > -1, (22) Kp - Kd > -1.
    let pc = &v["paper_conditions"];
    assert!(pc.is_object(), "{v}");
    assert_eq!(pc["c21"], Value::Bool(0.8 + 1.0 > -1.0));
    assert_eq!(pc["c22"], Value::Bool(0.8 - 1.0 > -1.0));
    let all = ["c21", "c22", "c23", "c24"].iter().all(|c| b(pc, c));
    assert_eq!(pc["all"], Value::Bool(all));
    // --d paper is the default.
    assert_eq!(gains_json("0.8 1.0", &[]), v);
}

#[test]
fn spr_d_gives_spr_with_a_certificate() {
    let k = [0.8, 1.0];
    let v = gains_json("0.8 1.0", &["--d", "spr"]);
    let d_star = -min_re_g(&k);
    assert!((f(&v, "d_star") - d_star).abs() < 1e-9);
    let d = f(&v, "d");
    assert!((d - (d_star + 0.1)).abs() < 1e-9, "d = d* + 0.1: {v}");
    assert!(b(&v, "schur") && b(&v, "positive_real") && b(&v, "strictly_positive_real"));
    assert!((f(&v, "min_re") - 0.1).abs() < 1e-9, "{v}");
    let p = matrix(&v["certificate"]["p"]);
    check_certificate(&p, &k, d);

    // Another Schur gain, three taps (no paper conditions for m != 2).
    let k = [0.1, -0.2, 0.3];
    let v = gains_json("0.1 -0.2 0.3", &["--d", "spr"]);
    assert!(b(&v, "schur") && b(&v, "strictly_positive_real"), "{v}");
    assert!(v["paper_conditions"].is_null(), "{v}");
    check_certificate(&matrix(&v["certificate"]["p"]), &k, f(&v, "d"));
}

#[test]
fn numeric_d_is_used() {
    let k = [0.8, 1.0];
    let v = gains_json("0.8 1.0", &["--d", "0.7"]);
    assert_eq!(f(&v, "d"), 0.7);
    let m = min_re_g(&k);
    assert!((f(&v, "min_re") - (m + 0.7)).abs() < 1e-9, "{v}");
    assert!(!b(&v, "positive_real"));
    // A d above d* is SPR, with a certificate for that d.
    let d = -m + 0.5;
    let ds = format!("{d:?}");
    let v = gains_json("0.8,1.0", &["--d", &ds]);
    assert_eq!(f(&v, "d"), d);
    assert!(b(&v, "strictly_positive_real"), "{v}");
    check_certificate(&matrix(&v["certificate"]["p"]), &k, d);
}

#[test]
fn paper_d_in_the_pr_region_is_pr_not_spr() {
    // Kp = 0.2, Kd = 0.8: Schur, (24) and Kd >= 0 hold, so PR; the paper's d
    // makes H(-1) = 0, so never SPR.
    let k = [0.2, 0.8];
    let v = gains_json("0.2 0.8", &[]);
    let d = -g_at_minus_one(&k);
    assert!((d - 1.5).abs() < 1e-12);
    assert!((f(&v, "d") - d).abs() < 1e-12);
    assert!((re_g(&k, PI) + d).abs() < 1e-12);
    assert!(min_re_g(&k) + d > -1e-12);
    assert!(f(&v, "min_re").abs() < 1e-10, "{v}");
    assert!(b(&v, "schur") && b(&v, "positive_real"), "{v}");
    assert!(!b(&v, "strictly_positive_real"), "{v}");
    assert!(v["certificate"].is_null());
}

#[test]
fn unstable_3_2_passes_21_22() {
    let v = gains_json("3 2", &[]);
    // z^2 + 2z + 3: -1 +- j sqrt(2), |z| = sqrt(3).
    let s = 2f64.sqrt();
    close_poles(&poles(&v), &[(-1.0, s), (-1.0, -s)]);
    assert!(!b(&v, "schur"));
    assert!((f(&v, "d") + g_at_minus_one(&[3.0, 2.0])).abs() < 1e-12);
    assert!(!b(&v, "positive_real") && !b(&v, "strictly_positive_real"));
    assert!(v["certificate"].is_null());
    let pc = &v["paper_conditions"];
    assert_eq!(pc["c21"], Value::Bool(true), "{v}");
    assert_eq!(pc["c22"], Value::Bool(true), "{v}");
}

#[test]
fn singular_paper_d_is_a_usage_error() {
    // z^2 + 3z + 2 = (z + 1)(z + 2): A + I is singular.
    assert_usage_error(&["gains", "--gains", "2 3", "--d", "paper"], "--d");
    assert_usage_error(&["gains", "--gains", "2 3", "--json"], "--d");
    // d* is undefined with a pole on the unit circle.
    assert_usage_error(&["gains", "--gains", "1", "--d", "spr"], "--d");
    // The same gains with a number are fine.
    let v = gains_json("2 3", &["--d", "1"]);
    assert!(!b(&v, "schur"));
}

#[test]
fn leading_minus_values() {
    let a = gains_json("-0.5 0.2", &["--d", "-0.3"]);
    let dir = tempfile::tempdir().unwrap();
    let s = run_ok(
        dir.path(),
        &["gains", "--gains=-0.5,0.2", "--d=-0.3", "--json"],
    );
    let b_: Value = serde_json::from_str(&s).unwrap();
    assert_eq!(a, b_);
    assert_eq!(f(&a, "d"), -0.3);
    assert_eq!(a["gains"], serde_json::json!([-0.5, 0.2]));

    // Grid ranges starting with a minus sign, separate and attached.
    for args in [
        &[
            "gains",
            "--kp",
            "-1:1:21",
            "--kd",
            "-0.5:0.5:3",
            "--out",
            "o1",
            "--json",
        ][..],
        &[
            "gains",
            "--kp=-1:1:21",
            "--kd=-0.5:0.5:3",
            "--out",
            "o2",
            "--json",
        ][..],
    ] {
        let s = run_ok(dir.path(), args);
        let v: Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["points"], 63, "{args:?}: {v}");
    }
    assert_eq!(
        fs::read(dir.path().join("o1/regions.csv")).unwrap(),
        fs::read(dir.path().join("o2/regions.csv")).unwrap()
    );
}

#[test]
fn readable_single_output() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_ok(dir.path(), &["gains", "--gains", "0.8 1.0"]);
    assert!(serde_json::from_str::<Value>(&s).is_err(), "not JSON: {s}");
    for w in [
        "Schur",
        "poles",
        "positive real",
        "strictly positive real",
        "d*",
        "paper (21)",
    ] {
        assert!(s.contains(w), "missing '{w}' in:\n{s}");
    }
    let s = run_ok(dir.path(), &["gains", "--gains", "0.8 1.0", "--d", "spr"]);
    assert!(s.contains("KYP certificate") && s.contains("Schur"), "{s}");
    assert_empty(dir.path(), &["gains"]);
}

// ---------------------------------------------------------------------------
// Grid

struct Csv {
    rows: Vec<(f64, f64, [u8; 4])>,
}

fn read_csv(path: &Path) -> Csv {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("kp,kd,schur,paper,pr,spr"));
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 6, "{l}");
            let flag = |s: &str| -> u8 {
                assert!(s == "0" || s == "1", "flag {s} in {l}");
                s.parse().unwrap()
            };
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                [flag(f[2]), flag(f[3]), flag(f[4]), flag(f[5])],
            )
        })
        .collect();
    Csv { rows }
}

fn counts(c: &Csv) -> [u64; 4] {
    let mut n = [0u64; 4];
    for (_, _, fl) in &c.rows {
        for i in 0..4 {
            n[i] += fl[i] as u64;
        }
    }
    n
}

fn summary_eq(summary: &Value, csv: &Csv) {
    let obj = summary.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        ["paper", "points", "pr", "schur", "spr", "undecided"],
        "{summary}"
    );
    assert!(summary["undecided"].as_u64().unwrap() <= summary["points"].as_u64().unwrap());
    let n = counts(csv);
    assert_eq!(summary["points"], csv.rows.len() as u64);
    assert_eq!(summary["schur"], n[0]);
    assert_eq!(summary["paper"], n[1]);
    assert_eq!(summary["pr"], n[2]);
    assert_eq!(summary["spr"], n[3]);
}

#[test]
fn grid_files_and_counts() {
    let dir = tempfile::tempdir().unwrap();
    let (nkp, nkd) = (13, 11);
    let s = run_ok(
        dir.path(),
        &[
            "gains",
            "--kp",
            "-1.5:1.5:13",
            "--kd",
            "-2.5:2.5:11",
            "--out",
            "out",
            "--json",
        ],
    );
    let printed: Value = serde_json::from_str(&s).unwrap_or_else(|e| panic!("{e}: {s}"));
    let out = dir.path().join("out");
    let csv = read_csv(&out.join("regions.csv"));
    assert_eq!(csv.rows.len(), nkp * nkd);
    let summary: Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    summary_eq(&summary, &csv);
    assert_eq!(printed, summary);

    // Inclusive ranges: both ends appear, exactly, and N distinct values per axis.
    let mut kps: Vec<f64> = csv.rows.iter().map(|r| r.0).collect();
    let mut kds: Vec<f64> = csv.rows.iter().map(|r| r.1).collect();
    for v in [&mut kps, &mut kds] {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v.dedup();
    }
    assert_eq!(kps.len(), nkp);
    assert_eq!(kds.len(), nkd);
    assert_eq!((kps[0], kps[nkp - 1]), (-1.5, 1.5));
    assert_eq!((kds[0], kds[nkd - 1]), (-2.5, 2.5));
    for (i, x) in kps.iter().enumerate() {
        assert!((x - (-1.5 + 0.25 * i as f64)).abs() < 1e-12, "{kps:?}");
    }

    // Flags: Schur agrees with the stability triangle; SPR => PR => Schur;
    // PR => Kd >= 0; the paper's d is never SPR.
    let mut checked = 0;
    for &(kp, kd, [schur, _paper, pr, spr]) in &csv.rows {
        if let Some(s) = schur2(kp, kd, 1e-9) {
            assert_eq!(schur == 1, s, "Schur at ({kp}, {kd})");
            checked += 1;
        }
        assert!(spr <= pr && pr <= schur, "({kp}, {kd})");
        if pr == 1 {
            assert!(kd >= 0.0, "PR with Kd < 0 at ({kp}, {kd})");
        }
        assert_eq!(spr, 0, "SPR with the paper's d at ({kp}, {kd})");
    }
    assert!(checked > 100);
    assert!(counts(&csv)[0] > 0 && counts(&csv)[2] > 0);

    let svg = fs::read_to_string(out.join("regions.svg")).unwrap();
    assert!(svg.contains("<svg"), "regions.svg is not SVG");
    let png = fs::read(out.join("regions.png")).unwrap();
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n"),
        "regions.png is not PNG"
    );
    assert!(png.len() > 1000);
    // Nothing but the four files (no temporaries left behind).
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["regions.csv", "regions.png", "regions.svg", "summary.json"]
    );
}

#[test]
fn grid_with_spr_d_is_spr_exactly_where_schur() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_ok(
        dir.path(),
        &[
            "gains",
            "--kp",
            "-0.9:0.9:7",
            "--kd",
            "-1.5:1.5:7",
            "--d",
            "spr",
            "--out",
            "o",
            "--json",
        ],
    );
    let printed: Value = serde_json::from_str(&s).unwrap();
    let csv = read_csv(&dir.path().join("o/regions.csv"));
    summary_eq(&printed, &csv);
    for &(kp, kd, [schur, _, pr, spr]) in &csv.rows {
        assert_eq!(spr, schur, "d = d* + 0.1 at ({kp}, {kd})");
        assert_eq!(pr, schur, "({kp}, {kd})");
    }
    assert!(counts(&csv)[3] > 0);
}

#[test]
fn grid_one_point_axes() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_ok(
        dir.path(),
        &[
            "gains",
            "--kp",
            "0.2:0.2:1",
            "--kd",
            "0.8:0.8:1",
            "--out",
            "o",
            "--json",
        ],
    );
    let v: Value = serde_json::from_str(&s).unwrap();
    let csv = read_csv(&dir.path().join("o/regions.csv"));
    assert_eq!(csv.rows.len(), 1);
    assert_eq!((csv.rows[0].0, csv.rows[0].1), (0.2, 0.8));
    summary_eq(&v, &csv);
    assert_eq!(
        csv.rows[0].2,
        [1, 1, 1, 0],
        "Kp 0.2, Kd 0.8 with paper d: PR not SPR"
    );
}

#[test]
fn readable_grid_output() {
    let dir = tempfile::tempdir().unwrap();
    let s = run_ok(
        dir.path(),
        &["gains", "--kp", "-1:1:5", "--kd", "-1:1:5", "--out", "o"],
    );
    assert!(serde_json::from_str::<Value>(&s).is_err(), "not JSON: {s}");
    for w in ["Schur", "paper", "PR", "SPR", "points", "regions.csv"] {
        assert!(s.contains(w), "missing '{w}' in:\n{s}");
    }
    assert!(dir.path().join("o/summary.json").is_file());
}

#[test]
fn fresh_output_folders_without_out() {
    let dir = tempfile::tempdir().unwrap();
    let first = run_ok(
        dir.path(),
        &["gains", "--kp", "0:1:3", "--kd", "0:1:2", "--json"],
    );
    let entries = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let after_first = entries(dir.path());
    assert_eq!(after_first.len(), 1, "{after_first:?}");
    let d1 = dir.path().join(&after_first[0]);
    assert!(d1.is_dir());
    let csv1 = fs::read(d1.join("regions.csv")).unwrap();
    let sum1 = fs::read(d1.join("summary.json")).unwrap();

    let second = run_ok(
        dir.path(),
        &["gains", "--kp", "0:1:4", "--kd", "0:1:4", "--json"],
    );
    let after_second = entries(dir.path());
    assert_eq!(after_second.len(), 2, "{after_second:?}");
    // The first run's files are untouched.
    assert_eq!(fs::read(d1.join("regions.csv")).unwrap(), csv1);
    assert_eq!(fs::read(d1.join("summary.json")).unwrap(), sum1);
    let new: Vec<&String> = after_second
        .iter()
        .filter(|n| **n != after_first[0])
        .collect();
    let d2 = dir.path().join(new[0]);
    for (d, printed, points) in [(&d1, &first, 6), (&d2, &second, 16)] {
        let csv = read_csv(&d.join("regions.csv"));
        assert_eq!(csv.rows.len(), points);
        let s: Value =
            serde_json::from_str(&fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        summary_eq(&s, &csv);
        assert_eq!(serde_json::from_str::<Value>(printed).unwrap(), s);
        assert!(d.join("regions.svg").is_file() && d.join("regions.png").is_file());
    }
}

// ---------------------------------------------------------------------------
// Bad input

/// Runs `dtfel ARGS` in an empty temporary directory (`OUT` in the arguments is
/// replaced by a path inside it) and asserts: exit 2, one line on stderr
/// containing `name`, no panic message, nothing on stdout, the directory empty.
fn assert_usage_error(args: &[&str], name: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("out");
    let out_str = out_path.to_str().unwrap().to_string();
    let args: Vec<&str> = args
        .iter()
        .map(|a| if *a == "OUT" { out_str.as_str() } else { a })
        .collect();
    let out = dtfel()
        .current_dir(dir.path())
        .args(&args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert_eq!(
        stderr.lines().count(),
        1,
        "{args:?}: not one line: {stderr:?}"
    );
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
    assert_empty(dir.path(), &args);
}

#[test]
fn bad_grid_ranges() {
    let bad = [
        "1:0:5",
        "a:1:3",
        "0:b:3",
        "0:1",
        "0:1:2:3",
        "",
        "0:1:0",
        "0:1:-3",
        "0:1:1.5",
        "0:1:x",
        "0:1:1",
        "nan:1:3",
        "0:inf:3",
        "0:1e999:3",
        "1:1:3",
        "1:1.0000000000000002:3",
        "1.7e308:1.7e308:1",
        "-1.5e308:1e308:2",
        "0:1:100001",
    ];
    for r in bad {
        assert_usage_error(
            &[
                "gains", "--kp", r, "--kd", "0:1:3", "--out", "OUT", "--json",
            ],
            "--kp",
        );
        assert_usage_error(
            &["gains", "--kp", "0:1:3", "--kd", r, "--out", "OUT"],
            "--kd",
        );
    }
}

#[test]
fn bad_d_and_gains() {
    for d in ["foo", "", "nan", "inf", "1e999", "paper2", "SPR?"] {
        assert_usage_error(&["gains", "--gains", "0.8 1.0", "--d", d], "--d");
        assert_usage_error(
            &[
                "gains", "--kp", "0:1:3", "--kd", "0:1:3", "--d", d, "--out", "OUT",
            ],
            "--d",
        );
    }
    for g in ["", " , ", "1 x", "NaN", "0.8 inf", "1e999 1"] {
        assert_usage_error(&["gains", "--gains", g, "--json"], "--gains");
    }
}

#[test]
fn bad_argument_combinations() {
    assert_usage_error(
        &[
            "gains", "--gains", "0.8 1.0", "--kp", "0:1:3", "--kd", "0:1:3", "--out", "OUT",
        ],
        "--gains",
    );
    assert_usage_error(&["gains", "--gains", "0.8 1.0", "--kp", "0:1:3"], "--kp");
    assert_usage_error(&["gains", "--kp", "0:1:3", "--out", "OUT"], "--kd");
    assert_usage_error(&["gains", "--kd", "0:1:3", "--out", "OUT"], "--kp");
    assert_usage_error(&["gains", "--gains", "0.8 1.0", "--out", "OUT"], "--out");
    assert_usage_error(&["gains"], "--gains");
    assert_usage_error(
        &[
            "gains", "--kp", "0:1:3", "--kd", "0:1:3", "--out", "OUT", "--bogus",
        ],
        "--bogus",
    );
    assert_usage_error(
        &["gains", "--gains", "0.8 1.0", "--frobnicate"],
        "--frobnicate",
    );
}

/// Issue 11: the grid listed only regions.csv of the four files it writes.
#[test]
fn grid_lists_every_file_it_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let o = assert_cmd::Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(tmp.path())
        .args(["gains", "--kp=-1:1:5", "--kd=-1:1:5", "--out", "g"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout = String::from_utf8(o.stdout).unwrap();
    for f in ["regions.csv", "regions.svg", "regions.png", "summary.json"] {
        assert!(stdout.contains(f), "{f}: {stdout}");
        assert!(tmp.path().join("g").join(f).exists(), "{f}");
    }
}

/// The `dtfel ARGS` error line (exit 2 asserted).
fn usage_line(cwd: &Path, args: &[&str]) -> String {
    let out = dtfel().current_dir(cwd).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    stderr.trim().to_string()
}

/// Grid coordinates were `LO + (HI - LO) i / (N - 1)` in floating point,
/// written as such: `--kp -1.5:1.5:31` gave `-0.30000000000000004` in
/// regions.csv, and map.csv (sweep) wrote `1.0` where regions.csv wrote `1`.
/// Both now write the point nearest to the exact decimal, in shortest form,
/// through one formatter: the same text for the same axes.
#[test]
fn grid_coordinates_are_exact_decimals_and_the_same_in_regions_and_map_csv() {
    let dir = tempfile::tempdir().unwrap();
    let (kp, kd) = ("-1.5:1.5:31", "0.1:0.7:7");
    run_ok(dir.path(), &["gains", "--kp", kp, "--kd", kd, "--out", "g"]);
    let regions = fs::read_to_string(dir.path().join("g/regions.csv")).unwrap();
    let coords: Vec<(String, String)> = regions
        .lines()
        .skip(1)
        .map(|l| {
            let mut c = l.split(',');
            (c.next().unwrap().into(), c.next().unwrap().into())
        })
        .collect();
    assert_eq!(coords.len(), 31 * 7);
    // The decimals, written from integers: -1.5 + i/10 and 0.1 + j/10.
    let dec = |tenths: i64| {
        let s = format!(
            "{}{}.{}",
            if tenths < 0 { "-" } else { "" },
            tenths.abs() / 10,
            tenths.abs() % 10
        );
        s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
    };
    for j in 0..7 {
        for i in 0..31 {
            let (p, d) = &coords[j * 31 + i];
            assert_eq!(p, &dec(i as i64 - 15), "kp at i = {i}");
            assert_eq!(d, &dec(j as i64 + 1), "kd at j = {j}");
        }
    }
    // sweep on the same axes: the same coordinate text, row for row.
    fs::write(
        dir.path().join("s.toml"),
        r#"name = "short"
steps = 8
[plant]
order = 1
known = "-0.5*x1"
basis = ["sin(u1)"]
theta = [0.1]
[reference]
kind = "sine"
amplitude = 1.0
period = 100
[controller]
law = "composite"
gains = [0.8, 1.0]
d = "paper"
gamma = 0.1
"#,
    )
    .unwrap();
    run_ok(
        dir.path(),
        &["sweep", "s.toml", "--kp", kp, "--kd", kd, "--out", "m"],
    );
    let map = fs::read_to_string(dir.path().join("m/map.csv")).unwrap();
    let mut lines = map.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (ikp, ikd) = (
        header.iter().position(|h| *h == "kp").unwrap(),
        header.iter().position(|h| *h == "kd").unwrap(),
    );
    let map_coords: Vec<(String, String)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            (c[ikp].to_string(), c[ikd].to_string())
        })
        .collect();
    assert_eq!(map_coords, coords);
}

/// `--d spr` for gains with a pole at z = -1 suggested `--d paper`, which
/// is undefined there too; and `--d paper` suggested `--d spr`, undefined
/// for the same reason. Only a number is left, and the message says why.
#[test]
fn undefined_d_hints_name_only_what_works() {
    let dir = tempfile::tempdir().unwrap();
    // (z + 1)(z - 0) = z^2 + z: gains [0, 1], a pole at z = -1.
    let paper = usage_line(dir.path(), &["gains", "--gains", "0 1"]);
    assert!(paper.contains("use a number for --d"), "{paper}");
    assert!(paper.contains("--d spr is undefined too"), "{paper}");
    let spr = usage_line(dir.path(), &["gains", "--gains", "0 1", "--d", "spr"]);
    assert!(spr.contains("use a number for --d"), "{spr}");
    assert!(!spr.contains("use --d paper"), "{spr}");
    // A pole at z = 1 (not -1): paper's d is defined, so it is offered.
    let one = usage_line(dir.path(), &["gains", "--gains", "-1", "--d", "spr"]);
    assert!(one.contains("use --d paper or a number"), "{one}");
    assert!(fs::read_dir(dir.path()).unwrap().next().is_none());
}

/// A map.csv row is what `simulate` gives at the gains written in it: the
/// sweep computes at the written coordinates (the exact decimals), so a
/// user who re-runs a point sees its outcome, not that of a point one ulp
/// away (on these chaotic points an ulp changes a divergence step by
/// hundreds, or "bounded" into "growing").
#[test]
fn a_map_point_re_simulated_at_its_written_gains_gives_its_row() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let s1 = fs::read_to_string(root.join("scenarios/s1.toml")).unwrap();
    fs::write(dir.path().join("s1.toml"), &s1).unwrap();
    run_ok(
        dir.path(),
        &[
            "sweep",
            "s1.toml",
            "--kp",
            "-1.2:1.2:9",
            "--kd",
            "-2.4:2.4:7",
            "--out",
            "m",
        ],
    );
    let map = fs::read_to_string(dir.path().join("m/map.csv")).unwrap();
    let rows: Vec<Vec<String>> = map
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let opt = |v: &Value| match v {
        Value::Null => String::new(),
        Value::Number(n) if n.is_u64() => n.to_string(),
        Value::Number(n) => format!("{:?}", n.as_f64().unwrap()),
        other => panic!("{other}"),
    };
    for r in [1usize, 14, 15, 16, 28, 44] {
        let (kp, kd) = (&rows[r][0], &rows[r][1]);
        let text = s1.replacen("gains = [0.8, 1.0]", &format!("gains = [{kp}, {kd}]"), 1);
        assert_ne!(text, s1);
        fs::write(dir.path().join("p.toml"), text).unwrap();
        let out = format!("p{r}");
        let s: Value = serde_json::from_str(&run_ok(
            dir.path(),
            &["simulate", "p.toml", "--out", &out, "--json"],
        ))
        .unwrap();
        let got = vec![
            kp.clone(),
            kd.clone(),
            s["behaviour"].as_str().unwrap().to_string(),
            opt(&s["tail_rms_error"]),
            opt(&s["diverged_at"]),
            opt(&s["growth_rate"]),
        ];
        assert_eq!(got, rows[r], "row {r}");
    }
}
