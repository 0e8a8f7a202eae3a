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

use super::kinematics::{forward_kinematics, Pose, Singularity};
use super::params::RobotParams;
use nalgebra::{Matrix2, Vector2};

/// Everything the controller and the plant need of one robot at one state.
#[derive(Clone, Copy, Debug)]
pub struct Dynamics {
    /// The assembled pose (end effector, elbows, distal angles).
    pub pose: Pose,
    /// Reduced inertia `D(q)` (kg m^2), symmetric positive definite.
    pub d: Matrix2<f64>,
    /// Reduced Coriolis and centrifugal matrix `C(q, q_dot)` (kg m^2/s).
    pub c: Matrix2<f64>,
    /// Reduced gravity torque `G(q)` (N m).
    pub g: Vector2<f64>,
    /// End-effector Jacobian `J_P = (dP/dq') rho` (m/rad): `P_dot = J_P q_dot`, and a force `F`
    /// at `P` acts as the joint torque `J_P^T F`.
    pub jp: Matrix2<f64>,
    /// Passive joint velocities `[q3_dot, q4_dot]` (rad/s).
    pub passive_rates: Vector2<f64>,
}

/// The loop-closure Jacobian blocks `(Phi_a, Phi_p)` of eq. (23) at a pose.
pub fn constraint_jacobian(robot: &RobotParams, pose: &Pose) -> (Matrix2<f64>, Matrix2<f64>) {
    let [l1, l2, l3, l4, _] = robot.l;
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    let phi_a = Matrix2::new(
        -l1 * s1 - l3 * s3,
        l2 * s2 + l4 * s4,
        l1 * c1 + l3 * c3,
        -l2 * c2 - l4 * c4,
    );
    let phi_p = Matrix2::new(-l3 * s3, l4 * s4, l3 * c3, -l4 * c4);
    (phi_a, phi_p)
}

/// The loop-closure residual `phi(q')` of eq. (20) (m), with `q3`, `q4` taken from `pose`:
/// zero for every assembled pose.
pub fn loop_closure(robot: &RobotParams, q: &Vector2<f64>, pose: &Pose) -> Vector2<f64> {
    let [l1, l2, l3, l4, l5] = robot.l;
    let passive = pose.passive();
    let (q3, q4) = (passive[0], passive[1]);
    Vector2::new(
        l1 * q[0].cos() + l3 * (q[0] + q3).cos() - l5 - l2 * q[1].cos() - l4 * (q[1] + q4).cos(),
        l1 * q[0].sin() + l3 * (q[0] + q3).sin() - l2 * q[1].sin() - l4 * (q[1] + q4).sin(),
    )
}

/// The diagonal blocks of the free system's `D'`, `C'`, `G'` (eqs. (27)-(29)) in the order
/// (actuated, passive): each block is `[arm 1, arm 2]`.
#[derive(Clone, Copy, Debug)]
pub struct FreeDynamics {
    /// `diag(d11, d22)` (kg m^2).
    pub d_aa: Vector2<f64>,
    /// `diag(d13, d24)` (kg m^2).
    pub d_ap: Vector2<f64>,
    /// `diag(d33, d44)` (kg m^2).
    pub d_pp: Vector2<f64>,
    /// `diag(c1 q3_dot, c2 q4_dot)` (kg m^2/s).
    pub c_aa: Vector2<f64>,
    /// `diag(c1 (q1_dot + q3_dot), c2 (q2_dot + q4_dot))` (kg m^2/s).
    pub c_ap: Vector2<f64>,
    /// `diag(-c1 q1_dot, -c2 q2_dot)` (kg m^2/s).
    pub c_pa: Vector2<f64>,
    /// Gravity on the actuated joints (N m).
    pub g_a: Vector2<f64>,
    /// Gravity on the passive joints (N m).
    pub g_p: Vector2<f64>,
}

/// `D'`, `C'`, `G'` of the two open arms, eqs. (27)-(29), with `q3`, `q4` relative to the
/// proximal links and `passive_rates = [q3_dot, q4_dot]`.
pub fn free_dynamics(
    robot: &RobotParams,
    pose: &Pose,
    q_dot: &Vector2<f64>,
    passive_rates: &Vector2<f64>,
) -> FreeDynamics {
    let [m1, m2, m3, m4] = robot.m;
    let [l1, l2, _, _, _] = robot.l;
    let [lc1, lc2, lc3, lc4] = robot.lc;
    let [i1, i2, i3, i4] = robot.inertia;
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    // Relative passive angles: q3 = theta3 - q1, q4 = theta4 - q2.
    let (s3r, c3r) = (s3 * c1 - c3 * s1, c3 * c1 + s3 * s1);
    let (s4r, c4r) = (s4 * c2 - c4 * s2, c4 * c2 + s4 * s2);

    let d11 = m1 * lc1 * lc1 + m3 * (l1 * l1 + lc3 * lc3 + 2.0 * l1 * lc3 * c3r) + i1 + i3;
    let d13 = m3 * (lc3 * lc3 + l1 * lc3 * c3r) + i3;
    let d22 = m2 * lc2 * lc2 + m4 * (l2 * l2 + lc4 * lc4 + 2.0 * l2 * lc4 * c4r) + i2 + i4;
    let d24 = m4 * (lc4 * lc4 + l2 * lc4 * c4r) + i4;
    let d33 = m3 * lc3 * lc3 + i3;
    let d44 = m4 * lc4 * lc4 + i4;

    let h1 = -m3 * l1 * lc3 * s3r;
    let h2 = -m4 * l2 * lc4 * s4r;
    let (q1d, q2d) = (q_dot[0], q_dot[1]);
    let (q3d, q4d) = (passive_rates[0], passive_rates[1]);

    let g = robot.g;
    FreeDynamics {
        d_aa: Vector2::new(d11, d22),
        d_ap: Vector2::new(d13, d24),
        d_pp: Vector2::new(d33, d44),
        c_aa: Vector2::new(h1 * q3d, h2 * q4d),
        c_ap: Vector2::new(h1 * (q1d + q3d), h2 * (q2d + q4d)),
        c_pa: Vector2::new(-h1 * q1d, -h2 * q2d),
        g_a: Vector2::new(
            g * ((m1 * lc1 + m3 * l1) * c1 + m3 * lc3 * c3),
            g * ((m2 * lc2 + m4 * l2) * c2 + m4 * lc4 * c4),
        ),
        g_p: Vector2::new(g * m3 * lc3 * c3, g * m4 * lc4 * c4),
    }
}

/// `diag(v) * m`: scales the rows of `m`.
fn diag_mul(v: &Vector2<f64>, m: &Matrix2<f64>) -> Matrix2<f64> {
    Matrix2::new(
        v[0] * m[(0, 0)],
        v[0] * m[(0, 1)],
        v[1] * m[(1, 0)],
        v[1] * m[(1, 1)],
    )
}

/// Forward kinematics plus the parallel-singularity check: the pose at `q` (rad), or why the
/// robot cannot be simulated there. `singular_tol` bounds
/// `|det Phi_p| / (L3 L4) = |sin(theta3 - theta4)|` from below.
pub fn assembled_pose(
    robot: &RobotParams,
    q: &Vector2<f64>,
    singular_tol: f64,
) -> Result<Pose, Singularity> {
    let pose = forward_kinematics(robot, q)?;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    if !((s3 * c4 - c3 * s4).abs() >= singular_tol) {
        return Err(Singularity::Parallel);
    }
    Ok(pose)
}

/// Reduced dynamics at actuated angles `q` (rad) and velocities `q_dot` (rad/s).
///
/// `singular_tol` is the threshold on `|det Phi_p| / (L3 L4) = |sin(theta3 - theta4)|` under
/// which the robot counts as at a parallel singularity (MODEL.md default `1e-6`).
pub fn reduced_dynamics(
    robot: &RobotParams,
    q: &Vector2<f64>,
    q_dot: &Vector2<f64>,
    singular_tol: f64,
) -> Result<Dynamics, Singularity> {
    let pose = assembled_pose(robot, q, singular_tol)?;
    let [l1, l2, l3, l4, _] = robot.l;
    let (phi_a, phi_p) = constraint_jacobian(robot, &pose);
    let det = phi_p[(0, 0)] * phi_p[(1, 1)] - phi_p[(0, 1)] * phi_p[(1, 0)];
    let inv_det = 1.0 / det;
    let phi_p_inv =
        Matrix2::new(phi_p[(1, 1)], -phi_p[(0, 1)], -phi_p[(1, 0)], phi_p[(0, 0)]) * inv_det;
    let r = -(phi_p_inv * phi_a);
    let passive_rates = r * q_dot;
    let th3d = q_dot[0] + passive_rates[0];
    let th4d = q_dot[1] + passive_rates[1];

    // R_dot from differentiating Phi_a + Phi_p R = 0.
    let (s1, c1) = pose.sc1;
    let (s2, c2) = pose.sc2;
    let (s3, c3) = pose.sc3;
    let (s4, c4) = pose.sc4;
    let phi_a_dot = Matrix2::new(
        -l1 * c1 * q_dot[0] - l3 * c3 * th3d,
        l2 * c2 * q_dot[1] + l4 * c4 * th4d,
        -l1 * s1 * q_dot[0] - l3 * s3 * th3d,
        l2 * s2 * q_dot[1] + l4 * s4 * th4d,
    );
    let phi_p_dot = Matrix2::new(
        -l3 * c3 * th3d,
        l4 * c4 * th4d,
        -l3 * s3 * th3d,
        l4 * s4 * th4d,
    );
    let r_dot = -(phi_p_inv * (phi_a_dot + phi_p_dot * r));

    let f = free_dynamics(robot, &pose, q_dot, &passive_rates);
    let rt = r.transpose();
    let dap_r = diag_mul(&f.d_ap, &r);
    let d =
        Matrix2::from_diagonal(&f.d_aa) + dap_r + dap_r.transpose() + rt * diag_mul(&f.d_pp, &r);
    let c = Matrix2::from_diagonal(&f.c_aa)
        + diag_mul(&f.c_ap, &r)
        + rt * Matrix2::from_diagonal(&f.c_pa)
        + (Matrix2::from_diagonal(&f.d_ap) + rt * Matrix2::from_diagonal(&f.d_pp)) * r_dot;
    let g = f.g_a + rt * f.g_p;

    // P = B + L3 (cos theta3, sin theta3): dP/dq' has columns for q1 and q3 only.
    let dp_dq1 = Vector2::new(-l1 * s1 - l3 * s3, l1 * c1 + l3 * c3);
    let dp_dq3 = Vector2::new(-l3 * s3, l3 * c3);
    let jp = Matrix2::new(
        dp_dq1[0] + dp_dq3[0] * r[(0, 0)],
        dp_dq3[0] * r[(0, 1)],
        dp_dq1[1] + dp_dq3[1] * r[(0, 0)],
        dp_dq3[1] * r[(0, 1)],
    );
    Ok(Dynamics {
        pose,
        d,
        c,
        g,
        jp,
        passive_rates,
    })
}

/// Potential energy of the four link centres of mass (J), zero at `y = 0`.
pub fn potential_energy(robot: &RobotParams, pose: &Pose) -> f64 {
    let [m1, m2, m3, m4] = robot.m;
    let [l1, l2, _, _, _] = robot.l;
    let [lc1, lc2, lc3, lc4] = robot.lc;
    let (s1, s2) = (pose.sc1.0, pose.sc2.0);
    let (s3, s4) = (pose.sc3.0, pose.sc4.0);
    robot.g
        * (m1 * lc1 * s1 + m3 * (l1 * s1 + lc3 * s3) + m2 * lc2 * s2 + m4 * (l2 * s2 + lc4 * s4))
}

/// Total mechanical energy `0.5 q_dot^T D q_dot + V` (J).
pub fn total_energy(robot: &RobotParams, q_dot: &Vector2<f64>, dynamics: &Dynamics) -> f64 {
    0.5 * q_dot.dot(&(dynamics.d * q_dot)) + potential_energy(robot, &dynamics.pose)
}
