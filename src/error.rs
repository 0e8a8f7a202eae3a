//! The library's error: what went wrong, by kind, so that a caller can tell a bad sweep file
//! from a results file it cannot read or a command that refuses. Every message names the file
//! (and the key or column) at fault and what was expected; the CLI prints it after `error: `.
//!
//! Each layer has its own error ([`InvalidParameter`] in the model, [`SpecError`] in sweep
//! files, [`EngineError`] in the engines, [`OutputError`] and [`PlotError`] in the outputs);
//! this module sits above them and gathers them by kind, so no layer imports it from below.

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
    /// The GPU engine cannot run what was asked, or there is no adapter.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// A figure cannot be made.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file could not be opened, read or written; `what` names the file and the operation.
    #[error("{what}: {source}")]
    Io {
        /// The operation and the file ("cannot open out.csv").
        what: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A results file (CSV or Parquet) that is not one syncsweep can read or write: its
    /// format, a header, a cell.
    #[error("{0}")]
    Results(String),
    /// The command would overwrite or mix results, or resume from a file that is not this
    /// sweep's: it refuses and says why.
    #[error("{0}")]
    Refused(String),
    /// An argument or a parameter outside what it may be (a shard, a robot's lengths, a
    /// trajectory out of reach).
    #[error("{0}")]
    Invalid(String),
    /// What was asked for does not exist on this machine (threads, an instruction set).
    #[error("{0}")]
    Unavailable(String),
}

impl Error {
    /// The same error, its message prefixed with `what` (`"--engines cpu:avx2: ..."`), where
    /// the message is text of its own.
    pub fn context(self, what: impl Display) -> Error {
        self.map_text(|m| format!("{what}: {m}"))
    }

    /// The same error with its message passed through `f` (a prefix, a file renamed), where
    /// the message is text of its own.
    pub(crate) fn map_text(self, f: impl FnOnce(String) -> String) -> Error {
        match self {
            Error::Io { what, source } => Error::Io {
                what: f(what),
                source,
            },
            Error::Results(m) => Error::Results(f(m)),
            Error::Refused(m) => Error::Refused(f(m)),
            Error::Invalid(m) => Error::Invalid(f(m)),
            Error::Unavailable(m) => Error::Unavailable(f(m)),
            Error::Gpu(GpuError(m)) => Error::Gpu(GpuError(f(m))),
            Error::Plot(PlotError(m)) => Error::Plot(PlotError(f(m))),
            e @ (Error::Spec(_) | Error::Coupling(_)) => e,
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

impl From<EngineError> for Error {
    fn from(e: EngineError) -> Error {
        match e {
            EngineError::Gpu(g) => Error::Gpu(g),
            EngineError::Invalid(m) => Error::Invalid(m),
            EngineError::Unavailable(m) => Error::Unavailable(m),
        }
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
            OutputError::Io { what, source } => Error::Io { what, source },
            OutputError::Results(m) => Error::Results(m),
            OutputError::Refused(m) => Error::Refused(m),
            OutputError::Invalid(m) => Error::Invalid(m),
        }
    }
}
