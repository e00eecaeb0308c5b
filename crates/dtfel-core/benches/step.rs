//! The core controller step (a fixed, precomputed input sequence; the controller is
//! reset every 1024 steps so the open-loop replay cannot drift the estimate).
//!
//! * `step/<law> M=2 N=3`: the single-channel `Controller`;
//! * `step/<law> M=2 N=1` against `regressor/<law> P=1 M=2 N=1`: the regressor-form
//!   controller at the single-channel size (tight capacities), the pair whose ratio
//!   BENCHMARKS.md records; `... escaped`: the same pairs with the controller behind an
//!   opaque reference (its stores kept, as in a loop that reads the report). Both
//!   sides of a pair run the same loop: the same precomputed samples read through
//!   `black_box`, the same gains, `Gamma`, law parameters and resets, no safeguards;
//!   `regressor/<law> P=1 M=2 N=1 cap=8x8x64` is the full-capacity type (what the C
//!   library holds), fed through one input buffer refilled each step.

use criterion::{Criterion, criterion_group, criterion_main};
use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, Composite, Controller, ErrorStructure, Fel, Law, RegressorController,
    RegressorGain, RegressorInput, RegressorLaw, StepInput,
};
use std::hint::black_box;

fn inputs<const N: usize>() -> Vec<StepInput<N>> {
    (0..1024)
        .map(|k| {
            let t = k as f64;
            StepInput {
                x_n: (0.06 * t).sin() + 0.01 * (1.7 * t).cos(),
                x_d: (0.06 * t).sin(),
                x_d_preview: (0.06 * (t + 1.0)).sin(),
                f0: -0.5 * (0.06 * t).sin(),
                phi: SVector::from_fn(|j, _| match j {
                    0 => (0.3 * t).sin(),
                    1 => (0.2 * t).cos(),
                    _ => 1.0,
                }),
            }
        })
        .collect()
}

/// The same samples in regressor form (`W = -phi`, `known = -f0`).
fn regressor_inputs<const P: usize, const N: usize, const NI: usize>() -> Vec<RegressorInput<P, N>>
{
    inputs::<NI>()
        .iter()
        .map(|s| {
            let mut r = RegressorInput::zeros();
            r.output[0] = s.x_n;
            r.target[0] = s.x_d;
            r.preview[0] = s.x_d_preview;
            r.known[0] = -s.f0;
            for j in 0..NI {
                r.regressor[0][j] = -s.phi[j];
            }
            r
        })
        .collect()
}

fn bench_law<L: Law<2, N>, const N: usize, const ESCAPED: bool>(
    c: &mut Criterion,
    name: &str,
    law: L,
) {
    let mut owned: Controller<L, 2, N> =
        Controller::new([0.8, 1.0], AdaptationGain::scalar(0.1).unwrap(), law).unwrap();
    // `escaped`: the controller is reached through an opaque reference, as in a
    // loop that reads its report, so its stores cannot be dropped.
    let ctl = if ESCAPED {
        black_box(&mut owned)
    } else {
        &mut owned
    };
    let inp = inputs::<N>();
    let mut i = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let j = i & 1023;
            if j == 0 {
                ctl.reset();
            }
            i = i.wrapping_add(1);
            black_box(ctl.step(black_box(&inp[j])))
        })
    });
}

fn bench_regressor<
    const P: usize,
    const M: usize,
    const N: usize,
    const ESCAPED: bool,
    const BUFFERED: bool,
>(
    c: &mut Criterion,
    name: &str,
    law: RegressorLaw<P, N>,
) {
    let mut owned: RegressorController<P, M, N> = RegressorController::new(
        ErrorStructure::NormalForm,
        &[&[0.8, 1.0]],
        RegressorGain::scalar(1, 0.1).unwrap(),
        law,
    )
    .unwrap();
    let ctl = if ESCAPED {
        black_box(&mut owned)
    } else {
        &mut owned
    };
    let mut i = 0usize;
    if BUFFERED {
        // Full capacity: one input buffer refilled from compact samples, as a
        // simulator does (1024 inputs of 4 KiB would not fit in cache).
        let inp = regressor_inputs::<1, 1, 1>();
        let mut buf = Box::new(RegressorInput::<P, N>::zeros());
        c.bench_function(name, |b| {
            b.iter(|| {
                let j = i & 1023;
                if j == 0 {
                    ctl.reset();
                }
                i = i.wrapping_add(1);
                let s = black_box(&inp[j]);
                buf.output[0] = s.output[0];
                buf.target[0] = s.target[0];
                buf.preview[0] = s.preview[0];
                buf.known[0] = s.known[0];
                buf.regressor[0][0] = s.regressor[0][0];
                black_box(ctl.step(&buf)[0])
            })
        });
    } else {
        // Sized: the same loop as `bench_law`'s, sample for sample (precomputed
        // inputs read through `black_box`, no copy the single-channel side does not make).
        let inp = regressor_inputs::<P, N, 1>();
        c.bench_function(name, |b| {
            b.iter(|| {
                let j = i & 1023;
                if j == 0 {
                    ctl.reset();
                }
                i = i.wrapping_add(1);
                black_box(ctl.step(black_box(&inp[j]))[0])
            })
        });
    }
}

fn step(c: &mut Criterion) {
    bench_law::<_, 3, false>(c, "step/fel M=2 N=3", Fel::new(-1.0).unwrap());
    bench_law::<_, 3, false>(c, "step/composite M=2 N=3", Composite::new(0.25).unwrap());
    bench_law::<_, 1, false>(c, "step/fel M=2 N=1", Fel::new(-1.0).unwrap());
    bench_regressor::<1, 2, 1, false, false>(
        c,
        "regressor/fel P=1 M=2 N=1",
        RegressorLaw::Fel { alpha: -1.0 },
    );
    bench_law::<_, 1, false>(c, "step/composite M=2 N=1", Composite::new(0.25).unwrap());
    bench_regressor::<1, 2, 1, false, false>(
        c,
        "regressor/composite P=1 M=2 N=1",
        RegressorLaw::Composite {
            d: [0.25],
            aux: None,
        },
    );
    bench_law::<_, 1, true>(c, "step/fel M=2 N=1 escaped", Fel::new(-1.0).unwrap());
    bench_regressor::<1, 2, 1, true, false>(
        c,
        "regressor/fel P=1 M=2 N=1 escaped",
        RegressorLaw::Fel { alpha: -1.0 },
    );
    bench_law::<_, 1, true>(
        c,
        "step/composite M=2 N=1 escaped",
        Composite::new(0.25).unwrap(),
    );
    bench_regressor::<1, 2, 1, true, false>(
        c,
        "regressor/composite P=1 M=2 N=1 escaped",
        RegressorLaw::Composite {
            d: [0.25],
            aux: None,
        },
    );
    bench_regressor::<8, 8, 64, false, true>(
        c,
        "regressor/fel P=1 M=2 N=1 cap=8x8x64",
        RegressorLaw::Fel { alpha: -1.0 },
    );
    bench_regressor::<8, 8, 64, false, true>(
        c,
        "regressor/composite P=1 M=2 N=1 cap=8x8x64",
        RegressorLaw::Composite {
            d: [0.25; 8],
            aux: None,
        },
    );
}

criterion_group!(benches, step);
criterion_main!(benches);
