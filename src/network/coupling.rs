//! Coupling schemes (MODEL.md 3): each robot's reference is `q_r = W q + b q_des`, the same for
//! both joint components, so the error is `e = M q - b q_des` with `M = I - W`.

use super::topology::{laplacian, Topology};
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

impl Coupling {
    /// Builds the coupling of `n` robots. `strength` is `c` (used by `laplacian` only).
    /// Errors when `M` is not invertible or the topology cannot have `n` nodes.
    pub fn new(
        scheme: Scheme,
        topology: &Topology,
        strength: f64,
        n: usize,
    ) -> Result<Coupling, String> {
        let (w, b, graph) = match scheme {
            Scheme::None => (DMatrix::zeros(n, n), DVector::from_element(n, 1.0), None),
            Scheme::Laplacian => {
                let a = topology.adjacency(n)?;
                (
                    -laplacian(&a) * strength,
                    DVector::from_element(n, 1.0),
                    Some(a),
                )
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
                (w, b, Some(Topology::Path.adjacency(n)?))
            }
        };
        let m = DMatrix::identity(n, n) - &w;
        let m_inv = invert_checked(&m).ok_or_else(|| {
            format!(
                "the coupling makes M = I - W singular (scheme {}, topology {}, coupling {strength}); \
                 choose a coupling strength c >= 0 or another topology",
                scheme.name(),
                topology.name()
            )
        })?;
        Ok(Coupling {
            w,
            b,
            m,
            m_inv,
            graph,
        })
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
    if !(lo > 1e-12 * hi) {
        return None;
    }
    m.clone().try_inverse()
}
