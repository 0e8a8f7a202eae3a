//! [`check`], which runs every check and the whole-run comparisons, and its [`CheckReport`].

use super::checks::{
    check_desired, check_forward_kinematics, check_network_accelerations, check_reduced_dynamics,
    check_rk_step, check_trig,
};
use super::fixtures::{check_batch, PAPER_ROWS};
use super::metric_sample::check_metrics;
use super::sensing::{check_measure, check_noise};
use super::tolerance::{compare_rows, Quantity, ROW_TOLERANCE, U};
use crate::engine::cpu;
use crate::engine::gpu::{GpuEngine, GpuError};
use std::fmt;

/// What [`check`] found. Per quantity it shows the largest error, the worst case's error over
/// that case's own bound (`err/bound`, at most 1 to pass) and the bound there.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// The adapter the kernels ran on.
    pub adapter: String,
    /// The seed of the random inputs (`--seed` replays it).
    pub seed: u64,
    /// Every compared quantity.
    pub quantities: Vec<Quantity>,
}

impl CheckReport {
    /// Every quantity passed.
    pub fn passed(&self) -> bool {
        self.quantities.iter().all(|q| q.passed())
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "GPU kernels vs CPU reference on {} (seed {})",
            self.adapter, self.seed
        )?;
        writeln!(
            f,
            "{:<28} {:<16} {:>7} {:>10} {:>10} {:>10}  result",
            "kernel", "quantity", "cases", "max |err|", "err/bound", "bound"
        )?;
        for q in &self.quantities {
            writeln!(
                f,
                "{:<28} {:<16} {:>7} {:>10.2e} {:>10.2e} {:>10.2e}  {}",
                q.kernel,
                q.name,
                q.cases,
                q.max_abs,
                q.worst_ratio,
                q.bound_at_worst,
                if q.passed() {
                    "pass".to_string()
                } else {
                    format!("FAIL ({} cases)", q.failures)
                }
            )?;
            if let Some(w) = &q.worst {
                writeln!(f, "    first failure: {w}")?;
            }
        }
        write!(
            f,
            "{}",
            if self.passed() {
                "all kernels pass"
            } else {
                "SOME KERNELS FAIL"
            }
        )
    }
}

/// Runs every kernel against the CPU reference on fresh random inputs drawn from `seed`, and a
/// small batch of whole runs (paper experiment, random networks, a diverging pd_plus, a
/// singular robot) against `cpu::run_batch`.
pub fn check(engine: &GpuEngine, seed: u64) -> CheckReport {
    let mut quantities = Vec::new();
    let failed = |kernel: &'static str, e: GpuError| {
        let mut q = Quantity::new(kernel, "kernel ran", "must run");
        q.cases = 1;
        q.failures = 1;
        q.worst_ratio = f64::INFINITY;
        q.worst = Some(e.to_string());
        q
    };
    let unit = match check_trig(engine, 4096) {
        Ok(q) => {
            let u = q.max_abs.max(U);
            quantities.push(q);
            u
        }
        Err(e) => {
            quantities.push(failed("device trig", e));
            U
        }
    };
    type KernelCheck = fn(&GpuEngine, f64, u64, usize) -> Result<Vec<Quantity>, GpuError>;
    let runs: [(&'static str, KernelCheck, usize); 8] = [
        ("forward_kinematics", check_forward_kinematics, 512),
        ("reduced_dynamics", check_reduced_dynamics, 512),
        ("desired", check_desired, 512),
        ("network_accelerations", check_network_accelerations, 128),
        ("rk_step", check_rk_step, 128),
        ("metrics sample", check_metrics, 64),
        ("noise", check_noise, 512),
        ("measure", check_measure, 512),
    ];
    for (i, (name, f, n)) in runs.iter().enumerate() {
        match f(engine, unit, seed.wrapping_add(i as u64), *n) {
            Ok(q) => quantities.extend(q),
            Err(e) => quantities.push(failed(name, e)),
        }
    }
    let nets = check_batch(seed, 24, 0.5);
    let cpu = cpu::run_batch(&nets);
    // The small random batch runs in the generic step pipeline; the paper's rows once more in
    // pipelines specialised to them (constant law, method, robots; no pulses, no trace).
    match engine.run_batch_with(&nets, u64::MAX) {
        Ok(gpu) => {
            let mut qs = Vec::new();
            compare_rows(&nets, &gpu, &cpu, ROW_TOLERANCE, &mut qs);
            quantities.extend(qs);
        }
        Err(e) => quantities.push(failed("run_batch", e)),
    }
    let paper = &nets[..PAPER_ROWS];
    match engine.run_batch_with(paper, 0) {
        Ok(gpu) => {
            let mut qs = Vec::new();
            compare_rows(paper, &gpu, &cpu[..PAPER_ROWS], ROW_TOLERANCE, &mut qs);
            for q in qs.iter_mut() {
                q.kernel = "run_batch specialised";
            }
            quantities.extend(qs);
        }
        Err(e) => quantities.push(failed("run_batch specialised", e)),
    }
    CheckReport {
        adapter: engine.adapter_summary(),
        seed,
        quantities,
    }
}
