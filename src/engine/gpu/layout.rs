//! Buffer layouts: one `#[repr(C)]` Pod struct per WGSL struct of `shaders/layout.wgsl`, same
//! name with a `Gpu` prefix, same fields in the same order (WGSL `vec2<f32>` is `[f32; 2]` here;
//! every struct is laid out so that neither side inserts padding), and the packing of a batch
//! of [`Network`]s into the flat buffers the kernels index with offsets.

use crate::disturbance::on_step_grid;
use crate::integrate::tableau;
use crate::metrics::{Metrics, Status};
use crate::model::{Law, Method, Network};
use bytemuck::{Pod, Zeroable};

/// Twin of WGSL `RobotParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuRobotParams {
    pub m: [f32; 4],
    pub l: [f32; 5],
    pub lc: [f32; 4],
    pub inertia: [f32; 4],
    pub g: f32,
}

/// Twin of WGSL `Trajectory`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuTrajectory {
    pub center_x: f32,
    pub center_y: f32,
    pub radius: f32,
    pub t_final: f32,
}

/// Twin of WGSL `MetricSettings`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMetricSettings {
    pub eps_sync: f32,
    pub eps_track: f32,
    pub t_from: f32,
    pub t_to: f32,
    pub speed_limit: f32,
    pub singular_tol: f32,
}

/// Twin of WGSL `NetParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuNetParams {
    pub robot: GpuRobotParams,
    pub trajectory: GpuTrajectory,
    pub metrics: GpuMetricSettings,
    pub law: u32,
    pub wrap_errors: u32,
    pub method: u32,
    pub n_robots: u32,
    pub robot_offset: u32,
    pub mat_offset: u32,
    pub dist_offset: u32,
    pub n_dist: u32,
    pub n_steps: u32,
    pub dt: f32,
    pub h_last: f32,
    pub duration: f32,
    pub rtol: f32,
    pub atol: f32,
    pub trace_offset: u32,
    pub trace_every: u32,
}

/// Twin of WGSL `RobotIn`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuRobotIn {
    pub kp: [f32; 2],
    pub kd: [f32; 2],
    pub q0: [f32; 2],
    pub qd0: [f32; 2],
    pub b: f32,
    pub pad: f32,
}

/// Twin of WGSL `Disturbance`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuDisturbance {
    pub force: [f32; 2],
    pub t0: f32,
    pub duration: f32,
    pub robot: u32,
    pub pad: u32,
}

/// Twin of WGSL `RobotState`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuRobotState {
    pub q: [f32; 2],
    pub q_dot: [f32; 2],
    pub q_ddot: [f32; 2],
}

/// Twin of WGSL `MetricAccumulator`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuMetricAccumulator {
    pub samples: u32,
    pub sync_settled: u32,
    pub track_settled: u32,
    pub tau_count: u32,
    pub sync_max: f32,
    pub sync_last: f32,
    pub track_last: f32,
    pub sync_since: f32,
    pub track_since: f32,
    pub sync_iae: f32,
    pub tau_peak: f32,
    pub tau_sq: f32,
    pub effort: f32,
}

/// Twin of WGSL `NetState`: the row read back.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuNetState {
    pub status: u32,
    pub steps: u32,
    pub acc: GpuMetricAccumulator,
    pub t: f32,
    pub h: f32,
    pub rejected: u32,
}

/// Twin of WGSL `Dispatch` (the uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuDispatch {
    pub n_nets: u32,
    pub steps_per_dispatch: u32,
    pub n_cases: u32,
    pub total_robots: u32,
}

/// WGSL `STATUS_*`.
pub const STATUS_FRESH: u32 = 0;
pub const STATUS_RUNNING: u32 = 1;
pub const STATUS_OK: u32 = 2;
pub const STATUS_DIVERGED: u32 = 3;
pub const STATUS_SINGULAR: u32 = 4;

/// WGSL `METHOD_*` (integrate.wgsl) of a method.
pub fn method_code(m: Method) -> u32 {
    match m {
        Method::Euler => 0,
        Method::Ode3 => 1,
        Method::Rk4 => 2,
        Method::Dopri5 => METHOD_DOPRI5,
    }
}

/// WGSL `METHOD_DOPRI5`: the adaptive method, stepped by the `step_adaptive` entry point.
pub const METHOD_DOPRI5: u32 = 3;

fn v2(v: &crate::real::Vec2<f64>) -> [f32; 2] {
    [v[0] as f32, v[1] as f32]
}

/// The f32 twin of a robot's parameters.
pub fn robot_params(r: &crate::robot::RobotParams) -> GpuRobotParams {
    GpuRobotParams {
        m: r.m.map(|x| x as f32),
        l: r.l.map(|x| x as f32),
        lc: r.lc.map(|x| x as f32),
        inertia: r.inertia.map(|x| x as f32),
        g: r.g as f32,
    }
}

/// `f64 -> f32` that keeps infinities (and huge values) finite, since WGSL may assume none.
fn finite_f32(x: f64) -> f32 {
    if x >= f32::MAX as f64 {
        f32::MAX
    } else if x <= -(f32::MAX as f64) {
        -f32::MAX
    } else {
        x as f32
    }
}

/// The f32 twin of a network's scalar model; offsets are left to [`Packed::push`].
pub fn net_params(net: &Network) -> GpuNetParams {
    let st = &net.stepping;
    let n_steps = st.fixed_steps();
    let ms = &net.metrics;
    GpuNetParams {
        robot: robot_params(&net.robot),
        trajectory: GpuTrajectory {
            center_x: net.trajectory.center[0] as f32,
            center_y: net.trajectory.center[1] as f32,
            radius: net.trajectory.radius as f32,
            t_final: net.trajectory.t_final as f32,
        },
        metrics: GpuMetricSettings {
            eps_sync: finite_f32(ms.eps_sync),
            eps_track: finite_f32(ms.eps_track),
            t_from: finite_f32(ms.t_from),
            t_to: finite_f32(ms.t_to),
            speed_limit: finite_f32(ms.speed_limit),
            singular_tol: ms.singular_tol as f32,
        },
        law: match net.law {
            Law::ComputedTorque => 0,
            Law::PdPlus => 1,
        },
        wrap_errors: net.wrap_errors as u32,
        method: method_code(st.method),
        n_robots: net.robots() as u32,
        robot_offset: 0,
        mat_offset: 0,
        dist_offset: 0,
        n_dist: net.disturbances.len() as u32,
        n_steps: n_steps as u32,
        dt: st.dt as f32,
        h_last: st.fixed_dt(n_steps - 1) as f32,
        duration: st.duration as f32,
        rtol: st.rtol as f32,
        atol: st.atol as f32,
        trace_offset: 0,
        trace_every: 0,
    }
}

/// A batch packed into flat arrays, offsets filled in.
#[derive(Default, Clone)]
pub struct Packed {
    pub nets: Vec<GpuNetParams>,
    pub robots: Vec<GpuRobotIn>,
    /// Per network `M` then `M^{-1}`, row-major (f64 on the host, rounded once).
    pub coupling: Vec<f32>,
    pub dists: Vec<GpuDisturbance>,
}

impl Packed {
    /// Appends one network; returns its index.
    pub fn push(&mut self, net: &Network) -> usize {
        let n = net.robots();
        let mut p = net_params(net);
        p.robot_offset = self.robots.len() as u32;
        p.mat_offset = self.coupling.len() as u32;
        p.dist_offset = self.dists.len() as u32;
        for i in 0..n {
            let g = &net.gains[i];
            self.robots.push(GpuRobotIn {
                kp: v2(&g.kp),
                kd: v2(&g.kd),
                q0: v2(&net.q0[i]),
                qd0: v2(&net.qd0[i]),
                b: net.coupling.b[i] as f32,
                pad: 0.0,
            });
        }
        for i in 0..n {
            for j in 0..n {
                self.coupling.push(net.coupling.m[(i, j)] as f32);
            }
        }
        for i in 0..n {
            for j in 0..n {
                self.coupling.push(net.coupling.m_inv[(i, j)] as f32);
            }
        }
        for d in &net.disturbances {
            self.dists.push(GpuDisturbance {
                force: v2(&d.force),
                t0: d.t0 as f32,
                duration: d.duration as f32,
                robot: d.robot as u32,
                pad: 0,
            });
        }
        self.nets.push(p);
        self.nets.len() - 1
    }

    /// Appends one network the way a fixed-step run sees it: pulse edges go where the f32 clock
    /// cannot misplace them ([`on_step_grid`]). Returns its index.
    pub fn push_run(&mut self, net: &Network) -> usize {
        let k = self.push(net);
        if net.stepping.method == Method::Dopri5 {
            // Its steps stop on the edges themselves (step.wgsl::next_edge).
            return k;
        }
        let first = self.nets[k].dist_offset as usize;
        let nodes = tableau(net.stepping.method).c;
        for (g, d) in self.dists[first..].iter_mut().zip(&net.disturbances) {
            let d = on_step_grid(d, &net.stepping, nodes);
            g.t0 = d.t0 as f32;
            g.duration = d.duration as f32;
        }
        k
    }

    /// Bytes this batch needs on the device per buffer: (nets, robots, coupling, dists, state,
    /// net_state).
    pub fn sizes(&self) -> [u64; 6] {
        [
            (self.nets.len() * std::mem::size_of::<GpuNetParams>()) as u64,
            (self.robots.len() * std::mem::size_of::<GpuRobotIn>()) as u64,
            (self.coupling.len() * 4) as u64,
            (self.dists.len() * std::mem::size_of::<GpuDisturbance>()) as u64,
            (self.robots.len() * std::mem::size_of::<GpuRobotState>()) as u64,
            (self.nets.len() * std::mem::size_of::<GpuNetState>()) as u64,
        ]
    }
}

/// Bytes one network adds to each buffer (same order as [`Packed::sizes`]).
pub fn network_bytes(net: &Network) -> [u64; 6] {
    let n = net.robots() as u64;
    [
        std::mem::size_of::<GpuNetParams>() as u64,
        n * std::mem::size_of::<GpuRobotIn>() as u64,
        2 * n * n * 4,
        net.disturbances.len() as u64 * std::mem::size_of::<GpuDisturbance>() as u64,
        n * std::mem::size_of::<GpuRobotState>() as u64,
        std::mem::size_of::<GpuNetState>() as u64,
    ]
}

/// The f64 sample time that an f32 time stamp of `net`'s run stands for: `t_from` (where the
/// window starts between samples), `k dt`, or the duration, exactly as the CPU engine writes it.
/// An adaptive run's samples fall anywhere: there the f32 time itself (or `t_from`).
pub fn sample_time(net: &Network, t: f32) -> f64 {
    let t = t as f64;
    let tol = 1e-6 * t.abs().max(1.0);
    if (t - net.metrics.t_from).abs() <= tol {
        return net.metrics.t_from;
    }
    let st = &net.stepping;
    if st.method == Method::Dopri5 {
        return t;
    }
    let k = (t / st.dt).round();
    if k >= st.fixed_steps() as f64 {
        st.duration
    } else {
        k * st.dt
    }
}

/// `MetricAccumulator::finish` for a row read back: f32 widened, flags to `Option`s, and
/// (given the network) time stamps snapped to the sample times they are.
pub fn finish(st: &GpuNetState, net: Option<&Network>) -> Metrics {
    let a = &st.acc;
    let some = |x: f32| (a.samples > 0).then_some(x as f64);
    let time = |t: f32| net.map_or(t as f64, |n| sample_time(n, t));
    Metrics {
        sync_err_max: some(a.sync_max),
        sync_err_final: some(a.sync_last),
        sync_time: (a.sync_settled != 0).then(|| time(a.sync_since)),
        track_err_final: some(a.track_last),
        track_time: (a.track_settled != 0).then(|| time(a.track_since)),
        sync_iae: a.sync_iae as f64,
        tau_peak: some(a.tau_peak),
        tau_rms: (a.tau_count > 0).then(|| (a.tau_sq as f64 / a.tau_count as f64).sqrt()),
        effort: a.effort as f64,
        steps: st.steps as u64,
        status: match st.status {
            STATUS_DIVERGED => Status::Diverged,
            STATUS_SINGULAR => Status::Singular,
            _ => Status::Ok,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn sizes_match_wgsl() {
        // WGSL sizes of the twins (all members 4-byte scalars or vec2<f32>, no implicit padding).
        assert_eq!(std::mem::size_of::<GpuNetParams>(), 44 * 4);
        assert_eq!(std::mem::size_of::<GpuRobotIn>(), 40);
        assert_eq!(std::mem::size_of::<GpuDisturbance>(), 24);
        assert_eq!(std::mem::size_of::<GpuRobotState>(), 24);
        assert_eq!(std::mem::size_of::<GpuNetState>(), 18 * 4);
    }
}
