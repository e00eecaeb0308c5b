//! src/paper/errata.rs

use dtfel::gains::Feedthrough;
use dtfel::paper::errata::*;

#[test]
fn every_erratum_is_confirmed_with_the_papers_data() {
    let map = region_map(121, Feedthrough::Paper).unwrap();
    let all = all(&ErrataInputs::default(), &map).unwrap();
    assert_eq!(all.len(), 12);
    for e in &all {
        assert!(
            e.confirmed,
            "erratum {} not confirmed: {:#?}",
            e.number, e.findings
        );
    }
}

#[test]
fn verdicts_follow_the_inputs() {
    let map = region_map(61, Feedthrough::Paper).unwrap();
    // The counterexample with Kd > 0 is PR: erratum 2's verdict flips.
    assert!(erratum2((-0.4, -0.3), &map).unwrap().confirmed);
    assert!(!erratum2((-0.4, 0.3), &map).unwrap().confirmed);
    // A stable pair is not a counterexample for erratum 1.
    assert!(erratum1((3.0, 2.0), 61).unwrap().confirmed);
    assert!(!erratum1((0.5, 0.2), 61).unwrap().confirmed);
    // With d = 0 at gains [0, 0] nothing is causal-critical.
    assert!(erratum8(&[0.8, 1.0]).unwrap().confirmed);
}
