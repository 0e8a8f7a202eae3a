//! Results rows as typed columns: what the Parquet writer and the Python package's Arrow
//! tables are built from, straight from the engine's values (no text in between), or from a
//! results CSV's cells, parsed by the column types of [`super::schema`].
//!
//! A value is the one the CSV cell of the same row reads back to: metrics of an `f32` engine
//! are the `f64` of their shortest `f32` decimal, sample times of fixed-step runs are `k dt`
//! as `csv::clean_time` writes them. So a table built here equals, value for value,
//! the results file read back.

use super::csv::clean_time;
use super::schema::{Column, ColumnType};
use crate::model::Network;
use crate::physics::metrics::{Cell, Metrics, METRIC_COLUMNS};
use crate::sweep::Value;
use parquet::record::Field;
use rustc_hash::FxHashMap;
use std::fmt;

/// The values of one column, nulls marked in `valid` (a null's place in `values` holds a
/// default).
#[derive(Clone, Debug, PartialEq)]
pub enum ColumnData {
    /// [`ColumnType::Int64`].
    Int64 {
        /// The values.
        values: Vec<i64>,
        /// `false` where the cell is null.
        valid: Vec<bool>,
    },
    /// [`ColumnType::Float64`].
    Float64 {
        /// The values.
        values: Vec<f64>,
        /// `false` where the cell is null.
        valid: Vec<bool>,
    },
    /// [`ColumnType::Bool`].
    Bool {
        /// The values.
        values: Vec<bool>,
        /// `false` where the cell is null.
        valid: Vec<bool>,
    },
    /// [`ColumnType::Name`] and [`ColumnType::Text`]: each distinct string once, and per row
    /// its index (a results column holds few distinct names).
    Strings {
        /// The distinct strings, in order of first appearance.
        dict: Vec<String>,
        /// Per row, the index of its string in `dict`.
        keys: Vec<u32>,
        /// `false` where the cell is null.
        valid: Vec<bool>,
        /// Where each string of `dict` is.
        index: FxHashMap<String, u32>,
    },
}

impl ColumnData {
    /// A string column of the distinct strings `dict` and, per row, the index of its string
    /// (`keys`) and whether it is not null (`valid`).
    pub(crate) fn strings(dict: Vec<String>, keys: Vec<u32>, valid: Vec<bool>) -> ColumnData {
        let index = dict
            .iter()
            .enumerate()
            .map(|(k, s)| (s.clone(), k as u32))
            .collect();
        ColumnData::Strings {
            dict,
            keys,
            valid,
            index,
        }
    }

    fn new(ty: ColumnType) -> ColumnData {
        match ty {
            ColumnType::Int64 => ColumnData::Int64 {
                values: Vec::new(),
                valid: Vec::new(),
            },
            ColumnType::Float64 => ColumnData::Float64 {
                values: Vec::new(),
                valid: Vec::new(),
            },
            ColumnType::Bool => ColumnData::Bool {
                values: Vec::new(),
                valid: Vec::new(),
            },
            ColumnType::Name | ColumnType::Text => ColumnData::Strings {
                dict: Vec::new(),
                keys: Vec::new(),
                valid: Vec::new(),
                index: FxHashMap::default(),
            },
        }
    }

    fn reserve(&mut self, n: usize) {
        match self {
            ColumnData::Int64 { values, valid } => {
                values.reserve(n);
                valid.reserve(n);
            }
            ColumnData::Float64 { values, valid } => {
                values.reserve(n);
                valid.reserve(n);
            }
            ColumnData::Bool { values, valid } => {
                values.reserve(n);
                valid.reserve(n);
            }
            ColumnData::Strings { keys, valid, .. } => {
                keys.reserve(n);
                valid.reserve(n);
            }
        }
    }

    /// `false` where the cell is null.
    pub fn valid(&self) -> &[bool] {
        match self {
            ColumnData::Int64 { valid, .. }
            | ColumnData::Float64 { valid, .. }
            | ColumnData::Bool { valid, .. }
            | ColumnData::Strings { valid, .. } => valid,
        }
    }

    fn push_null(&mut self) {
        match self {
            ColumnData::Int64 { values, valid } => {
                values.push(0);
                valid.push(false);
            }
            ColumnData::Float64 { values, valid } => {
                values.push(0.0);
                valid.push(false);
            }
            ColumnData::Bool { values, valid } => {
                values.push(false);
                valid.push(false);
            }
            ColumnData::Strings { keys, valid, .. } => {
                keys.push(0);
                valid.push(false);
            }
        }
    }

    fn push_int(&mut self, x: i64) {
        match self {
            ColumnData::Int64 { values, valid } => {
                values.push(x);
                valid.push(true);
            }
            ColumnData::Float64 { .. } => self.push_float(Some(x as f64)),
            _ => self.push_str(&x.to_string()),
        }
    }

    fn push_float(&mut self, x: Option<f64>) {
        match (self, x) {
            (ColumnData::Float64 { values, valid }, Some(x)) => {
                values.push(x);
                valid.push(true);
            }
            (c, _) => c.push_null(),
        }
    }

    fn push_bool(&mut self, b: bool) {
        match self {
            ColumnData::Bool { values, valid } => {
                values.push(b);
                valid.push(true);
            }
            _ => self.push_str(if b { "true" } else { "false" }),
        }
    }

    fn push_str(&mut self, s: &str) {
        match self {
            ColumnData::Strings {
                dict,
                keys,
                valid,
                index,
            } => {
                // Most string columns hold one value on every row: no hashing for a repeat.
                if let (Some(&last), Some(true)) = (keys.last(), valid.last()) {
                    if dict[last as usize] == s {
                        keys.push(last);
                        valid.push(true);
                        return;
                    }
                }
                let k = match index.get(s) {
                    Some(&k) => k,
                    None => {
                        let k = dict.len() as u32;
                        dict.push(s.to_string());
                        index.insert(s.to_string(), k);
                        k
                    }
                };
                keys.push(k);
                valid.push(true);
            }
            other => other.push_null(),
        }
    }

    fn push_value(&mut self, v: &Value) {
        match v {
            Value::Num(x) => self.push_float(Some(*x)),
            Value::Int(i) => self.push_int(*i),
            Value::Str(s) => self.push_str(s),
            Value::Bool(b) => self.push_bool(*b),
            m @ Value::Matrix(_) => self.push_str(&m.to_string()),
            Value::Unset => self.push_null(),
        }
    }

    /// Appends rows `range` of `from`, a column of the same type.
    fn append(&mut self, from: &ColumnData, range: std::ops::Range<usize>) {
        match (self, from) {
            (
                ColumnData::Int64 { values, valid },
                ColumnData::Int64 {
                    values: v,
                    valid: ok,
                },
            ) => {
                values.extend_from_slice(&v[range.clone()]);
                valid.extend_from_slice(&ok[range]);
            }
            (
                ColumnData::Float64 { values, valid },
                ColumnData::Float64 {
                    values: v,
                    valid: ok,
                },
            ) => {
                values.extend_from_slice(&v[range.clone()]);
                valid.extend_from_slice(&ok[range]);
            }
            (
                ColumnData::Bool { values, valid },
                ColumnData::Bool {
                    values: v,
                    valid: ok,
                },
            ) => {
                values.extend_from_slice(&v[range.clone()]);
                valid.extend_from_slice(&ok[range]);
            }
            (
                to @ ColumnData::Strings { .. },
                ColumnData::Strings {
                    dict,
                    keys,
                    valid: ok,
                    ..
                },
            ) => {
                // Each string of `from`'s dictionary looked up once, not once per row.
                let mut map: Vec<Option<u32>> = vec![None; dict.len()];
                for i in range {
                    if !ok[i] {
                        to.push_null();
                        continue;
                    }
                    let k = keys[i] as usize;
                    match map[k] {
                        Some(mapped) => {
                            if let ColumnData::Strings { keys, valid, .. } = to {
                                keys.push(mapped);
                                valid.push(true);
                            }
                        }
                        None => {
                            to.push_str(&dict[k]);
                            if let ColumnData::Strings { keys, .. } = to {
                                map[k] = keys.last().copied();
                            }
                        }
                    }
                }
            }
            (to, _) => unreachable!("columns of different types: {to:?}"),
        }
    }

    /// Appends the cell `text` of a results CSV (empty: null), parsed as this column's type.
    fn push_text(&mut self, text: &str) -> Result<(), &'static str> {
        if text.is_empty() {
            self.push_null();
            return Ok(());
        }
        match self {
            ColumnData::Int64 { .. } => {
                self.push_int(text.parse().map_err(|_| "an integer")?);
            }
            ColumnData::Float64 { .. } => {
                self.push_float(Some(text.parse().map_err(|_| "a number")?));
            }
            ColumnData::Bool { .. } => match text {
                "true" => self.push_bool(true),
                "false" => self.push_bool(false),
                _ => return Err("true or false"),
            },
            ColumnData::Strings { .. } => self.push_str(text),
        }
        Ok(())
    }

    /// The cell of row `i` as the CSV writes it (empty for a null).
    pub fn text(&self, i: usize) -> String {
        if !self.valid()[i] {
            return String::new();
        }
        match self {
            ColumnData::Int64 { values, .. } => values[i].to_string(),
            ColumnData::Float64 { values, .. } => {
                let mut s = String::new();
                super::csv::shortest(values[i], false, &mut s);
                s
            }
            ColumnData::Bool { values, .. } => values[i].to_string(),
            ColumnData::Strings { dict, keys, .. } => dict[keys[i] as usize].clone(),
        }
    }
}

/// A cell of a results CSV that does not hold its column's type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct CellError {
    /// The column's name.
    pub column: String,
    /// 0-based index of the row among the rows read.
    pub index: usize,
    /// The cell.
    pub text: String,
    /// What the column holds ("a number").
    pub expected: &'static str,
}

impl fmt::Display for CellError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "column {}: data row {} holds {:?}, not {}",
            self.column,
            self.index + 1,
            self.text,
            self.expected
        )
    }
}

/// Rows of one results file (or a block of them), as typed columns.
#[derive(Clone, Debug, PartialEq)]
pub struct RowBatch {
    /// The columns' names and types.
    pub schema: Vec<Column>,
    /// The values, one entry per column of `schema`.
    pub columns: Vec<ColumnData>,
    len: usize,
}

impl RowBatch {
    /// No rows yet, of the columns `schema`.
    pub fn new(schema: &[Column]) -> RowBatch {
        RowBatch {
            schema: schema.to_vec(),
            columns: schema.iter().map(|c| ColumnData::new(c.ty)).collect(),
            len: 0,
        }
    }

    /// No rows yet, of the columns `schema`, with room for `rows` rows.
    pub fn with_capacity(schema: &[Column], rows: usize) -> RowBatch {
        let mut b = RowBatch::new(schema);
        for c in &mut b.columns {
            c.reserve(rows);
        }
        b
    }

    /// The batch of `len` rows whose columns (of `schema`, in order) are `columns`.
    pub(crate) fn from_columns(
        schema: &[Column],
        columns: Vec<ColumnData>,
        len: usize,
    ) -> RowBatch {
        debug_assert_eq!(schema.len(), columns.len());
        debug_assert!(columns.iter().all(|c| c.valid().len() == len));
        RowBatch {
            schema: schema.to_vec(),
            columns,
            len,
        }
    }

    /// Rows held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no row.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends row `row`, whose parameter values are `params` (in [`crate::sweep::Sweep::columns`]
    /// order) and network `net`, with the metrics `m` that an engine computed in `f32`
    /// (`single`) or `f64`. The schema must be the sweep's ([`super::schema::sweep_schema`]).
    pub(crate) fn push_row(
        &mut self,
        row: u64,
        params: &[Value],
        m: &Metrics,
        net: &Network,
        single: bool,
    ) {
        debug_assert_eq!(self.columns.len(), 1 + params.len() + METRIC_COLUMNS.len());
        let mut cols = self.columns.iter_mut();
        cols.next().expect("the row column").push_int(row as i64);
        for (v, c) in params.iter().zip(&mut cols) {
            c.push_value(v);
        }
        for (mc, c) in METRIC_COLUMNS.iter().zip(cols) {
            match (mc.cell)(m, net) {
                Cell::Value(v) => c.push_float(v.map(|v| precise(v, single))),
                Cell::Time(t) => c.push_float(t.map(|t| {
                    let v = clean_time(t, &net.stepping, single);
                    if single && v == f64::from(t as f32) {
                        precise(v, true)
                    } else {
                        v
                    }
                })),
                Cell::Count(k) => c.push_int(k as i64),
                Cell::Name(s) => c.push_str(s),
            }
        }
        self.len += 1;
    }

    /// Appends a row of parameter values, one per column in schema order.
    pub(crate) fn push_values(&mut self, values: &[Value]) {
        debug_assert_eq!(values.len(), self.columns.len());
        for (v, c) in values.iter().zip(&mut self.columns) {
            c.push_value(v);
        }
        self.len += 1;
    }

    /// Appends a row of a results CSV, its cells in schema order.
    pub(crate) fn push_cells<'a>(
        &mut self,
        cells: impl IntoIterator<Item = &'a str>,
    ) -> Result<(), CellError> {
        let mut n = 0;
        for ((text, c), col) in cells.into_iter().zip(&mut self.columns).zip(&self.schema) {
            c.push_text(text).map_err(|expected| CellError {
                column: col.name.clone(),
                index: self.len,
                text: text.to_string(),
                expected,
            })?;
            n += 1;
        }
        // A short record (which the CSV reader refuses before this) reads as nulls.
        for c in &mut self.columns[n..] {
            c.push_null();
        }
        self.len += 1;
        Ok(())
    }

    /// Appends a row of a Parquet results file, its values in schema order; a value not of its
    /// column's type is read as its CSV cell would be.
    pub(crate) fn push_fields<'a>(
        &mut self,
        fields: impl IntoIterator<Item = &'a Field>,
    ) -> Result<(), CellError> {
        let mut n = 0;
        for ((f, c), col) in fields.into_iter().zip(&mut self.columns).zip(&self.schema) {
            match (f, &*c) {
                (Field::Null, _) => c.push_null(),
                (Field::Long(i), ColumnData::Int64 { .. }) => c.push_int(*i),
                (Field::Double(x), ColumnData::Float64 { .. }) => c.push_float(Some(*x)),
                (Field::Bool(b), ColumnData::Bool { .. }) => c.push_bool(*b),
                (Field::Str(s), ColumnData::Strings { .. }) => c.push_str(s),
                (other, _) => {
                    let text = cell_text(other);
                    c.push_text(&text).map_err(|expected| CellError {
                        column: col.name.clone(),
                        index: self.len,
                        text,
                        expected,
                    })?;
                }
            }
            n += 1;
        }
        for c in &mut self.columns[n..] {
            c.push_null();
        }
        self.len += 1;
        Ok(())
    }

    /// Appends rows `range` of `from`, whose schema is this batch's.
    pub fn append_rows(&mut self, from: &RowBatch, range: std::ops::Range<usize>) {
        use rayon::prelude::*;
        debug_assert_eq!(self.schema, from.schema);
        // Column by column on the threads: a table of a million rows is a gigabyte to copy.
        self.columns
            .par_iter_mut()
            .zip(&from.columns)
            .for_each(|(to, c)| to.append(c, range.clone()));
        self.len += range.len();
    }

    /// Moves the rows out, leaving the batch empty (same schema).
    pub fn take(&mut self) -> RowBatch {
        std::mem::replace(self, RowBatch::new(&self.schema))
    }
}

/// The samples of `trace` as typed columns ([`super::trace::TraceCsv::header`]'s, every one
/// a float), the values its trace CSV reads back to (`single`: computed in `f32`).
pub fn trace_batch(trace: &super::trace::Trace, single: bool) -> RowBatch {
    use super::trace::TraceCsv;
    let schema: Vec<Column> = trace
        .header()
        .into_iter()
        .map(|name| Column {
            name,
            ty: ColumnType::Float64,
        })
        .collect();
    let mut b = RowBatch::new(&schema);
    let mut row = Vec::with_capacity(schema.len());
    for p in &trace.points {
        row.clear();
        let t = clean_time(p.t, &trace.stepping, single);
        row.push(if single && t == f64::from(p.t as f32) {
            precise(t, true)
        } else {
            t
        });
        row.extend(p.p_des.iter().map(|&x| precise(x, single)));
        for i in 0..trace.robots {
            for x in [p.q[i], p.q_dot[i], p.p[i], p.tau[i]] {
                row.extend(x.iter().map(|&v| precise(v, single)));
            }
        }
        row.push(precise(p.sync_err, single));
        row.push(precise(p.track_err, single));
        row.extend(p.m_hat.iter().map(|&m| precise(m, single)));
        for (c, &x) in b.columns.iter_mut().zip(&row) {
            c.push_float(Some(x));
        }
        b.len += 1;
    }
    b
}

/// A Parquet value as the CSV writes it.
pub(crate) fn cell_text(f: &Field) -> String {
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

/// `v` as its CSV cell reads back: for an `f32` engine, the `f64` of the shortest decimal of
/// `v as f32` (which is not `f64::from(v as f32)` in general).
fn precise(v: f64, single: bool) -> f64 {
    if single && v.is_finite() {
        let mut s = String::new();
        super::csv::shortest(v, true, &mut s);
        s.parse().unwrap_or(v)
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::schema::sweep_schema;
    use crate::sweep::Sweep;

    #[test]
    fn a_row_reads_back_from_its_csv_line_to_the_same_values() {
        let text = "[network]\nrobots = 3\ntopology = [\"ring\", \"complete\"]\ncoupling = [0.5, 2.0]\n[integrator]\nduration = 0.05\n[initial]\nkind = \"random\"\n[metrics]\neps_sync = 1e-9\n";
        let sweep = Sweep::from_toml_str(text, "t.toml").unwrap();
        let schema = sweep_schema(&sweep);
        let format = crate::output::csv::RowFormat::new(&sweep, "f64");
        for single in [false, true] {
            let mut typed = RowBatch::new(&schema);
            let mut lines = String::new();
            for row in 0..sweep.rows() {
                let vals = sweep.assignment(row);
                let net = sweep.network(row).unwrap();
                let m = crate::engine::cpu::simulate(&net);
                typed.push_row(row, &vals, &m, &net, single);
                let f = if single {
                    crate::output::csv::RowFormat::new(&sweep, "f32")
                } else {
                    format.clone()
                };
                f.line(row, &vals, &m, &net, &mut lines);
            }
            let mut read = RowBatch::new(&schema);
            let mut r = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(lines.as_bytes());
            for rec in r.records() {
                read.push_cells(rec.unwrap().iter()).unwrap();
            }
            assert_eq!(read.len(), sweep.rows() as usize);
            for (c, (a, b)) in schema.iter().zip(typed.columns.iter().zip(&read.columns)) {
                for i in 0..read.len() {
                    assert_eq!(a.text(i), b.text(i), "{} row {i} (f32: {single})", c.name);
                }
                assert_eq!(a.valid(), b.valid(), "{}", c.name);
            }
            // Nothing settles below 1e-9 m in 0.05 s: a null, of a float column.
            let sync = schema.iter().position(|c| c.name == "sync_time").unwrap();
            assert!(
                matches!(&read.columns[sync], ColumnData::Float64 { valid, .. } if valid.iter().all(|v| !v))
            );
        }
    }

    #[test]
    fn a_cell_of_the_wrong_type_names_its_column_and_row() {
        let schema = crate::output::schema::header_schema(&["row".into(), "control.kp".into()]);
        let mut b = RowBatch::new(&schema);
        b.push_cells(["0", "100.0"]).unwrap();
        let e = b.push_cells(["1", "fast"]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "column control.kp: data row 2 holds \"fast\", not a number"
        );
    }
}
