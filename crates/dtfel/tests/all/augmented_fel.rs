//! `augmented-fel` (docs/theory.md, sections 3–5): with a matched basis and no
//! disturbance, `theta~^T Gamma^-1 theta~` never increases, from the first step
//! when the run starts on the reference; from other initial states no run
//! diverges. The same runs with `fel` show how often the paper's law diverges.

use dtfel::sim::signal::splitmix64;
use dtfel::sim::spec::{
    ControllerSpec, DisturbanceSpec, FeedthroughSpec, GammaSpec, PlantSpec, ReferenceSpec,
    ScenarioSpec,
};
use dtfel::sim::{NoTrace, Outcome, Scenario, run};

struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = splitmix64(self.0);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    fn pick<'a>(&mut self, xs: &'a [&'a str]) -> &'a str {
        xs[(self.unit() * xs.len() as f64) as usize % xs.len()]
    }
}

/// Random Schur gains with `m` taps (roots drawn inside radius 0.9).
fn schur_gains(r: &mut Rng, m: usize) -> Vec<f64> {
    use num_complex::Complex64;
    let mut roots = Vec::new();
    while roots.len() < m {
        if m - roots.len() >= 2 && r.unit() < 0.5 {
            let z = Complex64::from_polar(r.range(0.0, 0.9), r.range(0.1, 3.0));
            roots.push(z);
            roots.push(z.conj());
        } else {
            roots.push(Complex64::new(r.range(-0.9, 0.9), 0.0));
        }
    }
    let p = dtfel::lti::Poly::from_roots(&roots, 1.0);
    // z^m + Km z^(m-1) + ... + K1: gains K1..Km are the coefficients reversed.
    p.coeffs()[1..].iter().rev().copied().collect()
}

fn scenario(r: &mut Rng, law: &str, on_reference: bool) -> (ScenarioSpec, Vec<f64>) {
    let order = if r.unit() < 0.5 { 1 } else { 2 };
    let bounded1 = [
        "sin(u1)",
        "x1/(1 + x1^2)",
        "cos(x1)",
        "tanh(u1)",
        "sin(x1)*cos(u1)",
        "tanh(x1 - u1)",
    ];
    let bounded2 = [
        "sin(x2)",
        "x2/(1 + x1^2 + x2^2)",
        "tanh(x1*x2)",
        "cos(x2 - x1)",
    ];
    let nb = 1 + (r.unit() * 3.0) as usize;
    let mut basis: Vec<String> = Vec::new();
    while basis.len() < nb {
        let b = if order == 2 && r.unit() < 0.5 {
            r.pick(&bounded2)
        } else {
            r.pick(&bounded1)
        };
        if !basis.iter().any(|x| x == b) {
            basis.push(b.to_string());
        }
    }
    let theta: Vec<f64> = (0..nb).map(|_| r.range(-0.5, 0.5)).collect();
    let known = if order == 1 {
        format!("{}*x1", r.range(-0.8, 0.8))
    } else {
        format!("{}*x1 + {}*x2", r.range(-0.4, 0.4), r.range(-0.4, 0.4))
    };
    let taps = order.max(if r.unit() < 0.5 { 2 } else { 3 });
    let gains = schur_gains(r, taps);
    let amplitude = r.range(0.2, 1.5);
    let period = r.range(20.0, 200.0);
    let xd = |k: usize| amplitude * (2.0 * std::f64::consts::PI * k as f64 / period).sin();
    // On the reference: x(0) = [x_d(0) .. x_d(n-1)], so E(0) = 0.
    let initial = if on_reference {
        (0..order).map(xd).collect()
    } else {
        (0..order).map(|_| r.range(-2.0, 2.0)).collect()
    };
    let gamma: Vec<f64> = (0..nb).map(|_| r.range(0.05, 2.0)).collect();
    let spec = ScenarioSpec {
        name: Some("random".into()),
        steps: 600,
        divergence_limit: None,
        plant: PlantSpec {
            kind: None,
            order,
            known: Some(known),
            basis: basis.into_iter().map(Into::into).collect(),
            theta,
            initial: Some(initial),
        },
        reference: Some(ReferenceSpec::Sine {
            amplitude,
            period,
            phase: 0.0,
            offset: 0.0,
        }),
        disturbance: Some(DisturbanceSpec::None {}),
        controller: ControllerSpec {
            law: dtfel::sim::spec::LawName::from_name(law).unwrap(),
            gains: gains.clone(),
            d: Some(FeedthroughSpec::Value(0.0)),
            alpha: if law == "fel" { Some(-1.0) } else { None },
            gamma: Some(GammaSpec::Diagonal(gamma)),
            mu: if law == "augmented-fel" {
                Some(r.range(0.05, 1.95))
            } else {
                None
            },
            spr_margin: None,
            aux: None,
            basis: None,
            known: None,
            theta0: None,
            normalize: None,
            leakage: None,
            projection: None,
            dead_zone: None,
            u_limits: None,
        },
        output: None,
    };
    (spec, gains)
}

fn simulate(spec: &ScenarioSpec) -> dtfel::sim::Run {
    let s = Scenario::from_spec(spec, &|_, _, _| unreachable!()).unwrap();
    run(&s, &mut NoTrace).unwrap()
}

#[test]
fn parameter_error_never_increases_from_the_reference() {
    let mut r = Rng(0xA0F);
    let (mut runs, mut fel_diverged) = (0, 0);
    for _ in 0..120 {
        let seed = r.0;
        let (spec, _) = scenario(&mut r, "augmented-fel", true);
        let out = simulate(&spec);
        assert_eq!(out.summary.outcome, Outcome::Completed, "{spec:?}");
        assert_eq!(
            out.summary.lyapunov_increases,
            Some(0),
            "theta~' Gamma^-1 theta~ increased: {spec:?}"
        );
        // The same plant, gains and Gamma with the paper's law.
        let mut r2 = Rng(seed);
        let (fel, _) = scenario(&mut r2, "fel", true);
        if simulate(&fel).summary.outcome == Outcome::Diverged {
            fel_diverged += 1;
        }
        runs += 1;
    }
    eprintln!(
        "augmented-fel: 0 increases in {runs} runs; fel diverged in {fel_diverged} of the same {runs}"
    );
}

#[test]
fn no_run_diverges_from_other_initial_states() {
    let mut r = Rng(0xBEE);
    for _ in 0..80 {
        let (spec, _) = scenario(&mut r, "augmented-fel", false);
        let out = simulate(&spec);
        assert_eq!(out.summary.outcome, Outcome::Completed, "{spec:?}");
        assert!(out.summary.rms_error.is_finite());
    }
}

#[test]
fn zero_gains_and_bad_mu_are_refused_naming_the_field() {
    let mut r = Rng(7);
    let (mut spec, _) = scenario(&mut r, "augmented-fel", true);
    let gains = spec.controller.gains.clone();
    spec.controller.gains = vec![0.0; gains.len()];
    let e = Scenario::from_spec(&spec, &|_, _, _| unreachable!())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.gains") && e.contains("feedback error"),
        "{e}"
    );
    spec.controller.gains = gains;
    for mu in [0.0, 2.0, -0.5, f64::NAN, 2.5] {
        spec.controller.mu = Some(mu);
        let e = Scenario::from_spec(&spec, &|_, _, _| unreachable!())
            .unwrap_err()
            .to_string();
        assert!(e.contains("controller.mu"), "{mu}: {e}");
    }
}
