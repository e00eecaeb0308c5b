//! src/sim/signal.rs

use dtfel::plant::Expr;
use dtfel::sim::signal::*;

#[test]
fn paper_signals() {
    let r = Reference::paper();
    assert_eq!(r.at(0), 0.0);
    assert!((r.at(25) - 1.0).abs() < 1e-15);
    assert_eq!(r.at(-3), 0.0);
    let w = Disturbance::paper();
    assert_eq!(w.at(399), 0.0);
    assert_eq!(w.at(400), 0.5);
    assert_eq!(w.at(449), 0.5);
    assert_eq!(w.at(450), 0.0);
}

#[test]
fn noise_is_seeded_and_bounded() {
    let a = Disturbance::Noise {
        amplitude: 0.2,
        seed: 7,
    };
    let b = Disturbance::Noise {
        amplitude: 0.2,
        seed: 7,
    };
    let c = Disturbance::Noise {
        amplitude: 0.2,
        seed: 8,
    };
    let mut differs = false;
    let mut mean = 0.0;
    for k in 0..10_000 {
        assert_eq!(a.at(k), b.at(k));
        assert!(a.at(k).abs() <= 0.2);
        differs |= a.at(k) != c.at(k);
        mean += a.at(k) / 10_000.0;
    }
    assert!(differs);
    assert!(mean.abs() < 0.01);
}

/// The block evaluation the simulation loop uses gives `at`'s values bit
/// for bit, for every kind, across the start (negative times) and a step.
#[test]
fn fill_equals_at_for_every_kind() {
    let e = |t: &str| Box::new(Expr::compile_in_k("r", t).unwrap());
    let refs = [
        Reference::Constant { value: 0.3 },
        Reference::Step {
            amplitude: 2.0,
            start: 5,
            initial: -1.0,
        },
        Reference::Sine {
            amplitude: 1.5,
            period: 7.3,
            phase: 0.4,
            offset: 0.1,
        },
        Reference::Square {
            amplitude: 1.0,
            period: 9.0,
            offset: 0.2,
        },
        Reference::Expr(e("sin(k/3) + k^0.5")),
        Reference::Samples((0..20).map(|i| i as f64 * 0.37).collect()),
    ];
    for r in &refs {
        for start in [-3i64, 0, 2, 5, 9, 30] {
            let mut out = [7.0; 40];
            r.fill(start, &mut out);
            for (i, v) in out.iter().enumerate() {
                let k = i as i64 + start;
                assert_eq!(v.to_bits(), r.at(k).to_bits(), "{r:?} at {k}");
            }
        }
    }
    let dists = [
        Disturbance::None,
        Disturbance::Constant { amplitude: 0.2 },
        Disturbance::Pulse {
            amplitude: 0.5,
            start: 4,
            end: 9,
        },
        Disturbance::Sine {
            amplitude: 0.3,
            period: 6.5,
        },
        Disturbance::Noise {
            amplitude: 0.2,
            seed: 3,
        },
        Disturbance::Expr(e("cos(k)")),
    ];
    for d in &dists {
        for start in [0u64, 2, 5, 7, 12, 40] {
            let mut out = [7.0; 30];
            d.fill(start, &mut out);
            for (i, v) in out.iter().enumerate() {
                let k = i as u64 + start;
                assert_eq!(v.to_bits(), d.at(k).to_bits(), "{d:?} at {k}");
            }
        }
    }
}

#[test]
fn bad_parameters_are_named() {
    let e = Reference::Sine {
        amplitude: 1.0,
        period: 0.0,
        phase: 0.0,
        offset: 0.0,
    }
    .validate("reference")
    .unwrap_err();
    assert!(e.to_string().contains("reference.period"));
    let e = Disturbance::Pulse {
        amplitude: 0.5,
        start: 5,
        end: 2,
    }
    .validate("disturbance")
    .unwrap_err();
    assert!(e.to_string().contains("disturbance.start"));
}
