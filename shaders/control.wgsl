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
// Pack::integral_weight: 1 where some robot's Ki is not 0, read where net_integrates.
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
            let ki = robots_in[net.robot_offset + i].ki;
            gain_ki[i] = ki;
            if any(ki != vec2<f32>(0.0, 0.0)) {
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

// Pack::integrates: the integrator carries pid's integral (the exact mode; the plant mode's
// controller holds it, plant.wgsl).
fn net_integrates() -> bool {
    return net_law() == LAW_PID && !net_plant();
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
        for (var i = 0u; i < n; i++) {
            out_tau[i] = applied_torque(dyn_d[i], dyn_c[i], dyn_g[i], out_q_ddot[i], eval_q_dot[i], tau_ext[i]);
        }
    }
    return true;
}
