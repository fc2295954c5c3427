//! Source positions for case-file problems: a spanned parse of the TOML text, searched by TOML
//! path (for validation problems) or by byte offset (for serde's errors).

use super::diagnostic::Problem;
use std::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// The case text and its spanned parse tree.
pub(crate) struct SpanTree<'a> {
    text: &'a str,
    root: Spanned<DeTable<'a>>,
}

/// A syntax error placed at its span.
pub(crate) fn syntax_problem(text: &str, err: &toml::de::Error) -> Problem {
    let span = err.span().unwrap_or(0..0);
    Problem::at(
        text,
        span,
        "",
        format!("TOML syntax error: {}", err.message().trim()),
    )
}

/// A "duplicate key" parse error as a problem naming the key and its first definition; `None`
/// for other errors. `root` is the recovered tree, which keeps the first definition.
pub(crate) fn duplicate_key(
    text: &str,
    root: &Spanned<DeTable>,
    err: &toml::de::Error,
) -> Option<Problem> {
    if !err.message().starts_with("duplicate key") {
        return None;
    }
    let span = err.span()?;
    let name = text.get(span.clone())?.trim().trim_matches(['"', '\'']);
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let header = text[line_start..span.start].trim_start().starts_with('[');
    let (path, first) = if header {
        // `[nozzle]` twice: the table is the key.
        let path = text[line_start..]
            .lines()
            .next()
            .unwrap_or("")
            .trim()
            .trim_start_matches('[')
            .trim_end_matches(']')
            .trim()
            .to_string();
        let first = root
            .get_ref()
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == path.as_str())
            .map(|(k, _)| k.span());
        (path, first)
    } else {
        // The table is the nearest `[header]` line above (the recovered tree may hold a
        // later definition of the same table, so its spans cannot say).
        let table = text[..line_start]
            .lines()
            .rev()
            .map(|l| l.split('#').next().unwrap_or("").trim())
            .find(|l| l.starts_with('[') && !l.starts_with("[[") && l.ends_with(']'))
            .map(|l| l.trim_matches(['[', ']']).trim().to_string())
            .unwrap_or_default();
        let inner = if table.is_empty() {
            Some(root.get_ref())
        } else {
            root.get_ref()
                .iter()
                .find(|(k, _)| k.get_ref().as_ref() == table.as_str())
                .and_then(|(_, v)| v.get_ref().as_table())
        };
        let first = inner.and_then(|t| {
            t.iter()
                .find(|(k, _)| k.get_ref().as_ref() == name)
                .map(|(k, _)| k.span())
        });
        let path = if table.is_empty() {
            name.to_string()
        } else {
            format!("{table}.{name}")
        };
        (path, first)
    };
    let what = if header {
        format!("the table [{path}] is defined twice")
    } else {
        format!("duplicate key `{name}`: it is already set")
    };
    let mut p = Problem::at(text, span.clone(), &path, what).labelled("defined again here");
    if let Some(first) = first.filter(|f| f.start < span.start) {
        p = p.related(first, "first defined here");
    }
    Some(p.help(if header {
        "write each table once and put all its keys under it".to_string()
    } else {
        "keep one of the two".to_string()
    }))
}

impl<'a> SpanTree<'a> {
    /// The text and its (recovered) parse tree.
    pub(crate) fn new(text: &'a str, root: Spanned<DeTable<'a>>) -> Self {
        SpanTree { text, root }
    }

    /// Places a serde error (a problem the structural pass did not foresee) and names its
    /// TOML path.
    pub(crate) fn problem_from_toml_error(&self, err: &toml::de::Error) -> Problem {
        let span = err.span().unwrap_or(0..0);
        let mut key = String::new();
        path_at_offset(self.root.get_ref(), span.start, &mut key);
        Problem::at(self.text, span, &key, plain_types(err.message().trim()))
    }

    /// Places a validation problem given its TOML path (`nozzle.diameter`, `wall.fairlead[1]`).
    /// A key absent from the file (its default is at fault) is placed at its table's header,
    /// or nowhere when the table is absent too, and the message says so.
    pub(crate) fn problem_at_key(&self, key: &str, message: String) -> Problem {
        match self.span_of(key) {
            (Some(span), true) => Problem::at(self.text, span, key, message),
            (place, _) => {
                let message = format!("{message} (the default; set `{key}` explicitly)");
                match place {
                    Some(span) => Problem::at(self.text, span, key, message)
                        .labelled(format!("`{key}` is not set in this table")),
                    None => Problem::in_source(key, message),
                }
            }
        }
    }

    /// A warning at a key or table the file writes.
    pub(crate) fn warning_at_key(&self, key: &str, why: String) -> Problem {
        let table = !key.contains('.');
        let span = if table {
            self.root
                .get_ref()
                .iter()
                .find(|(k, _)| k.get_ref().as_ref() == key)
                .map(|(k, _)| k.span())
        } else {
            self.key_span(key)
        };
        let message = if table {
            format!("the table is ignored: {why}")
        } else {
            format!("ignored: {why}")
        };
        let label = if table { "ignored table" } else { "ignored" };
        match span {
            Some(span) => Problem::at(self.text, span, key, message).labelled(label),
            None => Problem::in_source(key, message),
        }
        .warning()
    }

    /// Dotted paths of every table and key the file writes (`nozzle`, `nozzle.diameter`).
    pub(crate) fn present_keys(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (k, v) in self.root.get_ref().iter() {
            out.push(k.get_ref().to_string());
            if let Some(t) = v.get_ref().as_table() {
                for (k2, _) in t.iter() {
                    out.push(format!("{}.{}", k.get_ref(), k2.get_ref()));
                }
            }
        }
        out
    }

    /// The span of the key itself (not its value), if the file writes it.
    fn key_span(&self, key: &str) -> Option<Range<usize>> {
        let mut table: &DeTable = self.root.get_ref();
        let parts: Vec<&str> = key.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let (k, v) = table.iter().find(|(k, _)| k.get_ref().as_ref() == *part)?;
            if i + 1 == parts.len() {
                return Some(k.span());
            }
            table = v.get_ref().as_table()?;
        }
        None
    }

    /// The span of the key's value (or array element), and whether the file gives it; when it
    /// does not, the span of the nearest enclosing table the file writes (its header).
    fn span_of(&self, key: &str) -> (Option<Range<usize>>, bool) {
        let mut table: &DeTable = self.root.get_ref();
        let mut best = None;
        let parts: Vec<&str> = key.split('.').collect();
        for (i, part) in parts.iter().enumerate() {
            let (name, index) = split_index(part);
            let Some((_, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
                return (best, false);
            };
            let mut value = value;
            if let Some(index) = index {
                match value.get_ref().as_array().and_then(|a| a.get(index)) {
                    Some(element) => value = element,
                    None => return (Some(value.span()), false),
                }
            }
            if i + 1 == parts.len() {
                return (Some(value.span()), true);
            }
            best = Some(value.span());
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_found_by_path() {
        let text = "[case]\nname = 'x'\n[wall]\nfairlead = [0.0, 0.5]\n";
        let tree = SpanTree::new(text, DeTable::parse(text).unwrap());
        let p = tree.problem_at_key("wall.fairlead[1]", "bad".into());
        assert_eq!((p.line, p.column), (4, 18));
        let p = tree.problem_at_key("wall.thickness", "bad".into());
        assert!(p.message.contains("the default"));
        assert_eq!(p.line, 3);
        let p = tree.problem_at_key("time.step", "bad".into());
        assert_eq!(p.origin, crate::case::Origin::Source);
    }
}
