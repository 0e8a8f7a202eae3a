//! A results CSV: streamed to its file (or stdout) as rows finish, so that a kill leaves
//! whole rows in order and at most a torn last line, which `--resume` cuts off; or, for a
//! [`Durability::Whole`] file, written under a temporary name and renamed onto its own.

use super::{holds_something, resumable, Durability, Layout, Out, Policy, Sink};
use crate::output::batch::RowBatch;
use crate::output::csv::FileTag;
use crate::output::damage::{damaged, Damage};
use crate::output::error::{IoContext, OutputError, Refusal, Result, ResultsContext};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// A CSV being written.
pub(super) struct CsvOut {
    w: Box<dyn Write + Send>,
    /// The file (none for stdout).
    path: Option<PathBuf>,
    /// The header line, for a whole file assembled at the end.
    header: String,
    /// For a whole file: the body written so far (rows and records), assembled behind the
    /// identity line and the header at the end.
    body: Option<PathBuf>,
    /// For a resumed file: where each row it held starts, and where its whole lines end.
    offsets: Vec<u64>,
    /// The header was not there: write the identity line and the header before the rows.
    needs_head: bool,
}

impl CsvOut {
    /// CSV on stdout, its identity line and header written.
    pub(super) fn stdout(layout: &Layout) -> Result<CsvOut> {
        let mut out = std::io::stdout();
        out.write_all(layout.tag.line().as_bytes())
            .and_then(|_| out.write_all(layout.header_line().as_bytes()))
            .io(|| "writing the output".to_string())?;
        Ok(CsvOut {
            w: Box::new(out),
            path: None,
            header: layout.header_line(),
            body: None,
            offsets: Vec::new(),
            needs_head: false,
        })
    }

    fn label(&self) -> String {
        self.path
            .as_ref()
            .map_or("the output".to_string(), |p| p.display().to_string())
    }

    /// Starts this session after the first `keep` rows (dropping the rest), the identity line
    /// marked with a mix of makers where `marked`, then the run record.
    pub(super) fn begin(
        &mut self,
        keep: u64,
        marked: Option<&FileTag>,
        record: Option<&str>,
    ) -> Result<()> {
        if let Some(path) = self.path.clone().filter(|_| !self.offsets.is_empty()) {
            let at = self.offsets[(keep as usize).min(self.offsets.len() - 1)];
            let f = OpenOptions::new()
                .write(true)
                .open(&path)
                .io(|| format!("cannot open {}", path.display()))?;
            f.set_len(at)
                .io(|| format!("truncating {}", path.display()))?;
            drop(f);
            if let Some(m) = marked {
                rewrite_first_line(&path, &m.line())?;
            }
            self.w = Box::new(
                OpenOptions::new()
                    .append(true)
                    .open(&path)
                    .io(|| path.display().to_string())?,
            );
        }
        match record {
            Some(r) => self.write_pieces(&[format!("{}\n", super::trimmed(r))]),
            None => Ok(()),
        }
    }

    /// Appends the pieces (whole lines each), then flushes: a finished chunk is on disk before
    /// the next starts.
    pub(super) fn write_pieces<S: AsRef<str>>(&mut self, pieces: &[S]) -> Result<()> {
        let label = self.label();
        pieces
            .iter()
            .try_for_each(|s| self.w.write_all(s.as_ref().as_bytes()))
            .and_then(|_| self.w.flush())
            .io(|| format!("writing {label}"))
    }

    /// Appends typed rows, each cell as the CSV writes it.
    pub(super) fn write_batch(&mut self, batch: &RowBatch) -> Result<()> {
        let label = self.label();
        let mut cw = csv::WriterBuilder::new().from_writer(Vec::new());
        let mut cells = Vec::with_capacity(batch.columns.len());
        for i in 0..batch.len() {
            cells.clear();
            cells.extend(batch.columns.iter().map(|c| c.text(i)));
            cw.write_record(&cells)
                .results(|| format!("writing {label}"))?;
        }
        let text = cw.into_inner().results(|| format!("writing {label}"))?;
        self.w
            .write_all(&text)
            .and_then(|_| self.w.flush())
            .io(|| format!("writing {label}"))
    }

    /// Flushes; a whole file is assembled behind its identity line `tag` and renamed onto its
    /// name.
    pub(super) fn finish(mut self, tag: &str) -> Result<()> {
        self.stop()?;
        if let (Some(body), Some(path)) = (self.body.take(), self.path.clone()) {
            let tmp = suffixed(&path, ".tmp");
            let mut o = std::io::BufWriter::new(
                File::create(&tmp).io(|| format!("cannot create {}", tmp.display()))?,
            );
            let copied = o
                .write_all(format!("{tag}\n").as_bytes())
                .and_then(|_| o.write_all(self.header.as_bytes()))
                .and_then(|_| std::io::copy(&mut File::open(&body)?, &mut o).map(|_| ()))
                .and_then(|_| o.flush());
            drop(o);
            let _ = std::fs::remove_file(&body);
            if let Err(source) = copied {
                let _ = std::fs::remove_file(&tmp);
                return Err(OutputError::io(
                    format!("writing {}", tmp.display()),
                    source,
                ));
            }
            std::fs::rename(&tmp, &path).io(|| format!("renaming onto {}", path.display()))?;
        }
        Ok(())
    }

    /// Flushes what is written.
    pub(super) fn stop(&mut self) -> Result<()> {
        let label = self.label();
        self.w.flush().io(|| format!("writing {label}"))
    }
}

impl Drop for CsvOut {
    fn drop(&mut self) {
        // A whole file not finished leaves nothing behind.
        if let Some(body) = self.body.take() {
            self.w = Box::new(std::io::sink());
            let _ = std::fs::remove_file(body);
        }
    }
}

/// `path` with `suffix` after its whole name.
pub(super) fn suffixed(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// Opens the CSV `path` under `policy` (see [`Sink::open`]).
pub(super) fn open(path: &Path, layout: Layout, policy: Policy) -> Result<Sink> {
    let there = holds_something(path);
    if there && !policy.resume && !policy.force {
        return Err(Refusal::Exists {
            path: path.to_path_buf(),
            resumable: layout.durability == Durability::Resumable,
        }
        .into());
    }
    let header = layout.header_line();
    let mut sink = Sink {
        comments: vec![super::trimmed(&layout.tag.line())],
        layout,
        out: Out::Memory(RowBatch::new(&[])),
        done: 0,
        written: 0,
        found: None,
        restored: None,
        begun: false,
    };
    let mut out = CsvOut {
        w: Box::new(std::io::sink()),
        path: Some(path.to_path_buf()),
        header: header.clone(),
        body: None,
        offsets: Vec::new(),
        needs_head: true,
    };
    if sink.layout.durability == Durability::Whole {
        let body = suffixed(path, ".body.tmp");
        out.w = Box::new(std::io::BufWriter::new(
            File::create(&body).io(|| format!("cannot create {}", body.display()))?,
        ));
        out.body = Some(body);
        out.needs_head = false;
    } else if policy.resume && there {
        let scan = scan(path, &sink.layout, &header, policy.allow_mixed)?;
        sink.done = scan.next - sink.layout.tag.start;
        sink.found = scan.found;
        sink.restored = scan.restored;
        if !scan.comments.is_empty() {
            sink.comments = scan.comments;
        }
        out.offsets = scan.offsets;
        out.needs_head = scan.offsets_empty_file;
    }
    if out.needs_head {
        let mut f = File::create(path).io(|| format!("cannot create {}", path.display()))?;
        f.write_all(sink.layout.tag.line().as_bytes())
            .and_then(|_| f.write_all(header.as_bytes()))
            .io(|| path.display().to_string())?;
        out.w = Box::new(f);
        out.offsets.clear();
    } else if out.body.is_none() {
        // Resumed: appended to after `begin` cuts it to the rows it keeps.
        out.w = Box::new(
            OpenOptions::new()
                .append(true)
                .open(path)
                .io(|| path.display().to_string())?,
        );
    }
    sink.out = Out::Csv(out);
    Ok(sink)
}

/// What `--resume` finds in a CSV.
struct Scan {
    /// The next row to compute.
    next: u64,
    /// The file's identity.
    found: Option<FileTag>,
    /// Where each row starts, and where the whole lines end (the last entry).
    offsets: Vec<u64>,
    /// The file held no header: it starts over.
    offsets_empty_file: bool,
    /// The rows, typed, where the layout asks for them.
    restored: Option<RowBatch>,
    /// Its comment lines: the identity line, the run records.
    comments: Vec<String>,
}

/// Checks an existing CSV for `--resume`: the same sweep and block, the same maker (unless
/// `allow_mixed`), the same columns, every row in order. Cuts off a torn last line.
fn scan(path: &Path, layout: &Layout, header: &str, allow_mixed: bool) -> Result<Scan> {
    let label = path.display();
    crate::output::damage::check_results_file(path).map_err(|e| e.context("--resume"))?;
    let f = OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)
        .io(|| format!("--resume: cannot open {label}"))?;
    let mut reader = BufReader::new(&f);
    let mut line = String::new();
    let mut good_len: u64 = 0;
    let mut expect_row = layout.tag.start;
    let mut n_line = 0;
    let mut found = None;
    let mut offsets = Vec::new();
    let mut rows = layout.restore.then(String::new);
    let mut comments = Vec::new();
    loop {
        line.clear();
        let n = reader
            .read_line(&mut line)
            .io(|| format!("--resume: reading {label}"))?;
        if n == 0 || !line.ends_with('\n') {
            break; // the end, or a torn last line that the next write replaces
        }
        n_line += 1;
        match n_line {
            1 => {
                let c = layout.contents;
                found = Some(resumable(&layout.tag, &line, path, c, allow_mixed)?);
                comments.push(super::trimmed(&line));
            }
            2 => {
                if line != header {
                    return Err(Refusal::OtherColumns {
                        path: path.to_path_buf(),
                        contents: layout.contents,
                    }
                    .into());
                }
            }
            _ if line.starts_with('#') => comments.push(super::trimmed(&line)),
            _ => {
                let row: u64 = line
                    .split(',')
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or_else(|| {
                        let bad = Damage::NoRowNumber { line: n_line };
                        damaged(path, bad).context("--resume")
                    })?;
                if row != expect_row {
                    return Err(Refusal::OutOfPlace {
                        path: path.to_path_buf(),
                        line: Some(n_line),
                        found: row,
                        expected: expect_row,
                    }
                    .into());
                }
                offsets.push(good_len);
                if let Some(r) = rows.as_mut() {
                    r.push_str(&line);
                }
                expect_row += 1;
            }
        }
        good_len += n as u64;
    }
    drop(reader);
    if n_line < 2 {
        // Not even a header: it holds no row, and starts over.
        return Ok(Scan {
            next: layout.tag.start,
            found: None,
            offsets: Vec::new(),
            offsets_empty_file: true,
            restored: layout.restore.then(|| RowBatch::new(&layout.schema)),
            comments: Vec::new(),
        });
    }
    f.set_len(good_len)
        .io(|| format!("--resume: truncating {label}"))?;
    offsets.push(good_len);
    let restored = match rows {
        Some(text) => Some(
            crate::output::results::parse_lines(&text, &layout.schema)
                .map_err(|e| e.context("--resume"))?,
        ),
        None => None,
    };
    Ok(Scan {
        next: expect_row,
        found,
        offsets,
        offsets_empty_file: false,
        restored,
        comments,
    })
}

/// Replaces the first line of `path` (through a temporary file and a rename, so that a crash
/// leaves the old file or the new one).
fn rewrite_first_line(path: &Path, first: &str) -> Result<()> {
    let label = path.display();
    let tmp = suffixed(path, ".rewrite.tmp");
    let mut r = BufReader::new(File::open(path).io(|| label.to_string())?);
    let mut old = String::new();
    r.read_line(&mut old).io(|| label.to_string())?;
    let mut w = std::io::BufWriter::new(
        File::create(&tmp).io(|| format!("cannot create {}", tmp.display()))?,
    );
    w.write_all(first.as_bytes())
        .and_then(|_| std::io::copy(&mut r, &mut w).map(|_| ()))
        .and_then(|_| w.flush())
        .io(|| tmp.display().to_string())?;
    drop(w);
    std::fs::rename(&tmp, path).io(|| label.to_string())
}
