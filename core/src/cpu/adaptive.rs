//! The adaptive run (an embedded pair, `Method::is_adaptive`, stepped by its tableau) of a
//! pack: every lane keeps its own time, step size, error and accept/reject decision, and stops
//! on its own pulse edges and, in the plant mode, control instants; a lane that waits (its
//! step was rejected, it stands on a control instant, or it has finished) is masked while the
//! others move.

use super::data::{not_finite, too_fast, Observer, PackData};
use super::fixed::{inner_stage, not_finite_rhs, start, take_sample};
use super::plant;
use crate::model::{Pack, PlantPack};
use crate::physics::control::{network_accelerations, Evaluation, RhsOut, RhsWork};
use crate::physics::disturbance::{Side, EDGE_TOL};
use crate::physics::integrate::{
    error_norm, next_step, rk_step, tableau, Stages, CONTROLLER, H_MIN_FRACTION, MAX_REJECTED,
};
use crate::physics::metrics::Status;
use crate::real::{Mask, Real, Vec2};

/// Every pulse edge of lane `i` after 0 and up to the end (s), sorted, without duplicates: the
/// breakpoints its steps must land on. An edge on the end counts: the last step then ends on
/// it like on any edge, its error estimate sees the pulse from the left (no jump inside the
/// step), and the final sample sees it from the right.
fn lane_edges<R: Real>(pack: &Pack<R>, i: usize) -> Vec<f64> {
    let duration = pack.duration.lane(i);
    let mut e: Vec<f64> = pack
        .pulses
        .iter()
        .flat_map(|p| [p.t0.lane(i), p.t1.lane(i)])
        .filter(|e| e.is_finite())
        .collect();
    e.sort_by(|a, b| a.total_cmp(b));
    e.dedup_by(|a, b| (*a - *b).abs() < EDGE_TOL);
    e.retain(|&e| e > EDGE_TOL && e < duration + EDGE_TOL);
    e
}

/// The inner stages of a pack that computes its desired state itself, at each lane's time; in
/// the plant mode each plant's under its held torque instead.
pub(crate) struct ComputedStages<'a, R: Real> {
    pub(crate) pack: &'a Pack<R>,
    pub(crate) work: &'a mut RhsWork<R>,
    pub(crate) out: &'a mut RhsOut<R>,
    /// The plant mode's plants and their held torques (N m).
    pub(crate) plant: Option<(&'a PlantPack<R>, &'a [Vec2<R>])>,
}

impl<R: Real> Stages<R> for ComputedStages<'_, R> {
    #[inline(always)]
    fn stage(
        &mut self,
        _: usize,
        t: R,
        side: Side,
        q: &[Vec2<R>],
        q_dot: &[Vec2<R>],
        z: &[Vec2<R>],
        q_ddot: &mut [Vec2<R>],
        z_dot: &mut [Vec2<R>],
    ) -> R::Mask {
        let p = self.pack;
        if let Some((plant, tau)) = self.plant {
            return plant::plant_accelerations(
                p, plant, t, side, q, q_dot, tau, q_ddot, None, None,
            );
        }
        let (des, out_of_reach) = p.trajectory.desired(&p.robot, t);
        inner_stage(
            p,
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

/// Which state an evaluation reads: the trial step's end or the data's state.
#[derive(Clone, Copy)]
enum At {
    Trial,
    Now,
}

/// The full evaluation at `t` seen from `side` into `data.stage_out`: the closed loop, or in
/// the plant mode the plants under their held torques. Returns the singular lanes.
#[inline(always)]
fn evaluate<R: Real>(pack: &Pack<R>, data: &mut PackData<R>, t: R, side: Side, at: At) -> R::Mask {
    let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, t);
    let nz = data.z.len();
    let (q, q_dot, z) = match at {
        At::Trial => (
            &data.step.q_new[..],
            &data.step.qd_new[..],
            &data.step.z_new[..nz],
        ),
        At::Now => (&data.q[..], &data.q_dot[..], &data.z[..]),
    };
    let singular = match (&pack.plant, &data.plant) {
        (Some(plant), Some(pd)) => plant::evaluate_into(
            pack,
            plant,
            pd,
            t,
            side,
            &des,
            (q, q_dot),
            &mut data.stage_out,
            false,
        ),
        _ => network_accelerations(
            pack,
            t,
            side,
            &des,
            q,
            q_dot,
            z,
            &mut data.work,
            &mut data.stage_out,
            Evaluation::Sample,
        ),
    };
    singular | out_of_reach
}

/// Runs every lane of the pack to its end (or its failure).
///
/// In the plant mode the control instants `m Ts` are breakpoints like pulse edges: a step
/// never crosses one, and the held torque changes only there. Every lane takes instant `m`
/// (its noise, its history slot) together, so a lane that lands on its instant waits, masked,
/// until every running lane has landed on its own; then the instant is taken, and the waiting
/// lanes' samples with it.
#[inline(always)]
pub(super) fn run<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    observe: &mut O,
) {
    let tab = tableau(pack.method);
    let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, data.t);
    start(pack, data, &des, out_of_reach, observe);
    let edges: Vec<Vec<f64>> = (0..R::LANES).map(|i| lane_edges(pack, i)).collect();
    let mut h = pack.dt.min(pack.duration);
    let h_min = pack.duration.max(R::splat(1.0)) * H_MIN_FRACTION;
    let mut rejected = vec![0u32; R::LANES];
    // The plant mode's lanes that stand on their next instant, and the steps that took them
    // there (s), whose samples wait for the instant.
    let mut waiting = R::Mask::splat(false);
    let mut waited_h = R::zero();
    loop {
        if let Some(plant) = &pack.plant {
            waiting &= data.running;
            if waiting.any() && !(data.running & !waiting).any() {
                let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, data.t);
                plant::instant(pack, plant, data, &des, out_of_reach);
                let sampled = waiting & data.running;
                plant::count_saturated(plant, data, sampled);
                take_sample(data, waited_h, sampled, observe);
                waiting = R::Mask::splat(false);
            }
        }
        data.stop(data.t.ge(pack.duration - EDGE_TOL) & !waiting, Status::Ok);
        if !data.running.any() {
            return;
        }
        let moving = data.running & !waiting;
        let t = data.t;
        let instant_at = match &pack.plant {
            Some(plant) => plant::next_instant(plant, data),
            None => R::splat(f64::INFINITY),
        };
        // The step each lane tries, shortened to land on its next breakpoint (a pulse edge or
        // a control instant).
        let mut h_try = h.min(pack.dt).min(pack.duration - t);
        let mut instant_lanes = [false; 16];
        let on_edge = R::Mask::from_fn(|i| {
            let (ti, hi) = (t.lane(i), h_try.lane(i));
            let edge = edges[i]
                .iter()
                .find(|&&e| e > ti + EDGE_TOL)
                .copied()
                .unwrap_or(f64::INFINITY);
            let inst = instant_at.lane(i);
            let b = edge.min(inst);
            if ti + hi < b - EDGE_TOL {
                return false;
            }
            h_try.set_lane(i, b - ti);
            instant_lanes[i] = (inst - b).abs() < EDGE_TOL;
            (edge - b).abs() < EDGE_TOL
        });
        let on_instant = R::Mask::from_fn(|i| instant_lanes[i]);
        let mut stages = ComputedStages {
            pack,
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
            t,
            h_try,
            &data.q,
            &data.q_dot,
            (&data.z, &data.now.z_dot[..nz]),
            &data.now.q_ddot,
            &mut data.step,
            &mut stages,
        );
        data.stop(singular & moving, Status::Singular);
        let t_end = R::select(on_instant, instant_at, t + h_try);
        let t_end = R::select(
            (t + h_try).ge(pack.duration - EDGE_TOL),
            pack.duration,
            t_end,
        );
        let singular = end_evaluation(pack, data, t_end, on_edge, moving);
        data.stop(singular & moving, Status::Singular);
        let err = error_norm(
            tab,
            h_try,
            &data.q,
            &data.q_dot,
            &data.end_out.q_ddot,
            (&data.z, &data.end_out.z_dot[..nz], pack.integral_weight),
            &data.step,
            pack.rtol,
            pack.atol,
        );

        // Rejected lanes shrink their step and try again.
        let moving = moving & data.running;
        let reject = !err.le(R::splat(1.0)) & moving;
        let shrunk = R::select(
            err.is_finite(),
            next_step(h_try, err, tab.order),
            h_try * CONTROLLER.min_ratio,
        );
        let gave_up = R::Mask::from_fn(|i| {
            if !reject.lane(i) {
                if moving.lane(i) {
                    rejected[i] = 0;
                }
                return false;
            }
            rejected[i] += 1;
            rejected[i] > MAX_REJECTED || shrunk.lane(i) < h_min.lane(i)
        });
        data.stop(gave_up, Status::Diverged);
        let accept = !reject & moving;
        let bad = not_finite(&data.step.q_new)
            | not_finite(&data.step.qd_new)
            | not_finite(&data.step.z_new[..nz])
            | too_fast(&data.step.qd_new, pack.metrics.speed_limit);
        data.stop(accept & bad, Status::Diverged);
        let accept = accept & data.running;
        h = R::select(
            accept,
            next_step(h_try, err, tab.order),
            R::select(reject, shrunk, h),
        );
        if !accept.any() {
            continue;
        }

        merge(&mut data.q, &data.step.q_new, accept);
        merge(&mut data.q_dot, &data.step.qd_new, accept);
        merge(&mut data.z, &data.step.z_new[..nz], accept);
        data.commit_estimates(pack);
        data.t = R::select(accept, t_end, data.t);
        // The end evaluation is the new state's, except on a breakpoint:
        // on a pulse edge it saw the pulse from the left, and there the state is evaluated
        // again; on a control instant the instant re-evaluates it under the new torque.
        let reused = accept & !on_edge & !on_instant;
        merge_rhs(&mut data.now, &data.end_out, reused);
        data.stop(
            reused & (not_finite(&data.now.q_ddot) | not_finite(&data.now.tau)),
            Status::Diverged,
        );
        let fresh = accept & on_edge & !on_instant;
        if fresh.any() {
            let singular = evaluate(pack, data, data.t, Side::Right, At::Now);
            merge_rhs(&mut data.now, &data.stage_out, fresh);
            data.stop(fresh & singular, Status::Singular);
            data.stop(fresh & not_finite_rhs(&data.now), Status::Diverged);
        }
        let stepped = accept & data.running;
        for i in 0..R::LANES {
            if stepped.lane(i) {
                data.steps[i] += 1;
            }
        }
        let arrived = stepped & on_instant;
        waiting |= arrived;
        waited_h = R::select(arrived, h_try, waited_h);
        let sampled = stepped & !on_instant;
        if let Some(plant) = &pack.plant {
            plant::count_saturated(plant, data, sampled);
        }
        take_sample(data, h_try, sampled, observe);
    }
}

/// The full evaluation at the end of the trial step into `data.end_out` in the lanes of
/// `lanes`; returns the singular lanes. Lanes landing on a pulse edge see it from the left,
/// the others from the right.
#[inline(always)]
fn end_evaluation<R: Real>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    t_end: R,
    on_edge: R::Mask,
    lanes: R::Mask,
) -> R::Mask {
    let mut singular = R::Mask::splat(false);
    for (side, these) in [(Side::Right, !on_edge), (Side::Left, on_edge)] {
        let these = these & lanes & data.running;
        if !these.any() {
            continue;
        }
        let sing = evaluate(pack, data, t_end, side, At::Trial);
        singular |= sing & these;
        merge_rhs(&mut data.end_out, &data.stage_out, these);
    }
    singular
}

/// `dst = src` in the lanes of `lanes`.
#[inline(always)]
fn merge<R: Real>(dst: &mut [Vec2<R>], src: &[Vec2<R>], lanes: R::Mask) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = Vec2::select(lanes, *s, *d);
    }
}

/// Every output of `src` into `dst` in the lanes of `lanes`.
#[inline(always)]
fn merge_rhs<R: Real>(dst: &mut RhsOut<R>, src: &RhsOut<R>, lanes: R::Mask) {
    merge(&mut dst.q_ddot, &src.q_ddot, lanes);
    merge(&mut dst.z_dot, &src.z_dot, lanes);
    merge(&mut dst.tau, &src.tau, lanes);
    merge(&mut dst.p, &src.p, lanes);
    dst.p_des = Vec2::select(lanes, src.p_des, dst.p_des);
}
