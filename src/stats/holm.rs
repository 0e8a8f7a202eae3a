//! Holm's step-down adjustment of p-values compared at once (Holm 1979): the family-wise
//! error stays at the level asked, without Bonferroni's loss of power.

/// The Holm-adjusted p-values of `p`, in `p`'s order: the `k`-th smallest (from 0) times
/// `m - k`, kept from falling below the one before it and capped at 1. A NaN stays NaN and
/// does not count in `m`.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..p.len()).filter(|&i| !p[i].is_nan()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let m = order.len();
    let mut out = vec![f64::NAN; p.len()];
    let mut running: f64 = 0.0;
    for (k, &i) in order.iter().enumerate() {
        running = running.max(((m - k) as f64 * p[i]).min(1.0));
        out[i] = running;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::holm;

    #[test]
    fn holm_by_hand() {
        // Sorted 0.01, 0.03, 0.04 times 3, 2, 1: 0.03, 0.06, 0.06 (kept from falling).
        let a = holm(&[0.04, 0.01, 0.03]);
        let want = [0.06, 0.03, 0.06];
        for (x, y) in a.iter().zip(want) {
            assert!((x - y).abs() < 1e-15, "{a:?}");
        }
        assert_eq!(holm(&[0.7, 0.9]), [1.0, 1.0]);
        let n = holm(&[f64::NAN, 0.02]);
        assert!(n[0].is_nan() && n[1] == 0.02, "a NaN is not counted");
    }
}
