//! Sweeps and studies allocate nothing per point (issue 16): each worker
//! builds its scenario copy and buffers once, and the region map classifies
//! a cell without the heap where floating point certifies it.
//!
//! The rule checked: going from an 11 x 11 to a 41 x 41 grid (121 to 1681
//! points, 11 to 41 grid rows) on a pool of two workers, the extra
//! allocations are at most `8 * (extra grid rows)`, nothing per point and
//! nothing more per worker (both grids set up the same two workers'
//! scratch), for
//!
//! - the simulations of a sweep (`sweep_target` less its exact regions): the
//!   rows are the axes' values and the few points on the lines where the
//!   gains are undefined (`d = paper` with `A + I` singular), whose error
//!   message is a string;
//! - a study of the two gains (`Study::run`): the same, plus exactly the two
//!   vectors each output row owns (`values`, `theta_hat_final`) per point;
//! - a study over fields that are not gains (`plant.theta[0]` and
//!   `controller.gamma` of S1, set in place by their typed setters): the same
//!   rule as the study of the gains;
//! - a study of a multi-channel normal-form plant's gains (channel 1's two
//!   taps of `mimo-normal-form`, `d = "paper"`) and of a discrete general
//!   plant's gains (one tap of each channel of `mimo-discrete`): the same rule
//!   (their runs' buffers are the worker's, `sim::channels::ChannelWork` and
//!   `sim::general::GeneralWork`).
//!
//! A counting global allocator (counting every thread: the points run on
//! rayon's workers), hence a test binary of its own with a single test (the
//! harness runs nothing else while it counts).

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use dtfel::gains::GridAxis;

use dtfel::sim::{OutcomeRules, Scenario, ScenarioSpec};
use dtfel::study::{Shard, Study, Target, Vary};

struct Counting;

static COUNT: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        COUNT.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        COUNT.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    COUNT.load(Ordering::Relaxed)
}

fn no_csv(_: &str, _: Option<&str>, _: Option<bool>) -> dtfel::Result<Vec<f64>> {
    Err(dtfel::Error::invalid("reference.file", "no files here"))
}

const S1: &str = include_str!("../../../scenarios/s1.toml");

/// S1 with fewer steps (the count does not depend on them: no_alloc_sim.rs).
fn s1_text() -> String {
    let mut t = dtfel::sim::parse_toml_table(S1).unwrap();
    t.insert("steps".into(), toml::Value::Integer(300));
    t.remove("output");
    t.to_string()
}

/// Allocations of a sweep of S1 over an `n x n` grid of the stable and
/// unstable region (points of every outcome; the grid lines `Kp = 1` and
/// `|Kd| = 1 + Kp` cross it).
fn sweep_allocations(n: usize) -> usize {
    let s =
        Scenario::from_spec(&ScenarioSpec::from_toml_str(&s1_text()).unwrap(), &no_csv).unwrap();
    let kp = GridAxis::new("kp", -1.2, 1.2, n).unwrap();
    let kd = GridAxis::new("kd", -2.4, 2.4, n).unwrap();
    let rules = OutcomeRules::default();
    let target = Target::Normal(Box::new(s));
    let before = allocations();
    let (map, _) =
        dtfel::sim::sweep::sweep_target(target, 0, &kp, &kd, &rules, Shard::ALL, &|_| {}).unwrap();
    let used = allocations() - before;
    assert_eq!(map.points.len(), n * n);
    assert!(map.regions.is_some());
    drop(map);
    used
}

/// Allocations of the exact regions alone of an `n x n` grid.
fn region_allocations(n: usize) -> usize {
    let kp = GridAxis::new("kp", -1.2, 1.2, n).unwrap();
    let kd = GridAxis::new("kd", -2.4, 2.4, n).unwrap();
    let before = allocations();
    let map = dtfel::sim::sweep::exact_regions(&kp, &kd, dtfel::gains::Feedthrough::Paper);
    let used = allocations() - before;
    drop(map);
    used
}

/// Allocations of a study of S1's two gains over an `n x n` grid.
fn study_allocations(n: usize) -> usize {
    let vary = [
        format!("controller.gains[1]=-2.4:2.4:{n}"),
        format!("controller.gains[0]=-1.2:1.2:{n}"),
    ];
    table_study_allocations(&s1_text(), &vary, n)
}

/// Allocations of a study of S1 over two fields that are not gains (the
/// plant's parameter and the adaptation gain: points of every outcome).
fn field_study_allocations(n: usize) -> usize {
    let vary = [
        format!("plant.theta[0]=-2:2:{n}"),
        format!("controller.gamma=0.01:3:{n}"),
    ];
    table_study_allocations(&s1_text(), &vary, n)
}

/// A shipped scenario at 300 steps, with `edit` applied to its table.
fn shipped(text: &str, edit: impl FnOnce(&mut toml::Table)) -> String {
    let mut t = dtfel::sim::parse_toml_table(text).unwrap();
    t.insert("steps".into(), toml::Value::Integer(300));
    edit(&mut t);
    t.to_string()
}

const MIMO_NORMAL_FORM: &str = include_str!("../../../scenarios/mimo-normal-form.toml");
const MIMO_DISCRETE: &str = include_str!("../../../scenarios/mimo-discrete.toml");

/// Allocations of a study of channel 1's two gains of the two-channel
/// normal-form scenario (with `d = "paper"`: `d = "spr"` designs `d` per point).
fn channel_study_allocations(n: usize) -> usize {
    let text = shipped(MIMO_NORMAL_FORM, |t| {
        let c = t.get_mut("controller").unwrap().as_table_mut().unwrap();
        c.insert("d".into(), toml::Value::String("paper".into()));
    });
    let vary = [
        format!("controller.gains[0][1]=-2.4:2.4:{n}"),
        format!("controller.gains[0][0]=-1.2:1.2:{n}"),
    ];
    table_study_allocations(&text, &vary, n)
}

/// Allocations of a study of the discrete two-channel plant's gains (one
/// tap a channel).
fn general_study_allocations(n: usize) -> usize {
    let text = shipped(MIMO_DISCRETE, |_| {});
    let vary = [
        format!("controller.gains[0][0]=0.1:1.9:{n}"),
        format!("controller.gains[1][0]=0.1:1.9:{n}"),
    ];
    table_study_allocations(&text, &vary, n)
}

/// Allocations of a study of `text` over the fields `vary` (`n x n` points).
fn table_study_allocations(text: &str, vary: &[String], n: usize) -> usize {
    let vary = vary
        .iter()
        .map(|v| Vary::parse("--vary", v).unwrap())
        .collect();
    let table = dtfel::sim::parse_toml_table(text).unwrap();
    let study = Study::new(table, vary, None, 0, 1e-2).unwrap();
    let before = allocations();
    let points = study.run(Shard::ALL, &no_csv, &|_| {}, &|| false).unwrap();
    let used = allocations() - before;
    assert_eq!(points.len(), n * n);
    drop(points);
    used
}

/// The allocations of a study over an `n x n` grid.
type Allocations = fn(usize) -> usize;

#[test]
fn sweep_and_study_points_allocate_nothing() {
    // The counter counts.
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(allocations() > before);
    drop(v);

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let studies: [(&str, Allocations); 4] = [
        ("study of the gains", study_allocations),
        (
            "study of plant.theta[0] and controller.gamma",
            field_study_allocations,
        ),
        (
            "study of a two-channel plant's gains",
            channel_study_allocations,
        ),
        (
            "study of a discrete plant's gains",
            general_study_allocations,
        ),
    ];
    let (small, large, counts) = pool.install(|| {
        // Warm up: once-per-process caches (rayon's, the library's).
        sweep_allocations(3);
        for (_, f) in &studies {
            f(3);
        }
        let counts: Vec<[usize; 2]> = studies.iter().map(|(_, f)| [f(11), f(41)]).collect();
        (
            [sweep_allocations(11), counts[0][0]],
            [sweep_allocations(41), counts[0][1]],
            counts,
        )
    });
    let (points, rows) = (41 * 41 - 11 * 11, 41 - 11);
    let regions = pool.install(|| [region_allocations(11), region_allocations(41)]);
    eprintln!("regions alone: {} then {}", regions[0], regions[1]);
    eprintln!(
        "sweep: {} then {} allocations ({:.2} per extra point); study: {} then {} ({:.2})",
        small[0],
        large[0],
        (large[0] as f64 - small[0] as f64) / points as f64,
        small[1],
        large[1],
        (large[1] as f64 - small[1] as f64) / points as f64,
    );
    let extra = |a: [usize; 2]| a[1].saturating_sub(a[0]);
    let (sweep, study) = ([small[0], large[0]], [small[1], large[1]]);
    assert!(
        extra(sweep) <= extra(regions) + 8 * rows,
        "sweep: {sweep:?} allocations with the regions' {regions:?}, for {points} more points"
    );
    for ((name, _), c) in studies.iter().zip(&counts) {
        eprintln!(
            "{name}: {} then {} ({:.2} per extra point)",
            c[0],
            c[1],
            (c[1] as f64 - c[0] as f64) / points as f64
        );
    }
    assert!(
        extra(study) <= 8 * rows + 2 * points,
        "study: {study:?} allocations for {points} more points"
    );
    for ((name, _), c) in studies.iter().zip(&counts) {
        assert!(
            extra(*c) <= 8 * rows + 2 * points,
            "{name}: {c:?} allocations for {points} more points"
        );
    }
}
