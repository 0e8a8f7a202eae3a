//! The documentation says what the code does: README's table of metric columns is the one
//! `metrics::markdown_table` writes from `METRIC_COLUMNS` (names, units, meanings, in the
//! writer's order), and docs/SWEEPS.md's table of keys is `syncsweep keys`
//! (`spec::markdown_table`). `SYNCSWEEP_BLESS=1 cargo test --release --test docs` rewrites
//! them after a change there.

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
        "| key | default | accepts | meaning |",
        &syncsweep::sweep::spec::markdown_table(),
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
