//! The library's folders are its layers, and imports go one way: a module may name only the
//! layers below its own (`LAYERS`, bottom first, as in `src/lib.rs` and CONTRIBUTING.md), and
//! no two modules import each other. This reads every `crate::` and `super::` path in the code
//! of `core/src/` (the syncsweep-core crate: real, model, physics, cpu) and `src/` (which
//! re-exports the first three at the same paths), comments aside, and fails on a path against
//! that order.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Bottom first. A module of layer `k` may import from layers `0..k` only.
const LAYERS: [&str; 13] = [
    "real",
    "model",
    "physics",
    "cpu", // the syncsweep-core crate
    "interrupt",
    "engine",
    "check",
    "sweep",
    "output",
    "error",
    "runner",
    "optimize",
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

/// The crate paths that `text` (the file at module path `module`) names in code: `crate::a::b` as `[a, b]`, `super::x` resolved against `module`.
fn paths_named(module: &[String], text: &str) -> Vec<(usize, Vec<String>)> {
    let mut out = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let code = code.split(" //").next().unwrap_or(code);
        let bytes = code.as_bytes();
        let mut i = 0;
        while i < code.len() {
            let rest = &code[i..];
            let word_start =
                i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
            let (base, mut tail) = if word_start && rest.starts_with("crate::") {
                (Vec::new(), &rest["crate::".len()..])
            } else if word_start && rest.starts_with("super::") {
                // `super` of a file `a/b.rs` (module a::b) is `a`; of `a/b/mod.rs` (a::b) too.
                let mut up = 1;
                let mut t = &rest["super::".len()..];
                while let Some(s) = t.strip_prefix("super::") {
                    up += 1;
                    t = s;
                }
                let keep = module.len().saturating_sub(up);
                (module[..keep].to_vec(), t)
            } else {
                i += rest.chars().next().map_or(1, char::len_utf8);
                continue;
            };
            let mut path = base;
            loop {
                let n = tail
                    .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .unwrap_or(tail.len());
                if n == 0 || !tail[..n].starts_with(|c: char| c.is_ascii_lowercase()) {
                    break;
                }
                path.push(tail[..n].to_string());
                match tail[n..].strip_prefix("::") {
                    Some(t) => tail = t,
                    None => break,
                }
            }
            if !path.is_empty() {
                out.push((ln + 1, path));
            }
            i += "crate::".len();
        }
    }
    out
}

/// Every import against the layer order, and every pair of modules (two levels deep:
/// `engine::cpu`, `model::robot`, or a top-level file) that import each other; a module naming
/// its own children (declaring and re-exporting them) does not count.
fn violations(files: &[(String, String)]) -> Vec<String> {
    let rank = |m: &str| LAYERS.iter().position(|l| *l == m);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|(p, _)| module_of(p)).collect();
    // The two-level node of a path: `engine::cpu` where that is a module, else its layer.
    let node = |p: &[String]| -> String {
        if p.len() >= 2 && modules.iter().any(|m| m.len() >= 2 && m[..2] == p[..2]) {
            format!("{}::{}", p[0], p[1])
        } else {
            p[0].clone()
        }
    };
    let mut found = Vec::new();
    let mut edges: BTreeMap<(String, String), String> = BTreeMap::new();
    for (rel, text) in files {
        let module = module_of(rel);
        let Some(own) = rank(&module[0]) else {
            continue;
        };
        for (ln, path) in paths_named(&module, text) {
            let Some(target) = rank(&path[0]) else {
                continue;
            };
            if path[0] != module[0] && target >= own {
                found.push(format!(
                    "{rel}:{ln}: {} (layer {}) imports {} (layer {}): only layers below may be imported",
                    module.join("::"),
                    module[0],
                    path.join("::"),
                    path[0]
                ));
            }
            let (a, b) = (node(&module), node(&path));
            if a != b && !b.starts_with(&format!("{a}::")) {
                edges.entry((a, b)).or_insert_with(|| format!("{rel}:{ln}"));
            }
        }
    }
    for ((a, b), at) in &edges {
        if a < b {
            if let Some(back) = edges.get(&(b.clone(), a.clone())) {
                found.push(format!("{a} and {b} import each other ({at}, {back})"));
            }
        }
    }
    found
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
fn imports_follow_the_layer_order() {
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
fn an_upward_import_and_a_cycle_are_caught() {
    let f = |p: &str, t: &str| (p.to_string(), t.to_string());
    let files = vec![
        f("model/robot/params.rs", "use crate::output::csv::write;\n"),
        f(
            "model/mod.rs",
            "pub mod robot;\npub use robot::RobotParams; // children are fine\n",
        ),
        f("model/robot/mod.rs", "use super::Network;\n"),
        f(
            "physics/control.rs",
            "use crate::physics::metrics::Status;\n",
        ),
        f(
            "physics/metrics.rs",
            "fn f() { crate::physics::control::g(); }\n",
        ),
        f(
            "physics/trace.rs",
            "// crate::runner::nothing, in a comment\nuse super::metrics;\n",
        ),
        f("output/csv.rs", "use crate::model::robot::RobotParams;\n"),
    ];
    let found = violations(&files);
    assert_eq!(found.len(), 3, "{found:#?}");
    assert!(found[0].contains("model::robot::params (layer model) imports output::csv::write"));
    assert!(found[1].contains("model::robot and output::csv import each other"));
    assert!(found[2].contains("physics::control and physics::metrics import each other"));
}

#[test]
fn paths_resolve_super_and_skip_comments() {
    let m = |s: &str| s.split("::").map(String::from).collect::<Vec<_>>();
    let p = paths_named(
        &m("engine::cpu::fixed"),
        "use super::data::{x, y};\n// crate::output\nlet a = crate::model::Pack::new(); // crate::runner\n",
    );
    assert_eq!(
        p,
        vec![(1, m("engine::cpu::data")), (3, m("model"))],
        "`Pack` is a type, not a module"
    );
}
