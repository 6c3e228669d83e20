//! Figures drawn with plotters, each written as SVG and PNG: cost-to-go cross-sections
//! (heat maps), ratio histograms, trajectories on their workspaces, bar charts, and
//! length-time fronts.
//!
//! The figure types hold plain numbers (bounds, polygons, poses, values), so this module does
//! not depend on how the data was produced; `crate::scenes` turns workspaces and results into
//! them.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use crate::EvalError;

/// The font every figure uses (DejaVu Sans Mono, see `assets/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSansMono.ttf");
static FONT_ONCE: Once = Once::new();

/// Registers the bundled font under the name `sans-serif` (once per process).
fn ensure_font() {
    FONT_ONCE.call_once(|| {
        // A failure leaves text undrawn in PNGs; the SVGs still carry it.
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_err() {
            tracing::warn!("the bundled font could not be registered; PNG text will be missing");
        }
    });
}

/// An obstacle outline in world coordinates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A closed polygon, vertices in order.
    Polygon(Vec<[f64; 2]>),
    /// A disc.
    Circle {
        /// Centre.
        center: [f64; 2],
        /// Radius.
        radius: f64,
    },
}

impl Shape {
    /// The outline as a polygon (discs become 48-gons).
    #[must_use]
    pub fn outline(&self) -> Vec<(f64, f64)> {
        match self {
            Shape::Polygon(v) => v.iter().map(|p| (p[0], p[1])).collect(),
            Shape::Circle { center, radius } => (0..48)
                .map(|k| {
                    let a = f64::from(k) * std::f64::consts::TAU / 48.0;
                    (center[0] + radius * a.cos(), center[1] + radius * a.sin())
                })
                .collect(),
        }
    }
}

/// Axis-aligned bounds `[xmin, xmax, ymin, ymax]`.
pub type Rect = [f64; 4];

/// One heat-map panel: values on a regular grid over `bounds`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatPanel {
    /// Panel title.
    pub title: String,
    /// The area the grid covers.
    pub bounds: Rect,
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// `nx * ny` values, row `j` (along y) after row `j - 1`; `NaN` draws grey (in collision).
    pub values: Vec<f64>,
    /// Obstacles drawn on top.
    pub shapes: Vec<Shape>,
    /// The goal pose `[x, y, θ]`, drawn as an arrow.
    pub goal: Option<[f64; 3]>,
}

/// A grid of heat maps sharing one colour scale (so exact and predicted compare).
#[derive(Debug, Clone, PartialEq)]
pub struct HeatmapFigure {
    /// Figure title.
    pub title: String,
    /// Panels, row-major.
    pub panels: Vec<HeatPanel>,
    /// Panels per row.
    pub cols: usize,
    /// The value mapped to the top of the colour scale; `None` takes the largest finite value.
    pub vmax: Option<f64>,
}

/// Histograms over shared bin edges, one series per dataset.
#[derive(Debug, Clone, PartialEq)]
pub struct HistogramFigure {
    /// Figure title.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Bin edges, increasing, one more than each series' counts.
    pub edges: Vec<f64>,
    /// `(label, counts)`; drawn as fractions of each series' total.
    pub series: Vec<(String, Vec<f64>)>,
}

/// One path drawn on a trajectory panel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnPath {
    /// The planner's label (also picks the colour, by a fixed table per label).
    pub label: String,
    /// Poses along the path.
    pub poses: Vec<[f64; 3]>,
}

/// A workspace with paths on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPanel {
    /// Panel title.
    pub title: String,
    /// Workspace bounds.
    pub bounds: Rect,
    /// Obstacles.
    pub shapes: Vec<Shape>,
    /// The car's outline in its body frame (x forward), around the reference point.
    pub footprint: Vec<[f64; 2]>,
    /// Start pose.
    pub start: [f64; 3],
    /// Goal pose.
    pub goal: [f64; 3],
    /// Paths, drawn in order.
    pub paths: Vec<DrawnPath>,
}

/// Trajectory panels in a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryFigure {
    /// Figure title.
    pub title: String,
    /// Panels, row-major.
    pub panels: Vec<TrajectoryPanel>,
    /// Panels per row.
    pub cols: usize,
}

/// Grouped bars: one group per category (suite), one bar per series (planner).
#[derive(Debug, Clone, PartialEq)]
pub struct BarFigure {
    /// Figure title.
    pub title: String,
    /// Label of the y axis.
    pub y_label: String,
    /// Group names along x.
    pub categories: Vec<String>,
    /// `(planner, value per category)`; `None` leaves a gap.
    pub series: Vec<(String, Vec<Option<f64>>)>,
    /// Draw the y axis logarithmically (for times that span orders of magnitude).
    pub log_y: bool,
}

/// One point of a front: `(median time s, length ratio, label written beside it)`.
pub type FrontPoint = (f64, f64, String);

/// One suite's length-time front: per series (a heuristic), its points in the order they
/// are joined.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPanel {
    /// Panel title (the suite).
    pub title: String,
    /// `(series label, points)`; a point's label is its search weight.
    pub series: Vec<(String, Vec<FrontPoint>)>,
}

/// Length against median time, one panel per suite.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontFigure {
    /// Figure title.
    pub title: String,
    /// Label of the x axis (the times are drawn in µs).
    pub x_label: String,
    /// Label of the y axis.
    pub y_label: String,
    /// The panels, side by side.
    pub panels: Vec<FrontPanel>,
}

/// The SVG and PNG files one figure was written to.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FigureFiles {
    /// The SVG file.
    pub svg: PathBuf,
    /// The PNG file.
    pub png: PathBuf,
}

/// The colour of a planner in every figure: RRT blue, RRT* orange, c2g magenta (as in the
/// paper), RS green, the best-first search (`+search`) teal and its coarse-first variant
/// (`+coarse`) a darker teal, other c2g variants in related shades.
#[must_use]
pub(crate) fn planner_color(label: &str) -> RGBColor {
    let l = label.to_ascii_lowercase();
    if l.starts_with("rrt*") || l.starts_with("rrtstar") {
        RGBColor(255, 127, 14)
    } else if l.starts_with("rrt") {
        RGBColor(31, 119, 180)
    } else if l.starts_with("rs") || l.contains("reeds") {
        RGBColor(44, 160, 44)
    } else if l.contains("+coarse") {
        RGBColor(0, 128, 128)
    } else if l.contains("+search") {
        RGBColor(23, 190, 207)
    } else if l.contains("uniform") {
        RGBColor(148, 103, 189)
    } else if l.contains("floor") {
        RGBColor(140, 20, 90)
    } else if l.contains("lower") {
        RGBColor(230, 110, 190)
    } else {
        RGBColor(214, 0, 214)
    }
}

/// A perceptually ordered blue-green-yellow colour scale (viridis, by its control points) at
/// `t` in [0, 1].
#[must_use]
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (65.0, 68.0, 135.0),
        (42.0, 120.0, 142.0),
        (34.0, 168.0, 132.0),
        (122.0, 209.0, 81.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let pos = t * (STOPS.len() - 1) as f64;
    let k = (pos.floor() as usize).min(STOPS.len() - 2);
    let f = pos - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let lerp = |x: f64, y: f64| (x + (y - x) * f).round().clamp(0.0, 255.0) as u8;
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// Something drawable on any plotters backend.
trait Draw {
    /// The pixel size of the whole figure.
    fn size(&self) -> (u32, u32);
    /// Draws on `area`; errors are rendered to strings.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `fig` to `dir/stem.svg` and `dir/stem.png`.
fn render(fig: &impl Draw, dir: &Path, stem: &str) -> Result<FigureFiles, EvalError> {
    ensure_font();
    std::fs::create_dir_all(dir).map_err(|e| EvalError::io(dir, e))?;
    let svg = dir.join(format!("{stem}.svg"));
    let png = dir.join(format!("{stem}.png"));
    let plot_err = |message: String| EvalError::Plot { figure: stem.to_string(), message };
    {
        let area = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        fig.draw(&area).map_err(plot_err)?;
        area.present().map_err(|e| plot_err(e.to_string()))?;
    }
    {
        let area = BitMapBackend::new(&png, fig.size()).into_drawing_area();
        fig.draw(&area).map_err(plot_err)?;
        area.present().map_err(|e| plot_err(e.to_string()))?;
    }
    Ok(FigureFiles { svg, png })
}

/// Writes a heat-map figure (SVG and PNG) as `dir/stem.*`.
pub fn write_heatmaps(
    fig: &HeatmapFigure,
    dir: &Path,
    stem: &str,
) -> Result<FigureFiles, EvalError> {
    render(fig, dir, stem)
}

/// Writes a histogram figure (SVG and PNG) as `dir/stem.*`.
pub fn write_histogram(
    fig: &HistogramFigure,
    dir: &Path,
    stem: &str,
) -> Result<FigureFiles, EvalError> {
    render(fig, dir, stem)
}

/// Writes a trajectory figure (SVG and PNG) as `dir/stem.*`.
pub fn write_trajectories(
    fig: &TrajectoryFigure,
    dir: &Path,
    stem: &str,
) -> Result<FigureFiles, EvalError> {
    render(fig, dir, stem)
}

/// Writes a bar chart (SVG and PNG) as `dir/stem.*`.
pub fn write_bars(fig: &BarFigure, dir: &Path, stem: &str) -> Result<FigureFiles, EvalError> {
    render(fig, dir, stem)
}

/// Writes a length-time front figure (SVG and PNG) as `dir/stem.*`.
pub fn write_front(fig: &FrontFigure, dir: &Path, stem: &str) -> Result<FigureFiles, EvalError> {
    render(fig, dir, stem)
}

/// Rows and columns of a grid of `n` panels with at most `cols` a row.
fn grid(n: usize, cols: usize) -> (usize, usize) {
    let cols = cols.clamp(1, n.max(1));
    (n.div_ceil(cols).max(1), cols)
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Splits off a title band of `h` pixels and writes `title` into it.
fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String> {
    area.fill(&WHITE).map_err(err)?;
    area.titled(title, ("sans-serif", 22)).map_err(err)
}

/// The arrow of a pose: a segment from the position along the heading, `len` long.
fn arrow(p: &[f64; 3], len: f64) -> Vec<(f64, f64)> {
    vec![(p[0], p[1]), (p[0] + len * p[2].cos(), p[1] + len * p[2].sin())]
}

/// The footprint outline placed at pose `p`, closed.
fn placed(footprint: &[[f64; 2]], p: &[f64; 3]) -> Vec<(f64, f64)> {
    let (s, c) = p[2].sin_cos();
    let mut v: Vec<(f64, f64)> = footprint
        .iter()
        .map(|q| (p[0] + c * q[0] - s * q[1], p[1] + s * q[0] + c * q[1]))
        .collect();
    if let Some(first) = v.first().copied() {
        v.push(first);
    }
    v
}

impl Draw for HeatmapFigure {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = grid(self.panels.len(), self.cols);
        (cols as u32 * 330 + 90, rows as u32 * 330 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = titled(area, &self.title)?;
        let (main, bar) = body.split_horizontally(body.dim_in_pixel().0 as i32 - 90);
        let vmax = self.vmax.unwrap_or_else(|| {
            self.panels
                .iter()
                .flat_map(|p| p.values.iter().copied())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        });
        let vmax = if vmax > 0.0 { vmax } else { 1.0 };
        let (rows, cols) = grid(self.panels.len(), self.cols);
        for (panel, cell) in self.panels.iter().zip(main.split_evenly((rows, cols))) {
            draw_heat_panel(panel, &cell, vmax)?;
        }
        draw_colorbar(&bar, vmax)
    }
}

fn draw_heat_panel<DB: DrawingBackend>(
    p: &HeatPanel,
    area: &DrawingArea<DB, Shift>,
    vmax: f64,
) -> Result<(), String> {
    let [x0, x1, y0, y1] = p.bounds;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 15))
        .margin(6)
        .x_label_area_size(22)
        .y_label_area_size(30)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().label_style(("sans-serif", 11)).draw().map_err(err)?;
    let (dx, dy) = ((x1 - x0) / p.nx.max(1) as f64, (y1 - y0) / p.ny.max(1) as f64);
    let cells = (0..p.ny).flat_map(|j| (0..p.nx).map(move |i| (i, j))).map(|(i, j)| {
        let v = p.values.get(j * p.nx + i).copied().unwrap_or(f64::NAN);
        let color = if v.is_finite() { viridis(v / vmax) } else { RGBColor(170, 170, 170) };
        let (cx, cy) = (x0 + i as f64 * dx, y0 + j as f64 * dy);
        Rectangle::new([(cx, cy), (cx + dx, cy + dy)], color.filled())
    });
    chart.draw_series(cells).map_err(err)?;
    chart
        .draw_series(
            p.shapes.iter().map(|s| Polygon::new(s.outline(), RGBColor(90, 90, 90).filled())),
        )
        .map_err(err)?;
    if let Some(g) = &p.goal {
        let len = 0.06 * (x1 - x0).max(y1 - y0);
        chart
            .draw_series(std::iter::once(PathElement::new(arrow(g, len), RED.stroke_width(3))))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Circle::new((g[0], g[1]), 4, RED.filled())))
            .map_err(err)?;
    }
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    vmax: f64,
) -> Result<(), String> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(30)
        .margin_bottom(30)
        .margin_right(4)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..vmax)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(err)?;
    let steps = 64;
    chart
        .draw_series((0..steps).map(|k| {
            let (a, b) = (vmax * k as f64 / steps as f64, vmax * (k + 1) as f64 / steps as f64);
            Rectangle::new([(0.0, a), (1.0, b)], viridis(a / vmax).filled())
        }))
        .map_err(err)?;
    Ok(())
}

impl Draw for HistogramFigure {
    fn size(&self) -> (u32, u32) {
        (760, 440)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(err)?;
        let lo = self.edges.first().copied().unwrap_or(0.0);
        let hi = self.edges.last().copied().unwrap_or(1.0);
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let fractions: Vec<Vec<f64>> = self
            .series
            .iter()
            .map(|(_, c)| {
                let total: f64 = c.iter().sum();
                c.iter().map(|v| if total > 0.0 { v / total } else { 0.0 }).collect()
            })
            .collect();
        let top = fractions.iter().flatten().copied().fold(0.0, f64::max).max(1e-3) * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(lo..hi, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc("fraction of pairs")
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(err)?;
        let n = self.series.len().max(1) as f64;
        for (k, ((label, _), frac)) in self.series.iter().zip(&fractions).enumerate() {
            let color = Palette99::pick(k).to_rgba();
            let bars = self.edges.windows(2).zip(frac).filter_map(|(w, v)| {
                let (a, b) = (*w.first()?, *w.get(1)?);
                let width = (b - a) / n;
                let left = a + width * k as f64;
                Some(Rectangle::new([(left, 0.0), (left + width, *v)], color.mix(0.75).filled()))
            });
            chart.draw_series(bars).map_err(err)?.label(label.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
            });
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)
    }
}

impl Draw for TrajectoryFigure {
    /// Panels of 380 × 400 pixels for square bounds; wider ones (the first panel's aspect,
    /// clamped to [1, 3]) get a wider plot, so that a 40 × 30 m site is not stretched.
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = grid(self.panels.len(), self.cols);
        let aspect = self.panels.first().map_or(1.0, |p| {
            let [x0, x1, y0, y1] = p.bounds;
            let a = (x1 - x0) / (y1 - y0);
            if a.is_finite() { a.clamp(1.0, 3.0) } else { 1.0 }
        });
        let width = 60 + (320.0 * aspect).round() as u32;
        (cols as u32 * width, rows as u32 * 400 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = titled(area, &self.title)?;
        let (rows, cols) = grid(self.panels.len(), self.cols);
        for (panel, cell) in self.panels.iter().zip(body.split_evenly((rows, cols))) {
            draw_trajectory_panel(panel, &cell)?;
        }
        Ok(())
    }
}

fn draw_trajectory_panel<DB: DrawingBackend>(
    p: &TrajectoryPanel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let [x0, x1, y0, y1] = p.bounds;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 14))
        .margin(6)
        .x_label_area_size(20)
        .y_label_area_size(28)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .label_style(("sans-serif", 10))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(
            p.shapes.iter().map(|s| Polygon::new(s.outline(), RGBColor(110, 110, 110).filled())),
        )
        .map_err(err)?;
    let extent = (x1 - x0).max(y1 - y0);
    for path in &p.paths {
        let color = planner_color(&path.label);
        let line: Vec<(f64, f64)> = path.poses.iter().map(|q| (q[0], q[1])).collect();
        // Car outlines about every 4 % of the workspace extent along the path.
        let mut outlines = Vec::new();
        let mut since = f64::INFINITY;
        for w in path.poses.windows(2) {
            if let (Some(a), Some(b)) = (w.first(), w.get(1)) {
                since += (a[0] - b[0]).hypot(a[1] - b[1]);
                if since >= 0.04 * extent {
                    outlines.push(placed(&p.footprint, b));
                    since = 0.0;
                }
            }
        }
        chart
            .draw_series(
                outlines.into_iter().map(|o| PathElement::new(o, color.mix(0.35).stroke_width(1))),
            )
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(line, color.stroke_width(2))))
            .map_err(err)?
            .label(path.label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
    }
    for (pose, color) in [(&p.start, BLUE), (&p.goal, RED)] {
        chart
            .draw_series(std::iter::once(Polygon::new(
                placed(&p.footprint, pose),
                color.mix(0.8).filled(),
            )))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                arrow(pose, 0.04 * extent),
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
    }
    if !p.paths.is_empty() {
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 10))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

impl BarFigure {
    /// The category names, centred over their groups at the top of the plot.
    fn category_labels(&self, top: f64) -> Vec<Text<'static, (f64, f64), String>> {
        let style = TextStyle::from(("sans-serif", 14).into_font()).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ),
        );
        self.categories
            .iter()
            .enumerate()
            .map(|(c, name)| Text::new(name.clone(), (c as f64 + 0.5, top), style.clone()))
            .collect()
    }
}

impl Draw for BarFigure {
    fn size(&self) -> (u32, u32) {
        (820, 460)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        area.fill(&WHITE).map_err(err)?;
        let values: Vec<f64> = self
            .series
            .iter()
            .flat_map(|(_, v)| v.iter().flatten().copied())
            .filter(|v| v.is_finite() && (!self.log_y || *v > 0.0))
            .collect();
        let vmax = values.iter().copied().fold(0.0, f64::max);
        let ncat = self.categories.len().max(1);
        let nser = self.series.len().max(1) as f64;
        if self.log_y {
            let vmin = values.iter().copied().fold(f64::INFINITY, f64::min);
            let lo = if vmin.is_finite() { 10f64.powf(vmin.log10().floor()) } else { 1e-3 };
            let hi = if vmax > 0.0 { 10f64.powf(vmax.log10().ceil()).max(lo * 10.0) } else { 1.0 };
            let mut chart = ChartBuilder::on(area)
                .caption(&self.title, ("sans-serif", 20))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(65)
                .build_cartesian_2d(0.0..ncat as f64, (lo..hi).log_scale())
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_desc(self.y_label.as_str())
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            chart.draw_series(self.category_labels(hi)).map_err(err)?;
            for (k, (label, vals)) in self.series.iter().enumerate() {
                let color = planner_color(label);
                let bars = vals.iter().enumerate().filter_map(|(c, v)| {
                    let v = (*v)?;
                    let left = c as f64 + 0.1 + 0.8 * k as f64 / nser;
                    (v > 0.0).then(|| {
                        Rectangle::new([(left, lo), (left + 0.8 / nser, v)], color.filled())
                    })
                });
                chart.draw_series(bars).map_err(err)?.label(label.as_str()).legend(
                    move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()),
                );
            }
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 12))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)
        } else {
            let hi = if vmax > 0.0 { vmax * 1.15 } else { 1.0 };
            let mut chart = ChartBuilder::on(area)
                .caption(&self.title, ("sans-serif", 20))
                .margin(10)
                .x_label_area_size(35)
                .y_label_area_size(65)
                .build_cartesian_2d(0.0..ncat as f64, 0.0..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(0)
                .y_desc(self.y_label.as_str())
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(err)?;
            chart.draw_series(self.category_labels(hi)).map_err(err)?;
            for (k, (label, vals)) in self.series.iter().enumerate() {
                let color = planner_color(label);
                let bars = vals.iter().enumerate().filter_map(|(c, v)| {
                    let v = (*v)?;
                    let left = c as f64 + 0.1 + 0.8 * k as f64 / nser;
                    v.is_finite().then(|| {
                        Rectangle::new([(left, 0.0), (left + 0.8 / nser, v)], color.filled())
                    })
                });
                chart.draw_series(bars).map_err(err)?.label(label.as_str()).legend(
                    move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled()),
                );
            }
            chart
                .configure_series_labels()
                .label_font(("sans-serif", 12))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)
        }
    }
}

impl Draw for FrontFigure {
    fn size(&self) -> (u32, u32) {
        (460 * self.panels.len().max(1) as u32, 440)
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let inner = titled(area, &self.title)?;
        let cells = inner.split_evenly((1, self.panels.len().max(1)));
        for (panel, cell) in self.panels.iter().zip(&cells) {
            draw_front_panel(panel, (&self.x_label, &self.y_label), cell)?;
        }
        Ok(())
    }
}

fn draw_front_panel<DB: DrawingBackend>(
    panel: &FrontPanel,
    (x_label, y_label): (&str, &str),
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String> {
    let points: Vec<(f64, f64)> = panel
        .series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|&(t, l, _)| (t, l)))
        .filter(|(t, l)| t.is_finite() && *t > 0.0 && l.is_finite())
        .collect();
    let tmax = points.iter().fold(0.0f64, |b, p| b.max(p.0));
    let (lmin, lmax) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let thi = if tmax > 0.0 { tmax * 1.25 } else { 1e-3 };
    let pad = if lmax > lmin { 0.1 * (lmax - lmin) } else { 0.001 };
    let (llo, lhi) = if lmin.is_finite() { (lmin - pad, lmax + pad) } else { (0.99, 1.01) };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..thi, llo..lhi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .x_labels(6)
        .x_label_formatter(&|t| format!("{:.0}", t * 1e6))
        .y_desc(y_label)
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(err)?;
    for (label, pts) in &panel.series {
        let color = planner_color(label);
        let drawn: Vec<FrontPoint> = pts
            .iter()
            .filter(|(t, l, _)| t.is_finite() && *t > 0.0 && l.is_finite())
            .cloned()
            .collect();
        chart
            .draw_series(LineSeries::new(drawn.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))
            .map_err(err)?
            .label(label.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], color.stroke_width(2))
            });
        chart
            .draw_series(drawn.iter().map(|p| Circle::new((p.0, p.1), 4, color.filled())))
            .map_err(err)?;
        chart
            .draw_series(drawn.iter().map(|p| {
                Text::new(format!(" {}", p.2), (p.0, p.1), ("sans-serif", 11).into_font())
            }))
            .map_err(err)?;
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 11))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)
}
