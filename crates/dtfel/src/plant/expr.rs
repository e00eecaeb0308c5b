//! Expressions for the plant's known part and basis functions (SPEC §6).
//!
//! Names: `x1..xn` (state, `x_i = y(k+i-1)`), `y1, y2, ..` (`y(k-1), y(k-2), ..`),
//! `u1, u2, ..` (`u(k-1), ..`), `k`; operators `+ - * / ^`; functions `sin cos
//! tan exp log sqrt abs tanh`; the constant `pi`. A small lexer and syntax check
//! of our own gives every error its position; evaluation is exmex's (compiled
//! once to a flat expression, evaluated on the stack without allocation).
//!
//! Precedence is the usual mathematical one, fixed here rather than left to
//! exmex: `^` binds tightest and is right-associative (`2^3^2 = 2^9`), unary
//! minus binds looser than `^` (`-x1^2 = -(x1^2)`, `2^-1 = 0.5`), then `* /`,
//! then `+ -`, both left-associative. The checked tokens are re-emitted fully
//! parenthesised, so exmex's own (different) conventions for `-a^b` and
//! `a^b^c` never apply. Nesting is limited to [`MAX_DEPTH`] levels.

use crate::error::{Error, Result};
use exmex::prelude::*;

/// The functions an expression may call.
pub const FUNCTIONS: [&str; 8] = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh"];

/// Most distinct variables one expression may use.
pub const MAX_VARS: usize = 32;

/// Most lag an expression may use (`y64`, `u64`).
pub const MAX_LAG: usize = 64;

/// Deepest nesting (parentheses, unary signs, powers) an expression may use.
pub const MAX_DEPTH: usize = 200;

/// A variable an expression reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// `x_i = y(k+i-1)`, `1 <= i <= n`.
    X(usize),
    /// `y_j = y(k-j)`, `j >= 1`.
    Y(usize),
    /// `u_j = u(k-j)`, `j >= 1`.
    U(usize),
    /// The time step `k`.
    K,
}

/// Values of the named signals at one time step, for [`Expr::eval`].
pub trait Signals {
    /// `x_i(k) = y(k+i-1)`, `i` from 1.
    fn x(&self, i: usize) -> f64;
    /// `y(k-j)`, `j` from 1.
    fn y_past(&self, j: usize) -> f64;
    /// `u(k-j)`, `j` from 1.
    fn u_past(&self, j: usize) -> f64;
    /// `k`.
    fn k(&self) -> f64;
}

/// A compiled expression.
#[derive(Debug, Clone)]
pub struct Expr {
    text: String,
    flat: FlatEx<f64>,
    vars: Vec<Var>,
}

impl Expr {
    /// Compiles `text` for a plant of relative degree `order`; errors name
    /// `field` and give the 1-based character position.
    pub fn compile(field: &str, text: &str, order: usize) -> Result<Self> {
        let tokens = lex(field, text)?;
        check_syntax(field, &tokens, order)?;
        let canon = Canon {
            field,
            toks: &tokens,
            i: 0,
            depth: 0,
        }
        .emit()?;
        let flat = FlatEx::<f64>::parse(&canon)
            .map_err(|e| Error::invalid(field, format!("cannot parse '{text}': {}", e.msg())))?;
        let mut vars = Vec::new();
        for name in flat.var_names() {
            vars.push(
                classify(name, order)
                    .ok_or_else(|| Error::invalid(field, format!("unknown name '{name}'")))?,
            );
        }
        if vars.len() > MAX_VARS {
            return Err(Error::invalid(
                field,
                format!("uses {} variables (at most {MAX_VARS})", vars.len()),
            ));
        }
        Ok(Self {
            text: text.to_string(),
            flat,
            vars,
        })
    }

    /// Compiles an expression in `k` alone (references, disturbances): the
    /// state and history names are refused.
    pub fn compile_in_k(field: &str, text: &str) -> Result<Self> {
        Self::compile(field, text, 0)
    }

    /// Evaluates an expression in `k` alone.
    pub fn eval_at(&self, k: f64) -> f64 {
        struct OnlyK(f64);
        impl Signals for OnlyK {
            fn x(&self, _: usize) -> f64 {
                0.0
            }
            fn y_past(&self, _: usize) -> f64 {
                0.0
            }
            fn u_past(&self, _: usize) -> f64 {
                0.0
            }
            fn k(&self) -> f64 {
                self.0
            }
        }
        self.eval(&OnlyK(k))
    }

    /// The source text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The variables this expression reads.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// The largest `y` lag used (0 if none).
    pub fn max_y_lag(&self) -> usize {
        self.vars
            .iter()
            .map(|v| if let Var::Y(j) = v { *j } else { 0 })
            .max()
            .unwrap_or(0)
    }

    /// The largest `u` lag used (0 if none).
    pub fn max_u_lag(&self) -> usize {
        self.vars
            .iter()
            .map(|v| if let Var::U(j) = v { *j } else { 0 })
            .max()
            .unwrap_or(0)
    }

    /// Evaluates on the given signals, without allocating. A non-finite result
    /// (e.g. `log` of a negative number) is returned as is: the simulator
    /// reports it as divergence.
    pub fn eval(&self, s: &impl Signals) -> f64 {
        let mut vals = [0.0_f64; MAX_VARS];
        for (slot, v) in vals.iter_mut().zip(&self.vars) {
            *slot = match *v {
                Var::X(i) => s.x(i),
                Var::Y(j) => s.y_past(j),
                Var::U(j) => s.u_past(j),
                Var::K => s.k(),
            };
        }
        self.flat.eval(&vals[..self.vars.len()]).unwrap_or(f64::NAN)
    }
}

fn classify(name: &str, order: usize) -> Option<Var> {
    if name == "k" {
        return Some(Var::K);
    }
    let (head, tail) = name.split_at(1.min(name.len()));
    if tail.is_empty() || !tail.chars().all(|c| c.is_ascii_digit()) || tail.starts_with('0') {
        return None;
    }
    let i: usize = tail.parse().ok()?;
    if order == 0 {
        // Expressions in k alone.
        return None;
    }
    match head {
        "x" if (1..=order).contains(&i) => Some(Var::X(i)),
        "y" if (1..=MAX_LAG).contains(&i) => Some(Var::Y(i)),
        "u" if (1..=MAX_LAG).contains(&i) => Some(Var::U(i)),
        _ => None,
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Op(char),
    Open(char),
    Close(char),
}

#[derive(Debug, Clone)]
struct Token {
    kind: Tok,
    /// 1-based character position.
    pos: usize,
}

fn lex(field: &str, text: &str) -> Result<Vec<Token>> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let pos = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let s: String = chars[start..i].iter().collect();
            let v: f64 = s.parse().map_err(|_| {
                Error::invalid(field, format!("bad number '{s}' at position {pos}"))
            })?;
            if !v.is_finite() {
                return Err(Error::invalid(
                    field,
                    format!("number '{s}' at position {pos} is not finite"),
                ));
            }
            out.push(Token {
                kind: Tok::Num(v),
                pos,
            });
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push(Token {
                kind: Tok::Ident(chars[start..i].iter().collect()),
                pos,
            });
        } else if "+-*/^".contains(c) {
            out.push(Token {
                kind: Tok::Op(c),
                pos,
            });
            i += 1;
        } else if c == '(' {
            out.push(Token {
                kind: Tok::Open(c),
                pos,
            });
            i += 1;
        } else if c == ')' {
            out.push(Token {
                kind: Tok::Close(c),
                pos,
            });
            i += 1;
        } else {
            return Err(Error::invalid(
                field,
                format!("unexpected character '{c}' at position {pos}"),
            ));
        }
    }
    Ok(out)
}

/// Re-emits checked tokens fully parenthesised (see the module docs for the
/// precedence), by recursive descent with a depth limit.
struct Canon<'a> {
    field: &'a str,
    toks: &'a [Token],
    i: usize,
    depth: usize,
}

impl Canon<'_> {
    fn emit(mut self) -> Result<String> {
        let s = self.sum()?;
        match self.toks.get(self.i) {
            None => Ok(s),
            Some(t) => Err(self.unexpected(t)),
        }
    }

    fn peek_op(&self) -> Option<char> {
        match self.toks.get(self.i) {
            Some(Token {
                kind: Tok::Op(c), ..
            }) => Some(*c),
            _ => None,
        }
    }

    fn enter(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            let pos = self.toks.get(self.i).map_or(0, |t| t.pos);
            return Err(Error::invalid(
                self.field,
                format!("nested too deeply at position {pos} (at most {MAX_DEPTH} levels)"),
            ));
        }
        Ok(())
    }

    fn sum(&mut self) -> Result<String> {
        let mut s = self.product()?;
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.i += 1;
            let r = self.product()?;
            s = format!("({s} {op} {r})");
        }
        Ok(s)
    }

    fn product(&mut self) -> Result<String> {
        let mut s = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek_op() {
            self.i += 1;
            let r = self.unary()?;
            s = format!("({s} {op} {r})");
        }
        Ok(s)
    }

    fn unary(&mut self) -> Result<String> {
        self.enter()?;
        let out = match self.peek_op() {
            Some('-') => {
                self.i += 1;
                format!("(-{})", self.unary()?)
            }
            Some('+') => {
                self.i += 1;
                self.unary()?
            }
            _ => self.power()?,
        };
        self.depth -= 1;
        Ok(out)
    }

    fn power(&mut self) -> Result<String> {
        let base = self.atom()?;
        if self.peek_op() == Some('^') {
            self.i += 1;
            let exp = self.unary()?;
            return Ok(format!("({base}^{exp})"));
        }
        Ok(base)
    }

    /// Unreachable after `check_syntax`; an error rather than a panic all the same.
    fn unexpected(&self, t: &Token) -> Error {
        Error::invalid(
            self.field,
            format!("unexpected {} at position {}", describe(t), t.pos),
        )
    }

    fn atom(&mut self) -> Result<String> {
        let Some(t) = self.toks.get(self.i) else {
            let pos = self.toks.last().map_or(0, |t| t.pos);
            return Err(Error::invalid(
                self.field,
                format!("expression ends early at position {pos}"),
            ));
        };
        self.i += 1;
        Ok(match &t.kind {
            Tok::Num(v) => format!("{v}"),
            Tok::Ident(s) if s == "pi" => "PI".to_string(),
            Tok::Ident(s) if FUNCTIONS.contains(&s.as_str()) => {
                // check_syntax guarantees '(' follows.
                self.i += 1;
                self.enter()?;
                let arg = self.sum()?;
                self.depth -= 1;
                self.i += 1; // ')'
                format!("{s}({arg})")
            }
            Tok::Ident(s) => s.clone(),
            Tok::Open(_) => {
                self.enter()?;
                let inner = self.sum()?;
                self.depth -= 1;
                self.i += 1; // ')'
                format!("({inner})")
            }
            Tok::Op(_) | Tok::Close(_) => return Err(self.unexpected(t)),
        })
    }
}

fn describe(t: &Token) -> String {
    match &t.kind {
        Tok::Num(v) => format!("number {v}"),
        Tok::Ident(s) => format!("'{s}'"),
        Tok::Op(c) | Tok::Open(c) | Tok::Close(c) => format!("'{c}'"),
    }
}

fn allowed_names(order: usize) -> String {
    if order == 0 {
        return format!("k, pi, and the functions {}", FUNCTIONS.join(" "));
    }
    let xs = if order == 1 {
        "x1".to_string()
    } else {
        format!("x1..x{order}")
    };
    format!(
        "{xs}, y1, y2, .., u1, u2, .., k, pi, and the functions {}",
        FUNCTIONS.join(" ")
    )
}

fn check_syntax(field: &str, toks: &[Token], order: usize) -> Result<()> {
    if toks.is_empty() {
        return Err(Error::invalid(field, "empty expression"));
    }
    let err = |msg: String| Err(Error::invalid(field, msg));
    let mut expect_operand = true;
    let mut opens: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < toks.len() {
        let t = &toks[i];
        if expect_operand {
            match &t.kind {
                Tok::Num(_) => expect_operand = false,
                Tok::Ident(name) => {
                    if FUNCTIONS.contains(&name.as_str()) {
                        match toks.get(i + 1) {
                            Some(Token {
                                kind: Tok::Open(_), ..
                            }) => {}
                            _ => {
                                return err(format!(
                                    "function '{name}' at position {} needs an argument in parentheses",
                                    t.pos
                                ));
                            }
                        }
                    } else if name == "pi" || classify(name, order).is_some() {
                        expect_operand = false;
                    } else {
                        let hint = match name.chars().next() {
                            Some('x') => {
                                format!(" (the plant has order {order}: {})", allowed_names(order))
                            }
                            _ => format!(" (allowed: {})", allowed_names(order)),
                        };
                        return err(format!("unknown name '{name}' at position {}{hint}", t.pos));
                    }
                }
                Tok::Op('-') | Tok::Op('+') => {}
                Tok::Open(_) => {
                    if let Some(Token {
                        kind: Tok::Close(_),
                        pos,
                    }) = toks.get(i + 1)
                    {
                        return err(format!("empty parentheses at position {pos}"));
                    }
                    opens.push(t.pos);
                }
                _ => {
                    return err(format!(
                        "expected a value at position {}, found {}",
                        t.pos,
                        describe(t)
                    ));
                }
            }
        } else {
            match &t.kind {
                Tok::Op(_) => expect_operand = true,
                Tok::Close(_) => {
                    if opens.pop().is_none() {
                        return err(format!("unmatched ')' at position {}", t.pos));
                    }
                }
                _ => {
                    return err(format!(
                        "expected an operator or ')' at position {}, found {}",
                        t.pos,
                        describe(t)
                    ));
                }
            }
        }
        i += 1;
    }
    if expect_operand {
        let last = toks.last().expect("nonempty");
        return err(format!(
            "expression ends after {} at position {}",
            describe(last),
            last.pos
        ));
    }
    if let Some(p) = opens.pop() {
        return err(format!("unclosed '(' at position {p}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
