//! What rows of one sweep share, computed once: whether a robot reaches its whole circle, and a
//! coupling's `M^{-1}` and algebraic connectivity. A sweep that varies gains over a fixed robot
//! and topology asks the same questions on every row; the answers are the same bits.

use crate::model::network::{Coupling, CouplingError, CouplingGraph, Scheme, Topology};

use crate::model::robot::RobotParams;
use crate::model::trajectory::{check_path, Trajectory};
use rustc_hash::FxHashMap as HashMap;
use std::hash::Hash;
use std::sync::{Arc, Mutex};

/// Entries kept per cache; past it a cache starts over (a sweep whose every row differs gains
/// nothing from it, and must not grow it without bound).
const CAPACITY: usize = 1 << 16;

/// A coupling and the algebraic connectivity of its graph (`None` for `none`, or one robot).
pub(crate) type CouplingEntry = (Arc<Coupling>, Option<f64>);

/// A small map from a key to a computed answer, shared by the threads that build rows.
struct Memo<K, V>(Mutex<HashMap<K, V>>);

impl<K, V> Default for Memo<K, V> {
    fn default() -> Self {
        Memo(Mutex::new(HashMap::default()))
    }
}

impl<K: Hash + Eq, V: Clone> Memo<K, V> {
    fn get_or(&self, key: K, compute: impl FnOnce() -> V) -> V {
        if let Some(v) = self
            .0
            .lock()
            .expect("no thread panics holding it")
            .get(&key)
        {
            return v.clone();
        }
        let v = compute();
        let mut map = self.0.lock().expect("no thread panics holding it");
        if map.len() >= CAPACITY {
            map.clear();
        }
        map.insert(key, v.clone());
        v
    }
    fn len(&self) -> usize {
        self.0.lock().map(|m| m.len()).unwrap_or(0)
    }
}

type GraphKey = (u8, Vec<u64>, usize);

/// The caches of one sweep.
#[derive(Default)]
pub(crate) struct BuildCache {
    /// Which answers are worth keeping: `(reach, couplings by strength)`. A sweep whose rows
    /// draw the robot (or the strength) from a range asks each question once.
    policy: std::sync::OnceLock<(bool, bool)>,
    reach: Memo<Vec<u64>, Result<(), crate::model::InvalidParameter>>,
    graphs: Memo<GraphKey, Result<Arc<CouplingGraph>, CouplingError>>,
    couplings: Memo<(GraphKey, u64), Result<CouplingEntry, CouplingError>>,
}

impl std::fmt::Debug for BuildCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "BuildCache {{ reach: {}, graphs: {}, couplings: {} }}",
            self.reach.len(),
            self.graphs.len(),
            self.couplings.len()
        )
    }
}

fn bits(x: impl IntoIterator<Item = f64>) -> Vec<u64> {
    x.into_iter().map(f64::to_bits).collect()
}

impl BuildCache {
    /// Keep the reach answers (`reach`) and the couplings per strength (`by_strength`).
    pub(crate) fn set_policy(&self, reach: bool, by_strength: bool) {
        let _ = self.policy.set((reach, by_strength));
    }

    fn policy(&self) -> (bool, bool) {
        *self.policy.get().unwrap_or(&(true, true))
    }

    /// Whether `robot` can follow `trajectory`'s path ([`check_path`]); checked once per
    /// robot and path.
    pub fn reach(
        &self,
        robot: &RobotParams,
        trajectory: &Trajectory,
    ) -> Result<(), crate::model::InvalidParameter> {
        let series = trajectory
            .series
            .iter()
            .flat_map(|h| [h.a.x, h.a.y, h.b.x, h.b.y])
            .chain(trajectory.knots.iter().copied())
            .chain([trajectory.spline]);
        let key = bits(
            robot
                .m
                .iter()
                .chain(&robot.l)
                .chain(&robot.lc)
                .chain(&robot.inertia)
                .chain([&robot.g, &trajectory.center.x, &trajectory.center.y])
                .copied()
                .chain(series),
        );
        let check = || check_path(robot, trajectory);
        if self.policy().0 {
            self.reach.get_or(key, check)
        } else {
            check()
        }
    }

    /// The coupling of `n` robots under `scheme` over `topology` with strength `c`, and its
    /// graph's algebraic connectivity (see [`Coupling::new`] for the errors). The graph is
    /// built once per scheme, topology and size; the coupling once per strength too, unless
    /// the strengths are sampled.
    pub fn coupling(
        &self,
        scheme: Scheme,
        topology: &Topology,
        c: f64,
        n: usize,
    ) -> Result<CouplingEntry, CouplingError> {
        // The kind, then its parameters' bits.
        let kind = topology.kind() as u64;
        let shape = match topology {
            Topology::Ring | Topology::Path | Topology::Star | Topology::Complete => vec![kind],
            Topology::SmallWorld { k, p, seed } => vec![kind, *k as u64, p.to_bits(), *seed],
            Topology::Random { p, seed } => vec![kind, p.to_bits(), *seed],
            // A user's matrix is seldom repeated row after row: not worth keying.
            Topology::Custom(_) => {
                let graph = CouplingGraph::new(scheme, topology, n)?;
                return Ok((Arc::new(graph.coupling(c)?), graph.lambda2));
            }
        };
        let key = (scheme as u8, shape, n);
        let graph = self.graphs.get_or(key.clone(), || {
            CouplingGraph::new(scheme, topology, n).map(Arc::new)
        })?;
        let build = || Ok((Arc::new(graph.coupling(c)?), graph.lambda2));
        if self.policy().1 {
            self.couplings.get_or((key, c.to_bits()), build)
        } else {
            build()
        }
    }
}
