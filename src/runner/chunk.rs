//! One chunk of a run: its networks built and stepped on the engine, its rows into the sink.

use crate::engine::Engine;
use crate::error::Result;
use crate::model::Network;
use crate::output::csv::StatusCounts;
use crate::output::sink::{Rows, Sink};
use crate::sweep::{Sweep, Value};
use rayon::prelude::*;

/// What a chunk did.
pub(super) struct ChunkDone {
    /// Its rows by status.
    pub counts: StatusCounts,
    /// Integrator steps times robots, over its rows.
    pub robot_steps: u64,
}

/// Computes rows `next..hi` on the engine and writes them into `sink` (formatted or typed on
/// the engine's threads), on disk when this returns.
pub(super) fn run_chunk(
    sweep: &Sweep,
    engine: &Engine,
    sink: &mut Sink,
    (next, hi): (u64, u64),
) -> Result<ChunkDone> {
    let (params, nets): (Vec<Vec<Value>>, Vec<Network>) = engine
        .install(|| {
            (next..hi)
                .into_par_iter()
                .map(|r| {
                    let mut vals = sweep.assignment(r);
                    let net = sweep.take_network(r, &vals)?;
                    sweep.settle(&mut vals, &net);
                    Ok((vals, net))
                })
                .collect::<Result<Vec<_>, crate::sweep::SpecError>>()
        })?
        .into_iter()
        .unzip();
    let metrics = engine.run_batch(&nets)?;
    let rows = Rows {
        first: next,
        params: &params,
        nets: &nets,
        metrics: &metrics,
    };
    engine.install(|| sink.write(&rows))?;
    let mut done = ChunkDone {
        counts: StatusCounts::default(),
        robot_steps: 0,
    };
    for (m, n) in metrics.iter().zip(&nets) {
        done.counts.add(m.status);
        done.robot_steps += m.steps * n.robots() as u64;
    }
    Ok(done)
}
