//! The physics of a step, written once and generic over [`Real`](crate::real::Real) so that
//! the f64 reference and the SIMD lanes run the same code: the control laws (MODEL.md 4), the
//! pushes (MODEL.md 5), the Runge-Kutta steps (MODEL.md 6), the metrics (MODEL.md 7, 8), the
//! plant mode's sensors (MODEL.md 9) and the recorded trace. It reads the [`model`](crate::model)
//! and knows no engine; each function has a WGSL twin of the same name in `shaders/`.

pub mod control;
pub mod dense;
pub mod disturbance;
pub mod estimate;
pub mod integrate;
pub mod metrics;
pub mod sensing;
pub mod trace;
