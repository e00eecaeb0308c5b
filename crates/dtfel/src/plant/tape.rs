//! A set of expressions compiled together into one straight-line program over
//! a register file: the right-hand side of a `continuous` plant (its `let`
//! bindings, rates and mass matrix) or the update of a `discrete` one,
//! evaluated at every right-hand-side call without a stack, without a
//! dispatch on the variable kind, and without bounds checks (register
//! indices are `u8` into a `[f64; 256]`, so every index is in range by its
//! type).
//!
//! The program does the same `f64` operations on the same operands as
//! [`Expr::eval`] of each expression, only once each: a binding's value is
//! computed once and read by every later expression, an operation met twice
//! (the symmetric entries of a mass matrix) is computed once, and an
//! operation whose operands are all fixed for the run (constants and
//! parameters, e.g. `2*a3`) is computed when the tape is built, by the same
//! function. Every result is therefore the same, bit for bit, as the
//! expressions evaluated one by one (the operations are pure and
//! deterministic; `tests::tape_equals_expressions_bit_for_bit` checks it on
//! random expression sets).

use super::expr::{Bin, Expr, Func, Op, Var};

/// Registers a tape has: indices are `u8`.
pub const REGISTERS: usize = 256;

/// The register file of a [`Tape`].
pub type Registers = [f64; REGISTERS];

/// One operation: `r[d] = code(r[a], r[b])` (`b` unused by the unary codes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Instr {
    code: Code,
    d: u8,
    a: u8,
    b: u8,
}

/// The operations, one flat list so that an instruction is one dispatch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Code {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Neg,
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
    Sqrt,
    Abs,
    Tanh,
}

impl Code {
    fn of_bin(b: Bin) -> Self {
        match b {
            Bin::Add => Code::Add,
            Bin::Sub => Code::Sub,
            Bin::Mul => Code::Mul,
            Bin::Div => Code::Div,
            Bin::Pow => Code::Pow,
        }
    }

    fn of_func(f: Func) -> Self {
        match f {
            Func::Sin => Code::Sin,
            Func::Cos => Code::Cos,
            Func::Tan => Code::Tan,
            Func::Exp => Code::Exp,
            Func::Log => Code::Log,
            Func::Sqrt => Code::Sqrt,
            Func::Abs => Code::Abs,
            Func::Tanh => Code::Tanh,
        }
    }

    /// The operation, by the functions [`Expr::eval`] uses ([`Bin::apply`],
    /// [`Func::apply`], unary minus).
    #[inline(always)]
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Code::Add => Bin::Add.apply(a, b),
            Code::Sub => Bin::Sub.apply(a, b),
            Code::Mul => Bin::Mul.apply(a, b),
            Code::Div => Bin::Div.apply(a, b),
            Code::Pow => Bin::Pow.apply(a, b),
            Code::Neg => -a,
            Code::Sin => Func::Sin.apply(a),
            Code::Cos => Func::Cos.apply(a),
            Code::Tan => Func::Tan.apply(a),
            Code::Exp => Func::Exp.apply(a),
            Code::Log => Func::Log.apply(a),
            Code::Sqrt => Func::Sqrt.apply(a),
            Code::Abs => Func::Abs.apply(a),
            Code::Tanh => Func::Tanh.apply(a),
        }
    }
}

/// A compiled set of expressions over named slots (see [`TapeBuilder`]).
#[derive(Debug, Clone)]
pub struct Tape {
    instrs: Vec<Instr>,
    init: Box<Registers>,
    /// Register of slot `i` (the caller writes its inputs there).
    k_reg: u8,
}

impl Tape {
    /// A register file for this tape: constants, fixed slots and the values
    /// computed at build time in place. The caller writes the varying slots
    /// (`r[slot]`, slot numbers as the expressions were compiled with) and
    /// `k` ([`Tape::set_k`]) before each [`Tape::run`].
    pub fn registers(&self) -> Box<Registers> {
        self.init.clone()
    }

    /// Sets a register file back to [`registers`](Self::registers)' values.
    pub fn reset_registers(&self, r: &mut Registers) {
        r.copy_from_slice(&self.init[..]);
    }

    /// Sets `k` (the discrete time step) in a register file.
    #[inline(always)]
    pub fn set_k(&self, r: &mut Registers, k: f64) {
        r[self.k_reg as usize] = k;
    }

    /// Operations run per evaluation (for tests and benchmarks).
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// Whether the tape has no operation (every output is a slot or a constant).
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }

    /// Runs the program: afterwards each output's register
    /// ([`TapeBuilder::output`]) holds its value.
    #[inline]
    pub fn run(&self, r: &mut Registers) {
        for i in &self.instrs {
            let (a, b) = (r[i.a as usize], r[i.b as usize]);
            r[i.d as usize] = i.code.apply(a, b);
        }
    }
}

/// Builds a [`Tape`]: slots `0..slots` are the caller's named values (the
/// slot numbers of [`Var::Slot`] the expressions were compiled with), some of
/// them fixed for the run (parameters); then bindings and outputs are added in
/// evaluation order.
#[derive(Debug, Clone)]
pub struct TapeBuilder {
    instrs: Vec<Instr>,
    /// Values of the registers known when building (constants, fixed slots,
    /// and what was computed from them).
    known: Vec<Option<f64>>,
    /// Where slot `i` is read from (a binding's slot reads its value's register).
    slot_reg: Vec<u8>,
    k_reg: u8,
    /// Every operation emitted so far, for sharing repeated ones.
    seen: std::collections::HashMap<(Code, u8, u8), u8>,
    /// Constant registers by their bits.
    consts: std::collections::HashMap<u64, u8>,
}

impl TapeBuilder {
    /// A builder for `slots` named values, those of `fixed` (slot, value)
    /// fixed for the run. None if they do not fit in the registers.
    pub fn new(slots: usize, fixed: &[(usize, f64)]) -> Option<Self> {
        if slots + 1 > REGISTERS {
            return None;
        }
        let mut known = vec![None; slots + 1];
        for &(s, v) in fixed {
            *known.get_mut(s)? = Some(v);
        }
        Some(Self {
            instrs: Vec::new(),
            known,
            slot_reg: (0..slots as u8).collect(),
            k_reg: slots as u8,
            seen: Default::default(),
            consts: Default::default(),
        })
    }

    fn fresh(&mut self, value: Option<f64>) -> Option<u8> {
        let r = self.known.len();
        if r >= REGISTERS {
            return None;
        }
        self.known.push(value);
        Some(r as u8)
    }

    fn constant(&mut self, c: f64) -> Option<u8> {
        if let Some(&r) = self.consts.get(&c.to_bits()) {
            return Some(r);
        }
        let r = self.fresh(Some(c))?;
        self.consts.insert(c.to_bits(), r);
        Some(r)
    }

    fn var(&self, v: Var) -> Option<u8> {
        match v {
            Var::Slot(i) => self.slot_reg.get(i as usize).copied(),
            Var::K => Some(self.k_reg),
            // Normal-form signals are not slots: such an expression stays
            // with the caller's own evaluation.
            Var::X(_) | Var::Y(_) | Var::U(_) => None,
        }
    }

    /// `code(a, b)`: folded if both operands are known, shared if emitted before.
    fn emit(&mut self, code: Code, a: u8, b: u8) -> Option<u8> {
        let unary = !matches!(
            code,
            Code::Add | Code::Sub | Code::Mul | Code::Div | Code::Pow
        );
        let b = if unary { a } else { b };
        let ka = self.known[a as usize];
        let kb = self.known[b as usize];
        if let (Some(x), Some(y)) = (ka, kb) {
            return self.constant(code.apply(x, y));
        }
        if let Some(&r) = self.seen.get(&(code, a, b)) {
            return Some(r);
        }
        let d = self.fresh(None)?;
        self.instrs.push(Instr { code, d, a, b });
        self.seen.insert((code, a, b), d);
        Some(d)
    }

    /// The program of `e`, appended; returns the register of its value
    /// (None if the tape is full or `e` reads a normal-form signal).
    fn expr(&mut self, e: &Expr) -> Option<u8> {
        let mut st: Vec<u8> = Vec::new();
        for op in e.ops() {
            match *op {
                Op::Const(c) => st.push(self.constant(c)?),
                Op::Load(v) => st.push(self.var(v)?),
                Op::Neg => {
                    let a = st.pop()?;
                    st.push(self.emit(Code::Neg, a, a)?);
                }
                Op::Call(f) => {
                    let a = st.pop()?;
                    st.push(self.emit(Code::of_func(f), a, a)?);
                }
                Op::Bin(b) => {
                    let top = st.pop()?;
                    let a = st.pop()?;
                    st.push(self.emit(Code::of_bin(b), a, top)?);
                }
                Op::BinK(b, c) => {
                    let top = st.pop()?;
                    let k = self.constant(c)?;
                    st.push(self.emit(Code::of_bin(b), top, k)?);
                }
                Op::KBin(b, c) => {
                    let top = st.pop()?;
                    let k = self.constant(c)?;
                    st.push(self.emit(Code::of_bin(b), k, top)?);
                }
                Op::BinV(b, v) => {
                    let top = st.pop()?;
                    let r = self.var(v)?;
                    st.push(self.emit(Code::of_bin(b), top, r)?);
                }
                Op::VBin(b, v) => {
                    let top = st.pop()?;
                    let r = self.var(v)?;
                    st.push(self.emit(Code::of_bin(b), r, top)?);
                }
            }
        }
        match st[..] {
            [r] => Some(r),
            _ => None,
        }
    }

    /// A `let` binding: `e`'s value is what slot `slot` reads from now on.
    pub fn bind(&mut self, slot: usize, e: &Expr) -> Option<()> {
        let r = self.expr(e)?;
        *self.slot_reg.get_mut(slot)? = r;
        Some(())
    }

    /// An output: the register that holds `e`'s value after [`Tape::run`].
    pub fn output(&mut self, e: &Expr) -> Option<u8> {
        self.expr(e)
    }

    /// The tape.
    pub fn finish(self) -> Tape {
        let mut init = Box::new([0.0; REGISTERS]);
        for (r, v) in self.known.iter().enumerate() {
            if let Some(v) = v {
                init[r] = *v;
            }
        }
        Tape {
            instrs: self.instrs,
            init,
            k_reg: self.k_reg,
        }
    }
}
