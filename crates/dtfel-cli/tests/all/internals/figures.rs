//! src/figures.rs

use dtfel_cli::test_support::figures::*;
use dtfel_cli::test_support::output::OutputError;
use plotters::coord::ranged1d::Ranged;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

const PNG_SIG: &[u8] = b"\x89PNG\r\n\x1a\n";

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.starts_with(PNG_SIG), "not a PNG");
    let be = |o: usize| u32::from_be_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    (be(16), be(20))
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1).max(1) as f64)
        .collect()
}

/// Nested ellipses plus one overlapping, non-nested layer.
fn region(n: usize) -> RegionFigure {
    let kp = linspace(0.0, 2.0, n);
    let kd = linspace(-1.0, 1.0, n);
    let mut layers = vec![];
    let specs: [(&str, f64, Rgb); 4] = [
        ("Schur stable", 0.9, (31, 119, 180)),
        ("paper conditions", 0.7, (44, 160, 44)),
        ("PR", 0.5, (255, 127, 14)),
        ("SPR", 0.3, (214, 39, 40)),
    ];
    for (name, r, color) in specs {
        let mut inside = Vec::with_capacity(n * n);
        for &d in &kd {
            for &p in &kp {
                inside.push(((p - 1.0) / 1.0).powi(2) + (d / 0.9).powi(2) < r * r);
            }
        }
        layers.push(RegionLayer {
            outline_only: false,
            name: name.into(),
            inside,
            color,
        });
    }
    let mut inside = Vec::with_capacity(n * n);
    for &d in &kd {
        for &p in &kp {
            inside.push(p > 1.2 && d > 0.1 && d < 0.7);
        }
    }
    layers.push(RegionLayer {
        outline_only: false,
        name: "other (not nested)".into(),
        inside,
        color: (148, 103, 189),
    });
    RegionFigure {
        kp,
        kd,
        layers,
        markers: vec![
            Marker {
                kp: 1.0,
                kd: 0.0,
                label: "paper gains".into(),
            },
            Marker {
                kp: 1.6,
                kd: -0.5,
                label: "K*".into(),
            },
            Marker {
                kp: 99.0,
                kd: 0.0,
                label: "outside".into(),
            },
        ],
        title: "Gain regions (Kp, Kd)".into(),
        x_label: "Kp".into(),
        y_label: "Kd".into(),
    }
}

fn series(name: &str, x: Vec<f64>, y: Vec<f64>) -> Series {
    Series {
        name: name.into(),
        x,
        y,
        ..Default::default()
    }
}

fn time_series(n: usize) -> TimeSeriesFigure {
    let k: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let xd: Vec<f64> = k
        .iter()
        .map(|&k| (k / 100.0 * std::f64::consts::TAU).sin())
        .collect();
    let mut y: Vec<f64> = k
        .iter()
        .map(|&k| 0.9 * ((k - 3.0) / 100.0 * std::f64::consts::TAU).sin())
        .collect();
    y[n / 3] = f64::NAN;
    y[n / 2] = f64::INFINITY;
    let e: Vec<f64> = xd.iter().zip(&y).map(|(a, b)| a - b).collect();
    let blow: Vec<f64> = k
        .iter()
        .map(|&k| (1.0 + k / n as f64 * 69.0).exp() * if k < 10.0 { -0.5 } else { 1.0 })
        .collect();
    let v: Vec<f64> = k
        .iter()
        .map(|&k| (-(k / n as f64) * 20.0).exp() - 1e-3)
        .collect();
    TimeSeriesFigure {
        title: "S1: tracking with a pulse disturbance".into(),
        panels: vec![
            Panel {
                y_label: "output".into(),
                series: vec![
                    Series {
                        style: LineStyle::Dashed,
                        color: Some((0, 0, 0)),
                        ..series("xd (reference)", k.clone(), xd)
                    },
                    series("y", k.clone(), y),
                ],
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "error".into(),
                series: vec![
                    series("e", k.clone(), e),
                    series("constant", k.clone(), vec![0.25; n]),
                    series("empty", vec![], vec![]),
                ],
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "V (log)".into(),
                series: vec![series("V", k.clone(), v)],
                y_scale: YScale::Log,
            },
            Panel {
                y_label: "u (symlog)".into(),
                series: vec![series("u blow-up", k.clone(), blow)],
                y_scale: YScale::SymLog,
            },
        ],
        shaded: vec![(n as f64 * 0.4, n as f64 * 0.45)],
        shaded_label: "disturbance".into(),
        x_label: String::new(),
        width: 1000,
        height: 900,
    }
}

#[test]
fn region_writes_svg_and_png() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("regions");
    region_figure(&base, &region(60)).unwrap();
    assert_eq!(names(d.path()), ["regions.png", "regions.svg"]);
    let svg = fs::read_to_string(d.path().join("regions.svg")).unwrap();
    for t in [
        "Gain regions (Kp, Kd)",
        "Schur stable",
        "paper conditions",
        "SPR",
        "paper gains",
        "Kp",
        "Kd",
    ] {
        assert!(svg.contains(t), "SVG lacks {t:?}");
    }
    assert!(!svg.contains(">outside<"));
    let png = fs::read(d.path().join("regions.png")).unwrap();
    assert_eq!(png_size(&png), (1200, 800));
}

#[test]
fn region_sized_and_single_point_grid() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("one");
    let fig = RegionFigure {
        kp: vec![0.5],
        kd: vec![1.0],
        layers: vec![RegionLayer {
            outline_only: false,
            name: "only".into(),
            inside: vec![true],
            color: (10, 200, 10),
        }],
        title: "single <cell> & co".into(),
        ..Default::default()
    };
    region_figure_sized(&base, &fig, (640, 480)).unwrap();
    let png = fs::read(d.path().join("one.png")).unwrap();
    assert_eq!(png_size(&png), (640, 480));
    let svg = fs::read_to_string(d.path().join("one.svg")).unwrap();
    assert!(svg.contains("single &lt;cell&gt; &amp; co"));
}

#[test]
fn region_large_grid_is_fast_and_small() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("big");
    let fig = region(1000);
    let t = Instant::now();
    region_figure(&base, &fig).unwrap();
    let dt = t.elapsed();
    let svg_len = fs::metadata(d.path().join("big.svg")).unwrap().len();
    let png_len = fs::metadata(d.path().join("big.png")).unwrap().len();
    eprintln!("1000x1000 region figure: {dt:?}, svg {svg_len} B, png {png_len} B");
    assert!(svg_len < 3_000_000, "svg {svg_len} bytes");
}

#[test]
fn region_rejects_bad_input_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let mut fig = region(10);
    fig.layers[1].inside.pop();
    let err = region_figure(&d.path().join("r"), &fig).unwrap_err();
    assert!(err.downcast_ref::<OutputError>().is_some());
    assert!(err.to_string().contains("paper conditions"), "{err}");
    let mut fig = region(10);
    fig.kp[3] = fig.kp[2];
    assert!(region_figure(&d.path().join("r"), &fig).is_err());
    let mut fig = region(10);
    fig.kd.clear();
    assert!(region_figure(&d.path().join("r"), &fig).is_err());
    assert!(names(d.path()).is_empty());
}

/// The map's SVG and PNG are written side by side: when either cannot
/// be put in place (a folder holds its name), the other is not left
/// behind either, nor any temporary.
#[test]
fn region_pair_written_side_by_side_is_both_or_neither() {
    for blocked in ["png", "svg"] {
        let d = tempfile::tempdir().unwrap();
        let base = d.path().join("map");
        let dir = d.path().join(format!("map.{blocked}"));
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("keep"), b"x").unwrap();
        assert!(region_figure(&base, &region(30)).is_err(), "{blocked}");
        assert_eq!(names(d.path()), vec![format!("map.{blocked}")], "{blocked}");
    }
}

#[test]
fn missing_directory_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("absent").join("fig");
    let err = region_figure(&base, &region(8)).unwrap_err();
    assert!(dtfel_cli::test_support::output::is_output_error(&err));
    let err = time_series_figure(&base, &time_series(50)).unwrap_err();
    assert!(err.downcast_ref::<OutputError>().is_some());
    assert!(names(d.path()).is_empty());
}

/// fig4's symlog axes were labelled like linear ones, and the shaded
/// disturbance window had no legend entry.
#[test]
fn symlog_axes_say_so_and_the_shaded_window_is_in_the_legend() {
    let panel = |label: &str, y_scale| Panel {
        y_label: label.into(),
        series: vec![series("y", vec![0.0, 1.0, 2.0], vec![-5.0, 0.0, 1e30])],
        y_scale,
    };
    assert_eq!(
        axis_title(&panel("error e", YScale::SymLog)),
        "error e (symlog)"
    );
    assert_eq!(
        axis_title(&panel("u (symlog)", YScale::SymLog)),
        "u (symlog)"
    );
    assert_eq!(axis_title(&panel("V", YScale::Log)), "V (log scale)");
    assert_eq!(axis_title(&panel("error e", YScale::Linear)), "error e");
    let d = tempfile::tempdir().unwrap();
    let mut fig = TimeSeriesFigure {
        title: "t".into(),
        panels: vec![
            panel("first", YScale::SymLog),
            panel("second", YScale::Linear),
        ],
        shaded: vec![(0.5, 1.5)],
        shaded_label: "disturbance on".into(),
        ..TimeSeriesFigure::default()
    };
    time_series_figure(&d.path().join("a"), &fig).unwrap();
    let svg = fs::read_to_string(d.path().join("a.svg")).unwrap();
    assert!(svg.contains(">\nfirst (symlog)\n<"), "no symlog title");
    assert!(svg.contains(">\nsecond\n<"));
    assert_eq!(svg.matches(">\ndisturbance on\n<").count(), 1);
    // A window outside the plotted range is not drawn, so not listed.
    fig.shaded = vec![(10.0, 20.0)];
    time_series_figure(&d.path().join("b"), &fig).unwrap();
    let svg = fs::read_to_string(d.path().join("b.svg")).unwrap();
    assert!(!svg.contains("disturbance on"));
}

/// The first `<text>` element's font size (the title's).
fn title_font_size(svg: &str) -> f64 {
    let t = &svg[svg.find("<text").unwrap()..];
    let a = t.find("font-size=\"").unwrap() + "font-size=\"".len();
    t[a..a + t[a..].find('"').unwrap()].parse().unwrap()
}

/// The arm's figure had a title wider than the figure (cut at both
/// edges) and a panel of eight legend entries of which five were drawn.
#[test]
fn long_titles_shrink_and_crowded_legends_drop_nothing_silently() {
    let d = tempfile::tempdir().unwrap();
    let many = |n: usize| Panel {
        y_label: "estimates".into(),
        series: (0..n)
            .map(|i| series(&format!("entry{i:02}"), vec![0.0, 1.0], vec![0.0, i as f64]))
            .collect(),
        y_scale: YScale::Linear,
    };
    let short = TimeSeriesFigure {
        title: "short".into(),
        panels: vec![many(1)],
        ..TimeSeriesFigure::default()
    };
    time_series_figure(&d.path().join("short"), &short).unwrap();
    let long = TimeSeriesFigure {
        title: "a title of many words ".repeat(8),
        // Four panels, one with eight entries: the arm's layout.
        panels: vec![many(1), many(2), many(8), many(2)],
        x_label: "t (s)".into(),
        ..TimeSeriesFigure::default()
    };
    time_series_figure(&d.path().join("long"), &long).unwrap();
    let svg_short = fs::read_to_string(d.path().join("short.svg")).unwrap();
    let svg_long = fs::read_to_string(d.path().join("long.svg")).unwrap();
    assert!(title_font_size(&svg_long) < 0.7 * title_font_size(&svg_short));
    for i in 0..8 {
        assert!(
            svg_long.contains(&format!(">\nentry{i:02}\n<")),
            "entry{i:02} not drawn"
        );
    }
    assert!(svg_long.contains(">\nt (s)\n<"), "x axis title");
    assert!(svg_short.contains(">\nk\n<"), "default x axis title");
    assert!(!svg_long.contains(" more\n<"));

    // Far more entries than any spacing fits: the last row says how many are left out.
    let crowded = TimeSeriesFigure {
        title: "crowded".into(),
        panels: vec![many(60)],
        ..TimeSeriesFigure::default()
    };
    time_series_figure(&d.path().join("crowded"), &crowded).unwrap();
    let svg = fs::read_to_string(d.path().join("crowded.svg")).unwrap();
    let drawn = (0..60)
        .filter(|i| svg.contains(&format!(">\nentry{i:02}\n<")))
        .count();
    assert!(drawn > 20, "{drawn} entries drawn");
    assert!(
        svg.contains(&format!(">\n+{} more\n<", 60 - drawn)),
        "no '+N more' row for {} entries left out",
        60 - drawn
    );
}

#[test]
fn failed_png_leaves_no_svg() {
    let d = tempfile::tempdir().unwrap();
    fs::create_dir(d.path().join("fig.png")).unwrap();
    assert!(time_series_figure(&d.path().join("fig"), &time_series(50)).is_err());
    assert_eq!(names(d.path()), ["fig.png"]);
    assert!(d.path().join("fig.png").is_dir());
}

#[test]
fn time_series_writes_both_and_decimates() {
    let d = tempfile::tempdir().unwrap();
    let base = d.path().join("plot");
    let t = Instant::now();
    time_series_figure(&base, &time_series(100_000)).unwrap();
    let dt = t.elapsed();
    assert_eq!(names(d.path()), ["plot.png", "plot.svg"]);
    let svg = fs::read_to_string(d.path().join("plot.svg")).unwrap();
    for s in [
        "S1: tracking with a pulse disturbance",
        "xd (reference)",
        "u blow-up",
        "V (log)",
        "1e30",
    ] {
        assert!(svg.contains(s), "SVG lacks {s:?}");
    }
    eprintln!(
        "time series 4 panels x 1e5 points: {dt:?}, svg {} B",
        svg.len()
    );
    assert!(svg.len() < 1_500_000, "svg {} bytes", svg.len());
    let png = fs::read(d.path().join("plot.png")).unwrap();
    assert_eq!(png_size(&png), (1000, 900));
}

#[test]
fn time_series_degenerate_inputs() {
    let d = tempfile::tempdir().unwrap();
    let fig = TimeSeriesFigure {
        title: "degenerate".into(),
        panels: vec![
            Panel {
                y_label: "empty".into(),
                ..Default::default()
            },
            Panel {
                y_label: "all nan".into(),
                series: vec![series("nan", vec![0.0, 1.0], vec![f64::NAN; 2])],
                y_scale: YScale::SymLog,
            },
            Panel {
                y_label: "log of nonpositive".into(),
                series: vec![series("neg", vec![0.0, 1.0, 2.0], vec![-1.0, 0.0, 5.0])],
                y_scale: YScale::Log,
            },
            Panel {
                y_label: "one point".into(),
                series: vec![series("pt", vec![3.0], vec![0.0])],
                y_scale: YScale::Linear,
            },
        ],
        shaded: vec![(f64::NAN, 1.0), (5.0, -5.0), (100.0, 200.0)],
        shaded_label: "disturbance".into(),
        x_label: String::new(),
        width: 0,
        height: 0,
    };
    time_series_figure(&d.path().join("deg"), &fig).unwrap();
    let png = fs::read(d.path().join("deg.png")).unwrap();
    assert_eq!(png_size(&png), DEFAULT_SIZE);

    let bad = TimeSeriesFigure {
        panels: vec![Panel {
            series: vec![series("mismatch", vec![0.0, 1.0], vec![1.0])],
            ..Default::default()
        }],
        ..Default::default()
    };
    assert!(time_series_figure(&d.path().join("bad"), &bad).is_err());
    let none = TimeSeriesFigure::default();
    assert!(time_series_figure(&d.path().join("none"), &none).is_err());
    let huge = TimeSeriesFigure {
        width: 100_000,
        ..time_series(10)
    };
    assert!(time_series_figure(&d.path().join("huge"), &huge).is_err());
    assert_eq!(names(d.path()), ["deg.png", "deg.svg"]);
}

#[test]
fn suffix_is_appended() {
    assert_eq!(
        with_suffix(Path::new("out/fig3.v2"), "svg"),
        PathBuf::from("out/fig3.v2.svg")
    );
}

#[test]
fn tick_labels() {
    assert_eq!(fmt_tick(0.0), "0");
    assert_eq!(fmt_tick(0.25), "0.25");
    assert_eq!(fmt_tick(0.1 + 0.2), "0.3");
    assert_eq!(fmt_tick(120.0), "120");
    assert_eq!(fmt_tick(-1.5), "-1.5");
    assert_eq!(fmt_tick(1e30), "1e30");
    assert_eq!(fmt_tick(-2.5e-4), "-2.5e-4");
    assert_eq!(fmt_tick(12345.0), "12345");
    assert_eq!(fmt_tick(f64::NAN), "");
}

#[test]
fn ticks_per_scale() {
    let t = nice_ticks(0.0, 1.0, 6);
    assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
    assert!(nice_ticks(-3.7, 12.2, 8).len() <= 8);
    assert!(nice_ticks(1.0, 1.0, 5).len() == 1);

    let sym = YAxis {
        scale: YScale::SymLog,
        lo: fwd(YScale::SymLog, -1.0),
        hi: fwd(YScale::SymLog, 1e30),
    };
    let t = sym.ticks(8);
    assert_eq!(t, vec![0.0, 1e10, 1e20, 1e30], "{t:?}");
    let t = sym.ticks(10);
    assert!(t.contains(&0.0) && t.contains(&1e30), "{t:?}");

    let log = YAxis {
        scale: YScale::Log,
        lo: -3.0,
        hi: 0.0,
    };
    assert_eq!(log.ticks(8), vec![1e-3, 1e-2, 1e-1, 1.0]);
    let narrow = YAxis {
        scale: YScale::Log,
        lo: 0.1,
        hi: 0.9,
    };
    assert!(narrow.ticks(8).len() >= 2);
    // map is monotone and finite for anything.
    let a = sym.map(&-1.0, (500, 0));
    let b = sym.map(&1e30, (500, 0));
    assert!(a > b);
    assert_eq!(log.map(&-5.0, (500, 0)), 500);
    assert_eq!(log.map(&f64::NAN, (500, 0)), 500);
}

#[test]
fn decimation_keeps_extremes() {
    let pts: Vec<(f64, f64)> = (0..10_000)
        .map(|i| (i as f64, if i == 5_003 { 100.0 } else { (i as f64).sin() }))
        .collect();
    let out = decimate(&pts, |x| (x / 100.0).floor() as i64);
    assert!(out.len() <= 400);
    assert!(out.contains(&(5003.0, 100.0)));
    assert_eq!(out[0], pts[0]);
    assert_eq!(*out.last().unwrap(), *pts.last().unwrap());
    assert!(out.windows(2).all(|w| w[0].0 < w[1].0));
}

#[test]
fn pixel_segments_solid_and_dashed() {
    let pix = [(0, 0), (0, 0), (10, 0), (10, 0), (10, 10)];
    assert_eq!(
        pixel_segments(&pix, f64::INFINITY, 0.0),
        vec![((0, 0), (10, 0)), ((10, 0), (10, 10))]
    );
    let d = pixel_segments(&pix, 4.0, 2.0);
    // 20 px of path, period 6: dashes [0,4] [6,10] [12,16] [18,20].
    assert_eq!(
        d,
        vec![
            ((0, 0), (4, 0)),
            ((6, 0), (10, 0)),
            ((10, 2), (10, 6)),
            ((10, 8), (10, 10))
        ]
    );
}

#[test]
fn display_axis_resamples() {
    let e = cell_edges(&linspace(0.0, 1.0, 1000), "kp").unwrap();
    let (de, map) = display_axis(&e, 200);
    assert_eq!(de.len(), 201);
    assert_eq!(map.len(), 200);
    assert!(map.windows(2).all(|w| w[0] <= w[1]));
    assert!(*map.last().unwrap() < 1000);
    let (de, map) = display_axis(&e, 2000);
    assert_eq!(de, e);
    assert_eq!(map.len(), 1000);
}

/// `cargo test -- --ignored demo_figures`: writes sample figures to /tmp/dtfel-figdemo.
#[test]
#[ignore]
fn demo_figures() {
    let dir = Path::new("/tmp/dtfel-figdemo");
    dtfel_cli::test_support::output::prepare_out_dir(dir).unwrap();
    region_figure(&dir.join("regions"), &region(300)).unwrap();
    time_series_figure(&dir.join("plot"), &time_series(1000)).unwrap();
    time_series_figure(&dir.join("plot_long"), &time_series(100_000)).unwrap();
    region_figure_sized(&dir.join("regions_small"), &region(40), (600, 400)).unwrap();
}
