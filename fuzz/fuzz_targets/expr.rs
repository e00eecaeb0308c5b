#![no_main]
//! cargo-fuzz entry point of the `expr` target (the check is in the library).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = dtfel_fuzz::expr(data);
});
