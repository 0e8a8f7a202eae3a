// The plant mode (MODEL.md 9). Mirrors src/plant.rs (Friction::torque, philox2x32,
// normal_pair) and src/engine/cpu/plant.rs (plant_accelerations, measure, quantise, control,
// evaluate_now, sample): each robot's own plant moves under the torque its sampled controller
// holds; at every `control_steps`-th step end the controller reads the measured state,
// estimates its neighbours' accelerations and solves its own row of the coupling loop.
//
// plant_io[] per network, from net.plant_io_offset: the held torques (commanded x, y, applied
// x, y per robot), then the last delay + 1 control instants' measurements (q, q_dot, a^: six
// floats per robot), instant m in slot m % (delay + 1), then PID's integral z per robot (two
// floats, PlantData::z on the CPU), then the adaptive law's estimate per robot (one float,
// PlantData::m_hat).

// The held torques (PlantData::tau_cmd, tau on the CPU).
var<private> plant_tau_cmd: array<vec2<f32>, MAX_ROBOTS>;
var<private> plant_tau: array<vec2<f32>, MAX_ROBOTS>;

fn net_plant() -> bool {
    if SPEC_PLANT != SPEC_ANY {
        return SPEC_PLANT != 0u;
    }
    return net.plant != 0u;
}

// Friction::torque: b_v q_dot + tau_c tanh(q_dot / v_eps) per joint (N m).
fn friction_torque(pr: PlantRobot, q_dot: vec2<f32>) -> vec2<f32> {
    return pr.viscous * q_dot + pr.coulomb * tanh(q_dot / pr.v_eps);
}

// The 64-bit product a b as (hi, lo) words, from 16-bit halves (WGSL has no 64-bit integers).
fn mul_hi_lo(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xffffu;
    let a1 = a >> 16u;
    let b0 = b & 0xffffu;
    let b1 = b >> 16u;
    let ll = a0 * b0;
    let lh = a0 * b1;
    let hl = a1 * b0;
    let hh = a1 * b1;
    let mid = (ll >> 16u) + (lh & 0xffffu) + (hl & 0xffffu);
    return vec2<u32>(hh + (lh >> 16u) + (hl >> 16u) + (mid >> 16u), (ll & 0xffffu) | (mid << 16u));
}

// Philox-2x32-10: the block of counter `ctr` under `key`.
fn philox2x32(ctr: vec2<u32>, key: u32) -> vec2<u32> {
    var c = ctr;
    var k = key;
    for (var round = 0u; round < 10u; round++) {
        if round > 0u {
            k += 0x9E3779B9u;
        }
        let p = mul_hi_lo(0xD256D193u, c.x);
        c = vec2<u32>(p.x ^ k ^ c.y, p.y);
    }
    return c;
}

// normal_pair: the standard normal pair (joint 1, joint 2) of robot `robot`'s `what` (0
// angles, 1 velocities) at control instant m, by Box-Muller (in f32 here, f64 on the CPU).
fn normal_pair(key: u32, robot: u32, what: u32, m: u32) -> vec2<f32> {
    let u = uniform_pair(key, robot, what, m);
    return box_muller(u.x, u.y);
}

// The uniforms (u1, u2) of normal_pair, in (0, 1] and [0, 1).
fn uniform_pair(key: u32, robot: u32, what: u32, m: u32) -> vec2<f32> {
    let x = philox2x32(vec2<u32>(m, 2u * robot + what), key);
    return vec2<f32>((f32(x.x) + 1.0) / 4294967296.0, f32(x.y) / 4294967296.0);
}

// Box-Muller: r (cos a, sin a), r = sqrt(-2 ln u1), a = 2 pi u2.
fn box_muller(u1: f32, u2: f32) -> vec2<f32> {
    let r = sqrt(-2.0 * log(u1));
    let a = 6.283185307179586 * u2;
    return vec2<f32>(r * cos(a), r * sin(a));
}

// The plants' accelerations at (t, eval_q, eval_q_dot) under the held applied torques, pulses
// seen from `side`, into out_q_ddot, and the end effectors into out_p. False where a plant is
// singular.
fn plant_accelerations(t: f32, side: u32) -> bool {
    let n = net_robots();
    for (var i = 0u; i < n; i++) {
        let pr = plants_in[net.plant_offset + i];
        let dy = reduced_dynamics(pr.robot, eval_q[i], eval_q_dot[i], net.metrics.singular_tol);
        if dy.singular != SING_NONE {
            return false;
        }
        var rhs = plant_tau[i] - friction_torque(pr, eval_q_dot[i]) - dy.c * eval_q_dot[i] - dy.g;
        if net_has_pulses() {
            rhs += transpose(dy.jp) * disturbance_force(i, t, side);
        }
        out_q_ddot[i] = solve2(dy.d, rhs);
        out_p[i] = dy.pose.p;
    }
    return true;
}

// An inner stage of rk_step: the plants in the plant mode, the closed loop otherwise.
fn stage_accelerations(t: f32, side: u32) -> bool {
    if net_plant() {
        return plant_accelerations(t, side);
    }
    return network_accelerations(t, side, false);
}

// The measured value of `x` (angles or velocities: MEASURED_*) of robot i at control instant
// m: x plus sigma times the network's normal pair where it is noisy (plant::measure).
fn measure(x: vec2<f32>, sigma: f32, i: u32, what: u32, m: u32) -> vec2<f32> {
    if net.noisy == 0u {
        return x;
    }
    return x + normal_pair(net.noise_key, i, what, m) * sigma;
}

// delta round(x / delta) where an encoder of resolution delta is given, x elsewhere; halves
// round up (plant::quantise).
fn quantise(x: vec2<f32>, delta: f32) -> vec2<f32> {
    if delta > 0.0 {
        return delta * floor(x / delta + 0.5);
    }
    return x;
}

// Where robot i's measurement of slot `slot` starts in plant_io[].
fn history_at(slot: u32, i: u32) -> u32 {
    let n = net_robots();
    return net.plant_io_offset + 4u * n + (slot * n + i) * 6u;
}

// Where robot i's PID integral z (rad s, MODEL.md 10.2) is in plant_io[], after the history.
fn integral_at(i: u32) -> u32 {
    let n = net_robots();
    return net.plant_io_offset + 4u * n + (net.delay + 1u) * n * 6u + 2u * i;
}

// Where robot i's payload estimate m^ (kg, MODEL.md 10.3) is in plant_io[], after the integrals.
fn estimate_at(i: u32) -> u32 {
    let n = net_robots();
    return net.plant_io_offset + 4u * n + (net.delay + 1u) * n * 6u + 2u * n + i;
}

fn history_vec(base: u32, k: u32) -> vec2<f32> {
    return vec2<f32>(plant_io[base + k], plant_io[base + k + 1u]);
}

// Control instant m at (cur_q, cur_q_dot), the desired state `des` at its time: measures,
// estimates and sets every robot's held torque from its own row of the loop. False where the
// model is singular at a measured state.
fn control(m: u32, des: Desired) -> bool {
    let n = net_robots();
    let slots = net.delay + 1u;
    let now = m % slots;
    let prev = (m + slots - 1u) % slots;
    for (var i = 0u; i < n; i++) {
        let q = quantise(measure(cur_q[i], net.sigma_q, i, MEASURED_ANGLE, m), net.delta_q);
        let qd = measure(cur_q_dot[i], net.sigma_qd, i, MEASURED_VELOCITY, m);
        var a = vec2<f32>(0.0, 0.0);
        if m > 0u {
            a = (qd - history_vec(history_at(prev, i), 2u)) * (1.0 / net.ts);
        }
        let base = history_at(now, i);
        plant_io[base] = q.x;
        plant_io[base + 1u] = q.y;
        plant_io[base + 2u] = qd.x;
        plant_io[base + 3u] = qd.y;
        plant_io[base + 4u] = a.x;
        plant_io[base + 5u] = a.y;
    }
    let delayed = m >= net.delay;
    let seen = (m + slots - net.delay % slots) % slots;
    let wrap = net_wrap_errors();
    let adapts = net_law() == LAW_ADAPTIVE;
    var worst = 0.0;
    for (var i = 0u; i < n; i++) {
        let own = history_at(now, i);
        let q_i = history_vec(own, 0u);
        let qd_i = history_vec(own, 2u);
        // The difference form of tracking_errors (control.wgsl), own state against the
        // neighbours' as seen.
        let bi = coupling_b[i];
        var ei: vec2<f32>;
        if wrap {
            ei = wrap2(q_i - des.q) * bi;
        } else {
            ei = (q_i - des.q) * bi;
        }
        var edi = (qd_i - des.q_dot) * bi;
        var acc = des.q_ddot * bi;
        for (var j = 0u; j < n; j++) {
            let w = -m_entry(i, j);
            if w != 0.0 && j != i {
                var q_j: vec2<f32>;
                var qd_j: vec2<f32>;
                var a_j = vec2<f32>(0.0, 0.0);
                if delayed {
                    let b = history_at(seen, j);
                    q_j = history_vec(b, 0u);
                    qd_j = history_vec(b, 2u);
                    a_j = history_vec(b, 4u);
                } else {
                    let rb = robots_in[net.robot_offset + j];
                    q_j = rb.q0;
                    qd_j = rb.qd0;
                }
                if wrap {
                    ei += wrap2(q_i - q_j) * w;
                } else {
                    ei += (q_i - q_j) * w;
                }
                edi += (qd_i - qd_j) * w;
                acc += a_j * w;
            }
        }
        if wrap {
            ei = wrap2(ei);
        }
        var feedback = pd_feedback(gain_kp[i], gain_kd[i], ei, edi);
        let integrates = net_law() == LAW_PID;
        let zi = integral_at(i);
        var z = vec2<f32>(0.0, 0.0);
        if integrates {
            // plant_io starts poisoned: the integral starts at 0 at the first instant.
            if m > 0u {
                z = history_vec(zi, 0u);
            }
            feedback += robots_in[net.robot_offset + i].ki * z;
        }
        acc -= feedback;
        let q_ddot = acc * (1.0 / m_entry(i, i));
        let dy = reduced_dynamics(net.robot, q_i, qd_i, net.metrics.singular_tol);
        if dy.singular != SING_NONE {
            return false;
        }
        var tau = dy.d * q_ddot + dy.c * qd_i + dy.g;
        if adapts {
            // Certainty equivalence: the torque of the instant carries the estimate it held,
            // which then moves with the measured state (MODEL.md 10.3). plant_io starts
            // poisoned: the estimate starts at 0 at the first instant.
            let mi = estimate_at(i);
            var m_hat = 0.0;
            if m > 0u {
                m_hat = plant_io[mi];
            }
            tau += payload_regressor(dy, q_ddot, net.robot.g) * m_hat;
            let y = payload_regressor(dy, history_vec(own, 4u), net.robot.g);
            let rb = robots_in[net.robot_offset + i];
            let next = payload_update(gain_kp[i], gain_kd[i], rb.gamma, rb.payload_max, dy, m_hat, y, ei, edi, net.ts);
            plant_io[mi] = next;
            worst = max(worst, abs(next - plants_in[net.plant_offset + i].payload));
        }
        plant_tau_cmd[i] = tau;
        // A torque that is not finite stays so (and stops the run as diverged).
        let lim = plants_in[net.plant_offset + i].tau_max;
        plant_tau[i] = select(clamp(tau, -lim, lim), tau, !is_finite_vec2(tau));
        if integrates {
            // Conditional integration: the integral is held while the command saturates.
            let held = abs(tau.x) > lim.x || abs(tau.y) > lim.y;
            if !held {
                z += ei * net.ts;
            }
            plant_io[zi] = z.x;
            plant_io[zi + 1u] = z.y;
        }
    }
    if adapts {
        payload_estimated(worst);
    }
    return true;
}

// evaluate_now in the plant mode: the plants at (t, cur_q, cur_q_dot) under the held torque
// into out_* and cur_q_ddot, the desired point `des.p`; returns a STATUS_*.
fn plant_evaluate_now(t: f32, des: Desired) -> u32 {
    let n = net_robots();
    for (var i = 0u; i < n; i++) {
        eval_q[i] = cur_q[i];
        eval_q_dot[i] = cur_q_dot[i];
    }
    if !plant_evaluate_into(t, SIDE_RIGHT, des) {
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

// Counts, for the sample at t, the commanded torque components over the limit
// (plant::count_saturated).
fn plant_count_saturated(t: f32) {
    var over = 0.0;
    for (var i = 0u; i < net_robots(); i++) {
        let c = abs(plant_tau_cmd[i]) > plants_in[net.plant_offset + i].tau_max;
        over += select(0.0, 1.0, c.x) + select(0.0, 1.0, c.y);
    }
    saturated(t, over);
}

// The state at t = 0 (plant::start): the first control instant, then the evaluation under its
// torque. Returns a STATUS_*.
fn plant_start() -> u32 {
    return plant_instant(0u, 0.0);
}

// Control instant m at t (plant::instant): the measurement and the new held torque, then the
// evaluation under it. Returns a STATUS_*.
fn plant_instant(m: u32, t: f32) -> u32 {
    let des = desired(net.trajectory, net.robot, t);
    if !des.ok || !control(m, des) {
        return STATUS_SINGULAR;
    }
    return plant_evaluate_now(t, des);
}

// The index of the first control instant after t, whose time is that times Ts
// (plant::next_instant); t on an instant counts as past it.
fn next_instant(t: f32) -> u32 {
    return u32(floor((t + edge_tol(t)) / net.ts)) + 1u;
}

// The plants at (t, eval_q, eval_q_dot) under the held torques, pulses seen from `side`, into
// out_* with the desired point `des.p` (plant::evaluate_into): the evaluation of a sample and
// of an adaptive step's end. False where a plant is singular or the circle out of reach.
fn plant_evaluate_into(t: f32, side: u32, des: Desired) -> bool {
    if !des.ok || !plant_accelerations(t, side) {
        return false;
    }
    for (var i = 0u; i < net_robots(); i++) {
        out_tau[i] = plant_tau[i];
    }
    out_p_des = des.p;
    return true;
}

// The end of step k at t_new (plant::end_step): a control instant at every n-th step end, then
// the evaluation under the held torque. Returns a STATUS_*.
fn plant_end_step(k: u32, t_new: f32) -> u32 {
    let des = desired(net.trajectory, net.robot, t_new);
    if (k + 1u) % net.control_steps == 0u && des.ok {
        if !control((k + 1u) / net.control_steps, des) {
            return STATUS_SINGULAR;
        }
    }
    return plant_evaluate_now(t_new, des);
}

// The held torques as the last dispatch left them.
fn plant_resume() {
    for (var i = 0u; i < net_robots(); i++) {
        let b = net.plant_io_offset + 4u * i;
        plant_tau_cmd[i] = history_vec(b, 0u);
        plant_tau[i] = history_vec(b, 2u);
    }
}

// Keeps the held torques for the next dispatch (keep_state keeps the robots' state).
fn plant_keep() {
    for (var i = 0u; i < net_robots(); i++) {
        let b = net.plant_io_offset + 4u * i;
        plant_io[b] = plant_tau_cmd[i].x;
        plant_io[b + 1u] = plant_tau_cmd[i].y;
        plant_io[b + 2u] = plant_tau[i].x;
        plant_io[b + 3u] = plant_tau[i].y;
    }
}
