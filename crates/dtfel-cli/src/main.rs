//! The `dtfel` command-line tool.
#![allow(dead_code)]

mod figures;
mod output;

fn main() {}
