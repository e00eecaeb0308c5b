//! src/limits.rs

use dtfel_cli::test_support::limits::*;

#[test]
fn docs_list_every_limit() {
    let doc = include_str!("../../../../../docs/limits.md");
    for l in TABLE {
        assert!(doc.contains(l.what), "docs/limits.md lacks '{}'", l.what);
        assert!(doc.contains(l.limit), "docs/limits.md lacks '{}'", l.limit);
        assert!(
            doc.contains(l.reason),
            "docs/limits.md lacks '{}'",
            l.reason
        );
    }
}

#[test]
fn thread_and_grid_limits() {
    assert!(threads(Some(0), false).is_err());
    let c = cores();
    assert_eq!(threads(Some(4 * c), false).unwrap(), 4 * c);
    assert!(threads(Some(4 * c + 1), false).is_err());
    assert_eq!(threads(Some(4 * c + 1), true).unwrap(), 4 * c + 1);
    assert_eq!(threads(None, false).unwrap(), c);
    assert!(threads(None, true).is_err());
    assert!(grid_points(10_000, 1_000, MAX_GRID_POINTS, false).is_ok());
    assert!(grid_points(10_000, 1_001, MAX_GRID_POINTS, false).is_err());
    assert!(grid_points(10_000, 1_001, MAX_GRID_POINTS, true).is_ok());
}
