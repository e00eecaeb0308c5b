//! Figures (plotters, embedded font): SVG and PNG.
//!
//! Each figure function writes `<base>.svg` and `<base>.png` (the suffix is
//! appended to `base`, so `out/fig3.v2` gives `out/fig3.v2.svg`). Both are
//! rendered in memory first and then written atomically (temporary file and
//! rename, see [`crate::output`]); on any error nothing new is left behind.
//! All errors are [`crate::output::OutputError`]s (exit status 1).
//!
//! Text uses the embedded DejaVu Sans font (no system font lookup).

// The commands adopt this API step by step; unit tests use all of it.
#![cfg_attr(not(test), allow(dead_code))]

use std::ffi::OsString;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

use crate::output::{OutputError, PendingFile};

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// Default figure size in pixels (PNG; the SVG uses the same user units).
pub const DEFAULT_SIZE: (u32, u32) = (1200, 800);
/// At most this many raster cells per axis in a region SVG (the grid is resampled).
pub const SVG_MAX_CELLS: usize = 200;
/// Opacity of one region layer drawn over white (layers are composited in order).
pub const LAYER_ALPHA: f64 = 0.45;

/// A gain-region map in the (Kp, Kd) plane.
#[derive(Debug, Clone, Default)]
pub struct RegionFigure {
    /// Grid x values (strictly increasing, finite).
    pub kp: Vec<f64>,
    /// Grid y values (strictly increasing, finite).
    pub kd: Vec<f64>,
    /// Layers drawn in order, each semi-transparent over the previous ones.
    pub layers: Vec<RegionLayer>,
    /// Points with labels (markers outside the grid's extent are not drawn).
    pub markers: Vec<Marker>,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
}

/// One set of grid points, e.g. "Schur stable".
#[derive(Debug, Clone, Default)]
pub struct RegionLayer {
    pub name: String,
    /// Draw only the layer's boundary (no fill), e.g. an exact region over an empirical map.
    pub outline_only: bool,
    /// Row-major: index = i_kd * kp.len() + i_kp.
    pub inside: Vec<bool>,
    pub color: Rgb,
}

/// A labelled point in the (Kp, Kd) plane.
#[derive(Debug, Clone, Default)]
pub struct Marker {
    pub kp: f64,
    pub kd: f64,
    pub label: String,
}

/// Stacked panels sharing the x axis (k, the time step).
#[derive(Debug, Clone)]
pub struct TimeSeriesFigure {
    pub title: String,
    pub panels: Vec<Panel>,
    /// x windows `(from, to)` shaded in every panel (e.g. a disturbance window).
    pub shaded: Vec<(f64, f64)>,
    /// The legend entry of the shaded windows (in the first panel's legend,
    /// when a window is drawn); empty: "shaded".
    pub shaded_label: String,
    /// The shared x axis's title; empty: "k" (the time step). A plant
    /// sampled every `dt` seconds plots against `t (s)`.
    pub x_label: String,
    /// Pixels; 0 means the default (1200 x 800).
    pub width: u32,
    pub height: u32,
}

impl Default for TimeSeriesFigure {
    fn default() -> Self {
        Self {
            title: String::new(),
            panels: Vec::new(),
            shaded: Vec::new(),
            shaded_label: String::new(),
            x_label: String::new(),
            width: DEFAULT_SIZE.0,
            height: DEFAULT_SIZE.1,
        }
    }
}

/// One panel of a [`TimeSeriesFigure`].
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    pub y_scale: YScale,
}

/// The y axis of a panel.
///
/// Non-finite points are skipped everywhere (the line is broken there). On a
/// `Log` axis points with `y <= 0` are skipped too. `SymLog` plots
/// `sign(y) * log10(1 + |y|)` with ticks labelled in the original units, so a
/// blow-up from 1 to 1e30 reads, and zero and negative values stay visible.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum YScale {
    #[default]
    Linear,
    Log,
    SymLog,
}

/// One line of a panel; `x` and `y` must have the same length.
#[derive(Debug, Clone, Default)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub style: LineStyle,
    /// `None`: the next colour of a 10-colour palette (per panel).
    pub color: Option<Rgb>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LineStyle {
    #[default]
    Solid,
    Dashed,
}

/// The `i`-th colour of the palette a series without a colour of its own
/// gets (Tableau 10, cycled).
pub fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// The y-axis title of a panel: its label, with the scale named when it is
/// not linear, so a reader does not take a symlog axis (`sign(y) log10(1 +
/// |y|)`, ticks in the original units) for a linear one.
pub fn axis_title(p: &Panel) -> String {
    match p.y_scale {
        YScale::Linear => p.y_label.clone(),
        YScale::Log if p.y_label.contains("log") => p.y_label.clone(),
        YScale::Log => format!("{} (log scale)", p.y_label),
        YScale::SymLog if p.y_label.contains("symlog") => p.y_label.clone(),
        YScale::SymLog => format!("{} (symlog)", p.y_label),
    }
}

/// The fill of the shaded windows (grey at 16 % over white).
const SHADE: Rgb = (120, 120, 120);
const SHADE_ALPHA: f64 = 0.16;

/// Tableau 10.
const PALETTE: [Rgb; 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

// ---------------------------------------------------------------------------
// Font, output plumbing

static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

fn ensure_font() -> Result<()> {
    static INIT: OnceLock<Result<(), String>> = OnceLock::new();
    INIT.get_or_init(|| {
        register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the embedded font cannot be loaded".to_string())
    })
    .clone()
    .map_err(|e| anyhow!(e))
}

fn derr(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// An encoder's write error as the I/O error inside it ("No space left on
/// device"), never the encoder's debug text.
/// `rgb` (8-bit RGB rows, top first) as the PNG file `path`, with the settings
/// of the `image` crate's default PNG encoder (fast compression, adaptive
/// filtering), which plotters used: the same bytes as the shipped figures.
fn encode_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> std::io::Result<()> {
    use std::io::Write as _;
    let io = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => e,
        e => std::io::Error::other(e),
    };
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(&mut file, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Sub);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(io)?;
    writer.write_image_data(rgb).map_err(io)?;
    writer.finish().map_err(io)?;
    file.flush()
}

pub fn with_suffix(base: &Path, ext: &str) -> PathBuf {
    let mut s: OsString = base.as_os_str().to_owned();
    s.push(".");
    s.push(ext);
    PathBuf::from(s)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Svg,
    Png,
}

trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, t: Target) -> Result<()>;
}

fn check_size((w, h): (u32, u32)) -> Result<(u32, u32)> {
    let w = if w == 0 { DEFAULT_SIZE.0 } else { w };
    let h = if h == 0 { DEFAULT_SIZE.1 } else { h };
    if !(100..=10_000).contains(&w) || !(100..=10_000).contains(&h) {
        bail!("figure size {w}x{h} out of range (100..=10000 pixels per side)");
    }
    Ok((w, h))
}

/// Render `fig` to SVG (string) and PNG (buffer), then write both atomically,
/// one after the other (a run's figures: no thread pool is started for them).
fn render_both<F: Draw + Sync>(base: &Path, size: (u32, u32), fig: &F) -> Result<()> {
    render_svg_and_png(base, size, fig, false)
}

/// [`render_both`] with the two files rendered, encoded and synced side by
/// side on the current rayon pool (a map's figure is part of its command's
/// one-thread tail).
fn render_pair<F: Draw + Sync>(base: &Path, size: (u32, u32), fig: &F) -> Result<()> {
    render_svg_and_png(base, size, fig, true)
}

/// `<base>.svg` and `<base>.png` of `fig`, each through a temporary put in
/// place whole; either both files are left or neither.
fn render_svg_and_png<F: Draw + Sync>(
    base: &Path,
    size: (u32, u32),
    fig: &F,
    side_by_side: bool,
) -> Result<()> {
    ensure_font()?;
    let (w, h) = check_size(size)?;
    let svg_path = with_suffix(base, "svg");
    let png_path = with_suffix(base, "png");

    let svg = || -> Result<()> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(derr)?;
            fig.draw(&root, Target::Svg)?;
            root.present().map_err(derr)?;
        }
        let svg_file = PendingFile::new(&svg_path)?;
        std::fs::write(svg_file.temp_path(), svg.as_bytes())
            .map_err(|e| anyhow::Error::new(OutputError::new("write", &svg_path, e)))?;
        svg_file.commit()
    };
    let png = || -> Result<()> {
        let mut buf = vec![0u8; w as usize * h as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&WHITE).map_err(derr)?;
            fig.draw(&root, Target::Png)?;
            root.present().map_err(derr)?;
        }
        // Encode the PNG into a temporary beside the target.
        let png = PendingFile::new(&png_path)?;
        encode_png(png.temp_path(), &buf, w, h)
            .map_err(|e| anyhow::Error::new(OutputError::new("write", &png_path, e)))?;
        png.commit()
    };
    // Keep the pair consistent: neither file without the other.
    // (One after the other, a failed SVG stops before the PNG is written: there
    // is no PNG of this call to remove.)
    let done = if side_by_side {
        rayon::join(svg, png)
    } else {
        svg()?;
        (Ok(()), png())
    };
    match done {
        (Ok(()), Ok(())) => Ok(()),
        (Err(e), _) => {
            let _ = std::fs::remove_file(&png_path);
            Err(e)
        }
        (Ok(()), Err(e)) => {
            let _ = std::fs::remove_file(&svg_path);
            Err(e)
        }
    }
}

fn scale_of((w, h): (u32, u32)) -> f64 {
    (w as f64 / 1200.0).min(h as f64 / 800.0).clamp(0.4, 4.0)
}

fn px(s: f64, v: f64) -> u32 {
    (s * v).round().max(1.0) as u32
}

/// The figure's title above the rest, in a font small enough for the title
/// to fit the width (28 px at the default size, down to 14): a long scenario
/// name or an explanatory title is shrunk, never cut at the edges.
fn titled<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    s: f64,
) -> Result<DrawingArea<DB, Shift>> {
    let (w, _) = root.dim_in_pixel();
    let room = (w as f64 * 0.96).max(1.0);
    let mut size = px(s, 28.0);
    let least = px(s, 14.0);
    while size > least {
        let (tw, _) = root.estimate_text_size(title, &font(size)).map_err(derr)?;
        if (tw as f64) <= room {
            break;
        }
        size -= 1;
    }
    root.titled(title, font(size)).map_err(derr)
}

fn font(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK)
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn over_white(c: Rgb, a: f64) -> Rgb {
    let m = |v: u8| (255.0 * (1.0 - a) + v as f64 * a).round() as u8;
    (m(c.0), m(c.1), m(c.2))
}

fn darker(c: Rgb, f: f64) -> Rgb {
    let m = |v: u8| (v as f64 * f).round() as u8;
    (m(c.0), m(c.1), m(c.2))
}

/// Tick label: "0", "0.25", "120", "1e30", "-2.5e-4".
pub fn fmt_tick(v: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    } else {
        let int_digits = a.log10().floor() as i32 + 1;
        let d = (8 - int_digits).clamp(0, 10) as usize;
        let s = format!("{v:.d$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        if s == "-0" { "0".into() } else { s }
    }
}

// ---------------------------------------------------------------------------
// Legend (drawn by hand in a column right of the plot)

enum Swatch {
    Fill { fill: Rgb, border: Rgb },
    Line { color: Rgb, dashed: bool },
}

struct LegendEntry {
    name: String,
    swatch: Swatch,
}

fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    s: f64,
) -> Result<u32> {
    if entries.is_empty() {
        return Ok(0);
    }
    let style = font(px(s, 18.0));
    let mut wmax = 0;
    for e in entries {
        let (w, _) = area.estimate_text_size(&e.name, &style).map_err(derr)?;
        wmax = wmax.max(w);
    }
    Ok(wmax + px(s, 30.0 + 10.0 + 24.0))
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
    s: f64,
) -> Result<()> {
    let (_, ah) = area.dim_in_pixel();
    // Rows of 28 px (18 px text) at the default size; more entries than
    // fit are set closer (down to 17 px rows of 12 px text), and what still
    // does not fit is summed up in a last "+N more" row, never dropped silently.
    let room = (ah as i32 - top).max(0) as f64;
    let n = entries.len().max(1) as f64;
    let rowf = (room / n).clamp(s * 17.0, s * 28.0);
    let row = (rowf.round() as i32).max(1);
    let fs = ((rowf * 18.0 / 28.0).round() as u32).max(1);
    let style = font(fs).pos(Pos::new(HPos::Left, VPos::Center));
    let sw = px(s, 30.0) as i32;
    let x0 = px(s, 12.0) as i32;
    let fit = ((room as i32) / row).max(0) as usize;
    let shown = if entries.len() > fit {
        fit.saturating_sub(1)
    } else {
        entries.len()
    };
    if shown < entries.len() && fit > 0 {
        let yc = top + row / 2 + shown as i32 * row;
        area.draw(&Text::new(
            format!("+{} more", entries.len() - shown),
            (x0, yc),
            style.clone(),
        ))
        .map_err(derr)?;
    }
    for (i, e) in entries.iter().take(shown).enumerate() {
        let yc = top + row / 2 + i as i32 * row;
        match e.swatch {
            Swatch::Fill { fill, border } => {
                let h = (row as f64 * 0.32) as i32;
                area.draw(&Rectangle::new(
                    [(x0, yc - h), (x0 + sw, yc + h)],
                    rgb(fill).filled(),
                ))
                .map_err(derr)?;
                area.draw(&Rectangle::new(
                    [(x0, yc - h), (x0 + sw, yc + h)],
                    rgb(border).stroke_width(px(s, 2.0)),
                ))
                .map_err(derr)?;
            }
            Swatch::Line { color, dashed } => {
                let st = rgb(color).stroke_width(px(s, 2.5));
                if dashed {
                    let d = sw / 5;
                    for k in 0..3 {
                        let a = x0 + 2 * k * d;
                        area.draw(&PathElement::new(vec![(a, yc), (a + d, yc)], st))
                            .map_err(derr)?;
                    }
                } else {
                    area.draw(&PathElement::new(vec![(x0, yc), (x0 + sw, yc)], st))
                        .map_err(derr)?;
                }
            }
        }
        area.draw(&Text::new(
            e.name.clone(),
            (x0 + sw + px(s, 10.0) as i32, yc),
            style.clone(),
        ))
        .map_err(derr)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Region figure

/// Cell edges around grid values (midpoints; half a step beyond the ends).
pub fn cell_edges(v: &[f64], what: &str) -> Result<Vec<f64>> {
    if v.is_empty() {
        bail!("region figure: the {what} grid is empty");
    }
    if v.iter().any(|x| !x.is_finite()) {
        bail!("region figure: the {what} grid has a non-finite value");
    }
    if v.windows(2).any(|p| p[1] <= p[0]) {
        bail!("region figure: the {what} grid is not strictly increasing");
    }
    let n = v.len();
    let mut e = Vec::with_capacity(n + 1);
    if n == 1 {
        let h = (v[0].abs() * 0.1).max(0.5);
        e.push(v[0] - h);
        e.push(v[0] + h);
        return Ok(e);
    }
    e.push(v[0] - (v[1] - v[0]) / 2.0);
    for p in v.windows(2) {
        e.push((p[0] + p[1]) / 2.0);
    }
    e.push(v[n - 1] + (v[n - 1] - v[n - 2]) / 2.0);
    Ok(e)
}

/// Display raster along one axis: edges of the displayed cells and, for each,
/// the grid index sampled (at the cell centre). Native cells when they fit.
pub fn display_axis(edges: &[f64], max_cells: usize) -> (Vec<f64>, Vec<usize>) {
    let n = edges.len() - 1;
    if n <= max_cells.max(1) {
        return (edges.to_vec(), (0..n).collect());
    }
    let m = max_cells.max(1);
    let (lo, hi) = (edges[0], edges[n]);
    let step = (hi - lo) / m as f64;
    let de: Vec<f64> = (0..=m)
        .map(|j| if j == m { hi } else { lo + step * j as f64 })
        .collect();
    let map = (0..m)
        .map(|j| {
            let c = lo + step * (j as f64 + 0.5);
            edges.partition_point(|&e| e <= c).clamp(1, n) - 1
        })
        .collect();
    (de, map)
}

struct RegionDraw<'a>(&'a RegionFigure);

fn validate_region(fig: &RegionFigure) -> Result<(Vec<f64>, Vec<f64>)> {
    let ex = cell_edges(&fig.kp, "kp")?;
    let ey = cell_edges(&fig.kd, "kd")?;
    let cells = fig.kp.len() * fig.kd.len();
    for l in &fig.layers {
        if l.inside.len() != cells {
            bail!(
                "region figure: layer '{}' has {} cells, the grid {} ({} x {})",
                l.name,
                l.inside.len(),
                cells,
                fig.kp.len(),
                fig.kd.len()
            );
        }
    }
    Ok((ex, ey))
}

impl Draw for RegionDraw<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, t: Target) -> Result<()> {
        let fig = self.0;
        let (ex, ey) = validate_region(fig)?;
        let s = scale_of(root.dim_in_pixel());
        let area = titled(root, &fig.title, s)?;

        let entries: Vec<LegendEntry> = fig
            .layers
            .iter()
            .map(|l| LegendEntry {
                name: l.name.clone(),
                swatch: if l.outline_only {
                    Swatch::Line {
                        color: l.color,
                        dashed: false,
                    }
                } else {
                    Swatch::Fill {
                        fill: over_white(l.color, LAYER_ALPHA),
                        border: darker(l.color, 0.8),
                    }
                },
            })
            .collect();
        let lw = legend_width(&area, &entries, s)?;
        let (aw, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(aw.saturating_sub(lw));

        let (x0, x1) = (ex[0], ex[ex.len() - 1]);
        let (y0, y1) = (ey[0], ey[ey.len() - 1]);
        let mut chart = ChartBuilder::on(&plot_area)
            .margin(px(s, 16.0))
            .x_label_area_size(px(s, 62.0))
            .y_label_area_size(px(s, 86.0))
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(derr)?;

        // Raster resolution: <= 200 cells per axis for SVG, pixels for PNG.
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let (mx, my) = match t {
            Target::Svg => (SVG_MAX_CELLS, SVG_MAX_CELLS),
            Target::Png => (pw.max(1) as usize, ph.max(1) as usize),
        };
        let (dx, mapx) = display_axis(&ex, mx);
        let (dy, mapy) = display_axis(&ey, my);
        let (nx, ny) = (mapx.len(), mapy.len());
        let nkp = fig.kp.len();

        // Composite colour of each displayed cell (None: in no layer).
        let mut colors: Vec<Option<Rgb>> = vec![None; nx * ny];
        for (j, &gj) in mapy.iter().enumerate() {
            for (i, &gi) in mapx.iter().enumerate() {
                let g = gj * nkp + gi;
                let mut c = (255.0, 255.0, 255.0);
                let mut any = false;
                for l in &fig.layers {
                    if !l.outline_only && l.inside[g] {
                        any = true;
                        let a = LAYER_ALPHA;
                        c = (
                            c.0 * (1.0 - a) + l.color.0 as f64 * a,
                            c.1 * (1.0 - a) + l.color.1 as f64 * a,
                            c.2 * (1.0 - a) + l.color.2 as f64 * a,
                        );
                    }
                }
                if any {
                    colors[j * nx + i] =
                        Some((c.0.round() as u8, c.1.round() as u8, c.2.round() as u8));
                }
            }
        }
        // Merged horizontal runs of equal colour.
        let mut rects = Vec::new();
        for j in 0..ny {
            let row = &colors[j * nx..(j + 1) * nx];
            let mut i = 0;
            while i < nx {
                let c = row[i];
                let mut k = i + 1;
                while k < nx && row[k] == c {
                    k += 1;
                }
                if let Some(c) = c {
                    rects.push(Rectangle::new(
                        [(dx[i], dy[j]), (dx[k], dy[j + 1])],
                        rgb(c).filled(),
                    ));
                }
                i = k;
            }
        }
        chart.draw_series(rects).map_err(derr)?;

        // Layer outlines (interior boundaries only) so overlaps stay readable.
        for l in &fig.layers {
            let inside = |i: usize, j: usize| l.inside[mapy[j] * nkp + mapx[i]];
            let style = if l.outline_only {
                rgb(l.color).stroke_width(px(s, 3.0))
            } else {
                rgb(darker(l.color, 0.75)).stroke_width(px(s, 2.0))
            };
            let mut segs: Vec<PathElement<(f64, f64)>> = Vec::new();
            // Vertical boundaries at dx[i], merged over consecutive rows.
            for (i, &xb) in dx.iter().enumerate().take(nx).skip(1) {
                let mut start: Option<usize> = None;
                for j in 0..=ny {
                    let b = j < ny && inside(i - 1, j) != inside(i, j);
                    match (b, start) {
                        (true, None) => start = Some(j),
                        (false, Some(j0)) => {
                            segs.push(PathElement::new(vec![(xb, dy[j0]), (xb, dy[j])], style));
                            start = None;
                        }
                        _ => {}
                    }
                }
            }
            // Horizontal boundaries at dy[j], merged over consecutive columns.
            for (j, &yb) in dy.iter().enumerate().take(ny).skip(1) {
                let mut start: Option<usize> = None;
                for i in 0..=nx {
                    let b = i < nx && inside(i, j - 1) != inside(i, j);
                    match (b, start) {
                        (true, None) => start = Some(i),
                        (false, Some(i0)) => {
                            segs.push(PathElement::new(vec![(dx[i0], yb), (dx[i], yb)], style));
                            start = None;
                        }
                        _ => {}
                    }
                }
            }
            chart.draw_series(segs).map_err(derr)?;
        }

        let fmt = |v: &f64| fmt_tick(*v);
        chart
            .configure_mesh()
            .max_light_lines(0)
            .bold_line_style(BLACK.mix(0.12))
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&fmt)
            .y_label_formatter(&fmt)
            .label_style(font(px(s, 17.0)))
            .axis_desc_style(font(px(s, 21.0)))
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .draw()
            .map_err(derr)?;

        // Markers inside the grid's extent.
        let r = px(s, 5.0) as i32;
        let mstyle = font(px(s, 17.0)).pos(Pos::new(HPos::Left, VPos::Bottom));
        for m in &fig.markers {
            if !(m.kp.is_finite() && m.kd.is_finite())
                || m.kp < x0
                || m.kp > x1
                || m.kd < y0
                || m.kd > y1
            {
                continue;
            }
            let e = EmptyElement::at((m.kp, m.kd))
                + Circle::new((0, 0), r + 1, WHITE.filled())
                + Circle::new((0, 0), r, BLACK.filled())
                + Text::new(m.label.clone(), (r + 3, -r - 2), mstyle.clone());
            chart.plotting_area().draw(&e).map_err(derr)?;
        }

        draw_legend(&legend_area, &entries, px(s, 16.0) as i32, s)?;
        Ok(())
    }
}

/// Write `<base>.svg` and `<base>.png` (1200 x 800) of a gain-region map.
pub fn region_figure(base: &Path, fig: &RegionFigure) -> Result<()> {
    region_figure_sized(base, fig, DEFAULT_SIZE)
}

/// As [`region_figure`] with a size in pixels (`(0, 0)`: the default).
pub fn region_figure_sized(base: &Path, fig: &RegionFigure, size: (u32, u32)) -> Result<()> {
    validate_region(fig)
        .and_then(|_| render_pair(base, size, &RegionDraw(fig)))
        .map_err(|e| OutputError::wrap("render figure", base, e))
}

// ---------------------------------------------------------------------------
// Time series figure

/// A y axis in original units; maps through the scale's transform.
#[derive(Debug, Clone, Copy)]
pub struct YAxis {
    /// The scale the values map through.
    pub scale: YScale,
    /// Transformed bounds, `lo < hi`.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
}

pub fn fwd(scale: YScale, v: f64) -> f64 {
    match scale {
        YScale::Linear => v,
        YScale::Log => v.log10(),
        YScale::SymLog => v.signum() * v.abs().ln_1p() / std::f64::consts::LN_10,
    }
}

fn inv(scale: YScale, t: f64) -> f64 {
    match scale {
        YScale::Linear => t,
        YScale::Log => 10f64.powf(t),
        YScale::SymLog => t.signum() * (10f64.powf(t.abs()) - 1.0),
    }
}

fn usable(scale: YScale, y: f64) -> bool {
    y.is_finite() && (scale != YScale::Log || y > 0.0) && fwd(scale, y).is_finite()
}

/// Nice (1, 2, 5 x 10^k) ticks in [a, b], at most `n`.
pub fn nice_ticks(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n == 0 || !(a.is_finite() && b.is_finite()) || b < a {
        return vec![];
    }
    let span = b - a;
    if span <= a.abs().max(b.abs()) * 1e-12 || span == 0.0 {
        return vec![a];
    }
    let rough = span / n as f64;
    let mag = 10f64.powf(rough.log10().floor());
    let mut step = mag;
    for m in [1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0] {
        step = m * mag;
        let count = (b / step).floor() - (a / step).ceil() + 1.0;
        if count <= n as f64 {
            break;
        }
    }
    let k0 = (a / step).ceil() as i64;
    let k1 = (b / step).floor() as i64;
    (k0..=k1).map(|k| k as f64 * step).collect()
}

impl YAxis {
    pub fn ticks(&self, n: usize) -> Vec<f64> {
        if n == 0 {
            return vec![];
        }
        let (a, b) = (inv(self.scale, self.lo), inv(self.scale, self.hi));
        match self.scale {
            YScale::Linear => nice_ticks(a, b, n),
            YScale::Log => {
                let eps = 1e-9 * (self.hi - self.lo);
                let j0 = (self.lo - eps).ceil() as i64;
                let j1 = (self.hi + eps).floor() as i64;
                let count = (j1 - j0 + 1).max(0) as usize;
                if count >= 3 {
                    let step = [1, 2, 3, 5, 10, 20, 25, 50, 100, 200]
                        .into_iter()
                        .find(|&st| (j0..=j1).filter(|j| j.rem_euclid(st) == 0).count() <= n)
                        .unwrap_or(500);
                    return (j0..=j1)
                        .filter(|j| j.rem_euclid(step) == 0)
                        .map(|j| 10f64.powi(j as i32))
                        .collect();
                }
                let mut v = vec![];
                for j in (j0 - 1)..=j1 {
                    for m in [1.0, 2.0, 5.0] {
                        let x = m * 10f64.powi(j as i32);
                        if x >= a && x <= b {
                            v.push(x);
                        }
                    }
                }
                if v.len() >= 2 && v.len() <= n {
                    v
                } else {
                    nice_ticks(a, b, n)
                }
            }
            YScale::SymLog => {
                // Decades 1, 10, 100, ... on either side of 0, thinned with a nice step.
                let eps = 1e-9 * (self.hi - self.lo);
                let within = |x: f64| {
                    let t = fwd(self.scale, x);
                    t >= self.lo - eps && t <= self.hi + eps
                };
                let jmax = (self.lo.abs().max(self.hi.abs()).ceil() as i64).min(330);
                let pos: Vec<i64> = (0..=jmax)
                    .filter(|&j| within(10f64.powi(j as i32)))
                    .collect();
                let neg: Vec<i64> = (0..=jmax)
                    .filter(|&j| within(-(10f64.powi(j as i32))))
                    .collect();
                let zero = within(0.0);
                if pos.len() + neg.len() + usize::from(zero) < 3 {
                    return nice_ticks(a, b, n);
                }
                let count = |step: i64| {
                    pos.iter().filter(|j| *j % step == 0).count()
                        + neg.iter().filter(|j| *j % step == 0).count()
                        + zero as usize
                };
                let step = [1, 2, 3, 5, 10, 20, 25, 50, 100, 200]
                    .into_iter()
                    .find(|&st| count(st) <= n)
                    .unwrap_or(500);
                // Outermost first; drop ticks closer than a fraction of the axis
                // to one already kept (0 is always kept).
                let min_gap = (self.hi - self.lo) / (2.0 * n as f64);
                let mut kept: Vec<f64> = if zero { vec![0.0] } else { vec![] };
                for (side, js) in [(1.0, &pos), (-1.0, &neg)] {
                    for &j in js.iter().rev().filter(|j| *j % step == 0) {
                        let x = side * 10f64.powi(j as i32);
                        let t = fwd(self.scale, x);
                        if kept
                            .iter()
                            .all(|&k| (fwd(self.scale, k) - t).abs() >= min_gap)
                        {
                            kept.push(x);
                        }
                    }
                }
                kept.sort_by(f64::total_cmp);
                kept
            }
        }
    }
}

impl Ranged for YAxis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = fwd(self.scale, *v);
        let t = if t.is_finite() {
            t
        } else if t > 0.0 {
            self.hi
        } else {
            self.lo
        };
        let f = (t - self.lo) / (self.hi - self.lo);
        let p = limit.0 as f64 + f * (limit.1 - limit.0) as f64;
        p.clamp(-1e7, 1e7).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        self.ticks(hint.max_num_points())
    }

    fn range(&self) -> Range<f64> {
        inv(self.scale, self.lo)..inv(self.scale, self.hi)
    }
}

impl ValueFormatter<f64> for YAxis {
    fn format(v: &f64) -> String {
        fmt_tick(*v)
    }
}

/// Transformed data range → padded axis bounds (nonzero width).
fn padded(scale: YScale, lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || hi < lo {
        return match scale {
            YScale::Linear => (0.0, 1.0),
            YScale::Log => (0.0, 1.0),
            YScale::SymLog => (-fwd(scale, 1.0), fwd(scale, 1.0)),
        };
    }
    let span = hi - lo;
    if span <= lo.abs().max(hi.abs()) * 1e-9 || span == 0.0 {
        let h = match scale {
            YScale::Linear => {
                if lo == 0.0 {
                    1.0
                } else {
                    lo.abs() * 0.1
                }
            }
            _ => 0.5,
        };
        return (lo - h, hi + h);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Keep first, min, max and last of every run of consecutive points that fall
/// into the same pixel column (lossless at the pixel level).
pub fn decimate(pts: &[(f64, f64)], col: impl Fn(f64) -> i64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(pts.len().min(4096));
    let mut i = 0;
    while i < pts.len() {
        let c = col(pts[i].0);
        let mut k = i + 1;
        while k < pts.len() && col(pts[k].0) == c {
            k += 1;
        }
        let run = &pts[i..k];
        if run.len() <= 4 {
            out.extend_from_slice(run);
        } else {
            let (mut imin, mut imax) = (0, 0);
            for (q, p) in run.iter().enumerate() {
                if p.1 < run[imin].1 {
                    imin = q;
                }
                if p.1 > run[imax].1 {
                    imax = q;
                }
            }
            let mut idx = [0, imin, imax, run.len() - 1];
            idx.sort_unstable();
            let mut last = usize::MAX;
            for q in idx {
                if q != last {
                    out.push(run[q]);
                    last = q;
                }
            }
        }
        i = k;
    }
    out
}

/// Split into runs of usable points (non-finite / nonpositive-on-log break the line).
fn segments(s: &Series, scale: YScale) -> Vec<Vec<(f64, f64)>> {
    let mut segs = vec![];
    let mut cur = vec![];
    for (&x, &y) in s.x.iter().zip(&s.y) {
        if x.is_finite() && usable(scale, y) {
            cur.push((x, y));
        } else if !cur.is_empty() {
            segs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        segs.push(cur);
    }
    segs
}

/// Split a pixel polyline into 2-point pieces: whole segments (`on` infinite) or
/// dashes of length `on` separated by `off`. Zero-length pieces are dropped.
pub fn pixel_segments(pix: &[(i32, i32)], on: f64, off: f64) -> Vec<((i32, i32), (i32, i32))> {
    let mut out = Vec::new();
    let r = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
    if !on.is_finite() {
        let mut prev: Option<(i32, i32)> = None;
        for &p in pix {
            if let Some(q) = prev {
                if q != p {
                    out.push((q, p));
                    prev = Some(p);
                }
            } else {
                prev = Some(p);
            }
        }
        return out;
    }
    let period = on + off;
    let mut phase = 0.0f64; // distance along the current period
    for w in pix.windows(2) {
        let (a, b) = (
            (w[0].0 as f64, w[0].1 as f64),
            (w[1].0 as f64, w[1].1 as f64),
        );
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        if len == 0.0 {
            continue;
        }
        let mut d = 0.0;
        while d < len {
            let (limit, drawing) = if phase < on {
                (on, true)
            } else {
                (period, false)
            };
            let step = (limit - phase).min(len - d);
            if drawing {
                let f0 = d / len;
                let f1 = (d + step) / len;
                let p0 = r(a.0 + (b.0 - a.0) * f0, a.1 + (b.1 - a.1) * f0);
                let p1 = r(a.0 + (b.0 - a.0) * f1, a.1 + (b.1 - a.1) * f1);
                if p0 != p1 {
                    out.push((p0, p1));
                }
            }
            d += step;
            phase += step;
            if phase >= period {
                phase -= period;
            }
        }
    }
    out
}

struct TsDraw<'a>(&'a TimeSeriesFigure);

fn validate_ts(fig: &TimeSeriesFigure) -> Result<()> {
    if fig.panels.is_empty() {
        bail!("time series figure: no panels");
    }
    if fig.panels.len() > 20 {
        bail!(
            "time series figure: {} panels (at most 20)",
            fig.panels.len()
        );
    }
    for p in &fig.panels {
        for s in &p.series {
            if s.x.len() != s.y.len() {
                bail!(
                    "time series figure: series '{}' has {} x and {} y values",
                    s.name,
                    s.x.len(),
                    s.y.len()
                );
            }
        }
    }
    Ok(())
}

impl Draw for TsDraw<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, t: Target) -> Result<()> {
        let fig = self.0;
        validate_ts(fig)?;
        let s = scale_of(root.dim_in_pixel());
        let area = titled(root, &fig.title, s)?;

        // Shared x range.
        let mut xlo = f64::INFINITY;
        let mut xhi = f64::NEG_INFINITY;
        for p in &fig.panels {
            for sr in &p.series {
                for (&x, &y) in sr.x.iter().zip(&sr.y) {
                    if x.is_finite() && usable(p.y_scale, y) {
                        xlo = xlo.min(x);
                        xhi = xhi.max(x);
                    }
                }
            }
        }
        let (xlo, xhi) = if xlo > xhi {
            (0.0, 1.0)
        } else if xhi - xlo <= xlo.abs().max(xhi.abs()) * 1e-12 {
            (xlo - 0.5, xhi + 0.5)
        } else {
            (xlo, xhi)
        };

        // Legends (one column, shared width); the shaded windows, when one
        // is drawn, get an entry in the first panel's legend.
        let any_window = fig.shaded.iter().any(|&(a, b)| {
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            a.is_finite() && b.is_finite() && a.max(xlo) < b.min(xhi)
        });
        let legends: Vec<Vec<LegendEntry>> = fig
            .panels
            .iter()
            .enumerate()
            .map(|(pi, p)| {
                let mut v: Vec<LegendEntry> = p
                    .series
                    .iter()
                    .enumerate()
                    .map(|(i, sr)| LegendEntry {
                        name: sr.name.clone(),
                        swatch: Swatch::Line {
                            color: sr.color.unwrap_or(PALETTE[i % PALETTE.len()]),
                            dashed: sr.style == LineStyle::Dashed,
                        },
                    })
                    .collect();
                if pi == 0 && any_window {
                    v.push(LegendEntry {
                        name: if fig.shaded_label.is_empty() {
                            "shaded".into()
                        } else {
                            fig.shaded_label.clone()
                        },
                        swatch: Swatch::Fill {
                            fill: over_white(SHADE, SHADE_ALPHA),
                            border: over_white(SHADE, 0.5),
                        },
                    });
                }
                v
            })
            .collect();
        let mut lw = 0;
        for l in &legends {
            lw = lw.max(legend_width(&area, l, s)?);
        }
        let (aw, ah) = area.dim_in_pixel();
        let lw = lw.min(aw / 3);

        // Panel heights: equal plotting heights; the last one also holds the x axis.
        let n = fig.panels.len() as u32;
        let top = px(s, 10.0);
        let xl = px(s, 62.0);
        let avail = ah.saturating_sub(xl + n * top);
        let ph = (avail / n).max(1);
        let mut breaks = vec![];
        let mut acc = 0;
        for _ in 0..n.saturating_sub(1) {
            acc += top + ph;
            breaks.push(acc as i32);
        }
        let rows = area.split_by_breakpoints(Vec::<i32>::new(), breaks);

        for (pi, (p, row)) in fig.panels.iter().zip(rows.iter()).enumerate() {
            let last = pi + 1 == fig.panels.len();
            let (rw, _) = row.dim_in_pixel();
            let (plot_area, legend_area) = row.split_horizontally(rw.saturating_sub(lw));

            let segs: Vec<Vec<Vec<(f64, f64)>>> =
                p.series.iter().map(|sr| segments(sr, p.y_scale)).collect();
            let mut tlo = f64::INFINITY;
            let mut thi = f64::NEG_INFINITY;
            for seg in segs.iter().flatten().flatten() {
                let t = fwd(p.y_scale, seg.1);
                tlo = tlo.min(t);
                thi = thi.max(t);
            }
            let (lo, hi) = padded(p.y_scale, tlo, thi);
            let yaxis = YAxis {
                scale: p.y_scale,
                lo,
                hi,
            };

            let mut chart = ChartBuilder::on(&plot_area)
                .margin_top(top)
                .margin_right(px(s, 16.0))
                .margin_left(px(s, 8.0))
                .x_label_area_size(if last { xl } else { 0 })
                .y_label_area_size(px(s, 96.0))
                .build_cartesian_2d(xlo..xhi, yaxis)
                .map_err(derr)?;

            let yr = yaxis.range();
            let shade = rgb(SHADE).mix(SHADE_ALPHA).filled();
            let windows = fig.shaded.iter().filter_map(|&(a, b)| {
                let (a, b) = if a <= b { (a, b) } else { (b, a) };
                let (a, b) = (a.max(xlo), b.min(xhi));
                (a.is_finite() && b.is_finite() && a < b)
                    .then(|| Rectangle::new([(a, yr.start), (b, yr.end)], shade))
            });
            chart.draw_series(windows).map_err(derr)?;

            let fmt = |v: &f64| fmt_tick(*v);
            let y_title = axis_title(p);
            let mut mesh = chart.configure_mesh();
            mesh.max_light_lines(0)
                .bold_line_style(BLACK.mix(0.12))
                .x_labels(12)
                .y_labels(if ph as f64 > 160.0 * s { 8 } else { 5 })
                .x_label_formatter(&fmt)
                .label_style(font(px(s, 16.0)))
                .axis_desc_style(font(px(s, 19.0)))
                .y_desc(y_title.as_str());
            if last {
                mesh.x_desc(if fig.x_label.is_empty() {
                    "k"
                } else {
                    fig.x_label.as_str()
                });
            }
            mesh.draw().map_err(derr)?;

            let (pw, _) = chart.plotting_area().dim_in_pixel();
            let cols = pw.max(1) as f64;
            let col = |x: f64| ((x - xlo) / (xhi - xlo) * cols).floor() as i64;
            let width = px(s, 2.0);
            for (si, (sr, sg)) in p.series.iter().zip(&segs).enumerate() {
                let color = rgb(sr.color.unwrap_or(PALETTE[si % PALETTE.len()]));
                let style = color.stroke_width(width);
                for seg in sg {
                    let pts = decimate(seg, col);
                    let dashed = sr.style == LineStyle::Dashed && seg.len() <= 2 * pw as usize;
                    // (Denser than two points per pixel column, a dashed line is
                    // drawn solid: dashes of a zigzag band would only bloat the SVG.)
                    if pts.len() == 1 {
                        chart
                            .draw_series(std::iter::once(Circle::new(
                                pts[0],
                                width + 1,
                                color.filled(),
                            )))
                            .map_err(derr)?;
                    } else if t == Target::Png && width > 1 {
                        // Bitmap: plotters' thick polylines grow miter spikes at
                        // sharp turns, so draw separate 2-point segments in pixels.
                        let pix: Vec<(i32, i32)> =
                            pts.iter().map(|p| chart.backend_coord(p)).collect();
                        let (on, off) = if dashed {
                            (px(s, 9.0) as f64, px(s, 6.0) as f64)
                        } else {
                            (f64::INFINITY, 0.0)
                        };
                        for (a, b) in pixel_segments(&pix, on, off) {
                            root.draw(&PathElement::new(vec![a, b], style))
                                .map_err(derr)?;
                        }
                    } else if dashed {
                        chart
                            .draw_series(DashedLineSeries::new(pts, px(s, 9.0), px(s, 6.0), style))
                            .map_err(derr)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, style))
                            .map_err(derr)?;
                    }
                }
            }

            draw_legend(&legend_area, &legends[pi], top as i32, s)?;
        }
        Ok(())
    }
}

/// Write `<base>.svg` and `<base>.png` of stacked time series panels.
pub fn time_series_figure(base: &Path, fig: &TimeSeriesFigure) -> Result<()> {
    validate_ts(fig)
        .and_then(|_| render_both(base, (fig.width, fig.height), &TsDraw(fig)))
        .map_err(|e| OutputError::wrap("render figure", base, e))
}

// ---------------------------------------------------------------------------
// Study figure: a histogram of the tail RMS and a bar per outcome

/// The figure of a random (or one-field, or many-field) study.
#[derive(Debug, Clone, Default)]
pub struct StudyFigure {
    pub title: String,
    /// The tail RMS of every point that has one (any order).
    pub rms: Vec<f64>,
    /// `(label, count, colour)` per outcome, in the order drawn.
    pub outcomes: Vec<(String, u64, Rgb)>,
}

/// Histogram bins of the study figure.
const STUDY_BINS: usize = 30;

struct StudyDraw<'a>(&'a StudyFigure);

/// Write `<base>.svg` and `<base>.png` of a study: the histogram of the tail
/// RMS (left) and the outcome counts (right).
pub fn study_figure(base: &Path, fig: &StudyFigure) -> Result<()> {
    render_both(base, DEFAULT_SIZE, &StudyDraw(fig))
        .map_err(|e| OutputError::wrap("render figure", base, e))
}

impl Draw for StudyDraw<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, _t: Target) -> Result<()> {
        let fig = self.0;
        let s = scale_of(root.dim_in_pixel());
        let area = titled(root, &fig.title, s)?;
        let (aw, _) = area.dim_in_pixel();
        let (left, right) = area.split_horizontally(aw * 3 / 5);

        // Histogram over [min, max] of the finite values (one bin if all equal).
        let vals: Vec<f64> = fig.rms.iter().copied().filter(|x| x.is_finite()).collect();
        let (lo, hi) = vals
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let (lo, hi) = if vals.is_empty() {
            (0.0, 1.0)
        } else if hi > lo {
            (lo, hi)
        } else {
            (
                lo - 0.5 * lo.abs().max(1e-12),
                hi + 0.5 * hi.abs().max(1e-12),
            )
        };
        let width = (hi - lo) / STUDY_BINS as f64;
        let mut counts = [0u64; STUDY_BINS];
        for &x in &vals {
            let b = (((x - lo) / width) as usize).min(STUDY_BINS - 1);
            counts[b] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(0).max(1) as f64 * 1.05;
        let mut chart = ChartBuilder::on(&left)
            .margin(px(s, 16.0))
            .caption("tail RMS error", font(px(s, 20.0)))
            .x_label_area_size(px(s, 56.0))
            .y_label_area_size(px(s, 70.0))
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(derr)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(font(px(s, 16.0)))
            .x_desc("RMS of e over the last quarter")
            .y_desc("points")
            .x_label_formatter(&|v| fmt_tick(*v))
            .y_label_formatter(&|v| fmt_tick(*v))
            .draw()
            .map_err(derr)?;
        let bar = rgb((70, 110, 190));
        chart
            .draw_series(
                counts
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c > 0)
                    .map(|(i, &c)| {
                        let x0 = lo + i as f64 * width;
                        Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], bar.filled())
                    }),
            )
            .map_err(derr)?;

        // Outcome bars.
        let n = fig.outcomes.len().max(1);
        let top = fig.outcomes.iter().map(|o| o.1).max().unwrap_or(0).max(1) as f64 * 1.1;
        let names: Vec<String> = fig.outcomes.iter().map(|o| o.0.clone()).collect();
        let mut chart = ChartBuilder::on(&right)
            .margin(px(s, 16.0))
            .caption("outcomes", font(px(s, 20.0)))
            .x_label_area_size(px(s, 56.0))
            .y_label_area_size(px(s, 70.0))
            .build_cartesian_2d(0.0..n as f64, 0.0..top)
            .map_err(derr)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(font(px(s, 16.0)))
            .x_labels(n * 2 + 1)
            .x_label_formatter(&|v| {
                let i = (*v - 0.5).round();
                if (v - (i + 0.5)).abs() < 1e-9 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_label_formatter(&|v| fmt_tick(*v))
            .y_desc("points")
            .draw()
            .map_err(derr)?;
        chart
            .draw_series(fig.outcomes.iter().enumerate().map(|(i, (_, c, col))| {
                Rectangle::new(
                    [(i as f64 + 0.15, 0.0), (i as f64 + 0.85, *c as f64)],
                    rgb(*col).filled(),
                )
            }))
            .map_err(derr)?;
        Ok(())
    }
}
