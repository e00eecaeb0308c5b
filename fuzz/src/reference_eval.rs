//! An independent evaluator of docs/scenario-format.md expressions (recursive descent, the
//! usual precedence: `^` binds tightest and is right-associative, unary minus
//! binds looser than `^`, so `-2^2 = -4` and `2^-1 = 0.5`), used as the oracle
//! of the `expr` fuzz target.

use dtfel::plant::Signals;

#[derive(Debug, Clone, PartialEq)]
enum T {
    Num(f64),
    Name(String),
    Op(char),
}

fn lex(s: &str) -> Option<Vec<T>> {
    let c: Vec<char> = s.chars().collect();
    let mut i = 0;
    let mut out = Vec::new();
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if ch.is_ascii_digit() || ch == '.' {
            let st = i;
            while i < c.len() && (c[i].is_ascii_digit() || c[i] == '.') {
                i += 1;
            }
            if i < c.len() && (c[i] == 'e' || c[i] == 'E') {
                let mut j = i + 1;
                if j < c.len() && (c[j] == '+' || c[j] == '-') {
                    j += 1;
                }
                if j < c.len() && c[j].is_ascii_digit() {
                    while j < c.len() && c[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let t: String = c[st..i].iter().collect();
            out.push(T::Num(t.parse().ok()?));
        } else if ch.is_ascii_alphabetic() || ch == '_' {
            let st = i;
            while i < c.len() && (c[i].is_ascii_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            out.push(T::Name(c[st..i].iter().collect()));
        } else if "+-*/^()".contains(ch) {
            out.push(T::Op(ch));
            i += 1;
        } else {
            return None;
        }
    }
    Some(out)
}

struct P<'a, S: Signals> {
    t: Vec<T>,
    i: usize,
    order: usize,
    s: &'a S,
    depth: usize,
    too_deep: bool,
}

/// Nesting depth beyond which the oracle gives up (its own stack).
const MAX_DEPTH: usize = 2000;

/// Why the oracle has no value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoValue {
    /// Not an expression of the grammar.
    Rejected,
    /// Nested deeper than the oracle follows.
    TooDeep,
}

impl<S: Signals> P<'_, S> {
    fn peek(&self) -> Option<&T> {
        self.t.get(self.i)
    }
    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(&T::Op(c)) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn expr(&mut self) -> Option<f64> {
        let mut v = self.term()?;
        loop {
            if self.eat('+') {
                v += self.term()?;
            } else if self.eat('-') {
                v -= self.term()?;
            } else {
                break;
            }
        }
        Some(v)
    }
    fn term(&mut self) -> Option<f64> {
        let mut v = self.unary()?;
        loop {
            if self.eat('*') {
                v *= self.unary()?;
            } else if self.eat('/') {
                v /= self.unary()?;
            } else {
                break;
            }
        }
        Some(v)
    }
    fn unary(&mut self) -> Option<f64> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            self.too_deep = true;
            return None;
        }
        let v = self.unary_inner();
        self.depth -= 1;
        v
    }
    fn unary_inner(&mut self) -> Option<f64> {
        if self.eat('-') {
            return Some(-self.unary()?);
        }
        if self.eat('+') {
            return self.unary();
        }
        self.power()
    }
    fn power(&mut self) -> Option<f64> {
        let b = self.atom()?;
        if self.eat('^') {
            let e = self.unary()?;
            return Some(libm::pow(b, e));
        }
        Some(b)
    }
    fn atom(&mut self) -> Option<f64> {
        match self.peek()?.clone() {
            T::Num(v) => {
                self.i += 1;
                Some(v)
            }
            T::Op('(') => {
                self.i += 1;
                let v = self.expr()?;
                self.eat(')').then_some(v)
            }
            T::Name(n) => {
                self.i += 1;
                let f: Option<fn(f64) -> f64> = match n.as_str() {
                    // The same functions as dtfel's (the libm crate), so
                    // that only parsing and evaluation order are compared.
                    "sin" => Some(libm::sin),
                    "cos" => Some(libm::cos),
                    "tan" => Some(libm::tan),
                    "exp" => Some(libm::exp),
                    "log" => Some(libm::log),
                    "sqrt" => Some(f64::sqrt),
                    "abs" => Some(f64::abs),
                    "tanh" => Some(libm::tanh),
                    _ => None,
                };
                if let Some(f) = f {
                    if !self.eat('(') {
                        return None;
                    }
                    let v = self.expr()?;
                    return self.eat(')').then_some(f(v));
                }
                if n == "pi" {
                    return Some(std::f64::consts::PI);
                }
                if n == "k" {
                    return Some(self.s.k());
                }
                let (h, tail) = n.split_at(1);
                if tail.is_empty() || tail.starts_with('0') || self.order == 0 {
                    return None;
                }
                let j: usize = tail.parse().ok()?;
                match h {
                    "x" if j <= self.order => Some(self.s.x(j)),
                    "y" => Some(self.s.y_past(j)),
                    "u" => Some(self.s.u_past(j)),
                    _ => None,
                }
            }
            T::Op(_) => None,
        }
    }
}

/// Evaluates `text` at `order` on `s`.
pub fn eval<S: Signals>(text: &str, order: usize, s: &S) -> Result<f64, NoValue> {
    let t = lex(text).ok_or(NoValue::Rejected)?;
    let mut p = P {
        t,
        i: 0,
        order,
        s,
        depth: 0,
        too_deep: false,
    };
    match p.expr() {
        Some(v) if p.i == p.t.len() => Ok(v),
        _ if p.too_deep => Err(NoValue::TooDeep),
        _ => Err(NoValue::Rejected),
    }
}
