// Mirrors src/trajectory.rs (MODEL.md 2). The desired joint state comes from inverse kinematics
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
    if tau0 >= 1.0 {
        return Angle(TWO_PI, 0.0, 0.0);
    }
    let tau = max(tau0, 0.0);
    let t2 = tau * tau;
    let t3 = tau * tau * tau;
    let theta = TWO_PI * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2);
    let theta_dot = TWO_PI * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / traj.t_final;
    let theta_ddot = TWO_PI * (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (traj.t_final * traj.t_final);
    return Angle(theta, theta_dot, theta_ddot);
}

struct Point {
    p: vec2<f32>,
    p_dot: vec2<f32>,
    p_ddot: vec2<f32>,
}

fn point(traj: Trajectory, t: f32) -> Point {
    let a = angle(traj, t);
    let s = sin(a.theta);
    let c = cos(a.theta);
    let r = traj.radius;
    let p = vec2<f32>(traj.center_x, traj.center_y) + vec2<f32>(r * c, r * s);
    let p_dot = vec2<f32>(-r * s * a.theta_dot, r * c * a.theta_dot);
    let p_ddot = vec2<f32>(
        -r * c * a.theta_dot * a.theta_dot - r * s * a.theta_ddot,
        -r * s * a.theta_dot * a.theta_dot + r * c * a.theta_ddot,
    );
    return Point(p, p_dot, p_ddot);
}

struct Desired {
    p: vec2<f32>,
    q: vec2<f32>,
    q_dot: vec2<f32>,
    q_ddot: vec2<f32>,
    ok: bool, // false: the circle leaves the workspace (None on the CPU)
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
