//! The core controller step, M = 2 error taps, N = 3 basis functions, basis values given
//! (a fixed, precomputed input sequence; the controller is reset every 1024 steps so the
//! open-loop replay cannot drift the estimate).

use criterion::{Criterion, criterion_group, criterion_main};
use dtfel_core::nalgebra::SVector;
use dtfel_core::{AdaptationGain, Composite, Controller, Fel, Law, StepInput};
use std::hint::black_box;

fn inputs() -> Vec<StepInput<3>> {
    (0..1024)
        .map(|k| {
            let t = k as f64;
            StepInput {
                x_n: (0.06 * t).sin() + 0.01 * (1.7 * t).cos(),
                x_d: (0.06 * t).sin(),
                x_d_preview: (0.06 * (t + 1.0)).sin(),
                f0: -0.5 * (0.06 * t).sin(),
                phi: SVector::from([(0.3 * t).sin(), (0.2 * t).cos(), 1.0]),
            }
        })
        .collect()
}

fn bench_law<L: Law<2, 3>>(c: &mut Criterion, name: &str, law: L) {
    let mut ctl: Controller<L, 2, 3> =
        Controller::new([0.8, 1.0], AdaptationGain::scalar(0.1).unwrap(), law).unwrap();
    let inp = inputs();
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

fn step(c: &mut Criterion) {
    bench_law(c, "step/fel M=2 N=3", Fel::new(-1.0).unwrap());
    bench_law(c, "step/composite M=2 N=3", Composite::new(0.25).unwrap());
}

criterion_group!(benches, step);
criterion_main!(benches);
