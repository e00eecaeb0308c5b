//! Basis families (rbf, poly) are expanded at load into plain basis
//! functions: a family and its hand-written expansion give the same run, bit
//! for bit; centres and monomials come in the documented order; bad families
//! are refused naming the field.

use crate::common::no_csv;
use dtfel::sim::{Scenario, ScenarioSpec, VecTrace, run};

fn trace(text: &str) -> VecTrace {
    let spec = ScenarioSpec::from_toml_str(text).unwrap();
    let s = Scenario::from_spec(&spec, &no_csv).unwrap();
    let mut t = VecTrace::default();
    run(&s, &mut t).unwrap();
    t
}

const BASE: &str = r#"
steps = 300
[plant]
order = 1
known = "-0.5*x1"
basis = ["0.3*tanh(2*x1)"]
theta = [1.0]
[reference]
kind = "sine"
amplitude = 1.0
period = 50
[controller]
law = "composite"
gains = [0.8, 1.0]
gamma = 0.5
basis = BASIS
"#;

#[test]
fn an_rbf_family_is_its_expansion_bit_for_bit() {
    let family = trace(&BASE.replace(
        "BASIS",
        r#"[{ rbf = { inputs = ["x1"], lo = [-1.0], hi = [1.0], n = [3], width = 0.5 } }]"#,
    ));
    // exp(-|z - c|^2 / (2 width^2)) with centres -1, 0, 1.
    let hand = trace(&BASE.replace(
        "BASIS",
        r#"["exp(-(((x1) - (-1.0))^2) / (0.5))", "exp(-(((x1) - (0.0))^2) / (0.5))", "exp(-(((x1) - (1.0))^2) / (0.5))"]"#,
    ));
    assert_eq!(family.0, hand.0);
    assert_eq!(family.0[0].theta_hat.len(), 3);
}

#[test]
fn a_poly_family_orders_monomials_by_degree_then_first_power() {
    let family = trace(&BASE.replace(
        "BASIS",
        r#"[{ poly = { inputs = ["x1", "u1"], degree = 2 } }]"#,
    ));
    let hand = trace(&BASE.replace(
        "BASIS",
        r#"["1", "(x1)", "(u1)", "(x1)^2", "(x1)*(u1)", "(u1)^2"]"#,
    ));
    assert_eq!(family.0, hand.0);
}

#[test]
fn bad_families_are_refused_naming_the_field() {
    let refused = |basis: &str| -> String {
        let spec = ScenarioSpec::from_toml_str(&BASE.replace("BASIS", basis));
        match spec {
            Err(e) => e.to_string(),
            Ok(spec) => Scenario::from_spec(&spec, &no_csv).unwrap_err().to_string(),
        }
    };
    let e = refused(
        r#"[{ rbf = { inputs = ["x1"], lo = [-1.0], hi = [1.0], n = [3], width = 0.0 } }]"#,
    );
    assert!(e.contains("controller.basis[0].rbf.width"), "{e}");
    let e = refused(
        r#"[{ rbf = { inputs = ["x1"], lo = [-1.0, 0.0], hi = [1.0], n = [3], width = 1.0 } }]"#,
    );
    assert!(e.contains("controller.basis[0].rbf.lo"), "{e}");
    // 7 functions: beyond the normal form's six.
    let e = refused(
        r#"[{ rbf = { inputs = ["x1"], lo = [-1.0], hi = [1.0], n = [7], width = 1.0 } }]"#,
    );
    assert!(e.contains("controller.basis"), "{e}");
    let e = refused(r#"[{ poly = { inputs = ["x1"], degree = 2, extra = 1 } }]"#);
    assert!(e.contains("controller.basis"), "{e}");
}
