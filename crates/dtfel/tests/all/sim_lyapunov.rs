//! The Lyapunov monitor of docs/theory.md on the `oracle` law.
//!
//! With a KYP certificate `P` of `(A, b, c, d)` and `V(k) = E^T P E + theta~^T Gamma^-1 theta~`,
//! the oracle law satisfies, step by step,
//!
//! `V(k+1) - V(k) = [E; v]^T M [E; v] + (2 alpha + 1) g e1^2`,
//! `M = [[A^T P A - P, A^T P b - c^T], [b^T P A - c, b^T P b - 2 d]]`.
//!
//! Everything is recomputed here from the trace rows (`E(k)`, `v(k)`, `e1(k)`,
//! `g(k)`, `theta^(k)`) and the certificate; nothing is pasted from a run.

use dtfel::gains::{ErrorModel, Feedthrough};
use dtfel::paper;
use dtfel::passivity::{self, SprSettings};
use dtfel::sim::spec::{FeedthroughSpec, GammaSpec, ScenarioSpec};
use dtfel::sim::{Outcome, OwnedRow, Run, Scenario, VecTrace, run};
use nalgebra::{DMatrix, DVector};

/// S1's plant (`y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k)`) without the
/// disturbance, the oracle law, `d = "spr"`, the given `alpha` and gains.
fn oracle_spec(gains: &[f64], alpha: f64, steps: u64) -> ScenarioSpec {
    oracle_spec_with(gains, alpha, steps, 0.1, 0.1)
}

/// As [`oracle_spec`] with `Gamma = gamma` and `spr_margin = margin`.
fn oracle_spec_with(
    gains: &[f64],
    alpha: f64,
    steps: u64,
    gamma: f64,
    margin: f64,
) -> ScenarioSpec {
    let mut s = paper::s1("oracle");
    s.name = Some("oracle".into());
    s.steps = steps;
    s.disturbance = None;
    s.controller.gains = gains.to_vec();
    s.controller.d = Some(FeedthroughSpec::Name(
        dtfel::sim::spec::FeedthroughName::Spr,
    ));
    s.controller.alpha = Some(alpha);
    s.controller.gamma = Some(GammaSpec::Scalar(gamma));
    s.controller.spr_margin = Some(margin);
    s
}

fn simulate(spec: &ScenarioSpec) -> (Run, Vec<OwnedRow>) {
    let sc = Scenario::from_spec(spec, &|_, _, _| unreachable!()).expect("valid scenario");
    let mut trace = VecTrace::default();
    let r = run(&sc, &mut trace).expect("run");
    (r, trace.0)
}

/// `d = d* + margin` recomputed by dense sampling of `Re G(e^{j theta})`,
/// `G(z) = (K_m z^(m-1) + .. + K_1) / (z^m + K_m z^(m-1) + .. + K_1)`.
fn sampled_d_star(gains: &[f64]) -> f64 {
    let m = gains.len();
    let mut min = f64::INFINITY;
    let n = 200_000;
    for i in 0..=n {
        let th = std::f64::consts::PI * i as f64 / n as f64;
        let z = num_complex::Complex64::from_polar(1.0, th);
        let mut num = num_complex::Complex64::new(0.0, 0.0);
        let mut den = z.powu(m as u32);
        for (j, k) in gains.iter().enumerate() {
            num += z.powu(j as u32) * *k;
            den += z.powu(j as u32) * *k;
        }
        min = min.min((num / den).re);
    }
    -min
}

/// The pieces of the identity: `A`, `b`, `c`, `d`, `P`, `M`.
struct Kyp {
    gains: Vec<f64>,
    p: DMatrix<f64>,
    m: DMatrix<f64>,
    d: f64,
}

fn kyp(gains: &[f64], d: f64) -> Kyp {
    let model = ErrorModel::new(gains).unwrap();
    let verdict = passivity::analyse(&model.transfer_function(d), &SprSettings::default()).unwrap();
    assert!(
        verdict.strictly_positive_real,
        "{gains:?} with d = {d}: not SPR"
    );
    let cert = verdict.certificate.expect("a KYP certificate");
    let p = cert.p.clone();
    let mm = gains.len();
    // (A, b, c) built here from docs/theory.md: companion, last row [-K1 .. -Km], b = e_m, c = K.
    let mut a = DMatrix::<f64>::zeros(mm, mm);
    for i in 0..mm - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..mm {
        a[(mm - 1, j)] = -gains[j];
    }
    let mut b = DVector::<f64>::zeros(mm);
    b[mm - 1] = 1.0;
    let c = DVector::<f64>::from_column_slice(gains);
    // The certificate must be for this realisation.
    assert_eq!(
        verdict.realization.a, a,
        "realisation A differs from the error model's"
    );
    assert_eq!(verdict.realization.b, b);
    // c = coefficients of N - d D: K up to the rounding of that subtraction.
    let rc = verdict.realization.c.transpose();
    assert!(
        (&rc - &c).amax() <= 1e-14 * (1.0 + d.abs()) * c.amax().max(1.0),
        "realisation c = {rc} differs from K = {c}"
    );
    assert_eq!(verdict.realization.d, d);
    // P symmetric positive definite.
    assert!((&p - p.transpose()).amax() <= 1e-12 * p.amax());
    assert!(p.clone().cholesky().is_some(), "P not positive definite");
    let tl = a.transpose() * &p * &a - &p;
    let tr = a.transpose() * &p * &b - &c;
    let br = (b.transpose() * &p * &b)[(0, 0)] - 2.0 * d;
    let mut m = DMatrix::<f64>::zeros(mm + 1, mm + 1);
    m.view_mut((0, 0), (mm, mm)).copy_from(&tl);
    m.view_mut((0, mm), (mm, 1)).copy_from(&tr);
    m.view_mut((mm, 0), (1, mm)).copy_from(&tr.transpose());
    m[(mm, mm)] = br;
    // M <= 0 (strictly, for SPR): -M has a Cholesky factor.
    let neg = -&m;
    assert!(
        neg.clone().cholesky().is_some(),
        "{gains:?}: M is not negative definite: {m}"
    );
    Kyp {
        gains: gains.to_vec(),
        p,
        m,
        d,
    }
}

fn quad(m: &DMatrix<f64>, x: &[f64]) -> f64 {
    let x = DVector::from_column_slice(x);
    (x.transpose() * m * &x)[(0, 0)]
}

struct Checked {
    /// Steps where the identity was checked.
    steps: usize,
    /// Steps with `dV > 1e-12 max(1, V)`.
    increases: u64,
}

/// Checks, for every row: `V(k)` from its definition; `dV(k) = V(k+1) - V(k)`
/// against the next row; and the docs/theory.md identity to 1e-10 relative.
fn check_identity(
    rows: &[OwnedRow],
    k: &Kyp,
    alpha: f64,
    gamma_inv: &DMatrix<f64>,
    theta: &[f64],
) -> Checked {
    let mut increases = 0;
    for (i, r) in rows.iter().enumerate() {
        let e = &r.error_state;
        let tt: Vec<f64> = r.theta_hat.iter().zip(theta).map(|(a, b)| a - b).collect();
        let v_def = quad(&k.p, e) + quad(gamma_inv, &tt);
        let v = r.lyapunov.expect("V(k) in every row");
        assert!(
            (v - v_def).abs() <= 1e-12 * v_def.abs().max(1.0),
            "k = {}: V = {v}, E'PE + theta~'Gamma^-1 theta~ = {v_def}",
            r.k
        );
        let dv = r.lyapunov_change.expect("dV(k) in every row");
        if let Some(next) = rows.get(i + 1) {
            assert_eq!(next.k, r.k + 1);
            assert_eq!(
                dv,
                next.lyapunov.unwrap() - v,
                "k = {}: dV is not V(k+1) - V(k)",
                r.k
            );
        }
        let vk = r.v.expect("v(k) for the oracle law");
        let e1 = r.e1.expect("e1(k) for the oracle law");
        // e1 = K E + d v for the oracle (the identity's hypothesis), recomputed.
        let ke: f64 = e.iter().zip(&k.gains).map(|(a, b)| a * b).sum();
        assert!(
            (e1 - (ke + k.d * vk)).abs() <= 1e-12 * (ke.abs() + (k.d * vk).abs()).max(1.0),
            "k = {}: e1 = {e1}, K E + d v = {}",
            r.k,
            ke + k.d * vk
        );
        let mut ev = e.clone();
        ev.push(vk);
        let mpart = quad(&k.m, &ev);
        let gterm = (2.0 * alpha + 1.0) * r.g * e1 * e1;
        let rhs = mpart + gterm;
        let scale = v.abs().max(1.0).max(mpart.abs()).max(gterm.abs());
        assert!(
            (dv - rhs).abs() <= 1e-10 * scale,
            "k = {}: dV = {dv:e}, [E; v]'M[E; v] + (2 alpha + 1) g e1^2 = {rhs:e} (diff {:e})",
            r.k,
            dv - rhs
        );
        if dv > 1e-12 * v.max(1.0) {
            increases += 1;
        }
    }
    Checked {
        steps: rows.len(),
        increases,
    }
}

fn run_and_check(gains: &[f64], alpha: f64, steps: u64) -> (Run, Checked) {
    run_and_check_spec(oracle_spec(gains, alpha, steps))
}

fn run_and_check_spec(spec: ScenarioSpec) -> (Run, Checked) {
    let gains = spec.controller.gains.clone();
    let gains = &gains[..];
    let alpha = spec.controller.alpha.unwrap();
    let margin = spec.controller.spr_margin.unwrap();
    let steps = spec.steps;
    let (r, rows) = simulate(&spec);
    assert_eq!(
        r.summary.outcome,
        Outcome::Completed,
        "{gains:?}, alpha {alpha}"
    );
    assert!(
        r.info.monitor,
        "{gains:?}: the monitor is off: {:?}",
        r.info.monitor_note
    );
    assert_eq!(rows.len() as u64, steps);
    // d = d* + 0.1, d* checked against dense sampling of Re G.
    let d = r.info.d.expect("d");
    let model = ErrorModel::new(gains).unwrap();
    assert_eq!(d, model.feedthrough(Feedthrough::Spr { margin }).unwrap());
    let sampled = sampled_d_star(gains) + margin;
    assert!(
        (d - sampled).abs() < 1e-6,
        "{gains:?}: d = {d}, sampled d* + 0.1 = {sampled}"
    );
    let k = kyp(gains, d);
    let nb = spec.plant.basis.len();
    let gamma = match &spec.controller.gamma {
        Some(GammaSpec::Scalar(g)) => DMatrix::identity(nb, nb) * *g,
        Some(GammaSpec::Diagonal(d)) => DMatrix::from_diagonal(&DVector::from_column_slice(d)),
        _ => unreachable!(),
    };
    let gamma_inv = gamma.clone().try_inverse().unwrap();
    // g(k) = phi' Gamma phi, with phi(k) = sin(u(k-1)) for S1's basis.
    if spec.plant.basis == [dtfel::sim::spec::BasisEntry::from("sin(u1)")] {
        for (i, r) in rows.iter().enumerate() {
            let phi = if i == 0 { 0.0 } else { rows[i - 1].u.sin() };
            let g = phi * gamma[(0, 0)] * phi;
            assert!(
                (r.g - g).abs() <= 1e-15 * g.max(1e-300) + 1e-300,
                "k = {}: g = {}, phi' Gamma phi = {g}",
                r.k,
                r.g
            );
        }
    }
    let checked = check_identity(&rows, &k, alpha, &gamma_inv, &spec.plant.theta);
    assert_eq!(
        r.summary.lyapunov_increases,
        Some(checked.increases),
        "{gains:?}, alpha {alpha}: the summary's count differs from the rows'"
    );
    (r, checked)
}

#[test]
fn identity_holds_and_v_never_increases_s1_gains() {
    for alpha in [-1.0, -0.75, -0.5000001, -3.0] {
        let (r, c) = run_and_check(&paper::GAINS_FIG3, alpha, 1000);
        assert_eq!(c.steps, 1000);
        assert_eq!(r.summary.lyapunov_increases, Some(0), "alpha = {alpha}");
    }
}

#[test]
fn alpha_above_minus_half_lets_v_increase() {
    // The positive term (2 alpha + 1) g e1^2 must beat [E; v]'M[E; v]; with
    // Gamma = 0.1 on this plant g = 0.1 sin(u1)^2 is too small for that, so
    // Gamma = 1. The same scenario with alpha = -1 keeps V nonincreasing.
    let (r, c) = run_and_check_spec(oracle_spec_with(&paper::GAINS_FIG3, -0.25, 1000, 1.0, 0.1));
    let n = r.summary.lyapunov_increases.expect("monitor on");
    assert!(n > 0, "alpha = -0.25: V never increased");
    assert_eq!(n, c.increases);
    let (r, _) = run_and_check_spec(oracle_spec_with(&paper::GAINS_FIG3, -1.0, 1000, 1.0, 0.1));
    assert_eq!(r.summary.lyapunov_increases, Some(0));
    // With Gamma = 0.1 and alpha = -0.25 the identity still holds at every step.
    let (_, c) = run_and_check(&paper::GAINS_FIG3, -0.25, 1000);
    assert_eq!(c.steps, 1000);
}

/// A small deterministic generator (SplitMix64) for gain pairs.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Largest pole modulus of `z^2 + K2 z + K1`.
fn radius2(k1: f64, k2: f64) -> f64 {
    let disc = k2 * k2 - 4.0 * k1;
    if disc >= 0.0 {
        let s = disc.sqrt();
        ((-k2 + s) / 2.0).abs().max(((-k2 - s) / 2.0).abs())
    } else {
        k1.sqrt()
    }
}

#[test]
fn identity_holds_for_random_schur_gains() {
    let mut rng = Rng(2007);
    let mut tried = 0;
    while tried < 8 {
        let k1 = rng.uniform(-0.95, 0.95);
        let k2 = rng.uniform(-1.9, 1.9);
        // Schur with some margin (keeps the certificate well conditioned).
        if radius2(k1, k2) > 0.9 {
            continue;
        }
        tried += 1;
        let gains = [k1, k2];
        let (r, c) = run_and_check(&gains, -1.0, 300);
        assert_eq!(c.steps, 300);
        assert_eq!(r.summary.lyapunov_increases, Some(0), "gains {gains:?}");
    }
}

#[test]
fn identity_holds_for_three_taps() {
    // z^3 + 0.3 z^2 + 0.1 z + 0.05 (gains oldest first): Schur.
    let gains = [0.05, 0.1, 0.3];
    let (r, _) = run_and_check(&gains, -1.0, 300);
    assert_eq!(r.summary.lyapunov_increases, Some(0));
}

/// A second-order plant (`n = 2`, so `E(0) = [e(0), e(1)]` comes from the
/// initial state), two basis functions, a diagonal `Gamma`.
#[test]
fn identity_holds_on_a_second_order_plant() {
    let mut s = oracle_spec(&[0.2, 0.5], -1.0, 400);
    s.plant.order = 2;
    s.plant.known = Some("0.2*x2 - 0.1*x1".into());
    s.plant.basis = vec!["sin(x2)".into(), "x1*x2/(1 + x1^2)".into()];
    s.plant.theta = vec![0.3, -0.2];
    s.plant.initial = Some(vec![0.1, -0.4]);
    s.controller.gamma = Some(GammaSpec::Diagonal(vec![0.3, 0.2]));
    let (r, c) = run_and_check_spec(s);
    assert_eq!(c.steps, 400);
    assert_eq!(r.summary.lyapunov_increases, Some(0));
}
