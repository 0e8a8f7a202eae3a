//! `syncsweep bench`: robot-steps per second of the engines, side by side in one run, over
//! batch size, network size and integrator.
//!
//! The workload is the peers' (benches/peers): paper-sized networks (Table I robots, a
//! `laplacian` ring with the coupling spread over `[0, 2]` across the batch, computed torque
//! Kp = 100, Kd = 20, dt = 0.01 s), Table II starts for 4 robots and seeded random starts
//! otherwise.

use crate::engine::Engine;
use crate::error::Result;
use crate::model::{Method, Network};
use crate::sweep::Sweep;
use std::time::Instant;

/// One measurement.
#[derive(Clone, Debug)]
pub struct BenchRow {
    /// Which sweep of the benchmark: `batch`, `robots` or `method`.
    pub series: &'static str,
    /// `cpu` or `gpu`.
    pub engine: String,
    /// What ran it (threads or adapter) and its precision.
    pub device: String,
    /// Networks in the batch.
    pub networks: usize,
    /// Robots per network.
    pub robots: usize,
    /// Integrator.
    pub method: String,
    /// Steps per network.
    pub steps: u64,
    /// Wall time of the batch (s), best of the repeats.
    pub wall_s: f64,
}

impl BenchRow {
    /// Robot-steps per second.
    pub fn rate(&self) -> f64 {
        (self.networks as u64 * self.robots as u64 * self.steps) as f64 / self.wall_s
    }
    /// Nanoseconds per robot-step.
    pub fn ns_per_robot_step(&self) -> f64 {
        1e9 / self.rate()
    }
    /// CSV header.
    pub const HEADER: &'static str = "series,engine,device,networks,robots,method,steps,wall_s,robot_steps_per_s,ns_per_robot_step";
    /// CSV line.
    pub fn csv(&self) -> String {
        format!(
            "{},{},\"{}\",{},{},{},{},{:.6},{:.6e},{:.3}",
            self.series,
            self.engine,
            self.device,
            self.networks,
            self.robots,
            self.method,
            self.steps,
            self.wall_s,
            self.rate(),
            self.ns_per_robot_step()
        )
    }
}

/// The sweep file of the benchmark workload.
pub(crate) fn workload_toml(networks: usize, robots: usize, method: &str, duration: f64) -> String {
    let initial = if robots == 4 {
        "kind = \"paper\"".to_string()
    } else {
        "kind = \"random\"".to_string()
    };
    let coupling = if networks > 1 {
        format!("{{ from = 0.0, to = 2.0, steps = {networks} }}")
    } else {
        "0.0".into()
    };
    // An adaptive method at tolerances an f32 state can honour (its steps then mostly stay at
    // dt); the fixed-step methods ignore them.
    let tolerances = if Method::parse(method).is_some_and(|m| m.is_adaptive()) {
        "rtol = 1e-5\natol = 1e-7\n"
    } else {
        ""
    };
    format!(
        "[sweep]\nname = \"bench\"\nseed = 5\n[network]\nrobots = {robots}\nscheme = \"laplacian\"\ntopology = \"ring\"\ncoupling = {coupling}\n\
         [control]\nlaw = \"computed_torque\"\nkp = 100.0\nkd = 20.0\n[integrator]\nmethod = \"{method}\"\ndt = 0.01\nduration = {duration:?}\n{tolerances}[initial]\n{initial}\n"
    )
}

/// The networks of the workload.
pub fn workload(
    networks: usize,
    robots: usize,
    method: &str,
    duration: f64,
) -> Result<Vec<Network>> {
    let sweep = workload_sweep(networks, robots, method, duration)?;
    (0..sweep.rows()).map(|r| Ok(sweep.network(r)?)).collect()
}

/// Times `engine` on `nets`: the best of `repeats` runs, after the GPU's pipelines for them are
/// compiled and it has run once (compilation is a one-off per sweep, not a rate).
pub(crate) fn time_batch(engine: &Engine, nets: &[Network], repeats: usize) -> Result<f64> {
    if engine.name() == "gpu" {
        engine.prepare(nets)?;
        engine.run_batch(&nets[..nets.len().min(64)])?;
    }
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let rows = engine.run_batch(nets)?;
        best = best.min(t0.elapsed().as_secs_f64());
        std::hint::black_box(rows);
    }
    Ok(best)
}

/// Times `engine` on every row of `sweep`, built `chunk` rows at a time outside the clock (so
/// memory stays flat at a million networks of 64 robots): the sum over chunks of the best of
/// `repeats` runs of each.
pub fn time_sweep(engine: &Engine, sweep: &Sweep, chunk: u64, repeats: usize) -> Result<f64> {
    use rayon::prelude::*;
    let mut total = 0.0;
    let mut start = 0;
    while start < sweep.rows() {
        let end = (start + chunk.max(1)).min(sweep.rows());
        let nets: Vec<Network> = engine.install(|| {
            (start..end)
                .into_par_iter()
                .map(|r| sweep.network(r))
                .collect::<Result<_, _>>()
        })?;
        total += time_batch(engine, &nets, repeats)?;
        start = end;
    }
    Ok(total)
}

/// The benchmark's sweep.
pub fn workload_sweep(
    networks: usize,
    robots: usize,
    method: &str,
    duration: f64,
) -> Result<Sweep> {
    Ok(Sweep::from_toml_str(
        &workload_toml(networks, robots, method, duration),
        "bench.toml",
    )?)
}

/// A short description of this machine's processor.
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    format!("{model}, {cores} cores")
}
