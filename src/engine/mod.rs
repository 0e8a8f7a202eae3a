//! Engines that step batches of networks: the f64 CPU reference and the f32 GPU engine.

pub mod cpu;

use crate::metrics::Metrics;
use crate::model::Network;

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
}

impl Engine {
    /// A CPU engine on `threads` threads (0: all cores).
    pub fn cpu(threads: usize) -> Result<Engine, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| format!("cannot start {threads} threads: {e}"))?;
        Ok(Engine::Cpu { pool })
    }

    /// Picks an engine; the second value says which and why, for one line on stderr.
    pub fn select(
        choice: EngineChoice,
        _adapter: Option<&str>,
        threads: usize,
    ) -> Result<(Engine, String), String> {
        match choice {
            EngineChoice::Cpu => {
                let e = Engine::cpu(threads)?;
                let why = format!("engine: {} (asked for)", e.describe());
                Ok((e, why))
            }
            EngineChoice::Auto => {
                let e = Engine::cpu(threads)?;
                let why = format!("engine: {} (no GPU engine in this build)", e.describe());
                Ok((e, why))
            }
            EngineChoice::Gpu => Err("--engine gpu: no GPU engine in this build".into()),
        }
    }

    /// Short name: `cpu` or `gpu`.
    pub fn name(&self) -> &'static str {
        match self {
            Engine::Cpu { .. } => "cpu",
        }
    }

    /// Threads (CPU) or the adapter (GPU), for summaries.
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu { pool } => format!("cpu (f64, {} threads)", pool.current_num_threads()),
        }
    }

    /// CPU threads in use.
    pub fn threads(&self) -> usize {
        match self {
            Engine::Cpu { pool } => pool.current_num_threads(),
        }
    }

    /// Runs a batch; results in input order.
    pub fn run_batch(&self, nets: &[Network]) -> Result<Vec<Metrics>, String> {
        match self {
            Engine::Cpu { pool } => Ok(pool.install(|| cpu::run_batch(nets))),
        }
    }
}
