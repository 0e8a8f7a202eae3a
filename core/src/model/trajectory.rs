//! The desired path (MODEL.md 2, paper eqs. (33)-(34)): a circle traversed once with a quintic
//! (minimum-jerk) timing law, then held, and its image in joint space by inverse kinematics.

use crate::model::robot::kinematics::{inverse_kinematics, inverse_rates};
use crate::model::robot::RobotParams;
use crate::real::{Mask, Real, Vec2};
use std::f64::consts::PI;

/// The circle and its timing (`R = f64`), or one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory<R = f64> {
    /// Circle centre (m).
    pub center: Vec2<R>,
    /// Circle radius (m).
    pub radius: R,
    /// Time to go once round (s); after it the point holds still at `theta = 2 pi`.
    pub t_final: R,
}

impl Default for Trajectory<f64> {
    /// The paper's circle: centre `(0.14, 0.21)`, radius `0.053`, `t_final = 4 s`.
    fn default() -> Self {
        Self {
            center: Vec2::new(0.14, 0.21),
            radius: 0.053,
            t_final: 4.0,
        }
    }
}

/// The desired state at one instant, in task and joint space.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Desired<R = f64> {
    /// `P_des` (m).
    pub p: Vec2<R>,
    /// `q_des` (rad).
    pub q: Vec2<R>,
    /// `q_des_dot` (rad/s).
    pub q_dot: Vec2<R>,
    /// `q_des_ddot` (rad/s^2).
    pub q_ddot: Vec2<R>,
}

impl<R: Real> Desired<R> {
    /// Every lane `d`.
    #[inline(always)]
    pub fn splat(d: &Desired) -> Self {
        let v = |x: Vec2<f64>| Vec2::new(R::splat(x.x), R::splat(x.y));
        Desired {
            p: v(d.p),
            q: v(d.q),
            q_dot: v(d.q_dot),
            q_ddot: v(d.q_ddot),
        }
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> Desired) -> Self {
        Desired {
            p: Vec2::from_fn(|i| f(i).p),
            q: Vec2::from_fn(|i| f(i).q),
            q_dot: Vec2::from_fn(|i| f(i).q_dot),
            q_ddot: Vec2::from_fn(|i| f(i).q_ddot),
        }
    }
    /// Lane `i`.
    pub fn lane(&self, i: usize) -> Desired {
        Desired {
            p: self.p.lane(i),
            q: self.q.lane(i),
            q_dot: self.q_dot.lane(i),
            q_ddot: self.q_ddot.lane(i),
        }
    }
}

impl<R: Real> Trajectory<R> {
    /// Lane `i` holds the trajectory `lane(i)`.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a Trajectory) -> Self {
        Trajectory {
            center: Vec2::from_fn(|i| lane(i).center),
            radius: R::from_fn(|i| lane(i).radius),
            t_final: R::from_fn(|i| lane(i).t_final),
        }
    }

    /// The path angle `theta(t)` (rad) and its first two time derivatives (rad/s, rad/s^2).
    #[inline(always)]
    pub fn angle(&self, t: R) -> (R, R, R) {
        let tau = t / self.t_final;
        let done = tau.ge(R::splat(1.0));
        let tau = tau.max(R::zero());
        let two_pi = 2.0 * PI;
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let theta = (t3 * 10.0 - t3 * 15.0 * tau + t3 * 6.0 * t2) * two_pi;
        let theta_dot = (t2 * 30.0 - t3 * 60.0 + t2 * 30.0 * t2) * two_pi / self.t_final;
        let theta_ddot =
            (tau * 60.0 - t2 * 180.0 + t3 * 120.0) * two_pi / (self.t_final * self.t_final);
        (
            R::select(done, R::splat(two_pi), theta),
            R::select(done, R::zero(), theta_dot),
            R::select(done, R::zero(), theta_ddot),
        )
    }

    /// `P_des(t)` and its first two derivatives (m, m/s, m/s^2).
    #[inline(always)]
    pub fn point(&self, t: R) -> (Vec2<R>, Vec2<R>, Vec2<R>) {
        let (th, thd, thdd) = self.angle(t);
        let (s, c) = th.sin_cos();
        let r = self.radius;
        let p = self.center + Vec2::new(r * c, r * s);
        let p_dot = Vec2::new(-(r * s) * thd, r * c * thd);
        let p_ddot = Vec2::new(
            -(r * c) * thd * thd - r * s * thdd,
            -(r * s) * thd * thd + r * c * thdd,
        );
        (p, p_dot, p_ddot)
    }

    /// The desired state at time `t` (s) for a robot with parameters `robot`, and the lanes
    /// where the circle leaves the workspace.
    #[inline(always)]
    pub fn desired(&self, robot: &RobotParams<R>, t: R) -> (Desired<R>, R::Mask) {
        let (p, p_dot, p_ddot) = self.point(t);
        let (q, out_of_reach) = inverse_kinematics(robot, &p);
        let (q_dot, q_ddot) = inverse_rates(robot, &q, &p, &p_dot, &p_ddot);
        (
            Desired {
                p,
                q,
                q_dot,
                q_ddot,
            },
            out_of_reach,
        )
    }
}

impl Trajectory<f64> {
    /// [`Trajectory::desired`] of one robot; `None` when the circle leaves the workspace.
    pub fn desired_checked(&self, robot: &RobotParams, t: f64) -> Option<Desired> {
        let (d, out_of_reach) = self.desired(robot, t);
        (!out_of_reach.any()).then_some(d)
    }

    /// Checks the parameters; the message names the offending one.
    pub fn validate(&self) -> Result<(), crate::model::InvalidParameter> {
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(crate::model::InvalidParameter(format!(
                "radius must be a non-negative length in m, got {}",
                self.radius
            )));
        }
        if !(self.t_final.is_finite() && self.t_final > 0.0) {
            return Err(crate::model::InvalidParameter(format!(
                "t_final must be a positive time in s, got {}",
                self.t_final
            )));
        }
        if !(self.center.x.is_finite() && self.center.y.is_finite()) {
            return Err(crate::model::InvalidParameter(
                "center_x and center_y must be finite".into(),
            ));
        }
        Ok(())
    }
}
