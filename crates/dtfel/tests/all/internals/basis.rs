//! src/plant/basis.rs

use dtfel::plant::basis::*;

#[test]
fn rbf_grid_last_input_fastest_and_poly_order() {
    let e = expand(
        "b",
        &[BasisEntry::Rbf {
            rbf: RbfFamily {
                inputs: vec!["x1".into(), "u1".into()],
                lo: vec![-1.0, 0.0],
                hi: vec![1.0, 0.0],
                n: vec![3, 1],
                width: 0.5,
            },
        }],
    )
    .unwrap();
    assert_eq!(e.len(), 3);
    assert!(e[0].contains("(-1.0)") && e[2].contains("(1.0)"), "{e:?}");
    let p = expand(
        "b",
        &[BasisEntry::Poly {
            poly: PolyFamily {
                inputs: vec!["a".into(), "b".into()],
                degree: 2,
            },
        }],
    )
    .unwrap();
    assert_eq!(p, ["1", "(a)", "(b)", "(a)^2", "(a)*(b)", "(b)^2"]);
}
