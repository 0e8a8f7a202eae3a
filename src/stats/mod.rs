//! Statistics and indicators that the layers above share: Pareto ranking and the
//! hypervolume (`pareto`), Wilson's interval for a share (`wilson`). Each equals its reference
//! implementation (pymoo, SciPy) on committed fixtures.

pub mod pareto;
pub mod wilson;

pub use wilson::wilson;
