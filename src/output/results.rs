//! Results files in either format, CSV or Apache Parquet: one reader and one converter behind
//! `run`, `merge`, `summary` and `plot`.
//!
//! A run always streams its rows as CSV, whose complete lines survive a kill, and whose
//! `--resume` logic is the runner's. For `-o out.parquet` that CSV is the sidecar
//! `out.parquet.partial.csv`; when the last row is written it is converted into
//! `out.parquet` (through a temporary file and a rename) and removed. A killed Parquet run
//! leaves the sidecar, which `--resume` completes and converts: the same file as an
//! uninterrupted run.
//!
//! In Parquet the columns are typed (INT64, DOUBLE, BOOLEAN or UTF8 strings, inferred from
//! the CSV cells: every non-empty cell of the column parses as that type), empty cells are
//! nulls, every column is dictionary-encoded where that pays (constant parameter columns cost
//! a few bytes per row group) and Snappy-compressed, in row groups of [`ROW_GROUP`] rows. The
//! identity line and the run records are the file's key-value metadata `syncsweep.tag` and
//! `syncsweep.runs`.

use super::csv::FileTag;
use super::error::{IoContext, OutputError, Result, ResultsContext};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per Parquet row group.
pub const ROW_GROUP: usize = 65_536;

/// Whether `path` names a Parquet file (`.parquet` or `.pq`).
pub fn is_parquet(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("parquet") | Some("pq")
    )
}

/// The CSV a run into the Parquet file `out` streams its rows to.
pub fn sidecar(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".partial.csv");
    PathBuf::from(s)
}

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
}

impl Table {
    /// Reads a results file, CSV or Parquet.
    pub fn read(path: &Path) -> Result<Table> {
        let label = path.display();
        let mut t = Table {
            tag: None,
            comments: Vec::new(),
            header: Vec::new(),
            rows: Vec::new(),
        };
        if is_parquet(path) {
            let r = ParquetRows::open(path)?;
            t.comments = r.comments.clone();
            t.header = r.header.clone();
            for row in r {
                t.rows.push(row?);
            }
        } else {
            let f = File::open(path).io(|| format!("cannot open {label}"))?;
            let mut r = csv::ReaderBuilder::new()
                .comment(Some(b'#'))
                .from_reader(BufReader::new(f));
            t.header = r
                .headers()
                .results(|| label.to_string())?
                .iter()
                .map(String::from)
                .collect();
            for rec in r.records() {
                let rec = rec.results(|| label.to_string())?;
                t.rows.push(rec.iter().map(String::from).collect());
            }
            let f = File::open(path).io(|| format!("cannot open {label}"))?;
            for line in BufReader::new(f).lines() {
                let line = line.io(|| label.to_string())?;
                if line.starts_with('#') {
                    t.comments.push(line);
                }
            }
        }
        t.tag = t.comments.first().and_then(|l| FileTag::parse(l));
        Ok(t)
    }

    /// Index of a column, or an error listing the columns.
    pub fn column(&self, name: &str, file: &Path) -> Result<usize> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            OutputError::Results(format!(
                "no column '{name}' in {}; columns are: {}",
                file.display(),
                self.header.join(", ")
            ))
        })
    }
}

/// The rows of a Parquet results file, one at a time, as text cells.
pub struct ParquetRows {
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
        let label = path.display().to_string();
        let f = File::open(path).io(|| format!("cannot open {label}"))?;
        let reader = SerializedFileReader::new(f)
            .results(|| format!("{label}: not a Parquet file that syncsweep can read"))?;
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

/// A Parquet value as the CSV writes it.
fn cell_text(f: &Field) -> String {
    match f {
        Field::Null => String::new(),
        Field::Bool(b) => b.to_string(),
        Field::Long(i) => i.to_string(),
        Field::Int(i) => i.to_string(),
        Field::Double(x) => {
            let mut s = String::new();
            // The CSV's cell parsed as f64 (an f32 engine's cells are f32's shortest decimals,
            // whose f64 prints the same).
            super::csv::shortest(*x, false, &mut s);
            s
        }
        Field::Str(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Column types of a Parquet results file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// Every cell empty so far.
    Empty,
    Int,
    Double,
    Bool,
    Text,
}

impl Kind {
    /// The narrowest kind that holds `self`'s cells and `cell`, by the cell's characters
    /// rather than by parsing it (the first pass reads every cell of the file); the second
    /// pass parses, and a cell that does not parse after all is an error.
    fn widen(self, cell: &str) -> Kind {
        if cell.is_empty() {
            return self;
        }
        let b = cell.as_bytes();
        let digits = |s: &[u8]| !s.is_empty() && s.iter().all(u8::is_ascii_digit);
        let int = {
            let d = b.strip_prefix(b"-").unwrap_or(b);
            // 18 digits always fit an i64; longer ones (a u64 seed) only if they parse.
            digits(d) && (d.len() <= 18 || cell.parse::<i64>().is_ok())
        };
        let float = || {
            matches!(cell, "inf" | "-inf" | "NaN")
                || (b.iter().any(u8::is_ascii_digit)
                    && b.iter().all(|c| c.is_ascii_digit() || b"+-.eE".contains(c)))
        };
        let is_int_text = digits(b.strip_prefix(b"-").unwrap_or(b));
        match self {
            Kind::Text => Kind::Text,
            Kind::Empty | Kind::Int if int => Kind::Int,
            // An integer too wide for i64 stays text: as a double it would lose digits.
            _ if is_int_text && !int => Kind::Text,
            Kind::Empty | Kind::Int | Kind::Double if float() => Kind::Double,
            Kind::Empty | Kind::Bool if cell == "true" || cell == "false" => Kind::Bool,
            _ => Kind::Text,
        }
    }
}

/// One column's cells of a row group, parsed.
struct Column {
    /// 1 where the cell has a value, 0 where it is empty (null).
    defs: Vec<i16>,
    values: Values,
}

enum Values {
    Int(Vec<i64>),
    Double(Vec<f64>),
    Bool(Vec<bool>),
    Text(Vec<ByteArray>),
}

impl Column {
    /// Column `c` of `block` (whose first row is row `first` of the file) as `kind`.
    fn parse(
        kind: Kind,
        block: &[csv::StringRecord],
        c: usize,
        first: u64,
    ) -> Result<Column, String> {
        let cells = || block.iter().map(move |rec| rec.get(c).unwrap_or(""));
        let defs = cells().map(|s| i16::from(!s.is_empty())).collect();
        let present = || cells().enumerate().filter(|(_, s)| !s.is_empty());
        fn bad(first: u64, k: usize, s: &str, what: &str) -> String {
            format!(
                "row {} of the file holds {s:?}, not {what}",
                first + k as u64
            )
        }
        let values = match kind {
            Kind::Int => Values::Int(
                present()
                    .map(|(k, s)| s.parse().map_err(|_| bad(first, k, s, "an integer")))
                    .collect::<Result<_, _>>()?,
            ),
            Kind::Double => Values::Double(
                present()
                    .map(|(k, s)| s.parse().map_err(|_| bad(first, k, s, "a number")))
                    .collect::<Result<_, _>>()?,
            ),
            Kind::Bool => Values::Bool(present().map(|(_, s)| s == "true").collect()),
            Kind::Text | Kind::Empty => {
                Values::Text(present().map(|(_, s)| ByteArray::from(s)).collect())
            }
        };
        Ok(Column { defs, values })
    }
}

/// What a conversion wrote.
#[derive(Clone, Copy, Debug)]
pub struct Converted {
    /// Rows.
    pub rows: u64,
    /// Bytes of the Parquet file.
    pub bytes: u64,
}

/// Converts the results CSV `csv_path` into the Parquet file `out` (written to a temporary
/// file, then renamed onto `out`): two streaming passes, the first to type the columns.
pub fn csv_to_parquet(csv_path: &Path, out: &Path) -> Result<Converted> {
    let label = csv_path.display();
    let open = || -> Result<csv::Reader<BufReader<File>>> {
        let f = File::open(csv_path).io(|| format!("cannot open {label}"))?;
        Ok(csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_reader(BufReader::new(f)))
    };
    // Pass 1: column kinds and the comment lines.
    let mut r = open()?;
    let header: Vec<String> = r
        .headers()
        .results(|| label.to_string())?
        .iter()
        .map(String::from)
        .collect();
    let mut kinds = vec![Kind::Empty; header.len()];
    let mut rec = csv::StringRecord::new();
    while r.read_record(&mut rec).results(|| label.to_string())? {
        for (k, c) in kinds.iter_mut().zip(rec.iter()) {
            *k = k.widen(c);
        }
    }
    let mut comments = Vec::new();
    for line in BufReader::new(File::open(csv_path).io(|| label.to_string())?).lines() {
        let line = line.io(|| label.to_string())?;
        if line.starts_with('#') {
            comments.push(line);
        }
    }
    let tag = comments.first().cloned().unwrap_or_default();
    let runs: Vec<&str> = comments.iter().skip(1).map(String::as_str).collect();

    let fields = header
        .iter()
        .zip(&kinds)
        .map(|(name, k)| {
            let (phys, logical) = match k {
                Kind::Int => (Physical::INT64, None),
                Kind::Double => (Physical::DOUBLE, None),
                Kind::Bool => (Physical::BOOLEAN, None),
                Kind::Text | Kind::Empty => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(name, phys)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
                .results(|| format!("parquet schema, column {name}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let schema = Type::group_type_builder("syncsweep_results")
        .with_fields(fields)
        .build()
        .results(|| "parquet schema".to_string())?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(vec![
            KeyValue::new("syncsweep.tag".into(), tag),
            KeyValue::new("syncsweep.runs".into(), runs.join("\n")),
        ]))
        .build();
    let mut tmp = out.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let file = File::create(&tmp).io(|| format!("cannot create {}", tmp.display()))?;
    let werr = |e: parquet::errors::ParquetError| {
        OutputError::Results(format!("writing {}: {e}", tmp.display()))
    };
    let mut w = SerializedFileWriter::new(BufWriter::new(file), Arc::new(schema), Arc::new(props))
        .map_err(werr)?;

    // Pass 2: row groups; the cells of each column parsed in parallel, the columns written in
    // order. Records are reused, not allocated per row.
    let mut r = open()?;
    let mut block: Vec<csv::StringRecord> =
        (0..ROW_GROUP).map(|_| csv::StringRecord::new()).collect();
    let mut rows = 0u64;
    loop {
        let mut n = 0;
        while n < ROW_GROUP && r.read_record(&mut block[n]).results(|| label.to_string())? {
            n += 1;
        }
        if n == 0 {
            break;
        }
        let first_row = rows;
        rows += n as u64;
        use rayon::prelude::*;
        let block = &block[..n];
        let columns: Vec<Column> = (0..header.len())
            .into_par_iter()
            .map(|c| {
                Column::parse(kinds[c], block, c, first_row).map_err(|e| {
                    OutputError::Results(format!("{label}: column {}: {e}", header[c]))
                })
            })
            .collect::<Result<_, _>>()?;
        let mut rg = w.next_row_group().map_err(werr)?;
        let mut columns = columns.into_iter();
        while let Some(mut col) = rg.next_column().map_err(werr)? {
            let Some(c) = columns.next() else { break };
            match c.values {
                Values::Int(v) => col
                    .typed::<Int64Type>()
                    .write_batch(&v, Some(&c.defs), None),
                Values::Double(v) => col
                    .typed::<DoubleType>()
                    .write_batch(&v, Some(&c.defs), None),
                Values::Bool(v) => col.typed::<BoolType>().write_batch(&v, Some(&c.defs), None),
                Values::Text(v) => {
                    col.typed::<ByteArrayType>()
                        .write_batch(&v, Some(&c.defs), None)
                }
            }
            .map_err(werr)?;
            col.close().map_err(werr)?;
        }
        rg.close().map_err(werr)?;
    }
    w.close().map_err(werr)?;
    let bytes = std::fs::metadata(&tmp).map(|m| m.len()).unwrap_or(0);
    std::fs::rename(&tmp, out).io(|| out.display().to_string())?;
    Ok(Converted { rows, bytes })
}

/// Writes the Parquet results file `path` as the CSV the run would have written (identity
/// line, header, run records, rows), for `merge`: streaming, so memory stays flat.
pub fn parquet_to_csv(path: &Path, out: &Path) -> Result<u64> {
    let rows = ParquetRows::open(path)?;
    let mut w =
        BufWriter::new(File::create(out).io(|| format!("cannot create {}", out.display()))?);
    let io = |e: std::io::Error| OutputError::Io {
        what: format!("writing {}", out.display()),
        source: e,
    };
    if let Some(tag) = rows.comments.first() {
        writeln!(w, "{tag}").map_err(io)?;
    }
    let mut cw = csv::WriterBuilder::new().from_writer(Vec::new());
    cw.write_record(&rows.header)
        .results(|| format!("writing {}", out.display()))?;
    w.write_all(
        &cw.into_inner()
            .results(|| format!("writing {}", out.display()))?,
    )
    .map_err(io)?;
    for run in rows.comments.iter().skip(1) {
        writeln!(w, "{run}").map_err(io)?;
    }
    let mut n = 0;
    let mut cw = csv::WriterBuilder::new().from_writer(w);
    for row in rows {
        cw.write_record(&row?)
            .results(|| format!("writing {}", out.display()))?;
        n += 1;
    }
    cw.flush().map_err(io)?;
    Ok(n)
}
