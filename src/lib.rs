//! # syncsweep
//!
//! Batched simulation of networks of planar five-bar parallel robots that synchronise under
//! computed-torque or PD+ control, following `MODEL.md` (carried in `docs/MODEL.md`).
//!
//! The data flow: a sweep file ([`sweep`]) expands into rows; each row becomes an immutable
//! [`model::Network`]; an engine ([`engine::cpu`], [`engine::gpu`]) steps it with mutable
//! per-network data, accumulating [`physics::metrics`]; [`output`] streams one CSV row per network.
//!
//! The entry points a program (the CLI, the Python package) needs are re-exported here:
//! [`Sweep`] (a sweep file), [`Engine`] and [`EngineChoice`], [`run_sweep`] with
//! [`RunOptions`] and [`Shard`] (a sweep into a results file), [`Error`] and [`Result`]. The
//! layers below them stay reachable at their paths for the tests and benchmarks.
//!
//! ```
//! use syncsweep::sweep::Sweep;
//! let sweep = Sweep::from_toml_str("[network]\nrobots = 4\n", "example.toml").unwrap();
//! let net = sweep.network(0).unwrap();
//! let metrics = syncsweep::engine::cpu::simulate(&net);
//! assert_eq!(metrics.status, syncsweep::physics::metrics::Status::Ok);
//! ```

#![warn(missing_docs)]

// The layers, bottom to top: real, model, physics, cpu (the syncsweep-core crate in core/,
// re-exported at the same paths), interrupt, engine, check, stats, sweep, output, error,
// runner, optimize, sensitivity, bench. A module imports only from the layers below it;
// tests/layers.rs reads every
// `crate::` path of both crates and holds that order.
pub use syncsweep_core::{model, physics, real};

pub use engine::{Engine, EngineChoice};
pub use error::{Error, Result};
pub use runner::{run_sweep, RunOptions, RunReport, Shard};
pub use sweep::Sweep;

pub mod bench;
pub mod check;
pub mod engine;
pub mod error;
pub(crate) mod interrupt;
pub mod optimize;
pub mod output;
pub mod runner;
pub mod sensitivity;
pub mod stats;
pub mod sweep;
