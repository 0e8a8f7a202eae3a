//! The journal of a Parquet run (`OUT.partial.rows`): each finished chunk's rows, appended as
//! typed columns before the next chunk starts, so that a run stopped at any moment (by
//! `kill -9` too) leaves every finished row on disk for `--resume`. A Parquet file cannot be
//! continued (its footer comes last), and a CSV copy of the rows would cost formatting every
//! number as text; the journal is written as the values are, and read back without parsing.
//!
//! Format (integers little-endian): the line `syncsweep rows journal 1`, then frames, each a
//! kind byte, the payload's length (u64) and the payload:
//! - `S`, the columns (the first frame, and only there): a line `NAME\tTYPE` each (TYPE
//!   `int64`, `float64`, `bool`, `name` or `text`);
//! - `T`, an identity line, without its newline (the last one holds: a resumed run of another
//!   maker adds one that records the mix);
//! - `C`, a run record line, without its newline;
//! - `R`, rows in order (a chunk's rows in one frame per thread that built them): how many
//!   (u64), then per column a mode byte, 0 when every cell is null, 1 when every cell holds
//!   the one value that follows, 2 when a validity byte per cell follows and then a value per
//!   cell, nulls included (int64 and float64 in 8 bytes, bool in 1; strings as the distinct
//!   ones, a u32 count and each a u32 length and its UTF-8, then a u32 index per cell).
//!
//! The first line and the `S` and `T` frames are written to a temporary file renamed onto the
//! journal's name, so a journal always has its columns and identity whole. A frame cut short (a kill
//! during its write) is left out on reading, and `--resume` cuts the file back to the frames
//! before it.

use super::batch::{ColumnData, RowBatch};
use super::error::{OutputError, Result};
use super::schema::{Column, ColumnType};
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"syncsweep rows journal 1\n";

/// The journal a run into the Parquet file `out` appends its rows to.
pub fn journal_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".partial.rows");
    PathBuf::from(s)
}

fn type_name(ty: ColumnType) -> &'static str {
    match ty {
        ColumnType::Int64 => "int64",
        ColumnType::Float64 => "float64",
        ColumnType::Bool => "bool",
        ColumnType::Name => "name",
        ColumnType::Text => "text",
    }
}

/// A journal open for appending.
pub(crate) struct JournalWriter {
    file: File,
    path: PathBuf,
    buf: Vec<u8>,
}

impl JournalWriter {
    /// Starts the journal `path` of rows of columns `schema`, made by the run whose identity
    /// line is `tag` (its run record follows, [`JournalWriter::record`]).
    pub fn create(path: &Path, schema: &[Column], tag: &str) -> Result<Self> {
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let io = |what: String| move |source| OutputError::Io { what, source };
        let file = File::create(&tmp).map_err(io(format!("cannot create {}", tmp.display())))?;
        let mut j = JournalWriter {
            file,
            path: tmp.clone(),
            buf: MAGIC.to_vec(),
        };
        let cols: String = schema
            .iter()
            .map(|c| format!("{}\t{}\n", c.name, type_name(c.ty)))
            .collect();
        j.frame(b'S', |b| b.extend_from_slice(cols.as_bytes()));
        j.frame(b'T', |b| b.extend_from_slice(tag.trim_end().as_bytes()));
        j.flush()?;
        std::fs::rename(&tmp, path).map_err(io(format!(
            "renaming {} onto {}",
            tmp.display(),
            path.display()
        )))?;
        j.path = path.to_path_buf();
        Ok(j)
    }

    /// Opens the journal `path` for appending after its first `len` bytes (its whole frames,
    /// [`JournalHead::whole_len`]); what follows them is cut off.
    pub fn continue_at(path: &Path, len: u64) -> Result<Self> {
        let io = |source| OutputError::Io {
            what: format!("--resume: {}", path.display()),
            source,
        };
        let file = OpenOptions::new().write(true).open(path).map_err(io)?;
        file.set_len(len).map_err(io)?;
        let file = OpenOptions::new().append(true).open(path).map_err(io)?;
        Ok(JournalWriter {
            file,
            path: path.to_path_buf(),
            buf: Vec::new(),
        })
    }

    /// Appends an identity line (one that records a mix of makers).
    pub fn tag(&mut self, line: &str) -> Result<()> {
        self.frame(b'T', |b| b.extend_from_slice(line.trim_end().as_bytes()));
        self.flush()
    }

    /// Appends a run record line.
    pub fn record(&mut self, line: &str) -> Result<()> {
        self.frame(b'C', |b| b.extend_from_slice(line.trim_end().as_bytes()));
        self.flush()
    }

    /// Appends rows; they are in the file (the operating system's) when this returns.
    pub fn rows(&mut self, batch: &RowBatch) -> Result<()> {
        self.frame(b'R', |b| encode_rows(batch, b));
        self.flush()
    }

    fn frame(&mut self, kind: u8, payload: impl FnOnce(&mut Vec<u8>)) {
        self.buf.push(kind);
        let at = self.buf.len();
        self.buf.extend_from_slice(&0u64.to_le_bytes());
        payload(&mut self.buf);
        let len = (self.buf.len() - at - 8) as u64;
        self.buf[at..at + 8].copy_from_slice(&len.to_le_bytes());
    }

    fn flush(&mut self) -> Result<()> {
        // One write per frame or frames: a kill leaves whole frames and at most one cut short.
        self.file
            .write_all(&self.buf)
            .map_err(|source| OutputError::Io {
                what: format!("writing {}", self.path.display()),
                source,
            })?;
        self.buf.clear();
        Ok(())
    }
}

fn encode_rows(batch: &RowBatch, b: &mut Vec<u8>) {
    fn mode<T: PartialEq>(values: &[T], valid: &[bool]) -> u8 {
        if !valid.iter().any(|&v| v) {
            0
        } else if valid.iter().all(|&v| v) && values.iter().all(|v| *v == values[0]) {
            1
        } else {
            2
        }
    }
    fn valid_bytes(valid: &[bool], b: &mut Vec<u8>) {
        b.extend(valid.iter().map(|&v| u8::from(v)));
    }
    fn put_str(s: &str, b: &mut Vec<u8>) {
        b.extend_from_slice(&(s.len() as u32).to_le_bytes());
        b.extend_from_slice(s.as_bytes());
    }
    b.extend_from_slice(&(batch.len() as u64).to_le_bytes());
    for c in &batch.columns {
        match c {
            ColumnData::Int64 { values, valid } => {
                let m = mode(values, valid);
                b.push(m);
                match m {
                    1 => b.extend_from_slice(&values[0].to_le_bytes()),
                    2 => {
                        valid_bytes(valid, b);
                        values
                            .iter()
                            .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
                    }
                    _ => {}
                }
            }
            ColumnData::Float64 { values, valid } => {
                let bits: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
                let m = mode(&bits, valid);
                b.push(m);
                match m {
                    1 => b.extend_from_slice(&bits[0].to_le_bytes()),
                    2 => {
                        valid_bytes(valid, b);
                        bits.iter()
                            .for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
                    }
                    _ => {}
                }
            }
            ColumnData::Bool { values, valid } => {
                let m = mode(values, valid);
                b.push(m);
                match m {
                    1 => b.push(u8::from(values[0])),
                    2 => {
                        valid_bytes(valid, b);
                        b.extend(values.iter().map(|&v| u8::from(v)));
                    }
                    _ => {}
                }
            }
            ColumnData::Strings {
                dict, keys, valid, ..
            } => {
                let m = mode(keys, valid);
                b.push(m);
                match m {
                    1 => put_str(&dict[keys[0] as usize], b),
                    2 => {
                        valid_bytes(valid, b);
                        b.extend_from_slice(&(dict.len() as u32).to_le_bytes());
                        dict.iter().for_each(|s| put_str(s, b));
                        keys.iter()
                            .for_each(|k| b.extend_from_slice(&k.to_le_bytes()));
                    }
                    _ => {}
                }
            }
        }
    }
}

/// What a journal holds besides its rows.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct JournalHead {
    /// The columns.
    pub schema: Vec<Column>,
    /// The identity lines, in order (the last one holds).
    pub tags: Vec<String>,
    /// The run records, in order.
    pub records: Vec<String>,
    /// Rows in its whole frames.
    pub rows: u64,
    /// Bytes of its whole frames: where a cut-short frame (if any) starts.
    pub whole_len: u64,
    /// Each whole frame: its kind, where it starts and the rows it holds.
    pub frames: Vec<(u8, u64, u64)>,
}

/// Where a journal is cut back to keep its first rows ([`JournalHead::cut`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Cut {
    /// Bytes kept.
    pub offset: u64,
    /// Rows in the frames kept (the rows after them, up to those to keep, are written again).
    pub rows_before: u64,
    /// Identity lines kept.
    pub tags: usize,
    /// Run records kept.
    pub records: usize,
}

impl JournalHead {
    /// Where to cut the journal to keep its first `keep` rows: before the first frame of rows
    /// that goes past them.
    pub fn cut(&self, keep: u64) -> Cut {
        let (mut rows, mut tags, mut records) = (0, 0, 0);
        for &(kind, start, n) in &self.frames {
            match kind {
                b'R' if rows + n > keep => {
                    return Cut {
                        offset: start,
                        rows_before: rows,
                        tags,
                        records,
                    }
                }
                b'R' => rows += n,
                b'T' => tags += 1,
                b'C' => records += 1,
                _ => {}
            }
        }
        Cut {
            offset: self.whole_len,
            rows_before: rows,
            tags,
            records,
        }
    }
}

/// Reads the journal `path`, handing each frame of rows to `on_rows` in order (or, without
/// `on_rows`, only counting them, their columns not decoded); a last frame cut short is left
/// out.
pub(crate) fn read_journal(
    path: &Path,
    mut on_rows: Option<&mut dyn FnMut(RowBatch) -> Result<()>>,
) -> Result<JournalHead> {
    let label = path.display().to_string();
    let damaged = |why: String| {
        OutputError::Results(format!(
            "{label} is not a rows journal that syncsweep can read ({why}); it is the journal \
             of an interrupted Parquet run: remove it, and the Parquet file's run with --force \
             starts over"
        ))
    };
    let file = File::open(path).map_err(|source| OutputError::Io {
        what: format!("cannot open {label}"),
        source,
    })?;
    let size = file.metadata().map_err(|e| io_err(&label, e))?.len();
    let mut r = BufReader::with_capacity(1 << 20, file);
    let mut magic = vec![0u8; MAGIC.len()];
    if read_full(&mut r, &mut magic).map_err(|e| io_err(&label, e))? < MAGIC.len() || magic != MAGIC
    {
        return Err(damaged(
            "it does not start with the journal's first line".into(),
        ));
    }
    let mut head = JournalHead {
        schema: Vec::new(),
        tags: Vec::new(),
        records: Vec::new(),
        rows: 0,
        whole_len: MAGIC.len() as u64,
        frames: Vec::new(),
    };
    let mut payload = Vec::new();
    loop {
        let mut lead = [0u8; 9];
        let n = read_full(&mut r, &mut lead).map_err(|e| io_err(&label, e))?;
        if n < lead.len() {
            break; // the end, or a frame cut short in its length
        }
        let len = u64::from_le_bytes(lead[1..].try_into().expect("8 bytes"));
        if len > size.saturating_sub(head.whole_len + lead.len() as u64) {
            break; // cut short (a length past the file's end is not allocated)
        }
        payload.resize(len as usize, 0);
        if read_full(&mut r, &mut payload).map_err(|e| io_err(&label, e))? < payload.len() {
            break; // cut short while this reads (the run still writing it)
        }
        let at = head.whole_len;
        let text = || {
            String::from_utf8(payload.clone())
                .map_err(|_| damaged(format!("the frame at byte {at} is not text")))
        };
        let first = at == MAGIC.len() as u64;
        let rows_before = head.rows;
        match lead[0] {
            b'S' if first => {
                head.schema = parse_schema(&text()?)
                    .ok_or_else(|| damaged(format!("the columns at byte {at}")))?;
            }
            _ if first => return Err(damaged("its first frame is not its columns".into())),
            b'S' => return Err(damaged(format!("a second frame of columns at byte {at}"))),
            b'T' => head.tags.push(text()?),
            b'C' => head.records.push(text()?),
            b'R' => match on_rows.as_mut() {
                Some(f) => {
                    let batch = decode_rows(&head.schema, &payload)
                        .ok_or_else(|| damaged(format!("the rows at byte {at} do not decode")))?;
                    head.rows += batch.len() as u64;
                    f(batch)?;
                }
                None => {
                    let n = payload
                        .get(..8)
                        .map(|b| u64::from_le_bytes(b.try_into().expect("8")));
                    head.rows += n.ok_or_else(|| damaged(format!("the rows at byte {at}")))?;
                }
            },
            k => return Err(damaged(format!("a frame of unknown kind {k} at byte {at}"))),
        }
        head.frames.push((lead[0], at, head.rows - rows_before));
        head.whole_len += lead.len() as u64 + len;
    }
    if head.schema.is_empty() || head.tags.is_empty() {
        return Err(damaged("it has no columns or no identity line".into()));
    }
    Ok(head)
}

fn io_err(label: &str, source: std::io::Error) -> OutputError {
    OutputError::Io {
        what: format!("reading {label}"),
        source,
    }
}

/// Reads into `buf` until it is full or the input ends; returns the bytes read.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

fn parse_schema(text: &str) -> Option<Vec<Column>> {
    text.lines()
        .map(|l| {
            let (name, ty) = l.split_once('\t')?;
            let ty = [
                ColumnType::Int64,
                ColumnType::Float64,
                ColumnType::Bool,
                ColumnType::Name,
                ColumnType::Text,
            ]
            .into_iter()
            .find(|&t| type_name(t) == ty)?;
            Some(Column {
                name: name.to_string(),
                ty,
            })
        })
        .collect()
}

/// A cursor over a frame's payload; `None` past its end.
struct Cursor<'a>(&'a [u8]);

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if self.0.len() < n {
            return None;
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Some(a)
    }
    fn u8(&mut self) -> Option<u8> {
        self.take(1).map(|b| b[0])
    }
    fn u32(&mut self) -> Option<u32> {
        self.take(4)
            .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }
    fn u64(&mut self) -> Option<u64> {
        self.take(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn str(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).ok()
    }
    fn valid(&mut self, mode: u8, n: usize) -> Option<Vec<bool>> {
        match mode {
            0 => Some(vec![false; n]),
            1 => Some(vec![true; n]),
            2 => Some(self.take(n)?.iter().map(|&b| b != 0).collect()),
            _ => None,
        }
    }
    fn words(&mut self, mode: u8, n: usize) -> Option<Vec<u64>> {
        match mode {
            0 => Some(vec![0; n]),
            1 => Some(vec![self.u64()?; n]),
            _ => (0..n).map(|_| self.u64()).collect(),
        }
    }
}

fn decode_rows(schema: &[Column], payload: &[u8]) -> Option<RowBatch> {
    let mut c = Cursor(payload);
    let n = usize::try_from(c.u64()?).ok()?;
    // Every results schema starts with `row`, whose values differ from row to row (9 bytes a
    // row): a larger count is damage, not something to allocate.
    if n > payload.len() {
        return None;
    }
    let mut columns = Vec::with_capacity(schema.len());
    for col in schema {
        let mode = c.u8()?;
        let valid = c.valid(mode, n)?;
        columns.push(match col.ty {
            ColumnType::Int64 => ColumnData::Int64 {
                values: c.words(mode, n)?.into_iter().map(|w| w as i64).collect(),
                valid,
            },
            ColumnType::Float64 => ColumnData::Float64 {
                values: c.words(mode, n)?.into_iter().map(f64::from_bits).collect(),
                valid,
            },
            ColumnType::Bool => ColumnData::Bool {
                values: match mode {
                    0 => vec![false; n],
                    1 => vec![c.u8()? != 0; n],
                    _ => c.take(n)?.iter().map(|&b| b != 0).collect(),
                },
                valid,
            },
            ColumnType::Name | ColumnType::Text => {
                let (dict, keys) = match mode {
                    0 => (Vec::new(), vec![0; n]),
                    1 => (vec![c.str()?], vec![0; n]),
                    _ => {
                        let k = c.u32()? as usize;
                        let dict = (0..k).map(|_| c.str()).collect::<Option<Vec<_>>>()?;
                        let keys = (0..n).map(|_| c.u32()).collect::<Option<Vec<_>>>()?;
                        if keys
                            .iter()
                            .zip(&valid)
                            .any(|(&i, &ok)| ok && i as usize >= k)
                        {
                            return None;
                        }
                        (dict, keys)
                    }
                };
                ColumnData::strings(dict, keys, valid)
            }
        });
    }
    if !c.0.is_empty() {
        return None;
    }
    Some(RowBatch::from_columns(schema, columns, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schema() -> Vec<Column> {
        [
            ("row", ColumnType::Int64),
            ("control.kp", ColumnType::Float64),
            ("flag", ColumnType::Bool),
            ("status", ColumnType::Name),
            ("matrix", ColumnType::Text),
        ]
        .into_iter()
        .map(|(n, ty)| Column { name: n.into(), ty })
        .collect()
    }

    /// Rows with every mode: varying, constant and all-null columns, nulls among values.
    fn rows(from: i64, n: usize) -> RowBatch {
        let s = schema();
        let mut b = RowBatch::new(&s);
        for i in 0..n {
            let r = (from + i as i64).to_string();
            let kp = if i % 3 == 0 {
                String::new()
            } else {
                format!("{}", 0.1 * i as f64)
            };
            let status = if i % 2 == 0 { "ok" } else { "diverged" };
            b.push_cells([r.as_str(), &kp, "true", status, ""])
                .expect("cells of the schema's types");
        }
        b
    }

    #[test]
    fn rows_read_back_as_written_and_a_frame_cut_short_is_left_out() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.parquet.partial.rows");
        let mut j = JournalWriter::create(&path, &schema(), "# tag a\n").unwrap();
        j.record("# run 1\n").unwrap();
        let (a, b) = (rows(0, 7), rows(7, 1));
        j.rows(&a).unwrap();
        j.rows(&b).unwrap();
        j.record("# run 2").unwrap();
        j.tag("# tag b").unwrap();
        let whole = std::fs::metadata(&path).unwrap().len();
        j.rows(&rows(8, 5)).unwrap();
        drop(j);
        // Cut the last frame short, as a kill during its write would.
        let f = OpenOptions::new().write(true).open(&path).unwrap();
        f.set_len(std::fs::metadata(&path).unwrap().len() - 3)
            .unwrap();
        let mut got = Vec::new();
        let head = read_journal(
            &path,
            Some(&mut |b| {
                got.push(b);
                Ok(())
            }),
        )
        .unwrap();
        let counted = read_journal(&path, None).unwrap();
        assert_eq!(got, vec![a, b]);
        assert_eq!(head.schema, schema());
        assert_eq!(head.tags, vec!["# tag a", "# tag b"]);
        assert_eq!(head.records, vec!["# run 1", "# run 2"]);
        assert_eq!((head.rows, head.whole_len), (8, whole));
        assert_eq!(counted, head, "counting without decoding reads the same");
        // Continued after its whole frames, it reads as if never cut.
        let mut j = JournalWriter::continue_at(&path, head.whole_len).unwrap();
        let c = rows(8, 2);
        j.rows(&c).unwrap();
        let mut n = 0;
        let head = read_journal(
            &path,
            Some(&mut |b| {
                n += b.len();
                Ok(())
            }),
        )
        .unwrap();
        assert_eq!((n, head.rows), (10, 10));
    }

    #[test]
    fn a_cut_keeps_the_frames_before_the_rows_it_drops() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.parquet.partial.rows");
        let mut j = JournalWriter::create(&path, &schema(), "# tag a").unwrap();
        j.record("# run 1").unwrap();
        j.rows(&rows(0, 4)).unwrap();
        let after_first = std::fs::metadata(&path).unwrap().len();
        j.rows(&rows(4, 4)).unwrap();
        j.record("# run 2").unwrap();
        j.rows(&rows(8, 4)).unwrap();
        drop(j);
        let head = read_journal(&path, None).unwrap();
        // Inside the second frame: cut before it, its first rows to be written again.
        let cut = head.cut(6);
        assert_eq!(
            cut,
            Cut {
                offset: after_first,
                rows_before: 4,
                tags: 1,
                records: 1
            }
        );
        // At a frame's end: the records before the next frame stay.
        let cut = head.cut(8);
        assert_eq!((cut.rows_before, cut.records), (8, 2));
        // Everything: the whole journal.
        assert_eq!(head.cut(12).offset, head.whole_len);
        // Nothing: up to the first frame of rows (columns, identity, record).
        let first_rows = head.frames[3];
        assert_eq!(first_rows.0, b'R');
        assert_eq!(
            head.cut(0),
            Cut {
                offset: first_rows.1,
                rows_before: 0,
                tags: 1,
                records: 1
            }
        );
    }

    #[test]
    fn a_journal_has_its_header_whole_and_one_frame_of_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("h.parquet.partial.rows");
        let mut j = JournalWriter::create(&path, &schema(), "# tag").unwrap();
        assert!(!dir.path().join("h.parquet.partial.rows.tmp").exists());
        j.rows(&rows(0, 2)).unwrap();
        j.frame(b'S', |b| b.extend_from_slice(b"row\tfloat64\n"));
        j.flush().unwrap();
        let e = read_journal(&path, None).unwrap_err().to_string();
        assert!(e.contains("a second frame of columns"), "{e}");
    }

    #[test]
    fn a_file_that_is_not_a_journal_is_refused_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.partial.rows");
        std::fs::write(&path, "row,control.kp\n0,1\n").unwrap();
        let e = read_journal(&path, None).unwrap_err().to_string();
        assert!(
            e.contains("x.partial.rows") && e.contains("not a rows journal"),
            "{e}"
        );
    }
}
