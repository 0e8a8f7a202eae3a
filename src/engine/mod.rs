//! Engines that step batches of networks: the f64 CPU reference and the f32 GPU engine.

pub mod cpu;
pub mod gpu;

use crate::metrics::Metrics;
use crate::model::{Method, Network};
use crate::output::trace::Trace;

/// Which engine the user asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineChoice {
    /// The GPU when an adapter exists, else the CPU.
    Auto,
    /// The f64 CPU reference on all (or `--threads`) cores.
    Cpu,
    /// The f32 GPU engine; an error when no adapter exists.
    Gpu,
}

/// A ready engine.
pub enum Engine {
    /// The CPU reference engine on its own thread pool.
    Cpu {
        /// Its rayon pool.
        pool: rayon::ThreadPool,
    },
    /// The GPU engine (its CPU pool builds the batches and formats the rows).
    Gpu {
        /// The device, pipelines and buffers.
        engine: Box<gpu::GpuEngine>,
        /// Threads for the host-side work.
        pool: rayon::ThreadPool,
    },
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

impl Engine {
    /// A CPU engine on `threads` threads (0: all cores).
    pub fn cpu(threads: usize) -> Result<Engine, String> {
        Ok(Engine::Cpu {
            pool: pool(threads)?,
        })
    }

    /// A GPU engine on the adapter whose name contains `adapter` (default: the best one).
    pub fn gpu(adapter: Option<&str>, threads: usize) -> Result<Engine, String> {
        let engine = gpu::GpuEngine::new(adapter).map_err(|e| e.to_string())?;
        Ok(Engine::Gpu {
            engine: Box::new(engine),
            pool: pool(threads)?,
        })
    }

    /// Picks an engine; the second value says which and why, for one line on stderr.
    /// `method` is the sweep's integrator when it is known (`dopri5` runs on the CPU only).
    pub fn select(
        choice: EngineChoice,
        adapter: Option<&str>,
        threads: usize,
        method: Option<Method>,
    ) -> Result<(Engine, String), String> {
        match choice {
            EngineChoice::Cpu => {
                let e = Engine::cpu(threads)?;
                let why = format!("engine: {} (asked for)", e.describe());
                Ok((e, why))
            }
            EngineChoice::Gpu => {
                if method == Some(Method::Dopri5) {
                    return Err("--engine gpu: dopri5 is CPU-only; use --engine cpu (or a fixed-step method)".into());
                }
                let e = Engine::gpu(adapter, threads).map_err(|e| format!("--engine gpu: {e}"))?;
                let why = format!("engine: {} (asked for)", e.describe());
                Ok((e, why))
            }
            EngineChoice::Auto => {
                if method == Some(Method::Dopri5) {
                    let e = Engine::cpu(threads)?;
                    let why = format!(
                        "engine: {} (auto: dopri5 runs on the CPU only)",
                        e.describe()
                    );
                    return Ok((e, why));
                }
                match Engine::gpu(adapter, threads) {
                    Ok(e) => {
                        let why =
                            format!("engine: {} (auto: a GPU adapter was found)", e.describe());
                        Ok((e, why))
                    }
                    Err(reason) => {
                        let e = Engine::cpu(threads)?;
                        let why =
                            format!("engine: {} (auto: no GPU engine: {reason})", e.describe());
                        Ok((e, why))
                    }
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
            Engine::Cpu { pool } => format!("cpu (f64, {} threads)", pool.current_num_threads()),
            Engine::Gpu { engine, .. } => format!("gpu (f32, {})", engine.adapter_summary()),
        }
    }

    /// CPU threads in use.
    pub fn threads(&self) -> usize {
        match self {
            Engine::Cpu { pool } | Engine::Gpu { pool, .. } => pool.current_num_threads(),
        }
    }

    /// Runs a batch; results in input order.
    pub fn run_batch(&self, nets: &[Network]) -> Result<Vec<Metrics>, String> {
        match self {
            Engine::Cpu { pool } => Ok(pool.install(|| cpu::run_batch(nets))),
            Engine::Gpu { engine, .. } => engine.run_batch(nets).map_err(|e| e.to_string()),
        }
    }

    /// Gets ready to run `nets` (the GPU compiles the pipelines they need; the CPU has
    /// nothing to do).
    pub fn prepare(&self, nets: &[Network]) -> Result<(), String> {
        match self {
            Engine::Cpu { .. } => Ok(()),
            Engine::Gpu { engine, .. } => engine.prepare(nets).map_err(|e| e.to_string()),
        }
    }

    /// The metric samples of one network, every `every`-th.
    pub fn trace(&self, net: &Network, every: usize) -> Result<(Trace, Metrics), String> {
        match self {
            Engine::Cpu { .. } => {
                let mut trace = Trace::new(net);
                let mut k = 0usize;
                let m = cpu::simulate_observed(net, &mut |s| {
                    if k % every == 0 {
                        trace.push(s);
                    }
                    k += 1;
                });
                Ok((trace, m))
            }
            Engine::Gpu { engine, .. } => {
                let trace = engine.trace(net, every).map_err(|e| e.to_string())?;
                let m = engine
                    .run_batch(std::slice::from_ref(net))
                    .map_err(|e| e.to_string())?
                    .remove(0);
                Ok((trace, m))
            }
        }
    }

    /// Runs `f` on this engine's thread pool (host-side parallel work: building and formatting).
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match self {
            Engine::Cpu { pool } | Engine::Gpu { pool, .. } => pool.install(f),
        }
    }
}
