//! The `dtfel` command-line tool (the crate's library, `src/lib.rs`, is all of it).

fn main() {
    dtfel_cli::main();
}
