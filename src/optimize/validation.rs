//! `--validate N`: each search's best candidate, and `[optimize] reference` at its grid
//! point, on N draws of the plant and the start that the search never saw (draws `draws ..
//! draws + N`), their rows written to `OUT.validate.EXT` (the evaluations file's columns, with
//! `opt.role` saying `best` or `reference`) through the sink, with the provenance of every
//! results file, so that the held-out figures come from a file a reader can rerun
//! (`--best-draws validate` pins them).

use super::{held, reference_point, score, Best, Held, Plan};
use crate::engine::Engine;
use crate::error::Result;
use crate::model::Network;
use crate::output::csv::{FileTag, RowFormat};
use crate::output::error::Contents;
use crate::output::schema::{search_columns, validation_schema};
use crate::output::sink::{Durability, Layout, Policy, Rows, Sink, Target};
use crate::physics::metrics::Metrics;
use crate::sweep::Value;
use std::path::{Path, PathBuf};

/// The validation file of the evaluations file `out`: `tune.csv` -> `tune.validate.csv`.
pub fn path(out: &Path) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("out".into(), |s| s.to_string_lossy());
    let name = match out.extension() {
        Some(e) => format!("{stem}.validate.{}", e.to_string_lossy()),
        None => format!("{stem}.validate"),
    };
    out.with_file_name(name)
}

/// Scores each best candidate (and the reference at its grid point) on `n` held-out draws,
/// records it in `best`, and writes the rows to `file`.
pub(super) fn validate(
    plan: &Plan,
    engine: &Engine,
    best: &mut [Best],
    n: usize,
    file: &Path,
) -> Result<()> {
    let reference = reference_point(plan.sweep, &plan.spec, &plan.dims)?;
    let first = plan.spec.draws as u64;
    // (the search's best, its role, its parameter values): the bests (every front point),
    // then one reference per search, in the order of the pinned file's zip.
    let firsts = super::first_of_each_search(best);
    let mut candidates: Vec<(&Best, &'static str, Vec<Value>)> =
        best.iter().map(|b| (b, "best", b.params.clone())).collect();
    if let Some(u) = &reference {
        for &i in &firsts {
            candidates.push((&best[i], "reference", plan.values(&best[i].params, u, 0)));
        }
    }
    let mut params = Vec::new();
    let mut nets = Vec::new();
    for (_, _, p) in &candidates {
        for j in first..first + n as u64 {
            let mut v = p.clone();
            plan.on_draw(&mut v, j);
            let net = plan.sweep.network_of(0, &v)?;
            plan.sweep.settle(&mut v, &net);
            params.push(v);
            nets.push(net);
        }
    }
    let metrics = engine.run_batch(&nets)?;
    let mut scores = Vec::new();
    for (k, (b, role, _)) in candidates.iter().enumerate() {
        let rows: Vec<(Metrics, &Network)> = (k * n..(k + 1) * n)
            .map(|i| (metrics[i], &nets[i]))
            .collect();
        let sc = score(&plan.spec, &rows);
        let feasible = sc.violation == 0.0;
        for (j, cells) in params[k * n..(k + 1) * n].iter_mut().enumerate() {
            cells.extend([
                Value::Int(b.search as i64),
                Value::Int(b.generation as i64),
                Value::Int(b.candidate as i64),
                Value::Int((first + j as u64) as i64),
            ]);
            cells.extend(
                sc.objectives
                    .iter()
                    .map(|o| o.map_or(Value::Unset, Value::Num)),
            );
            cells.extend([
                Value::Num(sc.violation),
                Value::Bool(feasible),
                Value::Str(role),
            ]);
        }
        scores.push(Held {
            objectives: sc.objectives,
            feasible,
            draws: n,
            held: held(&plan.spec, &rows),
        });
    }
    let points = best.len();
    for (k, b) in best.iter_mut().enumerate() {
        b.validated = Some(scores[k].clone());
        if reference.is_some() {
            let of_search = firsts
                .iter()
                .rposition(|&i| i <= k)
                .expect("the first point of every search is listed");
            b.reference = Some(scores[points + of_search].clone());
        }
    }
    write(plan, engine, file, (&params, &nets, &metrics))
}

/// The held-out rows into `file`, whole (a temporary file renamed onto it).
fn write(
    plan: &Plan,
    engine: &Engine,
    file: &Path,
    (params, nets, metrics): (&[Vec<Value>], &[Network], &[Metrics]),
) -> Result<()> {
    let sweep = plan.sweep;
    let tag = FileTag::of_search(sweep, engine.maker(), plan.block.clone());
    let objectives = super::evaluations::objective_names(&plan.spec);
    let extra = search_columns(&objectives, false).len() + 1;
    let format = RowFormat::new(sweep, engine.precision())
        .varying(plan.plant_seed)
        .varying(plan.initial_seed)
        .with_extra(extra);
    let mut layout = Layout::new(
        Contents::Validation,
        tag,
        validation_schema(sweep, &objectives),
        format,
    );
    layout.durability = Durability::Whole;
    let policy = Policy {
        force: true,
        ..Policy::default()
    };
    let mut sink = Sink::open(Target::File(file.to_path_buf()), layout, policy)?;
    let record = engine
        .run_record(&sweep.file, (0, params.len() as u64))
        .line();
    sink.begin(0, Some(&record))?;
    sink.write(&Rows {
        first: 0,
        params,
        nets,
        metrics,
    })?;
    sink.finish()?;
    Ok(())
}
