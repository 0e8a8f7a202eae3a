//! Buffer layouts, defined here once: the `#[repr(C)]` Pod structs (their WGSL twins, named
//! without the `Gpu` prefix, are written from them by [`super::prelude`]), the codes and the
//! binding table the kernels share with the host, and the packing of a batch of [`Network`]s
//! into the flat buffers the kernels index with offsets. Every struct is laid out so that
//! neither side inserts padding (`vec2<f32>` fields at even words). The packing of networks
//! into them is [`super::packing`].

use super::wgsl::{gpu_struct, WgslType};
use crate::model::{Law, Method};
use crate::physics::disturbance::Side;

gpu_struct! {
    /// The robot's parameters (robot::RobotParams), SI units: masses (kg), lengths (m),
    /// inertias (kg m^2), gravity (m/s^2).
    pub struct GpuRobotParams => RobotParams {
        /// kg, links 1-4
        pub m: [f32; 4],
        /// m, links 1-4 and the base
        pub l: [f32; 5],
        /// m, joint to COM
        pub lc: [f32; 4],
        /// kg m^2, about the COM
        pub inertia: [f32; 4],
        /// m/s^2, along -y
        pub g: f32,
    }
}

gpu_struct! {
    /// The desired path (trajectory::Trajectory): centre (m), timing (s, turns), and where its
    /// terms are in paths_in[]: harmonic k's `(a_x, a_y, b_x, b_y)` (m) at
    /// `path_offset + 4 (k - 1)`, or a waypoints spline's knot k (point, tangent dP/du) there
    /// and its parameter at `path_offset + 4 harmonics + k`.
    pub struct GpuTrajectory => Trajectory {
        /// m
        pub center_x: f32,
        /// m
        pub center_y: f32,
        /// s, laps times round
        pub t_final: f32,
        /// turns over t_final
        pub laps: f32,
        /// Harmonics (or knots) of the path.
        pub harmonics: u32,
        /// 1: a waypoints spline, 0: a Fourier series.
        pub spline: u32,
        /// Into paths_in[]: its terms, then (a spline) its knot parameters.
        pub path_offset: u32,
    }
}

gpu_struct! {
    /// The metric window and thresholds (model::MetricSettings); an infinite t_to arrives as
    /// f32::MAX.
    pub struct GpuMetricSettings => MetricSettings {
        /// m
        pub eps_sync: f32,
        /// m
        pub eps_track: f32,
        /// s
        pub t_from: f32,
        /// s
        pub t_to: f32,
        /// rad/s
        pub speed_limit: f32,
        /// |sin(theta3 - theta4)| under which a pose is singular.
        pub singular_tol: f32,
    }
}

gpu_struct! {
    /// The immutable model of one network (model::Network); its robots, coupling rows and
    /// pulses are found through offsets into the flat buffers.
    pub struct GpuNetParams => NetParams {
        /// Shared by its robots.
        pub robot: GpuRobotParams,
        /// The desired path.
        pub trajectory: GpuTrajectory,
        /// Metric window.
        pub metrics: GpuMetricSettings,
        /// LAW_*
        pub law: u32,
        /// 1: errors wrapped to (-pi, pi].
        pub wrap_errors: u32,
        /// METHOD_*
        pub method: u32,
        /// Robots of the network.
        pub n_robots: u32,
        /// Into robots_in[] and state_io[].
        pub robot_offset: u32,
        /// Into coupling_in[]: M (n x n, row-major), then M^-1.
        pub mat_offset: u32,
        /// Into dists_in[].
        pub dist_offset: u32,
        /// Its pulses.
        pub n_dist: u32,
        /// Fixed-step methods: steps; dopri5: ceil(duration / dt), an estimate.
        pub n_steps: u32,
        /// The step (s); dopri5: the first and the largest step.
        pub dt: f32,
        /// The last step (s), shortened to end on the duration (computed in f64 on the host).
        pub h_last: f32,
        /// s
        pub duration: f32,
        /// dopri5's relative tolerance (model::Stepping::rtol).
        pub rtol: f32,
        /// dopri5's absolute tolerance (rad, rad/s).
        pub atol: f32,
        /// Into trace_out[]: samples of TRACE_HEAD + TRACE_ROBOT n floats.
        pub trace_offset: u32,
        /// Every how many samples one is traced; 0: no trace.
        pub trace_every: u32,
        /// 1: the plant mode (MODEL.md 9; model::Network::plant); the fields below are its.
        pub plant: u32,
        /// Control period in steps n (Ts = n dt).
        pub control_steps: u32,
        /// Delay of the neighbours' states, in control periods.
        pub delay: u32,
        /// Into plants_in[]: the network's robots' plants.
        pub plant_offset: u32,
        /// Into plant_io[]: the held torques (4 n floats), the delay's history, PID's integrals,
        /// the adaptive law's estimates.
        pub plant_io_offset: u32,
        /// Philox key of the sensor noise: lo32(seed) ^ hi32(seed).
        pub noise_key: u32,
        /// 1: sensor noise is drawn.
        pub noisy: u32,
        /// s, the control period
        pub ts: f32,
        /// rad, angle noise
        pub sigma_q: f32,
        /// rad/s, velocity noise
        pub sigma_qd: f32,
        /// rad, encoder resolution (0: none)
        pub delta_q: f32,
    }
}

gpu_struct! {
    /// One robot's plant in the plant mode (plant::Plant): its own parameters and friction.
    pub struct GpuPlantRobot => PlantRobot {
        /// The plant's masses, lengths, COMs, inertias.
        pub robot: GpuRobotParams,
        /// N m s/rad, per joint
        pub viscous: [f32; 2],
        /// N m, per joint
        pub coulomb: [f32; 2],
        /// rad/s, the tanh smoothing of the Coulomb term
        pub v_eps: f32,
        /// kg, the payload at P already in `robot` (the adaptive law's estimate is scored by it)
        pub payload: f32,
        /// N m per joint, the actuators' limit (f32::MAX for none)
        pub tau_max: [f32; 2],
    }
}

gpu_struct! {
    /// Per robot: gains (model::Gains), b_i of the coupling, initial state (rad, rad/s).
    pub struct GpuRobotIn => RobotIn {
        /// 1/s^2, per joint
        pub kp: [f32; 2],
        /// 1/s, per joint
        pub kd: [f32; 2],
        /// 1/s^3, per joint (pid)
        pub ki: [f32; 2],
        /// rad
        pub q0: [f32; 2],
        /// rad/s
        pub qd0: [f32; 2],
        /// b_i of the coupling
        pub b: f32,
        /// kg^2 s^2, the adaptive law's gain
        pub gamma: f32,
        /// kg, the adaptive law's bound on its estimate
        pub payload_max: f32,
        /// Keeps the size a multiple of 8 (vec2 alignment).
        pub pad: f32,
    }
}

gpu_struct! {
    /// A force pulse (model::Disturbance): force (N) from t0 for duration (s) on robot (0-based
    /// within its network).
    pub struct GpuDisturbance => Disturbance {
        /// N, at the end effector
        pub force: [f32; 2],
        /// s
        pub t0: f32,
        /// s
        pub duration: f32,
        /// 0-based in its network
        pub robot: u32,
        /// Keeps the size a multiple of 8 (vec2 alignment).
        pub pad: u32,
    }
}

gpu_struct! {
    /// Per robot state kept between dispatches: q, q_dot, and q_ddot of the last sample
    /// evaluation (the first stage of the next step, data.now.q_ddot on the CPU); in the
    /// exact mode of `pid` its integral and its rate (data.z, data.now.z_dot).
    pub struct GpuRobotState => RobotState {
        /// rad
        pub q: [f32; 2],
        /// rad/s
        pub q_dot: [f32; 2],
        /// rad/s^2
        pub q_ddot: [f32; 2],
        /// rad s
        pub z: [f32; 2],
        /// rad
        pub z_dot: [f32; 2],
    }
}

gpu_struct! {
    /// metrics::MetricAccumulator. Options become flags: `samples` counts window samples
    /// (sync_max, sync_last, track_last, tau_peak are Some once it is > 0).
    pub struct GpuMetricAccumulator => MetricAccumulator {
        /// Samples in the window.
        pub samples: u32,
        /// 1: sync_since holds.
        pub sync_settled: u32,
        /// 1: track_since holds.
        pub track_settled: u32,
        /// Torque samples summed in tau_sq.
        pub tau_count: u32,
        /// m
        pub sync_max: f32,
        /// m
        pub sync_last: f32,
        /// m
        pub track_last: f32,
        /// s
        pub sync_since: f32,
        /// s
        pub track_since: f32,
        /// m s
        pub sync_iae: f32,
        /// N m
        pub tau_peak: f32,
        /// Sum of squared torques (N^2 m^2).
        pub tau_sq: f32,
        /// N^2 m^2 s
        pub effort: f32,
        /// Torque components commanded beyond the limit (the plant mode), counted.
        pub tau_over: f32,
        /// 1: payload_err holds (the adaptive law).
        pub payload_set: u32,
        /// kg
        pub payload_err: f32,
    }
}

gpu_struct! {
    /// Per network run state; the row read back. `t`, `h`, `rejected` are the adaptive run's
    /// clock (s), next step (s) and rejections in a row (adaptive.rs keeps them per lane).
    pub struct GpuNetState => NetState {
        /// STATUS_*
        pub status: u32,
        /// Accepted steps.
        pub steps: u32,
        /// The metrics so far.
        pub acc: GpuMetricAccumulator,
        /// s
        pub t: f32,
        /// s
        pub h: f32,
        /// In a row.
        pub rejected: u32,
    }
}

gpu_struct! {
    /// Per dispatch: how many networks, how many steps each may take.
    pub struct GpuDispatch => Dispatch {
        /// Networks of the dispatch.
        pub n_nets: u32,
        /// Steps each may take.
        pub steps_per_dispatch: u32,
        /// Test kernels: cases in this dispatch.
        pub n_cases: u32,
        /// Test kernels: robots of all cases.
        pub total_robots: u32,
    }
}

/// `NetState::status`: not started yet.
pub const STATUS_FRESH: u32 = 0;
/// Started, not finished.
pub const STATUS_RUNNING: u32 = 1;
/// [`Status::Ok`].
pub const STATUS_OK: u32 = 2;
/// [`Status::Diverged`].
pub const STATUS_DIVERGED: u32 = 3;
/// [`Status::Singular`].
pub const STATUS_SINGULAR: u32 = 4;

/// The WGSL `STATUS_*` names and codes.
pub const STATUS_CODES: [(&str, u32); 5] = [
    ("FRESH", STATUS_FRESH),
    ("RUNNING", STATUS_RUNNING),
    ("OK", STATUS_OK),
    ("DIVERGED", STATUS_DIVERGED),
    ("SINGULAR", STATUS_SINGULAR),
];

/// WGSL `LAW_*` of a law.
pub fn law_code(l: Law) -> u32 {
    l as u32
}

/// WGSL `METHOD_*` of a method.
pub fn method_code(m: Method) -> u32 {
    m as u32
}

/// The WGSL `SIDE_*` names of the pulse sides.
pub const SIDES: [(&str, Side); 2] = [("RIGHT", Side::Right), ("LEFT", Side::Left)];

/// WGSL `SIDE_*` of a side.
pub fn side_code(s: Side) -> u32 {
    s as u32
}

/// A trace sample's layout in floats: `HEAD` (t, then p_des x, y), then `ROBOT` per robot, at
/// offsets `Q`, `Q_DOT`, `P`, `TAU` (each an x, y pair) and `M_HAT` (one float) within it.
/// WGSL `TRACE_*`.
pub const TRACE_OFFSETS: [(&str, usize); 8] = [
    ("HEAD", TRACE_HEAD),
    ("ROBOT", TRACE_ROBOT),
    ("P_DES", TRACE_P_DES),
    ("Q", TRACE_Q),
    ("Q_DOT", TRACE_Q_DOT),
    ("P", TRACE_P),
    ("TAU", TRACE_TAU),
    ("M_HAT", TRACE_M_HAT),
];
/// Floats of a trace sample before its robots.
pub const TRACE_HEAD: usize = 3;
/// Floats per robot of a trace sample.
pub const TRACE_ROBOT: usize = 9;
/// Offset of the desired point's x, y within the head (t is at 0).
pub const TRACE_P_DES: usize = 1;
/// Offset of a robot's joint angles within its floats.
pub const TRACE_Q: usize = 0;
/// Offset of its joint velocities.
pub const TRACE_Q_DOT: usize = 2;
/// Offset of its end effector.
pub const TRACE_P: usize = 4;
/// Offset of its torques.
pub const TRACE_TAU: usize = 6;
/// Offset of its payload estimate (kg; 0 where the law does not adapt).
pub const TRACE_M_HAT: usize = 8;

/// Floats of one trace sample of a network of `n` robots.
pub fn trace_record(n: usize) -> usize {
    TRACE_HEAD + TRACE_ROBOT * n
}

/// How the kernels use a binding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// The uniform (one struct).
    Uniform,
    /// A storage array the kernels only read.
    Read,
    /// A storage array the kernels write (and may read).
    ReadWrite,
}

/// The buffers, in binding order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    /// [`GpuDispatch`], the uniform.
    Dispatch,
    /// [`GpuNetParams`] per network.
    Nets,
    /// [`GpuRobotIn`] per robot.
    Robots,
    /// `M` then `M^-1` per network, row-major.
    Coupling,
    /// [`GpuDisturbance`] per pulse.
    Dists,
    /// [`GpuPlantRobot`] per robot of the plant-mode networks.
    Plants,
    /// Floats per plant-mode network: held torques, then the delay's history.
    PlantIo,
    /// [`GpuRobotState`] per robot.
    State,
    /// [`GpuNetState`] per network: the rows read back.
    NetState,
    /// Trace samples (floats, [`trace_record`] per sample).
    Trace,
    /// The batch's distinct paths' terms (floats, [`GpuTrajectory`] says where).
    Paths,
    /// Test kernel inputs (floats).
    TestIn,
    /// Test kernel outputs (floats).
    TestOut,
}

/// One binding of group 0.
pub struct Binding {
    /// Which buffer.
    pub slot: Slot,
    /// The WGSL global.
    pub name: &'static str,
    /// How the kernels use it.
    pub access: Access,
    /// WGSL type of the uniform, or of one element of the storage array.
    pub element: fn() -> String,
}

/// Every binding, at its index: the WGSL declarations, the bind group layout and the upload
/// are all built from this table.
pub const BINDINGS: [Binding; 13] = [
    Binding {
        slot: Slot::Dispatch,
        name: "dispatch_in",
        access: Access::Uniform,
        element: GpuDispatch::wgsl,
    },
    Binding {
        slot: Slot::Nets,
        name: "nets_in",
        access: Access::Read,
        element: GpuNetParams::wgsl,
    },
    Binding {
        slot: Slot::Robots,
        name: "robots_in",
        access: Access::Read,
        element: GpuRobotIn::wgsl,
    },
    Binding {
        slot: Slot::Coupling,
        name: "coupling_in",
        access: Access::Read,
        element: f32::wgsl,
    },
    Binding {
        slot: Slot::Dists,
        name: "dists_in",
        access: Access::Read,
        element: GpuDisturbance::wgsl,
    },
    Binding {
        slot: Slot::Plants,
        name: "plants_in",
        access: Access::Read,
        element: GpuPlantRobot::wgsl,
    },
    Binding {
        slot: Slot::PlantIo,
        name: "plant_io",
        access: Access::ReadWrite,
        element: f32::wgsl,
    },
    Binding {
        slot: Slot::State,
        name: "state_io",
        access: Access::ReadWrite,
        element: GpuRobotState::wgsl,
    },
    Binding {
        slot: Slot::NetState,
        name: "net_state_io",
        access: Access::ReadWrite,
        element: GpuNetState::wgsl,
    },
    Binding {
        slot: Slot::Trace,
        name: "trace_out",
        access: Access::ReadWrite,
        element: f32::wgsl,
    },
    Binding {
        slot: Slot::Paths,
        name: "paths_in",
        access: Access::Read,
        element: f32::wgsl,
    },
    Binding {
        slot: Slot::TestIn,
        name: "test_in",
        access: Access::Read,
        element: f32::wgsl,
    },
    Binding {
        slot: Slot::TestOut,
        name: "test_out",
        access: Access::ReadWrite,
        element: f32::wgsl,
    },
];
