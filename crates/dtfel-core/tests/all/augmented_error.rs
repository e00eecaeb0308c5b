//! augmented-fel: with a matched basis, w = 0 and E(0) = 0, the augmented error is
//! eps(k) = -psi(k)^T theta~(k) exactly, and theta~^T Gamma^-1 theta~ never increases.

use dtfel_core::nalgebra::{Matrix2, SVector};
use dtfel_core::{AdaptationGain, AugmentedFel, Controller, StepInput};

#[test]
fn eps_is_static_error_and_lyapunov_nonincreasing() {
    // Plant (n = 1): y(k+1) = 0.3 y(k) + theta^T phi(k) + u(k), phi = [sin(u(k-1)), cos(y(k))].
    let theta = SVector::from([0.4, -0.3]);
    let gamma_m = Matrix2::new(0.5, 0.1, 0.1, 0.3);
    let gamma_inv = gamma_m.try_inverse().unwrap();
    for gains in [[0.8, 1.0], [0.2, -0.5], [-0.3, 0.4]] {
        let mut c: Controller<AugmentedFel<2, 2>, 2, 2> = Controller::new(
            gains,
            AdaptationGain::full(gamma_m).unwrap(),
            AugmentedFel::new(1.0).unwrap(),
        )
        .unwrap();
        let xd = |k: u64| (0.07 * k as f64).sin() + 0.5 * (0.23 * k as f64).cos();
        let (mut y, mut u1) = (xd(0), 0.0_f64); // start on the reference: E(0) = 0
        let mut v_prev = f64::INFINITY;
        for k in 0..400 {
            let phi = SVector::from([u1.sin(), y.cos()]);
            let u = c.step(&StepInput {
                x_n: y,
                x_d: xd(k),
                x_d_preview: xd(k + 1),
                f0: 0.3 * y,
                phi,
            });
            let tt = c.theta_hat() - theta;
            let eps = c.law().augmented_error();
            let psi = c.law().psi();
            assert!(
                (eps + psi.dot(&tt)).abs() < 1e-10,
                "k={k}: {eps} vs {}",
                -psi.dot(&tt)
            );
            let v = tt.dot(&(gamma_inv * tt));
            assert!(
                v <= v_prev * (1.0 + 1e-12) + 1e-15,
                "k={k}: V rose {v_prev} -> {v}"
            );
            v_prev = v;
            y = 0.3 * y + theta.dot(&phi) + u;
            u1 = u;
        }
    }
}
