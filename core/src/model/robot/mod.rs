//! One five-bar robot: its parameters, kinematics and reduced dynamics.

pub mod dynamics;
pub mod kinematics;
pub mod params;

pub use dynamics::{reduced_dynamics, Dynamics};
pub use kinematics::{forward_kinematics, inverse_kinematics, Pose, Singularity};
pub use params::RobotParams;
