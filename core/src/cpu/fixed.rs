//! The fixed-step run (`euler`, `ode3`, `rk4`) of a pack: every lane takes the same step `k`
//! at once, each with its own step length and end.

use super::data::{not_finite, too_fast, Observer, PackData};
use super::plant;
use super::table::LaneTables;
use crate::model::trajectory::Desired;
use crate::model::{Pack, PlantPack};
use crate::physics::control::{network_accelerations, Evaluation, RhsOut, RhsWork};
use crate::physics::disturbance::Side;
use crate::physics::integrate::{rk_step, tableau, Stages};
use crate::physics::metrics::Status;
use crate::real::{Mask, Real, Vec2};

/// Where a fixed-step run reads the desired state.
pub enum Desireds<'a> {
    /// From the tables shared by the batch, one per lane.
    Tables(LaneTables<'a>),
    /// Computed by the pack itself (its lanes' robots and circles are shared by no other
    /// network of the batch).
    Computed,
}

impl Desireds<'_> {
    /// The desired state of entry `j` of step `k` (see [`super::DesiredTable::entry`]),
    /// at time `t` (s), and the lanes where it is out of reach.
    #[inline(always)]
    pub(super) fn entry<R: Real>(
        &self,
        pack: &Pack<R>,
        k: u64,
        j: usize,
        t: R,
    ) -> (Desired<R>, R::Mask) {
        match self {
            Desireds::Tables(tables) => tables.entry(k, j),
            Desireds::Computed => pack.trajectory.desired(&pack.robot, t),
        }
    }

    #[inline(always)]
    pub(super) fn initial<R: Real>(&self, pack: &Pack<R>) -> (Desired<R>, R::Mask) {
        match self {
            Desireds::Tables(tables) => tables.initial(),
            Desireds::Computed => pack.trajectory.desired(&pack.robot, R::zero()),
        }
    }
}

/// Evaluates the closed loop in full at the data's state into `data.now` and stops the lanes
/// where that fails (singular, then not finite).
#[inline(always)]
pub(super) fn evaluate_now<R: Real>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    side: Side,
    des: &Desired<R>,
    out_of_reach: R::Mask,
) {
    let singular = network_accelerations(
        pack,
        data.t,
        side,
        des,
        &data.q,
        &data.q_dot,
        &data.z,
        &mut data.work,
        &mut data.now,
        Evaluation::Sample,
    );
    data.stop(singular | out_of_reach, Status::Singular);
    data.stop(not_finite_rhs(&data.now), Status::Diverged);
}

/// The lanes where an evaluation gave a value that is not finite.
#[inline(always)]
pub(super) fn not_finite_rhs<R: Real>(out: &RhsOut<R>) -> R::Mask {
    not_finite(&out.q_ddot) | not_finite(&out.tau) | not_finite(&out.p)
}

/// The metric sample, in the lanes of `lanes`, at the data's state, ending a step of `dt` (s).
#[inline(always)]
pub(super) fn take_sample<R: Real, O: Observer<R>>(
    data: &mut PackData<R>,
    dt: R,
    lanes: R::Mask,
    observe: &mut O,
) {
    data.metrics.sample(
        data.t,
        dt,
        &data.now.p,
        &data.now.p_des,
        &data.now.tau,
        lanes,
    );
    if lanes.any() {
        observe.sample(data);
    }
}

/// The state at `t = 0`: evaluated, checked and sampled (in the plant mode, after the first
/// control instant).
#[inline(always)]
pub(super) fn start<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    des: &Desired<R>,
    out_of_reach: R::Mask,
    observe: &mut O,
) {
    match &pack.plant {
        None => {
            data.commit_estimates(pack);
            evaluate_now(pack, data, Side::Right, des, out_of_reach);
        }
        Some(plant) => plant::instant(pack, plant, data, des, out_of_reach),
    }
    data.stop(
        too_fast(&data.q_dot, pack.metrics.speed_limit),
        Status::Diverged,
    );
    sample_step(pack, data, R::zero(), observe);
}

/// The metric sample at the data's state, ending a step of `dt` (s), in every running lane.
#[inline(always)]
fn sample_step<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    dt: R,
    observe: &mut O,
) {
    if let Some(plant) = &pack.plant {
        plant::count_saturated(plant, data, data.running);
    }
    take_sample(data, dt, data.running, observe);
}

/// Steps `k0..k1` of the run (the start first when `k0 == 0`), reading the desired state from
/// `desireds`. Lanes stop when they fail or have taken all their steps.
#[inline(always)]
pub(super) fn advance<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    desireds: &Desireds,
    k0: u64,
    k1: u64,
    observe: &mut O,
) {
    if k0 == 0 {
        let (des, out) = desireds.initial(pack);
        start(pack, data, &des, out, observe);
    }
    for k in k0..k1 {
        if !data.running.any() {
            break;
        }
        step(pack, data, desireds, k, observe);
    }
}

/// The inner stages of step `k`: the coupled loop's, its desired state from `desireds`; in
/// the plant mode each plant's under its held torque instead.
struct FixedStages<'a, 'd, R: Real> {
    pack: &'a Pack<R>,
    desireds: &'a Desireds<'d>,
    k: u64,
    work: &'a mut RhsWork<R>,
    out: &'a mut RhsOut<R>,
    /// The plant mode's plants and their held torques (N m).
    plant: Option<(&'a PlantPack<R>, &'a [Vec2<R>])>,
}

impl<R: Real> Stages<R> for FixedStages<'_, '_, R> {
    #[inline(always)]
    fn stage(
        &mut self,
        s: usize,
        t: R,
        side: Side,
        q: &[Vec2<R>],
        q_dot: &[Vec2<R>],
        z: &[Vec2<R>],
        q_ddot: &mut [Vec2<R>],
        z_dot: &mut [Vec2<R>],
    ) -> R::Mask {
        if let Some((plant, tau)) = self.plant {
            return plant::plant_accelerations(
                self.pack, plant, t, side, q, q_dot, tau, q_ddot, None, None,
            );
        }
        let (des, out_of_reach) = self.desireds.entry(self.pack, self.k, s - 1, t);
        inner_stage(
            self.pack,
            t,
            side,
            (&des, out_of_reach),
            (q, q_dot, z),
            self.work,
            self.out,
            (q_ddot, z_dot),
        )
    }
}

/// An inner stage of a step at state `(q, q_dot, z)`, given the desired state at `t` and the
/// lanes where it is out of reach: writes the accelerations into `q_ddot` and the integrals'
/// rates into `z_dot`, and returns the lanes that failed.
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
#[inline(always)]
pub(super) fn inner_stage<R: Real>(
    pack: &Pack<R>,
    t: R,
    side: Side,
    (des, out_of_reach): (&Desired<R>, R::Mask),
    (q, q_dot, z): (&[Vec2<R>], &[Vec2<R>], &[Vec2<R>]),
    work: &mut RhsWork<R>,
    out: &mut RhsOut<R>,
    (q_ddot, z_dot): (&mut [Vec2<R>], &mut [Vec2<R>]),
) -> R::Mask {
    let singular = network_accelerations(
        pack,
        t,
        side,
        des,
        q,
        q_dot,
        z,
        work,
        out,
        Evaluation::Stage,
    );
    q_ddot.copy_from_slice(&out.q_ddot);
    z_dot.copy_from_slice(&out.z_dot[..z.len()]);
    singular | out_of_reach
}

/// Stops, `ok`, the lanes that have taken all their steps before step `k`; whether any lane
/// still runs.
#[inline(always)]
fn finish_lanes<R: Real>(pack: &Pack<R>, data: &mut PackData<R>, k: u64) -> bool {
    let finished = R::Mask::from_fn(|i| k >= pack.steps[i]);
    if (finished & data.running).any() {
        for i in 0..R::LANES {
            if finished.lane(i) && data.running.lane(i) {
                data.steps[i] = pack.steps[i];
            }
        }
        data.stop(finished, Status::Ok);
    }
    data.running.any()
}

/// Step `k` of every running lane.
#[inline(always)]
fn step<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    desireds: &Desireds,
    k: u64,
    observe: &mut O,
) {
    if !finish_lanes(pack, data, k) {
        return;
    }
    let tab = tableau(pack.method);
    let last = R::Mask::from_fn(|i| k + 1 == pack.steps[i]);
    let h = R::select(last, pack.last_dt, pack.dt);
    // Times from the step index, not by accumulation, so that rows agree across engines.
    let t_new = R::select(last, pack.duration, R::splat((k + 1) as f64) * pack.dt);
    let mut stages = FixedStages {
        pack,
        desireds,
        k,
        work: &mut data.work,
        out: &mut data.stage_out,
        plant: pack.plant.as_ref().map(|p| {
            let pd = data.plant.as_ref().expect("plant data in the plant mode");
            (p, &pd.tau[..])
        }),
    };
    let nz = data.z.len();
    let singular = rk_step(
        tab,
        data.t,
        h,
        &data.q,
        &data.q_dot,
        (&data.z, &data.now.z_dot[..nz]),
        &data.now.q_ddot,
        &mut data.step,
        &mut stages,
    );
    let running_before = data.running;
    data.stop(singular, Status::Singular);
    let st = &data.step;
    let bad = not_finite(&st.q_new)
        | not_finite(&st.qd_new)
        | not_finite(&st.z_new[..nz])
        | too_fast(&st.qd_new, pack.metrics.speed_limit);
    data.stop(bad, Status::Diverged);
    std::mem::swap(&mut data.q, &mut data.step.q_new);
    std::mem::swap(&mut data.q_dot, &mut data.step.qd_new);
    data.z.copy_from_slice(&data.step.z_new[..nz]);
    data.commit_estimates(pack);
    data.t = t_new;
    let (des, out_of_reach) = desireds.entry(pack, k, tab.b.len() - 1, t_new);
    match &pack.plant {
        None => evaluate_now(pack, data, Side::Right, &des, out_of_reach),
        Some(plant) => plant::end_step(pack, plant, data, k, &des, out_of_reach),
    }
    // Lanes that stopped during this step took k steps; the others have taken k + 1.
    for i in 0..R::LANES {
        if running_before.lane(i) {
            data.steps[i] = if data.running.lane(i) { k + 1 } else { k };
        }
    }
    sample_step(pack, data, h, observe);
}

/// Stops the lanes still running after the last step, `ok`.
pub(super) fn finish<R: Real>(pack: &Pack<R>, data: &mut PackData<R>) {
    for i in 0..R::LANES {
        if data.running.lane(i) {
            data.steps[i] = pack.steps[i];
        }
    }
    data.stop(R::Mask::splat(true), Status::Ok);
}
