//! The documentation says what the code does: README's table of metric columns is the one
//! `metrics::markdown_table` writes from `METRIC_COLUMNS` (names, units, meanings, in the
//! writer's order). `SYNCSWEEP_BLESS=1 cargo test --release --test docs` rewrites it after a change there.

use syncsweep::physics::metrics::markdown_table;

#[test]
fn readme_metric_table_is_the_metric_columns() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/README.md");
    let readme = std::fs::read_to_string(path).expect("README.md");
    let head = "| column | unit | meaning |";
    let start = readme.find(head).expect("README has the metric table");
    let len: usize = readme[start..]
        .lines()
        .take_while(|l| l.starts_with('|'))
        .map(|l| l.len() + 1)
        .sum();
    let (have, want) = (&readme[start..start + len], markdown_table());
    if have != want && std::env::var_os("SYNCSWEEP_BLESS").is_some() {
        let mut fixed = readme.clone();
        fixed.replace_range(start..start + len, &want);
        std::fs::write(path, fixed).expect("README.md written");
        return;
    }
    assert_eq!(
        have, want,
        "README's metric table vs metrics::METRIC_COLUMNS (SYNCSWEEP_BLESS=1 rewrites README's)"
    );
}
