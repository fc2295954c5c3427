//! Drawing: a small figure model (panels of lines over a shared x axis, outline frames, x-y
//! scatter lines) rendered to SVG and PNG with plotters and the vendored DejaVu Sans.
//!
//! Sizes are for a paper column: 3.5 in at 300 px/in is 1050 px wide; 8-9 pt text at that
//! resolution is 33-38 px. SVG uses the same pixel coordinates, so both files look alike.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Figure width, px (3.5 in at 300 px/in).
pub const WIDTH: u32 = 1050;
/// Height of one time-series panel, px.
pub const PANEL_HEIGHT: u32 = 400;
/// Axis-label font size, px (≈ 9 pt at 300 px/in).
pub const LABEL_FONT: u32 = 36;
/// Tick-label font size, px (≈ 7.5 pt).
pub const TICK_FONT: u32 = 30;
/// Legend font size, px.
pub const LEGEND_FONT: u32 = 28;
/// Line width, px (≈ 0.7 pt).
pub const LINE_WIDTH: u32 = 3;

static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the bundled font as plotters' "sans-serif" (once per process).
pub fn register_bundled_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the bundled DejaVu Sans must parse as a font");
        }
    });
}

/// Okabe-Ito colours (distinguishable with colour-vision deficiencies), black first.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
];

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
    /// Marker radius, px.
    pub marker_size: u32,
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
        }
    }
}

/// A panel: lines sharing the figure's x axis, with optional shaded x intervals.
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
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Corner {
    /// Upper right (the default).
    #[default]
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower right.
    LowerRight,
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
    /// Legend position in every panel.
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

/// Something that draws itself on any plotters backend.
pub trait Draw {
    /// Pixel size (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `dir/name.svg` and `dir/name.png`; returns both paths.
pub fn save(fig: &impl Draw, dir: &Path, name: &str) -> Result<Vec<PathBuf>, FigureError> {
    register_bundled_font();
    std::fs::create_dir_all(dir).map_err(|e| FigureError {
        path: dir.to_path_buf(),
        message: format!("cannot create the folder: {e}"),
    })?;
    let size = fig.size();
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    let fail = |path: &Path| {
        let path = path.to_path_buf();
        move |message: String| FigureError { path, message }
    };
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        fig.draw(&root).map_err(fail(&svg))?;
        root.present().map_err(|e| fail(&svg)(e.to_string()))?;
    }
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        fig.draw(&root).map_err(fail(&png))?;
        root.present().map_err(|e| fail(&png)(e.to_string()))?;
    }
    Ok(vec![png, svg])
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

fn style(line: &Line) -> ShapeStyle {
    PALETTE[line.color % PALETTE.len()].stroke_width(LINE_WIDTH)
}

impl Draw for StackedFigure {
    fn size(&self) -> (u32, u32) {
        (WIDTH, PANEL_HEIGHT * self.panels.len() as u32 + 70)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let n = self.panels.len().max(1);
        let (_, h) = self.size();
        // The bottom panel also holds the x label.
        let mut heights = vec![PANEL_HEIGHT as i32; n];
        heights[n - 1] = h as i32 - PANEL_HEIGHT as i32 * (n as i32 - 1);
        let mut areas = Vec::new();
        let mut rest = root.clone();
        for (i, &ph) in heights.iter().enumerate() {
            if i + 1 == n {
                areas.push(rest.clone());
            } else {
                let (top, bottom) = rest.split_vertically(ph);
                areas.push(top);
                rest = bottom;
            }
        }
        let x_range = limits(
            self.panels
                .iter()
                .flat_map(|p| p.lines.iter().flat_map(|l| l.x.iter())),
        );
        let x_range = if self.pad_x {
            x_range
        } else {
            // Undo the 5 % margin of `limits`: a time axis ends where the data end.
            let m = (x_range.1 - x_range.0) / 22.0;
            (x_range.0 + m, x_range.1 - m)
        };
        for (i, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let last = i + 1 == n;
            let y_range = limits(panel.lines.iter().flat_map(|l| l.y.iter()));
            let mut chart = ChartBuilder::on(area)
                .margin_top(12)
                .margin_right(28)
                .margin_left(16)
                .x_label_area_size(if last { 100 } else { 36 })
                .y_label_area_size(150)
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
            let mut mesh = chart.configure_mesh();
            mesh.y_desc(panel.y_label.as_str())
                .axis_desc_style(("sans-serif", LABEL_FONT))
                .label_style(("sans-serif", TICK_FONT))
                .x_labels(6)
                .y_labels(5)
                .light_line_style(WHITE)
                .bold_line_style(RGBColor(225, 225, 225))
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt);
            if last {
                mesh.x_desc(self.x_label.as_str());
            }
            mesh.draw().map_err(err)?;
            let shade = RGBColor(255, 170, 120).mix(0.35);
            if !panel.shaded.is_empty() {
                let series = chart
                    .draw_series(panel.shaded.iter().map(|&(a, b)| {
                        Rectangle::new([(a, y_range.0), (b, y_range.1)], shade.filled())
                    }))
                    .map_err(err)?;
                if !panel.shaded_label.is_empty() {
                    series
                        .label(panel.shaded_label.as_str())
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 8), (x + 30, y + 8)], shade.filled())
                        });
                }
            }
            for line in &panel.lines {
                // A non-finite value breaks the line (e.g. where an angle wraps).
                let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for (&x, &y) in line.x.iter().zip(&line.y) {
                    if x.is_finite() && y.is_finite() {
                        segments.last_mut().expect("never empty").push((x, y));
                    } else if !segments.last().expect("never empty").is_empty() {
                        segments.push(Vec::new());
                    }
                }
                let pts: Vec<(f64, f64)> = segments.iter().flatten().copied().collect();
                let s = style(line);
                for (k, seg) in segments.iter().enumerate() {
                    let series = if line.dashed {
                        chart
                            .draw_series(DashedLineSeries::new(seg.clone(), 14, 10, s))
                            .map_err(err)?
                    } else {
                        chart
                            .draw_series(LineSeries::new(seg.clone(), s))
                            .map_err(err)?
                    };
                    if k == 0 && !line.label.is_empty() {
                        // The legend sample shows the dash and the marker too.
                        let gap = if line.dashed { (12, 18) } else { (30, 30) };
                        let dot = if line.markers {
                            line.marker_size.min(9)
                        } else {
                            0
                        };
                        series.label(line.label.as_str()).legend(move |(x, y)| {
                            EmptyElement::at((x, y))
                                + PathElement::new(vec![(0, 0), (gap.0, 0)], s)
                                + PathElement::new(vec![(gap.1, 0), (30, 0)], s)
                                + Circle::new((15, 0), dot, s.filled())
                        });
                    }
                }
                if line.markers {
                    chart
                        .draw_series(
                            pts.iter()
                                .map(|&p| Circle::new(p, line.marker_size, s.filled())),
                        )
                        .map_err(err)?;
                }
            }
            let labelled = panel.lines.iter().any(|l| !l.label.is_empty())
                || !panel.shaded_label.is_empty() && !panel.shaded.is_empty();
            if labelled {
                chart
                    .configure_series_labels()
                    .position(match self.legend {
                        Corner::UpperRight => SeriesLabelPosition::UpperRight,
                        Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
                        Corner::LowerRight => SeriesLabelPosition::LowerRight,
                    })
                    .label_font(("sans-serif", LEGEND_FONT))
                    .background_style(WHITE.mix(0.8))
                    .border_style(RGBColor(180, 180, 180))
                    .draw()
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

impl Draw for Filmstrip {
    fn size(&self) -> (u32, u32) {
        let rows = self.frames.len().div_ceil(self.columns.max(1)) as u32;
        (WIDTH, rows * 300 + 90)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(err)?;
        let cols = self.columns.max(1);
        let rows = self.frames.len().div_ceil(cols);
        let (_, h) = self.size();
        let (grid, footer) = root.split_vertically(h as i32 - 90);
        let cells = grid.split_evenly((rows.max(1), cols));
        let r = self.half_width;
        let mut side = u32::MAX;
        for (frame, cell) in self.frames.iter().zip(&cells) {
            // Caption above, then the largest centred square: equal aspect by construction.
            let (caption, plot) = cell.split_vertically(44);
            caption
                .draw(&Text::new(
                    frame.caption.clone(),
                    (12, 8),
                    ("sans-serif", TICK_FONT).into_font(),
                ))
                .map_err(err)?;
            let (cw, ch) = plot.dim_in_pixel();
            let s = cw.min(ch).saturating_sub(8);
            side = side.min(s);
            let (mx, my) = ((cw - s) / 2, (ch - s) / 2);
            let square = plot.margin(my, ch - s - my, mx, cw - s - mx);
            let mut chart = ChartBuilder::on(&square)
                .build_cartesian_2d(-r..r, -r..r)
                .map_err(err)?;
            let closed = |o: &Vec<[f64; 2]>| -> Vec<(f64, f64)> {
                o.iter().chain(o.first()).map(|p| (p[0], p[1])).collect()
            };
            for o in &frame.dashed {
                chart
                    .draw_series(DashedLineSeries::new(
                        closed(o),
                        10,
                        8,
                        RGBColor(120, 120, 120).stroke_width(2),
                    ))
                    .map_err(err)?;
            }
            for o in &frame.outlines {
                chart
                    .draw_series(LineSeries::new(
                        closed(o),
                        PALETTE[1].stroke_width(LINE_WIDTH),
                    ))
                    .map_err(err)?;
            }
            // The fairlead (centre) as a small cross.
            let c = 0.06 * r;
            chart
                .draw_series([
                    PathElement::new(vec![(-c, 0.0), (c, 0.0)], BLACK.stroke_width(2)),
                    PathElement::new(vec![(0.0, -c), (0.0, c)], BLACK.stroke_width(2)),
                ])
                .map_err(err)?;
        }
        // Footer: what the axes are, and a scale bar of a round length.
        let text = format!(
            "horizontal: {}, vertical: {}; dashed: {}",
            self.axis_labels.0, self.axis_labels.1, self.dashed_label
        );
        footer
            .draw(&Text::new(
                text,
                (20, 12),
                ("sans-serif", LEGEND_FONT).into_font(),
            ))
            .map_err(err)?;
        let bar = 10.0; // in the outlines' units (mm)
        let bar_px = (bar / (2.0 * r) * f64::from(side)) as i32;
        footer
            .draw(&PathElement::new(
                vec![(20, 64), (20 + bar_px, 64)],
                BLACK.stroke_width(4),
            ))
            .map_err(err)?;
        footer
            .draw(&Text::new(
                format!("{bar:.0} mm"),
                (30 + bar_px, 48),
                ("sans-serif", LEGEND_FONT).into_font(),
            ))
            .map_err(err)?;
        Ok(())
    }
}
