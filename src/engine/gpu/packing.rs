//! The packing of a batch of [`Network`]s into the flat buffers of [`super::layout`], which the
//! kernels index with offsets, and the reading of a finished network's state back into its
//! [`Metrics`] row.

use super::layout::*;
use crate::model::Network;
use crate::physics::disturbance::on_step_grid;
use crate::physics::integrate::tableau;
use crate::physics::metrics::{Metrics, Status};

fn v2(v: &crate::real::Vec2<f64>) -> [f32; 2] {
    [v[0] as f32, v[1] as f32]
}

/// The f32 twin of a robot's parameters.
pub(crate) fn robot_params(r: &crate::model::robot::RobotParams) -> GpuRobotParams {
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
pub(crate) fn net_params(net: &Network) -> GpuNetParams {
    let st = &net.stepping;
    let n_steps = st.fixed_steps();
    let ms = &net.metrics;
    GpuNetParams {
        robot: robot_params(&net.robot),
        trajectory: GpuTrajectory {
            center_x: net.trajectory.center[0] as f32,
            center_y: net.trajectory.center[1] as f32,
            t_final: net.trajectory.t_final as f32,
            laps: net.trajectory.laps as f32,
            harmonics: net.trajectory.series.len() as u32,
            spline: (net.trajectory.spline > 0.5) as u32,
            path_offset: 0,
        },
        metrics: GpuMetricSettings {
            eps_sync: finite_f32(ms.eps_sync),
            eps_track: finite_f32(ms.eps_track),
            t_from: finite_f32(ms.t_from),
            t_to: finite_f32(ms.t_to),
            speed_limit: finite_f32(ms.speed_limit),
            singular_tol: ms.singular_tol as f32,
        },
        law: law_code(net.law),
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
        plant: net.plant.is_some() as u32,
        control_steps: net.plant.as_ref().map_or(1, |p| p.control_steps as u32),
        delay: net.plant.as_ref().map_or(0, |p| p.delay as u32),
        plant_offset: 0,
        plant_io_offset: 0,
        noise_key: net
            .plant
            .as_ref()
            .map_or(0, |p| crate::physics::sensing::noise_key(p.seed)),
        noisy: net
            .plant
            .as_ref()
            .is_some_and(|p| p.sigma_q > 0.0 || p.sigma_qd > 0.0) as u32,
        ts: net
            .plant
            .as_ref()
            .map_or(st.dt, |p| p.control_steps as f64 * st.dt) as f32,
        sigma_q: net.plant.as_ref().map_or(0.0, |p| p.sigma_q) as f32,
        sigma_qd: net.plant.as_ref().map_or(0.0, |p| p.sigma_qd) as f32,
        delta_q: net.plant.as_ref().map_or(0.0, |p| p.delta_q) as f32,
    }
}

/// A batch packed into flat arrays, offsets filled in.
#[derive(Default, Clone)]
pub(crate) struct Packed {
    /// One per network.
    pub nets: Vec<GpuNetParams>,
    /// One per robot, network after network.
    pub robots: Vec<GpuRobotIn>,
    /// Per network `M` then `M^{-1}`, row-major (f64 on the host, rounded once).
    pub coupling: Vec<f32>,
    /// Every network's pulses, network after network.
    pub dists: Vec<GpuDisturbance>,
    /// The plants of the plant-mode networks' robots, network after network.
    pub plants: Vec<GpuPlantRobot>,
    /// The distinct paths' terms ([`path_floats`]), each once.
    pub paths: Vec<f32>,
    /// Where each distinct path's terms start in `paths`, by their bits.
    path_offsets: std::collections::HashMap<Vec<u32>, u32>,
    /// Floats of plant_io[] the plant-mode networks use.
    pub plant_io: usize,
}

/// Floats of plant_io[] a network of `n` robots with delay `d` uses: its held torques
/// (commanded, applied), then `d + 1` control instants of (q, q_dot, a^) per robot, then each
/// robot's PID integral `z`, then each robot's payload estimate `m^`.
pub(crate) fn plant_io_floats(n: usize, delay: usize) -> usize {
    4 * n + (delay + 1) * n * 6 + 2 * n + n
}

impl Packed {
    /// Appends one network; returns its index.
    pub fn push(&mut self, net: &Network) -> usize {
        let n = net.robots();
        let mut p = net_params(net);
        p.robot_offset = self.robots.len() as u32;
        p.mat_offset = self.coupling.len() as u32;
        p.dist_offset = self.dists.len() as u32;
        // Sweeps run few distinct paths over many networks: each is uploaded once.
        let floats = path_floats(&net.trajectory);
        let key: Vec<u32> = floats.iter().map(|x| x.to_bits()).collect();
        let paths = &mut self.paths;
        p.trajectory.path_offset = *self.path_offsets.entry(key).or_insert_with(|| {
            let at = paths.len() as u32;
            paths.extend_from_slice(&floats);
            at
        });
        for i in 0..n {
            let g = &net.gains[i];
            self.robots.push(GpuRobotIn {
                kp: v2(&g.kp),
                kd: v2(&g.kd),
                ki: v2(&g.ki),
                q0: v2(&net.q0[i]),
                qd0: v2(&net.qd0[i]),
                b: net.coupling.b[i] as f32,
                gamma: g.gamma as f32,
                payload_max: g.payload_max as f32,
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
        if let Some(plant) = &net.plant {
            p.plant_offset = self.plants.len() as u32;
            p.plant_io_offset = self.plant_io as u32;
            for (i, r) in plant.robots.iter().enumerate() {
                let (f, lim) = (&plant.friction[i], &plant.tau_max[i]);
                self.plants.push(GpuPlantRobot {
                    robot: robot_params(r),
                    viscous: v2(&f.viscous),
                    coulomb: v2(&f.coulomb),
                    v_eps: f.v_eps as f32,
                    payload: plant.payload[i] as f32,
                    tau_max: [finite_f32(lim.x), finite_f32(lim.y)],
                });
            }
            self.plant_io += plant_io_floats(n, plant.delay);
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
    pub(crate) fn push_run(&mut self, net: &Network) -> usize {
        let k = self.push(net);
        if net.stepping.method.is_adaptive() {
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
}

/// Bytes one network adds to each buffer at most: (nets, robots, coupling, dists, state,
/// net_state, plants, plant_io, paths).
pub(crate) fn network_bytes(net: &Network) -> [u64; 9] {
    let n = net.robots() as u64;
    let plant = net.plant.as_ref();
    [
        std::mem::size_of::<GpuNetParams>() as u64,
        n * std::mem::size_of::<GpuRobotIn>() as u64,
        2 * n * n * 4,
        net.disturbances.len() as u64 * std::mem::size_of::<GpuDisturbance>() as u64,
        n * std::mem::size_of::<GpuRobotState>() as u64,
        std::mem::size_of::<GpuNetState>() as u64,
        plant.map_or(0, |_| n * std::mem::size_of::<GpuPlantRobot>() as u64),
        plant.map_or(0, |p| 4 * plant_io_floats(n as usize, p.delay) as u64),
        4 * 5 * net.trajectory.series.len() as u64,
    ]
}

/// The f64 sample time that an f32 time stamp of `net`'s run stands for: `t_from` (where the
/// window starts between samples), `k dt`, or the duration, exactly as the CPU engine writes it.
/// An adaptive run's samples fall anywhere: there the f32 time itself (or `t_from`).
pub(crate) fn sample_time(net: &Network, t: f32) -> f64 {
    let t = t as f64;
    let tol = 1e-6 * t.abs().max(1.0);
    if (t - net.metrics.t_from).abs() <= tol {
        return net.metrics.t_from;
    }
    let st = &net.stepping;
    if st.method.is_adaptive() {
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
        tau_sat_frac: (a.tau_count > 0).then(|| a.tau_over as f64 / a.tau_count as f64),
        payload_est_final: (a.payload_set != 0).then_some(a.payload_err as f64),
        steps: st.steps as u64,
        status: match st.status {
            STATUS_DIVERGED => Status::Diverged,
            STATUS_SINGULAR => Status::Singular,
            _ => Status::Ok,
        },
    }
}

/// A path's terms as paths_in[] holds them ([`GpuTrajectory`]): the terms, then a spline's
/// knot parameters.
fn path_floats(t: &crate::model::trajectory::Trajectory) -> Vec<f32> {
    let terms = t
        .series
        .iter()
        .flat_map(|h| [h.a.x, h.a.y, h.b.x, h.b.y].map(|x| x as f32));
    let knots = t.knots.iter().map(|&u| u as f32);
    if t.spline > 0.5 {
        terms.chain(knots).collect()
    } else {
        terms.collect()
    }
}
