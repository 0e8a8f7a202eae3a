//! Control laws and the exact solution of the coupled accelerations (MODEL.md 4).
//!
//! Every robot's reference acceleration contains its neighbours' true accelerations, an
//! algebraic loop. With the plant equal to the controller's model it closes exactly: each law
//! gives every robot's error acceleration `e_ddot_i` from its own state, and then
//! `q_ddot = M^{-1} (e_ddot + b q_des_ddot)` per joint component.
//!
//! Generic over [`Real`]: one network for `f64`, one network per lane otherwise, over a
//! [`Pack`] of networks.

use crate::model::robot::dynamics::{reduced_dynamics_of, Dynamics};
use crate::model::trajectory::Desired;
use crate::model::{Gains, LaneCoupling, Law, Pack};
use crate::physics::dense::solve_augmented;
use crate::physics::disturbance::{disturbance_force, Side};
use crate::physics::estimate::{
    estimated_inertia, payload_rate, payload_regressor, projected_estimate, projected_rate,
};
use crate::real::{Mask, Mat2, Real, Vec2};
use std::f64::consts::PI;

/// `x` wrapped into `(-pi, pi]` (rad).
#[inline(always)]
pub fn wrap_angle<R: Real>(x: R) -> R {
    let y = x - ((x + PI) / (2.0 * PI)).floor() * (2.0 * PI);
    // floor puts +pi at -pi; the interval is closed at +pi.
    R::select(y.le(R::splat(-PI)), y + 2.0 * PI, y)
}

/// Errors `e = M q - b q_des` and `e_dot = M q_dot - b q_des_dot` of every robot (rad, rad/s).
///
/// With `wrap`, `e_i = wrap(sum_j W_ij wrap(q_i - q_j) + b_i wrap(q_i - q_des))`, which equals
/// `M q - b q_des` before wrapping because every scheme has `W 1 + b = 1`.
#[inline(always)]
pub fn tracking_errors<R: Real>(
    coupling: &LaneCoupling<R>,
    wrap: bool,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    des: &Desired<R>,
    e: &mut [Vec2<R>],
    e_dot: &mut [Vec2<R>],
) {
    for i in 0..q.len() {
        (e[i], e_dot[i]) = error_row(coupling, wrap, i, (q[i], q_dot[i]), q, q_dot, des);
    }
}

/// Robot `i`'s row of [`tracking_errors`] with its own state `own` and its neighbours' `q`,
/// `q_dot` (entry `i` unused): a sampled controller sees its neighbours as measured, perhaps
/// delayed, and itself as it is now (MODEL.md 9).
#[inline(always)]
pub fn error_row<R: Real>(
    coupling: &LaneCoupling<R>,
    wrap: bool,
    i: usize,
    own: (Vec2<R>, Vec2<R>),
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    des: &Desired<R>,
) -> (Vec2<R>, Vec2<R>) {
    let n = q.len();
    let b = coupling.b[i];
    let mut ei = -(des.q * b);
    let mut edi = -(des.q_dot * b);
    for (j, ((&m, &qj), &qdj)) in coupling.m_row(i).iter().zip(q).zip(q_dot).enumerate() {
        let (qj, qdj) = if j == i { own } else { (qj, qdj) };
        ei += qj * m;
        edi += qdj * m;
    }
    if wrap {
        let mut sum = (own.0 - des.q).map(wrap_angle) * b;
        for j in (0..n).filter(|&j| j != i) {
            sum += (own.0 - q[j]).map(wrap_angle) * coupling.w(i, j);
        }
        ei = sum.map(wrap_angle);
    }
    (ei, edi)
}

/// Error acceleration `e_ddot` (rad/s^2) that law `law` imposes on one robot.
#[inline(always)]
pub fn error_acceleration<R: Real>(
    law: Law,
    gains: &Gains<R>,
    dynamics: &Dynamics<R>,
    e: &Vec2<R>,
    e_dot: &Vec2<R>,
) -> Vec2<R> {
    let pd = pd_feedback(gains, e, e_dot);
    match law {
        // PID's integral term is the caller's (`integral_feedback`, from the integrator's
        // state); the adaptive law's estimate is the plant mode's sampled controller's, or in
        // the exact mode `adaptive_loop`'s.
        Law::ComputedTorque | Law::Pid | Law::Adaptive => -pd,
        // D e_ddot + (C + Kd) e_dot + Kp e = 0.
        Law::PdPlus => -dynamics.d.solve(dynamics.c * *e_dot + pd),
    }
}

/// The PD feedback `Kp e + Kd e_dot`, per joint (rad/s^2 under computed torque, N m under PD+).
#[inline(always)]
pub fn pd_feedback<R: Real>(gains: &Gains<R>, e: &Vec2<R>, e_dot: &Vec2<R>) -> Vec2<R> {
    gains.kp.component_mul(*e) + gains.kd.component_mul(*e_dot)
}

/// The integral feedback `Ki z` of `pid` (rad/s^2), which the exact mode subtracts from
/// `e_ddot` (MODEL.md 10.2). The `+ 0` turns a `-0` (from `Ki = 0` and `z < 0`) into `+0`,
/// and `x - (+0)` is `x` for every `x`: `Ki = 0` gives computed torque's rows bit for bit.
#[inline(always)]
pub fn integral_feedback<R: Real>(gains: &Gains<R>, z: &Vec2<R>) -> Vec2<R> {
    gains.ki.component_mul(*z) + Vec2::zeros()
}

/// `q_ddot = M^{-1} (e_ddot + b q_des_ddot)`, per joint component (rad/s^2). `e_ddot` is
/// overwritten with `e_ddot + b q_des_ddot`.
#[inline(always)]
pub fn coupled_accelerations<R: Real>(
    coupling: &LaneCoupling<R>,
    e_ddot: &mut [Vec2<R>],
    q_des_ddot: &Vec2<R>,
    q_ddot: &mut [Vec2<R>],
) {
    let n = e_ddot.len();
    for (j, x) in e_ddot.iter_mut().enumerate() {
        *x += *q_des_ddot * coupling.b[j];
    }
    for (i, qdd) in q_ddot.iter_mut().enumerate().take(n) {
        let mut acc = Vec2::zeros();
        for (x, &m_inv) in e_ddot.iter().zip(coupling.m_inv_row(i)) {
            acc += *x * m_inv;
        }
        *qdd = acc;
    }
}

/// The controller's torque `tau = D q_ddot + C q_dot + G - tau_ext` (N m): what the motors
/// must give for the plant to move with `q_ddot` while `tau_ext` pushes it. `c_q_dot` is
/// `C q_dot`.
#[inline(always)]
pub fn applied_torque<R: Real>(
    d: &Mat2<R>,
    c_q_dot: &Vec2<R>,
    g: &Vec2<R>,
    q_ddot: &Vec2<R>,
    tau_ext: &Vec2<R>,
) -> Vec2<R> {
    *d * *q_ddot + *c_q_dot + *g - *tau_ext
}

/// Every robot's [`applied_torque`] at the accelerations `out.q_ddot` and the dynamics the
/// evaluation kept in `work`, into `out.tau` (N m).
#[inline(always)]
fn applied_torques<R: Real>(work: &RhsWork<R>, out: &mut RhsOut<R>) {
    for (i, tau) in out.tau.iter_mut().enumerate() {
        *tau = applied_torque(
            &work.d[i],
            &work.c_q_dot[i],
            &work.g[i],
            &out.q_ddot[i],
            &work.tau_ext[i],
        );
    }
}

/// Scratch space for [`network_accelerations`], allocated once per pack.
#[derive(Clone, Debug)]
pub struct RhsWork<R> {
    e: Vec<Vec2<R>>,
    e_dot: Vec<Vec2<R>>,
    e_ddot: Vec<Vec2<R>>,
    tau_ext: Vec<Vec2<R>>,
    d: Vec<Mat2<R>>,
    c_q_dot: Vec<Vec2<R>>,
    g: Vec<Vec2<R>>,
    /// The adaptive law's exact mode: each robot's dynamics, its estimate held in its bounds
    /// (kg) and the inertia `D^^` it assumes (kg m^2), read again after the solve.
    dy: Vec<(Dynamics<R>, R, Mat2<R>)>,
    /// The adaptive law's exact mode: the coupled loop, `2n` rows of `2n + 1` (dimensionless,
    /// its right-hand side rad/s^2), sized at its first use.
    dense: Vec<R>,
}

impl<R: Real> RhsWork<R> {
    /// Scratch for `n` robots.
    pub fn new(n: usize) -> Self {
        Self {
            e: vec![Vec2::zeros(); n],
            e_dot: vec![Vec2::zeros(); n],
            e_ddot: vec![Vec2::zeros(); n],
            tau_ext: vec![Vec2::zeros(); n],
            d: vec![Mat2::from_diagonal(Vec2::zeros()); n],
            c_q_dot: vec![Vec2::zeros(); n],
            g: vec![Vec2::zeros(); n],
            dy: Vec::new(),
            dense: Vec::new(),
        }
    }
}

/// What one evaluation of the network's dynamics gives, per robot.
#[derive(Clone, Debug)]
pub struct RhsOut<R = f64> {
    /// Joint accelerations (rad/s^2).
    pub q_ddot: Vec<Vec2<R>>,
    /// The rates of the exact mode's `pid` integrals, `z_dot = e` (rad); written only where
    /// the evaluation is given integrals.
    pub z_dot: Vec<Vec2<R>>,
    /// Controller torques (N m); left as they were by an inner stage.
    pub tau: Vec<Vec2<R>>,
    /// End-effector positions (m); left as they were by an inner stage.
    pub p: Vec<Vec2<R>>,
    /// The desired point at this time (m).
    pub p_des: Vec2<R>,
}

impl<R: Real> RhsOut<R> {
    /// Outputs for `n` robots.
    pub fn new(n: usize) -> Self {
        Self {
            q_ddot: vec![Vec2::zeros(); n],
            z_dot: vec![Vec2::zeros(); n],
            tau: vec![Vec2::zeros(); n],
            p: vec![Vec2::zeros(); n],
            p_des: Vec2::zeros(),
        }
    }
}

/// Which evaluation of the closed loop is asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Evaluation {
    /// A metric sample (and the first stage of the next step): accelerations, torques, end
    /// effectors, and the singularity check of every robot.
    Sample,
    /// An inner stage of a step: the accelerations alone.
    ///
    /// Under computed torque an undisturbed robot's error acceleration `-Kp e - Kd e_dot`
    /// needs none of `D`, `C`, `G` and not even its pose, so such a robot's kinematics and
    /// dynamics are skipped: an inner stage is linear algebra on `q`. Its singularity is
    /// therefore checked at the samples (each step's end) only; docs/MODEL.md, "Engine
    /// notes". A pushed robot (its `J_P` and `D` are needed) and every robot under PD+ are
    /// evaluated in full and checked.
    Stage,
}

/// The closed loop of every network of `pack` at time `t` (s): accelerations (and for a
/// [`Evaluation::Sample`] torques and end-effector positions) of every robot, given their
/// angles `q` (rad), velocities `q_dot` (rad/s), the exact mode's `pid` integrals `z` (rad s;
/// empty for every other network) and the desired state `des` at `t`. `side` selects the
/// one-sided value of force pulses at their edges. Returns the lanes where a robot that had
/// to be evaluated is singular.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn network_accelerations<R: Real>(
    pack: &Pack<R>,
    t: R,
    side: Side,
    des: &Desired<R>,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    z: &[Vec2<R>],
    work: &mut RhsWork<R>,
    out: &mut RhsOut<R>,
    what: Evaluation,
) -> R::Mask {
    let n = q.len();
    out.p_des = des.p;
    tracking_errors(
        &pack.coupling,
        pack.wrap_errors,
        q,
        q_dot,
        des,
        &mut work.e,
        &mut work.e_dot,
    );
    if pack.law == Law::Adaptive && !z.is_empty() {
        return adaptive_loop(pack, t, side, des, q, q_dot, z, work, out, what);
    }
    // z_dot = e, and e_ddot gains -Ki z (MODEL.md 10.2).
    out.z_dot[..z.len()].copy_from_slice(&work.e[..z.len()]);
    let tol = pack.metrics.singular_tol;
    let mut singular = R::Mask::splat(false);
    for i in 0..n {
        // Only a robot that some lane pushes needs J_P and its pulses looked at.
        let pulsed = pack.pulses.iter().any(|p| p.robot == i);
        let (force, pushed) = if pulsed {
            disturbance_force(&pack.pulses, i, t, side)
        } else {
            (Vec2::zeros(), R::Mask::splat(false))
        };
        let gains = &pack.gains[i];
        let integral = z.get(i).map(|zi| integral_feedback(gains, zi));
        if what == Evaluation::Stage && pack.law.cancels_dynamics() {
            let mut pd = -pd_feedback(gains, &work.e[i], &work.e_dot[i]);
            if let Some(iz) = integral {
                pd -= iz;
            }
            work.e_ddot[i] = pd;
            if pushed.any() {
                let (dy, sing) =
                    reduced_dynamics_of(&pack.robot, &pack.inertia, &q[i], &q_dot[i], tol);
                let tau_ext = dy.jp.transpose() * force;
                let edd = pd + dy.d.solve(tau_ext);
                work.e_ddot[i] = Vec2::select(pushed, edd, pd);
                singular |= sing & pushed;
            }
            continue;
        }
        let (dy, sing) = reduced_dynamics_of(&pack.robot, &pack.inertia, &q[i], &q_dot[i], tol);
        singular |= sing;
        let mut edd = error_acceleration(pack.law, gains, &dy, &work.e[i], &work.e_dot[i]);
        if let Some(iz) = integral {
            edd -= iz;
        }
        if pulsed {
            let tau_ext = dy.jp.transpose() * force;
            work.e_ddot[i] = Vec2::select(pushed, edd + dy.d.solve(tau_ext), edd);
            work.tau_ext[i] = tau_ext;
        } else {
            work.e_ddot[i] = edd;
            work.tau_ext[i] = Vec2::zeros();
        }
        work.d[i] = dy.d;
        work.c_q_dot[i] = dy.c_q_dot;
        work.g[i] = dy.g;
        out.p[i] = dy.pose.p;
    }
    coupled_accelerations(
        &pack.coupling,
        &mut work.e_ddot,
        &des.q_ddot,
        &mut out.q_ddot,
    );
    if what == Evaluation::Sample {
        applied_torques(work, out);
    }
    singular
}

/// [`network_accelerations`] under the adaptive law in the exact mode (MODEL.md 10.3, "Exact
/// mode"), after the tracking errors: `z.x` holds each robot's payload estimate `m^` (kg), and
/// with the plant equal to the model robot `i`'s row of the loop is
/// `(M q_ddot)_i - m^_i D^^_i^-1 D_L q_ddot_i = b_i q_des_ddot - Kp e_i - Kd e_dot_i +
/// D^^_i^-1 (m^_i (C_L q_dot_i + G_L) + tau_ext_i)`, one dense `2n x 2n` system
/// ([`solve_augmented`]). A lane whose every estimate is 0 has `M q_ddot = e_ddot +
/// b q_des_ddot`, computed torque's loop, and takes computed torque's solve (the same
/// numbers, so `gamma = 0` gives its rows bit for bit). Writes `z_dot = (m^_dot, 0)`, the
/// projected continuous update at the solved accelerations. A robot is always evaluated in
/// full: the estimate's terms need its dynamics.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn adaptive_loop<R: Real>(
    pack: &Pack<R>,
    t: R,
    side: Side,
    des: &Desired<R>,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    z: &[Vec2<R>],
    work: &mut RhsWork<R>,
    out: &mut RhsOut<R>,
    what: Evaluation,
) -> R::Mask {
    let n = q.len();
    let (rows, w) = (2 * n, 2 * n + 1);
    work.dense.resize(rows * w, R::zero());
    work.dy.clear();
    let g_acc = pack.robot.g;
    let mut singular = R::Mask::splat(false);
    let mut estimating = R::Mask::splat(false);
    for i in 0..n {
        let gains = &pack.gains[i];
        let (dy, sing) = reduced_dynamics_of(
            &pack.robot,
            &pack.inertia,
            &q[i],
            &q_dot[i],
            pack.metrics.singular_tol,
        );
        singular |= sing;
        let (force, pushed) = if pack.pulses.iter().any(|p| p.robot == i) {
            disturbance_force(&pack.pulses, i, t, side)
        } else {
            (Vec2::zeros(), R::Mask::splat(false))
        };
        let m_hat = projected_estimate(gains, z[i].x);
        let held = m_hat.gt(R::zero());
        estimating |= held;
        let d_hat = estimated_inertia(&dy, m_hat);
        let tau_ext = dy.jp.transpose() * force;
        let mut edd = -pd_feedback(gains, &work.e[i], &work.e_dot[i]);
        edd = Vec2::select(pushed, edd + d_hat.solve(tau_ext), edd);
        let load = payload_regressor(&dy, &Vec2::zeros(), g_acc) * m_hat;
        work.e_ddot[i] = Vec2::select(held, edd + d_hat.solve(load), edd);
        work.tau_ext[i] = tau_ext;
        work.d[i] = dy.d;
        work.c_q_dot[i] = dy.c_q_dot;
        work.g[i] = dy.g;
        out.p[i] = dy.pose.p;
        work.dy.push((dy, m_hat, d_hat));
    }
    // Computed torque's solve; `e_ddot` becomes the right-hand side `e_ddot + b q_des_ddot`.
    coupled_accelerations(
        &pack.coupling,
        &mut work.e_ddot,
        &des.q_ddot,
        &mut out.q_ddot,
    );
    if estimating.any() {
        let k = &mut work.dense;
        for (i, (dy, m_hat, d_hat)) in work.dy.iter().enumerate() {
            // Block i of the loop's diagonal loses m^ D^^^-1 D_L, column by column.
            let (m_hat, d_hat) = (*m_hat, *d_hat);
            let d_l = dy.jp.transpose() * dy.jp;
            let b0 = d_hat.solve(Vec2::new(d_l.m00, d_l.m10)) * m_hat;
            let b1 = d_hat.solve(Vec2::new(d_l.m01, d_l.m11)) * m_hat;
            for j in 0..n {
                let m = pack.coupling.m(i, j);
                let (r0, r1) = (2 * i * w + 2 * j, (2 * i + 1) * w + 2 * j);
                if j == i {
                    (k[r0], k[r0 + 1]) = (m - b0.x, -b1.x);
                    (k[r1], k[r1 + 1]) = (-b0.y, m - b1.y);
                } else {
                    (k[r0], k[r0 + 1]) = (m, R::zero());
                    (k[r1], k[r1 + 1]) = (R::zero(), m);
                }
            }
            let x = work.e_ddot[i];
            k[2 * i * w + rows] = x.x;
            k[(2 * i + 1) * w + rows] = x.y;
        }
        singular |= solve_augmented(k, rows) & estimating;
        for (i, a) in out.q_ddot.iter_mut().enumerate() {
            let dense = Vec2::new(k[2 * i * w + rows], k[(2 * i + 1) * w + rows]);
            *a = Vec2::select(estimating, dense, *a);
        }
    }
    for (i, (gains, (dy, m_hat, _))) in pack.gains.iter().zip(&work.dy).enumerate() {
        let y = payload_regressor(dy, &out.q_ddot[i], g_acc);
        let rate = payload_rate(gains, dy, *m_hat, &y, (&work.e[i], &work.e_dot[i]));
        out.z_dot[i] = Vec2::new(projected_rate(gains, *m_hat, rate), R::zero());
    }
    if what == Evaluation::Sample {
        applied_torques(work, out);
    }
    singular
}
