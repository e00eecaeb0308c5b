//! The integrators of `continuous` plants (docs/plants.md): fixed-step
//! classical Runge–Kutta (order 4) and the adaptive embedded Dormand–Prince
//! 5(4) pair with FSAL, both advancing one sample interval `[t0, t1]` under a
//! zero-order hold (the input is constant on the interval, so the right-hand
//! side is smooth there and the methods keep their orders).
//!
//! Written on plain slices rather than taken from an ODE crate: each call is
//! allocation-free on a [`Workspace`] made once per run, a singular mass
//! matrix or a non-finite value ends the integration with a reason instead of
//! a NaN, and the adaptive method's last step lands exactly on the sample
//! instant.

// Index loops over the stages' parallel slices read as the method's formulas.
#![allow(clippy::needless_range_loop)]

/// Why an integration stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OdeFailure {
    /// The mass matrix is singular (or not finite) at time `t`.
    SingularMass {
        /// Where.
        t: f64,
    },
    /// A state or derivative is not finite at time `t`.
    NonFinite {
        /// Where.
        t: f64,
    },
    /// The adaptive step fell below `1e-12 dt` or needed more than
    /// [`MAX_STEPS_PER_SAMPLE`] steps in one sample.
    StepCollapse {
        /// Where.
        t: f64,
        /// The last step size tried.
        h: f64,
    },
}

impl OdeFailure {
    /// A one-line reason for `summary.json`.
    pub fn reason(&self) -> String {
        match self {
            OdeFailure::SingularMass { t } => format!("singular mass matrix at t = {t}"),
            OdeFailure::NonFinite { t } => format!("non-finite state at t = {t}"),
            OdeFailure::StepCollapse { t, h } => {
                format!("integrator step size collapsed at t = {t} (step {h:e})")
            }
        }
    }
}

/// Most adaptive steps in one sample interval.
pub const MAX_STEPS_PER_SAMPLE: u32 = 100_000;

/// Scratch vectors for the integrators (sized once for `n` states).
#[derive(Debug, Clone)]
pub struct Workspace {
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    y5: Vec<f64>,
    /// The adaptive method's next step size (carried across samples).
    h_next: f64,
    /// Whether `k[0]` holds `f(t0, y0)` from the previous accepted step (FSAL).
    fsal: bool,
}

impl Workspace {
    /// Scratch for `n` states.
    pub fn new(n: usize) -> Self {
        Self {
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            y5: vec![0.0; n],
            h_next: 0.0,
            fsal: false,
        }
    }

    /// Forgets the carried step size and FSAL stage (the input changes at
    /// every sample, so the FSAL stage is never reused across samples).
    pub fn reset(&mut self) {
        self.h_next = 0.0;
        self.fsal = false;
    }

    /// Back to what [`new`](Self::new) makes for the same `n` (a run that
    /// reuses the scratch of an earlier one starts as a fresh run).
    pub fn clear(&mut self) {
        for k in &mut self.k {
            k.fill(0.0);
        }
        self.tmp.fill(0.0);
        self.y5.fill(0.0);
        self.reset();
    }
}

/// Counts of one adaptive integration (for tests and benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: u32,
    /// Rejected steps.
    pub rejected: u32,
}

#[inline]
fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Advances `y` from `t0` to `t1` with `substeps` classical RK4 steps.
/// `f(t, y, dy)` writes the derivative.
pub fn rk4<F>(
    f: &mut F,
    t0: f64,
    t1: f64,
    substeps: u32,
    y: &mut [f64],
    w: &mut Workspace,
) -> Result<(), OdeFailure>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), OdeFailure>,
{
    let n = y.len();
    let h = (t1 - t0) / substeps as f64;
    let [k1, k2, k3, k4, ..] = &mut w.k;
    let tmp = &mut w.tmp;
    for s in 0..substeps {
        // t from the interval's start each time (no accumulated rounding).
        let t = t0 + s as f64 * h;
        f(t, y, k1)?;
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        f(t + 0.5 * h, tmp, k2)?;
        for i in 0..n {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        f(t + 0.5 * h, tmp, k3)?;
        for i in 0..n {
            tmp[i] = y[i] + h * k3[i];
        }
        f(t + h, tmp, k4)?;
        for i in 0..n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if !finite(y) {
            return Err(OdeFailure::NonFinite { t: t + h });
        }
    }
    Ok(())
}

// Dormand & Prince (1980), the coefficients of Hairer, Nørsett & Wanner,
// Solving ODEs I, Table 5.2.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// `b5 - b4`: the error estimate's weights.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// One Dormand–Prince step of size `h` from `(t, y)` with `k[0] = f(t, y)`
/// given: writes the 5th-order solution to `w.y5`, the stages to `w.k`, and
/// returns the weighted RMS error norm (`atol + rtol max(|y|, |y5|)`).
fn dopri_step<F>(
    f: &mut F,
    t: f64,
    y: &[f64],
    h: f64,
    rtol: f64,
    atol: f64,
    w: &mut Workspace,
) -> Result<f64, OdeFailure>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), OdeFailure>,
{
    let n = y.len();
    for s in 1..7 {
        for i in 0..n {
            let mut acc = 0.0;
            for (j, a) in A[s].iter().enumerate().take(s) {
                acc += a * w.k[j][i];
            }
            w.tmp[i] = y[i] + h * acc;
        }
        if s == 6 {
            w.y5.copy_from_slice(&w.tmp);
        }
        f(t + C[s] * h, &w.tmp, &mut w.k[s])?;
    }
    let mut sum = 0.0;
    for i in 0..n {
        let mut err = 0.0;
        for (s, e) in E.iter().enumerate() {
            err += e * w.k[s][i];
        }
        err *= h;
        let sc = atol + rtol * y[i].abs().max(w.y5[i].abs());
        sum += (err / sc) * (err / sc);
    }
    Ok((sum / n.max(1) as f64).sqrt())
}

/// One fixed Dormand–Prince step (the 5th-order solution), for measuring the
/// method's order; `y` is advanced in place.
pub fn dopri5_fixed_step<F>(
    f: &mut F,
    t: f64,
    y: &mut [f64],
    h: f64,
    w: &mut Workspace,
) -> Result<(), OdeFailure>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), OdeFailure>,
{
    f(t, y, &mut w.k[0])?;
    dopri_step(f, t, y, h, 1.0, 1.0, w)?;
    y.copy_from_slice(&w.y5);
    Ok(())
}

/// Advances `y` from `t0` to `t1` with adaptive Dormand–Prince 5(4) steps,
/// the last one ending exactly at `t1`.
pub fn dopri5<F>(
    f: &mut F,
    t0: f64,
    t1: f64,
    rtol: f64,
    atol: f64,
    y: &mut [f64],
    w: &mut Workspace,
) -> Result<Stats, OdeFailure>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), OdeFailure>,
{
    let span = t1 - t0;
    let h_min = 1e-12 * span;
    let mut h = if w.h_next > 0.0 {
        w.h_next.min(span)
    } else {
        span
    };
    let mut t = t0;
    let mut stats = Stats::default();
    // The input jumps at t0 (zero-order hold): the derivative is new.
    f(t, y, &mut w.k[0])?;
    loop {
        let last = t + h >= t1 - 1e-14 * span.abs();
        let hh = if last { t1 - t } else { h };
        let err = match dopri_step(f, t, y, hh, rtol, atol, w) {
            Ok(e) if e.is_finite() => e,
            // A stage left the domain or overflowed: try a smaller step.
            Ok(_) | Err(OdeFailure::NonFinite { .. }) => f64::INFINITY,
            Err(e) => return Err(e),
        };
        if err <= 1.0 {
            stats.accepted += 1;
            y.copy_from_slice(&w.y5);
            // FSAL: the last stage is f(t + hh, y_new).
            w.k.swap(0, 6);
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if last {
                // Carry the unclipped step to the next sample.
                w.h_next = (h * grow).max(hh);
                return Ok(stats);
            }
            t += hh;
            h = hh * grow;
        } else {
            stats.rejected += 1;
            let shrink = if err.is_finite() {
                (0.9 * err.powf(-0.2)).clamp(0.2, 1.0)
            } else {
                0.25
            };
            h = hh * shrink;
        }
        if h < h_min || stats.accepted + stats.rejected > MAX_STEPS_PER_SAMPLE {
            return Err(OdeFailure::StepCollapse { t, h });
        }
    }
}

/// Solves `M x = b` in place (`b` becomes `x`) by LU with partial pivoting;
/// `m` (row-major `n x n`) is overwritten. Fails when a pivot is below
/// `n eps max|M_ij|` (singular to working precision) or not finite.
pub fn lu_solve(m: &mut [f64], b: &mut [f64]) -> bool {
    // The same elimination for every size; small sizes get a copy with `n`
    // a constant (loops unrolled, no bounds checks: a mass matrix is solved
    // at every right-hand-side evaluation), the same operations in the same
    // order, so the same bits.
    match b.len() {
        1 => lu_fixed::<1>(m, b),
        2 => lu_fixed::<2>(m, b),
        3 => lu_fixed::<3>(m, b),
        4 => lu_fixed::<4>(m, b),
        5 => lu_fixed::<5>(m, b),
        6 => lu_fixed::<6>(m, b),
        n => lu_in_place(m, b, n),
    }
}

fn lu_fixed<const N: usize>(m: &mut [f64], b: &mut [f64]) -> bool {
    if m.len() != N * N || b.len() != N {
        return lu_in_place(m, b, b.len());
    }
    // On arrays (in registers, no bounds checks), written back on every
    // path: the caller reads `b` after a failure.
    let mut a = [[0.0; N]; N];
    for (r, row) in a.iter_mut().enumerate() {
        row.copy_from_slice(&m[r * N..(r + 1) * N]);
    }
    let mut x = [0.0; N];
    x.copy_from_slice(b);
    let ok = lu_array(&mut a, &mut x);
    for (r, row) in a.iter().enumerate() {
        m[r * N..(r + 1) * N].copy_from_slice(row);
    }
    b.copy_from_slice(&x);
    ok
}

/// `a.max(v)` for `a` not NaN and `v >= 0` or NaN (the NaN ignored, as
/// `f64::max` does), in one comparison: `f64::max` also orders a NaN in `a`,
/// which a running maximum from 0 never is, at three times the instructions.
#[inline(always)]
pub(crate) fn larger(a: f64, v: f64) -> f64 {
    if v > a { v } else { a }
}

/// [`lu_in_place`] on arrays: the same operations in the same order.
#[inline(always)]
fn lu_array<const N: usize>(m: &mut [[f64; N]; N], b: &mut [f64; N]) -> bool {
    let scale = m.iter().flatten().fold(0.0_f64, |a, v| larger(a, v.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return false;
    }
    let tol = N as f64 * f64::EPSILON * scale;
    for col in 0..N {
        let mut piv = col;
        let mut best = m[col][col].abs();
        for r in col + 1..N {
            let v = m[r][col].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        if !(best > tol) {
            return false;
        }
        if piv != col {
            m.swap(col, piv);
            b.swap(col, piv);
        }
        let d = m[col][col];
        for r in col + 1..N {
            let f = m[r][col] / d;
            if f != 0.0 {
                for c in col + 1..N {
                    m[r][c] -= f * m[col][c];
                }
                b[r] -= f * b[col];
            }
        }
    }
    for r in (0..N).rev() {
        let mut acc = b[r];
        for c in r + 1..N {
            acc -= m[r][c] * b[c];
        }
        b[r] = acc / m[r][r];
    }
    b.iter().all(|v| v.is_finite())
}

#[inline(always)]
pub(crate) fn lu_in_place(m: &mut [f64], b: &mut [f64], n: usize) -> bool {
    let scale = m.iter().fold(0.0_f64, |a, v| larger(a, v.abs()));
    if !scale.is_finite() || scale == 0.0 {
        return false;
    }
    let tol = n as f64 * f64::EPSILON * scale;
    for col in 0..n {
        let mut piv = col;
        let mut best = m[col * n + col].abs();
        for r in col + 1..n {
            let v = m[r * n + col].abs();
            if v > best {
                best = v;
                piv = r;
            }
        }
        if !(best > tol) {
            return false;
        }
        if piv != col {
            for c in 0..n {
                m.swap(col * n + c, piv * n + c);
            }
            b.swap(col, piv);
        }
        let d = m[col * n + col];
        for r in col + 1..n {
            let f = m[r * n + col] / d;
            if f != 0.0 {
                for c in col + 1..n {
                    m[r * n + c] -= f * m[col * n + c];
                }
                b[r] -= f * b[col];
            }
        }
    }
    for r in (0..n).rev() {
        let mut acc = b[r];
        for c in r + 1..n {
            acc -= m[r * n + c] * b[c];
        }
        b[r] = acc / m[r * n + r];
    }
    b.iter().all(|v| v.is_finite())
}
