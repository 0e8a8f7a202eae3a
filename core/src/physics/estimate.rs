//! The adaptive law's payload estimate (MODEL.md 10.3): the regressor of the terms a point
//! mass at `P` adds to the reduced dynamics, and the projected gradient law of the estimate:
//! sampled where the plant mode's controller holds it, continuous where the exact mode's
//! integrator carries it. Each function has a WGSL twin of
//! the same name in `shaders/estimate.wgsl`.

use crate::model::robot::dynamics::Dynamics;
use crate::model::Gains;
use crate::real::{Mat2, Real, Vec2};

/// The payload's regressor `Y = D_L a + C_L q_dot + G_L` at the dynamics' state and joint
/// accelerations `a` (rad/s^2), gravity `g` (m/s^2), per unit of payload mass (N m/kg):
/// `J_P^T (J_P a + J_P_dot q_dot + g (0, 1))`, the joint torque that carries a unit point mass
/// at `P` with the end effector's acceleration `J_P a + J_P_dot q_dot` against gravity.
#[inline(always)]
pub fn payload_regressor<R: Real>(dy: &Dynamics<R>, a: &Vec2<R>, g: R) -> Vec2<R> {
    let p_ddot = dy.jp * *a + dy.jp_dot_q_dot;
    dy.jp.transpose() * Vec2::new(p_ddot.x, p_ddot.y + g)
}

/// The estimate's rate `m^_dot = -gamma Y^T (D^ + m^ J_P^T J_P)^-1 s` (kg/s) before the
/// projection, `s = e_dot + psi e` with `psi = min(Kp / Kd, Kd / 2)` per joint; `y` is the
/// regressor, `e`, `e_dot` the network error of the robot's row (rad, rad/s).
#[inline(always)]
pub fn payload_rate<R: Real>(
    gains: &Gains<R>,
    dy: &Dynamics<R>,
    m_hat: R,
    y: &Vec2<R>,
    (e, e_dot): (&Vec2<R>, &Vec2<R>),
) -> R {
    let psi = |kp: R, kd: R| (kp / kd).min(kd * 0.5);
    let s = *e_dot
        + Vec2::new(psi(gains.kp.x, gains.kd.x), psi(gains.kp.y, gains.kd.y)).component_mul(*e);
    let d_hat = estimated_inertia(dy, m_hat);
    -(gains.gamma * y.dot(d_hat.solve(s)))
}

/// `D^^ = D^ + m^ J_P^T J_P` (kg m^2): the inertia the law assumes with estimate `m_hat` (kg).
#[inline(always)]
pub fn estimated_inertia<R: Real>(dy: &Dynamics<R>, m_hat: R) -> Mat2<R> {
    dy.d + (dy.jp.transpose() * dy.jp).scale(m_hat)
}

/// The estimate `m^` (kg) after one control period `ts` (s) of [`payload_rate`], projected
/// onto `[0, payload_max]`: the plant mode's sampled update.
#[inline(always)]
pub fn payload_update<R: Real>(
    gains: &Gains<R>,
    dy: &Dynamics<R>,
    m_hat: R,
    y: &Vec2<R>,
    (e, e_dot): (&Vec2<R>, &Vec2<R>),
    ts: R,
) -> R {
    let rate = payload_rate(gains, dy, m_hat, y, (e, e_dot));
    projected_estimate(gains, m_hat + rate * ts)
}

/// The estimate `m_hat` (kg) held in `[0, payload_max]`: what the exact mode's integrator
/// state means (a stage or a step may overshoot a bound by its own increment).
#[inline(always)]
pub fn projected_estimate<R: Real>(gains: &Gains<R>, m_hat: R) -> R {
    m_hat.max(R::zero()).min(gains.payload_max)
}

/// [`payload_rate`] with the projection of the continuous law (the exact mode): no motion
/// outward at a bound of `[0, payload_max]`, where `m_hat` is already projected.
#[inline(always)]
pub fn projected_rate<R: Real>(gains: &Gains<R>, m_hat: R, rate: R) -> R {
    let outward = (m_hat.le(R::zero()) & rate.lt(R::zero()))
        | (m_hat.ge(gains.payload_max) & rate.gt(R::zero()));
    R::select(outward, R::zero(), rate)
}
