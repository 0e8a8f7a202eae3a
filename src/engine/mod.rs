//! Engines that step batches of networks: the f64 CPU reference and the f32 GPU engine.

pub mod cpu;
pub mod gpu;
