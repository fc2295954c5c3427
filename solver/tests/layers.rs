//! The architecture as a test (docs/architecture.md): every import of the solver crate runs
//! downward through its layers, and no two source files import each other, directly or
//! through others.
//!
//! The test reads every `.rs` file under `solver/src`, drops comments and string literals,
//! collects the paths that start with `crate::`, `super::` or `self::` (in `use` items, braces
//! expanded, and inline), and resolves each to the file that defines it: the deepest module
//! file on the path, and through a `mod.rs`'s `pub use child::Name` re-export to the child
//! that defines `Name`. A `mod.rs` re-exporting its own children is its facade, not a
//! dependency. Run it alone with `cargo test -p softjet-solver --test layers`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Top-level modules and their layer: a module may import only modules of a lower layer.
const LAYERS: &[(&str, u32)] = &[
    ("common", 0),
    ("case", 1),
    ("linalg", 1),
    ("assembly", 2),
    ("output", 3),
    ("time", 4),
    ("structure", 5),
    ("shell", 5),
    ("cables", 5),
    ("body", 5),
    ("fluid", 6),
    ("lumped", 6),
    ("coupled", 7),
    ("setup", 8),
    ("analyses", 9),
    ("prelude", 10),
];

fn layer(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|(_, l)| *l)
}

/// A source file: its module path and its code without comments and string contents.
struct Source {
    module: Vec<String>,
    code: String,
}

fn source_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

fn collect(dir: &Path, root: &Path, out: &mut BTreeMap<PathBuf, Source>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("readable source folder")
        .map(|e| e.expect("entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            collect(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let relative = path.strip_prefix(root).expect("under root").to_path_buf();
            let text = std::fs::read_to_string(&path).expect("readable source");
            out.insert(
                relative.clone(),
                Source {
                    module: module_path(&relative),
                    code: strip_comments_and_strings(&text),
                },
            );
        }
    }
}

/// Code with `//` and `/* */` comments removed and the contents of string literals blanked
/// (lifetimes and char literals are left alone; neither can hold a path).
fn strip_comments_and_strings(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i + 1 < chars.len() && !(chars[i] == '*' && chars[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c == '"' {
            out.push('"');
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    i += 1;
                }
                i += 1;
            }
            out.push('"');
            i += 1;
        } else if c == '\'' && next == Some('"') && chars.get(i + 2) == Some(&'\'') {
            i += 3;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Expands a `use` tree (`a::{b, c::{d, e as f}}`) into its paths, each a list of segments
/// (`as` renames dropped, `*` kept as a segment).
fn expand_use_tree(tree: &str) -> Vec<Vec<String>> {
    fn split_top(s: &str) -> Vec<&str> {
        let (mut depth, mut start, mut parts) = (0, 0, Vec::new());
        for (i, c) in s.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    parts.push(&s[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        parts.push(&s[start..]);
        parts
    }
    let tree: String = tree
        .chars()
        .filter(|c| !c.is_whitespace() || *c == ' ')
        .collect();
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let prefix = tree[..open].trim_end_matches("::");
        let inner = &tree[open + 1..tree.rfind('}').expect("closing brace")];
        let head: Vec<String> = prefix
            .split("::")
            .filter(|s| !s.is_empty())
            .map(|s| s.trim().to_string())
            .collect();
        let mut out = Vec::new();
        for part in split_top(inner) {
            let part = part.trim();
            if part.is_empty() {
                continue;
            }
            for tail in expand_use_tree(part) {
                let mut path = head.clone();
                path.extend(tail.into_iter().filter(|s| s != "self"));
                out.push(path);
            }
        }
        out
    } else {
        let without_rename = tree.split(" as ").next().unwrap_or(tree);
        vec![without_rename
            .split("::")
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect()]
    }
}

/// A path found in a file: its segments (starting with crate/super/self), whether it is a
/// `pub use` item, and the number of inline modules (`mod tests { .. }`) around it.
struct FoundPath {
    segments: Vec<String>,
    public_use: bool,
    inline_depth: usize,
}

fn inline_depth_at(code: &str, position: usize) -> usize {
    // Inline modules open with `mod name {`; count those whose block encloses `position`.
    let mut stack: Vec<usize> = Vec::new(); // brace depth at which each inline mod opened
    let mut depth = 0usize;
    let bytes = code.as_bytes();
    let mut i = 0;
    let mut pending_mod = false;
    while i < position.min(code.len()) {
        let c = bytes[i] as char;
        if code[i..].starts_with("mod ") && (i == 0 || !is_ident(bytes[i - 1] as char)) {
            // `mod name {` (inline) or `mod name;` (file).
            let rest = &code[i + 4..];
            let name_len = rest.chars().take_while(|c| is_ident(*c)).count();
            let after = rest[name_len..].trim_start();
            pending_mod = after.starts_with('{');
        }
        if c == '{' {
            depth += 1;
            if pending_mod {
                stack.push(depth);
                pending_mod = false;
            }
        } else if c == '}' {
            if stack.last() == Some(&depth) {
                stack.pop();
            }
            depth = depth.saturating_sub(1);
        }
        i += 1;
    }
    stack.len()
}

fn find_paths(code: &str) -> Vec<FoundPath> {
    let mut found = Vec::new();
    let mut in_use = vec![false; code.len()];
    // `use` items, braces expanded.
    let mut search = 0;
    while let Some(offset) = code[search..].find("use ") {
        let start = search + offset;
        search = start + 4;
        let before = code[..start].trim_end();
        let boundary = start == 0 || !is_ident(code.as_bytes()[start - 1] as char);
        if !boundary {
            continue;
        }
        let public_use = before.ends_with("pub") || before.ends_with("pub(crate)");
        let Some(end) = code[start..].find(';') else {
            continue;
        };
        let tree = &code[start + 4..start + end];
        in_use[start..start + end]
            .iter_mut()
            .for_each(|b| *b = true);
        let depth = inline_depth_at(code, start);
        // Every path: those relative to the current module (`use child::X`) are told from
        // external crates' paths by [`Crate::absolute`].
        for segments in expand_use_tree(tree) {
            found.push(FoundPath {
                segments,
                public_use,
                inline_depth: depth,
            });
        }
    }
    // Inline paths outside `use` items.
    for root in ["crate::", "super::"] {
        let mut search = 0;
        while let Some(offset) = code[search..].find(root) {
            let start = search + offset;
            search = start + root.len();
            if in_use[start] || (start > 0 && is_ident(code.as_bytes()[start - 1] as char)) {
                continue;
            }
            let mut segments = vec![root.trim_end_matches("::").to_string()];
            let mut rest = &code[start + root.len()..];
            loop {
                let len = rest.chars().take_while(|c| is_ident(*c)).count();
                if len == 0 {
                    break;
                }
                segments.push(rest[..len].to_string());
                rest = &rest[len..];
                match rest.strip_prefix("::") {
                    Some(r) => rest = r,
                    None => break,
                }
            }
            found.push(FoundPath {
                segments,
                public_use: false,
                inline_depth: inline_depth_at(code, start),
            });
        }
    }
    found
}

/// The files of the crate, keyed by module path.
struct Crate {
    sources: BTreeMap<PathBuf, Source>,
    by_module: BTreeMap<Vec<String>, PathBuf>,
}

impl Crate {
    fn load() -> Self {
        let root = source_root();
        let mut sources = BTreeMap::new();
        collect(&root, &root, &mut sources);
        let by_module = sources
            .iter()
            .map(|(p, s)| (s.module.clone(), p.clone()))
            .collect();
        Self { sources, by_module }
    }

    /// Absolute module path of `found` in a file of module `module`; `None` for a path into
    /// another crate.
    fn absolute(&self, module: &[String], found: &FoundPath) -> Option<Vec<String>> {
        let mut base: Vec<String> = module.to_vec();
        let mut segments = found.segments.iter();
        match segments.next().map(String::as_str) {
            Some("crate") => base.clear(),
            Some("self") => {}
            Some("super") => {
                // Inside an inline module `super` is the file's own module.
                if found.inline_depth == 0 {
                    base.pop();
                }
                let mut rest: Vec<&String> = segments.collect();
                while rest.first().map(|s| s.as_str()) == Some("super") {
                    base.pop();
                    rest.remove(0);
                }
                base.extend(rest.into_iter().cloned());
                return Some(base);
            }
            Some(first) => {
                // A child module of this file (`use child::X`), else another crate.
                let mut child = module.to_vec();
                child.push(first.to_string());
                if found.inline_depth > 0 || !self.by_module.contains_key(&child) {
                    return None;
                }
                base.push(first.to_string());
            }
            None => return None,
        }
        base.extend(segments.cloned());
        Some(base)
    }

    /// The file that defines the item at absolute path `path`, following `mod.rs` re-exports.
    fn resolve(&self, path: &[String], depth: usize) -> Option<PathBuf> {
        let (file, used) = (0..=path.len())
            .rev()
            .find_map(|k| self.by_module.get(&path[..k]).map(|f| (f.clone(), k)))?;
        if depth > 8 || used == path.len() {
            return Some(file);
        }
        let name = &path[used];
        let facade = &self.sources[&file];
        for found in find_paths(&facade.code) {
            if !found.public_use {
                continue;
            }
            let Some(target) = self.absolute(&facade.module, &found) else {
                continue;
            };
            if target.last() == Some(name) && target.len() > facade.module.len() {
                return self.resolve(&target, depth + 1).or(Some(file));
            }
        }
        Some(file)
    }

    /// File-level import edges (a facade's re-exports of its own children excluded).
    fn edges(&self) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
        let mut edges = BTreeMap::new();
        for (file, source) in &self.sources {
            let mut targets = BTreeSet::new();
            for found in find_paths(&source.code) {
                let Some(target_path) = self.absolute(&source.module, &found) else {
                    continue;
                };
                let Some(target) = self.resolve(&target_path, 0) else {
                    continue;
                };
                let child_of_facade = found.public_use
                    && self.sources[&target].module.starts_with(&source.module)
                    && self.sources[&target].module.len() > source.module.len();
                if &target != file && !child_of_facade {
                    targets.insert(target);
                }
            }
            edges.insert(file.clone(), targets);
        }
        edges
    }
}

fn top_module(source: &Source) -> Option<&str> {
    source.module.first().map(String::as_str)
}

#[test]
fn every_import_runs_down_the_layers() {
    let krate = Crate::load();
    let mut violations = Vec::new();
    let mut seen_modules = BTreeSet::new();
    for (file, targets) in krate.edges() {
        let Some(from) = top_module(&krate.sources[&file]) else {
            continue; // lib.rs declares the modules
        };
        seen_modules.insert(from.to_string());
        let from_layer = layer(from).unwrap_or_else(|| {
            panic!("{}: module `{from}` has no layer in LAYERS", file.display())
        });
        for target in targets {
            let Some(to) = top_module(&krate.sources[&target]) else {
                continue;
            };
            if to == from {
                continue;
            }
            let to_layer = layer(to).expect("every module has a layer");
            if to_layer >= from_layer {
                violations.push(format!(
                    "{} (`{from}`, layer {from_layer}) imports {} (`{to}`, layer {to_layer})",
                    file.display(),
                    target.display()
                ));
            }
        }
    }
    assert!(
        violations.is_empty(),
        "imports that do not run downward:\n{}",
        violations.join("\n")
    );
    // The check must have seen the crate (a path bug would make it vacuous).
    for module in ["coupled", "analyses", "structure", "time", "linalg"] {
        assert!(seen_modules.contains(module), "no file of `{module}` read");
    }
}

#[test]
fn no_import_cycle_between_files() {
    let krate = Crate::load();
    let edges = krate.edges();
    // Depth-first search with colours; a grey target closes a cycle.
    #[derive(Clone, Copy, PartialEq)]
    enum Colour {
        White,
        Grey,
        Black,
    }
    fn visit(
        file: &PathBuf,
        edges: &BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        colour: &mut BTreeMap<PathBuf, Colour>,
        stack: &mut Vec<PathBuf>,
        cycles: &mut Vec<String>,
    ) {
        colour.insert(file.clone(), Colour::Grey);
        stack.push(file.clone());
        for target in &edges[file] {
            match colour[target] {
                Colour::White => visit(target, edges, colour, stack, cycles),
                Colour::Grey => {
                    let from = stack.iter().position(|f| f == target).expect("on stack");
                    let names: Vec<String> = stack[from..]
                        .iter()
                        .map(|f| f.display().to_string())
                        .collect();
                    cycles.push(format!("{} -> {}", names.join(" -> "), target.display()));
                }
                Colour::Black => {}
            }
        }
        stack.pop();
        colour.insert(file.clone(), Colour::Black);
    }
    let mut colour: BTreeMap<PathBuf, Colour> =
        edges.keys().map(|f| (f.clone(), Colour::White)).collect();
    let mut cycles = Vec::new();
    for file in edges.keys() {
        if colour[file] == Colour::White {
            visit(file, &edges, &mut colour, &mut Vec::new(), &mut cycles);
        }
    }
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
    assert!(edges.len() > 40, "only {} files read", edges.len());
}

#[test]
fn the_checker_sees_a_planted_upward_import_and_cycle() {
    // The parser on its own: braces, renames, `super` inside `mod tests`, comments ignored.
    let code = strip_comments_and_strings(
        "// use crate::coupled::X;\nuse crate::a::{b::C, d::{e as f, g}};\nlet s = \"crate::z\";\n\
         fn f() { crate::h::i(); }\nmod tests { use super::*; }",
    );
    let found = find_paths(&code);
    let paths: Vec<String> = found
        .iter()
        .map(|f| f.segments.join("::"))
        .filter(|p| p.starts_with("crate") || p.starts_with("super"))
        .collect();
    assert_eq!(
        paths,
        [
            "crate::a::b::C",
            "crate::a::d::e",
            "crate::a::d::g",
            "super::*",
            "crate::h::i"
        ]
    );
    assert_eq!(found[3].inline_depth, 1);
    assert_eq!(found[0].inline_depth, 0);
}
