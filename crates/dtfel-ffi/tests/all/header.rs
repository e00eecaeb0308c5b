//! include/dtfel.h is what cbindgen generates from the crate today.
//!
//! cbindgen is not a dependency (as a library it would add syn's full parser to
//! every cold test build): the check runs where the `cbindgen` program is installed
//! (`cargo install cbindgen --version 0.29.4 --locked`) and says so where it is not;
//! with `DTFEL_REQUIRE_CBINDGEN=1` (`.ci/run` runs it so after the README's test
//! command, having installed that version) a missing cbindgen fails the test instead.

use std::path::Path;
use std::process::Command;

#[test]
fn committed_header_is_current() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cbindgen = std::env::var("CBINDGEN").unwrap_or_else(|_| "cbindgen".into());
    let out = std::env::temp_dir().join(format!("dtfel-header-{}.h", std::process::id()));
    let run = Command::new(&cbindgen)
        .current_dir(&root)
        .args([
            "--config",
            "crates/dtfel-ffi/cbindgen.toml",
            "--crate",
            "dtfel-ffi",
            "--quiet",
            "--output",
        ])
        .arg(&out)
        .status();
    let Ok(status) = run else {
        assert!(
            std::env::var_os("DTFEL_REQUIRE_CBINDGEN").is_none_or(|v| v != "1"),
            "DTFEL_REQUIRE_CBINDGEN=1 but `{cbindgen}` cannot be run"
        );
        eprintln!("committed_header_is_current: `{cbindgen}` not installed, header not checked");
        return;
    };
    assert!(status.success(), "cbindgen failed");
    let fresh = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    let committed = std::fs::read_to_string(root.join("include/dtfel.h")).unwrap();
    assert!(
        fresh == committed,
        "include/dtfel.h differs from a fresh cbindgen run: regenerate it (see crates/dtfel-ffi/cbindgen.toml)"
    );
}
