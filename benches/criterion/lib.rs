//! Nothing: this package holds the criterion benchmarks of syncsweep (`engine.rs`), run with
//! `cargo bench -p syncsweep-benches`.
