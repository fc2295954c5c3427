//! Progress of runs: bars on a terminal, plain lines in a batch log.
//!
//! On a terminal every run gets an indicatif bar (a sweep stacks them under an overall bar in
//! one multi-progress display); every line fits 80 columns. Off a terminal (a Slurm job's log,
//! a pipe) a run prints one plain line on stderr each time 10 s of wall time or 10 % of its
//! simulated time has passed, and when it ends, so that a cluster job log is never silent:
//! `[label] t = 4.00/40.00 s (10 %), 12.3 sim s/s, ETA 29 s`.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Wall time between two plain progress lines.
pub const LINE_INTERVAL: Duration = Duration::from_secs(10);
/// Fraction of the simulated time between two plain progress lines.
pub const LINE_FRACTION: f64 = 0.1;
/// Longest run label shown in front of a bar.
const LABEL_WIDTH: usize = 24;

/// How progress is shown.
#[derive(Clone)]
pub enum Display {
    /// indicatif bars on stderr (a terminal).
    Bars(MultiProgress),
    /// Plain lines on stderr (a log file or pipe).
    Lines,
}

impl Display {
    /// Bars when stderr is a terminal, lines otherwise.
    pub fn detect() -> Display {
        if std::io::stderr().is_terminal() {
            Display::Bars(MultiProgress::with_draw_target(ProgressDrawTarget::stderr()))
        } else {
            Display::Lines
        }
    }

    /// The progress of one run, labelled (empty label: a single run).
    pub fn run(&self, label: &str) -> RunProgress {
        let label = shorten(label, LABEL_WIDTH);
        let bar = match self {
            Display::Bars(multi) => {
                let bar = multi.add(ProgressBar::new(1000));
                let template = if label.is_empty() {
                    "{bar:24} t = {msg} {elapsed_precise} ETA {eta}"
                } else {
                    "{prefix:24} {bar:12} {msg} ETA {eta}"
                };
                bar.set_style(ProgressStyle::with_template(template).expect("a valid template"));
                bar.set_prefix(label.clone());
                Some(bar)
            }
            Display::Lines => None,
        };
        RunProgress {
            label,
            bar,
            start: Instant::now(),
            last_line: None,
        }
    }

    /// A line of text that does not tear the bars.
    pub fn println(&self, line: &str) {
        match self {
            Display::Bars(multi) => {
                if multi.println(line).is_err() {
                    eprintln!("{line}");
                }
            }
            Display::Lines => eprintln!("{line}"),
        }
    }
}

/// The progress of one run.
pub struct RunProgress {
    label: String,
    bar: Option<ProgressBar>,
    start: Instant,
    /// (wall time, simulated fraction) of the last plain line.
    last_line: Option<(Instant, f64)>,
}

impl RunProgress {
    /// The run is at simulated time `t` of `end`.
    pub fn update(&mut self, t: f64, end: f64) {
        let fraction = if end > 0.0 {
            (t / end).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let elapsed = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = t / elapsed;
        match &self.bar {
            Some(bar) => {
                bar.set_position((1000.0 * fraction) as u64);
                bar.set_message(format!("{t:.2}/{end:.2} s {rate:>6.1} sim s/s"));
            }
            None => {
                let now = Instant::now();
                let due = match self.last_line {
                    None => true,
                    Some((at, f)) => {
                        now.duration_since(at) >= LINE_INTERVAL || fraction - f >= LINE_FRACTION
                    }
                };
                if due {
                    self.last_line = Some((now, fraction));
                    eprintln!("{}", self.line(t, end, fraction, rate, elapsed));
                }
            }
        }
    }

    fn line(&self, t: f64, end: f64, fraction: f64, rate: f64, elapsed: f64) -> String {
        let eta = if fraction > 0.0 {
            format!("{:.0} s", elapsed * (1.0 - fraction) / fraction)
        } else {
            "?".into()
        };
        let label = if self.label.is_empty() {
            String::new()
        } else {
            format!("[{}] ", self.label)
        };
        format!(
            "{label}t = {t:.2}/{end:.2} s ({:.0} %), {rate:.1} sim s/s, ETA {eta}",
            100.0 * fraction
        )
    }

    /// The run ended (either way): remove its bar; a batch log gets a closing line.
    pub fn finish(self, what: &str) {
        match self.bar {
            Some(bar) => bar.finish_and_clear(),
            None => {
                let label = if self.label.is_empty() {
                    String::new()
                } else {
                    format!("[{}] ", self.label)
                };
                eprintln!(
                    "{label}{what} after {:.1} s of wall time",
                    self.start.elapsed().as_secs_f64()
                );
            }
        }
    }
}

/// The overall bar of a sweep.
pub struct Overall {
    bar: Option<ProgressBar>,
    total: usize,
    start: Instant,
}

impl Overall {
    /// `total` runs to do.
    pub fn new(display: &Display, total: usize) -> Overall {
        let bar = match display {
            Display::Bars(multi) => {
                let bar = multi.add(ProgressBar::new(total as u64));
                bar.set_style(
                    ProgressStyle::with_template(
                        "sweep {bar:30} {pos}/{len} runs {msg} [{elapsed_precise}, ETA {eta}]",
                    )
                    .expect("a valid template"),
                );
                Some(bar)
            }
            Display::Lines => None,
        };
        Overall {
            bar,
            total,
            start: Instant::now(),
        }
    }

    /// `done` runs finished, `failed` of them failed.
    pub fn set(&self, done: usize, failed: usize) {
        let msg = if failed > 0 {
            format!(" ({failed} failed)")
        } else {
            String::new()
        };
        match &self.bar {
            Some(bar) => {
                bar.set_position(done as u64);
                bar.set_message(msg);
            }
            None => {
                let elapsed = self.start.elapsed().as_secs_f64();
                let eta = if done > 0 {
                    format!(
                        ", ETA {:.0} s",
                        elapsed * (self.total - done) as f64 / done as f64
                    )
                } else {
                    String::new()
                };
                eprintln!(
                    "sweep: {done}/{} runs done{msg} after {elapsed:.1} s{eta}",
                    self.total
                );
            }
        }
    }

    /// Removes the bar.
    pub fn finish(self) {
        if let Some(bar) = self.bar {
            bar.finish_and_clear();
        }
    }
}

/// `text` cut to `width` characters, with an ellipsis at the end when cut (a run's folder
/// name starts with its first axis's value, which tells the runs apart best).
fn shorten(text: &str, width: usize) -> String {
    if text.chars().count() <= width {
        return text.to_string();
    }
    let head: String = text.chars().take(width - 1).collect();
    format!("{head}…")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_are_shortened_in_the_middle() {
        assert_eq!(shorten("short", 24), "short");
        let s = shorten("diameter-0.012__rate_reading-pulse-frequency", 24);
        assert_eq!(s.chars().count(), 24);
        assert_eq!(s, "diameter-0.012__rate_re…");
    }

    #[test]
    fn a_plain_line_fits_80_columns() {
        let p = Display::Lines.run("diameter-0.012__rate_reading-pulse-frequency");
        let line = p.line(12.345, 40.0, 0.31, 1234.5, 10.0);
        assert!(line.chars().count() <= 80, "{} chars: {line}", line.len());
    }
}
