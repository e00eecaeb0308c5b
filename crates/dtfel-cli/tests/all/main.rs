//! Integration tests of the dtfel binary.
//!
//! One test binary per crate (each separate binary costs a link); one module per
//! problem class. Add new integration tests here as modules.

mod bad_input_catalogue;
mod cli_channels;
mod cli_crash_safety;
mod cli_design;
mod cli_gains;
mod cli_help;
mod cli_reproduce;
mod cli_simulate;
mod cli_spr;
mod cli_study;
mod cli_sweep;
mod fuzz_regressions;
mod internals;
mod robust_scenarios;
mod sweep_fixtures;
mod trace_fixtures;
