//! Positive realness, exactly (docs/theory.md): PR/SPR verdicts from polynomial roots,
//! KYP certificates, and the paper's own conditions (Tao–Ioannou Theorem 2).

pub(crate) mod exact;
pub(crate) mod frequency;
mod kyp;
pub(crate) mod lyapunov;
mod theorem2;

pub use frequency::RealPartExtrema;
pub use kyp::{Certificate, Lemma2, certificate_for_tf, kyp_matrix};
pub use lyapunov::solve_stein;
pub use theorem2::{Theorem2, theorem2};

use crate::error::Result;
use crate::lti::{Poly, StateSpace, TransferFunction, is_schur};
use num_complex::Complex64;

pub(crate) use frequency::{pole_seeds, real_part_extrema};

/// Settings of the PR/SPR decision (kept apart from its result).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SprSettings {
    /// `Re H` within `zero_tol * s` of zero counts as touching zero: PR but
    /// not SPR. The scale `s` is the largest of `|min Re H|`, `|H|` at the
    /// minimiser and the median of `|H|` on the circle (33 angles); not
    /// `max |Re H|`, which a pole near the circle makes huge enough to hide
    /// a negative minimum. With poles on the circle, `|H|` is that of the
    /// part left after splitting off the lossless terms, and `s` is at least
    /// `|Re|` of those. The gain grid uses the same rule. Default `1e-10`.
    pub zero_tol: f64,
    /// Poles with `| |p| - 1 | <= unit_circle_tol` are candidates for the
    /// unit circle; whether they are on it, inside or outside is then decided
    /// exactly (docs/analysis.md), never by this number alone. Default `1e-9`.
    pub unit_circle_tol: f64,
    /// Whether to compute a KYP certificate for SPR systems. Default `true`.
    pub certificate: bool,
}

impl Default for SprSettings {
    fn default() -> Self {
        Self {
            zero_tol: 1e-10,
            unit_circle_tol: 1e-9,
            certificate: true,
        }
    }
}

/// The PR/SPR verdict for a SISO `H(z)` (Definitions 1–2 and Theorem 1 of the paper).
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// All poles strictly inside the unit circle: Jury's test, and no pole
    /// within `unit_circle_tol` of the circle (Jury's recursion cannot tell a
    /// root exactly on the circle, e.g. `z = -1` of `3z^8 + 2z^5 + 2z^3 + 1`,
    /// from one just inside; such poles are treated as on the circle unless
    /// provably off it, see [`SprSettings::unit_circle_tol`]).
    pub stable: bool,
    /// The largest pole modulus.
    pub spectral_radius: f64,
    /// Positive real (Definition 1: analytic outside the circle, simple
    /// unit-circle poles with positive residues, `Re H >= 0` on the circle).
    pub positive_real: bool,
    /// Strictly positive real (Theorem 1: stable and `Re H > 0` on the circle).
    pub strictly_positive_real: bool,
    /// The infimum of `Re H(e^{j theta})` over the circle minus the poles on
    /// it, to `1e-10` relative wherever it is finite; `None` only where it is
    /// `-inf` (beside a pole on the circle). Computed exactly where the
    /// floating-point bound is wider (docs/analysis.md, with its limits).
    pub min_re: Option<f64>,
    /// An angle in `[0, pi]` attaining `min_re`, or the angle of a pole on
    /// the circle beside which `Re H` tends to it.
    pub theta_at_min: Option<f64>,
    /// `None` when `min_re` is proven to its stated accuracy; otherwise why
    /// not (e.g. the time limit), and `min_re` is then only a value `Re H`
    /// takes (an upper bound of the infimum), never a guess.
    pub min_re_unproven: Option<String>,
    /// The tolerance used for "touches zero".
    pub tolerance: f64,
    /// How the PR and SPR verdicts are proven (`stable` is always exact).
    pub certified: Certified,
    /// Poles of `H`.
    pub poles: Vec<Complex64>,
    /// Poles on the unit circle.
    pub unit_circle_poles: Vec<Complex64>,
    /// The KYP certificate (SPR systems, when requested and found).
    pub certificate: Option<Certificate>,
    /// The realisation the certificate refers to (controllable canonical form).
    pub realization: StateSpace,
}

/// How a PR/SPR verdict is proven (docs/analysis.md).
#[derive(Debug, Clone, PartialEq)]
pub enum Certified {
    /// Proven for the exact value of the input coefficients (every `f64` is
    /// a dyadic rational): by floating point with its rounding bounded, or
    /// by exact integer arithmetic where that bound is too wide.
    Exact,
    /// `min Re H` is proven within `±tolerance` of zero (or, with poles on
    /// the circle, the residue test passed within its tolerance): `H` is PR
    /// and not SPR up to a change of its feedthrough `d` by at most
    /// `tolerance`; the exact input may lie on either side of the boundary.
    Tolerance(f64),
    /// Not decided (the reason); `positive_real` and
    /// `strictly_positive_real` are then not claims.
    Undecided(String),
}

impl Certified {
    /// `exact`, `tolerance` or `undecided` (the JSON value).
    pub fn label(&self) -> &'static str {
        match self {
            Certified::Exact => "exact",
            Certified::Tolerance(_) => "tolerance",
            Certified::Undecided(_) => "undecided",
        }
    }

    /// Whether the verdict is proven (exactly or within the tolerance).
    pub fn is_proven(&self) -> bool {
        !matches!(self, Certified::Undecided(_))
    }
}

/// How often the exact big-integer path ran, since the process started
/// (or the last [`reset_exact_path_counts`]): the evidence that escalation
/// is rare (the benches report it against the number of verdicts they
/// asked for). Only the rare paths count, so the fast path pays nothing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExactPathCounts {
    /// Stable systems whose PR/SPR sign was decided in big integers
    /// (floating point could not prove it).
    pub sign: u64,
    /// `min_re` values proven on the exact polynomials (the floating-point
    /// rounding bound was wider than `1e-10 |min_re|`, or poles lie on or
    /// outside the circle).
    pub min_re: u64,
    /// Systems with poles on the circle decided by exact Definition 1.
    pub circle_poles: u64,
}

mod counts {
    use std::sync::atomic::AtomicU64;
    pub(super) static SIGN: AtomicU64 = AtomicU64::new(0);
    pub(super) static MIN_RE: AtomicU64 = AtomicU64::new(0);
    pub(super) static CIRCLE: AtomicU64 = AtomicU64::new(0);
}

fn count(c: &std::sync::atomic::AtomicU64) {
    c.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// The [`ExactPathCounts`] so far.
pub fn exact_path_counts() -> ExactPathCounts {
    use std::sync::atomic::Ordering::Relaxed;
    ExactPathCounts {
        sign: counts::SIGN.load(Relaxed),
        min_re: counts::MIN_RE.load(Relaxed),
        circle_poles: counts::CIRCLE.load(Relaxed),
    }
}

/// Sets the [`ExactPathCounts`] to zero.
pub fn reset_exact_path_counts() {
    use std::sync::atomic::Ordering::Relaxed;
    for c in [&counts::SIGN, &counts::MIN_RE, &counts::CIRCLE] {
        c.store(0, Relaxed);
    }
}

/// Decides PR and SPR for `h` exactly (no frequency sampling).
///
/// The minimum of `Re H` comes from the critical points of `Re H(theta)`, the
/// real roots of a Chebyshev series built from `N(z) D(1/z)`; see
/// [`frequency`](self) for the method. Poles on the unit circle are handled by
/// Definition 1: each must be simple with `Res(H, p) / p` real and positive,
/// and the lossless part is split off before the minimum is taken.
pub fn analyse(h: &TransferFunction, settings: &SprSettings) -> Result<Verdict> {
    analyse_with(h, settings, None)
}

/// [`analyse`] with the exact value of `H` given (e.g. the paper's `d` as
/// the exact rational `c (A + I)^-1 b`, not its rounding): the verdicts
/// certified `exact` are then proven for `exact`, which `h` approximates
/// (with the same denominator).
pub(crate) fn analyse_with(
    h: &TransferFunction,
    settings: &SprSettings,
    exact: Option<&exact::ExactTf>,
) -> Result<Verdict> {
    let own = exact::ExactTf::from_f64(h.num().coeffs(), h.den().coeffs());
    // Numerator and denominator scaled apart by powers of two (exact), so
    // that normalising neither underflows nor overflows: `H = 2^shift H'`.
    let (hb, shift) = balanced(h);
    let input = ExactInput {
        den: h.den(),
        tf: Some(exact.unwrap_or(&own)),
        escalate_touching: true,
        exact_min: true,
        shift,
    };
    // The realisation and certificate are of H itself (normalised as
    // before); the decision works on the balanced H' (same denominator).
    let hn = h.normalized();
    let realization = StateSpace::from_tf(&hn);
    let h = hb.normalized();
    let poles = h.poles()?;
    let spectral_radius = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let mut d = decide(&h, &poles, settings, true, &input)?;
    if shift != 0 {
        let f = |v: f64| libm::scalbn(v, shift);
        d.min_re = d.min_re.map(f);
        d.tolerance = f(d.tolerance);
        if let Certified::Tolerance(t) = d.certified {
            d.certified = Certified::Tolerance(f(t));
        }
        // A finite infimum beyond f64's range (e.g. a numerator led by
        // 1e308 over a denominator small on the circle) has no number to
        // print: a clear error, not an infinite value.
        if d.min_re.is_some_and(|m| !m.is_finite()) || !d.tolerance.is_finite() {
            return Err(crate::error::Error::IllConditioned(
                "min Re H is beyond the range of double precision (scale the numerator down)"
                    .into(),
            ));
        }
    }
    let mut verdict = Verdict {
        stable: d.stable,
        spectral_radius,
        positive_real: d.positive_real,
        strictly_positive_real: d.strictly_positive_real,
        min_re: d.min_re,
        theta_at_min: d.theta_at_min,
        min_re_unproven: d.min_re_unproven,
        tolerance: d.tolerance,
        certified: d.certified,
        poles,
        unit_circle_poles: d.unit_circle_poles,
        certificate: None,
        realization,
    };
    if verdict.strictly_positive_real && settings.certificate {
        verdict.certificate = kyp::certificate(&verdict.realization, &hn)?;
    }
    Ok(verdict)
}

/// Stability as [`analyse`] decides it.
pub(crate) struct Stability {
    /// The denominator is Schur (exactly), and no pole is on (or within
    /// `unit_circle_tol` of) the circle.
    pub(crate) stable: bool,
    /// Poles taken as on the unit circle: within `unit_circle_tol` of it,
    /// and not provably off it.
    pub(crate) unit_circle: Vec<Complex64>,
    /// Some pole outside: beyond `1 + unit_circle_tol`, or within the band
    /// and provably outside.
    pub(crate) outside: bool,
    /// A pole within `unit_circle_tol` of the circle and provably inside it.
    pub(crate) inside_band: Option<Complex64>,
}

/// Stability as [`analyse`] decides it: exact Schur stability of `den`
/// (root-inclusion discs around `poles`, its computed roots, where they
/// settle it, else the Schur–Cohn recursion in big integers, which tells a
/// root exactly on the circle, like `z = -1` of `3z^8 + 2z^5 + 2z^3 + 1`,
/// from one just inside), and the poles within `unit_circle_tol` of the circle sorted by [`side_of_circle`]:
/// provably outside (`1 + 6e-10` is not on the circle), provably inside, or
/// undecided, which is taken as on the circle (Definition 1).
pub(crate) fn stability(den: &Poly, poles: &[Complex64], settings: &SprSettings) -> Stability {
    let mut st = Stability {
        stable: false,
        unit_circle: Vec::new(),
        outside: false,
        inside_band: None,
    };
    let mut band_outside = false;
    for &p in poles {
        let r = p.norm();
        if (r - 1.0).abs() <= settings.unit_circle_tol {
            match side_of_circle(den, p) {
                Some(true) => band_outside = true,
                Some(false) => st.inside_band = Some(p),
                None => st.unit_circle.push(p),
            }
        }
        st.outside |= r > 1.0 + settings.unit_circle_tol;
    }
    st.outside |= band_outside;
    // The discs are a proof where they settle it (far cheaper than the exact
    // recursion, which the 10^6-point gain grid would otherwise run per point);
    // the big-integer Schur–Cohn recursion decides the rest.
    st.stable = st.unit_circle.is_empty()
        && st.inside_band.is_none()
        && !band_outside
        && schur_by_discs(den, poles).unwrap_or_else(|| is_schur(den));
    st
}

/// Whether the computed root `p` of `den` is provably outside (`Some(true)`)
/// or inside (`Some(false)`) the unit circle. Some root of `den` lies within
/// `n |D(p)| / |D'(p)|` of `p` (as `D'/D = sum 1/(z - r_i)`); with the
/// rounding of Horner's scheme bounded (`8 (n + 1) eps` times the sums of the
/// moduli of the terms), a disc of that radius that misses the circle puts a
/// root on that side of it. Roots exactly on the circle, and multiple ones,
/// give discs that meet it: `None`.
fn side_of_circle(den: &Poly, p: Complex64) -> Option<bool> {
    let c = den.coeffs();
    let n = c.len() - 1;
    if n == 0 {
        return None;
    }
    let [v, dv, _] = den.eval_with_derivatives(p);
    let ap = p.norm();
    // Horner in moduli: sum |c_i| |p|^(n-i) and its derivative.
    let (mut m0, mut m1) = (0.0_f64, 0.0_f64);
    for &ci in c {
        m1 = m1 * ap + m0;
        m0 = m0 * ap + ci.abs();
    }
    let g = 8.0 * (n as f64 + 1.0) * f64::EPSILON;
    let upper = v.norm() + g * m0 + f64::MIN_POSITIVE;
    let lower = dv.norm() - g * m1 - f64::MIN_POSITIVE;
    if lower.is_nan() || lower <= 0.0 {
        return None;
    }
    let r = n as f64 * upper / lower * (1.0 + 1e-12) + 4.0 * f64::EPSILON;
    if !r.is_finite() {
        None
    } else if ap - r > 1.0 {
        Some(true)
    } else if ap + r < 1.0 {
        Some(false)
    } else {
        None
    }
}

/// The PR/SPR decision of [`analyse`] without realisation and certificate.
pub(crate) struct Decision {
    pub(crate) stable: bool,
    pub(crate) positive_real: bool,
    pub(crate) strictly_positive_real: bool,
    pub(crate) min_re: Option<f64>,
    pub(crate) theta_at_min: Option<f64>,
    pub(crate) min_re_unproven: Option<String>,
    pub(crate) tolerance: f64,
    pub(crate) certified: Certified,
    pub(crate) unit_circle_poles: Vec<Complex64>,
}

/// What [`decide`] needs to prove its verdicts for the exact input.
pub(crate) struct ExactInput<'a> {
    /// The denominator as given (its exact value is the exact denominator
    /// up to a positive factor): the root-inclusion discs of
    /// [`schur_by_discs`] are taken for it.
    pub(crate) den: &'a Poly,
    /// The exact `H` (`None`: the exact value of `den` and of `h`'s numerator).
    pub(crate) tf: Option<&'a exact::ExactTf>,
    /// Whether a minimum within the tolerance of zero is checked exactly
    /// (exact when `Re H` touches zero exactly; else the tolerance verdict).
    /// The gain grid does without (its verdicts there are `tolerance`).
    pub(crate) escalate_touching: bool,
    /// Whether `min_re` must be the true infimum to `1e-10` relative (what
    /// [`analyse`] reports): where the floating-point value's rounding bound
    /// is wider, or poles on the circle make it unbounded, it is computed
    /// exactly by [`exact::infimum_within`]. The gain grid does without (it
    /// reports no minimum).
    pub(crate) exact_min: bool,
    /// `tf = 2^shift h` (the power of two [`analyse`] scales by).
    pub(crate) shift: i32,
}

/// Sturm-sequence evaluations the exact sign decision may spend.
const EXACT_BUDGET: usize = 20_000;

/// `min_re` is reported to this relative accuracy (docs/analysis.md).
const MIN_RE_ACCURACY: f64 = 1e-10;

/// Wall-clock limit of the proof of `min_re`'s accuracy (docs/analysis.md);
/// beyond it `min_re` is a value `Re H` takes and says that it is unproven.
const MIN_RE_TIME_LIMIT: std::time::Duration = std::time::Duration::from_secs(10);

/// Subdivisions the proof of `min_re`'s accuracy may spend (the time limit
/// usually comes first).
const MIN_RE_BUDGET: usize = 2_000_000;

/// `min_re` near zero is reported to within this times the tolerance's
/// scale `s` of [`zero_tolerance`] (where `1e-10 |min_re|` is smaller).
const MIN_RE_FLOOR: f64 = 1e-20;

/// Points `x = cos(theta)` to start the exact minimisation from: the ends,
/// the floating-point argmin `theta`, the pole angles (with points across
/// the width `1 - |p|` of the dip or peak beside a pole near the circle) and
/// 33 equally spaced angles.
fn min_seeds(h: &TransferFunction, theta: f64) -> Vec<f64> {
    let mut seeds: Vec<f64> = vec![-1.0, 1.0];
    if theta.is_finite() {
        seeds.push(theta.cos());
    }
    let poles = h.poles().unwrap_or_default();
    for p in poles.iter().filter(|p| p.im >= 0.0) {
        let (a, w) = (p.arg(), (1.0 - p.norm()).abs().max(1e-15));
        seeds.push(a.cos());
        if p.norm() > 0.5 {
            for k in [0.25, 0.5, 1.0, 2.0, 4.0, 16.0] {
                seeds.push((a + k * w).cos());
                seeds.push((a - k * w).cos());
            }
        }
    }
    for i in 0..=32 {
        seeds.push((std::f64::consts::PI * i as f64 / 32.0).cos());
    }
    seeds
}

/// `inf Re H` of the exact `H`, in the units of the balanced `h` the
/// decision works on (`H = 2^shift h`), proven to `1e-10` relative (or
/// [`MIN_RE_FLOOR`] of the scale) by [`exact::infimum_within`], from the
/// seeds of [`min_seeds`] and `extra`. `no_poles`: `D` is Schur.
fn exact_infimum(
    h: &TransferFunction,
    ex: &exact::ExactTf,
    shift: i32,
    theta: f64,
    extra: &[f64],
    no_poles: bool,
) -> exact::Within {
    count(&counts::MIN_RE);
    let r = ex.re_numerator();
    let q = ex.re_denominator();
    let mut seeds = min_seeds(h, theta);
    seeds.extend_from_slice(extra);
    let t = if theta.is_finite() { theta } else { 0.0 };
    let acc = exact::Accuracy {
        // (a margin for the roundings of U and L to f64)
        rel: 0.99 * MIN_RE_ACCURACY,
        floor: MIN_RE_FLOOR * zero_scale(h, t),
        deadline: Some(std::time::Instant::now() + MIN_RE_TIME_LIMIT),
    };
    let mut budget = exact::Budget {
        evaluations: MIN_RE_BUDGET,
    };
    exact::infimum_within(
        &r,
        &q,
        ex.exp - shift as i64,
        &seeds,
        no_poles,
        acc,
        &mut budget,
    )
}

/// `min_re`, `theta_at_min` and `min_re_unproven` from [`exact_infimum`]
/// (`None`: `-inf`). An unproven result keeps the smaller of its value
/// (one `Re H` takes, exactly) in place of the one there.
fn set_min(d: &mut Decision, inf: &exact::Within) {
    match inf {
        exact::Within::Proven(exact::Infimum::NegInfinity) => {
            d.min_re = None;
            d.theta_at_min = None;
            d.min_re_unproven = None;
        }
        exact::Within::Proven(exact::Infimum::Finite { value, x }) => {
            d.min_re = Some(*value);
            d.theta_at_min = Some(x.clamp(-1.0, 1.0).acos());
            d.min_re_unproven = None;
        }
        exact::Within::Unproven { best, reason } => {
            if let Some((value, x)) = *best {
                d.min_re = Some(value);
                d.theta_at_min = Some(x.clamp(-1.0, 1.0).acos());
            }
            d.min_re_unproven = Some(reason.clone());
        }
    }
}

/// Largest degree of `R(x)` the exact path takes on (beyond it, big-integer
/// Sturm sequences take too long for an interactive answer).
const EXACT_MAX_DEGREE: usize = 160;

/// Decides PR and SPR for a normalised `h` with poles `poles` (its
/// denominator's roots): what [`analyse`] reports, and what the gain grid
/// classifies, so that the two always agree. With `min_if_unstable` false,
/// `min Re H` of an unstable `h` without unit-circle poles (which is neither
/// PR nor SPR whatever it is) is not computed.
///
/// Stability is always exact: root-inclusion discs where they settle it,
/// else the Schur–Cohn recursion in big integers. The sign of `min Re H` is
/// taken from floating point only where that is proven (every critical point
/// enclosed, and `min Re H` farther from the decision thresholds than its
/// rounding bound); otherwise it is decided exactly on the integer
/// polynomials (docs/analysis.md), and `min Re H` is re-evaluated exactly.
pub(crate) fn decide(
    h: &TransferFunction,
    poles: &[Complex64],
    settings: &SprSettings,
    min_if_unstable: bool,
    input: &ExactInput<'_>,
) -> Result<Decision> {
    let own = std::cell::OnceCell::new();
    let ex = || -> &exact::ExactTf {
        input.tf.unwrap_or_else(|| {
            own.get_or_init(|| exact::ExactTf::from_f64(h.num().coeffs(), input.den.coeffs()))
        })
    };
    let stable = match schur_by_discs(input.den, poles) {
        Some(b) => b,
        None => exact::schur(&ex().den),
    };
    let mut d = Decision {
        stable,
        positive_real: false,
        strictly_positive_real: false,
        min_re: None,
        theta_at_min: None,
        min_re_unproven: None,
        tolerance: 0.0,
        certified: Certified::Exact,
        unit_circle_poles: Vec::new(),
    };
    if stable {
        let ext = real_part_extrema(h.num(), h.den(), &pole_seeds(poles)).ok();
        let (min, theta) = ext.map_or((f64::NAN, 0.0), |e| (e.min, e.theta_at_min));
        let tol = if min.is_finite() {
            zero_tolerance(h, min, theta, settings.zero_tol)
        } else {
            0.0
        };
        let eb = re_h_error_bound(h, theta);
        d.tolerance = tol;
        d.min_re = Some(min);
        d.theta_at_min = Some(theta);
        let proven = ext.is_some_and(|e| e.enclosed) && min.is_finite() && eb.is_finite();
        if proven && min - eb > tol {
            d.positive_real = true;
            d.strictly_positive_real = true;
        } else if proven && min + eb < -tol {
        } else if proven && min.abs() + eb <= tol && !input.escalate_touching {
            d.positive_real = true;
            d.certified = Certified::Tolerance(tol);
        } else {
            count(&counts::SIGN);
            escalate(h, ex(), input.shift, settings, theta, &mut d);
            return Ok(d);
        }
        // The verdict is proven; the value is reported to 1e-10 relative,
        // computed exactly where its rounding bound is wider than that.
        if input.exact_min && !(eb <= MIN_RE_ACCURACY * min.abs()) {
            let inf = exact_infimum(h, ex(), input.shift, theta, &[], true);
            set_min(&mut d, &inf);
        }
        return Ok(d);
    }
    // Not Schur (exactly). PR is still possible with simple poles on the
    // circle (Definition 1); those are exactly the common roots of D and
    // its reverse (or pairs r, 1/r, one of them outside).
    let st = stability(h.den(), poles, settings);
    let candidates = !st.unit_circle.is_empty() || st.inside_band.is_some();
    if candidates && !st.outside && exact::has_reciprocal_roots(&ex().den) {
        d.unit_circle_poles = st.unit_circle.clone();
        if d.unit_circle_poles.is_empty() {
            // The poles near the circle are inside by the discs, yet D has
            // reciprocal roots: nothing floating point can resolve.
            d.certified = Certified::Undecided(
                "poles within the rounding error of the unit circle that floating point cannot place"
                    .into(),
            );
            return Ok(d);
        }
        // The infimum of the exact Re H, with the poles on the circle.
        let within = input
            .exact_min
            .then(|| exact_infimum(h, ex(), input.shift, f64::NAN, &[], false));
        if let Some(w @ exact::Within::Unproven { .. }) = &within {
            set_min(&mut d, w);
        }
        let inf = match within {
            Some(exact::Within::Proven(i)) => Some(i),
            _ => None,
        };
        if inf == Some(exact::Infimum::NegInfinity) {
            // Re H tends to -inf beside a pole on the circle: negative
            // somewhere, so not PR, exactly.
            d.certified = Certified::Exact;
            return Ok(d);
        }
        let exact_min = match inf {
            Some(exact::Infimum::Finite { value, x }) => Some((value, x.clamp(-1.0, 1.0).acos())),
            _ => None,
        };
        match marginal_min_re(h, &d.unit_circle_poles, settings.zero_tol)? {
            Some((min, theta, tol)) => {
                if min.is_nan() {
                    return Err(crate::error::Error::IllConditioned(
                        "min Re H evaluates to NaN (the coefficients overflow double precision)"
                            .into(),
                    ));
                }
                let (min, theta) = exact_min.unwrap_or_else(|| {
                    let (mut min, mut theta) = (min, theta);
                    for p in &d.unit_circle_poles {
                        let a = p.arg().abs();
                        for t in [a - 1e-2, a + 1e-2] {
                            if !(0.0..=std::f64::consts::PI).contains(&t) {
                                continue;
                            }
                            let v = h.freq_response(t).re;
                            if v < min {
                                (min, theta) = (v, t);
                            }
                        }
                    }
                    (min, theta)
                });
                d.min_re = Some(min);
                d.theta_at_min = Some(theta);
                d.tolerance = tol;
                d.positive_real = touches_zero(min, tol).0;
                // Re H below -tol (an exact value) disproves PR exactly.
                d.certified = if exact_min.is_some() && min < -tol {
                    Certified::Exact
                } else {
                    Certified::Tolerance(tol)
                };
            }
            None => {
                // Repeated poles on the circle, or a residue with Res/p not
                // real and positive: not PR, with the residue test's
                // tolerance (exactly, where Re H is below zero somewhere).
                d.certified = Certified::Tolerance(settings.zero_tol);
                if let Some((min, theta)) = exact_min {
                    d.min_re = Some(min);
                    d.theta_at_min = Some(theta);
                    d.tolerance = zero_tolerance(h, min, theta, settings.zero_tol);
                    if min < -d.tolerance {
                        d.certified = Certified::Exact;
                    }
                }
            }
        }
        // Definition 1 in exact arithmetic (simple poles, residue signs,
        // Re H >= 0): the floating-point residue test above is then only the
        // fallback for a budget that ran out.
        let mut budget = exact::Budget {
            evaluations: EXACT_BUDGET,
        };
        count(&counts::CIRCLE);
        if let Some(pr) = exact::pr_with_circle_poles(ex(), &mut budget) {
            d.positive_real = pr;
            d.strictly_positive_real = false;
            d.certified = Certified::Exact;
        }
        return Ok(d);
    }
    // Some root outside (or, with the candidates, provably no root on the
    // circle): neither PR nor SPR, exactly.
    if min_if_unstable && st.unit_circle.is_empty() {
        if let Ok(ext) = real_part_extrema(h.num(), h.den(), &pole_seeds(poles)) {
            if ext.min.is_finite() {
                d.tolerance = zero_tolerance(h, ext.min, ext.theta_at_min, settings.zero_tol);
                d.min_re = Some(ext.min);
                d.theta_at_min = Some(ext.theta_at_min);
                let eb = re_h_error_bound(h, ext.theta_at_min);
                if input.exact_min && !(ext.enclosed && eb <= MIN_RE_ACCURACY * ext.min.abs()) {
                    let inf = exact_infimum(h, ex(), input.shift, ext.theta_at_min, &[], false);
                    set_min(&mut d, &inf);
                }
            }
        }
    } else if min_if_unstable && input.exact_min {
        // Poles on the circle and outside: Re H may still be bounded below.
        let inf = exact_infimum(h, ex(), input.shift, f64::NAN, &[], false);
        set_min(&mut d, &inf);
        {
            if let Some(m) = d.min_re {
                d.tolerance =
                    zero_tolerance(h, m, d.theta_at_min.unwrap_or(0.0), settings.zero_tol);
            }
        }
    }
    Ok(d)
}

/// The exact sign decision for a Schur-stable `H` (see [`decide`]), with
/// `min Re H` re-evaluated exactly from the floating-point argmin and
/// further seeds, polished by Newton's method on exact values.
fn escalate(
    h: &TransferFunction,
    ex: &exact::ExactTf,
    shift: i32,
    settings: &SprSettings,
    theta: f64,
    d: &mut Decision,
) {
    let r = ex.re_numerator();
    if r.degree() > EXACT_MAX_DEGREE {
        d.positive_real = false;
        d.strictly_positive_real = false;
        d.certified = Certified::Undecided(format!(
            "floating point cannot bound min Re H's rounding, and R(x) of degree {} exceeds the exact path's limit {EXACT_MAX_DEGREE}",
            r.degree()
        ));
        return;
    }
    let mut budget = exact::Budget {
        evaluations: EXACT_BUDGET,
    };
    let Some(sign) = exact::sign_on_unit_interval(&r, &mut budget) else {
        d.positive_real = false;
        d.strictly_positive_real = false;
        d.certified = Certified::Undecided(
            "the real roots of R(x) are too close to separate within the exact path's budget"
                .into(),
        );
        return;
    };
    // The infimum, proven to 1e-10 relative: the exact sign's witness is
    // one more seed (a value Re H takes below zero).
    let extra: Vec<f64> = match &sign {
        exact::SignOnInterval::Negative { at } => vec![at.to_f64()],
        _ => Vec::new(),
    };
    let inf = if sign == exact::SignOnInterval::Touches {
        // R >= 0 with a root: the infimum is 0 exactly.
        None
    } else {
        Some(exact_infimum(h, ex, shift, theta, &extra, true))
    };
    let (m, x) = match &inf {
        None => {
            // Where: the exact minimiser of the seeds.
            let q = ex.re_denominator();
            let seeds = min_seeds(h, theta);
            (
                0.0,
                exact::minimise(&r, &q, ex.exp - shift as i64, &seeds).1,
            )
        }
        Some(exact::Within::Proven(exact::Infimum::Finite { value, x })) => (*value, *x),
        Some(exact::Within::Unproven {
            best: Some((value, x)),
            reason,
        }) => {
            d.min_re_unproven = Some(reason.clone());
            (*value, *x)
        }
        Some(other) => {
            // Cannot happen for a Schur D (Re H is bounded and continuous),
            // but never guess: say so.
            d.positive_real = false;
            d.strictly_positive_real = false;
            d.certified = Certified::Undecided(format!(
                "the exact minimum of Re H failed ({other:?}) though the sign of R is known"
            ));
            return;
        }
    };
    let tol = if m.is_finite() {
        zero_tolerance(h, m, x.acos(), settings.zero_tol)
    } else {
        d.tolerance
    };
    d.min_re = Some(m);
    d.theta_at_min = Some(x.clamp(-1.0, 1.0).acos());
    d.tolerance = tol;
    match sign {
        exact::SignOnInterval::Touches => {
            d.positive_real = true;
            d.strictly_positive_real = false;
            d.certified = Certified::Exact;
        }
        exact::SignOnInterval::Positive if m > tol => {
            d.positive_real = true;
            d.strictly_positive_real = true;
            d.certified = Certified::Exact;
        }
        exact::SignOnInterval::Negative { .. } if m < -tol => {
            d.positive_real = false;
            d.strictly_positive_real = false;
            d.certified = Certified::Exact;
        }
        _ => {
            // Within the tolerance of zero, on one side of it exactly: the
            // tolerance rule (PR, not SPR), said as such.
            d.positive_real = true;
            d.strictly_positive_real = false;
            d.certified = Certified::Tolerance(tol);
        }
    }
}

/// A bound on the rounding error of `Re H(e^{j theta})` evaluated by
/// Horner's scheme: `gamma (sum |n_i| + |H| sum |d_i|) / |D|` (first order,
/// doubled), infinite where `D(e^{j theta})` is too small to divide by. It
/// grows like `1 / min |D|`: the reason poles near the circle escalate.
fn re_h_error_bound(h: &TransferFunction, theta: f64) -> f64 {
    let z = crate::lti::unit(theta);
    let n = h.den().degree().max(h.num().degree()) as f64;
    let nv = h.num().eval_complex(z);
    let dv = h.den().eval_complex(z);
    let dm = dv.norm();
    if !(dm > 0.0) {
        return f64::INFINITY;
    }
    let hm = nv.norm() / dm;
    let g = 8.0 * (n + 2.0) * f64::EPSILON;
    let b = g * (h.num().norm1() + hm * h.den().norm1()) / dm + hm * 4.0 * f64::EPSILON;
    if b.is_finite() { b } else { f64::INFINITY }
}

/// Schur stability of `den` (exactly, for its coefficients as given) from
/// root-inclusion discs around the computed roots `poles`: for distinct
/// `z_i`, every root lies in the union of the discs
/// `|z - z_i| <= n |D(z_i)| / |lead prod_{j != i} (z_i - z_j)|`
/// (Gerschgorin on the Durand–Kerner matrix), with `|D(z_i)|` enlarged by
/// the rounding of Horner's scheme; a disc meeting no other holds exactly
/// one root. `Some(true)` when every disc lies inside the unit circle,
/// `Some(false)` when an isolated disc lies outside it, else `None`.
pub(crate) fn schur_by_discs(den: &Poly, poles: &[Complex64]) -> Option<bool> {
    let c = den.coeffs();
    let n = c.len() - 1;
    if n == 0 {
        return Some(true);
    }
    if poles.len() != n || poles.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let lead = c[0].abs();
    let g = 8.0 * (n as f64 + 1.0) * f64::EPSILON;
    let mut radius = Vec::with_capacity(n);
    for (i, &zi) in poles.iter().enumerate() {
        let v = den.eval_complex(zi);
        let az = zi.norm();
        let mut m0 = 0.0_f64;
        for &ci in c {
            m0 = m0 * az + ci.abs();
        }
        let mut prod = lead;
        for (j, &zj) in poles.iter().enumerate() {
            if j != i {
                prod *= (zi - zj).norm();
            }
        }
        if !(prod > 0.0) || !prod.is_finite() {
            return None;
        }
        let r = n as f64 * (v.norm() + g * m0 + f64::MIN_POSITIVE) / prod * (1.0 + 1e-12)
            + 4.0 * f64::EPSILON * (1.0 + az);
        if !r.is_finite() {
            return None;
        }
        radius.push(r);
    }
    if poles.iter().zip(&radius).all(|(z, r)| z.norm() + r < 1.0) {
        return Some(true);
    }
    for (i, (z, r)) in poles.iter().zip(&radius).enumerate() {
        if z.norm() - r > 1.0
            && (0..n).all(|j| j == i || (z - poles[j]).norm() > (r + radius[j]) * (1.0 + 1e-12))
        {
            return Some(false);
        }
    }
    None
}

/// `(h', k)` with `h = 2^k h'` and the numerator and denominator of `h'`
/// each scaled by a power of two (exactly) so that its largest coefficient
/// is in `[1, 2)`, unless that would make a coefficient subnormal.
fn balanced(h: &TransferFunction) -> (TransferFunction, i32) {
    fn exponent(p: &Poly) -> i32 {
        let m = p.coeffs().iter().fold(0.0_f64, |a, c| a.max(c.abs()));
        if m == 0.0 {
            return 0;
        }
        let e = libm::ilogb(m);
        let smallest = p
            .coeffs()
            .iter()
            .filter(|c| **c != 0.0)
            .fold(f64::INFINITY, |a, c| a.min(c.abs()));
        // Scaling by 2^-e must keep every coefficient normal and finite.
        if libm::ilogb(smallest) - e < -1020 {
            0
        } else {
            e
        }
    }
    let (en, ed) = (exponent(h.num()), exponent(h.den()));
    if en == 0 && ed == 0 {
        return (h.clone(), 0);
    }
    let scale = |p: &Poly, e: i32| {
        Poly::from_vec_unchecked(p.coeffs().iter().map(|c| libm::scalbn(*c, -e)).collect())
    };
    let t = TransferFunction::from_polys(scale(h.num(), en), scale(h.den(), ed))
        .unwrap_or_else(|_| h.clone());
    (t, en - ed)
}

/// The "touches zero" tolerance, the one rule for every PR/SPR decision
/// ([`analyse`], the gain grid): `zero_tol * max(|min Re H|, zero_scale)`,
/// `zero_scale` the larger of `|H|` at the minimiser and the median of `|H|`
/// over 33 equally spaced angles (a median, so that the narrow peak of a
/// pole near the circle does not inflate it, as `max |Re H|` did, hiding
/// negative minima).
pub(crate) fn zero_tolerance(h: &TransferFunction, min: f64, theta: f64, zero_tol: f64) -> f64 {
    zero_tol * min.abs().max(zero_scale(h, theta))
}

/// `(PR, SPR)` of a stable `H` from `min Re H` and the tolerance of
/// [`zero_tolerance`]: within the tolerance of zero is PR, not SPR.
pub(crate) fn touches_zero(min: f64, tol: f64) -> (bool, bool) {
    (min >= -tol, min > tol)
}

/// `e^{j pi i / 32}`, `i = 0..=32`, as [`crate::lti::unit`] gives them.
fn zero_scale_angles() -> &'static [Complex64; 33] {
    static ANGLES: std::sync::OnceLock<[Complex64; 33]> = std::sync::OnceLock::new();
    ANGLES.get_or_init(|| {
        std::array::from_fn(|i| crate::lti::unit(std::f64::consts::PI * i as f64 / 32.0))
    })
}

/// The scale of `H` for the "touches zero" tolerance (see [`zero_tolerance`]).
fn zero_scale(h: &TransferFunction, theta: f64) -> f64 {
    let mut mags = [0.0; 33];
    let mut n = 0;
    for &z in zero_scale_angles() {
        // |N| / |D|: no complex division.
        let m = modulus(h.num().eval_complex(z)) / modulus(h.den().eval_complex(z));
        if m.is_finite() {
            mags[n] = m;
            n += 1;
        }
    }
    let median = if n == 0 {
        0.0
    } else {
        // The element a sort would put at n / 2.
        *mags[..n].select_nth_unstable_by(n / 2, f64::total_cmp).1
    };
    let at = h.freq_response(theta).norm();
    let s = if at.is_finite() {
        at.max(median)
    } else {
        median
    };
    if s.is_finite() { s } else { f64::MAX }
}

/// `|v|`: the root of `|v|^2` where that neither overflows nor underflows
/// (within an ulp or two of `hypot`, and much cheaper), else `hypot`.
fn modulus(v: Complex64) -> f64 {
    let q = v.norm_sqr();
    if (1e-290..1e290).contains(&q) {
        q.sqrt()
    } else {
        v.norm()
    }
}

/// `min Re H` for `H` with simple unit-circle poles whose residues satisfy
/// Definition 1 (`Res/p` real, nonnegative); `None` when the residue condition
/// fails or poles are repeated (then `H` is not PR).
fn marginal_min_re(
    h: &TransferFunction,
    uc: &[Complex64],
    zero_tol: f64,
) -> Result<Option<(f64, f64, f64)>> {
    // Simple poles only.
    for (i, p) in uc.iter().enumerate() {
        if uc[i + 1..].iter().any(|q| (p - q).norm() < 1e-6) {
            return Ok(None);
        }
    }
    let dden = h.den().derivative();
    let scale = h.num().norm1() / h.den().norm1() + 1.0;
    let mut constant = 0.0;
    let mut residues = Vec::with_capacity(uc.len());
    for &p in uc {
        let res = h.num().eval_complex(p) / dden.eval_complex(p);
        let rho = res / p;
        if rho.im.abs() > 1e-11 * scale || rho.re < -1e-9 * scale {
            return Ok(None);
        }
        constant += -rho.re / 2.0;
        residues.push(res);
    }
    // H = A/D_u + N_rest/D_s with D = D_u D_s.
    let du = Poly::from_roots(uc, 1.0);
    let (ds, _) = h.den().div_rem(&du)?;
    let mut a = vec![Complex64::new(0.0, 0.0); uc.len()];
    for (i, res) in residues.iter().enumerate() {
        let others: Vec<Complex64> = uc
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(_, &q)| q)
            .collect();
        // Expand prod (z - q), ascending powers.
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for q in others {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (k, &ck) in c.iter().enumerate() {
                next[k + 1] += ck;
                next[k] -= ck * q;
            }
            c = next;
        }
        for (k, ck) in c.iter().enumerate() {
            a[k] += ck * res;
        }
    }
    let a_poly = Poly::from_vec_unchecked(a.iter().rev().map(|c| c.re).collect());
    let rest_num_full = h.num().lin_comb(1.0, &a_poly.mul(&ds), -1.0);
    let (rest_num, _) = rest_num_full.div_rem(&du)?;
    let ext = if ds.degree() == 0 {
        let v = rest_num.eval(0.0) / ds.leading();
        RealPartExtrema {
            min: v,
            theta_at_min: 0.0,
            max: v,
            enclosed: true,
        }
    } else {
        let seeds = pole_seeds(&ds.roots()?);
        real_part_extrema(&rest_num, &ds, &seeds)?
    };
    // The tolerance rule of `zero_tolerance`, on the part whose minimum is
    // taken (`|H|` itself is unbounded at the unit-circle poles, where the
    // minimiser may lie), and at least `|constant|` (`Re` of the split-off part).
    let min = ext.min + constant;
    let theta = ext.theta_at_min;
    let rest = TransferFunction::from_polys(rest_num, ds)?;
    let tol = zero_tolerance(&rest, min, theta, zero_tol).max(zero_tol * constant.abs());
    Ok(Some((min, theta, tol)))
}

/// `min_theta Re H` alone (no verdict), for `H = N/D` with no unit-circle poles.
pub fn min_real_part(h: &TransferFunction) -> Result<RealPartExtrema> {
    let poles = h.poles()?;
    if poles.iter().any(|p| (p.norm() - 1.0).abs() <= 1e-12) {
        return Err(crate::error::Error::UnitCirclePoles {
            what: "min Re H".into(),
        });
    }
    real_part_extrema(h.num(), h.den(), &pole_seeds(&poles))
}
