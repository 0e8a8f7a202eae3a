//! # syncsweep
//!
//! Batched simulation of networks of planar five-bar parallel robots that synchronise under
//! computed-torque or PD+ control, following `MODEL.md` (carried in `docs/MODEL.md`).
//!
//! The data flow: a sweep file ([`sweep`]) expands into rows; each row becomes an immutable
//! [`model::Network`]; an engine ([`engine::cpu`], [`engine::gpu`]) steps it with mutable
//! per-network data, accumulating [`metrics`]; [`output`] streams one CSV row per network.
//!
//! ```
//! use syncsweep::sweep::Sweep;
//! let sweep = Sweep::from_toml_str("[network]\nrobots = 4\n", "example.toml").unwrap();
//! let net = sweep.network(0).unwrap();
//! let metrics = syncsweep::engine::cpu::simulate(&net);
//! assert_eq!(metrics.status, syncsweep::physics::metrics::Status::Ok);
//! ```

#![warn(missing_docs)]

// The layers, bottom to top; a module imports only from the layers below it (tests/layers.rs
// reads every `use crate::` and holds this order).
pub mod bench;
pub mod check;
pub mod engine;
pub mod error;
pub(crate) mod interrupt;
pub mod model;
pub mod output;
pub mod physics;
pub mod real;
pub mod runner;
pub mod sweep;
