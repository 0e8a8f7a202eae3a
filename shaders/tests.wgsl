// Test entry points: each evaluates one mirrored function on arrays of inputs, one case per
// invocation, so that tests/gpu_vs_cpu.rs can hold every kernel against its CPU twin. The
// output records (PoseOut, ..., their *_FLOATS and store_* functions) are generated from
// src/engine/gpu/test_records.rs; the inputs are packed by src/engine/gpu/check/checks.rs.

@compute @workgroup_size(64)
fn test_forward_kinematics(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let q = vec2<f32>(test_in[2u * i], test_in[2u * i + 1u]);
    let pose = forward_kinematics(nets_in[i].robot, q);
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
    let q = vec2<f32>(test_in[4u * i], test_in[4u * i + 1u]);
    let qd = vec2<f32>(test_in[4u * i + 2u], test_in[4u * i + 3u]);
    let dy = reduced_dynamics(nets_in[i].robot, q, qd, nets_in[i].metrics.singular_tol);
    let r = DynamicsOut(
        row_major(dy.d),
        row_major(dy.c),
        dy.g,
        row_major(dy.jp),
        dy.passive_rates,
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
    let des = desired(nets_in[i].trajectory, nets_in[i].robot, test_in[i]);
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
    let t = test_in[2u * i];
    let side = u32(test_in[2u * i + 1u]);
    for (var r = 0u; r < n; r++) {
        let x = 2u * dispatch_in.n_cases + 4u * (net.robot_offset + r);
        eval_q[r] = vec2<f32>(test_in[x], test_in[x + 1u]);
        eval_q_dot[r] = vec2<f32>(test_in[x + 2u], test_in[x + 3u]);
    }
    let ok = network_accelerations(t, side, true);
    for (var r = 0u; r < n; r++) {
        let o = ACCEL_ROBOT_FLOATS * (net.robot_offset + r);
        store_accel_robot(o, AccelRobot(out_q_ddot[r], out_tau[r], out_p[r]));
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
    let t = test_in[2u * i];
    let h = test_in[2u * i + 1u];
    for (var r = 0u; r < n; r++) {
        let x = 2u * dispatch_in.n_cases + 6u * (net.robot_offset + r);
        cur_q[r] = vec2<f32>(test_in[x], test_in[x + 1u]);
        cur_q_dot[r] = vec2<f32>(test_in[x + 2u], test_in[x + 3u]);
        cur_q_ddot[r] = vec2<f32>(test_in[x + 4u], test_in[x + 5u]);
    }
    let method = net_method();
    let ok = rk_step(method, t, h);
    for (var r = 0u; r < n; r++) {
        store_step_robot(STEP_ROBOT_FLOATS * (net.robot_offset + r), StepRobot(q_new[r], qd_new[r]));
    }
    // dopri5: the error norm, after the end state's evaluation (-1 where that is singular).
    var err = 0.0;
    if ok && method == METHOD_DOPRI5 {
        for (var r = 0u; r < n; r++) {
            eval_q[r] = q_new[r];
            eval_q_dot[r] = qd_new[r];
        }
        err = -1.0;
        if network_accelerations(t + h, SIDE_RIGHT, true) {
            err = dopri5_error(h, net.rtol, net.atol);
        }
    }
    let o = STEP_ROBOT_FLOATS * dispatch_in.total_robots + STEP_NET_FLOATS * i;
    store_step_net(o, StepNet(select(0.0, 1.0, ok), err));
}

// Feeds `n_steps + 1` recorded samples (t, dt, p_des, then p and tau per robot) starting at
// test_in[trace_offset] through `sample`, and leaves the accumulator in net_state.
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
    let rec = 4u + 4u * n;
    for (var k = 0u; k <= net.n_steps; k++) {
        let x = net.trace_offset + k * rec;
        out_p_des = vec2<f32>(test_in[x + 2u], test_in[x + 3u]);
        for (var r = 0u; r < n; r++) {
            let y = x + 4u + 4u * r;
            out_p[r] = vec2<f32>(test_in[y], test_in[y + 1u]);
            out_tau[r] = vec2<f32>(test_in[y + 2u], test_in[y + 3u]);
        }
        sample(test_in[x], test_in[x + 1u]);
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
    let x = test_in[3u * i];
    let r = TrigOut(sin(x), cos(x), atan2(test_in[3u * i + 1u], test_in[3u * i + 2u]));
    store_trig_out(TRIG_OUT_FLOATS * i, r);
}

// plant.wgsl's noise, per case of input [key_hi16, key_lo16, robot, what, m] (integers held
// exactly in f32): the Philox-2x32-10 block at (m, 2 robot + what) as four 16-bit halves
// (x0 hi, x0 lo, x1 hi, x1 lo), then normal_pair's two normals.
@compute @workgroup_size(64)
fn test_noise(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let a = 5u * i;
    let key = (u32(test_in[a]) << 16u) | u32(test_in[a + 1u]);
    let robot = u32(test_in[a + 2u]);
    let what = u32(test_in[a + 3u]);
    let m = u32(test_in[a + 4u]);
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
