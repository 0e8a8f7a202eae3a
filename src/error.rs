//! The library's error: what went wrong, by kind, so that a caller can tell a bad sweep file
//! from a results file it cannot read or a command that refuses. Every message names the file
//! (and the key or column) at fault and what was expected; the CLI prints it after `error: `.

use crate::engine::gpu::GpuError;
use crate::network::CouplingError;
use crate::output::plots::PlotError;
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

/// The file and operation added to an I/O error.
pub(crate) trait IoContext<T> {
    /// `Error::Io` naming `what` ("cannot open out.csv").
    fn io(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn io(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|source| Error::Io {
            what: what(),
            source,
        })
    }
}

/// A results-format error (CSV or Parquet) with the file and where in it.
pub(crate) trait ResultsContext<T> {
    /// `Error::Results`, `"{what}: {error}"`.
    fn results(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Display> ResultsContext<T> for std::result::Result<T, E> {
    fn results(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| Error::Results(format!("{}: {e}", what())))
    }
}
