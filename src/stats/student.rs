//! Student's t for a difference of means: its interval at a level and its two-sided p-value,
//! for pairs (the differences' t on n - 1 degrees of freedom, SciPy's `ttest_rel`) and for two
//! samples of unequal variances (Welch's t on the Welch-Satterthwaite degrees of freedom,
//! fractional, SciPy's `ttest_ind(equal_var=False)`). The quantiles and the tail come from
//! statrs's regularised incomplete beta function, not from a table.

use statrs::distribution::{Continuous, ContinuousCDF, StudentsT};
use statrs::function::beta::beta_reg;

/// A t statistic for an estimate: `t = estimate / se` on `df` degrees of freedom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TTest {
    /// The estimated difference (the data's unit).
    pub estimate: f64,
    /// Its standard error (the data's unit).
    pub se: f64,
    /// Degrees of freedom (fractional for Welch's).
    pub df: f64,
}

impl TTest {
    /// The statistic `estimate / se`.
    pub fn t(&self) -> f64 {
        self.estimate / self.se
    }

    /// The two-sided p-value, `P(|T| >= |t|)`: `I(df / (df + t^2); df / 2, 1 / 2)`, the
    /// regularised incomplete beta function, which keeps its digits for small p (no
    /// `1 - cdf`); NaN with too few values.
    pub fn p(&self) -> f64 {
        let t = self.t();
        if self.df.is_nan() || self.df <= 0.0 || t.is_nan() {
            return f64::NAN;
        }
        if t.is_infinite() {
            return 0.0;
        }
        if self.df > 1e5 {
            return hill_tail(t.abs(), self.df);
        }
        beta_reg(0.5 * self.df, 0.5, self.df / (self.df + t * t)).clamp(0.0, 1.0)
    }

    /// The two-sided interval of the estimate at `level` in (0, 1): `estimate -+ q se` with
    /// `q` the t quantile at `(1 + level) / 2`; NaN ends with too few values.
    pub fn interval(&self, level: f64) -> (f64, f64) {
        let half = quantile(0.5 * (1.0 + level), self.df) * self.se;
        (self.estimate - half, self.estimate + half)
    }
}

/// The `p`-quantile of Student's t with `df` degrees of freedom (NaN for `df <= 0`): Newton's
/// steps on the tail of [`TTest::p`] from statrs's estimate (whose inverse incomplete beta
/// function strays by 1e-4 at 10^6 degrees of freedom), to the last digits; past 10^5
/// degrees of freedom the Cornish-Fisher expansion.
pub fn quantile(p: f64, df: f64) -> f64 {
    let Ok(dist) = StudentsT::new(0.0, 1.0, df) else {
        return f64::NAN;
    };
    if !(0.0..=1.0).contains(&p) || !df.is_finite() {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    if df > 1e5 {
        return cornish_fisher(p, df);
    }
    // The upper tail's probability, which keeps its digits far out.
    let tail = if p > 0.5 { 1.0 - p } else { p };
    let sf = |q: f64| 0.5 * beta_reg(0.5 * df, 0.5, df / (df + q * q));
    let mut q = dist.inverse_cdf(1.0 - tail).abs();
    for _ in 0..60 {
        let step = (sf(q) - tail) / dist.pdf(q);
        q += step;
        if step.abs() <= 4.0 * f64::EPSILON * q {
            break;
        }
    }
    if p > 0.5 {
        q
    } else {
        -q
    }
}

/// `P(|T| >= t)` for many degrees of freedom by Hill's normalising transformation (ACM
/// algorithm 395): past 10^5 degrees of freedom it keeps the tail's digits, where the
/// incomplete beta function loses them (3.8e-9 of it at 10^6).
fn hill_tail(t: f64, df: f64) -> f64 {
    let a = df - 0.5;
    let b = 48.0 * a * a;
    let y = a * (t * t / df).ln_1p();
    let z = (((((-0.4 * y - 3.3) * y - 24.0) * y - 85.5) / (0.8 * y * y + 100.0 + b) + y + 3.0)
        / b
        + 1.0)
        * y.sqrt();
    statrs::function::erf::erfc(z / std::f64::consts::SQRT_2)
}

/// The t quantile from the normal's `z` by the Cornish-Fisher expansion to `df^-4`
/// (Abramowitz and Stegun 26.7.5): past 10^5 degrees of freedom its error is below 1e-15,
/// where the incomplete beta function's loses digits.
fn cornish_fisher(p: f64, df: f64) -> f64 {
    use statrs::distribution::Normal;
    let z = Normal::standard().inverse_cdf(p);
    let z2 = z * z;
    let g1 = (z2 + 1.0) * z / 4.0;
    let g2 = ((5.0 * z2 + 16.0) * z2 + 3.0) * z / 96.0;
    let g3 = (((3.0 * z2 + 19.0) * z2 + 17.0) * z2 - 15.0) * z / 384.0;
    let g4 = ((((79.0 * z2 + 776.0) * z2 + 1482.0) * z2 - 1920.0) * z2 - 945.0) * z / 92160.0;
    z + (g1 + (g2 + (g3 + g4 / df) / df) / df) / df
}

/// The mean of `x` (NaN when empty).
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// The sample variance (n - 1 in the denominator); NaN below two values.
pub fn variance(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = mean(x);
    x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (x.len() - 1) as f64
}

/// The paired t of the differences `d`: their mean, its standard error, n - 1 degrees of
/// freedom.
pub fn paired(d: &[f64]) -> TTest {
    let n = d.len() as f64;
    TTest {
        estimate: mean(d),
        se: (variance(d) / n).sqrt(),
        df: n - 1.0,
    }
}

/// Welch's t from two samples' variances of their means (`var / n`) and sizes: the standard
/// error `sqrt(va + vb)` and the Welch-Satterthwaite degrees of freedom, for `estimate`.
pub fn welch_from(estimate: f64, (va, na): (f64, usize), (vb, nb): (f64, usize)) -> TTest {
    let df = (va + vb).powi(2) / (va * va / (na as f64 - 1.0) + vb * vb / (nb as f64 - 1.0));
    TTest {
        estimate,
        se: (va + vb).sqrt(),
        df,
    }
}

/// Welch's t of `mean(a) - mean(b)`.
pub fn welch(a: &[f64], b: &[f64]) -> TTest {
    welch_from(
        mean(a) - mean(b),
        (variance(a) / a.len() as f64, a.len()),
        (variance(b) / b.len() as f64, b.len()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_and_tails_are_the_published_ones() {
        // Tables: t(0.975, 1) = 12.7062047, t(0.975, 10) = 2.22813885, t(0.995, 40) =
        // 2.70445927; at df = 10^6, 1.95996636 (the normal: 1.95996398).
        assert!((quantile(0.975, 1.0) - 12.706204736174707).abs() < 1e-9);
        assert!((quantile(0.975, 10.0) - 2.228138851986274).abs() < 1e-9);
        assert!((quantile(0.995, 40.0) - 2.7044592674331622).abs() < 1e-9);
        // SciPy's t.ppf and 2 t.sf at large and fractional df, to 1e-10 (statrs's incomplete
        // beta function keeps 1e-10 of the tail up to 10^6 degrees of freedom).
        for (p, df, want) in [
            (0.975, 1e3, 1.9623390808264083),
            (0.975, 1e5, 1.9599877075346095),
            (0.975, 1e6, 1.959966356814107),
            (0.995, 1e7, 2.5758297952037488),
            (0.975, 3.5, 2.9400886379827282),
            (0.95, 2.25, 2.710322847068339),
            (0.025, 3.5, -2.9400886379827282),
        ] {
            let q = quantile(p, df);
            assert!(
                (q - want).abs() <= 1e-10 * want.abs(),
                "{p} {df}: {q} against {want}"
            );
        }
        for (df, want) in [
            (1e3, 0.04577034649325166),
            (1e5, 0.04550296345750651),
            (1e6, 0.04550053385131924),
            (1e7, 0.04550029089184296),
        ] {
            let p = TTest {
                estimate: 2.0,
                se: 1.0,
                df,
            }
            .p();
            assert!((p - want).abs() <= 1e-10 * want, "{df}: {p} against {want}");
        }
        assert!(quantile(0.975, 0.0).is_nan());
        // df = 1 is Cauchy: P(|T| >= 1) = 1/2 exactly; df = 2 has P(|T| >= t) = 1 - t /
        // sqrt(2 + t^2).
        let one = TTest {
            estimate: 1.0,
            se: 1.0,
            df: 1.0,
        };
        assert!((one.p() - 0.5).abs() < 1e-14);
        let two = TTest {
            estimate: 3.0,
            se: 1.0,
            df: 2.0,
        };
        assert!((two.p() - (1.0 - 3.0 / 11f64.sqrt())).abs() < 1e-14);
        // The quantile is the tail's inverse.
        for df in [1.5, 3.0, 7.25, 30.0] {
            let q = quantile(0.95, df);
            let p = TTest {
                estimate: q,
                se: 1.0,
                df,
            }
            .p();
            assert!((p - 0.1).abs() < 1e-12, "df {df}: {p}");
        }
    }
}
