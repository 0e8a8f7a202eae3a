//! Robot-steps/s of the CPU engine with each instruction set on one sweep file, rows built
//! beforehand (not timed): `cargo bench --bench isa_speed -- SWEEP [REPEATS]`.
use std::time::Instant;
use syncsweep::engine::cpu::{run_batch_with, Isa};
use syncsweep::sweep::Sweep;

fn main() {
    let args: Vec<String> = std::env::args().filter(|a| a != "--bench").collect();
    let sweep = Sweep::from_file(std::path::Path::new(&args[1])).expect("sweep");
    let repeats: usize = args.get(2).map_or(3, |s| s.parse().unwrap());
    let nets: Vec<_> = (0..sweep.rows())
        .map(|r| sweep.network(r).unwrap())
        .collect();
    let robot_steps: u64 = nets
        .iter()
        .map(|n| n.robots() as u64 * n.stepping.fixed_steps() as u64)
        .sum();
    for isa in Isa::available() {
        let mut best = f64::INFINITY;
        for _ in 0..repeats {
            let t = Instant::now();
            std::hint::black_box(run_batch_with(&nets, isa));
            best = best.min(t.elapsed().as_secs_f64());
        }
        println!(
            "{:8} {:.3} s  {:.3e} robot-steps/s",
            isa.name(),
            best,
            robot_steps as f64 / best
        );
    }
}
