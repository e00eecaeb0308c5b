//! Gain regions in the (Kp, Kd) plane (Kp = K1, Kd = K2): grid classification
//! against areas computed here by an independent route, and grid-axis parsing.

use dtfel::Error;
use dtfel::gains::{ErrorModel, Feedthrough, GridAxis, RegionMap, classify_grid, classify_point};
use dtfel::passivity::{SprSettings, analyse};
use proptest::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

// ---------- the regions as predicates, written out here ----------

/// Jury for `z^2 + Kd z + Kp`: `|Kp| < 1`, `|Kd| < 1 + Kp`.
fn schur(kp: f64, kd: f64) -> bool {
    kp.abs() < 1.0 && kd.abs() < 1.0 + kp
}

/// The paper's (21)-(24) as printed.
fn paper(kp: f64, kd: f64) -> bool {
    let den = -kd + 1.0 + kp;
    if den == 0.0 {
        return false;
    }
    let c23 = -(2.0 * kp - kd) / (den * den) > 0.0;
    let c24 = -2.0 * (-3.0 * kd * kp - 4.0 * kp + 4.0 * kp * kp + kd * kd + kd) / (den * den * den)
        <= 0.0;
    kp + kd > -1.0 && kp - kd > -1.0 && c23 && c24
}

/// PR with the paper's d, by docs/theory.md's characterisation (checked against the
/// exact verdict point by point in `spec_facts::pr_iff_schur_and_24_and_kd_nonnegative`).
fn pr(kp: f64, kd: f64) -> bool {
    let den = -kd + 1.0 + kp;
    let c24 = -2.0 * (-3.0 * kd * kp - 4.0 * kp + 4.0 * kp * kp + kd * kd + kd) / (den * den * den)
        <= 0.0;
    schur(kp, kd) && c24 && kd >= 0.0
}

/// Area of `{(kp, kd) : pred}` in the box: for each of `nx` values of Kp the
/// length of the Kd-set is found by scanning `ny` points and bisecting every
/// change of the predicate to 1e-13; the lengths are integrated by the
/// trapezoidal rule. Independent of the library's classification.
fn area_by_lines(
    pred: impl Fn(f64, f64) -> bool,
    x: (f64, f64),
    y: (f64, f64),
    nx: usize,
    ny: usize,
) -> f64 {
    let length = |kp: f64| -> f64 {
        let dy = (y.1 - y.0) / (ny - 1) as f64;
        let mut total = 0.0;
        let mut prev_kd = y.0;
        let mut prev_in = pred(kp, y.0);
        let mut start = if prev_in { Some(y.0) } else { None };
        for j in 1..ny {
            let kd = y.0 + dy * j as f64;
            let inside = pred(kp, kd);
            if inside != prev_in {
                let (mut lo, mut hi) = (prev_kd, kd);
                while hi - lo > 1e-13 {
                    let mid = 0.5 * (lo + hi);
                    if pred(kp, mid) == prev_in {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                let edge = 0.5 * (lo + hi);
                if inside {
                    start = Some(edge);
                } else {
                    total += edge - start.take().unwrap();
                }
            }
            prev_in = inside;
            prev_kd = kd;
        }
        if let Some(s) = start {
            total += y.1 - s;
        }
        total
    };
    let dx = (x.1 - x.0) / (nx - 1) as f64;
    (0..nx)
        .map(|i| {
            let w = if i == 0 || i == nx - 1 { 0.5 } else { 1.0 };
            w * length(x.0 + dx * i as f64)
        })
        .sum::<f64>()
        * dx
}

/// Number of cells of a class that touch a cell not of the class (4-neighbours)
/// or the edge of the grid: the cells the region boundary can pass through.
fn boundary_cells(map: &RegionMap, class: impl Fn(dtfel::gains::RegionCell) -> bool) -> usize {
    let (nx, ny) = (map.kp.len(), map.kd.len());
    let mut count = 0;
    for j in 0..ny {
        for i in 0..nx {
            let c = class(map.cell(i, j));
            let mut edge = i == 0 || j == 0 || i + 1 == nx || j + 1 == ny;
            for (di, dj) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
                let (a, b) = (i as i64 + di, j as i64 + dj);
                if a >= 0
                    && b >= 0
                    && (a as usize) < nx
                    && (b as usize) < ny
                    && class(map.cell(a as usize, b as usize)) != c
                {
                    edge = true;
                }
            }
            if edge && c {
                count += 1;
            }
        }
    }
    count
}

const BOX_KP: (f64, f64) = (-1.5, 1.5);
const BOX_KD: (f64, f64) = (-2.5, 2.5);

fn paper_map(n: usize) -> RegionMap {
    let kp = GridAxis::new("kp", BOX_KP.0, BOX_KP.1, n).unwrap();
    let kd = GridAxis::new("kd", BOX_KD.0, BOX_KD.1, n).unwrap();
    classify_grid(
        &kp,
        &kd,
        Feedthrough::Paper,
        &SprSettings::default(),
        &|_| {},
    )
}

#[test]
fn region_areas_match_independent_integration() {
    let n = 401;
    let map = paper_map(n);
    let counts = map.counts();
    assert_eq!(counts.points, n * n);
    let (hx, hy) = (
        (BOX_KP.1 - BOX_KP.0) / (n - 1) as f64,
        (BOX_KD.1 - BOX_KD.0) / (n - 1) as f64,
    );
    assert!((map.area(1) - hx * hy).abs() < 1e-15);

    // The box contains every region: no member on the outer rows/columns.
    for j in 0..n {
        for i in 0..n {
            if i == 0 || j == 0 || i == n - 1 || j == n - 1 {
                let c = map.cell(i, j);
                assert!(
                    !c.schur && !c.paper && !c.pr && !c.spr,
                    "region touches the box at ({i}, {j})"
                );
            }
        }
    }
    // Independent reference areas.
    const NX: usize = 3001;
    let a_schur = area_by_lines(schur, BOX_KP, BOX_KD, NX, 1001);
    let a_paper = area_by_lines(paper, BOX_KP, BOX_KD, NX, 1001);
    let a_pr = area_by_lines(pr, BOX_KP, BOX_KD, NX, 1001);
    // The Schur triangle (-1, 0), (1, 2), (1, -2) by the shoelace formula.
    let tri = [(-1.0, 0.0), (1.0, 2.0), (1.0, -2.0)];
    let shoelace = 0.5
        * (0..3)
            .map(|k| {
                let (p, q) = (tri[k], tri[(k + 1) % 3]);
                p.0 * q.1 - q.0 * p.1
            })
            .sum::<f64>()
            .abs();
    // The trapezoidal rule is off by at most (jump of the length) * dKp at each
    // discontinuity of the length in Kp (the Schur edge Kp = 1: a jump of 4).
    let ref_err = 2.0 * 4.0 * (BOX_KP.1 - BOX_KP.0) / (NX - 1) as f64;
    assert!(
        (a_schur - shoelace).abs() <= ref_err,
        "Schur by lines {a_schur} vs triangle {shoelace}"
    );

    // Grid areas: a pixel count is off by at most the cells the boundary passes
    // through, i.e. the class's boundary cells (inside) plus as many outside;
    // twice the inside boundary cells times the cell area bounds the error.
    let cell = hx * hy;
    let report = |name: &str, count: usize, reference: f64, boundary: usize| {
        let area = map.area(count);
        let tol = 2.0 * boundary as f64 * cell + ref_err;
        eprintln!(
            "{name}: grid area {area:.4} ({count} points), reference {reference:.4}, tolerance {tol:.4}"
        );
        assert!(
            (area - reference).abs() <= tol,
            "{name}: grid {area} vs reference {reference} (tol {tol})"
        );
    };
    report(
        "Schur",
        counts.schur,
        a_schur,
        boundary_cells(&map, |c| c.schur),
    );
    report(
        "paper (21)-(24)",
        counts.paper,
        a_paper,
        boundary_cells(&map, |c| c.paper),
    );
    report(
        "PR (exact)",
        counts.pr,
        a_pr,
        boundary_cells(&map, |c| c.pr),
    );

    // docs/theory.md claims: area 4, "about 1.14", "about 0.81". Only the Schur
    // length jumps (at Kp = 1); the other two lengths vanish at the ends of
    // their Kp-ranges, so their references are far more accurate than ref_err
    // (1.1375 and 0.8042). "About" is taken as one unit in the last digit:
    // 0.8042 is 0.80, not 0.81, to two decimals (a 401-point grid count gives
    // 0.808, which is where 0.81 comes from).
    eprintln!("reference areas: Schur {a_schur:.5}, paper {a_paper:.5}, PR {a_pr:.5}");
    assert!((a_schur - 4.0).abs() <= ref_err);
    assert!((a_paper - 1.14).abs() < 0.01, "paper region area {a_paper}");
    assert!((a_pr - 0.81).abs() < 0.01, "PR region area {a_pr}");
    assert!(a_pr < a_paper && a_paper < a_schur);

    // With the paper's d nothing is SPR (H(-1) = 0).
    assert_eq!(counts.spr, 0);
    // PR inside Schur, and inside the paper's region up to boundary cells.
    let mut pr_outside_paper = 0;
    for j in 0..n {
        for i in 0..n {
            let c = map.cell(i, j);
            assert!(
                !c.pr || c.schur,
                "PR but not Schur at ({}, {})",
                map.kp[i],
                map.kd[j]
            );
            if c.pr && !c.paper {
                pr_outside_paper += 1;
                let near_paper =
                    [(0i64, 1i64), (0, -1), (1, 0), (-1, 0)]
                        .iter()
                        .any(|&(di, dj)| {
                            map.cell((i as i64 + di) as usize, (j as i64 + dj) as usize)
                                .paper
                        });
                assert!(
                    near_paper,
                    "PR far outside the paper region at ({}, {})",
                    map.kp[i], map.kd[j]
                );
            }
        }
    }
    eprintln!("PR points outside the paper region: {pr_outside_paper}");
    // Every grid cell agrees with the predicates written here, except on a
    // boundary (within one grid step of a change).
    for j in 1..n - 1 {
        for i in 1..n - 1 {
            let (kp, kd) = (map.kp[i], map.kd[j]);
            let c = map.cell(i, j);
            // (The predicates here round; a grid point exactly on a boundary,
            // such as (0.9, -1.9) on Kd = -(1 + Kp), is decided exactly by the
            // library and may differ from them: only points whose four
            // neighbours agree are compared.)
            let stable_near = |f: fn(f64, f64) -> bool| {
                [(hx, 0.0), (-hx, 0.0), (0.0, hy), (0.0, -hy)]
                    .iter()
                    .all(|&(dx, dy)| f(kp + dx, kd + dy) == f(kp, kd))
            };
            if stable_near(schur) {
                assert_eq!(c.schur, schur(kp, kd), "Schur at ({kp}, {kd})");
            }
            if stable_near(paper) {
                assert_eq!(c.paper, paper(kp, kd), "paper at ({kp}, {kd})");
            }
            if stable_near(pr) {
                assert_eq!(c.pr, pr(kp, kd), "PR at ({kp}, {kd})");
            }
        }
    }
}

#[test]
fn grid_cells_agree_with_single_point_analysis() {
    let map = paper_map(41);
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    for j in (0..41).step_by(3) {
        for i in (0..41).step_by(2) {
            let (kp, kd) = (map.kp[i], map.kd[j]);
            let c = map.cell(i, j);
            let model = ErrorModel::new(&[kp, kd]).unwrap();
            assert_eq!(c.schur, model.is_schur());
            assert_eq!(c.paper, model.paper_conditions().unwrap().all());
            match model.analyse(Feedthrough::Paper, &settings) {
                Ok(a) => {
                    assert!(c.d_defined);
                    assert_eq!(c.pr, a.verdict.positive_real, "({kp}, {kd})");
                    assert_eq!(c.spr, a.verdict.strictly_positive_real);
                }
                Err(Error::SingularFeedthrough) => assert!(!c.d_defined && !c.pr),
                Err(e) => {
                    // Poles on the circle: not PR with these gains either way.
                    assert!(!c.pr, "({kp}, {kd}): {e}");
                }
            }
        }
    }
}

/// A point of the Schur triangle `|Kp| < 1`, `|Kd| < 1 + Kp` from `u, v` in
/// `[0, 1)`, uniform over its area; with `edge > 0`, pushed within
/// `10^-edge` (relative) of the edges `|Kd| = 1 + Kp`, and with `corner >
/// 0`, `Kp` within `10^-corner` of 1 (poles near the circle, the double
/// poles at the corners `(1, +-2)`).
fn schur_point(u: f64, v: f64, edge: i32, corner: i32) -> (f64, f64) {
    let mut kp = -1.0 + 2.0 * u.sqrt();
    if corner > 0 {
        kp = 1.0 - 10f64.powi(-corner) * (0.5 + u);
    }
    let w = 1.0 + kp;
    let mut kd = w * (2.0 * v - 1.0);
    if edge > 0 {
        kd = (2.0 * v - 1.0).signum() * w * (1.0 - 10f64.powi(-edge) * (0.5 + v));
    }
    (kp, kd)
}

fn choice_of(i: usize, value: f64) -> Feedthrough {
    match i {
        0 => Feedthrough::Paper,
        1 => Feedthrough::Spr { margin: 0.1 },
        // d = d* exactly: min Re H = 0, the tolerance decides.
        2 => Feedthrough::Spr { margin: 0.0 },
        3 => Feedthrough::Value(value),
        _ => Feedthrough::Value(0.0),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// A grid cell's PR/SPR flags are `analyse`'s on `H = G + d`, for every
    /// feedthrough choice, inside the Schur triangle and near its edges and
    /// corners (where `d = d*` or the paper's `d` put `min Re H` at zero).
    #[test]
    fn grid_point_flags_equal_analyse(
        u in 0.0f64..1.0, v in 0.0f64..1.0, edge in 0i32..=12, corner in 0i32..=10,
        which in 0usize..5, value in -2.0f64..4.0,
    ) {
        let settings = SprSettings { certificate: false, ..SprSettings::default() };
        let edge = if edge > 6 { edge - 6 } else { 0 };
        let corner = if corner > 6 { corner - 4 } else { 0 };
        let (kp, kd) = schur_point(u, v, edge, corner);
        let choice = choice_of(which, value);
        let cell = classify_point(kp, kd, choice, &settings);
        let model = ErrorModel::new(&[kp, kd]).unwrap();
        prop_assert_eq!(cell.schur, schur(kp, kd));
        match model.feedthrough(choice) {
            Ok(d) => {
                prop_assert!(cell.d_defined || !cell.schur);
                match analyse(&model.transfer_function(d), &settings) {
                    Ok(verdict) => {
                        prop_assert_eq!(cell.pr, verdict.positive_real,
                            "PR at ({}, {}) with {:?}: {:?}", kp, kd, choice, verdict);
                        prop_assert_eq!(cell.spr, verdict.strictly_positive_real,
                            "SPR at ({}, {}) with {:?}: {:?}", kp, kd, choice, verdict);
                    }
                    Err(_) => prop_assert!(!cell.pr && !cell.spr),
                }
            }
            Err(_) => prop_assert!(!cell.pr && !cell.spr),
        }
    }
}

#[test]
fn grid_flags_equal_analyse_on_a_grid_with_every_choice() {
    // The whole box (inside and outside the triangle), 61 x 61, each choice.
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let kp = GridAxis::new("kp", BOX_KP.0, BOX_KP.1, 61).unwrap();
    let kd = GridAxis::new("kd", BOX_KD.0, BOX_KD.1, 61).unwrap();
    for which in 0..5 {
        let choice = choice_of(which, 0.7);
        let map = classify_grid(&kp, &kd, choice, &settings, &|_| {});
        for j in 0..61 {
            for i in 0..61 {
                let (kpv, kdv) = (map.kp[i], map.kd[j]);
                let c = map.cell(i, j);
                let model = ErrorModel::new(&[kpv, kdv]).unwrap();
                let verdict = model
                    .feedthrough(choice)
                    .and_then(|d| analyse(&model.transfer_function(d), &settings));
                match verdict {
                    Ok(v) => {
                        assert_eq!(c.pr, v.positive_real, "({kpv}, {kdv}) {choice:?}");
                        assert_eq!(c.spr, v.strictly_positive_real, "({kpv}, {kdv}) {choice:?}");
                    }
                    Err(_) => assert!(!c.pr && !c.spr, "({kpv}, {kdv}) {choice:?}"),
                }
            }
        }
    }
}

#[test]
fn spr_feedthrough_makes_every_schur_point_spr() {
    // d = d* + margin: SPR exactly on the Schur region (docs/theory.md).
    let kp = GridAxis::new("kp", BOX_KP.0, BOX_KP.1, 121).unwrap();
    let kd = GridAxis::new("kd", BOX_KD.0, BOX_KD.1, 121).unwrap();
    let rows = AtomicUsize::new(0);
    let map = classify_grid(
        &kp,
        &kd,
        Feedthrough::Spr { margin: 0.1 },
        &SprSettings::default(),
        &|r| {
            rows.fetch_max(r, Ordering::Relaxed);
        },
    );
    assert_eq!(
        rows.load(Ordering::Relaxed),
        121,
        "progress reaches the number of rows"
    );
    let c = map.counts();
    assert!(c.schur > 0);
    assert_eq!(c.spr, c.schur);
    assert_eq!(c.pr, c.schur);
    for cell in &map.cells {
        assert_eq!(cell.spr, cell.schur);
    }
    // A strictly proper H (d = 0) is never PR, except H = 0 at Kp = Kd = 0
    // (a grid point here).
    let map = classify_grid(
        &kp,
        &kd,
        Feedthrough::Value(0.0),
        &SprSettings::default(),
        &|_| {},
    );
    assert_eq!(map.counts().spr, 0);
    for j in 0..121 {
        for i in 0..121 {
            if map.cell(i, j).pr {
                assert_eq!((map.kp[i], map.kd[j]), (0.0, 0.0));
            }
        }
    }
    assert_eq!(map.counts().pr, 1);
}

#[test]
fn region_boundary_point_classification() {
    // Just below the PR region's straight edge Kd = 0 (H(1) < 0) and just
    // above it (where (24) holds), by the exact verdict.
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let pr_exact = |kp: f64, kd: f64| {
        let m = ErrorModel::new(&[kp, kd]).unwrap();
        let h = m.transfer_function(m.paper_feedthrough().unwrap());
        analyse(&h, &settings).unwrap().positive_real
    };
    for kp in [0.1, 0.3, 0.5] {
        // Kd slightly negative: H(1) < 0, not PR.
        assert!(!pr_exact(kp, -1e-4), "Kp {kp}, Kd -1e-4");
        if pr(kp, 1e-4) {
            assert!(pr_exact(kp, 1e-4), "Kp {kp}, Kd 1e-4");
        }
    }
}

// ---------- GridAxis ----------

#[test]
fn grid_axis_parses_valid_ranges() {
    let a = GridAxis::parse("--kp", "-1:1:201").unwrap();
    assert_eq!((a.lo, a.hi, a.n), (-1.0, 1.0, 201));
    let v = a.values();
    assert_eq!(v.len(), 201);
    assert_eq!(v[0], -1.0);
    assert_eq!(v[200], 1.0);
    assert!((v[100]).abs() < 1e-15);
    assert!((a.step() - 0.01).abs() < 1e-15);
    let one = GridAxis::parse("--kd", " 0.5 : 0.5 : 1 ").unwrap();
    assert_eq!(one.values(), vec![0.5]);
    assert_eq!(one.step(), 0.0);
}

#[test]
fn grid_axis_rejects_malformed_ranges() {
    for bad in [
        "",
        "1",
        "1:2",
        "1:2:3:4",
        "a:1:3",
        "1:b:3",
        "1:2:x",
        "1:2:0",
        "2:1:5",
        "1:2:1",
        "nan:1:3",
        "1:inf:3",
        "-inf:1:3",
        "1:2:-3",
        "1:2:2.5",
        "::",
        "1:2:1000000",
    ] {
        match GridAxis::parse("--kp", bad) {
            Err(Error::Invalid { field, .. }) => assert_eq!(field, "--kp", "'{bad}'"),
            other => panic!("'{bad}' gave {other:?}"),
        }
    }
    assert!(GridAxis::new("kd", 0.0, 1.0, 0).is_err());
    assert!(GridAxis::new("kd", f64::NAN, 1.0, 3).is_err());
}
