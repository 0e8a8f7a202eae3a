//! A search's evaluations file: the identity line, the header, a run record per session, then
//! one row per evaluation (candidate and draw), a generation at a time. It is also the
//! search's checkpoint: `--resume` reads the finished rows back, and the search replays its
//! generations from them (no state file).

use super::Dimension;
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::output::csv::FileTag;
use crate::output::error::IoContext;
use crate::output::results::{csv_to_parquet, is_parquet, sidecar};
use crate::output::schema::SEARCH_COLUMNS;
use crate::physics::metrics::METRIC_COLUMNS;
use crate::sweep::Sweep;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// What a finished row says of its candidate.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct DoneRow {
    pub(super) search: u64,
    pub(super) generation: u64,
    pub(super) candidate: u64,
    pub(super) draw: u64,
    pub(super) objective: Option<f64>,
    pub(super) violation: f64,
    pub(super) feasible: bool,
    /// The cells of the search keys, as written.
    pub(super) keys: Vec<String>,
}

/// The header line of `sweep`'s evaluations, with its newline.
pub(super) fn header_line(sweep: &Sweep) -> String {
    let mut cols = vec!["row".to_string()];
    cols.extend(sweep.columns());
    cols.extend(SEARCH_COLUMNS.iter().map(|(n, _)| n.to_string()));
    cols.extend(METRIC_COLUMNS.iter().map(|c| c.name.to_string()));
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(&cols).expect("in memory");
    String::from_utf8(w.into_inner().expect("in memory")).expect("utf8")
}

/// The identity line's tag: the search file by name and content; an evaluations file has no
/// row count fixed in advance (`rows=0 block=0..0`).
fn tag(sweep: &Sweep, engine: &Engine) -> FileTag {
    let mut t = FileTag::new(sweep, 0, 0, engine.maker());
    t.total = 0;
    t
}

/// The evaluations file being written.
pub(super) struct Evaluations {
    /// The file rows go to: the output, or the CSV sidecar of a Parquet output.
    work: PathBuf,
    /// The Parquet output the work file becomes at the end.
    parquet: Option<PathBuf>,
    /// The rows a resumed file already holds, in order.
    pub(super) done: Vec<DoneRow>,
    /// Where each done row's line starts, and where the last one ends.
    offsets: Vec<u64>,
    file: Option<File>,
    record: String,
}

impl Evaluations {
    /// Opens `out` for `sweep`'s evaluations: a new file, or with `resume` the rows of an
    /// earlier session of the same search and maker. Refuses to overwrite a file without
    /// `force`, or to continue one of another search or maker.
    pub(super) fn open(
        sweep: &Sweep,
        engine: &Engine,
        dims: &[Dimension],
        out: &Path,
        (resume, force, allow_mixed): (bool, bool, bool),
    ) -> Result<Evaluations> {
        let (work, parquet) = if is_parquet(out) {
            (sidecar(out), Some(out.to_path_buf()))
        } else {
            (out.to_path_buf(), None)
        };
        let nonempty = |p: &Path| p.metadata().map(|m| m.len() > 0).unwrap_or(false);
        if let Some(pq) = &parquet {
            if resume && !nonempty(&work) && nonempty(pq) {
                return Err(Error::Refused(format!(
                    "--resume: {} is a finished search (no sidecar {} to continue); run into a \
                     new file, or pass --force to search again",
                    pq.display(),
                    work.display()
                )));
            }
            if !resume && !force && nonempty(pq) {
                return Err(Error::Refused(format!(
                    "{} exists; pass --resume to continue its search or --force to overwrite it",
                    pq.display()
                )));
            }
        }
        if !resume && !force && nonempty(&work) {
            return Err(Error::Refused(format!(
                "{} exists; pass --resume to continue its search or --force to overwrite it",
                work.display()
            )));
        }
        let record = engine.run_record(&sweep.file, (0, 0)).line();
        let mut e = Evaluations {
            work,
            parquet,
            done: Vec::new(),
            offsets: Vec::new(),
            file: None,
            record,
        };
        let header = header_line(sweep);
        let tag = tag(sweep, engine);
        if resume && nonempty(&e.work) {
            e.read_back(&tag, &header, dims, allow_mixed)?;
        } else {
            let mut f =
                File::create(&e.work).io(|| format!("cannot create {}", e.work.display()))?;
            f.write_all(tag.line().as_bytes())
                .and_then(|_| f.write_all(header.as_bytes()))
                .io(|| format!("writing {}", e.work.display()))?;
            let len = (tag.line().len() + header.len()) as u64;
            e.offsets.push(len);
        }
        Ok(e)
    }

    /// Reads a resumed file's finished rows (a torn last line is left out).
    fn read_back(
        &mut self,
        tag: &FileTag,
        header: &str,
        dims: &[Dimension],
        allow_mixed: bool,
    ) -> Result<()> {
        let label = self.work.display().to_string();
        let f = File::open(&self.work).io(|| format!("--resume: cannot open {label}"))?;
        let mut r = BufReader::new(f);
        let mut line = String::new();
        let mut pos: u64 = 0;
        let mut n_line = 0;
        let mut cols: Vec<String> = Vec::new();
        loop {
            line.clear();
            let n = r
                .read_line(&mut line)
                .io(|| format!("--resume: reading {label}"))?;
            if n == 0 || !line.ends_with('\n') {
                break;
            }
            n_line += 1;
            match n_line {
                1 => {
                    let what = "an evaluations file of this search";
                    tag.resumable(&line, &label, what, allow_mixed)?;
                }
                2 => {
                    if line != header {
                        return Err(Error::Refused(format!(
                            "--resume: {label} has other columns than this search writes"
                        )));
                    }
                    cols = csv_cells(&line);
                }
                _ if line.starts_with('#') => {}
                _ => {
                    self.offsets.push(pos);
                    let row = parse_row(&cols, &csv_cells(&line), dims).ok_or_else(|| {
                        Error::Results(format!(
                            "--resume: {label}: line {n_line} is not an evaluation row"
                        ))
                    })?;
                    if row.0 != self.done.len() as u64 {
                        return Err(Error::Refused(format!(
                            "--resume: {label}: line {n_line} holds row {}, expected row {}",
                            row.0,
                            self.done.len()
                        )));
                    }
                    self.done.push(row.1);
                }
            }
            pos += n as u64;
        }
        if n_line < 2 {
            return Err(Error::Refused(format!(
                "--resume: {label} has no header; search into a new file or pass --force"
            )));
        }
        self.offsets.push(pos);
        Ok(())
    }

    /// Starts this session's rows at row `row` (the rows from it on are dropped: a
    /// generation that a kill cut short is evaluated again), after its run record.
    pub(super) fn begin(&mut self, row: usize) -> Result<()> {
        let label = self.work.display().to_string();
        let at = self.offsets[row.min(self.offsets.len() - 1)];
        let f = OpenOptions::new()
            .write(true)
            .open(&self.work)
            .io(|| format!("cannot open {label}"))?;
        f.set_len(at).io(|| format!("truncating {label}"))?;
        drop(f);
        let mut f = OpenOptions::new()
            .append(true)
            .open(&self.work)
            .io(|| format!("cannot open {label}"))?;
        f.write_all(self.record.as_bytes())
            .io(|| format!("writing {label}"))?;
        self.file = Some(f);
        self.done.truncate(row);
        Ok(())
    }

    /// Appends one generation's rows, whole.
    pub(super) fn write(&mut self, lines: &str) -> Result<()> {
        let label = self.work.display().to_string();
        let f = self.file.as_mut().expect("begin before write");
        f.write_all(lines.as_bytes())
            .and_then(|_| f.flush())
            .io(|| format!("writing {label}"))?;
        Ok(())
    }

    /// Closes the file; a Parquet output is written from its sidecar, which goes.
    pub(super) fn finish(self) -> Result<()> {
        drop(self.file);
        if let Some(pq) = &self.parquet {
            csv_to_parquet(&self.work, pq)?;
            std::fs::remove_file(&self.work)
                .io(|| format!("cannot remove {}", self.work.display()))?;
        }
        Ok(())
    }
}

/// The cells of one CSV line.
fn csv_cells(line: &str) -> Vec<String> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    r.records()
        .next()
        .and_then(|x| x.ok())
        .map(|rec| rec.iter().map(str::to_string).collect())
        .unwrap_or_default()
}

/// A row's number and what it says of its candidate.
fn parse_row(cols: &[String], cells: &[String], dims: &[Dimension]) -> Option<(u64, DoneRow)> {
    if cells.len() != cols.len() {
        return None;
    }
    let at = |name: &str| -> Option<&str> {
        cols.iter()
            .position(|c| c == name)
            .map(|i| cells[i].as_str())
    };
    let int = |name: &str| at(name)?.parse::<u64>().ok();
    let objective = match at("opt.objective")? {
        "" => None,
        s => Some(s.parse().ok()?),
    };
    Some((
        int("row")?,
        DoneRow {
            search: int("opt.search")?,
            generation: int("opt.generation")?,
            candidate: int("opt.candidate")?,
            draw: int("opt.draw")?,
            objective,
            violation: at("opt.violation")?.parse().ok()?,
            feasible: at("opt.feasible")?.parse().ok()?,
            keys: dims
                .iter()
                .map(|d| at(&d.name).map(str::to_string))
                .collect::<Option<_>>()?,
        },
    ))
}
