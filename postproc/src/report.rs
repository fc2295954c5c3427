//! `report.md`: a run readable on any git host (case summary, metrics, per-cycle table, figures
//! by relative link).

use crate::export::{markdown_transposed, summary_row};
use crate::figures::{Planned, DETAIL_CYCLES};
use crate::metrics::RunMetrics;
use crate::result::RunResult;
use crate::FIGURES_DIR;
use std::fmt::Write as _;

/// The report of one run.
pub fn run_report(
    r: &RunResult,
    m: Option<&RunMetrics>,
    planned: &[Planned],
    notes: &[String],
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n", r.label());
    let file = r
        .path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let _ = writeln!(s, "| | |\n|---|---|");
    for (k, v) in [
        ("result file", file.as_str()),
        ("model", r.attr("model")),
        ("analysis", r.attr("analysis")),
        ("status", r.attr("status")),
        ("message", r.attr("message")),
        ("softjet version", r.attr("softjet_version")),
        ("git commit", r.attr("git_commit")),
        ("created (UTC)", r.attr("created_utc")),
    ] {
        let _ = writeln!(s, "| {k} | {} |", if v.is_empty() { "—" } else { v });
    }
    let description = r
        .case
        .get("case")
        .and_then(|c| c.get("description"))
        .and_then(|d| d.as_str())
        .unwrap_or("");
    if !description.is_empty() {
        let _ = writeln!(s, "\n{description}");
    }

    let _ = writeln!(s, "\n## Summary\n");
    if let Some(m) = m {
        let _ = writeln!(
            s,
            "Averaged over the whole cycles {}..{} ({:.2} to {:.2} s; cycles of {:.4} s from \
             t = 0); mean speed, V_e per cycle, stroke ratio, mean thrust and refill from {}, the \
             impulses, slack, powers and costs of transport from the stored samples; \
             definitions in docs/physics.md §2-3.\n",
            m.window_cycles.start,
            m.window_cycles.end,
            m.window.0,
            m.window.1,
            m.period,
            m.swim_source.describe()
        );
    }
    s.push_str(&markdown_transposed(&summary_row(r, m)));

    if let Some(m) = m {
        let _ = writeln!(s, "\n## Cycles\n");
        s.push_str(
            "| cycle | start (s) | mean speed (mm/s) | thrust impulse (mN s) | V_e (ml) | stroke ratio | slack fraction |\n|---|---|---|---|---|---|---|\n",
        );
        for c in &m.cycles {
            let slack = c
                .slack_fraction
                .map_or("n/a".to_string(), |x| format!("{x:.3}"));
            let impulse = c.impulse_n_s.get("thrust").copied().unwrap_or(f64::NAN);
            let _ = writeln!(
                s,
                "| {} | {:.3} | {:.2} | {:.3} | {:.2} | {:.2} | {slack} |",
                c.index,
                c.start_s,
                1e3 * c.mean_speed_m_per_s,
                1e3 * impulse,
                1e6 * c.expelled_volume_m3,
                c.stroke_ratio
            );
        }
    }

    let _ = writeln!(s, "\n## Figures\n");
    let _ = writeln!(
        s,
        "Motion and energy over the whole run; the other time series over the last {DETAIL_CYCLES} \
         whole cycles; the filmstrip over the last whole cycle with snapshots (vector versions: \
         the `.svg` files beside the PNGs).\n"
    );
    for p in planned {
        let name = match p {
            Planned::Stacked(name, _)
            | Planned::Filmstrip(name, _)
            | Planned::Timeline(name, _) => name,
            Planned::Skipped(..) => continue,
        };
        let _ = writeln!(s, "![{name}]({FIGURES_DIR}/{name}.png)\n");
    }
    if !notes.is_empty() {
        let _ = writeln!(s, "Not drawn (the result lacks the data):\n");
        for n in notes {
            let _ = writeln!(s, "- {n}");
        }
    }
    if r.wall.is_some() {
        let _ = writeln!(
            s,
            "\nParaView: open `{}` (wall outlines over time, displacement and curvature).",
            crate::xdmf::XDMF_FILE
        );
    }
    s
}
