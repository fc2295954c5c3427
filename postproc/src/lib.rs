//! softjet-postproc: reads softjet result files and turns them into metrics, figures, reports,
//! CSV and an XDMF sidecar for ParaView.
//!
//! Module map: [`result`] (reading the HDF5 layout of docs/case-format.md), [`metrics`] (cycles,
//! averages, impulses, refill split, slack fraction, efficiency, cost of transport;
//! definitions in docs/physics.md §3), [`style`] (sizes, palette, bundled font, SVG to PNG),
//! [`plot`] (figure model, layout and rendering), [`figures`] (the figures of one run), [`compare`] (several runs overlaid, the
//! speed-versus-rate picture, summary tables), [`export`] (CSV, summary rows), [`xdmf`]
//! (ParaView sidecar), [`report`] (report.md), [`study`] (a sweep's table and figures),
//! [`measured`] (a user's CSV overlaid).
//!
//! The solver is used only through its public items: the output module's file names and the
//! swim metrics.

pub mod compare;
pub mod export;
pub mod figures;
pub mod measured;
pub mod metrics;
pub mod plot;
pub mod report;
pub mod result;
pub mod sketch;
pub mod study;
pub mod style;
pub mod xdmf;

pub use result::{ReadError, RunResult};

use std::path::PathBuf;

/// Folder (inside the run folder) that receives the figures.
pub const FIGURES_DIR: &str = "figures";
/// File name of the report.
pub const REPORT_FILE: &str = "report.md";

/// What `post` does besides figures and the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PostOptions {
    /// Also write `timeseries.csv`.
    pub csv: bool,
}

/// What `post` wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct PostInfo {
    /// The result file read.
    pub result_path: PathBuf,
    /// Figure files written (PNG and SVG).
    pub figures: Vec<PathBuf>,
    /// One line per figure or panel skipped, saying which data are missing.
    pub notes: Vec<String>,
    /// The XDMF sidecar, when the result has wall snapshots.
    pub xdmf: Option<PathBuf>,
    /// The CSV export, when asked for.
    pub csv: Option<PathBuf>,
    /// The report.
    pub report: PathBuf,
}

/// Post-processing failed.
#[derive(Debug, thiserror::Error)]
pub enum PostError {
    /// The result file is missing or unreadable (bad input).
    #[error(transparent)]
    Read(#[from] ReadError),
    /// A figure could not be drawn or written.
    #[error(transparent)]
    Figure(#[from] plot::FigureError),
    /// The XDMF sidecar could not be written.
    #[error(transparent)]
    Xdmf(#[from] xdmf::XdmfError),
    /// Another output file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Draws every planned figure into `dir`; returns the files written and the skip notes.
pub fn draw_planned(
    planned: &[figures::Planned],
    dir: &std::path::Path,
) -> Result<(Vec<PathBuf>, Vec<String>), PostError> {
    let mut files = Vec::new();
    let mut notes = Vec::new();
    for p in planned {
        match p {
            figures::Planned::Stacked(name, f) => files.extend(plot::save(f, dir, name)?),
            figures::Planned::Filmstrip(name, f) => files.extend(plot::save(f, dir, name)?),
            figures::Planned::Timeline(name, f) => files.extend(plot::save(f, dir, name)?),
            figures::Planned::Skipped(name, why) => notes.push(format!("{name} skipped: {why}")),
        }
    }
    Ok((files, notes))
}

/// `softjet post RESULT`: figures into `RUN/figures/`, `RUN/wall.xdmf` (with wall snapshots),
/// `RUN/report.md`, and with `options.csv` `RUN/timeseries.csv`.
pub fn post(path: &std::path::Path, options: PostOptions) -> Result<PostInfo, PostError> {
    post_measured(path, options, &[])
}

/// [`post`] with measurements overlaid on the figures they fit (`post --measured`); a
/// measurement that fits none gets a note.
pub fn post_measured(
    path: &std::path::Path,
    options: PostOptions,
    measured: &[measured::Measured],
) -> Result<PostInfo, PostError> {
    let r = RunResult::open(path)?;
    let metrics = metrics::run_metrics(&r);
    let mut notes = Vec::new();
    if let Err(e) = &metrics {
        notes.push(format!("metrics skipped: {e}"));
    }
    let m = metrics.as_ref().ok();
    let mut planned = figures::plan(&r, m);
    for data in measured {
        notes.extend(data.overlay(&mut planned));
    }
    // A failed or interrupted result beside a completed one never replaces the completed
    // run's figures, report or sidecar: its own go under `.failed` names.
    let beside_completed = r.attrs.get("status").map(String::as_str) != Some("completed")
        && r.run_dir
            .join(softjet_solver::output::RESULT_FILE)
            .is_file();
    let name = |stem: &str, ext: &str| {
        if beside_completed {
            format!("{stem}.failed{ext}")
        } else {
            format!("{stem}{ext}")
        }
    };
    let fig_dir = r.run_dir.join(name(FIGURES_DIR, ""));
    let (files, skipped) = draw_planned(&planned, &fig_dir)?;
    notes.extend(skipped);
    let xdmf = xdmf::write_named(&r, &name("wall", ".xdmf"), &name("wall-fields", ".h5"))?;
    let csv = if options.csv {
        Some(export::write_csv(&r).map_err(|source| PostError::Write {
            path: r.run_dir.join(export::CSV_FILE),
            source,
        })?)
    } else {
        None
    };
    let report_path = r.run_dir.join(name("report", ".md"));
    let mut text = report::run_report(&r, m, &planned, &notes);
    if beside_completed {
        // Its figures are the ones under the `.failed` name.
        text = text.replace(
            &format!("]({FIGURES_DIR}/"),
            &format!("]({FIGURES_DIR}.failed/"),
        );
    }
    std::fs::write(&report_path, text).map_err(|source| PostError::Write {
        path: report_path.clone(),
        source,
    })?;
    Ok(PostInfo {
        result_path: r.path.clone(),
        figures: files,
        notes,
        xdmf,
        csv,
        report: report_path,
    })
}
