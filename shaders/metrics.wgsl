// Mirrors src/metrics.rs: MetricAccumulator::sample over the samples of one network. The
// accumulator lives in the network's NetState between dispatches and in `acc` while stepping.

var<private> acc: MetricAccumulator;

// TIME_TOL (1e-9 s) widened to a few f32 ulps of t, for the reason given at edge_tol.
fn time_tol(t: f32) -> f32 {
    return edge_tol(t);
}

// Largest pairwise distance of out_p[0..n] (m); 0 for fewer than two robots.
fn sync_error(n: u32) -> f32 {
    var worst = 0.0;
    for (var i = 0u; i < n; i++) {
        for (var j = i + 1u; j < n; j++) {
            worst = max(worst, distance(out_p[i], out_p[j]));
        }
    }
    return worst;
}

fn track_error(n: u32, p_des: vec2<f32>) -> f32 {
    var worst = 0.0;
    for (var i = 0u; i < n; i++) {
        worst = max(worst, distance(out_p[i], p_des));
    }
    return worst;
}

// SettleTime::sample: the new `since` of a threshold given whether it is `settled`.
struct Settle {
    settled: u32,
    since: f32,
}

fn settle(prev: Settle, t: f32, below: bool) -> Settle {
    if !below {
        return Settle(0u, prev.since);
    } else if prev.settled == 0u {
        return Settle(1u, t);
    }
    return prev;
}

// MetricAccumulator::saturated: counts `over` commanded torque components beyond the limit of
// the sample at t, in the window.
fn saturated(t: f32, over: f32) {
    let s = net.metrics;
    let tol = time_tol(t);
    if t >= s.t_from - tol && t <= s.t_to + tol {
        acc.tau_over += over;
    }
}

// MetricAccumulator::payload_estimated: the largest payload estimate error (kg) of the latest
// control instant; the last one taken is the row's.
fn payload_estimated(err: f32) {
    acc.payload_set = 1u;
    acc.payload_err = err;
}

// The sample at time t closing a step of length dt (0 for t = 0), from out_p, out_p_des, out_tau.
fn sample(t: f32, dt: f32) {
    let s = net.metrics;
    let n = net_robots();
    let tol = time_tol(t);
    let in_window = t >= s.t_from - tol && t <= s.t_to + tol;
    if !in_window {
        return;
    }
    let sync = sync_error(n);
    let track = track_error(n, out_p_des);
    // The first sample in the window stands for the window's start (MODEL.md 8).
    let t_settle = select(t, s.t_from, acc.samples == 0u);
    acc.sync_max = select(max(acc.sync_max, sync), sync, acc.samples == 0u);
    acc.sync_last = sync;
    acc.track_last = track;
    let ss = settle(Settle(acc.sync_settled, acc.sync_since), t_settle, sync < s.eps_sync);
    acc.sync_settled = ss.settled;
    acc.sync_since = ss.since;
    let ts = settle(Settle(acc.track_settled, acc.track_since), t_settle, track < s.eps_track);
    acc.track_settled = ts.settled;
    acc.track_since = ts.since;
    var sq = 0.0;
    var peak = select(acc.tau_peak, 0.0, acc.samples == 0u);
    for (var i = 0u; i < n; i++) {
        let ti = out_tau[i];
        sq += dot(ti, ti);
        peak = max(max(peak, abs(ti.x)), abs(ti.y));
    }
    acc.samples += 1u;
    acc.tau_peak = peak;
    acc.tau_sq += sq;
    acc.tau_count += 2u * n;
    // Sums take the samples strictly after t_from: the sample at t_from closes no step inside
    // the window.
    if t > s.t_from + tol {
        acc.sync_iae += dt * sync;
        acc.effort += dt * sq;
    }
}
