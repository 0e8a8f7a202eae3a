//! Why reading or writing a results file failed: the file and the operation, what in it is not
//! a syncsweep output, or why a command refuses to overwrite or mix results ([`Refusal`]). The
//! library's [`crate::error::Error`] holds it whole (`Error::Output`): these kinds are defined
//! here only.

use std::fmt::Display;
use std::path::{Path, PathBuf};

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
    /// A column asked for by name that the file does not have.
    #[error("{}", no_column(.file, .name, .columns, .suggestion.as_deref()))]
    NoColumn {
        /// The results file.
        file: PathBuf,
        /// The name asked for.
        name: String,
        /// The file's columns.
        columns: Vec<String>,
        /// The column the name most likely meant, if one is close.
        suggestion: Option<String>,
    },
    /// The command would overwrite or mix results: it refuses and says why.
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// `--resume` without a file to continue (rows to stdout, or kept in memory).
    #[error("--resume needs an output file (-o) to continue")]
    ResumeWithoutFile,
    /// `--resume` and `--force` together.
    #[error("--resume and --force contradict each other: continue the file, or overwrite it")]
    ResumeAndForce,
    /// `merge` without input files.
    #[error("merge: no input files")]
    NoInputs,
    /// An argument outside what it may be (a level, a pairing column).
    #[error("{0}")]
    Invalid(String),
}

impl OutputError {
    /// The same error, its message prefixed with `what` (`"merge: ..."`), where the message is
    /// text of its own.
    pub fn context(self, what: impl Display) -> OutputError {
        self.map_text(|m| format!("{what}: {m}"))
    }

    /// The same error with its message passed through `f` (a prefix, a file renamed), where
    /// the message is text of its own; a typed error stays as it is.
    pub(crate) fn map_text(self, f: impl FnOnce(String) -> String) -> OutputError {
        match self {
            OutputError::Io { what, source } => OutputError::Io {
                what: f(what),
                source,
            },
            OutputError::Results(m) => OutputError::Results(f(m)),
            OutputError::Invalid(m) => OutputError::Invalid(f(m)),
            e => e,
        }
    }

    /// An I/O error naming the operation and file `what`.
    pub fn io(what: impl Into<String>, source: std::io::Error) -> OutputError {
        OutputError::Io {
            what: what.into(),
            source,
        }
    }
}

fn no_column(file: &Path, name: &str, columns: &[String], suggestion: Option<&str>) -> String {
    match suggestion {
        Some(s) => format!(
            "no column '{name}' in {}; did you mean '{s}'? (`syncsweep summary {}` lists the \
             file's columns)",
            file.display(),
            file.display()
        ),
        None => format!(
            "no column '{name}' in {}; columns are: {}",
            file.display(),
            columns.join(", ")
        ),
    }
}

/// What a results file holds, for the words of a refusal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contents {
    /// A sweep's rows (a block of them, for a shard).
    Rows,
    /// A search's evaluations.
    Evaluations,
    /// The rows a search's best candidates give on draws it never saw (`--validate`).
    Validation,
    /// The non-dominated candidates of a search (`--front`).
    Front,
    /// A sensitivity analysis's samples.
    Samples,
    /// A sensitivity analysis's indices.
    Indices,
}

impl Contents {
    /// What a file resumed as this must be ("an output of this sweep and shard").
    pub fn what(self) -> &'static str {
        match self {
            Contents::Rows => "an output of this sweep and shard",
            Contents::Evaluations => "an evaluations file of this search",
            Contents::Validation => "a validation file of this search",
            Contents::Front => "a front of this search",
            Contents::Samples => "a samples file of this analysis and shard",
            Contents::Indices => "an indices file of this analysis",
        }
    }

    /// Who writes it ("this sweep").
    pub fn writer(self) -> &'static str {
        match self {
            Contents::Rows => "this sweep",
            Contents::Evaluations | Contents::Validation | Contents::Front => "this search",
            Contents::Samples | Contents::Indices => "this analysis",
        }
    }
}

/// Why a command will not write: it would overwrite a file, continue one that is not its own,
/// or mix rows that do not belong together. Each names the files and what would fix it.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// `path` holds something, and neither `--force` nor (where it applies) `--resume` was
    /// given.
    #[error("{} already exists and is not empty; it is left untouched. Pass {}", .path.display(), if *.resumable { "--resume to continue it, or --force to overwrite it" } else { "--force to overwrite it" })]
    Exists {
        /// The file.
        path: PathBuf,
        /// Whether `--resume` could continue it.
        resumable: bool,
    },
    /// The journal of an interrupted run into `out` is there: a fresh run would lose it.
    #[error("{} holds the rows of an interrupted run into {}; pass --resume to continue it, or --force to start over", .journal.display(), .out.display())]
    Interrupted {
        /// The journal.
        journal: PathBuf,
        /// The Parquet file the run was writing.
        out: PathBuf,
    },
    /// `--resume` of a file whose identity line is not this run's.
    #[error("--resume: {} is not {} (its identity line is {:?}, expected {:?})", .path.display(), .contents.what(), .found, .expected)]
    NotThis {
        /// The file.
        path: PathBuf,
        /// What it had to be.
        contents: Contents,
        /// Its identity line.
        found: String,
        /// This run's.
        expected: String,
    },
    /// `--resume` of a file made by another version, engine or precision, without
    /// `--allow-mixed`.
    #[error("--resume: {} was made by another {} than this run; its rows and this run's would mix. Run into a new file, or pass --allow-mixed to continue it anyway (the file then records the mix)", .path.display(), .differences)]
    OtherMaker {
        /// The file.
        path: PathBuf,
        /// What differs: `engine (cpu vs gpu), ...`.
        differences: String,
    },
    /// `--resume` of a file whose columns are not the ones this run writes.
    #[error("--resume: {} has other columns than {} writes", .path.display(), .contents.writer())]
    OtherColumns {
        /// The file.
        path: PathBuf,
        /// What it holds.
        contents: Contents,
    },
    /// `--resume` of a file whose rows are not in order: damaged.
    #[error("--resume: {}{} holds row {found} where row {expected} belongs: it is damaged; run again with --force", .path.display(), .line.map_or(String::new(), |l| format!(": line {l}")))]
    OutOfPlace {
        /// The file.
        path: PathBuf,
        /// The line (CSV; none in a journal).
        line: Option<u64>,
        /// The row found.
        found: u64,
        /// The row that belongs there.
        expected: u64,
    },
    /// `--resume` of a finished Parquet file that would have to take rows before its end.
    #[error("--resume: {} is finished, and a finished Parquet file cannot be continued; run into a new file, or pass --force to start over", .path.display())]
    Finished {
        /// The file.
        path: PathBuf,
    },
    /// `merge` of files of different sweeps.
    #[error("merge: {} and {} come from different sweeps (sha256 {} vs {})", .a.display(), .b.display(), short(.hash_a), short(.hash_b))]
    OtherSweeps {
        /// The first input.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// The first's sweep hash.
        hash_a: String,
        /// The other's.
        hash_b: String,
    },
    /// `merge` of files with different columns.
    #[error("merge: {} and {} have different columns", .a.display(), .b.display())]
    ColumnsDiffer {
        /// The first input.
        a: PathBuf,
        /// The other.
        b: PathBuf,
    },
    /// `merge` of files of different makers without `--allow-mixed`.
    #[error("merge: {} and {} were made by a different {}; their rows would mix. Pass --allow-mixed to merge them anyway (the output records it)", .a.display(), .b.display(), .differences)]
    MakersDiffer {
        /// The first input.
        a: PathBuf,
        /// The other.
        b: PathBuf,
        /// What differs.
        differences: String,
    },
    /// `merge` met a row twice.
    #[error("merge: row {row} appears twice (again in {})", .path.display())]
    RowTwice {
        /// The row.
        row: u64,
        /// The input it appears in again.
        path: PathBuf,
    },
    /// `merge` found rows missing, without `--allow-gaps`.
    #[error("merge: rows {from}..{to} are missing{}; pass --allow-gaps to merge anyway", .before.as_ref().map_or(String::new(), |p| format!(" (before {})", p.display())))]
    RowsMissing {
        /// The first missing row.
        from: u64,
        /// One past the last.
        to: u64,
        /// The input after the gap, if any.
        before: Option<PathBuf>,
    },
    /// `merge` of a search's files, one of which is not a shard's (`optimize --shard`) or is
    /// of another grid of searches.
    #[error("merge: {} {}", .path.display(), .why)]
    NotAShard {
        /// The input.
        path: PathBuf,
        /// What it holds instead.
        why: String,
    },
    /// `merge` of search shards that both hold some searches.
    #[error("merge: searches {from}..{to} are in both {} and {}", .a.display(), .b.display())]
    SearchesTwice {
        /// The first search held twice.
        from: u64,
        /// One past the last.
        to: u64,
        /// One input holding them.
        a: PathBuf,
        /// The other.
        b: PathBuf,
    },
    /// `merge` found searches missing, without `--allow-gaps`.
    #[error("merge: searches {from}..{to} of {of} are in none of the inputs (run their shard, optimize --shard K/N, and merge again); pass --allow-gaps to merge anyway")]
    SearchesMissing {
        /// The first missing search.
        from: u64,
        /// One past the last.
        to: u64,
        /// The searches of the grid.
        of: u64,
    },
    /// `merge` met the evaluations of a search that did not finish, without `--allow-gaps`.
    #[error("merge: {} holds the evaluations of an interrupted search: it does not end with the `# run finished=` record a finished search writes, so it lacks generations; finish it first (the shard's own `syncsweep optimize` command with --resume), or pass --allow-gaps to merge what it holds", .path.display())]
    SearchUnfinished {
        /// The input.
        path: PathBuf,
    },
    /// `merge` met a row of a search file that its shard does not hold, or out of the order
    /// the file's rows keep.
    #[error("merge: {} line {line}: {why}; the file is damaged or edited (run its shard again with --force)", .path.display())]
    SearchRowOutOfPlace {
        /// The input.
        path: PathBuf,
        /// Its line (for Parquet, the row's place from 1).
        line: u64,
        /// What is wrong.
        why: String,
    },
}

fn short(hash: &str) -> &str {
    &hash[..12.min(hash.len())]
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
