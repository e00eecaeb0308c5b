//! src/plant/tape.rs

use crate::common::expression_tree;
use dtfel::plant::tape::*;
use dtfel::plant::{Expr, FnNames, SlotSignals, Var};
use proptest::prelude::*;

const NAMES: [&str; 6] = ["a", "b", "c", "p", "q", "t"];

fn compile(text: &str, visible: usize) -> Expr {
    Expr::compile_with(
        "f",
        text,
        &FnNames {
            resolve: |s: &str| {
                if s == "k" {
                    return Some(Var::K);
                }
                NAMES[..visible]
                    .iter()
                    .position(|n| *n == s)
                    .map(|i| Var::Slot(i as u16))
            },
            allowed: String::new(),
        },
    )
    .unwrap()
}

fn tree(depth: u32) -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (-5.0..5.0f64).prop_map(|v| format!("({v})")),
        prop::sample::select(vec!["a", "b", "c", "p", "q", "k", "2", "pi"])
            .prop_map(str::to_string),
    ];
    expression_tree(leaf, depth, 24)
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    /// Slots a, b, c vary, p and q are fixed parameters; one binding `t`
    /// (slot 5) read by the outputs; outputs repeated so that sharing and
    /// folding are exercised. Every output equals its expression's own
    /// evaluation, bit for bit.
    #[test]
    fn tape_equals_expressions_bit_for_bit(
        bind in tree(3),
        outs in prop::collection::vec(tree(4), 1..5),
        vals in prop::collection::vec(-3.0..3.0f64, 5),
        k in 0.0..50.0f64,
    ) {
        let fixed = [(3usize, vals[3]), (4usize, vals[4])];
        let mut b = TapeBuilder::new(6, &fixed).unwrap();
        let be = compile(&bind, 5);
        b.bind(5, &be).unwrap();
        let exprs: Vec<Expr> = outs
            .iter()
            .chain(outs.iter())
            .map(|t| compile(&format!("{t} + t*{t}"), 6))
            .collect();
        let regs: Vec<u8> = exprs.iter().map(|e| b.output(e).unwrap()).collect();
        let tape = b.finish();
        let mut r = tape.registers();
        r[..3].copy_from_slice(&vals[..3]);
        tape.set_k(&mut r, k);
        tape.run(&mut r);
        let mut slots = [vals[0], vals[1], vals[2], vals[3], vals[4], 0.0];
        slots[5] = be.eval(&SlotSignals { slots: &slots, k });
        for (e, reg) in exprs.iter().zip(&regs) {
            let want = e.eval(&SlotSignals { slots: &slots, k });
            let got = r[*reg as usize];
            prop_assert!(same(got, want), "{}: tape {got:e}, expression {want:e}", e.text());
        }
    }
}

#[test]
fn shares_repeats_and_folds_parameters() {
    let mut b = TapeBuilder::new(6, &[(3, 2.0), (4, 0.5)]).unwrap();
    let e1 = compile("p*q + a*b", 5);
    let e2 = compile("p*q + a*b", 5);
    let e3 = compile("2*p*a", 5);
    let r1 = b.output(&e1).unwrap();
    let r2 = b.output(&e2).unwrap();
    b.output(&e3).unwrap();
    assert_eq!(r1, r2);
    // a*b, (p*q) + ., (2*p)*a: p*q and 2*p are computed at build time.
    let tape = b.finish();
    assert_eq!(tape.len(), 3);
}

#[test]
fn normal_form_signals_are_refused() {
    let mut b = TapeBuilder::new(2, &[]).unwrap();
    let e = Expr::compile("f", "x1 + 1", 1).unwrap();
    assert!(b.output(&e).is_none());
}

#[test]
fn a_full_tape_is_refused() {
    let mut b = TapeBuilder::new(2, &[]).unwrap();
    let mut full = false;
    for i in 0..400 {
        let e = compile(&format!("a*{i}.5 + b"), 2);
        if b.output(&e).is_none() {
            full = true;
            break;
        }
    }
    assert!(full);
}
