//! The figures of one run, built from the documented dataset names (docs/case-format.md, "Result file"). A figure
//! whose data the file lacks is skipped with a note saying which dataset is missing.
//!
//! The motion figure spans the whole run; the cycle-resolved figures (thrust, chamber, valve,
//! cables, rod, energy) show the last [`DETAIL_CYCLES`] whole cycles, where the individual
//! pulses can be read. Plotted units are scaled for reading (mm/s, mN, ml, kPa); the axis labels
//! say which.

use crate::metrics::RunMetrics;
use crate::plot::{Corner, Filmstrip, Frame, Line, Mark, Panel, StackedFigure};
use crate::result::RunResult;
use crate::sketch::{Row, Timeline};
use std::f64::consts::TAU;

/// Whole cycles shown by the cycle-resolved figures.
pub const DETAIL_CYCLES: usize = 3;
/// Frames of the wall filmstrip over one cycle.
pub const FILMSTRIP_FRAMES: usize = 8;

/// A figure to draw, or why it was skipped.
#[derive(Debug, Clone, PartialEq)]
pub enum Planned {
    /// Panels over time.
    Stacked(&'static str, StackedFigure),
    /// Wall outlines.
    Filmstrip(&'static str, Filmstrip),
    /// Events on a time axis.
    Timeline(&'static str, Timeline),
    /// Skipped: (name, reason).
    Skipped(&'static str, String),
}

/// The time interval of the cycle-resolved figures: the last few whole cycles, else the run.
pub fn detail_window(r: &RunResult, m: Option<&RunMetrics>) -> (f64, f64) {
    let (t0, t1) = (r.time[0], r.time[r.time.len() - 1]);
    match m {
        Some(m) if !m.cycles.is_empty() => {
            let n = m.cycles.len();
            let first = n.saturating_sub(DETAIL_CYCLES);
            (m.cycles[first].start_s, m.cycles[n - 1].end_s)
        }
        _ => (t0, t1),
    }
}

/// Samples of `values` within [a, b] scaled by `scale`, with their times.
fn clip(time: &[f64], values: &[f64], (a, b): (f64, f64), scale: f64) -> (Vec<f64>, Vec<f64>) {
    time.iter()
        .zip(values)
        .filter(|(t, _)| **t >= a - 1e-12 && **t <= b + 1e-12)
        .map(|(&t, &v)| (t, scale * v))
        .unzip()
}

fn line(
    r: &RunResult,
    path: &str,
    label: &str,
    window: (f64, f64),
    scale: f64,
    color: usize,
) -> Option<Line> {
    let v = r.scalar(path)?;
    let (x, y) = clip(&r.time, v, window, scale);
    Some(Line::new(label, x, y, color))
}

/// Intervals of [a, b] during which at least one cable is slack (`/cables/taut` = 0).
pub fn slack_intervals(r: &RunResult, (a, b): (f64, f64)) -> Vec<(f64, f64)> {
    let Some(taut) = r.series.get("cables/taut") else {
        return Vec::new();
    };
    let t = &r.time;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (i, row) in taut
        .values
        .chunks_exact(taut.width.max(1))
        .enumerate()
        .skip(1)
    {
        let (s0, s1) = (t[i - 1].max(a), t[i].min(b));
        if s1 <= s0 || row.iter().all(|&v| v != 0.0) {
            continue;
        }
        match out.last_mut() {
            Some(last) if (last.1 - s0).abs() < 1e-12 => last.1 = s1,
            _ => out.push((s0, s1)),
        }
    }
    out
}

/// A force dataset's name under `/body` in words, for legends.
pub fn force_label(name: &str) -> String {
    match name {
        "thrust" => "total thrust".into(),
        "jet_thrust" => "thrust from the jet (momentum flux)".into(),
        "overpressure_thrust" => "thrust from the exit over-pressure".into(),
        "column_reaction" => "reaction of the nozzle column".into(),
        "ram_drag" => "ram drag of the inflow".into(),
        "drag" => "hull drag".into(),
        other => other.replace('_', " "),
    }
}

/// Plans every figure of one run: the static sweep's for a static analysis, else the time
/// series (with the recovery figure of a free inflation).
pub fn plan(r: &RunResult, m: Option<&RunMetrics>) -> Vec<Planned> {
    if r.attr("analysis") == "static" {
        return static_plan(r);
    }
    if r.time.len() < 2 {
        return vec![Planned::Skipped(
            "all figures",
            format!(
                "the result has {} samples (a run stopped before its first flush?)",
                r.time.len()
            ),
        )];
    }
    let whole = (r.time[0], r.time[r.time.len() - 1]);
    let detail = detail_window(r, m);
    let x_label = "time (s)".to_string();
    let mut out = Vec::new();
    let stacked = |panels: Vec<Panel>| StackedFigure {
        x_label: x_label.clone(),
        panels,
        ..StackedFigure::default()
    };
    let missing = |paths: &[&str]| -> Option<String> {
        let absent: Vec<String> = paths
            .iter()
            .filter(|p| !r.series.contains_key(**p))
            .map(|p| format!("/{p}"))
            .collect();
        (!absent.is_empty()).then(|| format!("the result has no {}", absent.join(", ")))
    };

    // Position and velocity, whole run.
    match missing(&["body/position", "body/velocity"]) {
        Some(why) => out.push(Planned::Skipped("motion", why)),
        None => out.push(Planned::Stacked(
            "motion",
            stacked(vec![
                Panel {
                    y_label: "position x (m)".into(),
                    lines: vec![line(r, "body/position", "", whole, 1.0, 0)
                        .expect("the dataset is present: checked above")],
                    ..Panel::default()
                },
                Panel {
                    y_label: "velocity U (mm/s)".into(),
                    lines: vec![line(r, "body/velocity", "", whole, 1e3, 1)
                        .expect("the dataset is present: checked above")],
                    ..Panel::default()
                },
            ]),
        )),
    }

    // Thrust and its components: every force under /body.
    let forces: Vec<&str> = r
        .series
        .values()
        .filter(|s| s.path.starts_with("body/") && s.units == "N" && s.width == 1)
        .map(|s| s.path.as_str())
        .collect();
    if r.series.contains_key("body/thrust") {
        let lines = forces
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let name = p.trim_start_matches("body/");
                let mut l = line(r, p, &force_label(name), detail, 1e3, i)?;
                l.dashed = name == "drag";
                Some(l)
            })
            .collect();
        out.push(Planned::Stacked(
            "thrust",
            stacked(vec![Panel {
                y_label: "force (mN)".into(),
                lines,
                ..Panel::default()
            }]),
        ));
    } else {
        out.push(Planned::Skipped(
            "thrust",
            "the result has no /body/thrust".into(),
        ));
    }

    // Chamber volume and (when stored) pressure.
    if r.series.contains_key("chamber/volume") {
        let mut panels = vec![Panel {
            y_label: "chamber volume (ml)".into(),
            lines: vec![line(r, "chamber/volume", "", detail, 1e6, 1)
                .expect("the dataset is present: checked above")],
            ..Panel::default()
        }];
        if let Some(p) = line(r, "chamber/pressure", "", detail, 1e-3, 2) {
            panels.push(Panel {
                y_label: "chamber pressure (kPa)".into(),
                lines: vec![p],
                ..Panel::default()
            });
        }
        out.push(Planned::Stacked("chamber", stacked(panels)));
        if !r.series.contains_key("chamber/pressure") {
            out.push(Planned::Skipped(
                "chamber pressure panel",
                "the result has no /chamber/pressure".into(),
            ));
        }
    } else {
        out.push(Planned::Skipped(
            "chamber",
            "the result has no /chamber/volume".into(),
        ));
    }

    // Valve opening and the two refill flows.
    match missing(&["valve/opening", "valve/flow_rate", "nozzle/flow_rate"]) {
        Some(why) => out.push(Planned::Skipped("valve", why)),
        None => {
            let inflow = |path: &str, sign: f64| -> Vec<f64> {
                r.scalar(path)
                    .expect("the dataset is present: checked above")
                    .iter()
                    .map(|&q| (sign * q).max(0.0))
                    .collect()
            };
            let (tv, qv) = clip(&r.time, &inflow("valve/flow_rate", 1.0), detail, 1e6);
            let (tn, qn) = clip(&r.time, &inflow("nozzle/flow_rate", -1.0), detail, 1e6);
            out.push(Planned::Stacked(
                "valve",
                stacked(vec![
                    Panel {
                        y_label: "valve opening (1)".into(),
                        lines: vec![line(r, "valve/opening", "", detail, 1.0, 0)
                            .expect("the dataset is present: checked above")],
                        ..Panel::default()
                    },
                    Panel {
                        y_label: "refill flow (ml/s)".into(),
                        lines: vec![
                            Line::new("through the valve", tv, qv, 1),
                            Line::new("back through the nozzle", tn, qn, 2),
                        ],
                        ..Panel::default()
                    },
                ]),
            ));
        }
    }

    // Cables: tensions (when stored) and contraction, slack intervals shaded.
    let slack = slack_intervals(r, detail);
    let mut cable_panels = Vec::new();
    if let Some(tension) = r.series.get("cables/tension") {
        let lines = (0..tension.width)
            .map(|j| {
                let (x, y) = clip(&r.time, &tension.column(j), detail, 1.0);
                Line::new(format!("cable {}", j + 1), x, y, j)
            })
            .collect();
        cable_panels.push(Panel {
            y_label: "cable tension (N)".into(),
            lines,
            shaded: slack.clone(),
            shaded_label: "slack".into(),
            ..Panel::default()
        });
    }
    let contraction: Vec<Line> = [
        ("cables/contraction", "shell", 1),
        ("cables/rod_contraction", "rod", 2),
    ]
    .iter()
    .filter_map(|&(p, label, c)| {
        let mut l = line(r, p, label, detail, 1e3, c)?;
        l.dashed = label == "rod";
        Some(l)
    })
    .collect();
    if !contraction.is_empty() {
        cable_panels.push(Panel {
            y_label: "contraction (mm)".into(),
            lines: contraction,
            shaded: slack.clone(),
            shaded_label: if cable_panels.is_empty() {
                "slack".into()
            } else {
                String::new()
            },
            ..Panel::default()
        });
    }
    if cable_panels.is_empty() {
        out.push(Planned::Skipped(
            "cables",
            "the result has no /cables/tension or /cables/contraction".into(),
        ));
    } else {
        if !r.series.contains_key("cables/tension") {
            out.push(Planned::Skipped(
                "cable tension panel",
                "the result has no /cables/tension".into(),
            ));
        }
        out.push(Planned::Stacked("cables", stacked(cable_panels)));
    }

    // Rod angle (modulo one turn) and speed.
    if let Some(angle) = r.scalar("rod/angle") {
        let wrapped: Vec<f64> = angle
            .iter()
            .map(|a| a.rem_euclid(TAU).to_degrees())
            .collect();
        let (x0, y0) = clip(&r.time, &wrapped, detail, 1.0);
        // Break the line where the angle wraps from 360° to 0° (NaN ends a line segment).
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for i in 0..x0.len() {
            if i > 0 && y0[i] < y0[i - 1] {
                x.push(f64::NAN);
                y.push(f64::NAN);
            }
            x.push(x0[i]);
            y.push(y0[i]);
        }
        let mut panels = vec![Panel {
            y_label: "rod angle α (deg)".into(),
            lines: vec![Line::new("", x, y, 0)],
            ..Panel::default()
        }];
        if let Some(l) = line(r, "rod/angular_velocity", "", detail, 1.0, 1) {
            panels.push(Panel {
                y_label: "rod speed (rad/s)".into(),
                lines: vec![l],
                ..Panel::default()
            });
        }
        if let Some(l) = line(r, "rod/torque", "", detail, 1e3, 2) {
            panels.push(Panel {
                y_label: "rod torque (mN m)".into(),
                lines: vec![l],
                ..Panel::default()
            });
        }
        out.push(Planned::Stacked("rod", stacked(panels)));
    } else {
        out.push(Planned::Skipped(
            "rod",
            "the result has no /rod/angle".into(),
        ));
    }

    // Energy budget.
    let energy: Vec<Line> = [
        ("kinetic", "kinetic energy"),
        ("elastic", "elastic energy of the wall"),
        ("dissipated", "dissipated"),
        ("jet", "carried away by the jet"),
        ("motor_work", "work of the motor"),
    ]
    .iter()
    .enumerate()
    .filter_map(|(i, (name, label))| {
        let mut l = line(r, &format!("energy/{name}"), label, whole, 1.0, i)?;
        l.dashed = *name == "motor_work";
        Some(l)
    })
    .collect();
    if energy.is_empty() {
        out.push(Planned::Skipped(
            "energy",
            "the result has no /energy (kinetic, elastic, dissipated, jet, motor_work)".into(),
        ));
    } else {
        out.push(Planned::Stacked(
            "energy",
            stacked(vec![Panel {
                y_label: "energy (J)".into(),
                lines: energy,
                ..Panel::default()
            }]),
        ));
    }

    match events(r, detail) {
        Ok(t) => out.push(Planned::Timeline("events", t)),
        Err(why) => out.push(Planned::Skipped("events", why)),
    }
    if r.attr("analysis") == "free-inflation" {
        match inflation(r) {
            Ok(f) => out.push(Planned::Stacked("inflation", f)),
            Err(why) => out.push(Planned::Skipped("inflation", why)),
        }
    }
    if r.attr("model") == "shell" {
        match shell_filmstrip(r) {
            Ok(f) => out.push(Planned::Filmstrip("shell-filmstrip", f)),
            Err(why) => out.push(Planned::Skipped("shell-filmstrip", why)),
        }
    } else {
        match filmstrip(r, m) {
            Ok(f) => out.push(Planned::Filmstrip("filmstrip", f)),
            Err(why) => out.push(Planned::Skipped("filmstrip", why)),
        }
    }
    out
}

/// Intervals of [a, b] where `on(i)` holds for the sample interval [t_{i-1}, t_i].
fn intervals(t: &[f64], (a, b): (f64, f64), on: impl Fn(usize) -> bool) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for i in 1..t.len() {
        let (s0, s1) = (t[i - 1].max(a), t[i].min(b));
        if s1 <= s0 || !on(i) {
            continue;
        }
        match out.last_mut() {
            Some(last) if (last.1 - s0).abs() < 1e-12 => last.1 = s1,
            _ => out.push((s0, s1)),
        }
    }
    out
}

/// The events of docs/physics.md §6.8 over the cycle-resolved window: slack cables, valve
/// open, jet and backflow through the nozzle, and the rod's turns (where dc/dt reverses).
pub fn events(r: &RunResult, window: (f64, f64)) -> Result<Timeline, String> {
    let t = &r.time;
    let mut rows = Vec::new();
    if r.series.contains_key("cables/taut") {
        rows.push(Row {
            label: "a cable is slack".into(),
            intervals: slack_intervals(r, window),
            color: 2,
            instants: Vec::new(),
        });
    }
    if let Some(y) = r.scalar("valve/opening") {
        rows.push(Row {
            label: "valve open (more than half)".into(),
            intervals: intervals(t, window, |i| y[i] > 0.5),
            color: 3,
            instants: Vec::new(),
        });
    }
    if let Some(q) = r.scalar("nozzle/flow_rate") {
        rows.push(Row {
            label: "jet: flow out of the nozzle".into(),
            intervals: intervals(t, window, |i| q[i] > 0.0),
            color: 1,
            instants: Vec::new(),
        });
        rows.push(Row {
            label: "backflow into the nozzle".into(),
            intervals: intervals(t, window, |i| q[i] < 0.0),
            color: 4,
            instants: Vec::new(),
        });
    }
    if let Some(c) = r.scalar("cables/contraction") {
        // Full contraction (the rod at α = π, 3π, ...): the contraction's rate changes sign from
        // rising to falling. (The solver's "rod turn" events are the other extreme, α = 2πk,
        // where the contraction is zero and the cables re-engage.)
        let turns = (1..c.len().saturating_sub(1))
            .filter(|&i| c[i] - c[i - 1] > 0.0 && c[i + 1] - c[i] <= 0.0)
            .map(|i| t[i])
            .filter(|&s| s >= window.0 && s <= window.1)
            .collect();
        rows.push(Row {
            label: "full contraction (rod at α = π)".into(),
            intervals: Vec::new(),
            color: 0,
            instants: turns,
        });
    }
    if rows.len() < 3 {
        return Err(
            "the result lacks the event data (/cables/taut, /valve/opening, /nozzle/flow_rate)"
                .into(),
        );
    }
    Ok(Timeline {
        x_label: "time (s)".into(),
        range: window,
        rows,
    })
}

/// The paper's empirical inflation time (its Ve = 9), s (DESIGN §3).
pub const PAPER_INFLATION_TIME_S: f64 = 0.67;

/// Free inflation: the expelled volume against the time since the release, with the paper's
/// 0.67 s and the model's 95 % recovery marked.
pub fn inflation(r: &RunResult) -> Result<StackedFigure, String> {
    let v = r
        .scalar("chamber/expelled_volume")
        .ok_or("the result has no /chamber/expelled_volume")?;
    let release = r
        .summary_f64("release_time_s")
        .ok_or("the summary has no release_time_s (the run ended before the release?)")?;
    let (x, y): (Vec<f64>, Vec<f64>) = r
        .time
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= release - 1e-12)
        .map(|(&t, &v)| (t - release, 1e6 * v))
        .unzip();
    if x.len() < 2 {
        return Err("the result has fewer than two samples after the release".into());
    }
    let mut marks = vec![Mark {
        x: PAPER_INFLATION_TIME_S,
        label: format!("paper: inflation time {PAPER_INFLATION_TIME_S} s (empirical)"),
    }];
    if let Some(t95) = r.summary_f64("inflation_time_s") {
        marks.push(Mark {
            x: t95,
            label: format!("this run: 95 % recovered at {t95:.2} s"),
        });
    }
    Ok(StackedFigure {
        x_label: "time since the cables were let go (s)".into(),
        panels: vec![Panel {
            y_label: "volume still to refill (ml)".into(),
            lines: vec![Line::new("", x, y, 1)],
            marks,
            ..Panel::default()
        }],
        ..StackedFigure::default()
    })
}

/// The shell's filmstrip (side and axial views): a hook for the shell layer, which does not
/// write its wall snapshots yet; until then the figure is skipped with this note.
pub fn shell_filmstrip(_r: &RunResult) -> Result<Filmstrip, String> {
    Err(
        "the shell's side and axial views are not drawn yet (its snapshots are not in the \
         result layout)"
            .into(),
    )
}

/// A static analysis: area and volume, cable tensions and attachment displacements against
/// the contraction of the sweep, and the deformed wall over the undeformed one.
pub fn static_plan(r: &RunResult) -> Vec<Planned> {
    let mut out = Vec::new();
    match r.scalar("static/contraction") {
        Some(c) if c.len() >= 2 => {
            let mm: Vec<f64> = c.iter().map(|c| 1e3 * c).collect();
            let x_label = "cable contraction c (mm)".to_string();
            let scaled = |path: &str, scale: f64| -> Option<Vec<f64>> {
                r.scalar(path)
                    .map(|v| v.iter().map(|v| scale * v).collect())
            };
            let mut panels = Vec::new();
            if let Some(a) = scaled("static/enclosed_area", 1e4) {
                panels.push(Panel {
                    y_label: "chamber cross-section (cm²)".into(),
                    lines: vec![Line::new("", mm.clone(), a, 1)],
                    ..Panel::default()
                });
            }
            if let Some(v) = scaled("static/expelled_volume", 1e6) {
                panels.push(Panel {
                    y_label: "expelled volume (ml)".into(),
                    lines: vec![Line::new("", mm.clone(), v, 2)],
                    ..Panel::default()
                });
            }
            let with_markers = |mut panels: Vec<Panel>| {
                for l in panels.iter_mut().flat_map(|p| p.lines.iter_mut()) {
                    l.markers = true;
                    l.marker_size = 5;
                }
                StackedFigure {
                    x_label: x_label.clone(),
                    panels,
                    pad_x: true,
                    legend: Corner::UpperRight,
                }
            };
            out.push(Planned::Stacked("static-volume", with_markers(panels)));
            let per_cable = |path: &str, scale: f64, y_label: &str| -> Option<Panel> {
                let s = r.series.get(path)?;
                let lines = (0..s.width)
                    .map(|j| {
                        let mut l = Line::new(
                            format!("cable {}", j + 1),
                            mm.clone(),
                            s.column(j).iter().map(|v| scale * v).collect(),
                            j,
                        );
                        l.dashed = j % 2 == 1;
                        l
                    })
                    .collect();
                Some(Panel {
                    y_label: y_label.into(),
                    lines,
                    ..Panel::default()
                })
            };
            let cable_panels: Vec<Panel> = [
                per_cable("static/cable_tension", 1.0, "cable tension (N)"),
                per_cable(
                    "static/attachment_inward_displacement",
                    1e3,
                    "attachment moved inwards (mm)",
                ),
            ]
            .into_iter()
            .flatten()
            .collect();
            if cable_panels.is_empty() {
                out.push(Planned::Skipped(
                    "static-cables",
                    "the result has no /static/cable_tension".into(),
                ));
            } else {
                out.push(Planned::Stacked(
                    "static-cables",
                    with_markers(cable_panels),
                ));
            }
        }
        _ => out.push(Planned::Skipped(
            "static-volume",
            "the result has no /static sweep (a static case without sweep_points)".into(),
        )),
    }
    match r.wall.as_ref().filter(|w| !w.times.is_empty()) {
        Some(wall) => {
            let mm = |o: &[[f64; 2]]| {
                o.iter()
                    .map(|p| [1e3 * p[0], 1e3 * p[1]])
                    .collect::<Vec<_>>()
            };
            let reference = mm(&wall.reference);
            let radius = reference
                .iter()
                .map(|p| p[0].hypot(p[1]))
                .fold(0.0, f64::max);
            let c = r
                .case_f64("static.contraction")
                .map(|c| format!("the case's load: cable contraction c = {:.1} mm", 1e3 * c))
                .unwrap_or_else(|| "the case's load".into());
            out.push(Planned::Filmstrip(
                "static-shape",
                Filmstrip {
                    columns: 1,
                    axis_labels: ("y (mm)".into(), "z (mm)".into()),
                    half_width: 1.08 * radius.max(1e-9),
                    frames: vec![Frame {
                        caption: c,
                        outlines: vec![mm(&wall.nodes[wall.nodes.len() - 1])],
                        dashed: vec![reference],
                    }],
                    dashed_label: "undeformed wall; solid: deformed mid-surface".into(),
                },
            ));
        }
        None => out.push(Planned::Skipped(
            "static-shape",
            "the result has no /wall snapshot".into(),
        )),
    }
    out
}

/// The wall cross-section at [`FILMSTRIP_FRAMES`] times over the last whole cycle that has
/// snapshots (else over the stored snapshots), in mm, undeformed outline dashed.
pub fn filmstrip(r: &RunResult, m: Option<&RunMetrics>) -> Result<Filmstrip, String> {
    let wall = r.wall.as_ref().ok_or("the result has no /wall snapshots")?;
    if wall.times.is_empty() {
        return Err("the result's /wall has no snapshots".into());
    }
    let (s0, s1) = (wall.times[0], wall.times[wall.times.len() - 1]);
    let (a, b) = m
        .and_then(|m| {
            m.cycles
                .iter()
                .rev()
                .find(|c| c.start_s >= s0 - 1e-9 && c.end_s <= s1 + 1e-9)
                .map(|c| (c.start_s, c.end_s))
        })
        .unwrap_or((s0, s1));
    let mm = |o: &[[f64; 2]]| {
        o.iter()
            .map(|p| [1e3 * p[0], 1e3 * p[1]])
            .collect::<Vec<_>>()
    };
    let reference = mm(&wall.reference);
    let radius = reference
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0, f64::max);
    let period = b - a;
    let frames = (0..FILMSTRIP_FRAMES)
        .map(|k| {
            let target = a + period * k as f64 / FILMSTRIP_FRAMES as f64;
            let i = nearest(&wall.times, target);
            let phase = 360.0 * (wall.times[i] - a) / period;
            Frame {
                caption: format!("t = {:.2} s ({phase:.0}°)", wall.times[i]),
                outlines: vec![mm(&wall.nodes[i])],
                dashed: vec![reference.clone()],
            }
        })
        .collect();
    Ok(Filmstrip {
        columns: 4,
        axis_labels: ("y (mm)".into(), "z (mm)".into()),
        half_width: 1.08 * radius.max(1e-9),
        frames,
        dashed_label: "undeformed wall".into(),
    })
}

/// The first snapshot at or after `t` (so frames never precede the cycle), else the last.
fn nearest(times: &[f64], t: f64) -> usize {
    times
        .partition_point(|&s| s < t - 1e-9)
        .min(times.len().saturating_sub(1))
}
