//! `syncsweep bench`: robot-steps per second of the engines side by side, on the workloads of
//! `syncsweep::bench` (the same that `cargo bench` times).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use syncsweep::bench::BenchRow;
use syncsweep::engine::{Engine, EngineChoice};
use syncsweep::error::{Error, Result};

#[derive(clap::Args)]
pub(crate) struct BenchArgs {
    /// Batch sizes (networks of 4 robots).
    #[arg(long, value_delimiter = ',', default_value = "100,1000,10000")]
    batches: Vec<usize>,
    /// Network sizes (robots), at the batch size --size-batch.
    #[arg(long, value_delimiter = ',', default_value = "2,4,8,16,32,64")]
    robots: Vec<usize>,
    /// Batch size of the network-size and integrator series.
    #[arg(long, default_value_t = 1000)]
    size_batch: usize,
    /// Integrators (at 4 robots, batch --size-batch).
    #[arg(long, value_delimiter = ',', default_value = "euler,ode3,rk4")]
    methods: Vec<String>,
    /// Simulated time per network (s); 4 s = 400 steps at dt = 0.01.
    #[arg(long, default_value_t = 4.0)]
    duration: f64,
    /// Repeats per point (the best is kept).
    #[arg(long, default_value_t = 2)]
    repeats: usize,
    /// Which engines: cpu, gpu, or both (the GPU is skipped, and said so, without an adapter);
    /// `cpu:ISA` (scalar, sse2, avx2, avx512, neon) runs the CPU engine on those instructions;
    /// `gpu:TUNING` the GPU engine under `key=value` settings joined by `:` (`gpu:wg=128:spd=400`;
    /// wg invocations per workgroup, spd steps per dispatch, dps dispatches per submission, cap
    /// private capacity 4/16/64, spec the specialisation threshold).
    #[arg(long, value_delimiter = ',', default_value = "cpu,gpu")]
    engines: Vec<String>,
    /// Batch sizes of the scaling grid (each at every --grid-robots); empty: no grid.
    #[arg(long, value_delimiter = ',')]
    grid_batches: Vec<usize>,
    /// Network sizes of the scaling grid.
    #[arg(long, value_delimiter = ',', default_value = "1,4,16,64")]
    grid_robots: Vec<usize>,
    /// Integrators of the scaling grid (each at every batch size and network size; dopri5 at
    /// rtol 1e-5, atol 1e-7, and its rate counts duration / dt steps per network).
    #[arg(long, value_delimiter = ',', default_value = "rk4")]
    grid_methods: Vec<String>,
    /// Simulated time per network in the grid (s); short, so that 1e6 networks of 64 robots
    /// fit in minutes.
    #[arg(long, default_value_t = 0.4)]
    grid_duration: f64,
    /// CPU threads; 0, the default, for all cores.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// GPU adapter name filter.
    #[arg(long)]
    adapter: Option<String>,
    /// Also write the table as CSV here.
    #[arg(short, long)]
    out: Option<PathBuf>,
}

pub(crate) fn bench(a: BenchArgs) -> Result<ExitCode> {
    let engines = bench_engines(&a)?;
    eprintln!("bench: machine {}", syncsweep::bench::machine());
    for e in &engines {
        eprintln!("bench: {}", e.describe());
    }
    let rows = bench_table(&a, &engines)?;
    if engines.len() >= 2 {
        print_ratios(&engines, &rows);
    }
    if let Some(p) = &a.out {
        write_bench_csv(p, &rows)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The engines of `--engines`; a GPU that cannot start is skipped, and said so.
fn bench_engines(a: &BenchArgs) -> Result<Vec<Engine>> {
    let mut engines: Vec<Engine> = Vec::new();
    for name in &a.engines {
        match name.as_str() {
            "cpu" => engines.push(Engine::cpu(a.threads)?),
            n if n.starts_with("cpu:") => {
                let isa = syncsweep::engine::cpu::Isa::from_name(&n[4..])
                    .map_err(|e| Error::from(e).context(format!("--engines {n}")))?;
                engines.push(Engine::cpu_with(a.threads, isa)?)
            }
            "gpu" => match Engine::select(
                EngineChoice::Gpu,
                a.adapter.as_deref(),
                a.threads,
                None,
                None,
            ) {
                Ok((e, _)) => engines.push(e),
                Err(e) => eprintln!("bench: GPU engine skipped: {e}"),
            },
            n if n.starts_with("gpu:") => {
                let options = syncsweep::engine::gpu::GpuOptions::parse(&n[4..])
                    .map_err(|e| Error::from(e).context(format!("--engines {n}")))?;
                match Engine::gpu_with(a.adapter.as_deref(), a.threads, options) {
                    Ok(e) => engines.push(e),
                    Err(e) => eprintln!("bench: GPU engine {n} skipped: {e}"),
                }
            }
            other => {
                return Err(Error::Invalid(format!(
                    "--engines: unknown engine '{other}' (cpu, cpu:ISA, gpu, gpu:TUNING)"
                )))
            }
        }
    }
    Ok(engines)
}

/// One workload of the bench: (series, networks, robots per network, integrator).
type BenchPoint = (&'static str, usize, usize, String);

/// The workloads, series by series: batch sizes, network sizes, integrators, then the grid.
fn bench_points(a: &BenchArgs) -> Vec<BenchPoint> {
    let mut points: Vec<BenchPoint> = Vec::new();
    for &b in &a.batches {
        points.push(("batch", b, 4, "rk4".into()));
    }
    for &n in &a.robots {
        points.push(("robots", a.size_batch, n, "rk4".into()));
    }
    for m in &a.methods {
        points.push(("method", a.size_batch, 4, m.clone()));
    }
    for m in &a.grid_methods {
        for &b in &a.grid_batches {
            for &n in &a.grid_robots {
                points.push(("grid", b, n, m.clone()));
            }
        }
    }
    points
}

/// Times every workload on every engine, printing each row as it is measured.
fn bench_table(a: &BenchArgs, engines: &[Engine]) -> Result<Vec<BenchRow>> {
    let mut rows = Vec::new();
    println!(
        "{:<7} {:<4} {:>9} {:>6} {:<6} {:>10} {:>14} {:>12}",
        "series", "eng", "networks", "robots", "method", "wall_s", "robot-steps/s", "ns/robot-step"
    );
    for point in bench_points(a) {
        rows.extend(bench_point(a, engines, point)?);
    }
    Ok(rows)
}

/// Times one workload on every engine (one row per engine, in engine order).
fn bench_point(
    a: &BenchArgs,
    engines: &[Engine],
    (series, nb, nr, method): BenchPoint,
) -> Result<Vec<BenchRow>> {
    let duration = if series == "grid" {
        a.grid_duration
    } else {
        a.duration
    };
    let sweep = syncsweep::bench::workload_sweep(nb, nr, &method, duration)?;
    let steps = sweep.network(0)?.stepping.fixed_steps() as u64;
    // Chunks as a run would make them (the grid reaches a million networks).
    let chunk = (1u64 << 22) / (nr as u64 * nr as u64 + 16);
    let mut rows = Vec::new();
    for e in engines {
        let wall = syncsweep::bench::time_sweep(e, &sweep, chunk.max(256), a.repeats)?;
        let row = BenchRow {
            series,
            engine: e.name().into(),
            device: e.describe(),
            networks: nb,
            robots: nr,
            method: method.clone(),
            steps,
            wall_s: wall,
        };
        println!(
            "{:<7} {:<4} {:>9} {:>6} {:<6} {:>10.3} {:>14.4e} {:>12.1}",
            series,
            row.engine,
            nb,
            nr,
            method,
            wall,
            row.rate(),
            row.ns_per_robot_step()
        );
        rows.push(row);
    }
    Ok(rows)
}

/// Side-by-side ratios where several engines ran: `rows` holds one run of each engine per
/// workload, in engine order.
fn print_ratios(engines: &[Engine], rows: &[BenchRow]) {
    println!(
        "\nrobot-steps per second against the first engine ({}), same workload, same run:",
        engines[0].describe()
    );
    for pair in rows.chunks(engines.len()) {
        let others: Vec<String> = pair[1..]
            .iter()
            .map(|r| format!("{}: {:.2}x", r.device, r.rate() / pair[0].rate()))
            .collect();
        println!(
            "  {:<7} networks={:<8} robots={:<3} {:<6} {}",
            pair[0].series,
            pair[0].networks,
            pair[0].robots,
            pair[0].method,
            others.join("  ")
        );
    }
}

fn write_bench_csv(p: &Path, rows: &[BenchRow]) -> Result<()> {
    let mut s = String::from(BenchRow::HEADER);
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv());
        s.push('\n');
    }
    std::fs::write(p, s).map_err(|e| Error::io(format!("cannot write {}", p.display()), e))?;
    eprintln!("bench: wrote {}", p.display());
    Ok(())
}
