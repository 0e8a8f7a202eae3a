// Test entry points: each evaluates one mirrored function on arrays of inputs, one case per
// invocation, so that tests/gpu_vs_cpu.rs can hold every kernel against its CPU twin. The
// records they read and write (PoseIn, PoseOut, ..., their *_FLOATS, load_* and store_*
// functions) are generated from src/engine/gpu/test_records.rs; src/engine/gpu/check/checks.rs
// packs the inputs and reads the outputs by the same layout.

@compute @workgroup_size(64)
fn test_forward_kinematics(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let c = load_pose_in(POSE_IN_FLOATS * i);
    let pose = forward_kinematics(nets_in[i].robot, c.q);
    let theta3 = atan2(pose.sc3.x, pose.sc3.y);
    let theta4 = atan2(pose.sc4.x, pose.sc4.y);
    store_pose_out(POSE_OUT_FLOATS * i, PoseOut(pose.p, theta3, theta4, select(0.0, 1.0, pose.ok)));
}

// A 2x2 matrix row-major, as nalgebra's (row, col): WGSL indexes m[col][row].
fn row_major(m: mat2x2<f32>) -> array<f32, 4> {
    return array<f32, 4>(m[0][0], m[1][0], m[0][1], m[1][1]);
}

@compute @workgroup_size(64)
fn test_reduced_dynamics(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let c = load_joint_state_in(JOINT_STATE_IN_FLOATS * i);
    let dy = reduced_dynamics(nets_in[i].robot, c.q, c.q_dot, nets_in[i].metrics.singular_tol);
    let r = DynamicsOut(
        row_major(dy.d),
        row_major(dy.c),
        dy.g,
        row_major(dy.jp),
        dy.passive_rates,
        dy.jp_dot_q_dot,
        f32(dy.singular),
    );
    store_dynamics_out(DYNAMICS_OUT_FLOATS * i, r);
}

@compute @workgroup_size(64)
fn test_desired(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let t = load_desired_in(DESIRED_IN_FLOATS * i).t;
    let des = desired(nets_in[i].trajectory, nets_in[i].robot, t);
    let r = DesiredOut(des.p, des.q, des.q_dot, des.q_ddot, select(0.0, 1.0, des.ok));
    store_desired_out(DESIRED_OUT_FLOATS * i, r);
}

// One network per invocation; `dispatch_in.total_robots` is the total number of robots of all cases.
@compute @workgroup_size(64)
fn test_network_accelerations(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    net = nets_in[i];
    load_network();
    let n = net.n_robots;
    let c = load_accel_in(ACCEL_IN_FLOATS * i);
    let robots = ACCEL_IN_FLOATS * dispatch_in.n_cases;
    for (var r = 0u; r < n; r++) {
        let s = load_joint_state_in(robots + JOINT_STATE_IN_FLOATS * (net.robot_offset + r));
        eval_q[r] = s.q;
        eval_q_dot[r] = s.q_dot;
        eval_z[r] = s.z;
    }
    let ok = network_accelerations(c.t, u32(c.side), true);
    for (var r = 0u; r < n; r++) {
        let o = ACCEL_ROBOT_FLOATS * (net.robot_offset + r);
        store_accel_robot(o, AccelRobot(out_q_ddot[r], out_tau[r], out_p[r], out_z_dot[r]));
    }
    let o = ACCEL_ROBOT_FLOATS * dispatch_in.total_robots + ACCEL_NET_FLOATS * i;
    store_accel_net(o, AccelNet(out_p_des, select(0.0, 1.0, ok)));
}

@compute @workgroup_size(64)
fn test_rk_step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    net = nets_in[i];
    load_network();
    let n = net.n_robots;
    let c = load_step_in(STEP_IN_FLOATS * i);
    let t = c.t;
    let h = c.h;
    let robots = STEP_IN_FLOATS * dispatch_in.n_cases;
    for (var r = 0u; r < n; r++) {
        let s = load_step_state_in(robots + STEP_STATE_IN_FLOATS * (net.robot_offset + r));
        cur_q[r] = s.q;
        cur_q_dot[r] = s.q_dot;
        cur_q_ddot[r] = s.q_ddot;
        cur_z[r] = s.z;
        cur_z_dot[r] = s.z_dot;
    }
    let method = net_method();
    let ok = rk_step(method, t, h);
    for (var r = 0u; r < n; r++) {
        store_step_robot(STEP_ROBOT_FLOATS * (net.robot_offset + r), StepRobot(q_new[r], qd_new[r], z_new[r]));
    }
    // An adaptive method: the error norm, after the end state's evaluation (-1 where that is
    // singular).
    var err = 0.0;
    if ok && method_is_adaptive(method) {
        for (var r = 0u; r < n; r++) {
            eval_q[r] = q_new[r];
            eval_q_dot[r] = qd_new[r];
            eval_z[r] = z_new[r];
        }
        err = -1.0;
        if network_accelerations(t + h, SIDE_RIGHT, true) {
            err = error_norm(method, h, net.rtol, net.atol);
        }
    }
    let o = STEP_ROBOT_FLOATS * dispatch_in.total_robots + STEP_NET_FLOATS * i;
    store_step_net(o, StepNet(select(0.0, 1.0, ok), err));
}

// Feeds `n_steps + 1` recorded samples (a SampleIn, then a SampleRobotIn per robot) starting
// at test_in[trace_offset] through `sample`, and leaves the accumulator in net_state.
@compute @workgroup_size(64)
fn test_metrics(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    net = nets_in[i];
    load_network();
    let n = net.n_robots;
    acc = net_state_io[i].acc;
    let rec = SAMPLE_IN_FLOATS + SAMPLE_ROBOT_IN_FLOATS * n;
    for (var k = 0u; k <= net.n_steps; k++) {
        let x = net.trace_offset + k * rec;
        let s = load_sample_in(x);
        out_p_des = s.p_des;
        for (var r = 0u; r < n; r++) {
            let y = load_sample_robot_in(x + SAMPLE_IN_FLOATS + SAMPLE_ROBOT_IN_FLOATS * r);
            out_p[r] = y.p;
            out_tau[r] = y.tau;
        }
        sample(s.t, s.dt);
    }
    net_state_io[i].acc = acc;
}

// The device's own accuracy of the transcendental functions everything above is built on:
// WGSL only promises sin/cos to 2^-11 absolute on [-pi, pi] and atan2 to 4096 ulp.
@compute @workgroup_size(64)
fn test_trig(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let c = load_trig_in(TRIG_IN_FLOATS * i);
    let r = TrigOut(sin(c.x), cos(c.x), atan2(c.y, c.x_atan));
    store_trig_out(TRIG_OUT_FLOATS * i, r);
}

// plant.wgsl's noise, per NoiseIn: the Philox-2x32-10 block at (m, 2 robot + what) as four
// 16-bit halves (x0 hi, x0 lo, x1 hi, x1 lo), then normal_pair's two normals.
@compute @workgroup_size(64)
fn test_noise(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let c = load_noise_in(NOISE_IN_FLOATS * i);
    let key = (u32(c.key_hi) << 16u) | u32(c.key_lo);
    let robot = u32(c.robot);
    let what = u32(c.what);
    let m = u32(c.m);
    let x = philox2x32(vec2<u32>(m, 2u * robot + what), key);
    let z = normal_pair(key, robot, what, m);
    let halves = array<f32, 4>(
        f32(x.x >> 16u),
        f32(x.x & 0xffffu),
        f32(x.y >> 16u),
        f32(x.y & 0xffffu),
    );
    store_noise_out(NOISE_OUT_FLOATS * i, NoiseOut(halves, z));
}

// plant.wgsl's measurement, per MeasureIn: measure(x, sigma, robot, what, m) under its key
// and noisy flag, and the encoder's quantise of that measured value.
@compute @workgroup_size(64)
fn test_measure(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let c = load_measure_in(MEASURE_IN_FLOATS * i);
    net = nets_in[i];
    net.noisy = u32(c.noisy);
    net.noise_key = (u32(c.key_hi) << 16u) | u32(c.key_lo);
    let y = measure(c.x, c.sigma, u32(c.robot), u32(c.what), u32(c.m));
    store_measure_out(MEASURE_OUT_FLOATS * i, MeasureOut(y, quantise(y, c.delta)));
}
