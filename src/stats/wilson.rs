//! Wilson's score interval for a share of successes (Wilson 1927): what `--validate` reports
//! for the share of held-out draws that kept a constraint. Equal to SciPy's
//! `binomtest(k, n).proportion_ci(method="wilson")` (`tests/fixtures/wilson.py`).

/// The standard normal's 0.975 quantile: the Wilson interval's `z` at 95 %.
const Z_95: f64 = 1.959_963_984_540_054;

/// Wilson's score interval at 95 % for a share of `k` successes in `n` trials (`n >= 1`): the
/// shares `p` with `(k / n - p)^2 <= z^2 p (1 - p) / n`, inside `[0, 1]` and never empty,
/// unlike the normal approximation's at `k = 0` or `k = n`.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z_95 * Z_95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z_95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}
