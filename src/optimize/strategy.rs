//! The methods a search proposes candidates by, behind one ask/tell face: CMA-ES, NSGA-II and
//! the two baselines (uniform random and Sobol points), which ignore what they are told.

use super::cmaes::{Cmaes, Rank};
use super::nsga2::Nsga2;
use super::spec::Method;
use crate::stats::pareto::Point;
use crate::sweep::design::{unit_coordinate, Design};

/// One search's method and its state.
#[derive(Clone, Debug)]
pub(crate) enum Strategy {
    /// CMA-ES in the unit box.
    Cmaes(Box<Cmaes>),
    /// NSGA-II in the unit box.
    Nsga2(Box<Nsga2>),
    /// A fresh design every generation: `population` points numbered on from `next`.
    Design {
        /// Random or Sobol.
        design: Design,
        /// Dimensions.
        n: usize,
        /// Points per generation.
        population: usize,
        /// The number of the next point.
        next: u64,
        /// The stream of the points.
        seed: u64,
    },
}

impl Strategy {
    /// `method` over `n` dimensions, `population` candidates per generation, from `seed`.
    pub fn new(method: Method, n: usize, population: usize, restarts: usize, seed: u64) -> Self {
        match method {
            Method::Cmaes => Strategy::Cmaes(Box::new(Cmaes::new(n, population, restarts, seed))),
            Method::Nsga2 => Strategy::Nsga2(Box::new(Nsga2::new(n, population, seed))),
            Method::Random | Method::Sobol => Strategy::Design {
                design: if method == Method::Random {
                    Design::Random
                } else {
                    Design::Sobol
                },
                n,
                population,
                next: 0,
                seed,
            },
        }
    }

    /// Candidates the next `ask` returns.
    pub fn population(&self) -> usize {
        match self {
            Strategy::Cmaes(c) => c.population(),
            Strategy::Nsga2(g) => g.population(),
            Strategy::Design { population, .. } => *population,
        }
    }

    /// Whether the method has nothing more to ask (CMA-ES converged with no restart left).
    pub(crate) fn converged(&self) -> bool {
        match self {
            Strategy::Cmaes(c) => c.converged(),
            Strategy::Nsga2(_) | Strategy::Design { .. } => false,
        }
    }

    /// The next generation's candidates, in the unit box.
    pub(crate) fn ask(&mut self) -> Vec<Vec<f64>> {
        match self {
            Strategy::Cmaes(c) => c.ask(),
            Strategy::Nsga2(g) => g.ask(),
            Strategy::Design {
                design,
                n,
                population,
                next,
                seed,
            } => {
                let points = (*next..*next + *population as u64)
                    .map(|i| {
                        (0..*n)
                            .map(|d| unit_coordinate(*design, *seed, i, 0, d))
                            .collect()
                    })
                    .collect();
                *next += *population as u64;
                points
            }
        }
    }

    /// Tells the scores of the last `ask`'s candidates (objectives minimised); CMA-ES reads
    /// the first objective.
    pub fn tell(&mut self, points: &[Point]) {
        match self {
            Strategy::Cmaes(c) => {
                let ranks: Vec<Rank> = points
                    .iter()
                    .map(|p| Rank {
                        feasible: p.violation == 0.0,
                        objective: p.objectives[0],
                        violation: p.violation,
                    })
                    .collect();
                c.tell(&ranks);
            }
            Strategy::Nsga2(g) => g.tell(points),
            Strategy::Design { .. } => {}
        }
    }
}
