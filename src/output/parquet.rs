//! Writing a results file in Apache Parquet from typed rows ([`RowBatch`]): the column types
//! of [`super::schema`] (INT64, DOUBLE, BOOLEAN, UTF8 strings; every column optional, so a
//! null is an empty cell), Snappy, dictionary encoding where it pays, row groups of
//! `ROW_GROUP` rows. The identity line and run records go into the key-value metadata
//! `syncsweep.tag` and `syncsweep.runs`.
//!
//! The file is written as `NAME.tmp` and renamed onto its name when finished, so that a
//! results file under its own name is always whole.

use super::batch::{ColumnData, RowBatch};
use super::error::{OutputError, Result, ResultsContext};
use super::schema::{Column, ColumnType};
use bytes::Bytes;
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::column::writer::{get_column_writer, ColumnCloseResult, ColumnWriter};
use parquet::data_type::ByteArray;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{WriterProperties, WriterPropertiesPtr};
use parquet::file::writer::{SerializedFileWriter, SerializedPageWriter, TrackedWrite};
use parquet::schema::types::{ColumnDescPtr, Type};
use rayon::prelude::*;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per Parquet row group.
pub(crate) const ROW_GROUP: usize = 65_536;

/// The Parquet schema of results columns `cols`.
fn parquet_schema(cols: &[Column]) -> Result<Type> {
    let fields = cols
        .iter()
        .map(|c| {
            let (phys, logical) = match c.ty {
                ColumnType::Int64 => (Physical::INT64, None),
                ColumnType::Float64 => (Physical::DOUBLE, None),
                ColumnType::Bool => (Physical::BOOLEAN, None),
                ColumnType::Name | ColumnType::Text => {
                    (Physical::BYTE_ARRAY, Some(LogicalType::String))
                }
            };
            Type::primitive_type_builder(&c.name, phys)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
                .results(|| format!("parquet schema, column {}", c.name))
        })
        .collect::<Result<Vec<_>>>()?;
    Type::group_type_builder("syncsweep_results")
        .with_fields(fields)
        .build()
        .results(|| "parquet schema".to_string())
}

/// A Parquet results file being written: rows go in as [`RowBatch`]es of any size and out in
/// row groups of [`ROW_GROUP`].
pub(crate) struct ParquetWriter {
    out: PathBuf,
    tmp: PathBuf,
    writer: Option<SerializedFileWriter<BufWriter<File>>>,
    schema: Arc<Type>,
    pending: RowBatch,
    /// The comment lines the metadata records: identity, then run records.
    comments: Vec<String>,
    rows: u64,
    /// Renamed onto `out`: nothing to remove when dropped.
    finished: bool,
}

impl ParquetWriter {
    /// Starts the Parquet file `out` of columns `cols`; the identity line and the run records
    /// ([`ParquetWriter::add_comment`], without their newlines) are written by
    /// [`ParquetWriter::finish`].
    pub fn create(out: &Path, cols: &[Column]) -> Result<ParquetWriter> {
        let mut tmp = out.as_os_str().to_owned();
        tmp.push(".tmp");
        Ok(ParquetWriter {
            out: out.to_path_buf(),
            tmp: PathBuf::from(tmp),
            writer: None,
            schema: Arc::new(parquet_schema(cols)?),
            pending: RowBatch::new(cols),
            comments: Vec::new(),
            rows: 0,
            finished: false,
        })
    }

    /// Adds a comment line (the identity line first, then the run records) to what the
    /// metadata will record.
    pub(crate) fn add_comment(&mut self, line: &str) {
        self.comments.push(line.trim_end().to_string());
    }

    /// Appends rows; full row groups are written as they fill.
    pub fn write(&mut self, batch: &RowBatch) -> Result<()> {
        let mut at = 0;
        while at < batch.len() {
            let take = (ROW_GROUP - self.pending.len()).min(batch.len() - at);
            self.pending.append_rows(batch, at..at + take);
            at += take;
            if self.pending.len() == ROW_GROUP {
                self.flush_group()?;
            }
        }
        Ok(())
    }

    fn flush_group(&mut self) -> Result<()> {
        if self.writer.is_none() {
            // Metadata is fixed when the writer is made; the final file's is written in
            // `finish`, which appends it to the footer.
            // Dictionary encoding pays for names and for numbers that repeat (a parameter
            // a sweep keeps constant costs a few bytes per row group); a number that varies
            // from row to row is written plain, without hashing every value first.
            let mut props = WriterProperties::builder().set_compression(Compression::SNAPPY);
            for (col, data) in self.schema.get_fields().iter().zip(&self.pending.columns) {
                if varies(data) {
                    props = props.set_column_dictionary_enabled(
                        parquet::schema::types::ColumnPath::from(col.name()),
                        false,
                    );
                }
            }
            let props = props.build();
            let file = File::create(&self.tmp).map_err(|source| OutputError::Io {
                what: format!("cannot create {}", self.tmp.display()),
                source,
            })?;
            let w = SerializedFileWriter::new(
                BufWriter::new(file),
                self.schema.clone(),
                Arc::new(props),
            )
            .map_err(werr(&self.tmp))?;
            self.writer = Some(w);
        }
        let group = self.pending.take();
        self.rows += group.len() as u64;
        let werr = werr(&self.tmp);
        let w = self.writer.as_mut().expect("made above");
        // Each column is encoded (dictionary, Snappy) into a buffer of its own, on the
        // threads, and the buffers are then spliced into the row group in order: encoding
        // is most of a Parquet run's writing, and one column at a time kept a core idle.
        let descrs = w.schema_descr().columns().to_vec();
        let props = w.properties().clone();
        let chunks: Vec<(Bytes, ColumnCloseResult)> = group
            .columns
            .par_iter()
            .zip(descrs)
            .map(|(c, descr)| encode_column(c, descr, props.clone()))
            .collect::<std::result::Result<_, _>>()
            .map_err(werr)?;
        let mut rg = w.next_row_group().map_err(werr)?;
        for (bytes, close) in chunks {
            rg.append_column(&bytes, close).map_err(werr)?;
        }
        rg.close().map_err(werr)?;
        Ok(())
    }

    /// Stops without a file: the temporary one is removed (an interrupted run's rows are in
    /// its journal, which a resumed run continues). Dropping the writer does the same, so that
    /// no error on the way leaves a temporary file behind.
    pub(crate) fn abandon(self) {}

    /// Writes the last row group and the metadata, and renames the file onto its name;
    /// returns the rows written.
    pub fn finish(mut self) -> Result<u64> {
        if !self.pending.is_empty() || self.writer.is_none() {
            self.flush_group()?;
        }
        let tag = self.comments.first().cloned().unwrap_or_default();
        let runs = self.comments[1.min(self.comments.len())..].join("\n");
        let werr = werr(&self.tmp);
        let mut w = self.writer.take().expect("made by flush_group");
        w.append_key_value_metadata(KeyValue::new("syncsweep.tag".into(), tag));
        w.append_key_value_metadata(KeyValue::new("syncsweep.runs".into(), runs));
        w.close().map_err(werr)?;
        std::fs::rename(&self.tmp, &self.out).map_err(|source| OutputError::Io {
            what: format!(
                "renaming {} onto {}",
                self.tmp.display(),
                self.out.display()
            ),
            source,
        })?;
        self.finished = true;
        Ok(self.rows)
    }
}

impl Drop for ParquetWriter {
    fn drop(&mut self) {
        if !self.finished {
            self.writer = None; // closes the file before it goes
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// One column chunk of a row group, encoded into memory: its bytes and what the row group
/// records of it.
fn encode_column(
    c: &ColumnData,
    descr: ColumnDescPtr,
    props: WriterPropertiesPtr,
) -> parquet::errors::Result<(Bytes, ColumnCloseResult)> {
    let mut sink = TrackedWrite::new(Vec::new());
    let pages = Box::new(SerializedPageWriter::new(&mut sink));
    let defs: Vec<i16> = c.valid().iter().map(|&v| i16::from(v)).collect();
    let close = match (get_column_writer(descr, props, pages), c) {
        (ColumnWriter::Int64ColumnWriter(mut w), ColumnData::Int64 { values, valid }) => {
            w.write_batch(&present(values, valid), Some(&defs), None)?;
            w.close()?
        }
        (ColumnWriter::DoubleColumnWriter(mut w), ColumnData::Float64 { values, valid }) => {
            w.write_batch(&present(values, valid), Some(&defs), None)?;
            w.close()?
        }
        (ColumnWriter::BoolColumnWriter(mut w), ColumnData::Bool { values, valid }) => {
            w.write_batch(&present(values, valid), Some(&defs), None)?;
            w.close()?
        }
        (
            ColumnWriter::ByteArrayColumnWriter(mut w),
            ColumnData::Strings {
                dict, keys, valid, ..
            },
        ) => {
            let words: Vec<ByteArray> = dict.iter().map(|s| ByteArray::from(s.as_str())).collect();
            let v: Vec<ByteArray> = keys
                .iter()
                .zip(valid)
                .filter(|(_, &ok)| ok)
                .map(|(&k, _)| words[k as usize].clone())
                .collect();
            w.write_batch(&v, Some(&defs), None)?;
            w.close()?
        }
        _ => unreachable!("the schema's column types are the batch's"),
    };
    Ok((Bytes::from(sink.into_inner()?), close))
}

/// Whether a numeric column takes more than a few distinct values in its first row group.
fn varies(c: &ColumnData) -> bool {
    fn many<T: PartialEq + Copy>(values: &[T]) -> bool {
        let mut seen: Vec<T> = Vec::new();
        for &v in values {
            if !seen.contains(&v) {
                seen.push(v);
                if seen.len() > 64 {
                    return true;
                }
            }
        }
        false
    }
    match c {
        ColumnData::Int64 { values, .. } => many(values),
        ColumnData::Float64 { values, .. } => {
            many(&values.iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        }
        ColumnData::Bool { .. } | ColumnData::Strings { .. } => false,
    }
}

/// A Parquet error while writing `tmp`, as the output layer's.
fn werr(tmp: &Path) -> impl Fn(parquet::errors::ParquetError) -> OutputError + Copy + '_ {
    move |e| OutputError::Results(format!("writing {}: {e}", tmp.display()))
}

/// The values of the valid cells, in order (Parquet stores no value for a null).
fn present<T: Copy>(values: &[T], valid: &[bool]) -> Vec<T> {
    values
        .iter()
        .zip(valid)
        .filter(|(_, &ok)| ok)
        .map(|(&v, _)| v)
        .collect()
}
