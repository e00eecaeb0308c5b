//! examples/c/s1.c, built by its Makefile with the system `cc` against the static
//! library of this build, prints `u(k)` for 10^4 steps: each value must equal the
//! Rust core's single-channel `Controller` bit for bit, for every law, with and
//! without the safeguards.

use std::path::{Path, PathBuf};
use std::process::Command;

use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, Fel, Fixed, InverseModel, Law,
    NormalizedGradient, Safeguards, Sample, StepInput, Update,
};

const STEPS: u64 = 10_000;

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `libdtfel_ffi.a` of the build that made this test binary (the lib target is built
/// with all its crate types next to the test).
fn static_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let mut found: Vec<PathBuf> = [deps, deps.parent().unwrap()]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).into_iter().flatten().flatten())
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("libdtfel_ffi") && n.ends_with(".a"))
        })
        .collect();
    found.sort_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok());
    found.pop().expect("libdtfel_ffi.a next to the test binary")
}

/// Builds the example once into a temporary directory; returns the binary.
fn build_example() -> PathBuf {
    static BIN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BIN.get_or_init(|| {
        let out = std::env::temp_dir().join(format!("dtfel-c-example-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        let lib = static_library();
        // The library of a test build has the `std` feature: it needs the C runtime's
        // thread and dynamic-loading libraries too (the no_std one needs only -lm).
        let status = Command::new("make")
            .arg("-s")
            .arg("-C")
            .arg(root().join("examples/c"))
            .arg(format!("LIB={}", lib.display()))
            .arg(format!("OUT={}", out.display()))
            .arg("LDLIBS=-lm -lpthread -ldl -lgcc_s")
            .status()
            .expect("make (and the system cc) must be installed to build examples/c");
        assert!(status.success(), "building examples/c failed");
        out.join("s1")
    })
    .clone()
}

/// The oracle law through the core's open `Law` trait (the simulator's formula).
#[derive(Clone, Copy)]
struct Oracle {
    e1: f64,
}

impl Law<2, 1> for Oracle {
    fn control(&mut self, s: &Sample<'_, 2, 1>) -> f64 {
        let (alpha, d, theta) = (-1.0, 0.25, SVector::from([0.1]));
        let tilde = s.theta_hat - theta;
        self.e1 = (s.feedback - d * s.phi.dot(&tilde)) / (1.0 - alpha * d * s.g);
        alpha * s.g * self.e1
    }
    fn learn(&mut self, s: &Sample<'_, 2, 1>, v: f64) -> Option<Update<1>> {
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * self.e1,
            signal: self.e1,
            e1: Some(self.e1),
            v: Some(v),
        })
    }
}

/// The same loop in Rust on the core's single-channel controller: `u(k)` bits and the final estimate's.
fn rust_run<L: Law<2, 1>>(law: L, theta0: f64, inverse: bool, guarded: bool) -> (Vec<u64>, u64) {
    let mut c = Controller::new([0.8, 1.0], AdaptationGain::scalar(0.1).unwrap(), law)
        .unwrap()
        .with_theta0([theta0])
        .unwrap();
    if guarded {
        let s = Safeguards::new()
            .with_normalization(true)
            .with_leakage(0.01)
            .unwrap()
            .with_projection([-1.0], [1.0])
            .unwrap()
            .with_dead_zone(1e-3)
            .unwrap()
            .with_saturation(-2.0, 2.0)
            .unwrap();
        c = c.with_safeguards(s).unwrap();
    }
    let r = |k: u64| (2.0 * core::f64::consts::PI * k as f64 / 100.0).sin();
    let (mut y, mut u_prev) = (0.0_f64, 0.0_f64);
    let mut out = Vec::with_capacity(STEPS as usize);
    for k in 0..STEPS {
        let u = c.step(&StepInput {
            x_n: y,
            x_d: r(k),
            x_d_preview: r(k + 1),
            f0: -0.5 * if inverse { r(k) } else { y },
            phi: SVector::from([u_prev.sin()]),
        });
        out.push(u.to_bits());
        y = -0.5 * y + 0.1 * u_prev.sin() + u;
        u_prev = u;
    }
    (out, c.theta_hat()[0].to_bits())
}

fn c_run(law: &str, guarded: bool) -> (Vec<u64>, u64) {
    let mut cmd = Command::new(build_example());
    cmd.arg(law).arg(STEPS.to_string());
    if guarded {
        cmd.arg("guarded");
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "s1 {law}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let mut u = Vec::new();
    let mut theta = None;
    for line in text.lines() {
        match line.strip_prefix("theta ") {
            Some(t) => theta = Some(u64::from_str_radix(t, 16).unwrap()),
            None => u.push(u64::from_str_radix(line, 16).unwrap()),
        }
    }
    (u, theta.expect("final theta line"))
}

fn same(law: &str, rust: (Vec<u64>, u64), guarded: bool) {
    let c = c_run(law, guarded);
    assert_eq!(c.0.len(), STEPS as usize, "{law}: steps printed");
    for (k, (a, b)) in rust.0.iter().zip(&c.0).enumerate() {
        assert_eq!(
            a,
            b,
            "{law} guarded={guarded}: u({k}) Rust {} C {}",
            f64::from_bits(*a),
            f64::from_bits(*b)
        );
    }
    assert_eq!(rust.1, c.1, "{law} guarded={guarded}: final theta^");
    // The loop does something: the estimate moved (except for the fixed law).
    if law != "fixed" {
        assert_ne!(f64::from_bits(c.1), 0.0, "{law}: theta^ never moved");
    }
}

#[test]
fn c_example_equals_rust_core_bit_for_bit_every_law() {
    for guarded in [false, true] {
        same(
            "fel",
            rust_run(Fel::new(-1.0).unwrap(), 0.0, false, guarded),
            guarded,
        );
        same(
            "composite",
            rust_run(Composite::new(0.25).unwrap(), 0.0, false, guarded),
            guarded,
        );
        same(
            "composite-aux",
            rust_run(
                Composite::with_aux(0.25, -1.0).unwrap(),
                0.0,
                false,
                guarded,
            ),
            guarded,
        );
        same(
            "oracle",
            rust_run(Oracle { e1: 0.0 }, 0.0, false, guarded),
            guarded,
        );
        same(
            "normalized-gradient",
            rust_run(NormalizedGradient::new(0.5).unwrap(), 0.0, false, guarded),
            guarded,
        );
        same(
            "inverse-model",
            rust_run(InverseModel, 0.0, true, guarded),
            guarded,
        );
        same("fixed", rust_run(Fixed, 0.05, false, guarded), guarded);
        same(
            "augmented-fel",
            rust_run(AugmentedFel::<2, 1>::new(1.0).unwrap(), 0.0, false, guarded),
            guarded,
        );
    }
}
