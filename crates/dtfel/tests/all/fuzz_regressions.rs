//! Regression tests for what the fuzz targets (`fuzz/`, issue 6) found, one
//! test per finding, each with the input the fuzzer produced.

use crate::oracle;

use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
use dtfel::plant::{Expr, Signals};
use oracle::check;

// ------------------------------------------------------------------ spr target

/// `fuzz/artifacts/spr-run1/crash-b2d27cf2...`: `3z^8 + 2z^5 + 2z^3 + 1` has
/// the root `z = -1` exactly. Jury's recursion (in double-double) called it
/// stable, and the "touches zero" tolerance, scaled by `max Re H` (huge next
/// to the pole), swallowed `min Re H = -1.12`: the verdict was "PR" for an H
/// whose real part is clearly negative. Fixed: a pole within
/// `unit_circle_tol` of the circle makes the system not stable (it is then
/// judged by Definition 1), and the tolerance scales with the size of the
/// terms of `Re H` at its minimiser instead of `max Re H`.
#[test]
fn exact_unit_circle_root_is_not_stable_and_not_pr() {
    for (num, den) in [
        (vec![1.0], vec![3.0, 0.0, 0.0, 2.0, 0.0, 2.0, 0.0, 0.0, 1.0]),
        // crash-9e9201a3...: 15 z^10 + 6 z^7 + 10 z^3 + 1, root at -1 too.
        (
            vec![6.0],
            vec![15.0, 0.0, 0.0, 6.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 1.0],
        ),
        // crash-c1193fbf...: a root at -1 beside a double root at 0.
        (
            vec![10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            vec![5.0, 5.0, 0.0, 2.0, 3.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        ),
    ] {
        let v = check(&num, &den).verdict();
        assert!(!v.stable, "{den:?}: a root on the circle, yet stable");
        assert!(!v.positive_real, "{den:?}: PR with Re H < 0");
        assert!(!v.strictly_positive_real);
        assert!(
            v.unit_circle_poles
                .iter()
                .any(|p| (p.re + 1.0).abs() < 1e-9)
        );
    }
}

/// The tolerance no longer grows with a nearby pole's peak: a stable H with
/// a pole at radius `1 - 1e-8` (peak `Re H` ~ 1e8) and `min Re H = -1e-3`
/// must not be called PR (the old tolerance was `1e-10 * 1e8 = 1e-2`).
#[test]
fn near_circle_peak_does_not_hide_a_negative_minimum() {
    let r = 1.0 - 1e-8;
    // H = d + 1/(z - r): min Re at theta = pi is d - 1/(1 + r).
    let d = 1.0 / (1.0 + r) - 1e-3;
    let v = check(&[d, 1.0 - d * r], &[1.0, -r]).verdict();
    assert!(v.stable);
    let m = v.min_re.unwrap();
    assert!((m + 1e-3).abs() < 1e-9, "{m}");
    assert!(
        !v.positive_real,
        "PR with min Re H = {m} (tolerance {})",
        v.tolerance
    );
    // And just above zero it is SPR.
    let d = 1.0 / (1.0 + r) + 1e-6;
    let v = check(&[d, 1.0 - d * r], &[1.0, -r]).verdict();
    assert!(
        v.strictly_positive_real,
        "min {:?} tol {}",
        v.min_re, v.tolerance
    );
}

/// The brief's known weak spot, and what the stable driver's first run saved
/// as slow inputs (degree 35..40): nalgebra's real Schur stalls on the
/// companion matrix of `z^40 + 0.5` ("eigenvalue iteration (real Schur) did
/// not converge"). Fixed by the Aberth–Ehrlich fallback in `lti::roots`.
#[test]
fn z40_plus_half_is_analysed() {
    let mut den = vec![0.0; 41];
    den[0] = 1.0;
    den[40] = 0.5;
    let h = TransferFunction::new(&[1.0], &den).unwrap();
    let v = analyse(&h, &SprSettings::default()).expect("no convergence failure");
    assert!(v.stable);
    assert!((v.spectral_radius - 0.5f64.powf(1.0 / 40.0)).abs() < 1e-12);
    assert!((v.min_re.unwrap() + 2.0).abs() < 1e-12);
    assert!(!v.positive_real);
    // A slow input of that run: 2 z^35 - 1 over z^35 - 0.5 (padded with zeros).
    let mut num = vec![0.0; 36];
    num[0] = 2.0;
    num[35] = -1.0;
    let mut den = vec![0.0; 36];
    den[0] = 1.0;
    den[35] = -0.5;
    let v = check(&num, &den).verdict();
    assert!(v.stable);
}

// ------------------------------------------------------------------ expr target

struct At(f64, f64, f64);

impl Signals for At {
    fn x(&self, i: usize) -> f64 {
        [self.0, self.1][i - 1]
    }
    fn y_past(&self, _: usize) -> f64 {
        self.2
    }
    fn u_past(&self, _: usize) -> f64 {
        self.2
    }
    fn k(&self) -> f64 {
        3.0
    }
}

fn eval(text: &str, s: &At) -> f64 {
    Expr::compile("plant.known", text, 2).unwrap().eval(s)
}

/// The expression target's oracle (an independent recursive-descent
/// evaluator) disagreed with exmex on its first inputs: exmex binds unary
/// minus tighter than `^` (`-2^2 = 4`, so `-x1^2` was `+x1^2`) and makes `^`
/// left-associative (`2^3^2 = 64`). Inputs from that run:
/// `-log(y34)^x2 + 1.148` (exmex 2.148, oracle 0.148) and
/// `(pi-1.49/2.5e2)+7.984 ^ 7 ^ -8.198`. Fixed: expressions are re-emitted
/// fully parenthesised with the usual precedence before exmex sees them.
#[test]
fn power_binds_tighter_than_unary_minus_and_is_right_associative() {
    let s = At(3.0, 0.5, 0.0);
    assert_eq!(eval("-x1^2", &s), -9.0);
    assert_eq!(eval("-2^2", &s), -4.0);
    assert_eq!(eval("2^3^2", &s), 512.0);
    assert_eq!(eval("2^-1", &s), 0.5);
    assert_eq!(eval("x1^-x2^2", &s), 3f64.powf(-0.25));
    assert_eq!(
        eval("-log(y34)^x2 + 1.148", &At(0.0, 0.0, 0.0)),
        -1.0 + 1.148
    );
    let v = eval("(pi-1.49/2.5e2)+7.984 ^ 7 ^ -8.198", &s);
    let want = (std::f64::consts::PI - 1.49 / 2.5e2) + 7.984f64.powf(7f64.powf(-8.198));
    assert!((v - want).abs() < 1e-12, "{v} vs {want}");
    // Unchanged: the rest of the grammar.
    assert_eq!(eval("8/4/2 - 1 - 1", &s), -1.0);
    assert_eq!(eval("2*-3 + +1", &s), -5.0);
    assert_eq!(eval("x1/(1 + x1^2)", &s), 0.3);
}

/// Deep nesting could reach exmex's recursive parser (a stack overflow is an
/// abort, not a catchable panic); it is now refused with a position.
#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let deep = format!("{}x1{}", "(".repeat(100_000), ")".repeat(100_000));
    let e = Expr::compile("plant.known", &deep, 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("plant.known: nested too deeply at position"),
        "{e}"
    );
    let minus = format!("{}x1", "-".repeat(100_000));
    let e = Expr::compile("plant.known", &minus, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nested too deeply"), "{e}");
    let pow = vec!["x1"; 50_000].join("^");
    let e = Expr::compile("plant.known", &pow, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nested too deeply"), "{e}");
    // Long but flat is fine.
    let flat = vec!["x1"; 10_000].join(" + ");
    assert_eq!(
        Expr::compile("plant.known", &flat, 1).unwrap().vars().len(),
        1
    );
}

/// Found by the edge-case suite (high-degree binomials): the certificate of
/// an SPR `H` of order 60 took about a minute, because every Stein equation
/// was solved through its `n^2 x n^2` Kronecker form (`O(n^6)`; order 100
/// would need 800 MB). Above order 24 the squared Smith iteration is used.
#[test]
fn order_60_certificate_is_fast() {
    let n = 60;
    let mut den = vec![0.0; n + 1];
    den[0] = 1.0;
    den[n] = -0.5;
    let mut num = vec![0.0; n + 1];
    num[0] = 2.0;
    let t = std::time::Instant::now();
    let v = check(&num, &den).verdict();
    assert!(v.strictly_positive_real);
    let cert = v.certificate.as_ref().expect("a certificate");
    assert!(oracle::certificate_passes(&v, &cert.p));
    assert!(cert.residual < 1e-10, "{}", cert.residual);
    assert!(t.elapsed().as_secs() < 20, "{:?}", t.elapsed());
}

/// The stable driver's `spr` run (`fuzz/artifacts/spr-stable/`): a
/// coefficient of `-1e308` overflowed the companion matrix's arithmetic and
/// the poles came out at radius 0.9 (spectral radius 0.9, Jury: unstable).
/// Fixed: such polynomials are rescaled (`z = s w`) before the eigenvalues.
#[test]
fn coefficient_near_f64_max_gives_the_right_poles() {
    let den = [1.0, -0.9, -0.06, 0.19, -0.0075, -1e308];
    let v = check(&[1.0], &den).verdict();
    assert!(!v.stable);
    let rad = 1e308f64.powf(0.2);
    assert!(
        (v.spectral_radius / rad - 1.0).abs() < 1e-9,
        "{}",
        v.spectral_radius
    );
    let mut den = vec![0.0; 41];
    den[0] = 1.0;
    den[35] = -1e308;
    den[40] = 0.5;
    let v = check(&[1.0], &den).verdict();
    assert!(
        !v.stable && v.spectral_radius > 1e8,
        "{}",
        v.spectral_radius
    );
}

/// The stable driver's `spr` run: a numerator coefficient of `1e308` made
/// `Re H` overflow and the verdict carried `min_re = NaN`. Now a clear
/// `IllConditioned` error.
#[test]
fn overflowing_re_h_is_a_clear_error() {
    let num = [
        1e308,
        -2.5378685055875274,
        2.9647747726290863,
        -1.6123891344802113,
        0.5098428705243586,
        0.06669384423985064,
        0.04099626876408434,
        0.025218509755808603,
    ];
    let den = [
        1.0,
        -2.7150208907569384,
        2.9481467670908366,
        -1.6662433932363354,
        0.450276413221194,
        0.01517461507483802,
        -0.03876856954572362,
        0.006435058152129112,
    ];
    match check(&num, &den) {
        oracle::Outcome::Refused(e) => {
            assert!(matches!(e, dtfel::Error::IllConditioned(_)), "{e}")
        }
        oracle::Outcome::Verdict(v) => {
            assert!(v.min_re.is_some_and(|m| !m.is_nan()), "{:?}", v.min_re)
        }
    }
}

/// The stable driver's second `spr` run (`fuzz/artifacts/spr-stable2/`):
/// unit-circle poles whose `Res/p` is complex by less than the residue
/// test's `1e-7` were accepted as lossless, and `2 + 1e-8 z^3 / (z^11 + 1)`,
/// whose `Re H` dips below 2 beside every pole (and is unbounded below),
/// came out PR with `min_re = 2`. The test now allows `1e-11` (rounding),
/// and `Re H` is also taken `1e-2` to either side of each unit-circle pole.
#[test]
fn nearly_real_residues_on_the_circle_are_not_lossless() {
    let mut num = vec![0.0; 12];
    num[0] = 2.0;
    num[8] = 1e-6;
    num[11] = 2.0;
    let mut den = vec![0.0; 12];
    den[0] = 1.0;
    den[11] = 1.0;
    let v = check(&num, &den).verdict();
    assert!(!v.stable);
    assert!(!v.positive_real, "{:?}", v.min_re);
    // The fuzzer's input: 1e-8 instead of 1e-6.
    num[8] = 1e-8;
    let v = check(&num, &den).verdict();
    assert!(!v.positive_real, "{:?}", v.min_re);
    // z^2 + b z + 1 has its poles on the circle; the numerator differs from it
    // by 1e-7 in the middle coefficient.
    let v = check(
        &[1.0, 0.002527252725272527, 1.0],
        &[1.0, 0.00252734987819807, 1.0],
    )
    .verdict();
    assert!(!v.positive_real, "{:?}", v.min_re);
    // Genuinely lossless parts stay PR: (z + 1)/(z - 1), and
    // 0.5 + (z^2 - 1)/(z^2 + 1) (Res/p = 1 at z = +-j; Re H = 0.5).
    let v = check(&[1.0, 1.0], &[1.0, -1.0]).verdict();
    assert!(v.positive_real, "{:?} tol {}", v.min_re, v.tolerance);
    let v = check(&[1.5, 0.0, -0.5], &[1.0, 0.0, 1.0]).verdict();
    assert!(v.positive_real, "{:?} tol {}", v.min_re, v.tolerance);
    assert!((v.min_re.unwrap() - 0.5).abs() < 1e-12);
}

/// The stable driver's `spr` run after the enclosure of critical points
/// (`real_part_extrema` on proven root enclosures, seed 7): a denominator
/// led by `+-1e308` normalises to subnormal coefficients, where the relative
/// rounding bounds of the enclosure do not hold and `g^2` underflows in the
/// seeded search's convergence test; `min_re` came out above `Re H`
/// elsewhere (by 3e-5 relative). Such coefficients are now left to the
/// seeded search, whose test stays off near underflow.
#[test]
fn subnormal_normalised_coefficients_keep_min_re_a_lower_bound() {
    for (num, den) in [
        (
            vec![1.0, 0.626804720857817, -1.0, -0.626804720857817],
            vec![
                1e308,
                0.6913433654569207,
                -0.8220243706476176,
                -0.519066173318361,
            ],
        ),
        (
            vec![
                1.0884942749804014,
                -0.8650022946242297,
                0.045831629607780776,
                0.21641459275777458,
            ],
            vec![
                1e308,
                -1.0236782799918442,
                -0.08250821685335095,
                0.10618649684519531,
            ],
        ),
        (
            vec![
                0.38630438739520134,
                -0.2624350130349298,
                -0.37777777081101704,
                0.27096162962078646,
            ],
            vec![
                -1e308,
                -0.6793477413096285,
                -0.3398714273356213,
                0.20561014467777405,
            ],
        ),
        (vec![1.0, 0.11, 0.2, 0.3], vec![1e308, -0.1, 0.05, 90.01]),
    ] {
        // `check` asserts min_re against dense sampling.
        let _ = check(&num, &den);
    }
}

/// `fuzz/artifacts/spr-stable/crash-0db70392...` and the `spr-stable2/`
/// inputs left open: a pole at radius `1 + 6.3e-10` (or `1 + 2e-12`) is
/// within `unit_circle_tol = 1e-9` of the circle, so it was taken as on it,
/// and Definition 1 (a positive residue) let `H` be called PR although it
/// has a pole outside the circle. A root-inclusion disc `n |D(p)| / |D'(p)|`
/// now proves such poles off the circle: outside is not PR, inside is an
/// `IllConditioned` error; poles exactly on the circle stay on it.
#[test]
fn poles_just_off_the_circle_are_not_taken_as_on_it() {
    let parse =
        |s: &str| -> Vec<f64> { s.split_whitespace().map(|t| t.parse().unwrap()).collect() };
    for (num, den) in [
        // crash-0db70392...: the pole at -1.000000000632711.
        (
            "1e0 0.41585143505778577 -0.6468009052399226 -0.387224344650284",
            "3.7091784183443877 1.9805499172781083 -2.790785460791758 -1.062156956956956959726096",
        ),
        // spr-stable2/crash-4640b631...: poles at 1 + 2.3e-12 and -1 - 8.7e-12.
        (
            "1.143476737004845e0 0.8369202377080692 -6.927924645874225e-1 -0.5944672493419039 \
             0.003615490425994586 0.13476727966168886 0.04406538981556451",
            "1 0.6600788147140888 -8.92000681542977e-1 -6.756877757807396e-1 \
             -0.11285006112893246 1.5608961066650735e-2 0.004850742663909428",
        ),
    ] {
        let v = check(&parse(num), &parse(den)).verdict();
        assert!(
            !v.stable && !v.positive_real && !v.strictly_positive_real,
            "{den}"
        );
        assert!(v.unit_circle_poles.is_empty(), "{:?}", v.unit_circle_poles);
        assert!(v.spectral_radius > 1.0);
    }
    // H = 2 + 1e-3 (z + r) / (z - r): for r = 1 a lossless pole with
    // Res/p = 2e-3 > 0 (PR, not SPR); r = 1 + 5e-10 puts it outside (not
    // PR), r = 1 - 5e-10 inside, 5e-10 from the circle (SPR, exactly).
    let h = |r: f64| (vec![2.0 + 1e-3, -2.0 * r + 1e-3 * r], vec![1.0, -r]);
    let (num, den) = h(1.0);
    let v = check(&num, &den).verdict();
    assert!(v.positive_real && !v.strictly_positive_real, "{v:?}");
    assert_eq!(v.unit_circle_poles.len(), 1);
    let (num, den) = h(1.0 + 5e-10);
    let v = check(&num, &den).verdict();
    assert!(!v.positive_real && !v.stable, "{v:?}");
    // Inside, 5e-10 from the circle: decided exactly now (it used to be an
    // IllConditioned error): Re (z + r) / (z - r) = (1 - r^2) / |z - r|^2 > 0,
    // so Re H > 2: SPR.
    let (num, den) = h(1.0 - 5e-10);
    let v = analyse(
        &TransferFunction::new(&num, &den).unwrap(),
        &SprSettings::default(),
    )
    .unwrap();
    assert!(
        v.stable && v.positive_real && v.strictly_positive_real,
        "{v:?}"
    );
    assert_eq!(v.certified, dtfel::passivity::Certified::Exact);
    // Roots exactly on the circle of a higher-degree denominator stay on
    // it: (z^2 - 1) / (z^2 + 1) + 0.5 and z / (z^2 + z + 1) + 1 (poles at
    // e^{+-2 pi j / 3}, Res/p complex: not PR, but on the circle).
    let v = check(&[1.5, 0.0, -0.5], &[1.0, 0.0, 1.0]).verdict();
    assert_eq!(v.unit_circle_poles.len(), 2);
    assert!(v.positive_real);
    let v = check(&[1.0, 2.0, 1.0], &[1.0, 1.0, 1.0]).verdict();
    assert_eq!(v.unit_circle_poles.len(), 2);
    assert!(!v.positive_real);
}

/// Found by the stable driver's `scenario` target (session 2, seed 13): when
/// the controller has more basis functions than the plant (an over-
/// parametrised model), the simulator's copy of the true `theta` was indexed
/// past the plant's parameters (a panic, "index out of bounds: the len is 1
/// but the index is 1"). Such a run must simply run.
#[test]
fn controller_with_more_basis_functions_than_the_plant_runs() {
    use dtfel::paper;
    use dtfel::sim::{NoTrace, Outcome, Scenario, run};
    for law in ["fel", "composite", "fixed"] {
        let mut spec = paper::s1(law);
        spec.steps = 200;
        spec.controller.basis = Some(vec!["sin(u1)".into(), "x1".into(), "u2".into()]);
        let s = Scenario::from_spec(&spec, &|_, _, _| unreachable!()).expect("valid");
        assert!(!s.matched());
        let r = run(&s, &mut NoTrace).expect("runs");
        assert_eq!(r.summary.theta_hat_final.len(), 3, "{law}");
        if r.summary.outcome == Outcome::Completed {
            assert_eq!(r.summary.steps, 200);
        }
        assert!(!r.info.monitor, "theta~ is undefined: no monitor");
    }
}
