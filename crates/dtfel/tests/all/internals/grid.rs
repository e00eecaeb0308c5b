//! src/gains/grid.rs

use dtfel::gains::{Feedthrough, GridAxis};
use dtfel::passivity::SprSettings;
use dtfel::test_support::grid::*;

/// Every cell the float-certified path settles, settled by the general
/// decision too: the same flags, `undecided` included.
fn check_fast_equals_general(kp: f64, kd: f64, choice: Feedthrough) -> bool {
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let mut fast = first_flags(kp, kd, choice);
    let general = general_cell(kp, kd, choice, &settings, fast);
    match fast_cell(kp, kd, choice, &settings, &mut fast) {
        Fast::Done => {
            assert_eq!(fast, general, "({kp}, {kd}) with {choice:?}");
            true
        }
        Fast::Exact => false,
    }
}

/// The float path settles a grid's cells as the general decision does,
/// on the boxes of the shipped sweeps (bench/sweep.sh's wide and stable
/// grids, at a coarser step, and the CLI fixtures' grid) with every
/// feedthrough choice that takes the float path; and it settles nearly
/// all of them (only cells at the PR boundary, or with poles near the
/// circle, go the general way).
#[test]
fn float_certified_cells_equal_the_general_decision() {
    let boxes = [
        ((-1.2, 1.2, 41), (-2.4, 2.4, 41)),
        ((0.0, 0.9, 41), (-0.9, 0.9, 41)),
        ((-1.2, 1.2, 9), (-2.4, 2.4, 7)),
        ((-1.5, 1.5, 31), (-3.0, 3.0, 31)),
    ];
    for choice in [
        Feedthrough::Paper,
        Feedthrough::Value(0.0),
        Feedthrough::Value(0.7),
        Feedthrough::Value(-0.3),
    ] {
        let (mut fast, mut all) = (0, 0);
        for ((plo, phi, pn), (dlo, dhi, dn)) in boxes {
            let kp = GridAxis::new("kp", plo, phi, pn).unwrap().values();
            let kd = GridAxis::new("kd", dlo, dhi, dn).unwrap().values();
            for &d in &kd {
                for &p in &kp {
                    all += 1;
                    fast += usize::from(check_fast_equals_general(p, d, choice));
                }
            }
        }
        assert!(
            fast * 10 >= all * 9,
            "{choice:?}: only {fast} of {all} by floats"
        );
    }
}

/// Near the edges and corners of the Schur triangle and near the PR
/// boundary of the paper's `d` (where `min Re H` is near zero): what the
/// float path settles there, it settles as the general decision does.
#[test]
fn float_certified_cells_equal_the_general_decision_near_boundaries() {
    // A small deterministic generator (no dependency): xorshift.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..4000_u32 {
        let (u, v) = (next(), next());
        let kp = -1.0 + 2.0 * u.sqrt();
        let w = 1.0 + kp;
        let edge = 10f64.powi(-((i % 13) as i32));
        let kd = match i % 3 {
            0 => w * (2.0 * v - 1.0),
            _ => (2.0 * v - 1.0).signum() * w * (1.0 - edge * (0.5 + v)),
        };
        let kp = if i % 7 == 0 {
            1.0 - edge * (0.5 + u)
        } else {
            kp
        };
        for choice in [Feedthrough::Paper, Feedthrough::Value(2.0 * v - 0.5)] {
            check_fast_equals_general(kp, kd, choice);
        }
        // Just outside the triangle, and on its edges exactly.
        check_fast_equals_general(kp, w * (1.0 + edge), Feedthrough::Paper);
        check_fast_equals_general(kp, w, Feedthrough::Paper);
    }
}

/// How many cells of bench/sweep.sh's two 201 x 201 grids of S1
/// (`d = paper`) need the general decision (printed: BENCHMARKS.md
/// quotes it); at most 2 % of them.
#[test]
fn few_cells_of_the_benchmark_sweeps_need_the_general_decision() {
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    for (name, (plo, phi), (dlo, dhi)) in [
        ("wide", (-1.2, 1.2), (-2.4, 2.4)),
        ("stable", (0.0, 0.9), (-0.9, 0.9)),
    ] {
        let kp = GridAxis::new("kp", plo, phi, 201).unwrap().values();
        let kd = GridAxis::new("kd", dlo, dhi, 201).unwrap().values();
        let mut general = 0;
        for &d in &kd {
            for &p in &kp {
                let mut cell = first_flags(p, d, Feedthrough::Paper);
                if let Fast::Exact = fast_cell(p, d, Feedthrough::Paper, &settings, &mut cell) {
                    general += 1;
                }
            }
        }
        eprintln!("{name}: {general} of 40401 cells need the general decision");
        assert!(general * 50 <= 40401, "{name}: {general}");
    }
}
