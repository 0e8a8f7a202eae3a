//! Why an engine cannot run what was asked: a GPU that is missing or refuses, an instruction set
//! or a thread count this machine does not have, a GPU tuning out of range. Held whole by
//! [`crate::error::Error`] (`Error::Engine`).

use super::cpu::IsaError;
use super::gpu::GpuError;
use std::fmt::Display;

/// Why an engine cannot be opened or cannot run what was asked.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EngineError {
    /// The GPU engine cannot run what was asked, or there is no adapter.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// An instruction set that does not exist, or that this CPU cannot run.
    #[error(transparent)]
    Isa(#[from] IsaError),
    /// A thread pool of this size cannot be started.
    #[error("cannot start {threads} threads: {why}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The system's reason.
        why: String,
    },
    /// The same error in the context `what` (`--engines cpu:avx2`).
    #[error("{what}: {source}")]
    In {
        /// The context.
        what: String,
        /// The error.
        source: Box<EngineError>,
    },
    /// A GPU tuning (`bench --engines gpu:SPEC`) outside what it may be.
    #[error("GPU tuning '{spec}': {what}")]
    Tuning {
        /// The tuning as given.
        spec: String,
        /// What is wrong with it.
        what: String,
    },
}

impl EngineError {
    /// The same error in the context `what` (`"--engine gpu: ..."`).
    pub fn context(self, what: impl Display) -> EngineError {
        match self {
            EngineError::Gpu(g) => EngineError::Gpu(g.context(what)),
            e => EngineError::In {
                what: what.to_string(),
                source: Box::new(e),
            },
        }
    }

    /// The same error with the text of its context passed through `f` (a GPU error's), or as
    /// it is.
    pub(crate) fn map_text(self, f: impl FnOnce(String) -> String) -> EngineError {
        match self {
            EngineError::Gpu(GpuError::In { what, source }) => EngineError::Gpu(GpuError::In {
                what: f(what),
                source,
            }),
            EngineError::In { what, source } => EngineError::In {
                what: f(what),
                source,
            },
            e => e,
        }
    }
}

/// The engines' result.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;
