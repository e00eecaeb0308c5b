//! Normal-form plants with several channels (docs/scenario-format.md,
//! "Channels"): two decoupled channels give the traces of two one-channel
//! runs; the oracle's Lyapunov identity holds at every step at `p = 2` with
//! coupled channels, and `V` never increases; the label rules per channel;
//! refusals name the field.

use crate::common::no_csv;
use dtfel::gains::ErrorModel;
use dtfel::passivity::{self, SprSettings};
use dtfel::sim::general::ChannelValues;
use dtfel::sim::spec::ChannelScenarioSpec;
use dtfel::sim::{
    Behaviour, ChannelRun, ChannelScenario, GeneralRow, GeneralSink, OwnedRow, Scenario,
    ScenarioSpec, VecTrace, run, run_channels,
};
use nalgebra::{DMatrix, DVector};

fn load(text: &str) -> dtfel::Result<ChannelScenario> {
    let spec = ChannelScenarioSpec::from_toml_str(text)?;
    ChannelScenario::from_spec(&spec, &no_csv)
}

/// A row of a channel run, owned (with `V` and `dV`).
#[derive(Debug, Clone)]
struct Row {
    k: u64,
    channels: Vec<ChannelValues>,
    theta_hat: Vec<f64>,
    v: Option<f64>,
    dv: Option<f64>,
}

#[derive(Default)]
struct Rows(Vec<Row>);

impl GeneralSink for Rows {
    fn record(&mut self, r: &GeneralRow<'_>) {
        self.0.push(Row {
            k: r.k,
            channels: r.channels.to_vec(),
            theta_hat: r.theta_hat.to_vec(),
            v: r.lyapunov,
            dv: r.lyapunov_change,
        });
    }
}

fn simulate(text: &str) -> (ChannelRun, Vec<Row>) {
    let s = load(text).unwrap();
    let mut rows = Rows::default();
    let r = run_channels(&s, &mut rows).unwrap();
    (r, rows.0)
}

fn simulate_one(text: &str) -> (dtfel::sim::Run, Vec<OwnedRow>) {
    let spec = ScenarioSpec::from_toml_str(text).unwrap();
    let s = Scenario::from_spec(&spec, &no_csv).unwrap();
    let mut t = VecTrace::default();
    let r = run(&s, &mut t).unwrap();
    (r, t.0)
}

fn field_of(e: dtfel::Error) -> (String, String) {
    match e {
        dtfel::Error::Invalid { field, reason } => (field.to_string(), reason),
        other => panic!("expected a field error, got {other}"),
    }
}

/// Channel 1 is S1 (order 1), channel 2 a second-order plant; each channel's
/// basis reads only its own signals and uses only its own entry of theta.
fn decoupled(law: &str, extra: &str) -> String {
    format!(
        r#"steps = 600
[plant]
order = [1, 2]
known = ["-0.5*y1[k]", "0.3*y2[k+1] - 0.1*y2[k]"]
basis = [["sin(u1[k-1])", "0"], ["0", "sin(u2[k-1])"]]
theta = [0.1, 0.3]
initial = [[0.2], [0.1, -0.3]]
[[reference]]
kind = "sine"
amplitude = 1.0
period = 100
[[reference]]
kind = "square"
amplitude = 0.5
period = 80
[[disturbance]]
kind = "pulse"
amplitude = 0.5
start = 200
end = 250
[[disturbance]]
kind = "sine"
amplitude = 0.1
period = 37
[controller]
law = "{law}"
gains = [[0.8, 1.0], [0.1, 0.2, 0.5]]
gamma = 0.1
{extra}
"#
    )
}

fn single(channel: usize, law: &str, extra: &str) -> String {
    let (plant, reference, disturbance, gains) = match channel {
        0 => (
            "order = 1\nknown = \"-0.5*x1\"\nbasis = [\"sin(u1)\"]\ntheta = [0.1]\ninitial = [0.2]",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"pulse\"\namplitude = 0.5\nstart = 200\nend = 250",
            "[0.8, 1.0]",
        ),
        _ => (
            "order = 2\nknown = \"0.3*x2 - 0.1*x1\"\nbasis = [\"sin(u1)\"]\ntheta = [0.3]\ninitial = [0.1, -0.3]",
            "kind = \"square\"\namplitude = 0.5\nperiod = 80",
            "kind = \"sine\"\namplitude = 0.1\nperiod = 37",
            "[0.1, 0.2, 0.5]",
        ),
    };
    format!(
        "steps = 600\n[plant]\n{plant}\n[reference]\n{reference}\n[disturbance]\n{disturbance}\n\
         [controller]\nlaw = \"{law}\"\ngains = {gains}\ngamma = 0.1\n{extra}\n"
    )
}

/// `p = 2` with decoupled channels gives, column for column and bit for bit,
/// the traces of two one-channel runs (the channel's estimate is its entry of
/// the shared theta^; `V` is the sum of the two, to rounding). Normalisation, the dead zone and
/// `normalized-gradient`'s `1 + |W|_F^2` couple the channels by design, so
/// they are not among the laws compared.
#[test]
fn decoupled_channels_equal_two_one_channel_runs() {
    let laws: [(&str, &str, &str); 6] = [
        ("fel", "alpha = -0.5", "alpha = -0.5"),
        ("composite", "d = \"spr\"", "d = \"spr\""),
        (
            "composite",
            "d = [\"paper\", 0.7]\naux = true",
            "aux = true",
        ),
        ("oracle", "d = \"spr\"", "d = \"spr\""),
        ("inverse-model", "", ""),
        ("fixed", "theta0 = [0.05, 0.2]", ""),
    ];
    for (law, extra2, extra1) in laws {
        let (r2, rows2) = simulate(&decoupled(law, extra2));
        assert_eq!(rows2.len(), 600, "{law}");
        assert_eq!(r2.summary.steps, 600);
        for ch in 0..2 {
            let mut e1 = extra1.to_string();
            if law == "composite" && extra2.contains("paper") && ch == 1 {
                e1 = "d = 0.7\naux = true".into();
            }
            if law == "fixed" {
                e1 = format!("theta0 = [{}]", [0.05, 0.2][ch]);
            }
            let (r1, rows1) = simulate_one(&single(ch, law, &e1));
            assert_eq!(rows1.len(), rows2.len(), "{law} channel {}", ch + 1);
            for (a, b) in rows1.iter().zip(&rows2) {
                let c = &b.channels[ch];
                let what = format!("{law} {extra2:?}, channel {}, k = {}", ch + 1, a.k);
                assert_eq!(a.k, b.k);
                for (name, x, y) in [
                    ("xd", a.xd, c.xd),
                    ("y", a.y, c.y),
                    ("e", a.e, c.e),
                    ("u", a.u, c.u),
                    ("u_ff", a.u_ff, c.u_ff),
                    ("u_fb", a.u_fb, c.u_fb),
                    ("u_ad", a.u_ad, c.u_ad),
                    ("theta_hat", a.theta_hat[0], b.theta_hat[ch]),
                ] {
                    assert_eq!(x, y, "{what}: {name}");
                }
                assert_eq!(a.e1, c.e1, "{what}: e1");
                assert_eq!(a.v, c.v, "{what}: v");
            }
            assert_eq!(
                r1.summary.rms_error,
                r2.summary.rms_error.as_ref().unwrap().to_vec()[ch]
            );
            assert_eq!(
                r1.summary.behaviour,
                r2.summary.channel_behaviour.as_ref().unwrap()[ch]
            );
        }
        // V of two channels is the sum of the channels' V (where both exist).
        if law == "oracle" || (law == "composite" && !extra2.contains("paper")) {
            let (_, ra) = simulate_one(&single(0, law, extra1));
            let (_, rb) = simulate_one(&single(1, law, extra1));
            for ((a, b), c) in ra.iter().zip(&rb).zip(&rows2) {
                let sum = a.lyapunov.unwrap() + b.lyapunov.unwrap();
                let v = c.v.expect("V with two certificates");
                assert!(
                    (v - sum).abs() <= 1e-12 * sum.abs().max(1.0),
                    "{law} k = {}: V = {v}, V1 + V2 = {sum}",
                    c.k
                );
            }
        }
    }
}

/// A KYP certificate of one channel and its `M`, built here from docs/theory.md.
fn channel_m(gains: &[f64], d: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let model = ErrorModel::new(gains).unwrap();
    let verdict = passivity::analyse(&model.transfer_function(d), &SprSettings::default()).unwrap();
    assert!(verdict.strictly_positive_real, "{gains:?}, d = {d}");
    let p = verdict.certificate.expect("certificate").p;
    let m = gains.len();
    let mut a = DMatrix::<f64>::zeros(m, m);
    for i in 0..m - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for j in 0..m {
        a[(m - 1, j)] = -gains[j];
    }
    let mut b = DVector::<f64>::zeros(m);
    b[m - 1] = 1.0;
    let c = DVector::from_column_slice(gains);
    let tl = a.transpose() * &p * &a - &p;
    let tr = a.transpose() * &p * &b - &c;
    let br = (b.transpose() * &p * &b)[(0, 0)] - 2.0 * d;
    let mut mm = DMatrix::<f64>::zeros(m + 1, m + 1);
    mm.view_mut((0, 0), (m, m)).copy_from(&tl);
    mm.view_mut((0, m), (m, 1)).copy_from(&tr);
    mm.view_mut((m, 0), (1, m)).copy_from(&tr.transpose());
    mm[(m, m)] = br;
    assert!((-&mm).cholesky().is_some(), "M not negative definite");
    (p, mm)
}

fn quad(m: &DMatrix<f64>, x: &[f64]) -> f64 {
    let x = DVector::from_column_slice(x);
    (x.transpose() * m * &x)[(0, 0)]
}

const COUPLED_ORACLE: &str = r#"steps = 1500
[plant]
order = [1, 1]
known = ["-0.5*y1[k] + 0.2*y2[k]", "-0.3*y2[k]"]
basis = [["sin(u1[k-1])", "y1[k]*y2[k]/(1 + y1[k]^2)"], ["0.5*y1[k]", "cos(u2[k-1])"]]
theta = [0.1, 0.2]
[[reference]]
kind = "sine"
amplitude = 1.0
period = 100
[[reference]]
kind = "square"
amplitude = 0.5
period = 250
[controller]
law = "oracle"
gains = [[0.8, 1.0], [0.5, 0.6]]
d = ["spr", 1.5]
alpha = -1.0
gamma = [0.1, 0.2]
"#;

/// The oracle at `p = 2` with coupled channels (G has off-diagonal terms):
/// `dV = sum_i [E_i; v_i]' M_i [E_i; v_i] + (2 alpha + 1) e1' G e1` to 1e-10
/// at every step, `V` from its definition, `e1_i = K_i E_i + d_i v_i`, and
/// `V` never increases (`M_i < 0`, `alpha < -1/2`).
#[test]
fn oracle_identity_at_two_channels_and_v_never_increases() {
    let (run, rows) = simulate(COUPLED_ORACLE);
    assert_eq!(rows.len(), 1500);
    let s = load(COUPLED_ORACLE).unwrap();
    let d: Vec<f64> = s.controller.d.iter().map(|d| d.unwrap()).collect();
    assert_eq!(d[1], 1.5);
    let gains = [vec![0.8, 1.0], vec![0.5, 0.6]];
    let kyp: Vec<_> = (0..2).map(|i| channel_m(&gains[i], d[i])).collect();
    let gamma = DMatrix::from_diagonal(&DVector::from_column_slice(&[0.1, 0.2]));
    let gamma_inv = gamma.clone().try_inverse().unwrap();
    let theta = [0.1, 0.2];
    let alpha = -1.0;
    let err = |i: usize, t: i64| -> f64 {
        if t < 0 {
            0.0
        } else {
            rows[t as usize].channels[i].e
        }
    };
    let u = |i: usize, t: i64| -> f64 {
        if t < 0 {
            0.0
        } else {
            rows[t as usize].channels[i].u
        }
    };
    let mut checked = 0;
    let mut increases = 0;
    for (k, r) in rows.iter().enumerate() {
        let ki = k as i64;
        let es: Vec<Vec<f64>> = (0..2).map(|i| vec![err(i, ki - 1), err(i, ki)]).collect();
        let tt: Vec<f64> = (0..2).map(|j| r.theta_hat[j] - theta[j]).collect();
        let v_def = quad(&kyp[0].0, &es[0]) + quad(&kyp[1].0, &es[1]) + quad(&gamma_inv, &tt);
        let v = r.v.expect("V");
        assert!(
            (v - v_def).abs() <= 1e-12 * v_def.max(1.0),
            "k = {k}: V = {v}, definition {v_def}"
        );
        let dv = r.dv.expect("dV");
        if let Some(next) = rows.get(k + 1) {
            assert_eq!(dv, next.v.unwrap() - v);
        }
        // Phi(k), from the trace's signals.
        let (y1, y2) = (r.channels[0].y, r.channels[1].y);
        let phi = DMatrix::from_row_slice(
            2,
            2,
            &[
                u(0, ki - 1).sin(),
                y1 * y2 / (1.0 + y1 * y1),
                0.5 * y1,
                u(1, ki - 1).cos(),
            ],
        );
        let g = &phi * &gamma * phi.transpose();
        let mut e1 = DVector::zeros(2);
        let mut mpart = 0.0;
        for i in 0..2 {
            let c = &r.channels[i];
            let (vi, e1i) = (c.v.expect("v"), c.e1.expect("e1"));
            let ke: f64 = es[i].iter().zip(&gains[i]).map(|(a, b)| a * b).sum();
            assert!(
                (e1i - (ke + d[i] * vi)).abs() <= 1e-12 * (ke.abs() + (d[i] * vi).abs()).max(1.0),
                "k = {k}, channel {}: e1 is not K E + d v",
                i + 1
            );
            let mut ev = es[i].clone();
            ev.push(vi);
            mpart += quad(&kyp[i].1, &ev);
            e1[i] = e1i;
        }
        let gterm = (2.0 * alpha + 1.0) * (e1.transpose() * &g * &e1)[(0, 0)];
        let rhs = mpart + gterm;
        let scale = v.max(1.0).max(mpart.abs()).max(gterm.abs());
        assert!(
            (dv - rhs).abs() <= 1e-10 * scale,
            "k = {k}: dV = {dv:e}, identity {rhs:e}"
        );
        if dv > 1e-12 * v.max(1.0) {
            increases += 1;
        }
        checked += 1;
    }
    assert_eq!(checked, 1500);
    assert_eq!(increases, 0);
    assert_eq!(run.summary.lyapunov_increases, Some(0));
    assert!(run.info.monitor);
    // The oracle learns theta.
    let th = &run.summary.theta_hat_final;
    assert!(
        (th[0] - 0.1).abs() < 1e-2 && (th[1] - 0.2).abs() < 1e-2,
        "{th:?}"
    );
}

/// A mismatched model has no theta~: no monitor, `lyapunov_increases` null.
#[test]
fn a_mismatched_model_has_no_monitor() {
    let text = COUPLED_ORACLE
        .replace("law = \"oracle\"", "law = \"composite\"")
        .replace("alpha = -1.0\n", "")
        .replace(
            "gamma = [0.1, 0.2]",
            "gamma = [0.1, 0.2]\nbasis = [[\"sin(u1[k-1])\", \"0\"], [\"0\", \"cos(u2[k-1])\"]]",
        );
    let (run, rows) = simulate(&text);
    assert!(!run.info.monitor);
    assert!(run.info.monitor_note.unwrap().contains("theta~"));
    assert_eq!(run.summary.lyapunov_increases, None);
    assert!(rows.iter().all(|r| r.v.is_none() && r.dv.is_none()));
}

/// The behaviour is judged per channel (its error against its own reference
/// scale); the run's label is the worst channel's.
#[test]
fn behaviour_per_channel_and_the_worst_overall() {
    let (run, _) = simulate(COUPLED_ORACLE);
    let per = run.summary.channel_behaviour.clone().unwrap();
    assert_eq!(per.len(), 2);
    assert_eq!(run.summary.behaviour, dtfel::sim::general::worst(&per));
    assert_eq!(run.summary.behaviour, Behaviour::Converged);
    // Channel 2 with unstable gains diverges: the run is diverged.
    let bad = COUPLED_ORACLE
        .replace("[0.5, 0.6]]", "[3.0, 2.0]]")
        .replace("d = [\"spr\", 1.5]", "d = [\"spr\", 0.5]");
    let bad = bad
        .replace("law = \"oracle\"", "law = \"composite\"")
        .replace("alpha = -1.0\n", "");
    let (run, _) = simulate(&bad);
    assert_eq!(run.summary.behaviour, Behaviour::Diverged);
    assert!(run.summary.diverged_at.is_some());
    assert!(run.summary.reason.unwrap().contains("y_"));
}

#[test]
fn refusals_name_the_field() {
    let cases: [(&str, &str, &str, &str); 10] = [
        (
            "gains = [[0.8, 1.0], [0.5, 0.6]]",
            "gains = [[0.8, 1.0]]",
            "controller.gains",
            "channel 2 has no gains",
        ),
        (
            "gains = [[0.8, 1.0], [0.5, 0.6]]",
            "gains = [[0.8, 1.0], []]",
            "controller.gains[1]",
            "no gains",
        ),
        (
            "gains = [[0.8, 1.0], [0.5, 0.6]]",
            "gains = [0.8, 1.0]",
            "controller.gains",
            "one list for 2 channels",
        ),
        (
            "d = [\"spr\", 1.5]",
            "d = [\"spr\", 1.5, 2.0]",
            "controller.d",
            "3 given for 2 channels",
        ),
        (
            "known = [\"-0.5*y1[k] + 0.2*y2[k]\", \"-0.3*y2[k]\"]",
            "known = [\"-0.5*y1[k]\"]",
            "plant.known",
            "1 given for 2 channels",
        ),
        (
            "[[reference]]\nkind = \"square\"",
            "[[disturbance]]\nkind = \"square\"",
            "disturbance",
            "",
        ),
        (
            "order = [1, 1]",
            "order = [1, 1, 1]",
            "plant.known",
            "2 given for 3 channels",
        ),
        (
            "\"cos(u2[k-1])\"]]",
            "\"cos(u3[k-1])\"]]",
            "plant.basis[1][1]",
            "'u3[k-1]'",
        ),
        (
            "\"-0.3*y2[k]\"",
            "\"-0.3*y2[k+1]\"",
            "plant.known[1]",
            "'y2[k+1]'",
        ),
        (
            "law = \"oracle\"",
            "law = \"augmented-fel\"",
            "controller.law",
            "one channel",
        ),
    ];
    for (old, new, field, words) in cases {
        assert!(COUPLED_ORACLE.contains(old), "{old}");
        let text = COUPLED_ORACLE.replacen(old, new, 1);
        let (f, reason) = field_of(load(&text).expect_err(new));
        assert!(
            f.starts_with(field) && reason.contains(words),
            "{new}: {f}: {reason}"
        );
    }
    // A reference count that is not p.
    let one_ref = COUPLED_ORACLE.replacen(
        "[[reference]]\nkind = \"square\"\namplitude = 0.5\nperiod = 250\n",
        "",
        1,
    );
    let (f, reason) = field_of(load(&one_ref).unwrap_err());
    assert_eq!(f, "reference");
    assert!(reason.contains("1 given for 2 channels"), "{reason}");
    // Rows of different N.
    let ragged = COUPLED_ORACLE.replacen("[\"0.5*y1[k]\", \"cos(u2[k-1])\"]", "[\"0.5*y1[k]\"]", 1);
    let (f, reason) = field_of(load(&ragged).unwrap_err());
    assert_eq!(f, "plant.basis[1]");
    assert!(reason.contains("same N"), "{reason}");
}

/// A one-channel file with six basis functions (the most the one-channel
/// loop takes), with `extra` controller lines.
fn six_basis(law: &str, extra: &str) -> String {
    format!(
        r#"steps = 800
[plant]
order = 1
known = "-0.5*x1"
basis = ["sin(u1)", "cos(x1)", "x1^2/(1 + x1^2)", "sin(2*x1)", "u1/(1 + u1^2)", "0.1*cos(u1)"]
theta = [0.1, 0.05, -0.02, 0.03, 0.01, 0.02]
initial = [0.2]
[reference]
kind = "sine"
amplitude = 1.0
period = 100
[disturbance]
kind = "pulse"
amplitude = 0.5
start = 400
end = 450
[controller]
law = "{law}"
gains = [0.8, 1.0]
{extra}
"#
    )
}

/// Every key of `a` is in `b` with the same value: equal strings, bools and
/// nulls, numbers to `1e-12` relative, lists entry by entry.
fn same_values(key: &str, a: &serde_json::Value, b: &serde_json::Value) {
    use serde_json::Value as V;
    match (a, b) {
        (V::Number(x), V::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{key}: {x} vs {y}"
            );
        }
        (V::Array(x), V::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{key}");
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                same_values(&format!("{key}[{i}]"), p, q);
            }
        }
        _ => assert_eq!(a, b, "{key}"),
    }
}

/// One-channel files with more basis functions than the one-channel loop's 6
/// run in the loop with channels; their summary is the one-channel loop's,
/// key for key (it lacked `tail_rms_error` and `growth_rate`). A 6-function
/// file run through both loops gives the same keys, in the same order, and
/// the same values to 1e-12, for completed and diverged runs (the loop with
/// channels also says why a run diverged: `reason` is its one extra key).
#[test]
fn a_one_channel_file_has_the_one_channel_summary_in_either_loop() {
    let cases = [
        ("composite", "d = \"spr\"\ngamma = 0.1"),
        ("composite", "d = \"paper\"\ngamma = 0.1\nleakage = 0.01"),
        ("fel", "gamma = 0.05"),
        ("normalized-gradient", "gamma = 0.5\nmu = 0.5"),
        // Diverges: a learning rate far beyond the stable range.
        ("composite", "d = \"spr\"\ngamma = 400.0"),
    ];
    let mut diverged = 0;
    for (law, extra) in cases {
        let text = six_basis(law, extra);
        let (one, _) = simulate_one(&text);
        let (wide, _) = simulate(&text);
        let a = serde_json::to_value(&one.summary).unwrap();
        let b = serde_json::to_value(&wide.summary).unwrap();
        let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
        let keys_b: Vec<&String> = b.keys().filter(|k| *k != "reason").collect();
        assert_eq!(a.keys().collect::<Vec<_>>(), keys_b, "{law} {extra}");
        assert_eq!(
            b.contains_key("reason"),
            one.summary.diverged_at.is_some(),
            "{law} {extra}"
        );
        for (k, v) in a {
            same_values(k, v, &b[k]);
        }
        if one.summary.diverged_at.is_none() {
            assert!(a["tail_rms_error"].is_f64(), "{law} {extra}: {a:?}");
        }
        diverged += usize::from(one.summary.diverged_at.is_some());
    }
    // Both kinds of run are compared.
    assert_eq!(diverged, 1);
    // Ten functions: every key of the one-channel summary, judged by the same rules.
    let ten = six_basis("composite", "d = \"spr\"\ngamma = 0.1").replace(
        "\"0.1*cos(u1)\"]",
        "\"0.1*cos(u1)\", \"sin(3*x1)\", \"cos(2*u1)\", \"x1*u1/(1 + x1^2)\", \"0.5*sin(x1 + u1)\"]",
    ).replace("0.01, 0.02]", "0.01, 0.02, 0.01, -0.01, 0.02, 0.01]");
    let (wide, rows) = simulate(&ten);
    assert_eq!(wide.summary.theta_hat_final.len(), 10);
    let b = serde_json::to_value(&wide.summary).unwrap();
    let (one, _) = simulate_one(&six_basis("composite", "d = \"spr\"\ngamma = 0.1"));
    let a = serde_json::to_value(&one.summary).unwrap();
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&a), keys(&b));
    // The tail RMS is the RMS of the last quarter's errors, from the trace.
    let steps = rows.len();
    let w = steps / 4;
    let sum: f64 = rows[steps - w..]
        .iter()
        .map(|r| r.channels[0].e.powi(2))
        .sum();
    let tail = b["tail_rms_error"].as_f64().unwrap();
    assert!(
        (tail - (sum / w as f64).sqrt()).abs() <= 1e-12 * tail.max(1.0),
        "{tail}"
    );
    assert!(b["growth_rate"].is_f64(), "{b}");
}
