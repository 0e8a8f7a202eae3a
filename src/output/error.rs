//! Why reading or writing a results file failed: the file and the operation, what in it is not
//! a syncsweep output, or why a command refuses to overwrite or mix results. Converts into
//! [`crate::error::Error`] with the same kinds.

use std::fmt::Display;

/// Why a results file could not be read or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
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
    /// The command would overwrite or mix results: it refuses and says why.
    #[error("{0}")]
    Refused(String),
    /// An argument outside what it may be (no input files).
    #[error("{0}")]
    Invalid(String),
}

impl OutputError {
    /// The same error, its message prefixed with `what` (`"merge: ..."`).
    pub fn context(self, what: impl Display) -> OutputError {
        self.map_text(|m| format!("{what}: {m}"))
    }

    /// The same error with its message passed through `f` (a prefix, a file renamed).
    pub(crate) fn map_text(self, f: impl FnOnce(String) -> String) -> OutputError {
        match self {
            OutputError::Io { what, source } => OutputError::Io {
                what: f(what),
                source,
            },
            OutputError::Results(m) => OutputError::Results(f(m)),
            OutputError::Refused(m) => OutputError::Refused(f(m)),
            OutputError::Invalid(m) => OutputError::Invalid(f(m)),
        }
    }
}

/// The results layer's result.
pub type Result<T, E = OutputError> = std::result::Result<T, E>;

/// The file and operation added to an I/O error.
pub(crate) trait IoContext<T> {
    /// `OutputError::Io` naming `what` ("cannot open out.csv").
    fn io(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn io(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|source| OutputError::Io {
            what: what(),
            source,
        })
    }
}

/// A results-format error (CSV or Parquet) with the file and where in it.
pub(crate) trait ResultsContext<T> {
    /// `OutputError::Results`, `"{what}: {error}"`.
    fn results(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Display> ResultsContext<T> for std::result::Result<T, E> {
    fn results(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| OutputError::Results(format!("{}: {e}", what())))
    }
}
