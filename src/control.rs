//! Control laws and the exact solution of the coupled accelerations (MODEL.md 4).
//!
//! Every robot's reference acceleration contains its neighbours' true accelerations, an
//! algebraic loop. With the plant equal to the controller's model it closes exactly: each law
//! gives every robot's error acceleration `e_ddot_i` from its own state, and then
//! `q_ddot = M^{-1} (e_ddot + b q_des_ddot)` per joint component.

use crate::disturbance::{disturbance_force, Side};
use crate::model::{Gains, Law, Network};
use crate::network::Coupling;
use crate::robot::dynamics::assembled_pose;
use crate::robot::{reduced_dynamics, Dynamics, Singularity};
use crate::trajectory::Desired;
use nalgebra::{Matrix2, Vector2};

/// `x` wrapped into `(-pi, pi]` (rad).
pub fn wrap_angle(x: f64) -> f64 {
    use std::f64::consts::PI;
    let y = x - 2.0 * PI * ((x + PI) / (2.0 * PI)).floor();
    // floor puts +pi at -pi; the interval is closed at +pi.
    if y <= -PI {
        y + 2.0 * PI
    } else {
        y
    }
}

/// Errors `e = M q - b q_des` and `e_dot = M q_dot - b q_des_dot` of every robot (rad, rad/s).
///
/// With `wrap`, `e_i = wrap(sum_j W_ij wrap(q_i - q_j) + b_i wrap(q_i - q_des))`, which equals
/// `M q - b q_des` before wrapping because every scheme has `W 1 + b = 1`.
pub fn tracking_errors(
    coupling: &Coupling,
    wrap: bool,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    des: &Desired,
    e: &mut [Vector2<f64>],
    e_dot: &mut [Vector2<f64>],
) {
    let n = q.len();
    for i in 0..n {
        let mut ei = Vector2::zeros();
        let mut edi = -des.q_dot * coupling.b[i];
        if wrap {
            let mut sum = (q[i] - des.q).map(wrap_angle) * coupling.b[i];
            for j in 0..n {
                let w = coupling.w[(i, j)];
                if w != 0.0 && j != i {
                    sum += (q[i] - q[j]).map(wrap_angle) * w;
                }
            }
            ei = sum.map(wrap_angle);
        } else {
            ei -= des.q * coupling.b[i];
            for j in 0..n {
                ei += q[j] * coupling.m[(i, j)];
            }
        }
        for j in 0..n {
            edi += q_dot[j] * coupling.m[(i, j)];
        }
        e[i] = ei;
        e_dot[i] = edi;
    }
}

/// Error acceleration `e_ddot` (rad/s^2) that law `law` imposes on one robot.
pub fn error_acceleration(
    law: Law,
    gains: &Gains,
    dynamics: &Dynamics,
    e: &Vector2<f64>,
    e_dot: &Vector2<f64>,
) -> Vector2<f64> {
    let pd = pd_feedback(gains, e, e_dot);
    match law {
        Law::ComputedTorque => -pd,
        // D e_ddot + (C + Kd) e_dot + Kp e = 0.
        Law::PdPlus => -solve2(&dynamics.d, &(dynamics.c * e_dot + pd)),
    }
}

/// The PD feedback `Kp e + Kd e_dot`, per joint (rad/s^2 under computed torque, N m under PD+).
pub fn pd_feedback(gains: &Gains, e: &Vector2<f64>, e_dot: &Vector2<f64>) -> Vector2<f64> {
    gains.kp.component_mul(e) + gains.kd.component_mul(e_dot)
}

/// `q_ddot = M^{-1} (e_ddot + b q_des_ddot)`, per joint component (rad/s^2).
pub fn coupled_accelerations(
    coupling: &Coupling,
    e_ddot: &[Vector2<f64>],
    q_des_ddot: &Vector2<f64>,
    q_ddot: &mut [Vector2<f64>],
) {
    let n = e_ddot.len();
    for i in 0..n {
        let mut acc = Vector2::zeros();
        for j in 0..n {
            acc += (e_ddot[j] + q_des_ddot * coupling.b[j]) * coupling.m_inv[(i, j)];
        }
        q_ddot[i] = acc;
    }
}

/// The controller's torque `tau = D q_ddot + C q_dot + G - tau_ext` (N m): what the motors
/// must give for the plant to move with `q_ddot` while `tau_ext` pushes it.
pub fn applied_torque(
    d: &Matrix2<f64>,
    c: &Matrix2<f64>,
    g: &Vector2<f64>,
    q_ddot: &Vector2<f64>,
    q_dot: &Vector2<f64>,
    tau_ext: &Vector2<f64>,
) -> Vector2<f64> {
    d * q_ddot + c * q_dot + g - tau_ext
}

/// `A^{-1} x` for a 2x2 `A` by Cramer's rule.
pub fn solve2(a: &Matrix2<f64>, x: &Vector2<f64>) -> Vector2<f64> {
    let det = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)];
    Vector2::new(
        (a[(1, 1)] * x[0] - a[(0, 1)] * x[1]) / det,
        (a[(0, 0)] * x[1] - a[(1, 0)] * x[0]) / det,
    )
}

/// Scratch space for [`network_accelerations`], allocated once per network.
#[derive(Clone, Debug)]
pub struct RhsWork {
    e: Vec<Vector2<f64>>,
    e_dot: Vec<Vector2<f64>>,
    e_ddot: Vec<Vector2<f64>>,
    tau_ext: Vec<Vector2<f64>>,
    d: Vec<Matrix2<f64>>,
    c: Vec<Matrix2<f64>>,
    g: Vec<Vector2<f64>>,
}

impl RhsWork {
    /// Scratch for `n` robots.
    pub fn new(n: usize) -> Self {
        Self {
            e: vec![Vector2::zeros(); n],
            e_dot: vec![Vector2::zeros(); n],
            e_ddot: vec![Vector2::zeros(); n],
            tau_ext: vec![Vector2::zeros(); n],
            d: vec![Matrix2::zeros(); n],
            c: vec![Matrix2::zeros(); n],
            g: vec![Vector2::zeros(); n],
        }
    }
}

/// What one evaluation of the network's dynamics gives, per robot.
#[derive(Clone, Debug)]
pub struct RhsOut {
    /// Joint accelerations (rad/s^2).
    pub q_ddot: Vec<Vector2<f64>>,
    /// Controller torques (N m).
    pub tau: Vec<Vector2<f64>>,
    /// End-effector positions (m).
    pub p: Vec<Vector2<f64>>,
    /// The desired point at this time (m).
    pub p_des: Vector2<f64>,
}

impl RhsOut {
    /// Outputs for `n` robots.
    pub fn new(n: usize) -> Self {
        Self {
            q_ddot: vec![Vector2::zeros(); n],
            tau: vec![Vector2::zeros(); n],
            p: vec![Vector2::zeros(); n],
            p_des: Vector2::zeros(),
        }
    }
}

/// The closed loop of a whole network at time `t` (s): accelerations, torques and end-effector
/// positions of every robot, given their angles `q` (rad) and velocities `q_dot` (rad/s).
/// `side` selects the one-sided value of force pulses at their edges.
pub fn network_accelerations(
    net: &Network,
    t: f64,
    side: Side,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    work: &mut RhsWork,
    out: &mut RhsOut,
) -> Result<(), Singularity> {
    accelerations_given(net, t, None, side, q, q_dot, work, out, true)
}

/// The accelerations alone, for the integrator's inner stages: `out.q_ddot`, `out.p` and
/// `out.p_des` as [`network_accelerations`] gives them, and `out.tau` left as it was.
///
/// Under computed torque an undisturbed robot's error acceleration `-Kp e - Kd e_dot` needs
/// none of `D`, `C`, `G`: only the torque does. Such a robot's dynamics is skipped (its pose is
/// still assembled and checked for singularity), which makes a stage about twice as cheap and
/// changes no bit of the result.
pub fn stage_accelerations(
    net: &Network,
    t: f64,
    side: Side,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    work: &mut RhsWork,
    out: &mut RhsOut,
) -> Result<(), Singularity> {
    accelerations_given(net, t, None, side, q, q_dot, work, out, false)
}

/// [`network_accelerations`] (`torques`) or [`stage_accelerations`] (not), with the desired
/// state at `t` given: it depends on the robot, the circle and `t` alone, so the CPU engine
/// computes it once for all the networks of a batch that share them ([`crate::engine::cpu`]).
/// `desired` must be `net.trajectory.desired(&net.robot, t)`, which `None` computes.
#[allow(clippy::too_many_arguments)]
pub fn accelerations_given(
    net: &Network,
    t: f64,
    desired: Option<&Desired>,
    side: Side,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    work: &mut RhsWork,
    out: &mut RhsOut,
    torques: bool,
) -> Result<(), Singularity> {
    let n = q.len();
    let des = match desired {
        Some(d) => *d,
        None => net
            .trajectory
            .desired(&net.robot, t)
            .ok_or(Singularity::Unassemblable)?,
    };
    out.p_des = des.p;
    tracking_errors(
        &net.coupling,
        net.wrap_errors,
        q,
        q_dot,
        &des,
        &mut work.e,
        &mut work.e_dot,
    );
    let tol = net.metrics.singular_tol;
    for i in 0..n {
        let force = disturbance_force(&net.disturbances, i, t, side);
        let pushed = force != Vector2::zeros();
        if !torques && !pushed && net.law == Law::ComputedTorque {
            out.p[i] = assembled_pose(&net.robot, &q[i], tol)?.p;
            work.e_ddot[i] = -pd_feedback(&net.gains[i], &work.e[i], &work.e_dot[i]);
            continue;
        }
        let dy = reduced_dynamics(&net.robot, &q[i], &q_dot[i], tol)?;
        let mut edd = error_acceleration(net.law, &net.gains[i], &dy, &work.e[i], &work.e_dot[i]);
        let tau_ext = dy.jp.transpose() * force;
        if pushed {
            edd += solve2(&dy.d, &tau_ext);
        }
        work.e_ddot[i] = edd;
        work.tau_ext[i] = tau_ext;
        work.d[i] = dy.d;
        work.c[i] = dy.c;
        work.g[i] = dy.g;
        out.p[i] = dy.pose.p;
    }
    coupled_accelerations(&net.coupling, &work.e_ddot, &des.q_ddot, &mut out.q_ddot);
    if torques {
        for i in 0..n {
            out.tau[i] = applied_torque(
                &work.d[i],
                &work.c[i],
                &work.g[i],
                &out.q_ddot[i],
                &q_dot[i],
                &work.tau_ext[i],
            );
        }
    }
    Ok(())
}
