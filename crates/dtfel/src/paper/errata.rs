//! The paper's errata (docs/theory.md, section 9), each computed: every number in a finding
//! comes from the analysis or the simulator, run now, with the inputs given.
//! Change an input (a gain pair, a law) and the verdict follows.

use crate::error::Result;
use crate::gains::{ErrorModel, Feedthrough, GridAxis, PaperConditions, RegionMap, classify_grid};
use crate::lti::{Poly, TransferFunction};
use crate::passivity::{self, SprSettings};
use crate::sim::{Scenario, VecTrace, run, spec::DisturbanceSpec, spec::FeedthroughSpec};
use num_complex::Complex64;

/// One computed fact.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    /// What was computed.
    pub label: String,
    /// The value, formatted.
    pub value: String,
}

/// One erratum: the paper's claim, the correction, the computed findings and the verdict.
#[derive(Debug, Clone, PartialEq)]
pub struct Erratum {
    /// The erratum's number in docs/theory.md, section 9.
    pub number: u8,
    /// Short title.
    pub title: String,
    /// What the paper says.
    pub claim: String,
    /// What is right.
    pub correction: String,
    /// The computed evidence.
    pub findings: Vec<Finding>,
    /// Whether the computation confirms the erratum.
    pub confirmed: bool,
}

fn f(label: impl Into<String>, value: impl Into<String>) -> Finding {
    Finding {
        label: label.into(),
        value: value.into(),
    }
}

/// A number, compactly (for findings).
pub fn num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if !x.is_finite() {
        format!("{x}")
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        let s = format!("{x:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{x:.3e}")
    }
}

fn complex_list(zs: &[Complex64]) -> String {
    zs.iter()
        .map(|z| {
            if z.im.abs() < 1e-12 {
                num(z.re)
            } else {
                format!(
                    "{} {} {}j",
                    num(z.re),
                    if z.im < 0.0 { "-" } else { "+" },
                    num(z.im.abs())
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn yes(b: bool) -> String {
    if b { "yes".into() } else { "no".into() }
}

fn radius(gains: &[f64]) -> Result<f64> {
    ErrorModel::new(gains)?
        .characteristic_polynomial()
        .spectral_radius()
}

/// Inputs of the computed errata (defaults: the paper's data and the examples of docs/theory.md, section 9).
#[derive(Debug, Clone, PartialEq)]
pub struct ErrataInputs {
    /// The unstable pair that (21)–(22) accept (erratum 1, 5).
    pub unstable_pair: (f64, f64),
    /// The counterexample to Theorem 3 (erratum 2).
    pub counterexample: (f64, f64),
    /// Points per axis of the checking grids.
    pub grid_points: usize,
    /// The paper's Fig. 3 gains read as `[K1, K2]` (oldest first).
    pub fig3_gains: [f64; 2],
    /// The paper's Fig. 4 gains as printed.
    pub fig4_printed: [f64; 2],
}

impl Default for ErrataInputs {
    fn default() -> Self {
        Self {
            unstable_pair: (3.0, 2.0),
            counterexample: (-0.4, -0.3),
            grid_points: 301,
            fig3_gains: crate::paper::GAINS_FIG3,
            fig4_printed: [2.0, 3.0],
        }
    }
}

/// Every erratum of docs/theory.md, section 9, computed. `map` is a classified `(Kp, Kd)` grid
/// with the paper's `d` covering the Schur triangle (e.g. the region figure's).
pub fn all(inputs: &ErrataInputs, map: &RegionMap) -> Result<Vec<Erratum>> {
    Ok(vec![
        erratum1(inputs.unstable_pair, inputs.grid_points)?,
        erratum2(inputs.counterexample, map)?,
        erratum3(&inputs.fig3_gains, map)?,
        erratum4(&inputs.fig3_gains, inputs.grid_points)?,
        erratum5(inputs.unstable_pair, map)?,
        erratum6(&inputs.fig3_gains)?,
        erratum7(&inputs.fig3_gains)?,
        erratum8(&inputs.fig3_gains)?,
        erratum9(&inputs.fig3_gains)?,
        erratum10(&inputs.fig3_gains)?,
        erratum11(inputs.fig3_gains, inputs.fig4_printed)?,
        erratum12()?,
    ])
}

/// A classified grid over the box `[-1.5, 1.5] x [-2.5, 2.5]` (contains the Schur triangle).
pub fn region_map(points: usize, choice: Feedthrough) -> Result<RegionMap> {
    region_map_in(points, (-1.5, 1.5), (-2.5, 2.5), choice)
}

/// A classified `points x points` grid over `kp x kd`.
pub fn region_map_in(
    points: usize,
    kp: (f64, f64),
    kd: (f64, f64),
    choice: Feedthrough,
) -> Result<RegionMap> {
    let kp = GridAxis::new("kp", kp.0, kp.1, points)?;
    let kd = GridAxis::new("kd", kd.0, kd.1, points)?;
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    Ok(classify_grid(&kp, &kd, choice, &settings, &|_| {}))
}

/// Erratum 1: (21)–(22) omit `|Kp| < 1`; (21)–(24) together imply it.
pub fn erratum1(pair: (f64, f64), n: usize) -> Result<Erratum> {
    let (kp, kd) = pair;
    let pc = PaperConditions::new(kp, kd);
    let schur = ErrorModel::new(&[kp, kd])?.is_schur();
    let r = radius(&[kp, kd])?;
    let axis = GridAxis::new("grid", -3.0, 3.0, n)?;
    let (mut printed_outside, mut all_outside, mut all_inside) = (0usize, 0usize, 0usize);
    for &p in &axis.values() {
        for &d in &axis.values() {
            let c = PaperConditions::new(p, d);
            if c.jury_as_printed() && p.abs() >= 1.0 {
                printed_outside += 1;
            }
            if c.all() {
                if p.abs() >= 1.0 {
                    all_outside += 1;
                } else {
                    all_inside += 1;
                }
            }
        }
    }
    Ok(Erratum {
        number: 1,
        title: "Jury's conditions (21)–(22) are incomplete".into(),
        claim: "(21) Kp + Kd > -1 and (22) Kp - Kd > -1 give condition (i), all eigenvalues of A in |z| < 1.".into(),
        correction: "Jury's test for z^2 + Kd z + Kp also needs |Kp| < 1; (21)–(24) together imply it.".into(),
        findings: vec![
            f(format!("(Kp, Kd) = ({}, {}): (21), (22)", num(kp), num(kd)), format!("{}, {}", yes(pc.c21), yes(pc.c22))),
            f("its spectral radius (Schur?)", format!("{} ({})", num(r), yes(schur))),
            f(format!("grid {n}x{n} on [-3, 3]^2: points passing (21)–(22) with |Kp| >= 1"), printed_outside.to_string()),
            f("points passing all of (21)–(24) with |Kp| >= 1", format!("{all_outside} (with |Kp| < 1: {all_inside})")),
        ],
        confirmed: pc.jury_as_printed() && !schur && printed_outside > 0 && all_outside == 0 && all_inside > 0,
    })
}

/// Relative distance to the line `1 + Kp - Kd = 0` (where `A + I` is
/// singular) below which erratum 2's grid check leaves a point out.
pub const NEAR_SINGULAR: f64 = 1e-9;

/// Erratum 2: Theorem 3 as printed is not sufficient (`H(1) >= 0`, i.e. `Kd >= 0`, is missing).
pub fn erratum2(pair: (f64, f64), map: &RegionMap) -> Result<Erratum> {
    let (kp, kd) = pair;
    let model = ErrorModel::new(&[kp, kd])?;
    let t2 = passivity::theorem2(&model.state_space(0.0));
    let d = model.paper_feedthrough()?;
    let h = model.transfer_function(d);
    let h1 = h.eval(Complex64::new(1.0, 0.0)).re;
    let v = passivity::analyse(&h, &SprSettings::default())?;
    // The corrected characterisation PR <=> Schur and (24) and Kd >= 0 on the
    // grid. On the line 1 + Kp - Kd = 0, A has an eigenvalue at z = -1 and the
    // paper's d = c (A+I)^-1 b is undefined; a grid point within rounding of
    // it (1 + Kp - Kd ~ 1e-16) has d ~ 1e16, where (24) and the PR verdict
    // are both decided by rounding. Such points are counted apart, not as
    // agreement or disagreement.
    let (mut agree, mut disagree, mut singular) = (0usize, 0usize, 0usize);
    for (i, cell) in map.cells.iter().enumerate() {
        let (p, q) = (map.kp[i % map.kp.len()], map.kd[i / map.kp.len()]);
        if (1.0 + p - q).abs() <= NEAR_SINGULAR * (1.0 + p.abs() + q.abs()) {
            singular += 1;
            continue;
        }
        let c = PaperConditions::new(p, q);
        let predicted = cell.schur && c.c24 && q >= 0.0;
        if predicted == cell.pr {
            agree += 1
        } else {
            disagree += 1
        }
    }
    let holds = t2.is_some_and(|t| t.holds());
    Ok(Erratum {
        number: 2,
        title: "Theorem 3 as printed is not sufficient".into(),
        claim: "For n <= 2, H is PR if and only if (i)–(iii) of Theorem 2 hold.".into(),
        correction: "H(1) >= 0 (here Kd >= 0) is also needed: PR ⇔ Schur ∧ (24) ∧ Kd >= 0.".into(),
        findings: vec![
            f(
                format!(
                    "(Kp, Kd) = ({}, {}): Theorem 2 (i), (ii), (iii)",
                    num(kp),
                    num(kd)
                ),
                match t2 {
                    Some(t) => format!(
                        "{}, {} ({}), {} ({})",
                        yes(t.i_schur),
                        yes(t.ii),
                        num(t.ii_value),
                        yes(t.iii),
                        num(t.iii_value)
                    ),
                    None => "undefined (A + I singular)".into(),
                },
            ),
            f("d = c (A+I)^-1 b", num(d)),
            f("H(1)", num(h1)),
            f(
                "min Re H(e^jθ) (exact)",
                v.min_re.map(num).unwrap_or_else(|| "undefined".into()),
            ),
            f("PR (exact)", yes(v.positive_real)),
            f(
                format!(
                    "grid {}x{}: PR agrees with Schur ∧ (24) ∧ Kd >= 0",
                    map.kp.len(),
                    map.kd.len()
                ),
                format!(
                    "{agree} points agree, {disagree} disagree; {singular} within {NEAR_SINGULAR:e} (relative) of the line Kd = Kp + 1 (A + I singular, d undefined) left out"
                ),
            ),
        ],
        confirmed: holds && !v.positive_real && h1 < 0.0 && disagree == 0,
    })
}

/// Erratum 3: with `d = c (A + I)^-1 b`, `H(-1) = 0`: PR at best, never SPR.
pub fn erratum3(gains: &[f64], map: &RegionMap) -> Result<Erratum> {
    let model = ErrorModel::new(gains)?;
    let d = model.paper_feedthrough()?;
    let h = model.transfer_function(d);
    let hm1 = h.eval(Complex64::new(-1.0, 0.0));
    let counts = map.counts();
    let mut max_abs = 0.0_f64;
    let mut checked = 0;
    for (i, cell) in map.cells.iter().enumerate().step_by(97) {
        if cell.schur && cell.d_defined {
            let (p, q) = (map.kp[i % map.kp.len()], map.kd[i / map.kp.len()]);
            let m = ErrorModel::new(&[p, q])?;
            let dd = m.paper_feedthrough()?;
            let rel = m
                .transfer_function(dd)
                .eval(Complex64::new(-1.0, 0.0))
                .norm()
                / dd.abs().max(1.0);
            max_abs = max_abs.max(rel);
            checked += 1;
        }
    }
    Ok(Erratum {
        number: 3,
        title: "The paper's d makes H(-1) = 0: PR conditions, never SPR".into(),
        claim: "Conditions (20)–(24) select gains for which H is s.p.r.".into(),
        correction: "With d = c (A+I)^-1 b, Re H(e^jπ) = 0, so H is at best PR; SPR needs d > d*."
            .into(),
        findings: vec![
            f(
                format!(
                    "gains [{}]: d, |H(-1)|",
                    gains.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
                ),
                format!("{}, {}", num(d), num(hm1.norm())),
            ),
            f(
                format!("max |H(-1)| / max(1, |d|) over {checked} Schur grid points"),
                num(max_abs),
            ),
            f(
                format!(
                    "grid {}x{} with d = paper: PR points, SPR points",
                    map.kp.len(),
                    map.kd.len()
                ),
                format!("{}, {}", counts.pr, counts.spr),
            ),
        ],
        confirmed: hm1.norm() < 1e-12 && max_abs < 1e-12 && counts.spr == 0 && counts.pr > 0,
    })
}

/// Erratum 4: eq. (14) asks a strictly proper `c (zI-A)^-1 b` to be SPR: impossible.
pub fn erratum4(gains: &[f64], n: usize) -> Result<Erratum> {
    let model = ErrorModel::new(gains)?;
    let g = model.strictly_proper();
    let q = 4096;
    let mean: f64 = (0..q)
        .map(|i| {
            g.freq_response(2.0 * std::f64::consts::PI * i as f64 / q as f64)
                .re
        })
        .sum::<f64>()
        / q as f64;
    let v = passivity::analyse(&g, &SprSettings::default())?;
    let map = region_map(n.min(201), Feedthrough::Value(0.0))?;
    let c = map.counts();
    // K = 0 gives G = 0, PR trivially; every other strictly proper G fails.
    let nonzero_pr = map
        .cells
        .iter()
        .enumerate()
        .filter(|(i, cell)| {
            cell.pr && !(map.kp[i % map.kp.len()] == 0.0 && map.kd[i / map.kp.len()] == 0.0)
        })
        .count();
    Ok(Erratum {
        number: 4,
        title: "A strictly proper c (zI - A)^-1 b is never SPR".into(),
        claim: "Eq. (14): choose K so that H(z) = c (zI - A)^-1 b is s.p.r.".into(),
        correction: "The mean of Re H over the circle equals H(∞) = d; with d = 0, Re H < 0 somewhere unless H = 0, so a feedthrough d > 0 is needed.".into(),
        findings: vec![
            f("mean of Re G(e^jθ) over θ (4096-point rule)", num(mean)),
            f("min Re G(e^jθ) (exact)", v.min_re.map(num).unwrap_or_else(|| "undefined".into())),
            f(format!("grid {}x{} with d = 0: Schur points, PR points with K ≠ 0", map.kp.len(), map.kd.len()), format!("{}, {}", c.schur, nonzero_pr)),
        ],
        confirmed: mean.abs() < 1e-9 && v.min_re.is_some_and(|m| m < 0.0) && nonzero_pr == 0 && c.schur > 0,
    })
}

/// Erratum 5: "A is Hurwitz" should read Schur; "K_i > 0" is neither needed nor sufficient.
pub fn erratum5(pair: (f64, f64), map: &RegionMap) -> Result<Erratum> {
    let (kp, kd) = pair;
    let model = ErrorModel::new(&[kp, kd])?;
    let poles = model.poles()?;
    let hurwitz = poles.iter().all(|p| p.re < 0.0);
    let schur = model.is_schur();
    // A PR point with a negative gain.
    let mut negative_pr = None;
    for (i, cell) in map.cells.iter().enumerate() {
        let (p, q) = (map.kp[i % map.kp.len()], map.kd[i / map.kp.len()]);
        if cell.pr && (p < 0.0 || q < 0.0) {
            negative_pr = Some((p, q));
            break;
        }
    }
    Ok(Erratum {
        number: 5,
        title: "Hurwitz should read Schur; K_i > 0 is neither needed nor sufficient".into(),
        claim: "\"A is Hurwitz\"; \"K_i > 0 is chosen such that ... H is s.p.r.\"".into(),
        correction: "Discrete time needs A Schur (|z| < 1); the sign of the gains decides nothing."
            .into(),
        findings: vec![
            f(
                format!("gains ({}, {}) > 0: poles", num(kp), num(kd)),
                complex_list(&poles),
            ),
            f(
                "all poles in Re z < 0 (Hurwitz), Schur",
                format!("{}, {}", yes(hurwitz), yes(schur)),
            ),
            f(
                "a PR gain pair with a negative gain (exact, d = paper)",
                match negative_pr {
                    Some((p, q)) => format!("(Kp, Kd) = ({}, {})", num(p), num(q)),
                    None => "none found".into(),
                },
            ),
        ],
        confirmed: kp > 0.0 && kd > 0.0 && hurwitz && !schur && negative_pr.is_some(),
    })
}

/// Erratum 6: the characteristic polynomial and the error vector of eq. (10)–(13).
pub fn erratum6(gains: &[f64]) -> Result<Erratum> {
    let model = ErrorModel::new(gains)?;
    let a = model.companion();
    let from_eig = crate::lti::characteristic_polynomial(&a)?;
    let formula = model.characteristic_polynomial();
    let diff = from_eig
        .coeffs()
        .iter()
        .zip(formula.coeffs())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let reversed: Vec<f64> = gains.iter().rev().copied().collect();
    let r1 = radius(gains)?;
    let r2 = radius(&reversed)?;
    Ok(Erratum {
        number: 6,
        title: "The characteristic polynomial after eq. (10) and the error vector are garbled".into(),
        claim: "z^n = Σ K_i z^(i-n) = 0; e = [e(k), e(k-1), ..., e(k-n)].".into(),
        correction: "det(zI - A) = z^m + K_m z^(m-1) + ... + K_1 with E = [e(k+n-m), ..., e(k+n-1)] (m entries, oldest first, K_1 on the oldest).".into(),
        findings: vec![
            f("size of A, entries of E", format!("{0} x {0}, {0} (the paper's e has n + 1)", a.nrows())),
            f("max |coefficient difference| between det(zI - A) (eigenvalues) and z^m + K_m z^(m-1) + .. + K_1", num(diff)),
            f(format!("spectral radius with gains [{}] oldest first / reversed", gains.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")), format!("{} / {}", num(r1), num(r2))),
        ],
        confirmed: diff < 1e-9 && (r1 - r2).abs() > 1e-6,
    })
}

fn s1_undisturbed(law: &str, gains: &[f64], alpha: f64) -> Result<Scenario> {
    let mut spec = crate::paper::s1(law);
    spec.disturbance = Some(DisturbanceSpec::None {});
    spec.controller.gains = gains.to_vec();
    spec.controller.d = Some(FeedthroughSpec::Name(
        crate::sim::spec::FeedthroughName::Spr,
    ));
    spec.controller.alpha = Some(alpha);
    Scenario::from_spec(&spec, &|_, _, _| {
        Err(crate::Error::invalid("reference", "no files here"))
    })
}

/// Erratum 7: eq. (15) updates with `K e`, the proof with `e1`.
pub fn erratum7(gains: &[f64]) -> Result<Erratum> {
    let fel = run(
        &s1_undisturbed("fel", gains, -1.0)?,
        &mut crate::sim::NoTrace,
    )?;
    let oracle = run(
        &s1_undisturbed("oracle", gains, -1.0)?,
        &mut crate::sim::NoTrace,
    )?;
    let fi = fel.summary.lyapunov_increases;
    let oi = oracle.summary.lyapunov_increases;
    Ok(Erratum {
        number: 7,
        title: "The update law (15) is not the one the proof uses".into(),
        claim: "Δθ^ = Γ φ K e (eq. 15) gives ΔV < 0 (eq. 17).".into(),
        correction: "The proof needs the update with e1 = K E + d v; with K e an indefinite term remains and V can increase.".into(),
        findings: vec![
            f("S1 without disturbance, d = d* + 0.1, V increases with fel (eq. 15)", fi.map(|n| n.to_string()).unwrap_or_else(|| "monitor off".into())),
            f("the same with the oracle law (the proof's e1)", oi.map(|n| n.to_string()).unwrap_or_else(|| "monitor off".into())),
        ],
        confirmed: fi.is_some_and(|n| n > 0) && oi == Some(0),
    })
}

/// Erratum 8: `u_ad` in eq. (8) uses `e1(k)`, which needs `v(k)`, known only at `k+1`.
pub fn erratum8(gains: &[f64]) -> Result<Erratum> {
    let model = ErrorModel::new(gains)?;
    let d = model.paper_feedthrough()?;
    Ok(Erratum {
        number: 8,
        title: "u_ad in eq. (8) is not causal".into(),
        claim: "u = x_d(k+n) + α φ^T Γ φ e1(k) - f^ - K e (eq. 7–8).".into(),
        correction: "e1(k) = K E(k) + d v(k) and v(k) = e(k+n) + K E(k) needs y(k+n): u(k) would use its own future unless d = 0. The project's fel uses K E, composite uses e1(k-1), oracle solves for e1 with the true θ.".into(),
        findings: vec![
            f(format!("paper's d for gains [{}]", gains.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")), num(d)),
            f("e1(k) depends on v(k), i.e. on y(k+1)", yes(d != 0.0)),
        ],
        confirmed: d != 0.0,
    })
}

/// Erratum 9: the appendix drops `+ φ^T Γ φ e1^2`; (17) holds as `<= 0`, not `< 0`.
pub fn erratum9(gains: &[f64]) -> Result<Erratum> {
    let s = s1_undisturbed("oracle", gains, -1.0)?;
    let mut trace = VecTrace::default();
    let r = run(&s, &mut trace)?;
    let d = r.info.d.unwrap_or(0.0);
    let model = ErrorModel::new(gains)?;
    let v = passivity::analyse(&model.transfer_function(d), &SprSettings::default())?;
    let alpha = s.controller.alpha;
    let (mut res_full, mut res_dropped, mut zero_steps, mut rows) =
        (0.0_f64, 0.0_f64, 0usize, 0usize);
    if let Some(cert) = v.certificate {
        let ss = model.state_space(d);
        let m = passivity::kyp_matrix(&ss, &cert.p);
        for row in &trace.0 {
            let (Some(dv), Some(vk), Some(vv), Some(e1)) =
                (row.lyapunov_change, row.lyapunov, row.v, row.e1)
            else {
                continue;
            };
            let mut z = row.error_state.clone();
            z.push(vv);
            let n = z.len();
            let mut quad = 0.0;
            for i in 0..n {
                for j in 0..n {
                    quad += z[i] * m[(i, j)] * z[j];
                }
            }
            let scale = vk.abs().max(1.0);
            res_full =
                res_full.max((dv - (quad + (2.0 * alpha + 1.0) * row.g * e1 * e1)).abs() / scale);
            res_dropped =
                res_dropped.max((dv - (quad + 2.0 * alpha * row.g * e1 * e1)).abs() / scale);
            if dv.abs() <= 1e-15 * scale && vk > 0.0 {
                zero_steps += 1;
            }
            rows += 1;
        }
    }
    Ok(Erratum {
        number: 9,
        title: "The appendix drops a term; (17) holds as <= 0".into(),
        claim: "ΔV = -2 e^T ε L e - 2 |q^T e - ν v|^2 + (2α + 1) φ^T Γ φ e1^2 < 0 (eq. 17); the appendix ends with 2α φ^T Γ φ e1^2.".into(),
        correction: "The +φ^T Γ φ e1^2 term belongs in the final line, and ΔV can be 0 (e.g. when E = 0 and φ = 0): V is nonincreasing, ΔV <= 0.".into(),
        findings: vec![
            f(format!("oracle law on S1 without disturbance, {rows} steps: max relative residual of ΔV = [E; v]^T M [E; v] + (2α+1) g e1^2"), num(res_full)),
            f("the same identity without the + g e1^2 term (the appendix's last line)", num(res_dropped)),
            f("steps with ΔV = 0 while V > 0", zero_steps.to_string()),
        ],
        confirmed: rows > 0 && res_full < 1e-9 && res_dropped > 1e-6 && zero_steps > 0,
    })
}

/// Erratum 10: Lemma 2 should read `A^T P B = C^T/2 + nu q`.
pub fn erratum10(gains: &[f64]) -> Result<Erratum> {
    let model = ErrorModel::new(gains)?;
    let d = model.feedthrough(Feedthrough::Spr { margin: 0.1 })?;
    let v = passivity::analyse(&model.transfer_function(d), &SprSettings::default())?;
    let n = gains.len();
    let (res, found) = match &v.certificate {
        Some(c) => (c.lemma2.residual, true),
        None => (f64::NAN, false),
    };
    Ok(Erratum {
        number: 10,
        title: "Lemma 2's second equation needs a transpose".into(),
        claim: "A^T P B = C/2 + ν q.".into(),
        correction: "A^T P B = C^T/2 + ν q (A^T P B and q are n x 1, C is 1 x n).".into(),
        findings: vec![
            f("shapes of A^T P B and C", format!("{n} x 1 and 1 x {n}")),
            f(
                format!(
                    "certificate for gains [{}], d = d* + 0.1: found, largest residual of the corrected Lemma 2",
                    gains.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
                ),
                format!("{}, {}", yes(found), num(res)),
            ),
        ],
        confirmed: found && n > 1 && res < 1e-9,
    })
}

/// Erratum 11: the paper's gain vectors and its own conditions.
pub fn erratum11(fig3: [f64; 2], fig4_printed: [f64; 2]) -> Result<Erratum> {
    let literal3 = PaperConditions::new(fig3[1], fig3[0]); // K = [1 0.8] as (Kp, Kd) = (1, 0.8)
    let swapped3 = PaperConditions::new(fig3[0], fig3[1]);
    let r_literal3 = radius(&[fig3[1], fig3[0]])?;
    let r_swapped3 = radius(&fig3)?;
    let literal4 = ErrorModel::new(&fig4_printed)?.paper_feedthrough();
    let swapped4 = [fig4_printed[1], fig4_printed[0]];
    let r_swapped4 = radius(&swapped4)?;
    let ok = |c: &PaperConditions| format!("(23) {}, (24) {}", yes(c.c23), yes(c.c24));
    Ok(Erratum {
        number: 11,
        title: "The paper's gain vectors fail its own conditions".into(),
        claim: "K = [1 0.8] satisfies the s.p.r. conditions (Fig. 3); K = [2 3] does not (Fig. 4).".into(),
        correction: "K = [1 0.8] fails (23) or (24) in either order; K = [2 3] makes A + I singular as printed and has |z| = 1.73 the other way: Fig. 4 shows unstable feedback, not a failed SPR condition.".into(),
        findings: vec![
            f(format!("(Kp, Kd) = ({}, {}) as printed", num(fig3[1]), num(fig3[0])), format!("{}; spectral radius {}", ok(&literal3), num(r_literal3))),
            f(format!("(Kp, Kd) = ({}, {}) (the stable reading)", num(fig3[0]), num(fig3[1])), format!("{}; spectral radius {}", ok(&swapped3), num(r_swapped3))),
            f(format!("gains [{}] as printed: d = c (A+I)^-1 b", num(fig4_printed[0]).to_string() + ", " + &num(fig4_printed[1])), match &literal4 {
                Ok(d) => num(*d),
                Err(e) => e.to_string(),
            }),
            f(format!("gains [{}, {}]: spectral radius", num(swapped4[0]), num(swapped4[1])), num(r_swapped4)),
        ],
        confirmed: !literal3.all() && !swapped3.all() && (r_literal3 - 1.0).abs() < 1e-9 && literal4.is_err() && r_swapped4 > 1.0,
    })
}

/// Erratum 12: "the second-order system" P2 is third order and biproper.
pub fn erratum12() -> Result<Erratum> {
    let re = |x: f64| Complex64::new(x, 0.0);
    let num_p = Poly::from_roots(&[re(0.1), re(0.3), re(-0.8)], 1.0);
    let den_p = Poly::from_roots(&[re(0.5), re(0.7), re(-0.9)], 1.0);
    let p2 = TransferFunction::from_polys(num_p, den_p)?;
    Ok(Erratum {
        number: 12,
        title: "P2 is third order and biproper; parameters are missing".into(),
        claim: "\"the second-order system\" P2(z) = (z-0.1)(z-0.3)(z+0.8) / ((z-0.5)(z-0.7)(z+0.9)).".into(),
        correction: "P2 has order 3 and a direct feedthrough; the paper gives no Γ, α, reference or disturbance (docs/theory.md, section 8, fixes them).".into(),
        findings: vec![
            f("order of P2, feedthrough P2(∞)", format!("{}, {}", p2.order(), num(p2.feedthrough()))),
            f("strictly proper", yes(p2.is_strictly_proper())),
        ],
        confirmed: p2.order() == 3 && !p2.is_strictly_proper(),
    })
}
