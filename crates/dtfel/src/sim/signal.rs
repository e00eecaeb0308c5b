//! Reference trajectories `x_d(k)` and disturbances `w(k)` (docs/scenario-format.md).

use crate::error::{Error, Result, check_finite};
use crate::plant::Expr;
use std::f64::consts::PI;

/// A reference trajectory `x_d(k)`; values before `k = 0` are zero.
#[derive(Debug, Clone)]
pub enum Reference {
    /// `x_d = value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `x_d = initial` before `start`, `initial + amplitude` from `start` on.
    Step {
        /// Height of the step.
        amplitude: f64,
        /// Step time.
        start: u64,
        /// Value before the step.
        initial: f64,
    },
    /// `x_d = offset + amplitude sin(2 pi k / period + phase)` (the paper's reference).
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Period in steps (> 0).
        period: f64,
        /// Phase in radians.
        phase: f64,
        /// Offset.
        offset: f64,
    },
    /// A square wave of the given amplitude (`+a` for the first half period, `-a` after).
    Square {
        /// Amplitude.
        amplitude: f64,
        /// Period in steps (> 0).
        period: f64,
        /// Offset.
        offset: f64,
    },
    /// An expression in `k`.
    Expr(Box<Expr>),
    /// Sampled values `x_d(0), x_d(1), ...` (must cover the run and its preview).
    Samples(Vec<f64>),
}

impl Reference {
    /// The paper's reference `sin(2 pi k / 100)`.
    pub fn paper() -> Self {
        Reference::Sine {
            amplitude: 1.0,
            period: 100.0,
            phase: 0.0,
            offset: 0.0,
        }
    }

    /// Checks the parameters (finite, positive periods), naming `field`.
    pub fn validate(&self, field: &str) -> Result<()> {
        match self {
            Reference::Constant { value } => finite_field(field, "value", *value),
            Reference::Step {
                amplitude, initial, ..
            } => {
                finite_field(field, "amplitude", *amplitude)?;
                finite_field(field, "initial", *initial)
            }
            Reference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => {
                finite_field(field, "amplitude", *amplitude)?;
                check_period(field, *period)?;
                finite_field(field, "phase", *phase)?;
                finite_field(field, "offset", *offset)
            }
            Reference::Square {
                amplitude,
                period,
                offset,
            } => {
                finite_field(field, "amplitude", *amplitude)?;
                check_period(field, *period)?;
                finite_field(field, "offset", *offset)
            }
            Reference::Expr(_) => Ok(()),
            Reference::Samples(v) => {
                if v.is_empty() {
                    return Err(Error::invalid(field, "no samples"));
                }
                check_finite(field, v)
            }
        }
    }

    /// An upper bound of `|x_d(k)|` over all `k` (None for an expression, which
    /// the scenario checks step by step).
    pub fn bound(&self) -> Option<f64> {
        match self {
            Reference::Constant { value } => Some(value.abs()),
            Reference::Step {
                amplitude, initial, ..
            } => Some(initial.abs().max((initial + amplitude).abs())),
            Reference::Sine {
                amplitude, offset, ..
            }
            | Reference::Square {
                amplitude, offset, ..
            } => Some(offset.abs() + amplitude.abs()),
            Reference::Expr(_) => None,
            Reference::Samples(v) => Some(v.iter().fold(0.0, |m, x| m.max(x.abs()))),
        }
    }

    /// `x_d(k)`; zero for `k < 0`. Past the end of [`Reference::Samples`] the
    /// last value is held (the scenario checks the samples cover the run).
    #[inline(always)]
    pub fn at(&self, k: i64) -> f64 {
        if k < 0 {
            return 0.0;
        }
        let kf = k as f64;
        match self {
            Reference::Constant { value } => *value,
            Reference::Step {
                amplitude,
                start,
                initial,
            } => {
                if k as u64 >= *start {
                    initial + amplitude
                } else {
                    *initial
                }
            }
            Reference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => offset + amplitude * sine_at(kf, *period, *phase),
            Reference::Square {
                amplitude,
                period,
                offset,
            } => {
                let frac = (kf / period).fract();
                offset + if frac < 0.5 { *amplitude } else { -amplitude }
            }
            Reference::Expr(e) => e.eval_at(kf),
            Reference::Samples(v) => v[(k as usize).min(v.len() - 1)],
        }
    }
}

impl Reference {
    /// `out[i] = x_d(start + i)`, the same values as [`at`](Self::at) bit for
    /// bit, with the kind dispatched once for the whole block instead of
    /// once a value (the simulation loop fills its reference a block at a time).
    pub fn fill(&self, start: i64, out: &mut [f64]) {
        macro_rules! each {
            (|$k:ident| $f:expr) => {
                for (i, o) in out.iter_mut().enumerate() {
                    let $k = start + i as i64;
                    *o = if $k < 0 { 0.0 } else { $f };
                }
            };
        }
        match self {
            Reference::Constant { value } if start >= 0 => out.fill(*value),
            Reference::Constant { value } => each!(|k| *value),
            Reference::Step {
                amplitude,
                start: s,
                initial,
            } if start >= 0 => {
                let len = out.len() as u64;
                let at = s.saturating_sub(start as u64).min(len) as usize;
                out[..at].fill(*initial);
                out[at..].fill(initial + amplitude);
            }
            Reference::Step {
                amplitude,
                start: s,
                initial,
            } => each!(|k| if k as u64 >= *s {
                initial + amplitude
            } else {
                *initial
            }),
            Reference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => each!(|k| offset + amplitude * sine_at(k as f64, *period, *phase)),
            Reference::Square { .. } | Reference::Expr(_) => each!(|k| self.at(k)),
            Reference::Samples(v) => each!(|k| v[(k as usize).min(v.len() - 1)]),
        }
    }
}

impl Disturbance {
    /// `out[i] = w(start + i)`, the same values as [`at`](Self::at) bit for
    /// bit, the kind dispatched once for the block.
    pub fn fill(&self, start: u64, out: &mut [f64]) {
        macro_rules! each {
            (|$k:ident| $f:expr) => {
                for (i, o) in out.iter_mut().enumerate() {
                    let $k = start + i as u64;
                    *o = $f;
                }
            };
        }
        match self {
            Disturbance::None => out.fill(0.0),
            Disturbance::Constant { amplitude } => out.fill(*amplitude),
            Disturbance::Pulse {
                amplitude,
                start: s,
                end,
            } => {
                // The block's part of [start, end) is amplitude, the rest 0.
                out.fill(0.0);
                let len = out.len() as u64;
                let lo = s.saturating_sub(start).min(len) as usize;
                let hi = end.saturating_sub(start).min(len) as usize;
                if lo < hi {
                    out[lo..hi].fill(*amplitude);
                }
            }
            Disturbance::Sine { amplitude, period } => {
                each!(|k| amplitude * sine_at(k as f64, *period, 0.0))
            }
            Disturbance::Noise { .. } | Disturbance::Expr(_) => each!(|k| self.at(k)),
        }
    }
}

/// A disturbance `w(k)` entering the plant (docs/theory.md).
#[derive(Debug, Clone)]
pub enum Disturbance {
    /// `w = 0`.
    None,
    /// `w = amplitude`.
    Constant {
        /// The value.
        amplitude: f64,
    },
    /// `w = amplitude` for `start <= k < end`, else 0 (the paper's "large disturbance").
    Pulse {
        /// Height.
        amplitude: f64,
        /// First step.
        start: u64,
        /// First step after the pulse.
        end: u64,
    },
    /// `w = amplitude sin(2 pi k / period)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Period in steps (> 0).
        period: f64,
    },
    /// Uniform noise on `[-amplitude, amplitude]`, reproducible from `seed`
    /// (SplitMix64, a function of `(seed, k)` so any step can be evaluated alone).
    Noise {
        /// Half-width.
        amplitude: f64,
        /// Seed.
        seed: u64,
    },
    /// An expression in `k`.
    Expr(Box<Expr>),
}

impl Disturbance {
    /// The paper's "large disturbance": 0.5 for `400 <= k < 450`.
    pub fn paper() -> Self {
        Disturbance::Pulse {
            amplitude: 0.5,
            start: 400,
            end: 450,
        }
    }

    /// Checks the parameters, naming `field`.
    pub fn validate(&self, field: &str) -> Result<()> {
        match self {
            Disturbance::None | Disturbance::Expr(_) => Ok(()),
            Disturbance::Constant { amplitude } => finite_field(field, "amplitude", *amplitude),
            Disturbance::Pulse {
                amplitude,
                start,
                end,
            } => {
                finite_field(field, "amplitude", *amplitude)?;
                if start > end {
                    return Err(Error::invalid(
                        format!("{field}.start"),
                        format!("start {start} is after end {end}"),
                    ));
                }
                Ok(())
            }
            Disturbance::Sine { amplitude, period } => {
                finite_field(field, "amplitude", *amplitude)?;
                check_period(field, *period)
            }
            Disturbance::Noise { amplitude, .. } => {
                finite_field(field, "amplitude", *amplitude)?;
                if *amplitude < 0.0 {
                    return Err(Error::invalid(format!("{field}.amplitude"), "must be >= 0"));
                }
                Ok(())
            }
        }
    }

    /// The windows `[start, end)` where the disturbance is switched on (for shading figures).
    pub fn windows(&self, steps: u64) -> Vec<(u64, u64)> {
        match self {
            Disturbance::Pulse { start, end, .. } if end > start => {
                vec![(*start, (*end).min(steps))]
            }
            _ => Vec::new(),
        }
    }

    /// `w(k)`.
    #[inline(always)]
    pub fn at(&self, k: u64) -> f64 {
        match self {
            Disturbance::None => 0.0,
            Disturbance::Constant { amplitude } => *amplitude,
            Disturbance::Pulse {
                amplitude,
                start,
                end,
            } => {
                if k >= *start && k < *end {
                    *amplitude
                } else {
                    0.0
                }
            }
            Disturbance::Sine { amplitude, period } => amplitude * sine_at(k as f64, *period, 0.0),
            Disturbance::Noise { amplitude, seed } => {
                let r = splitmix64(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let unit = (r >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
                amplitude * (2.0 * unit - 1.0)
            }
            Disturbance::Expr(e) => e.eval_at(k as f64),
        }
    }
}

/// A sine reference's parameters, for a loop that evaluates `x_d` one value
/// a step, where its `sin` overlaps the rest of the step (a block of values
/// computed together is a run of `sin` calls nothing else overlaps).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SineReference {
    amplitude: f64,
    period: f64,
    phase: f64,
    offset: f64,
}

impl SineReference {
    /// `x_d(k)` for `k >= 0`, bit for bit [`Reference::at`]'s.
    #[inline(always)]
    pub(crate) fn at(self, k: i64) -> f64 {
        self.offset + self.amplitude * sine_at(k as f64, self.period, self.phase)
    }
}

impl Reference {
    /// The parameters of a [`Reference::Sine`].
    pub(crate) fn as_sine(&self) -> Option<SineReference> {
        match *self {
            Reference::Sine {
                amplitude,
                period,
                phase,
                offset,
            } => Some(SineReference {
                amplitude,
                period,
                phase,
                offset,
            }),
            _ => None,
        }
    }
}

/// `sin(2 pi k / period + phase)`, with the whole periods taken out first
/// (`k / period` rounds once; its fractional part is exact), so the argument
/// stays in `[0, 2 pi) + phase` however long the run: as accurate as the
/// unreduced formula, and the same cost at `k = 10^8` as at `k = 1`. `sin`
/// is the `libm` crate's, as in expressions (the same bits on every platform).
#[inline(always)]
fn sine_at(k: f64, period: f64, phase: f64) -> f64 {
    let cycles = k / period;
    // The fractional part without a call to `trunc` (k >= 0, period > 0);
    // from 2^52 on every double is a whole number.
    let frac = if cycles < 4_503_599_627_370_496.0 {
        cycles - (cycles as i64) as f64
    } else if cycles.is_finite() {
        0.0
    } else {
        f64::NAN
    };
    libm::sin(2.0 * PI * frac + phase)
}

/// Shortest period a sine or square signal may have: below it `k / period`
/// overflows to infinity for some step `k` of a scenario (a sine of period
/// 1e-320 was NaN at every step after the first).
pub const MIN_PERIOD: f64 = 1e-290;

/// `field.name` must be finite (the field's name is formatted only for the
/// error: a study checks a varied signal at every point without the heap).
fn finite_field(field: &str, name: &str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        check_finite(&format!("{field}.{name}"), &[x])
    }
}

/// `field.period` must be a positive number not below [`MIN_PERIOD`].
fn check_period(field: &str, period: f64) -> Result<()> {
    let field = || format!("{field}.period");
    if !period.is_finite() || period <= 0.0 {
        return Err(Error::invalid(
            field(),
            format!("must be a positive number, not {period}"),
        ));
    }
    if period < MIN_PERIOD {
        return Err(Error::invalid(
            field(),
            format!("{period:e} is below {MIN_PERIOD:e} (k / period would overflow)"),
        ));
    }
    Ok(())
}

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit generator step.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
