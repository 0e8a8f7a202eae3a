//! Statistics and indicators that the layers above share: Pareto ranking and the
//! hypervolume (`pareto`), Wilson's interval for a share (`wilson`), Student's t (`student`),
//! the rank tests (`ranks`) and Holm's adjustment (`holm`). Each equals its reference
//! implementation (pymoo, SciPy) on committed fixtures.

pub mod holm;
pub mod pareto;
pub mod ranks;
pub mod student;
pub mod wilson;

#[cfg(test)]
mod scipy_fixtures;

pub use wilson::wilson;
