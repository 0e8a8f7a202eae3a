//! The immutable description of one network: everything a run needs that does not change while
//! it runs (the MuJoCo `mjModel` / Pinocchio `Model` of this crate), and of several networks
//! side by side in the lanes of a vector ([`Pack`]). Mutable state lives in
//! [`crate::cpu::PackData`].

/// `[T::ALL[0].name(), ..]` as a constant: an enum's names in the order of its `ALL`.
/// An enum whose variants are named in sweep files, declared with its names in one list, so
/// that a new variant is in `ALL` (its GPU code is its place there), `NAMES` (a sweep key's
/// choices), `name` and `parse` without another edit: `named_enum! { pub enum Law {
/// ComputedTorque = "computed_torque", ... } }`. Properties of the variants stay exhaustive
/// `match`es of their own, which the compiler asks for.
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        pub enum $t:ident {
            $($(#[$vmeta:meta])* $v:ident = $name:literal,)*
        }
    ) => {
        $(#[$meta])*
        pub enum $t {
            $($(#[$vmeta])* $v,)*
        }

        impl $t {
            /// Every variant, in declaration order (the order of its GPU code, `as u32`).
            pub const ALL: [$t; [$($name),*].len()] = [$($t::$v),*];
            /// Their names, in the same order (the choices of the sweep key).
            pub const NAMES: [&'static str; [$($name),*].len()] = [$($name),*];
            /// The name used in sweep files and CSV output.
            pub const fn name(&self) -> &'static str {
                match self {
                    $($t::$v => $name,)*
                }
            }
            /// The variant called `s` in a sweep file.
            pub fn parse(s: &str) -> Option<$t> {
                Self::ALL.into_iter().find(|v| v.name() == s)
            }
        }
    };
}

mod invalid;
pub mod network;
mod pack;
pub mod path;
pub mod plant;
pub mod robot;
pub mod trajectory;

pub use invalid::InvalidParameter;
pub use pack::{LaneCoupling, Pack, PlantPack, Pulse};

use crate::model::network::Coupling;
use crate::model::robot::RobotParams;
use crate::model::trajectory::Trajectory;
use crate::real::{Real, Vec2};

named_enum! {
    /// Control law (MODEL.md 4).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
    pub enum Law {
        /// `tau = D (q_r_ddot - Kp e - Kd e_dot) + C q_dot + G`: `e_ddot = -Kp e - Kd e_dot`.
        ComputedTorque = "computed_torque",
        /// `tau = D q_r_ddot + C q_r_dot + G - Kp e - Kd e_dot` (eq. (3) as printed).
        PdPlus = "pd_plus",
        /// Computed torque with integral action on the network error (MODEL.md 10.2): `-Ki z`
        /// added to the error acceleration, `z` the integral of `e`; a state of the
        /// integrator in the exact mode, of the sampled controller in the plant mode (which
        /// integrates only while its torque does not saturate).
        Pid = "pid",
        /// Computed torque that estimates each robot's payload at `P` online (MODEL.md 10.3,
        /// Slotine and Li): the sampled controller holds the estimate `m^`, adds its terms to
        /// the model's and updates it by `-gamma Y^T D^^-1 s`, projected onto
        /// `[0, payload_max]`.
        Adaptive = "adaptive",
    }
}

impl Law {
    /// Whether the closed-loop error acceleration is `-Kp e - Kd e_dot` whatever the robot's
    /// dynamics (computed torque and PID cancel them; the adaptive law's estimate puts the
    /// payload's terms back): an unpushed robot's inner stage then needs neither its pose nor
    /// its dynamics (`network_accelerations`, and the WGSL `law_cancels_dynamics` the prelude
    /// writes from this).
    pub const fn cancels_dynamics(&self) -> bool {
        match self {
            Law::ComputedTorque | Law::Pid => true,
            Law::Adaptive | Law::PdPlus => false,
        }
    }
    /// Whether the plant mode's sampled controller (MODEL.md 9) is defined for the law: it
    /// solves its row of the coupling loop with computed torque's error dynamics.
    pub const fn has_plant_controller(&self) -> bool {
        match self {
            Law::ComputedTorque | Law::Pid | Law::Adaptive => true,
            Law::PdPlus => false,
        }
    }

    /// Whether `plant.mode = "auto"` runs the law in the plant mode even where every plant key
    /// is neutral: the adaptive law's estimate is what a sampled controller holds, and its
    /// exact mode (MODEL.md 10.3, "Exact mode": a dense coupled loop that an estimate can make
    /// singular, an estimate whose start is stiff) runs only where `plant.mode = "exact"` asks
    /// for it. (PID's integral is a state of the integrator in
    /// the exact mode, of the sampled controller in the plant mode: MODEL.md 10.2.)
    pub const fn auto_plant_mode(&self) -> bool {
        match self {
            Law::Adaptive => true,
            Law::ComputedTorque | Law::PdPlus | Law::Pid => false,
        }
    }
}

named_enum! {
    /// Integration method (MODEL.md 6).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
    pub enum Method {
        /// Forward Euler, order 1.
        Euler = "euler",
        /// Bogacki-Shampine 3(2) used as a fixed-step order-3 method (MATLAB's `ode3`).
        Ode3 = "ode3",
        /// Classic Runge-Kutta, order 4.
        Rk4 = "rk4",
        /// Dormand-Prince 5(4), adaptive, per-network step size.
        Dopri5 = "dopri5",
    }
}

impl Method {
    /// Whether the method picks its own step size (an embedded error estimate and a step
    /// controller, MODEL.md 6): such a network keeps its own clock, lands on pulse edges and is
    /// stepped by `engine::cpu::adaptive` and `step_adaptive` on the GPU.
    pub const fn is_adaptive(&self) -> bool {
        match self {
            Method::Euler | Method::Ode3 | Method::Rk4 => false,
            Method::Dopri5 => true,
        }
    }
    /// Right-hand-side evaluations per step for the fixed-step methods (the first is shared
    /// with the metric sample).
    pub fn stages(&self) -> usize {
        match self {
            Method::Euler => 1,
            Method::Ode3 => 3,
            Method::Rk4 => 4,
            Method::Dopri5 => 7,
        }
    }
}

/// PD gains of one robot, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<R = f64> {
    /// Proportional gain per joint (1/s^2 under computed torque; N m/rad under `pd_plus`).
    pub kp: Vec2<R>,
    /// Derivative gain per joint (1/s under computed torque; N m s/rad under `pd_plus`).
    pub kd: Vec2<R>,
    /// Integral gain per joint (1/s^3, `pid` only; 0 otherwise).
    pub ki: Vec2<R>,
    /// Adaptation gain `gamma` of the payload estimate (kg^2 s^2, `adaptive` only; 0
    /// otherwise, which holds the estimate at 0: computed torque).
    pub gamma: R,
    /// Upper bound of the payload estimate's projection (kg, `adaptive` only).
    pub payload_max: R,
}

/// A force pulse at one robot's end effector (MODEL.md 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disturbance {
    /// Which robot is pushed (0-based).
    pub robot: usize,
    /// Force `(Fx, Fy)` (N).
    pub force: Vec2<f64>,
    /// Start time `t0` (s).
    pub t0: f64,
    /// Duration `T` (s): active on `[t0, t0 + T)`.
    pub duration: f64,
}

/// Time-stepping settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stepping {
    /// Integration method.
    pub method: Method,
    /// Step (s); for `dopri5`, the initial and the largest step.
    pub dt: f64,
    /// Simulated time (s).
    pub duration: f64,
    /// Relative tolerance of `dopri5`.
    pub rtol: f64,
    /// Absolute tolerance of `dopri5` (rad, rad/s).
    pub atol: f64,
}

impl Stepping {
    /// Number of fixed steps: `ceil(duration / dt)`, the last one shortened to end on `duration`.
    pub fn fixed_steps(&self) -> usize {
        ((self.duration / self.dt) - 1e-9).ceil().max(1.0) as usize
    }
    /// Length of fixed step `k` (0-based) (s).
    pub fn fixed_dt(&self, k: usize) -> f64 {
        let n = self.fixed_steps();
        if k + 1 < n {
            self.dt
        } else {
            self.duration - self.dt * (n - 1) as f64
        }
    }
}

/// Thresholds and window of the metrics (MODEL.md 7, 8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricSettings<R = f64> {
    /// Synchronisation threshold `eps_sync` (m).
    pub eps_sync: R,
    /// Tracking threshold `eps_track` (m).
    pub eps_track: R,
    /// Start of the metric window (s).
    pub t_from: R,
    /// End of the metric window (s); `f64::INFINITY` for the whole run.
    pub t_to: R,
    /// Joint speed over which a run counts as diverged (rad/s).
    pub speed_limit: R,
    /// `|det Phi_p| / (L3 L4)` under which a robot counts as singular.
    pub singular_tol: R,
}

impl<R: Real> MetricSettings<R> {
    /// Lane `i` holds the settings `lane(i)`.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a MetricSettings) -> Self {
        MetricSettings {
            eps_sync: R::from_fn(|i| lane(i).eps_sync),
            eps_track: R::from_fn(|i| lane(i).eps_track),
            t_from: R::from_fn(|i| lane(i).t_from),
            t_to: R::from_fn(|i| lane(i).t_to),
            speed_limit: R::from_fn(|i| lane(i).speed_limit),
            singular_tol: R::from_fn(|i| lane(i).singular_tol),
        }
    }
}

impl Default for MetricSettings<f64> {
    fn default() -> Self {
        Self {
            eps_sync: 1e-3,
            eps_track: 1e-3,
            t_from: 0.0,
            t_to: f64::INFINITY,
            speed_limit: 1e3,
            singular_tol: 1e-6,
        }
    }
}

/// One network, fully specified and validated: the unit of work of every engine.
#[derive(Clone, Debug)]
pub struct Network {
    /// The robot (all robots of a network share it).
    pub robot: RobotParams,
    /// The desired path.
    pub trajectory: Trajectory,
    /// `W`, `b`, `M^{-1}` for this network's size, scheme and topology (shared by the rows of
    /// a sweep that have the same).
    pub coupling: std::sync::Arc<Coupling>,
    /// Control law.
    pub law: Law,
    /// Gains per robot.
    pub gains: Vec<Gains>,
    /// Wrap errors and neighbour differences into `(-pi, pi]`.
    pub wrap_errors: bool,
    /// Force pulses.
    pub disturbances: Vec<Disturbance>,
    /// Time stepping.
    pub stepping: Stepping,
    /// Metric thresholds and window.
    pub metrics: MetricSettings,
    /// Initial joint angles per robot (rad).
    pub q0: Vec<Vec2<f64>>,
    /// Initial joint velocities per robot (rad/s).
    pub qd0: Vec<Vec2<f64>>,
    /// Algebraic connectivity of the coupling graph, where there is one.
    pub lambda2: Option<f64>,
    /// The plant, where it differs from the model (MODEL.md 9); `None` is the exact mode.
    pub plant: Option<std::sync::Arc<crate::model::plant::Plant>>,
}

impl Network {
    /// Number of robots `N`.
    pub fn robots(&self) -> usize {
        self.q0.len()
    }
}
