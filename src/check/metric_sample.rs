//! The metrics kernel (`test_metrics`, `metrics.wgsl`) against `MetricAccumulator`: random
//! samples fed to both, every column of `METRIC_COLUMNS` that a sample accumulates compared
//! with the bound of its kind.

use super::cases::Cases;
use super::fixtures::random_case;
use super::harness::{as_floats, f32v, r32};
use super::tolerance::{Quantity, U};
use crate::engine::gpu::packing::finish;
use crate::engine::gpu::test_records::{GpuSampleIn, GpuSampleRobotIn};
use crate::engine::gpu::{GpuEngine, GpuError};
use crate::physics::metrics::{Agreement, MetricAccumulator, Status, Threshold, METRIC_COLUMNS};
use crate::real::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// metrics sample: recorded random sample sequences through MetricAccumulator::sample.
pub fn check_metrics(
    e: &GpuEngine,
    _unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let mut net = random_case(rng);
        let n = net.robots();
        let samples = rng.random_range(5..60);
        net.stepping.dt = 0.01;
        net.stepping.duration = 0.01 * samples as f64 - 0.004; // last step shortened
        let ms = &mut net.metrics;
        if rng.random_bool(0.3) {
            // Window ends on sample times, rounded to f32 as the samples fed to both sides are
            // (the CPU's 1e-9 s window tolerance cannot absorb an f32 rounding).
            let a = rng.random_range(0..samples);
            let b = a + rng.random_range(0..samples);
            ms.t_from = (a as f64 * 0.01) as f32 as f64;
            ms.t_to = (b as f64 * 0.01) as f32 as f64;
        }
        // Window ends rounded to f32, as the sample times fed to both sides are (the CPU's
        // 1e-9 s window tolerance cannot absorb an f32 rounding; real runs never round).
        ms.t_from = ms.t_from as f32 as f64;
        ms.t_to = ms.t_to as f32 as f64;
        let eps = ms.eps_sync;
        // The case's samples, at its network's trace_offset.
        let mut trace: Vec<f32> = Vec::new();
        let steps = net.stepping.fixed_steps();
        let mut acc = MetricAccumulator::new(net.metrics);
        let base = Vec2::new(0.14, 0.21);
        for s in 0..=steps {
            let t = if s == 0 {
                0.0
            } else if s == steps {
                net.stepping.duration
            } else {
                s as f64 * 0.01
            };
            let dt = if s == 0 {
                0.0
            } else {
                net.stepping.fixed_dt(s - 1)
            };
            let (t, dt) = (t as f32 as f64, dt as f32 as f64);
            // Distances are either well under or well over the thresholds (0.8 eps or >= 1.5
            // eps): a value within f32 round-off of eps may legitimately fall either side.
            let off = |near: bool, rng: &mut ChaCha8Rng| {
                let r = if near {
                    rng.random_range(0.0..0.4 * eps)
                } else {
                    rng.random_range(2.0 * eps..0.05)
                };
                let a = rng.random_range(0.0..2.0 * PI);
                Vec2::new(r * a.cos(), r * a.sin())
            };
            let sync_near = rng.random_bool(0.6);
            let track_near = sync_near && rng.random_bool(0.6);
            let p: Vec<Vec2<f64>> = (0..n)
                .map(|i| {
                    r32(base
                        + if i == 0 || sync_near {
                            off(true, rng)
                        } else {
                            off(false, rng) * 1.0 + Vec2::new(2.0 * eps, 0.0)
                        })
                })
                .collect();
            let p_des = r32(if track_near {
                base + off(true, rng)
            } else {
                base + Vec2::new(0.0, 3.0 * eps) + off(true, rng)
            });
            let tau: Vec<Vec2<f64>> = (0..n)
                .map(|_| {
                    r32(Vec2::new(
                        rng.random_range(-2.0..2.0),
                        rng.random_range(-2.0..2.0),
                    ))
                })
                .collect();
            let head = GpuSampleIn {
                t: t as f32,
                dt: dt as f32,
                p_des: f32v(&p_des),
            };
            trace.extend_from_slice(as_floats(&[head]));
            for i in 0..n {
                let robot = GpuSampleRobotIn {
                    p: f32v(&p[i]),
                    tau: f32v(&tau[i]),
                };
                trace.extend_from_slice(as_floats(&[robot]));
            }
            acc.sample(t, dt, &p, &p_des, &tau, true);
        }
        let cpu = (acc.finish(0, 0, Status::Ok), steps, net.clone());
        cs.push_trace(&net, &trace, cpu);
    })
    .run_net_states(e, "test_metrics")?;
    // One quantity per kind of metric (METRIC_COLUMNS' agreement), so that every column the
    // kernel accumulates is compared, a new one included.
    let mut by_kind: Vec<(Agreement, Quantity)> = Vec::new();
    let mut presence = Quantity::new("metrics sample", "presence", "exact");
    for (k, ((c, steps, net), st)) in out.iter().enumerate() {
        let g = finish(st, None);
        let dur = 0.01 * *steps as f64;
        for col in &METRIC_COLUMNS {
            let (gv, cv) = ((col.cell)(&g, net).number(), (col.cell)(c, net).number());
            let Some(bound) = sample_bound(col.agreement, *steps, dur, cv.unwrap_or(0.0)) else {
                continue;
            };
            presence.same(gv.is_some(), cv.is_some(), || {
                format!("case {k} {}", col.name)
            });
            let (Some(gv), Some(cv)) = (gv, cv) else {
                continue;
            };
            let q = match by_kind.iter().position(|(a, _)| *a == col.agreement) {
                Some(i) => &mut by_kind[i].1,
                None => {
                    by_kind.push((
                        col.agreement,
                        Quantity::new("metrics sample", bound.name, bound.reason),
                    ));
                    &mut by_kind.last_mut().unwrap().1
                }
            };
            q.cmp(gv, cv, bound.scale, bound.tol, || {
                format!("case {k} {}", col.name)
            });
        }
    }
    let mut out: Vec<Quantity> = by_kind.into_iter().map(|(_, q)| q).collect();
    out.push(presence);
    Ok(out)
}

/// How the metrics kernel's accumulation of one kind of metric is held to the reference's
/// value `c`, on f32-rounded samples of `steps` steps over `dur` s: `|gpu - c| <= tol scale`.
/// `None` for what the sample kernel does not accumulate (the step count and status come from
/// the step loop, the network's own properties from the host).
struct SampleBound {
    name: &'static str,
    reason: &'static str,
    scale: f64,
    tol: f64,
}

fn sample_bound(kind: Agreement, steps: usize, dur: f64, c: f64) -> Option<SampleBound> {
    let sum_tol = (steps as f64 + 8.0) * U;
    let relative = if c == 0.0 { 1.0 } else { c };
    let (name, reason, scale, tol) = match kind {
        Agreement::Length => (
            "lengths (m)",
            "8 U of |P| (0.35 m): distances of rounded points",
            0.35,
            8.0 * U,
        ),
        Agreement::SettleTime(t) => (
            match t {
                Threshold::Sync => "sync_time (s)",
                Threshold::Track => "track_time (s)",
            },
            "2 U of 1 s: time stamps are exact copies",
            1.0,
            2.0 * U,
        ),
        Agreement::Torque => (
            "tau_peak (N m)",
            "2 U: a max is an exact copy",
            relative,
            2.0 * U,
        ),
        Agreement::TorqueMean => (
            "tau_rms (N m)",
            "(S + 8) U: S-term f32 sums of positive terms",
            relative,
            sum_tol,
        ),
        Agreement::SyncIntegral => (
            "sync_iae (m s)",
            "(S + 8) U of 0.35 m times the duration",
            dur * 0.35,
            sum_tol,
        ),
        Agreement::TorqueIntegral => (
            "effort (N^2 m^2 s)",
            "(S + 8) U of the sum and 8 N^2 m^2 per second",
            c.max(1e-30) + dur * 8.0,
            sum_tol,
        ),
        Agreement::Share => ("shares (1)", "2 U: a ratio of exact counts", 1.0, 2.0 * U),
        // The estimate is the controller's state, not a sample's sum.
        Agreement::Steps | Agreement::Network | Agreement::Mass => return None,
    };
    Some(SampleBound {
        name,
        reason,
        scale,
        tol,
    })
}
