// Mirrors src/robot/kinematics.rs (MODEL.md 1). The host concatenates the shaders in the order
// layout, kinematics, dynamics, trajectory, disturbance, control, integrate, metrics, step.

// One five-bar's assembled configuration; `ok` is false when the loop cannot close
// (Singularity::Unassemblable on the CPU). As on the CPU, the angles are kept as
// (sin, cos) pairs: the distal ones are read off the link vectors, with no atan2.
struct Pose {
    p: vec2<f32>,
    b: vec2<f32>,
    d: vec2<f32>,
    sc1: vec2<f32>,
    sc2: vec2<f32>,
    sc3: vec2<f32>,
    sc4: vec2<f32>,
    ok: bool,
}

// Non-finite test on the bit pattern: drivers may compile with fast-math, where `x != x` and
// comparisons against inf are allowed to be folded away, but integer tests are not.
fn is_finite_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

fn is_finite_vec2(v: vec2<f32>) -> bool {
    return is_finite_f32(v.x) && is_finite_f32(v.y);
}

fn forward_kinematics(robot: RobotParams, q: vec2<f32>) -> Pose {
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let l5 = robot.l[4];
    let s1 = sin(q.x);
    let c1 = cos(q.x);
    let s2 = sin(q.y);
    let c2 = cos(q.y);
    let b = vec2<f32>(l1 * c1, l1 * s1);
    let d = vec2<f32>(l5 + l2 * c2, l2 * s2);
    let bd = d - b;
    let dist2 = dot(bd, bd);
    let dist = sqrt(dist2);
    let a = (l3 * l3 - l4 * l4 + dist2) / (2.0 * dist);
    let h2 = l3 * l3 - a * a;
    var pose: Pose;
    // Written as explicit finite tests (not `!(h2 >= 0.0)`) so that a NaN stage state is
    // classified unassemblable exactly as the CPU does, even under fast-math.
    if !(is_finite_f32(dist2) && dist > 0.0 && is_finite_f32(h2) && h2 >= 0.0) {
        pose.ok = false;
        return pose;
    }
    let h = sqrt(h2);
    let u = bd * (1.0 / dist);
    let left = vec2<f32>(-u.y, u.x);
    let p = b + u * a + left * h;
    let pb = (p - b) * (1.0 / l3);
    let pd = (p - d) * (1.0 / l4);
    pose.p = p;
    pose.b = b;
    pose.d = d;
    pose.sc1 = vec2<f32>(s1, c1);
    pose.sc2 = vec2<f32>(s2, c2);
    pose.sc3 = vec2<f32>(pb.y, pb.x);
    pose.sc4 = vec2<f32>(pd.y, pd.x);
    pose.ok = true;
    return pose;
}

struct Root {
    q: f32,
    ok: bool,
}

// Same root and branch choice as the CPU. `2 atan(num / den)` is evaluated as
// `2 atan2(num sgn(den), |den|)`: identical for den != 0, and the a -> 0 limit (+-pi) comes out
// without a division by zero, whose result WGSL leaves unspecified.
fn half_angle_root(a: f32, b: f32, c: f32, sigma: f32) -> Root {
    let disc = b * b - 4.0 * a * c;
    if !(is_finite_f32(disc) && disc >= 0.0) {
        return Root(0.0, false);
    }
    let s = sigma * sqrt(disc);
    var num: f32;
    var den: f32;
    if -b * sigma > 0.0 {
        num = -b + s;
        den = 2.0 * a;
    } else {
        num = 2.0 * c;
        den = -b - s;
    }
    let sg = select(1.0, -1.0, den < 0.0);
    return Root(2.0 * atan2(num * sg, abs(den)), true);
}

struct Ik {
    q: vec2<f32>,
    ok: bool,
}

fn inverse_kinematics(robot: RobotParams, point: vec2<f32>) -> Ik {
    let l1 = robot.l[0];
    let l2 = robot.l[1];
    let l3 = robot.l[2];
    let l4 = robot.l[3];
    let l5 = robot.l[4];
    let x = point.x;
    let y = point.y;
    let r2 = x * x + y * y;
    let a1 = r2 + l1 * l1 - l3 * l3 + 2.0 * x * l1;
    let b1 = -4.0 * y * l1;
    let c1 = r2 + l1 * l1 - l3 * l3 - 2.0 * x * l1;
    let base2 = r2 + l2 * l2 - l4 * l4 + l5 * l5 - 2.0 * x * l5;
    let a2 = base2 - 2.0 * l2 * (l5 - x);
    let b2 = -4.0 * y * l2;
    let c2 = base2 + 2.0 * l2 * (l5 - x);
    let q1 = half_angle_root(a1, b1, c1, 1.0);
    let q2 = half_angle_root(a2, b2, c2, -1.0);
    return Ik(vec2<f32>(q1.q, q2.q), q1.ok && q2.ok);
}

struct Rates {
    q_dot: f32,
    q_ddot: f32,
}

fn arm_rates(base_x: f32, l: f32, q: f32, p: vec2<f32>, p_dot: vec2<f32>, p_ddot: vec2<f32>) -> Rates {
    let s = sin(q);
    let c = cos(q);
    // u, v: the distal link vector P - elbow.
    let u = p.x - base_x - l * c;
    let v = p.y - l * s;
    let den = l * (u * s - v * c);
    let q_dot = -(u * p_dot.x + v * p_dot.y) / den;
    let u_dot = p_dot.x + l * s * q_dot;
    let v_dot = p_dot.y - l * c * q_dot;
    let q_ddot = -(u_dot * u_dot + v_dot * v_dot + u * p_ddot.x + v * p_ddot.y
        + l * q_dot * q_dot * (u * c + v * s)) / den;
    return Rates(q_dot, q_ddot);
}

struct InverseRates {
    q_dot: vec2<f32>,
    q_ddot: vec2<f32>,
}

fn inverse_rates(robot: RobotParams, q: vec2<f32>, p: vec2<f32>, p_dot: vec2<f32>, p_ddot: vec2<f32>) -> InverseRates {
    let r1 = arm_rates(0.0, robot.l[0], q.x, p, p_dot, p_ddot);
    let r2 = arm_rates(robot.l[4], robot.l[1], q.y, p, p_dot, p_ddot);
    return InverseRates(vec2<f32>(r1.q_dot, r2.q_dot), vec2<f32>(r1.q_ddot, r2.q_ddot));
}
