//! Drawing: a small figure model (panels of lines over a shared x axis, outline frames, x-y
//! scatter lines) rendered to SVG and PNG in the one style of [`crate::style`].
//!
//! Layout is computed before anything is drawn ([`StackedFigure::layout`]): each panel's
//! plotting rectangle, margins wide enough for its tick labels, and where its legend goes. A
//! legend sits in the first corner of the plotting rectangle (the figure's preferred corner
//! first) whose box covers no sampled point of any line, mark or marker; when every corner is
//! taken, it goes under the figure, in as many columns as fit, and the figure grows to hold it.
//! Drawing returns the boxes it used ([`Layout`]), which the layout tests check against the
//! data, and every text of the SVG is checked against the canvas by parsing it back
//! ([`text_boxes`]).

use crate::style::{self, px, upx, GRID, LABEL_FONT, LEGEND_FONT, LINE_WIDTH, TICK_FONT};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

pub use crate::style::{register_bundled_font, PALETTE, PANEL_HEIGHT, WIDTH};

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("figure {}: {message}", path.display())]
pub struct FigureError {
    /// The file being written.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// One line of a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry ("" for none).
    pub label: String,
    /// x values.
    pub x: Vec<f64>,
    /// y values.
    pub y: Vec<f64>,
    /// Index into [`PALETTE`].
    pub color: usize,
    /// Dashed rather than solid.
    pub dashed: bool,
    /// Draw a marker at each point.
    pub markers: bool,
    /// Marker radius, print px.
    pub marker_size: u32,
    /// Join the points (false: markers only, e.g. measurements).
    pub joined: bool,
}

impl Line {
    /// A solid line in palette colour `color`.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, color: usize) -> Line {
        Line {
            label: label.into(),
            x,
            y,
            color,
            dashed: false,
            markers: false,
            marker_size: 9,
            joined: true,
        }
    }

    /// Points only, black, for measured data.
    pub fn measured(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Line {
        Line {
            markers: true,
            marker_size: 6,
            joined: false,
            ..Line::new(label, x, y, 0)
        }
    }
}

/// A horizontal band of reference values across the whole x range.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower and upper y.
    pub y: (f64, f64),
    /// Legend entry.
    pub label: String,
}

/// A vertical reference line.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Its x.
    pub x: f64,
    /// Legend entry.
    pub label: String,
}

/// A panel: lines sharing the figure's x axis, with optional shaded x intervals, reference
/// bands and vertical marks.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// y-axis label with units.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// x intervals to shade (e.g. slack cables).
    pub shaded: Vec<(f64, f64)>,
    /// Legend entry for the shading.
    pub shaded_label: String,
    /// Horizontal bands (e.g. the paper's measured range), behind the lines.
    pub bands: Vec<Band>,
    /// Vertical marks (e.g. the paper's inflation time).
    pub marks: Vec<Mark>,
}

/// The corner a panel's legend prefers (it moves when the data are there).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Corner {
    /// Upper right (the default).
    #[default]
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower right.
    LowerRight,
    /// Lower left.
    LowerLeft,
}

/// Panels stacked over one x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StackedFigure {
    /// x-axis label with units (drawn under the bottom panel).
    pub x_label: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Leave a margin at both x ends (for markers); time series fill the axis instead.
    pub pad_x: bool,
    /// Preferred legend corner of every panel.
    pub legend: Corner,
}

/// One frame of a filmstrip: outlines in a plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Caption, e.g. "t = 20.10 s".
    pub caption: String,
    /// Solid outlines (closed).
    pub outlines: Vec<Vec<[f64; 2]>>,
    /// Dashed outlines (closed), e.g. the undeformed wall.
    pub dashed: Vec<Vec<[f64; 2]>>,
}

/// Frames in a grid, all with the same equal-aspect limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Filmstrip {
    /// Columns of the grid.
    pub columns: usize,
    /// Axis labels (horizontal, vertical) with units.
    pub axis_labels: (String, String),
    /// Half-width of the square view, in the outlines' units.
    pub half_width: f64,
    /// The frames.
    pub frames: Vec<Frame>,
    /// What the dashed outlines are, for the footer (e.g. "undeformed wall").
    pub dashed_label: String,
}

/// An axis-aligned box in print px, y down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    /// Whether `p` lies inside, the box grown by `pad` on every side.
    pub fn contains(&self, p: [f64; 2], pad: f64) -> bool {
        p[0] >= self.x0 - pad
            && p[0] <= self.x1 + pad
            && p[1] >= self.y0 - pad
            && p[1] <= self.y1 + pad
    }

    /// Whether `other` lies inside this box (to `tol`).
    pub fn encloses(&self, other: &Rect, tol: f64) -> bool {
        other.x0 >= self.x0 - tol
            && other.y0 >= self.y0 - tol
            && other.x1 <= self.x1 + tol
            && other.y1 <= self.y1 + tol
    }
}

/// What a drawing used, in print px: the canvas, each plotting rectangle, each legend box,
/// and every sampled point of the data (vertices, points every few px along lines, markers
/// with their radius).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Layout {
    /// The canvas size.
    pub canvas: (f64, f64),
    /// Plotting rectangles.
    pub plots: Vec<Rect>,
    /// Legend boxes (inside a plot or in the footer).
    pub legends: Vec<Rect>,
    /// Data points: (x, y, radius).
    pub data: Vec<[f64; 3]>,
}

/// Something that draws itself on any plotters backend.
pub trait Draw {
    /// Size in print px (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws on `root`, a canvas [`style::SUPERSAMPLE`] times the print size; returns the
    /// boxes it used.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Layout, String>;
}

/// The SVG (print size, exact coordinates) of a figure and the boxes it used.
pub fn render_svg(fig: &impl Draw) -> Result<(String, Layout), String> {
    register_bundled_font();
    let size = fig.size();
    let mut canvas = String::new();
    let layout = {
        let root =
            SVGBackend::with_string(&mut canvas, (upx(size.0), upx(size.1))).into_drawing_area();
        let layout = fig.draw(&root)?;
        root.present().map_err(err)?;
        layout
    };
    Ok((style::print_svg(&canvas, size), layout))
}

/// Writes `dir/name.svg` and `dir/name.png` (resvg, 300 px/in); returns both paths.
pub fn save(fig: &impl Draw, dir: &Path, name: &str) -> Result<Vec<PathBuf>, FigureError> {
    std::fs::create_dir_all(dir).map_err(|e| FigureError {
        path: dir.to_path_buf(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let svg_path = dir.join(format!("{name}.svg"));
    let png_path = dir.join(format!("{name}.png"));
    let (svg, _) = render_svg(fig).map_err(|message| FigureError {
        path: svg_path.clone(),
        message,
    })?;
    style::write_svg_and_png(&svg, fig.size(), &svg_path, &png_path)
        .map_err(|(path, message)| FigureError { path, message })?;
    Ok(vec![png_path, svg_path])
}

/// The boxes (print px) of every text of an SVG written by [`render_svg`], as resvg lays them
/// out with the bundled font, with the canvas size.
pub fn text_boxes(svg: &str) -> Result<((f64, f64), Vec<Rect>), String> {
    let tree = style::parse_svg(svg)?;
    let size = tree.size();
    // The tree is in CSS px of the print size (96 px/in): scale to print px (300 px/in).
    let scale = f64::from(style::DPI) / 96.0;
    let mut out = Vec::new();
    fn walk(group: &resvg::usvg::Group, out: &mut Vec<resvg::usvg::Rect>) {
        for node in group.children() {
            match node {
                resvg::usvg::Node::Group(g) => walk(g, out),
                resvg::usvg::Node::Text(t) => out.push(t.abs_bounding_box()),
                _ => {}
            }
        }
    }
    let mut rects = Vec::new();
    walk(tree.root(), &mut rects);
    for r in rects {
        out.push(Rect {
            x0: f64::from(r.left()) * scale,
            y0: f64::from(r.top()) * scale,
            x1: f64::from(r.right()) * scale,
            y1: f64::from(r.bottom()) * scale,
        });
    }
    let canvas = (
        (f64::from(size.width()) * scale).round(),
        (f64::from(size.height()) * scale).round(),
    );
    Ok((canvas, out))
}

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Limits with a 5 % margin; a flat or empty range is widened so the axis can be drawn.
fn limits<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (lo.abs() + hi.abs()).max(1e-300) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let m = 0.05 * (hi - lo);
    (lo - m, hi + m)
}

/// Decimals that resolve ticks about `range / 5` apart.
fn tick_decimals(range: (f64, f64)) -> usize {
    let step = (range.1 - range.0).abs() / 5.0;
    if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 12.0) as usize
    } else {
        0
    }
}

/// A tick label with `decimals` places; exponent form for very large or small magnitudes, and
/// a plain "0" for values that are zero to the axis's resolution.
fn tick_label(v: f64, decimals: usize) -> String {
    let a = v.abs();
    if a < 0.5 * 10f64.powi(-(decimals as i32)) {
        "0".into()
    } else if a >= 1e6 || decimals > 5 {
        format!("{v:.1e}")
    } else {
        format!("{v:.decimals$}")
    }
}

/// The widest tick label an axis over `range` can get, print px.
fn widest_tick(range: (f64, f64)) -> f64 {
    let d = tick_decimals(range);
    [range.0, range.1, 0.5 * (range.0 + range.1)]
        .iter()
        .map(|&v| style::text_size(&tick_label(v, d), TICK_FONT).0)
        .fold(0.0, f64::max)
}

fn line_style(line: &Line) -> ShapeStyle {
    PALETTE[line.color % PALETTE.len()].stroke_width(upx(LINE_WIDTH))
}

/// One legend entry: what its sample shows.
#[derive(Debug, Clone, PartialEq)]
enum Sample {
    Line(Line),
    Shade,
    Band,
    Mark,
}

#[derive(Debug, Clone, PartialEq)]
struct Entry {
    label: String,
    sample: Sample,
}

/// Width of a legend sample, its gap to the text, the padding and the row height, print px.
const SAMPLE_W: f64 = 56.0;
const SAMPLE_GAP: f64 = 10.0;
const LEGEND_PAD: f64 = 10.0;
const ROW_H: f64 = 36.0;
/// Space between a legend and the plotting rectangle's edge, print px.
const LEGEND_INSET: f64 = 8.0;

fn entries(panel: &Panel) -> Vec<Entry> {
    let mut out = Vec::new();
    if !panel.shaded_label.is_empty() && !panel.shaded.is_empty() {
        out.push(Entry {
            label: panel.shaded_label.clone(),
            sample: Sample::Shade,
        });
    }
    for b in &panel.bands {
        out.push(Entry {
            label: b.label.clone(),
            sample: Sample::Band,
        });
    }
    for l in panel.lines.iter().filter(|l| !l.label.is_empty()) {
        out.push(Entry {
            label: l.label.clone(),
            sample: Sample::Line(l.clone()),
        });
    }
    for m in panel.marks.iter().filter(|m| !m.label.is_empty()) {
        out.push(Entry {
            label: m.label.clone(),
            sample: Sample::Mark,
        });
    }
    out
}

fn legend_size(entries: &[Entry]) -> (f64, f64) {
    let text = entries
        .iter()
        .map(|e| style::text_size(&e.label, LEGEND_FONT).0)
        .fold(0.0, f64::max);
    (
        2.0 * LEGEND_PAD + SAMPLE_W + SAMPLE_GAP + text,
        2.0 * LEGEND_PAD + ROW_H * entries.len() as f64,
    )
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, PartialEq)]
pub enum LegendPlace {
    /// No entries.
    None,
    /// Inside the plotting rectangle, in this box.
    Inside(Rect),
    /// In the figure's footer.
    Footer,
}

/// A linear map from data to print px over a plotting rectangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame2 {
    /// The rectangle.
    pub rect: Rect,
    /// x limits.
    pub x: (f64, f64),
    /// y limits.
    pub y: (f64, f64),
}

impl Frame2 {
    /// Print px of a data point.
    pub fn map(&self, x: f64, y: f64) -> [f64; 2] {
        let r = &self.rect;
        [
            r.x0 + (x - self.x.0) / (self.x.1 - self.x.0) * (r.x1 - r.x0),
            r.y1 - (y - self.y.0) / (self.y.1 - self.y.0) * (r.y1 - r.y0),
        ]
    }
}

/// Points every ≈ 6 print px along the segments of `pts` (print px), and the vertices.
fn sample_polyline(pts: &[[f64; 2]], radius: f64, out: &mut Vec<[f64; 3]>) {
    for (i, p) in pts.iter().enumerate() {
        out.push([p[0], p[1], radius]);
        if let Some(q) = pts.get(i + 1) {
            let n = ((q[0] - p[0]).hypot(q[1] - p[1]) / 6.0).ceil().min(2000.0) as usize;
            for k in 1..n {
                let t = k as f64 / n as f64;
                out.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]), radius]);
            }
        }
    }
}

/// Finite segments of a line (a non-finite value breaks it).
fn segments(line: &Line) -> Vec<Vec<(f64, f64)>> {
    let mut segs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for (&x, &y) in line.x.iter().zip(&line.y) {
        if x.is_finite() && y.is_finite() {
            segs.last_mut().expect("never empty").push((x, y));
        } else if !segs.last().expect("never empty").is_empty() {
            segs.push(Vec::new());
        }
    }
    segs.retain(|s| !s.is_empty());
    segs
}

/// The data of a panel as sampled print-px points over `frame`.
fn panel_points(panel: &Panel, frame: &Frame2) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    let half_line = 0.5 * f64::from(LINE_WIDTH);
    for line in &panel.lines {
        let radius = if line.markers {
            f64::from(line.marker_size).max(half_line)
        } else {
            half_line
        };
        for seg in segments(line) {
            let pts: Vec<[f64; 2]> = seg.iter().map(|&(x, y)| frame.map(x, y)).collect();
            if line.joined {
                sample_polyline(&pts, radius, &mut out);
            } else {
                out.extend(pts.iter().map(|p| [p[0], p[1], radius]));
            }
        }
    }
    for m in &panel.marks {
        let pts = [frame.map(m.x, frame.y.0), frame.map(m.x, frame.y.1)];
        sample_polyline(&pts, half_line, &mut out);
    }
    out
}

/// The computed layout of a [`StackedFigure`].
#[derive(Debug, Clone, PartialEq)]
pub struct StackedLayout {
    /// Canvas size, print px.
    pub size: (u32, u32),
    /// Each panel's frame.
    pub frames: Vec<Frame2>,
    /// Each panel's legend.
    pub legends: Vec<LegendPlace>,
    /// The footer legend: its top edge, columns and entries' column width.
    footer: Option<(f64, usize, f64)>,
    footer_entries: Vec<Entry>,
    /// Margins: left label area and right margin, print px.
    y_area: f64,
    right: f64,
    /// The x label area of the bottom panel.
    x_area: f64,
}

impl StackedFigure {
    /// The x range of the figure.
    fn x_range(&self) -> (f64, f64) {
        let r = limits(self.panels.iter().flat_map(|p| {
            p.lines
                .iter()
                .flat_map(|l| l.x.iter())
                .chain(p.marks.iter().map(|m| &m.x))
        }));
        if self.pad_x {
            r
        } else {
            // Undo the 5 % margin of `limits`: a time axis ends where the data end.
            let m = (r.1 - r.0) / 22.0;
            (r.0 + m, r.1 - m)
        }
    }

    /// Plotting rectangles, legend places and the canvas size (see the module docs).
    pub fn layout(&self) -> StackedLayout {
        let n = self.panels.len().max(1);
        let x_range = self.x_range();
        let y_ranges: Vec<(f64, f64)> = self
            .panels
            .iter()
            .map(|p| {
                limits(
                    p.lines
                        .iter()
                        .flat_map(|l| l.y.iter())
                        .chain(p.bands.iter().flat_map(|b| [&b.y.0, &b.y.1])),
                )
            })
            .collect();
        // Room for the widest y tick label, the rotated y label and a gap.
        let y_area = y_ranges.iter().map(|&r| widest_tick(r)).fold(0.0, f64::max)
            + 1.3 * f64::from(LABEL_FONT)
            + 30.0;
        // The last x tick label is centred on its tick, which may sit at the axis end.
        let right = (0.5 * widest_tick(x_range) + 8.0).max(28.0);
        let x_area = 2.6 * f64::from(LABEL_FONT) + 10.0;
        let (top_margin, gap_area) = (14.0, 36.0);
        let w = f64::from(WIDTH);
        let mut frames = Vec::new();
        let mut top = 0.0;
        for (i, &y) in y_ranges.iter().enumerate() {
            let last = i + 1 == n;
            let h = f64::from(PANEL_HEIGHT) + if last { 70.0 } else { 0.0 };
            let bottom_area = if last { x_area } else { gap_area };
            frames.push(Frame2 {
                rect: Rect {
                    x0: 16.0 + y_area,
                    y0: top + top_margin,
                    x1: w - right,
                    y1: top + h - bottom_area,
                },
                x: x_range,
                y,
            });
            top += h;
        }
        let mut legends = Vec::new();
        let mut footer_entries: Vec<Entry> = Vec::new();
        for (panel, frame) in self.panels.iter().zip(&frames) {
            let e = entries(panel);
            if e.is_empty() {
                legends.push(LegendPlace::None);
                continue;
            }
            let (lw, lh) = legend_size(&e);
            let points = panel_points(panel, frame);
            let r = frame.rect;
            let corners = {
                use Corner::*;
                let all = [UpperRight, UpperLeft, LowerRight, LowerLeft];
                let mut v = vec![self.legend];
                v.extend(all.iter().filter(|c| **c != self.legend));
                v
            };
            let place = corners.iter().find_map(|c| {
                let (left, upper) = match c {
                    Corner::UpperRight => (false, true),
                    Corner::UpperLeft => (true, true),
                    Corner::LowerRight => (false, false),
                    Corner::LowerLeft => (true, false),
                };
                let x0 = if left {
                    r.x0 + LEGEND_INSET
                } else {
                    r.x1 - LEGEND_INSET - lw
                };
                let y0 = if upper {
                    r.y0 + LEGEND_INSET
                } else {
                    r.y1 - LEGEND_INSET - lh
                };
                let b = Rect {
                    x0,
                    y0,
                    x1: x0 + lw,
                    y1: y0 + lh,
                };
                let fits = b.x0 >= r.x0 && b.y0 >= r.y0 && b.x1 <= r.x1 && b.y1 <= r.y1;
                // A margin of a few px: plotters rounds to its canvas grid.
                let free = points.iter().all(|p| !b.contains([p[0], p[1]], p[2] + 3.0));
                (fits && free).then_some(b)
            });
            match place {
                Some(b) => legends.push(LegendPlace::Inside(b)),
                None => {
                    legends.push(LegendPlace::Footer);
                    for entry in e {
                        if !footer_entries.iter().any(|f| f.label == entry.label) {
                            footer_entries.push(entry);
                        }
                    }
                }
            }
        }
        let footer = (!footer_entries.is_empty()).then(|| {
            let (lw, _) = legend_size(&footer_entries);
            let usable = w - 2.0 * LEGEND_INSET;
            let columns = ((usable / lw).floor() as usize).clamp(1, 3);
            (top + LEGEND_INSET, columns, lw.min(usable))
        });
        let mut h = top;
        if let Some((_, cols, _)) = footer {
            let rows = footer_entries.len().div_ceil(cols);
            h += 2.0 * LEGEND_INSET + 2.0 * LEGEND_PAD + ROW_H * rows as f64;
        }
        StackedLayout {
            size: (WIDTH, h.ceil() as u32),
            frames,
            legends,
            footer,
            footer_entries,
            y_area,
            right,
            x_area,
        }
    }
}

/// Draws a legend box with `entries` in `columns` columns of width `col_w` at `origin`.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    origin: (f64, f64),
    columns: usize,
    col_w: f64,
) -> Result<Rect, String> {
    let rows = entries.len().div_ceil(columns.max(1));
    let b = Rect {
        x0: origin.0,
        y0: origin.1,
        x1: origin.0 + col_w * columns.min(entries.len()).max(1) as f64,
        y1: origin.1 + 2.0 * LEGEND_PAD + ROW_H * rows as f64,
    };
    root.draw(&Rectangle::new(
        [(px(b.x0), px(b.y0)), (px(b.x1), px(b.y1))],
        WHITE.mix(0.9).filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new(
        [(px(b.x0), px(b.y0)), (px(b.x1), px(b.y1))],
        RGBColor(180, 180, 180).stroke_width(upx(1)),
    ))
    .map_err(err)?;
    let font = TextStyle::from((style::FONT_FAMILY, f64::from(upx(LEGEND_FONT))).into_font())
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (k, e) in entries.iter().enumerate() {
        let (col, row) = (k / rows, k % rows);
        let x = b.x0 + LEGEND_PAD + col as f64 * col_w;
        let y = b.y0 + LEGEND_PAD + ROW_H * (row as f64 + 0.5);
        let (sx0, sx1) = (x, x + SAMPLE_W);
        match &e.sample {
            Sample::Line(l) => {
                let s = line_style(l);
                if l.joined {
                    if l.dashed {
                        // Short dashes at both ends, so that a marker in the middle leaves
                        // the gaps visible.
                        let dashes: &[(f64, f64)] = if l.markers {
                            &[(0.0, 0.2), (0.8, 1.0)]
                        } else {
                            &[(0.0, 0.4), (0.6, 1.0)]
                        };
                        for &(a, c) in dashes {
                            root.draw(&PathElement::new(
                                vec![
                                    (px(sx0 + a * SAMPLE_W), px(y)),
                                    (px(sx0 + c * SAMPLE_W), px(y)),
                                ],
                                s,
                            ))
                            .map_err(err)?;
                        }
                    } else {
                        root.draw(&PathElement::new(
                            vec![(px(sx0), px(y)), (px(sx1), px(y))],
                            s,
                        ))
                        .map_err(err)?;
                    }
                }
                if l.markers {
                    let r = f64::from(l.marker_size.min(9));
                    root.draw(&Circle::new(
                        (px(0.5 * (sx0 + sx1)), px(y)),
                        upx(r as u32),
                        s.filled(),
                    ))
                    .map_err(err)?;
                }
            }
            Sample::Shade | Sample::Band => {
                let color = if e.sample == Sample::Shade {
                    style::SHADE.mix(0.35)
                } else {
                    style::BAND.mix(0.3)
                };
                root.draw(&Rectangle::new(
                    [(px(sx0), px(y - 10.0)), (px(sx1), px(y + 10.0))],
                    color.filled(),
                ))
                .map_err(err)?;
            }
            Sample::Mark => {
                let s = style::MARK.stroke_width(upx(2));
                for (a, c) in [(0.0, 0.25), (0.375, 0.625), (0.75, 1.0)] {
                    root.draw(&PathElement::new(
                        vec![
                            (px(sx0 + a * SAMPLE_W), px(y)),
                            (px(sx0 + c * SAMPLE_W), px(y)),
                        ],
                        s,
                    ))
                    .map_err(err)?;
                }
            }
        }
        root.draw(&Text::new(
            e.label.clone(),
            (px(sx1 + SAMPLE_GAP), px(y)),
            font.clone(),
        ))
        .map_err(err)?;
    }
    Ok(b)
}

impl Draw for StackedFigure {
    fn size(&self) -> (u32, u32) {
        self.layout().size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Layout, String> {
        let plan = self.layout();
        root.fill(&WHITE).map_err(err)?;
        let mut layout = Layout {
            canvas: (f64::from(plan.size.0), f64::from(plan.size.1)),
            ..Layout::default()
        };
        let n = self.panels.len();
        let mut top = 0.0;
        for (i, (panel, frame)) in self.panels.iter().zip(&plan.frames).enumerate() {
            let last = i + 1 == n;
            let h = f64::from(PANEL_HEIGHT) + if last { 70.0 } else { 0.0 };
            let area = root
                .clone()
                .shrink((0, px(top)), (upx(WIDTH), px(h) as u32));
            let r = frame.rect;
            let (x_range, y_range) = (frame.x, frame.y);
            let mut chart = ChartBuilder::on(&area)
                .margin_top(px(r.y0 - top))
                .margin_right(px(plan.right))
                .margin_left(px(16.0))
                .x_label_area_size(px(if last { plan.x_area } else { top + h - r.y1 }))
                .y_label_area_size(px(plan.y_area))
                .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)
                .map_err(err)?;
            let (xd, yd) = (tick_decimals(x_range), tick_decimals(y_range));
            let x_fmt = |v: &f64| {
                if last {
                    tick_label(*v, xd)
                } else {
                    String::new()
                }
            };
            let y_fmt = |v: &f64| tick_label(*v, yd);
            // The rotated y label is centred on the plotting rectangle: shrink it until it
            // fits that height, so that it never leaves the canvas.
            let mut label_font = LABEL_FONT;
            while label_font > 20 && style::text_size(&panel.y_label, label_font).0 > r.y1 - r.y0 {
                label_font -= 2;
            }
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(panel.y_label.as_str())
                .axis_desc_style((style::FONT_FAMILY, upx(label_font)))
                .label_style((style::FONT_FAMILY, upx(TICK_FONT)))
                .x_labels(6)
                .y_labels(5)
                .set_all_tick_mark_size(px(8.0))
                .axis_style(BLACK.stroke_width(upx(2)))
                .light_line_style(WHITE.mix(0.0))
                .bold_line_style(GRID.stroke_width(upx(1)))
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt);
            if last {
                mesh.x_desc(self.x_label.as_str());
            }
            mesh.draw().map_err(err)?;
            for b in &panel.bands {
                chart
                    .draw_series([Rectangle::new(
                        [(x_range.0, b.y.0), (x_range.1, b.y.1)],
                        style::BAND.mix(0.3).filled(),
                    )])
                    .map_err(err)?;
            }
            let shade = style::SHADE.mix(0.35);
            chart
                .draw_series(panel.shaded.iter().map(|&(a, b)| {
                    Rectangle::new([(a, y_range.0), (b, y_range.1)], shade.filled())
                }))
                .map_err(err)?;
            for m in &panel.marks {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(m.x, y_range.0), (m.x, y_range.1)],
                        upx(8),
                        upx(6),
                        style::MARK.stroke_width(upx(2)),
                    ))
                    .map_err(err)?;
            }
            for line in &panel.lines {
                let s = line_style(line);
                let segs = segments(line);
                if line.joined {
                    for seg in &segs {
                        if line.dashed {
                            chart
                                .draw_series(DashedLineSeries::new(
                                    seg.clone(),
                                    upx(14),
                                    upx(10),
                                    s,
                                ))
                                .map_err(err)?;
                        } else {
                            chart
                                .draw_series(LineSeries::new(seg.clone(), s))
                                .map_err(err)?;
                        }
                    }
                }
                if line.markers {
                    chart
                        .draw_series(
                            segs.iter()
                                .flatten()
                                .map(|&p| Circle::new(p, upx(line.marker_size), s.filled())),
                        )
                        .map_err(err)?;
                }
            }
            // The layout record uses plotters' own mapping, so that a test of it checks what
            // was drawn rather than what was planned.
            let actual = {
                let s = f64::from(style::SUPERSAMPLE);
                let a = chart.backend_coord(&(x_range.0, y_range.0));
                let b = chart.backend_coord(&(x_range.1, y_range.1));
                Frame2 {
                    rect: Rect {
                        x0: f64::from(a.0) / s,
                        y0: f64::from(b.1) / s,
                        x1: f64::from(b.0) / s,
                        y1: f64::from(a.1) / s,
                    },
                    ..*frame
                }
            };
            layout.plots.push(actual.rect);
            layout.data.extend(panel_points(panel, &actual));
            if let LegendPlace::Inside(b) = &plan.legends[i] {
                let e = entries(panel);
                let (lw, _) = legend_size(&e);
                layout
                    .legends
                    .push(draw_legend(root, &e, (b.x0, b.y0), 1, lw)?);
            }
            top += h;
        }
        if let Some((y, cols, col_w)) = plan.footer {
            let width = col_w * cols.min(plan.footer_entries.len()) as f64;
            let x = 0.5 * (f64::from(WIDTH) - width);
            layout.legends.push(draw_legend(
                root,
                &plan.footer_entries,
                (x, y),
                cols,
                col_w,
            )?);
        }
        Ok(layout)
    }
}

/// Heights of a filmstrip's parts, print px: caption row, cell, footer line, scale bar.
const CAPTION_H: f64 = 44.0;
const CELL_H: f64 = 300.0;
const FOOTER_LINE: f64 = 36.0;
const BAR_H: f64 = 56.0;

impl Filmstrip {
    /// Caption font size and lines: one line at the largest size from the tick size down to
    /// 22 px that fits every cell, else wrapped at 22 px.
    fn captions(&self) -> (u32, usize) {
        let width = f64::from(WIDTH) / self.columns.max(1) as f64 - 16.0;
        for size in (22..=TICK_FONT).rev().step_by(2) {
            if self
                .frames
                .iter()
                .all(|f| style::text_size(&f.caption, size).0 <= width)
            {
                return (size, 1);
            }
        }
        let lines = self
            .frames
            .iter()
            .map(|f| style::wrap(&f.caption, 22, width).len())
            .max()
            .unwrap_or(1);
        (22, lines)
    }

    /// Height of the caption row and of a whole cell, print px.
    fn cell_heights(&self) -> (f64, f64) {
        let (size, lines) = self.captions();
        let caption = 14.0 + 1.2 * f64::from(size) * lines as f64;
        let caption = caption.max(CAPTION_H);
        (caption, CELL_H - CAPTION_H + caption)
    }

    fn footer_lines(&self) -> Vec<String> {
        let text = format!(
            "horizontal: {}, vertical: {}; dashed: {}",
            self.axis_labels.0, self.axis_labels.1, self.dashed_label
        );
        style::wrap(&text, LEGEND_FONT, f64::from(WIDTH) - 40.0)
    }
}

impl Draw for Filmstrip {
    fn size(&self) -> (u32, u32) {
        let rows = self.frames.len().div_ceil(self.columns.max(1)) as f64;
        let footer = 12.0 + FOOTER_LINE * self.footer_lines().len() as f64 + BAR_H;
        (WIDTH, (rows * self.cell_heights().1 + footer).ceil() as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Layout, String> {
        root.fill(&WHITE).map_err(err)?;
        let (w, h) = self.size();
        let mut layout = Layout {
            canvas: (f64::from(w), f64::from(h)),
            ..Layout::default()
        };
        let cols = self.columns.max(1);
        let rows = self.frames.len().div_ceil(cols);
        let (caption_h, cell_h) = self.cell_heights();
        let (size, _) = self.captions();
        let grid_h = rows as f64 * cell_h;
        let cell_w = f64::from(WIDTH) / cols as f64;
        let r = self.half_width;
        let side = (cell_w.min(cell_h - caption_h) - 8.0).max(1.0);
        for (k, frame) in self.frames.iter().enumerate() {
            let (row, col) = (k / cols, k % cols);
            let (cx, cy) = (col as f64 * cell_w, row as f64 * cell_h);
            // Caption above, in as many lines as it needs at the size every cell fits.
            for (j, line) in style::wrap(&frame.caption, size, cell_w - 16.0)
                .into_iter()
                .enumerate()
            {
                root.draw(&Text::new(
                    line,
                    (
                        px(cx + 8.0),
                        px(cy + 8.0 + 1.2 * f64::from(size) * j as f64),
                    ),
                    (style::FONT_FAMILY, f64::from(upx(size))).into_font(),
                ))
                .map_err(err)?;
            }
            // Then the largest centred square: equal aspect by construction.
            let x0 = cx + 0.5 * (cell_w - side);
            let y0 = cy + caption_h + 0.5 * (cell_h - caption_h - side);
            let map = |p: [f64; 2]| -> (i32, i32) {
                (
                    px(x0 + (p[0] + r) / (2.0 * r) * side),
                    px(y0 + (r - p[1]) / (2.0 * r) * side),
                )
            };
            let closed = |o: &Vec<[f64; 2]>| -> Vec<(i32, i32)> {
                o.iter().chain(o.first()).map(|&p| map(p)).collect()
            };
            for o in &frame.dashed {
                let pts = closed(o);
                root.draw(&DashedPathElement::new(
                    pts,
                    upx(10),
                    upx(8),
                    RGBColor(120, 120, 120).stroke_width(upx(2)),
                ))
                .map_err(err)?;
            }
            for o in &frame.outlines {
                root.draw(&PathElement::new(
                    closed(o),
                    PALETTE[1].stroke_width(upx(LINE_WIDTH)),
                ))
                .map_err(err)?;
            }
            // The fairlead (centre) as a small cross.
            let c = 0.06 * r;
            for seg in [[[-c, 0.0], [c, 0.0]], [[0.0, -c], [0.0, c]]] {
                root.draw(&PathElement::new(
                    vec![map(seg[0]), map(seg[1])],
                    BLACK.stroke_width(upx(2)),
                ))
                .map_err(err)?;
            }
            layout.plots.push(Rect {
                x0,
                y0,
                x1: x0 + side,
                y1: y0 + side,
            });
        }
        // Footer: what the axes are (wrapped to the width), and a scale bar of a round length.
        let font = (style::FONT_FAMILY, f64::from(upx(LEGEND_FONT))).into_font();
        let mut y = grid_h + 12.0;
        for line in self.footer_lines() {
            root.draw(&Text::new(line, (px(20.0), px(y)), font.clone()))
                .map_err(err)?;
            y += FOOTER_LINE;
        }
        let bar = 10.0; // in the outlines' units (mm)
        let bar_px = bar / (2.0 * r) * side;
        root.draw(&PathElement::new(
            vec![(px(20.0), px(y + 20.0)), (px(20.0 + bar_px), px(y + 20.0))],
            BLACK.stroke_width(upx(4)),
        ))
        .map_err(err)?;
        root.draw(&Text::new(
            format!("{bar:.0} mm"),
            (px(30.0 + bar_px), px(y + 4.0)),
            font,
        ))
        .map_err(err)?;
        Ok(layout)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(label: &str, color: usize, rising: bool) -> Line {
        let x: Vec<f64> = (0..=100).map(|i| i as f64 / 10.0).collect();
        let y = x
            .iter()
            .map(|&t| if rising { t } else { 10.0 - t })
            .collect();
        Line::new(label, x, y, color)
    }

    /// The layout test of the issue: every text inside the canvas, no legend over a data
    /// point, for figures that push each rule (a rising line under the upper-right corner,
    /// a dozen runs that fill every corner, long captions and footers).
    fn check(fig: &impl Draw, name: &str) -> Layout {
        let (svg, layout) = render_svg(fig).unwrap();
        let (canvas, texts) = text_boxes(&svg).unwrap();
        let (w, h) = fig.size();
        assert_eq!(canvas, (f64::from(w), f64::from(h)), "{name}");
        let whole = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: canvas.0,
            y1: canvas.1,
        };
        assert!(!texts.is_empty(), "{name}: no text found");
        for t in &texts {
            assert!(
                whole.encloses(t, 0.5),
                "{name}: a text at {t:?} leaves the {canvas:?} canvas"
            );
        }
        for l in &layout.legends {
            assert!(
                whole.encloses(l, 0.5),
                "{name}: legend {l:?} leaves the canvas"
            );
            for p in &layout.data {
                assert!(
                    !l.contains([p[0], p[1]], p[2]),
                    "{name}: legend {l:?} covers the data point {p:?}"
                );
            }
        }
        layout
    }

    #[test]
    fn a_legend_moves_off_a_rising_line_and_every_text_stays_on_the_canvas() {
        let fig = StackedFigure {
            x_label: "time (s)".into(),
            panels: vec![Panel {
                y_label: "thrust from the jet (mN)".into(),
                lines: vec![
                    ramp("ring, 2πf", 1, true),
                    ramp("lumped, paper rate", 2, true),
                ],
                ..Panel::default()
            }],
            ..StackedFigure::default()
        };
        let layout = check(&fig, "rising");
        assert_eq!(layout.legends.len(), 1);
        // The preferred upper right is on the line: the legend went to the upper left.
        let (l, p) = (layout.legends[0], layout.plots[0]);
        assert!(
            l.x0 < 0.5 * (p.x0 + p.x1) && l.y0 < 0.5 * (p.y0 + p.y1),
            "{l:?} in {p:?}"
        );
    }

    #[test]
    fn a_dozen_runs_that_fill_every_corner_get_their_legend_under_the_figure() {
        let lines: Vec<Line> = (0..12)
            .map(|i| {
                let mut l = ramp(
                    &format!("ring, 2πf, nozzle {} of 6", i / 2 + 1),
                    i,
                    i % 2 == 0,
                );
                l.dashed = i >= PALETTE.len();
                l
            })
            .collect();
        let fig = StackedFigure {
            x_label: "time since the start of the last 3 cycles (s)".into(),
            panels: vec![Panel {
                y_label: "mean speed (mm/s)".into(),
                lines,
                bands: vec![Band {
                    y: (2.0, 8.0),
                    label: "measured, read from the paper's Fig. 3 (approximate)".into(),
                }],
                marks: vec![Mark {
                    x: 6.7,
                    label: "a mark".into(),
                }],
                ..Panel::default()
            }],
            ..StackedFigure::default()
        };
        let plan = fig.layout();
        assert_eq!(plan.legends, vec![LegendPlace::Footer]);
        assert!(plan.size.1 > PANEL_HEIGHT + 70 + 200, "{:?}", plan.size);
        let layout = check(&fig, "dozen");
        assert!(layout.legends[0].y0 >= layout.plots[0].y1, "{layout:?}");
    }

    #[test]
    fn stacked_panels_with_wide_tick_labels_and_a_filmstrip_with_long_captions_fit() {
        let x: Vec<f64> = (0..50).map(|i| 1e4 + i as f64 * 1e3).collect();
        let fig = StackedFigure {
            x_label: "rod revolution frequency w/2π (Hz)".into(),
            panels: vec![
                Panel {
                    y_label: "cable tension (N)".into(),
                    lines: vec![Line::new(
                        "cable 1",
                        x.clone(),
                        x.iter().map(|v| -v).collect(),
                        0,
                    )],
                    shaded: vec![(2e4, 3e4)],
                    shaded_label: "slack".into(),
                    ..Panel::default()
                },
                Panel {
                    y_label: "tiny (m)".into(),
                    lines: vec![Line::new(
                        "",
                        x.clone(),
                        x.iter().map(|v| 1e-7 * v).collect(),
                        1,
                    )],
                    ..Panel::default()
                },
            ],
            pad_x: true,
            legend: Corner::LowerLeft,
        };
        check(&fig, "stacked");
        let square: Vec<[f64; 2]> =
            vec![[-30.0, -30.0], [30.0, -30.0], [30.0, 30.0], [-30.0, 30.0]];
        let strip = Filmstrip {
            columns: 5,
            axis_labels: ("y (mm)".into(), "z (mm)".into()),
            half_width: 42.0,
            frames: (0..5)
                .map(|k| Frame {
                    caption: format!("c = {k} mm, t = 12.345 s (123°)"),
                    outlines: vec![square.clone()],
                    dashed: vec![square.clone()],
                })
                .collect(),
            dashed_label: "lumped arc-of-circle lobes (R = 40 mm, travel c/2); solid: ring \
                           mid-surface, which is long enough to need a second line"
                .into(),
        };
        check(&strip, "filmstrip");
    }

    #[test]
    fn svg_coordinates_are_finer_than_a_print_pixel() {
        let (svg, _) = render_svg(&StackedFigure {
            x_label: "x (1)".into(),
            panels: vec![Panel {
                y_label: "y (1)".into(),
                lines: vec![ramp("", 0, true)],
                ..Panel::default()
            }],
            ..StackedFigure::default()
        })
        .unwrap();
        assert!(svg.contains("width=\"3.5000in\""), "{}", &svg[..200]);
        assert!(svg.contains(&format!("viewBox=\"0 0 {} ", upx(WIDTH))));
    }
}
