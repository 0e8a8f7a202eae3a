//! Every GPU kernel against its CPU twin on fresh random inputs, and whole batches GPU vs CPU.
//!
//! Each run draws a fresh seed, salted per test (printed, so a failure can be replayed with
//! `SYNCSWEEP_TEST_SEED=<seed>`). Tolerances and their reasons live next to each comparison in
//! src/engine/gpu/check/ (tolerance.rs, checks.rs) and are printed in the table of each test (`--nocapture`).
//! Without a GPU adapter the kernel tests are reported ignored (not passed), the run says why,
//! and the CPU fallback's own test runs in their place. This file has its own harness
//! (libtest-mimic) for that: the standard one cannot decide at run time that a test is skipped.

use libtest_mimic::{Arguments, Trial};
use std::sync::OnceLock;
use syncsweep::check::{self, Quantity, ROW_TOLERANCE};
use syncsweep::engine::cpu;
use syncsweep::engine::gpu::{GpuEngine, GpuError, ADAPTIVE_MIN_ATOL, ADAPTIVE_MIN_RTOL};
use syncsweep::model::Method;
use syncsweep::physics::metrics::Status;

fn engine() -> Result<&'static GpuEngine, &'static str> {
    static E: OnceLock<Result<GpuEngine, String>> = OnceLock::new();
    let e = E.get_or_init(|| {
        let r = GpuEngine::new(None).map_err(|e| e.to_string());
        if let Ok(e) = &r {
            eprintln!(
                "GPU tests run on adapter: {} (SYNCSWEEP_TEST_SEED={} replays this run)",
                e.adapter_summary(),
                base_seed()
            );
        }
        r
    });
    e.as_ref().map_err(|s| s.as_str())
}

#[path = "common/seed.rs"]
mod seed_of_the_run;
use seed_of_the_run::run_seed as base_seed;

/// Each test's own seed: the run's, salted so that tests draw different inputs.
fn seed(salt: u64) -> u64 {
    base_seed() ^ salt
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
            "{test} (seed {seed}; SYNCSWEEP_TEST_SEED={} replays it): {} / {} failed in {} of {} cases (tolerance: {}); first: {}",
            base_seed(),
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
            eprintln!(
                "no GPU adapter found: {}; the GPU kernel tests are ignored",
                why.trim_start_matches("no GPU adapter found: ")
            );
            assert!(
                syncsweep::engine::Engine::gpu(None, 1).is_err(),
                "the engine must not come up where the tests found no adapter"
            );
        }
    }
}

fn device_trig_is_within_the_wgsl_bound(e: &'static GpuEngine) {
    let q = check::check_trig(e, 4096);
    assert_all("trig", 0, q.map(|q| vec![q]));
}

fn noise_matches_cpu(e: &'static GpuEngine) {
    let s = seed(14);
    assert_all("noise", s, check::check_noise(e, unit(e), s, 2048));
}

fn measurement_matches_cpu(e: &'static GpuEngine) {
    let s = seed(15);
    assert_all("measure", s, check::check_measure(e, unit(e), s, 4096));
}

fn forward_kinematics_matches_cpu(e: &'static GpuEngine) {
    let s = seed(1);
    assert_all(
        "forward_kinematics",
        s,
        check::check_forward_kinematics(e, unit(e), s, 1024),
    );
}

fn reduced_dynamics_matches_cpu(e: &'static GpuEngine) {
    let s = seed(2);
    assert_all(
        "reduced_dynamics",
        s,
        check::check_reduced_dynamics(e, unit(e), s, 1024),
    );
}

fn desired_matches_cpu(e: &'static GpuEngine) {
    let s = seed(3);
    assert_all("desired", s, check::check_desired(e, unit(e), s, 1024));
}

fn network_accelerations_match_cpu(e: &'static GpuEngine) {
    let s = seed(4);
    assert_all(
        "network_accelerations",
        s,
        check::check_network_accelerations(e, unit(e), s, 256),
    );
}

fn rk_step_matches_cpu(e: &'static GpuEngine) {
    let s = seed(5);
    assert_all("rk_step", s, check::check_rk_step(e, unit(e), s, 256));
}

fn metrics_sample_matches_cpu(e: &'static GpuEngine) {
    let s = seed(6);
    assert_all("metrics", s, check::check_metrics(e, unit(e), s, 128));
}

/// Several hundred random networks (sizes 1..=16, every scheme, topology, law, method, pulse
/// and window kind) plus the paper's experiment, a diverging pd_plus (MODEL.md 4) and an
/// unassemblable robot, in one batch: same status and steps, metrics within ROW_TOLERANCE.
fn full_batch_rows_match_cpu(e: &'static GpuEngine) {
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
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("full_batch", s, Ok(qs));
    assert_eq!(gpu_rows[2].status, Status::Diverged);
    assert_eq!(gpu_rows[3].status, Status::Singular);
}

/// Pulse edges a hair (below the f32 clock's error, above the CPU's 1e-9 s) beside a stage
/// time: the GPU must still take the CPU's side of each edge.
fn pulses_beside_a_stage_time_match_cpu(e: &'static GpuEngine) {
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
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("pulses_beside_a_stage_time", s, Ok(qs));
}

/// One SIMD group of lavapipe mixing a 14-robot euler network with 9-robot rk4 ones runs its
/// loops at 14 robots and 4 stages at once: the steps per dispatch must fit that, not the
/// costliest network alone (which let the loop limiter cut the second dispatch short).
fn mixed_sizes_and_methods_share_the_loop_budget(e: &'static GpuEngine) {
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
        net.coupling = syncsweep::model::network::Coupling::new(
            syncsweep::model::network::Scheme::Laplacian,
            &syncsweep::model::network::Topology::Ring,
            0.5,
            n,
        )
        .unwrap()
        .into();
        nets.push(net);
    }
    let cpu_rows = cpu::run_batch(&nets);
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("mixed_sizes_and_methods", s, Ok(qs));
}

/// The layout knobs move work between workgroups, dispatches and submissions and size the
/// private arrays, but change no arithmetic: a tuned engine's rows are the default's, bit for
/// bit (fixed-step and dopri5 rows, plant rows, pulses, singular and diverging rows).
fn tunings_change_no_row(e: &'static GpuEngine) {
    use syncsweep::engine::gpu::GpuOptions;
    let s = seed(16);
    let nets = check::check_batch(s, 24, 0.3);
    let rows = e.run_batch(&nets).expect("batch runs");
    // Every knob moved at once, in one tuned engine: each engine compiles pipelines of its own,
    // at seconds of lavapipe's JIT apiece.
    let tuning = "wg=32:spd=7:dps=3:cap=16";
    let options = GpuOptions::parse(tuning).unwrap();
    let tuned = GpuEngine::with_options(None, options).expect("a tuned engine");
    let tuned_rows = tuned.run_batch(&nets).expect("batch runs");
    for (k, (a, b)) in rows.iter().zip(&tuned_rows).enumerate() {
        assert_eq!(a, b, "seed {s}, tuning {tuning}: row {k} differs");
    }
}

/// The specialised step pipelines (law, wrap, method, pulses and, up to 4 robots, the robot
/// count fixed at compile time) on random networks of four specialisations, every one compiled.
fn specialised_pipelines_match_cpu(e: &'static GpuEngine) {
    use rand::SeedableRng;
    use syncsweep::engine::gpu::Spec;
    let s = seed(11);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
    let o = check::RandomNet {
        max_robots: 4,
        duration: 0.4,
        spread: 0.5,
        shapes: true,
    };
    // Compilation dominates: keep four specialisations, ten networks each.
    let mut kept: Vec<(Spec, usize)> = Vec::new();
    let mut nets = Vec::new();
    for _ in 0..2000 {
        let net = check::random_network(&mut rng, &o);
        let spec = Spec::of(&net, 4);
        // Two specialisations with pulses and two without, whatever the seed draws first.
        let full = kept.iter().filter(|(k, _)| k.pulses == spec.pulses).count() >= 2;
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
    let gpu_rows = e.run_batch_with(&nets, 0).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("specialised_pipelines", s, Ok(qs));
}

/// Large networks (up to 64 robots) run in the 64-robot variant, one step per dispatch.
fn large_networks_match_cpu(e: &'static GpuEngine) {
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
        let topo = syncsweep::model::network::Topology::SmallWorld {
            k: 4,
            p: 0.3,
            seed: s,
        };
        net.coupling = syncsweep::model::network::Coupling::new(
            syncsweep::model::network::Scheme::Laplacian,
            &topo,
            0.5,
            n,
        )
        .unwrap()
        .into();
        nets.push(net);
    }
    let cpu_rows = cpu::run_batch(&nets);
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("large_networks", s, Ok(qs));
}

/// The trace has every `every`-th sample, and its values are those of the CPU run.
fn trace_matches_cpu(e: &'static GpuEngine) {
    let net = check::paper_network(Method::Ode3, 0.01);
    let mut cpu_trace = syncsweep::physics::trace::Trace::new(&net);
    cpu::simulate_observed(&net, &mut |s| cpu_trace.points.push(s.into()));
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
        assert!(
            g.m_hat.is_empty() && c.m_hat.is_empty(),
            "no estimate outside the adaptive law"
        );
    }
    // The adaptive law's estimate over time, in the plant mode: within the payload estimate's
    // bound (check::Agreement::Mass, 1e-4 kg) at every sample.
    let sweep = syncsweep::sweep::Sweep::from_toml_str(
        "[network]\ncoupling = 1.0\n[control]\nlaw = \"adaptive\"\n\
         [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 2.0\n\
         [plant]\npayload = 0.2\npayload_spread = 0.5\n",
        "adaptive.toml",
    )
    .unwrap();
    let net = sweep.network(0).unwrap();
    let cpu_trace = syncsweep::engine::Engine::cpu(1)
        .unwrap()
        .trace(&net, 5)
        .unwrap()
        .0;
    let tr = e.trace(&net, 5).expect("trace runs");
    assert_eq!(tr.points.len(), cpu_trace.points.len());
    assert_eq!(tr.payload, cpu_trace.payload);
    for (k, (g, c)) in tr.points.iter().zip(&cpu_trace.points).enumerate() {
        assert_eq!((g.m_hat.len(), c.m_hat.len()), (4, 4), "sample {k}");
        for i in 0..4 {
            assert!(
                (g.m_hat[i] - c.m_hat[i]).abs() < 1e-4,
                "sample {k} robot {i}: m^ {} vs {}",
                g.m_hat[i],
                c.m_hat[i]
            );
        }
    }
}

/// The adaptive law's exact mode (its estimate a state of the integrator, the coupled loop a
/// dense solve) on the device: the payload case's ring without a payload, uncoupled and
/// coupled, rk4 and dopri5, rows within the row tolerance and the estimate over time within
/// the payload estimate's bound (1e-4 kg) at every traced sample; a network beyond the
/// kernels' loop size is refused naming it.
fn adaptive_exact_mode_matches_cpu(e: &'static GpuEngine) {
    let text = |c: f64, method: &str| {
        format!(
            "[network]\nrobots = 4\ntopology = \"ring\"\ncoupling = {c}\n\
             [control]\nlaw = \"adaptive\"\ngamma = 0.002\npayload_max = 0.5\n\
             [integrator]\nmethod = \"{method}\"\ndt = 0.005\nduration = 3.0\n\
             rtol = 1e-5\natol = 1e-7\n[plant]\nmode = \"exact\"\n\
             [[disturbance]]\nrobot = 1\nfx = 2.0\nt0 = 1.5\nduration = 0.1\n"
        )
    };
    let mut nets = Vec::new();
    for c in [0.0, 1.0, 3.0] {
        for method in ["rk4", "dopri5"] {
            let sweep =
                syncsweep::sweep::Sweep::from_toml_str(&text(c, method), "exact.toml").unwrap();
            nets.push(sweep.network(0).unwrap());
        }
    }
    let cpu_rows = cpu::run_batch(&nets);
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    assert!(cpu_rows
        .iter()
        .all(|r| r.status == syncsweep::physics::metrics::Status::Ok));
    let mut qs = Vec::new();
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    assert_all("adaptive_exact_mode", 0, Ok(qs));
    let net = &nets[2];
    let cpu_trace = syncsweep::engine::Engine::cpu(1)
        .unwrap()
        .trace(net, 5)
        .unwrap()
        .0;
    let tr = e.trace(net, 5).expect("trace runs");
    assert_eq!(tr.points.len(), cpu_trace.points.len());
    assert_eq!(tr.payload, vec![0.0; 4]);
    let mut top: f64 = 0.0;
    for (k, (g, c)) in tr.points.iter().zip(&cpu_trace.points).enumerate() {
        for i in 0..4 {
            top = top.max(c.m_hat[i]);
            assert!(
                (g.m_hat[i] - c.m_hat[i]).abs() < 1e-4,
                "sample {k} robot {i}: m^ {} vs {}",
                g.m_hat[i],
                c.m_hat[i]
            );
        }
    }
    assert!(top > 0.01, "the estimate moved: {top} kg");
    let nine = syncsweep::sweep::Sweep::from_toml_str(
        &(text(1.0, "rk4").replace("robots = 4", "robots = 9") + "[initial]\nkind = \"random\"\n"),
        "nine.toml",
    )
    .unwrap()
    .network(0)
    .unwrap();
    let err = e.run_batch(&[nine]).unwrap_err().to_string();
    assert!(
        err.contains("at most 8 robots") && err.contains("--engine cpu"),
        "{err}"
    );
}

/// dopri5 on the device: random networks (pulses on a third of them, both laws, 1 to 16
/// robots) at the tightest tolerances the f32 engine takes and at loose ones, each network
/// with its own step size, every twelfth in the plant mode, in the generic and in specialised
/// pipelines.
fn dopri5_rows_match_cpu(e: &'static GpuEngine) {
    use rand::{Rng, SeedableRng};
    use syncsweep::engine::gpu::Spec;
    let s = seed(12);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
    let o = check::RandomNet {
        max_robots: 16,
        duration: 0.6,
        spread: 0.5,
        shapes: true,
    };
    let tolerances = [
        (ADAPTIVE_MIN_RTOL, ADAPTIVE_MIN_ATOL),
        (1e-4, 1e-6),
        (1e-3, 1e-5),
    ];
    let nets: Vec<_> = (0..90)
        .map(|k| {
            let (rtol, atol) = tolerances[k % 3];
            let mut net = check::random_network(&mut rng, &o);
            // At most the paper's step: a first try of 0.05 s from a random start can reach a
            // stage on the singular boundary, where f32 and f64 decide differently. Errors are
            // not wrapped: a loop chattering on the +-pi switch is ill-posed (README, Engines).
            net.stepping.dt = [0.01, 0.005][rng.random_range(0..2)];
            net.wrap_errors = false;
            // The whole run as the window: a window that starts between samples takes its
            // first value where each engine's steps happen to fall (check::compare_rows).
            net.metrics.t_from = 0.0;
            net.metrics.t_to = f64::INFINITY;
            let net = check::with_dopri5(net, rtol, atol);
            // Every twelfth, at the tightest tolerances, in the plant mode: its control
            // instants are breakpoints. (At loose tolerances a sampled loop with a delay is
            // so sensitive to the step sequence that the CPU's own rows at 4x and 1/4 the
            // tolerances span most of the bound.)
            if k % 12 == 3 {
                check::with_random_plant(&mut rng, net)
            } else {
                net
            }
        })
        .collect();
    assert!(nets.iter().any(|n| !n.disturbances.is_empty()));
    assert!(nets.iter().any(|n| n.plant.is_some()));
    let cpu_rows = cpu::run_batch(&nets);
    let mut qs = Vec::new();
    let gpu_rows = e.run_batch_with(&nets, u64::MAX).expect("batch runs");
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    // Networks of up to 4 robots in pipelines specialised to them: those of the first three
    // specialisations drawn (each costs a lavapipe compile of seconds, and the draws hold up
    // to twenty).
    let mut specs: Vec<Spec> = Vec::new();
    let small: Vec<usize> = (0..nets.len())
        .filter(|&i| {
            if nets[i].robots() > 4 {
                return false;
            }
            let spec = Spec::of(&nets[i], 4);
            if !specs.contains(&spec) && specs.len() < 3 {
                specs.push(spec);
            }
            specs.contains(&spec)
        })
        .collect();
    let sub: Vec<_> = small.iter().map(|&i| nets[i].clone()).collect();
    let sub_cpu: Vec<_> = small.iter().map(|&i| cpu_rows[i]).collect();
    let gpu_sub = e.run_batch_with(&sub, 0).expect("specialised batch runs");
    check::compare_rows(&sub, &gpu_sub, &sub_cpu, ROW_TOLERANCE, &mut qs);
    assert_all("dopri5_rows", s, Ok(qs));
}

/// Random networks in the plant mode (MODEL.md 9: mismatch, payload, friction, limits, sampled
/// control, delay, sensor noise; no encoder, check::with_random_plant), GPU rows against CPU
/// rows within the fixed-step tolerances, in the generic pipeline and in one specialised to the
/// plant mode.
fn plant_rows_match_cpu(e: &'static GpuEngine) {
    use rand::SeedableRng;
    let s = seed(13);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(s);
    let o = check::RandomNet {
        max_robots: 8,
        duration: 0.5,
        spread: 0.5,
        shapes: true,
    };
    let nets: Vec<_> = (0..48)
        .map(|_| {
            let net = check::random_network(&mut rng, &o);
            check::with_random_plant(&mut rng, net)
        })
        .collect();
    assert!(nets.iter().all(|n| n.plant.is_some()));
    let cpu_rows = cpu::run_batch(&nets);
    let mut qs = Vec::new();
    let gpu_rows = e.run_batch_with(&nets, u64::MAX).expect("batch runs");
    check::compare_rows(&nets, &gpu_rows, &cpu_rows, ROW_TOLERANCE, &mut qs);
    // One specialised pipeline (plant mode, rk4, no wrapping, no pulses, 5 to 8 robots), not
    // one per shape: each costs lavapipe seconds to compile.
    let shaped: Vec<_> = nets
        .iter()
        .filter(|n| n.robots() > 4)
        .map(|n| {
            let mut n = n.clone();
            n.stepping.method = Method::Rk4;
            n.wrap_errors = false;
            n.disturbances.clear();
            n
        })
        .collect();
    assert!(!shaped.is_empty());
    let shaped_cpu = cpu::run_batch(&shaped);
    let gpu_spec = e
        .run_batch_with(&shaped, 0)
        .expect("specialised batch runs");
    check::compare_rows(&shaped, &gpu_spec, &shaped_cpu, ROW_TOLERANCE, &mut qs);
    assert_all("plant_rows", s, Ok(qs));
}

/// A network whose step must shrink below the smallest either engine takes gives up on both,
/// at its first step, while the fixed-step networks of the same batch run to the end.
fn dopri5_gives_up_like_the_cpu_beside_fixed_step_networks(e: &'static GpuEngine) {
    let nets = vec![
        check::paper_network(Method::Rk4, 0.01),
        check::dopri5_giving_up(),
        check::paper_network(Method::Ode3, 0.01),
    ];
    let cpu_rows = cpu::run_batch(&nets);
    assert_eq!(
        (cpu_rows[1].status, cpu_rows[1].steps),
        (Status::Diverged, 0)
    );
    let gpu_rows = e.run_batch(&nets).expect("batch runs");
    for (g, c) in gpu_rows.iter().zip(&cpu_rows) {
        assert_eq!((g.status, g.steps), (c.status, c.steps));
    }
}

/// Tolerances below what an f32 state resolves are refused, naming the keys and the way out.
fn dopri5_beyond_f32_tolerances_is_refused_with_a_clear_message(e: &'static GpuEngine) {
    let net = check::paper_network(Method::Dopri5, 0.01); // rtol 1e-9 by default
    let err = e.run_batch(&[net]).unwrap_err().to_string();
    for part in ["integrator.rtol", "rtol >= 1e-5", "use --engine cpu"] {
        assert!(err.contains(part), "{err}");
    }
}

/// A dopri5 trace on the device lands a sample on each pulse edge (the steps stop there), as
/// the CPU's does, and its state follows the CPU's within the f32 drift of a run.
fn dopri5_trace_stops_on_pulse_edges(e: &'static GpuEngine) {
    let mut net = check::with_dopri5(check::paper_network(Method::Rk4, 0.05), 1e-4, 1e-6);
    net.stepping.duration = 1.0;
    net.disturbances = vec![syncsweep::model::Disturbance {
        robot: 2,
        force: syncsweep::real::Vec2::new(1.5, 2.0),
        t0: 0.3217,
        duration: 0.25,
    }];
    let mut cpu_trace = syncsweep::physics::trace::Trace::new(&net);
    cpu::simulate_observed(&net, &mut |s| cpu_trace.points.push(s.into()));
    let tr = e.trace(&net, 1).expect("trace runs");
    for edge in [0.3217f64, 0.5717] {
        let f32_edge = if edge < 0.4 {
            edge as f32
        } else {
            0.3217f32 + 0.25f32
        };
        assert!(
            tr.points.iter().any(|p| p.t == f32_edge as f64),
            "no GPU sample at the edge {edge} s"
        );
        assert!(cpu_trace.points.iter().any(|p| (p.t - edge).abs() < 1e-12));
    }
    let (g, c) = (tr.points.last().unwrap(), cpu_trace.points.last().unwrap());
    assert_eq!(g.t, 1.0);
    assert!((tr.points.len() as f64 - cpu_trace.points.len() as f64).abs() <= 3.0);
    for i in 0..4 {
        for j in 0..2 {
            assert!((g.q[i][j] - c.q[i][j]).abs() < 1e-5, "robot {i} q");
        }
    }
}

/// Free motion (tau = 0: PD+ with zero gains, a still desired point, no gravity, no coupling)
/// under GPU dopri5 keeps its kinetic energy, the only energy left, to within the f32 bound:
/// the drift is at most that of the f64 CPU engine's dopri5 at the same tolerances plus
/// 1e-5 of the energy (f32 states round by 2^-24 per step over ~200 steps, times the
/// conditioning of D near the workspace's edge, measured below 2e-6).
fn dopri5_free_motion_keeps_energy_on_the_gpu(e: &'static GpuEngine) {
    use syncsweep::real::Vec2;
    let mut net = check::with_dopri5(check::paper_network(Method::Rk4, 0.01), 1e-5, 1e-7);
    net.law = syncsweep::model::Law::PdPlus;
    net.robot.g = 0.0;
    net.trajectory = syncsweep::model::trajectory::Trajectory::circle(
        net.trajectory.center,
        0.0,
        net.trajectory.t_final,
    );
    net.stepping.duration = 2.0;
    for g in net.gains.iter_mut() {
        g.kp = Vec2::zeros();
        g.kd = Vec2::zeros();
    }
    net.coupling = syncsweep::model::network::Coupling::new(
        syncsweep::model::network::Scheme::None,
        &syncsweep::model::network::Topology::Ring,
        0.0,
        4,
    )
    .unwrap()
    .into();
    net.qd0 = vec![
        Vec2::new(2.0, -1.5),
        Vec2::new(-1.0, 1.0),
        Vec2::new(0.5, 2.5),
        Vec2::new(-3.0, -0.5),
    ];
    let robot = net.robot;
    let energy = |q: [f64; 2], qd: [f64; 2]| {
        let (q, qd) = (Vec2::new(q[0], q[1]), Vec2::new(qd[0], qd[1]));
        let d = syncsweep::model::robot::Dynamics::checked(&robot, &q, &qd, 1e-9)
            .expect("free motion stays assemblable")
            .d;
        0.5 * qd.dot(d * qd)
    };
    let drift = |points: &[syncsweep::physics::trace::TracePoint]| {
        let mut worst: f64 = 0.0;
        for i in 0..4 {
            let e0 = energy(points[0].q[i], points[0].q_dot[i]);
            for p in points {
                worst = worst.max((energy(p.q[i], p.q_dot[i]) - e0).abs() / e0);
            }
        }
        worst
    };
    let mut cpu_trace = syncsweep::physics::trace::Trace::new(&net);
    cpu::simulate_observed(&net, &mut |s| cpu_trace.points.push(s.into()));
    assert_eq!(cpu::simulate(&net).status, Status::Ok);
    let cpu_drift = drift(&cpu_trace.points);
    assert!(cpu_drift < 1e-4, "cpu drift {cpu_drift}");
    let tr = e.trace(&net, 1).expect("trace runs");
    assert_eq!(tr.points.last().unwrap().t, 2.0);
    let gpu_drift = drift(&tr.points);
    println!("free motion, dopri5 rtol 1e-5: energy drift gpu {gpu_drift:e}, cpu {cpu_drift:e}");
    assert!(
        gpu_drift <= cpu_drift + 1e-5,
        "gpu drift {gpu_drift:e} vs cpu {cpu_drift:e}"
    );
    for p in &tr.points {
        for t in &p.tau {
            assert!(t[0].abs() < 1e-4 && t[1].abs() < 1e-4, "tau {t:?} is not 0");
        }
    }
}

fn shader_errors_carry_nagas_message(e: &'static GpuEngine) {
    let err = e
        .compile_wgsl_for_test("fn broken() -> f32 { return vec2<f32>(1.0); }")
        .unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("failed to compile") && msg.contains("broken"),
        "{msg}"
    );
}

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

/// Runs on every machine: where no adapter exists this is the engine that runs instead.
fn cpu_fallback_runs_the_paper() {
    let m = cpu::simulate(&check::paper_network(Method::Ode3, 0.01));
    assert_eq!(m.status, Status::Ok);
}

/// A test body as a trial (libtest-mimic reports a panic as the trial's failure).
fn trial(name: &'static str, f: impl FnOnce() + Send + 'static) -> Trial {
    Trial::test(name, move || {
        f();
        Ok(())
    })
}

fn main() {
    // lavapipe JIT-compiles a pipeline on its first dispatch, with LLVM's optimisation passes
    // ~60 to 90 s each on 2 cores when Mesa's shader cache is cold (a fresh machine, as in CI),
    // ~10 s without them; the tests' batches are small, so their kernels run about as fast
    // either way (BENCHMARKS.md, "Build and CI times"). Only llvmpipe reads GALLIVM_PERF; a
    // value the caller set is kept. Set before any thread starts.
    if std::env::var_os("GALLIVM_PERF").is_none() {
        std::env::set_var("GALLIVM_PERF", "nopt");
    }
    let args = Arguments::from_args();
    // Listing must not open a device.
    let adapter = if args.list {
        Ok(())
    } else {
        engine().map(|_| ())
    };
    if let Err(why) = adapter {
        eprintln!(
            "no GPU adapter found: {}; the GPU kernel tests are ignored, the CPU fallback's test runs",
            why.trim_start_matches("no GPU adapter found: ")
        );
    }
    type GpuTest = (&'static str, fn(&'static GpuEngine));
    let gpu_tests: [GpuTest; 24] = [
        (
            "adaptive_exact_mode_matches_cpu",
            adaptive_exact_mode_matches_cpu,
        ),
        (
            "device_trig_is_within_the_wgsl_bound",
            device_trig_is_within_the_wgsl_bound,
        ),
        (
            "forward_kinematics_matches_cpu",
            forward_kinematics_matches_cpu,
        ),
        ("reduced_dynamics_matches_cpu", reduced_dynamics_matches_cpu),
        ("desired_matches_cpu", desired_matches_cpu),
        (
            "network_accelerations_match_cpu",
            network_accelerations_match_cpu,
        ),
        ("rk_step_matches_cpu", rk_step_matches_cpu),
        ("metrics_sample_matches_cpu", metrics_sample_matches_cpu),
        (
            "dopri5_beyond_f32_tolerances_is_refused_with_a_clear_message",
            dopri5_beyond_f32_tolerances_is_refused_with_a_clear_message,
        ),
        (
            "shader_errors_carry_nagas_message",
            shader_errors_carry_nagas_message,
        ),
        ("full_batch_rows_match_cpu", full_batch_rows_match_cpu),
        (
            "pulses_beside_a_stage_time_match_cpu",
            pulses_beside_a_stage_time_match_cpu,
        ),
        (
            "mixed_sizes_and_methods_share_the_loop_budget",
            mixed_sizes_and_methods_share_the_loop_budget,
        ),
        (
            "specialised_pipelines_match_cpu",
            specialised_pipelines_match_cpu,
        ),
        ("large_networks_match_cpu", large_networks_match_cpu),
        ("trace_matches_cpu", trace_matches_cpu),
        ("dopri5_rows_match_cpu", dopri5_rows_match_cpu),
        ("plant_rows_match_cpu", plant_rows_match_cpu),
        ("noise_matches_cpu", noise_matches_cpu),
        ("measurement_matches_cpu", measurement_matches_cpu),
        ("tunings_change_no_row", tunings_change_no_row),
        (
            "dopri5_gives_up_like_the_cpu_beside_fixed_step_networks",
            dopri5_gives_up_like_the_cpu_beside_fixed_step_networks,
        ),
        (
            "dopri5_trace_stops_on_pulse_edges",
            dopri5_trace_stops_on_pulse_edges,
        ),
        (
            "dopri5_free_motion_keeps_energy_on_the_gpu",
            dopri5_free_motion_keeps_energy_on_the_gpu,
        ),
    ];
    let mut trials: Vec<Trial> = gpu_tests
        .into_iter()
        .map(|(name, f)| {
            trial(name, move || {
                let e = engine().expect("a GPU adapter (this test is ignored without one)");
                println!("{name}: adapter {}", e.adapter_summary());
                f(e)
            })
            .with_ignored_flag(adapter.is_err())
        })
        .collect();
    let always: [(&'static str, fn()); 3] = [
        ("gpu_adapter_in_use", gpu_adapter_in_use),
        ("adapters_are_listed", adapters_are_listed),
        ("cpu_fallback_runs_the_paper", cpu_fallback_runs_the_paper),
    ];
    trials.extend(always.into_iter().map(|(name, f)| trial(name, f)));
    libtest_mimic::run(&args, trials).exit();
}
