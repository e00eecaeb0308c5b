//! `Controller::step` (and `step_report`) allocates nothing: a counting global allocator (per thread,
//! so the test harness's own threads do not disturb the count).

use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, ErrorStructure, Fel, Fixed, InverseModel,
    Law, NormalizedGradient, RegressorController, RegressorGain, RegressorInput, RegressorLaw,
    Safeguards, StepInput,
};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

fn input(k: u64) -> StepInput<3> {
    let t = k as f64;
    StepInput {
        x_n: (0.1 * t).sin(),
        x_d: (0.1 * t).cos(),
        x_d_preview: (0.1 * (t + 1.0)).cos(),
        f0: 0.1 * t.sin(),
        phi: SVector::from([t.sin(), (0.5 * t).cos(), 1.0]),
    }
}

fn count_steps<L: Law<M, 3>, const M: usize>(mut c: Controller<L, M, 3>) -> usize {
    let before = allocations();
    let mut acc = 0.0;
    for k in 0..10_000 {
        acc += c.step(&input(k));
        acc += c.report().u_ff;
        // The report returned by value (the simulator's path).
        acc += c.step_report(&input(k)).u_fb;
    }
    let after = allocations();
    std::hint::black_box(acc);
    after - before
}

fn all_laws<const M: usize>(gains: [f64; M]) {
    let gamma = AdaptationGain::<3>::diagonal([0.1, 0.2, 0.05]).unwrap();
    let s = Safeguards::new()
        .with_normalization(true)
        .with_leakage(0.01)
        .unwrap()
        .with_projection([-10.0; 3], [10.0; 3])
        .unwrap()
        .with_dead_zone(1e-3)
        .unwrap()
        .with_saturation(-5.0, 5.0)
        .unwrap();
    macro_rules! check {
        ($law:expr) => {{
            let plain = Controller::new(gains, gamma, $law).unwrap();
            let guarded = plain.clone().with_safeguards(s).unwrap();
            assert_eq!(count_steps(plain), 0, "{} M={M}", stringify!($law));
            assert_eq!(
                count_steps(guarded),
                0,
                "{} M={M} safeguards",
                stringify!($law)
            );
        }};
    }
    check!(Fel::new(-1.0).unwrap());
    check!(Composite::new(0.25).unwrap());
    check!(Composite::with_aux(0.25, -1.0).unwrap());
    check!(NormalizedGradient::new(0.5).unwrap());
    check!(InverseModel);
    check!(Fixed);
    check!(AugmentedFel::<M, 3>::new(1.0).unwrap());
}

/// The regressor-form controller at full capacity (8 channels, 8 taps, 64 basis
/// functions) with `p` channels and `n` basis functions used, every law, safeguards
/// on and off; the controller and its input live on the heap here only because they
/// are large (about 60 KiB), the steps themselves are what is counted.
fn regressor_laws(p: usize, n: usize, structure: ErrorStructure) {
    type C = RegressorController;
    let d = [0.25; 8];
    let mut theta = [0.0; 64];
    theta[..n].fill(0.1);
    let diag: Vec<f64> = (0..n).map(|j| 0.1 + 0.01 * j as f64).collect();
    let gains: Vec<&[f64]> = (0..p)
        .map(|i| {
            if i % 2 == 0 {
                &[0.8, 1.0][..]
            } else {
                &[0.5][..]
            }
        })
        .collect();
    let mut input = Box::new(RegressorInput::zeros());
    let mut laws = vec![
        RegressorLaw::Fel { alpha: -1.0 },
        RegressorLaw::InverseModel,
        RegressorLaw::Fixed,
    ];
    if structure == ErrorStructure::NormalForm {
        laws.extend([
            RegressorLaw::Composite { d, aux: None },
            RegressorLaw::Composite { d, aux: Some(-1.0) },
            RegressorLaw::Oracle {
                alpha: -1.0,
                d,
                theta,
            },
            RegressorLaw::NormalizedGradient { mu: 0.5 },
        ]);
        if p == 1 {
            laws.push(RegressorLaw::AugmentedFel { mu: 1.0 });
        }
    }
    let sg = Safeguards::<64>::new()
        .with_normalization(true)
        .with_leakage(0.01)
        .unwrap()
        .with_projection([-10.0; 64], [10.0; 64])
        .unwrap()
        .with_dead_zone(1e-3)
        .unwrap();
    for law in laws {
        for guarded in [false, true] {
            for gamma in [
                RegressorGain::scalar(n, 0.1).unwrap(),
                RegressorGain::diagonal(&diag).unwrap(),
            ] {
                let mut c = Box::new(C::new(structure, &gains, gamma, law).unwrap());
                if guarded {
                    c.set_safeguards(sg).unwrap();
                    c.set_input_limits(&vec![-5.0; p], &vec![5.0; p]).unwrap();
                }
                let zeros = vec![0.0; p];
                let before = allocations();
                let mut acc = 0.0;
                for k in 0..2_000u64 {
                    let t = k as f64;
                    for i in 0..p {
                        input.output[i] = (0.1 * t + i as f64).sin();
                        input.target[i] = (0.1 * t).cos();
                        input.preview[i] = (0.1 * (t + 1.0)).cos();
                        input.known[i] = 0.1 * t.sin();
                        for j in 0..n {
                            input.regressor[i][j] = ((j + i) as f64 * 0.3 + 0.01 * t).sin();
                        }
                    }
                    acc += c.step(&input)[0];
                    acc += c.report().u_ff[0];
                }
                c.finish(&zeros, &zeros);
                let after = allocations();
                std::hint::black_box(acc);
                assert_eq!(
                    after - before,
                    0,
                    "{} p={p} n={n} guarded={guarded}",
                    law.name()
                );
            }
        }
    }
}

#[test]
fn regressor_step_allocates_nothing() {
    regressor_laws(1, 1, ErrorStructure::NormalForm);
    regressor_laws(3, 5, ErrorStructure::NormalForm);
    regressor_laws(8, 64, ErrorStructure::NormalForm);
    regressor_laws(2, 4, ErrorStructure::MeasuredOutput);
    // Tight capacities (the constant-length step).
    let mut c: RegressorController<1, 2, 1> = RegressorController::new(
        ErrorStructure::NormalForm,
        &[&[0.8, 1.0]],
        RegressorGain::scalar(1, 0.1).unwrap(),
        RegressorLaw::Fel { alpha: -1.0 },
    )
    .unwrap();
    let mut input = RegressorInput::<1, 1>::zeros();
    let before = allocations();
    for k in 0..10_000u64 {
        input.output[0] = (0.1 * k as f64).sin();
        input.regressor[0][0] = 1.0;
        std::hint::black_box(c.step(&input));
    }
    assert_eq!(allocations() - before, 0);
}

#[test]
fn step_allocates_nothing() {
    // the counter works at all
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before);
    drop(v);

    all_laws([0.8, 1.0]);
    all_laws([0.1, 0.2, 0.3, 0.4]);
}
