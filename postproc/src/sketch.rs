//! Schematic figures for the docs ([`Sketch`]: lines, arrows, fills and labels in an
//! equal-aspect drawing) and event timelines ([`Timeline`]: intervals on a time axis, one row
//! per kind of event), in the style of [`crate::style`]. Labels are kept on the canvas: one
//! that would cross an edge is moved inside.

use crate::plot::{Draw, Layout, Rect};
use crate::style::{self, px, upx, LABEL_FONT, LEGEND_FONT, PALETTE, TICK_FONT, WIDTH};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Horizontal anchor of a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The point is the label's left end.
    Left,
    /// The point is its middle.
    Centre,
    /// The point is its right end.
    Right,
}

/// One element of a sketch, in the sketch's units (y up).
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A polyline (closed: back to its start).
    Path {
        /// Vertices.
        points: Vec<[f64; 2]>,
        /// Palette index.
        color: usize,
        /// Stroke width, print px.
        width: f64,
        /// Dashed.
        dashed: bool,
        /// Closed.
        closed: bool,
    },
    /// A filled polygon.
    Fill {
        /// Vertices.
        points: Vec<[f64; 2]>,
        /// RGB.
        rgb: (u8, u8, u8),
        /// Opacity 0-1.
        opacity: f64,
    },
    /// An arrow from `from` to `to` (head at `to`).
    Arrow {
        /// Tail.
        from: [f64; 2],
        /// Head.
        to: [f64; 2],
        /// Palette index.
        color: usize,
    },
    /// A dot.
    Dot {
        /// Centre.
        at: [f64; 2],
        /// Radius, print px.
        radius: f64,
        /// Palette index.
        color: usize,
    },
    /// Text, vertically centred on `at`.
    Label {
        /// Anchor point.
        at: [f64; 2],
        /// The text.
        text: String,
        /// Horizontal anchor.
        anchor: Anchor,
        /// Palette index.
        color: usize,
    },
}

/// A schematic: items in a view box drawn at equal aspect, with a caption under it.
#[derive(Debug, Clone, PartialEq)]
pub struct Sketch {
    /// Height of the drawing, print px (the width is [`WIDTH`]).
    pub height: u32,
    /// View box: x from `view.0` to `view.1`, y from `view.2` to `view.3`.
    pub view: (f64, f64, f64, f64),
    /// The items, drawn in order.
    pub items: Vec<Item>,
    /// Caption under the drawing (wrapped).
    pub caption: String,
}

const CAPTION_LINE: f64 = 36.0;
const MARGIN: f64 = 20.0;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

impl Sketch {
    fn caption_lines(&self) -> Vec<String> {
        if self.caption.is_empty() {
            Vec::new()
        } else {
            style::wrap(&self.caption, LEGEND_FONT, f64::from(WIDTH) - 2.0 * MARGIN)
        }
    }
}

/// Draws `text` at print px `(x, y)` (vertically centred) with `anchor`, moved inside
/// `bounds` if it would cross an edge.
fn label<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    (x, y): (f64, f64),
    anchor: Anchor,
    size: u32,
    color: RGBColor,
    bounds: Rect,
) -> Result<(), String> {
    let (w, h) = style::text_size(text, size);
    let left = match anchor {
        Anchor::Left => x,
        Anchor::Centre => x - 0.5 * w,
        Anchor::Right => x - w,
    };
    let left = left.clamp(bounds.x0 + 2.0, (bounds.x1 - w - 2.0).max(bounds.x0 + 2.0));
    let y = y.clamp(bounds.y0 + 0.5 * h + 2.0, bounds.y1 - 0.5 * h - 2.0);
    let font = TextStyle::from((style::FONT_FAMILY, f64::from(upx(size))).into_font())
        .color(&color)
        .pos(Pos::new(HPos::Left, VPos::Center));
    root.draw(&Text::new(text.to_string(), (px(left), px(y)), font))
        .map_err(err)
}

impl Draw for Sketch {
    fn size(&self) -> (u32, u32) {
        let caption = CAPTION_LINE * self.caption_lines().len() as f64;
        (
            WIDTH,
            self.height + (caption + if caption > 0.0 { 16.0 } else { 0.0 }) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Layout, String> {
        root.fill(&WHITE).map_err(err)?;
        let (w, h) = self.size();
        let (vx0, vx1, vy0, vy1) = self.view;
        let (aw, ah) = (
            f64::from(WIDTH) - 2.0 * MARGIN,
            f64::from(self.height) - 2.0 * MARGIN,
        );
        let scale = (aw / (vx1 - vx0)).min(ah / (vy1 - vy0));
        let ox = MARGIN + 0.5 * (aw - scale * (vx1 - vx0));
        let oy = MARGIN + 0.5 * (ah - scale * (vy1 - vy0));
        let map =
            |p: [f64; 2]| -> (f64, f64) { (ox + (p[0] - vx0) * scale, oy + (vy1 - p[1]) * scale) };
        let pxp = |p: [f64; 2]| -> (i32, i32) {
            let (x, y) = map(p);
            (px(x), px(y))
        };
        let bounds = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: f64::from(w),
            y1: f64::from(self.height),
        };
        for item in &self.items {
            match item {
                Item::Path {
                    points,
                    color,
                    width,
                    dashed,
                    closed,
                } => {
                    let mut pts: Vec<(i32, i32)> = points.iter().map(|&p| pxp(p)).collect();
                    if *closed {
                        if let Some(&first) = pts.first() {
                            pts.push(first);
                        }
                    }
                    let s = PALETTE[color % PALETTE.len()].stroke_width(px(*width).max(1) as u32);
                    if *dashed {
                        root.draw(&DashedPathElement::new(pts, upx(10), upx(7), s))
                            .map_err(err)?;
                    } else {
                        root.draw(&PathElement::new(pts, s)).map_err(err)?;
                    }
                }
                Item::Fill {
                    points,
                    rgb,
                    opacity,
                } => {
                    let pts: Vec<(i32, i32)> = points.iter().map(|&p| pxp(p)).collect();
                    root.draw(&Polygon::new(
                        pts,
                        RGBColor(rgb.0, rgb.1, rgb.2).mix(*opacity).filled(),
                    ))
                    .map_err(err)?;
                }
                Item::Arrow { from, to, color } => {
                    let s = PALETTE[color % PALETTE.len()].stroke_width(upx(3));
                    let (a, b) = (map(*from), map(*to));
                    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                    let len = dx.hypot(dy).max(1e-9);
                    let (ux, uy) = (dx / len, dy / len);
                    let head = 18.0_f64.min(0.5 * len);
                    let base = (b.0 - head * ux, b.1 - head * uy);
                    let side = (-uy * 0.45 * head, ux * 0.45 * head);
                    root.draw(&PathElement::new(
                        vec![(px(a.0), px(a.1)), (px(base.0), px(base.1))],
                        s,
                    ))
                    .map_err(err)?;
                    root.draw(&Polygon::new(
                        vec![
                            (px(b.0), px(b.1)),
                            (px(base.0 + side.0), px(base.1 + side.1)),
                            (px(base.0 - side.0), px(base.1 - side.1)),
                        ],
                        PALETTE[color % PALETTE.len()].filled(),
                    ))
                    .map_err(err)?;
                }
                Item::Dot { at, radius, color } => {
                    root.draw(&Circle::new(
                        pxp(*at),
                        px(*radius).max(1) as u32,
                        PALETTE[color % PALETTE.len()].filled(),
                    ))
                    .map_err(err)?;
                }
                Item::Label {
                    at,
                    text,
                    anchor,
                    color,
                } => {
                    label(
                        root,
                        text,
                        map(*at),
                        *anchor,
                        LEGEND_FONT,
                        PALETTE[color % PALETTE.len()],
                        bounds,
                    )?;
                }
            }
        }
        let mut y = f64::from(self.height) + 8.0 + 0.5 * CAPTION_LINE;
        let all = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: f64::from(w),
            y1: f64::from(h),
        };
        for line in self.caption_lines() {
            label(
                root,
                &line,
                (MARGIN, y),
                Anchor::Left,
                LEGEND_FONT,
                BLACK,
                all,
            )?;
            y += CAPTION_LINE;
        }
        Ok(Layout {
            canvas: (f64::from(w), f64::from(h)),
            plots: vec![bounds],
            ..Layout::default()
        })
    }
}

/// One row of a timeline: intervals during which something holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// What holds, in words.
    pub label: String,
    /// The intervals (s).
    pub intervals: Vec<(f64, f64)>,
    /// Palette index.
    pub color: usize,
    /// Instants (s) drawn as ticks on the row instead of bars (e.g. rod turns).
    pub instants: Vec<f64>,
}

/// Rows of intervals over a time axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    /// x-axis label with units.
    pub x_label: String,
    /// x range.
    pub range: (f64, f64),
    /// The rows, top to bottom.
    pub rows: Vec<Row>,
}

const TL_ROW: f64 = 64.0;
const TL_AXIS: f64 = 130.0;

/// About `n` round tick values over `range`.
fn nice_ticks(range: (f64, f64), n: usize) -> Vec<f64> {
    let span = (range.1 - range.0).abs().max(1e-300);
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (range.0 / step).ceil() as i64;
    let last = (range.1 / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

impl Timeline {
    fn label_width(&self) -> f64 {
        self.rows
            .iter()
            .map(|r| style::text_size(&r.label, LEGEND_FONT).0)
            .fold(0.0, f64::max)
            + 30.0
    }
}

impl Draw for Timeline {
    fn size(&self) -> (u32, u32) {
        (
            WIDTH,
            (20.0 + TL_ROW * self.rows.len() as f64 + TL_AXIS) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<Layout, String> {
        root.fill(&WHITE).map_err(err)?;
        let (w, h) = self.size();
        let all = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: f64::from(w),
            y1: f64::from(h),
        };
        let (t0, t1) = self.range;
        let tick_w = style::text_size(&format!("{t1:.2}"), TICK_FONT).0;
        let (x0, x1) = (self.label_width(), f64::from(WIDTH) - 0.5 * tick_w - 12.0);
        let map = |t: f64| x0 + (t - t0) / (t1 - t0) * (x1 - x0);
        let top = 20.0;
        let bottom = top + TL_ROW * self.rows.len() as f64;
        for (k, row) in self.rows.iter().enumerate() {
            let yc = top + TL_ROW * (k as f64 + 0.5);
            if k % 2 == 0 {
                root.draw(&Rectangle::new(
                    [
                        (px(x0), px(yc - 0.5 * TL_ROW)),
                        (px(x1), px(yc + 0.5 * TL_ROW)),
                    ],
                    RGBColor(245, 245, 245).filled(),
                ))
                .map_err(err)?;
            }
            label(
                root,
                &row.label,
                (12.0, yc),
                Anchor::Left,
                LEGEND_FONT,
                BLACK,
                all,
            )?;
            let color = PALETTE[row.color % PALETTE.len()];
            for &(a, b) in &row.intervals {
                let (a, b) = (a.max(t0), b.min(t1));
                if b <= a {
                    continue;
                }
                // At least a print px wide, so that a short event stays visible.
                let (xa, xb) = (map(a), map(b).max(map(a) + 1.0));
                root.draw(&Rectangle::new(
                    [(px(xa), px(yc - 14.0)), (px(xb), px(yc + 14.0))],
                    color.filled(),
                ))
                .map_err(err)?;
            }
            for &t in row.instants.iter().filter(|t| **t >= t0 && **t <= t1) {
                root.draw(&PathElement::new(
                    vec![(px(map(t)), px(yc - 22.0)), (px(map(t)), px(yc + 22.0))],
                    color.stroke_width(upx(4)),
                ))
                .map_err(err)?;
            }
        }
        root.draw(&PathElement::new(
            vec![(px(x0), px(bottom)), (px(x1), px(bottom))],
            BLACK.stroke_width(upx(2)),
        ))
        .map_err(err)?;
        let ticks = nice_ticks(self.range, 6);
        let d = ticks
            .windows(2)
            .next()
            .map(|w| (-(w[1] - w[0]).log10().floor()).clamp(0.0, 6.0) as usize)
            .unwrap_or(2);
        for t in ticks {
            let x = map(t);
            root.draw(&PathElement::new(
                vec![(px(x), px(bottom)), (px(x), px(bottom + 8.0))],
                BLACK.stroke_width(upx(2)),
            ))
            .map_err(err)?;
            root.draw(&PathElement::new(
                vec![(px(x), px(top)), (px(x), px(bottom))],
                style::GRID.stroke_width(upx(1)),
            ))
            .map_err(err)?;
            label(
                root,
                &format!("{t:.d$}"),
                (x, bottom + 30.0),
                Anchor::Centre,
                TICK_FONT,
                BLACK,
                all,
            )?;
        }
        label(
            root,
            &self.x_label,
            (0.5 * (x0 + x1), bottom + 85.0),
            Anchor::Centre,
            LABEL_FONT,
            BLACK,
            all,
        )?;
        Ok(Layout {
            canvas: (f64::from(w), f64::from(h)),
            plots: vec![Rect {
                x0,
                y0: top,
                x1,
                y1: bottom,
            }],
            ..Layout::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{render_svg, text_boxes};

    fn texts_inside(fig: &impl Draw) {
        let (svg, _) = render_svg(fig).unwrap();
        let (canvas, texts) = text_boxes(&svg).unwrap();
        let whole = Rect {
            x0: 0.0,
            y0: 0.0,
            x1: canvas.0,
            y1: canvas.1,
        };
        assert!(!texts.is_empty());
        for t in texts {
            assert!(whole.encloses(&t, 0.5), "{t:?} leaves {canvas:?}");
        }
    }

    #[test]
    fn labels_at_the_edges_are_moved_onto_the_canvas() {
        let sketch = Sketch {
            height: 300,
            view: (-1.0, 1.0, -1.0, 1.0),
            items: vec![
                Item::Label {
                    at: [-1.0, 1.0],
                    text: "a long label at the upper left corner".into(),
                    anchor: Anchor::Right,
                    color: 0,
                },
                Item::Label {
                    at: [1.0, -1.0],
                    text: "another one, lower right".into(),
                    anchor: Anchor::Left,
                    color: 1,
                },
                Item::Arrow {
                    from: [0.0, 0.0],
                    to: [0.5, 0.5],
                    color: 2,
                },
            ],
            caption: "A caption long enough to need wrapping onto a second line, since it \
                      says a good deal about what the sketch shows and why."
                .into(),
        };
        texts_inside(&sketch);
        let timeline = Timeline {
            x_label: "time (s)".into(),
            range: (0.0, 1.7),
            rows: vec![
                Row {
                    label: "cables slack".into(),
                    intervals: vec![(0.1, 0.2), (1.0, 1.8)],
                    color: 2,
                    instants: vec![],
                },
                Row {
                    label: "rod turns".into(),
                    intervals: vec![],
                    color: 0,
                    instants: vec![0.5, 1.7],
                },
            ],
        };
        texts_inside(&timeline);
        assert_eq!(nice_ticks((0.0, 1.7), 6), vec![0.0, 0.5, 1.0, 1.5]);
    }
}
