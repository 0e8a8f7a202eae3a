//! Every kernel against the CPU reference on fresh random inputs (`syncsweep check`, and the
//! tests in tests/gpu_vs_cpu.rs).
//!
//! Tolerances are relative to a per-case scale and derived from conditioning. The unit is
//! `unit = max(U, trig)`: `U = 2^-24` is f32's unit round-off, `trig` the device's measured
//! absolute error of sin/cos/atan2 (WGSL allows up to 2^-11; lavapipe's is ~5e-6), since every
//! kinematic quantity is built from them (the metrics kernel, trig-free, uses `U`). An input angle of size up to 2 pi is already rounded by `2 pi U` on
//! upload, each mirrored function is a few dozen dependent operations, and the five-bar's
//! kinematics amplify errors by `kappa = 1 / |sin(theta3 - theta4)|` (the distance to a parallel
//! singularity; random states keep `kappa <= 10`). Dynamics use `rho = -Phi_p^{-1} Phi_a`
//! (one `kappa`) twice and its derivative (another), hence the powers of `kappa` below.
//!
//! The module is split by job: `fixtures` (random robots, states and networks, the paper's
//! network, the batches of whole runs), `tolerance` ([`Quantity`], the conditioning measures
//! and [`compare_rows`]), `harness` (running the test kernels and decoding their outputs),
//! `cases` (the scaffold the checks share: seeded random cases, packed, run, paired with their
//! references), `checks` (one function per kernel), `sensing` (the plant mode's noise and
//! measurement) and `report` ([`check`] and [`CheckReport`]). What the CLI, the tests and
//! the benches use is re-exported here; the rest stays inside the crate.

mod cases;
mod checks;
mod fixtures;
mod harness;
mod metric_sample;
mod report;
mod sensing;
mod tolerance;

pub use checks::{
    check_desired, check_forward_kinematics, check_network_accelerations, check_reduced_dynamics,
    check_rk_step, check_trig, device_unit,
};
pub use fixtures::{
    check_batch, dopri5_giving_up, paper_network, random_network, with_adaptive, with_dopri5,
    with_random_plant, RandomNet,
};
pub use metric_sample::check_metrics;
pub use report::{check, CheckReport};
pub use sensing::{check_measure, check_noise};
pub use tolerance::{compare_rows, Quantity, RowTolerance, ROW_TOLERANCE};
