// Mirrors src/robot/dynamics.rs (MODEL.md 1; paper eqs. (14)-(29)). WGSL matrices are
// column-major; `rows2` builds one from its rows so the code reads like nalgebra's
// Matrix2::new(m11, m12, m21, m22). A WGSL matCxR has C columns and R rows: the CPU's 4x2 `rho`
// is a mat2x4 here, its 2x4 `dp_dfree` a mat4x2.

const SING_NONE: u32 = 0u;
const SING_UNASSEMBLABLE: u32 = 1u;
const SING_PARALLEL: u32 = 2u;

fn rows2(a11: f32, a12: f32, a21: f32, a22: f32) -> mat2x2<f32> {
    return mat2x2<f32>(vec2<f32>(a11, a21), vec2<f32>(a12, a22));
}

fn rows4(r0: vec4<f32>, r1: vec4<f32>, r2: vec4<f32>, r3: vec4<f32>) -> mat4x4<f32> {
    return transpose(mat4x4<f32>(r0, r1, r2, r3));
}

struct Dynamics {
    pose: Pose,
    d: mat2x2<f32>,
    c: mat2x2<f32>,
    g: vec2<f32>,
    jp: mat2x2<f32>,
    passive_rates: vec2<f32>,
    singular: u32, // SING_*
}

struct ConstraintJacobian {
    phi_a: mat2x2<f32>,
    phi_p: mat2x2<f32>,
}

fn constraint_jacobian(robot: RobotParams, q: vec2<f32>, pose: Pose) -> ConstraintJacobian {
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let s1 = sin(q.x);
    let c1 = cos(q.x);
    let s2 = sin(q.y);
    let c2 = cos(q.y);
    let s3 = sin(pose.theta3);
    let c3 = cos(pose.theta3);
    let s4 = sin(pose.theta4);
    let c4 = cos(pose.theta4);
    let phi_a = rows2(-l1 * s1 - l3 * s3, l2 * s2 + l4 * s4, l1 * c1 + l3 * c3, -l2 * c2 - l4 * c4);
    let phi_p = rows2(-l3 * s3, l4 * s4, l3 * c3, -l4 * c4);
    return ConstraintJacobian(phi_a, phi_p);
}

struct FreeDynamics {
    d_free: mat4x4<f32>,
    c_free: mat4x4<f32>,
    g_free: vec4<f32>,
}

fn free_dynamics(robot: RobotParams, q: vec2<f32>, pose: Pose, qd_free: vec4<f32>) -> FreeDynamics {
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
    let i1 = robot.inertia[0];
    let i2 = robot.inertia[1];
    let i3 = robot.inertia[2];
    let i4 = robot.inertia[3];
    let q3 = pose.theta3 - q.x;
    let q4 = pose.theta4 - q.y;
    let s3r = sin(q3);
    let c3r = cos(q3);
    let s4r = sin(q4);
    let c4r = cos(q4);

    let d11 = m1 * lc1 * lc1 + m3 * (l1 * l1 + lc3 * lc3 + 2.0 * l1 * lc3 * c3r) + i1 + i3;
    let d13 = m3 * (lc3 * lc3 + l1 * lc3 * c3r) + i3;
    let d22 = m2 * lc2 * lc2 + m4 * (l2 * l2 + lc4 * lc4 + 2.0 * l2 * lc4 * c4r) + i2 + i4;
    let d24 = m4 * (lc4 * lc4 + l2 * lc4 * c4r) + i4;
    let d33 = m3 * lc3 * lc3 + i3;
    let d44 = m4 * lc4 * lc4 + i4;
    let d_free = rows4(
        vec4<f32>(d11, 0.0, d13, 0.0),
        vec4<f32>(0.0, d22, 0.0, d24),
        vec4<f32>(d13, 0.0, d33, 0.0),
        vec4<f32>(0.0, d24, 0.0, d44),
    );

    let h1 = -m3 * l1 * lc3 * s3r;
    let h2 = -m4 * l2 * lc4 * s4r;
    let c_free = rows4(
        vec4<f32>(h1 * qd_free.z, 0.0, h1 * (qd_free.x + qd_free.z), 0.0),
        vec4<f32>(0.0, h2 * qd_free.w, 0.0, h2 * (qd_free.y + qd_free.w)),
        vec4<f32>(-h1 * qd_free.x, 0.0, 0.0, 0.0),
        vec4<f32>(0.0, -h2 * qd_free.y, 0.0, 0.0),
    );

    let g = robot.g;
    let c1 = cos(q.x);
    let c2 = cos(q.y);
    let c3 = cos(pose.theta3);
    let c4 = cos(pose.theta4);
    let g_free = vec4<f32>(
        g * ((m1 * lc1 + m3 * l1) * c1 + m3 * lc3 * c3),
        g * ((m2 * lc2 + m4 * l2) * c2 + m4 * lc4 * c4),
        g * m3 * lc3 * c3,
        g * m4 * lc4 * c4,
    );
    return FreeDynamics(d_free, c_free, g_free);
}

fn reduced_dynamics(robot: RobotParams, q: vec2<f32>, q_dot: vec2<f32>, singular_tol: f32) -> Dynamics {
    var dy: Dynamics;
    let pose = forward_kinematics(robot, q);
    if !pose.ok {
        dy.singular = SING_UNASSEMBLABLE;
        return dy;
    }
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let jac = constraint_jacobian(robot, q, pose);
    let phi_a = jac.phi_a;
    let phi_p = jac.phi_p;
    let det = determinant(phi_p);
    let rel = abs(det) / (l3 * l4);
    if !(is_finite_f32(rel) && rel >= singular_tol) {
        dy.singular = SING_PARALLEL;
        return dy;
    }
    let phi_p_inv = rows2(phi_p[1][1], -phi_p[1][0], -phi_p[0][1], phi_p[0][0]) * (1.0 / det);
    // WGSL has no matrix negation: scale by -1.
    let rho_p = (phi_p_inv * phi_a) * -1.0;
    let passive_rates = rho_p * q_dot;
    let th3d = q_dot.x + passive_rates.x;
    let th4d = q_dot.y + passive_rates.y;

    let s1 = sin(q.x);
    let c1 = cos(q.x);
    let s2 = sin(q.y);
    let c2 = cos(q.y);
    let s3 = sin(pose.theta3);
    let c3 = cos(pose.theta3);
    let s4 = sin(pose.theta4);
    let c4 = cos(pose.theta4);
    let phi_a_dot = rows2(
        -l1 * c1 * q_dot.x - l3 * c3 * th3d,
        l2 * c2 * q_dot.y + l4 * c4 * th4d,
        -l1 * s1 * q_dot.x - l3 * s3 * th3d,
        l2 * s2 * q_dot.y + l4 * s4 * th4d,
    );
    let phi_p_dot = rows2(-l3 * c3 * th3d, l4 * c4 * th4d, -l3 * s3 * th3d, l4 * s4 * th4d);
    let rho_p_dot = (phi_p_inv * (phi_a_dot + phi_p_dot * rho_p)) * -1.0;

    // rho = [I; rho_p], rho_dot = [0; rho_p_dot], column by column.
    let rho = mat2x4<f32>(
        vec4<f32>(1.0, 0.0, rho_p[0].x, rho_p[0].y),
        vec4<f32>(0.0, 1.0, rho_p[1].x, rho_p[1].y),
    );
    let rho_dot = mat2x4<f32>(
        vec4<f32>(0.0, 0.0, rho_p_dot[0].x, rho_p_dot[0].y),
        vec4<f32>(0.0, 0.0, rho_p_dot[1].x, rho_p_dot[1].y),
    );

    let qd_free = rho * q_dot;
    let fd = free_dynamics(robot, q, pose, qd_free);
    let rho_t = transpose(rho);
    dy.d = rho_t * fd.d_free * rho;
    dy.c = rho_t * fd.c_free * rho + rho_t * fd.d_free * rho_dot;
    dy.g = rho_t * fd.g_free;

    let dp_dfree = mat4x2<f32>(
        vec2<f32>(-l1 * s1 - l3 * s3, l1 * c1 + l3 * c3),
        vec2<f32>(0.0, 0.0),
        vec2<f32>(-l3 * s3, l3 * c3),
        vec2<f32>(0.0, 0.0),
    );
    dy.jp = dp_dfree * rho;
    dy.pose = pose;
    dy.passive_rates = passive_rates;
    dy.singular = SING_NONE;
    return dy;
}
