//! Runs every GPU kernel against the CPU reference and prints the table:
//! `cargo run --example gpu_check [seed]`.
fn main() {
    let seed = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    for a in syncsweep::engine::gpu::list_adapters() {
        println!("adapter: {a}");
    }
    let engine = match syncsweep::engine::gpu::GpuEngine::new(None) {
        Ok(e) => e,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let t = std::time::Instant::now();
    let r = syncsweep::engine::gpu::check(&engine, seed);
    println!("{r}\n({:.1} s)", t.elapsed().as_secs_f64());
    std::process::exit(if r.passed() { 0 } else { 1 });
}
