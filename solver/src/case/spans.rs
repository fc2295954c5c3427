//! Source positions for case-file problems: a spanned parse of the TOML text, searched by TOML
//! path (for validation problems) or by byte offset (for serde's errors).

use super::Problem;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The case text and its spanned parse tree.
pub(crate) struct SpanTree<'a> {
    text: &'a str,
    root: Spanned<DeTable<'a>>,
}

impl<'a> SpanTree<'a> {
    /// Parses the text; a syntax error comes back as a placed problem.
    pub(crate) fn parse(text: &'a str) -> Result<Self, Problem> {
        match DeTable::parse(text) {
            Ok(root) => Ok(SpanTree { text, root }),
            Err(err) => {
                let offset = err.span().map(|s| s.start).unwrap_or(0);
                let (line, column) = line_column(text, offset);
                Err(Problem {
                    line,
                    column,
                    key: String::new(),
                    message: format!("TOML syntax error: {}", err.message().trim()),
                })
            }
        }
    }

    /// Places a serde error (unknown key, wrong type, missing key) and names its TOML path.
    pub(crate) fn problem_from_toml_error(&self, err: &toml::de::Error) -> Problem {
        let offset = err.span().map(|s| s.start).unwrap_or(0);
        let (line, column) = line_column(self.text, offset);
        let mut key = String::new();
        path_at_offset(self.root.get_ref(), offset, &mut key);
        Problem {
            line,
            column,
            key,
            message: plain_types(err.message().trim()),
        }
    }

    /// Places a validation problem given its TOML path (`nozzle.diameter`, `wall.fairlead[1]`).
    /// A key absent from the file (its default is at fault) is placed at its table, or at the
    /// file start, and the message says so.
    pub(crate) fn problem_at_key(&self, key: &str, message: String) -> Problem {
        let (offset, found) = self.offset_of(key);
        let (line, column) = line_column(self.text, offset);
        let message = if found {
            message
        } else {
            format!("{message} (the default; set `{key}` explicitly)")
        };
        Problem {
            line,
            column,
            key: key.to_string(),
            message,
        }
    }

    fn offset_of(&self, key: &str) -> (usize, bool) {
        let mut table: &DeTable = self.root.get_ref();
        let mut best = 0;
        let parts: Vec<&str> = key.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let (name, index) = split_index(part);
            let Some((_, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
                return (best, false);
            };
            best = value.span().start;
            let mut value = value;
            if let Some(index) = index {
                match value.get_ref().as_array().and_then(|a| a.get(index)) {
                    Some(element) => value = element,
                    None => return (best, false),
                }
                best = value.span().start;
            }
            if i + 1 == parts.len() {
                return (best, true);
            }
            match value.get_ref().as_table() {
                Some(inner) => table = inner,
                None => return (best, false),
            }
        }
        (best, true)
    }
}

/// serde names Rust types; a case-file author thinks in TOML's.
fn plain_types(message: &str) -> String {
    message
        .replace("expected f64", "expected a number")
        .replace("expected usize", "expected a non-negative integer")
        .replace("expected a string", "expected a quoted string")
}

/// Splits `name[3]` into `("name", Some(3))`.
fn split_index(part: &str) -> (&str, Option<usize>) {
    if let Some(open) = part.find('[') {
        let index = part[open + 1..].trim_end_matches(']').parse().ok();
        (&part[..open], index)
    } else {
        (part, None)
    }
}

/// Appends to `path` the dotted path of the deepest key whose key or value contains `offset`.
fn path_at_offset(table: &DeTable, offset: usize, path: &mut String) {
    for (k, v) in table.iter() {
        let in_key = k.span().contains(&offset);
        let in_value = v.span().contains(&offset);
        if in_key || in_value {
            if !path.is_empty() {
                path.push('.');
            }
            path.push_str(k.get_ref());
            if in_value {
                match v.get_ref() {
                    DeValue::Table(inner) => path_at_offset(inner, offset, path),
                    DeValue::Array(items) => {
                        if let Some(i) = items.iter().position(|e| e.span().contains(&offset)) {
                            path.push_str(&format!("[{i}]"));
                        }
                    }
                    _ => {}
                }
            }
            return;
        }
    }
    // Not inside any value: a missing-key error points at the table that lacks it; find the
    // table whose header precedes the offset most closely.
    let mut nearest: Option<(usize, &str, &DeTable)> = None;
    for (k, v) in table.iter() {
        if let DeValue::Table(inner) = v.get_ref() {
            let start = k.span().start;
            if start <= offset && nearest.is_none_or(|(s, _, _)| start > s) {
                nearest = Some((start, k.get_ref(), inner));
            }
        }
    }
    // A table's span covers its `[header]` only, so an error in its body lands here too.
    if let Some((_, name, inner)) = nearest {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(name);
        path_at_offset(inner, offset, path);
    }
}

/// 1-based line and column (in characters) of a byte offset.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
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
    fn keys_are_found_by_path() {
        let text = "[case]\nname = 'x'\n[wall]\nfairlead = [0.0, 0.5]\n";
        let tree = SpanTree::parse(text).unwrap();
        let p = tree.problem_at_key("wall.fairlead[1]", "bad".into());
        assert_eq!((p.line, p.column), (4, 18));
        let p = tree.problem_at_key("wall.thickness", "bad".into());
        assert!(p.message.contains("the default"));
        assert_eq!(p.line, 3);
    }
}
