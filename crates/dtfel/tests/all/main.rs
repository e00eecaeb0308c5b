//! Integration tests of the dtfel library.
//!
//! One test binary per crate (each separate binary costs a link); one module per
//! problem class. Add new integration tests here as modules.

mod augmented_fel;
mod basis_families;
mod channels;
mod common;
mod design_margins;
mod exact_check;
mod exact_property;
mod expr_crosscheck;
mod field_path;
mod fuzz_regressions;
mod gain_regions;
mod general_plants;
mod internals;
mod kyp_certificate;
mod lti;
mod min_re;
mod numerical_edge_cases;
mod oracle;
mod outcomes;
mod reproduce_targets;
mod sim_core_agreement;
mod sim_direct;
mod sim_first_steps;
mod sim_lyapunov;
mod sim_paper;
mod spec_facts;
mod spr_exact;
mod study;
mod study_channels;
mod study_engine;
mod text;
mod trust;
