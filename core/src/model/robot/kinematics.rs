//! Forward and inverse kinematics of the five-bar (MODEL.md 1).
//!
//! Forward kinematics intersects the circles `(B, L3)` and `(D, L4)` and keeps the point on the
//! left of the directed segment `B -> D` ("P points up", the paper's Fig. 2). That is the paper's
//! eqs. (11)-(13) with the sign typo of eq. (10) corrected, but without their division by
//! `B_x - D_x`. Inverse kinematics is eq. (8) with `sigma1 = +1`, `sigma2 = -1`, written in the
//! cancellation-free form wherever the printed one would lose digits.
//!
//! Every function is generic over [`Real`]: `f64` for one robot, a lane type for one robot per
//! lane. Where a lane cannot be computed (no assembly, a point out of reach) the function says
//! so in a mask and its value there is meaningless.

use super::params::RobotParams;
use crate::real::{Mask, Real, Vec2};

/// The assembled configuration of one robot at given actuated angles.
///
/// The distal links' absolute angles `theta3 = q1 + q3`, `theta4 = q2 + q4` are kept as their
/// sines and cosines, read off the link vectors `P - B = L3 (cos theta3, sin theta3)` and
/// `P - D = L4 (cos theta4, sin theta4)`: the dynamics needs nothing else, and no `atan2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose<R = f64> {
    /// End effector `P` (m).
    pub p: Vec2<R>,
    /// Elbow of the left arm, `B = A + L1 (cos q1, sin q1)` (m).
    pub b: Vec2<R>,
    /// Elbow of the right arm, `D = E + L2 (cos q2, sin q2)` (m).
    pub d: Vec2<R>,
    /// `(sin q1, cos q1)`.
    pub sc1: (R, R),
    /// `(sin q2, cos q2)`.
    pub sc2: (R, R),
    /// `(sin theta3, cos theta3)` of distal link 3.
    pub sc3: (R, R),
    /// `(sin theta4, cos theta4)` of distal link 4.
    pub sc4: (R, R),
}

impl Pose<f64> {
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
    pub fn passive(&self) -> Vec2<f64> {
        let (s1, c1) = self.sc1;
        let (s2, c2) = self.sc2;
        let (s3, c3) = self.sc3;
        let (s4, c4) = self.sc4;
        Vec2::new(
            (s3 * c1 - c3 * s1).atan2(c3 * c1 + s3 * s1),
            (s4 * c2 - c4 * s2).atan2(c4 * c2 + s4 * s2),
        )
    }

    /// The pose at `q` (rad), or why the robot cannot be simulated there: forward kinematics
    /// and the parallel-singularity check under `singular_tol` together.
    pub fn checked(
        robot: &RobotParams,
        q: &Vec2<f64>,
        singular_tol: f64,
    ) -> Result<Self, Singularity> {
        let (pose, unassemblable) = forward_kinematics(robot, q);
        if unassemblable {
            Err(Singularity::Unassemblable)
        } else if parallel_singular(&pose, singular_tol) {
            Err(Singularity::Parallel)
        } else {
            Ok(pose)
        }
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

/// The terms of a robot's link lengths that [`forward_kinematics`] needs, formed once per
/// robot instead of at every evaluation: each is the subexpression the evaluation would form,
/// in the same order, so the pose is the same bits either way (a division saved is the
/// largest part: two of the four in each evaluation).
#[derive(Clone, Copy, Debug)]
pub struct LinkTerms<R = f64> {
    /// `L3^2` (m^2).
    pub l3_sq: R,
    /// `L3^2 - L4^2` (m^2).
    pub l3_sq_less_l4_sq: R,
    /// `1 / L3` (1/m).
    pub inv_l3: R,
    /// `1 / L4` (1/m).
    pub inv_l4: R,
}

impl<R: Real> LinkTerms<R> {
    /// The terms of `robot`.
    #[inline(always)]
    pub fn of(robot: &RobotParams<R>) -> Self {
        let [_, _, l3, l4, _] = robot.l;
        LinkTerms {
            l3_sq: l3 * l3,
            l3_sq_less_l4_sq: l3 * l3 - l4 * l4,
            inv_l3: R::splat(1.0) / l3,
            inv_l4: R::splat(1.0) / l4,
        }
    }
}

/// Forward kinematics: the assembled pose for actuated angles `q = [q1, q2]` (rad), and the
/// lanes where the loop cannot close.
#[inline(always)]
pub fn forward_kinematics<R: Real>(robot: &RobotParams<R>, q: &Vec2<R>) -> (Pose<R>, R::Mask) {
    forward_kinematics_of(robot, &LinkTerms::of(robot), q)
}

/// [`forward_kinematics`] with the robot's [`LinkTerms`] formed beforehand.
#[inline(always)]
pub fn forward_kinematics_of<R: Real>(
    robot: &RobotParams<R>,
    links: &LinkTerms<R>,
    q: &Vec2<R>,
) -> (Pose<R>, R::Mask) {
    let [l1, l2, _, _, l5] = robot.l;
    let (s1, c1) = q.x.sin_cos();
    let (s2, c2) = q.y.sin_cos();
    let b = Vec2::new(l1 * c1, l1 * s1);
    let d = Vec2::new(l5 + l2 * c2, l2 * s2);
    let bd = d - b;
    let dist2 = bd.norm_squared();
    let dist = dist2.sqrt();
    // Distance from B, along B->D, to the chord through the two intersections.
    let a = (links.l3_sq_less_l4_sq + dist2) / (dist * 2.0);
    let h2 = links.l3_sq - a * a;
    let unassemblable = !(dist.gt(R::zero()) & h2.ge(R::zero()));
    let h = h2.sqrt();
    let u = bd * (R::splat(1.0) / dist);
    let left = Vec2::new(-u.y, u.x);
    let p = b + u * a + left * h;
    let pb = (p - b) * links.inv_l3;
    let pd = (p - d) * links.inv_l4;
    let pose = Pose {
        p,
        b,
        d,
        sc1: (s1, c1),
        sc2: (s2, c2),
        sc3: (pb.y, pb.x),
        sc4: (pd.y, pd.x),
    };
    (pose, unassemblable)
}

/// The lanes at a parallel singularity: `|det Phi_p| / (L3 L4) = |sin(theta3 - theta4)|` under
/// `singular_tol` (or not a number).
#[inline(always)]
pub fn parallel_singular<R: Real>(pose: &Pose<R>, singular_tol: R) -> R::Mask {
    !parallel_singular_margin(pose).ge(singular_tol)
}

/// `|det Phi_p| / (L3 L4) = |sin(theta3 - theta4)|`: 0 at a parallel singularity, 1 with the
/// distal links at right angles.
#[inline(always)]
pub fn parallel_singular_margin<R: Real>(pose: &Pose<R>) -> R {
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    (s3 * c4 - c3 * s4).abs()
}

/// One root of `a z^2 + b z + c = 0`, `z = (-b + sigma sqrt(b^2 - 4ac)) / (2a)`, evaluated in
/// whichever of its two algebraically equal forms does not cancel. Returns `q = 2 atan(z)` (rad)
/// and the lanes without a real root.
///
/// When `a -> 0` with no cancellation the printed form tends to `+-inf` and `atan` gives the
/// correct `+-pi`; when the signs cancel the form `2c / (-b - sigma sqrt(..))` is used instead.
#[inline(always)]
pub fn half_angle_root<R: Real>(a: R, b: R, c: R, sigma: f64) -> (R, R::Mask) {
    let disc = b * b - a * c * 4.0;
    let no_root = !disc.ge(R::zero());
    let s = disc.sqrt() * sigma;
    let printed = (-b + s) / (a * 2.0);
    let cancellation_free = c * 2.0 / (-b - s);
    let z = R::select((-b * sigma).gt(R::zero()), printed, cancellation_free);
    (z.atan() * 2.0, no_root)
}

/// The half-angle quadratics `a z^2 + b z + c = 0` of eq. (8), `z = tan(q_k / 2)`, of the left
/// arm (joint 1) and the right arm (joint 2) for `P` at `point` (m).
#[inline(always)]
pub fn ik_quadratics<R: Real>(robot: &RobotParams<R>, point: &Vec2<R>) -> [(R, R, R); 2] {
    let [l1, l2, l3, l4, l5] = robot.l;
    let (x, y) = (point.x, point.y);
    let r2 = x * x + y * y;
    let a1 = r2 + l1 * l1 - l3 * l3 + x * 2.0 * l1;
    let b1 = -(y * 4.0) * l1;
    let c1 = r2 + l1 * l1 - l3 * l3 - x * 2.0 * l1;
    let base2 = r2 + l2 * l2 - l4 * l4 + l5 * l5 - x * 2.0 * l5;
    let a2 = base2 - l2 * 2.0 * (l5 - x);
    let b2 = -(y * 4.0) * l2;
    let c2 = base2 + l2 * 2.0 * (l5 - x);
    [(a1, b1, c1), (a2, b2, c2)]
}

/// Inverse kinematics, eq. (8): actuated angles `[q1, q2]` (rad) that put `P` at `point` (m),
/// both elbows outward (`sigma1 = +1`, `sigma2 = -1`), and the lanes where `point` is out of
/// reach.
#[inline(always)]
pub fn inverse_kinematics<R: Real>(robot: &RobotParams<R>, point: &Vec2<R>) -> (Vec2<R>, R::Mask) {
    let [(a1, b1, c1), (a2, b2, c2)] = ik_quadratics(robot, point);
    let (q1, bad1) = half_angle_root(a1, b1, c1, 1.0);
    let (q2, bad2) = half_angle_root(a2, b2, c2, -1.0);
    (Vec2::new(q1, q2), bad1 | bad2)
}

/// Each arm's discriminant `b^2 - 4ac` of [`ik_quadratics`] relative to its scale
/// `b^2 + 4 |ac|`: negative out of reach, 0 with the arm stretched or folded onto its distal
/// link (a serial singularity, where `q_dot` is unbounded), up to 1 well inside.
pub fn reach_margins(robot: &RobotParams, point: &Vec2<f64>) -> [f64; 2] {
    ik_quadratics(robot, point).map(|(a, b, c)| {
        let scale = b * b + 4.0 * (a * c).abs();
        (b * b - 4.0 * a * c) / scale
    })
}

/// Joint velocity and acceleration of one arm that keep its distal link's far end on a moving
/// point, from differentiating the constraint `|P - elbow| = L_distal` (eqs. (6)-(7)) once and
/// twice (the distal length drops out). `base_x` is the arm's base (`0` for joint 1, `L5` for
/// joint 2), `l` its proximal link length (m). Returns `(q_dot, q_ddot)` in rad/s, rad/s^2.
#[inline(always)]
pub fn arm_rates<R: Real>(
    base_x: R,
    l: R,
    q: R,
    p: &Vec2<R>,
    p_dot: &Vec2<R>,
    p_ddot: &Vec2<R>,
) -> (R, R) {
    let (s, c) = q.sin_cos();
    // u, v: the distal link vector P - elbow.
    let u = p.x - base_x - l * c;
    let v = p.y - l * s;
    let den = l * (u * s - v * c);
    let q_dot = -(u * p_dot.x + v * p_dot.y) / den;
    let u_dot = p_dot.x + l * s * q_dot;
    let v_dot = p_dot.y - l * c * q_dot;
    let q_ddot = -(u_dot * u_dot
        + v_dot * v_dot
        + u * p_ddot.x
        + v * p_ddot.y
        + l * q_dot * q_dot * (u * c + v * s))
        / den;
    (q_dot, q_ddot)
}

/// Joint-space velocity and acceleration `([q1_dot, q2_dot], [q1_ddot, q2_ddot])` for an end
/// effector moving with `p_dot` (m/s) and `p_ddot` (m/s^2) at actuated angles `q` (rad).
#[inline(always)]
pub fn inverse_rates<R: Real>(
    robot: &RobotParams<R>,
    q: &Vec2<R>,
    p: &Vec2<R>,
    p_dot: &Vec2<R>,
    p_ddot: &Vec2<R>,
) -> (Vec2<R>, Vec2<R>) {
    let (q1d, q1dd) = arm_rates(R::zero(), robot.l[0], q.x, p, p_dot, p_ddot);
    let (q2d, q2dd) = arm_rates(robot.l[4], robot.l[1], q.y, p, p_dot, p_ddot);
    (Vec2::new(q1d, q2d), Vec2::new(q1dd, q2dd))
}

/// The f64 form of [`inverse_kinematics`]: `None` when `point` is out of reach.
pub fn inverse_kinematics_checked(robot: &RobotParams, point: &Vec2<f64>) -> Option<Vec2<f64>> {
    let (q, out_of_reach) = inverse_kinematics(robot, point);
    (!out_of_reach.any()).then_some(q)
}
