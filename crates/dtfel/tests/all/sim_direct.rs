//! The simulation loop specialised to the commonest model (known part
//! `c * v`, one basis function `sin(v')`) against the interpreted loop: on
//! random scenarios of that shape (variables `x_i`, `y_j`, `u_j`, random
//! constants, orders, gains, laws, references, disturbances and safeguards)
//! every trace column of every row and the whole run (summary, monitor) are
//! the same bit for bit.

use crate::common::{Rng, no_csv};
use dtfel::sim::spec::ScenarioSpec;
use dtfel::sim::{Scenario, VecTrace, run, run_interpreted, specialised};

fn var(rng: &mut Rng, order: usize) -> String {
    match rng.int(0, 2) {
        0 => format!("x{}", rng.int(1, order)),
        1 => format!("y{}", rng.int(1, 3)),
        _ => format!("u{}", rng.int(1, 3)),
    }
}

fn scenario(rng: &mut Rng) -> String {
    let order = rng.int(1, 3);
    let m = rng.int(order, 4);
    let gains: Vec<String> = (0..m)
        .map(|i| {
            format!(
                "{:?}",
                if i + 1 == m {
                    1.0
                } else {
                    rng.uniform(-0.9, 0.9)
                }
            )
        })
        .collect();
    let law = [
        "fel",
        "composite",
        "oracle",
        "normalized-gradient",
        "augmented-fel",
        "fixed",
    ][rng.int(0, 5)];
    let mut extra = String::new();
    if rng.coin(0.2) {
        extra += &format!("leakage = {:?}\n", rng.uniform(0.001, 0.1));
    }
    if rng.coin(0.2) {
        extra += &format!("dead_zone = {:?}\n", rng.uniform(0.001, 0.1));
    }
    if rng.coin(0.2) {
        extra += "projection = { min = [-0.5], max = [0.5] }\n";
    }
    if rng.coin(0.2) {
        extra += "u_limits = [-3.0, 3.0]\n";
    }
    let reference = if rng.coin(0.5) {
        format!(
            "kind = \"sine\"\namplitude = {:?}\nperiod = {:?}",
            rng.uniform(0.1, 2.0),
            rng.uniform(5.0, 200.0)
        )
    } else {
        format!("kind = \"step\"\namplitude = {:?}", rng.uniform(-2.0, 2.0))
    };
    format!(
        r#"name = "direct"
steps = {steps}

[plant]
order = {order}
known = "{c:?}*{kv}"
basis = ["sin({bv})"]
theta = [{theta:?}]
initial = [{initial}]

[reference]
{reference}

[disturbance]
kind = "pulse"
amplitude = {w:?}
start = 30
end = 60

[controller]
law = "{law}"
gains = [{gains}]
gamma = {gamma:?}
{extra}"#,
        steps = rng.int(1, 400),
        c = rng.uniform(-0.9, 0.9),
        kv = var(rng, order),
        bv = var(rng, order),
        theta = rng.uniform(-0.5, 0.5),
        initial = (0..order)
            .map(|_| format!("{:?}", rng.uniform(-1.0, 1.0)))
            .collect::<Vec<_>>()
            .join(", "),
        w = rng.uniform(0.0, 0.5),
        gains = gains.join(", "),
        gamma = rng.uniform(0.01, 0.5),
    )
}

#[test]
fn specialised_loop_equals_interpreted_loop_bit_for_bit() {
    let mut rng = Rng::new(0x5151_d1ec);
    let (mut compared, mut rows) = (0, 0);
    for _ in 0..400 {
        let text = scenario(&mut rng);
        let Ok(spec) = ScenarioSpec::from_toml_str(&text) else {
            continue;
        };
        let Ok(s) = Scenario::from_spec(&spec, &no_csv) else {
            continue;
        };
        assert!(specialised(&s), "not specialised:\n{text}");
        let (mut a, mut b) = (VecTrace::default(), VecTrace::default());
        let fast = run(&s, &mut a);
        let slow = run_interpreted(&s, &mut b);
        assert_same_runs((fast, &a), (slow, &b), &text);
        compared += 1;
        rows += a.0.len();
    }
    assert!(
        compared >= 200 && rows >= 20_000,
        "{compared} scenarios, {rows} rows"
    );
}

#[test]
fn other_shapes_take_the_interpreted_loop() {
    let s1 = include_str!("../../../../scenarios/s1.toml");
    let load =
        |t: &str| Scenario::from_spec(&ScenarioSpec::from_toml_str(t).unwrap(), &no_csv).unwrap();
    assert!(specialised(&load(s1)));
    for (from, to) in [
        ("known = \"-0.5*x1\"", "known = \"-0.5*x1 + 0.1\""),
        ("basis = [\"sin(u1)\"]", "basis = [\"cos(u1)\"]"),
        ("law = \"composite\"", "law = \"inverse-model\""),
    ] {
        assert!(!specialised(&load(&s1.replace(from, to))), "{to}");
    }
}

/// A scenario of the specialised shape (`c * known`, `sin(basis)`, theta 0.3,
/// gamma 0.1) with small random gains ending in 0.5 (not 1: `composite`'s `d`
/// needs `A + I` invertible, which `K = [1]` is not) and a random initial state.
fn one_sine_basis(
    rng: &mut Rng,
    (steps, order): (usize, usize),
    (known, basis): (&str, &str),
    reference: &str,
    law: &str,
) -> String {
    let gains: Vec<String> = (0..order)
        .map(|i| {
            let g = if i + 1 == order {
                0.5
            } else {
                rng.uniform(-0.2, 0.2)
            };
            format!("{g:?}")
        })
        .collect();
    let initial: Vec<String> = (0..order)
        .map(|_| format!("{:?}", rng.uniform(-1.0, 1.0)))
        .collect();
    format!(
        r#"name = "direct"
steps = {steps}

[plant]
order = {order}
known = "{c:?}*{known}"
basis = ["sin({basis})"]
theta = [0.3]
initial = [{initial}]

[reference]
{reference}

[controller]
law = "{law}"
gains = [{gains}]
gamma = 0.1
"#,
        c = rng.uniform(-0.5, 0.5),
        initial = initial.join(", "),
        gains = gains.join(", "),
    )
}

/// Two runs the same bit for bit: the whole run (summary, monitor) and every
/// column of every row (Debug prints every f64 so that it reads back to the
/// same bits, and tells -0 from 0).
fn assert_same_runs<R: std::fmt::Debug>(x: (R, &VecTrace), y: (R, &VecTrace), text: &str) {
    assert_eq!(format!("{:?}", x.0), format!("{:?}", y.0), "{text}");
    assert_eq!(x.1.0.len(), y.1.0.len(), "{text}");
    for (r, q) in x.1.0.iter().zip(&y.1.0) {
        assert_eq!(format!("{r:?}"), format!("{q:?}"), "{text}");
    }
}

/// The specialised loop reads its two variables without the history's test
/// for a time before 0 (a ring slot of a negative time still holds its zero
/// until the ring comes round to it): with the deepest lags an expression may
/// have (`y64`, `u64`, `u63`) and the highest orders the loop takes, over
/// runs long enough for the rings to come round twice, the runs are the same
/// bit for bit as the interpreted loop's, whose reads test the time.
#[test]
fn deepest_lags_read_zero_before_time_zero_bit_for_bit() {
    let mut rng = Rng::new(0xdee9_1a95);
    let mut compared = 0;
    for case in 0..24 {
        let order = 1 + case % 4;
        let lag = |rng: &mut Rng| rng.int(56, 64);
        let (kv, bv) = match case % 3 {
            0 => (format!("y{}", lag(&mut rng)), format!("u{}", lag(&mut rng))),
            1 => (format!("u{}", lag(&mut rng)), format!("y{}", lag(&mut rng))),
            _ => (format!("x{order}"), format!("u{}", lag(&mut rng))),
        };
        let steps = rng.int(300, 400);
        let text = one_sine_basis(
            &mut rng,
            (steps, order),
            (&kv, &bv),
            "kind = \"sine\"\namplitude = 1.0\nperiod = 37.0",
            ["fel", "composite", "normalized-gradient"][case % 3],
        );
        let spec = ScenarioSpec::from_toml_str(&text).expect(&text);
        let s = Scenario::from_spec(&spec, &no_csv).expect(&text);
        assert!(specialised(&s), "not specialised:\n{text}");
        let (mut a, mut b) = (VecTrace::default(), VecTrace::default());
        let fast = run(&s, &mut a);
        let slow = run_interpreted(&s, &mut b);
        assert_same_runs((fast, &a), (slow, &b), &text);
        compared += 1;
    }
    assert_eq!(compared, 24);
}

/// A sine reference is evaluated one value a step inside the loop, other
/// references a block at a time: the same run with the sine's values given
/// as samples (the block path) is the same bit for bit, every column of
/// every row (`u` reads `x_d(k+n)`, the row's `xd` reads `x_d(k)`, so a value
/// put in the wrong slot or a step late shows), for orders 1 to 4, random
/// amplitudes, periods, phases and offsets, both loops and four laws.
#[test]
fn sine_reference_a_value_a_step_equals_its_samples_bit_for_bit() {
    use dtfel::sim::Reference;
    let mut rng = Rng::new(0x5e1e_0a7c);
    let mut compared = 0;
    for case in 0..48 {
        let order = 1 + case % 4;
        let law = ["fel", "composite", "normalized-gradient", "augmented-fel"][case / 4 % 4];
        let (kv, bv) = if case % 2 == 0 {
            (format!("x{order}"), "u1".to_string())
        } else {
            ("y2".to_string(), format!("x{}", 1 + case % order))
        };
        let steps = rng.int(1, 300);
        let reference = format!(
            "kind = \"sine\"\namplitude = {:?}\nperiod = {:?}\nphase = {:?}\noffset = {:?}",
            rng.uniform(0.1, 2.0),
            rng.uniform(3.0, 200.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.0, 1.0),
        );
        let text = one_sine_basis(&mut rng, (steps, order), (&kv, &bv), &reference, law);
        let Ok(spec) = ScenarioSpec::from_toml_str(&text) else {
            continue;
        };
        let Ok(sine) = Scenario::from_spec(&spec, &no_csv) else {
            continue;
        };
        let mut sampled = sine.clone();
        let end = steps as i64 + order as i64 + 1;
        sampled.reference = Reference::Samples((0..end).map(|k| sine.reference.at(k)).collect());
        let go = |s: &Scenario, t: &mut VecTrace, fast: bool| {
            if fast {
                run(s, t)
            } else {
                run_interpreted(s, t)
            }
        };
        for fast in [true, false] {
            let (mut a, mut b) = (VecTrace::default(), VecTrace::default());
            let x = go(&sine, &mut a, fast);
            let y = go(&sampled, &mut b, fast);
            assert_same_runs((x, &a), (y, &b), &text);
            // The row's x_d(k) is the reference's own value.
            for r in &a.0 {
                assert_eq!(
                    r.xd.to_bits(),
                    sine.reference.at(r.k as i64).to_bits(),
                    "{text}"
                );
            }
        }
        compared += 1;
    }
    assert!(compared >= 40, "{compared} scenarios compared");
}
