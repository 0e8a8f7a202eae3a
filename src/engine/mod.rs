//! Engines that step batches of networks: the f64 CPU reference and the f32 GPU engine.

mod devices;
pub mod error;
pub mod gpu;

pub use devices::Devices;
pub use error::EngineError;
pub use syncsweep_core::cpu;

use crate::model::Network;
use crate::physics::metrics::Metrics;
use crate::physics::trace::{Trace, TracePoint};
use error::Result;

/// The batch sizes that suit an engine ([`Engine::chunking`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chunking {
    /// Fewest rows per batch.
    pub min_rows: u64,
    /// Most rows per batch.
    pub max_rows: u64,
    /// Wall time a batch should take (s).
    pub target_s: f64,
}

/// Which engine the user asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineChoice {
    /// The GPU when it is a real one (not a CPU adapter), else the CPU.
    Auto,
    /// The f64 CPU engine on all (or `--threads`) cores.
    Cpu,
    /// The f32 GPU engine; an error when no adapter exists.
    Gpu,
}

/// A ready engine.
pub enum Engine {
    /// The CPU engine on its own thread pool.
    Cpu {
        /// Its rayon pool.
        pool: rayon::ThreadPool,
        /// The vector instructions its kernels use.
        isa: cpu::Isa,
    },
    /// The GPU engine (its CPU pool builds the batches and formats the rows).
    Gpu {
        /// The device, pipelines and buffers.
        engine: Box<gpu::GpuEngine>,
        /// Threads for the host-side work.
        pool: rayon::ThreadPool,
    },
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| EngineError::Threads {
            threads,
            why: e.to_string(),
        })
}

/// Whether a sweep of `robot_steps` runs on `threads` CPU threads in less time than the GPU
/// engine needs before its first step: opening the device and compiling its pipelines takes
/// 0.5 s or more even with a warm shader cache (README, "Engines"), and the Vulkan probe
/// alone 30 to 50 ms, while the CPU engine does at least 1e7 robot-steps/s per thread
/// (BENCHMARKS.md: 2e7 to 2.4e7 with AVX-512). Conservative on purpose: 0.25 s of CPU work.
pub(crate) fn too_small_for_a_gpu(robot_steps: u64, threads: usize) -> bool {
    (robot_steps as f64) < 0.25 * 1e7 * threads.max(1) as f64
}

/// What `--engine auto` runs, given the adapter the GPU engine would take (or why there is
/// none), and why, for one line on stderr.
///
/// A CPU adapter (Mesa's lavapipe or llvmpipe, SwiftShader) runs the f32 kernels on the same
/// cores as the CPU engine and is slower than it on every sweep here (BENCHMARKS.md), after
/// compiling shaders for seconds; `auto` takes it only when asked for by `--adapter`.
pub fn auto_choice(
    adapter: Result<&gpu::AdapterReport, &str>,
    named: bool,
) -> (EngineChoice, String) {
    match adapter {
        Err(reason) => (EngineChoice::Cpu, format!("auto: no GPU engine: {reason}")),
        Ok(a) if a.is_cpu && !named => (
            EngineChoice::Cpu,
            format!(
                "auto: the GPU adapter {} is a CPU adapter, slower here than the CPU engine (--engine gpu runs it)",
                a.name
            ),
        ),
        Ok(a) => (EngineChoice::Gpu, format!("auto: GPU adapter {}", a.name)),
    }
}

impl Engine {
    /// A CPU engine on `threads` threads (0: all cores), with the widest vector instructions
    /// this CPU has, or those `SYNCSWEEP_SIMD` names.
    pub fn cpu(threads: usize) -> Result<Engine> {
        Engine::cpu_with(threads, cpu::Isa::best()?)
    }

    /// A CPU engine on `threads` threads (0: all cores) whose kernels use `isa`.
    pub fn cpu_with(threads: usize, isa: cpu::Isa) -> Result<Engine> {
        Ok(Engine::Cpu {
            pool: pool(threads)?,
            isa,
        })
    }

    /// A GPU engine on the adapter whose name contains `adapter` (default: the best one).
    pub fn gpu(adapter: Option<&str>, threads: usize) -> Result<Engine> {
        Engine::gpu_with(adapter, threads, gpu::GpuOptions::default())
    }

    /// The GPU engine under a tuning of its own (`bench --engines gpu:wg=128`).
    pub fn gpu_with(
        adapter: Option<&str>,
        threads: usize,
        options: gpu::GpuOptions,
    ) -> Result<Engine> {
        let engine = gpu::GpuEngine::with_options(adapter, options)?;
        Ok(Engine::Gpu {
            engine: Box::new(engine),
            pool: pool(threads)?,
        })
    }

    /// Picks an engine; the second value says which and why, for one line on stderr.
    /// `gpu_unfit` says why the sweep asks for what no GPU engine runs (such a sweep runs on the
    /// CPU under `auto`, and `gpu` refuses it); `work` the sweep's robot-steps and how they were counted, when known (a sweep too small for any GPU to win
    /// runs on the CPU without probing for one, `too_small_for_a_gpu`).
    pub fn select(
        choice: EngineChoice,
        adapter: Option<&str>,
        threads: usize,
        gpu_unfit: Option<&str>,
        work: Option<(u64, &str)>,
    ) -> Result<(Engine, String)> {
        let chosen = |e: Engine, why: &str| {
            let d = e.describe();
            (e, format!("engine: {d} ({why})"))
        };
        match choice {
            EngineChoice::Cpu => Ok(chosen(Engine::cpu(threads)?, "asked for")),
            EngineChoice::Gpu => {
                if let Some(why) = gpu_unfit {
                    let why = why.to_string();
                    let unfit = gpu::GpuError::Unfit { row: None, why };
                    return Err(EngineError::Gpu(unfit.context("--engine gpu")));
                }
                let e = Engine::gpu(adapter, threads).map_err(|e| e.context("--engine gpu"))?;
                Ok(chosen(e, "asked for"))
            }
            EngineChoice::Auto => {
                if let Some(why) = gpu_unfit {
                    return Ok(chosen(Engine::cpu(threads)?, &format!("auto: {why}")));
                }
                if let Some((steps, how)) = work.filter(|_| adapter.is_none()) {
                    let cpu = Engine::cpu(threads)?;
                    if too_small_for_a_gpu(steps, cpu.threads()) {
                        let why = format!(
                            "auto: {how} take the CPU engine less time than a GPU engine takes to start"
                        );
                        return Ok(chosen(cpu, &why));
                    }
                }
                let probe = gpu::best_adapter(adapter).map_err(|e| e.to_string());
                let (pick, why) =
                    auto_choice(probe.as_ref().map_err(|e| e.as_str()), adapter.is_some());
                match pick {
                    EngineChoice::Gpu => match Engine::gpu(adapter, threads) {
                        Ok(e) => Ok(chosen(e, &why)),
                        Err(reason) => Ok(chosen(
                            Engine::cpu(threads)?,
                            &format!("auto: no GPU engine: {reason}"),
                        )),
                    },
                    _ => Ok(chosen(Engine::cpu(threads)?, &why)),
                }
            }
        }
    }

    /// Short name: `cpu` or `gpu`.
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Cpu { .. } => "cpu",
            Engine::Gpu { .. } => "gpu",
        }
    }

    /// Threads (CPU) or the adapter (GPU), for summaries.
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu { pool, isa } => {
                format!("cpu (f64, {isa}, {} threads)", pool.current_num_threads())
            }
            Engine::Gpu { engine, .. } => match engine.options().label() {
                t if t.is_empty() => format!("gpu (f32, {})", engine.adapter_summary()),
                t => format!("gpu (f32, {}, {t})", engine.adapter_summary()),
            },
        }
    }

    /// The arithmetic of its rows: `f64` (CPU) or `f32` (GPU).
    pub fn precision(&self) -> &'static str {
        match self {
            Engine::Cpu { .. } => "f64",
            Engine::Gpu { .. } => "f32",
        }
    }

    /// How many rows a batch of this engine should hold: each batch is sized to take about
    /// `target_s`, for bounded memory, prompt progress and interruption.
    pub fn chunking(&self) -> Chunking {
        match self {
            Engine::Cpu { .. } => Chunking {
                min_rows: 16,
                max_rows: 1 << 12,
                target_s: 0.5,
            },
            // A device wants bigger batches to fill it.
            Engine::Gpu { .. } => Chunking {
                min_rows: 4096,
                max_rows: 1 << 16,
                target_s: 2.0,
            },
        }
    }

    /// Seconds the engine has spent compiling GPU shaders and pipelines so far (0 for the
    /// CPU engine, whose kernels are compiled with syncsweep).
    pub(crate) fn compile_s(&self) -> f64 {
        match self {
            Engine::Cpu { .. } => 0.0,
            Engine::Gpu { engine, .. } => engine.compile_s(),
        }
    }

    /// CPU threads in use.
    pub fn threads(&self) -> usize {
        match self {
            Engine::Cpu { pool, .. } | Engine::Gpu { pool, .. } => pool.current_num_threads(),
        }
    }

    /// Runs a batch; results in input order.
    pub fn run_batch(&self, nets: &[Network]) -> Result<Vec<Metrics>> {
        match self {
            Engine::Cpu { pool, isa } => Ok(pool.install(|| cpu::run_batch_with(nets, *isa))),
            Engine::Gpu { engine, .. } => Ok(engine.run_batch(nets)?),
        }
    }

    /// Gets ready to run `nets` (the GPU compiles the pipelines they need; the CPU has
    /// nothing to do).
    pub fn prepare(&self, nets: &[Network]) -> Result<()> {
        match self {
            Engine::Cpu { .. } => Ok(()),
            Engine::Gpu { engine, .. } => Ok(engine.prepare(nets)?),
        }
    }

    /// The metric samples of one network, every `every`-th.
    pub fn trace(&self, net: &Network, every: usize) -> Result<(Trace, Metrics)> {
        match self {
            Engine::Cpu { .. } => {
                let mut trace = Trace::new(net);
                let mut k = 0usize;
                let estimates = trace.estimates();
                let m = cpu::simulate_observed(net, &mut |s| {
                    if k.is_multiple_of(every) {
                        let mut p: TracePoint = s.into();
                        if !estimates {
                            p.m_hat.clear();
                        }
                        trace.points.push(p);
                    }
                    k += 1;
                });
                Ok((trace, m))
            }
            Engine::Gpu { engine, .. } => {
                let trace = engine.trace(net, every)?;
                let m = engine.run_batch(std::slice::from_ref(net))?.remove(0);
                Ok((trace, m))
            }
        }
    }

    /// Runs `f` on this engine's thread pool (host-side parallel work: building and formatting).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Engine::Cpu { pool, .. } | Engine::Gpu { pool, .. } => pool.install(f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adapter(device_type: &str, is_cpu: bool) -> gpu::AdapterReport {
        gpu::AdapterReport {
            name: format!("test {device_type}"),
            backend: "Vulkan".into(),
            device_type: device_type.into(),
            is_cpu,
            driver: "test".into(),
            max_storage_buffer_binding_size: 1 << 27,
            max_buffer_size: 1 << 31,
            max_compute_workgroups_per_dimension: 65535,
            max_compute_invocations_per_workgroup: 1024,
        }
    }

    #[test]
    fn auto_runs_the_cpu_engine_on_a_cpu_adapter_unless_one_is_named() {
        let lavapipe = adapter("Cpu", true);
        let (pick, why) = auto_choice(Ok(&lavapipe), false);
        assert_eq!(pick, EngineChoice::Cpu);
        assert!(why.contains("CPU adapter"), "{why}");
        assert_eq!(auto_choice(Ok(&lavapipe), true).0, EngineChoice::Gpu);
    }

    #[test]
    fn auto_runs_the_gpu_engine_on_a_real_gpu() {
        for t in ["DiscreteGpu", "IntegratedGpu", "VirtualGpu"] {
            let (pick, why) = auto_choice(Ok(&adapter(t, false)), false);
            assert_eq!(pick, EngineChoice::Gpu, "{t}: {why}");
        }
    }

    #[test]
    fn sweeps_too_small_for_any_gpu_stay_on_the_cpu() {
        // The paper sweep: 3 networks x 4 robots x 400 steps.
        assert!(too_small_for_a_gpu(3 * 4 * 400, 2));
        // 10,000 paper networks: 1.6e7 robot-steps, 0.4 s on two threads: a GPU may win.
        assert!(!too_small_for_a_gpu(10_000 * 4 * 400, 2));
        // More threads, more work stays on the CPU.
        assert!(too_small_for_a_gpu(10_000 * 4 * 400, 16));
    }

    #[test]
    fn auto_runs_the_cpu_engine_without_an_adapter_and_says_why() {
        let (pick, why) = auto_choice(Err("no Vulkan adapter"), false);
        assert_eq!(pick, EngineChoice::Cpu);
        assert!(why.contains("no Vulkan adapter"), "{why}");
    }
}
