// Mirrors src/control.rs (MODEL.md 4, 8). The CPU's slices become private arrays of the network
// this invocation steps (capacity MAX_ROBOTS); `net` is the network's model.

const PI: f32 = 3.141592653589793;

// RhsWork on the CPU.
var<private> e: array<vec2<f32>, MAX_ROBOTS>;
var<private> e_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> e_ddot: array<vec2<f32>, MAX_ROBOTS>;
var<private> tau_ext: array<vec2<f32>, MAX_ROBOTS>;
var<private> dyn_d: array<mat2x2<f32>, MAX_ROBOTS>;
var<private> dyn_c: array<mat2x2<f32>, MAX_ROBOTS>;
var<private> dyn_g: array<vec2<f32>, MAX_ROBOTS>;
// RhsOut on the CPU.
var<private> out_q_ddot: array<vec2<f32>, MAX_ROBOTS>;
var<private> out_tau: array<vec2<f32>, MAX_ROBOTS>;
var<private> out_p: array<vec2<f32>, MAX_ROBOTS>;
var<private> out_p_des: vec2<f32>;
// control.rs RhsWork::dense: the adaptive law's exact-mode loop, 2n rows of 2n + 1.
var<private> loop_k: array<f32, LOOP_CACHE>;
// control.rs RhsWork::dy: what adaptive_loop reads of each robot's dynamics after the solve.
var<private> loop_jp: array<mat2x2<f32>, LOOP_ROBOTS>;
var<private> loop_jp_dot_q_dot: array<vec2<f32>, LOOP_ROBOTS>;
// RhsOut::z_dot: the exact mode's pid integrals' rates (net_integrates).
var<private> out_z_dot: array<vec2<f32>, MAX_ROBOTS>;
// The state network_accelerations is evaluated at (the `q`, `q_dot`, `z` arguments on the CPU;
// eval_z read only where net_integrates).
var<private> eval_q: array<vec2<f32>, MAX_ROBOTS>;
var<private> eval_q_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> eval_z: array<vec2<f32>, MAX_ROBOTS>;

fn wrap_angle(x: f32) -> f32 {
    let y = x - 2.0 * PI * floor((x + PI) / (2.0 * PI));
    // floor puts +pi at -pi; the interval is closed at +pi.
    if y <= -PI {
        return y + 2.0 * PI;
    }
    return y;
}

fn wrap2(v: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(wrap_angle(v.x), wrap_angle(v.y));
}

// The network's gains, b and coupling matrices, copied out of storage once per invocation
// (load_network). On llvmpipe a storage load whose address differs across the SIMD lanes runs
// lane by lane with a bounds check each, and the closed loop reads these O(N^2) times per
// evaluation; a private array gathers in a few instructions (BENCHMARKS.md).
var<private> gain_kp: array<vec2<f32>, MAX_ROBOTS>;
var<private> gain_kd: array<vec2<f32>, MAX_ROBOTS>;
var<private> gain_ki: array<vec2<f32>, MAX_ROBOTS>;
// Pack::integral_weight: 1 where some robot's Ki (pid) or gamma (adaptive) is not 0, read where
// net_integrates.
var<private> integral_weight: f32;
var<private> coupling_b: array<f32, MAX_ROBOTS>;
var<private> coupling_m: array<f32, MAT_CACHE>;
var<private> coupling_m_inv: array<f32, MAT_CACHE>;

fn mats_cached() -> bool {
    return MAT_CACHE >= MAX_ROBOTS * MAX_ROBOTS;
}

// Fills the private copies for `net` (set `net` first).
fn load_network() {
    let n = net_robots();
    for (var i = 0u; i < n; i++) {
        let rb = robots_in[net.robot_offset + i];
        gain_kp[i] = rb.kp;
        gain_kd[i] = rb.kd;
        coupling_b[i] = rb.b;
    }
    integral_weight = 0.0;
    if net_integrates() {
        for (var i = 0u; i < n; i++) {
            let rb = robots_in[net.robot_offset + i];
            gain_ki[i] = rb.ki;
            let moves = select(any(rb.ki != vec2<f32>(0.0, 0.0)), rb.gamma != 0.0, net_law() == LAW_ADAPTIVE);
            if moves {
                integral_weight = 1.0;
            }
        }
    }
    if mats_cached() {
        let nn = n * n;
        for (var k = 0u; k < nn; k++) {
            coupling_m[k] = coupling_in[net.mat_offset + k];
            coupling_m_inv[k] = coupling_in[net.mat_offset + nn + k];
        }
    }
}

// Pack::integrates: the integrator carries pid's integral, or in z.x the adaptive law's
// estimate (the exact mode; the plant mode's controller holds them, plant.wgsl).
fn net_integrates() -> bool {
    return (net_law() == LAW_PID || net_law() == LAW_ADAPTIVE) && !net_plant();
}

// PackData::z_estimates: z.x is the adaptive law's estimate.
fn net_estimates() -> bool {
    return net_law() == LAW_ADAPTIVE && !net_plant();
}

fn m_entry(i: u32, j: u32) -> f32 {
    if mats_cached() {
        return coupling_m[i * net_robots() + j];
    }
    return coupling_in[net.mat_offset + i * net_robots() + j];
}

fn m_inv_entry(i: u32, j: u32) -> f32 {
    if mats_cached() {
        return coupling_m_inv[i * net_robots() + j];
    }
    return coupling_in[net.mat_offset + net_robots() * net_robots() + i * net_robots() + j];
}

// Both branches use the difference form e_i = sum_j W_ij (q_i - q_j) + b_i (q_i - q_des), equal
// to M q - b q_des because every scheme has W 1 + b = 1 (MODEL.md 4). In f32 it matters: the
// differences are formed first (exactly, when the angles are close) instead of cancelling
// sums of angles of size 2 pi, which would leave an error floor of ~1e-6 rad in e.
// W_ij = -M_ij off the diagonal exactly (M = I - W).
fn tracking_errors(des: Desired) {
    let n = net_robots();
    let wrap = net_wrap_errors();
    // One pass over j for e and e_dot together: loop iterations are a budget on llvmpipe
    // (see loop_iterations_per_step in src/engine/gpu/mod.rs).
    for (var i = 0u; i < n; i++) {
        let bi = coupling_b[i];
        var ei: vec2<f32>;
        if wrap {
            ei = wrap2(eval_q[i] - des.q) * bi;
        } else {
            ei = (eval_q[i] - des.q) * bi;
        }
        var edi = (eval_q_dot[i] - des.q_dot) * bi;
        for (var j = 0u; j < n; j++) {
            let w = -m_entry(i, j);
            if w != 0.0 && j != i {
                if wrap {
                    ei += wrap2(eval_q[i] - eval_q[j]) * w;
                } else {
                    ei += (eval_q[i] - eval_q[j]) * w;
                }
                edi += (eval_q_dot[i] - eval_q_dot[j]) * w;
            }
        }
        if wrap {
            ei = wrap2(ei);
        }
        e[i] = ei;
        e_dot[i] = edi;
    }
}

fn solve2(a: mat2x2<f32>, x: vec2<f32>) -> vec2<f32> {
    let det = a[0][0] * a[1][1] - a[1][0] * a[0][1];
    return vec2<f32>((a[1][1] * x.x - a[1][0] * x.y) / det, (a[0][0] * x.y - a[0][1] * x.x) / det);
}

fn pd_feedback(kp: vec2<f32>, kd: vec2<f32>, ei: vec2<f32>, edi: vec2<f32>) -> vec2<f32> {
    return kp * ei + kd * edi;
}

// A quiet NaN, computed at run time so that no compiler folds it away.
fn nan_f32() -> f32 {
    return bitcast<f32>(0x7fc00000u);
}

fn error_acceleration(law: u32, kp: vec2<f32>, kd: vec2<f32>, dy: Dynamics, ei: vec2<f32>, edi: vec2<f32>) -> vec2<f32> {
    let pd = pd_feedback(kp, kd, ei, edi);
    switch law {
        case LAW_COMPUTED_TORQUE: {
            return -pd;
        }
        case LAW_PID: {
            // The integral's term is the caller's (integral_feedback).
            return -pd;
        }
        case LAW_ADAPTIVE: {
            // The same for the adaptive law's estimate (plant.wgsl control, estimate.wgsl).
            return -pd;
        }
        case LAW_PD_PLUS: {
            // D e_ddot + (C + Kd) e_dot + Kp e = 0.
            return -solve2(dy.d, dy.c * edi + pd);
        }
        default: {
            // A law this kernel does not know: the row diverges rather than run another law.
            return vec2<f32>(nan_f32(), nan_f32());
        }
    }
}

// Ki z (the CPU's `+ 0` that keeps Ki = 0 computed torque's rows bit for bit is not needed
// here: no GPU row is compared bit for bit with another law's).
fn integral_feedback(ki: vec2<f32>, zi: vec2<f32>) -> vec2<f32> {
    return ki * zi;
}

fn coupled_accelerations(q_des_ddot: vec2<f32>) {
    let n = net_robots();
    for (var i = 0u; i < n; i++) {
        var acc = vec2<f32>(0.0, 0.0);
        for (var j = 0u; j < n; j++) {
            let bj = coupling_b[j];
            acc += (e_ddot[j] + q_des_ddot * bj) * m_inv_entry(i, j);
        }
        out_q_ddot[i] = acc;
    }
}

fn applied_torque(d: mat2x2<f32>, c: mat2x2<f32>, g: vec2<f32>, q_ddot: vec2<f32>, q_dot: vec2<f32>, tau_ext_i: vec2<f32>) -> vec2<f32> {
    return d * q_ddot + c * q_dot + g - tau_ext_i;
}

// control.rs::applied_torques: every robot's torque at out_q_ddot and the kept dynamics.
fn applied_torques() {
    for (var i = 0u; i < net_robots(); i++) {
        out_tau[i] = applied_torque(dyn_d[i], dyn_c[i], dyn_g[i], out_q_ddot[i], eval_q_dot[i], tau_ext[i]);
    }
}

// The closed loop of network `net` at time t, state eval_q / eval_q_dot, into out_*.
// Returns false where the CPU reports a singular lane. `want_tau` is false for inner RK stages
// (the CPU's Evaluation::Stage): only their accelerations are used, so under computed torque an
// undisturbed robot skips its kinematics and dynamics, which its acceleration does not need.
fn network_accelerations(t: f32, side: u32, want_tau: bool) -> bool {
    let n = net_robots();
    let des = desired(net.trajectory, net.robot, t);
    if !des.ok {
        return false;
    }
    out_p_des = des.p;
    tracking_errors(des);
    if net_estimates() {
        return adaptive_loop(t, side, want_tau, des);
    }
    let integrates = net_integrates();
    for (var i = 0u; i < n; i++) {
        let kp = gain_kp[i];
        let kd = gain_kd[i];
        // z_dot = e, and e_ddot gains -Ki z (MODEL.md 10.2).
        var iz = vec2<f32>(0.0, 0.0);
        if integrates {
            out_z_dot[i] = e[i];
            iz = integral_feedback(gain_ki[i], eval_z[i]);
        }
        let force = disturbance_force(i, t, side);
        let pushed = any(force != vec2<f32>(0.0, 0.0));
        if !want_tau && !pushed && law_cancels_dynamics(net_law()) {
            // Neither its pose nor its dynamics is needed (the CPU's Evaluation::Stage): its
            // singularity is checked at the samples.
            e_ddot[i] = -pd_feedback(kp, kd, e[i], e_dot[i]) - iz;
            tau_ext[i] = vec2<f32>(0.0, 0.0);
            continue;
        }
        let dy = reduced_dynamics(net.robot, eval_q[i], eval_q_dot[i], net.metrics.singular_tol);
        if dy.singular != SING_NONE {
            return false;
        }
        var edd = error_acceleration(net_law(), kp, kd, dy, e[i], e_dot[i]) - iz;
        let te = transpose(dy.jp) * force;
        if pushed {
            edd += solve2(dy.d, te);
        }
        e_ddot[i] = edd;
        tau_ext[i] = te;
        out_p[i] = dy.pose.p;
        dyn_d[i] = dy.d;
        dyn_c[i] = dy.c;
        dyn_g[i] = dy.g;
    }
    coupled_accelerations(des.q_ddot);
    if want_tau {
        applied_torques();
    }
    return true;
}

// dense.rs::solve_augmented: Gaussian elimination with partial pivoting of the n x n system in
// loop_k (n rows of n + 1, the right-hand side last); the last column then holds x. False where
// a pivot falls to LOOP_PIVOT_TOL or below.
fn solve_augmented(n: u32) -> bool {
    let w = n + 1u;
    for (var k = 0u; k < n; k++) {
        for (var r = k + 1u; r < n; r++) {
            if abs(loop_k[r * w + k]) > abs(loop_k[k * w + k]) {
                for (var c = k; c < w; c++) {
                    let top = loop_k[k * w + c];
                    loop_k[k * w + c] = loop_k[r * w + c];
                    loop_k[r * w + c] = top;
                }
            }
        }
        let pivot = loop_k[k * w + k];
        if abs(pivot) <= LOOP_PIVOT_TOL {
            return false;
        }
        for (var r = k + 1u; r < n; r++) {
            let f = loop_k[r * w + k] / pivot;
            if f != 0.0 {
                for (var c = k + 1u; c < w; c++) {
                    loop_k[r * w + c] -= f * loop_k[k * w + c];
                }
            }
        }
    }
    for (var kk = 0u; kk < n; kk++) {
        let k = n - 1u - kk;
        var s = loop_k[k * w + n];
        for (var c = k + 1u; c < n; c++) {
            s -= loop_k[k * w + c] * loop_k[c * w + n];
        }
        loop_k[k * w + n] = s / loop_k[k * w + k];
    }
    return true;
}

// What adaptive_loop kept of robot i's dynamics (control.rs RhsWork::dy): D, J_P, J_P_dot q_dot.
fn kept_dynamics(i: u32) -> Dynamics {
    var dy: Dynamics;
    dy.d = dyn_d[i];
    dy.jp = loop_jp[i];
    dy.jp_dot_q_dot = loop_jp_dot_q_dot[i];
    return dy;
}

// control.rs::adaptive_loop: the adaptive law in the exact mode, after tracking_errors;
// eval_z[i].x is robot i's estimate (kg). Row i of the loop is
// (M q_ddot)_i - m^_i D^^_i^-1 D_L q_ddot_i = e_ddot_i + b_i q_des_ddot, with e_ddot_i =
// -Kp e_i - Kd e_dot_i + D^^_i^-1 (m^_i (C_L q_dot_i + G_L) + tau_ext_i); a network whose every
// estimate is 0 takes computed torque's solve. Every robot is evaluated in full.
fn adaptive_loop(t: f32, side: u32, want_tau: bool, des: Desired) -> bool {
    let n = net_robots();
    let rows = 2u * n;
    let w = rows + 1u;
    if n > LOOP_ROBOTS {
        // GpuEngine::validate refuses these.
        return false;
    }
    let g_acc = net.robot.g;
    var estimating = false;
    for (var i = 0u; i < n; i++) {
        let rb = robots_in[net.robot_offset + i];
        let dy = reduced_dynamics(net.robot, eval_q[i], eval_q_dot[i], net.metrics.singular_tol);
        if dy.singular != SING_NONE {
            return false;
        }
        let force = disturbance_force(i, t, side);
        let m_hat = projected_estimate(rb.payload_max, eval_z[i].x);
        let held = m_hat > 0.0;
        estimating = estimating || held;
        let d_hat = estimated_inertia(dy, m_hat);
        let te = transpose(dy.jp) * force;
        var edd = -pd_feedback(gain_kp[i], gain_kd[i], e[i], e_dot[i]);
        if any(force != vec2<f32>(0.0, 0.0)) {
            edd += solve2(d_hat, te);
        }
        if held {
            edd += solve2(d_hat, payload_regressor(dy, vec2<f32>(0.0, 0.0), g_acc) * m_hat);
        }
        e_ddot[i] = edd;
        tau_ext[i] = te;
        out_p[i] = dy.pose.p;
        dyn_d[i] = dy.d;
        dyn_c[i] = dy.c;
        dyn_g[i] = dy.g;
        loop_jp[i] = dy.jp;
        loop_jp_dot_q_dot[i] = dy.jp_dot_q_dot;
    }
    coupled_accelerations(des.q_ddot);
    if estimating {
        for (var i = 0u; i < n; i++) {
            // Block i of the loop's diagonal loses m^ D^^^-1 D_L, column by column.
            let dy = kept_dynamics(i);
            let m_hat = projected_estimate(robots_in[net.robot_offset + i].payload_max, eval_z[i].x);
            let d_hat = estimated_inertia(dy, m_hat);
            let d_l = transpose(dy.jp) * dy.jp;
            let b0 = solve2(d_hat, d_l[0]) * m_hat;
            let b1 = solve2(d_hat, d_l[1]) * m_hat;
            let r0 = 2u * i * w;
            let r1 = r0 + w;
            for (var j = 0u; j < n; j++) {
                let m = m_entry(i, j);
                if j == i {
                    loop_k[r0 + 2u * j] = m - b0.x;
                    loop_k[r0 + 2u * j + 1u] = -b1.x;
                    loop_k[r1 + 2u * j] = -b0.y;
                    loop_k[r1 + 2u * j + 1u] = m - b1.y;
                } else {
                    loop_k[r0 + 2u * j] = m;
                    loop_k[r0 + 2u * j + 1u] = 0.0;
                    loop_k[r1 + 2u * j] = 0.0;
                    loop_k[r1 + 2u * j + 1u] = m;
                }
            }
            let x = e_ddot[i] + des.q_ddot * coupling_b[i];
            loop_k[r0 + rows] = x.x;
            loop_k[r1 + rows] = x.y;
        }
        if !solve_augmented(rows) {
            return false;
        }
        for (var i = 0u; i < n; i++) {
            out_q_ddot[i] = vec2<f32>(loop_k[2u * i * w + rows], loop_k[(2u * i + 1u) * w + rows]);
        }
    }
    for (var i = 0u; i < n; i++) {
        let rb = robots_in[net.robot_offset + i];
        let dy = kept_dynamics(i);
        let m_hat = projected_estimate(rb.payload_max, eval_z[i].x);
        let y = payload_regressor(dy, out_q_ddot[i], g_acc);
        let rate = payload_rate(gain_kp[i], gain_kd[i], rb.gamma, dy, m_hat, y, e[i], e_dot[i]);
        out_z_dot[i] = vec2<f32>(projected_rate(rb.payload_max, m_hat, rate), 0.0);
    }
    if want_tau {
        applied_torques();
    }
    return true;
}

// PackData::commit_estimates: under the adaptive law in the exact mode, each estimate cur_z.x
// projected onto [0, payload_max] and the largest (its error against the model's payload 0)
// held for the row.
fn commit_estimates() {
    if !net_estimates() {
        return;
    }
    var worst = 0.0;
    for (var i = 0u; i < net_robots(); i++) {
        let m_hat = projected_estimate(robots_in[net.robot_offset + i].payload_max, cur_z[i].x);
        cur_z[i].x = m_hat;
        worst = max(worst, m_hat);
    }
    payload_estimated(worst);
}
