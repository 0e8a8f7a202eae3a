//! The CPU reference engine: f64, one network per task, all cores through rayon.
//!
//! [`simulate`] takes an immutable [`Network`] and keeps everything that changes in a
//! [`NetworkData`] allocated once before the first step; nothing allocates inside the step loop.

use crate::control::{accelerations_given, network_accelerations, RhsOut, RhsWork};
use crate::disturbance::{pulse_edges, Side, EDGE_TOL};
use crate::integrate::{dopri5_error, next_step, rk_step, tableau, StepWork, DOPRI5};
use crate::metrics::{MetricAccumulator, Metrics, Status};
use crate::model::{Method, Network};
use crate::robot::Singularity;
use crate::trajectory::Desired;
use nalgebra::Vector2;
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Arc;

/// The mutable state of one network during a run (the `mjData` of this crate).
#[derive(Clone, Debug)]
pub struct NetworkData {
    /// Time of the current state (s).
    pub t: f64,
    /// Joint angles per robot (rad).
    pub q: Vec<Vector2<f64>>,
    /// Joint velocities per robot (rad/s).
    pub q_dot: Vec<Vector2<f64>>,
    /// The closed loop evaluated at `(t, q, q_dot)`: the current sample, and the first stage of
    /// the next step.
    pub now: RhsOut,
    /// Metric accumulators.
    pub metrics: MetricAccumulator,
    /// Steps completed.
    pub steps: u64,
    stage_out: RhsOut,
    end_out: RhsOut,
    work: RhsWork,
    step: StepWork,
}

impl NetworkData {
    /// Data for `net` at its initial state (not yet evaluated).
    pub fn new(net: &Network) -> Self {
        let n = net.robots();
        Self {
            t: 0.0,
            q: net.q0.clone(),
            q_dot: net.qd0.clone(),
            now: RhsOut::new(n),
            metrics: MetricAccumulator::new(net.metrics),
            steps: 0,
            stage_out: RhsOut::new(n),
            end_out: RhsOut::new(n),
            work: RhsWork::new(n),
            step: StepWork::new(n),
        }
    }
}

/// What a trace observer sees at each metric sample.
pub struct Sample<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint angles (rad).
    pub q: &'a [Vector2<f64>],
    /// Joint velocities (rad/s).
    pub q_dot: &'a [Vector2<f64>],
    /// End effectors, torques and the desired point at `t`.
    pub out: &'a RhsOut,
}

fn finite(v: &[Vector2<f64>]) -> bool {
    v.iter().all(|x| x[0].is_finite() && x[1].is_finite())
}

fn too_fast(v: &[Vector2<f64>], limit: f64) -> bool {
    v.iter()
        .any(|x| !(x[0].abs() <= limit && x[1].abs() <= limit))
}

/// The desired state (MODEL.md 2) at every time a fixed-step run of a network evaluates it, in
/// order: `t = 0`, then per step its inner stages `t_k + c_s h` and its end `t_{k+1}`, each time
/// formed exactly as the run forms it. It depends only on the robot, the circle and the steps,
/// so [`run_batch`] builds one per distinct (robot, trajectory, stepping) that several networks
/// share; the rows are bit-for-bit those of [`simulate`].
#[derive(Clone, Debug)]
pub struct DesiredTable {
    t: Vec<f64>,
    des: Vec<Desired>,
    per_step: usize,
}

impl DesiredTable {
    /// The table of `net`'s fixed-step run; `None` for `dopri5` or where the circle leaves the
    /// workspace (the run computes, and reports, that itself).
    pub fn build(net: &Network) -> Option<DesiredTable> {
        let st = &net.stepping;
        if st.method == Method::Dopri5 {
            return None;
        }
        let tab = tableau(st.method);
        let n_steps = st.fixed_steps();
        let per_step = tab.b.len();
        let mut t = Vec::with_capacity(1 + n_steps * per_step);
        t.push(0.0);
        for k in 0..n_steps {
            let (t_k, t_new) = step_times(net, k);
            let h = st.fixed_dt(k);
            for &c in &tab.c[1..] {
                t.push(t_k + c * h);
            }
            t.push(t_new);
        }
        let des = t
            .iter()
            .map(|&t| net.trajectory.desired(&net.robot, t))
            .collect::<Option<Vec<_>>>()?;
        Some(DesiredTable { t, des, per_step })
    }

    /// The entries of step `k`: its inner stages, then its end.
    fn step(&self, k: usize) -> (&[f64], &[Desired]) {
        let a = 1 + k * self.per_step;
        (
            &self.t[a..a + self.per_step],
            &self.des[a..a + self.per_step],
        )
    }
}

/// Start and end time of fixed step `k` (s), from the step index rather than by accumulation,
/// so that rows agree across engines.
fn step_times(net: &Network, k: usize) -> (f64, f64) {
    let st = &net.stepping;
    let t_k = if k == 0 { 0.0 } else { k as f64 * st.dt };
    let t_new = if k + 1 == st.fixed_steps() {
        st.duration
    } else {
        (k + 1) as f64 * st.dt
    };
    (t_k, t_new)
}

/// The entry of `entries` at exactly `t`, if there is one.
fn lookup<'a>(entries: Option<(&[f64], &'a [Desired])>, t: f64) -> Option<&'a Desired> {
    let (ts, ds) = entries?;
    ts.iter().position(|&x| x == t).map(|i| &ds[i])
}

/// Evaluates the closed loop at the data's state into `data.now`; classifies failures.
fn evaluate_now(
    net: &Network,
    data: &mut NetworkData,
    side: Side,
    desired: Option<&Desired>,
) -> Result<(), Status> {
    accelerations_given(
        net,
        data.t,
        desired,
        side,
        &data.q,
        &data.q_dot,
        &mut data.work,
        &mut data.now,
        true,
    )
    .map_err(|_| Status::Singular)?;
    if !(finite(&data.now.q_ddot) && finite(&data.now.tau) && finite(&data.now.p)) {
        return Err(Status::Diverged);
    }
    Ok(())
}

/// Runs one network to the end (or to its failure) and returns its metrics.
pub fn simulate(net: &Network) -> Metrics {
    simulate_observed(net, &mut |_| {})
}

/// Runs one network, calling `observe` at every metric sample (for traces).
pub fn simulate_observed(net: &Network, observe: &mut dyn FnMut(&Sample)) -> Metrics {
    simulate_with(net, None, observe)
}

/// [`simulate_observed`] reading the desired state from `table`, which must be
/// `DesiredTable::build(net)` or one built for a network with the same robot, trajectory and
/// stepping.
pub fn simulate_with(
    net: &Network,
    table: Option<&DesiredTable>,
    observe: &mut dyn FnMut(&Sample),
) -> Metrics {
    let mut data = NetworkData::new(net);
    let status = run(net, &mut data, table, observe);
    data.metrics.finish(data.steps, status)
}

fn take_sample(data: &mut NetworkData, dt: f64, observe: &mut dyn FnMut(&Sample)) {
    data.metrics
        .sample(data.t, dt, &data.now.p, &data.now.p_des, &data.now.tau);
    observe(&Sample {
        t: data.t,
        q: &data.q,
        q_dot: &data.q_dot,
        out: &data.now,
    });
}

fn run(
    net: &Network,
    data: &mut NetworkData,
    table: Option<&DesiredTable>,
    observe: &mut dyn FnMut(&Sample),
) -> Status {
    if let Err(s) = evaluate_now(net, data, Side::Right, table.map(|tb| &tb.des[0])) {
        return s;
    }
    if too_fast(&data.q_dot, net.metrics.speed_limit) {
        return Status::Diverged;
    }
    take_sample(data, 0.0, observe);
    let result = match net.stepping.method {
        Method::Dopri5 => run_adaptive(net, data, observe),
        m => run_fixed(net, data, m, table, observe),
    };
    match result {
        Ok(()) => Status::Ok,
        Err(s) => s,
    }
}

/// Advances the proposed state in `data.step` to be the current one and checks it.
fn accept(net: &Network, data: &mut NetworkData, t_new: f64) -> Result<(), Status> {
    if !(finite(&data.step.q_new) && finite(&data.step.qd_new)) {
        return Err(Status::Diverged);
    }
    if too_fast(&data.step.qd_new, net.metrics.speed_limit) {
        return Err(Status::Diverged);
    }
    std::mem::swap(&mut data.q, &mut data.step.q_new);
    std::mem::swap(&mut data.q_dot, &mut data.step.qd_new);
    data.t = t_new;
    Ok(())
}

fn stage_fn<'a>(
    net: &'a Network,
    desired: Option<(&'a [f64], &'a [Desired])>,
    work: &'a mut RhsWork,
    out: &'a mut RhsOut,
) -> impl FnMut(
    f64,
    Side,
    &[Vector2<f64>],
    &[Vector2<f64>],
    &mut [Vector2<f64>],
) -> Result<(), Singularity>
       + 'a {
    move |t, side, q, qd, acc| {
        let des = lookup(desired, t);
        accelerations_given(net, t, des, side, q, qd, work, out, false)?;
        acc.copy_from_slice(&out.q_ddot);
        Ok(())
    }
}

fn run_fixed(
    net: &Network,
    data: &mut NetworkData,
    method: Method,
    table: Option<&DesiredTable>,
    observe: &mut dyn FnMut(&Sample),
) -> Result<(), Status> {
    let tab = tableau(method);
    let n_steps = net.stepping.fixed_steps();
    for k in 0..n_steps {
        let h = net.stepping.fixed_dt(k);
        let (_, t_new) = step_times(net, k);
        let desired = table.map(|tb| tb.step(k));
        {
            let mut f = stage_fn(net, desired, &mut data.work, &mut data.stage_out);
            rk_step(
                tab,
                data.t,
                h,
                &data.q,
                &data.q_dot,
                &data.now.q_ddot,
                &mut data.step,
                &mut f,
            )
            .map_err(|_| Status::Singular)?;
        }
        accept(net, data, t_new)?;
        evaluate_now(net, data, Side::Right, lookup(desired, t_new))?;
        data.steps += 1;
        take_sample(data, h, observe);
    }
    Ok(())
}

fn run_adaptive(
    net: &Network,
    data: &mut NetworkData,
    observe: &mut dyn FnMut(&Sample),
) -> Result<(), Status> {
    let st = &net.stepping;
    let edges: Vec<f64> = pulse_edges(&net.disturbances)
        .into_iter()
        .filter(|&e| e > EDGE_TOL && e < st.duration - EDGE_TOL)
        .collect();
    let mut h = st.dt.min(st.duration);
    let h_min = 1e-12 * st.duration.max(1.0);
    // Rejections in a row after which a run counts as diverged.
    const MAX_REJECTED: u32 = 60;
    let mut rejected = 0;
    while data.t < st.duration - EDGE_TOL {
        let t = data.t;
        let mut h_try = h.min(st.dt).min(st.duration - t);
        let mut on_edge = false;
        if let Some(&e) = edges.iter().find(|&&e| e > t + EDGE_TOL) {
            if t + h_try >= e - EDGE_TOL {
                h_try = e - t;
                on_edge = true;
            }
        }
        {
            let mut f = stage_fn(net, None, &mut data.work, &mut data.stage_out);
            rk_step(
                &DOPRI5,
                t,
                h_try,
                &data.q,
                &data.q_dot,
                &data.now.q_ddot,
                &mut data.step,
                &mut f,
            )
            .map_err(|_| Status::Singular)?;
        }
        // The seventh stage is f at the end state; landing on an edge it sees the left limit.
        let end_side = if on_edge { Side::Left } else { Side::Right };
        let t_end = if t + h_try >= st.duration - EDGE_TOL {
            st.duration
        } else {
            t + h_try
        };
        network_accelerations(
            net,
            t_end,
            end_side,
            &data.step.q_new,
            &data.step.qd_new,
            &mut data.work,
            &mut data.end_out,
        )
        .map_err(|_| Status::Singular)?;
        let err = dopri5_error(
            h_try,
            &data.q,
            &data.q_dot,
            &data.end_out.q_ddot,
            &data.step,
            st.rtol,
            st.atol,
        );
        if !(err <= 1.0) {
            rejected += 1;
            if rejected > MAX_REJECTED {
                // The controller cannot make progress: treat as a blow-up, not a hang.
                return Err(Status::Diverged);
            }
            h = if err.is_finite() {
                next_step(h_try, err, 5)
            } else {
                h_try * 0.2
            };
            if h < h_min {
                return Err(Status::Diverged);
            }
            continue;
        }
        rejected = 0;
        accept(net, data, t_end)?;
        if on_edge {
            // First-same-as-last does not carry across a pulse edge.
            evaluate_now(net, data, Side::Right, None)?;
        } else {
            std::mem::swap(&mut data.now, &mut data.end_out);
            if !(finite(&data.now.q_ddot) && finite(&data.now.tau)) {
                return Err(Status::Diverged);
            }
        }
        data.steps += 1;
        take_sample(data, h_try, observe);
        h = next_step(h_try, err, 5);
    }
    Ok(())
}

/// Runs every network of a batch on the current rayon pool, in parallel; results in input order.
pub fn run_batch(nets: &[Network]) -> Vec<Metrics> {
    let tables = shared_tables(nets);
    nets.par_iter()
        .zip(tables.par_iter())
        .map(|(net, table)| simulate_with(net, table.as_deref(), &mut |_| {}))
        .collect()
}

/// One [`DesiredTable`] per (robot, trajectory, stepping) that at least two fixed-step networks
/// of `nets` share, handed to each of them; `None` for the others (they compute their own).
fn shared_tables(nets: &[Network]) -> Vec<Option<Arc<DesiredTable>>> {
    let key = |n: &Network| -> Option<Vec<u64>> {
        if n.stepping.method == Method::Dopri5 {
            return None;
        }
        let r = &n.robot;
        let tr = &n.trajectory;
        let st = &n.stepping;
        let mut k: Vec<u64> =
            r.m.iter()
                .chain(&r.l)
                .chain(&r.lc)
                .chain(&r.inertia)
                .chain([&r.g, &tr.center[0], &tr.center[1], &tr.radius, &tr.t_final])
                .chain([&st.dt, &st.duration])
                .map(|x| x.to_bits())
                .collect();
        k.push(st.method as u64);
        Some(k)
    };
    let keys: Vec<Option<Vec<u64>>> = nets.iter().map(key).collect();
    let mut first: HashMap<&[u64], (usize, usize)> = HashMap::new();
    for (i, k) in keys.iter().enumerate() {
        if let Some(k) = k {
            first.entry(k.as_slice()).or_insert((i, 0)).1 += 1;
        }
    }
    let built: HashMap<&[u64], Arc<DesiredTable>> = first
        .par_iter()
        .filter(|(_, &(_, count))| count >= 2)
        .filter_map(|(&k, &(i, _))| DesiredTable::build(&nets[i]).map(|t| (k, Arc::new(t))))
        .collect();
    keys.iter()
        .map(|k| k.as_ref().and_then(|k| built.get(k.as_slice()).cloned()))
        .collect()
}
