//! Results files in either format, CSV or Apache Parquet: the readers behind `merge`,
//! `summary`, `compare`, `plot` and the Python package.
//!
//! Every results file is written through [`super::sink`]: a CSV streams its rows, whose
//! complete lines survive a kill; a Parquet file writes row groups as they fill and each
//! finished chunk's rows to its journal ([`super::journal`], `out.parquet.partial.rows`),
//! which a killed run leaves for `--resume`.
//!
//! In Parquet ([`super::parquet`]) the columns are typed by their names, from the key
//! catalogue ([`super::schema`]): the same types in every file of a sweep, whatever the
//! cells hold. Empty cells are nulls. The identity line and the run records are the file's
//! key-value metadata `syncsweep.tag` and `syncsweep.runs`.

use super::batch::{cell_text, RowBatch};
use super::csv::FileTag;
use super::damage::{check_results_file, csv_damage, damaged, record_lines, torn_tail, Damage};
use super::error::{IoContext, OutputError, Result, ResultsContext};
use super::parquet::ROW_GROUP;
use super::schema::header_schema;
use parquet::file::reader::{FileReader, SerializedFileReader};
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;

pub use super::csv::is_parquet;

/// A results file in memory, cells as text (as the CSV has them).
pub struct Table {
    /// The identity line, if the file has one.
    pub tag: Option<FileTag>,
    /// The comment lines (identity, run records), with their `#`.
    pub comments: Vec<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
    /// The line of each row in the file (1-based; for Parquet, which has no lines, the row's
    /// place from 1), for messages.
    pub lines: Vec<u64>,
}

impl Table {
    /// Reads a results file, CSV or Parquet. A file that is not one (missing, a sweep file,
    /// empty, without a header, cut off, ...) is refused with the message every command
    /// gives for it ([`super::damage::damaged`]).
    pub fn read(path: &Path) -> Result<Table> {
        Table::read_columns(path, None)
    }

    /// [`Table::read`], keeping only the columns named in `keep` (in the file's order; a
    /// name the file lacks is left for [`Table::column`] to refuse), so that a reader of a
    /// few columns of a wide file does not hold every cell.
    pub fn read_columns(path: &Path, keep: Option<&[&str]>) -> Result<Table> {
        check_results_file(path)?;
        let mut t = Table {
            tag: None,
            comments: Vec::new(),
            header: Vec::new(),
            rows: Vec::new(),
            lines: Vec::new(),
        };
        let kept = |header: &[String]| -> Vec<usize> {
            (0..header.len())
                .filter(|&i| keep.is_none_or(|k| k.contains(&header[i].as_str())))
                .collect()
        };
        if is_parquet(path) {
            let r = ParquetRows::open(path)?;
            t.comments = r.comments.clone();
            let cols = kept(&r.header);
            t.header = cols.iter().map(|&i| r.header[i].clone()).collect();
            for row in r {
                let row = row?;
                t.rows.push(cols.iter().map(|&i| row[i].clone()).collect());
                t.lines.push(t.rows.len() as u64);
            }
        } else {
            let (mut r, header) = open_csv(path)?;
            let cols = kept(&header);
            t.header = cols.iter().map(|&i| header[i].clone()).collect();
            let want = header.len();
            let mut rec = csv::StringRecord::new();
            let mut last_cells = 0;
            while r
                .read_record(&mut rec)
                .map_err(|e| csv_damage(path, &e, want))?
            {
                t.rows
                    .push(cols.iter().map(|&i| rec[i].to_string()).collect());
                last_cells = rec.len();
            }
            // Each row's line, counted past the comment lines (which the reader's own count
            // puts at the start of the row after them).
            t.lines = record_lines(path).into_iter().skip(1).collect();
            t.lines.resize(t.rows.len(), 0);
            t.comments = comment_lines(path)?;
            // A syncsweep output ends every line: one that does not was cut off, although
            // its cells may be as many as the header's.
            if t.comments
                .first()
                .is_some_and(|l| FileTag::parse(l).is_some())
            {
                if let Some(line) = torn_tail(path) {
                    return Err(damaged(
                        path,
                        Damage::Torn {
                            line,
                            cells: last_cells,
                            want,
                        },
                    ));
                }
            }
        }
        t.tag = t.comments.first().and_then(|l| FileTag::parse(l));
        Ok(t)
    }

    /// Index of a column, or an error naming it with the column it most likely meant (or the
    /// columns there are).
    pub fn column(&self, name: &str, file: &Path) -> Result<usize> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            let near = crate::sweep::suggest::closest(name, self.header.iter().map(String::as_str));
            OutputError::NoColumn {
                file: file.to_path_buf(),
                name: name.to_string(),
                columns: self.header.clone(),
                suggestion: near.map(str::to_string),
            }
        })
    }
}

/// The rows of a Parquet results file, one at a time, as text cells.
pub(crate) struct ParquetRows {
    /// The identity line and run records.
    pub comments: Vec<String>,
    /// Column names.
    pub header: Vec<String>,
    iter: parquet::record::reader::RowIter<'static>,
    label: String,
}

impl ParquetRows {
    /// Opens a Parquet results file.
    pub fn open(path: &Path) -> Result<ParquetRows> {
        check_results_file(path)?;
        let label = path.display().to_string();
        let f = File::open(path).map_err(|e| damaged(path, Damage::Unopenable(e)))?;
        let reader = SerializedFileReader::new(f)
            .map_err(|e| damaged(path, Damage::NotParquet(e.to_string())))?;
        let meta = reader.metadata().file_metadata();
        let kv = |k: &str| {
            meta.key_value_metadata()
                .and_then(|v| v.iter().find(|x| x.key == k))
                .and_then(|x| x.value.clone())
        };
        let mut comments: Vec<String> = kv("syncsweep.tag").into_iter().collect();
        if let Some(runs) = kv("syncsweep.runs") {
            comments.extend(runs.lines().map(String::from));
        }
        let header = meta
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        Ok(ParquetRows {
            comments,
            header,
            iter: reader.into_iter(),
            label,
        })
    }
}

impl Iterator for ParquetRows {
    type Item = Result<Vec<String>>;
    fn next(&mut self) -> Option<Self::Item> {
        let row = self.iter.next()?;
        Some(
            row.results(|| self.label.clone())
                .map(|row| row.get_column_iter().map(|(_, f)| cell_text(f)).collect()),
        )
    }
}

/// The rows of the results CSV `path` as typed columns (typed by their names, never by the
/// cells: `schema::header_schema`), and its comment lines (identity, run records).
pub fn read_csv_batch(path: &Path) -> Result<(RowBatch, Vec<String>)> {
    let label = path.display();
    let (mut r, header) = open_csv(path)?;
    let mut batch = RowBatch::new(&header_schema(&header));
    let mut rec = csv::StringRecord::new();
    while r
        .read_record(&mut rec)
        .map_err(|e| csv_damage(path, &e, header.len()))?
    {
        batch
            .push_cells(rec.iter())
            .map_err(|e| OutputError::Results(format!("{label}: {e}")))?;
    }
    Ok((batch, comment_lines(path)?))
}

/// A reader of the results CSV `path` past its comment lines, and its header (refused
/// where there is none).
fn open_csv(path: &Path) -> Result<(csv::Reader<BufReader<File>>, Vec<String>)> {
    check_results_file(path)?;
    let f = File::open(path).map_err(|e| damaged(path, Damage::Unopenable(e)))?;
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(BufReader::new(f));
    let header: Vec<String> = r
        .headers()
        .map_err(|e| csv_damage(path, &e, 0))?
        .iter()
        .map(String::from)
        .collect();
    if header.iter().all(String::is_empty) {
        return Err(damaged(path, Damage::NoHeader));
    }
    Ok((r, header))
}

/// The comment lines (`#`) of the CSV `path`, without their newlines.
fn comment_lines(path: &Path) -> Result<Vec<String>> {
    let label = path.display();
    let mut comments = Vec::new();
    for line in BufReader::new(File::open(path).io(|| format!("cannot open {label}"))?).lines() {
        let line = line.io(|| label.to_string())?;
        if line.starts_with('#') {
            comments.push(line);
        }
    }
    Ok(comments)
}

/// The rows so far of an interrupted Parquet run, from its journal (`OUT.partial.rows`,
/// [`super::journal`]), as one batch, with the comment lines its Parquet file would record
/// (identity, run records).
pub fn read_journal_batch(path: &Path) -> Result<(RowBatch, Vec<String>)> {
    let mut all: Option<RowBatch> = None;
    let head = super::journal::read_journal(
        path,
        Some(&mut |b| {
            match all.as_mut() {
                Some(a) => a.append_rows(&b, 0..b.len()),
                None => all = Some(b),
            }
            Ok(())
        }),
    )?;
    let mut comments = vec![head.tags.last().cloned().unwrap_or_default()];
    comments.extend(head.records);
    Ok((all.unwrap_or_else(|| RowBatch::new(&head.schema)), comments))
}

/// Rows given as whole lines of a results CSV whose columns are `schema`, typed.
pub(crate) fn parse_lines(text: &str, schema: &[super::schema::Column]) -> Result<RowBatch> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    let mut batch = RowBatch::new(schema);
    let mut rec = csv::StringRecord::new();
    while r
        .read_record(&mut rec)
        .results(|| "reading rows".to_string())?
    {
        batch
            .push_cells(rec.iter())
            .map_err(|e| OutputError::Results(e.to_string()))?;
    }
    Ok(batch)
}

/// The rows of a Parquet results file, typed, a row group's worth at a time (no text in
/// between): what `merge` reads its Parquet inputs as.
pub(crate) struct ParquetBatches {
    /// The identity line and run records.
    pub comments: Vec<String>,
    /// The columns, typed by their names.
    pub schema: Vec<super::schema::Column>,
    rows: ParquetRows,
}

impl ParquetBatches {
    /// Opens a Parquet results file.
    pub fn open(path: &Path) -> Result<ParquetBatches> {
        let rows = ParquetRows::open(path)?;
        Ok(ParquetBatches {
            comments: rows.comments.clone(),
            schema: super::schema::header_schema(&rows.header),
            rows,
        })
    }
}

impl Iterator for ParquetBatches {
    type Item = Result<RowBatch>;
    fn next(&mut self) -> Option<Self::Item> {
        let mut batch = RowBatch::new(&self.schema);
        while batch.len() < ROW_GROUP {
            match self.rows.iter.next() {
                None => break,
                Some(Err(e)) => {
                    return Some(Err(OutputError::Results(format!(
                        "{}: {e}",
                        self.rows.label
                    ))))
                }
                Some(Ok(row)) => {
                    if let Err(e) = batch.push_fields(row.get_column_iter().map(|(_, f)| f)) {
                        let label = &self.rows.label;
                        return Some(Err(OutputError::Results(format!("{label}: {e}"))));
                    }
                }
            }
        }
        (!batch.is_empty()).then_some(Ok(batch))
    }
}
