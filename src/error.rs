//! The library's error: what went wrong, by kind, so that a caller can tell a bad sweep file
//! from a results file it cannot read or a command that refuses. Every message names the file
//! (and the key or column) at fault and what was expected; the CLI prints it after `error: `.
//!
//! Each layer has its own error ([`InvalidParameter`] in the model, [`SpecError`] in sweep
//! files, [`EngineError`] in the engines, [`OutputError`] and [`PlotError`] in the outputs),
//! each carrying what a caller could act on (the file, the key, the row, what was expected)
//! and forming its sentence in `Display`; this module sits above them and holds each whole,
//! so no layer imports it from below and no kind is defined twice.

use crate::engine::gpu::GpuError;
use crate::engine::EngineError;
use crate::model::network::CouplingError;
use crate::model::InvalidParameter;
use crate::output::plots::PlotError;
use crate::output::OutputError;
use crate::sweep::SpecError;
use std::fmt::Display;

/// Why a library call failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A sweep file's key holds what it may not (the file, the key, what was expected).
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// A network's coupling cannot be built (a topology of the wrong size, a singular `I - W`).
    #[error(transparent)]
    Coupling(#[from] CouplingError),
    /// An engine cannot run what was asked: no GPU adapter, a GPU that refuses, an
    /// instruction set or a thread count this machine has not ([`EngineError`]).
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A figure cannot be made.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A results file could not be read or written, is not one syncsweep can read, or would
    /// be overwritten or mixed ([`OutputError`]: its kinds `Io`, `Results`, `Refused`, ...).
    #[error(transparent)]
    Output(OutputError),
    /// An argument or a parameter outside what it may be (a shard, a robot's lengths, a
    /// trajectory out of reach).
    #[error("{0}")]
    Invalid(String),
}

impl Error {
    /// The same error, its message prefixed with `what` (`"--engines cpu:avx2: ..."`), where
    /// the message is text of its own.
    pub fn context(self, what: impl Display) -> Error {
        match self {
            Error::Engine(e) => Error::Engine(e.context(what)),
            e => e.map_text(|m| format!("{what}: {m}")),
        }
    }

    /// The same error with its message passed through `f` (a prefix, a file renamed), where
    /// the message is text of its own.
    pub(crate) fn map_text(self, f: impl FnOnce(String) -> String) -> Error {
        match self {
            Error::Output(e) => Error::Output(e.map_text(f)),
            Error::Invalid(m) => Error::Invalid(f(m)),
            Error::Engine(e) => Error::Engine(e.map_text(f)),
            e @ (Error::Spec(_) | Error::Coupling(_) | Error::Plot(_)) => e,
        }
    }
}

/// The library's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<InvalidParameter> for Error {
    fn from(e: InvalidParameter) -> Error {
        Error::Invalid(e.message().to_string())
    }
}

impl From<GpuError> for Error {
    fn from(e: GpuError) -> Error {
        EngineError::from(e).into()
    }
}

impl From<crate::engine::cpu::IsaError> for Error {
    fn from(e: crate::engine::cpu::IsaError) -> Error {
        EngineError::from(e).into()
    }
}

impl From<OutputError> for Error {
    fn from(e: OutputError) -> Error {
        match e {
            // An argument is an argument, whichever layer read it.
            OutputError::Invalid(m) => Error::Invalid(m),
            e => Error::Output(e),
        }
    }
}

impl From<crate::output::error::Refusal> for Error {
    fn from(r: crate::output::error::Refusal) -> Error {
        Error::Output(r.into())
    }
}

impl Error {
    /// An I/O error naming the operation and file `what`.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> Error {
        Error::Output(OutputError::io(what, source))
    }

    /// Whether the command refused to overwrite or mix results (`Output(Refused)`).
    pub fn is_refusal(&self) -> bool {
        matches!(self, Error::Output(OutputError::Refused(_)))
    }
}
