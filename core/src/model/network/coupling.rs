//! Coupling schemes (MODEL.md 3): each robot's reference is `q_r = W q + b q_des`, the same for
//! both joint components, so the error is `e = M q - b q_des` with `M = I - W`.

use super::topology::{algebraic_connectivity, laplacian, Topology, TopologyError};
use nalgebra::{DMatrix, DVector};

/// How robots' references are combined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    /// `W = 0`, `b = 1`: every robot tracks `q_des` alone.
    None,
    /// `W = -c L`, `b = 1` (eq. (4)): diffusive coupling over the topology.
    Laplacian,
    /// Robot 1 tracks `q_des`, robot `i` tracks robot `i - 1` (the paper's section V).
    Cascade,
}

impl Scheme {
    /// The name used in sweep files and CSV output.
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::None => "none",
            Scheme::Laplacian => "laplacian",
            Scheme::Cascade => "cascade",
        }
    }

    /// Parses a name from a sweep file.
    pub fn parse(s: &str) -> Option<Scheme> {
        match s {
            "none" => Some(Scheme::None),
            "laplacian" => Some(Scheme::Laplacian),
            "cascade" => Some(Scheme::Cascade),
            _ => None,
        }
    }
}

/// The immutable coupling of one network: `W`, `b` and `M^{-1}` (all dimensionless).
#[derive(Clone, Debug)]
pub struct Coupling {
    /// Reference weights `W` (`N x N`).
    pub w: DMatrix<f64>,
    /// Weight of `q_des` in each reference (`N`).
    pub b: DVector<f64>,
    /// `M = I - W` (`N x N`).
    pub m: DMatrix<f64>,
    /// `M^{-1}` (`N x N`), used to solve the algebraic loop of the references' accelerations.
    pub m_inv: DMatrix<f64>,
    /// The adjacency that the scheme couples through, if any (for `lambda2`).
    pub graph: Option<DMatrix<f64>>,
}

/// What a coupling owes to its scheme, topology and size alone, before the strength `c`:
/// the reference weights per unit strength, `b`, and the graph (with its algebraic
/// connectivity, which does not depend on `c` either). A sweep over `c` builds it once.
#[derive(Clone, Debug)]
pub struct CouplingGraph {
    scheme: Scheme,
    topology: &'static str,
    /// `W` at `c = 1` (`laplacian`), or `W` itself (`none`, `cascade`).
    w_unit: DMatrix<f64>,
    b: DVector<f64>,
    graph: Option<DMatrix<f64>>,
    /// The graph is undirected with weights 0/1 (every built-in topology).
    symmetric_unit: bool,
    /// Algebraic connectivity of the graph (`None` for `none`, or one robot).
    pub lambda2: Option<f64>,
}

/// Why a coupling cannot be built; each names the sweep key at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CouplingError {
    /// The topology cannot have that many robots (`network.topology`, `network.robots`).
    #[error(transparent)]
    Topology(TopologyError),
    /// `M = I - W` is singular at this strength (`network.coupling`).
    #[error("the coupling makes M = I - W singular (scheme {scheme}, topology {topology}, coupling {coupling}); choose a coupling strength c >= 0 or another topology")]
    Singular {
        /// The scheme's name.
        scheme: &'static str,
        /// The topology, as a sweep file names it.
        topology: String,
        /// The coupling strength `c`.
        coupling: f64,
    },
}

impl CouplingGraph {
    /// The graph of `n` robots under `scheme` over `topology`. Errors when the topology cannot
    /// have `n` nodes.
    pub fn new(
        scheme: Scheme,
        topology: &Topology,
        n: usize,
    ) -> Result<CouplingGraph, CouplingError> {
        let adjacency = |t: &Topology| t.adjacency(n).map_err(CouplingError::Topology);
        let (w_unit, b, graph) = match scheme {
            Scheme::None => (DMatrix::zeros(n, n), DVector::from_element(n, 1.0), None),
            Scheme::Laplacian => {
                let a = adjacency(topology)?;
                (-laplacian(&a), DVector::from_element(n, 1.0), Some(a))
            }
            Scheme::Cascade => {
                let mut w = DMatrix::zeros(n, n);
                let mut b = DVector::zeros(n);
                if n > 0 {
                    b[0] = 1.0;
                }
                for i in 1..n {
                    w[(i, i - 1)] = 1.0;
                }
                (w, b, Some(adjacency(&Topology::Path)?))
            }
        };
        let lambda2 = match scheme {
            Scheme::None => None,
            _ => graph.as_ref().and_then(algebraic_connectivity),
        };
        Ok(CouplingGraph {
            scheme,
            topology: topology.name(),
            w_unit,
            b,
            graph,
            symmetric_unit: !matches!(topology, Topology::Custom(_)),
            lambda2,
        })
    }

    /// The coupling at strength `c` (used by `laplacian` only). Errors when `M` is not
    /// invertible.
    pub fn coupling(&self, strength: f64) -> Result<Coupling, CouplingError> {
        let n = self.b.len();
        let w = match self.scheme {
            Scheme::Laplacian => &self.w_unit * strength,
            _ => self.w_unit.clone(),
        };
        let m = DMatrix::identity(n, n) - &w;
        // M needs no singular-value check where it is known to be well conditioned: identity
        // (none); unit lower triangular (cascade); I + c L with L the Laplacian of an undirected
        // 0/1 graph and 0 <= c (symmetric positive definite, eigenvalues in [1, 1 + 2 c n]).
        let known_good = match self.scheme {
            Scheme::None | Scheme::Cascade => true,
            Scheme::Laplacian => {
                self.symmetric_unit && strength >= 0.0 && strength * 2.0 * (n as f64) < 1e11
            }
        };
        let m_inv = if known_good {
            m.clone().try_inverse()
        } else {
            invert_checked(&m)
        };
        let m_inv = m_inv.ok_or_else(|| CouplingError::Singular {
            scheme: self.scheme.name(),
            topology: self.topology.to_string(),
            coupling: strength,
        })?;
        Ok(Coupling {
            w,
            b: self.b.clone(),
            m,
            m_inv,
            graph: self.graph.clone(),
        })
    }
}

impl Coupling {
    /// Builds the coupling of `n` robots. `strength` is `c` (used by `laplacian` only).
    /// Errors when `M` is not invertible or the topology cannot have `n` nodes.
    pub fn new(
        scheme: Scheme,
        topology: &Topology,
        strength: f64,
        n: usize,
    ) -> Result<Coupling, CouplingError> {
        CouplingGraph::new(scheme, topology, n)?.coupling(strength)
    }
}

/// `M^{-1}`, or `None` when `M` is singular to working precision (reciprocal condition number
/// under `1e-12`, judged by singular values).
fn invert_checked(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let sv = m.clone().svd(false, false).singular_values;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for &s in sv.iter() {
        lo = lo.min(s);
        hi = hi.max(s);
    }
    // Negated on purpose: a NaN singular value must count as singular.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(lo > 1e-12 * hi) {
        return None;
    }
    m.clone().try_inverse()
}
