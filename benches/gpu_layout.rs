//! GPU kernel layout measurements (BENCHMARKS.md, "GPU kernel layout"):
//! `cargo bench --bench gpu_layout -- [networks] [reps] [variant]`.
//!
//! 10,000 paper-sized networks (MODEL.md 5 with rk4, dt 0.01, 4 s): the CPU engine on all cores
//! (rayon) and the GPU engine under several layouts, side by side; robot-steps per second.

use std::time::Instant;
use syncsweep::check;
use syncsweep::engine::cpu;
use syncsweep::engine::gpu::{GpuEngine, GpuOptions};
use syncsweep::model::Method;

fn main() {
    let count: usize = std::env::args()
        .filter(|a| a != "--bench")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let net = check::paper_network(Method::Rk4, 0.01);
    let nets = vec![net.clone(); count];
    let robot_steps = (count * net.robots() * net.stepping.fixed_steps()) as f64;
    println!(
        "{count} networks x {} robots x {} steps = {robot_steps:.3e} robot-steps",
        net.robots(),
        net.stepping.fixed_steps()
    );
    println!("rayon threads: {}", rayon::current_num_threads());

    let reps: usize = std::env::args()
        .filter(|a| a != "--bench")
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let base = GpuOptions::default();
    let mut variants: Vec<(String, GpuOptions)> = Vec::new();
    for wg in [32u32, 64, 128] {
        variants.push((
            format!("gpu wg {wg}, spd {}, capacity 4", base.steps_per_dispatch),
            GpuOptions {
                workgroup_size: wg,
                ..base
            },
        ));
    }
    for spd in [10u32, 50, 1000] {
        variants.push((
            format!("gpu wg 64, spd {spd} (capped by loop budget), capacity 4"),
            GpuOptions {
                steps_per_dispatch: spd,
                ..base
            },
        ));
    }
    for cap in [16u32, 64] {
        variants.push((
            format!("gpu wg 64, spd {}, capacity {cap}", base.steps_per_dispatch),
            GpuOptions {
                capacity: Some(cap),
                ..base
            },
        ));
    }
    variants.push((
        "gpu wg 64, spd 100, capacity 4, no shader runtime checks".into(),
        GpuOptions {
            shader_checks: false,
            ..base
        },
    ));
    variants.push((
        "gpu wg 64, spd 100, capacity 4, generic pipeline (no specialisation)".into(),
        GpuOptions {
            specialise_min_work: u64::MAX,
            ..base
        },
    ));
    // One variant per process when asked (`gpu_layout N REPS VARIANT`): with many lavapipe
    // devices alive in one process, later ones ran measurably slower.
    if let Some(v) = std::env::args()
        .filter(|a| a != "--bench")
        .nth(3)
        .and_then(|s| s.parse::<usize>().ok())
    {
        variants = vec![variants[v].clone()];
    }
    // Engines first: pipeline creation (lavapipe's LLVM compile, seconds) is not a batch's cost.
    let mut engines = Vec::new();
    for (name, opt) in &variants {
        match GpuEngine::with_options(None, *opt) {
            Ok(e) => {
                e.run_batch(&nets[..1]).unwrap();
                e.prepare(&nets).unwrap();
                engines.push((name.clone(), e));
            }
            Err(e) => {
                println!("no GPU: {e}");
                return;
            }
        }
    }
    println!("adapter: {}", engines[0].1.adapter_summary());
    // Interleaved repetitions, best of `reps`: the machine is shared, so each variant's best run
    // is the least disturbed one.
    let mut cpu_best = f64::INFINITY;
    let mut best = vec![f64::INFINITY; engines.len()];
    let mut agree = vec![true; engines.len()];
    for _ in 0..reps {
        let t = Instant::now();
        let cpu_rows = cpu::run_batch(&nets);
        cpu_best = cpu_best.min(t.elapsed().as_secs_f64());
        for (k, (_, e)) in engines.iter().enumerate() {
            let t = Instant::now();
            let rows = e.run_batch(&nets).unwrap();
            best[k] = best[k].min(t.elapsed().as_secs_f64());
            agree[k] &= rows
                .iter()
                .zip(&cpu_rows)
                .all(|(g, c)| g.status == c.status && g.steps == c.steps);
        }
    }
    println!("best of {reps} interleaved runs:");
    println!(
        "{:<58} {:>8.2} s {:>12.3e} robot-steps/s",
        "cpu engine (f64, rayon)",
        cpu_best,
        robot_steps / cpu_best
    );
    for (k, (name, _)) in engines.iter().enumerate() {
        let s = best[k];
        println!(
            "{name:<58} {s:>8.2} s {:>12.3e} robot-steps/s  x{:.2} vs cpu{}",
            robot_steps / s,
            cpu_best / s,
            if agree[k] { "" } else { "  ROWS DISAGREE" }
        );
    }
}
