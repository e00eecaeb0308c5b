//! Expressions for the plant's known part and basis functions (docs/scenario-format.md).
//!
//! Names: `x1..xn` (state, `x_i = y(k+i-1)`), `y1, y2, ..` (`y(k-1), y(k-2), ..`),
//! `u1, u2, ..` (`u(k-1), ..`), `k`; operators `+ - * / ^`; functions `sin cos
//! tan exp log sqrt abs tanh`; the constant `pi`.
//!
//! A small lexer and syntax check of our own give every error its position; a
//! recursive-descent compiler then turns the checked tokens into a postfix
//! program ([`Expr::eval`] runs it on a fixed-size stack, without allocation).
//! Constant subexpressions are folded at compile time (with the same `f64`
//! operations the evaluator would do, so the value is unchanged), and an
//! operator whose operand is a constant or a variable is fused with it, so
//! `-0.5*x1` is two instructions. This replaces exmex's evaluator, which cost
//! 25–38 ns for `-0.5*x1` (18x the Rust formula) and made the issue-5 target
//! of 2·10^7 simulated steps per second unreachable; exmex stays a
//! dev-dependency as an independent cross-check in the tests.
//!
//! The functions (and `^`) are the `libm` crate's, a pure-Rust port of musl's
//! libm, not the platform's: a scenario gives the same bits on every
//! platform, and `sin` skips the rounding-mode save and restore that glibc's
//! does (7 ns against 13 ns a call on this project's benchmark machine).
//!
//! Precedence is the usual mathematical one: `^` binds tightest and is
//! right-associative (`2^3^2 = 2^9`), unary minus binds looser than `^`
//! (`-x1^2 = -(x1^2)`, `2^-1 = 0.5`), then `* /`, then `+ -`, both
//! left-associative. Nesting is limited to [`MAX_DEPTH`] levels, so the
//! compiler's recursion and the evaluator's stack are bounded.

use crate::error::{Error, Result};

/// The functions an expression may call.
pub const FUNCTIONS: [&str; 8] = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh"];

/// Most distinct variables one expression may use.
pub const MAX_VARS: usize = 32;

/// Most lag an expression may use (`y64`, `u64`).
pub const MAX_LAG: usize = 64;

/// Deepest nesting (parentheses, unary signs, powers) an expression may use.
pub const MAX_DEPTH: usize = 200;

/// The evaluation stack's size for the deepest expressions (a program needing
/// more is refused at compile time; with [`MAX_DEPTH`] it cannot happen).
const BIG_STACK: usize = 512;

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
    /// A named value (a state, input, parameter, `let` binding, `t`, or a
    /// time-indexed channel signal such as `y1[k-1]`): slot `i` of the
    /// evaluator's table, see [`Signals::slot`] and [`Names`].
    Slot(u16),
}

/// How an expression's names are resolved when it is compiled.
pub trait Names {
    /// The variable `name` stands for (a time-indexed name arrives normalised
    /// as `y1[k]`, `r2[k+2]`, `u1[k-1]`), or None if it is not allowed here.
    fn resolve(&self, name: &str) -> Option<Var>;
    /// The allowed names, for error messages.
    fn allowed(&self) -> String;
    /// What an error message adds after an unknown `name`.
    fn hint(&self, _name: &str) -> String {
        format!(" (allowed: {})", self.allowed())
    }
}

/// The names of a normal-form expression (docs/scenario-format.md) for a plant of relative
/// degree `order` (`x1..xn`, `y1, y2, ..`, `u1, u2, ..`, `k`, and the
/// time-indexed `y1[k+j]`, `y1[k-j]`, `u1[k-j]` of a one-channel plant);
/// order 0 means expressions in `k` alone.
#[derive(Debug, Clone, Copy)]
pub struct OrderNames(pub usize);

impl Names for OrderNames {
    fn resolve(&self, name: &str) -> Option<Var> {
        classify(name, self.0)
    }
    fn allowed(&self) -> String {
        allowed_names(self.0)
    }
    fn hint(&self, name: &str) -> String {
        match name.chars().next() {
            Some('x') => format!(
                " (the plant has order {}: {})",
                self.0,
                allowed_names(self.0)
            ),
            _ => format!(" (allowed: {})", allowed_names(self.0)),
        }
    }
}

/// Names resolved by a closure, with a description of what is allowed.
pub struct FnNames<F: Fn(&str) -> Option<Var>> {
    /// The resolver.
    pub resolve: F,
    /// What the error message lists as allowed.
    pub allowed: String,
}

impl<F: Fn(&str) -> Option<Var>> Names for FnNames<F> {
    fn resolve(&self, name: &str) -> Option<Var> {
        (self.resolve)(name)
    }
    fn allowed(&self) -> String {
        self.allowed.clone()
    }
}

/// [`Signals`] over a slot table alone (for plants and controllers whose
/// expressions use only named slots and `k`).
#[derive(Debug, Clone, Copy)]
pub struct SlotSignals<'a> {
    /// The slot values.
    pub slots: &'a [f64],
    /// `k`.
    pub k: f64,
}

impl Signals for SlotSignals<'_> {
    #[inline(always)]
    fn x(&self, _: usize) -> f64 {
        f64::NAN
    }
    #[inline(always)]
    fn y_past(&self, _: usize) -> f64 {
        f64::NAN
    }
    #[inline(always)]
    fn u_past(&self, _: usize) -> f64 {
        f64::NAN
    }
    #[inline(always)]
    fn k(&self) -> f64 {
        self.k
    }
    #[inline(always)]
    fn slot(&self, i: usize) -> f64 {
        self.slots[i]
    }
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
    /// Slot `i` of a named-value table ([`Var::Slot`]); signals without
    /// one read NaN (which the simulator reports as divergence), but an
    /// expression compiled for them never names a slot.
    #[inline(always)]
    fn slot(&self, _i: usize) -> f64 {
        f64::NAN
    }
}

#[inline(always)]
fn load(v: Var, s: &impl Signals) -> f64 {
    match v {
        Var::X(i) => s.x(i),
        Var::Y(j) => s.y_past(j),
        Var::U(j) => s.u_past(j),
        Var::K => s.k(),
        Var::Slot(i) => s.slot(i as usize),
    }
}

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl Bin {
    #[inline(always)]
    pub(super) fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Pow => libm::pow(a, b),
        }
    }

    fn from_char(c: char) -> Self {
        match c {
            '+' => Bin::Add,
            '-' => Bin::Sub,
            '*' => Bin::Mul,
            '/' => Bin::Div,
            _ => Bin::Pow,
        }
    }
}

/// `sin(x)` as expressions compute it (the `libm` crate's).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    Func::Sin.apply(x)
}

/// A function of [`FUNCTIONS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
    Sqrt,
    Abs,
    Tanh,
}

impl Func {
    fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "log" => Func::Log,
            "sqrt" => Func::Sqrt,
            "abs" => Func::Abs,
            "tanh" => Func::Tanh,
            _ => return None,
        })
    }

    #[inline(always)]
    pub(super) fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => libm::sin(x),
            Func::Cos => libm::cos(x),
            Func::Tan => libm::tan(x),
            Func::Exp => libm::exp(x),
            Func::Log => libm::log(x),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Tanh => libm::tanh(x),
        }
    }
}

/// One instruction of the postfix program; `top` is the top of the stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Op {
    /// Push a constant.
    Const(f64),
    /// Push a variable.
    Load(Var),
    /// `top = -top`.
    Neg,
    /// `top = f(top)`.
    Call(Func),
    /// Pop `a`: `top = a op top`.
    Bin(Bin),
    /// `top = top op c`.
    BinK(Bin, f64),
    /// `top = c op top`.
    KBin(Bin, f64),
    /// `top = top op v`.
    BinV(Bin, Var),
    /// `top = v op top`.
    VBin(Bin, Var),
}

/// The shape of a program, decided at compile time, so that the commonest
/// expressions skip the interpreter loop.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// `c`.
    Const(f64),
    /// `v`.
    Load(Var),
    /// `sin(v)`, e.g. `sin(u1)` (one dispatch fewer than [`Shape::CallLoad`]).
    SinLoad(Var),
    /// `c * v`, e.g. `-0.5*x1` (one dispatch fewer than [`Shape::KBinLoad`]).
    MulKLoad(f64, Var),
    /// `f(v)`, e.g. `cos(u1)`.
    CallLoad(Func, Var),
    /// `v op c`, e.g. `x1 / 2`.
    LoadBinK(Bin, Var, f64),
    /// `c op v`, e.g. `-0.5*x1`.
    KBinLoad(Bin, f64, Var),
    /// `a op b` of two variables, e.g. `x1*u1`.
    LoadBinLoad(Bin, Var, Var),
    /// Anything else: the stack machine, with this many levels.
    Program(usize),
}

impl Shape {
    fn of(ops: &[Op], stack: usize) -> Self {
        match *ops {
            [Op::Const(c)] => Shape::Const(c),
            [Op::Load(v)] => Shape::Load(v),
            [Op::Load(v), Op::Call(Func::Sin)] => Shape::SinLoad(v),
            [Op::Load(v), Op::KBin(Bin::Mul, c)] | [Op::Const(c), Op::BinV(Bin::Mul, v)] => {
                Shape::MulKLoad(c, v)
            }
            [Op::Load(v), Op::Call(f)] => Shape::CallLoad(f, v),
            [Op::Load(v), Op::BinK(b, c)] => Shape::LoadBinK(b, v, c),
            [Op::Load(v), Op::KBin(b, c)] | [Op::Const(c), Op::BinV(b, v)] => {
                Shape::KBinLoad(b, c, v)
            }
            [Op::Load(a), Op::BinV(b, v)] => Shape::LoadBinLoad(b, a, v),
            _ => Shape::Program(stack),
        }
    }
}

/// A compiled expression.
#[derive(Debug, Clone)]
pub struct Expr {
    text: String,
    shape: Shape,
    ops: Vec<Op>,
    vars: Vec<Var>,
}

impl Expr {
    /// Compiles `text` for a plant of relative degree `order`; errors name
    /// `field` and give the 1-based character position.
    pub fn compile(field: &str, text: &str, order: usize) -> Result<Self> {
        Self::compile_with(field, text, &OrderNames(order))
    }

    /// Compiles `text` with the names `names` resolves; errors name `field`
    /// and give the 1-based character position.
    pub fn compile_with(field: &str, text: &str, names: &dyn Names) -> Result<Self> {
        let tokens = lex(field, text)?;
        check_syntax(field, &tokens, names)?;
        let mut c = Compiler {
            field,
            names,
            toks: &tokens,
            i: 0,
            depth: 0,
            ops: Vec::new(),
        };
        c.sum()?;
        if let Some(t) = c.toks.get(c.i) {
            return Err(c.unexpected(t));
        }
        let ops = c.ops;
        let mut vars: Vec<Var> = Vec::new();
        for op in &ops {
            if let Op::Load(v) | Op::BinV(_, v) | Op::VBin(_, v) = *op {
                if !vars.contains(&v) {
                    vars.push(v);
                }
            }
        }
        if vars.len() > MAX_VARS {
            return Err(Error::invalid(
                field,
                format!("uses {} variables (at most {MAX_VARS})", vars.len()),
            ));
        }
        let stack = stack_depth(&ops);
        if stack > BIG_STACK || ops.is_empty() {
            return Err(Error::invalid(
                field,
                format!(
                    "is too deeply nested to evaluate ({stack} stack levels, at most {BIG_STACK})"
                ),
            ));
        }
        Ok(Self {
            text: text.to_string(),
            shape: Shape::of(&ops, stack),
            ops,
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

    /// The postfix program (for [`super::tape`]).
    pub(super) fn ops(&self) -> &[Op] {
        &self.ops
    }

    /// The source text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The variables this expression reads, in order of first use.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// Whether the expression is a constant (after folding), and its value.
    pub fn constant(&self) -> Option<f64> {
        match self.shape {
            Shape::Const(c) => Some(c),
            _ => None,
        }
    }

    /// `Some((c, v))` if the expression is `c * v` (e.g. `-0.5*x1`): a loop
    /// specialised to this shape computes `c * v` itself, the same operation
    /// [`eval`](Self::eval) does for it.
    pub fn scaled_var(&self) -> Option<(f64, Var)> {
        match self.shape {
            Shape::MulKLoad(c, v) => Some((c, v)),
            _ => None,
        }
    }

    /// `Some(v)` if the expression is `sin(v)` (e.g. `sin(u1)`); its value is
    /// [`sin`]`(v)`, as [`eval`](Self::eval) computes it.
    pub fn sin_of_var(&self) -> Option<Var> {
        match self.shape {
            Shape::SinLoad(v) => Some(v),
            _ => None,
        }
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
    #[inline(always)]
    pub fn eval(&self, s: &impl Signals) -> f64 {
        match self.shape {
            // The commonest shapes, without the interpreter loop.
            Shape::Const(c) => c,
            Shape::Load(v) => load(v, s),
            Shape::SinLoad(v) => Func::Sin.apply(load(v, s)),
            Shape::MulKLoad(c, v) => Bin::Mul.apply(c, load(v, s)),
            Shape::CallLoad(f, v) => f.apply(load(v, s)),
            Shape::LoadBinK(b, v, c) => b.apply(load(v, s), c),
            Shape::KBinLoad(b, c, v) => b.apply(c, load(v, s)),
            Shape::LoadBinLoad(b, a, v) => b.apply(load(a, s), load(v, s)),
            Shape::Program(stack) => program(&self.ops, stack, s),
        }
    }
}

/// The stack levels a program needs (the top of the stack included).
fn stack_depth(ops: &[Op]) -> usize {
    let (mut d, mut max) = (0usize, 0usize);
    for op in ops {
        match op {
            Op::Const(_) | Op::Load(_) => d += 1,
            Op::Bin(_) => d = d.saturating_sub(1),
            _ => {}
        }
        max = max.max(d);
    }
    max
}

#[inline(never)]
fn program(ops: &[Op], stack: usize, s: &impl Signals) -> f64 {
    if stack <= 8 {
        run::<8>(ops, s)
    } else if stack <= 32 {
        run::<32>(ops, s)
    } else {
        run::<BIG_STACK>(ops, s)
    }
}

/// Runs a program needing at most `S` stack levels (checked at compile time).
#[inline]
fn run<const S: usize>(ops: &[Op], s: &impl Signals) -> f64 {
    let mut st = [0.0_f64; S];
    let mut sp = 0usize;
    let mut top = 0.0_f64;
    for op in ops {
        match *op {
            Op::Const(c) => {
                st[sp] = top;
                sp += 1;
                top = c;
            }
            Op::Load(v) => {
                st[sp] = top;
                sp += 1;
                top = load(v, s);
            }
            Op::Neg => top = -top,
            Op::Call(f) => top = f.apply(top),
            Op::Bin(b) => {
                sp -= 1;
                top = b.apply(st[sp], top);
            }
            Op::BinK(b, c) => top = b.apply(top, c),
            Op::KBin(b, c) => top = b.apply(c, top),
            Op::BinV(b, v) => top = b.apply(top, load(v, s)),
            Op::VBin(b, v) => top = b.apply(load(v, s), top),
        }
    }
    top
}

fn classify(name: &str, order: usize) -> Option<Var> {
    if name == "k" {
        return Some(Var::K);
    }
    if let Some((base, j)) = split_index(name) {
        // One channel: `y1[k+j]` is the state x_{j+1} (0 <= j <= n-1),
        // `y1[k-j]` and `u1[k-j]` the history (j >= 1).
        if order == 0 {
            return None;
        }
        return match (base, j) {
            ("y1", j) if j >= 0 && (j as usize) < order => Some(Var::X(j as usize + 1)),
            ("y1", j) if j < 0 && (-j as usize) <= MAX_LAG => Some(Var::Y(-j as usize)),
            ("u1", j) if j < 0 && (-j as usize) <= MAX_LAG => Some(Var::U(-j as usize)),
            _ => None,
        };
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

/// Splits a normalised time-indexed name `y1[k-2]` into `("y1", -2)`.
pub fn split_index(name: &str) -> Option<(&str, i64)> {
    let open = name.find('[')?;
    let base = &name[..open];
    let idx = name[open + 1..].strip_suffix(']')?;
    let rest = idx.strip_prefix('k')?;
    let j = if rest.is_empty() {
        0
    } else if let Some(d) = rest.strip_prefix('+') {
        d.parse::<i64>().ok()?
    } else {
        -rest.strip_prefix('-')?.parse::<i64>().ok()?
    };
    Some((base, j))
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

/// `k`, `k+j`, `k-j` (no spaces) in the canonical form (`k+0` is `k`).
fn normalise_index(s: &str) -> Option<String> {
    let rest = s.strip_prefix('k')?;
    if rest.is_empty() {
        return Some("k".into());
    }
    let sign = rest.chars().next()?;
    let digits = &rest[1..];
    if !(sign == '+' || sign == '-')
        || digits.is_empty()
        || !digits.chars().all(|c| c.is_ascii_digit())
        || digits.len() > 6
    {
        return None;
    }
    let j: u64 = digits.parse().ok()?;
    Some(if j == 0 {
        "k".into()
    } else {
        format!("k{sign}{j}")
    })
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
            let mut name: String = chars[start..i].iter().collect();
            // A time index `[k]`, `[k+j]`, `[k-j]` (spaces allowed) belongs to the name.
            let mut j = i;
            while j < chars.len() && chars[j].is_whitespace() {
                j += 1;
            }
            if j < chars.len() && chars[j] == '[' {
                let open = j + 1;
                let Some(len) = chars[j..].iter().position(|&c| c == ']') else {
                    return Err(Error::invalid(
                        field,
                        format!("unclosed '[' at position {open}"),
                    ));
                };
                let inner: String = chars[j + 1..j + len]
                    .iter()
                    .filter(|c| !c.is_whitespace())
                    .collect();
                let norm = normalise_index(&inner).ok_or_else(|| {
                    Error::invalid(
                        field,
                        format!(
                            "bad time index '[{inner}]' at position {open} (k, k+j or k-j with j an integer)"
                        ),
                    )
                })?;
                name = format!("{name}[{norm}]");
                i = j + len + 1;
            }
            out.push(Token {
                kind: Tok::Ident(name),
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

/// Compiles checked tokens to a postfix program by recursive descent (the
/// precedence of the module docs), with a depth limit, folding constants and
/// fusing simple operands as it goes.
struct Compiler<'a> {
    field: &'a str,
    names: &'a dyn Names,
    toks: &'a [Token],
    i: usize,
    depth: usize,
    ops: Vec<Op>,
}

impl Compiler<'_> {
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

    /// Emits `left op right`, the left operand's program starting at
    /// `left`, the right one's at `right`.
    fn binary(&mut self, op: Bin, left: usize, right: usize) {
        let l = &self.ops[left..right];
        let r = &self.ops[right..];
        let fused = match (l, r) {
            ([Op::Const(a)], [Op::Const(b)]) => Some(Op::Const(op.apply(*a, *b))),
            (_, [Op::Const(b)]) => Some(Op::BinK(op, *b)),
            (_, [Op::Load(v)]) => Some(Op::BinV(op, *v)),
            _ => None,
        };
        if let Some(f) = fused {
            self.ops.truncate(right);
            if let Op::Const(_) = f {
                self.ops.truncate(left);
            }
            self.ops.push(f);
            return;
        }
        // The left operand a single constant or variable: apply it after
        // the right operand's program.
        let lead = match l {
            [Op::Const(a)] => Some(Op::KBin(op, *a)),
            [Op::Load(v)] => Some(Op::VBin(op, *v)),
            _ => None,
        };
        match lead {
            Some(f) => {
                self.ops.remove(left);
                self.ops.push(f);
            }
            None => self.ops.push(Op::Bin(op)),
        }
    }

    fn sum(&mut self) -> Result<()> {
        let start = self.ops.len();
        self.product()?;
        while let Some(op @ ('+' | '-')) = self.peek_op() {
            self.i += 1;
            let right = self.ops.len();
            self.product()?;
            self.binary(Bin::from_char(op), start, right);
        }
        Ok(())
    }

    fn product(&mut self) -> Result<()> {
        let start = self.ops.len();
        self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek_op() {
            self.i += 1;
            let right = self.ops.len();
            self.unary()?;
            self.binary(Bin::from_char(op), start, right);
        }
        Ok(())
    }

    /// A sign is one level of nesting (a plain operand is none: a pair of
    /// parentheses counts once, in [`atom`](Self::atom)).
    fn unary(&mut self) -> Result<()> {
        match self.peek_op() {
            Some('-') => {
                self.i += 1;
                self.enter()?;
                let start = self.ops.len();
                self.unary()?;
                self.depth -= 1;
                if let [Op::Const(a)] = self.ops[start..] {
                    self.ops[start] = Op::Const(-a);
                } else {
                    self.ops.push(Op::Neg);
                }
            }
            Some('+') => {
                self.i += 1;
                self.enter()?;
                self.unary()?;
                self.depth -= 1;
            }
            _ => self.power()?,
        }
        Ok(())
    }

    /// An exponent is one level of nesting (`a^b^c` nests to the right).
    fn power(&mut self) -> Result<()> {
        let start = self.ops.len();
        self.atom()?;
        if self.peek_op() == Some('^') {
            self.i += 1;
            self.enter()?;
            let right = self.ops.len();
            self.unary()?;
            self.depth -= 1;
            self.binary(Bin::Pow, start, right);
        }
        Ok(())
    }

    /// Unreachable after `check_syntax`; an error rather than a panic all the same.
    fn unexpected(&self, t: &Token) -> Error {
        Error::invalid(
            self.field,
            format!("unexpected {} at position {}", describe(t), t.pos),
        )
    }

    fn close(&mut self) -> Result<()> {
        match self.toks.get(self.i) {
            Some(Token {
                kind: Tok::Close(_),
                ..
            }) => {
                self.i += 1;
                Ok(())
            }
            Some(t) => Err(self.unexpected(t)),
            None => Err(self.ends_early()),
        }
    }

    fn ends_early(&self) -> Error {
        let pos = self.toks.last().map_or(0, |t| t.pos);
        Error::invalid(
            self.field,
            format!("expression ends early at position {pos}"),
        )
    }

    fn atom(&mut self) -> Result<()> {
        let Some(t) = self.toks.get(self.i) else {
            return Err(self.ends_early());
        };
        self.i += 1;
        match &t.kind {
            Tok::Num(v) => self.ops.push(Op::Const(*v)),
            Tok::Ident(s) if s == "pi" => self.ops.push(Op::Const(std::f64::consts::PI)),
            Tok::Ident(s) if let Some(f) = Func::from_name(s) => {
                // check_syntax guarantees '(' follows.
                self.i += 1;
                self.enter()?;
                let start = self.ops.len();
                self.sum()?;
                self.depth -= 1;
                self.close()?;
                if let [Op::Const(a)] = self.ops[start..] {
                    self.ops[start] = Op::Const(f.apply(a));
                } else {
                    self.ops.push(Op::Call(f));
                }
            }
            Tok::Ident(s) => match self.names.resolve(s) {
                Some(v) => self.ops.push(Op::Load(v)),
                None => {
                    return Err(Error::invalid(
                        self.field,
                        format!("unknown name '{s}' at position {}", t.pos),
                    ));
                }
            },
            Tok::Open(_) => {
                self.enter()?;
                self.sum()?;
                self.depth -= 1;
                self.close()?;
            }
            Tok::Op(_) | Tok::Close(_) => return Err(self.unexpected(t)),
        }
        Ok(())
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

fn check_syntax(field: &str, toks: &[Token], names: &dyn Names) -> Result<()> {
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
                    } else if name == "pi" || names.resolve(name).is_some() {
                        expect_operand = false;
                    } else {
                        let hint = names.hint(name);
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
