//! # dtfel-ffi
//!
//! A C API over `dtfel-core`'s regressor-form controller (docs/embedded.md): every
//! law and safeguard, fixed capacity ([`DTFEL_MAX_CHANNELS`] channels,
//! [`DTFEL_MAX_TAPS`] taps, [`DTFEL_MAX_BASIS`] basis functions), no allocator: the
//! caller provides the controller's memory ([`dtfel_controller_size`],
//! [`dtfel_controller_align`]). The header `include/dtfel.h` is generated from this
//! file by cbindgen.
//!
//! Use: `dtfel_init` (configure; every refusal of the Rust API is a [`DtfelStatus`]),
//! the `dtfel_set_*` safeguards (each resets the controller), then per sample
//! `dtfel_step`, `dtfel_report`, `dtfel_theta_hat`; `dtfel_finish` after the last
//! sample, `dtfel_reset` to start again.
//!
//! Built without the default `std` feature (and with the `ffi` profile, `panic =
//! "abort"`) the library is `no_std`: it needs nothing but `memcpy`/`memset`-like
//! compiler intrinsics and the C math library (`sqrt`).

#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
// Every function here is called from C with raw pointers; each one's contract is in
// its doc comment and the header.
#![allow(clippy::missing_safety_doc)]

use core::ffi::{c_char, c_void};
use core::mem::{align_of, size_of};

use dtfel_core::{
    CoreError, ErrorStructure, RegressorController, RegressorGain, RegressorInput, RegressorLaw,
    Safeguards,
};

/// Most channels `p`.
pub const DTFEL_MAX_CHANNELS: usize = 8;
/// Most error taps per channel `m_i`.
pub const DTFEL_MAX_TAPS: usize = 8;
/// Most basis functions `n`.
pub const DTFEL_MAX_BASIS: usize = 64;

const P: usize = DTFEL_MAX_CHANNELS;
const M: usize = DTFEL_MAX_TAPS;
const N: usize = DTFEL_MAX_BASIS;

/// The result of every call: 0 is success, each other value one refusal.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DtfelStatus {
    /// Success.
    DtfelOk = 0,
    /// A required pointer is NULL.
    DtfelNullPointer = 1,
    /// The memory given to `dtfel_init` is smaller than `dtfel_controller_size()`.
    DtfelMemoryTooSmall = 2,
    /// The memory given to `dtfel_init` is not aligned to `dtfel_controller_align()`.
    DtfelMisaligned = 3,
    /// The controller was not initialised by `dtfel_init` (or its memory was overwritten).
    DtfelNotInitialized = 4,
    /// `structure` is not one of `DtfelStructure`.
    DtfelUnknownStructure = 5,
    /// `law` is not one of `DtfelLaw`.
    DtfelUnknownLaw = 6,
    /// `gamma_kind` is not one of `DtfelGammaKind`.
    DtfelUnknownGammaKind = 7,
    /// A value is NaN or infinite where a finite number is required.
    DtfelNonFinite = 8,
    /// A number lies outside its admissible range (`mu` in (0, 2), leakage in [0, 1), dead zone >= 0).
    DtfelOutOfRange = 9,
    /// A full Gamma is not symmetric.
    DtfelNotSymmetric = 10,
    /// Gamma is not positive definite.
    DtfelNotPositiveDefinite = 11,
    /// Projection bounds or input limits with a lower bound above the upper one (or NaN).
    DtfelEmptyInterval = 12,
    /// `theta0` lies outside the projection box.
    DtfelInitialOutsideProjection = 13,
    /// More initial errors than `m_i - 1`.
    DtfelTooManyInitialErrors = 14,
    /// All gains zero with a law that learns only from `K E` (fel, inverse-model, augmented-fel).
    DtfelNoFeedback = 15,
    /// More channels, taps or basis functions than the capacity (or no channel / no tap).
    DtfelCapacity = 16,
    /// A length does not match (e.g. a full Gamma of the wrong size).
    DtfelLength = 17,
    /// The law needs normal-form channels (composite, oracle, normalized-gradient, augmented-fel).
    DtfelNeedsNormalForm = 18,
    /// The law takes one channel only (augmented-fel).
    DtfelSingleChannelOnly = 19,
    /// Two settings that cannot both be given (a common saturation and per-channel input limits).
    DtfelConflict = 20,
}

use DtfelStatus::*;

impl From<CoreError> for DtfelStatus {
    fn from(e: CoreError) -> Self {
        match e {
            CoreError::NonFinite { .. } => DtfelNonFinite,
            CoreError::OutOfRange { .. } => DtfelOutOfRange,
            CoreError::NotSymmetric { .. } => DtfelNotSymmetric,
            CoreError::NotPositiveDefinite { .. } => DtfelNotPositiveDefinite,
            CoreError::EmptyInterval { .. } => DtfelEmptyInterval,
            CoreError::InitialOutsideProjection { .. } => DtfelInitialOutsideProjection,
            CoreError::TooManyInitialErrors { .. } => DtfelTooManyInitialErrors,
            CoreError::NoFeedback => DtfelNoFeedback,
            CoreError::Capacity { .. } => DtfelCapacity,
            CoreError::Length { .. } => DtfelLength,
            CoreError::NeedsNormalForm { .. } => DtfelNeedsNormalForm,
            CoreError::SingleChannelOnly { .. } => DtfelSingleChannelOnly,
            CoreError::Conflict { .. } => DtfelConflict,
        }
    }
}

/// Which error states the controller keeps.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DtfelStructure {
    /// Normal-form channels: `output` is `x_n,i(k) = y_i(k+n_i-1)`, `target` `x_d,i(k+n_i-1)`.
    DtfelNormalForm = 0,
    /// Measured outputs (discrete and continuous plants): `output` is `y_i(k)`, `target` `r_i(k)`.
    DtfelMeasuredOutput = 1,
}

/// The adaptation law (docs/embedded.md and the core's `RegressorLaw`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DtfelLaw {
    /// `fel`: `u_ad = alpha G u_fb`, `theta^ += Gamma Phi^T u_fb`.
    DtfelFel = 0,
    /// `inverse-model`: fel's update, `u_ad = 0` (regressor evaluated on the reference).
    DtfelInverseModel = 1,
    /// `fixed`: no update.
    DtfelFixed = 2,
    /// `composite`: `e1 = u_fb + D v`; `aux != 0` adds `alpha G e1(k-1)`.
    DtfelComposite = 3,
    /// `oracle` (analysis only; needs the true `theta`).
    DtfelOracle = 4,
    /// `normalized-gradient`: `mu Phi^T v / (1 + |W|_F^2)`.
    DtfelNormalizedGradient = 5,
    /// `augmented-fel` (one channel).
    DtfelAugmentedFel = 6,
}

/// How `gamma` is given in [`DtfelConfig`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DtfelGammaKind {
    /// `Gamma = gamma[0] I` (one value).
    DtfelGammaScalar = 0,
    /// `Gamma = diag(gamma[0..n])`.
    DtfelGammaDiagonal = 1,
    /// A full symmetric positive definite `n x n` matrix, row-major (`n * n` values).
    DtfelGammaFull = 2,
}

/// The controller's configuration for [`dtfel_init`]. Pointers are read during the
/// call only; a NULL optional pointer means zeros.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct DtfelConfig {
    /// A `DtfelStructure` value.
    pub structure: u32,
    /// A `DtfelLaw` value.
    pub law: u32,
    /// Number of channels `p` (1 ..= 8).
    pub channels: u32,
    /// Number of basis functions `n` (0 ..= 64).
    pub basis: u32,
    /// `taps[i] = m_i` (1 ..= 8), `channels` values.
    pub taps: *const u32,
    /// The gains `K_1, K_2, ...` concatenated (`sum m_i` values), each `K1` (oldest sample) first.
    pub gains: *const f64,
    /// A `DtfelGammaKind` value.
    pub gamma_kind: u32,
    /// Gamma: 1, `n` or `n * n` values by `gamma_kind`.
    pub gamma: *const f64,
    /// `alpha` of fel, oracle and composite's auxiliary term.
    pub alpha: f64,
    /// `mu` of normalized-gradient and augmented-fel.
    pub mu: f64,
    /// Feedthrough `d_i` per channel (composite, oracle; `channels` values).
    pub d: *const f64,
    /// Non-zero: composite's auxiliary term `alpha G e1(k-1)` is on.
    pub aux: i32,
    /// The true parameters (oracle only; `n` values).
    pub theta: *const f64,
    /// `theta^(0)` (`n` values; NULL: zeros).
    pub theta0: *const f64,
}

/// One sample's input to [`dtfel_step`] (pointers read during the call only).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct DtfelInput {
    /// `p` values: `x_n,i(k)` (normal form) or `y_i(k)`.
    pub output: *const f64,
    /// `p` values: `x_d,i(k+n_i-1)` (normal form) or `r_i(k)`.
    pub target: *const f64,
    /// `p` values: `x_d,i(k+n_i)` (normal form) or NULL (zeros).
    pub preview: *const f64,
    /// `p` values: `-f0_i(k)` (normal form) or `kappa_i(k)`; NULL: zeros.
    pub known: *const f64,
    /// `p * n` values, row-major: `W(k)` (`-phi_i(k)^T` for the normal form); NULL if `n = 0`.
    pub regressor: *const f64,
}

/// The trace values of the latest step (first `p` entries of each array valid).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct DtfelReport {
    /// The time index `k`.
    pub k: u64,
    /// The newest error of each channel.
    pub e: [f64; DTFEL_MAX_CHANNELS],
    /// `u_i(k)` applied (after the input limits).
    pub u: [f64; DTFEL_MAX_CHANNELS],
    /// `u_i(k)` before the input limits.
    pub u_unsaturated: [f64; DTFEL_MAX_CHANNELS],
    /// `u_ff,i = known_i + W_i theta^`.
    pub u_ff: [f64; DTFEL_MAX_CHANNELS],
    /// `u_fb,i = K_i E_i`.
    pub u_fb: [f64; DTFEL_MAX_CHANNELS],
    /// `u_ad,i`.
    pub u_ad: [f64; DTFEL_MAX_CHANNELS],
    /// `G = W Gamma W^T` (zero where the law and normalisation do not use it).
    pub g: [[f64; DTFEL_MAX_CHANNELS]; DTFEL_MAX_CHANNELS],
    /// `e1` of the update just made (valid if `has_e1`).
    pub e1: [f64; DTFEL_MAX_CHANNELS],
    /// `v` used by the update just made (valid if `has_v`).
    pub v: [f64; DTFEL_MAX_CHANNELS],
    /// Norm of the error vector that drove the update just made (valid if `has_signal`).
    pub signal: f64,
    /// 1 if `e1` is valid.
    pub has_e1: i32,
    /// 1 if `v` is valid.
    pub has_v: i32,
    /// 1 if an update was made or frozen (`signal` valid).
    pub has_signal: i32,
    /// 1 if the dead zone froze the update just made.
    pub frozen: i32,
}

/// The controller in caller-provided memory (opaque to C: not `repr(C)`).
pub struct DtfelController {
    magic: u64,
    ctl: RegressorController<P, M, N>,
    input: RegressorInput<P, N>,
}

const MAGIC: u64 = 0x6474_6665_6c5f_7631; // "dtfel_v1"

/// Bytes of memory a controller needs.
#[unsafe(no_mangle)]
pub extern "C" fn dtfel_controller_size() -> usize {
    size_of::<DtfelController>()
}

/// Alignment (bytes) the controller's memory needs.
#[unsafe(no_mangle)]
pub extern "C" fn dtfel_controller_align() -> usize {
    align_of::<DtfelController>()
}

/// A static, NUL-terminated description of a status code.
#[unsafe(no_mangle)]
pub extern "C" fn dtfel_status_message(status: DtfelStatus) -> *const c_char {
    let s: &'static [u8] = match status {
        DtfelOk => b"ok\0",
        DtfelNullPointer => b"a required pointer is NULL\0",
        DtfelMemoryTooSmall => b"memory smaller than dtfel_controller_size()\0",
        DtfelMisaligned => b"memory not aligned to dtfel_controller_align()\0",
        DtfelNotInitialized => b"controller not initialised by dtfel_init\0",
        DtfelUnknownStructure => b"structure: not a DtfelStructure value\0",
        DtfelUnknownLaw => b"law: not a DtfelLaw value\0",
        DtfelUnknownGammaKind => b"gamma_kind: not a DtfelGammaKind value\0",
        DtfelNonFinite => b"a value is not a finite number\0",
        DtfelOutOfRange => b"a number outside its admissible range\0",
        DtfelNotSymmetric => b"gamma: not symmetric\0",
        DtfelNotPositiveDefinite => b"gamma: not positive definite\0",
        DtfelEmptyInterval => b"a lower bound above its upper bound\0",
        DtfelInitialOutsideProjection => b"theta0: outside the projection bounds\0",
        DtfelTooManyInitialErrors => b"initial errors: more than m_i - 1\0",
        DtfelNoFeedback => b"gains: all zero, the law learns from K E and would never adapt\0",
        DtfelCapacity => b"more channels, taps or basis functions than supported, or none\0",
        DtfelLength => b"a list has the wrong length\0",
        DtfelNeedsNormalForm => b"law: needs normal-form channels (it uses v)\0",
        DtfelSingleChannelOnly => b"law: defined for one channel only\0",
        DtfelConflict => b"u_limits: a common saturation and per-channel limits together\0",
    };
    s.as_ptr().cast()
}

/// # Safety
/// `p` is NULL or points to `len` readable values.
unsafe fn slice<'a, T>(p: *const T, len: usize) -> Option<&'a [T]> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the caller's contract.
        Some(unsafe { core::slice::from_raw_parts(p, len) })
    }
}

/// The controller behind `ctl`, if initialised.
///
/// # Safety
/// `ctl` is NULL or points to memory given to `dtfel_init`.
unsafe fn get<'a>(ctl: *mut DtfelController) -> Result<&'a mut DtfelController, DtfelStatus> {
    if ctl.is_null() {
        return Err(DtfelNullPointer);
    }
    // SAFETY: by contract `ctl` points to memory given to `dtfel_init`; the magic
    // word catches memory that was not, or was overwritten.
    let c = unsafe { &mut *ctl };
    if c.magic != MAGIC {
        return Err(DtfelNotInitialized);
    }
    Ok(c)
}

fn status(r: Result<(), DtfelStatus>) -> DtfelStatus {
    match r {
        Ok(()) => DtfelOk,
        Err(e) => e,
    }
}

fn build(cfg: &DtfelConfig) -> Result<RegressorController<P, M, N>, DtfelStatus> {
    let structure = match cfg.structure {
        0 => ErrorStructure::NormalForm,
        1 => ErrorStructure::MeasuredOutput,
        _ => return Err(DtfelUnknownStructure),
    };
    let (p, n) = (cfg.channels as usize, cfg.basis as usize);
    if p == 0 || p > P || n > N {
        return Err(DtfelCapacity);
    }
    // SAFETY (all slices below): the caller's contract in `DtfelConfig`.
    let taps = unsafe { slice(cfg.taps, p) }.ok_or(DtfelNullPointer)?;
    let total: usize = taps.iter().map(|m| *m as usize).sum();
    if taps.iter().any(|m| *m as usize > M || *m == 0) {
        return Err(DtfelCapacity);
    }
    let all = unsafe { slice(cfg.gains, total) }.ok_or(DtfelNullPointer)?;
    let mut rows: [&[f64]; P] = [&[]; P];
    let mut at = 0;
    for (i, m) in taps.iter().enumerate() {
        rows[i] = &all[at..at + *m as usize];
        at += *m as usize;
    }
    let gamma = match cfg.gamma_kind {
        0 => {
            let g = unsafe { slice(cfg.gamma, 1) }.ok_or(DtfelNullPointer)?;
            RegressorGain::scalar(n, g[0])?
        }
        1 => RegressorGain::diagonal(unsafe { slice(cfg.gamma, n) }.ok_or(DtfelNullPointer)?)?,
        2 => RegressorGain::full(
            n,
            unsafe { slice(cfg.gamma, n * n) }.ok_or(DtfelNullPointer)?,
        )?,
        _ => return Err(DtfelUnknownGammaKind),
    };
    let mut d = [0.0; P];
    if let Some(x) = unsafe { slice(cfg.d, p) } {
        d[..p].copy_from_slice(x);
    }
    let law = match cfg.law {
        0 => RegressorLaw::Fel { alpha: cfg.alpha },
        1 => RegressorLaw::InverseModel,
        2 => RegressorLaw::Fixed,
        3 => RegressorLaw::Composite {
            d,
            aux: (cfg.aux != 0).then_some(cfg.alpha),
        },
        4 => {
            let mut theta = [0.0; N];
            theta[..n].copy_from_slice(unsafe { slice(cfg.theta, n) }.ok_or(DtfelNullPointer)?);
            RegressorLaw::Oracle {
                alpha: cfg.alpha,
                d,
                theta,
            }
        }
        5 => RegressorLaw::NormalizedGradient { mu: cfg.mu },
        6 => RegressorLaw::AugmentedFel { mu: cfg.mu },
        _ => return Err(DtfelUnknownLaw),
    };
    let mut c = RegressorController::new(structure, &rows[..p], gamma, law)?;
    if let Some(t0) = unsafe { slice(cfg.theta0, n) } {
        c.set_theta0(t0)?;
    }
    Ok(c)
}

/// Build a controller from `config` into `memory` (`size` bytes, aligned to
/// [`dtfel_controller_align`]) and set `*out` to it (on success only). Nothing is
/// allocated; the memory stays the caller's (no destructor is needed: drop it when done).
///
/// # Safety
/// `memory` points to `size` writable bytes; `config` and its pointers as documented on
/// [`DtfelConfig`]; `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_init(
    memory: *mut c_void,
    size: usize,
    config: *const DtfelConfig,
    out: *mut *mut DtfelController,
) -> DtfelStatus {
    if memory.is_null() || config.is_null() || out.is_null() {
        return DtfelNullPointer;
    }
    if size < size_of::<DtfelController>() {
        return DtfelMemoryTooSmall;
    }
    if (memory as usize) % align_of::<DtfelController>() != 0 {
        return DtfelMisaligned;
    }
    // SAFETY: non-null, the caller's contract.
    let cfg = unsafe { &*config };
    match build(cfg) {
        Ok(ctl) => {
            let p = memory.cast::<DtfelController>();
            // SAFETY: `p` is aligned and points to enough writable bytes (checked above).
            unsafe {
                p.write(DtfelController {
                    magic: MAGIC,
                    ctl,
                    input: RegressorInput::zeros(),
                });
                *out = p;
            }
            DtfelOk
        }
        Err(e) => e,
    }
}

/// Normalisation on (`on != 0`) or off: updates divided by `1 + trace G`. Resets.
///
/// # Safety
/// `ctl` is NULL or a controller from [`dtfel_init`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_normalization(
    ctl: *mut DtfelController,
    on: i32,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let s = c.ctl.safeguards().with_normalization(on != 0);
        Ok(c.ctl.set_safeguards(s)?)
    })())
}

/// Leakage `sigma` in `[0, 1)` towards `theta0` (a negative value turns it off). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_leakage(ctl: *mut DtfelController, sigma: f64) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let s = rebuild(c.ctl.safeguards(), |s| {
            if sigma < 0.0 {
                Ok(without_leakage(s))
            } else {
                s.with_leakage(sigma)
            }
        })?;
        Ok(c.ctl.set_safeguards(s)?)
    })())
}

/// Projection of `theta^` onto `lo <= theta^ <= hi` (`n` values each; NULL `lo` turns it off). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`]; `lo`, `hi` point to `n` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_projection(
    ctl: *mut DtfelController,
    lo: *const f64,
    hi: *const f64,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let n = c.ctl.basis_len();
        let s = match (unsafe { slice(lo, n) }, unsafe { slice(hi, n) }) {
            (None, _) => without_projection(c.ctl.safeguards()),
            (Some(_), None) => return Err(DtfelNullPointer),
            (Some(l), Some(h)) => {
                let (mut a, mut b) = ([f64::NEG_INFINITY; N], [f64::INFINITY; N]);
                a[..n].copy_from_slice(l);
                b[..n].copy_from_slice(h);
                c.ctl.safeguards().with_projection(a, b)?
            }
        };
        Ok(c.ctl.set_safeguards(s)?)
    })())
}

/// Dead zone of width `delta >= 0` on the Euclidean norm of the law's error vector
/// (a negative value turns it off). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_dead_zone(ctl: *mut DtfelController, delta: f64) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let s = rebuild(c.ctl.safeguards(), |s| {
            if delta < 0.0 {
                Ok(without_dead_zone(s))
            } else {
                s.with_dead_zone(delta)
            }
        })?;
        Ok(c.ctl.set_safeguards(s)?)
    })())
}

/// Clamp every channel's input to `[lo, hi]` (refused with per-channel limits set). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_saturation(
    ctl: *mut DtfelController,
    lo: f64,
    hi: f64,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let s = c.ctl.safeguards().with_saturation(lo, hi)?;
        Ok(c.ctl.set_safeguards(s)?)
    })())
}

/// Clamp channel `i`'s input to `[lo[i], hi[i]]` (`p` values each; refused with a common
/// saturation set). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`]; `lo`, `hi` point to `p` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_input_limits(
    ctl: *mut DtfelController,
    lo: *const f64,
    hi: *const f64,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let p = c.ctl.channels();
        let l = unsafe { slice(lo, p) }.ok_or(DtfelNullPointer)?;
        let h = unsafe { slice(hi, p) }.ok_or(DtfelNullPointer)?;
        Ok(c.ctl.set_input_limits(l, h)?)
    })())
}

/// Channel `channel`'s errors known before the first sample (`count <= m_i - 1`,
/// oldest first). Resets.
///
/// # Safety
/// As [`dtfel_set_normalization`]; `errors` points to `count` values (may be NULL if 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_set_initial_errors(
    ctl: *mut DtfelController,
    channel: u32,
    errors: *const f64,
    count: u32,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let e = if count == 0 {
            &[][..]
        } else {
            unsafe { slice(errors, count as usize) }.ok_or(DtfelNullPointer)?
        };
        Ok(c.ctl.set_initial_errors(channel as usize, e)?)
    })())
}

/// Back to time 0 (error states, `theta^ = theta0`, the law's memory).
///
/// # Safety
/// As [`dtfel_set_normalization`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_reset(ctl: *mut DtfelController) -> DtfelStatus {
    status((|| {
        unsafe { get(ctl) }?.ctl.reset();
        Ok(())
    })())
}

/// Copy one sample's pointers into the controller's input buffer.
///
/// # Safety
/// `input`'s pointers as documented on [`DtfelInput`].
unsafe fn fill(c: &mut DtfelController, input: &DtfelInput) -> Result<(), DtfelStatus> {
    let (p, n) = (c.ctl.channels(), c.ctl.basis_len());
    let b = &mut c.input;
    let out = unsafe { slice(input.output, p) }.ok_or(DtfelNullPointer)?;
    let tgt = unsafe { slice(input.target, p) }.ok_or(DtfelNullPointer)?;
    b.output[..p].copy_from_slice(out);
    b.target[..p].copy_from_slice(tgt);
    match unsafe { slice(input.preview, p) } {
        Some(x) => b.preview[..p].copy_from_slice(x),
        None => b.preview[..p].fill(0.0),
    }
    match unsafe { slice(input.known, p) } {
        Some(x) => b.known[..p].copy_from_slice(x),
        None => b.known[..p].fill(0.0),
    }
    if n > 0 {
        let w = unsafe { slice(input.regressor, p * n) }.ok_or(DtfelNullPointer)?;
        for i in 0..p {
            b.regressor[i][..n].copy_from_slice(&w[i * n..(i + 1) * n]);
        }
    }
    Ok(())
}

/// One sample: complete the pending update, push the errors, compute `u(k)` into
/// `u` (`p` values). Non-finite inputs are not refused: they propagate into `u`.
///
/// # Safety
/// As [`dtfel_set_normalization`]; `input` as documented on [`DtfelInput`]; `u` points to `p` writable values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_step(
    ctl: *mut DtfelController,
    input: *const DtfelInput,
    u: *mut f64,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        if input.is_null() || u.is_null() {
            return Err(DtfelNullPointer);
        }
        unsafe { fill(c, &*input) }?;
        let p = c.ctl.channels();
        let r = c.ctl.step(&c.input);
        // SAFETY: `u` points to `p` writable values by contract.
        unsafe { core::ptr::copy_nonoverlapping(r.as_ptr(), u, p) };
        Ok(())
    })())
}

/// Complete the last update from the next sample's `output` and `target` (`p` values
/// each) without a new control (after the last `dtfel_step`).
///
/// # Safety
/// As [`dtfel_set_normalization`]; `output`, `target` point to `p` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_finish(
    ctl: *mut DtfelController,
    output: *const f64,
    target: *const f64,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let p = c.ctl.channels();
        let o = unsafe { slice(output, p) }.ok_or(DtfelNullPointer)?;
        let t = unsafe { slice(target, p) }.ok_or(DtfelNullPointer)?;
        c.ctl.finish(o, t);
        Ok(())
    })())
}

/// The report of the latest step into `*out`.
///
/// # Safety
/// As [`dtfel_set_normalization`]; `out` is writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_report(
    ctl: *mut DtfelController,
    out: *mut DtfelReport,
) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        if out.is_null() {
            return Err(DtfelNullPointer);
        }
        let r = c.ctl.report();
        let rep = DtfelReport {
            k: r.k,
            e: r.e,
            u: r.u,
            u_unsaturated: r.u_unsaturated,
            u_ff: r.u_ff,
            u_fb: r.u_fb,
            u_ad: r.u_ad,
            g: r.g,
            e1: r.e1.unwrap_or([0.0; P]),
            v: r.v.unwrap_or([0.0; P]),
            signal: r.signal.unwrap_or(0.0),
            has_e1: r.e1.is_some() as i32,
            has_v: r.v.is_some() as i32,
            has_signal: r.signal.is_some() as i32,
            frozen: r.frozen as i32,
        };
        // SAFETY: non-null and writable by contract.
        unsafe { out.write(rep) };
        Ok(())
    })())
}

/// The current estimate `theta^` into `out` (`n` values).
///
/// # Safety
/// As [`dtfel_set_normalization`]; `out` points to `n` writable values (may be NULL if `n = 0`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dtfel_theta_hat(ctl: *mut DtfelController, out: *mut f64) -> DtfelStatus {
    status((|| {
        let c = unsafe { get(ctl) }?;
        let t = c.ctl.theta_hat();
        if t.is_empty() {
            return Ok(());
        }
        if out.is_null() {
            return Err(DtfelNullPointer);
        }
        // SAFETY: `out` points to `n` writable values by contract.
        unsafe { core::ptr::copy_nonoverlapping(t.as_ptr(), out, t.len()) };
        Ok(())
    })())
}

/// The same safeguards with one option replaced (the core's builder only adds).
fn rebuild(
    s: &Safeguards<N>,
    f: impl FnOnce(Safeguards<N>) -> Result<Safeguards<N>, CoreError>,
) -> Result<Safeguards<N>, DtfelStatus> {
    Ok(f(*s)?)
}

fn base(s: &Safeguards<N>, keep_leak: bool, keep_proj: bool, keep_dz: bool) -> Safeguards<N> {
    let mut t = Safeguards::new().with_normalization(s.normalize());
    // Each value was accepted once, so re-adding it cannot fail; a failure keeps the option off.
    if let (true, Some(x)) = (keep_leak, s.leakage()) {
        t = t.with_leakage(x).unwrap_or(t);
    }
    if let (true, Some((lo, hi))) = (keep_proj, s.projection()) {
        t = t.with_projection(*lo, *hi).unwrap_or(t);
    }
    if let (true, Some(x)) = (keep_dz, s.dead_zone()) {
        t = t.with_dead_zone(x).unwrap_or(t);
    }
    if let Some((lo, hi)) = s.saturation() {
        t = t.with_saturation(lo, hi).unwrap_or(t);
    }
    t
}

fn without_leakage(s: Safeguards<N>) -> Safeguards<N> {
    base(&s, false, true, true)
}

fn without_projection(s: &Safeguards<N>) -> Safeguards<N> {
    base(s, true, false, true)
}

fn without_dead_zone(s: Safeguards<N>) -> Safeguards<N> {
    base(&s, true, true, false)
}

#[cfg(not(feature = "std"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo<'_>) -> ! {
    // Nothing in the library panics on any input (every refusal is a status); should
    // one slip in, stop rather than unwind into C.
    loop {}
}

/// The precompiled `core` of stable Rust is built for unwinding, so its objects name
/// the unwinding personality routine; with `panic = "abort"` nothing ever unwinds,
/// and this empty definition only satisfies the C linker.
#[cfg(not(feature = "std"))]
#[unsafe(no_mangle)]
extern "C" fn rust_eh_personality() {}
