//! src/exit.rs

use dtfel_cli::test_support::exit::*;

#[derive(Debug)]
struct Wraps(std::io::Error);
impl std::fmt::Display for Wraps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot use output directory x: {}", self.0)
    }
}
impl std::error::Error for Wraps {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.0)
    }
}

#[test]
fn causes_are_not_repeated() {
    let io = std::io::Error::other("it exists and is not a directory");
    let e = anyhow::Error::new(Wraps(io));
    assert_eq!(
        one_line(&e),
        "cannot use output directory x: it exists and is not a directory"
    );
    let e = anyhow::anyhow!("inner").context("outer");
    assert_eq!(one_line(&e), "outer: inner");
    let e = usage("line one\nline two");
    assert_eq!(one_line(&e), "line one line two");
}
