//! Joining shard outputs back into one file in row order.

use super::csv::FileTag;
use super::damage::{check_results_file, damaged, Damage};
use super::error::{IoContext, OutputError, Result};
use super::provenance::describe_differences;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// How `merge` may bend its rules.
#[derive(Clone, Copy, Debug, Default)]
pub struct MergeOptions {
    /// Merge although rows are missing; the output's first line lists the rows it holds.
    pub allow_gaps: bool,
    /// Merge files of different versions, engines or precisions; the output records it.
    pub allow_mixed: bool,
    /// Overwrite an existing non-empty output.
    pub force: bool,
}

/// `a..b,c..d`: the row ranges in `rows` (sorted, distinct).
fn ranges(rows: &[(u64, u64)]) -> String {
    if rows.is_empty() {
        return "none".into();
    }
    rows.iter()
        .map(|(a, b)| format!("{a}..{b}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Merges shard files into `out`. Refuses files of different sweeps, different columns or
/// different makers (unless `allow_mixed`), overlapping rows, missing rows unless
/// `allow_gaps`, and an existing output unless `force`. Run records (`# run` lines) are kept
/// before the rows they made. Returns the number of rows written.
///
/// Inputs and output may be CSV or Parquet (by extension): Parquet inputs are read through a
/// temporary CSV beside the output, a Parquet output is merged into its CSV sidecar and then
/// converted.
pub fn merge(inputs: &[PathBuf], out: &Path, opts: MergeOptions) -> Result<u64> {
    use super::results::{csv_to_parquet, is_parquet, parquet_to_csv, sidecar};
    if !opts.force && out.metadata().map(|m| m.len() > 0).unwrap_or(false) {
        return Err(OutputError::Refused(format!(
            "merge: {} already exists and is not empty; it is left untouched. Pass --force to overwrite it",
            out.display()
        )));
    }
    let mut temps: Vec<(PathBuf, PathBuf)> = Vec::new();
    let mut csv_inputs = Vec::new();
    let cleanup = |temps: &[(PathBuf, PathBuf)]| {
        for (t, _) in temps {
            let _ = std::fs::remove_file(t);
        }
    };
    for (k, p) in inputs.iter().enumerate() {
        if is_parquet(p) {
            let mut t = out.as_os_str().to_owned();
            t.push(format!(".input{k}.partial.csv"));
            let t = PathBuf::from(t);
            if let Err(e) = parquet_to_csv(p, &t) {
                temps.push((t, p.clone()));
                cleanup(&temps);
                return Err(e.context("merge"));
            }
            temps.push((t.clone(), p.clone()));
            csv_inputs.push(t);
        } else {
            csv_inputs.push(p.clone());
        }
    }
    let target = if is_parquet(out) {
        sidecar(out)
    } else {
        out.to_path_buf()
    };
    let result = merge_csv(
        &csv_inputs,
        &target,
        MergeOptions {
            force: true,
            ..opts
        },
    )
    .and_then(|n| {
        if is_parquet(out) {
            csv_to_parquet(&target, out)?;
            std::fs::remove_file(&target).io(|| format!("merge: {}", target.display()))?;
        }
        Ok(n)
    });
    cleanup(&temps);
    // Errors name the files the user gave.
    result.map_err(|e| {
        e.map_text(|mut m| {
            for (t, p) in &temps {
                m = m.replace(&t.display().to_string(), &p.display().to_string());
            }
            m
        })
    })
}

/// One input, as its first lines describe it.
struct Part {
    path: PathBuf,
    tag: FileTag,
    header: String,
    first_row: Option<u64>,
}

/// The rows copied into the body so far.
#[derive(Default)]
struct Rows {
    /// The row the next one must be (one past the last copied).
    expect: u64,
    /// How many rows were copied.
    written: u64,
    /// The row ranges copied, `a..b` each, in order.
    held: Vec<(u64, u64)>,
}

/// Undoes a merge that failed part-way: removes its temporary files and passes the error on.
type Discard<'a> = &'a dyn Fn(OutputError) -> OutputError;

fn merge_csv(inputs: &[PathBuf], out: &Path, opts: MergeOptions) -> Result<u64> {
    let allow_gaps = opts.allow_gaps;
    if inputs.is_empty() {
        return Err(OutputError::Invalid("merge: no input files".into()));
    }
    if !opts.force && out.metadata().map(|m| m.len() > 0).unwrap_or(false) {
        return Err(OutputError::Refused(format!(
            "merge: {} already exists and is not empty; it is left untouched. Pass --force to overwrite it",
            out.display()
        )));
    }
    let mut parts = inputs.iter().map(read_part).collect::<Result<Vec<_>>>()?;
    check_same_sweep(&parts)?;
    let mixed = mixed_makers(&parts, opts.allow_mixed)?;
    let base = &parts[0];
    let maker = base.tag.maker.clone();
    let (name, hash, total, header) = (
        base.tag.name.clone(),
        base.tag.hash.clone(),
        base.tag.total,
        base.header.clone(),
    );
    parts.sort_by_key(|p| (p.first_row.unwrap_or(p.tag.start), p.tag.start));
    // The body first: the first line says which rows it holds, known at the end.
    let tmp = out.with_extension("csv.partial");
    let body = out.with_extension("csv.body.partial");
    let discard = |e: OutputError| -> OutputError {
        let _ = std::fs::remove_file(&tmp);
        let _ = std::fs::remove_file(&body);
        e
    };
    let rows = write_body(&parts, &body, total, allow_gaps, &discard)?;
    let tag = FileTag {
        name,
        hash,
        total,
        start: 0,
        end: total,
        maker,
        mixed: (!mixed.is_empty()).then(|| mixed.join(",")),
    };
    let first = identity_line(&tag, &rows.held);
    assemble(&tmp, &body, &first, &header, &discard)?;
    std::fs::rename(&tmp, out).io(|| format!("merge: {}", out.display()))?;
    Ok(rows.written)
}

/// Reads an input's identity line, header and first row: what decides whether it may join
/// the others, and where.
fn read_part(p: &PathBuf) -> Result<Part> {
    let label = p.display();
    let merge = |e: OutputError| e.context("merge");
    check_results_file(p).map_err(merge)?;
    let f = File::open(p).map_err(|e| merge(damaged(p, Damage::Unopenable(e))))?;
    let mut r = BufReader::new(f);
    let mut tag_line = String::new();
    let mut header = String::new();
    r.read_line(&mut tag_line)
        .io(|| format!("merge: {label}"))?;
    r.read_line(&mut header).io(|| format!("merge: {label}"))?;
    let tag = FileTag::parse(&tag_line).ok_or_else(|| {
        merge(damaged(
            p,
            Damage::NoIdentity {
                found: tag_line.clone(),
            },
        ))
    })?;
    if header.trim().is_empty() || header.starts_with('#') {
        return Err(merge(damaged(p, Damage::NoHeader)));
    }
    let mut first = String::new();
    loop {
        first.clear();
        let n = r.read_line(&mut first).io(|| format!("merge: {label}"))?;
        if n == 0 || !first.starts_with('#') {
            break;
        }
    }
    let first_row = first.split(',').next().and_then(|s| s.trim().parse().ok());
    Ok(Part {
        path: p.clone(),
        tag,
        header,
        first_row,
    })
}

/// Refuses inputs of different sweeps or different columns: their rows are not one table.
fn check_same_sweep(parts: &[Part]) -> Result<()> {
    let base = &parts[0];
    for p in &parts[1..] {
        if p.tag.hash != base.tag.hash || p.tag.total != base.tag.total {
            return Err(OutputError::Refused(format!(
                "merge: {} and {} come from different sweeps (sha256 {} vs {})",
                base.path.display(),
                p.path.display(),
                &base.tag.hash[..12.min(base.tag.hash.len())],
                &p.tag.hash[..12.min(p.tag.hash.len())]
            )));
        }
        if p.header != base.header {
            return Err(OutputError::Refused(format!(
                "merge: {} and {} have different columns",
                base.path.display(),
                p.path.display()
            )));
        }
    }
    Ok(())
}

/// The output's `mixed=` items: the inputs' own and where their makers differ from the
/// first's. Refuses a difference unless `allow_mixed`.
fn mixed_makers(parts: &[Part], allow_mixed: bool) -> Result<Vec<String>> {
    let base = &parts[0];
    let mut mixed: Vec<String> = Vec::new();
    for p in parts {
        if let Some(m) = &p.tag.mixed {
            mixed.extend(m.split(',').map(String::from));
        }
        let d = base.tag.maker.differences(&p.tag.maker);
        if !d.is_empty() && !allow_mixed {
            return Err(OutputError::Refused(format!(
                "merge: {} and {} were made by a different {}; their rows would mix. Pass --allow-mixed to merge them anyway (the output records it)",
                base.path.display(),
                p.path.display(),
                describe_differences(&d)
            )));
        }
        for (n, a, b) in d {
            let f = format!("{n}:{a}+{b}");
            if !mixed.contains(&f) {
                mixed.push(f);
            }
        }
    }
    Ok(mixed)
}

/// Copies the inputs' records and rows, in order, into `body`: the output less its first two
/// lines, which wait for the rows it holds to be known.
fn write_body(
    parts: &[Part],
    body: &Path,
    total: u64,
    allow_gaps: bool,
    discard: Discard,
) -> Result<Rows> {
    let mut w = std::io::BufWriter::new(
        File::create(body).io(|| format!("merge: cannot create {}", body.display()))?,
    );
    let mut rows = Rows::default();
    for p in parts {
        copy_part(p, &mut w, body, &mut rows, allow_gaps, discard)?;
    }
    let expect = rows.expect;
    if expect < total && !allow_gaps {
        return Err(discard(OutputError::Refused(format!(
            "merge: rows {expect}..{total} are missing; pass --allow-gaps to merge anyway"
        ))));
    }
    w.flush()
        .io(|| format!("merge: writing {}", body.display()))?;
    drop(w);
    Ok(rows)
}

/// The cells of one CSV line: its commas outside quotes, plus one.
fn cells(line: &str) -> usize {
    let mut quoted = false;
    let mut n = 1;
    for b in line.trim_end_matches(['\n', '\r']).bytes() {
        match b {
            b'"' => quoted = !quoted,
            b',' if !quoted => n += 1,
            _ => {}
        }
    }
    n
}

/// Copies one input past its first two lines into the body, refusing torn lines, rows seen
/// before and (unless `allow_gaps`) rows skipped.
fn copy_part(
    p: &Part,
    w: &mut impl Write,
    body: &Path,
    rows: &mut Rows,
    allow_gaps: bool,
    discard: Discard,
) -> Result<()> {
    let label = p.path.display();
    let mut r = BufReader::new(File::open(&p.path).io(|| format!("merge: cannot open {label}"))?);
    let mut line = String::new();
    let mut n_line = 0;
    let want = cells(&p.header);
    loop {
        line.clear();
        if r.read_line(&mut line).io(|| format!("merge: {label}"))? == 0 {
            break;
        }
        n_line += 1;
        if n_line <= 2 {
            continue;
        }
        if line.starts_with('#') && line.ends_with('\n') {
            // A run record: it stays before the rows it made.
            w.write_all(line.as_bytes())
                .io(|| format!("merge: writing {}", body.display()))?;
            continue;
        }
        if !line.ends_with('\n') {
            let torn = Damage::Torn {
                line: n_line,
                cells: cells(&line),
                want,
            };
            return Err(discard(damaged(&p.path, torn).context("merge")));
        }
        let got = cells(&line);
        if got != want {
            let bad = Damage::Ragged {
                line: n_line,
                cells: got,
                want,
            };
            return Err(discard(damaged(&p.path, bad).context("merge")));
        }
        let row: u64 = match line.split(',').next().and_then(|s| s.parse().ok()) {
            Some(r) => r,
            None => {
                let bad = Damage::NoRowNumber { line: n_line };
                return Err(discard(damaged(&p.path, bad).context("merge")));
            }
        };
        rows.admit(row, &p.path, allow_gaps).map_err(discard)?;
        w.write_all(line.as_bytes())
            .io(|| format!("merge: writing {}", body.display()))?;
        rows.written += 1;
    }
    Ok(())
}

impl Rows {
    /// Records `row` as copied from `path`, where it may come next: not seen before, and
    /// (unless `allow_gaps`) with no row skipped.
    fn admit(&mut self, row: u64, path: &Path, allow_gaps: bool) -> Result<()> {
        let expect = self.expect;
        if row < expect {
            return Err(OutputError::Refused(format!(
                "merge: row {row} appears twice (again in {})",
                path.display()
            )));
        }
        if row > expect && !allow_gaps {
            return Err(OutputError::Refused(format!(
                "merge: rows {expect}..{row} are missing (before {}); pass --allow-gaps to merge anyway",
                path.display()
            )));
        }
        match self.held.last_mut() {
            Some((_, b)) if *b == row => *b = row + 1,
            _ => self.held.push((row, row + 1)),
        }
        self.expect = row + 1;
        Ok(())
    }
}

/// The output's identity line: the sweep's, with the rows it holds where some are missing.
fn identity_line(tag: &FileTag, held: &[(u64, u64)]) -> String {
    let total = tag.total;
    let complete = total == 0 || held == [(0, total)];
    let mut first = tag.line();
    if !complete {
        // A merge with gaps says which rows it holds.
        first.pop();
        first.push_str(&format!(" holds={}\n", ranges(held)));
    }
    first
}

/// Writes the output whole into `tmp`: the identity line and header, then the body, which it
/// removes.
fn assemble(tmp: &Path, body: &Path, first: &str, header: &str, discard: Discard) -> Result<()> {
    let mut o = std::io::BufWriter::new(
        File::create(tmp).io(|| format!("merge: cannot create {}", tmp.display()))?,
    );
    let copied = o
        .write_all(first.as_bytes())
        .and_then(|_| o.write_all(header.as_bytes()))
        .and_then(|_| std::io::copy(&mut File::open(body)?, &mut o).map(|_| ()))
        .and_then(|_| o.flush());
    drop(o);
    let _ = std::fs::remove_file(body);
    if let Err(source) = copied {
        return Err(discard(OutputError::Io {
            what: format!("merge: writing {}", tmp.display()),
            source,
        }));
    }
    Ok(())
}
