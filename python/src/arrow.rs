//! The library's typed rows ([`RowBatch`]) as Arrow record batches, handed to Python through
//! the Arrow C data interface (`__arrow_c_array__`): the values move into Arrow's buffers,
//! never through text.

use arrow_array::{
    Array, ArrayRef, BooleanArray, DictionaryArray, Float64Array, Int32Array, Int64Array,
    RecordBatch, StringArray, StructArray,
};
use arrow_buffer::NullBuffer;
use arrow_schema::{DataType, Field, Schema};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyCapsule, PyTuple};
use std::collections::HashMap;
use std::sync::Arc;
use syncsweep::output::batch::{ColumnData, RowBatch};
use syncsweep::output::schema::ColumnType;

/// A record batch handed to Python by the Arrow PyCapsule interface: `pyarrow.record_batch(b)`
/// takes it without copying.
#[pyclass(module = "syncsweep._native", frozen)]
pub(crate) struct ArrowBatch {
    batch: RecordBatch,
}

#[pymethods]
impl ArrowBatch {
    /// The Arrow C data interface: `(schema capsule, array capsule)`.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_array__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let _ = requested_schema; // the batch is given in its own schema
        let data = StructArray::from(self.batch.clone()).to_data();
        let array = arrow_array::ffi::FFI_ArrowArray::new(&data);
        // A struct schema whose fields are the columns, with the table's metadata.
        let schema = arrow_schema::ffi::FFI_ArrowSchema::try_from(self.batch.schema().as_ref())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let s = PyCapsule::new_with_value(py, schema, c"arrow_schema")?;
        let a = PyCapsule::new_with_value(py, array, c"arrow_array")?;
        PyTuple::new(py, [s.into_any(), a.into_any()])
    }

    /// Rows.
    #[getter]
    fn num_rows(&self) -> usize {
        self.batch.num_rows()
    }
}

/// The Arrow type of a results column.
fn arrow_type(ty: ColumnType) -> DataType {
    match ty {
        ColumnType::Int64 => DataType::Int64,
        ColumnType::Float64 => DataType::Float64,
        ColumnType::Bool => DataType::Boolean,
        ColumnType::Name => {
            DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
        }
        ColumnType::Text => DataType::Utf8,
    }
}

fn nulls(valid: &[bool]) -> Option<NullBuffer> {
    valid
        .iter()
        .any(|v| !v)
        .then(|| NullBuffer::from(valid.to_vec()))
}

/// One typed column as an Arrow array; the values move into Arrow's buffers, not copied.
fn arrow_column(ty: ColumnType, c: ColumnData) -> ArrayRef {
    match c {
        ColumnData::Int64 { values, valid } => {
            Arc::new(Int64Array::new(values.into(), nulls(&valid)))
        }
        ColumnData::Float64 { values, valid } => {
            Arc::new(Float64Array::new(values.into(), nulls(&valid)))
        }
        ColumnData::Bool { values, valid } => {
            Arc::new(BooleanArray::new(values.as_slice().into(), nulls(&valid)))
        }
        ColumnData::Strings {
            dict, keys, valid, ..
        } if ty == ColumnType::Name => {
            let k: Vec<i32> = keys.into_iter().map(|k| k as i32).collect();
            let keys = Int32Array::new(k.into(), nulls(&valid));
            let values = StringArray::from_iter_values(dict.iter());
            Arc::new(
                DictionaryArray::try_new(keys, Arc::new(values))
                    .expect("keys index the dictionary"),
            )
        }
        ColumnData::Strings {
            dict, keys, valid, ..
        } => Arc::new(StringArray::from_iter(
            keys.iter()
                .zip(&valid)
                .map(|(&k, &ok)| ok.then(|| dict[k as usize].as_str())),
        )),
    }
}

/// `batch` as an Arrow record batch whose schema carries the comment lines `comments` (the
/// identity line and the run records) under the keys the Parquet files use.
pub(crate) fn record_batch(batch: RowBatch, comments: &[String]) -> PyResult<ArrowBatch> {
    let tag = comments.first().cloned().unwrap_or_default();
    let runs: Vec<&str> = comments.iter().skip(1).map(String::as_str).collect();
    let metadata = HashMap::from([
        ("syncsweep.tag".to_string(), tag),
        ("syncsweep.runs".to_string(), runs.join("\n")),
    ]);
    let fields: Vec<Field> = batch
        .schema
        .iter()
        .map(|c| Field::new(&c.name, arrow_type(c.ty), true))
        .collect();
    let schema = Arc::new(Schema::new(fields).with_metadata(metadata));
    let cols: Vec<ArrayRef> = batch
        .schema
        .iter()
        .zip(batch.columns)
        .map(|(c, d)| arrow_column(c.ty, d))
        .collect();
    let batch =
        RecordBatch::try_new(schema, cols).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(ArrowBatch { batch })
}
