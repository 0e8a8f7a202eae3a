//! The documentation says what the code does: README's table of metric columns is the one
//! `metrics::markdown_table` writes from `METRIC_COLUMNS` (names, units, meanings, in the
//! writer's order), and docs/SWEEPS.md's table of keys is `syncsweep keys`
//! (`spec::markdown_table`). `SYNCSWEEP_BLESS=1 cargo test --release --test docs` rewrites
//! them after a change there. Every ```toml block of README.md and docs/ is a sweep file that
//! parses and builds its rows, or a fragment of a file it names on its first line (`# A
//! fragment of sweeps/x.toml`), which does so over that file. The commands of README.md's
//! "What a user does" run, in order, as written, and exit 0.

mod common;

use std::path::Path;
use std::process::Command;
use syncsweep::physics::metrics::markdown_table;

#[test]
fn readme_metric_table_is_the_metric_columns() {
    assert_table_is(
        "README.md",
        "| column | unit | meaning |",
        &markdown_table(),
    );
}

#[test]
fn sweeps_key_table_is_the_catalogue() {
    assert_table_is(
        "docs/SWEEPS.md",
        "| key | default | unit | accepts | meaning |",
        &syncsweep::sweep::spec::markdown_table(),
    );
}

#[test]
fn sweeps_sensitivity_table_is_the_code_s() {
    assert_table_is(
        "docs/SWEEPS.md",
        "| `[sensitivity]` key | default | accepts | meaning |",
        &syncsweep::sweep::sensitivity::markdown_table(),
    );
}

/// The Markdown table of `file` that starts with the line `head` is `want`.
fn assert_table_is(file: &str, head: &str, want: &str) {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect(file);
    let start = text
        .find(head)
        .unwrap_or_else(|| panic!("{file} has the table {head}"));
    let len: usize = text[start..]
        .lines()
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.len() + 1)
        .sum();
    let have = &text[start..start + len];
    if have != want && std::env::var_os("SYNCSWEEP_BLESS").is_some() {
        let mut fixed = text.clone();
        fixed.replace_range(start..start + len, want);
        std::fs::write(&path, fixed).expect(file);
        return;
    }
    assert_eq!(
        have, want,
        "{file}'s table vs the code that writes it (SYNCSWEEP_BLESS=1 rewrites {file}'s)"
    );
}

/// Every ```toml block of `text`: its first line (1-based) and its text.
fn toml_blocks(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut block: Option<(usize, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match (&mut block, line.trim_start()) {
            (None, "```toml") => block = Some((i + 2, String::new())),
            (Some(_), "```") => out.push(block.take().expect("open")),
            (Some((_, b)), l) => {
                b.push_str(l);
                b.push('\n');
            }
            _ => {}
        }
    }
    out
}

/// `block` as a whole sweep file: itself, or the file its first line names with the block's
/// tables over that file's.
fn as_sweep_file(block: &str) -> Result<String, String> {
    let Some(base) = block
        .lines()
        .next()
        .and_then(|l| l.strip_prefix("# A fragment of "))
        .and_then(|l| l.split([':', ' ']).next())
    else {
        return Ok(block.to_string());
    };
    let path = format!("{}/{base}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{base}: {e}"))?;
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| format!("{base}: {e}"))?;
    let over: toml::Table = toml::from_str(block).map_err(|e| e.to_string())?;
    for (section, table) in over {
        match (doc.get_mut(&section), table) {
            (Some(toml::Value::Table(d)), toml::Value::Table(t)) => d.extend(t),
            (_, t) => {
                doc.insert(section, t);
            }
        }
    }
    toml::to_string(&doc).map_err(|e| e.to_string())
}

#[test]
fn every_toml_block_of_the_docs_is_a_sweep_that_builds() {
    let root = env!("CARGO_MANIFEST_DIR");
    let mut files = vec![format!("{root}/README.md")];
    let mut docs: Vec<String> = std::fs::read_dir(format!("{root}/docs"))
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path().display().to_string()))
        .filter(|p| p.ends_with(".md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut checked = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).expect("a doc");
        for (line, block) in toml_blocks(&text) {
            let whole = as_sweep_file(&block).unwrap_or_else(|e| panic!("{f}:{line}: {e}"));
            if let Err(e) = syncsweep::sweep::Sweep::from_toml_str(&whole, &format!("{f}:{line}")) {
                panic!("{e}");
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "{checked} blocks");
}

/// The commands of the ```sh blocks of `text`'s section `heading`, up to the next heading
/// (`##` or `###`): each with its line (1-based). Blank lines and comment lines are left out.
fn section_commands(text: &str, heading: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut inside = false;
    let mut in_block = false;
    for (i, line) in text.lines().enumerate() {
        if !in_block && line.starts_with('#') {
            if inside {
                break;
            }
            inside = line == heading;
            continue;
        }
        if !inside {
            continue;
        }
        match line.trim() {
            "```sh" => in_block = true,
            "```" => in_block = false,
            l if in_block && !l.is_empty() && !l.starts_with('#') => {
                out.push((i + 1, l.to_string()))
            }
            _ => {}
        }
    }
    out
}

/// Marks a README command the walk-through test leaves out (in its trailing comment).
const NOT_RUN: &str = "(not run by the tests";

#[test]
fn readme_what_a_user_does_runs_as_written() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("README.md")).expect("README.md");
    let commands = section_commands(&text, "## What a user does");
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path();
    // The user's checkout: the example sweeps, and `syncsweep` on the PATH.
    std::fs::create_dir(work.join("sweeps")).unwrap();
    for e in std::fs::read_dir(root.join("sweeps")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            std::fs::copy(&p, work.join("sweeps").join(p.file_name().unwrap())).unwrap();
        }
    }
    let bin_dir = work.join("bin");
    std::fs::create_dir(&bin_dir).unwrap();
    std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_syncsweep"), bin_dir.join("syncsweep")).unwrap();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let (mut ran, mut left_out) = (Vec::new(), 0);
    for (line, cmd) in &commands {
        if cmd.contains(NOT_RUN) {
            left_out += 1;
            continue;
        }
        let t = std::time::Instant::now();
        let o = Command::new("bash")
            .args(["-c", cmd])
            .current_dir(work)
            .env("PATH", &path)
            .env("XDG_RUNTIME_DIR", common::cli::runtime_dir())
            .output()
            .expect("bash");
        assert!(
            o.status.success(),
            "README.md:{line}: `{cmd}` exited {:?}:\n{}{}",
            o.status.code(),
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        ran.push(format!("{line}: {:.2} s", t.elapsed().as_secs_f64()));
    }
    assert!(ran.len() >= 12, "ran {ran:?}, left out {left_out}");
    // What the walk-through says of the shards: merged, they are the unsharded run's rows.
    assert_eq!(
        common::cli::results(&work.join("merged.csv")),
        common::cli::results(&work.join("topology.csv")),
        "merged.csv holds the rows of topology.csv byte for byte"
    );
    eprintln!("README commands run (line: time): {ran:?}; {left_out} left out");
}
