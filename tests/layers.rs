//! The library's folders are its layers, and imports go one way: a module may name only the
//! layers below its own (`LAYERS`, bottom first, as in `src/lib.rs` and CONTRIBUTING.md), and
//! no file imports, through any chain of files, a file that imports it back. This reads every
//! `crate::` and `super::` path in the code of `core/src/` (the syncsweep-core crate: real,
//! model, physics, cpu) and `src/` (which re-exports the first three at the same paths),
//! grouped imports (`use crate::{a::x, b::{y, z}}`) included and comments and strings left
//! out, builds the graph of files, and fails on a path against the order or on a circle of
//! files of any length.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Bottom first. A module of layer `k` may import from layers `0..k` only.
const LAYERS: [&str; 15] = [
    "real",
    "model",
    "physics",
    "cpu", // the syncsweep-core crate
    "interrupt",
    "engine",
    "check",
    "stats",
    "sweep",
    "output",
    "error",
    "runner",
    "optimize",
    "sensitivity",
    "bench",
];

/// The module path of a file under its crate's `src/` (`model/robot/params.rs` -> model, robot,
/// params).
fn module_of(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// `text` with its comments and the insides of its string literals blanked (line breaks
/// kept, so that lines still count), so that a path in a comment or a message is not an
/// import.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i < b.len() && !b[i..].starts_with(b"*/") {
                if b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if b.get(i) == Some(&b'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else {
            let c = text[i..].chars().next().expect("in bounds");
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// Reads the path that starts at `s` (after `crate::` or `super::`): segments joined by `::`,
/// a `{...}` group branching into several; returns every full path (`prefix` and the
/// segments) and where the path ends.
fn read_paths(s: &[u8], mut i: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
    let mut path = prefix;
    loop {
        while i < s.len() && s[i].is_ascii_whitespace() {
            i += 1;
        }
        if i < s.len() && s[i] == b'{' {
            // A group: each item continues the path.
            i += 1;
            loop {
                i = read_paths(s, i, path.clone(), out);
                while i < s.len() && s[i].is_ascii_whitespace() {
                    i += 1;
                }
                match s.get(i) {
                    Some(b',') => i += 1,
                    Some(b'}') => return i + 1,
                    _ => return i,
                }
                while i < s.len() && s[i].is_ascii_whitespace() {
                    i += 1;
                }
                if s.get(i) == Some(&b'}') {
                    return i + 1;
                }
            }
        }
        let start = i;
        while i < s.len() && (s[i].is_ascii_alphanumeric() || s[i] == b'_') {
            i += 1;
        }
        let word = std::str::from_utf8(&s[start..i]).expect("ascii");
        if word == "self" {
            // `a::{self, b}`: the prefix itself.
        } else if word.starts_with(|c: char| c.is_ascii_lowercase()) {
            path.push(word.to_string());
        }
        // Past `as name`, a type, a function: the path names no deeper module.
        if word.is_empty() || !word.starts_with(|c: char| c.is_ascii_lowercase() || c == '_') {
            out.push(path);
            return i;
        }
        if s[i..].starts_with(b"::") {
            i += 2;
        } else {
            out.push(path);
            return i;
        }
    }
}

/// The crate paths the code of the file at module path `module` names: `crate::a::b` as
/// `[a, b]`, `super::x` resolved against `module`, groups expanded; each with its line.
fn paths_named(module: &[String], text: &str) -> Vec<(usize, Vec<String>)> {
    let code = code_only(text);
    let s = code.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = 1;
    while i < s.len() {
        if s[i] == b'\n' {
            line += 1;
        }
        let word_start = i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_');
        let base = if !word_start {
            None
        } else if s[i..].starts_with(b"crate::") {
            Some((Vec::new(), i + "crate::".len()))
        } else if s[i..].starts_with(b"super::") {
            // `super` of a file `a/b.rs` (module a::b) is `a`; of `a/b/mod.rs` (a::b) too.
            let mut up = 1;
            let mut j = i + "super::".len();
            while s[j..].starts_with(b"super::") {
                up += 1;
                j += "super::".len();
            }
            let keep = module.len().saturating_sub(up);
            Some((module[..keep].to_vec(), j))
        } else {
            None
        };
        match base {
            Some((prefix, at)) => {
                let mut paths = Vec::new();
                let end = read_paths(s, at, prefix, &mut paths);
                out.extend(
                    paths
                        .into_iter()
                        .filter(|p| !p.is_empty())
                        .map(|p| (line, p)),
                );
                line += s[i..end].iter().filter(|&&c| c == b'\n').count();
                i = end;
            }
            None => i += 1,
        }
    }
    out
}

/// Every import against the layer order, and every circle of files: a file that imports,
/// through a chain of one or more files, a file that imports it back. A path names the file
/// of its deepest module; a module naming its own descendants (declaring and re-exporting
/// them) is not an import of them.
fn violations(files: &[(String, String)]) -> Vec<String> {
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(p, _)| module_of(p)).collect();
    let file_of = |p: &[String]| -> Option<Vec<String>> {
        (1..=p.len())
            .rev()
            .map(|n| p[..n].to_vec())
            .find(|m| modules.contains(m))
    };
    let mut found = Vec::new();
    // Edges between files, with where each was first seen.
    let mut edges: BTreeMap<Vec<String>, BTreeMap<Vec<String>, String>> = BTreeMap::new();
    for (rel, text) in files {
        let module = module_of(rel);
        let own = rank(&module[0]);
        for (ln, path) in paths_named(&module, text) {
            if let (Some(own), Some(target)) = (own, rank(&path[0])) {
                if path[0] != module[0] && target >= own {
                    found.push(format!(
                        "{rel}:{ln}: {} (layer {}) imports {} (layer {}): only layers below may be imported",
                        module.join("::"),
                        module[0],
                        path.join("::"),
                        path[0]
                    ));
                }
            }
            let Some(to) = file_of(&path) else {
                continue;
            };
            if to != module && !to.starts_with(&module) {
                edges
                    .entry(module.clone())
                    .or_default()
                    .entry(to)
                    .or_insert_with(|| format!("{rel}:{ln}"));
            }
        }
    }
    for circle in circles(&edges) {
        let names: Vec<String> = circle.iter().map(|m| m.join("::")).collect();
        let at: Vec<&str> = circle
            .iter()
            .zip(circle.iter().cycle().skip(1))
            .map(|(a, b)| edges[a][b].as_str())
            .collect();
        found.push(format!(
            "a circle of files: {} -> {} ({})",
            names.join(" -> "),
            names[0],
            at.join(", ")
        ));
    }
    found
}

/// The circles of the graph `edges`: for each group of files that reach each other
/// (Tarjan's strongly connected components of more than one file), one circle through it.
fn circles(edges: &BTreeMap<Vec<String>, BTreeMap<Vec<String>, String>>) -> Vec<Vec<Vec<String>>> {
    type Node = Vec<String>;
    struct Tarjan<'a> {
        edges: &'a BTreeMap<Node, BTreeMap<Node, String>>,
        index: BTreeMap<Node, usize>,
        low: BTreeMap<Node, usize>,
        stack: Vec<Node>,
        on_stack: BTreeSet<Node>,
        groups: Vec<Vec<Node>>,
    }
    impl Tarjan<'_> {
        fn visit(&mut self, v: &Node) {
            let n = self.index.len();
            self.index.insert(v.clone(), n);
            self.low.insert(v.clone(), n);
            self.stack.push(v.clone());
            self.on_stack.insert(v.clone());
            let next: Vec<Node> = self
                .edges
                .get(v)
                .map(|m| m.keys().cloned().collect())
                .unwrap_or_default();
            for w in &next {
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let l = self.low[v].min(self.low[w]);
                    self.low.insert(v.clone(), l);
                } else if self.on_stack.contains(w) {
                    let l = self.low[v].min(self.index[w]);
                    self.low.insert(v.clone(), l);
                }
            }
            if self.low[v] == self.index[v] {
                let mut group = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(&w);
                    let done = &w == v;
                    group.push(w);
                    if done {
                        break;
                    }
                }
                if group.len() > 1 {
                    self.groups.push(group);
                }
            }
        }
    }
    let mut t = Tarjan {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        groups: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v) {
            t.visit(v);
        }
    }
    // One circle through each group: a breadth-first path back to its first file.
    t.groups
        .iter()
        .map(|group| {
            let inside: BTreeSet<&Node> = group.iter().collect();
            let start = group.iter().min().expect("not empty").clone();
            let mut came: BTreeMap<Node, Node> = BTreeMap::new();
            let mut queue = std::collections::VecDeque::from([start.clone()]);
            let mut last = None;
            while let Some(v) = queue.pop_front() {
                for w in edges[&v].keys().filter(|w| inside.contains(w)) {
                    if *w == start {
                        last = Some(v.clone());
                        queue.clear();
                        break;
                    }
                    if !came.contains_key(w) {
                        came.insert(w.clone(), v.clone());
                        queue.push_back(w.clone());
                    }
                }
            }
            let mut path = vec![last.expect("a group holds a circle")];
            while path.last() != Some(&start) {
                let prev = came[path.last().expect("not empty")].clone();
                path.push(prev);
            }
            path.reverse();
            path
        })
        .collect()
}

fn sources(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, root, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let rel = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            // The crate root declares the layers; the binary (src/cli) reaches the library
            // through `syncsweep::`, its public API.
            if rel != "lib.rs" && !rel.starts_with("cli/") {
                out.push((rel, std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
}

#[test]
fn imports_follow_the_layer_order_and_no_files_import_each_other() {
    let mut files = Vec::new();
    for crate_src in ["core/src", "src"] {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(crate_src);
        sources(&root, &root, &mut files);
    }
    assert!(
        files.len() > 50,
        "read {} files of core/src/ and src/",
        files.len()
    );
    // Every folder or file at the top of src/ is a layer (a new one must be placed).
    for (rel, _) in &files {
        let top = module_of(rel)[0].clone();
        assert!(
            LAYERS.contains(&top.as_str()),
            "{rel}: `{top}` is not in tests/layers.rs LAYERS; place it in the order"
        );
    }
    let found = violations(&files);
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn an_upward_import_and_circles_of_any_length_are_caught() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = vec![
        f("model/robot/params.rs", "use crate::output::csv::write;\n"),
        f(
            "model/mod.rs",
            "pub mod robot;\npub use robot::RobotParams; // children are fine\n",
        ),
        f("model/robot/mod.rs", "use super::Network;\n"),
        // Three files in a circle, through a grouped import over two lines and a nested group.
        f(
            "output/plots/a.rs",
            "use super::{\n    b::draw,\n    legend::{self, Entry},\n};\n",
        ),
        f("output/plots/b.rs", "fn f() { crate::output::plots::c::g(); }\n"),
        f(
            "output/plots/c.rs",
            "// crate::runner::nothing, in a comment\nconst S: &str = \"crate::runner\";\nuse super::a::Fig;\n",
        ),
        f("output/plots/legend.rs", "use crate::output::plots::Area;\n"),
        f("output/plots.rs", "mod a;\nmod b;\npub use a::Fig;\n"),
        f("output/csv.rs", "use crate::model::robot::RobotParams;\n"),
    ];
    let found = violations(&files);
    assert_eq!(found.len(), 2, "{found:#?}");
    assert!(found[0].contains("model::robot::params (layer model) imports output::csv::write"));
    assert_eq!(
        found[1],
        "a circle of files: output::plots::a -> output::plots::b -> output::plots::c -> \
         output::plots::a (output/plots/a.rs:1, output/plots/b.rs:1, output/plots/c.rs:3)"
    );
    // Two files are a circle too.
    let two = vec![
        f(
            "physics/control.rs",
            "use crate::physics::metrics::Status;\n",
        ),
        f(
            "physics/metrics.rs",
            "fn f() { crate::physics::control::g(); }\n",
        ),
    ];
    let found = violations(&two);
    assert_eq!(
        found,
        vec![
            "a circle of files: physics::control -> physics::metrics -> physics::control \
              (physics/control.rs:1, physics/metrics.rs:1)"
        ]
    );
}

#[test]
fn paths_resolve_super_read_groups_and_skip_comments() {
    let m = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    let p = paths_named(
        &m("engine::cpu::fixed"),
        "use super::data::{x, y};\n// crate::output\nlet a = crate::model::Pack::new(); // crate::runner\nuse crate::{sweep::Key, output::{csv, sink::Sink as S}};\n",
    );
    assert_eq!(
        p,
        vec![
            (1, m("engine::cpu::data::x")),
            (1, m("engine::cpu::data::y")),
            (3, m("model")),
            (4, m("sweep")),
            (4, m("output::csv")),
            (4, m("output::sink")),
        ],
        "`Pack` is a type; a lowercase item (a function) stays, and the graph takes the \
         deepest module file of each path"
    );
}
