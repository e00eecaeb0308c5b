//! `plant::Expr` (our compiler: constant folding, fused operands, a postfix
//! stack machine) against exmex, an independent parser and evaluator, on
//! random expression trees. The trees are written fully parenthesised, so
//! the two precedence conventions (ours is the mathematical one, exmex binds
//! unary minus tighter than `^`) never come into play. exmex is given the
//! same `libm` functions as ours (its own are the platform's), so that a one-ulp
//! difference in `exp` cannot be amplified into a different `sin(exp(..))`:
//! what is compared is the parsing, folding and evaluation order.

use crate::common::expression_tree;
use dtfel::plant::{Expr, Signals};
use exmex::prelude::*;
use exmex::{BinOp, MakeOperators, Operator};
use proptest::prelude::*;

struct Sig;

const X: [f64; 2] = [0.7, -1.3];
const Y: [f64; 2] = [0.25, 2.5];
const U: [f64; 2] = [-0.4, 1.1];
const K: f64 = 17.0;

impl Signals for Sig {
    fn x(&self, i: usize) -> f64 {
        X[i - 1]
    }
    fn y_past(&self, j: usize) -> f64 {
        Y[j - 1]
    }
    fn u_past(&self, j: usize) -> f64 {
        U[j - 1]
    }
    fn k(&self) -> f64 {
        K
    }
}

fn value_of(name: &str) -> f64 {
    let i: usize = name[1..].parse().unwrap_or(0);
    match &name[..1] {
        "x" => X[i - 1],
        "y" => Y[i - 1],
        "u" => U[i - 1],
        _ => K,
    }
}

/// A random expression, fully parenthesised.
fn tree() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        // Negative literals in parentheses: `-2^2` is -4 for us, 4 for exmex.
        (-50.0..50.0f64).prop_map(|v| format!("({v})")),
        (0.0..3.0f64).prop_map(|v| format!("{v}")),
        prop::sample::select(vec!["x1", "x2", "y1", "y2", "u1", "u2", "k", "pi"])
            .prop_map(str::to_string),
    ];
    expression_tree(leaf, 6, 48)
}

/// exmex's default float operators, with our functions.
#[derive(Clone, Debug)]
struct LibmOps;

impl MakeOperators<f64> for LibmOps {
    fn make<'a>() -> Vec<Operator<'a, f64>> {
        let bin = |apply: fn(f64, f64) -> f64, prio: i64, is_commutative: bool| BinOp {
            apply,
            prio,
            is_commutative,
        };
        vec![
            Operator::make_bin("^", bin(libm::pow, 4, false)),
            Operator::make_bin("*", bin(|a, b| a * b, 2, true)),
            Operator::make_bin("/", bin(|a, b| a / b, 3, false)),
            Operator::make_bin_unary("+", bin(|a, b| a + b, 0, true), |a| a),
            Operator::make_bin_unary("-", bin(|a, b| a - b, 1, false), |a| -a),
            Operator::make_unary("abs", |a| a.abs()),
            Operator::make_unary("sin", libm::sin),
            Operator::make_unary("cos", libm::cos),
            Operator::make_unary("tan", libm::tan),
            Operator::make_unary("tanh", libm::tanh),
            Operator::make_unary("exp", libm::exp),
            Operator::make_unary("sqrt", |a| a.sqrt()),
            Operator::make_unary("log", libm::log),
            Operator::make_constant("PI", std::f64::consts::PI),
        ]
    }
}

fn exmex_value(text: &str) -> f64 {
    let flat = FlatEx::<f64, LibmOps>::parse(&text.replace("pi", "PI")).expect("exmex parses it");
    let vals: Vec<f64> = flat.var_names().iter().map(|n| value_of(n)).collect();
    flat.eval(&vals).expect("exmex evaluates it")
}

fn agree(ours: f64, theirs: f64) -> bool {
    if ours.is_nan() || theirs.is_nan() {
        return ours.is_nan() && theirs.is_nan();
    }
    if ours.is_infinite() || theirs.is_infinite() {
        return ours == theirs;
    }
    (ours - theirs).abs() <= 1e-12 * theirs.abs().max(1.0)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn compiled_expressions_agree_with_exmex(text in tree()) {
        let ours = Expr::compile("f", &text, 2).expect("valid").eval(&Sig);
        let theirs = exmex_value(&text);
        prop_assert!(agree(ours, theirs), "{text}: ours {ours}, exmex {theirs}");
    }
}

/// The fused and folded shapes, one by one (each is a separate instruction
/// of the evaluator), against exmex.
#[test]
fn every_fused_shape_agrees_with_exmex() {
    for text in [
        "2",
        "x1",
        "sin(u1)",
        "(-0.5) * x1",
        "-0.5 * x1",
        "x1 * u1",
        "y1 - x2",
        "x1 * (-0.5)",
        "3 - x1",
        "x1 - 3",
        "3 / x2",
        "x2 / 3",
        "2 ^ x1",
        "x1 ^ 2",
        "(x1 + x2) - y1",
        "y1 - (x1 + x2)",
        "(x1 * x2) / (y1 + u1)",
        "(2 * 3) + (4 ^ 0.5)",
        "(-(sin(1)))",
        "(k / 10) * (x1 - (-(u2)))",
        "((((x1 + 1) * 2) - 3) / 4) ^ 2",
        "x1 ^ (x2 ^ (y1 ^ 0.5))",
    ] {
        let ours = Expr::compile("f", text, 2).unwrap().eval(&Sig);
        let theirs = exmex_value(text);
        assert!(agree(ours, theirs), "{text}: ours {ours}, exmex {theirs}");
    }
}

/// Constant subexpressions fold to one constant at compile time, with the
/// value the evaluator would have computed.
#[test]
fn constant_subexpressions_fold() {
    let e = Expr::compile("f", "2*pi/4 + sqrt(16) - -1", 1).unwrap();
    assert_eq!(
        e.constant(),
        Some(2.0 * std::f64::consts::PI / 4.0 + 16f64.sqrt() - -1.0)
    );
    assert_eq!(Expr::compile("f", "x1 + 1", 1).unwrap().constant(), None);
}
