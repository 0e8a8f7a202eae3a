//! Finished rows turned into what a file takes, on the threads of the pool the caller runs
//! in (the engine's, so that `--threads` bounds the cores a run takes): CSV lines, or typed
//! columns.

use super::Rows;
use crate::output::batch::RowBatch;
use crate::output::csv::RowFormat;
use crate::output::schema::Column;
use rayon::prelude::*;

/// The rows as CSV lines, the threads' pieces of whole lines in row order (not copied into one
/// buffer).
pub(super) fn lines(rows: &Rows, format: &RowFormat) -> Vec<String> {
    rows.metrics
        .par_iter()
        .zip(rows.nets.par_iter().zip(rows.params.par_iter()))
        .enumerate()
        .fold(String::new, |mut out, (k, (m, (n, v)))| {
            format.line(rows.first + k as u64, v, m, n, &mut out);
            out
        })
        .collect()
}

/// The rows as typed columns of `schema`, about one piece per thread (a piece has a column of
/// its own per column), in row order.
pub(super) fn batches(rows: &Rows, schema: &[Column], single: bool) -> Vec<RowBatch> {
    let n = rows.metrics.len();
    let threads = rayon::current_num_threads().max(1);
    rows.metrics
        .par_iter()
        .zip(rows.nets.par_iter().zip(rows.params.par_iter()))
        .enumerate()
        .with_min_len((n / threads).max(1))
        .fold(
            || RowBatch::new(schema),
            |mut b, (k, (m, (net, v)))| {
                b.push_row(rows.first + k as u64, v, m, net, single);
                b
            },
        )
        .collect()
}
