//! The CPU engine: f64, networks in the lanes of vector registers, packs of lanes on all cores
//! through rayon.
//!
//! The physics is written once, generic over [`Real`]. Its `f64` instance, one network at a
//! time ([`simulate`]), is the reference; [`run_batch`] packs networks of one shape (robot
//! count, law, integrator, error wrapping, pulses or not) into the lanes of `F64x2`, `F64x4` or
//! `F64x8` ([`Isa`]) and steps each pack as one. A lane's row equals the reference's bit for bit
//! (`tests/simd.rs`): the lane types apply exactly the `f64` operations, and per-lane events (a
//! lane turning singular or diverged, a pulse, the metric window, a rejected adaptive step) are
//! masks, never branches that break the pack.
//!
//! Fixed-step runs read the desired trajectory from one [`DesiredTable`] per robot, circle and
//! stepping that at least two networks of the batch share, filled block by block so that its
//! memory stays bounded however long the run; a network that shares it with no other computes
//! its own, in its pack.

pub(crate) mod adaptive;
mod data;
mod fixed;
mod isa;
pub(crate) mod plant;
mod table;

pub use data::{Observer, PackData, Sample};
pub use isa::{Isa, IsaError};
pub use table::{DesiredTable, TableKey};

use crate::model::{Law, Method, Network, Pack};
use crate::physics::metrics::Metrics;
use crate::real::{F64x2, F64x4, F64x8, Real};
use data::{Observe, Unobserved};
use fixed::Desireds;
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;
use std::collections::BTreeMap;
use table::LaneTables;

/// Networks of more robots than this are stepped one per pack: a pack holds `N x N` coupling
/// matrices per lane, and past this size they no longer fit the caches.
pub const MAX_LANED_ROBOTS: usize = 128;

/// Desired-table entries kept at once across a batch (bytes): bounds the block of steps.
const TABLE_BUDGET: usize = 32 << 20;

/// Runs one network to the end (or to its failure) with the `f64` reference and returns its
/// metrics.
pub fn simulate(net: &Network) -> Metrics {
    run_one(net, &mut Unobserved)
}

/// [`simulate`], calling `observe` at every metric sample (for traces).
pub fn simulate_observed(net: &Network, observe: &mut dyn FnMut(&Sample)) -> Metrics {
    run_one(net, &mut Observe(observe))
}

fn run_one<O: Observer<f64>>(net: &Network, observe: &mut O) -> Metrics {
    let pack = Pack::<f64>::new(&[net]);
    let mut data = PackData::new(&pack);
    if pack.method.is_adaptive() {
        adaptive::run(&pack, &mut data, observe);
    } else {
        fixed::advance(
            &pack,
            &mut data,
            &Desireds::Computed,
            0,
            pack.steps[0],
            observe,
        );
        fixed::finish(&pack, &mut data);
    }
    data.rows(&pack).remove(0)
}

/// Runs every network of a batch on the current rayon pool with the widest instruction set
/// this CPU has; results in input order.
pub fn run_batch(nets: &[Network]) -> Vec<Metrics> {
    run_batch_with(nets, Isa::widest())
}

/// [`run_batch`] with the instruction set `isa`, which this CPU must have.
///
/// # Panics
/// If the CPU cannot run `isa` ([`Isa::is_available`]).
pub fn run_batch_with(nets: &[Network], isa: Isa) -> Vec<Metrics> {
    assert!(isa.is_available(), "this CPU cannot run {isa}");
    match isa {
        Isa::Scalar => run_laned(nets, &kernels::scalar::KERNELS),
        #[cfg(target_arch = "x86_64")]
        Isa::Sse2 => run_laned(nets, &kernels::sse2::KERNELS),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => run_laned(nets, &kernels::avx2::KERNELS),
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => run_laned(nets, &kernels::avx512::KERNELS),
        #[cfg(target_arch = "aarch64")]
        Isa::Neon => run_laned(nets, &kernels::neon::KERNELS),
        #[allow(unreachable_patterns)]
        _ => unreachable!("checked by is_available"),
    }
}

/// A pack's step kernels, compiled for one instruction set.
struct Kernels<R: Real> {
    /// Fixed-step run, steps `k0..k1`.
    fixed: unsafe fn(&Pack<R>, &mut PackData<R>, &Desireds, u64, u64),
    /// The whole adaptive run.
    adaptive: unsafe fn(&Pack<R>, &mut PackData<R>),
    /// Desired-table entries of steps `k0..k1`.
    fill: unsafe fn(&mut DesiredTable, u64, u64),
}

mod kernels {
    //! The kernels for each instruction set. Calling one is `unsafe` where it is compiled for
    //! instructions the baseline lacks: [`super::run_batch_with`] only calls those whose
    //! [`super::Isa`] the CPU has.

    use super::*;

    macro_rules! kernels {
        ($module:ident, $R:ty $(, $features:literal)?) => {
            pub mod $module {
                use super::*;

                $(#[target_feature(enable = $features)])?
                fn fixed(pack: &Pack<$R>, data: &mut PackData<$R>, des: &Desireds, k0: u64, k1: u64) {
                    fixed::advance(pack, data, des, k0, k1, &mut Unobserved)
                }
                $(#[target_feature(enable = $features)])?
                fn adaptive(pack: &Pack<$R>, data: &mut PackData<$R>) {
                    adaptive::run(pack, data, &mut Unobserved)
                }
                $(#[target_feature(enable = $features)])?
                fn fill(table: &mut DesiredTable, k0: u64, k1: u64) {
                    table.fill::<$R>(k0, k1)
                }

                pub static KERNELS: Kernels<$R> = Kernels { fixed, adaptive, fill };
            }
        };
    }

    kernels!(scalar, f64);
    #[cfg(target_arch = "x86_64")]
    kernels!(sse2, F64x2);
    #[cfg(target_arch = "x86_64")]
    kernels!(avx2, F64x4, "avx2,fma,bmi1,bmi2,lzcnt,popcnt");
    #[cfg(target_arch = "x86_64")]
    kernels!(
        avx512,
        F64x8,
        "avx512f,avx512dq,avx512bw,avx512vl,avx2,fma,bmi1,bmi2,lzcnt,popcnt"
    );
    #[cfg(target_arch = "aarch64")]
    kernels!(neon, F64x2);
}

/// What the networks of one pack must share.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Shape {
    laned: bool,
    robots: usize,
    law: Law,
    method: Method,
    wrap: bool,
    pulses: bool,
    /// The plant mode's control period and delay (steps, periods).
    plant: Option<(u64, usize)>,
}

impl Shape {
    fn of(net: &Network) -> Shape {
        Shape {
            laned: net.robots() <= MAX_LANED_ROBOTS,
            robots: net.robots(),
            law: net.law,
            method: net.stepping.method,
            wrap: net.wrap_errors,
            pulses: !net.disturbances.is_empty(),
            plant: net.plant.as_ref().map(|p| (p.control_steps, p.delay)),
        }
    }
}

/// One pack that keeps its data from block to block, the networks of its lanes and the
/// tables they read.
struct Slot<R: Real> {
    pack: Pack<R>,
    data: PackData<R>,
    members: Vec<usize>,
    tables: Option<Vec<usize>>,
}

impl<R: Real> Slot<R> {
    fn new(nets: &[Network], members: Vec<usize>, table_of: &[Option<usize>]) -> Self {
        let refs: Vec<&Network> = members.iter().map(|&i| &nets[i]).collect();
        let pack = Pack::new(&refs);
        let data = PackData::new(&pack);
        let tables = lane_table_indices(&members, table_of, R::LANES);
        Slot {
            pack,
            data,
            members,
            tables,
        }
    }

    fn advance(&mut self, kernels: &Kernels<R>, tables: &[DesiredTable], k0: u64, k1: u64) {
        let source = desireds(self.tables.as_deref(), tables);
        // SAFETY: `kernels` is the set of an instruction set the CPU has (run_batch_with).
        unsafe { (kernels.fixed)(&self.pack, &mut self.data, &source, k0, k1) };
    }

    /// Ends the run (the whole adaptive run, or the fixed-step run's last lanes).
    fn finish(mut self, kernels: &Kernels<R>) -> (Vec<usize>, Vec<Metrics>) {
        if self.pack.method.is_adaptive() {
            // SAFETY: as in Slot::advance.
            unsafe { (kernels.adaptive)(&self.pack, &mut self.data) };
        } else {
            fixed::finish(&self.pack, &mut self.data);
        }
        let rows = self.data.rows(&self.pack);
        (self.members, rows)
    }
}

/// The networks of `nets`, grouped by shape, in packs of `R::LANES` (one for networks of more
/// than [`MAX_LANED_ROBOTS`] robots), stepped with `kernels`.
fn run_laned<R: Real>(nets: &[Network], kernels: &Kernels<R>) -> Vec<Metrics> {
    let scalar = &kernels::scalar::KERNELS;
    // Tables for the (robot, circle, stepping) keys that two or more fixed-step networks share.
    let keys: Vec<Option<TableKey>> = nets
        .iter()
        .map(|n| (!n.stepping.method.is_adaptive()).then(|| TableKey::of(n)))
        .collect();
    let mut count: HashMap<&TableKey, (usize, usize)> = HashMap::default();
    for (i, k) in keys.iter().enumerate() {
        if let Some(k) = k {
            count.entry(k).or_insert((i, 0)).1 += 1;
        }
    }
    let mut shared: Vec<(usize, &TableKey)> = count
        .iter()
        .filter(|(_, &(_, c))| c >= 2)
        .map(|(&k, &(first, _))| (first, k))
        .collect();
    shared.sort_by_key(|&(first, _)| first);
    let index: HashMap<&TableKey, usize> = shared
        .iter()
        .enumerate()
        .map(|(t, &(_, k))| (k, t))
        .collect();
    let mut tables: Vec<DesiredTable> = shared
        .par_iter()
        .map(|&(first, _)| DesiredTable::new(&nets[first]))
        .collect();
    let table_of: Vec<Option<usize>> = keys
        .iter()
        .map(|k| k.as_ref().and_then(|k| index.get(k).copied()))
        .collect();

    // Packs: by shape, then by table and length, so that a pack's lanes read one table and
    // end together.
    let mut groups: BTreeMap<Shape, Vec<usize>> = BTreeMap::new();
    for (i, n) in nets.iter().enumerate() {
        groups.entry(Shape::of(n)).or_default().push(i);
    }
    let mut laned: Vec<Vec<usize>> = Vec::new();
    let mut single: Vec<Vec<usize>> = Vec::new();
    for (shape, mut members) in groups {
        members.sort_by_key(|&i| (table_of[i], nets[i].stepping.fixed_steps(), i));
        if shape.laned && R::LANES > 1 {
            laned.extend(members.chunks(R::LANES).map(<[usize]>::to_vec));
        } else {
            single.extend(members.into_iter().map(|i| vec![i]));
        }
    }
    // Fixed-step runs take at most `max_steps`; the tables hold a block of steps at once.
    let max_steps = nets
        .iter()
        .filter(|n| !n.stepping.method.is_adaptive())
        .map(|n| n.stepping.fixed_steps() as u64)
        .max()
        .unwrap_or(0);
    let per_step: usize = tables.iter().map(|t| t.per_step()).sum();
    let block =
        (TABLE_BUDGET / (per_step * std::mem::size_of::<table::Entry>()).max(1)).max(16) as u64;
    let mut rows: Vec<Option<Metrics>> = vec![None; nets.len()];
    let mut put = |results: Vec<(Vec<usize>, Vec<Metrics>)>| {
        for (members, metrics) in results {
            for (i, m) in members.into_iter().zip(metrics) {
                rows[i] = Some(m);
            }
        }
    };
    if max_steps <= block {
        // One block holds every step: each pack runs from start to end in one task, on data
        // that the thread's next pack reuses.
        // SAFETY: as in Slot::advance.
        tables
            .par_iter_mut()
            .for_each(|t| unsafe { (kernels.fill)(t, 0, max_steps) });
        let tables = &tables;
        put(laned
            .into_par_iter()
            .map_init(
                || None,
                |scratch, m| run_through(nets, m, &table_of, tables, kernels, scratch),
            )
            .collect());
        put(single
            .into_par_iter()
            .map_init(
                || None,
                |scratch, m| run_through(nets, m, &table_of, tables, scalar, scratch),
            )
            .collect());
    } else {
        // Fixed-step packs advance block by block: the tables are filled for a block of
        // steps, then every pack takes those steps.
        let mut wide: Vec<Slot<R>> = laned
            .into_par_iter()
            .map(|m| Slot::new(nets, m, &table_of))
            .collect();
        let mut narrow: Vec<Slot<f64>> = single
            .into_par_iter()
            .map(|m| Slot::new(nets, m, &table_of))
            .collect();
        let mut k0 = 0;
        while k0 < max_steps {
            let k1 = (k0 + block).min(max_steps);
            // SAFETY: as in Slot::advance.
            tables
                .par_iter_mut()
                .for_each(|t| unsafe { (kernels.fill)(t, k0, k1) });
            wide.par_iter_mut()
                .filter(|s| !s.pack.method.is_adaptive())
                .for_each(|s| s.advance(kernels, &tables, k0, k1));
            narrow
                .par_iter_mut()
                .filter(|s| !s.pack.method.is_adaptive())
                .for_each(|s| s.advance(scalar, &tables, k0, k1));
            k0 = k1;
        }
        put(wide.into_par_iter().map(|s| s.finish(kernels)).collect());
        put(narrow.into_par_iter().map(|s| s.finish(scalar)).collect());
    }
    rows.into_iter()
        .map(|r| r.expect("every network is in one pack"))
        .collect()
}

/// The networks `members` as one pack, run from start to end; `scratch` is a previous pack's
/// data, reused where it has the room.
fn run_through<R: Real>(
    nets: &[Network],
    members: Vec<usize>,
    table_of: &[Option<usize>],
    tables: &[DesiredTable],
    kernels: &Kernels<R>,
    scratch: &mut Option<PackData<R>>,
) -> (Vec<usize>, Vec<Metrics>) {
    let refs: Vec<&Network> = members.iter().map(|&i| &nets[i]).collect();
    let pack = Pack::new(&refs);
    let data = match scratch {
        Some(d) => {
            d.reset(&pack);
            d
        }
        None => scratch.insert(PackData::new(&pack)),
    };
    // SAFETY: as in Slot::advance.
    unsafe {
        if pack.method.is_adaptive() {
            (kernels.adaptive)(&pack, data);
        } else {
            let idx = lane_table_indices(&members, table_of, R::LANES);
            let source = desireds(idx.as_deref(), tables);
            let steps = pack.steps.iter().copied().max().unwrap_or(0);
            (kernels.fixed)(&pack, data, &source, 0, steps);
            fixed::finish(&pack, data);
        }
    }
    let rows = data.rows(&pack);
    (members, rows)
}

/// The indices of the tables the lanes of a pack of `members` read, when all of them have one
/// (padding lanes read lane 0's).
fn lane_table_indices(
    members: &[usize],
    table_of: &[Option<usize>],
    lanes: usize,
) -> Option<Vec<usize>> {
    let mut idx = members
        .iter()
        .map(|&i| table_of[i])
        .collect::<Option<Vec<usize>>>()?;
    idx.resize(lanes, idx[0]);
    Some(idx)
}

/// Where a pack whose lanes read the tables `idx` (or compute their own) finds its desired
/// states.
fn desireds<'a>(idx: Option<&[usize]>, tables: &'a [DesiredTable]) -> Desireds<'a> {
    match idx {
        Some(idx) => Desireds::Tables(LaneTables::new(idx.iter().map(|&t| &tables[t]).collect())),
        None => Desireds::Computed,
    }
}

/// The `f64` reference's closed loop of one network at any state, outside a run: what
/// `syncsweep check` and the tests compare other implementations with.
pub struct Reference {
    pack: Pack<f64>,
    /// The exact mode's `pid` integrals (rad s; empty for every other network): 0 unless set
    /// by [`Reference::set_integrals`].
    z: Vec<crate::real::Vec2<f64>>,
    work: crate::physics::control::RhsWork<f64>,
    out: crate::physics::control::RhsOut<f64>,
    step: crate::physics::integrate::StepWork<f64>,
}

impl Reference {
    /// The reference for `net`.
    pub fn new(net: &Network) -> Self {
        let n = net.robots();
        let pack = Pack::new(&[net]);
        Reference {
            z: vec![crate::real::Vec2::zeros(); if pack.integrates { n } else { 0 }],
            pack,
            work: crate::physics::control::RhsWork::new(n),
            out: crate::physics::control::RhsOut::new(n),
            step: crate::physics::integrate::StepWork::new(n),
        }
    }

    /// The integrals the next evaluations and steps start from (rad s, one per robot), where
    /// the network has them (the exact mode of `pid`); ignored elsewhere.
    pub fn set_integrals(&mut self, z: &[crate::real::Vec2<f64>]) {
        let nz = self.z.len();
        self.z.copy_from_slice(&z[..nz]);
    }

    /// The integrals' rates at the last evaluation (rad; empty without integrals).
    pub fn integral_rates(&self) -> &[crate::real::Vec2<f64>] {
        &self.out.z_dot[..self.z.len()]
    }

    /// The integrals at the end of the last [`Reference::step`] (rad s; empty without).
    pub fn stepped_integrals(&self) -> &[crate::real::Vec2<f64>] {
        &self.step.z_new[..self.z.len()]
    }

    /// Evaluation `what` at time `t` (s), angles `q` (rad) and velocities `q_dot` (rad/s),
    /// pulses seen from `side`; `None` where a robot that had to be evaluated is singular or
    /// the desired point is out of reach.
    pub fn evaluate(
        &mut self,
        t: f64,
        side: crate::physics::disturbance::Side,
        q: &[crate::real::Vec2<f64>],
        q_dot: &[crate::real::Vec2<f64>],
        what: crate::physics::control::Evaluation,
    ) -> Option<&crate::physics::control::RhsOut<f64>> {
        let p = &self.pack;
        let (des, out_of_reach) = p.trajectory.desired(&p.robot, t);
        let singular = crate::physics::control::network_accelerations(
            p,
            t,
            side,
            &des,
            q,
            q_dot,
            &self.z,
            &mut self.work,
            &mut self.out,
            what,
        );
        (!(singular || out_of_reach)).then_some(&self.out)
    }

    /// One step of `h` (s) of the network's method from `(t, q, q_dot)` (and the integrals
    /// set, whose rates are `z_dot0`), whose acceleration is `q_ddot0`: the new angles and
    /// velocities, or `None` where a stage was singular.
    #[allow(clippy::type_complexity)]
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        q: &[crate::real::Vec2<f64>],
        q_dot: &[crate::real::Vec2<f64>],
        q_ddot0: &[crate::real::Vec2<f64>],
        z_dot0: &[crate::real::Vec2<f64>],
    ) -> Option<(&[crate::real::Vec2<f64>], &[crate::real::Vec2<f64>])> {
        let mut stages = adaptive::ComputedStages {
            pack: &self.pack,
            work: &mut self.work,
            out: &mut self.out,
            plant: None,
        };
        let singular = crate::physics::integrate::rk_step(
            crate::physics::integrate::tableau(self.pack.method),
            t,
            h,
            q,
            q_dot,
            (&self.z, &z_dot0[..self.z.len()]),
            q_ddot0,
            &mut self.step,
            &mut stages,
        );
        (!singular).then_some((&self.step.q_new[..], &self.step.qd_new[..]))
    }

    /// After a [`Reference::step`] of an adaptive method from `(t, q, q_dot)` with `h` (s): its
    /// error norm ([`crate::physics::integrate::error_norm`]), or `None` where the end state is
    /// singular.
    pub fn error_norm(
        &mut self,
        t: f64,
        h: f64,
        q: &[crate::real::Vec2<f64>],
        q_dot: &[crate::real::Vec2<f64>],
    ) -> Option<f64> {
        let p = &self.pack;
        let (des, out_of_reach) = p.trajectory.desired(&p.robot, t + h);
        let singular = crate::physics::control::network_accelerations(
            p,
            t + h,
            crate::physics::disturbance::Side::Right,
            &des,
            &self.step.q_new,
            &self.step.qd_new,
            &self.step.z_new[..self.z.len()],
            &mut self.work,
            &mut self.out,
            crate::physics::control::Evaluation::Sample,
        );
        if singular || out_of_reach {
            return None;
        }
        Some(crate::physics::integrate::error_norm(
            crate::physics::integrate::tableau(p.method),
            h,
            q,
            q_dot,
            &self.out.q_ddot,
            (&self.z, &self.out.z_dot[..self.z.len()], p.integral_weight),
            &self.step,
            p.rtol,
            p.atol,
        ))
    }
}
