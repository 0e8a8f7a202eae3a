//! What leaves the engine: CSV rows, traces and figures.

pub mod trace;
pub mod plots;
