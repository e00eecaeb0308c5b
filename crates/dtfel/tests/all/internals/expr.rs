//! src/plant/expr.rs

use dtfel::plant::expr::*;

struct S;
impl Signals for S {
    fn x(&self, i: usize) -> f64 {
        i as f64
    }
    fn y_past(&self, j: usize) -> f64 {
        10.0 * j as f64
    }
    fn u_past(&self, j: usize) -> f64 {
        0.5 * j as f64
    }
    fn k(&self) -> f64 {
        7.0
    }
}

fn ev(s: &str, order: usize) -> f64 {
    Expr::compile("f", s, order).unwrap().eval(&S)
}

#[test]
fn evaluates() {
    assert!((ev("-0.5*x1", 1) + 0.5).abs() < 1e-15);
    assert!((ev("0.1*sin(u1)", 1) - 0.1 * 0.5f64.sin()).abs() < 1e-15);
    assert!((ev("x2 - 2*-x1 + y2/10 + k", 2) - (2.0 + 2.0 + 2.0 + 7.0)).abs() < 1e-12);
    assert!((ev("2^3 + 1e-3 + pi", 1) - (8.0 + 1e-3 + std::f64::consts::PI)).abs() < 1e-12);
    assert!(
        (ev(
            "tanh(abs(-x1)) + sqrt(4) + log(exp(1)) + cos(0) + tan(0)",
            1
        ) - (1f64.tanh() + 2.0 + 1.0 + 1.0))
            .abs()
            < 1e-12
    );
    assert!((ev("-(x1 + 1)", 1) + 2.0).abs() < 1e-15);
    assert_eq!(ev("0", 1), 0.0);
}

#[test]
fn precedence_is_mathematical() {
    assert_eq!(ev("-2^2", 1), -4.0);
    assert_eq!(ev("2^3^2", 1), 512.0);
    assert_eq!(ev("2^-1", 1), 0.5);
    assert_eq!(ev("-x1^2", 1), -1.0);
    assert_eq!(ev("2*-3 + +1", 1), -5.0);
    assert_eq!(ev("8/4/2 - 1 - 1", 1), -1.0);
}

#[test]
fn nesting_is_limited() {
    let deep = format!(
        "{}x1{}",
        "(".repeat(MAX_DEPTH + 5),
        ")".repeat(MAX_DEPTH + 5)
    );
    let e = Expr::compile("plant.known", &deep, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nested too deeply at position"), "{e}");
    let ok = format!("{}x1{}", "(".repeat(50), ")".repeat(50));
    assert_eq!(Expr::compile("f", &ok, 1).unwrap().eval(&S), 1.0);
}

/// Issue 12: 100 parentheses were refused as "more than 200 levels" (a
/// pair counted twice: once as a parenthesis, once as a unary operand).
#[test]
fn a_pair_of_parentheses_is_one_level() {
    let at_limit = format!("{}x1{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
    assert_eq!(Expr::compile("f", &at_limit, 1).unwrap().eval(&S), 1.0);
    let over = format!(
        "{}x1{}",
        "(".repeat(MAX_DEPTH + 1),
        ")".repeat(MAX_DEPTH + 1)
    );
    assert!(Expr::compile("f", &over, 1).is_err());
    // Right-nested sums and signs at the limit still evaluate (the
    // stack holds them).
    let sums = format!("{}1{}", "1+(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
    assert_eq!(
        Expr::compile("f", &sums, 1).unwrap().eval(&S),
        (MAX_DEPTH + 1) as f64
    );
    let signs = format!("{}x1", "-".repeat(MAX_DEPTH));
    assert_eq!(Expr::compile("f", &signs, 1).unwrap().eval(&S), 1.0);
    assert!(Expr::compile("f", &format!("{}x1", "-".repeat(MAX_DEPTH + 1)), 1).is_err());
    let powers = format!("{}1", "1^".repeat(MAX_DEPTH));
    assert_eq!(Expr::compile("f", &powers, 1).unwrap().eval(&S), 1.0);
}

#[test]
fn errors_have_positions() {
    let e = |s: &str, order: usize| {
        Expr::compile("plant.known", s, order)
            .unwrap_err()
            .to_string()
    };
    assert!(
        e("x3 + 1", 2).contains("unknown name 'x3' at position 1"),
        "{}",
        e("x3 + 1", 2)
    );
    assert!(e("x1 + ", 1).contains("position 4"));
    assert!(e("x1 * (2 + 3", 1).contains("unclosed '(' at position 6"));
    assert!(e("x1 )", 1).contains("unmatched ')' at position 4"));
    assert!(e("x1 # 2", 1).contains("unexpected character '#' at position 4"));
    assert!(e("sin x1", 1).contains("function 'sin' at position 1"));
    assert!(e("2 x1", 1).contains("position 3"));
    assert!(e("", 1).contains("empty"));
    assert!(e("foo(x1)", 1).contains("unknown name 'foo'"));
    assert!(e("x1 * * 2", 1).contains("position 6"));
    assert!(e("()", 1).contains("empty parentheses"));
    assert!(e("y0", 1).contains("unknown name"));
    assert!(e("x1.5", 1).contains("position 3"), "{}", e("x1.5", 1));
    assert!(e("1..2", 1).contains("bad number '1..2' at position 1"));
}
