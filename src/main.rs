//! The `syncsweep` command line: a thin layer over the library.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use syncsweep::engine::{Engine, EngineChoice};
use syncsweep::output::trace::Trace;
use syncsweep::runner::{install_interrupt_handler, run_sweep, RunOptions, Shard};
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
struct EngineOpts {
    /// auto: the GPU when an adapter exists, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    engine: EngineArg,
    /// Pick a GPU adapter whose name contains this text (see `syncsweep devices`).
    #[arg(long)]
    adapter: Option<String>,
    /// CPU threads (default: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

#[derive(Subcommand)]
enum Command {
    /// Run a sweep: one CSV row per network.
    Run {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Output CSV (default: stdout).
        #[arg(short, long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        engine: EngineOpts,
        /// Run one shard: K/N, N (K from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX), or auto.
        #[arg(long)]
        shard: Option<String>,
        /// Continue into an existing output, skipping the rows already there.
        #[arg(long)]
        resume: bool,
        /// No progress bar.
        #[arg(short, long)]
        quiet: bool,
    },
    /// The time series of one network.
    Trace {
        /// The sweep file (TOML).
        sweep: PathBuf,
        /// Which row of the sweep (0-based, as in the `row` column).
        #[arg(long)]
        row: u64,
        /// Output CSV (default: stdout).
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Keep every K-th sample.
        #[arg(long, default_value_t = 1)]
        every: usize,
        #[command(flatten)]
        engine: EngineOpts,
    },
    /// Join shard outputs into one file in row order.
    Merge {
        /// Shard outputs.
        inputs: Vec<PathBuf>,
        /// Merged output.
        #[arg(short, long)]
        out: PathBuf,
        /// Merge even when rows are missing.
        #[arg(long)]
        allow_gaps: bool,
    },
    /// Every sweep-file key with its default and meaning (a Markdown table).
    Keys,
    /// Counts by status, best rows and per-parameter marginals of a results file.
    Summary {
        /// A results CSV.
        file: PathBuf,
        /// The metric to rank by (smallest first).
        #[arg(long, default_value = "sync_iae")]
        by: String,
        /// How many best rows to list.
        #[arg(long, default_value_t = 5)]
        top: usize,
    },
}

fn load(path: &PathBuf) -> Result<Sweep, String> {
    Sweep::from_file(path).map_err(|e| e.to_string())
}

fn engine(opts: &EngineOpts) -> Result<Engine, String> {
    let (e, why) = Engine::select(opts.engine.into(), opts.adapter.as_deref(), opts.threads)?;
    eprintln!("{why}");
    Ok(e)
}

fn real_main() -> Result<ExitCode, String> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            sweep,
            out,
            engine: eo,
            shard,
            resume,
            quiet,
        } => {
            let sweep = load(&sweep)?;
            let shard = shard
                .map(|s| Shard::parse(&s, &|v| std::env::var(v).ok()))
                .transpose()?;
            let engine = engine(&eo)?;
            install_interrupt_handler();
            let report = run_sweep(
                &sweep,
                &engine,
                &RunOptions {
                    out,
                    shard,
                    resume,
                    quiet,
                },
            )?;
            eprintln!("{}", report.summary_line(&engine));
            if report.interrupted {
                eprintln!("interrupted: every finished row is written; run again with --resume to continue");
                return Ok(ExitCode::from(130));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Trace {
            sweep,
            row,
            out,
            every,
            engine: eo,
        } => {
            let sweep = load(&sweep)?;
            if row >= sweep.rows() {
                return Err(format!(
                    "--row {row}: {} has rows 0..{}",
                    sweep.file,
                    sweep.rows()
                ));
            }
            if every == 0 {
                return Err("--every must be at least 1".into());
            }
            let net = sweep.network(row).map_err(|e| e.to_string())?;
            let _engine = engine(&eo)?;
            let mut trace = Trace::new(&net);
            let mut k = 0usize;
            let m = syncsweep::engine::cpu::simulate_observed(&net, &mut |s| {
                if k % every == 0 {
                    trace.push(s);
                }
                k += 1;
            });
            match out {
                Some(p) => {
                    let f = std::fs::File::create(&p)
                        .map_err(|e| format!("cannot create {}: {e}", p.display()))?;
                    trace
                        .write_csv(std::io::BufWriter::new(f))
                        .map_err(|e| e.to_string())?;
                }
                None => trace
                    .write_csv(std::io::stdout().lock())
                    .map_err(|e| e.to_string())?,
            }
            eprintln!(
                "trace: row {row}, {} samples, status {}, steps {}",
                trace.points.len(),
                m.status.name(),
                m.steps
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Keys => {
            print!("{}", syncsweep::sweep::spec::markdown_table());
            Ok(ExitCode::SUCCESS)
        }
        Command::Merge {
            inputs,
            out,
            allow_gaps,
        } => {
            let n = syncsweep::output::merge::merge(&inputs, &out, allow_gaps)?;
            eprintln!(
                "merged {} files, {n} rows, into {}",
                inputs.len(),
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Summary { file, by, top } => {
            print!("{}", syncsweep::output::summary::summary(&file, &by, top)?);
            Ok(ExitCode::SUCCESS)
        }
    }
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
