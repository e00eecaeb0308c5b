//! KYP certificates (the paper's Lemma 2, in the standard scaling) from the
//! stabilising solution of the positive-real Riccati equation.
//!
//! For `H(z) = c (zI - A)^-1 b + d` with `A` Schur, a certificate of strict
//! positive realness is `P = P^T > 0` with
//!
//! ```text
//! M = [[A^T P A - P, A^T P b - c^T], [b^T P A - c, b^T P b - 2 d]] < 0.
//! ```
//!
//! We compute it as the stabilising solution of the positive-real Riccati
//! equation (discrete ARE with cross term `S = -c^T`, indefinite `R = -2d`)
//!
//! ```text
//! A^T P A - P + eps I + (A^T P b - c^T)(2d - b^T P b)^-1 (b^T P A - c) = 0.
//! ```
//!
//! Structure-preserving doubling needs sign-definite data (`G >= 0`, `H >= 0`),
//! which this Riccati equation does not have, so for SISO models we take the
//! route the equation's Hamiltonian structure gives directly: its stabilising
//! solution is the one whose spectral factor `W(z) = w0 + l (zI - A)^-1 b` is
//! minimum phase, where `|W|^2 = 2 Re H - eps |(zI - A)^-1 b|^2` on the unit
//! circle. So: factor the self-reciprocal polynomial of `2 Re H |D|^2 - eps n`
//! (its roots inside the unit circle), read `l` and `w0` off the factor, solve
//! the Stein equation `A^T P A - P = -(eps I + l^T l)`, refine by Newton's
//! method on the Riccati equation (Hewer's iteration), and accept `P` only if
//! a Cholesky factorisation of `-M` succeeds.

use super::lyapunov::solve_stein;
use crate::error::{Error, Result};
use crate::lti::{Poly, StateSpace, TransferFunction, chebyshev, roots};
use nalgebra::{Cholesky, DMatrix, DVector, RowDVector};
use num_complex::Complex64;

/// Lemma 2 of the paper (corrected as erratum 10), for `P_paper = P / 2`:
/// `A^T P A - P = -q q^T - epsilon L`, `A^T P b = c^T/2 + nu q`, `b^T P b = d - nu^2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Lemma2 {
    /// `P_paper = P / 2` (the paper's scaling, eq. 16 uses `2 E^T P E`).
    pub p_paper: DMatrix<f64>,
    /// `q` (n).
    pub q: DVector<f64>,
    /// `nu`.
    pub nu: f64,
    /// `epsilon > 0`.
    pub epsilon: f64,
    /// `L = L^T > 0` (the identity here).
    pub l: DMatrix<f64>,
    /// Largest absolute residual of the three equations.
    pub residual: f64,
}

/// A verified KYP certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// `P = P^T > 0` (standard scaling).
    pub p: DMatrix<f64>,
    /// The KYP matrix `M` of `P` (negative definite, checked by Cholesky of `-M`).
    pub m: DMatrix<f64>,
    /// Relative residual of the positive-real Riccati equation, `||Ric(P)||_F / ||P||_F`.
    pub residual: f64,
    /// The regularisation `eps` in the Riccati equation.
    pub epsilon: f64,
    /// Smallest eigenvalue of `-M` (how strictly the inequality holds).
    pub min_eig_neg_m: f64,
    /// Spectral radius of the Riccati closed loop `A + b L` (< 1: stabilising solution).
    pub closed_loop_radius: f64,
    /// The paper's Lemma 2 quantities.
    pub lemma2: Lemma2,
}

/// The KYP matrix `M` of docs/theory.md for `(A, b, c, d)` and `P`.
pub fn kyp_matrix(ss: &StateSpace, p: &DMatrix<f64>) -> DMatrix<f64> {
    let n = ss.order();
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let mut m = DMatrix::zeros(n + 1, n + 1);
    let tl = a.transpose() * p * a - p;
    let tr = a.transpose() * p * b - c.transpose();
    let br = (b.transpose() * p * b)[(0, 0)] - 2.0 * d;
    m.view_mut((0, 0), (n, n)).copy_from(&tl);
    m.view_mut((0, n), (n, 1)).copy_from(&tr);
    m.view_mut((n, 0), (1, n)).copy_from(&tr.transpose());
    m[(n, n)] = br;
    m
}

/// Residual matrix of the positive-real Riccati equation at `P` and `2d - b^T P b`.
fn riccati_residual(ss: &StateSpace, p: &DMatrix<f64>, eps: f64) -> Option<(DMatrix<f64>, f64)> {
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let r = 2.0 * d - (b.transpose() * p * b)[(0, 0)];
    if !(r > 0.0) {
        return None;
    }
    let g = a.transpose() * p * b - c.transpose();
    let n = ss.order();
    let res = a.transpose() * p * a - p + DMatrix::identity(n, n) * eps + &g * g.transpose() / r;
    Some((res, r))
}

fn rel_residual(ss: &StateSpace, p: &DMatrix<f64>, eps: f64) -> f64 {
    match riccati_residual(ss, p, eps) {
        Some((res, _)) => res.norm() / p.norm().max(1e-300),
        None => f64::INFINITY,
    }
}

/// The KYP certificate of a (stable, SPR) SISO transfer function, for its
/// controllable canonical realisation ([`StateSpace::from_tf`]). `None` when
/// no certificate passes the Cholesky check (not SPR, or too ill-conditioned).
pub fn certificate_for_tf(h: &TransferFunction) -> Result<Option<(StateSpace, Certificate)>> {
    let h = h.normalized();
    let ss = StateSpace::from_tf(&h);
    Ok(certificate(&ss, &h)?.map(|c| (ss, c)))
}

/// Certificate for `ss`, the controllable canonical realisation of the monic `h`.
pub(crate) fn certificate(ss: &StateSpace, h: &TransferFunction) -> Result<Option<Certificate>> {
    let n = ss.order();
    if n == 0 {
        // A constant H = d: SPR iff d > 0, with the empty P and M = [-2d].
        if !(ss.d > 0.0) {
            return Ok(None);
        }
        let empty = DMatrix::<f64>::zeros(0, 0);
        return Ok(Some(Certificate {
            p: empty.clone(),
            m: DMatrix::from_element(1, 1, -2.0 * ss.d),
            residual: 0.0,
            epsilon: 0.0,
            min_eig_neg_m: 2.0 * ss.d,
            closed_loop_radius: 0.0,
            lemma2: Lemma2 {
                p_paper: empty.clone(),
                q: DVector::zeros(0),
                nu: -ss.d.sqrt(),
                epsilon: 0.0,
                l: empty,
                residual: 0.0,
            },
        }));
    }
    // 2 Re H |D|^2 = 2 R(x), as a Chebyshev series.
    let r: Vec<f64> = chebyshev::cross_cosine_series(&h.num().ascending(), &h.den().ascending());
    let psi: Vec<f64> = r.iter().map(|v| 2.0 * v).collect();
    let min_psi = cheb_min(&psi)?;
    if !(min_psi > 0.0) {
        return Ok(None);
    }
    let mut eps = min_psi / (2.0 * n as f64);
    for _attempt in 0..4 {
        if let Some(cert) = try_certificate(ss, h.den(), &r, eps)? {
            return Ok(Some(cert));
        }
        eps *= 0.1;
    }
    Ok(None)
}

fn try_certificate(
    ss: &StateSpace,
    den: &Poly,
    r: &[f64],
    eps: f64,
) -> Result<Option<Certificate>> {
    let n = ss.order();
    // Laurent coefficients of S = 2R - eps n: sigma_0 = 2 r_0 - eps n, sigma_k = r_k.
    let mut sigma = vec![0.0; n + 1];
    for (k, s) in sigma.iter_mut().enumerate() {
        *s = r.get(k).copied().unwrap_or(0.0);
    }
    sigma[0] = 2.0 * sigma[0] - eps * n as f64;
    // z^n S(z), descending: sigma_n .. sigma_1 sigma_0 sigma_1 .. sigma_n.
    let mut pal = Vec::with_capacity(2 * n + 1);
    pal.extend(sigma.iter().rev());
    pal.extend(sigma.iter().skip(1));
    let all = roots::poly_roots(&pal)?;
    let mut inside: Vec<Complex64> = all.into_iter().filter(|z| z.norm() < 1.0).collect();
    if inside.len() != n {
        // Roots on or too near the unit circle to split: not a strict factorisation.
        return Ok(None);
    }
    // Make the set exactly conjugate-closed for a real factor.
    for z in inside.iter_mut() {
        if z.im.abs() < 1e-13 {
            z.im = 0.0;
        }
    }
    let monic = Poly::from_roots(&inside, 1.0);
    let s1: f64 = sigma[0] + 2.0 * sigma[1..].iter().sum::<f64>();
    let f1 = monic.eval(1.0);
    if !(s1 > 0.0) || f1 == 0.0 {
        return Ok(None);
    }
    let cgain = (s1 / (f1 * f1)).sqrt();
    let f = monic.scale(cgain);
    let w0 = cgain;
    // l_i = coefficient of z^i in F - w0 D  (D monic, from A's last row).
    let diff = f.lin_comb(1.0, den, -w0);
    let l = RowDVector::from_fn(n, |_, j| diff.coeff_of_power(j));
    let w = DMatrix::identity(n, n) * eps + l.transpose() * &l;
    let mut p = match solve_stein(&ss.a, &w) {
        Ok(p) => p,
        Err(_) => return Ok(None),
    };
    // Newton (Hewer) refinement on the Riccati equation.
    let mut res = rel_residual(ss, &p, eps);
    for _ in 0..3 {
        let Some(next) = newton_step(ss, &p, eps) else {
            break;
        };
        let res_next = rel_residual(ss, &next, eps);
        if res_next < res {
            p = next;
            res = res_next;
        } else {
            break;
        }
        if res < 1e-15 {
            break;
        }
    }
    verify(ss, p, eps, res)
}

/// One Newton step: with `L = (2d - b^T P b)^-1 (b^T P A - c)`, solve
/// `(A + bL)^T P+ (A + bL) - P+ = -(eps I - c^T L - L^T c - 2d L^T L)`.
fn newton_step(ss: &StateSpace, p: &DMatrix<f64>, eps: f64) -> Option<DMatrix<f64>> {
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let n = ss.order();
    let r = 2.0 * d - (b.transpose() * p * b)[(0, 0)];
    if !(r > 0.0) {
        return None;
    }
    let lrow = (b.transpose() * p * a - c) / r;
    let acl = a + b * &lrow;
    let w = DMatrix::identity(n, n) * eps
        - c.transpose() * &lrow
        - lrow.transpose() * c
        - lrow.transpose() * &lrow * (2.0 * d);
    solve_stein(&acl, &w).ok()
}

fn verify(
    ss: &StateSpace,
    p: DMatrix<f64>,
    eps: f64,
    residual: f64,
) -> Result<Option<Certificate>> {
    let n = ss.order();
    if p.iter().any(|v| !v.is_finite()) {
        return Ok(None);
    }
    let m = kyp_matrix(ss, &p);
    let neg = -&m;
    if Cholesky::new(neg.clone()).is_none() {
        return Ok(None);
    }
    if Cholesky::new(p.clone()).is_none() {
        return Ok(None);
    }
    let min_eig = neg
        .clone()
        .symmetric_eigenvalues()
        .iter()
        .fold(f64::INFINITY, |a, &b| a.min(b));
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let r = 2.0 * d - (b.transpose() * &p * b)[(0, 0)];
    let lrow = (b.transpose() * &p * a - c) / r;
    let acl = a + b * &lrow;
    let closed_loop_radius = roots::eigenvalues(acl)
        .map(|e| e.iter().map(|z| z.norm()).fold(0.0, f64::max))
        .unwrap_or(f64::NAN);
    // Lemma 2 (paper scaling): w0 = sqrt(r), l^T = -(A^T P b - c^T)/w0.
    let w0 = r.sqrt();
    let g = a.transpose() * &p * b - c.transpose();
    let lvec = -&g / w0;
    let s2 = std::f64::consts::SQRT_2;
    let p_paper = &p * 0.5;
    let q = &lvec / s2;
    let nu = -w0 / s2;
    let eps_paper = eps / 2.0;
    let lmat = DMatrix::identity(n, n);
    let e1 = a.transpose() * &p_paper * a - &p_paper + &q * q.transpose() + &lmat * eps_paper;
    let e2 = a.transpose() * &p_paper * b - c.transpose() * 0.5 - &q * nu;
    let e3 = (b.transpose() * &p_paper * b)[(0, 0)] - d + nu * nu;
    let lemma_res = e1.amax().max(e2.amax()).max(e3.abs());
    Ok(Some(Certificate {
        p,
        m,
        residual,
        epsilon: eps,
        min_eig_neg_m: min_eig,
        closed_loop_radius,
        lemma2: Lemma2 {
            p_paper,
            q,
            nu,
            epsilon: eps_paper,
            l: lmat,
            residual: lemma_res,
        },
    }))
}

/// Minimum over `[-1, 1]` of a Chebyshev series (critical points and ends).
fn cheb_min(a: &[f64]) -> Result<f64> {
    let mut best = chebyshev::eval(a, 1.0).min(chebyshev::eval(a, -1.0));
    for x in roots::chebyshev_roots(&chebyshev::derivative(a))? {
        if x.im.abs() <= 1e-6 && x.re.abs() <= 1.0 {
            best = best.min(chebyshev::eval(a, x.re));
        }
    }
    if !best.is_finite() {
        return Err(Error::IllConditioned("spectral density minimum".into()));
    }
    Ok(best)
}
