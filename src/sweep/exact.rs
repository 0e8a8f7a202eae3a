//! Range values correctly rounded: a linear or log range's interior value is the `f64` nearest
//! to the exact one (`50`, not `49.99999999999999`), computed in double-double arithmetic
//! (about 106 bits) and rounded once.

/// An unevaluated sum `hi + lo` with `|lo| <= ulp(hi) / 2`.
#[derive(Clone, Copy, Debug)]
struct Dd {
    hi: f64,
    lo: f64,
}

/// `a + b` exactly, as a sum (Knuth's two-sum).
fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    let e = (a - (s - bb)) + (b - bb);
    Dd { hi: s, lo: e }
}

/// `a * b` exactly, as a sum (the fused multiply-add gives the rounding error).
fn two_prod(a: f64, b: f64) -> Dd {
    let p = a * b;
    Dd {
        hi: p,
        lo: a.mul_add(b, -p),
    }
}

impl Dd {
    fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }
    fn norm(hi: f64, lo: f64) -> Dd {
        two_sum(hi, lo)
    }
    fn add(self, o: Dd) -> Dd {
        let s = two_sum(self.hi, o.hi);
        let t = two_sum(self.lo, o.lo);
        let u = Dd::norm(s.hi, s.lo + t.hi);
        Dd::norm(u.hi, u.lo + t.lo)
    }
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
    fn mul(self, o: Dd) -> Dd {
        let p = two_prod(self.hi, o.hi);
        Dd::norm(p.hi, p.lo + (self.hi * o.lo + self.lo * o.hi))
    }
    fn mul_f(self, b: f64) -> Dd {
        let p = two_prod(self.hi, b);
        Dd::norm(p.hi, p.lo + self.lo * b)
    }
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self.add(o.mul_f(q1).neg());
        let q2 = r.hi / o.hi;
        let r = r.add(o.mul_f(q2).neg());
        let q3 = r.hi / o.hi;
        Dd::norm(q1, q2).add(Dd::from(q3))
    }
    fn round(self) -> f64 {
        self.hi + self.lo
    }
}

/// `ln 2` in double-double.
const LN2: Dd = Dd {
    hi: std::f64::consts::LN_2,
    lo: 2.319_046_813_846_299_6e-17,
};

/// `exp(a)` in double-double: `a = k ln 2 + r`, `exp(r / 2^10)` by its Taylor series, squared
/// ten times.
fn exp_dd(a: Dd) -> Dd {
    let k = (a.hi / LN2.hi).round();
    let r = a.add(LN2.mul_f(k).neg()).mul_f(1.0 / 1024.0);
    // exp(r) - 1 = r + r^2/2! + ..., |r| < 3.4e-4: 10 terms reach 1e-40.
    let mut term = r;
    let mut em1 = r;
    for n in 2..=11 {
        term = term.mul(r).mul_f(1.0 / n as f64);
        em1 = em1.add(term);
    }
    // (1 + e)^2 - 1 = e (2 + e), which keeps the small part exact.
    for _ in 0..10 {
        em1 = em1.mul(em1.add(Dd::from(2.0)));
    }
    let e = em1.add(Dd::from(1.0));
    let s = 2f64.powi(k as i32);
    Dd {
        hi: e.hi * s,
        lo: e.lo * s,
    }
}

/// `ln(x)` in double-double, `x > 0`: one Newton step on the `f64` logarithm.
fn ln_dd(x: f64) -> Dd {
    let y = Dd::from(x.ln());
    // y + x exp(-y) - 1
    let corr = Dd::from(x).mul(exp_dd(y.neg())).add(Dd::from(-1.0));
    y.add(corr)
}

/// Value `k` of `steps` values from `from` to `to` (both included), linearly spaced or
/// (`log`) geometrically, correctly rounded. `from > 0` for a log range.
pub(crate) fn range_value(from: f64, to: f64, steps: usize, log: bool, k: usize) -> f64 {
    if k == 0 || steps < 2 {
        return from;
    }
    if k + 1 == steps {
        return to;
    }
    let n = (steps - 1) as f64;
    let kf = k as f64;
    if log {
        // from * exp(k/n * ln(to/from)), with ln(to/from) = ln to - ln from exactly enough.
        let l = ln_dd(to).add(ln_dd(from).neg());
        let e = exp_dd(l.mul_f(kf).div(Dd::from(n)));
        e.mul_f(from).round()
    } else {
        // (from (n - k) + to k) / n: both products and their sum exact in double-double.
        let a = two_prod(from, n - kf);
        let b = two_prod(to, kf);
        a.add(b).div(Dd::from(n)).round()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimal_points_come_out_as_written() {
        let lin: Vec<f64> = (0..11)
            .map(|k| range_value(0.0, 1.0, 11, false, k))
            .collect();
        assert_eq!(lin, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);
        let lin: Vec<f64> = (0..5).map(|k| range_value(0.5, 2.5, 5, false, k)).collect();
        assert_eq!(lin, [0.5, 1.0, 1.5, 2.0, 2.5]);
        let lin: Vec<f64> = (0..4)
            .map(|k| range_value(50.0, 200.0, 4, false, k))
            .collect();
        assert_eq!(lin, [50.0, 100.0, 150.0, 200.0]);
    }

    #[test]
    fn log_ranges_hit_powers_exactly() {
        let log: Vec<f64> = (0..4)
            .map(|k| range_value(50.0, 400.0, 4, true, k))
            .collect();
        // The naive exp(ln a + f (ln b - ln a)) gives 99.99999999999996 and 199.99999999999991.
        assert_eq!(log, [50.0, 100.0, 200.0, 400.0]);
        let log: Vec<f64> = (0..7).map(|k| range_value(1.0, 1e6, 7, true, k)).collect();
        assert_eq!(log, [1.0, 10.0, 100.0, 1000.0, 1e4, 1e5, 1e6]);
        let log: Vec<f64> = (0..5)
            .map(|k| range_value(1e-3, 10.0, 5, true, k))
            .collect();
        assert_eq!(log, [1e-3, 1e-2, 0.1, 1.0, 10.0]);
        // The naive exp(ln a + f (ln b - ln a)) is off by an ulp or more on these.
        let naive = (1f64.ln() + (1.0 / 3.0) * (1000f64.ln() - 1f64.ln())).exp();
        assert_ne!(naive, 10.0);
        assert_eq!(range_value(1.0, 1000.0, 4, true, 1), 10.0);
    }

    #[test]
    fn irrational_interior_values_are_the_nearest_double() {
        // sqrt(2) between 1 and 2 on a log range of 3.
        assert_eq!(range_value(1.0, 2.0, 3, true, 1), std::f64::consts::SQRT_2);
        // 2^(1/3), as the correctly rounded cbrt gives it.
        assert_eq!(range_value(1.0, 2.0, 4, true, 1), 1.259_921_049_894_873_2);
        // e between 1 and e^2.
        let e2 = exp_dd(Dd::from(2.0)).round();
        assert_eq!(e2, 7.38905609893065);
        assert_eq!(ln_dd(std::f64::consts::E).round(), 1.0);
        // A third: correctly rounded 1/3.
        assert_eq!(range_value(0.0, 1.0, 4, false, 1), 1.0 / 3.0);
    }
}
