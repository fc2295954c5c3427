//! The structural pass over a parsed case: unknown keys, wrong types, missing keys, all of them.
//!
//! serde stops at the first problem; this pass walks the spanned parse tree against the schema
//! read from the derives ([`super::introspect`]) and reports every key of the file that serde
//! would refuse, each at its own span, with "did you mean" for a misspelt key or value (the
//! nearest name valid at that place, by [`did_you_mean`]) and the table a key belongs to when it
//! was put in the wrong one. It also repairs the tree so that the rest of the file can still be
//! validated in the same pass: a bad optional key is removed (its default stands in), a bad or
//! missing required key gets a placeholder. The repaired keys are returned so that validation
//! problems that would only be echoes of the placeholder are not reported.

use super::diagnostic::{did_you_mean, Problem};
use super::introspect::{one_of, Kind, Schema};
use std::borrow::Cow;
use toml::de::{DeArray, DeTable, DeValue};
use toml::Spanned;

/// The result of the pass.
pub(crate) struct Checked<'a> {
    /// The tree with bad keys removed and placeholders for missing or bad required ones.
    pub tree: Spanned<DeTable<'a>>,
    /// Every problem, in file order.
    pub problems: Vec<Problem>,
    /// TOML paths of removed or replaced keys.
    pub repaired: Vec<String>,
}

/// Checks `tree` (parsed from `text`) against `schema`.
pub(crate) fn check<'a>(text: &str, tree: &Spanned<DeTable<'a>>, schema: &Schema) -> Checked<'a> {
    let mut out = Checked {
        tree: tree.clone(),
        problems: Vec::new(),
        repaired: Vec::new(),
    };
    let header = tree.span();
    let mut root = std::mem::take(out.tree.get_mut());
    table(text, &mut root, "", header, schema, &mut out);
    *out.tree.get_mut() = root;
    out
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// How a message names a table: `[nozzle]`, or "the top level".
fn table_name(path: &str) -> String {
    if path.is_empty() {
        "the top level".to_string()
    } else {
        format!("[{path}]")
    }
}

fn table<'a>(
    text: &str,
    t: &mut DeTable<'a>,
    path: &str,
    header: std::ops::Range<usize>,
    schema: &Schema,
    out: &mut Checked<'a>,
) {
    let Some(fields) = schema.table(path) else {
        return;
    };
    let names: Vec<&str> = fields.iter().map(|f| f.name).collect();
    let keys: Vec<(String, std::ops::Range<usize>)> = t
        .iter()
        .map(|(k, _)| (k.get_ref().to_string(), k.span()))
        .collect();
    for (key, key_span) in keys {
        let full = join(path, &key);
        let Some(field) = fields.iter().find(|f| f.name == key) else {
            let is_table = t.get(key.as_str()).is_some_and(|v| v.get_ref().is_table());
            let what = if is_table && path.is_empty() {
                format!("unknown table [{key}]")
            } else {
                format!("unknown key `{key}` in {}", table_name(path))
            };
            let mut p = Problem::at(text, key_span, &full, what).labelled("unknown");
            p = match did_you_mean(&key, &names) {
                Some(near) => p.help(format!("did you mean `{near}`?")),
                None => match home_of(&key, schema, path) {
                    Some(home) => p.help(format!("`{key}` belongs in [{home}]")),
                    None => p.help(format!(
                        "the keys of {} are {}",
                        table_name(path),
                        list(&names)
                    )),
                },
            };
            out.problems.push(p);
            t.remove(key.as_str());
            continue;
        };
        let value = t.get_mut(key.as_str()).expect("a key of this table");
        if field.kind == Kind::Table && value.get_ref().is_table() {
            let span = value.span();
            if let DeValue::Table(inner) = value.get_mut() {
                table(text, inner, &full, span, schema, out);
            }
            continue;
        }
        let bad = value_problems(text, value, &field.kind, &full);
        if bad.is_empty() {
            continue;
        }
        out.problems.extend(bad);
        out.repaired.push(full);
        if field.required {
            *value = placeholder(&field.kind);
        } else {
            t.remove(key.as_str());
        }
    }
    for field in fields.iter().filter(|f| f.required) {
        if t.get(field.name).is_some() {
            continue;
        }
        let full = join(path, field.name);
        let p = if field.kind == Kind::Table {
            let needs: Vec<&str> = schema
                .table(&full)
                .map(|fs| fs.iter().filter(|f| f.required).map(|f| f.name).collect())
                .unwrap_or_default();
            let mut p = Problem::in_source(&full, format!("missing table [{full}]"));
            if !needs.is_empty() {
                p = p.help(format!(
                    "add a [{full}] table with {} (they have no default)",
                    needs
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(" and ")
                ));
            }
            p
        } else {
            Problem::at(
                text,
                header.clone(),
                &full,
                format!("missing key `{}` in {}", field.name, table_name(path)),
            )
            .labelled(format!("this table needs `{}`", field.name))
            .help(format!(
                "add `{}` ({}) to {}: it has no default",
                field.name,
                field.kind.describe(),
                table_name(path)
            ))
        };
        out.problems.push(p);
        let mut value = placeholder(&field.kind);
        if let (Some(inner), DeValue::Table(fresh)) = (schema.table(&full), value.get_mut()) {
            // A missing table gets its own required keys, so that the rest can be read.
            for f in inner.iter().filter(|f| f.required) {
                fresh.insert(
                    Spanned::new(0..0, Cow::Borrowed(f.name)),
                    placeholder(&f.kind),
                );
                out.repaired.push(join(&full, f.name));
            }
        }
        out.repaired.push(full);
        t.insert(Spanned::new(0..0, Cow::Borrowed(field.name)), value);
    }
}

/// The problems of one value of kind `kind` (an array reports each bad element).
fn value_problems(text: &str, value: &Spanned<DeValue>, kind: &Kind, key: &str) -> Vec<Problem> {
    let span = value.span();
    let found = found(value.get_ref());
    let wrong = || {
        vec![Problem::at(
            text,
            span.clone(),
            key,
            format!("expected {}, found {found}", kind.describe()),
        )
        .labelled(format!("expected {}", kind.describe()))]
    };
    match (kind, value.get_ref()) {
        (Kind::Float, DeValue::Float(_) | DeValue::Integer(_)) => vec![],
        (Kind::Unsigned, DeValue::Integer(i)) if !i.as_str().trim_start().starts_with('-') => {
            vec![]
        }
        (Kind::Bool, DeValue::Boolean(_)) => vec![],
        (Kind::String, DeValue::String(_)) => vec![],
        (Kind::Enum(names), DeValue::String(s)) => {
            let (s, names): (&str, &[&str]) = (s, names);
            if names.contains(&s) {
                return vec![];
            }
            let mut p = Problem::at(
                text,
                span.clone(),
                key,
                format!("unknown value \"{s}\": expected {}", one_of(names)),
            )
            .labelled("unknown value");
            if let Some(near) = did_you_mean(s, names) {
                p = p.help(format!("did you mean \"{near}\"?"));
            }
            vec![p]
        }
        (Kind::Array(inner), DeValue::Array(items)) => items
            .iter()
            .enumerate()
            .flat_map(|(i, e)| value_problems(text, e, inner, &format!("{key}[{i}]")))
            .collect(),
        (Kind::Tuple(n, inner), DeValue::Array(items)) => {
            if items.len() != *n {
                return vec![Problem::at(
                    text,
                    span.clone(),
                    key,
                    format!(
                        "expected {}, found {} element(s)",
                        kind.describe(),
                        items.len()
                    ),
                )
                .labelled(format!("expected {n} elements"))];
            }
            items
                .iter()
                .enumerate()
                .flat_map(|(i, e)| value_problems(text, e, inner, &format!("{key}[{i}]")))
                .collect()
        }
        (Kind::Table, DeValue::Table(_)) => vec![],
        _ => wrong(),
    }
}

/// "a string \"thirty\"", "a negative integer -3", ...
fn found(v: &DeValue) -> String {
    match v {
        DeValue::String(s) => format!("a string \"{s}\""),
        DeValue::Integer(i) if i.as_str().trim_start().starts_with('-') => {
            format!("a negative integer {}", i.as_str())
        }
        DeValue::Integer(i) => format!("an integer {}", i.as_str()),
        DeValue::Float(f) => format!("a number {}", f.as_str()),
        DeValue::Boolean(b) => format!("a boolean {b}"),
        DeValue::Datetime(d) => format!("a date-time {d}"),
        DeValue::Array(_) => "an array".to_string(),
        DeValue::Table(_) => "a table".to_string(),
    }
}

/// The one other table whose key `key` is (exactly), if any.
fn home_of(key: &str, schema: &Schema, here: &str) -> Option<String> {
    let homes: Vec<&String> = schema
        .tables
        .iter()
        .filter(|(path, fields)| {
            path.as_str() != here && !path.is_empty() && fields.iter().any(|f| f.name == key)
        })
        .map(|(path, _)| path)
        .collect();
    match homes.as_slice() {
        [one] => Some((*one).clone()),
        _ => None,
    }
}

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A placeholder value of `kind` (never shown: problems at repaired keys are dropped).
fn placeholder<'a>(kind: &Kind) -> Spanned<DeValue<'a>> {
    let scalar = |text: &'static str| {
        DeValue::parse(text)
            .expect("placeholders are valid TOML")
            .into_inner()
    };
    let value = match kind {
        Kind::Float => scalar("1.0"),
        Kind::Unsigned => scalar("1"),
        Kind::Bool => DeValue::Boolean(false),
        Kind::String => DeValue::String(Cow::Borrowed("x")),
        Kind::Enum(names) => DeValue::String(Cow::Borrowed(names.first().copied().unwrap_or("x"))),
        Kind::Array(_) => DeValue::Array(DeArray::new()),
        Kind::Tuple(n, inner) => {
            let mut a = DeArray::new();
            for _ in 0..*n {
                a.push(placeholder(inner));
            }
            DeValue::Array(a)
        }
        Kind::Table => DeValue::Table(DeTable::new()),
    };
    Spanned::new(0..0, value)
}
