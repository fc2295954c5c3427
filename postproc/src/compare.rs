//! `softjet post --compare A B ...`: several results overlaid, the speed-versus-rate picture of
//! the paper's Fig. 3(d), and a summary table (markdown and CSV); and `softjet compare CASE`
//! ([`run_comparison`]): one swim case run with the lumped and with the ring model, each at both
//! readings of the paper's rates (w = 2 f as its model section, w = 2π f as the experiments
//! ran; docs/physics.md §1.1), side by side.
//!
//! Rate axis: the paper plots its tests at their Hz labels (1.88 and 2.66 Hz), so when every
//! result's case has `actuation.pulsation_label_hz` the axis is that label; otherwise the rod's
//! revolution frequency w/(2π) for all results (one quantity on one axis, never a mix). Nozzles
//! are grouped by (length, diameter) from the resolved case, one line each.

use crate::export::{csv_table, markdown_table, summary_row};
use crate::figures::DETAIL_CYCLES;
use crate::metrics::{run_metrics, RunMetrics};
use crate::plot::{Band, Line, Panel, StackedFigure};
use crate::result::RunResult;
use crate::{draw_planned, figures::Planned, PostError, FIGURES_DIR, REPORT_FILE};
use softjet_solver::analyses::{self, RunError, RunOptions};
use softjet_solver::case::{self, AnalysisKind, LoadedCase, ModelKind, RateReading};
use softjet_solver::output::{Status, Summary};
use std::collections::BTreeMap;
use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// File names of the summary tables.
pub const SUMMARY_MD: &str = "summary.md";
/// CSV version of the summary table.
pub const SUMMARY_CSV: &str = "summary.csv";

/// What `--compare` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareInfo {
    /// Figure files (PNG and SVG).
    pub figures: Vec<PathBuf>,
    /// Skip notes.
    pub notes: Vec<String>,
    /// The markdown table.
    pub summary_md: PathBuf,
    /// The CSV table.
    pub summary_csv: PathBuf,
    /// The report with the table and the figures.
    pub report: PathBuf,
}

/// The rate axis: its label and one value per result.
pub fn rate_axis(results: &[RunResult]) -> (String, Vec<f64>) {
    let labels: Vec<Option<f64>> = results
        .iter()
        .map(|r| r.case_f64("actuation.pulsation_label_hz"))
        .collect();
    if labels.iter().all(Option::is_some) {
        (
            "pulsation rate as labelled in the paper (Hz)".into(),
            labels.into_iter().flatten().collect(),
        )
    } else {
        (ROD_RATE_AXIS.into(), results.iter().map(rod_rate).collect())
    }
}

/// The axis of the rod's revolution frequency.
const ROD_RATE_AXIS: &str = "rod revolution frequency w/2π (Hz)";

/// w/2π of a result's case, Hz (NaN without one).
fn rod_rate(r: &RunResult) -> f64 {
    r.case_f64("actuation.angular_velocity").unwrap_or(f64::NAN) / TAU
}

/// Mean speed versus the rod's revolution frequency w/2π, one line per model: the runs of
/// `softjet compare` (one case, one nozzle, several rates).
fn speed_versus_rod_rate(results: &[RunResult], metrics: &[Option<RunMetrics>]) -> StackedFigure {
    let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for (r, m) in results.iter().zip(metrics) {
        if let Some(m) = m {
            groups
                .entry(r.attr("model").to_string())
                .or_default()
                .push((rod_rate(r), 1e3 * m.swim.mean_speed));
        }
    }
    let lines = groups
        .into_iter()
        .enumerate()
        .map(|(i, (model, mut pts))| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (x, y) = pts.into_iter().unzip();
            let mut line = Line::new(format!("{model}, both rate readings"), x, y, i + 1);
            line.markers = true;
            line.marker_size = 8;
            line.dashed = model == "lumped";
            line
        })
        .collect();
    StackedFigure {
        x_label: ROD_RATE_AXIS.into(),
        panels: vec![Panel {
            y_label: "mean speed (mm/s)".into(),
            lines,
            bands: measured_band(results),
            ..Panel::default()
        }],
        pad_x: true,
        legend: crate::plot::Corner::UpperLeft,
    }
}

/// The paper's measured speeds (DESIGN §3: roughly 10-35 mm/s, read from its Fig. 3), as a
/// band, when every result is one of its tests (has a pulsation label).
pub fn measured_band(results: &[RunResult]) -> Vec<Band> {
    let paper = !results.is_empty()
        && results
            .iter()
            .all(|r| r.case_f64("actuation.pulsation_label_hz").is_some());
    if paper {
        vec![Band {
            y: PAPER_MEASURED_SPEED_MM_PER_S,
            label: "robot, measured (≈ 10-35 mm/s, read from the paper's Fig. 3)".into(),
        }]
    } else {
        Vec::new()
    }
}

/// The range of the paper's measured speeds, mm/s (approximate: read from Fig. 3's axes).
pub const PAPER_MEASURED_SPEED_MM_PER_S: (f64, f64) = (10.0, 35.0);

/// A run's model and rate reading in words: "lumped, paper rate", "ring, 2πf", or
/// "ring, w = 3.76 rad/s" for a case that gives w itself.
pub fn model_and_reading(r: &RunResult) -> String {
    let model = match r.attr("model") {
        "" => "model?",
        m => m,
    };
    let reading = r
        .case
        .get("actuation")
        .and_then(|a| a.get("rate_reading"))
        .and_then(|v| v.as_str())
        .and_then(|s| {
            [RateReading::PaperModel, RateReading::PulseFrequency]
                .into_iter()
                .find(|x| x.as_str() == s)
        });
    match reading {
        Some(x) => format!("{model}, {}", x.label()),
        None => format!(
            "{model}, w = {} rad/s",
            r.case_f64("actuation.angular_velocity").unwrap_or(f64::NAN)
        ),
    }
}

fn nozzle_words(r: &RunResult) -> String {
    let (l, d) = nozzle_key(r);
    format!("nozzle {:.0} x {:.0} mm", l as f64 / 10.0, -d as f64 / 10.0)
}

fn rate_words(r: &RunResult) -> String {
    match r.case_f64("actuation.pulsation_label_hz") {
        Some(f) => format!("{f} Hz"),
        None => format!(
            "w = {} rad/s",
            r.case_f64("actuation.angular_velocity").unwrap_or(f64::NAN)
        ),
    }
}

/// Legend names of several runs: model and reading, then the nozzle and the rate where the
/// runs differ in them, then the case name if two are still alike.
pub fn run_labels(results: &[RunResult]) -> Vec<String> {
    let differ = |f: &dyn Fn(&RunResult) -> String| results.iter().any(|r| f(r) != f(&results[0]));
    let (nozzle, rate) = (differ(&nozzle_words), differ(&rate_words));
    let mut labels: Vec<String> = results
        .iter()
        .map(|r| {
            let mut l = model_and_reading(r);
            if rate {
                l += &format!(", {}", rate_words(r));
            }
            if nozzle {
                l += &format!(", {}", nozzle_words(r));
            }
            l
        })
        .collect();
    let copy = labels.clone();
    for (i, l) in labels.iter_mut().enumerate() {
        if copy.iter().filter(|c| *c == l).count() > 1 {
            *l += &format!(" ({})", results[i].label());
        }
    }
    labels
}

/// Nozzle key in tenths of a mm: (length, −diameter), so that the groups sort as the paper
/// numbers its nozzles (short first, then wide before narrow: 20 x 30, 60 x 30, 60 x 20).
fn nozzle_key(r: &RunResult) -> (i64, i64) {
    let mm10 = |k: &str| (1e4 * r.case_f64(k).unwrap_or(f64::NAN)).round() as i64;
    (mm10("nozzle.length"), -mm10("nozzle.diameter"))
}

/// Mean speed versus rate, one line per nozzle (points sorted by rate).
pub fn speed_versus_rate(results: &[RunResult], metrics: &[Option<RunMetrics>]) -> StackedFigure {
    let (x_label, rates) = rate_axis(results);
    // One line per model (and reading) and nozzle: colour by nozzle, solid for the ring and
    // dashed for the lumped model, so that no line joins two models at one rate.
    // (nozzle, model and reading) -> (rate, speed) points.
    type Groups = BTreeMap<((i64, i64), String), Vec<(f64, f64)>>;
    let mut groups = Groups::new();
    for ((r, m), rate) in results.iter().zip(metrics).zip(&rates) {
        if let Some(m) = m {
            groups
                .entry((nozzle_key(r), model_and_reading(r)))
                .or_default()
                .push((*rate, 1e3 * m.swim.mean_speed));
        }
    }
    let nozzles: Vec<(i64, i64)> = {
        let mut n: Vec<(i64, i64)> = groups.keys().map(|k| k.0).collect();
        n.dedup();
        n
    };
    let lines = groups
        .into_iter()
        .map(|(((l, d), model), mut pts)| {
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (x, y) = pts.into_iter().unzip();
            let i = nozzles.iter().position(|n| *n == (l, d)).unwrap_or(0);
            let mut line = Line::new(
                format!(
                    "{model}, nozzle {:.0} x {:.0} mm",
                    l as f64 / 10.0,
                    -d as f64 / 10.0
                ),
                x,
                y,
                i + 1,
            );
            // Decreasing markers, so that coinciding groups (the lumped model ignores the
            // nozzle length) stay visible as rings.
            line.markers = true;
            line.marker_size = 14u32.saturating_sub(4 * i as u32).max(5);
            line.dashed = model.starts_with("lumped");
            line
        })
        .collect();
    StackedFigure {
        x_label,
        panels: vec![Panel {
            y_label: "mean speed (mm/s)".into(),
            lines,
            bands: measured_band(results),
            ..Panel::default()
        }],
        pad_x: true,
        legend: crate::plot::Corner::UpperLeft,
    }
}

/// An overlay of one scalar dataset: whole run (`detail = false`) or the last cycles, on the
/// time since their start so that runs of different rates share the axis.
fn overlay(
    results: &[RunResult],
    names: &[String],
    metrics: &[Option<RunMetrics>],
    path: &str,
    y_label: &str,
    scale: f64,
    detail: bool,
) -> Option<StackedFigure> {
    let mut lines = Vec::new();
    // Colour by what differs besides the model, dashed for the lumped model.
    let rest: Vec<String> = names
        .iter()
        .zip(results)
        .map(|(n, r)| n.trim_start_matches(r.attr("model")).to_string())
        .collect();
    let mut distinct: Vec<&String> = Vec::new();
    for r in &rest {
        if !distinct.contains(&r) {
            distinct.push(r);
        }
    }
    for (i, ((r, m), name)) in results.iter().zip(metrics).zip(names).enumerate() {
        let Some(v) = r.scalar(path).filter(|v| v.len() >= 2) else {
            continue;
        };
        let (a, b) = if detail {
            crate::figures::detail_window(r, m.as_ref())
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        let shift = if detail { a } else { 0.0 };
        let (x, y): (Vec<f64>, Vec<f64>) = r
            .time
            .iter()
            .zip(v)
            .filter(|(t, _)| **t >= a - 1e-12 && **t <= b + 1e-12)
            .map(|(&t, &v)| (t - shift, scale * v))
            .unzip();
        let k = distinct.iter().position(|d| **d == rest[i]).unwrap_or(i);
        let palette = crate::plot::PALETTE.len();
        let mut l = Line::new(name.clone(), x, y, k % palette);
        l.dashed = r.attr("model") == "lumped" || (k / palette) % 2 == 1;
        lines.push(l);
    }
    (!lines.is_empty()).then(|| StackedFigure {
        x_label: if detail {
            format!("time since the start of the last {DETAIL_CYCLES} cycles (s)")
        } else {
            "time (s)".into()
        },
        panels: vec![Panel {
            y_label: y_label.into(),
            lines,
            ..Panel::default()
        }],
        ..StackedFigure::default()
    })
}

/// Reads the results, writes figures, `summary.md`, `summary.csv` and `report.md` into `out`.
/// Results are named by their case names and grouped by nozzle.
pub fn compare(paths: &[PathBuf], out: &Path) -> Result<CompareInfo, PostError> {
    compare_labelled(paths, None, out)
}

/// [`compare`] with measurements overlaid (`post --compare --measured`): speed against rate
/// on the speed-vs-rate figure; a measurement that fits no figure gets a note.
pub fn compare_measured(
    paths: &[PathBuf],
    out: &Path,
    measured: &[crate::measured::Measured],
) -> Result<CompareInfo, PostError> {
    compare_inner(paths, None, out, measured)
}

/// [`compare`], with `labels` (one per path) naming the results in tables and legends instead
/// of their case names; the speed-versus-rate figure then plots against the rod's revolution
/// frequency w/2π with one line per model (the runs of one case at several rates).
pub fn compare_labelled(
    paths: &[PathBuf],
    labels: Option<&[String]>,
    out: &Path,
) -> Result<CompareInfo, PostError> {
    compare_inner(paths, labels, out, &[])
}

fn compare_inner(
    paths: &[PathBuf],
    labels: Option<&[String]>,
    out: &Path,
    measured: &[crate::measured::Measured],
) -> Result<CompareInfo, PostError> {
    let results = paths
        .iter()
        .map(|p| RunResult::open(p))
        .collect::<Result<Vec<_>, _>>()?;
    let names: Vec<String> = match labels {
        Some(l) => {
            assert_eq!(l.len(), results.len(), "one label per result");
            l.to_vec()
        }
        None => results.iter().map(RunResult::label).collect(),
    };
    // Legends name the runs by model and reading (and what else differs); tables keep the
    // case names unless labels were given.
    let legend_names = match labels {
        Some(l) => l.to_vec(),
        None => run_labels(&results),
    };
    let metrics: Vec<Option<RunMetrics>> = results.iter().map(|r| run_metrics(r).ok()).collect();
    let rows: Vec<_> = results
        .iter()
        .zip(&metrics)
        .zip(&names)
        .map(|((r, m), name)| {
            let mut row = summary_row(r, m.as_ref());
            row.label = name.clone();
            row
        })
        .collect();
    std::fs::create_dir_all(out).map_err(|source| PostError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let write = |name: &str, text: String| -> Result<PathBuf, PostError> {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|source| PostError::Write {
            path: path.clone(),
            source,
        })?;
        Ok(path)
    };
    let table = markdown_table(&rows);
    let summary_md = write(SUMMARY_MD, table.clone())?;
    let summary_csv = write(SUMMARY_CSV, csv_table(&rows))?;

    let speed_figure = match labels {
        Some(_) => speed_versus_rod_rate(&results, &metrics),
        None => speed_versus_rate(&results, &metrics),
    };
    let mut planned = vec![Planned::Stacked("speed-vs-rate", speed_figure)];
    for (name, path, label, scale, detail) in [
        (
            "compare-velocity",
            "body/velocity",
            "velocity U (mm/s)",
            1e3,
            false,
        ),
        ("compare-thrust", "body/thrust", "thrust (mN)", 1e3, true),
        (
            "compare-volume",
            "chamber/expelled_volume",
            "expelled volume (ml)",
            1e6,
            true,
        ),
        (
            "compare-pressure",
            "chamber/pressure",
            "chamber pressure (kPa)",
            1e-3,
            true,
        ),
    ] {
        match overlay(
            &results,
            &legend_names,
            &metrics,
            path,
            label,
            scale,
            detail,
        ) {
            Some(f) => planned.push(Planned::Stacked(name, f)),
            None => planned.push(Planned::Skipped(name, format!("no result has /{path}"))),
        }
    }
    let mut measured_notes = Vec::new();
    for m in measured {
        measured_notes.extend(m.overlay(&mut planned));
    }
    let (figures, mut notes) = draw_planned(&planned, &out.join(FIGURES_DIR))?;
    notes.extend(measured_notes);

    let mut report = String::from("# Comparison\n\n");
    for ((r, p), name) in results.iter().zip(paths).zip(&names) {
        let _ = writeln!(
            report,
            "- {name} ({} model, w = {:.2} rad/s): `{}`",
            r.attr("model"),
            r.case_f64("actuation.angular_velocity").unwrap_or(f64::NAN),
            p.display()
        );
    }
    let rate_label = match labels {
        Some(_) => ROD_RATE_AXIS.to_string(),
        None => rate_axis(&results).0,
    };
    let _ = writeln!(
        report,
        "\nRate axis: {rate_label}. Tables: [{SUMMARY_MD}]({SUMMARY_MD}), [{SUMMARY_CSV}]({SUMMARY_CSV}).\n"
    );
    report.push_str(&table);
    report.push_str(
        "\nThe paper's findings, which the speed-vs-rate figure should show: the lower rate \
         swims faster for all three nozzles; at the low rate nozzles 1 and 2 (30 mm wide) \
         beat nozzle 3; the measured speeds span roughly 10-35 mm/s (the grey band, read from \
         the paper's Fig. 3, approximate).\n",
    );
    report.push_str("\n## Figures\n\n");
    for p in &planned {
        if let Planned::Stacked(name, _) = p {
            let _ = writeln!(report, "![{name}]({FIGURES_DIR}/{name}.png)\n");
        }
    }
    for n in &notes {
        let _ = writeln!(report, "- {n}");
    }
    let report = write(REPORT_FILE, report)?;
    Ok(CompareInfo {
        figures,
        notes,
        summary_md,
        summary_csv,
        report,
    })
}

/// File names of `softjet compare`'s own outputs (beside the `post --compare` files).
pub const COMPARE_JSON: &str = "compare.json";
/// The side-by-side table.
pub const COMPARE_MD: &str = "compare.md";

/// How to run [`run_comparison`].
pub struct ComparisonOptions<'a> {
    /// Output folder: the runs go to DIR/<run folder> ([`ComparedRun::folder`]), the
    /// comparison to DIR.
    pub output_dir: PathBuf,
    /// `git describe` of the build (stored in the result files).
    pub git_commit: String,
    /// Set from outside (Ctrl-C) to stop the running model cleanly.
    pub interrupt: &'a AtomicBool,
    /// Called before each run with its label ("ring, 2πf").
    pub on_run: Option<OnRun<'a>>,
}

/// The callback of [`ComparisonOptions::on_run`].
pub type OnRun<'a> = Box<dyn FnMut(&str) + 'a>;

/// One run of a comparison: a model at a rod speed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedRun {
    /// The model.
    pub model: ModelKind,
    /// The reading of the pulsation label that set w; `None` when the case gives w itself.
    pub rate_reading: Option<RateReading>,
    /// The rod speed w, rad/s.
    pub angular_velocity: f64,
}

impl PlannedRun {
    /// Tables and legends: "lumped, paper rate", "ring, 2πf", or "ring, w = 3.76 rad/s".
    pub fn label(&self) -> String {
        match self.rate_reading {
            Some(r) => format!("{}, {}", self.model.as_str(), r.label()),
            None => format!(
                "{}, w = {} rad/s",
                self.model.as_str(),
                self.angular_velocity
            ),
        }
    }

    /// The run's folder under DIR: "lumped-paper-rate", "ring-2pif", or the bare model name.
    pub fn folder(&self) -> String {
        match self.rate_reading {
            Some(RateReading::PaperModel) => format!("{}-paper-rate", self.model.as_str()),
            Some(RateReading::PulseFrequency) => format!("{}-2pif", self.model.as_str()),
            None => self.model.as_str().to_string(),
        }
    }
}

/// The runs of `softjet compare` on `case`. With a pulsation label read by `rate_reading`
/// (every bundled Table II case): the lumped model at the paper rate (its model as published),
/// the ring model at 2π f (the experiments' rate) and at the paper rate, and the lumped model at
/// 2π f (cheap, and it shows what the paper's own model says of the real rate). With an
/// explicit `angular_velocity`: both models at that w.
pub fn planned_runs(case: &case::Case) -> Vec<PlannedRun> {
    let a = &case.actuation;
    let at = |model, reading: RateReading| PlannedRun {
        model,
        rate_reading: Some(reading),
        angular_velocity: a.read_rate(reading).expect("a reading implies a label"),
    };
    match a.rate_reading {
        Some(_) => vec![
            at(ModelKind::Lumped, RateReading::PaperModel),
            at(ModelKind::Ring, RateReading::PulseFrequency),
            at(ModelKind::Ring, RateReading::PaperModel),
            at(ModelKind::Lumped, RateReading::PulseFrequency),
        ],
        None => [ModelKind::Lumped, ModelKind::Ring]
            .into_iter()
            .map(|model| PlannedRun {
                model,
                rate_reading: None,
                angular_velocity: a.angular_velocity(),
            })
            .collect(),
    }
}

/// A finished run of a comparison.
#[derive(Debug, Clone)]
pub struct ComparedRun {
    /// What was run.
    pub run: PlannedRun,
    /// Its summary.
    pub summary: Summary,
}

impl ComparedRun {
    /// One element of `runs` in compare.json.
    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "label": self.run.label(),
            "model": self.run.model.as_str(),
            "rate_reading": self.run.rate_reading.map(RateReading::as_str),
            "angular_velocity_rad_per_s": self.run.angular_velocity,
            "folder": self.run.folder(),
            "summary": self.summary.to_json(),
        })
    }
}

/// What [`run_comparison`] produced.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The runs, in [`planned_runs`] order.
    pub runs: Vec<ComparedRun>,
    /// DIR/compare.json: `{"lumped": summary, "ring": summary, "runs": [...]}`, where "lumped"
    /// and "ring" are each model at its default reading (lumped: paper rate; ring: 2π f) or at
    /// the case's w, and each element of "runs" is `{"label", "model", "rate_reading"
    /// ("pulse-frequency" | "paper-model" | null), "angular_velocity_rad_per_s", "folder",
    /// "summary"}`.
    pub json: serde_json::Value,
    /// The side-by-side Markdown table (also in DIR/compare.md).
    pub table: String,
    /// The overlay figures and tables of `post --compare` on the runs.
    pub figures: CompareInfo,
}

/// Why a comparison could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ComparisonError {
    /// The case is not a swim case (bad input).
    #[error("{}: case.analysis: compare runs swim cases (got \"{analysis}\")", path.display())]
    NotSwim {
        /// The case file.
        path: PathBuf,
        /// Its analysis.
        analysis: &'static str,
    },
    /// The case is not valid for one of the runs (bad input).
    #[error("{}: not valid for the run \"{run}\": {}", path.display(), problems.join("; "))]
    Invalid {
        /// The case file.
        path: PathBuf,
        /// The run's label.
        run: String,
        /// "key: problem" for each problem.
        problems: Vec<String>,
    },
    /// A run could not be made at all (setup: bad input; output: I/O).
    #[error(transparent)]
    Run(#[from] RunError),
    /// A run failed or was interrupted (its data are kept).
    #[error("the run \"{run}\" did not complete: {message} (data in {})", result_path.display())]
    Incomplete {
        /// The run's label.
        run: String,
        /// The run's message.
        message: String,
        /// Its result file.
        result_path: PathBuf,
    },
    /// The figures, tables or files could not be written, or a result not read.
    #[error(transparent)]
    Post(#[from] PostError),
}

/// `softjet compare`: runs the swim case `loaded` as [`planned_runs`] says (its `model` key and
/// rod speed overridden), writes each run to DIR/<folder>, the `post --compare` figures and
/// tables with the runs' labels, DIR/compare.json and DIR/compare.md.
pub fn run_comparison(
    loaded: &LoadedCase,
    options: ComparisonOptions<'_>,
) -> Result<Comparison, ComparisonError> {
    let path = &loaded.path;
    if loaded.case.case.analysis != AnalysisKind::Swim {
        return Err(ComparisonError::NotSwim {
            path: path.clone(),
            analysis: loaded.case.case.analysis.as_str(),
        });
    }
    let dir = &options.output_dir;
    let mut on_run = options.on_run;
    let mut runs = Vec::new();
    for planned in planned_runs(&loaded.case) {
        let label = planned.label();
        let mut variant = loaded.clone();
        variant.case =
            variant_case(&loaded.text, &planned).map_err(|problems| ComparisonError::Invalid {
                path: path.clone(),
                run: label.clone(),
                problems,
            })?;
        if let Some(f) = on_run.as_mut() {
            f(&label);
        }
        let run = RunOptions {
            output_dir: dir.join(planned.folder()),
            git_commit: options.git_commit.clone(),
            interrupt: options.interrupt,
            progress: None,
        };
        let report = analyses::run_case(&variant, run)?;
        if report.summary.status != Status::Completed {
            return Err(ComparisonError::Incomplete {
                run: label,
                message: report.summary.message,
                result_path: report.result_path,
            });
        }
        runs.push(ComparedRun {
            run: planned,
            summary: report.summary,
        });
    }
    let paths: Vec<PathBuf> = runs.iter().map(|r| dir.join(r.run.folder())).collect();
    let labels: Vec<String> = runs.iter().map(|r| r.run.label()).collect();
    let figures = compare_labelled(&paths, Some(&labels), dir)?;
    let headline = |model: ModelKind| {
        runs.iter()
            .find(|r| {
                r.run.model == model
                    && r.run
                        .rate_reading
                        .is_none_or(|x| x == RateReading::default_for(model))
            })
            .map(|r| r.summary.to_json())
    };
    let json = serde_json::json!({
        "lumped": headline(ModelKind::Lumped),
        "ring": headline(ModelKind::Ring),
        "runs": runs.iter().map(ComparedRun::to_json).collect::<Vec<_>>(),
    });
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| PostError::Write { path, source })
    };
    write(COMPARE_JSON, &format!("{json:#}\n"))?;
    let table = comparison_table(&loaded.case.case.name, &runs);
    write(COMPARE_MD, &table)?;
    Ok(Comparison {
        runs,
        json,
        table,
        figures,
    })
}

/// The case of `text` as `run` needs it, resolved and validated as if the file said so: its
/// `case.model` replaced and, for a run at a reading, `actuation.rate_reading` set in place of
/// any `angular_velocity` (so that every default that follows w, such as a prescribed-volume
/// period, follows it too). Problems as "key: message".
fn variant_case(text: &str, run: &PlannedRun) -> Result<case::Case, Vec<String>> {
    let mut table: toml::Table = text.parse().map_err(|e| vec![format!("{e}")])?;
    let sub = |table: &mut toml::Table, name: &str| {
        let entry = table
            .entry(name)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        entry.as_table_mut().map(std::mem::take).unwrap_or_default()
    };
    let mut case_table = sub(&mut table, "case");
    case_table.insert("model".into(), run.model.as_str().into());
    table.insert("case".into(), case_table.into());
    if let Some(reading) = run.rate_reading {
        let mut actuation = sub(&mut table, "actuation");
        actuation.remove("angular_velocity");
        actuation.insert("rate_reading".into(), reading.as_str().into());
        table.insert("actuation".into(), actuation.into());
    }
    case::parse_str(&table.to_string()).map_err(|problems| {
        problems
            .iter()
            .map(|p| format!("{}: {}", p.key, p.message))
            .collect()
    })
}

/// The side-by-side Markdown table of `softjet compare`: one column per run, headed by its
/// label.
pub fn comparison_table(case_name: &str, runs: &[ComparedRun]) -> String {
    let row = |name: &str, f: &dyn Fn(&Summary) -> Option<f64>, scale: f64, digits: usize| {
        let mut line = format!("| {name} |");
        for r in runs {
            let cell = match f(&r.summary) {
                Some(v) if v.is_finite() => format!("{:.*}", digits, scale * v),
                _ => "n/a".to_string(),
            };
            line += &format!(" {cell} |");
        }
        line + "\n"
    };
    let sw = |s: &Summary| s.swim.clone();
    let mut out = format!("| {} |", case_name.trim_end_matches("-ring"));
    for r in runs {
        out += &format!(" {} |", r.run.label());
    }
    out += &format!("\n|---|{}\n", "---|".repeat(runs.len()));
    let w: Vec<f64> = runs.iter().map(|r| r.run.angular_velocity).collect();
    let mut by_run = |name: &str, v: &dyn Fn(f64) -> f64, digits: usize| {
        out += &format!("| {name} |");
        for &w in &w {
            out += &format!(" {:.*} |", digits, v(w));
        }
        out += "\n";
    };
    by_run("rod speed w (rad/s)", &|w| w, 2);
    by_run(
        "release half-turn π/w (s)",
        &|w| std::f64::consts::PI / w,
        2,
    );
    out += &row(
        "mean speed (mm/s)",
        &|s| sw(s).map(|w| w.mean_speed_m_per_s),
        1e3,
        2,
    );
    out += &row(
        "volume per cycle (ml)",
        &|s| sw(s).map(|w| w.expelled_volume_per_cycle_m3),
        1e6,
        2,
    );
    out += &row(
        "max expelled volume (ml)",
        &|s| sw(s).map(|w| w.max_expelled_volume_m3),
        1e6,
        2,
    );
    out += &row(
        "stroke ratio L/D",
        &|s| sw(s).map(|w| w.stroke_ratio),
        1.0,
        2,
    );
    out += &row(
        "peak thrust (mN)",
        &|s| sw(s).map(|w| w.peak_thrust_n),
        1e3,
        1,
    );
    out += &row(
        "mean thrust (mN)",
        &|s| sw(s).map(|w| w.mean_thrust_n),
        1e3,
        2,
    );
    out += &row(
        "refill through valve (ml/cycle)",
        &|s| sw(s).and_then(|w| w.refill_valve_per_cycle_m3),
        1e6,
        2,
    );
    out += &row(
        "refill through nozzle (ml/cycle)",
        &|s| sw(s).and_then(|w| w.refill_nozzle_per_cycle_m3),
        1e6,
        2,
    );
    out += &row("wall time (s)", &|s| Some(s.wall_time_s), 1.0, 3);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(case: &str) -> RunResult {
        RunResult {
            path: PathBuf::from("result.h5"),
            run_dir: PathBuf::from("."),
            attrs: BTreeMap::new(),
            case: case.parse().unwrap(),
            summary: serde_json::Map::new(),
            time: vec![],
            series: BTreeMap::new(),
            wall: None,
        }
    }

    #[test]
    fn rate_axis_uses_the_labels_only_when_every_case_has_one() {
        let labelled = "[actuation]\nangular_velocity = 3.76\npulsation_label_hz = 1.88\n";
        let bare = "[actuation]\nangular_velocity = 5.32\n";
        let (label, rates) = rate_axis(&[result(labelled), result(labelled)]);
        assert!(label.contains("labelled in the paper"));
        assert_eq!(rates, vec![1.88, 1.88]);
        let (label, rates) = rate_axis(&[result(labelled), result(bare)]);
        assert!(label.contains("w/2π"), "{label}");
        assert!((rates[0] - 3.76 / TAU).abs() < 1e-12 && (rates[1] - 5.32 / TAU).abs() < 1e-12);
    }

    #[test]
    fn planned_runs_are_labelled_by_model_and_reading() {
        let case = |actuation: &str| {
            case::parse_str(&format!(
                "[case]\nname = \"c\"\nmodel = \"ring\"\n[actuation]\n{actuation}\n\
                 [nozzle]\nlength = 0.02\ndiameter = 0.03\n"
            ))
            .unwrap()
        };
        let runs = planned_runs(&case("pulsation_label_hz = 2.66"));
        let got: Vec<(String, String, f64)> = runs
            .iter()
            .map(|r| (r.label(), r.folder(), r.angular_velocity))
            .collect();
        let want = [
            ("lumped, paper rate", "lumped-paper-rate", 5.32),
            ("ring, 2πf", "ring-2pif", TAU * 2.66),
            ("ring, paper rate", "ring-paper-rate", 5.32),
            ("lumped, 2πf", "lumped-2pif", TAU * 2.66),
        ];
        assert_eq!(got.len(), want.len());
        for ((label, folder, w), (l, f, x)) in got.iter().zip(want) {
            assert_eq!((label.as_str(), folder.as_str()), (l, f));
            assert!((w - x).abs() < 1e-12, "{label}: {w}");
        }
        // An explicit w: both models at it, named by it.
        let runs = planned_runs(&case("pulsation_label_hz = 2.66\nangular_velocity = 4.0"));
        let labels: Vec<String> = runs.iter().map(PlannedRun::label).collect();
        assert_eq!(labels, ["lumped, w = 4 rad/s", "ring, w = 4 rad/s"]);
        assert_eq!(runs[1].folder(), "ring");
    }

    #[test]
    fn nozzles_sort_as_the_paper_numbers_them() {
        let key = |l: f64, d: f64| {
            nozzle_key(&result(&format!(
                "[nozzle]\nlength = {l}\ndiameter = {d}\n"
            )))
        };
        let mut keys = [key(0.06, 0.02), key(0.02, 0.03), key(0.06, 0.03)];
        keys.sort();
        assert_eq!(keys, [key(0.02, 0.03), key(0.06, 0.03), key(0.06, 0.02)]);
    }
}
