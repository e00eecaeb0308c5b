//! The simulation loop allocates nothing per step (issue 16): a run of
//! 20 000 steps makes exactly as many allocations as a run of 200 (the set-up
//! alone), for every normal-form scenario shipped in `scenarios/`, with a sink
//! that drops rows and with one that takes every row. A counting global
//! allocator (per thread), hence a test binary of its own.

use dtfel::sim::{
    NoTrace, Scenario, ScenarioFamily, ScenarioSpec, TraceRow, TraceSink, run, scenario_family,
};

#[path = "../../dtfel-core/tests/support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

/// Takes every row and reads every column, without allocating.
#[derive(Default)]
struct Sum(f64, u64);

impl TraceSink for Sum {
    fn record(&mut self, r: &TraceRow<'_>) {
        self.1 += 1;
        self.0 += r.xd + r.y + r.e + r.u + r.u_ff + r.u_fb + r.u_ad + r.g;
        self.0 += r.e1.unwrap_or(0.0) + r.v.unwrap_or(0.0);
        self.0 += r.lyapunov.unwrap_or(0.0) + r.lyapunov_change.unwrap_or(0.0);
        self.0 += r.theta_hat.iter().sum::<f64>() + r.error_state.iter().sum::<f64>();
    }
}

fn count(s: &Scenario, sink: &mut dyn TraceSink) -> usize {
    let before = allocations();
    let r = run(s, sink).unwrap();
    let n = allocations() - before;
    drop(r);
    n
}

#[test]
fn simulation_steps_allocate_nothing() {
    // The counter counts.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before);
    drop(v);

    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios");
    let mut checked = 0;
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        // The one-channel normal-form loop (multi-channel files run through
        // the regressor controller, whose step has its own no-alloc test).
        if scenario_family(&text) != ScenarioFamily::NormalForm {
            continue;
        }
        let mut spec = ScenarioSpec::from_toml_str(&text).unwrap();
        if matches!(
            spec.reference,
            Some(dtfel::sim::spec::ReferenceSpec::Csv { .. })
        ) {
            continue;
        }
        spec.output = None;
        let mut sizes = [0usize; 4];
        for (i, steps) in [200u64, 20_000].into_iter().enumerate() {
            spec.steps = steps;
            let s = Scenario::from_spec(&spec, &|_, _, _| unreachable!()).unwrap();
            sizes[i] = count(&s, &mut NoTrace);
            let mut sum = Sum::default();
            sizes[2 + i] = count(&s, &mut sum);
            assert!(sum.1 > 0 && !sum.0.is_nan(), "{}: no rows", path.display());
        }
        assert_eq!(
            sizes[0],
            sizes[1],
            "{}: NoTrace, 200 vs 20000 steps",
            path.display()
        );
        assert_eq!(
            sizes[2],
            sizes[3],
            "{}: every row, 200 vs 20000 steps",
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} scenarios checked");
}
