//! Unit tests of internal items (moved out of the library so that the test build
//! compiles the library once); they reach those items through
//! `dtfel::test_support`, one submodule per source file.

mod basis;
mod chebyshev;
mod csv_ref;
mod errata;
mod exact;
mod expr;
mod frequency;
mod grid;
mod jury;
mod lyapunov;
mod margin;
mod ode;
mod passivity;
mod poly;
mod roots;
mod signal;
mod tape;
