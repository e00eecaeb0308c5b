//! The paper's scenarios (docs/theory.md, section 8) through the simulator: S1 tracks and learns
//! `theta = 0.1` with `fel` and `composite`, S2 diverges within 60 steps with a
//! clean trace, S3 completes.

use dtfel::gains::ErrorModel;
use dtfel::paper;
use dtfel::sim::spec::ScenarioSpec;
use dtfel::sim::{Outcome, OwnedRow, Run, Scenario, VecTrace, run};
use std::f64::consts::PI;

fn simulate(spec: &ScenarioSpec) -> (Run, Vec<OwnedRow>) {
    let sc = Scenario::from_spec(spec, &|_, _, _| unreachable!()).expect("valid scenario");
    let mut trace = VecTrace::default();
    let r = run(&sc, &mut trace).expect("run");
    (r, trace.0)
}

/// RMS of `e(k)` over `lo <= k < hi`.
fn rms(rows: &[OwnedRow], lo: u64, hi: u64) -> f64 {
    let sel: Vec<f64> = rows
        .iter()
        .filter(|r| r.k >= lo && r.k < hi)
        .map(|r| r.e)
        .collect();
    assert_eq!(sel.len() as u64, hi - lo);
    (sel.iter().map(|e| e * e).sum::<f64>() / sel.len() as f64).sqrt()
}

fn all_finite(r: &OwnedRow) -> bool {
    let opt = [r.e1, r.v, r.lyapunov, r.lyapunov_change];
    [r.xd, r.y, r.e, r.u, r.u_ff, r.u_fb, r.u_ad, r.g]
        .iter()
        .chain(&r.theta_hat)
        .chain(&r.error_state)
        .all(|x| x.is_finite())
        && opt.iter().flatten().all(|x| x.is_finite())
}

/// Trace rows are `k = 0, 1, ..`, carry the paper's reference, and `e = y - x_d`.
fn check_rows(rows: &[OwnedRow]) {
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.k, i as u64);
        // To rounding: here the angle is reduced in integers (exact); the
        // simulator's k / period rounds once, an angle error of at most
        // 2 pi (k / 100) 2^-53, about 7e-16 per period elapsed.
        let want = (2.0 * PI * (r.k % 100) as f64 / 100.0).sin();
        let tol = 1e-15 * (1.0 + r.k as f64 / 100.0);
        assert!(
            (r.xd - want).abs() <= tol,
            "k = {}: {} vs {want}",
            r.k,
            r.xd
        );
        assert_eq!(r.e, r.y - r.xd);
        assert!(all_finite(r), "row {}: {r:?}", r.k);
    }
}

#[test]
fn s1_tracks_and_learns_with_fel_and_composite() {
    for law in ["fel", "composite"] {
        let spec = paper::s1(law);
        let (r, rows) = simulate(&spec);
        assert_eq!(r.summary.outcome, Outcome::Completed, "{law}");
        assert_eq!(r.summary.diverged_at, None);
        assert_eq!(rows.len(), 1000);
        assert_eq!(r.summary.steps, 1000);
        check_rows(&rows);
        let before = rms(&rows, 100, 400);
        let after = rms(&rows, 600, 1000);
        eprintln!(
            "S1 {law}: rms [100,400) {before:e}, [600,1000) {after:e}, theta^(399) {}",
            rows[399].theta_hat[0]
        );
        assert!(
            before < 1e-3,
            "S1 {law}: RMS error over [100, 400) = {before}"
        );
        assert!(
            after < 1e-3,
            "S1 {law}: RMS error over [600, 1000) = {after}"
        );
        let th = rows[399].theta_hat[0];
        assert!((th - 0.1).abs() < 1e-2, "S1 {law}: theta^(399) = {th}");
        // The disturbance is felt (the error leaves zero during 400..450) and
        // is then rejected.
        let during = rms(&rows, 400, 450);
        assert!(
            during > 10.0 * before,
            "S1 {law}: the pulse left no trace ({during})"
        );
        // The summary agrees with the trace.
        let whole = rms(&rows, 0, 1000);
        assert!((r.summary.rms_error - whole).abs() <= 1e-12 * whole);
        let max = rows.iter().map(|r| r.e.abs()).fold(0.0, f64::max);
        assert_eq!(r.summary.max_abs_error, max);
        // d = "paper" is 0.25 = c (A + I)^-1 b for gains [0.8, 1.0], and is only PR:
        // no certificate, so no Lyapunov monitor.
        let d = r.info.d.unwrap();
        let (k1, k2) = (paper::GAINS_FIG3[0], paper::GAINS_FIG3[1]);
        assert!((d - (k2 - k1) / (1.0 - k2 + k1)).abs() < 1e-15);
        assert!(!r.info.monitor);
        assert_eq!(r.summary.lyapunov_increases, None);
    }
}

#[test]
fn s2_diverges_within_60_steps() {
    // The feedback alone is unstable: poles of z^2 + 2 z + 3 have |z| = sqrt(3).
    let poles = ErrorModel::new(&paper::GAINS_FIG4)
        .unwrap()
        .poles()
        .unwrap();
    for p in &poles {
        assert!((p.norm() - 3f64.sqrt()).abs() < 1e-12);
    }
    for law in ["fel", "composite"] {
        let spec = paper::s2(law);
        let (r, rows) = simulate(&spec);
        assert_eq!(r.summary.outcome, Outcome::Diverged, "S2 {law}");
        let at = r.summary.diverged_at.expect("diverged_at");
        assert!(at < 60, "S2 {law}: diverged at {at}");
        assert!(at > 5, "S2 {law}: diverged at {at}: suspiciously early");
        // The trace keeps the rows before the divergence, all finite and below the limit.
        assert!(!rows.is_empty());
        check_rows(&rows);
        assert!(
            rows.last().unwrap().k < at,
            "S2 {law}: a row at or after diverged_at"
        );
        assert_eq!(rows.len() as u64, r.summary.steps);
        assert!(rows.iter().all(|r| r.y.abs() <= 1e6));
        // The error grows roughly like |z|^k = 1.73^k.
        let late = rows.last().unwrap().e.abs();
        assert!(late > 1e3, "S2 {law}: last |e| = {late}");
        assert!(r.summary.rms_error.is_finite() && r.summary.max_abs_error.is_finite());
        assert!(r.summary.theta_hat_final.iter().all(|t| t.is_finite()));
        eprintln!("S2 {law}: diverged at {at}, {} rows", rows.len());
    }
}

#[test]
fn s3_completes() {
    for law in ["composite", "fel"] {
        let spec = paper::s3(law);
        let (r, rows) = simulate(&spec);
        assert_eq!(r.summary.outcome, Outcome::Completed, "S3 {law}");
        assert_eq!(rows.len(), 1000);
        check_rows(&rows);
        eprintln!(
            "S3 {law}: rms [100,400) {:e} [600,1000) {:e} theta^ {:?}",
            rms(&rows, 100, 400),
            rms(&rows, 600, 1000),
            r.summary.theta_hat_final
        );
        assert!(rms(&rows, 600, 1000) < 1e-2, "S3 {law}: does not track");
    }
}
