//! Internal items that the unit tests in `tests/all/internals` check directly
//! (the float paths against the exact ones, the helpers of the decisions):
//! one submodule per source file, naming the items its tests use. Not part
//! of the API: no stability promise, hidden from the documentation.
//!
//! The tests are integration tests so that the release test build compiles the
//! library once (a unit-test harness would compile all of it a second time).

/// `lti::chebyshev`.
pub mod chebyshev {
    pub use crate::lti::chebyshev::{cross_cosine_series, derivative, eval, mul, sub};
}

/// `passivity::exact`.
pub mod exact {
    pub use crate::passivity::exact::{
        Accuracy, Budget, Dyadic, ExactTf, Infimum, IntPoly, Positivity, SignOnInterval, Within,
        dyadic_ints, has_reciprocal_roots, infimum, infimum_within, positive_on_unit_interval,
        schur, sign_on_unit_interval,
    };
}

/// `passivity::frequency`.
pub mod frequency {
    pub use crate::passivity::frequency::{
        Enclosed, certify, critical_series, extrema_certified, extrema_seeded, pole_seeds, re_h,
        re_h_derivatives, real_part_extrema,
    };
}

/// `gains::grid`.
pub mod grid {
    pub use crate::gains::grid::{Fast, fast_cell, first_flags, general_cell};
}

/// `passivity::lyapunov`.
pub mod lyapunov {
    pub use crate::passivity::lyapunov::kronecker;
}

/// `gains::margin`.
pub mod margin {
    pub use crate::gains::margin::{SchurTest, div_linear, least_norm_distance_sq};
}

/// `plant::ode`'s private step helpers.
pub mod ode {
    /// The scale's running maximum (`plant::ode`'s `larger`).
    pub fn larger(a: f64, v: f64) -> f64 {
        crate::plant::ode::larger(a, v)
    }

    /// The fixed-size LU solve of the step (`plant::ode`'s `lu_in_place`).
    pub fn lu_in_place(m: &mut [f64], b: &mut [f64], n: usize) -> bool {
        crate::plant::ode::lu_in_place(m, b, n)
    }
}

/// The parts of `passivity`'s stability decision.
pub mod passivity {
    use crate::lti::{Complex64, Poly};
    use crate::passivity::SprSettings;

    /// The stability verdict of `passivity`'s `stability`.
    pub struct Stability {
        /// The denominator is Schur, no pole on (or within the tolerance of) the circle.
        pub stable: bool,
    }

    /// `passivity`'s `stability`: the denominator's stability from its computed roots.
    pub fn stability(den: &Poly, poles: &[Complex64], settings: &SprSettings) -> Stability {
        Stability {
            stable: crate::passivity::stability(den, poles, settings).stable,
        }
    }

    /// `passivity`'s `schur_by_discs`: the root-inclusion discs' verdict, if they settle it.
    pub fn schur_by_discs(den: &Poly, poles: &[Complex64]) -> Option<bool> {
        crate::passivity::schur_by_discs(den, poles)
    }
}

/// `lti::roots`.
pub mod roots {
    pub use crate::lti::roots::{aberth_cheb, aberth_poly, chebyshev_roots, poly_roots, quadratic};
}
