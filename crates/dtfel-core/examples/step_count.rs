//! A controller-step loop for instruction counting (callgrind; docs/embedded.md):
//!
//! `step_count sizes` prints the controllers' sizes; `step_count wall [ROUNDS [STEPS]]` the
//! interleaved wall-time minima at `N = 1` (see [`wall`]); `step_count IMPL LAW N STEPS` with IMPL `single` (the single-channel `Controller`),
//! `regressor` (the regressor form at tight capacities `<1, 2, N>`) or `regressor-cap`
//! (full capacity `<8, 8, 64>`, what the C library holds), LAW `fel` or `composite`,
//! N `1` or `16` basis functions, two error taps. The inputs are 1024 precomputed
//! samples read through `black_box` (as the criterion bench does); the
//! instructions of one step are (count at STEPS = 100001 - count at STEPS = 1) / 10^5.

use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, Composite, Controller, ErrorStructure, Fel, Law, RegressorController,
    RegressorGain, RegressorInput, RegressorLaw, StepInput,
};
use std::hint::black_box;

fn samples<const N: usize>() -> Vec<StepInput<N>> {
    (0..1024)
        .map(|k| {
            let t = k as f64;
            StepInput {
                x_n: (0.06 * t).sin() + 0.01 * (1.7 * t).cos(),
                x_d: (0.06 * t).sin(),
                x_d_preview: (0.06 * (t + 1.0)).sin(),
                f0: -0.5 * (0.06 * t).sin(),
                phi: SVector::from_fn(|j, _| (0.3 * t + j as f64).sin()),
            }
        })
        .collect()
}

/// The single-channel loop, built once: the returned closure runs `steps` steps
/// (the controller keeps its state from one call to the next).
fn single<L: Law<2, N>, const N: usize>(law: L) -> impl FnMut(usize) -> f64 {
    let mut boxed: Box<Controller<L, 2, N>> =
        Box::new(Controller::new([0.8, 1.0], AdaptationGain::scalar(0.1).unwrap(), law).unwrap());
    let s = samples::<N>();
    move |steps| {
        // The controller escapes (as in a real loop, where the report is read): its
        // stores are kept.
        let c = black_box(&mut *boxed);
        let mut acc = 0.0;
        for k in 0..steps {
            acc += c.step(black_box(&s[k & 1023]));
        }
        acc
    }
}

/// The regressor-form loop, built once, as [`single`].
fn regressor<const P: usize, const N: usize, const NI: usize>(
    law: RegressorLaw<P, N>,
) -> impl FnMut(usize) -> f64 {
    let mut boxed = Box::new(
        RegressorController::<P, 2, N>::new(
            ErrorStructure::NormalForm,
            &[&[0.8, 1.0]],
            RegressorGain::scalar(NI, 0.1).unwrap(),
            law,
        )
        .unwrap(),
    );
    let s = samples::<NI>();
    let to_input = |x: &StepInput<NI>| {
        let mut input = RegressorInput::<P, N>::zeros();
        input.output[0] = x.x_n;
        input.target[0] = x.x_d;
        input.preview[0] = x.x_d_preview;
        input.known[0] = -x.f0;
        for j in 0..NI {
            input.regressor[0][j] = -x.phi[j];
        }
        input
    };
    // Sized: the same loop as `single`'s (precomputed inputs read through
    // `black_box`, nothing copied that the single-channel loop does not copy).
    // Full capacity: one input buffer refilled from the samples, as a simulator
    // does (1024 inputs of 4 KiB would not fit in cache).
    let sized = P * N <= 64;
    let inputs: Vec<RegressorInput<P, N>> = if sized {
        s.iter().map(to_input).collect()
    } else {
        Vec::new()
    };
    let mut buffer = Box::new(RegressorInput::<P, N>::zeros());
    move |steps| {
        let c = black_box(&mut *boxed);
        let mut acc = 0.0;
        if sized {
            for k in 0..steps {
                acc += c.step(black_box(&inputs[k & 1023]))[0];
            }
        } else {
            for k in 0..steps {
                let x = black_box(&s[k & 1023]);
                buffer.output[0] = x.x_n;
                buffer.target[0] = x.x_d;
                buffer.preview[0] = x.x_d_preview;
                buffer.known[0] = -x.f0;
                for j in 0..NI {
                    buffer.regressor[0][j] = -x.phi[j];
                }
                acc += c.step(&buffer)[0];
            }
        }
        acc
    }
}

/// `step_count wall [ROUNDS [STEPS]]`: wall time per step of the single-channel
/// controller and the regressor form at `N = 1`, interleaved in ROUNDS (default 200)
/// rounds of STEPS (default 10^5) steps each, the controllers and inputs built
/// before the clock starts; the minimum over rounds of each (the least disturbed
/// by other load: short rounds are more often run undisturbed) and their ratio.
fn wall(rounds: usize, steps: usize) {
    use std::time::Instant;
    let time = |f: &mut dyn FnMut(usize) -> f64| {
        let t = Instant::now();
        black_box(f(steps));
        t.elapsed().as_secs_f64() * 1e9 / steps as f64
    };
    let minima = |law: &str, a: &mut dyn FnMut(usize) -> f64, b: &mut dyn FnMut(usize) -> f64| {
        let (mut ta, mut tb) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..rounds {
            ta = ta.min(time(a));
            tb = tb.min(time(b));
        }
        println!(
            "{law} N=1: single {ta:.2} ns, regressor {tb:.2} ns, ratio {:.3}",
            tb / ta
        );
    };
    minima(
        "fel",
        &mut single::<_, 1>(Fel::new(-1.0).unwrap()),
        &mut regressor::<1, 1, 1>(RegressorLaw::Fel { alpha: -1.0 }),
    );
    minima(
        "composite",
        &mut single::<_, 1>(Composite::new(0.25).unwrap()),
        &mut regressor::<1, 1, 1>(RegressorLaw::Composite {
            d: [0.25],
            aux: None,
        }),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("sizes") {
        use std::mem::size_of;
        println!(
            "Controller<Composite, 2, 1>: {} bytes",
            size_of::<Controller<Composite, 2, 1>>()
        );
        println!(
            "Controller<Fel, 2, 16>: {} bytes",
            size_of::<Controller<Fel, 2, 16>>()
        );
        println!(
            "RegressorController<1, 2, 1>: {} bytes",
            size_of::<RegressorController<1, 2, 1>>()
        );
        println!(
            "RegressorController<1, 2, 16>: {} bytes",
            size_of::<RegressorController<1, 2, 16>>()
        );
        println!(
            "RegressorController<2, 2, 8>: {} bytes",
            size_of::<RegressorController<2, 2, 8>>()
        );
        println!(
            "RegressorController (8, 8, 64): {} bytes",
            size_of::<RegressorController>()
        );
        println!(
            "RegressorInput (8, 64): {} bytes",
            size_of::<RegressorInput>()
        );
        return;
    }
    if args.get(1).map(String::as_str) == Some("wall") {
        let rounds = args.get(2).map_or(200, |r| r.parse().expect("ROUNDS"));
        let steps = args.get(3).map_or(100_000, |r| r.parse().expect("STEPS"));
        wall(rounds, steps);
        return;
    }
    let usage = "usage: step_count single|regressor|regressor-cap fel|composite 1|16 STEPS";
    if args.len() != 5 {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let steps: usize = args[4].parse().expect("STEPS");
    let fel = || Fel::new(-1.0).unwrap();
    let comp = || Composite::new(0.25).unwrap();
    let acc = match (args[1].as_str(), args[2].as_str(), args[3].as_str()) {
        ("single", "fel", "1") => single::<_, 1>(fel())(steps),
        ("single", "fel", "16") => single::<_, 16>(fel())(steps),
        ("single", "composite", "1") => single::<_, 1>(comp())(steps),
        ("single", "composite", "16") => single::<_, 16>(comp())(steps),
        ("regressor", "fel", "1") => regressor::<1, 1, 1>(RegressorLaw::Fel { alpha: -1.0 })(steps),
        ("regressor", "fel", "16") => {
            regressor::<1, 16, 16>(RegressorLaw::Fel { alpha: -1.0 })(steps)
        }
        ("regressor", "composite", "1") => regressor::<1, 1, 1>(RegressorLaw::Composite {
            d: [0.25],
            aux: None,
        })(steps),
        ("regressor", "composite", "16") => regressor::<1, 16, 16>(RegressorLaw::Composite {
            d: [0.25],
            aux: None,
        })(steps),
        ("regressor-cap", "fel", "1") => {
            regressor::<8, 64, 1>(RegressorLaw::Fel { alpha: -1.0 })(steps)
        }
        ("regressor-cap", "fel", "16") => {
            regressor::<8, 64, 16>(RegressorLaw::Fel { alpha: -1.0 })(steps)
        }
        ("regressor-cap", "composite", "1") => regressor::<8, 64, 1>(RegressorLaw::Composite {
            d: [0.25; 8],
            aux: None,
        })(steps),
        ("regressor-cap", "composite", "16") => regressor::<8, 64, 16>(RegressorLaw::Composite {
            d: [0.25; 8],
            aux: None,
        })(steps),
        _ => {
            eprintln!("{usage}");
            std::process::exit(2);
        }
    };
    println!("{acc}");
}
