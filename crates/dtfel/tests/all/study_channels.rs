//! Sweeps and studies of normal-form scenarios with several channels (and of
//! one-channel files wider than the one-channel loop, read the same way): a
//! point at the file's own values is the file's run; gains set in place give
//! what the scenario read again gives; the result does not depend on the
//! thread count; set_gains refuses what the file would refuse and then leaves
//! the scenario unchanged; a run without the monitor differs only in it.

use crate::common::{assert_same_points_with_leading_axis, no_csv, pool, study};
use dtfel::gains::GridAxis;
use dtfel::sim::outcome::ErrorWindows;
use dtfel::sim::spec::ChannelScenarioSpec;
use dtfel::sim::sweep::sweep_target;
use dtfel::sim::{
    Behaviour, ChannelScenario, GeneralRow, GeneralSink, GeneralSummaryOnly, NoGeneralTrace,
    OutcomeRules, ScenarioFamily, run_channels, scenario_family,
};
use dtfel::study::{Shard, Study, Target};

const MIMO: &str = include_str!("../../../../scenarios/mimo-normal-form.toml");

fn load(text: &str) -> ChannelScenario {
    let spec = ChannelScenarioSpec::from_toml_str(text).unwrap();
    ChannelScenario::from_spec(&spec, &no_csv).unwrap()
}

fn all(s: &Study) -> Vec<dtfel::study::StudyPoint> {
    s.run(Shard::ALL, &no_csv, &|_| {}, &|| false).unwrap()
}

/// Each channel's error `e_i(k)` and reference `r_i(k)` of every row.
#[derive(Default)]
struct Errors(Vec<Vec<(f64, f64)>>);

impl GeneralSink for Errors {
    fn record(&mut self, r: &GeneralRow<'_>) {
        self.0.resize(r.channels.len(), Vec::new());
        for (c, v) in self.0.iter_mut().zip(r.channels) {
            c.push((v.e, v.xd));
        }
    }
}

/// The RMS of `e` over the last `floor(K / 4)` rows, summed in row order.
fn tail_rms(errors: &[(f64, f64)], steps: usize) -> f64 {
    let w = steps / 4;
    let sum: f64 = errors[steps - w..].iter().map(|(e, _)| e * e).sum();
    (sum / w as f64).sqrt()
}

/// `--channel i` of the shipped two-channel file: the grid's first point is
/// the file's own gains, and its label, divergence and tail RMS are the
/// file's run's (the label the summary's, the tail RMS recomputed from the
/// trace over the last quarter, of the worst channel); the exact regions
/// come with the swept channel's d.
#[test]
fn a_channel_sweep_at_the_files_gains_is_the_files_run() {
    let s = load(MIMO);
    let mut rows = Errors::default();
    let file = run_channels(&s, &mut rows).unwrap();
    assert_eq!(file.summary.outcome, dtfel::sim::Outcome::Completed);
    let steps = s.steps as usize;
    let labels = file.summary.channel_behaviour.clone().unwrap();
    for ch in 0..2 {
        let g = s.controller.gains[ch].clone();
        let kp = GridAxis::new("kp", g[0], g[0] + 0.4, 3).unwrap();
        let kd = GridAxis::new("kd", g[1], g[1] + 0.4, 3).unwrap();
        let (map, _) = sweep_target(
            Target::Channels(Box::new(s.clone())),
            ch,
            &kp,
            &kd,
            &OutcomeRules::default(),
            Shard::ALL,
            &|_| {},
        )
        .unwrap();
        assert_eq!((map.kp[0], map.kd[0]), (g[0], g[1]));
        let p = map.points[0];
        assert_eq!(p.outcome, file.summary.behaviour, "channel {}", ch + 1);
        assert_eq!(p.diverged_at, file.summary.diverged_at);
        // The worst channel: the first with the summary's label.
        let worst = labels
            .iter()
            .position(|b| *b == file.summary.behaviour)
            .unwrap();
        assert_eq!(
            p.rms_tail.map(f64::to_bits),
            Some(tail_rms(&rows.0[worst], steps).to_bits()),
            "channel {}",
            ch + 1
        );
        let regions = map
            .regions
            .as_ref()
            .expect("normal-form channels have regions");
        assert_eq!(
            regions.feedthrough,
            s.controller.d_choice[ch],
            "channel {}",
            ch + 1
        );
        // Other points differ (the grid moves the channel's gains).
        assert!(
            map.points.iter().any(|q| q.rms_tail != p.rms_tail),
            "channel {}",
            ch + 1
        );
    }
}

/// A study of one channel's gains sets them in place on one validated
/// scenario; with one more field (`steps`, set to its own value) every point
/// reads the file again. Both give the same points, bit for bit, and the
/// point at the file's values is the file's run (final estimate, max |e|).
#[test]
fn channel_gains_set_in_place_equal_the_scenario_read_again() {
    let s = load(MIMO);
    let file = run_channels(&s, &mut NoGeneralTrace).unwrap();
    let gains = [
        "controller.gains[1][1]=0.6:1.4:5",
        "controller.gains[1][0]=0.5:1.3:5",
    ];
    let typed = all(&study(MIMO, &gains));
    let reread = all(&study(MIMO, &["steps=2000:2000:1", gains[0], gains[1]]));
    assert_eq!(typed.len(), 25);
    assert_same_points_with_leading_axis(&typed, &reread, &format!("{gains:?}"));
    // Point 0 is the file's gains of channel 2 ([0.5, 0.6]).
    assert_eq!(typed[0].values, vec![0.6, 0.5]);
    assert_eq!(typed[0].outcome, file.summary.behaviour);
    assert_eq!(typed[0].theta_hat_final, file.summary.theta_hat_final);
    let max = file
        .summary
        .max_abs_error
        .as_ref()
        .unwrap()
        .to_vec()
        .into_iter()
        .fold(0.0, f64::max);
    assert_eq!(typed[0].max_abs_error, Some(max));
    assert_eq!(study(MIMO, &gains).n_theta, 2);
}

/// A study over a per-channel field that is not a gain (channel 1's
/// disturbance, through the TOML table) and a gain: the same points for 1
/// and 2 threads, and the disturbance changes the runs.
#[test]
fn a_channel_study_does_not_depend_on_the_thread_count() {
    let st = study(
        MIMO,
        &[
            "disturbance[0].amplitude=0:2:3",
            "controller.gains[0][0]=0.6:1:3",
        ],
    );
    let a = pool(1).install(|| all(&st));
    let b = pool(2).install(|| all(&st));
    assert_eq!(a.len(), 9);
    assert_eq!(a, b);
    assert_ne!(a[0].rms_tail, a[8].rms_tail);
}

/// set_gains on a channel: what the file would refuse is refused, naming the
/// channel's field, and leaves the scenario as it was.
#[test]
fn channel_set_gains_refuses_what_the_file_refuses_and_changes_nothing() {
    let fel = MIMO.replacen("law = \"composite\"", "law = \"fel\"", 1);
    assert_ne!(fel, MIMO);
    let mut t = Target::Channels(Box::new(load(&fel)));
    let before = format!("{t:?}");
    let field = |e: dtfel::Error| match e {
        dtfel::Error::Invalid { field, reason } => (field.to_string(), reason),
        other => panic!("{other}"),
    };
    let (f, r) = field(t.set_gains(1, &[0.5, 0.6, 0.7]).unwrap_err());
    assert_eq!(f, "controller.gains[1]", "{r}");
    let (f, _) = field(t.set_gains(2, &[0.5, 0.6]).unwrap_err());
    assert_eq!(f, "controller.gains");
    // One channel's zeros are fine while the other learns; both are not.
    let mut z = t.clone();
    z.set_gains(0, &[0.0, 0.0]).unwrap();
    assert_eq!(z.gains(0), Some(&[0.0, 0.0][..]));
    let before_z = format!("{z:?}");
    let (f, r) = field(z.set_gains(1, &[0.0, 0.0]).unwrap_err());
    assert_eq!(f, "controller.gains");
    assert!(r.contains("all zero"), "{r}");
    assert_eq!(format!("{z:?}"), before_z);
    assert_eq!(format!("{t:?}"), before);
    // d = "spr" is re-derived from the new gains of the composite law.
    let mut c = Target::Channels(Box::new(load(MIMO)));
    let Target::Channels(s) = &c else {
        unreachable!()
    };
    let d0 = s.controller.d[1];
    c.set_gains(1, &[0.3, 0.9]).unwrap();
    let Target::Channels(s) = &c else {
        unreachable!()
    };
    assert_ne!(s.controller.d[1], d0);
    assert_eq!(s.controller.gains[1], vec![0.3, 0.9]);
}

/// Sweep and study points run without the Lyapunov monitor: the summary is
/// the same but for `lyapunov_increases`.
#[test]
fn a_channel_run_without_the_monitor_differs_only_in_the_monitor() {
    let s = load(MIMO);
    let with = run_channels(&s, &mut NoGeneralTrace).unwrap();
    let without = run_channels(&s, &mut GeneralSummaryOnly).unwrap();
    assert!(with.info.monitor);
    assert!(with.summary.lyapunov_increases.is_some());
    assert!(!without.info.monitor);
    let mut a = with.summary.clone();
    a.lyapunov_increases = None;
    assert_eq!(a, without.summary);
    assert_eq!(with.windows, without.windows);
    let w: &Vec<ErrorWindows> = &with.windows;
    assert_eq!(w.len(), 2);
}

/// A one-channel file with `n` RBF centres on `u(k-1)`.
fn rbf(n: usize) -> String {
    format!(
        r#"steps = 400
[plant]
order = 1
known = "-0.5*x1"
basis = [{{ rbf = {{ inputs = ["u1"], lo = [-1.0], hi = [1.0], n = [{n}], width = 0.5 }} }}]
theta = [{theta}]
[reference]
kind = "sine"
amplitude = 1.0
period = 100
[controller]
law = "composite"
gains = [0.8, 1.0]
d = "spr"
gamma = 0.1
leakage = 0.01
"#,
        theta = (0..n)
            .map(|i| format!("{}", 0.05 * (i as f64 + 1.0) / n as f64))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// More basis functions than the one-channel loop's 6 go to the loop with
/// channels (which takes 64): the family says so, and `order = n` gives the
/// trace and summary of `order = [n]`, bit for bit; 65 are refused naming
/// the basis.
#[test]
fn wide_one_channel_bases_run_in_the_channel_loop() {
    for n in [7, 20, 64] {
        let text = rbf(n);
        assert_eq!(scenario_family(&text), ScenarioFamily::Channels, "{n}");
        let listed = text.replacen("order = 1\n", "order = [1]\n", 1);
        assert_ne!(listed, text);
        let (mut a, mut b) = (Errors::default(), Errors::default());
        let ra = run_channels(&load(&text), &mut a).unwrap();
        let rb = run_channels(&load(&listed), &mut b).unwrap();
        assert_eq!(ra, rb, "{n}");
        assert_eq!(a.0, b.0, "{n}");
        assert_eq!(ra.summary.theta_hat_final.len(), n);
        assert_eq!(ra.summary.outcome, dtfel::sim::Outcome::Completed, "{n}");
        assert_ne!(ra.summary.behaviour, Behaviour::Undefined, "{n}");
        // The study counts the expanded functions.
        assert_eq!(study(&text, &["controller.gamma=0.1:0.2:2"]).n_theta, n);
    }
    assert_eq!(scenario_family(&rbf(6)), ScenarioFamily::NormalForm);
    let spec = ChannelScenarioSpec::from_toml_str(&rbf(65)).unwrap();
    let e = ChannelScenario::from_spec(&spec, &no_csv).unwrap_err();
    assert!(e.to_string().starts_with("plant.basis"), "{e}");
    assert!(e.to_string().contains("64"), "{e}");
}

/// Regression: a study counted a basis family as one function, so the study
/// of a one-channel file with five RBF centres had one `theta_hat` column
/// instead of five.
#[test]
fn a_study_counts_the_functions_a_basis_family_expands_to() {
    let text = rbf(5);
    assert_eq!(scenario_family(&text), ScenarioFamily::NormalForm);
    let st = study(&text, &["controller.gamma=0.1:0.2:2"]);
    assert_eq!(st.n_theta, 5);
    let points = all(&st);
    assert!(points.iter().all(|p| p.theta_hat_final.len() == 5));
    let shipped = include_str!("../../../../scenarios/rbf-drift.toml");
    assert_eq!(study(shipped, &["controller.gamma=0.1:0.2:2"]).n_theta, 5);
}
