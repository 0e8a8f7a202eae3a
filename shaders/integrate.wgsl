// Mirrors src/integrate.rs: the fixed-step tableaux and rk_step over the network's state.
// dopri5 (adaptive) is CPU-only; the host refuses it before upload.

// Tableaux padded to 4 stages, private arrays indexed at run time by method and stage:
// c[s], a[s][j] flattened as s * 4 + j, b[s]; methods 0 euler, 1 ode3 (Bogacki-Shampine),
// 2 rk4, as in integrate.rs.
var<private> STAGES: array<u32, 3> = array<u32, 3>(1u, 3u, 4u);
var<private> TAB_C: array<f32, 12> = array<f32, 12>(
    0.0, 0.0, 0.0, 0.0,
    0.0, 0.5, 0.75, 0.0,
    0.0, 0.5, 0.5, 1.0,
);
var<private> TAB_A: array<f32, 48> = array<f32, 48>(
    0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0,  0.5, 0.0, 0.0, 0.0,  0.0, 0.75, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0,  0.5, 0.0, 0.0, 0.0,  0.0, 0.5, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0,
);
var<private> TAB_B: array<f32, 12> = array<f32, 12>(
    1.0, 0.0, 0.0, 0.0,
    0.2222222222222222, 0.3333333333333333, 0.4444444444444444, 0.0,
    0.16666666666666666, 0.3333333333333333, 0.3333333333333333, 0.16666666666666666,
);

// The network's current state (data.q, data.q_dot, data.now.q_ddot on the CPU).
var<private> cur_q: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_ddot: array<vec2<f32>, MAX_ROBOTS>;
// StepWork on the CPU.
var<private> kq: array<array<vec2<f32>, MAX_ROBOTS>, 4>;
var<private> kv: array<array<vec2<f32>, MAX_ROBOTS>, 4>;
var<private> q_new: array<vec2<f32>, MAX_ROBOTS>;
var<private> qd_new: array<vec2<f32>, MAX_ROBOTS>;

fn stage_side(c: f32) -> u32 {
    return select(SIDE_RIGHT, SIDE_LEFT, c >= 1.0);
}

// One step of size h from (t, cur_*): fills q_new, qd_new. False where the CPU returns
// Err(Singularity) from a stage.
fn rk_step(method: u32, t: f32, h: f32) -> bool {
    let n = net_robots();
    let stages = STAGES[method];
    for (var i = 0u; i < n; i++) {
        kq[0][i] = cur_q_dot[i];
        kv[0][i] = cur_q_ddot[i];
    }
    for (var s = 1u; s < stages; s++) {
        for (var i = 0u; i < n; i++) {
            var dq = vec2<f32>(0.0, 0.0);
            var dv = vec2<f32>(0.0, 0.0);
            for (var j = 0u; j < s; j++) {
                let a = TAB_A[method * 16u + s * 4u + j];
                if a != 0.0 {
                    dq += kq[j][i] * a;
                    dv += kv[j][i] * a;
                }
            }
            eval_q[i] = cur_q[i] + dq * h;
            eval_q_dot[i] = cur_q_dot[i] + dv * h;
        }
        let c = TAB_C[method * 4u + s];
        if !network_accelerations(t + c * h, stage_side(c), false) {
            return false;
        }
        for (var i = 0u; i < n; i++) {
            kv[s][i] = out_q_ddot[i];
            kq[s][i] = eval_q_dot[i];
        }
    }
    for (var i = 0u; i < n; i++) {
        var dq = vec2<f32>(0.0, 0.0);
        var dv = vec2<f32>(0.0, 0.0);
        for (var s = 0u; s < stages; s++) {
            let b = TAB_B[method * 4u + s];
            if b != 0.0 {
                dq += kq[s][i] * b;
                dv += kv[s][i] * b;
            }
        }
        q_new[i] = cur_q[i] + dq * h;
        qd_new[i] = cur_q_dot[i] + dv * h;
    }
    return true;
}
