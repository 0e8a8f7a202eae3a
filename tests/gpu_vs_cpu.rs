//! Every GPU kernel against its CPU twin on fresh random inputs, and whole batches GPU vs CPU.
//!
//! Each test draws a fresh seed (printed, so a failure can be replayed with
//! `SYNCSWEEP_TEST_SEED=<seed>`). Tolerances and their reasons live next to each comparison in
//! src/engine/gpu/check.rs and are printed in the table of each test (`--nocapture`).
//! Without a GPU adapter every test says so on stderr and checks the CPU engine instead.

use std::sync::OnceLock;
use syncsweep::engine::cpu;
use syncsweep::engine::gpu::check::{self, Quantity, ROW_TOLERANCE};
use syncsweep::engine::gpu::{GpuEngine, GpuError};
use syncsweep::metrics::Status;
use syncsweep::model::Method;

fn engine() -> Result<&'static GpuEngine, &'static str> {
    static E: OnceLock<Result<GpuEngine, String>> = OnceLock::new();
    let e = E.get_or_init(|| {
        let r = GpuEngine::new(None).map_err(|e| e.0);
        if let Ok(e) = &r {
            eprintln!("GPU tests run on adapter: {}", e.adapter_summary());
        }
        r
    });
    e.as_ref().map_err(|s| s.as_str())
}

/// The engine, or `None` after running the CPU fallback's own check (the paper's experiment).
fn engine_or_fallback(test: &str) -> Option<&'static GpuEngine> {
    match engine() {
        Ok(e) => {
            println!("{test}: adapter {}", e.adapter_summary());
            Some(e)
        }
        Err(why) => {
            eprintln!("no GPU adapter found: {}; GPU kernel tests skipped, engine tests run on the CPU fallback", why.trim_start_matches("no GPU adapter found: "));
            let m = cpu::simulate(&check::paper_network(Method::Ode3, 0.01));
            assert_eq!(m.status, Status::Ok);
            None
        }
    }
}

fn seed(salt: u64) -> u64 {
    let s = std::env::var("SYNCSWEEP_TEST_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap()
                .as_nanos() as u64
        });
    s ^ salt
}

fn assert_all(test: &str, seed: u64, qs: Result<Vec<Quantity>, GpuError>) {
    let qs = qs.unwrap_or_else(|e| panic!("{test}: the kernel did not run: {e}"));
    let report = check::CheckReport {
        adapter: engine().unwrap().adapter_summary(),
        seed,
        quantities: qs,
    };
    println!("{report}");
    for q in &report.quantities {
        assert!(
            q.passed(),
            "{test} (SYNCSWEEP_TEST_SEED={seed}): {} / {} failed in {} of {} cases (tolerance: {}); first: {}",
            q.kernel,
            q.name,
            q.failures,
            q.cases,
            q.reason,
            q.worst.as_deref().unwrap_or("-")
        );
    }
}

fn unit(e: &GpuEngine) -> f64 {
    check::device_unit(e).expect("trig kernel runs")
}

/// Says which adapter ran these tests (or that none exists); asserts nothing.
#[test]
fn gpu_adapter_in_use() {
    match engine() {
        Ok(e) => {
            let name = e.adapter_summary();
            eprintln!("GPU kernel tests ran on: {name}");
            // The adapter the engine holds is one that wgpu lists.
            let listed = syncsweep::engine::gpu::list_adapters();
            assert!(
                listed.iter().any(|a| name.starts_with(&a.name)),
                "{name} is not among {listed:?}"
            );
        }
        Err(why) => {
            eprintln!("no GPU adapter found: {}; GPU kernel tests skipped, engine tests run on the CPU fallback", why.trim_start_matches("no GPU adapter found: "));
            assert!(
                syncsweep::engine::Engine::gpu(None, 1).is_err(),
                "the engine must not come up where the tests found no adapter"
            );
        }
    }
}

#[test]
fn device_trig_is_within_the_wgsl_bound() {
    let Some(e) = engine_or_fallback("trig") else {
        return;
    };
    let q = check::check_trig(e, 4096);
    assert_all("trig", 0, q.map(|q| vec![q]));
}

#[test]
fn forward_kinematics_matches_cpu() {
    let Some(e) = engine_or_fallback("forward_kinematics") else {
        return;
    };
    let s = seed(1);
    assert_all(
        "forward_kinematics",
        s,
        check::check_forward_kinematics(e, unit(e), s, 1024),
    );
}

#[test]
fn reduced_dynamics_matches_cpu() {
    let Some(e) = engine_or_fallback("reduced_dynamics") else {
        return;
    };
    let s = seed(2);
    assert_all(
        "reduced_dynamics",
        s,
        check::check_reduced_dynamics(e, unit(e), s, 1024),
    );
}

#[test]
fn desired_matches_cpu() {
    let Some(e) = engine_or_fallback("desired") else {
        return;
    };
    let s = seed(3);
    assert_all("desired", s, check::check_desired(e, unit(e), s, 1024));
}

#[test]
fn network_accelerations_match_cpu() {
    let Some(e) = engine_or_fallback("network_accelerations") else {
        return;
    };
    let s = seed(4);
    assert_all(
        "network_accelerations",
        s,
        check::check_network_accelerations(e, unit(e), s, 256),
    );
}

#[test]
fn rk_step_matches_cpu() {
    let Some(e) = engine_or_fallback("rk_step") else {
        return;
    };
    let s = seed(5);
    assert_all("rk_step", s, check::check_rk_step(e, unit(e), s, 256));
}

#[test]
fn metrics_sample_matches_cpu() {
    let Some(e) = engine_or_fallback("metrics") else {
        return;
    };
    let s = seed(6);
    assert_all("metrics", s, check::check_metrics(e, unit(e), s, 128));
}

/// Several hundred random networks (sizes 1..=16, every scheme, topology, law, method, pulse
/// and window kind) plus the paper's experiment, a diverging pd_plus (MODEL.md 4) and an
/// unassemblable robot, in one batch: same status and steps, metrics within ROW_TOLERANCE.
#[test]
fn full_batch_rows_match_cpu() {
    let s = seed(7);
    let nets = check::check_batch(s, 300, 0.3);
    let cpu_rows = cpu::run_batch(&nets);
    assert_eq!(
        cpu_rows[2].status,
        Status::Diverged,
        "pd_plus at dt = 0.01 diverges"
    );
    assert_eq!(
        cpu_rows[3].status,
        Status::Singular,
        "L5 = 0.6 cannot assemble"
    );
    let Some(e) = engine_or_fallback("full_batch") else {
        return;
    };
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("full_batch", s, Ok(qs));
    assert_eq!(gpu_rows[2].status, Status::Diverged);
    assert_eq!(gpu_rows[3].status, Status::Singular);
}

/// Pulse edges a hair (below the f32 clock's error, above the CPU's 1e-9 s) beside a stage
/// time: the GPU must still take the CPU's side of each edge.
#[test]
fn pulses_beside_a_stage_time_match_cpu() {
    let s = seed(9);
    let mut nets = Vec::new();
    for (k, method) in [Method::Euler, Method::Ode3, Method::Rk4]
        .into_iter()
        .enumerate()
    {
        for off in [-3e-7, -5e-8, 5e-8, 3e-7] {
            let mut net = check::paper_network(method, 0.002);
            net.stepping.duration = 0.5;
            // Ends near a stage time with c = 1/2 (and c = 1 for euler), on robot 1 and 3.
            let stage = 0.2 + 0.001 * (k + 1) as f64;
            net.disturbances = vec![
                syncsweep::model::Disturbance {
                    robot: 1,
                    force: syncsweep::real::Vec2::new(3.0, -2.0),
                    t0: 0.1 + off,
                    duration: stage - 0.1,
                },
                syncsweep::model::Disturbance {
                    robot: 3,
                    force: syncsweep::real::Vec2::new(-2.0, 3.0),
                    t0: stage + 0.0005 + off,
                    duration: 0.05,
                },
            ];
            nets.push(net);
        }
    }
    let cpu_rows = cpu::run_batch(&nets);
    let Some(e) = engine_or_fallback("pulses_beside_a_stage_time") else {
        return;
    };
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("pulses_beside_a_stage_time", s, Ok(qs));
}

/// One SIMD group of lavapipe mixing a 14-robot euler network with 9-robot rk4 ones runs its
/// loops at 14 robots and 4 stages at once: the steps per dispatch must fit that, not the
/// costliest network alone (which let the loop limiter cut the second dispatch short).
#[test]
fn mixed_sizes_and_methods_share_the_loop_budget() {
    let s = seed(10);
    let mut nets = Vec::new();
    for k in 0..16 {
        let (n, method) = if k % 2 == 0 {
            (14, Method::Euler)
        } else {
            (9, Method::Rk4)
        };
        let mut net = check::paper_network(method, 0.002);
        net.stepping.duration = 0.3;
        while net.q0.len() < n {
            let j = net.q0.len() % 4;
            net.q0.push(net.q0[j]);
            net.qd0.push(net.qd0[0]);
            net.gains.push(net.gains[0]);
        }
        net.coupling = syncsweep::network::Coupling::new(
            syncsweep::network::Scheme::Laplacian,
            &syncsweep::network::Topology::Ring,
            0.5,
            n,
        )
        .unwrap()
        .into();
        nets.push(net);
    }
    let cpu_rows = cpu::run_batch(&nets);
    let Some(e) = engine_or_fallback("mixed_sizes_and_methods") else {
        return;
    };
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("mixed_sizes_and_methods", s, Ok(qs));
}

/// The specialised step pipelines (law, wrap, method, pulses and, up to 4 robots, the robot
/// count fixed at compile time) on random networks of six specialisations, every one compiled.
#[test]
fn specialised_pipelines_match_cpu() {
    use rand::SeedableRng;
    use syncsweep::engine::gpu::pipelines::Spec;
    let s = seed(11);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
    let o = check::RandomNet {
        max_robots: 4,
        duration: 0.4,
        spread: 0.5,
    };
    // Compilation dominates: keep six specialisations, ten networks each.
    let mut kept: Vec<(Spec, usize)> = Vec::new();
    let mut nets = Vec::new();
    for _ in 0..2000 {
        let net = check::random_network(&mut rng, &o);
        let spec = Spec::of(&net, 4);
        // Three specialisations with pulses and three without, whatever the seed draws first.
        let full = kept.iter().filter(|(k, _)| k.pulses == spec.pulses).count() >= 3;
        match kept.iter_mut().find(|(k, _)| *k == spec) {
            Some((_, count)) if *count < 10 => *count += 1,
            Some(_) => continue,
            None if !full => kept.push((spec, 1)),
            None => continue,
        }
        nets.push(net);
    }
    assert!(kept.iter().any(|(k, _)| k.pulses == 1) && kept.iter().any(|(k, _)| k.pulses == 0));
    let cpu_rows = cpu::run_batch(&nets);
    let Some(e) = engine_or_fallback("specialised_pipelines") else {
        return;
    };
    let gpu_rows = e.run_batch_with(&nets, 0).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("specialised_pipelines", s, Ok(qs));
}

/// Large networks (up to 64 robots) run in the 64-robot variant, one step per dispatch.
#[test]
fn large_networks_match_cpu() {
    let s = seed(8);
    let mut nets = Vec::new();
    for n in [17usize, 40, 64] {
        let mut net = check::paper_network(Method::Rk4, 0.01);
        net.stepping.duration = 0.3;
        while net.q0.len() < n {
            let k = net.q0.len() % 4;
            net.q0.push(net.q0[k]);
            net.qd0.push(net.qd0[0]);
            net.gains.push(net.gains[0]);
        }
        let topo = syncsweep::network::Topology::SmallWorld {
            k: 4,
            p: 0.3,
            seed: s,
        };
        net.coupling =
            syncsweep::network::Coupling::new(syncsweep::network::Scheme::Laplacian, &topo, 0.5, n)
                .unwrap()
                .into();
        nets.push(net);
    }
    let cpu_rows = cpu::run_batch(&nets);
    let Some(e) = engine_or_fallback("large_networks") else {
        return;
    };
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("large_networks", s, Ok(qs));
}

/// The trace has every `every`-th sample, and its values are those of the CPU run.
#[test]
fn trace_matches_cpu() {
    let net = check::paper_network(Method::Ode3, 0.01);
    let mut cpu_trace = syncsweep::output::trace::Trace::new(&net);
    cpu::simulate_observed(&net, &mut |s| cpu_trace.push(s));
    let Some(e) = engine_or_fallback("trace") else {
        return;
    };
    let every = 7;
    let tr = e.trace(&net, every).expect("trace runs");
    assert_eq!(tr.points.len(), 401usize.div_ceil(every));
    for (k, g) in tr.points.iter().enumerate() {
        let c = &cpu_trace.points[k * every];
        assert!((g.t - c.t).abs() < 1e-6, "sample {k}: t {} vs {}", g.t, c.t);
        for i in 0..4 {
            for j in 0..2 {
                // f32 state drift over the run (BENCHMARKS.md): well under 1e-5 rad and m.
                assert!(
                    (g.q[i][j] - c.q[i][j]).abs() < 1e-5,
                    "sample {k} robot {i} q {:?} {:?}",
                    g.q[i],
                    c.q[i]
                );
                assert!(
                    (g.p[i][j] - c.p[i][j]).abs() < 1e-5,
                    "sample {k} robot {i} p"
                );
                assert!(
                    (g.tau[i][j] - c.tau[i][j]).abs() < 1e-3 * (1.0 + c.tau[i][j].abs()),
                    "sample {k} robot {i} tau"
                );
            }
        }
    }
}

#[test]
fn dopri5_is_refused_with_a_clear_message() {
    let Some(e) = engine_or_fallback("dopri5") else {
        return;
    };
    let err = e
        .run_batch(&[check::paper_network(Method::Dopri5, 0.01)])
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("dopri5 is CPU-only; use --engine cpu"),
        "{err}"
    );
}

#[test]
fn shader_errors_carry_nagas_message() {
    let Some(e) = engine_or_fallback("shader_errors") else {
        return;
    };
    let err = e
        .compile_wgsl_for_test("fn broken() -> f32 { return vec2<f32>(1.0); }")
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("failed to compile") && msg.contains("broken"),
        "{msg}"
    );
}

#[test]
fn adapters_are_listed() {
    let list = syncsweep::engine::gpu::list_adapters();
    for a in &list {
        println!("adapter: {a}");
    }
    if engine().is_ok() {
        assert!(!list.is_empty());
        assert!(GpuEngine::new(Some("no-such-adapter-name")).is_err());
    }
}
