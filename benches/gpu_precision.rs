//! f32 (GPU) vs f64 (CPU) metric differences (BENCHMARKS.md):
//! `cargo bench --bench gpu_precision -- [random networks] [seed]`.

use syncsweep::check;
use syncsweep::engine::cpu;
use syncsweep::engine::gpu::GpuEngine;
use syncsweep::model::Method;
use syncsweep::physics::metrics::Metrics;

fn fields(m: &Metrics) -> [(&'static str, Option<f64>); 9] {
    [
        ("sync_err_max", m.sync_err_max),
        ("sync_err_final", m.sync_err_final),
        ("sync_time", m.sync_time),
        ("track_err_final", m.track_err_final),
        ("track_time", m.track_time),
        ("sync_iae", Some(m.sync_iae)),
        ("tau_peak", m.tau_peak),
        ("tau_rms", m.tau_rms),
        ("effort", Some(m.effort)),
    ]
}

fn main() {
    let n: usize = std::env::args()
        .filter(|a| a != "--bench")
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(500);
    let seed: u64 = std::env::args()
        .filter(|a| a != "--bench")
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let e = GpuEngine::new(None).expect("a GPU adapter");
    println!("adapter: {}", e.adapter_summary());
    let paper = vec![
        check::paper_network(Method::Ode3, 0.01),
        check::paper_network(Method::Rk4, 0.01),
    ];
    for net in &paper {
        let c = cpu::simulate(net);
        let g = e.run_batch(std::slice::from_ref(net)).unwrap()[0];
        println!(
            "\npaper experiment, {} dt 0.01: status {:?}/{:?}, steps {}/{}",
            net.stepping.method.name(),
            g.status,
            c.status,
            g.steps,
            c.steps
        );
        println!(
            "{:<16} {:>22} {:>22} {:>10} {:>10}",
            "metric", "gpu f32", "cpu f64", "abs diff", "rel diff"
        );
        for ((name, gv), (_, cv)) in fields(&g).iter().zip(fields(&c).iter()) {
            match (gv, cv) {
                (Some(a), Some(b)) => println!(
                    "{name:<16} {a:>22.12e} {b:>22.12e} {:>10.2e} {:>10.2e}",
                    (a - b).abs(),
                    (a - b).abs() / b.abs().max(1e-300)
                ),
                _ => println!("{name:<16} {gv:>22?} {cv:>22?}"),
            }
        }
    }
    let nets = check::check_batch(seed, n, 1.0);
    let nets = &nets[4..];
    let cpu_rows = cpu::run_batch(nets);
    let gpu_rows = e.run_batch(nets).unwrap();
    let mut same = 0;
    let mut worst = vec![(0.0f64, 0.0f64, 0usize); 9];
    let mut time_steps = 0.0f64;
    for (k, (g, c)) in gpu_rows.iter().zip(&cpu_rows).enumerate() {
        if g.status == c.status && g.steps == c.steps {
            same += 1;
        }
        for (i, ((_, gv), (_, cv))) in fields(g).iter().zip(fields(c).iter()).enumerate() {
            if let (Some(a), Some(b)) = (gv, cv) {
                let d = (a - b).abs();
                if i == 2 || i == 4 {
                    time_steps = time_steps.max(d / nets[k].stepping.dt);
                }
                worst[i].0 = worst[i].0.max(d);
                worst[i].1 = worst[i].1.max(d / b.abs().max(1e-12));
                worst[i].2 += 1;
            }
        }
    }
    println!(
        "\n{} random networks (1..=16 robots, 1 s, seed {seed}): status and steps equal in {same}",
        nets.len()
    );
    println!(
        "{:<16} {:>10} {:>10} {:>8}",
        "metric", "max abs", "max rel", "rows"
    );
    for (i, (name, _)) in fields(&gpu_rows[0]).iter().enumerate() {
        println!(
            "{name:<16} {:>10.2e} {:>10.2e} {:>8}",
            worst[i].0, worst[i].1, worst[i].2
        );
    }
    println!("largest settle-time difference: {time_steps:.1} steps");
}
