//! Sobol' sensitivity indices from Saltelli's samples: which inputs move an output, alone
//! (first order, Saltelli et al. 2010), with everything they touch (total order, Jansen 1999)
//! and in pairs (second order, Saltelli 2002), as SALib 1.6's `sobol.analyze` computes them,
//! on the rows in SALib's order: per base sample, A, then AB_1 .. AB_D (A with input j from
//! B), then with second order BA_1 .. BA_D, then B. The outputs are first centred and scaled
//! by their standard deviation, as SALib does (the estimators are biased for outputs far from
//! zero); the intervals are bootstrap intervals over the base samples, of SALib's size (its
//! resamples come from another random stream).

use super::student::variance;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, Normal};

/// The indices of one output over `d` inputs (dimensionless shares of its variance).
#[derive(Clone, Debug, PartialEq)]
pub struct SobolIndices {
    /// First order, per input.
    pub s1: Vec<f64>,
    /// Half-width of its bootstrap interval at the level asked.
    pub s1_conf: Vec<f64>,
    /// Total order, per input.
    pub st: Vec<f64>,
    /// Half-width of its interval.
    pub st_conf: Vec<f64>,
    /// Second order, per pair `j < k` row by row (`(0, 1), (0, 2), .., (1, 2), ..`); empty
    /// without second order.
    pub s2: Vec<f64>,
    /// Half-widths of their intervals.
    pub s2_conf: Vec<f64>,
}

/// The rows of `base` Saltelli samples of `d` inputs in the unit cube, in SALib's order (see
/// the module's doc): `base (d + 2)` rows, `base (2 d + 2)` with second order. A and B are
/// the first and last `d` coordinates of an Owen-scrambled Sobol' sequence in `2 d`
/// dimensions (seeded).
pub fn saltelli_rows(base: usize, d: usize, second_order: bool, seed: u32) -> Vec<Vec<f64>> {
    let rows = base as u64 * rows_per_base(d, second_order);
    (0..rows)
        .map(|r| {
            (0..d)
                .map(|dim| saltelli_coordinate(r, dim, d, second_order, seed))
                .collect()
        })
        .collect()
}

/// Rows per base sample: A, AB_1 .. AB_d, (BA_1 .. BA_d,) B.
pub fn rows_per_base(d: usize, second_order: bool) -> u64 {
    if second_order {
        2 * d as u64 + 2
    } else {
        d as u64 + 2
    }
}

/// Coordinate `dim` (of `d`) of row `row` of [`saltelli_rows`], computed from the row alone
/// (so a sweep's row means the same on any shard).
pub fn saltelli_coordinate(row: u64, dim: usize, d: usize, second_order: bool, seed: u32) -> f64 {
    let step = rows_per_base(d, second_order);
    let (i, k) = (row / step, (row % step) as usize);
    let from_b = match k {
        0 => false,
        k if k as u64 == step - 1 => true,
        k if k <= d => dim == k - 1,
        k => dim != k - 1 - d,
    };
    let column = if from_b { d + dim } else { dim };
    sobol_burley::sample(i as u32, column as u32, seed) as f64
}

/// The outputs of Saltelli's rows split into A, B, AB_j and BA_j (each per base sample).
struct Split {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<Vec<f64>>,
    ba: Vec<Vec<f64>>,
}

/// `np.var` (over `n` values, not `n - 1`) of A and B together, at the base samples `r`.
fn var(s: &Split, r: &[usize]) -> f64 {
    let n = 2.0 * r.len() as f64;
    let m = r.iter().map(|&i| s.a[i] + s.b[i]).sum::<f64>() / n;
    r.iter()
        .map(|&i| (s.a[i] - m).powi(2) + (s.b[i] - m).powi(2))
        .sum::<f64>()
        / n
}

/// The spread of A and B together at `r` (SALib's `np.ptp`).
fn ptp(s: &Split, r: &[usize]) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &i in r {
        for v in [s.a[i], s.b[i]] {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    hi - lo
}

/// Base samples (all of them, or a bootstrap resample) and the variance of A and B at them,
/// 0 where the output does not vary there (every index is then 0, as SALib returns): computed
/// once per resample, not once per index.
struct Resample {
    r: Vec<usize>,
    den: f64,
}

impl Resample {
    fn new(s: &Split, r: Vec<usize>) -> Resample {
        let v = var(s, &r);
        let den = if ptp(s, &r) <= f64::EPSILON || v <= f64::EPSILON {
            0.0
        } else {
            v
        };
        Resample { r, den }
    }

    /// `num / var`, 0 where the output does not vary.
    fn share(&self, num: f64) -> f64 {
        if self.den == 0.0 {
            0.0
        } else {
            num / self.den
        }
    }

    fn mean(&self, f: impl Fn(usize) -> f64) -> f64 {
        self.r.iter().map(|&i| f(i)).sum::<f64>() / self.r.len() as f64
    }
}

fn first_order(s: &Split, j: usize, r: &Resample) -> f64 {
    r.share(r.mean(|i| s.b[i] * (s.ab[j][i] - s.a[i])))
}

fn total_order(s: &Split, j: usize, r: &Resample) -> f64 {
    r.share(0.5 * r.mean(|i| (s.a[i] - s.ab[j][i]).powi(2)))
}

fn second_order(s: &Split, (j, k): (usize, usize), r: &Resample) -> f64 {
    let vjk = r.share(r.mean(|i| s.ba[j][i] * s.ab[k][i] - s.a[i] * s.b[i]));
    vjk - first_order(s, j, r) - first_order(s, k, r)
}

/// The indices of the outputs `y` of Saltelli's rows over `d` inputs (SALib's order), with
/// bootstrap intervals of `resamples` resamples at `level` (seeded). Refuses a count of rows
/// that is not a whole number of base samples, and an output that does not vary.
pub fn analyze(
    y: &[f64],
    d: usize,
    second_order_too: bool,
    (resamples, level, seed): (usize, f64, u64),
) -> Result<SobolIndices, String> {
    let step = if second_order_too { 2 * d + 2 } else { d + 2 };
    if d == 0 || y.is_empty() || !y.len().is_multiple_of(step) {
        return Err(format!(
            "{} rows are not a whole number of Saltelli base samples of {d} inputs ({step} rows \
             each{})",
            y.len(),
            if second_order_too {
                ", second order"
            } else {
                ""
            }
        ));
    }
    let n = y.len() / step;
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let sd_all = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
    if sd_all.is_nan() || sd_all <= 0.0 {
        return Err("the output is the same on every row: it has no variance to share".into());
    }
    let yn = |i: usize| (y[i] - mean) / sd_all;
    let s = Split {
        a: (0..n).map(|i| yn(i * step)).collect(),
        b: (0..n).map(|i| yn(i * step + step - 1)).collect(),
        ab: (0..d)
            .map(|j| (0..n).map(|i| yn(i * step + 1 + j)).collect())
            .collect(),
        ba: if second_order_too {
            (0..d)
                .map(|j| (0..n).map(|i| yn(i * step + 1 + d + j)).collect())
                .collect()
        } else {
            Vec::new()
        },
    };
    let all = Resample::new(&s, (0..n).collect());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let draws: Vec<Resample> = (0..resamples)
        .map(|_| (0..n).map(|_| rng.random_range(0..n)).collect())
        .map(|r| Resample::new(&s, r))
        .collect();
    let z = Normal::standard().inverse_cdf(0.5 + level / 2.0);
    // SALib gives no interval (0) where no resample varies.
    let varies = draws.iter().any(|r| ptp(&s, &r.r) != 0.0);
    let conf = |f: &dyn Fn(&Resample) -> f64| {
        if resamples < 2 || !varies {
            return 0.0;
        }
        let v: Vec<f64> = draws.iter().map(f).collect();
        z * variance(&v).sqrt()
    };
    let pairs: Vec<(usize, usize)> = if second_order_too {
        (0..d)
            .flat_map(|j| (j + 1..d).map(move |k| (j, k)))
            .collect()
    } else {
        Vec::new()
    };
    Ok(SobolIndices {
        s1: (0..d).map(|j| first_order(&s, j, &all)).collect(),
        s1_conf: (0..d).map(|j| conf(&|r| first_order(&s, j, r))).collect(),
        st: (0..d).map(|j| total_order(&s, j, &all)).collect(),
        st_conf: (0..d).map(|j| conf(&|r| total_order(&s, j, r))).collect(),
        s2: pairs.iter().map(|&p| second_order(&s, p, &all)).collect(),
        s2_conf: pairs
            .iter()
            .map(|&p| conf(&|r| second_order(&s, p, r)))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ishigami's function (a = 7, b = 0.1) of unit coordinates mapped onto [-pi, pi]^3.
    fn ishigami(u: &[f64]) -> f64 {
        let x: Vec<f64> = u
            .iter()
            .map(|v| std::f64::consts::PI * (2.0 * v - 1.0))
            .collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    #[test]
    fn ishigami_indices_reach_their_closed_forms() {
        // V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2; V1 = (1 + b pi^4/5)^2 / 2; V2 = a^2/8;
        // V13 = b^2 pi^8 (1/18 - 1/50); V3 = 0.
        let (a, b, pi) = (7.0f64, 0.1f64, std::f64::consts::PI);
        let v = a * a / 8.0 + b * pi.powi(4) / 5.0 + b * b * pi.powi(8) / 18.0 + 0.5;
        let v1 = 0.5 * (1.0 + b * pi.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = b * b * pi.powi(8) * (1.0 / 18.0 - 1.0 / 50.0);
        let rows = saltelli_rows(1 << 14, 3, true, 5);
        let y: Vec<f64> = rows.iter().map(|u| ishigami(u)).collect();
        let s = analyze(&y, 3, true, (0, 0.95, 1)).unwrap();
        let want_s1 = [v1 / v, v2 / v, 0.0];
        let want_st = [(v1 + v13) / v, v2 / v, v13 / v];
        for j in 0..3 {
            assert!((s.s1[j] - want_s1[j]).abs() < 0.02, "S1 {j}: {:?}", s.s1);
            assert!((s.st[j] - want_st[j]).abs() < 0.02, "ST {j}: {:?}", s.st);
        }
        // The pairs (1, 2), (1, 3), (2, 3): only x1 and x3 interact.
        let want_s2 = [0.0, v13 / v, 0.0];
        for (k, w) in want_s2.iter().enumerate() {
            assert!((s.s2[k] - w).abs() < 0.03, "S2 {k}: {:?}", s.s2);
        }
    }

    #[test]
    fn rows_of_no_whole_base_sample_and_a_flat_output_are_refused() {
        let e = analyze(&[1.0; 7], 3, false, (10, 0.95, 1)).unwrap_err();
        assert!(e.contains("7 rows") && e.contains("5 rows each"), "{e}");
        let e = analyze(&[2.0; 10], 3, false, (10, 0.95, 1)).unwrap_err();
        assert!(e.contains("same on every row"), "{e}");
    }
}
