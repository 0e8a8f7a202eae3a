// Mirrors src/integrate.rs: the Butcher tableaux, rk_step over the network's state, and
// dopri5's error norm and step-size controller (the adaptive loop is step.wgsl::step_adaptive,
// mirroring src/engine/cpu/adaptive.rs).

const METHOD_EULER: u32 = 0u;
const METHOD_ODE3: u32 = 1u;
const METHOD_RK4: u32 = 2u;
const METHOD_DOPRI5: u32 = 3u;

// Tableaux padded to 7 stages, private arrays indexed at run time by method and stage:
// c[m * 7 + s], a[m * 49 + s * 7 + j], b[m * 7 + s]; methods METHOD_* above, as in
// integrate.rs (EULER, ODE3, RK4, DOPRI5).
var<private> STAGES: array<u32, 4> = array<u32, 4>(1u, 3u, 4u, 7u);
var<private> TAB_C: array<f32, 28> = array<f32, 28>(
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.5, 0.75, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.5, 0.5, 1.0, 0.0, 0.0, 0.0,
    0.0, 0.2, 0.3, 0.8, 0.8888888888888888, 1.0, 1.0,
);
var<private> TAB_A: array<f32, 196> = array<f32, 196>(
    // euler
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    // ode3
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.75, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    // rk4
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    // dopri5 (row 6 is the FSAL row, equal to b)
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.075, 0.225, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.9777777777777777, -3.7333333333333334, 3.5555555555555554, 0.0, 0.0, 0.0, 0.0,
    2.9525986892242035, -11.595793324188385, 9.822892851699436, -0.2908093278463649, 0.0, 0.0, 0.0,
    2.8462752525252526, -10.757575757575758, 8.906422717743473, 0.2784090909090909, -0.2735313036020583, 0.0, 0.0,
    0.09114583333333333, 0.0, 0.44923629829290207, 0.6510416666666666, -0.322376179245283, 0.13095238095238096, 0.0,
);
var<private> TAB_B: array<f32, 28> = array<f32, 28>(
    1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.2222222222222222, 0.3333333333333333, 0.4444444444444444, 0.0, 0.0, 0.0, 0.0,
    0.16666666666666666, 0.3333333333333333, 0.3333333333333333, 0.16666666666666666, 0.0, 0.0, 0.0,
    0.09114583333333333, 0.0, 0.44923629829290207, 0.6510416666666666, -0.322376179245283, 0.13095238095238096, 0.0,
);
// DOPRI5.e = b - b_hat.
var<private> DOPRI5_E: array<f32, 7> = array<f32, 7>(
    0.0012326388888888888, 0.0, -0.0042527702905061394, 0.03697916666666667,
    -0.05086379716981132, 0.0419047619047619, -0.025,
);

// adaptive.rs MAX_REJECTED: rejections in a row after which a network counts as diverged.
const MAX_REJECTED: u32 = 60u;

// The network's current state (data.q, data.q_dot, data.now.q_ddot on the CPU).
var<private> cur_q: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_ddot: array<vec2<f32>, MAX_ROBOTS>;
// StepWork on the CPU; dopri5's seventh stage is the end state (FSAL), kept in qd_new and
// out_q_ddot, so six stages are stored.
var<private> kq: array<array<vec2<f32>, MAX_ROBOTS>, 6>;
var<private> kv: array<array<vec2<f32>, MAX_ROBOTS>, 6>;
var<private> q_new: array<vec2<f32>, MAX_ROBOTS>;
var<private> qd_new: array<vec2<f32>, MAX_ROBOTS>;

fn stage_side(c: f32) -> u32 {
    return select(SIDE_RIGHT, SIDE_LEFT, c >= 1.0);
}

// One step of size h from (t, cur_*): fills q_new, qd_new. False where the CPU returns
// a singular lane from a stage. dopri5's seventh (FSAL) stage is left to the caller.
fn rk_step(method: u32, t: f32, h: f32) -> bool {
    let n = net_robots();
    let stages = STAGES[method];
    // The last dopri5 stage is the end state itself (FSAL): it needs no stage of its own.
    let evaluated = select(stages, stages - 1u, method == METHOD_DOPRI5);
    for (var i = 0u; i < n; i++) {
        kq[0][i] = cur_q_dot[i];
        kv[0][i] = cur_q_ddot[i];
    }
    for (var s = 1u; s < evaluated; s++) {
        for (var i = 0u; i < n; i++) {
            var dq = vec2<f32>(0.0, 0.0);
            var dv = vec2<f32>(0.0, 0.0);
            for (var j = 0u; j < s; j++) {
                let a = TAB_A[method * 49u + s * 7u + j];
                if a != 0.0 {
                    dq += kq[j][i] * a;
                    dv += kv[j][i] * a;
                }
            }
            eval_q[i] = cur_q[i] + dq * h;
            eval_q_dot[i] = cur_q_dot[i] + dv * h;
        }
        let c = TAB_C[method * 7u + s];
        if !network_accelerations(t + h * c, stage_side(c), false) {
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
        for (var s = 0u; s < evaluated; s++) {
            let b = TAB_B[method * 7u + s];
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

// Hairer's scaled RMS error norm of the dopri5 step of size h just taken by rk_step, given the
// seventh stage's acceleration in out_q_ddot (the end state's evaluation). Acceptable when <= 1.
fn dopri5_error(h: f32, rtol: f32, atol: f32) -> f32 {
    let n = net_robots();
    var sum = 0.0;
    for (var i = 0u; i < n; i++) {
        var eq = vec2<f32>(0.0, 0.0);
        var ev = vec2<f32>(0.0, 0.0);
        for (var s = 0u; s < 6u; s++) {
            let e = DOPRI5_E[s];
            if e != 0.0 {
                eq += kq[s][i] * e;
                ev += kv[s][i] * e;
            }
        }
        eq += qd_new[i] * DOPRI5_E[6];
        ev += out_q_ddot[i] * DOPRI5_E[6];
        let sq = vec2<f32>(atol) + rtol * max(abs(cur_q[i]), abs(q_new[i]));
        let sv = vec2<f32>(atol) + rtol * max(abs(cur_q_dot[i]), abs(qd_new[i]));
        let a = eq * h / sq;
        let b = ev * h / sv;
        sum += dot(a, a) + dot(b, b);
    }
    return sqrt(sum / f32(4u * n));
}

// Step-size update for an embedded pair of order `order` (5 for dopri5): safety 0.9, shrinking
// at most 5x, growing at most 10x (10x at a zero error, where err^(-1/order) is infinite).
fn next_step(h: f32, err: f32, order: f32) -> f32 {
    if err == 0.0 {
        return h * 10.0;
    }
    let fac = clamp(pow(err, -1.0 / order) * 0.9, 0.2, 10.0);
    return h * fac;
}
