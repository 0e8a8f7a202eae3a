//! The plant mode's fixed-step run (MODEL.md 9): each robot's own plant moves under the
//! torque its sampled controller holds, and the controller, at every `n`-th step end, reads
//! the measured state, estimates the neighbours' accelerations and solves its own row of the
//! coupling loop.
//!
//! Between control instants the robots are independent: a stage is one plant evaluation per
//! robot, `D_p q_ddot = sat(tau) + tau_ext - tau_f - C_p q_dot - G_p`, with no coupling loop.

use super::data::{not_finite, Kinematics, PackData, PlantData};
use crate::model::robot::dynamics::{
    assembled_pose_of, chain_rates, dynamics_with_rates, reduced_dynamics_of,
};
use crate::model::trajectory::Desired;
use crate::model::{Law, Pack, PlantPack};
use crate::physics::control::{error_row, pd_feedback, RhsOut};
use crate::physics::disturbance::{disturbance_force, Side};
use crate::physics::estimate::{payload_regressor, payload_update};
use crate::physics::metrics::Status;
use crate::physics::sensing::{measure, quantise, Measured};
use crate::real::{Mask, Real, Vec2};

/// The plants' accelerations at `(t, q, q_dot)` under the applied torques `tau`, pulses seen
/// from `side`; with `p`, also the end effectors. Returns the singular lanes. A step's inner
/// stage is this with no end effectors (between control instants the robots are independent).
/// With `known`, the robots' kinematics at this state (the control instant's, see
/// `PlantPack::shares_kinematics`) are taken from it.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn plant_accelerations<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    t: R,
    side: Side,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    tau: &[Vec2<R>],
    q_ddot: &mut [Vec2<R>],
    mut p: Option<&mut [Vec2<R>]>,
    known: Option<&[Kinematics<R>]>,
) -> R::Mask {
    let tol = pack.metrics.singular_tol;
    let mut singular = R::Mask::splat(false);
    for i in 0..q.len() {
        let (dy, sing) = match known {
            Some(k) => {
                let (pose, rates, sing) = &k[i];
                (
                    dynamics_with_rates(&plant.inertia[i], pose, &q_dot[i], rates),
                    *sing,
                )
            }
            None => reduced_dynamics_of(&plant.robots[i], &plant.inertia[i], &q[i], &q_dot[i], tol),
        };
        singular |= sing;
        let mut rhs = tau[i] - plant.friction[i].torque(&q_dot[i]) - dy.c_q_dot - dy.g;
        if pack.pulses.iter().any(|p| p.robot == i) {
            let (force, _) = disturbance_force(&pack.pulses, i, t, side);
            rhs += dy.jp.transpose() * force;
        }
        q_ddot[i] = dy.d.solve(rhs);
        if let Some(p) = p.as_deref_mut() {
            p[i] = dy.pose.p;
        }
    }
    singular
}

/// Control instant `m` at the data's state: measures, estimates, and sets every robot's held
/// torque from its own row of the loop (MODEL.md 9). Stops the lanes where the model is
/// singular at a measured state. Returns whether it left the robots' kinematics at the state
/// in `PlantData::kinematics` (`PlantPack::shares_kinematics`).
#[inline(always)]
fn control<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    data: &mut PackData<R>,
    des: &Desired<R>,
) -> bool {
    let n = pack.robots;
    let pd = data.plant.as_mut().expect("plant data in the plant mode");
    let m = pd.instants;
    let slots = plant.delay as u64 + 1;
    let (prev_slot, now_slot) = (((m + slots - 1) % slots) as usize, (m % slots) as usize);
    let (noisy, seeds) = (plant.noisy, &plant.seeds[..]);
    let inv_ts = R::splat(1.0) / plant.ts;
    #[allow(clippy::needless_range_loop)] // i is the robot, an argument of measure
    for i in 0..n {
        // The last instant's velocity, read before this instant's is written (with no delay
        // both are one slot).
        let prev = pd.history[prev_slot].q_dot[i];
        let now = &mut pd.history[now_slot];
        let q = measure(
            noisy,
            seeds,
            data.q[i],
            plant.sigma_q,
            i,
            Measured::Angle,
            m,
        );
        now.q[i] = q.map(|x| quantise(x, plant.delta_q));
        now.q_dot[i] = measure(
            noisy,
            seeds,
            data.q_dot[i],
            plant.sigma_qd,
            i,
            Measured::Velocity,
            m,
        );
        now.a[i] = if m == 0 {
            Vec2::zeros()
        } else {
            (now.q_dot[i] - prev) * inv_ts
        };
    }
    // The measurements are read while the controller's own state is written: borrowed field
    // by field, not copied.
    let PlantData {
        history,
        initial,
        z: pd_z,
        m_hat: pd_m_hat,
        tau_cmd: pd_tau_cmd,
        tau: pd_tau,
        instants,
        kinematics,
    } = pd;
    let own = &history[now_slot];
    let seen = if m >= plant.delay as u64 {
        &history[((m - plant.delay as u64) % slots) as usize]
    } else {
        &*initial
    };
    let tol = pack.metrics.singular_tol;
    let mut singular = R::Mask::splat(false);
    let c = &pack.coupling;
    let integrates = pack.law == Law::Pid;
    let adapts = pack.law == Law::Adaptive;
    let shares = plant.shares_kinematics;
    kinematics.clear();
    for i in 0..n {
        let (e, e_dot) = error_row(
            c,
            pack.wrap_errors,
            i,
            (own.q[i], own.q_dot[i]),
            &seen.q,
            &seen.q_dot,
            des,
        );
        let g = &pack.gains[i];
        let mut feedback = pd_feedback(g, &e, &e_dot);
        if integrates {
            feedback += g.ki.component_mul(pd_z[i]);
        }
        let mut acc = des.q_ddot * c.b[i] - feedback;
        for j in (0..n).filter(|&j| j != i) {
            acc += seen.a[j] * c.w(i, j);
        }
        let q_ddot = acc * c.m_own_inv[i];
        let (dy, sing) = if shares {
            // The measured state is the state, and the plant's lengths are the model's: the
            // plant's evaluation at it takes this pose and these rates.
            let (pose, sing) = assembled_pose_of(&pack.robot, &pack.inertia.links, &own.q[i], tol);
            let rates = chain_rates(&pack.robot, &pose, &own.q_dot[i]);
            kinematics.push((pose, rates, sing));
            (
                dynamics_with_rates(&pack.inertia, &pose, &own.q_dot[i], &rates),
                sing,
            )
        } else {
            reduced_dynamics_of(&pack.robot, &pack.inertia, &own.q[i], &own.q_dot[i], tol)
        };
        singular |= sing;
        let mut tau = dy.d * q_ddot + dy.c_q_dot + dy.g;
        if adapts {
            // Certainty equivalence: the torque of the instant carries the estimate it held,
            // which then moves with the measured state (MODEL.md 10.3).
            let m_hat = pd_m_hat[i];
            tau += payload_regressor(&dy, &q_ddot, pack.robot.g) * m_hat;
            let y = payload_regressor(&dy, &own.a[i], pack.robot.g);
            pd_m_hat[i] = payload_update(g, &dy, m_hat, &y, (&e, &e_dot), plant.ts);
        }
        let lim = plant.tau_max[i];
        pd_tau_cmd[i] = tau;
        // A torque that is not finite stays so (and stops the run as diverged).
        let sat = |x: R, l: R| R::select(x.is_finite(), x.max(-l).min(l), x);
        pd_tau[i] = Vec2::new(sat(tau.x, lim.x), sat(tau.y, lim.y));
        if integrates {
            // Conditional integration: the integral is held while the command saturates.
            let held = tau.x.abs().gt(lim.x) | tau.y.abs().gt(lim.y);
            let z = pd_z[i] + e * plant.ts;
            pd_z[i] = Vec2::new(
                R::select(held, pd_z[i].x, z.x),
                R::select(held, pd_z[i].y, z.y),
            );
        }
    }
    *instants += 1;
    if adapts {
        let err = (0..n).fold(R::zero(), |worst, i| {
            worst.max((pd_m_hat[i] - plant.payload[i]).abs())
        });
        // A lane singular at this instant keeps its last estimate's error, as the kernels do.
        data.metrics
            .payload_estimated(err, data.running & !singular);
    }
    data.stop(singular, Status::Singular);
    shares
}

/// The data's state evaluated into `data.now` under the held torque (the current sample and
/// the next step's first stage); stops the lanes that are singular or not finite there.
/// `known`: a control instant at this state left the robots' kinematics.
#[inline(always)]
fn evaluate_now<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    data: &mut PackData<R>,
    des: &Desired<R>,
    out_of_reach: R::Mask,
    known: bool,
) {
    let pd = data.plant.as_ref().expect("plant data in the plant mode");
    let singular = evaluate_into(
        pack,
        plant,
        pd,
        data.t,
        Side::Right,
        des,
        (&data.q, &data.q_dot),
        &mut data.now,
        known,
    );
    data.stop(singular | out_of_reach, Status::Singular);
    let bad = not_finite(&data.now.q_ddot) | not_finite(&data.now.tau) | not_finite(&data.now.p);
    data.stop(bad, Status::Diverged);
}

/// Counts, for the sample at the data's state in the lanes of `lanes`, the torque components
/// whose command exceeds the limit.
#[inline(always)]
pub(super) fn count_saturated<R: Real>(
    plant: &PlantPack<R>,
    data: &mut PackData<R>,
    lanes: R::Mask,
) {
    let pd = data.plant.as_ref().expect("plant data in the plant mode");
    let mut over = R::zero();
    for (t, lim) in pd.tau_cmd.iter().zip(&plant.tau_max) {
        over += R::select(t.x.abs().gt(lim.x), R::splat(1.0), R::zero());
        over += R::select(t.y.abs().gt(lim.y), R::splat(1.0), R::zero());
    }
    data.metrics.saturated(data.t, over, lanes);
}

/// A control instant at the data's state (the one at `t = 0` included), then the evaluation
/// under its torque. Every lane takes instant `m` together: an adaptive run has its lanes
/// wait at their own time of instant `m` until all are there.
#[inline(always)]
pub(super) fn instant<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    data: &mut PackData<R>,
    des: &Desired<R>,
    out_of_reach: R::Mask,
) {
    let known = control(pack, plant, data, des);
    evaluate_now(pack, plant, data, des, out_of_reach, known);
}

/// The time of each lane's next control instant (s): `m Ts` for the `m`-th.
#[inline(always)]
pub(super) fn next_instant<R: Real>(plant: &PlantPack<R>, data: &PackData<R>) -> R {
    let pd = data.plant.as_ref().expect("plant data in the plant mode");
    R::splat(pd.instants as f64) * plant.ts
}

/// The plants evaluated at `(t, q, q_dot)` under the held torques, pulses seen from `side`,
/// into `out` (accelerations, end effectors, applied torques, the desired point `des.p`);
/// returns the singular lanes. The plant mode's counterpart of a full
/// `network_accelerations`. `known`: the state is the last control instant's, whose
/// kinematics `pd` holds.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn evaluate_into<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    pd: &PlantData<R>,
    t: R,
    side: Side,
    des: &Desired<R>,
    (q, q_dot): (&[Vec2<R>], &[Vec2<R>]),
    out: &mut RhsOut<R>,
    known: bool,
) -> R::Mask {
    let singular = plant_accelerations(
        pack,
        plant,
        t,
        side,
        q,
        q_dot,
        &pd.tau,
        &mut out.q_ddot,
        Some(&mut out.p),
        known.then_some(&pd.kinematics[..]),
    );
    out.tau.copy_from_slice(&pd.tau);
    out.p_des = des.p;
    singular
}

/// The end of step `k` (`fixed::evaluate_now` for the plant mode): a control instant at every
/// `n`-th step end, then the evaluation under the held torque.
#[inline(always)]
pub(super) fn end_step<R: Real>(
    pack: &Pack<R>,
    plant: &PlantPack<R>,
    data: &mut PackData<R>,
    k: u64,
    des: &Desired<R>,
    out_of_reach: R::Mask,
) {
    let known = (k + 1).is_multiple_of(plant.control_steps) && control(pack, plant, data, des);
    evaluate_now(pack, plant, data, des, out_of_reach, known);
}
