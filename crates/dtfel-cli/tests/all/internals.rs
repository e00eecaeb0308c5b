//! Unit tests of the tool's internal items (integration tests so that the
//! code compiles once); they reach those items through `dtfel_cli::test_support`,
//! one submodule per source file.

mod exit;
mod figures;
mod limits;
mod output;
mod parse;
mod robust;
mod simulate;
