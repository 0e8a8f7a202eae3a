//! `syncsweep optimize`: a search, not a grid. A sweep file with an `[optimize]` table searches
//! every key given as a range without steps (within it; `log = true` in log space); its lists
//! and stepped ranges stay grid axes, one independent search per grid point, all advancing
//! together: a generation of every search is one batch for the engine. Each candidate is
//! scored on `draws` draws of the plant and the start, the same draws for every candidate of
//! every generation (common random numbers), folded by `aggregate`.
//!
//! The evaluations file is the checkpoint: a resumed search replays its finished generations
//! from the file (the method is a function of its seed and of the ranks it is told) and goes
//! on, so the file it ends with is the one an uninterrupted search writes.

pub mod cmaes;
mod evaluations;
mod front;
pub mod nsga2;
mod pinned;
mod report;
pub mod spec;
pub use report::best_lines;
mod strategy;
mod validation;
pub use validation::path as validation_path;

pub use spec::OptimizeSpec;

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::model::Network;
use crate::output::csv::SearchBlock;
use crate::output::sink::{Policy, Rows};
use crate::physics::metrics::{Metrics, Status, METRIC_COLUMNS};
use crate::runner::Shard;
use crate::stats::pareto::{self, Point};
use crate::sweep::design::{derive_seed, scale};
use crate::sweep::{Key, Sweep, Value, Values};
use cmaes::Rank;
use evaluations::{DoneRow, Evaluations};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;
use strategy::Strategy;

/// What a draw that is not `ok`, or that has no value of the objective or of a constrained
/// metric, adds to its candidate's violation: more than any constraint's own shortfall.
pub(crate) const MISSING_PENALTY: f64 = 1e6;

/// A search key: a parameter given as a range without steps, searched within it.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// Its position among the sweep's parameters.
    pub index: usize,
    /// Its column name.
    pub name: String,
    /// Lower end (the key's unit).
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// Searched in log space.
    pub log: bool,
}

impl Dimension {
    /// The value at unit coordinate `u` in `[0, 1]`.
    pub fn value(&self, u: f64) -> f64 {
        scale(u, self.from, self.to, self.log)
    }
}

/// The search space of a search file: its ranges without steps, in column order.
pub fn dimensions(sweep: &Sweep) -> Vec<Dimension> {
    sweep
        .sampled()
        .iter()
        .filter_map(|&i| match sweep.params[i].values {
            Values::Sampled { from, to, log } => Some(Dimension {
                index: i,
                name: sweep.params[i].def.name.clone(),
                from,
                to,
                log,
            }),
            _ => None,
        })
        .collect()
}

/// What `syncsweep optimize` is asked besides the file.
#[derive(Clone, Debug, Default)]
pub struct OptimizeOptions {
    /// The evaluations file (CSV, or Parquet with its journal while the search runs).
    pub out: PathBuf,
    /// What may happen to `out` if it is there (`--resume` continues the search an earlier
    /// session left in it, `--force` overwrites it, `--allow-mixed` lets a resumed file be of
    /// another version, engine or precision).
    pub policy: Policy,
    /// No progress lines.
    pub quiet: bool,
    /// Re-run each search's best candidate on this many draws it never saw.
    pub validate: Option<usize>,
    /// With several objectives: write each search's front here (CSV or Parquet).
    pub front: Option<PathBuf>,
    /// Run only this shard of the grid of searches: a contiguous block of them, numbered as
    /// in the whole grid (`syncsweep merge` joins the shards' files).
    pub shard: Option<Shard>,
}

/// The best candidate of one search; with several objectives, one point of its front.
#[derive(Clone, Debug, PartialEq)]
pub struct Best {
    /// The search (grid point, 0-based).
    pub search: u64,
    /// Where it was found.
    pub generation: u64,
    /// Its number in that generation.
    pub candidate: u64,
    /// The search keys' values (their units), in [`dimensions`] order.
    pub values: Vec<f64>,
    /// The grid point's parameter values and the candidate's, in column order.
    pub params: Vec<Value>,
    /// How it ranked (by the first objective).
    pub rank: Rank,
    /// Its objectives' aggregates (their metrics' units), each where every draw has one.
    pub objectives: Vec<Option<f64>>,
    /// On the held-out draws of `--validate`.
    pub validated: Option<Held>,
    /// The same for `[optimize] reference` at this search's grid point.
    pub reference: Option<Held>,
}

impl Best {
    /// Its first objective's aggregate (the only one of a search of one objective).
    pub fn objective(&self) -> Option<f64> {
        self.objectives[0]
    }
}

/// A candidate on `--validate`'s held-out draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Held {
    /// Its objectives' aggregates (their metrics' units), each where every draw has one.
    pub objectives: Vec<Option<f64>>,
    /// Whether it is feasible there (each constraint held on the share `chance` of the draws,
    /// every draw `ok`).
    pub feasible: bool,
    /// Held-out draws.
    pub draws: usize,
    /// Per constraint of `subject_to`, in order: the draws on which it held.
    pub held: Vec<usize>,
}

impl Held {
    /// Per constraint: the share of the draws that held it and its Wilson 95 % interval.
    pub fn shares(&self) -> Vec<(f64, (f64, f64))> {
        self.held
            .iter()
            .map(|&k| {
                (
                    k as f64 / self.draws as f64,
                    crate::stats::wilson(k, self.draws),
                )
            })
            .collect()
    }
}

/// What a search did.
#[derive(Clone, Debug)]
pub struct OptimizeReport {
    /// Rows (candidate x draw) evaluated by this session.
    pub evaluated: u64,
    /// Rows replayed from the file (`--resume`).
    pub replayed: u64,
    /// Generations in all.
    pub generations: u64,
    /// The best of each search; with several objectives, every point of each search's front
    /// (the feasible candidates no other evaluated candidate dominates), search by search.
    pub best: Vec<Best>,
    /// With several objectives: per search, the hypervolume of its front after each
    /// generation.
    pub volumes: Vec<Volume>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Of it, in the engine's batches (s); the rest is the search's own work: asking,
    /// building the networks, ranking, formatting and writing the rows.
    pub engine_s: f64,
    /// Stopped by a signal between generations (every finished generation written).
    pub interrupted: bool,
    /// What `[optimize]` asked.
    pub spec: OptimizeSpec,
    /// With `--validate N`: N, and the file the held-out rows went to.
    pub validation: Option<(usize, PathBuf)>,
}

impl OptimizeReport {
    /// The one-line summary printed on stderr.
    pub fn summary_line(&self, engine: &Engine) -> String {
        let wall = self.wall_s.max(1e-9);
        format!(
            "summary: evaluations={} replayed={} generations={} wall_s={:.3} engine_s={:.3} \
             overhead={:.1}% evaluations_per_s={:.4e} engine={} threads={}{}",
            self.evaluated,
            self.replayed,
            self.generations,
            self.wall_s,
            self.engine_s,
            100.0 * (1.0 - self.engine_s / wall),
            self.evaluated as f64 / wall,
            engine.name(),
            engine.threads(),
            if self.interrupted { " interrupted" } else { "" }
        )
    }
}

/// The hypervolume of one search's front, generation by generation.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    /// The search (grid point, 0-based).
    pub search: u64,
    /// The corner it is measured from, per objective in its unit; `None` until a generation
    /// had a candidate with every objective.
    pub reference: Option<Vec<f64>>,
    /// After each generation (the product of the objectives' units).
    pub per_generation: Vec<f64>,
}

/// One search of the grid.
struct Search {
    /// The grid point's parameter values (the search keys to be set).
    base: Vec<Value>,
    strategy: Strategy,
    /// Rows evaluated (candidates x draws).
    evaluations: usize,
    generations: usize,
    best: Option<Best>,
    /// With several objectives: the front of every candidate so far, and its hypervolume.
    front: Vec<Best>,
    volume: Volume,
}

/// The seeds of draw `j`: its plant's (`plant.seed`) and its random start's (`initial.seed`).
pub(crate) fn draw_seeds(spec: &OptimizeSpec, j: u64) -> (i64, i64) {
    (
        derive_seed(spec.seed, 2 * j) as i64,
        derive_seed(spec.seed, 2 * j + 1) as i64,
    )
}

/// The parameter value of `metric` in row `m` of `net` (`None` where the cell is empty).
fn metric_value(metric: &str, m: &Metrics, net: &Network) -> Option<f64> {
    let c = METRIC_COLUMNS.iter().find(|c| c.name == metric)?;
    (c.cell)(m, net).number()
}

/// A candidate scored on its draws.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Scored {
    /// Each objective's aggregate (its metric's unit), where every draw has a value.
    pub(crate) objectives: Vec<Option<f64>>,
    /// Its total violation (0: feasible).
    pub(crate) violation: f64,
}

impl Scored {
    /// Its objectives as the search minimises them (a missing one infinite).
    pub(crate) fn point(&self, spec: &OptimizeSpec) -> Point {
        Point {
            objectives: self
                .objectives
                .iter()
                .zip(&spec.objectives)
                .map(|(v, o)| v.map_or(f64::INFINITY, |v| o.minimised(v)))
                .collect(),
            violation: self.violation,
        }
    }

    /// Its rank by the first objective.
    pub(crate) fn rank(&self, spec: &OptimizeSpec) -> Rank {
        Rank {
            feasible: self.violation == 0.0,
            objective: self.point(spec).objectives[0],
            violation: self.violation,
        }
    }
}

/// A candidate scored on its draws: each objective's aggregate and the violation.
///
/// Its violation sums, draw by draw, a penalty for a draw that is not `ok` and for each
/// objective it has no value of, and each constraint's shortfall, except on the
/// [`OptimizeSpec::forgiven`] draws that break that constraint worst (none at `chance = 1`).
fn score(spec: &OptimizeSpec, rows: &[(Metrics, &Network)]) -> Scored {
    // shortfall[c][j]: constraint c on draw j.
    let shortfall: Vec<Vec<f64>> = spec
        .subject_to
        .iter()
        .map(|c| {
            rows.iter()
                .map(|(m, net)| {
                    metric_value(c.metric, m, net).map_or(MISSING_PENALTY, |v| c.violation(v))
                })
                .collect()
        })
        .collect();
    let forgiven = forgiven_draws(spec, &shortfall);
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); spec.objectives.len()];
    let mut violation = 0.0;
    for (j, (m, net)) in rows.iter().enumerate() {
        if m.status != Status::Ok {
            violation += MISSING_PENALTY;
        }
        for (o, v) in spec.objectives.iter().zip(&mut values) {
            match metric_value(o.metric, m, net) {
                Some(x) => v.push(x),
                None => violation += MISSING_PENALTY,
            }
        }
        for (c, s) in shortfall.iter().enumerate() {
            if !forgiven[c][j] {
                violation += s[j];
            }
        }
    }
    Scored {
        objectives: spec
            .objectives
            .iter()
            .zip(&values)
            .map(|(o, v)| (v.len() == rows.len()).then(|| spec.aggregate.of(v, o.maximize)))
            .collect(),
        violation,
    }
}

/// Per constraint, per draw: whether the draw is among the [`OptimizeSpec::forgiven`] ones
/// that break the constraint worst (ties by draw order).
fn forgiven_draws(spec: &OptimizeSpec, shortfall: &[Vec<f64>]) -> Vec<Vec<bool>> {
    shortfall
        .iter()
        .map(|s| {
            let mut out = vec![false; s.len()];
            let mut order: Vec<usize> = (0..s.len()).filter(|&j| s[j] > 0.0).collect();
            order.sort_by(|&a, &b| s[b].total_cmp(&s[a]).then(a.cmp(&b)));
            for &j in order.iter().take(spec.forgiven(s.len())) {
                out[j] = true;
            }
            out
        })
        .collect()
}

/// Per constraint of `spec`: on how many of `rows` it holds (the draw `ok` and its value on
/// the right side of the bound).
fn held(spec: &OptimizeSpec, rows: &[(Metrics, &Network)]) -> Vec<usize> {
    spec.subject_to
        .iter()
        .map(|c| {
            rows.iter()
                .filter(|(m, net)| {
                    m.status == Status::Ok
                        && metric_value(c.metric, m, net).is_some_and(|v| c.violation(v) == 0.0)
                })
                .count()
        })
        .collect()
}

/// The plan of a search file: its spec, its space and where the draws go.
struct Plan<'a> {
    sweep: &'a Sweep,
    spec: OptimizeSpec,
    dims: Vec<Dimension>,
    plant_seed: usize,
    initial_seed: usize,
    initial_kind: usize,
    /// The searches this run does (all, or a shard's block), by number in the grid.
    searches: std::ops::Range<u64>,
    /// What the files of a shard say of its searches (`None`: all of them).
    block: Option<SearchBlock>,
}

impl Plan<'_> {
    /// The parameter values of candidate `u` of a search at `base` on draw `j`.
    fn values(&self, base: &[Value], u: &[f64], j: u64) -> Vec<Value> {
        let mut v = base.to_vec();
        for (d, x) in self.dims.iter().zip(u) {
            v[d.index] = Value::Num(d.value(*x));
        }
        self.on_draw(&mut v, j);
        v
    }

    /// Sets the seeds of draw `j` in `v`: the plant's, and the start's where it is random.
    fn on_draw(&self, v: &mut [Value], j: u64) {
        let (plant, start) = draw_seeds(&self.spec, j);
        v[self.plant_seed] = Value::Int(plant);
        if v[self.initial_kind] == Value::Str("random") {
            v[self.initial_seed] = Value::Int(start);
        }
    }

    /// Whether a search may take another generation of `population` candidates.
    fn goes_on(&self, s: &Search) -> bool {
        if s.strategy.converged() {
            return false;
        }
        match (self.spec.generations, self.spec.budget) {
            (Some(g), _) => s.generations < g,
            (None, Some(b)) => s.evaluations + s.strategy.population() * self.spec.draws <= b,
            (None, None) => false,
        }
    }
}

/// Runs the search of `sweep` (a file with `[optimize]`) on `engine`, writing every
/// evaluation to `opts.out`.
pub fn optimize(sweep: &Sweep, engine: &Engine, opts: &OptimizeOptions) -> Result<OptimizeReport> {
    optimize_with(sweep, engine, opts, &mut |_, _| true)
}

/// [`optimize`], with `go_on` told after each generation the generations and the rows done;
/// returning `false` stops the search there, as an interrupt does (every finished generation
/// written).
pub fn optimize_with(
    sweep: &Sweep,
    engine: &Engine,
    opts: &OptimizeOptions,
    go_on: &mut dyn FnMut(u64, u64) -> bool,
) -> Result<OptimizeReport> {
    let start = Instant::now();
    let table = sweep.search.as_ref().ok_or_else(|| not_a_search(sweep))?;
    let spec = OptimizeSpec::parse(table, &sweep.file)?;
    if opts.front.is_some() && !spec.several() {
        return Err(Error::Invalid(format!(
            "--front: {} has one objective, so a best and no front; give several (minimize = \
             [\"sync_iae\", \"tau_rms\"]) or leave --front out",
            sweep.file
        )));
    }
    let dims = dimensions(sweep);
    reference_point(sweep, &spec, &dims)?;
    let index = |k: Key| sweep.param_index(&k.name()).expect("a catalogue key");
    let (searches, block) = shard_block(sweep, opts.shard)?;
    let plan = Plan {
        sweep,
        dims,
        plant_seed: index(Key::PLANT_SEED),
        initial_seed: index(Key::INITIAL_SEED),
        initial_kind: index(Key::INITIAL_KIND),
        spec,
        searches,
        block,
    };
    let population = plan.spec.population_of(plan.dims.len());
    let mut searches: Vec<Search> = (0..sweep.grid_rows())
        .map(|g| Search {
            base: sweep.assignment(g),
            strategy: Strategy::new(
                plan.spec.method,
                plan.dims.len(),
                population,
                plan.spec.restarts,
                derive_seed(plan.spec.seed ^ 0x5EA2_C400, g),
            ),
            evaluations: 0,
            generations: 0,
            best: None,
            front: Vec::new(),
            volume: Volume {
                search: g,
                reference: plan.spec.reference_point.clone(),
                per_generation: Vec::new(),
            },
        })
        .collect();
    let mut file = engine.install(|| {
        Evaluations::open(
            sweep,
            engine,
            (&plan.spec, &plan.dims),
            (plan.plant_seed, plan.block.clone()),
            &opts.out,
            opts.policy,
        )
    })?;
    let mut row: usize = 0;
    let mut generation: u64 = 0;
    let mut writing = false;
    let mut report = OptimizeReport {
        evaluated: 0,
        replayed: 0,
        generations: 0,
        best: Vec::new(),
        volumes: Vec::new(),
        wall_s: 0.0,
        engine_s: 0.0,
        interrupted: false,
        spec: plan.spec.clone(),
        validation: None,
    };
    loop {
        let active: Vec<usize> = (plan.searches.start as usize..plan.searches.end as usize)
            .filter(|&s| plan.goes_on(&searches[s]))
            .collect();
        if active.is_empty() {
            break;
        }
        if crate::interrupt::requested() || !go_on(generation, row as u64) {
            report.interrupted = true;
            break;
        }
        let asked: Vec<(usize, Vec<Vec<f64>>)> = active
            .iter()
            .map(|&s| (s, searches[s].strategy.ask()))
            .collect();
        let n_rows: usize = asked.iter().map(|(_, xs)| xs.len()).sum::<usize>() * plan.spec.draws;
        let scored = match replayed(&plan, &file.done, row, generation, &asked) {
            Some(r) if !writing => {
                report.replayed += n_rows as u64;
                r
            }
            _ => {
                if !writing {
                    file.begin(row, true)?;
                    writing = true;
                }
                let (scored, done, engine_s) =
                    evaluate(&plan, &searches, engine, (row, generation), &asked)?;
                report.engine_s += engine_s;
                let rows = Rows {
                    first: row as u64,
                    params: &done.params,
                    nets: &done.nets,
                    metrics: &done.metrics,
                };
                engine.install(|| file.write(&rows))?;
                report.evaluated += n_rows as u64;
                scored
            }
        };
        for ((s, xs), ss) in asked.iter().zip(&scored) {
            let search = &mut searches[*s];
            let points: Vec<Point> = ss.iter().map(|x| x.point(&plan.spec)).collect();
            search.strategy.tell(&points);
            search.evaluations += xs.len() * plan.spec.draws;
            search.generations += 1;
            for (c, (u, sc)) in xs.iter().zip(ss).enumerate() {
                let rank = sc.rank(&plan.spec);
                let better = search
                    .best
                    .as_ref()
                    .is_none_or(|b| rank.order(&b.rank) == std::cmp::Ordering::Less);
                let several = plan.spec.several();
                if (several && rank.feasible) || (!several && better) {
                    let candidate = Best {
                        search: *s as u64,
                        generation,
                        candidate: c as u64,
                        values: plan.dims.iter().zip(u).map(|(d, x)| d.value(*x)).collect(),
                        params: plan.values(&search.base, u, 0),
                        rank,
                        objectives: sc.objectives.clone(),
                        validated: None,
                        reference: None,
                    };
                    if several {
                        admit(&mut search.front, candidate, &plan.spec);
                    } else {
                        search.best = Some(candidate);
                    }
                }
            }
            if plan.spec.several() {
                measure(&mut search.volume, &search.front, &points, &plan.spec);
            }
        }
        row += n_rows;
        generation += 1;
        if !opts.quiet {
            eprintln!(
                "{}",
                progress_line(&plan, &searches, generation, row, start)
            );
        }
    }
    if !writing {
        file.begin(row, report.replayed == 0)?;
    }
    engine.install(|| file.finish(report.interrupted))?;
    report.generations = generation;
    if plan.spec.several() {
        for s in &mut searches {
            let key = |b: &Best| minimised(b, &plan.spec);
            s.front.sort_by(|a, b| {
                key(a)
                    .iter()
                    .zip(key(b))
                    .map(|(x, y)| x.total_cmp(&y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
        }
        let mine = |s: &Search| plan.searches.contains(&s.volume.search);
        report.volumes = searches
            .iter()
            .filter(|s| mine(s))
            .map(|s| s.volume.clone())
            .collect();
        report.best = searches.into_iter().flat_map(|s| s.front).collect();
    } else {
        report.best = searches.into_iter().filter_map(|s| s.best).collect();
    }
    if let (Some(n), false) = (opts.validate, report.interrupted) {
        let file = validation::path(&opts.out);
        engine.install(|| validation::validate(&plan, engine, &mut report.best, n, &file))?;
        report.validation = Some((n, file));
    }
    if let (Some(path), false) = (&opts.front, report.interrupted) {
        engine.install(|| front::write(sweep, engine, (&report, plan.block.clone()), path))?;
    }
    report.wall_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// The searches of `shard` of the grid of `sweep` (all of them without one), and what its
/// files say of them. Refuses more shards than searches: a shard must hold one.
fn shard_block(
    sweep: &Sweep,
    shard: Option<Shard>,
) -> Result<(std::ops::Range<u64>, Option<SearchBlock>)> {
    let grid = sweep.grid_rows();
    let Some(shard) = shard else {
        return Ok((0..grid, None));
    };
    if shard.count > grid {
        return Err(Error::Invalid(format!(
            "--shard {}/{}: {} has {grid} search{} (one per grid point), so at most {grid} \
             shard{}",
            shard.index,
            shard.count,
            sweep.file,
            if grid == 1 { "" } else { "es" },
            if grid == 1 { "" } else { "s" },
        )));
    }
    let (lo, hi) = shard.range(grid);
    let block = SearchBlock {
        held: vec![(lo, hi)],
        of: grid,
    };
    Ok((lo..hi, Some(block)))
}

/// The index in `best` of each search's first entry (its best, or its front's first point):
/// where a search's reference is held once, not once per front point. `best` lists the
/// searches in order, each search's points together.
fn first_of_each_search(best: &[Best]) -> Vec<usize> {
    (0..best.len())
        .filter(|&i| i == 0 || best[i - 1].search != best[i].search)
        .collect()
}

/// `b`'s objectives as the search minimises them (a front point has every one).
fn minimised(b: &Best, spec: &OptimizeSpec) -> Vec<f64> {
    b.objectives
        .iter()
        .zip(&spec.objectives)
        .map(|(v, o)| v.map_or(f64::INFINITY, |v| o.minimised(v)))
        .collect()
}

/// Adds the feasible candidate `c` to the archive `front` unless a member dominates or equals
/// it, and drops the members it dominates: the front of every candidate so far.
fn admit(front: &mut Vec<Best>, c: Best, spec: &OptimizeSpec) {
    pareto::admit(front, c, |b| minimised(b, spec));
}

/// The knee of one search's front ([`pareto::knee`]), as an index into `front`.
fn knee(front: &[&Best], spec: &OptimizeSpec) -> Option<usize> {
    let points: Vec<Vec<f64>> = front.iter().map(|b| minimised(b, spec)).collect();
    pareto::knee(&points)
}

/// Records the hypervolume of `front` after a generation whose candidates scored `points`;
/// the first generation with a candidate of every objective sets a corner not given
/// ([`pareto::nadir_corner`]).
fn measure(volume: &mut Volume, front: &[Best], points: &[Point], spec: &OptimizeSpec) {
    if volume.reference.is_none() {
        if let Some(corner) = pareto::nadir_corner(&pareto::corner_pool(points)) {
            let units = corner.iter().zip(&spec.objectives);
            volume.reference = Some(units.map(|(x, o)| o.minimised(*x)).collect());
        }
    }
    let v = match &volume.reference {
        Some(r) => {
            let corner: Vec<f64> = r
                .iter()
                .zip(&spec.objectives)
                .map(|(x, o)| o.minimised(*x))
                .collect();
            let points: Vec<Vec<f64>> = front.iter().map(|b| minimised(b, spec)).collect();
            pareto::hypervolume(&points, &corner)
        }
        None => 0.0,
    };
    volume.per_generation.push(v);
}

/// The scores of a generation that the resumed file holds whole, its candidates checked
/// against the file's; `None` where the file ends before the generation does.
fn replayed(
    plan: &Plan,
    done: &[DoneRow],
    row: usize,
    generation: u64,
    asked: &[(usize, Vec<Vec<f64>>)],
) -> Option<Vec<Vec<Scored>>> {
    let n: usize = asked.iter().map(|(_, xs)| xs.len()).sum::<usize>() * plan.spec.draws;
    let rows = done.get(row..row + n)?;
    let mut it = rows.iter();
    let mut out = Vec::new();
    for (s, xs) in asked {
        let mut scored = Vec::new();
        for (c, u) in xs.iter().enumerate() {
            // The search keys' values this candidate writes.
            let want: Vec<u64> = plan
                .dims
                .iter()
                .zip(u)
                .map(|(d, x)| d.value(*x).to_bits())
                .collect();
            let mut first = None;
            for j in 0..plan.spec.draws {
                let r = it.next()?;
                let same = (r.search, r.generation, r.candidate, r.draw)
                    == (*s as u64, generation, c as u64, j as u64)
                    && r.keys.iter().map(|k| k.to_bits()).eq(want.iter().copied());
                if !same {
                    return None;
                }
                first.get_or_insert(r);
            }
            let r = first?;
            scored.push(Scored {
                objectives: r.objectives.clone(),
                violation: r.violation,
            });
        }
        out.push(scored);
    }
    Some(out)
}

/// A generation's rows: each one's parameter cells (the search columns after the
/// parameters), network and metrics.
struct Evaluated {
    params: Vec<Vec<Value>>,
    nets: Vec<Network>,
    metrics: Vec<Metrics>,
}

/// One generation of every active search in one batch: the scores of its candidates, its
/// rows, and the seconds the engine took over them.
fn evaluate(
    plan: &Plan,
    searches: &[Search],
    engine: &Engine,
    (row, generation): (usize, u64),
    asked: &[(usize, Vec<Vec<f64>>)],
) -> Result<(Vec<Vec<Scored>>, Evaluated, f64)> {
    let draws = plan.spec.draws;
    let mut jobs: Vec<(usize, usize, u64)> = Vec::new();
    for (k, (_, xs)) in asked.iter().enumerate() {
        for c in 0..xs.len() {
            for j in 0..draws as u64 {
                jobs.push((k, c, j));
            }
        }
    }
    let built: Vec<(Vec<Value>, Network)> = jobs
        .par_iter()
        .enumerate()
        .map(|(i, &(k, c, j))| {
            let (s, xs) = &asked[k];
            let mut v = plan.values(&searches[*s].base, &xs[c], j);
            let net = plan.sweep.network_of((row + i) as u64, &v).map_err(|e| {
                Error::from(e).context(format!(
                    "search {s}, generation {generation}, candidate {c}"
                ))
            })?;
            plan.sweep.settle(&mut v, &net);
            Ok((v, net))
        })
        .collect::<Result<_>>()?;
    let (mut params, nets): (Vec<Vec<Value>>, Vec<Network>) = built.into_iter().unzip();
    let t0 = Instant::now();
    let metrics = engine.install(|| engine.run_batch(&nets))?;
    let engine_s = t0.elapsed().as_secs_f64();
    let mut scored: Vec<Vec<Scored>> = Vec::new();
    let mut i = 0;
    for (s, xs) in asked {
        let ss: Vec<Scored> = (0..xs.len())
            .map(|c| {
                let at = i + c * draws;
                let rows: Vec<(Metrics, &Network)> =
                    (at..at + draws).map(|k| (metrics[k], &nets[k])).collect();
                score(&plan.spec, &rows)
            })
            .collect();
        // Several objectives: each candidate's front and crowding among its generation's.
        let ranked = plan.spec.several().then(|| {
            let points: Vec<Point> = ss.iter().map(|x| x.point(&plan.spec)).collect();
            pareto::ranked(&points)
        });
        for (c, sc) in ss.iter().enumerate() {
            for (j, cells) in params[i..i + draws].iter_mut().enumerate() {
                cells.extend([
                    Value::Int(*s as i64),
                    Value::Int(generation as i64),
                    Value::Int(c as i64),
                    Value::Int(j as i64),
                ]);
                cells.extend(
                    sc.objectives
                        .iter()
                        .map(|o| o.map_or(Value::Unset, Value::Num)),
                );
                cells.extend([Value::Num(sc.violation), Value::Bool(sc.violation == 0.0)]);
                if let Some(r) = &ranked {
                    let (front, crowd) = r[c];
                    cells.extend([Value::Int(front as i64), Value::Num(crowd)]);
                }
            }
            i += draws;
        }
        scored.push(ss);
    }
    let done = Evaluated {
        params,
        nets,
        metrics,
    };
    Ok((scored, done, engine_s))
}

/// The terminal line after a generation: evaluations, the best so far (or the fronts' sizes
/// and hypervolumes), the rate.
fn progress_line(
    plan: &Plan,
    searches: &[Search],
    generation: u64,
    rows: usize,
    start: Instant,
) -> String {
    let state = if plan.spec.several() {
        let fronts: Vec<String> = searches
            .iter()
            .map(|s| {
                format!(
                    "{} ({:.4e})",
                    s.front.len(),
                    s.volume.per_generation.last().copied().unwrap_or(0.0)
                )
            })
            .collect();
        format!(
            "front points (hypervolume) per search {}",
            fronts.join(", ")
        )
    } else {
        let best = searches
            .iter()
            .filter_map(|s| s.best.as_ref())
            .min_by(|a, b| a.rank.order(&b.rank));
        match best {
            Some(b) if b.rank.feasible => format!(
                "best {} {:.6e} (search {})",
                plan.spec.objectives[0].metric,
                b.objective().unwrap_or(f64::NAN),
                b.search
            ),
            Some(_) => "no feasible candidate yet".to_string(),
            None => String::new(),
        }
    };
    let secs = start.elapsed().as_secs_f64().max(1e-9);
    format!(
        "optimize: generation {generation}, {rows} evaluations, {state}, {:.3e} evaluations/s",
        rows as f64 / secs
    )
}

/// `[optimize] reference` in the box's unit coordinates, one per search key; `None` without
/// one. Refuses a reference that misses a search key, names another key, or lies outside a
/// key's range.
fn reference_point(
    sweep: &Sweep,
    spec: &OptimizeSpec,
    dims: &[Dimension],
) -> Result<Option<Vec<f64>>> {
    if spec.reference.is_empty() {
        return Ok(None);
    }
    let bad = |msg: String| crate::sweep::SpecError {
        file: sweep.file.clone(),
        key: "optimize.reference".into(),
        row: None,
        msg,
    };
    for (name, _) in &spec.reference {
        if !dims.iter().any(|d| &d.name == name) {
            let keys: Vec<&str> = dims.iter().map(|d| d.name.as_str()).collect();
            return Err(bad(format!(
                "{name} is not a search key; the search keys are {}",
                keys.join(", ")
            ))
            .into());
        }
    }
    dims.iter()
        .map(|d| {
            let (_, x) = spec
                .reference
                .iter()
                .find(|(n, _)| n == &d.name)
                .ok_or_else(|| bad(format!("gives no value of the search key {}", d.name)))?;
            let (lo, hi) = (d.from.min(d.to), d.from.max(d.to));
            if !(lo..=hi).contains(x) {
                return Err(bad(format!(
                    "{} = {x} is outside its range [{lo}, {hi}]",
                    d.name
                )));
            }
            Ok(if d.log {
                (x.ln() - d.from.ln()) / (d.to.ln() - d.from.ln())
            } else {
                (x - d.from) / (d.to - d.from)
            })
        })
        .collect::<Result<Vec<f64>, _>>()
        .map(Some)
        .map_err(Into::into)
}

/// The work of the search of `sweep`, for `--engine auto`: every generation of every search
/// (its population times its draws, each row's robots times steps at its grid point), or its
/// budget of evaluations.
pub fn work(sweep: &Sweep) -> Result<crate::runner::Work> {
    let table = sweep.search.as_ref().ok_or_else(|| not_a_search(sweep))?;
    let spec = OptimizeSpec::parse(table, &sweep.file)?;
    let population = spec.population_of(dimensions(sweep).len());
    let per_search = match (spec.generations, spec.budget) {
        (Some(g), _) => (population * spec.draws * g) as u64,
        (None, Some(b)) => b as u64,
        (None, None) => 0,
    };
    let grid = sweep.grid_rows();
    let steps: u64 = (0..grid)
        .map(|g| crate::runner::row_work(sweep, &sweep.assignment(g)))
        .sum();
    let how = match spec.generations {
        Some(g) => format!(
            "{grid} searches x {population} candidates x {} draws x {g} generations",
            spec.draws
        ),
        None => format!("{grid} searches x a budget of {per_search} evaluations"),
    };
    Ok(crate::runner::Work {
        robot_steps: steps.saturating_mul(per_search),
        how,
    })
}

/// What `optimize --dry-run` prints: the searches a run of `sweep` (or of one `shard` of it)
/// would do, numbered as in the grid, its objectives and its evaluations, as `key=value`
/// fields on one line (for people and for scripts such as deploy/slurm's).
pub fn plan_line(sweep: &Sweep, shard: Option<Shard>) -> Result<String> {
    let table = sweep.search.as_ref().ok_or_else(|| not_a_search(sweep))?;
    let spec = OptimizeSpec::parse(table, &sweep.file)?;
    let (searches, _) = shard_block(sweep, shard)?;
    let dims = dimensions(sweep);
    let population = spec.population_of(dims.len());
    let length = match (spec.generations, spec.budget) {
        (Some(g), _) => format!("generations={g}"),
        (None, Some(b)) => format!("budget={b}"),
        (None, None) => String::new(),
    };
    let objectives: Vec<String> = spec
        .objectives
        .iter()
        .map(|o| format!("{}:{}", if o.maximize { "max" } else { "min" }, o.metric))
        .collect();
    let keys: Vec<&str> = dims.iter().map(|d| d.name.as_str()).collect();
    Ok(format!(
        "plan: searches={}..{} of={} objectives={} {} method={} keys={} population={population} \
         draws={} {length}",
        searches.start,
        searches.end,
        sweep.grid_rows(),
        objectives.len(),
        objectives.join(","),
        spec.method.name(),
        keys.join(","),
        spec.draws,
    ))
}

/// The engine `choice` asks for, fitted to the search of `sweep` ([`work`]; a `shard`'s is
/// the whole grid's, [`crate::runner::Work::for_shard`]), and the line that says which and why.
pub fn engine_for(
    sweep: &Sweep,
    choice: crate::engine::EngineChoice,
    (adapter, threads): (Option<&str>, usize),
    shard: Option<Shard>,
) -> Result<(Engine, String)> {
    let work = work(sweep)?.for_shard(shard);
    crate::runner::engine_for_work(sweep, choice, (adapter, threads), work)
}

fn not_a_search(sweep: &Sweep) -> crate::sweep::SpecError {
    crate::sweep::SpecError {
        file: sweep.file.clone(),
        key: "optimize".into(),
        row: None,
        msg: "this file has no [optimize] table: it is a sweep; run it with `syncsweep run`, \
              or add [optimize] (see README, Search)"
            .into(),
    }
}

/// Refuses, before a search runs (so that a refusal costs no simulation), what it would write
/// over: `--validate 0`, a `--best` file that is the evaluations file, or one already there
/// without `--force`. The evaluations file's own refusal is [`crate::output::sink::Sink::open`]'s.
pub fn check_outputs(opts: &OptimizeOptions, best: Option<&std::path::Path>) -> Result<()> {
    if opts.validate == Some(0) {
        return Err(Error::Invalid(
            "--validate 0: give at least one held-out draw".into(),
        ));
    }
    if let Some(front) = &opts.front {
        if front == &opts.out {
            return Err(Error::Invalid(
                "--front names the evaluations file; give it a file of its own".into(),
            ));
        }
        let p = opts.policy;
        crate::output::sink::refuse_overwrite(front, p.force || p.resume)?;
    }
    if let Some(best) = best {
        if best == opts.out {
            return Err(Error::Invalid(
                "--best names the evaluations file; give it a file of its own".into(),
            ));
        }
        crate::output::sink::refuse_overwrite(best, opts.policy.force)?;
    }
    // A resumed search computes its validation again, to the same rows.
    if opts.validate.is_some() {
        let p = opts.policy;
        crate::output::sink::refuse_overwrite(&validation::path(&opts.out), p.force || p.resume)?;
    }
    Ok(())
}

/// Writes [`best_sweep_file`] (of the search file `sweep`, whose text is `text`) to `path`.
pub fn write_best_file(
    sweep: &Sweep,
    text: &str,
    report: &OptimizeReport,
    (path, which): (&std::path::Path, BestDraws),
) -> Result<()> {
    let pinned = best_sweep_file(sweep, text, report, which)?;
    std::fs::write(path, pinned)
        .map_err(|e| Error::io(format!("cannot write {}", path.display()), e))
}

/// Which draws `--best` pins.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BestDraws {
    /// The search's own draws: the rows of the best candidates in the evaluations file.
    #[default]
    Search,
    /// The held-out draws of `--validate`, with each search's reference after its best: the
    /// rows of the validation file.
    Validate,
}

/// The sweep file that `syncsweep run` reproduces the best candidates' rows with: `text` (the
/// search file) without `[optimize]`, each search key pinned to its best value, the grid
/// points of the searches zipped with them, the draws' seeds as a zipped axis (`which`: the
/// search's draws, or the held-out draws of `--validate` with the references).
pub fn best_sweep_file(
    sweep: &Sweep,
    text: &str,
    report: &OptimizeReport,
    which: BestDraws,
) -> Result<String> {
    let dims = dimensions(sweep);
    let first = report.spec.draws as u64;
    let mut points: Vec<Vec<Value>> = report.best.iter().map(|b| b.params.clone()).collect();
    let draws =
        match (which, &report.validation) {
            (BestDraws::Search, _) => 0..first,
            (BestDraws::Validate, Some((n, _))) => {
                if let Some(u) = reference_point(sweep, &report.spec, &dims)? {
                    for &i in &first_of_each_search(&report.best) {
                        let b = &report.best[i];
                        let mut v = b.params.clone();
                        for (d, x) in dims.iter().zip(&u) {
                            v[d.index] = Value::Num(d.value(*x));
                        }
                        points.push(v);
                    }
                }
                first..first + *n as u64
            }
            (BestDraws::Validate, None) => return Err(Error::Invalid(
                "--best-draws validate pins the held-out draws of --validate N: give --validate"
                    .into(),
            )),
        };
    pinned::best_file(sweep, &report.spec, &dims, text, (&points, draws))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chance_forgives_each_constraints_worst_draws_hand_computed() {
        let t: toml::Table =
            toml::from_str("minimize = \"sync_iae\"\ngenerations = 1\nchance = 0.75\n").unwrap();
        let spec = OptimizeSpec::parse(&t, "s.toml").unwrap();
        // Four draws, one forgiven per constraint: its largest shortfall (the first of a tie).
        let shortfall = vec![
            vec![0.0, 0.2, 0.5, 0.0],
            vec![0.1, 0.1, 0.0, 0.0],
            vec![0.0; 4],
        ];
        let f = forgiven_draws(&spec, &shortfall);
        assert_eq!(f[0], [false, false, true, false]);
        assert_eq!(f[1], [true, false, false, false]);
        assert_eq!(f[2], [false; 4], "a draw that holds is not forgiven");
    }
}
