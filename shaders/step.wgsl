// The batch entry point: one invocation steps one network (src/engine/cpu.rs run / run_fixed),
// `dispatch.steps_per_dispatch` steps per dispatch, state kept in `state` / `net_state` between
// dispatches so that nothing is read back until the batch is done.

override WORKGROUP_SIZE: u32 = 64u;

// `finite` and `too_fast` of engine/cpu.rs on the arrays they are applied to. (Written per
// array, not with a pointer parameter: naga 30's SPIR-V writer fails on calls that pass
// pointers to private globals.)
fn finite_out(n: u32) -> bool {
    var ok = true;
    for (var i = 0u; i < n; i++) {
        ok = ok && is_finite_vec2(out_q_ddot[i]) && is_finite_vec2(out_tau[i]) && is_finite_vec2(out_p[i]);
    }
    return ok;
}

fn finite_new(n: u32) -> bool {
    var ok = true;
    for (var i = 0u; i < n; i++) {
        ok = ok && is_finite_vec2(q_new[i]) && is_finite_vec2(qd_new[i]);
    }
    return ok;
}

// `!(|x| <= limit)` on the CPU: true for NaN too.
fn too_fast_one(x: vec2<f32>, limit: f32) -> bool {
    return !is_finite_vec2(x) || abs(x.x) > limit || abs(x.y) > limit;
}

fn too_fast_cur(n: u32, limit: f32) -> bool {
    var fast = false;
    for (var i = 0u; i < n; i++) {
        fast = fast || too_fast_one(cur_q_dot[i], limit);
    }
    return fast;
}

fn too_fast_new(n: u32, limit: f32) -> bool {
    var fast = false;
    for (var i = 0u; i < n; i++) {
        fast = fast || too_fast_one(qd_new[i], limit);
    }
    return fast;
}

// evaluate_now: the closed loop at (t, cur_q, cur_q_dot) into out_* and cur_q_ddot; returns a
// STATUS_* (RUNNING when all is well).
fn evaluate_now(t: f32) -> u32 {
    let n = net_robots();
    for (var i = 0u; i < n; i++) {
        eval_q[i] = cur_q[i];
        eval_q_dot[i] = cur_q_dot[i];
    }
    if !network_accelerations(t, SIDE_RIGHT, true) {
        return STATUS_SINGULAR;
    }
    if !finite_out(n) {
        return STATUS_DIVERGED;
    }
    for (var i = 0u; i < n; i++) {
        cur_q_ddot[i] = out_q_ddot[i];
    }
    return STATUS_RUNNING;
}

// Writes sample number `k` (0 at t = 0) into the trace when it is one of every `trace_every`.
fn trace_sample(k: u32, t: f32) {
    if !net_traced() || k % net.trace_every != 0u {
        return;
    }
    let n = net_robots();
    let base = net.trace_offset + (k / net.trace_every) * (3u + 8u * n);
    trace[base] = t;
    trace[base + 1u] = out_p_des.x;
    trace[base + 2u] = out_p_des.y;
    for (var i = 0u; i < n; i++) {
        let r = base + 3u + 8u * i;
        trace[r] = cur_q[i].x;
        trace[r + 1u] = cur_q[i].y;
        trace[r + 2u] = cur_q_dot[i].x;
        trace[r + 3u] = cur_q_dot[i].y;
        trace[r + 4u] = out_p[i].x;
        trace[r + 5u] = out_p[i].y;
        trace[r + 6u] = out_tau[i].x;
        trace[r + 7u] = out_tau[i].y;
    }
}

// Sample time after step k (0-based): from the step index, the last one exactly `duration`,
// as run_fixed does, so that rows agree across engines.
fn step_end_time(k: u32) -> f32 {
    if k + 1u == net.n_steps {
        return net.duration;
    }
    return f32(k + 1u) * net.dt;
}

fn step_start_time(k: u32) -> f32 {
    if k == 0u {
        return 0.0;
    }
    return step_end_time(k - 1u);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let ni = gid.x;
    if ni >= dispatch.n_nets {
        return;
    }
    var status = net_state[ni].status;
    if status >= STATUS_OK {
        return;
    }
    net = nets[ni];
    load_network();
    let n = net_robots();
    var steps = net_state[ni].steps;
    acc = net_state[ni].acc;
    if status == STATUS_FRESH {
        for (var i = 0u; i < n; i++) {
            let rb = robots[net.robot_offset + i];
            cur_q[i] = rb.q0;
            cur_q_dot[i] = rb.qd0;
        }
        status = evaluate_now(0.0);
        if status == STATUS_RUNNING && too_fast_cur(n, net.metrics.speed_limit) {
            status = STATUS_DIVERGED;
        }
        if status == STATUS_RUNNING {
            sample(0.0, 0.0);
            trace_sample(0u, 0.0);
        }
    } else {
        for (var i = 0u; i < n; i++) {
            let st = state[net.robot_offset + i];
            cur_q[i] = st.q;
            cur_q_dot[i] = st.q_dot;
            cur_q_ddot[i] = st.q_ddot;
        }
    }
    for (var s = 0u; s < dispatch.steps_per_dispatch && status == STATUS_RUNNING; s++) {
        if steps >= net.n_steps {
            status = STATUS_OK;
            break;
        }
        let k = steps;
        let h = select(net.dt, net.h_last, k + 1u == net.n_steps);
        let t = step_start_time(k);
        let t_new = step_end_time(k);
        if !rk_step(net_method(), t, h) {
            status = STATUS_SINGULAR;
            break;
        }
        // accept
        if !finite_new(n) || too_fast_new(n, net.metrics.speed_limit) {
            status = STATUS_DIVERGED;
            break;
        }
        for (var i = 0u; i < n; i++) {
            cur_q[i] = q_new[i];
            cur_q_dot[i] = qd_new[i];
        }
        status = evaluate_now(t_new);
        if status != STATUS_RUNNING {
            break;
        }
        steps += 1u;
        sample(t_new, h);
        trace_sample(steps, t_new);
    }
    if status == STATUS_RUNNING && steps >= net.n_steps {
        status = STATUS_OK;
    }
    if status == STATUS_RUNNING {
        for (var i = 0u; i < n; i++) {
            state[net.robot_offset + i] = RobotState(cur_q[i], cur_q_dot[i], cur_q_ddot[i]);
        }
    }
    net_state[ni].status = status;
    net_state[ni].steps = steps;
    net_state[ni].acc = acc;
}
