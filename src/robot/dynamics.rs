//! Reduced dynamics of the closed chain (MODEL.md 1; paper eqs. (14)-(29), Ghorbel et al. 2000).
//!
//! The free system `q' = [q1, q2, q3, q4]` is the robot cut open at `P`: two serial 2R arms with
//! inertia `D'`, Coriolis `C'` and gravity `G'` (eqs. (27)-(29)). The loop closure `phi(q') = 0`
//! (eq. (20)) has Jacobian `[Phi_a, Phi_p]` with respect to (actuated, passive) joints, so
//! `rho = [I; -Phi_p^{-1} Phi_a]` maps actuated to all joint velocities and only the 2x2 `Phi_p`
//! is ever inverted. Then `D = rho^T D' rho`, `C = rho^T C' rho + rho^T D' rho_dot`,
//! `G = rho^T G'`, and `D q_ddot + C q_dot + G = tau`.

use super::kinematics::{forward_kinematics, Pose, Singularity};
use super::params::RobotParams;
use nalgebra::{Matrix2, Matrix4, SMatrix, Vector2, Vector4};

type Matrix4x2 = SMatrix<f64, 4, 2>;
type Matrix2x4 = SMatrix<f64, 2, 4>;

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
fn constraint_jacobian(
    robot: &RobotParams,
    q: &Vector2<f64>,
    pose: &Pose,
) -> (Matrix2<f64>, Matrix2<f64>) {
    let [l1, l2, l3, l4, _] = robot.l;
    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = pose.theta3.sin_cos();
    let (s4, c4) = pose.theta4.sin_cos();
    let phi_a = Matrix2::new(
        -l1 * s1 - l3 * s3,
        l2 * s2 + l4 * s4,
        l1 * c1 + l3 * c3,
        -l2 * c2 - l4 * c4,
    );
    let phi_p = Matrix2::new(-l3 * s3, l4 * s4, l3 * c3, -l4 * c4);
    (phi_a, phi_p)
}

/// The loop-closure residual `phi(q')` of eq. (20) (m): zero for every assembled pose.
pub fn loop_closure(robot: &RobotParams, q: &Vector2<f64>, pose: &Pose) -> Vector2<f64> {
    let [l1, l2, l3, l4, l5] = robot.l;
    Vector2::new(
        l1 * q[0].cos() + l3 * pose.theta3.cos() - l5 - l2 * q[1].cos() - l4 * pose.theta4.cos(),
        l1 * q[0].sin() + l3 * pose.theta3.sin() - l2 * q[1].sin() - l4 * pose.theta4.sin(),
    )
}

/// `D'`, `C'`, `G'` of the free system, eqs. (27)-(29), in the order `q' = [q1, q2, q3, q4]`
/// with `q3`, `q4` relative to the proximal links.
fn free_dynamics(
    robot: &RobotParams,
    q: &Vector2<f64>,
    pose: &Pose,
    qd_free: &Vector4<f64>,
) -> (Matrix4<f64>, Matrix4<f64>, Vector4<f64>) {
    let [m1, m2, m3, m4] = robot.m;
    let [l1, l2, _, _, _] = robot.l;
    let [lc1, lc2, lc3, lc4] = robot.lc;
    let [i1, i2, i3, i4] = robot.inertia;
    let q3 = pose.theta3 - q[0];
    let q4 = pose.theta4 - q[1];
    let (s3r, c3r) = q3.sin_cos();
    let (s4r, c4r) = q4.sin_cos();

    let d11 = m1 * lc1 * lc1 + m3 * (l1 * l1 + lc3 * lc3 + 2.0 * l1 * lc3 * c3r) + i1 + i3;
    let d13 = m3 * (lc3 * lc3 + l1 * lc3 * c3r) + i3;
    let d22 = m2 * lc2 * lc2 + m4 * (l2 * l2 + lc4 * lc4 + 2.0 * l2 * lc4 * c4r) + i2 + i4;
    let d24 = m4 * (lc4 * lc4 + l2 * lc4 * c4r) + i4;
    let d33 = m3 * lc3 * lc3 + i3;
    let d44 = m4 * lc4 * lc4 + i4;
    #[rustfmt::skip]
    let d_free = Matrix4::new(
        d11, 0.0, d13, 0.0,
        0.0, d22, 0.0, d24,
        d13, 0.0, d33, 0.0,
        0.0, d24, 0.0, d44,
    );

    let h1 = -m3 * l1 * lc3 * s3r;
    let h2 = -m4 * l2 * lc4 * s4r;
    let [q1d, q2d, q3d, q4d] = [qd_free[0], qd_free[1], qd_free[2], qd_free[3]];
    #[rustfmt::skip]
    let c_free = Matrix4::new(
        h1 * q3d, 0.0, h1 * (q1d + q3d), 0.0,
        0.0, h2 * q4d, 0.0, h2 * (q2d + q4d),
        -h1 * q1d, 0.0, 0.0, 0.0,
        0.0, -h2 * q2d, 0.0, 0.0,
    );

    let g = robot.g;
    let c1 = q[0].cos();
    let c2 = q[1].cos();
    let c3 = pose.theta3.cos();
    let c4 = pose.theta4.cos();
    let g_free = Vector4::new(
        g * ((m1 * lc1 + m3 * l1) * c1 + m3 * lc3 * c3),
        g * ((m2 * lc2 + m4 * l2) * c2 + m4 * lc4 * c4),
        g * m3 * lc3 * c3,
        g * m4 * lc4 * c4,
    );
    (d_free, c_free, g_free)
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
    let pose = forward_kinematics(robot, q)?;
    let [l1, l2, l3, l4, _] = robot.l;
    let (phi_a, phi_p) = constraint_jacobian(robot, q, &pose);
    let det = phi_p.determinant();
    if !(det.abs() / (l3 * l4) >= singular_tol) {
        return Err(Singularity::Parallel);
    }
    let phi_p_inv =
        Matrix2::new(phi_p[(1, 1)], -phi_p[(0, 1)], -phi_p[(1, 0)], phi_p[(0, 0)]) / det;
    let rho_p = -(phi_p_inv * phi_a);
    let passive_rates = rho_p * q_dot;
    let th3d = q_dot[0] + passive_rates[0];
    let th4d = q_dot[1] + passive_rates[1];

    let (s1, c1) = q[0].sin_cos();
    let (s2, c2) = q[1].sin_cos();
    let (s3, c3) = pose.theta3.sin_cos();
    let (s4, c4) = pose.theta4.sin_cos();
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
    let rho_p_dot = -(phi_p_inv * (phi_a_dot + phi_p_dot * rho_p));

    let mut rho = Matrix4x2::zeros();
    rho.fixed_view_mut::<2, 2>(0, 0)
        .copy_from(&Matrix2::identity());
    rho.fixed_view_mut::<2, 2>(2, 0).copy_from(&rho_p);
    let mut rho_dot = Matrix4x2::zeros();
    rho_dot.fixed_view_mut::<2, 2>(2, 0).copy_from(&rho_p_dot);

    let qd_free = rho * q_dot;
    let (d_free, c_free, g_free) = free_dynamics(robot, q, &pose, &qd_free);
    let rho_t = rho.transpose();
    let d = rho_t * d_free * rho;
    let c = rho_t * c_free * rho + rho_t * d_free * rho_dot;
    let g = rho_t * g_free;

    #[rustfmt::skip]
    let dp_dfree = Matrix2x4::new(
        -l1 * s1 - l3 * s3, 0.0, -l3 * s3, 0.0,
        l1 * c1 + l3 * c3, 0.0, l3 * c3, 0.0,
    );
    let jp = dp_dfree * rho;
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
pub fn potential_energy(robot: &RobotParams, q: &Vector2<f64>, pose: &Pose) -> f64 {
    let [m1, m2, m3, m4] = robot.m;
    let [l1, l2, _, _, _] = robot.l;
    let [lc1, lc2, lc3, lc4] = robot.lc;
    let (s1, s2) = (q[0].sin(), q[1].sin());
    let (s3, s4) = (pose.theta3.sin(), pose.theta4.sin());
    robot.g
        * (m1 * lc1 * s1 + m3 * (l1 * s1 + lc3 * s3) + m2 * lc2 * s2 + m4 * (l2 * s2 + lc4 * s4))
}

/// Total mechanical energy `0.5 q_dot^T D q_dot + V` (J).
pub fn total_energy(
    robot: &RobotParams,
    q: &Vector2<f64>,
    q_dot: &Vector2<f64>,
    dyn_: &Dynamics,
) -> f64 {
    0.5 * q_dot.dot(&(dyn_.d * q_dot)) + potential_energy(robot, q, &dyn_.pose)
}
