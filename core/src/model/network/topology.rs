//! Graphs that say which robot listens to which (MODEL.md 3).
//!
//! `A[(i, j)] >= 0` is the weight with which robot `i` listens to robot `j`. The built-in
//! topologies are undirected and 0/1; a user's adjacency may be weighted and directed.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A network topology, before it is given a size.
#[derive(Clone, Debug, PartialEq)]
pub enum Topology {
    /// Each robot listens to its two neighbours on a cycle.
    Ring,
    /// A chain: robot `i` listens to `i - 1` and `i + 1`.
    Path,
    /// Robot 1 is the hub; every other robot listens to it and it to all.
    Star,
    /// Every robot listens to every other.
    Complete,
    /// Watts-Strogatz: a ring lattice with `k` neighbours per node (`k` even), each edge rewired
    /// with probability `p`, using random stream `seed`.
    SmallWorld {
        /// Neighbours per node in the lattice (even).
        k: usize,
        /// Rewiring probability.
        p: f64,
        /// Random stream.
        seed: u64,
    },
    /// Erdos-Renyi `G(n, p)`: each pair linked with probability `p`, using stream `seed`.
    Random {
        /// Link probability.
        p: f64,
        /// Random stream.
        seed: u64,
    },
    /// A user-given adjacency matrix (rows listen to columns).
    Custom(DMatrix<f64>),
}

named_enum! {
    /// What `network.topology` names: a [`Topology`] without its parameters.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum TopologyKind {
        /// [`Topology::Ring`].
        Ring = "ring",
        /// [`Topology::Path`].
        Path = "path",
        /// [`Topology::Star`].
        Star = "star",
        /// [`Topology::Complete`].
        Complete = "complete",
        /// [`Topology::SmallWorld`].
        SmallWorld = "small_world",
        /// [`Topology::Random`].
        Random = "random",
        /// [`Topology::Custom`].
        Custom = "custom",
    }
}

/// A topology that cannot have the number of robots asked for (a small world's `k` too large,
/// a probability outside `[0, 1]`), with what it was given and what it takes.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TopologyError {
    /// A small world's `k` is odd or not smaller than the number of robots.
    #[error(
        "small_world needs an even k smaller than the number of robots ({robots}), got k = {k}"
    )]
    SmallWorldK {
        /// The `k` given.
        k: usize,
        /// The number of robots.
        robots: usize,
    },
    /// A probability outside `[0, 1]`.
    #[error("{topology} link probability p must be in [0, 1], got {p}")]
    Probability {
        /// Which topology's (`small_world` rewiring, `random (Erdos-Renyi)`).
        topology: &'static str,
        /// The `p` given.
        p: f64,
    },
    /// A user's adjacency matrix of another size than the network.
    #[error("the adjacency matrix is {rows}x{cols}, but the network has {robots} robots")]
    MatrixSize {
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
        /// The number of robots.
        robots: usize,
    },
    /// A user's adjacency matrix with a weight that is negative or not finite.
    #[error("adjacency weights must be finite and >= 0")]
    Weights,
}

impl Topology {
    /// Its kind.
    pub fn kind(&self) -> TopologyKind {
        match self {
            Topology::Ring => TopologyKind::Ring,
            Topology::Path => TopologyKind::Path,
            Topology::Star => TopologyKind::Star,
            Topology::Complete => TopologyKind::Complete,
            Topology::SmallWorld { .. } => TopologyKind::SmallWorld,
            Topology::Random { .. } => TopologyKind::Random,
            Topology::Custom(_) => TopologyKind::Custom,
        }
    }

    /// The name used in sweep files and CSV output.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }

    /// The names of every kind (the choices of `network.topology`).
    pub const NAMES: [&'static str; TopologyKind::ALL.len()] = TopologyKind::NAMES;

    /// The `n x n` adjacency matrix. Errors when the topology cannot have `n` nodes.
    pub fn adjacency(&self, n: usize) -> Result<DMatrix<f64>, TopologyError> {
        let mut a = DMatrix::zeros(n, n);
        let link = |a: &mut DMatrix<f64>, i: usize, j: usize| {
            if i != j {
                a[(i, j)] = 1.0;
                a[(j, i)] = 1.0;
            }
        };
        match self {
            Topology::Ring => {
                for i in 0..n {
                    link(&mut a, i, (i + 1) % n);
                }
            }
            Topology::Path => {
                for i in 1..n {
                    link(&mut a, i - 1, i);
                }
            }
            Topology::Star => {
                for i in 1..n {
                    link(&mut a, 0, i);
                }
            }
            Topology::Complete => {
                for i in 0..n {
                    for j in 0..i {
                        link(&mut a, i, j);
                    }
                }
            }
            Topology::SmallWorld { k, p, seed } => {
                if k % 2 != 0 || *k >= n.max(1) {
                    return Err(TopologyError::SmallWorldK { k: *k, robots: n });
                }
                if !(0.0..=1.0).contains(p) {
                    return Err(TopologyError::Probability {
                        topology: "small_world rewiring",
                        p: *p,
                    });
                }
                for i in 0..n {
                    for j in 1..=k / 2 {
                        link(&mut a, i, (i + j) % n);
                    }
                }
                // Rewire each lattice edge (i, i + j) in the classic order: by distance j, then i.
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                for j in 1..=k / 2 {
                    for i in 0..n {
                        let old = (i + j) % n;
                        if rng.random::<f64>() >= *p {
                            continue;
                        }
                        let free: Vec<usize> =
                            (0..n).filter(|&m| m != i && a[(i, m)] == 0.0).collect();
                        if free.is_empty() || a[(i, old)] == 0.0 {
                            continue;
                        }
                        let new = free[rng.random_range(0..free.len())];
                        a[(i, old)] = 0.0;
                        a[(old, i)] = 0.0;
                        link(&mut a, i, new);
                    }
                }
            }
            Topology::Random { p, seed } => {
                if !(0.0..=1.0).contains(p) {
                    return Err(TopologyError::Probability {
                        topology: "random (Erdos-Renyi)",
                        p: *p,
                    });
                }
                let mut rng = ChaCha8Rng::seed_from_u64(*seed);
                for i in 0..n {
                    for j in (i + 1)..n {
                        if rng.random::<f64>() < *p {
                            link(&mut a, i, j);
                        }
                    }
                }
            }
            Topology::Custom(m) => {
                if m.nrows() != n || m.ncols() != n {
                    return Err(TopologyError::MatrixSize {
                        rows: m.nrows(),
                        cols: m.ncols(),
                        robots: n,
                    });
                }
                if m.iter().any(|&x| !(x.is_finite() && x >= 0.0)) {
                    return Err(TopologyError::Weights);
                }
                a.copy_from(m);
                for i in 0..n {
                    a[(i, i)] = 0.0;
                }
            }
        }
        Ok(a)
    }
}

/// Graph Laplacian `L = diag(A 1) - A`.
pub fn laplacian(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut l = -a.clone();
    for i in 0..n {
        l[(i, i)] = a.row(i).sum() - a[(i, i)];
    }
    l
}

/// Algebraic connectivity: the second smallest eigenvalue of the Laplacian of the undirected
/// graph `(A + A^T) / 2` (1/1, same unit as the weights). `None` for fewer than two nodes.
/// Zero exactly when the graph is disconnected. Given to 12 significant digits, the
/// accuracy of the eigen solver: a complete graph of 8 is `8`, not `8.000000000000004`.
pub fn algebraic_connectivity(a: &DMatrix<f64>) -> Option<f64> {
    let n = a.nrows();
    if n < 2 {
        return None;
    }
    let sym = (a + a.transpose()) * 0.5;
    let eig = SymmetricEigen::new(laplacian(&sym));
    let mut ev: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    ev.sort_by(|x, y| x.total_cmp(y));
    // Round-off leaves |lambda2| ~ 1e-15 for a disconnected graph; report that as 0.
    Some(if ev[1].abs() < 1e-12 {
        0.0
    } else {
        significant(ev[1], 12)
    })
}

/// `v` rounded to `digits` significant decimal digits.
pub fn significant(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    // Through the decimal text: correctly rounded both ways, no pow() noise.
    format!("{:.*e}", (digits - 1) as usize, v)
        .parse()
        .unwrap_or(v)
}
