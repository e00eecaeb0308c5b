//! Every status code of the C API, called as C would (through the exported functions).

use core::ffi::c_void;
use core::ptr::{null, null_mut};

use dtfel_ffi::DtfelStatus::*;
use dtfel_ffi::*;

/// Memory for one controller (aligned, large enough), as a C caller would provide.
struct Memory {
    buf: Vec<u64>,
}

impl Memory {
    fn new() -> Self {
        assert!(
            dtfel_controller_align() <= 8,
            "u64 storage is aligned enough"
        );
        Self {
            buf: vec![0; dtfel_controller_size().div_ceil(8) + 1],
        }
    }
    fn ptr(&mut self) -> *mut c_void {
        self.buf.as_mut_ptr().cast()
    }
}

struct Cfg {
    taps: Vec<u32>,
    gains: Vec<f64>,
    gamma: Vec<f64>,
    d: Vec<f64>,
    theta: Vec<f64>,
    c: DtfelConfig,
}

fn cfg(law: DtfelLaw, structure: DtfelStructure, p: usize, n: usize) -> Box<Cfg> {
    let mut b = Box::new(Cfg {
        taps: vec![2; p],
        gains: vec![0.5; 2 * p],
        gamma: vec![0.1],
        d: vec![0.25; p],
        theta: vec![0.1; n.max(1)],
        c: DtfelConfig {
            structure: structure as u32,
            law: law as u32,
            channels: p as u32,
            basis: n as u32,
            taps: null(),
            gains: null(),
            gamma_kind: DtfelGammaKind::DtfelGammaScalar as u32,
            gamma: null(),
            alpha: -1.0,
            mu: 1.0,
            d: null(),
            aux: 0,
            theta: null(),
            theta0: null(),
        },
    });
    b.c.taps = b.taps.as_ptr();
    b.c.gains = b.gains.as_ptr();
    b.c.gamma = b.gamma.as_ptr();
    b.c.d = b.d.as_ptr();
    b.c.theta = b.theta.as_ptr();
    b
}

fn init(mem: &mut Memory, c: &DtfelConfig) -> (DtfelStatus, *mut DtfelController) {
    let mut out = null_mut();
    let s = unsafe { dtfel_init(mem.ptr(), dtfel_controller_size(), c, &mut out) };
    (s, out)
}

const NF: DtfelStructure = DtfelStructure::DtfelNormalForm;
const MO: DtfelStructure = DtfelStructure::DtfelMeasuredOutput;

#[test]
fn init_refusals_each_have_their_code() {
    let mut m = Memory::new();
    let ok = cfg(DtfelLaw::DtfelFel, NF, 2, 3);
    let mut out = null_mut();
    unsafe {
        assert_eq!(
            dtfel_init(null_mut(), 1 << 20, &ok.c, &mut out),
            DtfelNullPointer
        );
        assert_eq!(
            dtfel_init(m.ptr(), 1 << 20, null(), &mut out),
            DtfelNullPointer
        );
        assert_eq!(
            dtfel_init(m.ptr(), 16, &ok.c, &mut out),
            DtfelMemoryTooSmall
        );
        let odd = m.ptr().cast::<u8>().add(1).cast();
        assert_eq!(dtfel_init(odd, 1 << 20, &ok.c, &mut out), DtfelMisaligned);
    }
    assert!(out.is_null(), "out untouched on failure");
    assert_eq!(init(&mut m, &ok.c).0, DtfelOk);
    let refuse = |f: &dyn Fn(&mut Cfg), want: DtfelStatus| {
        let mut c = cfg(DtfelLaw::DtfelFel, NF, 2, 3);
        f(&mut c);
        let mut m = Memory::new();
        assert_eq!(init(&mut m, &c.c).0, want);
    };
    refuse(&|c| c.c.structure = 7, DtfelUnknownStructure);
    refuse(&|c| c.c.law = 99, DtfelUnknownLaw);
    refuse(&|c| c.c.gamma_kind = 5, DtfelUnknownGammaKind);
    refuse(&|c| c.c.channels = 0, DtfelCapacity);
    refuse(&|c| c.c.channels = 9, DtfelCapacity);
    refuse(&|c| c.c.basis = 65, DtfelCapacity);
    refuse(&|c| c.taps[0] = 9, DtfelCapacity);
    refuse(&|c| c.taps[1] = 0, DtfelCapacity);
    refuse(&|c| c.c.taps = null(), DtfelNullPointer);
    refuse(&|c| c.c.gains = null(), DtfelNullPointer);
    refuse(&|c| c.gains[3] = f64::NAN, DtfelNonFinite);
    refuse(&|c| c.gains.fill(0.0), DtfelNoFeedback);
    refuse(&|c| c.gamma[0] = -1.0, DtfelNotPositiveDefinite);
    refuse(&|c| c.c.alpha = f64::INFINITY, DtfelNonFinite);
    refuse(
        &|c| {
            c.c.law = DtfelLaw::DtfelNormalizedGradient as u32;
            c.c.mu = 2.5;
        },
        DtfelOutOfRange,
    );
    refuse(
        &|c| c.c.law = DtfelLaw::DtfelAugmentedFel as u32,
        DtfelSingleChannelOnly,
    );
    refuse(
        &|c| {
            c.c.law = DtfelLaw::DtfelOracle as u32;
            c.c.theta = null();
        },
        DtfelNullPointer,
    );
    for law in [
        DtfelLaw::DtfelComposite,
        DtfelLaw::DtfelOracle,
        DtfelLaw::DtfelNormalizedGradient,
        DtfelLaw::DtfelAugmentedFel,
    ] {
        let c = cfg(law, MO, 1, 3);
        let mut m = Memory::new();
        assert_eq!(init(&mut m, &c.c).0, DtfelNeedsNormalForm, "{law:?}");
    }
    // Gamma kinds.
    let mut c = cfg(DtfelLaw::DtfelFel, NF, 1, 2);
    c.c.gamma_kind = DtfelGammaKind::DtfelGammaFull as u32;
    c.gamma = vec![1.0, 0.5, 0.0, 1.0];
    c.c.gamma = c.gamma.as_ptr();
    assert_eq!(init(&mut Memory::new(), &c.c).0, DtfelNotSymmetric);
    c.gamma = vec![1.0, 0.5, 0.5, 1.0];
    c.c.gamma = c.gamma.as_ptr();
    assert_eq!(init(&mut Memory::new(), &c.c).0, DtfelOk);
    c.c.gamma_kind = DtfelGammaKind::DtfelGammaDiagonal as u32;
    c.gamma = vec![1.0, 0.0];
    c.c.gamma = c.gamma.as_ptr();
    assert_eq!(init(&mut Memory::new(), &c.c).0, DtfelNotPositiveDefinite);
    // theta0 outside nothing yet; non-finite theta0.
    let mut c = cfg(DtfelLaw::DtfelFel, NF, 1, 1);
    let t0 = [f64::NAN];
    c.c.theta0 = t0.as_ptr();
    assert_eq!(init(&mut Memory::new(), &c.c).0, DtfelNonFinite);
}

#[test]
fn setters_step_and_report() {
    let mut m = Memory::new();
    let c = cfg(DtfelLaw::DtfelFel, NF, 2, 1);
    let (s, ctl) = init(&mut m, &c.c);
    assert_eq!(s, DtfelOk);
    unsafe {
        // Not initialised / NULL.
        let mut other = Memory::new();
        assert_eq!(dtfel_reset(other.ptr().cast()), DtfelNotInitialized);
        assert_eq!(dtfel_reset(null_mut()), DtfelNullPointer);
        // Safeguards.
        assert_eq!(dtfel_set_leakage(ctl, 1.5), DtfelOutOfRange);
        assert_eq!(dtfel_set_leakage(ctl, 0.01), DtfelOk);
        assert_eq!(dtfel_set_leakage(ctl, -1.0), DtfelOk);
        assert_eq!(dtfel_set_dead_zone(ctl, f64::NAN), DtfelNonFinite);
        assert_eq!(dtfel_set_dead_zone(ctl, 0.5), DtfelOk);
        assert_eq!(dtfel_set_dead_zone(ctl, -1.0), DtfelOk);
        let (lo, hi) = ([1.0], [0.0]);
        assert_eq!(
            dtfel_set_projection(ctl, lo.as_ptr(), hi.as_ptr()),
            DtfelEmptyInterval
        );
        let (lo, hi) = ([0.5], [1.0]);
        assert_eq!(
            dtfel_set_projection(ctl, lo.as_ptr(), hi.as_ptr()),
            DtfelInitialOutsideProjection
        );
        assert_eq!(
            dtfel_set_projection(ctl, lo.as_ptr(), null()),
            DtfelNullPointer
        );
        assert_eq!(dtfel_set_projection(ctl, null(), null()), DtfelOk);
        assert_eq!(dtfel_set_saturation(ctl, 1.0, -1.0), DtfelEmptyInterval);
        assert_eq!(dtfel_set_saturation(ctl, -1.0, 1.0), DtfelOk);
        let (lo, hi) = ([-1.0, -2.0], [1.0, 2.0]);
        assert_eq!(
            dtfel_set_input_limits(ctl, lo.as_ptr(), hi.as_ptr()),
            DtfelConflict
        );
        assert_eq!(dtfel_set_normalization(ctl, 1), DtfelOk);
        let e = [0.1, 0.2];
        assert_eq!(
            dtfel_set_initial_errors(ctl, 0, e.as_ptr(), 2),
            DtfelTooManyInitialErrors
        );
        assert_eq!(
            dtfel_set_initial_errors(ctl, 5, e.as_ptr(), 1),
            DtfelCapacity
        );
        assert_eq!(dtfel_set_initial_errors(ctl, 1, e.as_ptr(), 1), DtfelOk);
        // A step: u_fb = K E with E_2 = [0.1, 1.0] after the push.
        let (out, tgt, prev, known, w) = ([1.0, 1.0], [0.0, 0.0], [0.0; 2], [0.0; 2], [0.0; 2]);
        let input = DtfelInput {
            output: out.as_ptr(),
            target: tgt.as_ptr(),
            preview: prev.as_ptr(),
            known: known.as_ptr(),
            regressor: w.as_ptr(),
        };
        let mut u = [0.0; 2];
        assert_eq!(dtfel_step(ctl, &input, u.as_mut_ptr()), DtfelOk);
        assert_eq!(u, [-0.5, -0.55]);
        let mut r = core::mem::zeroed::<DtfelReport>();
        assert_eq!(dtfel_report(ctl, &mut r), DtfelOk);
        assert_eq!(r.u_fb[..2], [0.5, 0.55]);
        assert_eq!(r.has_e1, 0);
        assert_eq!(dtfel_finish(ctl, out.as_ptr(), tgt.as_ptr()), DtfelOk);
        assert_eq!(dtfel_report(ctl, &mut r), DtfelOk);
        assert_eq!((r.has_e1, r.e1[0], r.e1[1]), (1, 0.5, 0.55));
        let mut theta = [7.0];
        assert_eq!(dtfel_theta_hat(ctl, theta.as_mut_ptr()), DtfelOk);
        assert_eq!(theta, [0.0], "regressor zero: no update");
        assert_eq!(dtfel_step(ctl, null(), u.as_mut_ptr()), DtfelNullPointer);
        assert_eq!(dtfel_reset(ctl), DtfelOk);
    }
    // Per-channel limits on a fresh controller, then the common saturation is refused.
    let mut m = Memory::new();
    let (_, ctl) = init(&mut m, &c.c);
    unsafe {
        let (lo, hi) = ([-1.0, -2.0], [1.0, 2.0]);
        assert_eq!(
            dtfel_set_input_limits(ctl, lo.as_ptr(), hi.as_ptr()),
            DtfelOk
        );
        assert_eq!(dtfel_set_saturation(ctl, -1.0, 1.0), DtfelConflict);
    }
}

#[test]
fn every_status_has_a_message() {
    for s in [
        DtfelOk,
        DtfelNullPointer,
        DtfelMemoryTooSmall,
        DtfelMisaligned,
        DtfelNotInitialized,
        DtfelUnknownStructure,
        DtfelUnknownLaw,
        DtfelUnknownGammaKind,
        DtfelNonFinite,
        DtfelOutOfRange,
        DtfelNotSymmetric,
        DtfelNotPositiveDefinite,
        DtfelEmptyInterval,
        DtfelInitialOutsideProjection,
        DtfelTooManyInitialErrors,
        DtfelNoFeedback,
        DtfelCapacity,
        DtfelLength,
        DtfelNeedsNormalForm,
        DtfelSingleChannelOnly,
        DtfelConflict,
    ] {
        let m = unsafe { core::ffi::CStr::from_ptr(dtfel_status_message(s)) };
        assert!(!m.to_bytes().is_empty(), "{s:?}");
    }
}
