//! S1-like closed loop: y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k), gains [0.8, 1.0],
//! x_d(k) = sin(2 pi k / 100), Gamma = 0.1, alpha = -1.

use dtfel_core::nalgebra::SVector;
use dtfel_core::{AdaptationGain, AugmentedFel, Composite, Controller, Fel, Law, StepInput};

fn xd(k: u64) -> f64 {
    (2.0 * core::f64::consts::PI * k as f64 / 100.0).sin()
}

/// Runs `steps`, returns (max |e| over the last 100 steps, final theta^).
fn run<L: Law<2, 1>>(law: L, steps: u64) -> (f64, f64) {
    let mut c: Controller<L, 2, 1> =
        Controller::new([0.8, 1.0], AdaptationGain::scalar(0.1).unwrap(), law).unwrap();
    let (mut y, mut u1) = (0.0_f64, 0.0_f64);
    let mut max_late = 0.0_f64;
    for k in 0..steps {
        if k >= steps - 100 {
            max_late = max_late.max((y - xd(k)).abs());
        }
        let u = c.step(&StepInput {
            x_n: y,
            x_d: xd(k),
            x_d_preview: xd(k + 1),
            f0: -0.5 * y,
            phi: SVector::from([u1.sin()]),
        });
        assert!(u.is_finite());
        y = -0.5 * y + 0.1 * u1.sin() + u;
        u1 = u;
    }
    (max_late, c.theta_hat()[0])
}

#[test]
fn composite_tracks_and_learns() {
    let (err, theta) = run(Composite::new(0.25).unwrap(), 300);
    assert!(err < 1e-3, "max |e| over steps 200..300: {err}");
    assert!((theta - 0.1).abs() < 1e-3, "theta^ = {theta}");
}

#[test]
fn fel_tracks_and_learns() {
    let (err, theta) = run(Fel::new(-1.0).unwrap(), 300);
    assert!(err < 1e-3, "max |e| over steps 200..300: {err}");
    assert!((theta - 0.1).abs() < 1e-3, "theta^ = {theta}");
}

#[test]
fn composite_aux_and_augmented_fel_track() {
    let (err, theta) = run(Composite::with_aux(0.25, -1.0).unwrap(), 300);
    assert!(err < 1e-3 && (theta - 0.1).abs() < 1e-3, "{err} {theta}");
    let (err, theta) = run(AugmentedFel::<2, 1>::new(1.0).unwrap(), 1000);
    assert!(err < 1e-3 && (theta - 0.1).abs() < 1e-3, "{err} {theta}");
}
