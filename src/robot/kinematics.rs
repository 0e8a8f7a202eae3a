//! Forward and inverse kinematics of the five-bar (MODEL.md 1).
//!
//! Forward kinematics intersects the circles `(B, L3)` and `(D, L4)` and keeps the point on the
//! left of the directed segment `B -> D` ("P points up", the paper's Fig. 2). That is the paper's
//! eqs. (11)-(13) with the sign typo of eq. (10) corrected, but without their division by
//! `B_x - D_x`. Inverse kinematics is eq. (8) with `sigma1 = +1`, `sigma2 = -1`, written in the
//! cancellation-free form wherever the printed one would lose digits.

use super::params::RobotParams;
use nalgebra::Vector2;

/// The assembled configuration of one robot at given actuated angles.
///
/// The distal links' absolute angles `theta3 = q1 + q3`, `theta4 = q2 + q4` are kept as their
/// sines and cosines, read off the link vectors `P - B = L3 (cos theta3, sin theta3)` and
/// `P - D = L4 (cos theta4, sin theta4)`: the dynamics needs nothing else, and no `atan2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// End effector `P` (m).
    pub p: Vector2<f64>,
    /// Elbow of the left arm, `B = A + L1 (cos q1, sin q1)` (m).
    pub b: Vector2<f64>,
    /// Elbow of the right arm, `D = E + L2 (cos q2, sin q2)` (m).
    pub d: Vector2<f64>,
    /// `(sin q1, cos q1)`.
    pub sc1: (f64, f64),
    /// `(sin q2, cos q2)`.
    pub sc2: (f64, f64),
    /// `(sin theta3, cos theta3)` of distal link 3.
    pub sc3: (f64, f64),
    /// `(sin theta4, cos theta4)` of distal link 4.
    pub sc4: (f64, f64),
}

impl Pose {
    /// Absolute angle of distal link 3, `theta3 = q1 + q3` (rad, in `(-pi, pi]`).
    pub fn theta3(&self) -> f64 {
        self.sc3.0.atan2(self.sc3.1)
    }

    /// Absolute angle of distal link 4, `theta4 = q2 + q4` (rad, in `(-pi, pi]`).
    pub fn theta4(&self) -> f64 {
        self.sc4.0.atan2(self.sc4.1)
    }

    /// Passive joint angles `[q3, q4]` (rad), relative to the proximal links, wrapped into
    /// `(-pi, pi]`.
    pub fn passive(&self) -> Vector2<f64> {
        let (s1, c1) = self.sc1;
        let (s2, c2) = self.sc2;
        let (s3, c3) = self.sc3;
        let (s4, c4) = self.sc4;
        Vector2::new(
            (s3 * c1 - c3 * s1).atan2(c3 * c1 + s3 * s1),
            (s4 * c2 - c4 * s2).atan2(c4 * c2 + s4 * s2),
        )
    }
}

/// Why a configuration cannot be simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Singularity {
    /// The circles `(B, L3)` and `(D, L4)` do not meet: the loop cannot close.
    Unassemblable,
    /// `|det Phi_p| / (L3 L4) = |sin(theta3 - theta4)|` fell under the threshold: a parallel
    /// (type II) singularity, where the passive joints' velocities are undefined.
    Parallel,
}

/// Forward kinematics: the assembled pose for actuated angles `q = [q1, q2]` (rad).
pub fn forward_kinematics(robot: &RobotParams, q: &Vector2<f64>) -> Result<Pose, Singularity> {
    let [l1, l2, l3, l4, l5] = robot.l;
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let b = Vector2::new(l1 * c1, l1 * s1);
    let d = Vector2::new(l5 + l2 * c2, l2 * s2);
    let bd = d - b;
    let dist2 = bd.norm_squared();
    let dist = dist2.sqrt();
    // Distance from B, along B->D, to the chord through the two intersections.
    let a = (l3 * l3 - l4 * l4 + dist2) / (2.0 * dist);
    let h2 = l3 * l3 - a * a;
    if !(dist > 0.0) || !(h2 >= 0.0) {
        return Err(Singularity::Unassemblable);
    }
    let h = h2.sqrt();
    let u = bd * (1.0 / dist);
    let left = Vector2::new(-u[1], u[0]);
    let p = b + u * a + left * h;
    let pb = (p - b) * (1.0 / l3);
    let pd = (p - d) * (1.0 / l4);
    Ok(Pose {
        p,
        b,
        d,
        sc1: (s1, c1),
        sc2: (s2, c2),
        sc3: (pb[1], pb[0]),
        sc4: (pd[1], pd[0]),
    })
}

/// One root of `a z^2 + b z + c = 0`, `z = (-b + sigma sqrt(b^2 - 4ac)) / (2a)`, evaluated in
/// whichever of its two algebraically equal forms does not cancel. Returns `q = 2 atan(z)` (rad).
///
/// When `a -> 0` with no cancellation the printed form tends to `+-inf` and `atan` gives the
/// correct `+-pi`; when the signs cancel the form `2c / (-b - sigma sqrt(..))` is used instead.
pub fn half_angle_root(a: f64, b: f64, c: f64, sigma: f64) -> Option<f64> {
    let disc = b * b - 4.0 * a * c;
    if !(disc >= 0.0) {
        return None;
    }
    let s = sigma * disc.sqrt();
    let z = if -b * sigma > 0.0 {
        (-b + s) / (2.0 * a)
    } else {
        2.0 * c / (-b - s)
    };
    Some(2.0 * z.atan())
}

/// Inverse kinematics, eq. (8): actuated angles `[q1, q2]` (rad) that put `P` at `point` (m),
/// both elbows outward (`sigma1 = +1`, `sigma2 = -1`). `None` when `point` is out of reach.
pub fn inverse_kinematics(robot: &RobotParams, point: &Vector2<f64>) -> Option<Vector2<f64>> {
    let [l1, l2, l3, l4, l5] = robot.l;
    let (x, y) = (point[0], point[1]);
    let r2 = x * x + y * y;
    let a1 = r2 + l1 * l1 - l3 * l3 + 2.0 * x * l1;
    let b1 = -4.0 * y * l1;
    let c1 = r2 + l1 * l1 - l3 * l3 - 2.0 * x * l1;
    let base2 = r2 + l2 * l2 - l4 * l4 + l5 * l5 - 2.0 * x * l5;
    let a2 = base2 - 2.0 * l2 * (l5 - x);
    let b2 = -4.0 * y * l2;
    let c2 = base2 + 2.0 * l2 * (l5 - x);
    let q1 = half_angle_root(a1, b1, c1, 1.0)?;
    let q2 = half_angle_root(a2, b2, c2, -1.0)?;
    Some(Vector2::new(q1, q2))
}

/// Joint velocity and acceleration of one arm that keep its distal link's far end on a moving
/// point, from differentiating the constraint `|P - elbow| = L_distal` (eqs. (6)-(7)) once and
/// twice (the distal length drops out). `base_x` is the arm's base (`0` for joint 1, `L5` for
/// joint 2), `l` its proximal link length (m). Returns `(q_dot, q_ddot)` in rad/s, rad/s^2.
pub fn arm_rates(
    base_x: f64,
    l: f64,
    q: f64,
    p: &Vector2<f64>,
    p_dot: &Vector2<f64>,
    p_ddot: &Vector2<f64>,
) -> (f64, f64) {
    let (s, c) = q.sin_cos();
    // u, v: the distal link vector P - elbow.
    let u = p[0] - base_x - l * c;
    let v = p[1] - l * s;
    let den = l * (u * s - v * c);
    let q_dot = -(u * p_dot[0] + v * p_dot[1]) / den;
    let u_dot = p_dot[0] + l * s * q_dot;
    let v_dot = p_dot[1] - l * c * q_dot;
    let q_ddot = -(u_dot * u_dot
        + v_dot * v_dot
        + u * p_ddot[0]
        + v * p_ddot[1]
        + l * q_dot * q_dot * (u * c + v * s))
        / den;
    (q_dot, q_ddot)
}

/// Joint-space velocity and acceleration `([q1_dot, q2_dot], [q1_ddot, q2_ddot])` for an end
/// effector moving with `p_dot` (m/s) and `p_ddot` (m/s^2) at actuated angles `q` (rad).
pub fn inverse_rates(
    robot: &RobotParams,
    q: &Vector2<f64>,
    p: &Vector2<f64>,
    p_dot: &Vector2<f64>,
    p_ddot: &Vector2<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let (q1d, q1dd) = arm_rates(0.0, robot.l[0], q[0], p, p_dot, p_ddot);
    let (q2d, q2dd) = arm_rates(robot.l[4], robot.l[1], q[1], p, p_dot, p_ddot);
    (Vector2::new(q1d, q2d), Vector2::new(q1dd, q2dd))
}
