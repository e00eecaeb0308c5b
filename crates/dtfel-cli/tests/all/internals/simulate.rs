//! src/cmd/simulate.rs

use dtfel::sim::ScenarioSpec;
use dtfel::sim::{Scenario, run};
use dtfel_cli::test_support::simulate::*;

/// The plot's estimates panel drew every true theta_i in the same grey
/// (one legend swatch for all), so with two estimates the reader could
/// not tell which true line belonged to which estimate.
#[test]
fn each_true_theta_has_its_estimates_colour_and_its_own_legend_entry() {
    let text = r#"name = "two"
steps = 40
[plant]
order = 1
known = "-0.5*x1"
basis = ["sin(u1)", "x1"]
theta = [0.1, -0.2]
[reference]
kind = "sine"
amplitude = 1.0
period = 20
[disturbance]
kind = "pulse"
amplitude = 0.1
start = 10
end = 15
[controller]
law = "composite"
gains = [0.8, 1.0]
d = "paper"
gamma = 0.1
"#;
    let spec = ScenarioSpec::from_toml_str(text).unwrap();
    let s = Scenario::from_spec_reading(&spec, &|_: &str| Ok(Vec::new())).unwrap();
    assert!(s.matched());
    let mut plot = PlotData::new(2);
    let r = run(&s, &mut plot).unwrap();
    let fig = plot.figure(&s, &r);
    let est = fig
        .panels
        .iter()
        .find(|p| p.y_label == "estimates")
        .expect("an estimates panel");
    let colour = |name: &str| {
        est.series
            .iter()
            .find(|sr| sr.name.starts_with(name))
            .unwrap_or_else(|| panic!("no series {name}"))
            .color
    };
    let names: Vec<&str> = est.series.iter().map(|sr| sr.name.as_str()).collect();
    assert!(names.contains(&"theta_1 = 0.1 (true)"), "{names:?}");
    assert!(names.contains(&"theta_2 = -0.2 (true)"), "{names:?}");
    assert_eq!(colour("theta_1 ="), colour("theta^_1"));
    assert_eq!(colour("theta_2 ="), colour("theta^_2"));
    assert!(colour("theta_1 =").is_some());
    assert_ne!(colour("theta_1 ="), colour("theta_2 ="));
    // The disturbance window is drawn and named for the legend.
    assert_eq!(fig.shaded, vec![(10.0, 15.0)]);
    assert_eq!(fig.shaded_label, "disturbance on");
}
