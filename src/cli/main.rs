//! The `syncsweep` command line: a thin layer over the library.

mod bench;

use bench::{bench, BenchArgs};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use syncsweep::engine::{Engine, EngineChoice};
use syncsweep::error::{Error, Result};
use syncsweep::output::plots::{ColorScale, Spread};
use syncsweep::output::sink::{Policy, Target};
use syncsweep::output::trace::{write_trace, Trace};
use syncsweep::runner::{
    check_trace, install_interrupt_handler, run_sweep_with, trace_row, RunHooks, RunOptions, Shard,
};
use syncsweep::sweep::Sweep;

#[derive(Parser)]
#[command(
    name = "syncsweep",
    version,
    about = "Sweeps of networks of synchronising five-bar robots, on the GPU or the CPU"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum EngineArg {
    Auto,
    Gpu,
    Cpu,
}

impl From<EngineArg> for EngineChoice {
    fn from(e: EngineArg) -> Self {
        match e {
            EngineArg::Auto => EngineChoice::Auto,
            EngineArg::Gpu => EngineChoice::Gpu,
            EngineArg::Cpu => EngineChoice::Cpu,
        }
    }
}

#[derive(clap::Args)]
struct LintOpts {
    /// Refuse a sweep file its lints warn of (replicates that cannot differ, a push after
    /// the run, a key set twice for one robot), instead of warning on stderr.
    #[arg(long)]
    strict: bool,
}

#[derive(clap::Args)]
struct EngineOpts {
    /// cpu: f64 on the CPU cores. gpu: f32 on a GPU adapter (an error where there is none).
    /// auto: the GPU when wgpu finds one that is not a CPU adapter (lavapipe, llvmpipe;
    /// unless --adapter names it), the sweep is large enough to pay for starting it, and its
    /// f32 kernels run every row (dopri5 tolerances); else the CPU. It says on stderr which
    /// it took and why (`syncsweep devices`: what it would take).
    #[arg(long, value_enum, default_value = "auto")]
    engine: EngineArg,
    /// Pick a GPU adapter whose name contains this text (see `syncsweep devices`).
    #[arg(long)]
    adapter: Option<String>,
    /// CPU threads: the CPU engine's, or the GPU engine's host-side work; 0, the default,
    /// for all cores.
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

#[derive(Subcommand)]
enum Command {
    /// Run a sweep: one row per network (CSV, or Parquet for .parquet/.pq).
    Run(RunArgs),
    /// The time series of one network.
    Trace(TraceArgs),
    /// Plot a results file: a heatmap over two parameters, or a metric against one.
    Plot(PlotArgs),
    /// Join shard outputs into one file in row order.
    Merge(MergeArgs),
    /// Every sweep-file key with its default, unit, what it accepts and its meaning (a
    /// Markdown table): those of a section or table (`keys plant`, `keys robot_plant`, `keys
    /// optimize`), or those whose name holds a text (`keys seed`).
    Keys(KeysArgs),
    /// The CPU's threads and vector instructions, the GPU adapters wgpu finds (name, backend,
    /// type, the limits that matter here), and which engine `--engine auto` would take.
    Devices,
    /// Run every GPU kernel against the CPU reference on fresh random inputs; non-zero exit on
    /// a failure.
    Check(CheckArgs),
    /// Robot-steps per second of the CPU and GPU engines, side by side.
    Bench(BenchArgs),
    /// What made a results file, its counts by status, and the ranking column's values (in
    /// their units, with the rows each statistic is over): the best rows and per-parameter
    /// marginals.
    Summary(SummaryArgs),
    /// How much a metric differs between the levels of one parameter, the others held
    /// equal: mean and median difference, a t interval (95 % or --level), two-sided p-values
    /// (t or rank tests) with Holm's adjustment, the share each level wins.
    Compare(CompareArgs),
    /// Search a file's ranges without steps for the best gains and coupling ([optimize]):
    /// CMA-ES (or a baseline), one search per grid point, every candidate on the same draws.
    Optimize(OptimizeArgs),
    /// Which factors move each metric ([sensitivity]): Sobol' indices (first, total, second
    /// order) or Morris's screening over a file's ranges without steps, one analysis per grid
    /// point; the samples' rows in SALib's order (-o), the indices (--indices).
    Sensitivity(SensitivityArgs),
}

// The argument structs carry no doc comment of their own: clap would take it for the
// subcommand's help, which the variant's doc comment above gives.

#[derive(clap::Args)]
struct RunArgs {
    /// The sweep file (TOML).
    sweep: PathBuf,
    #[command(flatten)]
    lint: LintOpts,
    /// Output file: CSV, or Parquet where it ends in .parquet or .pq (default: CSV on
    /// stdout). An existing non-empty file is refused without --resume or --force.
    #[arg(short, long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    engine: EngineOpts,
    /// Run one shard, a contiguous block of rows: K/N (shard K of N, K from 0 to N-1), N (K
    /// from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX), or auto (K so, N from
    /// SLURM_ARRAY_TASK_COUNT or SYNCSWEEP_SHARDS).
    #[arg(long)]
    shard: Option<String>,
    /// Continue into an existing output, skipping the rows already there (a cut-off last
    /// line, or a Parquet run's journal frame cut short, is computed again); without one, a
    /// fresh run. Refuses a file of another sweep, shard, version, engine or precision.
    #[arg(long)]
    resume: bool,
    /// Overwrite an existing non-empty output (without it, the run refuses).
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// With --resume: continue a file made by another syncsweep version, engine or
    /// precision (the file's first line then records the mix).
    #[arg(long, requires = "resume")]
    allow_mixed: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct OptimizeArgs {
    /// The search file (TOML with an [optimize] table).
    sweep: PathBuf,
    #[command(flatten)]
    lint: LintOpts,
    /// Evaluations file, one row per candidate and draw: CSV, or Parquet where it ends in
    /// .parquet or .pq.
    #[arg(short, long, required_unless_present = "dry_run")]
    out: Option<PathBuf>,
    #[command(flatten)]
    engine: EngineOpts,
    /// Continue the search an earlier run left in the output (its finished generations are
    /// replayed from the file, not run again).
    #[arg(long)]
    resume: bool,
    /// Overwrite an existing non-empty output (without it, the search refuses).
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// With --resume: continue a file made by another syncsweep version, engine or
    /// precision.
    #[arg(long, requires = "resume")]
    allow_mixed: bool,
    /// Also write a sweep file pinned to each search's best candidate, which `syncsweep run`
    /// reproduces row for row (refuses an existing file without --force).
    #[arg(long)]
    best: Option<PathBuf>,
    /// Re-run each search's best candidate (and [optimize] reference) on N draws of the plant
    /// and the start that the search never saw, report its objective there, and write those
    /// rows to OUT.validate.csv (or .parquet, as OUT).
    #[arg(long, value_name = "N")]
    validate: Option<usize>,
    /// Which draws --best pins: the search's own (search), or the held-out draws of
    /// --validate with each search's reference after its best (validate: `syncsweep run` on
    /// it gives the validation file's rows again).
    #[arg(long, default_value = "search", value_parser = ["search", "validate"], requires = "best")]
    best_draws: String,
    /// With several objectives: write each search's front (the feasible candidates no other
    /// evaluated candidate dominates, with their aggregates and the knee marked) to FRONT, CSV
    /// or Parquet (refuses an existing file without --force or --resume).
    #[arg(long, value_name = "FRONT")]
    front: Option<PathBuf>,
    /// Run one shard of the grid of searches, a contiguous block of them numbered as in the
    /// whole grid: K/N (shard K of N, K from 0 to N-1), N (K from SLURM_ARRAY_TASK_ID or
    /// JOB_COMPLETION_INDEX), or auto; `syncsweep merge` joins the shards' evaluations,
    /// validation and front files into the unsharded run's.
    #[arg(long)]
    shard: Option<String>,
    /// Print the plan (the searches, objectives, method, keys and evaluations, one line of
    /// key=value fields) and stop, writing nothing.
    #[arg(long)]
    dry_run: bool,
    /// No progress lines.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct TraceArgs {
    /// The sweep file (TOML).
    sweep: PathBuf,
    #[command(flatten)]
    lint: LintOpts,
    /// Which row of the sweep (0-based, as in the `row` column).
    #[arg(long)]
    row: u64,
    /// Output CSV (default: stdout).
    #[arg(short, long)]
    out: Option<PathBuf>,
    /// Keep every K-th sample.
    #[arg(long, default_value_t = 1)]
    every: usize,
    /// Also draw the paper's Figs. 4-6 for this network into this folder (paths, xy_time,
    /// errors, torques; .png or, with --plot-format svg, .svg), titled with the row and its
    /// parameters.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The file format of the --plot figures.
    #[arg(long, default_value = "png", value_parser = ["png", "svg"])]
    plot_format: String,
    /// Also write an animation of the mechanisms moving (GIF).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Frames of the animation.
    #[arg(long, default_value_t = 80)]
    frames: usize,
    /// Overwrite an existing non-empty output, figures and animation included (without it,
    /// the trace refuses before simulating and leaves them).
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    engine: EngineOpts,
}

#[derive(clap::Args)]
struct SensitivityArgs {
    /// The sensitivity file (TOML with a [sensitivity] table).
    sweep: PathBuf,
    #[command(flatten)]
    lint: LintOpts,
    /// The samples: one row per network, as `run` writes them (CSV, or Parquet for
    /// .parquet/.pq). An existing non-empty file is refused without --resume or --force.
    #[arg(short, long)]
    out: PathBuf,
    /// The indices, computed once every row is in the samples file: one row per grid point,
    /// metric and factor (CSV, or Parquet for .parquet/.pq).
    #[arg(long)]
    indices: Option<PathBuf>,
    #[command(flatten)]
    engine: EngineOpts,
    /// Run one shard of the samples (as `run --shard`); the indices come after a merge.
    #[arg(long)]
    shard: Option<String>,
    /// Continue into an existing samples file (as `run --resume`); a whole one is only
    /// analysed again.
    #[arg(long)]
    resume: bool,
    /// Overwrite an existing non-empty samples or indices file.
    #[arg(long, conflicts_with = "resume")]
    force: bool,
    /// With --resume: continue a file made by another syncsweep version, engine or
    /// precision.
    #[arg(long, requires = "resume")]
    allow_mixed: bool,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct PlotArgs {
    /// A results file, CSV or Parquet (from `run` or `merge`).
    file: PathBuf,
    /// The parameter on the x axis (a column name, e.g. control.kp).
    #[arg(long, required_unless_present_any = ["convergence", "indices"])]
    x: Option<String>,
    /// The parameter on the y axis: a heatmap (without it, a line/scatter plot).
    #[arg(long)]
    y: Option<String>,
    /// The metric that colours the cells (or is plotted against x); with --convergence, the
    /// search's objective metric, which names the axis. A front file (optimize --front) takes
    /// none: --x and --y name two of its objectives.
    #[arg(long)]
    color: Option<String>,
    /// An evaluations file of `syncsweep optimize`: the best objective so far against the
    /// evaluations, one line per search.
    #[arg(long, conflicts_with_all = ["x", "y"])]
    convergence: bool,
    /// An indices file of `syncsweep sensitivity`: one panel per metric, a bar per factor
    /// and grid point with its interval.
    #[arg(long, conflicts_with_all = ["x", "y", "color", "convergence"])]
    indices: bool,
    /// The colour scale of a heatmap (the value axis of a line plot): auto is logarithmic
    /// where the values are positive and span more than two decades, and the legend says so.
    #[arg(long, default_value = "auto", value_parser = clap::builder::PossibleValuesParser::new(ColorScale::NAMES))]
    color_scale: String,
    /// Draw the spread of the ok rows beside each mean: error bars on a line plot, a second
    /// line in a heatmap's cells (std: mean ± 1 standard deviation; iqr: first to third
    /// quartile; minmax: smallest to largest).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(Spread::NAMES))]
    spread: Option<String>,
    /// Overwrite an existing figure (without it, the plot refuses and leaves it).
    #[arg(long)]
    force: bool,
    /// Output figure: .png, or .svg for vector graphics.
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Shard outputs (CSV or Parquet), in any order.
    inputs: Vec<PathBuf>,
    /// Merged output: CSV, or Parquet where it ends in .parquet or .pq.
    #[arg(short, long)]
    out: PathBuf,
    /// Merge even when rows are missing (the output's first line lists the rows it holds).
    #[arg(long)]
    allow_gaps: bool,
    /// Merge files of different syncsweep versions, engines or precisions (the output's
    /// first line records the mix).
    #[arg(long)]
    allow_mixed: bool,
    /// Overwrite an existing non-empty output.
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct KeysArgs {
    /// A section or table (plant, robot_plant, optimize), or a part of a key's name; without
    /// it, every key.
    filter: Option<String>,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Seed of the random inputs (default: from the clock, printed).
    #[arg(long)]
    seed: Option<u64>,
    /// GPU adapter name filter.
    #[arg(long)]
    adapter: Option<String>,
}

#[derive(clap::Args)]
struct SummaryArgs {
    /// A results file, CSV or Parquet.
    file: PathBuf,
    /// The column to rank by, smallest first: a metric, or any numeric column.
    #[arg(long, default_value = "sync_iae")]
    by: String,
    /// How many best rows to list.
    #[arg(long, default_value_t = 5)]
    top: usize,
}

#[derive(clap::Args)]
struct CompareArgs {
    /// A results file (CSV or Parquet).
    file: PathBuf,
    /// The metric compared.
    #[arg(long, default_value = "sync_iae")]
    metric: String,
    /// The parameter whose levels are compared (e.g. network.topology).
    #[arg(long)]
    between: String,
    /// Pair the rows of two levels that share this column's value (e.g. sweep.replicate,
    /// with initial.seed_by = "replicate"); without it, the levels are compared as two
    /// samples per cell.
    #[arg(long)]
    paired_on: Option<String>,
    /// A higher value of the metric is the better one (default: lower).
    #[arg(long)]
    higher_is_better: bool,
    /// The level of the intervals, a share in (0, 1).
    #[arg(long, default_value_t = 0.95)]
    level: f64,
    /// The test of the p-values: t (Student's on the pair differences, Welch's unpaired), or
    /// wilcoxon (the signed-rank test on the pair differences, Mann-Whitney's U unpaired;
    /// exact, permutation or normal as SciPy chooses). Holm's adjustment over the pairs
    /// follows either.
    #[arg(long, default_value = "t", value_parser = ["t", "wilcoxon"])]
    test: String,
    /// Print JSON instead of the table.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    match real_main() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// One function per subcommand; each returns the exit code, or the message `main` prints.
fn real_main() -> Result<ExitCode> {
    match Cli::parse().command {
        Command::Run(a) => run(a),
        Command::Trace(a) => trace(a),
        Command::Plot(a) => plot(a),
        Command::Merge(a) => merge(a),
        Command::Keys(a) => keys(a),
        Command::Devices => devices(),
        Command::Check(a) => check(a),
        Command::Bench(a) => bench(a),
        Command::Summary(a) => summary(a),
        Command::Compare(a) => compare(a),
        Command::Optimize(a) => optimize(a),
        Command::Sensitivity(a) => sensitivity(a),
    }
}

fn run(a: RunArgs) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let sweep = load(&a.sweep, &a.lint)?;
    let shard = a
        .shard
        .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
        .transpose()?;
    let (engine, why) = engine(&a.engine, &sweep, shard)?;
    install_interrupt_handler();
    let report = run_sweep_with(
        &sweep,
        &engine,
        &RunOptions {
            target: Target::file_or_stdout(a.out),
            shard,
            policy: Policy::new(a.resume, a.force, a.allow_mixed)?,
            quiet: a.quiet,
            started: Some(started),
        },
        RunHooks {
            on_start: Some(&mut || eprintln!("{why}")),
            progress: None,
        },
    )?;
    eprintln!("{}", report.summary_line(&engine));
    if report.interrupted {
        eprintln!(
            "interrupted: every finished row is written; run again with --resume to continue"
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn optimize(a: OptimizeArgs) -> Result<ExitCode> {
    use syncsweep::optimize::{
        best_lines, check_outputs, write_best_file, BestDraws, OptimizeOptions,
    };
    let sweep = load(&a.sweep, &a.lint)?;
    let shard = a
        .shard
        .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
        .transpose()?;
    if a.dry_run {
        println!("{}", syncsweep::optimize::plan_line(&sweep, shard)?);
        return Ok(ExitCode::SUCCESS);
    }
    let out = a
        .out
        .clone()
        .expect("clap asks for --out without --dry-run");
    let opts = OptimizeOptions {
        out,
        policy: Policy::new(a.resume, a.force, a.allow_mixed)?,
        quiet: a.quiet,
        validate: a.validate,
        front: a.front.clone(),
        shard,
    };
    check_outputs(&opts, a.best.as_deref())?;
    let e = &a.engine;
    let (engine, why) = syncsweep::optimize::engine_for(
        &sweep,
        e.engine.into(),
        (e.adapter.as_deref(), e.threads),
        shard,
    )?;
    install_interrupt_handler();
    let report = syncsweep::optimize::optimize_with(&sweep, &engine, &opts, &mut say_once(why))?;
    for line in best_lines(&sweep, &report) {
        eprintln!("{line}");
    }
    if let Some((n, file)) = &report.validation {
        eprintln!(
            "validate: the rows of the {n} held-out draws are in {}",
            file.display()
        );
    }
    eprintln!("{}", report.summary_line(&engine));
    if let Some(path) = &a.best {
        let text = std::fs::read_to_string(&a.sweep)
            .map_err(|e| Error::io(format!("cannot read {}", a.sweep.display()), e))?;
        let which = match a.best_draws.as_str() {
            "validate" => BestDraws::Validate,
            _ => BestDraws::Search,
        };
        write_best_file(&sweep, &text, &report, (path, which))?;
        eprintln!(
            "best: {} pins the {}",
            path.display(),
            if report.spec.several() {
                "points of each search's front"
            } else {
                "best candidates"
            }
        );
    }
    if let (Some(path), false) = (&a.front, report.interrupted) {
        eprintln!("front: each search's front is in {}", path.display());
    }
    if report.interrupted {
        eprintln!(
            "interrupted: every finished generation is written; run again with --resume to \
             continue"
        );
        return Ok(ExitCode::from(130));
    }
    Ok(ExitCode::SUCCESS)
}

fn sensitivity(a: SensitivityArgs) -> Result<ExitCode> {
    use syncsweep::sensitivity::{check_outputs, sensitivity_with, SensitivityOptions};
    let started = std::time::Instant::now();
    let sweep = load(&a.sweep, &a.lint)?;
    let opts = SensitivityOptions {
        run: RunOptions {
            target: Target::File(a.out.clone()),
            shard: a
                .shard
                .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
                .transpose()?,
            policy: Policy::new(a.resume, a.force, a.allow_mixed)?,
            quiet: a.quiet,
            started: Some(started),
        },
        indices: a.indices.clone(),
    };
    check_outputs(&sweep, &opts)?;
    let (engine, why) = engine(&a.engine, &sweep, opts.run.shard)?;
    install_interrupt_handler();
    let report = sensitivity_with(
        &sweep,
        &engine,
        &opts,
        RunHooks {
            on_start: Some(&mut || eprintln!("{why}")),
            progress: None,
        },
    )?;
    eprintln!("{}", report.run.summary_line(&engine));
    if report.run.interrupted {
        eprintln!(
            "interrupted: every finished row is written; run again with --resume to continue"
        );
        return Ok(ExitCode::from(130));
    }
    if let (Some(analysis), Some(path)) = (&report.analysis, &a.indices) {
        for note in &analysis.notes {
            eprintln!("note: {note}");
        }
        // A glance at the answer, where it fits a terminal.
        if analysis.ranking.len() <= 24 {
            for line in &analysis.ranking {
                eprintln!("{line}");
            }
        }
        eprintln!(
            "indices: {} rows in {}",
            analysis.batch.len(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn trace(a: TraceArgs) -> Result<ExitCode> {
    let sweep = load(&a.sweep, &a.lint)?;
    check_trace(&sweep, a.row, a.every)?;
    // Before tracing, so that a refusal costs no simulation.
    refuse_overwrite(a.out.as_deref(), a.force)?;
    refuse_overwrite(a.gif.as_deref(), a.force)?;
    let (engine, why) = engine(&a.engine, &sweep, None)?;
    let figures = syncsweep::output::plots::TraceFigures {
        subtitle: syncsweep::output::trace::row_caption(&sweep, a.row),
        made_by: format!(
            "{}, row {}: made by {}",
            sweep.file,
            a.row,
            engine.maker().describe()
        ),
        format: syncsweep::output::plots::Format::from_extension(&a.plot_format)
            .expect("clap admits png and svg only"),
    };
    if let Some(dir) = &a.plot {
        for f in figures.files(dir) {
            refuse_overwrite(Some(&f), a.force)?;
        }
    }
    eprintln!("{why}");
    let run = trace_row(&sweep, &engine, a.row, a.every)?;
    let single = engine.precision() == "f32";
    write_trace(&run.trace, &run.comments, single, a.out.as_deref())?;
    eprintln!(
        "trace: row {}, {} samples, status {}, steps {}",
        a.row,
        run.trace.points.len(),
        run.metrics.status.name(),
        run.metrics.steps
    );
    draw_trace(
        &run.trace,
        &figures,
        a.plot.as_deref(),
        a.gif.as_deref(),
        a.frames,
    )?;
    Ok(ExitCode::SUCCESS)
}

/// Refuses to overwrite `out` (where given) without `force`.
fn refuse_overwrite(out: Option<&Path>, force: bool) -> Result<()> {
    match out {
        Some(p) => Ok(syncsweep::output::sink::refuse_overwrite(p, force)?),
        None => Ok(()),
    }
}

/// The figures and the animation asked for with `--plot` and `--gif`.
fn draw_trace(
    trace: &Trace,
    figures: &syncsweep::output::plots::TraceFigures,
    plot: Option<&Path>,
    gif: Option<&Path>,
    frames: usize,
) -> Result<()> {
    if let Some(dir) = plot {
        let files = syncsweep::output::plots::plot_trace_with(trace, dir, figures)?;
        for f in files {
            eprintln!("trace: wrote {}", f.display());
        }
    }
    if let Some(path) = gif {
        syncsweep::output::plots::animate_trace(trace, path, frames)?;
        eprintln!("trace: wrote {}", path.display());
    }
    Ok(())
}

fn plot(a: PlotArgs) -> Result<ExitCode> {
    use syncsweep::output::plots::{plot_convergence, plot_front, plot_sweep_styled, PlotStyle};
    refuse_overwrite(Some(&a.out), a.force)?;
    // clap admits only the names these take.
    let style = PlotStyle {
        scale: ColorScale::from_name(&a.color_scale).expect("a colour scale's name"),
        spread: a
            .spread
            .as_deref()
            .map(|s| Spread::from_name(s).expect("a spread's name")),
    };
    if a.indices {
        syncsweep::output::plots::plot_indices(&a.file, &a.out)?;
        eprintln!("plot: wrote {}", a.out.display());
        return Ok(ExitCode::SUCCESS);
    }
    match (a.convergence, &a.x, &a.color) {
        (true, _, _) => plot_convergence(&a.file, a.color.as_deref(), style.scale, &a.out)?,
        (false, Some(x), Some(color)) => {
            plot_sweep_styled(&a.file, x, a.y.as_deref(), color, style, &a.out)?
        }
        (false, Some(x), None) => plot_front(&a.file, x, a.y.as_deref(), &a.out)?,
        _ => unreachable!("clap requires --x without --convergence"),
    }
    eprintln!("plot: wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

fn merge(a: MergeArgs) -> Result<ExitCode> {
    use syncsweep::output::merge::{merge, MergeOptions};
    let opts = MergeOptions {
        allow_gaps: a.allow_gaps,
        allow_mixed: a.allow_mixed,
        force: a.force,
    };
    let n = merge(&a.inputs, &a.out, opts)?;
    eprintln!(
        "merged {} files, {n} rows, into {}",
        a.inputs.len(),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn keys(a: KeysArgs) -> Result<ExitCode> {
    let table = syncsweep::sweep::spec::markdown_table()
        + &syncsweep::optimize::spec::markdown_rows()
        + &syncsweep::sensitivity::spec::markdown_rows();
    let Some(filter) = a.filter else {
        print!("{table}");
        return Ok(ExitCode::SUCCESS);
    };
    let mut lines = table.lines();
    let head: Vec<&str> = lines.by_ref().take(2).collect();
    let key_of = |line: &str| line.split('`').nth(1).unwrap_or("").to_string();
    let rows: Vec<&str> = lines.collect();
    // A section or table by its name, else a part of a key's name.
    let section = |k: &str| {
        let k = k.trim_start_matches("[[").replace("]] ", ".");
        k.split('.').next().unwrap_or("").to_string()
    };
    let mut shown: Vec<&str> = rows
        .iter()
        .copied()
        .filter(|l| section(&key_of(l)) == filter)
        .collect();
    if shown.is_empty() {
        shown = rows
            .iter()
            .copied()
            .filter(|l| key_of(l).contains(filter.as_str()))
            .collect();
    }
    if shown.is_empty() {
        let sections: Vec<String> = rows.iter().map(|l| section(&key_of(l))).collect();
        let mut names: Vec<&str> = Vec::new();
        for n in &sections {
            if !names.contains(&n.as_str()) {
                names.push(n);
            }
        }
        let near = syncsweep::sweep::suggest::closest(&filter, names.iter().copied());
        return Err(Error::Invalid(format!(
            "keys {filter}: no section, table or key name holds it{}; sections are {}",
            near.map_or(String::new(), |n| format!(" (did you mean {n}?)")),
            names.join(", ")
        )));
    }
    println!("{}", head.join("\n"));
    for l in shown {
        println!("{l}");
    }
    Ok(ExitCode::SUCCESS)
}

fn devices() -> Result<ExitCode> {
    print!("{}", syncsweep::engine::Devices::probe()?);
    Ok(ExitCode::SUCCESS)
}

fn check(a: CheckArgs) -> Result<ExitCode> {
    let seed = a.seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(1)
    });
    let engine = syncsweep::engine::gpu::GpuEngine::new(a.adapter.as_deref())
        .map_err(|e| Error::from(e).context("check"))?;
    println!("check: adapter {}, seed {seed}", engine.adapter_summary());
    let report = syncsweep::check::check(&engine, seed);
    println!("{report}");
    if report.passed() {
        println!("check: all kernels agree with the CPU reference");
        Ok(ExitCode::SUCCESS)
    } else {
        println!("check: FAILED");
        Ok(ExitCode::from(1))
    }
}

fn summary(a: SummaryArgs) -> Result<ExitCode> {
    print!(
        "{}",
        syncsweep::output::summary::summary(&a.file, &a.by, a.top)?
    );
    Ok(ExitCode::SUCCESS)
}

fn compare(a: CompareArgs) -> Result<ExitCode> {
    use syncsweep::output::compare::{compare, CompareOptions, Test};
    let c = compare(
        &a.file,
        &CompareOptions {
            metric: a.metric,
            between: a.between,
            paired_on: a.paired_on,
            higher_is_better: a.higher_is_better,
            level: a.level,
            test: match a.test.as_str() {
                "wilcoxon" => Test::Wilcoxon,
                _ => Test::T,
            },
        },
    )?;
    print!("{}", if a.json { c.json() } else { c.text() });
    Ok(ExitCode::SUCCESS)
}

/// The sweep file `path`, its lints printed as warnings on stderr (or, `strict`, the first
/// refused).
fn load(path: &Path, lint: &LintOpts) -> Result<Sweep> {
    let sweep = Sweep::from_file(path)?;
    if let (true, Some(first)) = (lint.strict, sweep.lints.first()) {
        let mut refused = first.clone();
        refused.msg.push_str(" (refused: --strict)");
        return Err(Error::Spec(refused));
    }
    for l in &sweep.lints {
        eprintln!("warning: {l}");
    }
    Ok(sweep)
}

/// The engine `opts` asks for, fitted to the sweep (a `shard`'s choice by the whole sweep's
/// work), and the line that says which and why (printed once the work starts, after any
/// refusal).
fn engine(opts: &EngineOpts, sweep: &Sweep, shard: Option<Shard>) -> Result<(Engine, String)> {
    syncsweep::runner::engine_for_work(
        sweep,
        opts.engine.into(),
        (opts.adapter.as_deref(), opts.threads),
        syncsweep::runner::Work::of_sweep(sweep).for_shard(shard),
    )
}

/// A callback that prints `line` on stderr the first time it is called.
fn say_once(line: String) -> impl FnMut(u64, u64) -> bool {
    let mut said = false;
    move |_, _| {
        if !said {
            eprintln!("{line}");
            said = true;
        }
        true
    }
}
