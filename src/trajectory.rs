//! The desired path (MODEL.md 2, paper eqs. (33)-(34)): a circle traversed once with a quintic
//! (minimum-jerk) timing law, then held, and its image in joint space by inverse kinematics.

use crate::robot::kinematics::{inverse_kinematics, inverse_rates};
use crate::robot::RobotParams;
use nalgebra::Vector2;

/// The circle and its timing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory {
    /// Circle centre (m).
    pub center: Vector2<f64>,
    /// Circle radius (m).
    pub radius: f64,
    /// Time to go once round (s); after it the point holds still at `theta = 2 pi`.
    pub t_final: f64,
}

impl Default for Trajectory {
    /// The paper's circle: centre `(0.14, 0.21)`, radius `0.053`, `t_final = 4 s`.
    fn default() -> Self {
        Self {
            center: Vector2::new(0.14, 0.21),
            radius: 0.053,
            t_final: 4.0,
        }
    }
}

/// The desired state at one instant, in task and joint space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Desired {
    /// `P_des` (m).
    pub p: Vector2<f64>,
    /// `q_des` (rad).
    pub q: Vector2<f64>,
    /// `q_des_dot` (rad/s).
    pub q_dot: Vector2<f64>,
    /// `q_des_ddot` (rad/s^2).
    pub q_ddot: Vector2<f64>,
}

impl Trajectory {
    /// The path angle `theta(t)` (rad) and its first two time derivatives (rad/s, rad/s^2).
    pub fn angle(&self, t: f64) -> (f64, f64, f64) {
        let tau = t / self.t_final;
        if tau >= 1.0 {
            return (2.0 * std::f64::consts::PI, 0.0, 0.0);
        }
        let tau = tau.max(0.0);
        let two_pi = 2.0 * std::f64::consts::PI;
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let theta = two_pi * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2);
        let theta_dot = two_pi * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / self.t_final;
        let theta_ddot =
            two_pi * (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (self.t_final * self.t_final);
        (theta, theta_dot, theta_ddot)
    }

    /// `P_des(t)` and its first two derivatives (m, m/s, m/s^2).
    pub fn point(&self, t: f64) -> (Vector2<f64>, Vector2<f64>, Vector2<f64>) {
        let (th, thd, thdd) = self.angle(t);
        let (s, c) = th.sin_cos();
        let r = self.radius;
        let p = self.center + Vector2::new(r * c, r * s);
        let p_dot = Vector2::new(-r * s * thd, r * c * thd);
        let p_ddot = Vector2::new(
            -r * c * thd * thd - r * s * thdd,
            -r * s * thd * thd + r * c * thdd,
        );
        (p, p_dot, p_ddot)
    }

    /// The desired state at time `t` (s) for a robot with parameters `robot`; `None` when the
    /// circle leaves the workspace.
    pub fn desired(&self, robot: &RobotParams, t: f64) -> Option<Desired> {
        let (p, p_dot, p_ddot) = self.point(t);
        let q = inverse_kinematics(robot, &p)?;
        let (q_dot, q_ddot) = inverse_rates(robot, &q, &p, &p_dot, &p_ddot);
        Some(Desired {
            p,
            q,
            q_dot,
            q_ddot,
        })
    }

    /// Checks the parameters; the message names the offending one.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.radius.is_finite() && self.radius >= 0.0) {
            return Err(format!(
                "radius must be a non-negative length in m, got {}",
                self.radius
            ));
        }
        if !(self.t_final.is_finite() && self.t_final > 0.0) {
            return Err(format!(
                "t_final must be a positive time in s, got {}",
                self.t_final
            ));
        }
        if !(self.center[0].is_finite() && self.center[1].is_finite()) {
            return Err("center_x and center_y must be finite".into());
        }
        Ok(())
    }
}
