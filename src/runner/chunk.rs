//! One chunk of a run: its rows built, stepped on the engine and formatted, in parallel.

use crate::engine::Engine;
use crate::error::Result;
use crate::model::Network;
use crate::output::batch::RowBatch;
use crate::output::csv::{RowFormat, StatusCounts};
use crate::output::schema::Column;
use crate::sweep::{Sweep, Value};
use rayon::prelude::*;

/// Computes rows `next..hi` on the engine and formats them (with `format`), as the threads'
/// pieces of whole lines in row order, and as typed columns (of `schema`, also the threads'
/// pieces in row order); adds their
/// statuses and robot steps to the run's totals.
pub(super) fn run_chunk(
    sweep: &Sweep,
    engine: &Engine,
    (format, schema): (Option<&RowFormat>, Option<&[Column]>),
    (next, hi): (u64, u64),
    counts: &mut StatusCounts,
    robot_steps: &mut u64,
) -> Result<(Vec<String>, Option<Vec<RowBatch>>)> {
    let (vals, nets): (Vec<Vec<Value>>, Vec<Network>) = engine
        .install(|| {
            (next..hi)
                .into_par_iter()
                .map(|r| {
                    let vals = sweep.assignment(r);
                    sweep.take_network(r, &vals).map(|n| (vals, n))
                })
                .collect::<Result<Vec<_>, _>>()
        })?
        .into_iter()
        .unzip();
    let metrics = engine.run_batch(&nets)?;
    let lines: Vec<String> = match format {
        Some(format) => engine.install(|| {
            metrics
                .par_iter()
                .zip(nets.par_iter().zip(vals.par_iter()))
                .enumerate()
                .fold(String::new, |mut out, (k, (m, (n, v)))| {
                    format.line(next + k as u64, v, m, n, &mut out);
                    out
                })
                .collect()
        }),
        None => Vec::new(),
    };
    let batch = schema.map(|schema| {
        let single = engine.precision() == "f32";
        // The threads' pieces, in row order.
        let pieces: Vec<RowBatch> = engine.install(|| {
            metrics
                .par_iter()
                .zip(nets.par_iter().zip(vals.par_iter()))
                .enumerate()
                // About one piece per thread: a piece has a column of its own per column.
                .with_min_len(((hi - next) as usize / engine.threads().max(1)).max(1))
                .fold(
                    || RowBatch::new(schema),
                    |mut b, (k, (m, (n, v)))| {
                        b.push_row(next + k as u64, v, m, n, single);
                        b
                    },
                )
                .collect()
        });
        pieces
    });
    for (m, n) in metrics.iter().zip(&nets) {
        counts.add(m.status);
        *robot_steps += m.steps * n.robots() as u64;
    }
    Ok((lines, batch))
}
