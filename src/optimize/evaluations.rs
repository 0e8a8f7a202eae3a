//! A search's evaluations file: the identity line, the header, a run record per session, then
//! one row per evaluation (candidate and draw), a generation at a time, written through
//! [`crate::output::sink`] like a sweep's rows. It is also the search's checkpoint:
//! `--resume` reads the finished rows back, and the search replays its generations from them
//! (no state file).

use super::{Dimension, OptimizeSpec};
use crate::engine::Engine;
use crate::error::Result;
use crate::output::batch::{ColumnData, RowBatch};
use crate::output::csv::{FileTag, RowFormat, SearchBlock};
use crate::output::error::Contents;
use crate::output::provenance::{finished_record, is_finished_record};
use crate::output::schema::{self, search_columns, search_schema};
use crate::output::sink::{Layout, Policy, Rows, Sink, Target};
use crate::sweep::Sweep;
use std::path::Path;

/// What a finished row says of its candidate.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct DoneRow {
    pub(super) search: u64,
    pub(super) generation: u64,
    pub(super) candidate: u64,
    pub(super) draw: u64,
    /// Each objective's aggregate over the candidate's draws.
    pub(super) objectives: Vec<Option<f64>>,
    pub(super) violation: f64,
    pub(super) feasible: bool,
    /// The values of the search keys.
    pub(super) keys: Vec<f64>,
}

/// The evaluations file being written.
pub(super) struct Evaluations {
    sink: Sink,
    record: String,
    /// The rows a resumed file already holds, in order.
    pub(super) done: Vec<DoneRow>,
}

impl Evaluations {
    /// Opens `out` for `sweep`'s evaluations (its parameter at `varying` written per row: the
    /// draws set it; of the searches `block` of a shard): a new file, or with `--resume` the
    /// rows of an earlier session of the same search, shard and maker.
    pub(super) fn open(
        sweep: &Sweep,
        engine: &Engine,
        (spec, dims): (&OptimizeSpec, &[Dimension]),
        (varying, block): (usize, Option<SearchBlock>),
        out: &Path,
        policy: Policy,
    ) -> Result<Evaluations> {
        let tag = FileTag::of_search(sweep, engine.maker(), block);
        let objectives = objective_names(spec);
        let format = RowFormat::new(sweep, engine.precision())
            .varying(varying)
            .with_extra(search_columns(&objectives, true).len());
        let schema = search_schema(sweep, &objectives);
        let mut layout = Layout::new(Contents::Evaluations, tag, schema, format);
        layout.restore = true;
        let sink = Sink::open(Target::File(out.to_path_buf()), layout, policy)?;
        let done = match sink.restored() {
            Some(rows) => done_rows(rows, spec, dims),
            None => Vec::new(),
        };
        Ok(Evaluations {
            sink,
            record: engine.run_record(&sweep.file, (0, 0)).line(),
            done,
        })
    }

    /// Starts this session's rows at row `row` (the rows from it on are dropped: a
    /// generation that a kill cut short is evaluated again), after its run record; without
    /// one (`record` false) where the session adds no row, so that resuming a finished
    /// search leaves its file as it was.
    pub(super) fn begin(&mut self, row: usize, record: bool) -> Result<()> {
        let keep = (row as u64).min(self.sink.done());
        self.sink
            .begin(keep, record.then_some(self.record.as_str()))?;
        self.done.truncate(row);
        Ok(())
    }

    /// Appends one generation's rows, whole.
    pub(super) fn write(&mut self, rows: &Rows) -> Result<()> {
        Ok(self.sink.write(rows)?)
    }

    /// Makes the file whole (a Parquet file's footer) and ends it with the record that says
    /// its search finished ([`finished_record`]), or, `interrupted`, leaves it for `--resume`
    /// without one.
    pub(super) fn finish(mut self, interrupted: bool) -> Result<()> {
        if interrupted {
            self.sink.stop()?;
        } else {
            // A finished search resumed adds nothing: its record stays the last line.
            let last = self.sink.comments().last();
            if !last.is_some_and(|c| is_finished_record(c)) {
                self.sink.record(&finished_record())?;
            }
            self.sink.finish()?;
        }
        Ok(())
    }
}

/// The metrics of `spec`'s objectives and their directions, in order.
pub(super) fn objective_names(spec: &OptimizeSpec) -> Vec<(&'static str, bool)> {
    spec.objectives
        .iter()
        .map(|o| (o.metric, o.maximize))
        .collect()
}

/// The column of objective `k` of `spec`: `opt.objective` alone, `opt.minimize.METRIC` or
/// `opt.maximize.METRIC` among several.
fn objective_column(spec: &OptimizeSpec, k: usize) -> String {
    if spec.several() {
        let o = &spec.objectives[k];
        schema::objective_column(o.metric, o.maximize)
    } else {
        "opt.objective".into()
    }
}

/// What the rows of a resumed file say of their candidates.
fn done_rows(rows: &RowBatch, spec: &OptimizeSpec, dims: &[Dimension]) -> Vec<DoneRow> {
    let col = |name: &str| {
        let i = rows
            .schema
            .iter()
            .position(|c| c.name == name)
            .expect("an evaluations file's column");
        &rows.columns[i]
    };
    let int = |name: &str, i: usize| match col(name) {
        ColumnData::Int64 { values, .. } => values[i] as u64,
        _ => unreachable!("{name} is a column of integers"),
    };
    let real = |name: &str, i: usize| match col(name) {
        ColumnData::Float64 { values, valid } => valid[i].then_some(values[i]),
        _ => unreachable!("{name} is a column of reals"),
    };
    let feasible = match col("opt.feasible") {
        ColumnData::Bool { values, .. } => values,
        _ => unreachable!("opt.feasible is a column of flags"),
    };
    (0..rows.len())
        .map(|i| DoneRow {
            search: int("opt.search", i),
            generation: int("opt.generation", i),
            candidate: int("opt.candidate", i),
            draw: int("opt.draw", i),
            objectives: (0..spec.objectives.len())
                .map(|k| real(&objective_column(spec, k), i))
                .collect(),
            violation: real("opt.violation", i).unwrap_or(f64::INFINITY),
            feasible: feasible[i],
            keys: dims
                .iter()
                .map(|d| real(&d.name, i).unwrap_or(f64::NAN))
                .collect(),
        })
        .collect()
}
