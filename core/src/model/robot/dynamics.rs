//! Reduced dynamics of the closed chain (MODEL.md 1; paper eqs. (14)-(29), Ghorbel et al. 2000).
//!
//! The free system `q' = [q1, q2, q3, q4]` is the robot cut open at `P`: two serial 2R arms with
//! inertia `D'`, Coriolis `C'` and gravity `G'` (eqs. (27)-(29)). The loop closure `phi(q') = 0`
//! (eq. (20)) has Jacobian `[Phi_a, Phi_p]` with respect to (actuated, passive) joints, so
//! `rho = [I; R]` with `R = -Phi_p^{-1} Phi_a` maps actuated to all joint velocities, and only
//! the 2x2 `Phi_p` is ever inverted. Then `D = rho^T D' rho`, `C = rho^T C' rho + rho^T D' rho_dot`,
//! `G = rho^T G'`, and `D q_ddot + C q_dot + G = tau`.
//!
//! In the order (actuated, passive) every 2x2 block of `D'` and `C'` is diagonal (each arm
//! couples its own proximal and distal joint only), so the products are written blockwise:
//! with `D' = [[Daa, Dap], [Dap, Dpp]]` and `rho_dot = [0; R_dot]`,
//! `D = Daa + Dap R + R^T Dap + R^T Dpp R`, `C = Caa + Cap R + R^T Cpa + (Dap + R^T Dpp) R_dot`
//! (`Cpp = 0`), `G = Ga + R^T Gp`. This is eqs. (17)-(19) without the multiplications by zero.

use super::kinematics::{forward_kinematics_of, parallel_singular, LinkTerms, Pose, Singularity};
use super::params::RobotParams;
use crate::real::{Mat2, Real, Vec2};

/// Everything the controller and the plant need of one robot at one state.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics<R = f64> {
    /// The assembled pose (end effector, elbows, distal angles).
    pub pose: Pose<R>,
    /// Reduced inertia `D(q)` (kg m^2), symmetric positive definite.
    pub d: Mat2<R>,
    /// Reduced Coriolis and centrifugal matrix `C(q, q_dot)` (kg m^2/s).
    pub c: Mat2<R>,
    /// `C(q, q_dot) q_dot` (N m), formed without `C`: what the torque of computed torque
    /// needs (MODEL.md 4), and cheaper (docs/MODEL.md, "Engine notes").
    pub c_q_dot: Vec2<R>,
    /// Reduced gravity torque `G(q)` (N m).
    pub g: Vec2<R>,
    /// End-effector Jacobian `J_P = (dP/dq') rho` (m/rad): `P_dot = J_P q_dot`, and a force `F`
    /// at `P` acts as the joint torque `J_P^T F`.
    pub jp: Mat2<R>,
    /// `J_P_dot q_dot` (m/s^2): the end effector's acceleration when the actuated joints'
    /// accelerations are zero, so that `P_ddot = J_P q_ddot + J_P_dot q_dot` (the payload's
    /// Coriolis terms of MODEL.md 10.3).
    pub jp_dot_q_dot: Vec2<R>,
    /// Passive joint velocities `[q3_dot, q4_dot]` (rad/s).
    pub passive_rates: Vec2<R>,
}

/// The loop-closure Jacobian blocks `(Phi_a, Phi_p)` of eq. (23) at a pose.
#[inline(always)]
pub fn constraint_jacobian<R: Real>(robot: &RobotParams<R>, pose: &Pose<R>) -> (Mat2<R>, Mat2<R>) {
    let [l1, l2, l3, l4, _] = robot.l;
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    let phi_a = Mat2::new(
        -(l1 * s1) - l3 * s3,
        l2 * s2 + l4 * s4,
        l1 * c1 + l3 * c3,
        -(l2 * c2) - l4 * c4,
    );
    let phi_p = Mat2::new(-(l3 * s3), l4 * s4, l3 * c3, -(l4 * c4));
    (phi_a, phi_p)
}

/// The loop-closure residual `phi(q')` of eq. (20) (m), with `q3`, `q4` taken from `pose`:
/// zero for every assembled pose.
pub fn loop_closure(robot: &RobotParams, q: &Vec2<f64>, pose: &Pose) -> Vec2<f64> {
    let [l1, l2, l3, l4, l5] = robot.l;
    let passive = pose.passive();
    let (q3, q4) = (passive.x, passive.y);
    Vec2::new(
        l1 * q.x.cos() + l3 * (q.x + q3).cos() - l5 - l2 * q.y.cos() - l4 * (q.y + q4).cos(),
        l1 * q.x.sin() + l3 * (q.x + q3).sin() - l2 * q.y.sin() - l4 * (q.y + q4).sin(),
    )
}

/// The diagonal blocks of the free system's `D'`, `C'`, `G'` (eqs. (27)-(29)) in the order
/// (actuated, passive): each block is `[arm 1, arm 2]`.
#[derive(Clone, Copy, Debug)]
pub struct FreeDynamics<R = f64> {
    /// `diag(d11, d22)` (kg m^2).
    pub d_aa: Vec2<R>,
    /// `diag(d13, d24)` (kg m^2).
    pub d_ap: Vec2<R>,
    /// `diag(d33, d44)` (kg m^2).
    pub d_pp: Vec2<R>,
    /// `diag(c1 q3_dot, c2 q4_dot)` (kg m^2/s).
    pub c_aa: Vec2<R>,
    /// `diag(c1 (q1_dot + q3_dot), c2 (q2_dot + q4_dot))` (kg m^2/s).
    pub c_ap: Vec2<R>,
    /// `diag(-c1 q1_dot, -c2 q2_dot)` (kg m^2/s).
    pub c_pa: Vec2<R>,
    /// Gravity on the actuated joints (N m).
    pub g_a: Vec2<R>,
    /// Gravity on the passive joints (N m).
    pub g_p: Vec2<R>,
}

/// The products of a robot's masses and lengths that [`free_dynamics`] needs, each
/// `[arm 1, arm 2]`, and the lengths' [`LinkTerms`] that its kinematics needs, formed once per
/// robot instead of at every evaluation. Each is the very subexpression of eqs. (27)-(29) (and
/// of the kinematics) that the evaluation would form, in the same order, so the dynamics are
/// the same bits either way.
#[derive(Clone, Copy, Debug)]
pub struct InertiaTerms<R = f64> {
    /// `m1 lc1^2`, `m2 lc2^2` (kg m^2).
    pub proximal: [R; 2],
    /// `l1^2 + lc3^2`, `l2^2 + lc4^2` (m^2).
    pub reach: [R; 2],
    /// `2 l1 lc3`, `2 l2 lc4` (m^2).
    pub reach_cross: [R; 2],
    /// `lc3^2`, `lc4^2` (m^2).
    pub distal: [R; 2],
    /// `l1 lc3`, `l2 lc4` (m^2).
    pub distal_cross: [R; 2],
    /// `d33 = m3 lc3^2 + i3`, `d44` (kg m^2).
    pub d_pp: [R; 2],
    /// `-m3 l1 lc3`, `-m4 l2 lc4` (kg m^2): the Coriolis coefficient per `sin q3`, `sin q4`.
    pub h: [R; 2],
    /// `m1 lc1 + m3 l1`, `m2 lc2 + m4 l2` (kg m).
    pub g_proximal: [R; 2],
    /// `m3 lc3`, `m4 lc4` (kg m).
    pub g_distal: [R; 2],
    /// `g m3 lc3`, `g m4 lc4` (N m).
    pub g_passive: [R; 2],
    /// `m3`, `m4` (kg).
    pub m_distal: [R; 2],
    /// `i1`, `i2` (kg m^2).
    pub i_proximal: [R; 2],
    /// `i3`, `i4` (kg m^2).
    pub i_distal: [R; 2],
    /// Gravity (m/s^2).
    pub g: R,
    /// The link lengths' terms of [`forward_kinematics_of`].
    pub links: LinkTerms<R>,
}

impl<R: Real> InertiaTerms<R> {
    /// The terms of `robot`.
    #[inline(always)]
    pub fn of(robot: &RobotParams<R>) -> Self {
        let [m1, m2, m3, m4] = robot.m;
        let [l1, l2, _, _, _] = robot.l;
        let [lc1, lc2, lc3, lc4] = robot.lc;
        let [i1, i2, i3, i4] = robot.inertia;
        let g = robot.g;
        InertiaTerms {
            proximal: [m1 * lc1 * lc1, m2 * lc2 * lc2],
            reach: [l1 * l1 + lc3 * lc3, l2 * l2 + lc4 * lc4],
            reach_cross: [l1 * 2.0 * lc3, l2 * 2.0 * lc4],
            distal: [lc3 * lc3, lc4 * lc4],
            distal_cross: [l1 * lc3, l2 * lc4],
            d_pp: [m3 * lc3 * lc3 + i3, m4 * lc4 * lc4 + i4],
            h: [-m3 * l1 * lc3, -m4 * l2 * lc4],
            g_proximal: [m1 * lc1 + m3 * l1, m2 * lc2 + m4 * l2],
            g_distal: [m3 * lc3, m4 * lc4],
            g_passive: [g * m3 * lc3, g * m4 * lc4],
            m_distal: [m3, m4],
            i_proximal: [i1, i2],
            i_distal: [i3, i4],
            g,
            links: LinkTerms::of(robot),
        }
    }
}

/// `D'`, `C'`, `G'` of the two open arms, eqs. (27)-(29), with `q3`, `q4` relative to the
/// proximal links and `passive_rates = [q3_dot, q4_dot]`, from the robot's [`InertiaTerms`].
#[inline(always)]
pub fn free_dynamics<R: Real>(
    k: &InertiaTerms<R>,
    pose: &Pose<R>,
    q_dot: &Vec2<R>,
    passive_rates: &Vec2<R>,
) -> FreeDynamics<R> {
    let [m3, m4] = k.m_distal;
    let [i1, i2] = k.i_proximal;
    let [i3, i4] = k.i_distal;
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    // Relative passive angles: q3 = theta3 - q1, q4 = theta4 - q2.
    let (s3r, c3r) = (s3 * c1 - c3 * s1, c3 * c1 + s3 * s1);
    let (s4r, c4r) = (s4 * c2 - c4 * s2, c4 * c2 + s4 * s2);

    // d11 = m1 lc1^2 + m3 (l1^2 + lc3^2 + 2 l1 lc3 cos q3) + i1 + i3, and so on.
    let d11 = k.proximal[0] + m3 * (k.reach[0] + k.reach_cross[0] * c3r) + i1 + i3;
    let d13 = m3 * (k.distal[0] + k.distal_cross[0] * c3r) + i3;
    let d22 = k.proximal[1] + m4 * (k.reach[1] + k.reach_cross[1] * c4r) + i2 + i4;
    let d24 = m4 * (k.distal[1] + k.distal_cross[1] * c4r) + i4;

    let h1 = k.h[0] * s3r;
    let h2 = k.h[1] * s4r;
    let (q1d, q2d) = (q_dot.x, q_dot.y);
    let (q3d, q4d) = (passive_rates.x, passive_rates.y);

    let g = k.g;
    FreeDynamics {
        d_aa: Vec2::new(d11, d22),
        d_ap: Vec2::new(d13, d24),
        d_pp: Vec2::new(k.d_pp[0], k.d_pp[1]),
        c_aa: Vec2::new(h1 * q3d, h2 * q4d),
        c_ap: Vec2::new(h1 * (q1d + q3d), h2 * (q2d + q4d)),
        c_pa: Vec2::new(-h1 * q1d, -h2 * q2d),
        g_a: Vec2::new(
            g * (k.g_proximal[0] * c1 + k.g_distal[0] * c3),
            g * (k.g_proximal[1] * c2 + k.g_distal[1] * c4),
        ),
        g_p: Vec2::new(k.g_passive[0] * c3, k.g_passive[1] * c4),
    }
}

/// Forward kinematics plus the parallel-singularity check: the pose at `q` (rad), and the lanes
/// that cannot be simulated there (no assembly, or `|det Phi_p| / (L3 L4) =
/// |sin(theta3 - theta4)|` under `singular_tol`).
#[inline(always)]
pub fn assembled_pose<R: Real>(
    robot: &RobotParams<R>,
    q: &Vec2<R>,
    singular_tol: R,
) -> (Pose<R>, R::Mask) {
    assembled_pose_of(robot, &LinkTerms::of(robot), q, singular_tol)
}

/// [`assembled_pose`] with the robot's [`LinkTerms`] formed beforehand.
#[inline(always)]
pub fn assembled_pose_of<R: Real>(
    robot: &RobotParams<R>,
    links: &LinkTerms<R>,
    q: &Vec2<R>,
    singular_tol: R,
) -> (Pose<R>, R::Mask) {
    let (pose, unassemblable) = forward_kinematics_of(robot, links, q);
    let singular = unassemblable | parallel_singular(&pose, singular_tol);
    (pose, singular)
}

/// Reduced dynamics at actuated angles `q` (rad) and velocities `q_dot` (rad/s), and the lanes
/// that are singular there (see [`assembled_pose`]; MODEL.md default `singular_tol = 1e-6`).
#[inline(always)]
pub fn reduced_dynamics<R: Real>(
    robot: &RobotParams<R>,
    q: &Vec2<R>,
    q_dot: &Vec2<R>,
    singular_tol: R,
) -> (Dynamics<R>, R::Mask) {
    reduced_dynamics_of(robot, &InertiaTerms::of(robot), q, q_dot, singular_tol)
}

/// [`reduced_dynamics`] with the robot's [`InertiaTerms`] formed beforehand.
#[inline(always)]
pub fn reduced_dynamics_of<R: Real>(
    robot: &RobotParams<R>,
    terms: &InertiaTerms<R>,
    q: &Vec2<R>,
    q_dot: &Vec2<R>,
    singular_tol: R,
) -> (Dynamics<R>, R::Mask) {
    let (pose, singular) = assembled_pose_of(robot, &terms.links, q, singular_tol);
    let rates = chain_rates(robot, &pose, q_dot);
    (dynamics_with_rates(terms, &pose, q_dot, &rates), singular)
}

/// What the loop closure gives at a pose and actuated velocities before any mass enters: the
/// map from actuated to passive velocities, its rate, and the end effector's Jacobian. It
/// depends on the link lengths only, so a model and a plant of the same lengths at the same
/// state share it (the plant mode's control instants, `cpu::plant`).
#[derive(Clone, Copy, Debug)]
pub struct ChainRates<R = f64> {
    /// `R = -Phi_p^{-1} Phi_a` (1): passive joint velocities per actuated joint velocity.
    pub r: Mat2<R>,
    /// `R_dot` (1/s).
    pub r_dot: Mat2<R>,
    /// `R_dot q_dot` (rad/s^2).
    pub r_dot_q_dot: Vec2<R>,
    /// Passive joint velocities `[q3_dot, q4_dot] = R q_dot` (rad/s).
    pub passive_rates: Vec2<R>,
    /// End-effector Jacobian `J_P` (m/rad), as in [`Dynamics::jp`].
    pub jp: Mat2<R>,
    /// `J_P_dot q_dot` (m/s^2), as in [`Dynamics::jp_dot_q_dot`].
    pub jp_dot_q_dot: Vec2<R>,
}

/// The [`ChainRates`] at an assembled `pose` and actuated velocities `q_dot` (rad/s).
#[inline(always)]
pub fn chain_rates<R: Real>(
    robot: &RobotParams<R>,
    pose: &Pose<R>,
    q_dot: &Vec2<R>,
) -> ChainRates<R> {
    let [l1, l2, l3, l4, _] = robot.l;
    let (phi_a, phi_p) = constraint_jacobian(robot, pose);
    let det = phi_p.m00 * phi_p.m11 - phi_p.m01 * phi_p.m10;
    let inv_det = R::splat(1.0) / det;
    let phi_p_inv = Mat2::new(phi_p.m11, -phi_p.m01, -phi_p.m10, phi_p.m00).scale(inv_det);
    let r = -(phi_p_inv * phi_a);
    let passive_rates = r * *q_dot;
    let th3d = q_dot.x + passive_rates.x;
    let th4d = q_dot.y + passive_rates.y;

    // R_dot from differentiating Phi_a + Phi_p R = 0.
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    let phi_a_dot = Mat2::new(
        -(l1 * c1 * q_dot.x) - l3 * c3 * th3d,
        l2 * c2 * q_dot.y + l4 * c4 * th4d,
        -(l1 * s1 * q_dot.x) - l3 * s3 * th3d,
        l2 * s2 * q_dot.y + l4 * s4 * th4d,
    );
    let phi_p_dot = Mat2::new(
        -(l3 * c3 * th3d),
        l4 * c4 * th4d,
        -(l3 * s3 * th3d),
        l4 * s4 * th4d,
    );
    let r_dot = -(phi_p_inv * (phi_a_dot + phi_p_dot * r));
    // rho_dot q_dot = (0, R_dot q_dot), from matrix-vector products only.
    let r_dot_q_dot = -(phi_p_inv * (phi_a_dot * *q_dot + phi_p_dot * passive_rates));

    // P = B + L3 (cos theta3, sin theta3): dP/dq' has columns for q1 and q3 only.
    let dp_dq1 = Vec2::new(-(l1 * s1) - l3 * s3, l1 * c1 + l3 * c3);
    let dp_dq3 = Vec2::new(-(l3 * s3), l3 * c3);
    let jp = Mat2::new(
        dp_dq1.x + dp_dq3.x * r.m00,
        dp_dq3.x * r.m01,
        dp_dq1.y + dp_dq3.y * r.m00,
        dp_dq3.y * r.m01,
    );
    // P_ddot at q_ddot = 0: link 1 turns at q1_dot, link 3 at th3d with angular
    // acceleration R_dot q_dot (the actuated one being zero).
    let w1 = l1 * q_dot.x * q_dot.x;
    let w3 = l3 * th3d * th3d;
    let a3 = l3 * r_dot_q_dot.x;
    let jp_dot_q_dot = Vec2::new(
        -(w1 * c1) - a3 * s3 - w3 * c3,
        -(w1 * s1) + a3 * c3 - w3 * s3,
    );
    ChainRates {
        r,
        r_dot,
        r_dot_q_dot,
        passive_rates,
        jp,
        jp_dot_q_dot,
    }
}

/// [`reduced_dynamics`] at an assembled `pose`.
#[inline(always)]
pub fn dynamics_at_pose<R: Real>(
    robot: &RobotParams<R>,
    pose: &Pose<R>,
    q_dot: &Vec2<R>,
) -> Dynamics<R> {
    let rates = chain_rates(robot, pose, q_dot);
    dynamics_with_rates(&InertiaTerms::of(robot), pose, q_dot, &rates)
}

/// [`dynamics_at_pose`] from the pose's [`ChainRates`] at `q_dot` and the robot's
/// [`InertiaTerms`]: the masses' part only.
#[inline(always)]
pub fn dynamics_with_rates<R: Real>(
    terms: &InertiaTerms<R>,
    pose: &Pose<R>,
    q_dot: &Vec2<R>,
    rates: &ChainRates<R>,
) -> Dynamics<R> {
    let ChainRates {
        r,
        r_dot,
        r_dot_q_dot,
        passive_rates,
        jp,
        jp_dot_q_dot,
    } = *rates;
    let f = free_dynamics(terms, pose, q_dot, &passive_rates);
    let rt = r.transpose();
    let dap_r = r.scale_rows(f.d_ap);
    let d = Mat2::from_diagonal(f.d_aa) + dap_r + dap_r.transpose() + rt * r.scale_rows(f.d_pp);
    let c = Mat2::from_diagonal(f.c_aa)
        + r.scale_rows(f.c_ap)
        + rt * Mat2::from_diagonal(f.c_pa)
        + (Mat2::from_diagonal(f.d_ap) + rt * Mat2::from_diagonal(f.d_pp)) * r_dot;
    let g = f.g_a + rt * f.g_p;
    // C q_dot = rho^T (C' rho q_dot + D' rho_dot q_dot), with rho q_dot = (q_dot, passive
    // rates) and rho_dot q_dot = (0, R_dot q_dot): matrix-vector products only.
    let v_a = f.c_aa.component_mul(*q_dot)
        + f.c_ap.component_mul(passive_rates)
        + f.d_ap.component_mul(r_dot_q_dot);
    let v_p = f.c_pa.component_mul(*q_dot) + f.d_pp.component_mul(r_dot_q_dot);
    let c_q_dot = v_a + rt * v_p;
    Dynamics {
        pose: *pose,
        d,
        c,
        c_q_dot,
        g,
        jp,
        jp_dot_q_dot,
        passive_rates,
    }
}

impl Dynamics<f64> {
    /// [`reduced_dynamics`] of one robot, or why it cannot be simulated at `q`.
    pub fn checked(
        robot: &RobotParams,
        q: &Vec2<f64>,
        q_dot: &Vec2<f64>,
        singular_tol: f64,
    ) -> Result<Self, Singularity> {
        let pose = Pose::checked(robot, q, singular_tol)?;
        Ok(dynamics_at_pose(robot, &pose, q_dot))
    }
}

/// Potential energy of the four link centres of mass (J), zero at `y = 0`.
#[inline(always)]
pub fn potential_energy<R: Real>(robot: &RobotParams<R>, pose: &Pose<R>) -> R {
    let [m1, m2, m3, m4] = robot.m;
    let [l1, l2, _, _, _] = robot.l;
    let [lc1, lc2, lc3, lc4] = robot.lc;
    let (s1, s2) = (pose.sc1.0, pose.sc2.0);
    let (s3, s4) = (pose.sc3.0, pose.sc4.0);
    robot.g
        * (m1 * lc1 * s1 + m3 * (l1 * s1 + lc3 * s3) + m2 * lc2 * s2 + m4 * (l2 * s2 + lc4 * s4))
}

/// Total mechanical energy `0.5 q_dot^T D q_dot + V` (J).
#[inline(always)]
pub fn total_energy<R: Real>(robot: &RobotParams<R>, q_dot: &Vec2<R>, dynamics: &Dynamics<R>) -> R {
    q_dot.dot(dynamics.d * *q_dot) * 0.5 + potential_energy(robot, &dynamics.pose)
}
