//! The fuzz targets of dtfel (issue 6), shared by the cargo-fuzz entry points
//! (`fuzz_targets/*.rs`) and the stable-toolchain driver (`src/bin/fuzz.rs`).
//!
//! Each target takes arbitrary bytes and returns a small "behaviour
//! signature" (which path the input took), which the stable driver uses as a
//! crude stand-in for coverage feedback. A target panics (an assertion fails)
//! only for a bug: a panic inside the library, or a result that contradicts
//! an independent check.
//!
//! * [`scenario`]: bytes -> the CLI's scenario parse path (its own
//!   `scenario_file.rs`, included verbatim) -> `Scenario::from_spec` -> a run
//!   of at most 200 steps.
//! * [`expr`]: bytes -> `Expr::compile` at orders 0..=3 -> evaluation on
//!   several signal sets, compared with an independent evaluator.
//! * [`spr`]: two lines of coefficients -> `TransferFunction::new` ->
//!   `passivity::analyse`, checked against dense sampling of `Re H`, the
//!   poles, and a recomputed Cholesky check of every certificate.

pub mod reference_eval;
pub mod spr_check;

/// The CLI's own scenario parser, compiled here unchanged.
#[allow(dead_code)]
#[path = "../../crates/dtfel-cli/src/scenario_file.rs"]
pub mod scenario_file;

/// The one item of the CLI's `exit` module that `scenario_file.rs` uses.
pub mod exit {
    /// A usage error (exit status 2 in the CLI).
    pub fn usage(msg: impl Into<String>) -> anyhow::Error {
        anyhow::Error::msg(msg.into())
    }
}

use dtfel::plant::{Expr, Signals, Var};
use dtfel::sim::{NoTrace, Outcome, Scenario};

/// Steps simulated at most per input.
pub const MAX_SIM_STEPS: u64 = 200;

fn hash_str(s: &str) -> u64 {
    // FNV-1a.
    let mut h: u64 = 0xcbf29ce484222325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Strips digits so that signatures group messages by kind, not by value.
fn shape(msg: &str) -> String {
    let mut out = String::new();
    let mut last_digit = false;
    for c in msg.chars().take(80) {
        if c.is_ascii_digit() {
            if !last_digit {
                out.push('#');
            }
            last_digit = true;
        } else {
            out.push(c);
            last_digit = false;
        }
    }
    out
}

// ---------------------------------------------------------------- scenario

/// Target (a): a scenario file, as the CLI reads it.
pub fn scenario(data: &[u8]) -> u64 {
    // The CLI's own checks before parsing (binary data, UTF-8).
    if data.iter().all(|b| b.is_ascii_whitespace()) || data.contains(&0) {
        return 1;
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return 2;
    };
    let mut spec = match scenario_file::parse_spec("fuzz.toml", text) {
        Ok(s) => s,
        Err(e) => {
            let msg = format!("{e:#}");
            check_message("scenario parse", &msg);
            return hash_str(&format!("parse:{}", shape(&msg)));
        }
    };
    // Loading checks an expression reference at every step, so a valid but
    // huge step count is cut to what is simulated (the "too many steps"
    // error stays reachable: counts above the limit are kept).
    if spec.steps <= dtfel::sim::scenario::MAX_STEPS {
        spec.steps = spec.steps.min(MAX_SIM_STEPS);
    }
    // A CSV loader that never touches files: a deterministic series whose
    // length depends on the name (so both "too short" and "long enough" occur).
    let loader = |file: &str, _col: Option<&str>, _header: Option<bool>| -> dtfel::Result<Vec<f64>> {
        if file.is_empty() {
            return Err(dtfel::Error::invalid("reference.file", "empty name"));
        }
        let n = (file.len() * 97) % 400;
        Ok((0..n).map(|i| (i as f64 * 0.1).sin()).collect())
    };
    let mut sc = match Scenario::from_spec(&spec, &loader) {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            check_message("scenario validation", &msg);
            return hash_str(&format!("invalid:{}", shape(&msg)));
        }
    };
    sc.steps = sc.steps.min(MAX_SIM_STEPS);
    match dtfel::sim::run(&sc, &mut NoTrace) {
        Ok(run) => {
            let s = &run.summary;
            assert!(s.steps <= sc.steps, "ran {} steps of {}", s.steps, sc.steps);
            if s.outcome == Outcome::Completed {
                assert!(
                    s.rms_error.is_finite() && s.max_abs_error.is_finite(),
                    "completed run with non-finite error summary: {s:?}"
                );
                assert!(
                    s.theta_hat_final.iter().all(|v| v.is_finite()),
                    "completed run with non-finite theta_hat: {s:?}"
                );
            }
            hash_str(&format!(
                "run:{:?}:{}:{}",
                s.outcome,
                sc.controller.law.name(),
                run.info.monitor
            ))
        }
        Err(e) => {
            let msg = e.to_string();
            check_message("simulation", &msg);
            hash_str(&format!("runerr:{}", shape(&msg)))
        }
    }
}

/// An error message must be short, one-line-ish and not a panic.
fn check_message(what: &str, msg: &str) {
    assert!(!msg.is_empty(), "{what}: empty error message");
    assert!(
        !msg.contains("panicked"),
        "{what}: error message mentions a panic: {msg}"
    );
}

// ---------------------------------------------------------------- expr

struct Sig {
    x: [f64; 4],
    y: f64,
    u: f64,
    k: f64,
}

impl Signals for Sig {
    fn x(&self, i: usize) -> f64 {
        self.x[(i - 1) % 4]
    }
    fn y_past(&self, j: usize) -> f64 {
        self.y * j as f64
    }
    fn u_past(&self, j: usize) -> f64 {
        self.u / j as f64
    }
    fn k(&self) -> f64 {
        self.k
    }
}

const SIGNAL_SETS: [Sig; 5] = [
    Sig {
        x: [0.0; 4],
        y: 0.0,
        u: 0.0,
        k: 0.0,
    },
    Sig {
        x: [0.5, -1.25, 2.0, 3.5],
        y: 0.3,
        u: -0.7,
        k: 7.0,
    },
    Sig {
        x: [1e300, -1e-300, 1e154, -2.0],
        y: -1e200,
        u: 1e-310,
        k: 1e15,
    },
    Sig {
        x: [f64::NAN, f64::INFINITY, -0.0, 1.0],
        y: f64::NEG_INFINITY,
        u: f64::NAN,
        k: 3.0,
    },
    Sig {
        x: [-3.0, 0.25, -0.5, 1e-3],
        y: 2.5,
        u: 4.0,
        k: 123456.0,
    },
];

/// Target (b): the expression compiler and evaluator.
pub fn expr(data: &[u8]) -> u64 {
    let Ok(text) = std::str::from_utf8(data) else {
        return 2;
    };
    let mut sig = String::new();
    for order in 0..=3usize {
        let compiled = if order == 0 {
            Expr::compile_in_k("reference.expr", text)
        } else {
            Expr::compile("plant.known", text, order)
        };
        match compiled {
            Err(e) => {
                let msg = e.to_string();
                check_message("expression", &msg);
                assert!(
                    msg.starts_with(if order == 0 {
                        "reference.expr: "
                    } else {
                        "plant.known: "
                    }),
                    "expression error does not name the field: {msg}"
                );
                // Every syntax error carries a position; only the name-count
                // limit and the empty expression have none.
                assert!(
                    msg.contains("position")
                        || msg.contains("variables (at most")
                        || msg.contains("empty expression"),
                    "expression error without a position for {text:?}: {msg}"
                );
                sig.push_str(&shape(&msg));
            }
            Ok(ex) => {
                for v in ex.vars() {
                    match *v {
                        Var::X(i) => assert!(
                            i >= 1 && i <= order,
                            "x{i} accepted at order {order} in {text:?}"
                        ),
                        Var::Y(j) | Var::U(j) => assert!(
                            order > 0 && (1..=dtfel::plant::expr::MAX_LAG).contains(&j),
                            "lag {j} accepted at order {order} in {text:?}"
                        ),
                        Var::K => {}
                    }
                }
                assert!(ex.vars().len() <= dtfel::plant::expr::MAX_VARS);
                for (si, s) in SIGNAL_SETS.iter().enumerate() {
                    let got = ex.eval(s);
                    let want = match reference_eval::eval(text, order, s) {
                        Ok(w) => w,
                        Err(reference_eval::NoValue::TooDeep) => continue,
                        Err(reference_eval::NoValue::Rejected) => {
                            panic!("reference evaluator rejects {text:?}, which compiled")
                        }
                    };
                    // Compare only where the reference is trustworthy: both
                    // finite and moderate (different association orders may
                    // round differently), or both NaN, or the same infinity.
                    if si != 2 && si != 3 {
                        assert!(
                            same_value(got, want),
                            "{text:?} at order {order}, signals {si}: exmex gives {got}, \
                             the reference evaluator {want}"
                        );
                    }
                }
                sig.push_str(&format!("ok{order}:{}", ex.vars().len().min(3)));
            }
        }
        sig.push('|');
    }
    hash_str(&sig)
}

fn same_value(a: f64, b: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        // NaN against a huge value can come from inf - inf in one order only.
        return (a.is_nan() && b.is_nan()) || a.abs() > 1e100 || b.abs() > 1e100;
    }
    if a.is_infinite() || b.is_infinite() {
        return a == b || a.abs() > 1e100 && b.abs() > 1e100;
    }
    let scale = a.abs().max(b.abs());
    if scale > 1e100 || scale < 1e-100 {
        return true;
    }
    (a - b).abs() <= 1e-9 * scale + 1e-12
}

// ---------------------------------------------------------------- spr

/// Target (c): PR/SPR analysis of `num / den` given as two lines of numbers.
pub fn spr(data: &[u8]) -> u64 {
    let text = String::from_utf8_lossy(data);
    let mut lines = text.lines();
    let (Some(l1), Some(l2)) = (lines.next(), lines.next()) else {
        return 1;
    };
    let (Some(num), Some(den)) = (spr_check::numbers(l1), spr_check::numbers(l2)) else {
        return 2;
    };
    if num.len() > 42 || den.len() > 42 {
        return 3;
    }
    spr_check::check(&num, &den)
}
