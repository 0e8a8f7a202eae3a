//! The adaptive run (`dopri5`) of a pack: every lane keeps its own time, step size, error and
//! accept/reject decision, and stops on its own pulse edges; a lane that waits (its step was
//! rejected, or it has finished) is masked while the others move.

use super::data::{not_finite, too_fast, Observer, PackData};
use super::fixed::{inner_stage, not_finite_rhs, start, take_sample};
use crate::model::Pack;
use crate::physics::control::{network_accelerations, Evaluation, RhsOut, RhsWork};
use crate::physics::disturbance::{Side, EDGE_TOL};
use crate::physics::integrate::{
    dopri5_error, next_step, rk_step, Stages, CONTROLLER, DOPRI5, H_MIN_FRACTION, MAX_REJECTED,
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

/// The inner stages of a pack that computes its desired state itself, at each lane's time.
pub(crate) struct ComputedStages<'a, R: Real> {
    pub(crate) pack: &'a Pack<R>,
    pub(crate) work: &'a mut RhsWork<R>,
    pub(crate) out: &'a mut RhsOut<R>,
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
        q_ddot: &mut [Vec2<R>],
    ) -> R::Mask {
        let p = self.pack;
        let (des, out_of_reach) = p.trajectory.desired(&p.robot, t);
        inner_stage(
            p,
            t,
            side,
            (&des, out_of_reach),
            q,
            q_dot,
            self.work,
            self.out,
            q_ddot,
        )
    }
}

/// Runs every lane of the pack to its end (or its failure).
#[inline(always)]
pub(super) fn run<R: Real, O: Observer<R>>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    observe: &mut O,
) {
    let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, data.t);
    start(pack, data, &des, out_of_reach, observe);
    let edges: Vec<Vec<f64>> = (0..R::LANES).map(|i| lane_edges(pack, i)).collect();
    let mut h = pack.dt.min(pack.duration);
    let h_min = pack.duration.max(R::splat(1.0)) * H_MIN_FRACTION;
    let mut rejected = vec![0u32; R::LANES];
    loop {
        data.stop(data.t.ge(pack.duration - EDGE_TOL), Status::Ok);
        if !data.running.any() {
            return;
        }
        let t = data.t;
        // The step each lane tries, shortened to land on its next pulse edge.
        let mut h_try = h.min(pack.dt).min(pack.duration - t);
        let on_edge = R::Mask::from_fn(|i| {
            let (ti, hi) = (t.lane(i), h_try.lane(i));
            match edges[i].iter().find(|&&e| e > ti + EDGE_TOL) {
                Some(&e) if ti + hi >= e - EDGE_TOL => {
                    h_try.set_lane(i, e - ti);
                    true
                }
                _ => false,
            }
        });
        let mut stages = ComputedStages {
            pack,
            work: &mut data.work,
            out: &mut data.stage_out,
        };
        let singular = rk_step(
            &DOPRI5,
            t,
            h_try,
            &data.q,
            &data.q_dot,
            &data.now.q_ddot,
            &mut data.step,
            &mut stages,
        );
        data.stop(singular, Status::Singular);
        let t_end = R::select(
            (t + h_try).ge(pack.duration - EDGE_TOL),
            pack.duration,
            t + h_try,
        );
        let singular = end_evaluation(pack, data, t_end, on_edge);
        data.stop(singular, Status::Singular);
        let err = dopri5_error(
            h_try,
            &data.q,
            &data.q_dot,
            &data.end_out.q_ddot,
            &data.step,
            pack.rtol,
            pack.atol,
        );

        // Rejected lanes shrink their step and try again.
        let reject = !err.le(R::splat(1.0)) & data.running;
        let shrunk = R::select(
            err.is_finite(),
            next_step(h_try, err, 5),
            h_try * CONTROLLER.min_ratio,
        );
        let gave_up = R::Mask::from_fn(|i| {
            if !reject.lane(i) {
                rejected[i] = 0;
                return false;
            }
            rejected[i] += 1;
            rejected[i] > MAX_REJECTED || shrunk.lane(i) < h_min.lane(i)
        });
        data.stop(gave_up, Status::Diverged);
        let accept = !reject & data.running;
        let bad = not_finite(&data.step.q_new)
            | not_finite(&data.step.qd_new)
            | too_fast(&data.step.qd_new, pack.metrics.speed_limit);
        data.stop(accept & bad, Status::Diverged);
        let accept = accept & data.running;
        h = R::select(
            accept,
            next_step(h_try, err, 5),
            R::select(reject, shrunk, h),
        );
        if !accept.any() {
            continue;
        }

        merge(&mut data.q, &data.step.q_new, accept);
        merge(&mut data.q_dot, &data.step.qd_new, accept);
        data.t = R::select(accept, t_end, data.t);
        // The end evaluation is the new state's (first same as last), except on a pulse edge,
        // where it saw the pulse from the left: there the state is evaluated again.
        let fsal = accept & !on_edge;
        merge_rhs(&mut data.now, &data.end_out, fsal);
        data.stop(
            fsal & (not_finite(&data.now.q_ddot) | not_finite(&data.now.tau)),
            Status::Diverged,
        );
        let fresh = accept & on_edge;
        if fresh.any() {
            let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, data.t);
            let singular = network_accelerations(
                pack,
                data.t,
                Side::Right,
                &des,
                &data.q,
                &data.q_dot,
                &mut data.work,
                &mut data.stage_out,
                Evaluation::Sample,
            );
            merge_rhs(&mut data.now, &data.stage_out, fresh);
            data.stop(fresh & (singular | out_of_reach), Status::Singular);
            data.stop(fresh & not_finite_rhs(&data.now), Status::Diverged);
        }
        let stepped = accept & data.running;
        for i in 0..R::LANES {
            if stepped.lane(i) {
                data.steps[i] += 1;
            }
        }
        take_sample(data, h_try, stepped, observe);
    }
}

/// The full evaluation at the end of the trial step into `data.end_out`; returns the singular
/// lanes. Lanes landing on a pulse edge see it from the left, the others from the right.
#[inline(always)]
fn end_evaluation<R: Real>(
    pack: &Pack<R>,
    data: &mut PackData<R>,
    t_end: R,
    on_edge: R::Mask,
) -> R::Mask {
    let (des, out_of_reach) = pack.trajectory.desired(&pack.robot, t_end);
    let mut singular = out_of_reach;
    for (side, lanes) in [(Side::Right, !on_edge), (Side::Left, on_edge)] {
        if !(lanes & data.running).any() {
            continue;
        }
        let sing = network_accelerations(
            pack,
            t_end,
            side,
            &des,
            &data.step.q_new,
            &data.step.qd_new,
            &mut data.work,
            &mut data.stage_out,
            Evaluation::Sample,
        );
        singular |= sing & lanes;
        merge_rhs(&mut data.end_out, &data.stage_out, lanes);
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
    merge(&mut dst.tau, &src.tau, lanes);
    merge(&mut dst.p, &src.p, lanes);
    dst.p_des = Vec2::select(lanes, src.p_des, dst.p_des);
}
