// The batch entry points: one invocation steps one network, `dispatch_in.steps_per_dispatch` steps
// (adaptive: tries) per dispatch, state kept in `state` / `net_state` between dispatches.
// `step` mirrors core/src/cpu/fixed.rs (the fixed-step methods), `step_adaptive`
// core/src/cpu/adaptive.rs (the embedded pairs, Method::is_adaptive).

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
    let integrates = net_integrates();
    for (var i = 0u; i < n; i++) {
        ok = ok && is_finite_vec2(q_new[i]) && is_finite_vec2(qd_new[i]);
        if integrates {
            ok = ok && is_finite_vec2(z_new[i]);
        }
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
    let integrates = net_integrates();
    for (var i = 0u; i < n; i++) {
        eval_q[i] = cur_q[i];
        eval_q_dot[i] = cur_q_dot[i];
        if integrates {
            eval_z[i] = cur_z[i];
        }
    }
    if !network_accelerations(t, SIDE_RIGHT, true) {
        return STATUS_SINGULAR;
    }
    if !finite_out(n) {
        return STATUS_DIVERGED;
    }
    for (var i = 0u; i < n; i++) {
        cur_q_ddot[i] = out_q_ddot[i];
        if integrates {
            cur_z_dot[i] = out_z_dot[i];
        }
    }
    return STATUS_RUNNING;
}

// Writes sample number `k` (0 at t = 0) into the trace when it is one of every `trace_every`.
fn trace_sample(k: u32, t: f32) {
    if !net_traced() || k % net.trace_every != 0u {
        return;
    }
    let n = net_robots();
    let rec = TRACE_HEAD + TRACE_ROBOT * n;
    let base = net.trace_offset + (k / net.trace_every) * rec;
    // An adaptive run takes as many steps as it needs: the host sized the trace for an
    // estimate, and runs again with a larger one when the steps read back say it was short.
    if base + rec > arrayLength(&trace_out) {
        return;
    }
    trace_out[base] = t;
    trace_out[base + TRACE_P_DES] = out_p_des.x;
    trace_out[base + TRACE_P_DES + 1u] = out_p_des.y;
    for (var i = 0u; i < n; i++) {
        let r = base + TRACE_HEAD + TRACE_ROBOT * i;
        trace_out[r + TRACE_Q] = cur_q[i].x;
        trace_out[r + TRACE_Q + 1u] = cur_q[i].y;
        trace_out[r + TRACE_Q_DOT] = cur_q_dot[i].x;
        trace_out[r + TRACE_Q_DOT + 1u] = cur_q_dot[i].y;
        trace_out[r + TRACE_P] = out_p[i].x;
        trace_out[r + TRACE_P + 1u] = out_p[i].y;
        trace_out[r + TRACE_TAU] = out_tau[i].x;
        trace_out[r + TRACE_TAU + 1u] = out_tau[i].y;
        // The estimate the controller holds (plant_io starts poisoned: the host reads that
        // as the estimate's start, 0).
        var m_hat = 0.0;
        if net_plant() && net_law() == LAW_ADAPTIVE {
            m_hat = plant_io[estimate_at(i)];
        } else if net_estimates() {
            m_hat = cur_z[i].x;
        }
        trace_out[r + TRACE_M_HAT] = m_hat;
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

// The network's state at the start of a dispatch (fixed.rs start / adaptive.rs run): a fresh
// network from its initial conditions, evaluated, checked and sampled at t = 0; a running one
// as the last dispatch left it. Returns the status.
fn begin(status: u32) -> u32 {
    let n = net_robots();
    if status != STATUS_FRESH {
        for (var i = 0u; i < n; i++) {
            let st = state_io[net.robot_offset + i];
            cur_q[i] = st.q;
            cur_q_dot[i] = st.q_dot;
            cur_q_ddot[i] = st.q_ddot;
            cur_z[i] = st.z;
            cur_z_dot[i] = st.z_dot;
        }
        if net_plant() {
            plant_resume();
        }
        return status;
    }
    for (var i = 0u; i < n; i++) {
        let rb = robots_in[net.robot_offset + i];
        cur_q[i] = rb.q0;
        cur_q_dot[i] = rb.qd0;
        cur_z[i] = vec2<f32>(0.0, 0.0);
    }
    var st: u32;
    if net_plant() {
        st = plant_start();
    } else {
        commit_estimates();
        st = evaluate_now(0.0);
    }
    if st == STATUS_RUNNING && too_fast_cur(n, net.metrics.speed_limit) {
        st = STATUS_DIVERGED;
    }
    if st == STATUS_RUNNING {
        sample_step(0.0, 0.0);
        trace_sample(0u, 0.0);
    }
    return st;
}

// The metric sample at t ending a step of dt (fixed.rs sample_step), with the plant mode's
// saturation count.
fn sample_step(t: f32, dt: f32) {
    if net_plant() {
        plant_count_saturated(t);
    }
    sample(t, dt);
}

// Keeps a running network's state for the next dispatch.
fn keep_state(status: u32) {
    if status != STATUS_RUNNING {
        return;
    }
    for (var i = 0u; i < net_robots(); i++) {
        state_io[net.robot_offset + i] = RobotState(cur_q[i], cur_q_dot[i], cur_q_ddot[i], cur_z[i], cur_z_dot[i]);
    }
    if net_plant() {
        plant_keep();
    }
}

// Loads network `ni` of the dispatch into `net` (and its matrices, load_network); false where
// there is no such network or it has finished in an earlier dispatch.
fn open_network(ni: u32) -> bool {
    if ni >= dispatch_in.n_nets || net_state_io[ni].status >= STATUS_OK {
        return false;
    }
    net = nets_in[ni];
    load_network();
    return true;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let ni = gid.x;
    if !open_network(ni) {
        return;
    }
    var status = net_state_io[ni].status;
    let n = net_robots();
    let integrates = net_integrates();
    var steps = net_state_io[ni].steps;
    acc = net_state_io[ni].acc;
    status = begin(status);
    for (var s = 0u; s < dispatch_in.steps_per_dispatch && status == STATUS_RUNNING; s++) {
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
            if integrates {
                cur_z[i] = z_new[i];
            }
        }
        commit_estimates();
        if net_plant() {
            status = plant_end_step(k, t_new);
        } else {
            status = evaluate_now(t_new);
        }
        if status != STATUS_RUNNING {
            break;
        }
        steps += 1u;
        sample_step(t_new, h);
        trace_sample(steps, t_new);
    }
    if status == STATUS_RUNNING && steps >= net.n_steps {
        status = STATUS_OK;
    }
    keep_state(status);
    net_state_io[ni].status = status;
    net_state_io[ni].steps = steps;
    net_state_io[ni].acc = acc;
}

// The first pulse edge of the network after t (s) and up to the end (an edge on the end
// included): the next breakpoint of adaptive.rs lane_edges, or -1 for none. Edges are formed
// as pulse_active forms them.
fn next_edge(t: f32) -> f32 {
    var next = -1.0;
    if !net_has_pulses() {
        return next;
    }
    let end = net.duration + edge_tol(net.duration);
    for (var k = 0u; k < net.n_dist; k++) {
        let d = dists_in[net.dist_offset + k];
        for (var side = 0u; side < 2u; side++) {
            let e = select(d.t0, d.t0 + d.duration, side == 1u);
            if e > t + edge_tol(t) && e > edge_tol(e) && e < end && (next < 0.0 || e < next) {
                next = e;
            }
        }
    }
    return next;
}

// The smallest step an adaptive run may shrink to before it counts as diverged (s), as
// adaptive.rs: 2^-20 max(duration, 1), 8 f32 ulps of the end time, so that every accepted step
// moves the f32 clock.
fn h_min() -> f32 {
    return max(net.duration, 1.0) * H_MIN_FRACTION;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn step_adaptive(@builtin(global_invocation_id) gid: vec3<u32>) {
    let ni = gid.x;
    if !open_network(ni) {
        return;
    }
    var status = net_state_io[ni].status;
    let n = net_robots();
    let integrates = net_integrates();
    var steps = net_state_io[ni].steps;
    var t = net_state_io[ni].t;
    var h = net_state_io[ni].h;
    var rejected = net_state_io[ni].rejected;
    acc = net_state_io[ni].acc;
    if status == STATUS_FRESH {
        t = 0.0;
        h = min(net.dt, net.duration);
        rejected = 0u;
    }
    status = begin(status);
    let method = net_method();
    // A method without an error estimate, or a code this prelude does not know: the row
    // diverges rather than step with another method's tableau.
    if status == STATUS_RUNNING && !method_is_adaptive(method) {
        status = STATUS_DIVERGED;
    }
    let order = f32(TAB_ORDER[method]);
    let t_end_run = net.duration - edge_tol(net.duration);
    for (var s = 0u; s < dispatch_in.steps_per_dispatch && status == STATUS_RUNNING; s++) {
        if t >= t_end_run {
            status = STATUS_OK;
            break;
        }
        // The step to try, shortened to land on the next breakpoint: a pulse edge or, in the
        // plant mode, a control instant.
        var h_try = min(min(h, net.dt), net.duration - t);
        let edge = next_edge(t);
        var m_next = 0u;
        var instant = -1.0;
        if net_plant() {
            m_next = next_instant(t);
            instant = f32(m_next) * net.ts;
        }
        var b = edge;
        if instant >= 0.0 && (b < 0.0 || instant < b) {
            b = instant;
        }
        var on_edge = false;
        var on_instant = false;
        if b >= 0.0 && t + h_try >= b - edge_tol(b) {
            h_try = b - t;
            on_edge = edge >= 0.0 && abs(edge - b) <= edge_tol(b);
            on_instant = instant >= 0.0 && abs(instant - b) <= edge_tol(b);
        }
        if !rk_step(method, t, h_try) {
            status = STATUS_SINGULAR;
            break;
        }
        // The end lands exactly on the breakpoint or the duration, which an f32 sum may miss
        // by an ulp.
        var t_new = select(t + h_try, net.duration, t + h_try >= t_end_run);
        if on_instant {
            t_new = select(instant, net.duration, instant >= t_end_run);
        } else if on_edge {
            t_new = select(edge, net.duration, edge >= t_end_run);
        }
        // The end evaluation: a FSAL pair's last stage, and the new state's evaluation unless the
        // step ends on a breakpoint (on an edge it sees the pulse from the left; on an instant the
        // torque changes there).
        for (var i = 0u; i < n; i++) {
            eval_q[i] = q_new[i];
            eval_q_dot[i] = qd_new[i];
            if integrates {
                eval_z[i] = z_new[i];
            }
        }
        let side = select(SIDE_RIGHT, SIDE_LEFT, on_edge);
        var evaluated: bool;
        if net_plant() {
            evaluated = plant_evaluate_into(t_new, side, desired(net.trajectory, net.robot, t_new));
        } else {
            evaluated = network_accelerations(t_new, side, true);
        }
        if !evaluated {
            status = STATUS_SINGULAR;
            break;
        }
        let err = error_norm(method, h_try, net.rtol, net.atol);
        if !(err <= 1.0) {
            let shrunk = select(h_try * STEP_SHRINK, next_step(h_try, err, order), is_finite_f32(err));
            rejected += 1u;
            if rejected > MAX_REJECTED || shrunk < h_min() {
                status = STATUS_DIVERGED;
                break;
            }
            h = shrunk;
            continue;
        }
        rejected = 0u;
        if !finite_new(n) || too_fast_new(n, net.metrics.speed_limit) {
            status = STATUS_DIVERGED;
            break;
        }
        h = next_step(h_try, err, order);
        for (var i = 0u; i < n; i++) {
            cur_q[i] = q_new[i];
            cur_q_dot[i] = qd_new[i];
            if integrates {
                cur_z[i] = z_new[i];
            }
        }
        commit_estimates();
        t = t_new;
        if on_instant {
            status = plant_instant(m_next, t);
            if status != STATUS_RUNNING {
                break;
            }
        } else if on_edge {
            if net_plant() {
                status = plant_evaluate_now(t, desired(net.trajectory, net.robot, t));
            } else {
                status = evaluate_now(t);
            }
            if status != STATUS_RUNNING {
                break;
            }
        } else {
            if !finite_out(n) {
                status = STATUS_DIVERGED;
                break;
            }
            for (var i = 0u; i < n; i++) {
                cur_q_ddot[i] = out_q_ddot[i];
                if integrates {
                    cur_z_dot[i] = out_z_dot[i];
                }
            }
        }
        steps += 1u;
        sample_step(t, h_try);
        trace_sample(steps, t);
    }
    if status == STATUS_RUNNING && t >= t_end_run {
        status = STATUS_OK;
    }
    keep_state(status);
    net_state_io[ni].status = status;
    net_state_io[ni].steps = steps;
    net_state_io[ni].acc = acc;
    net_state_io[ni].t = t;
    net_state_io[ni].h = h;
    net_state_io[ni].rejected = rejected;
}
