// Mirrors core/src/physics/integrate.rs: rk_step over the network's state, and an embedded
// pair's error norm and step-size controller (the adaptive loop is step.wgsl::step_adaptive,
// mirroring core/src/cpu/adaptive.rs).

// The codes METHOD_*, the tableaux (STAGES, TAB_C, TAB_A, TAB_B, TAB_E, TAB_ORDER, TAB_FSAL),
// MAX_REJECTED and the controller's STEP_* constants are in the prelude, written from
// integrate.rs: every method reads its own by its code, so a new one needs no WGSL.

// The network's current state (data.q, data.q_dot, data.now.q_ddot on the CPU).
var<private> cur_q: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_q_ddot: array<vec2<f32>, MAX_ROBOTS>;
// StepWork on the CPU; a FSAL pair's last stage is the end state's evaluation, kept in qd_new
// and out_q_ddot, so KEPT_STAGES are stored.
var<private> kq: array<array<vec2<f32>, MAX_ROBOTS>, KEPT_STAGES>;
var<private> kv: array<array<vec2<f32>, MAX_ROBOTS>, KEPT_STAGES>;
var<private> q_new: array<vec2<f32>, MAX_ROBOTS>;
var<private> qd_new: array<vec2<f32>, MAX_ROBOTS>;
// The exact mode's pid integrals (data.z, data.now.z_dot, StepWork's kz and z_new on the CPU),
// touched only where net_integrates.
var<private> cur_z: array<vec2<f32>, MAX_ROBOTS>;
var<private> cur_z_dot: array<vec2<f32>, MAX_ROBOTS>;
var<private> kz: array<array<vec2<f32>, MAX_ROBOTS>, KEPT_STAGES>;
var<private> z_new: array<vec2<f32>, MAX_ROBOTS>;

fn stage_side(c: f32) -> u32 {
    return select(SIDE_RIGHT, SIDE_LEFT, c >= 1.0);
}

// One step of size h from (t, cur_*): fills q_new, qd_new (and z_new). False where the CPU
// returns a singular lane from a stage. A FSAL pair's last stage is left to the caller.
fn rk_step(method: u32, t: f32, h: f32) -> bool {
    let n = net_robots();
    let stages = STAGES[method];
    let integrates = net_integrates();
    // A FSAL pair's last stage is the end state's evaluation: it needs no stage of its own.
    let evaluated = stages - TAB_FSAL[method];
    // The integral rides in the loops of (q, q_dot), so that it adds no loop iterations (a
    // budget on llvmpipe: loop_iterations_per_step in src/engine/gpu/mod.rs).
    for (var i = 0u; i < n; i++) {
        kq[0][i] = cur_q_dot[i];
        kv[0][i] = cur_q_ddot[i];
        if integrates {
            kz[0][i] = cur_z_dot[i];
        }
    }
    for (var s = 1u; s < evaluated; s++) {
        for (var i = 0u; i < n; i++) {
            var dq = vec2<f32>(0.0, 0.0);
            var dv = vec2<f32>(0.0, 0.0);
            var dz = vec2<f32>(0.0, 0.0);
            for (var j = 0u; j < s; j++) {
                let a = TAB_A[(method * PADDED_STAGES + s) * PADDED_STAGES + j];
                if a != 0.0 {
                    dq += kq[j][i] * a;
                    dv += kv[j][i] * a;
                    if integrates {
                        dz += kz[j][i] * a;
                    }
                }
            }
            eval_q[i] = cur_q[i] + dq * h;
            eval_q_dot[i] = cur_q_dot[i] + dv * h;
            if integrates {
                eval_z[i] = cur_z[i] + dz * h;
            }
        }
        let c = TAB_C[method * PADDED_STAGES + s];
        if !stage_accelerations(t + h * c, stage_side(c)) {
            return false;
        }
        for (var i = 0u; i < n; i++) {
            kv[s][i] = out_q_ddot[i];
            kq[s][i] = eval_q_dot[i];
            if integrates {
                kz[s][i] = out_z_dot[i];
            }
        }
    }
    for (var i = 0u; i < n; i++) {
        var dq = vec2<f32>(0.0, 0.0);
        var dv = vec2<f32>(0.0, 0.0);
        var dz = vec2<f32>(0.0, 0.0);
        for (var s = 0u; s < evaluated; s++) {
            let b = TAB_B[method * PADDED_STAGES + s];
            if b != 0.0 {
                dq += kq[s][i] * b;
                dv += kv[s][i] * b;
                if integrates {
                    dz += kz[s][i] * b;
                }
            }
        }
        q_new[i] = cur_q[i] + dq * h;
        qd_new[i] = cur_q_dot[i] + dv * h;
        if integrates {
            z_new[i] = cur_z[i] + dz * h;
        }
    }
    return true;
}

// Hairer's scaled RMS error norm of the step of size h that rk_step just took with the
// embedded pair `method`, given the end state's acceleration in out_q_ddot (a FSAL pair's last
// stage). Acceptable when <= 1.
fn error_norm(method: u32, h: f32, rtol: f32, atol: f32) -> f32 {
    let n = net_robots();
    let stages = STAGES[method];
    let fsal = TAB_FSAL[method] != 0u;
    let kept = select(stages, stages - 1u, fsal);
    let e_last = TAB_E[method * PADDED_STAGES + stages - 1u];
    let integrates = net_integrates();
    var sum = 0.0;
    var sum_z = 0.0;
    for (var i = 0u; i < n; i++) {
        var eq = vec2<f32>(0.0, 0.0);
        var ev = vec2<f32>(0.0, 0.0);
        var ez = vec2<f32>(0.0, 0.0);
        for (var s = 0u; s < kept; s++) {
            let e = TAB_E[method * PADDED_STAGES + s];
            if e != 0.0 {
                eq += kq[s][i] * e;
                ev += kv[s][i] * e;
                if integrates {
                    ez += kz[s][i] * e;
                }
            }
        }
        if fsal {
            eq += qd_new[i] * e_last;
            ev += out_q_ddot[i] * e_last;
            ez += out_z_dot[i] * e_last;
        }
        let sq = vec2<f32>(atol) + rtol * max(abs(cur_q[i]), abs(q_new[i]));
        let sv = vec2<f32>(atol) + rtol * max(abs(cur_q_dot[i]), abs(qd_new[i]));
        let a = eq * h / sq;
        let b = ev * h / sv;
        sum += dot(a, a) + dot(b, b);
        if integrates {
            let c = ez * h / (vec2<f32>(atol) + rtol * max(abs(cur_z[i]), abs(z_new[i])));
            sum_z += dot(c, c);
        }
    }
    if !integrates {
        return sqrt(sum / f32(4u * n));
    }
    // The integrals count where some Ki is not 0 (integrate.rs error_norm).
    return sqrt((sum + sum_z * integral_weight) / (f32(4u * n) + integral_weight * f32(2u * n)));
}

// Step-size update for an embedded pair of order `order` (TAB_ORDER) by integrate.rs's
// CONTROLLER (the largest ratio at a zero error, where err^(-1/order) is infinite).
fn next_step(h: f32, err: f32, order: f32) -> f32 {
    if err == 0.0 {
        return h * STEP_GROW;
    }
    let fac = clamp(pow(err, -1.0 / order) * STEP_SAFETY, STEP_SHRINK, STEP_GROW);
    return h * fac;
}
