//! The documentation says what the code does: README's table of metric columns lists the
//! columns the writer writes, in order, with their units.

use syncsweep::metrics::METRIC_COLUMNS;

#[test]
fn readme_metric_table_is_the_metric_columns() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let head = "| column | unit | meaning |";
    let start = readme.find(head).expect("README has the metric table");
    let rows: Vec<(String, String)> = readme[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].trim_matches('`').to_string(), cells[2].to_string())
        })
        .collect();
    let want: Vec<(String, String)> = METRIC_COLUMNS
        .iter()
        .map(|c| (c.name.to_string(), c.unit.to_string()))
        .collect();
    assert_eq!(
        rows, want,
        "README's metric table (name, unit) vs metrics::METRIC_COLUMNS"
    );
}
