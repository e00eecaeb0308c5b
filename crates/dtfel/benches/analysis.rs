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
//! Run: `cargo bench -p dtfel --bench analysis -- --warm-up-time 1 --measurement-time 3`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dtfel::gains::{ErrorModel, Feedthrough, GridAxis, classify_grid};
use dtfel::lti::{Poly, TransferFunction};
use dtfel::passivity::{SprSettings, analyse, certificate_for_tf, solve_stein};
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

criterion_group!(benches, spr_verdict, kyp_certificate, gain_grid);
criterion_main!(benches);
