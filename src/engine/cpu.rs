//! The CPU reference engine: f64, one network per task, all cores through rayon.
//!
//! [`simulate`] takes an immutable [`Network`] and keeps everything that changes in a
//! [`NetworkData`] allocated once before the first step; nothing allocates inside the step loop.

use crate::control::{network_accelerations, stage_accelerations, RhsOut, RhsWork};
use crate::disturbance::{pulse_edges, Side, EDGE_TOL};
use crate::integrate::{dopri5_error, next_step, rk_step, tableau, StepWork, DOPRI5};
use crate::metrics::{MetricAccumulator, Metrics, Status};
use crate::model::{Method, Network};
use crate::robot::Singularity;
use nalgebra::Vector2;
use rayon::prelude::*;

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

/// Evaluates the closed loop at the data's state into `data.now`; classifies failures.
fn evaluate_now(net: &Network, data: &mut NetworkData, side: Side) -> Result<(), Status> {
    network_accelerations(
        net,
        data.t,
        side,
        &data.q,
        &data.q_dot,
        &mut data.work,
        &mut data.now,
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
    let mut data = NetworkData::new(net);
    let status = run(net, &mut data, observe);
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

fn run(net: &Network, data: &mut NetworkData, observe: &mut dyn FnMut(&Sample)) -> Status {
    if let Err(s) = evaluate_now(net, data, Side::Right) {
        return s;
    }
    if too_fast(&data.q_dot, net.metrics.speed_limit) {
        return Status::Diverged;
    }
    take_sample(data, 0.0, observe);
    let result = match net.stepping.method {
        Method::Dopri5 => run_adaptive(net, data, observe),
        m => run_fixed(net, data, m, observe),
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
        stage_accelerations(net, t, side, q, qd, work, out)?;
        acc.copy_from_slice(&out.q_ddot);
        Ok(())
    }
}

fn run_fixed(
    net: &Network,
    data: &mut NetworkData,
    method: Method,
    observe: &mut dyn FnMut(&Sample),
) -> Result<(), Status> {
    let tab = tableau(method);
    let n_steps = net.stepping.fixed_steps();
    for k in 0..n_steps {
        let h = net.stepping.fixed_dt(k);
        // Times from the step index, not by accumulation, so that rows agree across engines.
        let t_new = if k + 1 == n_steps {
            net.stepping.duration
        } else {
            (k + 1) as f64 * net.stepping.dt
        };
        {
            let mut f = stage_fn(net, &mut data.work, &mut data.stage_out);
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
        evaluate_now(net, data, Side::Right)?;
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
            let mut f = stage_fn(net, &mut data.work, &mut data.stage_out);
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
            evaluate_now(net, data, Side::Right)?;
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
    nets.par_iter().map(simulate).collect()
}
