// Mirrors core/src/model/robot/dynamics.rs (MODEL.md 1; paper eqs. (14)-(29)), blockwise as
// there: in the order (actuated, passive) every block of D' and C' is diagonal, so rho = [I; R]
// products are written per block. WGSL matrices are column-major; `rows2` builds one from its
// rows so the code reads like nalgebra's Matrix2::new(m11, m12, m21, m22).

const SING_NONE: u32 = 0u;
const SING_UNASSEMBLABLE: u32 = 1u;
const SING_PARALLEL: u32 = 2u;

fn rows2(a11: f32, a12: f32, a21: f32, a22: f32) -> mat2x2<f32> {
    return mat2x2<f32>(vec2<f32>(a11, a21), vec2<f32>(a12, a22));
}


struct Dynamics {
    pose: Pose,
    d: mat2x2<f32>,
    c: mat2x2<f32>,
    g: vec2<f32>,
    jp: mat2x2<f32>,
    jp_dot_q_dot: vec2<f32>,
    passive_rates: vec2<f32>,
    singular: u32, // SING_*
}

struct ConstraintJacobian {
    phi_a: mat2x2<f32>,
    phi_p: mat2x2<f32>,
}

fn constraint_jacobian(robot: RobotParams, pose: Pose) -> ConstraintJacobian {
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let s1 = pose.sc1.x;
    let c1 = pose.sc1.y;
    let s2 = pose.sc2.x;
    let c2 = pose.sc2.y;
    let s3 = pose.sc3.x;
    let c3 = pose.sc3.y;
    let s4 = pose.sc4.x;
    let c4 = pose.sc4.y;
    let phi_a = rows2(-l1 * s1 - l3 * s3, l2 * s2 + l4 * s4, l1 * c1 + l3 * c3, -l2 * c2 - l4 * c4);
    let phi_p = rows2(-l3 * s3, l4 * s4, l3 * c3, -l4 * c4);
    return ConstraintJacobian(phi_a, phi_p);
}

// The diagonal blocks of D', C', G' in the order (actuated, passive), each as [arm 1, arm 2].
struct FreeDynamics {
    d_aa: vec2<f32>,
    d_ap: vec2<f32>,
    d_pp: vec2<f32>,
    c_aa: vec2<f32>,
    c_ap: vec2<f32>,
    c_pa: vec2<f32>,
    g_a: vec2<f32>,
    g_p: vec2<f32>,
}

// The products of a robot's masses and lengths free_dynamics needs, each [arm 1, arm 2]
// (InertiaTerms on the CPU, formed once per robot there; here per evaluation).
struct InertiaTerms {
    proximal: vec2<f32>,
    reach: vec2<f32>,
    reach_cross: vec2<f32>,
    distal: vec2<f32>,
    distal_cross: vec2<f32>,
    d_pp: vec2<f32>,
    h: vec2<f32>,
    g_proximal: vec2<f32>,
    g_distal: vec2<f32>,
    g_passive: vec2<f32>,
    m_distal: vec2<f32>,
    i_proximal: vec2<f32>,
    i_distal: vec2<f32>,
    g: f32,
}

fn inertia_terms(robot: RobotParams) -> InertiaTerms {
    let m1 = robot.m[0];
    let m2 = robot.m[1];
    let m3 = robot.m[2];
    let m4 = robot.m[3];
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let lc1 = robot.lc[0];
    let lc2 = robot.lc[1];
    let lc3 = robot.lc[2];
    let lc4 = robot.lc[3];
    let g = robot.g;
    var k: InertiaTerms;
    k.proximal = vec2<f32>(m1 * lc1 * lc1, m2 * lc2 * lc2);
    k.reach = vec2<f32>(l1 * l1 + lc3 * lc3, l2 * l2 + lc4 * lc4);
    k.reach_cross = vec2<f32>(l1 * 2.0 * lc3, l2 * 2.0 * lc4);
    k.distal = vec2<f32>(lc3 * lc3, lc4 * lc4);
    k.distal_cross = vec2<f32>(l1 * lc3, l2 * lc4);
    k.d_pp = vec2<f32>(m3 * lc3 * lc3 + robot.inertia[2], m4 * lc4 * lc4 + robot.inertia[3]);
    k.h = vec2<f32>(-m3 * l1 * lc3, -m4 * l2 * lc4);
    k.g_proximal = vec2<f32>(m1 * lc1 + m3 * l1, m2 * lc2 + m4 * l2);
    k.g_distal = vec2<f32>(m3 * lc3, m4 * lc4);
    k.g_passive = vec2<f32>(g * m3 * lc3, g * m4 * lc4);
    k.m_distal = vec2<f32>(m3, m4);
    k.i_proximal = vec2<f32>(robot.inertia[0], robot.inertia[1]);
    k.i_distal = vec2<f32>(robot.inertia[2], robot.inertia[3]);
    k.g = g;
    return k;
}

fn free_dynamics(k: InertiaTerms, pose: Pose, q_dot: vec2<f32>, passive_rates: vec2<f32>) -> FreeDynamics {
    let m3 = k.m_distal.x;
    let m4 = k.m_distal.y;
    let i1 = k.i_proximal.x;
    let i2 = k.i_proximal.y;
    let i3 = k.i_distal.x;
    let i4 = k.i_distal.y;
    let s1 = pose.sc1.x;
    let c1 = pose.sc1.y;
    let s2 = pose.sc2.x;
    let c2 = pose.sc2.y;
    let s3 = pose.sc3.x;
    let c3 = pose.sc3.y;
    let s4 = pose.sc4.x;
    let c4 = pose.sc4.y;
    // Relative passive angles: q3 = theta3 - q1, q4 = theta4 - q2.
    let s3r = s3 * c1 - c3 * s1;
    let c3r = c3 * c1 + s3 * s1;
    let s4r = s4 * c2 - c4 * s2;
    let c4r = c4 * c2 + s4 * s2;

    // d11 = m1 lc1^2 + m3 (l1^2 + lc3^2 + 2 l1 lc3 cos q3) + i1 + i3, and so on.
    let d11 = k.proximal.x + m3 * (k.reach.x + k.reach_cross.x * c3r) + i1 + i3;
    let d13 = m3 * (k.distal.x + k.distal_cross.x * c3r) + i3;
    let d22 = k.proximal.y + m4 * (k.reach.y + k.reach_cross.y * c4r) + i2 + i4;
    let d24 = m4 * (k.distal.y + k.distal_cross.y * c4r) + i4;

    let h1 = k.h.x * s3r;
    let h2 = k.h.y * s4r;
    let q3d = passive_rates.x;
    let q4d = passive_rates.y;

    let g = k.g;
    var f: FreeDynamics;
    f.d_aa = vec2<f32>(d11, d22);
    f.d_ap = vec2<f32>(d13, d24);
    f.d_pp = k.d_pp;
    f.c_aa = vec2<f32>(h1 * q3d, h2 * q4d);
    f.c_ap = vec2<f32>(h1 * (q_dot.x + q3d), h2 * (q_dot.y + q4d));
    f.c_pa = vec2<f32>(-h1 * q_dot.x, -h2 * q_dot.y);
    f.g_a = vec2<f32>(g * (k.g_proximal.x * c1 + k.g_distal.x * c3), g * (k.g_proximal.y * c2 + k.g_distal.y * c4));
    f.g_p = vec2<f32>(k.g_passive.x * c3, k.g_passive.y * c4);
    return f;
}

// diag(v) * m: scales the rows of m.
fn diag_mul(v: vec2<f32>, m: mat2x2<f32>) -> mat2x2<f32> {
    return rows2(v.x * m[0].x, v.x * m[1].x, v.y * m[0].y, v.y * m[1].y);
}

fn diag2(v: vec2<f32>) -> mat2x2<f32> {
    return rows2(v.x, 0.0, 0.0, v.y);
}

// Forward kinematics plus the parallel-singularity check (assembled_pose on the CPU). The
// result's `singular` field says why it failed, if it did.
struct CheckedPose {
    pose: Pose,
    singular: u32,
}

fn assembled_pose(robot: RobotParams, q: vec2<f32>, singular_tol: f32) -> CheckedPose {
    let pose = forward_kinematics(robot, q);
    if !pose.ok {
        return CheckedPose(pose, SING_UNASSEMBLABLE);
    }
    let rel = abs(pose.sc3.x * pose.sc4.y - pose.sc3.y * pose.sc4.x);
    if !(is_finite_f32(rel) && rel >= singular_tol) {
        return CheckedPose(pose, SING_PARALLEL);
    }
    return CheckedPose(pose, SING_NONE);
}

// What the loop closure gives at a pose and actuated velocities before any mass enters (the
// lengths only): chain_rates on the CPU.
struct ChainRates {
    r: mat2x2<f32>,
    r_dot: mat2x2<f32>,
    passive_rates: vec2<f32>,
    jp: mat2x2<f32>,
    jp_dot_q_dot: vec2<f32>,
}

fn chain_rates(robot: RobotParams, pose: Pose, q_dot: vec2<f32>) -> ChainRates {
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let jac = constraint_jacobian(robot, pose);
    let phi_a = jac.phi_a;
    let phi_p = jac.phi_p;
    let det = determinant(phi_p);
    let phi_p_inv = rows2(phi_p[1][1], -phi_p[1][0], -phi_p[0][1], phi_p[0][0]) * (1.0 / det);
    // WGSL has no matrix negation: scale by -1.
    let r = (phi_p_inv * phi_a) * -1.0;
    let passive_rates = r * q_dot;
    let th3d = q_dot.x + passive_rates.x;
    let th4d = q_dot.y + passive_rates.y;

    // R_dot from differentiating Phi_a + Phi_p R = 0.
    let s1 = pose.sc1.x;
    let c1 = pose.sc1.y;
    let s2 = pose.sc2.x;
    let c2 = pose.sc2.y;
    let s3 = pose.sc3.x;
    let c3 = pose.sc3.y;
    let s4 = pose.sc4.x;
    let c4 = pose.sc4.y;
    let phi_a_dot = rows2(
        -l1 * c1 * q_dot.x - l3 * c3 * th3d,
        l2 * c2 * q_dot.y + l4 * c4 * th4d,
        -l1 * s1 * q_dot.x - l3 * s3 * th3d,
        l2 * s2 * q_dot.y + l4 * s4 * th4d,
    );
    let phi_p_dot = rows2(-l3 * c3 * th3d, l4 * c4 * th4d, -l3 * s3 * th3d, l4 * s4 * th4d);
    let r_dot = (phi_p_inv * (phi_a_dot + phi_p_dot * r)) * -1.0;

    // P = B + L3 (cos theta3, sin theta3): dP/dq' has columns for q1 and q3 only.
    let dp_dq1 = vec2<f32>(-l1 * s1 - l3 * s3, l1 * c1 + l3 * c3);
    let dp_dq3 = vec2<f32>(-l3 * s3, l3 * c3);
    let jp = rows2(
        dp_dq1.x + dp_dq3.x * r[0].x,
        dp_dq3.x * r[1].x,
        dp_dq1.y + dp_dq3.y * r[0].x,
        dp_dq3.y * r[1].x,
    );
    // P_ddot at q_ddot = 0: link 1 turns at q1_dot, link 3 at th3d with angular
    // acceleration R_dot q_dot (the actuated one being zero).
    let w1 = l1 * q_dot.x * q_dot.x;
    let w3 = l3 * th3d * th3d;
    let a3 = l3 * (r_dot * q_dot).x;
    let jp_dot_q_dot = vec2<f32>(-w1 * c1 - a3 * s3 - w3 * c3, -w1 * s1 + a3 * c3 - w3 * s3);
    return ChainRates(r, r_dot, passive_rates, jp, jp_dot_q_dot);
}

// The dynamics at an assembled pose from its chain rates: the masses' part only.
fn dynamics_with_rates(terms: InertiaTerms, pose: Pose, q_dot: vec2<f32>, rates: ChainRates) -> Dynamics {
    var dy: Dynamics;
    let r = rates.r;
    let f = free_dynamics(terms, pose, q_dot, rates.passive_rates);
    let rt = transpose(r);
    let dap_r = diag_mul(f.d_ap, r);
    dy.d = diag2(f.d_aa) + dap_r + transpose(dap_r) + rt * diag_mul(f.d_pp, r);
    dy.c = diag2(f.c_aa) + diag_mul(f.c_ap, r) + rt * diag2(f.c_pa) + (diag2(f.d_ap) + rt * diag2(f.d_pp)) * rates.r_dot;
    dy.g = f.g_a + rt * f.g_p;
    dy.jp = rates.jp;
    dy.jp_dot_q_dot = rates.jp_dot_q_dot;
    dy.pose = pose;
    dy.passive_rates = rates.passive_rates;
    dy.singular = SING_NONE;
    return dy;
}

fn reduced_dynamics(robot: RobotParams, q: vec2<f32>, q_dot: vec2<f32>, singular_tol: f32) -> Dynamics {
    let checked = assembled_pose(robot, q, singular_tol);
    if checked.singular != SING_NONE {
        var dy: Dynamics;
        dy.singular = checked.singular;
        return dy;
    }
    return dynamics_with_rates(inertia_terms(robot), checked.pose, q_dot, chain_rates(robot, checked.pose, q_dot));
}
