//! # syncsweep-core
//!
//! The bottom layers of syncsweep (the `syncsweep` crate re-exports them at the same paths):
//! [`real`] (f64 and SIMD lanes behind one [`real::Real`] trait), [`model`] (the immutable
//! description of a network: robots, trajectory, coupling, plant), [`physics`] (control laws,
//! pushes, Runge-Kutta steps, metrics, sensors: written once, generic over `Real`) and [`cpu`]
//! (the CPU engine: packs of networks in SIMD lanes, one kernel per instruction set).
//!
//! It is its own crate so that its kernels are compiled once per profile and shared by the
//! binary, the tests and the Python extension.

#![warn(missing_docs)]

// The layers, bottom to top: real, model, physics, cpu (tests/layers.rs holds the order
// across both crates).
pub mod cpu;
pub mod model;
pub mod physics;
pub mod real;
