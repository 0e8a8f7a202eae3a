//! The adaptive law's payload estimate (MODEL.md 10.3): the regressor of the terms a point
//! mass at `P` adds to the reduced dynamics, and the projected gradient update of the
//! estimate that the plant mode's sampled controller holds. Each function has a WGSL twin of
//! the same name in `shaders/estimate.wgsl`.

use crate::model::robot::dynamics::Dynamics;
use crate::model::Gains;
use crate::real::{Real, Vec2};

/// The payload's regressor `Y = D_L a + C_L q_dot + G_L` at the dynamics' state and joint
/// accelerations `a` (rad/s^2), gravity `g` (m/s^2), per unit of payload mass (N m/kg):
/// `J_P^T (J_P a + J_P_dot q_dot + g (0, 1))`, the joint torque that carries a unit point mass
/// at `P` with the end effector's acceleration `J_P a + J_P_dot q_dot` against gravity.
#[inline(always)]
pub fn payload_regressor<R: Real>(dy: &Dynamics<R>, a: &Vec2<R>, g: R) -> Vec2<R> {
    let p_ddot = dy.jp * *a + dy.jp_dot_q_dot;
    dy.jp.transpose() * Vec2::new(p_ddot.x, p_ddot.y + g)
}

/// The estimate `m^` (kg) after one control period `ts` (s) of
/// `m^_dot = -gamma Y^T (D^ + m^ J_P^T J_P)^-1 s`, `s = e_dot + psi e` with
/// `psi = min(Kp / Kd, Kd / 2)` per joint, projected onto `[0, payload_max]`; `y` is the
/// regressor at the measured state and estimated acceleration, `e`, `e_dot` the network error
/// of the robot's row (rad, rad/s).
#[inline(always)]
pub fn payload_update<R: Real>(
    gains: &Gains<R>,
    dy: &Dynamics<R>,
    m_hat: R,
    y: &Vec2<R>,
    (e, e_dot): (&Vec2<R>, &Vec2<R>),
    ts: R,
) -> R {
    let psi = |kp: R, kd: R| (kp / kd).min(kd * 0.5);
    let s = *e_dot
        + Vec2::new(psi(gains.kp.x, gains.kd.x), psi(gains.kp.y, gains.kd.y)).component_mul(*e);
    let d_hat = dy.d + (dy.jp.transpose() * dy.jp).scale(m_hat);
    let rate = -(gains.gamma * y.dot(d_hat.solve(s)));
    (m_hat + rate * ts).max(R::zero()).min(gains.payload_max)
}
