//! Positive realness, exactly (docs/theory.md): PR/SPR verdicts from polynomial roots,
//! KYP certificates, and the paper's own conditions (Tao–Ioannou Theorem 2).

mod frequency;
mod kyp;
mod lyapunov;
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
    /// Poles with `| |p| - 1 | <= unit_circle_tol` are on the unit circle,
    /// unless a root-inclusion disc proves them off it: then provably
    /// outside counts as outside (not PR), provably inside is an
    /// `IllConditioned` error (no confident verdict so close to a pole).
    /// Default `1e-9`.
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
    /// `min_theta Re H(e^{j theta})`, where it is defined (`None` with poles on
    /// the unit circle that make it unbounded below).
    pub min_re: Option<f64>,
    /// An angle in `[0, pi]` attaining `min_re`.
    pub theta_at_min: Option<f64>,
    /// The tolerance used for "touches zero".
    pub tolerance: f64,
    /// Poles of `H`.
    pub poles: Vec<Complex64>,
    /// Poles on the unit circle.
    pub unit_circle_poles: Vec<Complex64>,
    /// The KYP certificate (SPR systems, when requested and found).
    pub certificate: Option<Certificate>,
    /// The realisation the certificate refers to (controllable canonical form).
    pub realization: StateSpace,
}

/// Decides PR and SPR for `h` exactly (no frequency sampling).
///
/// The minimum of `Re H` comes from the critical points of `Re H(theta)`, the
/// real roots of a Chebyshev series built from `N(z) D(1/z)`; see
/// [`frequency`](self) for the method. Poles on the unit circle are handled by
/// Definition 1: each must be simple with `Res(H, p) / p` real and positive,
/// and the lossless part is split off before the minimum is taken.
pub fn analyse(h: &TransferFunction, settings: &SprSettings) -> Result<Verdict> {
    let h = h.normalized();
    let realization = StateSpace::from_tf(&h);
    let poles = h.poles()?;
    let spectral_radius = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let d = decide(&h, &poles, settings, true)?;
    let mut verdict = Verdict {
        stable: d.stable,
        spectral_radius,
        positive_real: d.positive_real,
        strictly_positive_real: d.strictly_positive_real,
        min_re: d.min_re,
        theta_at_min: d.theta_at_min,
        tolerance: d.tolerance,
        poles,
        unit_circle_poles: d.unit_circle_poles,
        certificate: None,
        realization,
    };
    if verdict.strictly_positive_real && settings.certificate {
        verdict.certificate = kyp::certificate(&verdict.realization, &h)?;
    }
    Ok(verdict)
}

/// Stability as [`analyse`] decides it.
pub(crate) struct Stability {
    /// Jury's test on the denominator holds, and no pole is on (or within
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

/// Stability as [`analyse`] decides it: Jury's test on `den` (which in
/// double-double still cannot tell a root exactly on the circle, like
/// `z = -1` of `3z^8 + 2z^5 + 2z^3 + 1`, from one just inside), and the
/// poles within `unit_circle_tol` of the circle sorted by [`side_of_circle`]:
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
    st.stable =
        st.unit_circle.is_empty() && st.inside_band.is_none() && !band_outside && is_schur(den);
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
    pub(crate) tolerance: f64,
    pub(crate) unit_circle_poles: Vec<Complex64>,
}

/// Decides PR and SPR for a normalised `h` with poles `poles` (its
/// denominator's roots): what [`analyse`] reports, and what the gain grid
/// classifies, so that the two always agree. With `min_if_unstable` false,
/// `min Re H` of an unstable `h` without unit-circle poles (which is neither
/// PR nor SPR whatever it is) is not computed.
pub(crate) fn decide(
    h: &TransferFunction,
    poles: &[Complex64],
    settings: &SprSettings,
    min_if_unstable: bool,
) -> Result<Decision> {
    let st = stability(h.den(), poles, settings);
    if let (Some(p), false) = (st.inside_band, st.outside) {
        // Re H swings by |Res| / (1 - |p|) within that distance of the pole's
        // angle, far beyond what double precision resolves at the 1e-10 the
        // tolerance asks for: no confident verdict.
        return Err(crate::error::Error::IllConditioned(format!(
            "a pole at radius 1 - {:.1e} lies within unit_circle_tol = {:e} of the unit circle \
             (provably inside it): the verdict would rest on Re H within that distance of a pole",
            1.0 - p.norm(),
            settings.unit_circle_tol
        )));
    }
    let (stable, uc, outside) = (st.stable, st.unit_circle, st.outside);
    let mut d = Decision {
        stable,
        positive_real: false,
        strictly_positive_real: false,
        min_re: None,
        theta_at_min: None,
        tolerance: 0.0,
        unit_circle_poles: uc,
    };
    if stable || (d.unit_circle_poles.is_empty() && min_if_unstable) {
        let ext = real_part_extrema(h.num(), h.den(), &pole_seeds(poles))?;
        if !ext.min.is_finite() {
            // E.g. a numerator coefficient of 1e308: Re H overflows.
            return Err(crate::error::Error::IllConditioned(format!(
                "min Re H evaluates to {} (the coefficients overflow double precision)",
                ext.min
            )));
        }
        let tol = zero_tolerance(h, ext.min, ext.theta_at_min, settings.zero_tol);
        d.min_re = Some(ext.min);
        d.theta_at_min = Some(ext.theta_at_min);
        d.tolerance = tol;
        if stable {
            (d.positive_real, d.strictly_positive_real) = touches_zero(ext.min, tol);
        }
    } else if d.unit_circle_poles.is_empty() {
        // Unstable, min Re H not wanted: neither PR nor SPR.
    } else if let Some((min, theta, tol)) =
        marginal_min_re(h, &d.unit_circle_poles, settings.zero_tol)?
    {
        if min.is_nan() {
            return Err(crate::error::Error::IllConditioned(
                "min Re H evaluates to NaN (the coefficients overflow double precision)".into(),
            ));
        }
        // Any imaginary part of `Res/p` makes `Re H` dip (like
        // `Im(rho) cot(delta/2)`, unbounded) beside the pole; the residue
        // test allows `1e-11` (relative) for rounding. As a safeguard, Re H
        // itself `1e-2` to either side of each unit-circle pole (far enough
        // for its rounding error, about `eps / delta^2`) must not go below
        // the split-off minimum.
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
        d.min_re = Some(min);
        d.theta_at_min = Some(theta);
        d.tolerance = tol;
        d.positive_real = !outside && touches_zero(min, tol).0;
    }
    Ok(d)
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
