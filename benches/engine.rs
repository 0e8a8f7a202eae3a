//! Criterion benches: the per-robot dynamics evaluation, one integrator step of a paper-sized
//! network, and a paper-sized sweep on the CPU engine (1 thread and all threads) and on the
//! GPU engine when an adapter exists. Throughput is reported in robot-steps (elements).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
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
    // One step of a paper network (4 robots), the stages after the first (which the engine
    // shares with the metric sample) included.
    use syncsweep::control::{network_accelerations, RhsOut, RhsWork};
    use syncsweep::disturbance::Side;
    use syncsweep::integrate::{rk_step, tableau, StepWork};
    use syncsweep::model::Method;
    let mut g = c.benchmark_group("network");
    for method in [Method::Euler, Method::Ode3, Method::Rk4] {
        let net = workload(1, 4, method.name(), 4.0).unwrap().remove(0);
        let (mut work, mut out, mut step) = (RhsWork::new(4), RhsOut::new(4), StepWork::new(4));
        network_accelerations(
            &net,
            0.0,
            Side::Right,
            &net.q0,
            &net.qd0,
            &mut work,
            &mut out,
        )
        .unwrap();
        let qdd0 = out.q_ddot.clone();
        g.throughput(Throughput::Elements(4));
        g.bench_function(format!("{}_step_4_robots", method.name()), |b| {
            b.iter(|| {
                let mut f =
                    |t, side, q: &[Vector2<f64>], qd: &[Vector2<f64>], acc: &mut [Vector2<f64>]| {
                        network_accelerations(&net, t, side, q, qd, &mut work, &mut out)?;
                        acc.copy_from_slice(&out.q_ddot);
                        Ok(())
                    };
                rk_step(
                    tableau(method),
                    1.0,
                    0.01,
                    black_box(&net.q0),
                    &net.qd0,
                    &qdd0,
                    &mut step,
                    &mut f,
                )
                .unwrap();
                black_box(step.q_new[0])
            })
        });
        if method == Method::Rk4 {
            // One evaluation of the closed loop: what each stage costs.
            g.bench_function("network_accelerations_4_robots", |b| {
                b.iter(|| {
                    network_accelerations(
                        &net,
                        1.0,
                        Side::Right,
                        black_box(&net.q0),
                        &net.qd0,
                        &mut work,
                        &mut out,
                    )
                    .unwrap()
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
    let mut engines = vec![
        ("cpu_1_thread", Engine::cpu(1).unwrap()),
        ("cpu_all_threads", Engine::cpu(0).unwrap()),
    ];
    match Engine::select(EngineChoice::Gpu, None, 0, None) {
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
