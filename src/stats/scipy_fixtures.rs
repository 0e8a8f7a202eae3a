//! `student`, `ranks` and `holm` against SciPy 1.17 on the committed cases of
//! `tests/fixtures/compare_stats.csv` (written by `tests/fixtures/compare_stats.py`): the
//! intervals, statistics and two-sided p-values of `ttest_rel`, `ttest_ind(equal_var=False)`,
//! `wilcoxon` and `mannwhitneyu` (with the null each chose), and Holm's adjustment, to 1e-9.

use super::holm::holm;
use super::ranks::{mann_whitney, wilcoxon};
use super::student::{paired, welch};

/// `a` equals SciPy's `b` to 1e-9 relative (a p-value of 1e-10 is held to its digits), or
/// within 1e-15 of a zero.
fn close(a: f64, b: f64, what: &str) {
    let tol = 1e-9 * b.abs() + 1e-15;
    assert!((a - b).abs() <= tol, "{what}: ours {a:e}, SciPy {b:e}");
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

#[test]
fn compare_statistics_equal_scipys() {
    let text = include_str!("../../tests/fixtures/compare_stats.csv");
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for (i, row) in r.records().enumerate() {
        let row = row.unwrap();
        let (kind, x, y) = (&row[0], numbers(&row[2]), numbers(&row[3]));
        let num = |k: usize| row[k].parse::<f64>().unwrap();
        let what = |w: &str| format!("case {i} ({kind}, n {} {}): {w}", x.len(), y.len());
        *kinds.entry(kind.to_string()).or_default() += 1;
        match kind {
            "paired_t" | "welch_t" => {
                let t = if kind == "paired_t" {
                    let d: Vec<f64> = x.iter().zip(&y).map(|(a, b)| a - b).collect();
                    paired(&d)
                } else {
                    welch(&x, &y)
                };
                let level = num(1);
                let (lo, hi) = t.interval(level);
                close(t.t(), num(4), &what("t"));
                close(t.estimate, num(5), &what("estimate"));
                close(lo, num(6), &what("lower end"));
                close(hi, num(7), &what("upper end"));
                close(t.p(), num(8), &what("p"));
            }
            "wilcoxon" | "mannwhitney" => {
                let t = if kind == "wilcoxon" {
                    wilcoxon(&x)
                } else {
                    mann_whitney(&x, &y)
                };
                assert_eq!(t.null.name(), &row[9], "{}", what("null"));
                close(t.statistic, num(4), &what("statistic"));
                close(t.p, num(8), &what("p"));
            }
            "holm" => {
                for (a, b) in holm(&x).iter().zip(numbers(&row[8])) {
                    close(*a, b, &what("adjusted p"));
                }
            }
            other => panic!("unknown kind {other}"),
        }
    }
    // Every test, and each rank test's every null, is held.
    assert_eq!(kinds.len(), 5, "{kinds:?}");
    assert!(text.contains("wilcoxon") && text.contains(",permutation") && text.contains(",exact"));
}
