//! src/cmd/reproduce/robust.rs

use dtfel_cli::test_support::robust::*;
use dtfel_cli::test_support::scenario_file::parse_spec;

#[test]
fn every_embedded_file_sets_its_safeguard_and_removing_it_changes_the_spec() {
    for c in &CASES {
        let spec = parse_spec(c.id, c.text).unwrap();
        assert!(c.safeguard.setting(&spec).is_some(), "{}", c.id);
        let bare = c.safeguard.remove(&spec);
        assert!(c.safeguard.setting(&bare).is_none());
        assert_ne!(bare, spec);
    }
}

#[test]
fn the_sink_counts_updates_and_the_largest_estimate() {
    let mut s = ThetaSink::default();
    for (k, th) in [
        [0.0, 0.0],
        [0.0, 0.0],
        [0.5, -2.0],
        [0.5, -2.0],
        [0.1, 0.0],
        [0.1, 0.0],
    ]
    .iter()
    .enumerate()
    {
        s.see(k as u64, th);
    }
    assert_eq!(s.updates, 2);
    assert_eq!(s.last_update, Some(4));
    assert_eq!(s.max_abs, 2.0);
}

#[test]
fn short_numbers() {
    assert_eq!(short(642152.48), "6.42e5");
    assert_eq!(short(1.5), "1.5");
    assert_eq!(short(0.0), "0");
    assert_eq!(short(0.1), "0.1");
}
