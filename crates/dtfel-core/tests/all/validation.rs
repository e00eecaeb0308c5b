//! Bad input returns a `CoreError` naming the field; nothing panics.

use dtfel_core::nalgebra::{Matrix2, Matrix3, SVector};
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, CoreError, Fel, Fixed, InverseModel,
    NormalizedGradient, Safeguards,
};

#[test]
fn adaptation_gain() {
    assert_eq!(
        AdaptationGain::<2>::scalar(f64::NAN),
        Err(CoreError::NonFinite { field: "gamma" })
    );
    assert_eq!(
        AdaptationGain::<2>::scalar(f64::INFINITY),
        Err(CoreError::NonFinite { field: "gamma" })
    );
    assert!(matches!(
        AdaptationGain::<2>::scalar(0.0),
        Err(CoreError::NotPositiveDefinite { field: "gamma", .. })
    ));
    assert!(matches!(
        AdaptationGain::<2>::scalar(-1.0),
        Err(CoreError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(
        AdaptationGain::<3>::diagonal([1.0, -0.5, 2.0]),
        Err(CoreError::NotPositiveDefinite { min_eigenvalue, .. }) if min_eigenvalue == -0.5
    ));
    assert!(AdaptationGain::<3>::diagonal([1.0, f64::NAN, 2.0]).is_err());
    // indefinite full matrix: eigenvalues 3 and -1
    match AdaptationGain::full(Matrix2::new(1.0, 2.0, 2.0, 1.0)) {
        Err(CoreError::NotPositiveDefinite {
            field,
            min_eigenvalue,
        }) => {
            assert_eq!(field, "gamma");
            assert!((min_eigenvalue + 1.0).abs() < 1e-9, "{min_eigenvalue}");
        }
        other => panic!("{other:?}"),
    }
    // singular (positive semidefinite only)
    assert!(matches!(
        AdaptationGain::full(Matrix2::new(1.0, 1.0, 1.0, 1.0)),
        Err(CoreError::NotPositiveDefinite { .. })
    ));
    assert_eq!(
        AdaptationGain::full(Matrix2::new(1.0, 0.5, 0.4, 1.0)),
        Err(CoreError::NotSymmetric { field: "gamma" })
    );
    assert_eq!(
        AdaptationGain::full(Matrix2::new(1.0, f64::NAN, f64::NAN, 1.0)),
        Err(CoreError::NonFinite { field: "gamma" })
    );
    let ok = AdaptationGain::full(Matrix3::new(2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 0.5));
    assert!(ok.is_ok());
    // Display names the field and the eigenvalue
    let msg = format!(
        "{}",
        AdaptationGain::full(Matrix2::new(1.0, 2.0, 2.0, 1.0)).unwrap_err()
    );
    assert!(
        msg.starts_with("gamma: not positive definite (smallest eigenvalue -"),
        "{msg}"
    );
}

#[test]
fn law_parameters() {
    for mu in [0.0, 2.0, -0.1, 2.5, f64::NAN, f64::INFINITY] {
        assert!(NormalizedGradient::new(mu).is_err(), "{mu}");
        assert!(AugmentedFel::<2, 3>::new(mu).is_err(), "{mu}");
    }
    assert!(matches!(
        NormalizedGradient::new(2.0),
        Err(CoreError::OutOfRange {
            field: "mu",
            range: "(0, 2)",
            ..
        })
    ));
    assert!(NormalizedGradient::new(1.999).is_ok());
    assert!(AugmentedFel::<2, 3>::new(0.001).is_ok());
    assert_eq!(
        Fel::new(f64::NAN),
        Err(CoreError::NonFinite { field: "alpha" })
    );
    assert_eq!(
        Composite::new(f64::NAN),
        Err(CoreError::NonFinite { field: "d" })
    );
    assert_eq!(
        Composite::with_aux(0.25, f64::NEG_INFINITY),
        Err(CoreError::NonFinite { field: "alpha" })
    );
    assert_eq!(
        Composite::with_aux(f64::INFINITY, -1.0),
        Err(CoreError::NonFinite { field: "d" })
    );
}

#[test]
fn controller() {
    let gamma = AdaptationGain::<1>::scalar(0.1).unwrap();
    assert_eq!(
        Controller::new([0.8, f64::NAN], gamma, Fixed).unwrap_err(),
        CoreError::NonFinite { field: "gains" }
    );
    // K = 0: nothing to learn from for laws driven by K E
    assert_eq!(
        Controller::new([0.0, 0.0], gamma, Fel::new(-1.0).unwrap()).unwrap_err(),
        CoreError::NoFeedback
    );
    assert_eq!(
        Controller::new([0.0, 0.0], gamma, InverseModel).unwrap_err(),
        CoreError::NoFeedback
    );
    assert_eq!(
        Controller::new([0.0, 0.0], gamma, AugmentedFel::<2, 1>::new(1.0).unwrap()).unwrap_err(),
        CoreError::NoFeedback
    );
    // composite and normalized-gradient also learn from v: accepted
    assert!(Controller::new([0.0, 0.0], gamma, Composite::new(0.25).unwrap()).is_ok());
    assert!(Controller::new([0.0, 0.0], gamma, NormalizedGradient::new(0.5).unwrap()).is_ok());

    let c = Controller::new([0.8, 1.0], gamma, Fixed).unwrap();
    assert_eq!(
        c.clone().with_theta0([f64::NAN]).unwrap_err(),
        CoreError::NonFinite { field: "theta0" }
    );
    assert_eq!(
        c.clone().with_initial_errors(&[1.0, 2.0]).unwrap_err(),
        CoreError::TooManyInitialErrors { given: 2, max: 1 }
    );
    assert!(c.clone().with_initial_errors(&[f64::NAN]).is_err());
    // theta0 outside the projection box
    let s = Safeguards::new().with_projection([0.5], [1.0]).unwrap();
    assert_eq!(
        c.clone().with_safeguards(s).unwrap_err(),
        CoreError::InitialOutsideProjection { index: 0 }
    );
    assert!(c.with_theta0([0.7]).unwrap().with_safeguards(s).is_ok());
}

#[test]
fn safeguards() {
    let s = Safeguards::<2>::new();
    for sigma in [-0.1, 1.0, 2.0, f64::NAN] {
        assert!(s.with_leakage(sigma).is_err(), "{sigma}");
    }
    assert!(s.with_leakage(0.0).is_ok());
    for delta in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(s.with_dead_zone(delta).is_err(), "{delta}");
    }
    assert_eq!(
        s.with_projection([0.0, 1.0], [1.0, 0.0]).unwrap_err(),
        CoreError::EmptyInterval {
            field: "projection",
            index: 1
        }
    );
    assert!(s.with_projection([f64::NAN, 0.0], [1.0, 1.0]).is_err());
    assert!(
        s.with_projection(
            SVector::from([f64::NEG_INFINITY, 0.0]),
            SVector::from([f64::INFINITY, 0.0])
        )
        .is_ok()
    );
    assert!(
        s.with_projection([f64::INFINITY, 0.0], [f64::INFINITY, 0.0])
            .is_err()
    );
    assert!(s.with_saturation(1.0, -1.0).is_err());
    assert!(s.with_saturation(f64::NAN, 1.0).is_err());
    assert!(s.with_saturation(f64::NEG_INFINITY, 1.0).is_ok());
}
