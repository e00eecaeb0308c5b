//! Signal history: outputs and inputs by absolute time, in fixed ring buffers.

use super::expr::Signals;

/// Values a [`Ring`] holds: enough for the deepest history an expression may
/// read (order 16 plus [`MAX_LAG`](super::expr::MAX_LAG) 64, plus the newest
/// values).
pub const RING_CAPACITY: usize = 128;

/// A ring buffer of the most recent values of a signal, indexed by absolute
/// time; times before 0 read as zero. Its capacity is fixed, a power of two,
/// so that an index masked to it needs no bounds check (the simulation loop
/// reads and writes these at every step). Held inline (no heap), so that a
/// run's set-up allocates nothing (a sweep sets one up per point).
#[derive(Debug, Clone)]
pub struct Ring {
    buf: [f64; RING_CAPACITY],
}

impl Ring {
    /// Room for `len <= RING_CAPACITY` values (every caller's length is bounded
    /// by the expression limits; more would be a programming error).
    pub fn new(len: usize) -> Self {
        assert!(
            len <= RING_CAPACITY,
            "a ring holds at most {RING_CAPACITY} values"
        );
        Self {
            buf: [0.0; RING_CAPACITY],
        }
    }

    /// The value at time `t` (0 before time 0).
    #[inline(always)]
    pub fn get(&self, t: i64) -> f64 {
        if t < 0 {
            0.0
        } else {
            self.buf[(t as usize) & (RING_CAPACITY - 1)]
        }
    }

    /// The value at time `t`, read without the test for `t < 0`: a time before
    /// 0 reads its slot, which still holds the zero the ring was made with as
    /// long as no time `>= t + RING_CAPACITY` has been written. The caller
    /// guarantees that (a history read at most `RING_CAPACITY` behind its
    /// newest write: every read of the simulation loop, see
    /// [`History::y_recent`]).
    #[inline(always)]
    pub fn get_recent(&self, t: i64) -> f64 {
        self.buf[(t as usize) & (RING_CAPACITY - 1)]
    }

    /// Sets the value at time `t >= 0`.
    #[inline(always)]
    pub fn set(&mut self, t: i64, v: f64) {
        debug_assert!(t >= 0);
        self.buf[(t as usize) & (RING_CAPACITY - 1)] = v;
    }

    /// Zeroes everything.
    pub fn clear(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// The plant's signals: `y` by absolute time (state `x_i(k) = y(k+i-1)`,
/// history `y(k-j)`), past inputs `u(k-j)`, and the current time `k`.
#[derive(Debug, Clone)]
pub struct History {
    order: usize,
    y: Ring,
    u: Ring,
    k: i64,
}

impl History {
    /// History for a plant of relative degree `order` whose expressions reach
    /// back `y_lag` outputs and `u_lag` inputs; `initial` is `x(0) = [y(0) .. y(n-1)]`.
    pub fn new(order: usize, y_lag: usize, u_lag: usize, initial: &[f64]) -> Self {
        let mut h = Self {
            order,
            y: Ring::new(order + y_lag + 2),
            u: Ring::new(u_lag + 2),
            k: 0,
        };
        for (i, &v) in initial.iter().enumerate().take(order) {
            h.y.set(i as i64, v);
        }
        h
    }

    /// The relative degree `n`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The current time `k`.
    pub fn time(&self) -> i64 {
        self.k
    }

    /// `y(t)` for any `t` still in the buffer (state and history).
    #[inline(always)]
    pub fn y(&self, t: i64) -> f64 {
        self.y.get(t)
    }

    /// `u(t)` for `t < k`.
    #[inline(always)]
    pub fn u(&self, t: i64) -> f64 {
        self.u.get(t)
    }

    /// `y(t)` for `t >= k - y_lag` (the lag the history was made for), as
    /// [`y`](Self::y) but without its test for `t < 0` ([`Ring::get_recent`]):
    /// the output of time `t + RING_CAPACITY` is written at step
    /// `t + RING_CAPACITY - n`, after every step that reads `y(t)` (the ring
    /// holds `n + y_lag + 2 <= RING_CAPACITY` values), so a time before 0 still
    /// reads zero.
    #[inline(always)]
    pub fn y_recent(&self, t: i64) -> f64 {
        self.y.get_recent(t)
    }

    /// `u(t)` for `t >= k - u_lag`, as [`u`](Self::u) without the test for
    /// `t < 0` (the input of time `t + RING_CAPACITY` is written at that step,
    /// after every read of `u(t)`; see [`y_recent`](Self::y_recent)).
    #[inline(always)]
    pub fn u_recent(&self, t: i64) -> f64 {
        self.u.get_recent(t)
    }

    /// The newest state entry `x_n(k) = y(k+n-1)`.
    #[inline(always)]
    pub fn x_n(&self) -> f64 {
        // Never before time 0 (`k >= 0`, `n >= 1`).
        self.y_recent(self.k + self.order as i64 - 1)
    }

    /// Records `u(k)` and the new output `y(k+n)`, and moves to `k+1`.
    #[inline(always)]
    pub fn advance(&mut self, u: f64, y_next: f64) {
        self.u.set(self.k, u);
        self.y.set(self.k + self.order as i64, y_next);
        self.k += 1;
    }
}

impl Signals for History {
    #[inline(always)]
    fn x(&self, i: usize) -> f64 {
        self.y(self.k + i as i64 - 1)
    }
    #[inline(always)]
    fn y_past(&self, j: usize) -> f64 {
        self.y(self.k - j as i64)
    }
    #[inline(always)]
    fn u_past(&self, j: usize) -> f64 {
        self.u(self.k - j as i64)
    }
    #[inline(always)]
    fn k(&self) -> f64 {
        self.k as f64
    }
}

/// The signals on the desired trajectory, for the `inverse-model` law (docs/theory.md):
/// `x_i -> x_d(k+i-1)`, `y_j -> x_d(k-j)`; past inputs stay actual.
pub struct DesiredSignals<'a, F: Fn(i64) -> f64> {
    /// The actual history (for past inputs and `k`).
    pub history: &'a History,
    /// The reference `x_d(t)`.
    pub reference: F,
}

impl<F: Fn(i64) -> f64> Signals for DesiredSignals<'_, F> {
    #[inline(always)]
    fn x(&self, i: usize) -> f64 {
        (self.reference)(self.history.time() + i as i64 - 1)
    }
    #[inline(always)]
    fn y_past(&self, j: usize) -> f64 {
        (self.reference)(self.history.time() - j as i64)
    }
    #[inline(always)]
    fn u_past(&self, j: usize) -> f64 {
        self.history.u_past(j)
    }
    #[inline(always)]
    fn k(&self) -> f64 {
        self.history.time() as f64
    }
}
