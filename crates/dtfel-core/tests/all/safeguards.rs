//! The robust options change the update as documented.

use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, Fel, Law, NormalizedGradient, Safeguards,
    StepInput,
};

/// A pseudo-random, deterministic open-loop input sequence with large errors.
fn input(k: u64) -> StepInput<2> {
    let t = k as f64;
    StepInput {
        x_n: 3.0 * (0.37 * t).sin() + 2.0,
        x_d: (0.11 * t).cos(),
        x_d_preview: (0.11 * (t + 1.0)).cos(),
        f0: 0.3 * (0.05 * t).sin(),
        phi: SVector::from([(0.7 * t).sin() + 1.5, (1.3 * t).cos()]),
    }
}

fn ctl<L: Law<2, 2>>(law: L, s: Safeguards<2>) -> Controller<L, 2, 2> {
    Controller::new([0.8, 1.0], AdaptationGain::scalar(0.5).unwrap(), law)
        .unwrap()
        .with_safeguards(s)
        .unwrap()
}

#[test]
fn projection_keeps_estimates_in_the_box() {
    let s = Safeguards::new()
        .with_projection([-0.2, 0.0], [0.3, 0.1])
        .unwrap();
    let mut free = ctl(Fel::new(-1.0).unwrap(), Safeguards::new());
    let mut boxed = ctl(Fel::new(-1.0).unwrap(), s);
    let mut left = false;
    for k in 0..500 {
        free.step(&input(k));
        boxed.step(&input(k));
        let t = boxed.theta_hat();
        assert!(
            (-0.2..=0.3).contains(&t[0]) && (0.0..=0.1).contains(&t[1]),
            "{k}: {t}"
        );
        let f = free.theta_hat();
        left |= !((-0.2..=0.3).contains(&f[0]) && (0.0..=0.1).contains(&f[1]));
    }
    assert!(
        left,
        "the unprojected estimate should leave the box in this scenario"
    );
}

#[test]
fn dead_zone_freezes() {
    // A dead zone wider than any signal: the estimate never moves, for every law.
    let s = Safeguards::new().with_dead_zone(1e6).unwrap();
    let mut a = ctl(Fel::new(-1.0).unwrap(), s);
    let mut b = ctl(Composite::new(0.25).unwrap(), s);
    let mut c = ctl(NormalizedGradient::new(1.0).unwrap(), s);
    let mut d = ctl(AugmentedFel::<2, 2>::new(1.0).unwrap(), s);
    for k in 0..200 {
        a.step(&input(k));
        b.step(&input(k));
        c.step(&input(k));
        d.step(&input(k));
        if k > 0 {
            assert!(a.report().frozen && b.report().frozen && c.report().frozen);
        }
    }
    for t in [a.theta_hat(), b.theta_hat(), c.theta_hat(), d.theta_hat()] {
        assert_eq!(*t, SVector::<f64, 2>::zeros());
    }
    // A narrow dead zone: updates happen exactly when |signal| > delta.
    let delta = 1.0;
    let mut e = ctl(
        Composite::new(0.25).unwrap(),
        Safeguards::new().with_dead_zone(delta).unwrap(),
    );
    let (mut frozen, mut moved) = (0, 0);
    for k in 0..300 {
        let before = *e.theta_hat();
        e.step(&input(k));
        let r = e.report();
        if let Some(sig) = r.signal {
            if sig.abs() <= delta {
                assert!(r.frozen);
                assert_eq!(r.theta_hat, before);
                frozen += 1;
            } else {
                assert!(!r.frozen);
                moved += 1;
            }
        }
    }
    assert!(frozen > 10 && moved > 10, "{frozen} {moved}");
}

#[test]
fn saturation_bounds_u() {
    let s = Safeguards::new().with_saturation(-0.5, 0.75).unwrap();
    let mut c = ctl(Fel::new(-1.0).unwrap(), s);
    let mut clipped = 0;
    for k in 0..300 {
        let u = c.step(&input(k));
        let r = c.report();
        assert!((-0.5..=0.75).contains(&u));
        assert_eq!(u, r.u);
        if r.u_unsaturated != u {
            clipped += 1;
            assert_eq!(u, r.u_unsaturated.clamp(-0.5, 0.75));
        }
    }
    assert!(clipped > 10);
}

#[test]
fn leakage_pulls_toward_theta0() {
    // With zero errors there is no learning signal: leakage alone acts,
    // theta^(k+1) - theta0 = (1 - sigma) (theta^(k) - theta0).
    let sigma = 0.1;
    let theta0 = SVector::from([0.5, -0.25]);
    let mut c = ctl(
        Fel::new(-1.0).unwrap(),
        Safeguards::new().with_leakage(sigma).unwrap(),
    )
    .with_theta0(theta0)
    .unwrap();
    c.set_theta_hat(SVector::from([2.5, 1.75]));
    let zero_error = StepInput {
        x_n: 1.0,
        x_d: 1.0,
        x_d_preview: 1.0,
        f0: 0.0,
        phi: SVector::from([1.0, 2.0]),
    };
    let mut dist = (c.theta_hat() - theta0).norm();
    c.step(&zero_error);
    for _ in 0..50 {
        c.step(&zero_error);
        let d = (c.theta_hat() - theta0).norm();
        assert!((d - (1.0 - sigma) * dist).abs() < 1e-12, "{d} {dist}");
        dist = d;
    }
    assert!(dist < 0.02);

    // Under a persistent bias the unmodified law drifts, the leaky one stays bounded:
    // e = x_n - x_d in [-0.8, -0.6], |K E| <= 1.8 * 0.8 = 1.44, |Gamma phi| = 0.5 sqrt(5), so
    // |theta^(k+1)| <= (1 - sigma) |theta^(k)| + 1.44 * 0.5 sqrt(5) stays below 1.44 * 0.5 sqrt(5) / sigma.
    let biased = |k: u64| StepInput {
        x_n: 0.3 + 0.1 * (0.2 * k as f64).sin(),
        ..zero_error
    };
    let sigma = 0.05;
    let bound = 1.44 * 0.5 * 5.0_f64.sqrt() / sigma;
    let mut plain = ctl(Fel::new(0.0).unwrap(), Safeguards::new());
    let mut leaky = ctl(
        Fel::new(0.0).unwrap(),
        Safeguards::new().with_leakage(sigma).unwrap(),
    );
    for k in 0..2000 {
        plain.step(&biased(k));
        leaky.step(&biased(k));
        assert!(
            leaky.theta_hat().norm() <= bound,
            "{k}: {}",
            leaky.theta_hat()
        );
    }
    assert!(
        plain.theta_hat().norm() > 10.0 * bound,
        "{}",
        plain.theta_hat()
    );
}

#[test]
fn normalization_divides_by_one_plus_g() {
    let mut plain = ctl(Composite::new(0.25).unwrap(), Safeguards::new());
    let mut norm = ctl(
        Composite::new(0.25).unwrap(),
        Safeguards::new().with_normalization(true),
    );
    plain.step(&input(0));
    norm.step(&input(0));
    let g0 = plain.report().g;
    plain.step(&input(1));
    norm.step(&input(1));
    let (tp, tn) = (plain.theta_hat(), norm.theta_hat());
    for i in 0..2 {
        assert!((tn[i] - tp[i] / (1.0 + g0)).abs() < 1e-14);
    }
}

/// With no safeguard on, `apply` takes a short path (one addition); a
/// safeguard that changes nothing (an unbounded projection box) takes the
/// full one. Both must give the same estimates bit for bit, for every law,
/// and `Safeguards::new().with_normalization(false)` must stay on the short path
/// while `with_normalization(true)` leaves it.
#[test]
fn safeguards_off_short_path_equals_the_full_path_bit_for_bit() {
    let inf = f64::INFINITY;
    let noop = Safeguards::new()
        .with_projection([-inf, -inf], [inf, inf])
        .unwrap();
    fn run<L: Law<2, 2> + Clone>(law: L, a: Safeguards<2>, b: Safeguards<2>) -> usize {
        let mut x = ctl(law.clone(), a);
        let mut y = ctl(law, b);
        let mut moved = 0;
        for k in 0..400 {
            let ux = x.step(&input(k));
            let uy = y.step(&input(k));
            assert_eq!(ux.to_bits(), uy.to_bits(), "u at k = {k}");
            for i in 0..2 {
                assert_eq!(x.theta_hat()[i].to_bits(), y.theta_hat()[i].to_bits());
            }
            moved += usize::from(x.theta_hat()[0] != 0.0);
        }
        moved
    }
    let off = Safeguards::new().with_normalization(false);
    assert!(run(Fel::new(-1.0).unwrap(), off, noop) > 300);
    assert!(run(Composite::new(0.25).unwrap(), off, noop) > 300);
    assert!(run(NormalizedGradient::new(0.5).unwrap(), off, noop) > 300);
    assert!(run(AugmentedFel::new(0.5).unwrap(), off, noop) > 300);
    // Normalisation on is not the short path: the estimates differ.
    let mut plain = ctl(Fel::new(-1.0).unwrap(), off);
    let mut normalized = ctl(Fel::new(-1.0).unwrap(), off.with_normalization(true));
    for k in 0..50 {
        plain.step(&input(k));
        normalized.step(&input(k));
    }
    assert_ne!(plain.theta_hat(), normalized.theta_hat());
}

/// `step_report` is `step` returning its report: the same input `u`, the same
/// report and the same estimates, step after step, with a `learn` on its own
/// in between (whose report the next step repeats).
#[test]
fn step_report_returns_what_step_keeps() {
    let s = Safeguards::new().with_dead_zone(0.05).unwrap();
    let mut a = ctl(Composite::with_aux(0.25, -1.0).unwrap(), s);
    let mut b = ctl(Composite::with_aux(0.25, -1.0).unwrap(), s);
    for k in 0..300 {
        if k % 7 == 3 {
            // A simulator that computes v itself: learn, then step.
            let v = input(k).error() + a.pending_feedback().unwrap();
            assert_eq!(a.learn(v), b.learn(v));
        }
        let u = a.step(&input(k));
        let r = b.step_report(&input(k));
        assert_eq!(u.to_bits(), r.u.to_bits());
        assert_eq!(*a.report(), r, "report at k = {k}");
        assert_eq!(a.theta_hat(), b.theta_hat());
    }
}
