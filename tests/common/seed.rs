//! The random tests' seed: `SYNCSWEEP_TEST_SEED`, else the clock; one per test binary run, so
//! that the value a failure prints replays the run.

/// The run's seed.
pub fn run_seed() -> u64 {
    static S: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *S.get_or_init(|| {
        std::env::var("SYNCSWEEP_TEST_SEED")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap()
                    .as_nanos() as u64
            })
    })
}
