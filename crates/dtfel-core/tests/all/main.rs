//! Integration tests of dtfel-core (the allocation-counting test is its own binary: it installs a global allocator).
//!
//! One test binary per crate (each separate binary costs a link); one module per
//! problem class. Add new integration tests here as modules.

mod augmented_error;
mod closed_loop;
mod hand_derived;
mod regressor;
mod safeguards;
mod validation;
