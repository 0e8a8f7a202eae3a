//! CMA-ES with an ask/tell interface (Hansen, "The CMA Evolution Strategy: A Tutorial",
//! arXiv:1604.00772): positive recombination weights, cumulative step-size adaptation, rank-one
//! and rank-mu covariance updates, with IPOP restarts (the population doubled on each).
//!
//! It searches the unit box `[0, 1]^n` (the caller maps each coordinate onto its key's range).
//! Bounds are handled by repair: a sampled point outside the box is mirrored back into it
//! (`x -> -x`, `x -> 2 - x`, repeated), and the repaired point is the one evaluated and the one
//! the update learns from (tutorial, section B.3, "repair"). Every draw comes from one seeded
//! `ChaCha8Rng`, so a search is a function of its seed and of the rankings it is told.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How a candidate ranks: feasible before infeasible, feasible ones by objective (smaller is
/// better), infeasible ones by their total constraint violation (smaller is better).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rank {
    /// Whether every constraint holds.
    pub feasible: bool,
    /// The objective, to be minimised (a maximised metric is negated by the caller).
    pub objective: f64,
    /// The total violation (0 where feasible).
    pub violation: f64,
}

impl Rank {
    /// The order of two candidates: the better first.
    pub fn order(&self, other: &Rank) -> std::cmp::Ordering {
        match (self.feasible, other.feasible) {
            (true, false) => std::cmp::Ordering::Less,
            (false, true) => std::cmp::Ordering::Greater,
            (true, true) => self.objective.total_cmp(&other.objective),
            (false, false) => self.violation.total_cmp(&other.violation),
        }
    }
}

/// The default population of a search of `n` dimensions: `4 + floor(3 ln n)`.
pub(crate) fn default_population(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// The initial step size, in units of the box's side.
pub(crate) const SIGMA0: f64 = 0.3;

/// One CMA-ES run (and its restarts) in `[0, 1]^n`.
#[derive(Clone, Debug)]
pub(crate) struct Cmaes {
    n: usize,
    rng: ChaCha8Rng,
    /// Candidates per generation of the current run.
    lambda: usize,
    restarts_left: usize,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    p_sigma: DVector<f64>,
    p_c: DVector<f64>,
    /// Generations of the current run.
    gen: usize,
    /// The best objective of each generation of the current run (feasible candidates only).
    history: Vec<f64>,
    /// The points of the last `ask`.
    asked: Vec<DVector<f64>>,
    /// The run converged and no restart is left.
    converged: bool,
}

/// The strategy constants of a run of population `lambda` in `n` dimensions.
struct Constants {
    weights: Vec<f64>,
    mu_eff: f64,
    c_sigma: f64,
    d_sigma: f64,
    c_c: f64,
    c_1: f64,
    c_mu: f64,
    chi_n: f64,
}

impl Constants {
    fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (1..=mu)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let c_sigma = (mu_eff + 2.0) / (nf + mu_eff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mu_eff / nf) / (nf + 4.0 + 2.0 * mu_eff / nf);
        let c_1 = 2.0 / ((nf + 1.3).powi(2) + mu_eff);
        let c_mu =
            (1.0 - c_1).min(2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((nf + 2.0).powi(2) + mu_eff));
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Constants {
            weights,
            mu_eff,
            c_sigma,
            d_sigma,
            c_c,
            c_1,
            c_mu,
            chi_n,
        }
    }
}

/// Mirrors `x` into `[0, 1]`.
fn reflect(x: f64) -> f64 {
    let m = x.rem_euclid(2.0);
    if m > 1.0 {
        2.0 - m
    } else {
        m
    }
}

/// A standard normal number (Box-Muller; `u1` never 0).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

impl Cmaes {
    /// A search of `n` dimensions with `lambda` candidates per generation at first, up to
    /// `restarts` IPOP restarts, drawing from `seed`. The first run starts at the box's centre.
    pub fn new(n: usize, lambda: usize, restarts: usize, seed: u64) -> Self {
        assert!(n >= 1 && lambda >= 2, "n = {n}, lambda = {lambda}");
        Cmaes {
            n,
            rng: ChaCha8Rng::seed_from_u64(seed),
            lambda,
            restarts_left: restarts,
            mean: DVector::from_element(n, 0.5),
            sigma: SIGMA0,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            p_sigma: DVector::zeros(n),
            p_c: DVector::zeros(n),
            gen: 0,
            history: Vec::new(),
            asked: Vec::new(),
            converged: false,
        }
    }

    /// A new run from `mean` (an IPOP restart): the strategy's state as `new` sets it.
    fn reset(&mut self, mean: DVector<f64>) {
        let n = self.n;
        self.mean = mean;
        self.sigma = SIGMA0;
        self.c = DMatrix::identity(n, n);
        self.b = DMatrix::identity(n, n);
        self.d = DVector::from_element(n, 1.0);
        self.p_sigma = DVector::zeros(n);
        self.p_c = DVector::zeros(n);
        self.gen = 0;
        self.history.clear();
    }

    /// Candidates the next `ask` returns.
    pub fn population(&self) -> usize {
        self.lambda
    }

    /// Whether the search has converged with no restart left (it asks nothing more).
    pub(crate) fn converged(&self) -> bool {
        self.converged
    }

    /// The next generation's candidates, each in `[0, 1]^n`.
    pub(crate) fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        self.asked = (0..self.lambda)
            .map(|_| {
                let z = DVector::from_fn(n, |_, _| normal(&mut self.rng));
                let y = &self.b * z.component_mul(&self.d);
                (&self.mean + y * self.sigma).map(reflect)
            })
            .collect();
        self.asked
            .iter()
            .map(|x| x.iter().copied().collect())
            .collect()
    }

    /// Tells the ranks of the last `ask`'s candidates, in their order.
    pub fn tell(&mut self, ranks: &[Rank]) {
        assert_eq!(ranks.len(), self.asked.len(), "one rank per candidate");
        let n = self.n;
        let k = Constants::new(n, self.lambda);
        let mut order: Vec<usize> = (0..ranks.len()).collect();
        order.sort_by(|&a, &b| ranks[a].order(&ranks[b]));
        let old = self.mean.clone();
        let ys: Vec<DVector<f64>> = order
            .iter()
            .take(k.weights.len())
            .map(|&i| (&self.asked[i] - &old) / self.sigma)
            .collect();
        let y_w = ys
            .iter()
            .zip(&k.weights)
            .fold(DVector::zeros(n), |acc, (y, w)| acc + y * *w);
        self.mean = &old + &y_w * self.sigma;
        // C^(-1/2) y_w = B D^-1 B^T y_w
        let inv_sqrt = &self.b * (self.b.transpose() * &y_w).component_div(&self.d);
        self.p_sigma = &self.p_sigma * (1.0 - k.c_sigma)
            + inv_sqrt * (k.c_sigma * (2.0 - k.c_sigma) * k.mu_eff).sqrt();
        self.gen += 1;
        let norm = self.p_sigma.norm();
        let h_sigma = norm / (1.0 - (1.0 - k.c_sigma).powi(2 * self.gen as i32)).sqrt()
            < (1.4 + 2.0 / (n as f64 + 1.0)) * k.chi_n;
        let h = if h_sigma { 1.0 } else { 0.0 };
        self.p_c =
            &self.p_c * (1.0 - k.c_c) + &y_w * (h * (k.c_c * (2.0 - k.c_c) * k.mu_eff).sqrt());
        let rank_mu = ys
            .iter()
            .zip(&k.weights)
            .fold(DMatrix::zeros(n, n), |acc, (y, w)| {
                acc + y * y.transpose() * *w
            });
        let keep = 1.0 - k.c_1 - k.c_mu + (1.0 - h) * k.c_1 * k.c_c * (2.0 - k.c_c);
        self.c = &self.c * keep + &self.p_c * self.p_c.transpose() * k.c_1 + rank_mu * k.c_mu;
        self.sigma *= ((k.c_sigma / k.d_sigma) * (norm / k.chi_n - 1.0)).exp();
        self.decompose();
        let best = ranks
            .iter()
            .filter(|r| r.feasible)
            .map(|r| r.objective)
            .fold(f64::INFINITY, f64::min);
        self.history.push(best);
        if self.stalled(ranks) {
            if self.restarts_left == 0 {
                self.converged = true;
            } else {
                self.restarts_left -= 1;
                self.lambda *= 2;
                let start = DVector::from_fn(n, |_, _| self.rng.random::<f64>());
                self.reset(start);
            }
        }
    }

    fn decompose(&mut self) {
        // Symmetric by construction; enforced against rounding.
        let c = (&self.c + self.c.transpose()) * 0.5;
        let eig = SymmetricEigen::new(c.clone());
        self.c = c;
        self.b = eig.eigenvectors;
        self.d = eig.eigenvalues.map(|e| e.max(1e-300).sqrt());
    }

    /// The tutorial's stopping rules, in the box's units: the steps are below `1e-11` (TolX),
    /// the best objectives of the last `10 + 30 n / lambda` generations and this one's span
    /// less than `1e-12` (TolFun), or `C` has a condition number over `1e14`.
    fn stalled(&self, ranks: &[Rank]) -> bool {
        let tol_x = self.sigma
            * self
                .c
                .diagonal()
                .iter()
                .fold(0.0f64, |m, &v| m.max(v.sqrt()));
        if tol_x < 1e-11 || !self.sigma.is_finite() {
            return true;
        }
        let (lo, hi) = self
            .d
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
        if (hi / lo).powi(2) > 1e14 {
            return true;
        }
        let window = 10 + (30.0 * self.n as f64 / self.lambda as f64).ceil() as usize;
        if self.history.len() < window {
            return false;
        }
        let recent = &self.history[self.history.len() - window..];
        let span = |v: &mut dyn Iterator<Item = f64>| {
            let (l, h) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x), h.max(x))
            });
            h - l
        };
        let now = span(&mut ranks.iter().filter(|r| r.feasible).map(|r| r.objective));
        let past = span(&mut recent.iter().copied());
        past.is_finite() && now.is_finite() && past < 1e-12 && now < 1e-12
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs CMA-ES on `f` over `[lo, hi]^n` until `f` is within `target` of its minimum
    /// `f_min`; the evaluations it took, or `None` past `budget`.
    fn solve(
        n: usize,
        (lo, hi): (f64, f64),
        f: impl Fn(&[f64]) -> f64,
        f_min: f64,
        target: f64,
        budget: usize,
        seed: u64,
    ) -> Option<usize> {
        let mut es = Cmaes::new(n, default_population(n), 9, seed);
        let mut evals = 0;
        while evals < budget && !es.converged() {
            let xs = es.ask();
            let ranks: Vec<Rank> = xs
                .iter()
                .map(|u| {
                    let x: Vec<f64> = u.iter().map(|v| lo + v * (hi - lo)).collect();
                    Rank {
                        feasible: true,
                        objective: f(&x),
                        violation: 0.0,
                    }
                })
                .collect();
            evals += xs.len();
            if ranks.iter().any(|r| r.objective - f_min <= target) {
                return Some(evals);
            }
            es.tell(&ranks);
        }
        None
    }

    /// Optima off the box's centre (where every run starts): 2.3 in [-4, 6].
    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| (v - 2.3) * (v - 2.3)).sum()
    }

    fn ellipsoid(x: &[f64]) -> f64 {
        let n = x.len() as f64;
        x.iter()
            .enumerate()
            .map(|(i, v)| 1e6f64.powf(i as f64 / (n - 1.0)) * (v - 2.3) * (v - 2.3))
            .sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    /// Evaluations pycma 4.6.0 took to reach 1e-8 on the same problems (the unit box, x0 at
    /// its centre, sigma0 = 0.3, bounds [0, 1], default population), the median of seeds 1,
    /// 2, 3: `CMAEvolutionStrategy([0.5] * n, 0.3, {"bounds": [0, 1], "seed": s})`, run once
    /// and recorded here. Ours must take at most twice as many (the median of three seeds).
    const PYCMA: [(&str, usize, usize); 9] = [
        ("sphere", 2, 282),
        ("sphere", 5, 696),
        ("sphere", 10, 1510),
        ("ellipsoid", 2, 444),
        ("ellipsoid", 5, 1464),
        ("ellipsoid", 10, 3790),
        ("rosenbrock", 2, 576),
        ("rosenbrock", 5, 1816),
        ("rosenbrock", 10, 5010),
    ];

    fn against_pycma(name: &str, f: fn(&[f64]) -> f64, bounds: (f64, f64)) {
        for &(_, n, theirs) in PYCMA.iter().filter(|p| p.0 == name) {
            let mut ours: Vec<usize> = (1..=3)
                .map(|seed| {
                    solve(n, bounds, f, 0.0, 1e-8, 100 * theirs, seed)
                        .unwrap_or_else(|| panic!("{name} {n}-D did not reach 1e-8"))
                })
                .collect();
            ours.sort();
            eprintln!("{name} {n}-D: {ours:?} evaluations (pycma median {theirs})");
            assert!(
                ours[1] <= 2 * theirs,
                "{name} {n}-D: median {} evaluations, pycma {theirs}",
                ours[1]
            );
        }
    }

    #[test]
    fn sphere_in_2_to_10_dimensions() {
        against_pycma("sphere", sphere, (-4.0, 6.0));
    }

    #[test]
    fn ellipsoid_of_condition_1e6() {
        against_pycma("ellipsoid", ellipsoid, (-4.0, 6.0));
    }

    #[test]
    fn rosenbrock_with_restarts() {
        against_pycma("rosenbrock", rosenbrock, (-2.0, 2.0));
    }

    #[test]
    fn an_optimum_on_the_bound_is_found_inside_the_box() {
        // f = sum (x - 1.2)^2 on [0, 1]^3: the optimum is the corner (1, 1, 1).
        let mut es = Cmaes::new(3, 8, 0, 4);
        let mut best = f64::INFINITY;
        for _ in 0..200 {
            let xs = es.ask();
            assert!(xs.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
            let ranks: Vec<Rank> = xs
                .iter()
                .map(|x| Rank {
                    feasible: true,
                    objective: x.iter().map(|v| (v - 1.2) * (v - 1.2)).sum(),
                    violation: 0.0,
                })
                .collect();
            best = ranks.iter().map(|r| r.objective).fold(best, f64::min);
            if es.converged() {
                break;
            }
            es.tell(&ranks);
        }
        assert!((best - 0.12).abs() < 1e-6, "{best}");
    }

    #[test]
    fn feasible_candidates_rank_first_and_infeasible_by_violation() {
        let f = |o: f64| Rank {
            feasible: true,
            objective: o,
            violation: 0.0,
        };
        let i = |v: f64| Rank {
            feasible: false,
            objective: -1e9,
            violation: v,
        };
        let mut v = [i(2.0), f(5.0), i(0.5), f(1.0)];
        v.sort_by(|a, b| a.order(b));
        assert_eq!(v, [f(1.0), f(5.0), i(0.5), i(2.0)]);
    }

    #[test]
    fn the_same_seed_and_ranks_give_the_same_search() {
        let run = |seed| {
            let mut es = Cmaes::new(4, 8, 2, seed);
            let mut all = Vec::new();
            for _ in 0..30 {
                let xs = es.ask();
                let ranks: Vec<Rank> = xs
                    .iter()
                    .map(|x| Rank {
                        feasible: true,
                        objective: sphere(x),
                        violation: 0.0,
                    })
                    .collect();
                all.extend(xs);
                es.tell(&ranks);
            }
            all
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }

    #[test]
    fn reflect_mirrors_into_the_box() {
        for (x, r) in [
            (0.3, 0.3),
            (-0.2, 0.2),
            (1.25, 0.75),
            (2.5, 0.5),
            (-1.5, 0.5),
        ] {
            assert!((reflect(x) - r).abs() < 1e-15, "{x}");
        }
    }
}
