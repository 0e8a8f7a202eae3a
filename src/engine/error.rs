//! Why an engine cannot run what was asked: a GPU that is missing or refuses, an instruction set
//! or a thread count this machine does not have, a setting out of range. Converts into
//! [`crate::error::Error`] with the same kinds.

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
    /// A setting outside what it may be (an unknown instruction set, a GPU tuning).
    #[error("{0}")]
    Invalid(String),
    /// What was asked for does not exist on this machine (threads, an instruction set).
    #[error("{0}")]
    Unavailable(String),
}

impl EngineError {
    /// The same error, its message prefixed with `what` (`"--engine gpu: ..."`).
    pub fn context(self, what: impl Display) -> EngineError {
        match self {
            EngineError::Gpu(GpuError(m)) => EngineError::Gpu(GpuError(format!("{what}: {m}"))),
            EngineError::Invalid(m) => EngineError::Invalid(format!("{what}: {m}")),
            EngineError::Unavailable(m) => EngineError::Unavailable(format!("{what}: {m}")),
        }
    }
}

impl From<IsaError> for EngineError {
    fn from(e: IsaError) -> EngineError {
        match e {
            IsaError::Unknown(m) => EngineError::Invalid(m),
            IsaError::Unavailable(m) => EngineError::Unavailable(m),
        }
    }
}

/// The engines' result.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;
