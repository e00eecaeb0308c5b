//! The paper's scenarios (docs/theory.md, section 8), in one place. `scenarios/s1.toml` ..
//! `s3.toml` hold the same data (a test checks they agree).
//!
//! All: `alpha = -1`, `Gamma = 0.1`, `theta^(0) = 0`, zero initial conditions,
//! `x_d(k) = sin(2 pi k / 100)`, 1000 steps, `w = 0.5` for `400 <= k < 450`,
//! `n = 1`, two error taps. The paper's `K = [1 0.8]` is read as gains
//! `[0.8, 1.0]` (K1 on the oldest sample; the only reading with stable poles),
//! `K = [2 3]` as `[3, 2]`.

use crate::sim::spec::{
    ControllerSpec, DisturbanceSpec, FeedthroughSpec, GammaSpec, PlantSpec, ReferenceSpec,
    ScenarioSpec,
};

/// The paper's `K = [1 0.8]` as gains (oldest first).
pub const GAINS_FIG3: [f64; 2] = [0.8, 1.0];
/// The paper's `K = [2 3]` as gains (oldest first).
pub const GAINS_FIG4: [f64; 2] = [3.0, 2.0];

/// The known linear part of S3's plant, `P2(z)` with one step of computational delay.
pub const S3_KNOWN: &str = "0.3*x1 + 0.73*y1 - 0.315*y2 + 0.4*u1 - 0.29*u2 + 0.024*u3";

fn base(name: &str, known: &str, gains: [f64; 2], law: &str) -> ScenarioSpec {
    ScenarioSpec {
        name: Some(name.into()),
        steps: 1000,
        divergence_limit: None,
        plant: PlantSpec {
            order: 1,
            known: Some(known.into()),
            basis: vec!["sin(u1)".into()],
            theta: vec![0.1],
            initial: Some(vec![0.0]),
        },
        reference: Some(ReferenceSpec::Sine {
            amplitude: 1.0,
            period: 100.0,
            phase: 0.0,
            offset: 0.0,
        }),
        disturbance: Some(DisturbanceSpec::Pulse {
            amplitude: 0.5,
            start: 400,
            end: 450,
        }),
        controller: ControllerSpec {
            law: law.into(),
            gains: gains.to_vec(),
            d: Some(FeedthroughSpec::Name("paper".into())),
            // alpha = -1 (the paper's); only the laws with a u_ad term take it.
            alpha: matches!(law, "fel" | "oracle").then_some(-1.0),
            gamma: Some(GammaSpec::Scalar(0.1)),
            mu: None,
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
    }
}

/// S1 (Fig. 3): `y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k) + w(k)`, gains `[0.8, 1.0]`.
pub fn s1(law: &str) -> ScenarioSpec {
    base("S1", "-0.5*x1", GAINS_FIG3, law)
}

/// S2 (Fig. 4): S1 with gains `[3, 2]` (poles `|z| = 1.73`: unstable feedback).
pub fn s2(law: &str) -> ScenarioSpec {
    base("S2", "-0.5*x1", GAINS_FIG4, law)
}

/// S3 (Fig. 5): the third-order biproper `P2(z)` with one step of delay and
/// the same nonlinearity; linear part known.
pub fn s3(law: &str) -> ScenarioSpec {
    base("S3", S3_KNOWN, GAINS_FIG3, law)
}

pub mod errata;
