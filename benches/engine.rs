//! Criterion benches: the per-robot dynamics evaluation, one integrator step of a paper-sized
//! network, and a paper-sized sweep on the CPU engine (1 thread and all threads) and on the
//! GPU engine when an adapter exists. Throughput is reported in robot-steps (elements).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::Vector2;
use std::hint::black_box;
use syncsweep::bench::workload;
use syncsweep::engine::{Engine, EngineChoice};
use syncsweep::robot::{reduced_dynamics, RobotParams};

fn dynamics(c: &mut Criterion) {
    let robot = RobotParams::default();
    let q = Vector2::new(1.8, 0.15);
    let qd = Vector2::new(0.3, -0.7);
    let mut g = c.benchmark_group("robot");
    g.throughput(Throughput::Elements(1));
    g.bench_function("reduced_dynamics", |b| {
        b.iter(|| reduced_dynamics(&robot, black_box(&q), black_box(&qd), 1e-6).unwrap())
    });
    g.finish();
}

fn one_step(c: &mut Criterion) {
    // One rk4 step of a paper network: a one-step run, minus the cost of the initial sample.
    let mut g = c.benchmark_group("network");
    for method in ["euler", "ode3", "rk4"] {
        let one = workload(1, 4, method, 0.01).unwrap().remove(0);
        g.throughput(Throughput::Elements(4));
        g.bench_function(format!("{method}_one_step_4_robots"), |b| {
            b.iter_batched(|| one.clone(), |n| syncsweep::engine::cpu::simulate(&n), BatchSize::SmallInput)
        });
    }
    g.finish();
}

fn sweep(c: &mut Criterion) {
    let networks = 256;
    let nets = workload(networks, 4, "rk4", 4.0).unwrap();
    let robot_steps = (networks * 4 * 400) as u64;
    let mut g = c.benchmark_group("paper_sweep_256x4_rk4_400_steps");
    g.sample_size(10);
    g.throughput(Throughput::Elements(robot_steps));
    let mut engines = vec![("cpu_1_thread", Engine::cpu(1).unwrap()), ("cpu_all_threads", Engine::cpu(0).unwrap())];
    match Engine::select(EngineChoice::Gpu, None, 0) {
        Ok((e, _)) => engines.push(("gpu", e)),
        Err(e) => eprintln!("bench: no GPU engine ({e}); GPU bench skipped"),
    }
    for (name, e) in &engines {
        g.bench_function(*name, |b| b.iter(|| e.run_batch(black_box(&nets)).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, dynamics, one_step, sweep);
criterion_main!(benches);
