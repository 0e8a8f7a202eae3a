//! `--front FILE`: each search's front, the feasible candidates that no other candidate the
//! search evaluated dominates (an archive of every generation, not the last population), one
//! row per candidate: its search, grid point and search keys, where it was found, each
//! objective's aggregate over its draws, and whether it is the search's knee
//! ([`crate::stats::pareto::knee`]). CSV or Parquet by the extension, with the identity line
//! and run record of every results file, written whole (a temporary file renamed onto it).

use super::{dimensions, evaluations::objective_names, Best, OptimizeReport};
use crate::engine::Engine;
use crate::error::Result;
use crate::output::batch::RowBatch;
use crate::output::csv::{FileTag, SearchBlock};
use crate::output::error::Contents;
use crate::output::schema::front_schema;
use crate::output::sink::{Durability, Layout, Policy, Sink, Target};
use crate::sweep::{Sweep, Value};
use std::path::Path;

/// Writes the fronts of `report` (a search of `sweep` of several objectives) to `path`.
pub fn write(
    sweep: &Sweep,
    engine: &Engine,
    (report, block): (&OptimizeReport, Option<SearchBlock>),
    path: &Path,
) -> Result<()> {
    let spec = &report.spec;
    let mut params: Vec<usize> = (0..sweep.params.len())
        .filter(|&i| sweep.params[i].values.is_axis())
        .collect();
    let keys: Vec<usize> = dimensions(sweep).iter().map(|d| d.index).collect();
    params.retain(|i| !keys.contains(i));
    params.extend(&keys);
    let objectives = objective_names(spec);
    let schema = front_schema(sweep, &params, &objectives);
    let mut batch = RowBatch::new(&schema);
    for v in &report.volumes {
        let front: Vec<&Best> = report
            .best
            .iter()
            .filter(|b| b.search == v.search)
            .collect();
        let knee = super::knee(&front, spec);
        for (k, b) in front.iter().enumerate() {
            let mut row = vec![Value::Int(b.search as i64)];
            row.extend(params.iter().map(|&i| b.params[i].clone()));
            row.push(Value::Int(b.generation as i64));
            row.push(Value::Int(b.candidate as i64));
            row.extend(
                b.objectives
                    .iter()
                    .map(|o| o.map_or(Value::Unset, Value::Num)),
            );
            row.push(Value::Bool(knee == Some(k)));
            batch.push_values(&row);
        }
    }
    let tag = FileTag::of_search(sweep, engine.maker(), block);
    let layout = Layout::of_rows(Contents::Front, tag, schema, Durability::Whole);
    let policy = Policy {
        force: true,
        ..Policy::default()
    };
    let mut sink = Sink::open(Target::File(path.to_path_buf()), layout, policy)?;
    let record = engine
        .run_record(&sweep.file, (0, batch.len() as u64))
        .line();
    sink.begin(0, Some(&record))?;
    sink.write_batch(&batch)?;
    sink.finish()?;
    Ok(())
}
