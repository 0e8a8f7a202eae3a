// Mirrors src/disturbance.rs (MODEL.md 8).

// The CPU's EDGE_TOL is 1e-9 s, below one f32 ulp of any t > 0.01 s; a stage time that is on an
// edge in exact arithmetic lands a few ulps off it in f32 (t_n = k dt and t_n + c h are rounded),
// so the tolerance widens to a few ulps of t. Stages of a real step are c h >> 1e-6 s apart.
fn edge_tol(t: f32) -> f32 {
    return 1e-9 + 8.0 * 1.1920929e-7 * abs(t);
}

fn pulse_active(d: Disturbance, t: f32, side: u32) -> bool {
    let on = d.t0;
    let off = d.t0 + d.duration;
    let tol = edge_tol(t);
    if side == SIDE_RIGHT {
        return t >= on - tol && t < off - tol;
    }
    return t > on + tol && t <= off + tol;
}

// Sum of the forces on robot `robot` (0-based in `net`) at time t (N).
fn disturbance_force(robot: u32, t: f32, side: u32) -> vec2<f32> {
    var f = vec2<f32>(0.0, 0.0);
    if !net_has_pulses() {
        return f;
    }
    for (var k = 0u; k < net.n_dist; k++) {
        let d = dists_in[net.dist_offset + k];
        if d.robot == robot && pulse_active(d, t, side) {
            f += d.force;
        }
    }
    return f;
}
