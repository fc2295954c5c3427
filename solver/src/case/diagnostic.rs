//! A problem of a case and its rendering in the manner of cargo and rustc: a header naming the
//! key, a `-->` line with file:line:column, the source line numbered, a caret run under the
//! offending key or value, and `= help:` lines. Plain text (no colour): the output is read in
//! logs and batch jobs as often as on a terminal.
//!
//! ```text
//! error: nozzle.diameter: must be positive and finite (got -0.03 m)
//!   --> case.toml:30:12
//!    |
//! 30 | diameter = -0.03
//!    |            ^^^^^ must be positive
//! ```
//!
//! A problem that comes from a command-line override (`--set nozzle.diameter=-0.03`) has no
//! line in the file: its `-->` line names the override instead. A case read from standard input
//! is named `<stdin>`.

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

/// How bad a problem is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// The case is refused (exit 2).
    Error,
    /// The case runs; the user is told (stderr, exit 0).
    Warning,
}

impl Severity {
    fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// Where a problem is.
#[derive(Debug, Clone, PartialEq)]
pub enum Origin {
    /// At these bytes of the case text.
    Text(Range<usize>),
    /// In the case as a whole, at no line (a missing table).
    Source,
    /// In a command-line override, named as the user wrote it (`--set KEY=VALUE`).
    Override(String),
}

/// One thing wrong with a case, placed in its source.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// 1-based line of the offending key or value; 0 when it is in no line of the text (a
    /// missing table, an override).
    pub line: usize,
    /// 1-based column (characters); 0 as `line`.
    pub column: usize,
    /// TOML path of the key, e.g. `nozzle.diameter`; empty for a syntax error.
    pub key: String,
    /// What is wrong, with the offending value where there is one.
    pub message: String,
    /// Error or warning.
    pub severity: Severity,
    /// Where it is.
    pub origin: Origin,
    /// A few words under the caret ("expected a number"); may be empty.
    pub label: String,
    /// Other places of the text worth showing, with their labels ("first defined here").
    pub related: Vec<(Range<usize>, String)>,
    /// `= help:` lines ("did you mean `diameter`?").
    pub help: Vec<String>,
}

impl Problem {
    /// An error at `span` of `text`.
    pub fn at(text: &str, span: Range<usize>, key: &str, message: impl Into<String>) -> Self {
        let (line, column) = line_column(text, span.start);
        Problem {
            line,
            column,
            key: key.to_string(),
            message: message.into(),
            severity: Severity::Error,
            origin: Origin::Text(span),
            label: String::new(),
            related: Vec::new(),
            help: Vec::new(),
        }
    }

    /// An error of the case as a whole (no line to show).
    pub fn in_source(key: &str, message: impl Into<String>) -> Self {
        Problem {
            line: 0,
            column: 0,
            key: key.to_string(),
            message: message.into(),
            severity: Severity::Error,
            origin: Origin::Source,
            label: String::new(),
            related: Vec::new(),
            help: Vec::new(),
        }
    }

    /// An error of a command-line override, e.g. `setting = "--set nozzle.diameter=-0.03"`.
    pub fn in_override(setting: &str, key: &str, message: impl Into<String>) -> Self {
        Problem {
            origin: Origin::Override(setting.to_string()),
            ..Problem::in_source(key, message)
        }
    }

    /// The same problem as a warning.
    pub fn warning(self) -> Self {
        Problem {
            severity: Severity::Warning,
            ..self
        }
    }

    /// With a label under the caret.
    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// With a `= help:` line.
    pub fn help(mut self, help: impl Into<String>) -> Self {
        self.help.push(help.into());
        self
    }

    /// With another place of the text shown.
    pub fn related(mut self, span: Range<usize>, label: impl Into<String>) -> Self {
        self.related.push((span, label.into()));
        self
    }

    /// The header line: `error: nozzle.diameter: must be positive ...`.
    pub fn headline(&self) -> String {
        let mut out = format!("{}: ", self.severity.as_str());
        if !self.key.is_empty() {
            out.push_str(&self.key);
            out.push_str(": ");
        }
        out.push_str(&self.message);
        out
    }

    /// `case.toml:30:12: nozzle.diameter: must be positive ...` (one line, for logs and the
    /// `Display` of errors).
    pub fn one_line(&self, source: &str) -> String {
        let place = match &self.origin {
            Origin::Text(_) => format!("{source}:{}:{}", self.line, self.column),
            Origin::Source => source.to_string(),
            Origin::Override(setting) => setting.clone(),
        };
        let mut out = format!("{place}: ");
        if !self.key.is_empty() {
            out.push_str(&self.key);
            out.push_str(": ");
        }
        out.push_str(&self.message);
        out
    }

    /// The full rendering, cargo style, ending in a newline. `source` names the text (a path,
    /// or `<stdin>`); `text` is the case text the spans refer to.
    pub fn render(&self, source: &str, text: &str) -> String {
        let mut out = self.headline();
        out.push('\n');
        let mut marks: Vec<(Range<usize>, char, &str)> = Vec::new();
        if let Origin::Text(span) = &self.origin {
            marks.push((span.clone(), '^', self.label.as_str()));
        }
        for (span, label) in &self.related {
            marks.push((span.clone(), '-', label.as_str()));
        }
        marks.sort_by_key(|(s, _, _)| s.start);
        let last_line = marks
            .iter()
            .map(|(s, _, _)| line_column(text, s.start).0)
            .max()
            .unwrap_or(1);
        let gutter = last_line.to_string().len();
        let pad = " ".repeat(gutter);
        match &self.origin {
            Origin::Text(_) => {
                let _ = writeln!(out, "{pad}--> {source}:{}:{}", self.line, self.column);
            }
            Origin::Source => {
                let _ = writeln!(out, "{pad}--> {source}");
            }
            Origin::Override(setting) => {
                let _ = writeln!(out, "{pad}--> {setting} (command line)");
            }
        }
        if !marks.is_empty() {
            let _ = writeln!(out, "{pad} |");
            for (span, mark, label) in &marks {
                let (line, column) = line_column(text, span.start);
                let content = text.lines().nth(line - 1).unwrap_or("");
                let _ = writeln!(out, "{line:>gutter$} | {content}");
                // Underline to the span's end on this line (at least one mark).
                let rest: String = content.chars().skip(column - 1).collect();
                let width = text
                    .get(span.clone())
                    .map(|s| s.lines().next().unwrap_or("").chars().count())
                    .unwrap_or(1)
                    .min(rest.chars().count())
                    .max(1);
                let mut underline = format!(
                    "{pad} | {}{}",
                    " ".repeat(column - 1),
                    mark.to_string().repeat(width)
                );
                if !label.is_empty() {
                    underline.push(' ');
                    underline.push_str(label);
                }
                let _ = writeln!(out, "{}", underline.trim_end());
            }
        }
        if !self.help.is_empty() {
            if !marks.is_empty() {
                let _ = writeln!(out, "{pad} |");
            }
            for h in &self.help {
                let _ = writeln!(out, "{pad} = help: {h}");
            }
        }
        out
    }
}

/// How a case source is named in messages: its path, or `<stdin>` for `-`.
pub fn source_name(path: &Path) -> String {
    if path == Path::new("-") {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// Optimal-string-alignment distance (Levenshtein with adjacent transpositions, so that
/// `diametre` is one edit from `diameter`).
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let (a, b): (Vec<char>, Vec<char>) = (a.chars().collect(), b.chars().collect());
    let mut d = vec![vec![0usize; b.len() + 1]; a.len() + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut best = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                best = best.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = best;
        }
    }
    d[a.len()][b.len()]
}

/// The candidate nearest to `word` if it is near enough to be a slip: at most a third of the
/// word's length in edits (at least one), as rustc's suggestions; ties go to the first.
pub(crate) fn did_you_mean<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    let lower = word.to_lowercase();
    candidates
        .iter()
        .map(|c| (edit_distance(&lower, &c.to_lowercase()), *c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_from_one() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 11), (2, 6));
    }

    #[test]
    fn transpositions_and_slips_are_suggested_and_strangers_are_not() {
        assert_eq!(edit_distance("diametre", "diameter"), 1);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        let keys = ["length", "diameter", "flow_coefficient"];
        assert_eq!(did_you_mean("diametre", &keys), Some("diameter"));
        assert_eq!(did_you_mean("lenght", &keys), Some("length"));
        assert_eq!(did_you_mean("Diameter", &keys), Some("diameter"));
        assert_eq!(did_you_mean("colour", &keys), None);
    }

    #[test]
    fn the_rendering_is_cargos() {
        let text = "[nozzle]\nlength = 0.02\ndiameter = -0.03\n";
        let span = text.find("-0.03").unwrap()..text.find("-0.03").unwrap() + 5;
        let p = Problem::at(text, span, "nozzle.diameter", "must be positive")
            .labelled("here")
            .help("give the exit diameter in metres");
        assert_eq!(
            p.render("case.toml", text),
            "error: nozzle.diameter: must be positive\n \
             --> case.toml:3:12\n  \
             |\n\
             3 | diameter = -0.03\n  \
             |            ^^^^^ here\n  \
             |\n  \
             = help: give the exit diameter in metres\n"
        );
        let o = Problem::in_override("--set nozzle.diameter=-0.03", "nozzle.diameter", "bad");
        assert_eq!(
            o.render("case.toml", text),
            "error: nozzle.diameter: bad\n --> --set nozzle.diameter=-0.03 (command line)\n"
        );
        assert_eq!(source_name(Path::new("-")), "<stdin>");
    }
}
