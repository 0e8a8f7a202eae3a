//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002) in the unit box: a population ranked by
//! constraint domination into fronts and spread by crowding distance ([`crate::stats::pareto`]);
//! offspring by binary tournaments, simulated binary crossover and polynomial mutation, as
//! pymoo's `NSGA2` makes them: tournaments between the members of shuffled permutations of
//! the survivors (the smaller violation where either is infeasible, else the one that
//! dominates, else the more spread), SBX of index 15 on a pair with probability 0.9 (each
//! variable with probability 0.5, the children exchanged with probability 0.5), PM of index
//! 20 (each variable with probability 1 / n), and an offspring equal to a survivor or to an
//! earlier offspring drawn again; survivors the best `population` of parents and offspring
//! together. The first generation is uniform in the box. Every draw comes from one seeded
//! `ChaCha8Rng`, so a search is a function of its seed and of the points it is told (which is
//! what `--resume` replays).

use crate::stats::pareto::{crowding, dominates, fronts, Point};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// SBX's distribution index (pymoo's default).
const ETA_CROSSOVER: f64 = 15.0;
/// The probability that a pair of parents is crossed at all.
const P_CROSSOVER: f64 = 0.9;
/// PM's distribution index (pymoo's default).
const ETA_MUTATION: f64 = 20.0;

/// A member of the population: its place in the box, its scores, its front and crowding.
#[derive(Clone, Debug)]
struct Member {
    x: Vec<f64>,
    point: Point,
    crowding: f64,
}

/// One NSGA-II run.
#[derive(Clone, Debug)]
pub struct Nsga2 {
    n: usize,
    population: usize,
    rng: ChaCha8Rng,
    parents: Vec<Member>,
    asked: Vec<Vec<f64>>,
    /// The tournament entrants still to come: shuffled permutations of the survivors.
    entrants: Vec<usize>,
}

/// Offspring drawn again for being a copy, at most, per candidate asked (then a copy stays).
const REDRAWS: usize = 100;

impl Nsga2 {
    /// `population` candidates per generation over `n` dimensions, drawing from `seed`.
    pub fn new(n: usize, population: usize, seed: u64) -> Self {
        Nsga2 {
            n,
            population,
            rng: ChaCha8Rng::seed_from_u64(seed),
            parents: Vec::new(),
            asked: Vec::new(),
            entrants: Vec::new(),
        }
    }

    /// Candidates per generation.
    pub fn population(&self) -> usize {
        self.population
    }

    /// The next generation's candidates: uniform points first, then offspring of the
    /// survivors.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(self.population);
        if self.parents.is_empty() {
            for _ in 0..self.population {
                out.push((0..n).map(|_| self.rng.random::<f64>()).collect());
            }
        } else {
            self.entrants.clear();
            let mut tries = 0;
            while out.len() < self.population {
                let a = self.tournament();
                let b = self.tournament();
                let (mut c, mut d) = (self.parents[a].x.clone(), self.parents[b].x.clone());
                if self.rng.random::<f64>() < P_CROSSOVER {
                    self.sbx(&mut c, &mut d);
                }
                self.mutate(&mut c);
                self.mutate(&mut d);
                for child in [c, d] {
                    let copy = self.parents.iter().any(|m| m.x == child) || out.contains(&child);
                    tries += 1;
                    if out.len() < self.population && (!copy || tries > REDRAWS * self.population) {
                        out.push(child);
                    }
                }
            }
        }
        self.asked = out.clone();
        out
    }

    /// Tells the scores of the last `ask`'s candidates, in order; the survivors are chosen.
    pub fn tell(&mut self, points: &[Point]) {
        let mut pool: Vec<Member> = std::mem::take(&mut self.parents);
        pool.extend(
            std::mem::take(&mut self.asked)
                .into_iter()
                .zip(points)
                .map(|(x, p)| Member {
                    x,
                    point: p.clone(),
                    crowding: 0.0,
                }),
        );
        let all: Vec<Point> = pool.iter().map(|m| m.point.clone()).collect();
        let mut survivors = Vec::with_capacity(self.population);
        for front in fronts(&all) {
            if survivors.len() >= self.population {
                break;
            }
            let objectives: Vec<Vec<f64>> =
                front.iter().map(|&i| all[i].objectives.clone()).collect();
            let cd = crowding(&objectives);
            let mut members: Vec<(usize, f64)> = front.into_iter().zip(cd).collect();
            if survivors.len() + members.len() > self.population {
                // The last front that fits only in part: its most spread members (ties by
                // their place in the pool).
                members.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
                members.truncate(self.population - survivors.len());
            }
            for (i, c) in members {
                let mut m = pool[i].clone();
                m.crowding = c;
                survivors.push(m);
            }
        }
        self.parents = survivors;
    }

    /// The next tournament entrant: from shuffled permutations of the survivors, so that each
    /// enters as often as any other.
    fn entrant(&mut self) -> usize {
        if self.entrants.is_empty() {
            let mut perm: Vec<usize> = (0..self.parents.len()).collect();
            perm.shuffle(&mut self.rng);
            self.entrants = perm;
        }
        self.entrants.pop().expect("refilled above")
    }

    /// A binary tournament among the survivors (pymoo's for NSGA-II): the smaller violation
    /// if either is infeasible, else the one that dominates, else the larger crowding, else
    /// either at random.
    fn tournament(&mut self) -> usize {
        let (a, b) = (self.entrant(), self.entrant());
        let (p, q) = (&self.parents[a], &self.parents[b]);
        let (va, vb) = (p.point.violation, q.point.violation);
        if va > 0.0 || vb > 0.0 {
            return if va < vb {
                a
            } else if vb < va {
                b
            } else {
                self.either(a, b)
            };
        }
        if dominates(&p.point.objectives, &q.point.objectives) {
            return a;
        }
        if dominates(&q.point.objectives, &p.point.objectives) {
            return b;
        }
        if p.crowding != q.crowding {
            return if p.crowding > q.crowding { a } else { b };
        }
        self.either(a, b)
    }

    fn either(&mut self, a: usize, b: usize) -> usize {
        if self.rng.random::<bool>() {
            a
        } else {
            b
        }
    }

    /// Simulated binary crossover of `c` and `d` in `[0, 1]` (Deb and Agrawal 1995, the
    /// bounded form): each variable, with probability 0.5, spread about the parents' mean
    /// with the spread's law of index `ETA_CROSSOVER`, and the children exchanged with
    /// probability 0.5.
    fn sbx(&mut self, c: &mut [f64], d: &mut [f64]) {
        let eta = ETA_CROSSOVER;
        for i in 0..c.len() {
            if self.rng.random::<f64>() >= 0.5 || (c[i] - d[i]).abs() <= 1e-14 {
                continue;
            }
            let (y1, y2) = (c[i].min(d[i]), c[i].max(d[i]));
            let u: f64 = self.rng.random();
            let spread = |beta: f64| {
                let alpha = 2.0 - beta.powf(-(eta + 1.0));
                if u <= 1.0 / alpha {
                    (u * alpha).powf(1.0 / (eta + 1.0))
                } else {
                    (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
                }
            };
            let low = 0.5 * (y1 + y2 - spread(1.0 + 2.0 * y1 / (y2 - y1)) * (y2 - y1));
            let high = 0.5 * (y1 + y2 + spread(1.0 + 2.0 * (1.0 - y2) / (y2 - y1)) * (y2 - y1));
            let (low, high) = (low.clamp(0.0, 1.0), high.clamp(0.0, 1.0));
            if self.rng.random::<bool>() {
                (c[i], d[i]) = (high, low);
            } else {
                (c[i], d[i]) = (low, high);
            }
        }
    }

    /// Polynomial mutation in `[0, 1]` (Deb and Goyal 1996, the bounded form): each variable,
    /// with probability 1 / n, moved by the law of index `ETA_MUTATION`, less near a bound.
    fn mutate(&mut self, x: &mut [f64]) {
        let p = 1.0 / self.n as f64;
        let power = 1.0 / (ETA_MUTATION + 1.0);
        for v in x.iter_mut() {
            if self.rng.random::<f64>() >= p {
                continue;
            }
            let u: f64 = self.rng.random();
            let delta = if u < 0.5 {
                let xy = 1.0 - *v;
                let val = 2.0 * u + (1.0 - 2.0 * u) * xy.powf(ETA_MUTATION + 1.0);
                val.powf(power) - 1.0
            } else {
                let xy = *v;
                let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * xy.powf(ETA_MUTATION + 1.0);
                1.0 - val.powf(power)
            };
            *v = (*v + delta).clamp(0.0, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stats::pareto::{dominates, hypervolume};

    /// ZDT1 (Zitzler, Deb and Thiele 2000) in 5 variables: its front is f2 = 1 - sqrt(f1).
    fn zdt1(x: &[f64]) -> Point {
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
        let f1 = x[0];
        Point {
            objectives: vec![f1, g * (1.0 - (f1 / g).sqrt())],
            violation: 0.0,
        }
    }

    fn run(seed: u64, generations: usize) -> Vec<Point> {
        let mut es = Nsga2::new(5, 40, seed);
        let mut all = Vec::new();
        for _ in 0..generations {
            let xs = es.ask();
            let ps: Vec<Point> = xs.iter().map(|x| zdt1(x)).collect();
            es.tell(&ps);
            all.extend(ps);
        }
        all
    }

    #[test]
    fn it_finds_zdt1s_front() {
        // The true front's hypervolume against (1.1, 1.1): 1.21 - 1/3 (the area under
        // 1 - sqrt(f1) on [0, 1]) = 0.87667. Forty by sixty evaluations reach 97 % of it.
        let all = run(1, 60);
        let front: Vec<Vec<f64>> = all
            .iter()
            .filter(|p| !all.iter().any(|q| dominates(&q.objectives, &p.objectives)))
            .map(|p| p.objectives.clone())
            .collect();
        let hv = hypervolume(&front, &[1.1, 1.1]);
        let best = 1.21 - 1.0 / 3.0;
        assert!(hv > 0.97 * best, "hypervolume {hv} of {best}");
        // A random search of the same budget does far worse.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let random: Vec<Vec<f64>> = (0..2400)
            .map(|_| zdt1(&(0..5).map(|_| rng.random::<f64>()).collect::<Vec<_>>()).objectives)
            .collect();
        assert!(hypervolume(&random, &[1.1, 1.1]) < 0.9 * hv);
    }

    #[test]
    fn the_same_seed_and_points_give_the_same_search() {
        let (a, b) = (run(7, 5), run(7, 5));
        assert_eq!(a, b);
        assert_ne!(a, run(8, 5));
        for p in &a {
            assert!(
                p.objectives[0] >= 0.0 && p.objectives[0] <= 1.0,
                "inside the box"
            );
        }
    }
}
