//! Rank tests for a difference that need no normality (the skewed metrics: `sync_iae`, the
//! settle times): Wilcoxon's signed-rank test on pair differences and the Mann-Whitney U test
//! on two samples, two-sided, each choosing its null distribution as SciPy 1.17's
//! `method="auto"` does, so that the p-values equal `scipy.stats.wilcoxon(d)` and
//! `scipy.stats.mannwhitneyu(a, b)`:
//! - signed ranks (zeros dropped, Wilcoxon's rule): more than 50 differences, the normal
//!   approximation with the tie correction (no continuity correction); else without ties or
//!   zeros the exact distribution; else up to 13 differences every one of the 2^n sign flips
//!   (SciPy's permutation test, exact at that size); else the normal approximation;
//! - U: both samples larger than 8, or any tie, the normal approximation with the tie
//!   correction and the continuity correction; else the exact distribution.

use statrs::function::erf::erfc;

/// Which null distribution gave a p-value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Null {
    /// The statistic's exact distribution (no ties).
    Exact,
    /// Every sign flip of the differences (ties or zeros, few differences).
    Permutation,
    /// The normal approximation, with the tie correction.
    Asymptotic,
}

impl Null {
    /// Its name, as SciPy's `method` names it.
    pub fn name(self) -> &'static str {
        match self {
            Null::Exact => "exact",
            Null::Permutation => "permutation",
            Null::Asymptotic => "asymptotic",
        }
    }
}

/// A rank test's outcome.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankTest {
    /// SciPy's statistic: `min(R+, R-)` (signed ranks), `U` of the first sample (U test).
    pub statistic: f64,
    /// The two-sided p-value.
    pub p: f64,
    /// The null distribution it came from.
    pub null: Null,
}

/// The average ranks (1-based) of `x` and the sizes of its groups of ties.
fn ranks(x: &[f64]) -> (Vec<f64>, Vec<usize>) {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut ties = Vec::new();
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && x[order[j]] == x[order[i]] {
            j += 1;
        }
        // Ranks i + 1 ..= j share their mean.
        let avg = 0.5 * ((i + 1) + j) as f64;
        for &k in &order[i..j] {
            r[k] = avg;
        }
        ties.push(j - i);
        i = j;
    }
    (r, ties)
}

/// `P(Z >= z)` of the standard normal.
fn normal_sf(z: f64) -> f64 {
    0.5 * erfc(z / std::f64::consts::SQRT_2)
}

/// `sum (t^3 - t)` over groups of ties.
fn tie_term(ties: &[usize]) -> f64 {
    ties.iter().map(|&t| (t * t * t - t) as f64).sum()
}

/// Wilcoxon's signed-rank test of the differences `d` (zeros left out of the ranks).
pub fn wilcoxon(d: &[f64]) -> RankTest {
    let nonzero: Vec<f64> = d.iter().copied().filter(|&x| x != 0.0).collect();
    let zeros = d.len() - nonzero.len();
    let abs: Vec<f64> = nonzero.iter().map(|x| x.abs()).collect();
    let (r, ties) = ranks(&abs);
    let n = nonzero.len();
    let r_plus: f64 = nonzero
        .iter()
        .zip(&r)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    let statistic = r_plus.min(total - r_plus);
    let tied = ties.iter().any(|&t| t > 1);
    let null = if d.len() > 50 {
        Null::Asymptotic
    } else if !tied && zeros == 0 {
        Null::Exact
    } else if d.len() <= 13 {
        Null::Permutation
    } else {
        Null::Asymptotic
    };
    let p = match null {
        Null::Exact => signed_rank_exact(n, r_plus),
        Null::Permutation => signed_rank_flips(&r, r_plus),
        Null::Asymptotic => {
            let nf = n as f64;
            let se = ((nf * (nf + 1.0) * (2.0 * nf + 1.0) - tie_term(&ties) / 2.0) / 24.0).sqrt();
            let z = (r_plus - nf * (nf + 1.0) / 4.0) / se;
            2.0 * normal_sf(z.abs())
        }
    };
    RankTest {
        statistic,
        p: p.clamp(0.0, 1.0),
        null,
    }
}

/// `2 min(P(T >= r), P(T <= r))` under the exact null of the signed-rank sum `T` of `n`
/// untied differences: each subset of the ranks 1..n equally likely.
fn signed_rank_exact(n: usize, r: f64) -> f64 {
    let most = n * (n + 1) / 2;
    // ways[k]: subsets of 1..n summing to k (exact in f64 up to n = 50: 2^50 subsets).
    let mut ways = vec![0.0f64; most + 1];
    ways[0] = 1.0;
    for i in 1..=n {
        for k in (i..=most).rev() {
            ways[k] += ways[k - i];
        }
    }
    let all = 2f64.powi(n as i32);
    let (lo, hi) = (r.ceil() as usize, r.floor() as usize);
    let cdf: f64 = ways[..=lo.min(most)].iter().sum::<f64>() / all;
    let sf: f64 = ways[hi.min(most)..].iter().sum::<f64>() / all;
    2.0 * cdf.min(sf)
}

/// `2 min(P(T >= r), P(T <= r))` over all `2^n` sign flips of differences whose ranks are
/// `ranks` (ties averaged, so in halves: counted in doubled ranks, exactly).
fn signed_rank_flips(ranks: &[f64], r: f64) -> f64 {
    let twice: Vec<u64> = ranks.iter().map(|r| (2.0 * r).round() as u64).collect();
    let most: u64 = twice.iter().sum();
    let mut ways = vec![0u64; most as usize + 1];
    ways[0] = 1;
    for &t in &twice {
        for k in (t as usize..=most as usize).rev() {
            ways[k] += ways[k - t as usize];
        }
    }
    let obs = (2.0 * r).round() as usize;
    let all: u64 = ways.iter().sum();
    let le: u64 = ways[..=obs].iter().sum();
    let ge: u64 = ways[obs..].iter().sum();
    2.0 * (le.min(ge) as f64) / all as f64
}

/// The Mann-Whitney U test of `a` against `b`.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> RankTest {
    let (n1, n2) = (a.len(), b.len());
    let both: Vec<f64> = a.iter().chain(b).copied().collect();
    let (r, ties) = ranks(&both);
    let r1: f64 = r[..n1].iter().sum();
    let u1 = r1 - (n1 * (n1 + 1)) as f64 / 2.0;
    let u = u1.max((n1 * n2) as f64 - u1);
    let tied = ties.iter().any(|&t| t > 1);
    let null = if (n1 > 8 && n2 > 8) || tied {
        Null::Asymptotic
    } else {
        Null::Exact
    };
    let p = match null {
        Null::Exact => 2.0 * u_exact_sf(n1, n2, u.round() as usize),
        _ => {
            let (f1, f2, n) = (n1 as f64, n2 as f64, (n1 + n2) as f64);
            let s = (f1 * f2 / 12.0 * ((n + 1.0) - tie_term(&ties) / (n * (n - 1.0)))).sqrt();
            2.0 * normal_sf((u - f1 * f2 / 2.0 - 0.5) / s)
        }
    };
    RankTest {
        statistic: u1,
        p: p.clamp(0.0, 1.0),
        null,
    }
}

/// `P(U >= u)` under the exact null of U for samples of `n1` and `n2` untied values: the
/// coefficients of the Gaussian binomial `[n1 + n2, n1]_q`, built as `prod_i (1 - q^(n2 +
/// i)) / (1 - q^i)`.
fn u_exact_sf(n1: usize, n2: usize, u: usize) -> f64 {
    let (m, n) = (n1.min(n2), n1.max(n2));
    let most = m * n;
    let mut c = vec![0.0f64; most + 1];
    c[0] = 1.0;
    for i in 1..=m {
        // Times (1 - q^(n + i)), then over (1 - q^i): every partial product is a polynomial
        // of degree at most m n.
        let k = n + i;
        for j in (k..=most).rev() {
            c[j] -= c[j - k];
        }
        for j in i..=most {
            c[j] += c[j - i];
        }
    }
    let all: f64 = c.iter().sum();
    c[u.min(most)..].iter().sum::<f64>() / all
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_nulls_are_the_counts_by_hand() {
        // n = 3: the 8 subsets of {1, 2, 3} sum to 0, 1, 2, 3, 3, 4, 5, 6.
        assert!((signed_rank_exact(3, 0.0) - 2.0 / 8.0).abs() < 1e-15);
        // At the centre, 2 x 5/8 (the caller clips it to 1).
        assert!((signed_rank_exact(3, 3.0) - 1.25).abs() < 1e-15);
        // U for 2 against 2: the 6 arrangements give U = 0, 1, 2, 2, 3, 4.
        assert!((u_exact_sf(2, 2, 4) - 1.0 / 6.0).abs() < 1e-15);
        assert!((u_exact_sf(2, 2, 3) - 2.0 / 6.0).abs() < 1e-15);
        assert!((u_exact_sf(2, 2, 0) - 1.0).abs() < 1e-15);
        // Every sign flip, untied, is the exact null.
        let x = [0.3, -1.2, 2.5, 0.7, -0.1];
        let (r, _) = ranks(&x.map(f64::abs));
        for obs in [0.0, 3.0, 6.0, 11.0] {
            let e = signed_rank_exact(5, obs);
            assert!((signed_rank_flips(&r, obs) - e).abs() < 1e-15, "{obs}");
        }
        let (r, t) = ranks(&[2.0, 1.0, 2.0, 3.0, 2.0]);
        assert_eq!(r, [3.0, 1.0, 3.0, 5.0, 3.0]);
        assert_eq!(tie_term(&t), 24.0);
    }
}
