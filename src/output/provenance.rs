//! What made an output: the build, the engine and the run, written into every results file and
//! trace so that results are never mixed or misread silently.
//!
//! Two kinds of facts, on two kinds of comment lines:
//! - what must be equal for rows to belong in one file (sweep, block, syncsweep version and
//!   commit, engine, precision) is the identity line [`super::csv::FileTag`], the first line;
//! - what may differ between runs of the same rows (start time, command line, threads, adapter,
//!   CPU vectors) is a `# run ...` line ([`RunRecord`]) written before the rows that run wrote:
//!   a resumed file holds one per session, a merged file those of every shard, in row order.

use crate::engine::Engine;
use std::fmt::Write as _;

/// How a results file's identity line starts.
pub(crate) const IDENTITY: &str = "# syncsweep ";
/// How a trace's identity line starts.
pub(crate) const TRACE_IDENTITY: &str = "# syncsweep trace ";

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The git commit the binary was built from (`-dirty` if tracked files differed), or
/// `unknown`.
pub const COMMIT: &str = env!("SYNCSWEEP_GIT_COMMIT");

/// The engine facts of an output's identity: rows of different makers do not mix silently.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Maker {
    /// syncsweep version.
    pub version: String,
    /// Git commit of the build.
    pub commit: String,
    /// `cpu` or `gpu`.
    pub engine: String,
    /// `f64` or `f32`.
    pub precision: String,
}

impl Maker {
    /// `syncsweep 0.1.0 (commit abc1234), engine cpu, precision f64`: what a figure's foot says
    /// made its data.
    pub fn describe(&self) -> String {
        format!(
            "syncsweep {} (commit {}), engine {}, precision {}",
            self.version, self.commit, self.engine, self.precision
        )
    }

    /// This build, running `engine` at `precision`.
    pub(crate) fn this_build(engine: &str, precision: &str) -> Self {
        Maker {
            version: VERSION.into(),
            commit: COMMIT.into(),
            engine: engine.into(),
            precision: precision.into(),
        }
    }

    /// The fields (name, this value, other value) where `self` and `other` differ.
    pub fn differences(&self, other: &Maker) -> Vec<(&'static str, String, String)> {
        let mut d = Vec::new();
        for (name, a, b) in [
            ("version", &self.version, &other.version),
            ("commit", &self.commit, &other.commit),
            ("engine", &self.engine, &other.engine),
            ("precision", &self.precision, &other.precision),
        ] {
            if a != b {
                d.push((name, a.clone(), b.clone()));
            }
        }
        d
    }
}

/// Describes differences for an error or a `mixed=` field: `engine (cpu vs gpu), ...`.
pub(crate) fn describe_differences(d: &[(&'static str, String, String)]) -> String {
    d.iter()
        .map(|(n, a, b)| format!("{n} ({a} vs {b})"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The run-specific facts of one session that wrote rows.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunRecord {
    /// UTC start time, ISO 8601.
    pub started: String,
    /// `cpu` or `gpu`.
    pub engine: String,
    /// `f64` or `f32`.
    pub precision: String,
    /// CPU vector instructions and width (`avx512x8`), or `-` for the GPU engine.
    pub vectors: String,
    /// CPU threads.
    pub threads: usize,
    /// GPU adapter name, or `-`.
    pub adapter: String,
    /// GPU driver, or `-`.
    pub driver: String,
    /// The sweep file as given.
    pub sweep_file: String,
    /// First and one-past-last row this session set out to write.
    pub rows: (u64, u64),
    /// The command line.
    pub command: String,
}

/// Quotes a value that holds spaces, quotes or `=` (adapter names, paths, command lines);
/// line breaks are escaped (`\n`), so that a record stays one line of the file.
fn quoted(v: &str) -> String {
    if v.is_empty() || v.contains([' ', '"', '=', '\t', '\n', '\r']) {
        let escaped = v
            .replace('\\', "\\\\")
            .replace('"', "\\\"")
            .replace('\n', "\\n")
            .replace('\r', "\\r");
        format!("\"{escaped}\"")
    } else {
        v.to_string()
    }
}

impl RunRecord {
    /// The comment line, with its newline.
    pub fn line(&self) -> String {
        let mut s = String::from("# run");
        let _ = write!(
            s,
            " started={} syncsweep={} commit={} engine={} precision={} vectors={} threads={} adapter={} driver={} sweep_file={} rows={}..{} command={}",
            self.started,
            VERSION,
            COMMIT,
            self.engine,
            self.precision,
            quoted(&self.vectors),
            self.threads,
            quoted(&self.adapter),
            quoted(&self.driver),
            quoted(&self.sweep_file),
            self.rows.0,
            self.rows.1,
            quoted(&self.command)
        );
        s.push('\n');
        s
    }
}

/// The record a search's evaluations file ends with once its search finished
/// (`# run finished=TIME`, with its newline): the file of an interrupted search has none, so
/// `merge` can tell the two apart (an interrupted file holds fewer generations, and rows
/// alone cannot say so).
pub fn finished_record() -> String {
    format!("# run finished={}\n", utc_now())
}

/// Whether `line` is a [`finished_record`].
pub fn is_finished_record(line: &str) -> bool {
    line.trim_end().starts_with("# run finished=")
}

/// The command line of this process, shell-quoted where needed.
pub(crate) fn command_line() -> String {
    std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || "'\"$\\".contains(c)) {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Now, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub(crate) fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    utc_from_unix(secs)
}

/// `secs` after 1970-01-01T00:00:00Z as ISO 8601 (Howard Hinnant's civil-from-days).
pub(crate) fn utc_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// The `key=value` fields of a comment line's body (an identity line or a run record without
/// its `# syncsweep ` or `# run ` start), values in double quotes read as [`quoted`] writes
/// them (spaces kept, `\\`, `\"`, `\n` and `\r` escaped); a word without `=` is left out.
pub fn fields(body: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut chars = body.chars().peekable();
    loop {
        while chars.peek() == Some(&' ') {
            chars.next();
        }
        if chars.peek().is_none() {
            return out;
        }
        let mut key = String::new();
        while let Some(&c) = chars.peek() {
            if c == '=' || c == ' ' {
                break;
            }
            key.push(c);
            chars.next();
        }
        if chars.next() != Some('=') {
            continue; // a word without a value
        }
        let mut value = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            while let Some(c) = chars.next() {
                match c {
                    '"' => break,
                    '\\' => match chars.next() {
                        Some('n') => value.push('\n'),
                        Some('r') => value.push('\r'),
                        Some(e) => value.push(e),
                        None => {}
                    },
                    c => value.push(c),
                }
            }
        } else {
            while let Some(&c) = chars.peek() {
                if c == ' ' {
                    break;
                }
                value.push(c);
                chars.next();
            }
        }
        out.push((key, value));
    }
}

/// What kind of comment line a results file or trace holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommentKind {
    /// A results file's identity line (`# syncsweep ...`).
    Identity,
    /// A trace's identity line (`# syncsweep trace ...`).
    Trace,
    /// A run record (`# run ...`).
    Run,
}

/// A comment line's kind and fields ([`fields`]); `None` for a line of no known kind.
pub fn comment(line: &str) -> Option<(CommentKind, Vec<(String, String)>)> {
    let line = line.trim_end();
    let (kind, body) = if let Some(b) = line.strip_prefix(TRACE_IDENTITY) {
        (CommentKind::Trace, b)
    } else if let Some(b) = line.strip_prefix(IDENTITY) {
        (CommentKind::Identity, b)
    } else if let Some(b) = line.strip_prefix("# run ") {
        (CommentKind::Run, b)
    } else {
        return None;
    };
    Some((kind, fields(body)))
}

/// What an engine tells an output about itself (written here, not in the engine, so that
/// engines know nothing of outputs).
impl Engine {
    /// What made its rows, for an output's identity line.
    pub fn maker(&self) -> Maker {
        Maker::this_build(self.name(), self.precision())
    }

    /// The run record of a session writing rows `rows` of `sweep_file` on this engine.
    pub fn run_record(&self, sweep_file: &str, rows: (u64, u64)) -> RunRecord {
        let (vectors, adapter, driver) = match self {
            Engine::Cpu { isa, .. } => (
                format!("{}x{}", isa.name(), isa.lanes()),
                "-".to_string(),
                "-".to_string(),
            ),
            Engine::Gpu { engine, .. } => {
                let r = engine.adapter_report();
                ("-".to_string(), r.name, r.driver)
            }
        };
        RunRecord {
            started: utc_now(),
            engine: self.name().into(),
            precision: self.precision().into(),
            vectors,
            threads: self.threads(),
            adapter,
            driver,
            sweep_file: sweep_file.into(),
            rows,
            command: command_line(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates_match_known_instants() {
        assert_eq!(utc_from_unix(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_from_unix(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_from_unix(1_797_428_645), "2026-12-16T13:44:05Z");
    }

    #[test]
    fn a_command_with_line_breaks_stays_one_line() {
        assert_eq!(quoted("plain"), "plain");
        assert_eq!(quoted("a b"), "\"a b\"");
        assert_eq!(quoted("python -c \"x\ny\""), "\"python -c \\\"x\\ny\\\"\"");
        assert!(!quoted("a\r\nb").contains(['\n', '\r']));
    }

    #[test]
    fn a_run_record_reads_back_to_its_fields() {
        let r = RunRecord {
            started: "2026-12-16T13:44:05Z".into(),
            engine: "gpu".into(),
            precision: "f32".into(),
            vectors: "-".into(),
            threads: 8,
            adapter: "NVIDIA H100 \"SXM\"".into(),
            driver: "a=b".into(),
            sweep_file: "my sweeps/x.toml".into(),
            rows: (3, 9),
            command: "syncsweep run 'x y.toml'\nz".into(),
        };
        let (kind, f) = comment(&r.line()).unwrap();
        assert_eq!(kind, CommentKind::Run);
        let get = |k: &str| f.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        assert_eq!(get("adapter"), Some("NVIDIA H100 \"SXM\""));
        assert_eq!(get("driver"), Some("a=b"));
        assert_eq!(get("sweep_file"), Some("my sweeps/x.toml"));
        assert_eq!(get("rows"), Some("3..9"));
        assert_eq!(get("command"), Some("syncsweep run 'x y.toml'\nz"));
        assert_eq!(get("threads"), Some("8"));
        assert_eq!(comment("# other"), None);
    }

    #[test]
    fn differences_name_each_field() {
        let a = Maker::this_build("cpu", "f64");
        let b = Maker::this_build("gpu", "f32");
        let d = a.differences(&b);
        assert_eq!(
            describe_differences(&d),
            "engine (cpu vs gpu), precision (f64 vs f32)"
        );
        assert!(a.differences(&a.clone()).is_empty());
    }
}
