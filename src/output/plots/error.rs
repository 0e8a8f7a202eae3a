//! Why a figure could not be made: the file it reads or writes, the column, what was expected.

use std::path::PathBuf;

/// Why a figure could not be made. Each names the file (and the column, where there is one).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The results file cannot be read: the reader's error, worded as every command words it.
    #[error(transparent)]
    Read(#[from] crate::output::OutputError),
    /// The results file has no header line.
    #[error("{} has no header line", .file.display())]
    NoHeader {
        /// The results file.
        file: PathBuf,
    },
    /// A front file plotted with one axis: a front is drawn in two objectives.
    #[error("{} is a search's front: give two objectives, --x and --y (e.g. --x sync_iae --y tau_rms)", .file.display())]
    FrontNeedsY {
        /// The front file.
        file: PathBuf,
    },
    /// A figure of a results file asked for without the metric that colours it.
    #[error("give --color METRIC, the metric that colours the cells (or is plotted against x): {} is not a search's front (optimize --front), the one file drawn without it", .file.display())]
    NoColor {
        /// The results file.
        file: PathBuf,
    },
    /// `plot --indices` of a file that is not an indices file.
    #[error("{} is not an indices file (its columns lack metric, parameter and ST or mu_star): give the file `syncsweep sensitivity --indices` wrote", .file.display())]
    NotIndices {
        /// The file.
        file: PathBuf,
    },
    /// The results file has no rows.
    #[error("{} has no rows to plot", .file.display())]
    NoRows {
        /// The results file.
        file: PathBuf,
    },
    /// A column asked for (`--x`, `--y`, `--color`) that the file does not have.
    #[error("no column '{column}' in {}; {}", .file.display(), match .suggestion { Some(c) => format!("did you mean {c}?"), None => format!("its columns are: {}", .columns.join(", ")) })]
    NoColumn {
        /// The results file.
        file: PathBuf,
        /// The name asked for.
        column: String,
        /// The closest column, if one is close.
        suggestion: Option<String>,
        /// The file's columns.
        columns: Vec<String>,
    },
    /// A cell that is not a number where the figure needs one.
    #[error("column '{column}' in {} is not numeric (line {line} has '{cell}'); the colour / value of a sweep plot must be a number, such as a metric", .file.display())]
    NotNumeric {
        /// The results file.
        file: PathBuf,
        /// The column.
        column: String,
        /// The line of the cell (1-based).
        line: u64,
        /// The cell.
        cell: String,
    },
    /// A value `<= 0` on a log colour scale.
    #[error("--color-scale log: column '{column}' of {} has the value {value}, and a log scale needs positive values; use --color-scale linear (or auto)", .file.display())]
    NotPositive {
        /// The results file.
        file: PathBuf,
        /// The column.
        column: String,
        /// The value.
        value: f64,
    },
    /// A name given as a metric that is none.
    #[error("--color {column}: not a metric column")]
    NotAMetric {
        /// The name.
        column: String,
    },
    /// The folder a figure goes into cannot be made.
    #[error("cannot create {}: {source}", .dir.display())]
    Folder {
        /// The folder.
        dir: PathBuf,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// A trace without samples.
    #[error("the trace has no samples: nothing to {what} into {}", .path.display())]
    NoSamples {
        /// `plot` or `animate`.
        what: &'static str,
        /// Where the figure would go.
        path: PathBuf,
    },
    /// An animation frame asked for that is not one.
    #[error("frame {frame} of {frames} does not exist (frames count from 0); {} not written", .path.display())]
    NoFrame {
        /// The frame asked for.
        frame: usize,
        /// The frames there are.
        frames: usize,
        /// The file.
        path: PathBuf,
    },
    /// An animation of no frames.
    #[error("an animation needs at least one frame ({} not written)", .path.display())]
    NoFrames {
        /// The file.
        path: PathBuf,
    },
    /// A figure's file named with an extension it cannot be written as.
    #[error("{}: a figure is written as .png or .svg (by the extension), not {}; e.g. -o fig.png or -o fig.svg", .path.display(), .extension.as_ref().map_or("a name without an extension".to_string(), |e| format!(".{e}")))]
    Format {
        /// The file.
        path: PathBuf,
        /// Its extension, if it has one.
        extension: Option<String>,
    },
    /// A cell of a search's evaluations file that is not a number where one belongs.
    #[error("{} line {line}: {column} is {cell:?}, expected a number", .file.display())]
    NotANumber {
        /// The evaluations file.
        file: PathBuf,
        /// The line (1-based).
        line: u64,
        /// The column.
        column: String,
        /// The cell.
        cell: String,
    },
    /// The drawing failed: the backend's words.
    #[error("cannot draw {}: {message}", .path.display())]
    Drawing {
        /// The figure's file.
        path: PathBuf,
        /// The backend's words.
        message: String,
    },
}

impl PlotError {
    pub(crate) fn drawing(path: &std::path::Path, e: impl std::fmt::Display) -> PlotError {
        PlotError::Drawing {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    /// The folder `dir` could not be made.
    pub(crate) fn folder(dir: &std::path::Path, source: std::io::Error) -> PlotError {
        PlotError::Folder {
            dir: dir.to_path_buf(),
            source,
        }
    }
}
