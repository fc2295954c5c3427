//! The case schema as data, read from the serde derives of `schema.rs` themselves.
//!
//! The checker that reports every problem of a file in one pass needs, for each table, its
//! keys, each key's type and whether it is required. Writing that list by hand would be a
//! second copy of `schema.rs` that drifts; instead a probe deserializer asks the derived
//! `Deserialize` impls:
//!
//! - the keys of a table are the `fields` the derive passes to `deserialize_struct`;
//! - the type of a key is the `deserialize_*` method the derive calls for its value
//!   (`deserialize_f64`, `deserialize_u64`, `deserialize_enum` with the variant names, ...),
//!   reached by feeding the struct's visitor a one-entry map whose value is the probe;
//! - a key is required when the derive, given every key found required so far with a
//!   placeholder value, still reports it as the missing field (serde reports missing fields in
//!   declaration order, and `Option` or `#[serde(default)]` keys are never missing).
//!
//! Each question re-runs the derive from the root with a fresh probe (a visitor is used once);
//! the whole schema takes a few hundred such runs on tiny inputs, microseconds in all.

use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, Visitor};
use std::collections::BTreeMap;
use std::fmt;

/// What a key's value must be.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Kind {
    /// A number (TOML float or integer).
    Float,
    /// A non-negative integer.
    Unsigned,
    /// `true` or `false`.
    Bool,
    /// A quoted string.
    String,
    /// A quoted string, one of these names.
    Enum(&'static [&'static str]),
    /// An array of any length.
    Array(Box<Kind>),
    /// An array of exactly this many elements.
    Tuple(usize, Box<Kind>),
    /// A table with these keys (its schema is `Schema::tables[path]`).
    Table,
}

impl Kind {
    /// How a message names the kind: "a number", "an array of numbers", ...
    pub(crate) fn describe(&self) -> String {
        match self {
            Kind::Float => "a number".into(),
            Kind::Unsigned => "a non-negative integer".into(),
            Kind::Bool => "true or false".into(),
            Kind::String => "a quoted string".into(),
            Kind::Enum(names) => one_of(names),
            Kind::Array(inner) => format!("an array of {}", plural(inner)),
            Kind::Tuple(n, inner) => format!("an array of {n} {}", plural(inner)),
            Kind::Table => "a table".into(),
        }
    }
}

/// `"a"`, `"a" or "b"`, `one of "a", "b" or "c"`.
pub(crate) fn one_of(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match quoted.len() {
        0 => "nothing".into(),
        1 => quoted[0].clone(),
        2 => format!("{} or {}", quoted[0], quoted[1]),
        n => format!("one of {} or {}", quoted[..n - 1].join(", "), quoted[n - 1]),
    }
}

fn plural(kind: &Kind) -> String {
    match kind {
        Kind::Float => "numbers".into(),
        Kind::Unsigned => "non-negative integers".into(),
        Kind::Bool => "booleans".into(),
        Kind::String | Kind::Enum(_) => "quoted strings".into(),
        Kind::Array(_) | Kind::Tuple(..) => "arrays".into(),
        Kind::Table => "tables".into(),
    }
}

/// One key of a table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Field {
    /// The key as written in a case file.
    pub name: &'static str,
    /// Its value's kind.
    pub kind: Kind,
    /// No default: the file must give it.
    pub required: bool,
}

/// Every table of a type, by dotted path (`""` for the root).
#[derive(Debug, Clone)]
pub(crate) struct Schema {
    pub tables: BTreeMap<String, Vec<Field>>,
}

impl Schema {
    /// The schema of `T` as its serde derive sees it.
    pub(crate) fn of<T: DeserializeOwned>() -> Schema {
        let mut tables: BTreeMap<String, Vec<Field>> = BTreeMap::new();
        collect::<T>(&mut Vec::new(), &mut tables);
        Schema { tables }
    }

    /// The keys of the table at `path`, if it is one.
    pub(crate) fn table(&self, path: &str) -> Option<&[Field]> {
        self.tables.get(path).map(Vec::as_slice)
    }
}

fn collect<T: DeserializeOwned>(
    path: &mut Vec<&'static str>,
    tables: &mut BTreeMap<String, Vec<Field>>,
) {
    let Some(names) = (match ask::<T>(path, Question::Kind) {
        Answer::Kind(Kind::Table, Some(names)) => Some(names),
        _ => None,
    }) else {
        return;
    };
    let mut fields = Vec::new();
    for &name in names {
        path.push(name);
        let kind = match ask::<T>(path, Question::Kind) {
            Answer::Kind(kind, _) => kind,
            other => panic!("the case schema's key {path:?} answered {other:?} to the probe"),
        };
        if kind == Kind::Table {
            collect::<T>(path, tables);
        }
        path.pop();
        fields.push(Field {
            name,
            kind,
            required: false,
        });
    }
    let key = path.join(".");
    tables.insert(key.clone(), fields);
    // Required keys, in declaration order: the derive names the first one it misses.
    loop {
        let present: Vec<&'static str> = tables[&key]
            .iter()
            .filter(|f| f.required)
            .map(|f| f.name)
            .collect();
        match ask::<T>(path, Question::Missing(&present, tables, &key)) {
            Answer::Missing(name) => {
                let field = tables
                    .get_mut(&key)
                    .and_then(|fs| fs.iter_mut().find(|f| f.name == name))
                    .filter(|f| !f.required)
                    .unwrap_or_else(|| panic!("the case schema misses `{name}` twice"));
                field.required = true;
            }
            Answer::Complete => break,
            other => panic!("the case schema's table {key:?} answered {other:?} to the probe"),
        }
    }
}

#[derive(Clone, Copy)]
enum Question<'q> {
    /// The kind of the value at the path (and, for a table, its keys).
    Kind,
    /// Deserialize the table at the path with these keys (placeholders): which key is missing?
    Missing(
        &'q [&'static str],
        &'q BTreeMap<String, Vec<Field>>,
        &'q str,
    ),
}

/// What the probe learnt; it travels as the deserializer's error.
#[derive(Debug)]
enum Answer {
    Kind(Kind, Option<&'static [&'static str]>),
    Missing(&'static str),
    Complete,
    Other(String),
}

impl fmt::Display for Answer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Answer::Other(message) => write!(f, "{message}"),
            other => write!(f, "{other:?}"),
        }
    }
}

impl std::error::Error for Answer {}

impl de::Error for Answer {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Answer::Other(msg.to_string())
    }

    fn missing_field(field: &'static str) -> Self {
        Answer::Missing(field)
    }
}

fn ask<T: DeserializeOwned>(path: &[&'static str], question: Question<'_>) -> Answer {
    match T::deserialize(Probe { path, question }) {
        Ok(_) => Answer::Complete,
        Err(answer) => answer,
    }
}

/// Walks `path` down the derive, then asks its question of the value there.
struct Probe<'q> {
    path: &'q [&'static str],
    question: Question<'q>,
}

macro_rules! leaf {
    ($($method:ident => $kind:expr),* $(,)?) => {
        $(fn $method<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Answer> {
            Err(Answer::Kind($kind, None))
        })*
    };
}

impl<'de> de::Deserializer<'de> for Probe<'_> {
    type Error = Answer;

    leaf! {
        deserialize_f64 => Kind::Float,
        deserialize_f32 => Kind::Float,
        deserialize_u64 => Kind::Unsigned,
        deserialize_u32 => Kind::Unsigned,
        deserialize_u16 => Kind::Unsigned,
        deserialize_u8 => Kind::Unsigned,
        deserialize_bool => Kind::Bool,
        deserialize_str => Kind::String,
        deserialize_string => Kind::String,
    }

    fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Answer> {
        Err(Answer::Other("a key of an unsupported type".into()))
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Answer> {
        // An optional key is checked as its inner type; "optional" is the derive's business.
        visitor.visit_some(self)
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Answer> {
        match visitor.visit_seq(OneElement(Some(self))) {
            Err(Answer::Kind(inner, _)) => Err(Answer::Kind(Kind::Array(Box::new(inner)), None)),
            other => other,
        }
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, n: usize, visitor: V) -> Result<V::Value, Answer> {
        match visitor.visit_seq(OneElement(Some(self))) {
            Err(Answer::Kind(inner, _)) => Err(Answer::Kind(Kind::Tuple(n, Box::new(inner)), None)),
            other => other,
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        variants: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Answer> {
        Err(Answer::Kind(Kind::Enum(variants), None))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Answer> {
        match (self.path.split_first(), self.question) {
            (None, Question::Kind) => Err(Answer::Kind(Kind::Table, Some(fields))),
            // Complete as soon as this table is: the tables around it, walked through with one
            // key each, would report their own missing keys.
            (None, Question::Missing(present, tables, path)) => visitor
                .visit_map(Placeholders::new(present, tables, path.to_string()))
                .and(Err(Answer::Complete)),
            (Some((first, rest)), question) => visitor.visit_map(OneEntry {
                key: Some(*first),
                value: Some(Probe {
                    path: rest,
                    question,
                }),
            }),
        }
    }

    serde::forward_to_deserialize_any! {
        i8 i16 i32 i64 i128 u128 char bytes byte_buf unit unit_struct newtype_struct
        tuple_struct map identifier ignored_any
    }
}

/// A sequence of one probe element.
struct OneElement<'q>(Option<Probe<'q>>);

impl<'de> de::SeqAccess<'de> for OneElement<'_> {
    type Error = Answer;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Answer> {
        match self.0.take() {
            Some(probe) => seed.deserialize(probe).map(Some),
            None => Ok(None),
        }
    }
}

/// A map of one key whose value is the probe walking on.
struct OneEntry<'q> {
    key: Option<&'static str>,
    value: Option<Probe<'q>>,
}

impl<'de> de::MapAccess<'de> for OneEntry<'_> {
    type Error = Answer;

    fn next_key_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Answer> {
        match self.key.take() {
            Some(k) => seed.deserialize(k.into_deserializer()).map(Some),
            None => Ok(None),
        }
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, Answer> {
        let probe = self
            .value
            .take()
            .expect("serde asks for a value after its key");
        seed.deserialize(probe)
    }
}

/// The keys `present` of the table at `path`, each with a placeholder value.
struct Placeholders<'q> {
    keys: Vec<&'static str>,
    next: usize,
    current: Option<&'static str>,
    tables: &'q BTreeMap<String, Vec<Field>>,
    path: String,
}

impl<'q> Placeholders<'q> {
    fn new(
        present: &[&'static str],
        tables: &'q BTreeMap<String, Vec<Field>>,
        path: String,
    ) -> Self {
        Placeholders {
            keys: present.to_vec(),
            next: 0,
            current: None,
            tables,
            path,
        }
    }

    fn child(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }
}

impl<'de> de::MapAccess<'de> for Placeholders<'_> {
    type Error = Answer;

    fn next_key_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Answer> {
        self.current = self.keys.get(self.next).copied();
        self.next += 1;
        match self.current {
            Some(k) => seed.deserialize(k.into_deserializer()).map(Some),
            None => Ok(None),
        }
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, Answer> {
        let key = self.current.expect("serde asks for a value after its key");
        let path = self.child(key);
        let kind = self
            .tables
            .get(&self.path)
            .and_then(|fs| fs.iter().find(|f| f.name == key).map(|f| f.kind.clone()));
        match kind {
            // A required table: its own required keys, with placeholders.
            Some(Kind::Table) => {
                let present: Vec<&'static str> = self
                    .tables
                    .get(&path)
                    .map(|fs| fs.iter().filter(|f| f.required).map(|f| f.name).collect())
                    .unwrap_or_default();
                seed.deserialize(Table(Placeholders::new(&present, self.tables, path)))
            }
            Some(kind) => placeholder_into(&kind, seed),
            None => Err(Answer::Other(format!("no kind for {path}"))),
        }
    }
}

/// A table of placeholders as a deserializer.
struct Table<'q>(Placeholders<'q>);

impl<'de> de::Deserializer<'de> for Table<'_> {
    type Error = Answer;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Answer> {
        visitor.visit_map(self.0)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        identifier ignored_any
    }
}

/// Deserializes a placeholder of `kind` (serde's own value deserializers).
fn placeholder_into<'de, S: DeserializeSeed<'de>>(
    kind: &Kind,
    seed: S,
) -> Result<S::Value, Answer> {
    match kind {
        Kind::Float => seed.deserialize(1.0f64.into_deserializer()),
        Kind::Unsigned => seed.deserialize(1u64.into_deserializer()),
        Kind::Bool => seed.deserialize(false.into_deserializer()),
        Kind::String => seed.deserialize("x".into_deserializer()),
        Kind::Enum(names) => {
            seed.deserialize(names.first().copied().unwrap_or("x").into_deserializer())
        }
        Kind::Array(_) => seed.deserialize(Vec::<u8>::new().into_deserializer()),
        Kind::Tuple(n, inner) if **inner == Kind::Float => {
            seed.deserialize(vec![1.0f64; *n].into_deserializer())
        }
        Kind::Tuple(n, inner) if **inner == Kind::Unsigned => {
            seed.deserialize(vec![1u64; *n].into_deserializer())
        }
        other => Err(Answer::Other(format!(
            "no placeholder for a required {other:?}"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;

    #[test]
    fn the_schema_is_read_from_the_derives() {
        let s = Schema::of::<Case>();
        let root = s.table("").unwrap();
        let required: Vec<&str> = root.iter().filter(|f| f.required).map(|f| f.name).collect();
        assert_eq!(required, ["case", "nozzle"]);
        let nozzle = s.table("nozzle").unwrap();
        let req: Vec<&str> = nozzle
            .iter()
            .filter(|f| f.required)
            .map(|f| f.name)
            .collect();
        assert_eq!(req, ["length", "diameter"]);
        let case = s.table("case").unwrap();
        let req: Vec<&str> = case.iter().filter(|f| f.required).map(|f| f.name).collect();
        assert_eq!(req, ["name", "model"]);
        let kind = |t: &str, k: &str| {
            s.table(t)
                .unwrap()
                .iter()
                .find(|f| f.name == k)
                .unwrap()
                .kind
                .clone()
        };
        assert_eq!(kind("nozzle", "diameter"), Kind::Float);
        assert_eq!(kind("wall", "elements"), Kind::Unsigned);
        assert_eq!(
            kind("wall", "fairlead"),
            Kind::Tuple(2, Box::new(Kind::Float))
        );
        assert_eq!(
            kind("wall", "attachment_angles_deg"),
            Kind::Array(Box::new(Kind::Float))
        );
        assert_eq!(
            kind("case", "model"),
            Kind::Enum(&["lumped", "ring", "shell"])
        );
        assert_eq!(kind("contact", "enabled"), Kind::Bool);
        assert_eq!(kind("case", "name"), Kind::String);
        // `[static]` is renamed in the derive; the schema has the file's name.
        assert!(s.table("static").is_some());
        assert_eq!(kind("", "static"), Kind::Table);
    }
}
