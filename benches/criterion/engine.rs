//! Criterion benches: one robot's dynamics (`f64`, and eight robots at once in `F64x8` lanes),
//! one integrator step of a paper-sized network with the `f64` reference, and a paper-sized
//! sweep on the CPU engine with every instruction set this CPU has (1 thread) and the widest
//! on all threads, and on the GPU engine when an adapter exists. Throughput is reported in
//! robot-steps (elements).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::hint::black_box;
use syncsweep::bench::workload;
use syncsweep::engine::cpu::{run_batch_with, Isa, Reference};
use syncsweep::engine::{Engine, EngineChoice};
use syncsweep::model::robot::{reduced_dynamics, RobotParams};
use syncsweep::model::Method;
use syncsweep::physics::control::Evaluation;
use syncsweep::physics::disturbance::Side;
use syncsweep::real::{F64x8, Real, Vec2};

fn dynamics(c: &mut Criterion) {
    let robot = RobotParams::default();
    let q = Vec2::new(1.8, 0.15);
    let qd = Vec2::new(0.3, -0.7);
    let mut g = c.benchmark_group("robot");
    g.throughput(Throughput::Elements(1));
    g.bench_function("reduced_dynamics_f64", |b| {
        b.iter(|| reduced_dynamics(&robot, black_box(&q), black_box(&qd), 1e-6))
    });
    // Eight robots in lanes: what the AVX-512 engine evaluates at once (compiled here for the
    // baseline, as a plain function; the engine's kernels are faster).
    let robot8 = RobotParams::<F64x8>::gather(|_| &robot);
    let q8 = Vec2::from_fn(|i| Vec2::new(1.8 + 0.01 * i as f64, 0.15));
    let qd8 = Vec2::from_fn(|_| qd);
    g.throughput(Throughput::Elements(8));
    g.bench_function("reduced_dynamics_f64x8_baseline", |b| {
        b.iter(|| reduced_dynamics(&robot8, black_box(&q8), black_box(&qd8), F64x8::splat(1e-6)))
    });
    g.finish();
}

fn one_step(c: &mut Criterion) {
    // One step of a paper network (4 robots) with the f64 reference: the stages after the
    // first (which the engine shares with the metric sample).
    let mut g = c.benchmark_group("network");
    for method in [Method::Euler, Method::Ode3, Method::Rk4] {
        let net = workload(1, 4, method.name(), 4.0).unwrap().remove(0);
        let mut reference = Reference::new(&net);
        let qdd0 = reference
            .evaluate(0.0, Side::Right, &net.q0, &net.qd0, Evaluation::Sample)
            .unwrap()
            .q_ddot
            .clone();
        g.throughput(Throughput::Elements(4));
        g.bench_function(format!("{}_step_4_robots", method.name()), |b| {
            b.iter(|| {
                reference
                    .step(1.0, 0.01, black_box(&net.q0), &net.qd0, &qdd0, &[])
                    .map(|(q, _)| q[0])
            })
        });
        if method == Method::Rk4 {
            // One full evaluation of the closed loop: what each sample costs.
            g.bench_function("network_accelerations_4_robots", |b| {
                b.iter(|| {
                    reference
                        .evaluate(
                            1.0,
                            Side::Right,
                            black_box(&net.q0),
                            &net.qd0,
                            Evaluation::Sample,
                        )
                        .is_some()
                })
            });
        }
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
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for isa in Isa::available() {
        g.bench_function(format!("cpu_1_thread_{}", isa.name()), |b| {
            b.iter(|| one.install(|| run_batch_with(black_box(&nets), isa)))
        });
    }
    let cpu = Engine::cpu(0).unwrap();
    g.bench_function("cpu_all_threads", |b| {
        b.iter(|| cpu.run_batch(black_box(&nets)).unwrap())
    });
    match Engine::select(EngineChoice::Gpu, None, 0, None, None) {
        Ok((e, _)) => {
            g.bench_function("gpu", |b| b.iter(|| e.run_batch(black_box(&nets)).unwrap()));
        }
        Err(e) => eprintln!("bench: no GPU engine ({e}); GPU bench skipped"),
    }
    g.finish();
}

criterion_group!(benches, dynamics, one_step, sweep);
criterion_main!(benches);
