//! Statistics and indicators that the layers above share: Pareto ranking and the
//! hypervolume (`pareto`), Wilson's interval for a share (`wilson`), Student's t (`student`),
//! the rank tests (`ranks`), Holm's adjustment (`holm`), and the sensitivity indices of
//! Sobol' (`sobol`) and Morris (`morris`). Each equals its reference implementation (pymoo,
//! SciPy, SALib) on committed fixtures.

pub mod holm;
pub mod morris;
pub mod pareto;
pub mod ranks;
pub mod sobol;
pub mod student;
pub mod wilson;

#[cfg(test)]
mod salib_fixtures;
#[cfg(test)]
mod scipy_fixtures;

pub use wilson::wilson;
