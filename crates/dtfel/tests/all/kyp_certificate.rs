//! KYP certificates (Lemma 2, standard scaling): how often they are found for
//! SPR systems, and that every one reported holds up when checked here.

use crate::common;

use common::{PoleKind, Rng, h_at, random_tf, sample_re};
use dtfel::gains::{ErrorModel, Feedthrough};
use dtfel::lti::{StateSpace, TransferFunction};
use dtfel::passivity::{
    Certificate, SprSettings, analyse, certificate_for_tf, kyp_matrix, solve_stein,
};
use nalgebra::{Cholesky, DMatrix};
use num_complex::Complex64;

/// `M` of docs/theory.md, written out here (not the library's `kyp_matrix`).
fn m_by_hand(ss: &StateSpace, p: &DMatrix<f64>) -> DMatrix<f64> {
    let n = ss.order();
    let at = ss.a.transpose();
    let tl = &at * p * &ss.a - p;
    let tr = &at * p * &ss.b - ss.c.transpose();
    let br = (ss.b.transpose() * p * &ss.b)[(0, 0)] - 2.0 * ss.d;
    DMatrix::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
        (true, true) => tl[(i, j)],
        (true, false) => tr[i],
        (false, true) => tr[j],
        (false, false) => br,
    })
}

/// Every check a reported certificate must pass, recomputed in the test.
fn check_certificate(h: &TransferFunction, ss: &StateSpace, cert: &Certificate) {
    let n = ss.order();
    // The realisation is one of H.
    for &(r, a) in &[(1.3, 0.4), (2.0, 2.5), (0.999, 1.0)] {
        let z = Complex64::from_polar(r, a);
        let (x, y) = (ss.eval(z).unwrap(), h_at(h, z));
        assert!(
            (x - y).norm() <= 1e-8 * (1.0 + y.norm()),
            "realisation {x} vs H {y}"
        );
    }
    let p = &cert.p;
    assert_eq!((p.nrows(), p.ncols()), (n, n));
    let pmax = p.amax();
    assert!(pmax.is_finite() && pmax > 0.0);
    // Symmetric.
    assert!(
        (p - p.transpose()).amax() <= 1e-12 * pmax,
        "P not symmetric"
    );
    // P > 0 and -M > 0 by Cholesky, recomputed here.
    assert!(Cholesky::new(p.clone()).is_some(), "Cholesky of P failed");
    let m_lib = kyp_matrix(ss, p);
    let m = m_by_hand(ss, p);
    assert!(
        (&m_lib - &m).amax() <= 1e-12 * m.amax().max(1.0),
        "kyp_matrix differs from docs/theory.md's M"
    );
    assert!(
        (&cert.m - &m).amax() <= 1e-12 * m.amax().max(1.0),
        "reported M is not M(P)"
    );
    assert!(Cholesky::new(-&m).is_some(), "Cholesky of -M failed");
    let min_eig = (-&m).symmetric_eigenvalues().min();
    assert!(min_eig > 0.0);
    assert!((min_eig - cert.min_eig_neg_m).abs() <= 1e-8 * (-&m).amax());
    // Riccati residual and the stabilising closed loop.
    assert!(cert.residual < 1e-8, "residual {}", cert.residual);
    assert!(cert.epsilon > 0.0);
    assert!(
        cert.closed_loop_radius < 1.0,
        "closed loop radius {}",
        cert.closed_loop_radius
    );
    // Lemma 2 (paper scaling, erratum 10): A^T P A - P = -q q^T - eps L,
    // A^T P b = c^T/2 + nu q, b^T P b = d - nu^2, with P = P_std / 2.
    let l2 = &cert.lemma2;
    assert!((&l2.p_paper - p * 0.5).amax() <= 1e-15 * pmax);
    assert!(l2.epsilon > 0.0);
    assert!(
        Cholesky::new(l2.l.clone()).is_some(),
        "L not positive definite"
    );
    let pp = &l2.p_paper;
    let at = ss.a.transpose();
    let e1 = &at * pp * &ss.a - pp + &l2.q * l2.q.transpose() + &l2.l * l2.epsilon;
    let e2 = &at * pp * &ss.b - ss.c.transpose() * 0.5 - &l2.q * l2.nu;
    let e3 = (ss.b.transpose() * pp * &ss.b)[(0, 0)] - ss.d + l2.nu * l2.nu;
    let scale = pmax.max(1.0);
    let res = e1.amax().max(e2.amax()).max(e3.abs());
    assert!(
        res <= 1e-8 * scale,
        "Lemma 2 residual {res} (P scale {scale})"
    );
    assert!(
        l2.residual <= 1e-8 * scale,
        "reported Lemma 2 residual {}",
        l2.residual
    );
}

/// Stable `G` of order 1..8, scaled to `max |G| = 1` on the circle, shifted to
/// `min Re H = margin` with `margin` log-uniform in [1e-3, 1]: SPR systems
/// with a known margin. The certificate must be found in at least 99% of
/// them, and every certificate must pass `check_certificate`.
#[test]
fn certificate_found_for_spr_systems_with_margin() {
    let mut rng = Rng::new(0xC0FFEE);
    // More with DTFEL_KYP_CASES=N (e.g. in release).
    let total: usize = std::env::var("DTFEL_KYP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(300);
    let (mut found, mut by_order) = (0, [(0usize, 0usize); 9]);
    let settings = SprSettings::default();
    for _ in 0..total {
        let n = rng.int(1, 8);
        let g = random_tf(&mut rng, n, PoleKind::Stable, 0.01);
        let s = sample_re(&g, 2_000).scale;
        let g = TransferFunction::from_polys(g.num().scale(1.0 / s), g.den().clone()).unwrap();
        let min_g = analyse(
            &g,
            &SprSettings {
                certificate: false,
                ..settings
            },
        )
        .unwrap()
        .min_re
        .unwrap();
        let margin = rng.log_uniform(1e-3, 1.0);
        let h = g.shifted(margin - min_g);
        let v = analyse(&h, &settings).unwrap();
        assert!(v.strictly_positive_real, "margin {margin}: {v:?}");
        let tol = 1e-9 + common::eval_error(&h, v.theta_at_min.unwrap());
        assert!(
            (v.min_re.unwrap() - margin).abs() <= tol,
            "min_re {:?} vs margin {margin} (tol {tol}) for {:?}",
            v.min_re,
            h
        );
        by_order[n].1 += 1;
        if let Some(cert) = &v.certificate {
            found += 1;
            by_order[n].0 += 1;
            check_certificate(&h, &v.realization, cert);
        }
    }
    let rate = found as f64 / total as f64;
    eprintln!(
        "KYP certificate rate (SPR, margin in [1e-3, 1]): {found}/{total} = {:.1}%; by order: {}",
        100.0 * rate,
        (1..=8)
            .map(|n| format!("{n}: {}/{}", by_order[n].0, by_order[n].1))
            .collect::<Vec<_>>()
            .join(", ")
    );
    assert!(rate >= 0.99, "certificate rate {rate}");
}

/// Error models of random Schur gains (m = 1..6) with `d = d* + margin`
/// (the `spr` choice): certified, and the certificate holds.
#[test]
fn certificate_for_spr_feedthrough_of_schur_gains() {
    let mut rng = Rng::new(77);
    let (mut found, total) = (0, 60);
    for _ in 0..total {
        let m = rng.int(1, 6);
        let (gains, _) = common::random_schur_gains(&mut rng, m, 0.95);
        let model = ErrorModel::new(&gains).unwrap();
        let a = model
            .analyse(Feedthrough::Spr { margin: 0.1 }, &SprSettings::default())
            .unwrap();
        assert!(a.verdict.strictly_positive_real);
        if let Some(cert) = &a.verdict.certificate {
            found += 1;
            check_certificate(&model.transfer_function(a.d), &a.verdict.realization, cert);
        }
    }
    eprintln!("KYP certificate rate (Schur gains, d = d* + 0.1): {found}/{total}");
    assert!(found as f64 >= 0.99 * total as f64);
}

#[test]
fn certificate_for_tf_matches_the_verdict() {
    // H = (z + 0.5) / (z - 0.3) + 0.2 ... written as one fraction.
    let h = TransferFunction::new(&[1.2, 0.44], &[1.0, -0.3]).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert!(v.strictly_positive_real);
    let (ss, cert) = certificate_for_tf(&h).unwrap().expect("SPR: certificate");
    check_certificate(&h, &ss, &cert);
    check_certificate(&h, &v.realization, v.certificate.as_ref().unwrap());
}

#[test]
fn no_certificate_without_spr() {
    // Not PR: 1/(z - 0.5) has Re H < 0 near theta = pi.
    let h = TransferFunction::new(&[1.0], &[1.0, -0.5]).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert!(!v.strictly_positive_real && v.certificate.is_none());
    assert!(certificate_for_tf(&h).unwrap().is_none());
    // PR but not SPR (the paper's d, H(-1) = 0): no strict certificate.
    let model = ErrorModel::new(&[0.5]).unwrap();
    let h = model.transfer_function(model.paper_feedthrough().unwrap());
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert!(v.positive_real && v.certificate.is_none());
    assert!(certificate_for_tf(&h).unwrap().is_none());
    // Settings can turn the certificate off.
    let h = TransferFunction::new(&[1.2, 0.44], &[1.0, -0.3]).unwrap();
    let v = analyse(
        &h,
        &SprSettings {
            certificate: false,
            ..SprSettings::default()
        },
    )
    .unwrap();
    assert!(v.strictly_positive_real && v.certificate.is_none());
}

#[test]
fn stein_solution_satisfies_the_equation() {
    let mut rng = Rng::new(5);
    for _ in 0..30 {
        let n = rng.int(1, 8);
        let h = random_tf(&mut rng, n, PoleKind::Stable, 0.02);
        let a = h.to_state_space().a;
        let w0 = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        let w = &w0 * w0.transpose() + DMatrix::identity(n, n);
        let p = solve_stein(&a, &w).unwrap();
        let res = a.transpose() * &p * &a - &p + &w;
        assert!(
            res.amax() <= 1e-9 * p.amax().max(1.0),
            "Stein residual {}",
            res.amax()
        );
        // A Schur, W > 0: P > 0.
        assert!(Cholesky::new(p).is_some());
    }
}
