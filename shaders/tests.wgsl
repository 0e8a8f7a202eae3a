// Test entry points: each evaluates one mirrored function on arrays of inputs, one case per
// invocation, so that tests/gpu_vs_cpu.rs can hold every kernel against its CPU twin. Input
// and output layouts are documented at their host twins in src/engine/gpu/check/harness.rs.

@compute @workgroup_size(64)
fn test_forward_kinematics(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let q = vec2<f32>(test_in[2u * i], test_in[2u * i + 1u]);
    let pose = forward_kinematics(nets_in[i].robot, q);
    let o = 6u * i;
    test_out[o] = pose.p.x;
    test_out[o + 1u] = pose.p.y;
    test_out[o + 2u] = atan2(pose.sc3.x, pose.sc3.y);
    test_out[o + 3u] = atan2(pose.sc4.x, pose.sc4.y);
    test_out[o + 4u] = select(0.0, 1.0, pose.ok);
    test_out[o + 5u] = 0.0;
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
    let o = 18u * i;
    // Matrices row-major, as nalgebra's (row, col).
    test_out[o] = dy.d[0][0];
    test_out[o + 1u] = dy.d[1][0];
    test_out[o + 2u] = dy.d[0][1];
    test_out[o + 3u] = dy.d[1][1];
    test_out[o + 4u] = dy.c[0][0];
    test_out[o + 5u] = dy.c[1][0];
    test_out[o + 6u] = dy.c[0][1];
    test_out[o + 7u] = dy.c[1][1];
    test_out[o + 8u] = dy.g.x;
    test_out[o + 9u] = dy.g.y;
    test_out[o + 10u] = dy.jp[0][0];
    test_out[o + 11u] = dy.jp[1][0];
    test_out[o + 12u] = dy.jp[0][1];
    test_out[o + 13u] = dy.jp[1][1];
    test_out[o + 14u] = dy.passive_rates.x;
    test_out[o + 15u] = dy.passive_rates.y;
    test_out[o + 16u] = f32(dy.singular);
    test_out[o + 17u] = 0.0;
}

@compute @workgroup_size(64)
fn test_desired(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= dispatch_in.n_cases {
        return;
    }
    let des = desired(nets_in[i].trajectory, nets_in[i].robot, test_in[i]);
    let o = 10u * i;
    test_out[o] = des.p.x;
    test_out[o + 1u] = des.p.y;
    test_out[o + 2u] = des.q.x;
    test_out[o + 3u] = des.q.y;
    test_out[o + 4u] = des.q_dot.x;
    test_out[o + 5u] = des.q_dot.y;
    test_out[o + 6u] = des.q_ddot.x;
    test_out[o + 7u] = des.q_ddot.y;
    test_out[o + 8u] = select(0.0, 1.0, des.ok);
    test_out[o + 9u] = 0.0;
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
        let o = 6u * (net.robot_offset + r);
        test_out[o] = out_q_ddot[r].x;
        test_out[o + 1u] = out_q_ddot[r].y;
        test_out[o + 2u] = out_tau[r].x;
        test_out[o + 3u] = out_tau[r].y;
        test_out[o + 4u] = out_p[r].x;
        test_out[o + 5u] = out_p[r].y;
    }
    let o = 6u * dispatch_in.total_robots + 3u * i;
    test_out[o] = out_p_des.x;
    test_out[o + 1u] = out_p_des.y;
    test_out[o + 2u] = select(0.0, 1.0, ok);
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
        let o = 4u * (net.robot_offset + r);
        test_out[o] = q_new[r].x;
        test_out[o + 1u] = q_new[r].y;
        test_out[o + 2u] = qd_new[r].x;
        test_out[o + 3u] = qd_new[r].y;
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
    test_out[4u * dispatch_in.total_robots + 2u * i] = select(0.0, 1.0, ok);
    test_out[4u * dispatch_in.total_robots + 2u * i + 1u] = err;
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
    test_out[3u * i] = sin(x);
    test_out[3u * i + 1u] = cos(x);
    test_out[3u * i + 2u] = atan2(test_in[3u * i + 1u], test_in[3u * i + 2u]);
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
    let o = 6u * i;
    test_out[o] = f32(x.x >> 16u);
    test_out[o + 1u] = f32(x.x & 0xffffu);
    test_out[o + 2u] = f32(x.y >> 16u);
    test_out[o + 3u] = f32(x.y & 0xffffu);
    test_out[o + 4u] = z.x;
    test_out[o + 5u] = z.y;
}
