//! Typed field paths of the library's errors: every spelling the library
//! writes displays as itself, the dotted ones read into names and indices,
//! the builder gives the same path, and messages keep their text.

use dtfel::{Error, FieldPath, Segment};

/// Every text displays as itself, whether or not it reads as a dotted path.
#[test]
fn every_spelling_displays_as_itself() {
    for s in [
        "den",
        "--kp",
        "controller.gamma",
        "plant.order[2]",
        "controller.basis[1][3]",
        "plant.params.a1",
        "plant.basis[1].rbf",
        "reference[2].expr",
        "controller.gains[0]",
        "vary controller.gains[0]",
        "--vary plant.theta[0]",
        "",
        "a..b",
        ".a",
        "x[",
        "x[1]y",
        "x[01]",
        "[3]",
        "x[-1]",
        "plant.integrator.substeps",
        "output.every",
    ] {
        assert_eq!(FieldPath::from(s).to_string(), s);
        assert_eq!(FieldPath::from(s.to_string()), FieldPath::from(s));
        assert_eq!(
            Error::invalid(s, "why").to_string(),
            format!("{s}: why"),
            "{s}"
        );
    }
}

#[test]
fn dotted_paths_read_into_names_and_indices() {
    let f = |s: &str| Segment::Field(s.to_string());
    assert_eq!(
        FieldPath::from("controller.basis[1][3]").segments(),
        [
            f("controller"),
            f("basis"),
            Segment::Index(1),
            Segment::Index(3)
        ]
    );
    assert_eq!(FieldPath::from("den").segments(), [f("den")]);
    // Text in words stays one field.
    assert_eq!(
        FieldPath::from("vary controller.gamma").segments(),
        [f("vary controller.gamma")]
    );
    assert_eq!(FieldPath::from("x[01]").segments(), [f("x[01]")]);
}

#[test]
fn the_builder_gives_the_parsed_path() {
    let built = FieldPath::new("plant").field("order").index(2);
    assert_eq!(built, FieldPath::from("plant.order[2]"));
    assert_eq!(built, "plant.order[2]");
    assert_eq!(built.to_string(), "plant.order[2]");
    let keyed = FieldPath::new("plant").field("params").key("a1");
    assert_eq!(keyed.to_string(), "plant.params.a1");
    assert_eq!(
        keyed.segments().last(),
        Some(&Segment::Key("a1".to_string()))
    );
    assert!(built.starts_with(&FieldPath::from("plant.order")));
    assert!(!built.starts_with(&FieldPath::from("plant.known")));
    assert!(FieldPath::root().to_string().is_empty());
}

/// A library error names its field as a path the caller can read without
/// parsing the message.
#[test]
fn a_scenario_error_carries_its_path() {
    let text = "steps = 10\n[plant]\norder = [1, 1]\nknown = [\"0\", \"y3[k]\"]\n\
                [controller]\nlaw = \"fixed\"\ngains = [[1.0], [1.0]]\n";
    let spec = dtfel::sim::spec::ChannelScenarioSpec::from_toml_str(text).unwrap();
    let no_csv =
        |_: &str, _: Option<&str>, _: Option<bool>| -> dtfel::Result<Vec<f64>> { unreachable!() };
    match dtfel::sim::ChannelScenario::from_spec(&spec, &no_csv).unwrap_err() {
        Error::Invalid { field, .. } => {
            assert_eq!(field, FieldPath::new("plant").field("known").index(1));
        }
        other => panic!("{other}"),
    }
}

/// The bug: the second basis function was `plant.basis[1]` when the file's
/// reader refused its type and `plant.basis[2]` when the expression compiler
/// refused its text. Every field path counts list entries from 0, as TOML
/// paths and a study's FIELD (`plant.theta[1]` is the second parameter) do.
#[test]
fn one_entry_has_one_path_whoever_refuses_it() {
    let no_csv =
        |_: &str, _: Option<&str>, _: Option<bool>| -> dtfel::Result<Vec<f64>> { unreachable!() };
    let s1 = |basis: &str| {
        format!(
            "steps = 10\n[plant]\norder = 1\nknown = \"-0.5*x1\"\nbasis = [\"sin(u1)\", {basis}]\n\
             theta = [0.1, 0.2]\ninitial = [0.0]\n[controller]\nlaw = \"fel\"\n\
             gains = [0.8, 1.0]\nd = \"paper\"\ngamma = 0.1\n"
        )
    };
    let field = |e: Error| match e {
        Error::Invalid { field, .. } => field,
        other => panic!("{other}"),
    };
    let second = FieldPath::new("plant").field("basis").index(1);
    // Refused by the reader: a number where an expression goes.
    let read = dtfel::sim::ScenarioSpec::from_toml_str(&s1("3")).unwrap_err();
    assert_eq!(field(read), second);
    // Refused by the compiler: an unknown function.
    let spec = dtfel::sim::ScenarioSpec::from_toml_str(&s1("\"nosuch(x1)\"")).unwrap();
    let compiled = dtfel::sim::Scenario::from_spec(&spec, &no_csv).unwrap_err();
    assert_eq!(field(compiled), second);
    // A study's FIELD for the second parameter names the same entry of its list.
    let mut t = dtfel::sim::parse_toml_table(&s1("\"cos(u1)\"")).unwrap();
    dtfel::study::set_number(&mut t, "plant.theta[1]", 0.5).unwrap();
    let spec = dtfel::sim::ScenarioSpec::from_toml_table(t).unwrap();
    assert_eq!(spec.plant.theta, vec![0.1, 0.5]);
    // A two-channel file (one parameter, every channel's row has one
    // function): the second channel's row is `[1]`, its function `[1][0]`.
    let text = "steps = 10\n[plant]\norder = [1, 1]\nknown = [\"0\", \"0\"]\n\
                basis = [[\"sin(u1[k-1])\"], [\"nosuch(u2[k-1])\"]]\ntheta = [0.1]\n\
                [controller]\nlaw = \"fixed\"\ngains = [[1.0], [1.0]]\n";
    let spec = dtfel::sim::spec::ChannelScenarioSpec::from_toml_str(text).unwrap();
    let e = dtfel::sim::ChannelScenario::from_spec(&spec, &no_csv).unwrap_err();
    let f = field(e);
    assert!(
        f.to_string().starts_with("plant.basis[1][0]"),
        "the second channel's function: {f}"
    );
}
