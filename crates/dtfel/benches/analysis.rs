//! Analysis benchmarks (issue 2, 5): the exact PR/SPR verdict, the KYP
//! certificate and the (Kp, Kd) grid classification, each beside a baseline
//! measured in the same run (see BENCHMARKS.md at the workspace root).
//!
//! - `spr_verdict/exact/m=M` vs `spr_verdict/sampled_1e4/m=M`: the exact
//!   verdict (`certificate: false`) against the check users write by hand,
//!   `min Re H(e^{j theta})` over 10^4 uniform angles in `[0, pi]` (which is
//!   not a proof: it can miss a narrow dip).
//! - `kyp_certificate/certificate/n=N` vs `kyp_certificate/stein/n=N`: the
//!   certificate against one bare Stein solve `A^T P A - P = -I` of the same size.
//! - `gain_grid/1000x1000/2 threads` (the machine's threads) vs
//!   `gain_grid/1000x1000/1 thread`: the 10^6-point grid, `d = paper`.
//!
//! - `min_re/escalated/degree=N` vs `min_re/fast_path/degree=N` (N = 8, 16,
//!   32, 64): a verdict whose `min_re` is proven on the exact polynomials
//!   (clustered poles at radius `1 - 1e-6`: the floating-point rounding
//!   bound is too wide) against one that floating point proves (poles
//!   within radius 0.8), same degree.
//! - `escalation`: printed, how many of 2000 random systems of order 2..8
//!   (poles within radius 0.95, shifted so that about half are SPR), and of
//!   500 with poles at `1 - 10^-s` (`s = 6..12`), took the exact path
//!   ([`exact_path_counts`]); timed, one escalated verdict against one
//!   fast-path verdict of order 4.
//!
//! Run: `cargo bench -p dtfel --bench analysis -- --warm-up-time 1 --measurement-time 3`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dtfel::gains::{ErrorModel, Feedthrough, GridAxis, classify_grid};
use dtfel::lti::{Poly, TransferFunction};
use dtfel::passivity::{
    SprSettings, analyse, certificate_for_tf, exact_path_counts, reset_exact_path_counts,
    solve_stein,
};
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

/// Gains `K1..Km` whose characteristic polynomial has the given conjugate
/// pole pairs `r e^{+-j phi}` (all `r < 1`: Schur stable).
fn schur_gains(pairs: &[(f64, f64)]) -> Vec<f64> {
    let mut roots = Vec::new();
    for &(r, phi) in pairs {
        roots.push(Complex64::from_polar(r, phi));
        roots.push(Complex64::from_polar(r, -phi));
    }
    let p = Poly::from_roots(&roots, 1.0);
    // z^m + Km z^(m-1) + ... + K1: the gains are the lower coefficients, oldest (K1) first.
    p.coeffs()[1..].iter().rev().copied().collect()
}

/// Representative stable error models: m = 2 is the paper's S1 (`[0.8, 1.0]`),
/// the others have fixed pole sets with radii 0.5..0.9.
fn model(m: usize) -> ErrorModel {
    let gains = match m {
        2 => vec![0.8, 1.0],
        6 => schur_gains(&[(0.9, 0.4), (0.75, 1.5), (0.6, 2.6)]),
        8 => schur_gains(&[(0.9, 0.3), (0.8, 1.1), (0.7, 2.0), (0.6, 2.8)]),
        12 => schur_gains(&[
            (0.9, 0.2),
            (0.85, 0.7),
            (0.8, 1.2),
            (0.7, 1.8),
            (0.6, 2.4),
            (0.5, 2.9),
        ]),
        _ => unreachable!(),
    };
    let model = ErrorModel::new(&gains).expect("finite gains");
    assert!(model.is_schur(), "bench model m = {m} must be Schur");
    model
}

/// `H = G + d` with the SPR choice `d = d* + 0.1`.
fn spr_system(m: usize) -> TransferFunction {
    let model = model(m);
    let d = model
        .feedthrough(Feedthrough::Spr { margin: 0.1 })
        .expect("d* of a Schur model");
    model.transfer_function(d)
}

/// The hand-written check: `min Re H` over `n` uniform angles in `[0, pi]`.
fn sampled_min_re(h: &TransferFunction, n: usize) -> f64 {
    let step = PI / (n - 1) as f64;
    (0..n)
        .map(|i| h.freq_response(i as f64 * step).re)
        .fold(f64::INFINITY, f64::min)
}

fn spr_verdict(c: &mut Criterion) {
    let settings = SprSettings {
        certificate: false,
        ..Default::default()
    };
    let mut g = c.benchmark_group("spr_verdict");
    for m in [2usize, 8] {
        let h = spr_system(m);
        // Setup check (not a timing assertion): both methods see an SPR system.
        let v = analyse(&h, &settings).expect("verdict");
        assert!(v.strictly_positive_real, "m = {m}: d* + 0.1 must be SPR");
        let sampled = sampled_min_re(&h, 10_000);
        assert!(
            sampled >= v.min_re.unwrap() - 1e-12,
            "m = {m}: sampled minimum below the exact one"
        );
        g.bench_with_input(BenchmarkId::new("exact", format!("m={m}")), &h, |b, h| {
            b.iter(|| {
                black_box(
                    analyse(black_box(h), &settings)
                        .unwrap()
                        .strictly_positive_real,
                )
            })
        });
        g.bench_with_input(
            BenchmarkId::new("sampled_1e4", format!("m={m}")),
            &h,
            |b, h| b.iter(|| black_box(sampled_min_re(black_box(h), 10_000) > 0.0)),
        );
    }
    g.finish();
}

fn kyp_certificate(c: &mut Criterion) {
    let mut g = c.benchmark_group("kyp_certificate");
    for n in [2usize, 6, 12] {
        let h = spr_system(n);
        let (ss, cert) = certificate_for_tf(&h)
            .expect("certificate computation")
            .unwrap_or_else(|| panic!("n = {n}: no certificate for an SPR system"));
        let w = DMatrix::<f64>::identity(n, n);
        eprintln!(
            "kyp_certificate n={n}: residual {:.1e}, min eig(-M) {:.2e}",
            cert.residual, cert.min_eig_neg_m
        );
        g.bench_with_input(
            BenchmarkId::new("certificate", format!("n={n}")),
            &h,
            |b, h| b.iter(|| black_box(certificate_for_tf(black_box(h)).unwrap().is_some())),
        );
        g.bench_with_input(
            BenchmarkId::new("stein", format!("n={n}")),
            &ss.a,
            |b, a| b.iter(|| black_box(solve_stein(black_box(a), &w).unwrap())),
        );
    }
    g.finish();
}

fn gain_grid(c: &mut Criterion) {
    let kp = GridAxis::new("kp", -1.5, 1.5, 1000).unwrap();
    let kd = GridAxis::new("kd", -2.5, 2.5, 1000).unwrap();
    let settings = SprSettings {
        certificate: false,
        ..Default::default()
    };
    let classify = || {
        let map = classify_grid(&kp, &kd, Feedthrough::Paper, &settings, &|_| {});
        black_box(map.counts())
    };
    // Printed once, and only when a grid benchmark is selected (the filter).
    let report = std::sync::Once::new();
    let show = || {
        report.call_once(|| {
            let c = classify();
            eprintln!(
                "gain_grid: {} points, {} Schur, {} paper, {} PR, {} SPR",
                c.points, c.schur, c.paper, c.pr, c.spr
            );
        })
    };
    let threads = rayon::current_num_threads();
    let serial = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("1-thread pool");
    let mut g = c.benchmark_group("gain_grid");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10))
        .throughput(Throughput::Elements(1_000_000));
    g.bench_function(
        BenchmarkId::new("1000x1000", format!("{threads} threads")),
        |b| b.iter(classify),
    );
    g.bench_function(BenchmarkId::new("1000x1000", "1 thread"), |b| {
        show();
        b.iter(|| serial.install(classify))
    });
    g.finish();
}

/// SplitMix64 (bench data only).
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        // The library's SplitMix64 step (the same stream).
        let z = dtfel::sim::signal::splitmix64(self.0);
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// Degree `n` (even): pole pairs at radius `r(i)` and angles spread over
/// `(0.2, 2.9)`, numerator the denominator perturbed by a fixed pattern
/// (so `Re H` has a dip or peak beside each pole).
fn system_with_poles(n: usize, radius: impl Fn(usize) -> f64) -> TransferFunction {
    let mut poles = Vec::new();
    for i in 0..n / 2 {
        let a = 0.2 + 2.7 * i as f64 / (n / 2) as f64 + 0.003 * (i % 3) as f64;
        let p = Complex64::from_polar(radius(i), a);
        poles.push(p);
        poles.push(p.conj());
    }
    let den = Poly::from_roots(&poles, 1.0);
    let num: Vec<f64> = den
        .coeffs()
        .iter()
        .enumerate()
        .map(|(i, c)| c * (1.0 + 0.03 * ((i * 7 % 11) as f64 - 5.0) / 5.0) + 1e-3)
        .collect();
    TransferFunction::new(&num, den.coeffs()).unwrap()
}

fn min_re(c: &mut Criterion) {
    let settings = SprSettings {
        certificate: false,
        ..Default::default()
    };
    let mut g = c.benchmark_group("min_re");
    g.sample_size(10);
    for n in [8usize, 16, 32, 64] {
        let near = system_with_poles(n, |i| 1.0 - 1e-6 * (1.0 + (i % 4) as f64));
        let fast = system_with_poles(n, |i| 0.5 + 0.3 * (i % 3) as f64 / 2.0);
        // Setup check: the near one takes the exact path, the other does not.
        reset_exact_path_counts();
        let v = analyse(&near, &settings).unwrap();
        let escalated = exact_path_counts();
        assert!(
            escalated.min_re + escalated.sign > 0,
            "n = {n}: not escalated"
        );
        assert!(v.min_re_unproven.is_none(), "n = {n}: {v:?}");
        reset_exact_path_counts();
        analyse(&fast, &settings).unwrap();
        // (At degree 64 even poles within 0.8 give a rounding bound wider
        // than 1e-10 |min_re|: the "fast" system escalates too; printed.)
        eprintln!(
            "min_re degree {n}: near-circle min_re {:?}; the fast-path system escalated: {}",
            v.min_re,
            exact_path_counts().min_re > 0
        );
        g.bench_with_input(
            BenchmarkId::new("escalated", format!("degree={n}")),
            &near,
            |b, h| b.iter(|| black_box(analyse(black_box(h), &settings).unwrap().min_re)),
        );
        g.bench_with_input(
            BenchmarkId::new("fast_path", format!("degree={n}")),
            &fast,
            |b, h| b.iter(|| black_box(analyse(black_box(h), &settings).unwrap().min_re)),
        );
    }
    g.finish();
}

/// A random system of order `n`: poles within radius `rmax` (or, with
/// `near`, some at `1 - 10^-s`), numerator random, shifted by a constant so
/// that about half are SPR.
fn random_system(rng: &mut Rng, n: usize, near: bool) -> TransferFunction {
    let mut poles = Vec::new();
    while poles.len() < n {
        let r = if near && rng.unit() < 0.4 {
            1.0 - 10f64.powi(-(6 + (rng.unit() * 7.0) as i32))
        } else {
            rng.uniform(0.0, 0.95)
        };
        if n - poles.len() >= 2 && rng.unit() < 0.6 {
            let p = Complex64::from_polar(r, rng.uniform(0.01, PI - 0.01));
            poles.push(p);
            poles.push(p.conj());
        } else {
            poles.push(Complex64::new(if rng.unit() < 0.5 { r } else { -r }, 0.0));
        }
    }
    let den = Poly::from_roots(&poles, 1.0);
    let num: Vec<f64> = (0..=n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let h = TransferFunction::new(&num, den.coeffs()).unwrap();
    let m = sampled_min_re(&h, 64);
    h.shifted(-m + rng.uniform(-0.5, 0.5) * m.abs().max(1.0))
}

fn escalation(c: &mut Criterion) {
    let settings = SprSettings {
        certificate: false,
        ..Default::default()
    };
    let mut rng = Rng(2026);
    for (near, count) in [(false, 2000usize), (true, 500)] {
        reset_exact_path_counts();
        let t = std::time::Instant::now();
        let mut spr = 0;
        for i in 0..count {
            let h = random_system(&mut rng, 2 + i % 7, near);
            spr += analyse(&h, &settings).unwrap().strictly_positive_real as usize;
        }
        let e = exact_path_counts();
        eprintln!(
            "escalation ({}): {count} systems of order 2..8 ({spr} SPR) in {:.2?}: exact sign {}, exact min_re {}, circle poles {}",
            if near { "poles at 1 - 10^-s" } else { "random" },
            t.elapsed(),
            e.sign,
            e.min_re,
            e.circle_poles
        );
    }
    let fast = system_with_poles(4, |_| 0.7);
    let escalated = system_with_poles(4, |_| 1.0 - 1e-9);
    let mut g = c.benchmark_group("escalation");
    g.bench_function("fast_path/order=4", |b| {
        b.iter(|| black_box(analyse(black_box(&fast), &settings).unwrap().min_re))
    });
    g.bench_function("escalated/order=4", |b| {
        b.iter(|| black_box(analyse(black_box(&escalated), &settings).unwrap().min_re))
    });
    g.finish();
}

criterion_group!(
    benches,
    spr_verdict,
    kyp_certificate,
    gain_grid,
    min_re,
    escalation
);
criterion_main!(benches);
