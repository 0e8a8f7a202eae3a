//! The network: who listens to whom (topology) and how references combine (coupling).

pub mod coupling;
pub mod topology;

pub use coupling::{Coupling, CouplingError, CouplingGraph, Scheme};
pub use topology::{algebraic_connectivity, laplacian, Topology, TopologyError, TopologyKind};
