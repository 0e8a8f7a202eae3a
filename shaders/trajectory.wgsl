// Mirrors core/src/model/trajectory.rs (MODEL.md 2, 10.1). The desired joint state comes from inverse kinematics
// in f32 in the kernel (cancellation-free roots, kinematics.wgsl) rather than from a host table:
// a table would cost steps x stages x 8 floats per distinct (robot, trajectory, dt), and the f32
// IK error it would save is below the f32 state error anyway (BENCHMARKS.md).

const TWO_PI: f32 = 6.283185307179586;

struct Angle {
    theta: f32,
    theta_dot: f32,
    theta_ddot: f32,
}

fn angle(traj: Trajectory, t: f32) -> Angle {
    let tau0 = t / traj.t_final;
    let turns = traj.laps * TWO_PI;
    if tau0 >= 1.0 {
        return Angle(turns, 0.0, 0.0);
    }
    let tau = max(tau0, 0.0);
    let t2 = tau * tau;
    let t3 = tau * tau * tau;
    let theta = turns * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2);
    let theta_dot = turns * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / traj.t_final;
    let theta_ddot = turns * (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (traj.t_final * traj.t_final);
    return Angle(theta, theta_dot, theta_ddot);
}

struct ShapeAt {
    p: vec2<f32>,
    d1: vec2<f32>,
    d2: vec2<f32>,
}

// Term k of a path in paths_in[]: a harmonic's (a_x, a_y, b_x, b_y), or a waypoints spline's
// knot k, its point about the centre and its tangent dP/du.
fn path_term(traj: Trajectory, k: u32) -> vec4<f32> {
    let at = traj.path_offset + 4u * k;
    return vec4<f32>(paths_in[at], paths_in[at + 1u], paths_in[at + 2u], paths_in[at + 3u]);
}

fn knot_point(traj: Trajectory, k: u32) -> vec2<f32> {
    return path_term(traj, k).xy;
}

fn knot_tangent(traj: Trajectory, k: u32) -> vec2<f32> {
    return path_term(traj, k).zw;
}

// A spline's knot parameter u_k, after its terms.
fn knot_u(traj: Trajectory, k: u32) -> f32 {
    return paths_in[traj.path_offset + 4u * traj.harmonics + k];
}

// A waypoints path's P - c, dP/dtheta, d2P/dtheta2 (Trajectory::spline_at): the cubic Hermite
// segment of the knots about u = theta / 2 pi (mod 1). The last knot at or below u, by
// bisection (the knots increase from u_0 = 0): the CPU's lanes scan them all, with selects.
fn spline_at(traj: Trajectory, theta: f32) -> ShapeAt {
    var u = theta * (0.5 / 3.141592653589793);
    u = u - floor(u);
    var k = 0u;
    var above = traj.harmonics;
    while above - k > 1u {
        let mid = (k + above) / 2u;
        if u >= knot_u(traj, mid) {
            k = mid;
        } else {
            above = mid;
        }
    }
    var next = k + 1u;
    var u1 = 1.0;
    if next < traj.harmonics {
        u1 = knot_u(traj, next);
    } else {
        next = 0u;
    }
    let u0 = knot_u(traj, k);
    let h = u1 - u0;
    let t = (u - u0) / h;
    let t2 = t * t;
    let t3 = t * t * t;
    let p0 = knot_point(traj, k);
    let p1 = knot_point(traj, next);
    let hm0 = knot_tangent(traj, k) * h;
    let hm1 = knot_tangent(traj, next) * h;
    let p = p0 * (2.0 * t3 - 3.0 * t2 + 1.0) + hm0 * (t3 - 2.0 * t2 + t) + p1 * (3.0 * t2 - 2.0 * t3) + hm1 * (t3 - t2);
    let du = p0 * (6.0 * t2 - 6.0 * t) + hm0 * (3.0 * t2 - 4.0 * t + 1.0) + p1 * (6.0 * t - 6.0 * t2) + hm1 * (3.0 * t2 - 2.0 * t);
    let du2 = p0 * (12.0 * t - 6.0) + hm0 * (6.0 * t - 4.0) + p1 * (6.0 - 12.0 * t) + hm1 * (6.0 * t - 2.0);
    let per_rad = (0.5 / 3.141592653589793) / h;
    return ShapeAt(p, du * per_rad, du2 * (per_rad * per_rad));
}

// P, dP/dtheta, d2P/dtheta2; harmonic k's (cos, sin) of k theta by the angle sum, as on the CPU.
fn shape_at(traj: Trajectory, theta: f32) -> ShapeAt {
    if traj.spline != 0u {
        let s = spline_at(traj, theta);
        return ShapeAt(vec2<f32>(traj.center_x, traj.center_y) + s.p, s.d1, s.d2);
    }
    let s1 = sin(theta);
    let c1 = cos(theta);
    var s = s1;
    var c = c1;
    var p = vec2<f32>(0.0, 0.0);
    var d1 = vec2<f32>(0.0, 0.0);
    var d2 = vec2<f32>(0.0, 0.0);
    for (var k = 0u; k < traj.harmonics; k++) {
        if k > 0u {
            let s_next = s * c1 + c * s1;
            c = c * c1 - s * s1;
            s = s_next;
        }
        let kf = f32(k + 1u);
        let term = path_term(traj, k);
        let a = term.xy;
        let b = term.zw;
        let value = a * c + b * s;
        p += value;
        d1 += (b * c - a * s) * kf;
        d2 -= value * (kf * kf);
    }
    return ShapeAt(vec2<f32>(traj.center_x, traj.center_y) + p, d1, d2);
}

struct Point {
    p: vec2<f32>,
    p_dot: vec2<f32>,
    p_ddot: vec2<f32>,
}

fn point(traj: Trajectory, t: f32) -> Point {
    let a = angle(traj, t);
    let sh = shape_at(traj, a.theta);
    let p_dot = sh.d1 * a.theta_dot;
    let p_ddot = sh.d2 * a.theta_dot * a.theta_dot + sh.d1 * a.theta_ddot;
    return Point(sh.p, p_dot, p_ddot);
}

struct Desired {
    p: vec2<f32>,
    q: vec2<f32>,
    q_dot: vec2<f32>,
    q_ddot: vec2<f32>,
    ok: bool, // false: the path leaves the workspace (None on the CPU)
}

fn desired(traj: Trajectory, robot: RobotParams, t: f32) -> Desired {
    let pt = point(traj, t);
    var des: Desired;
    let ik = inverse_kinematics(robot, pt.p);
    if !ik.ok {
        des.ok = false;
        return des;
    }
    let rates = inverse_rates(robot, ik.q, pt.p, pt.p_dot, pt.p_ddot);
    des.p = pt.p;
    des.q = ik.q;
    des.q_dot = rates.q_dot;
    des.q_ddot = rates.q_ddot;
    des.ok = true;
    return des;
}
