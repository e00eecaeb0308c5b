//! Integration tests of dtfel-ffi (one binary): the C example built with the system
//! `cc` and compared with the Rust core bit for bit, every status code of the C API,
//! and the committed header against a fresh cbindgen run.

mod api;
mod c_example;
mod header;
