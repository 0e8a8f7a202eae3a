//! Time series of one network, sampled as the metrics are (MODEL.md 7): the form both engines
//! fill and every output reads (the trace CSV, the figures), so that a plot shows what the CSV
//! says and neither engine depends on an output.

use crate::model::robot::RobotParams;
use crate::model::{Network, Stepping};
use crate::physics::metrics::{sync_error, track_error};
use crate::real::Vec2;

/// One sample of a traced network.
#[derive(Clone, Debug, PartialEq)]
pub struct TracePoint {
    /// Time (s).
    pub t: f64,
    /// Desired point `(xd, yd)` (m).
    pub p_des: [f64; 2],
    /// Per robot: joint angles `[q1, q2]` (rad).
    pub q: Vec<[f64; 2]>,
    /// Per robot: joint velocities `[dq1, dq2]` (rad/s).
    pub q_dot: Vec<[f64; 2]>,
    /// Per robot: end effector `[x, y]` (m).
    pub p: Vec<[f64; 2]>,
    /// Per robot: joint torques `[tau1, tau2]` (N m).
    pub tau: Vec<[f64; 2]>,
    /// `max_{i<j} |P_i - P_j|` (m).
    pub sync_err: f64,
    /// `max_i |P_i - P_des|` (m).
    pub track_err: f64,
}

impl TracePoint {
    /// The sample at time `t` (s) of robots in states `q`, `q_dot` (rad, rad/s) with end
    /// effectors `p` (m) and torques `tau` (N m), tracking `p_des` (m); the errors follow.
    pub fn new(
        t: f64,
        p_des: [f64; 2],
        q: Vec<[f64; 2]>,
        q_dot: Vec<[f64; 2]>,
        p: Vec<[f64; 2]>,
        tau: Vec<[f64; 2]>,
    ) -> TracePoint {
        let pv: Vec<Vec2<f64>> = p.iter().map(|x| Vec2::new(x[0], x[1])).collect();
        TracePoint {
            t,
            p_des,
            sync_err: sync_error(&pv),
            track_err: track_error(&pv, &Vec2::new(p_des[0], p_des[1])),
            q,
            q_dot,
            p,
            tau,
        }
    }
}

/// The time series of one network, with what a figure needs to draw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Number of robots.
    pub robots: usize,
    /// The robot's parameters (to draw links and the workspace).
    pub robot: RobotParams,
    /// Desired circle centre (m) and radius (m).
    pub circle: ([f64; 2], f64),
    /// Synchronisation threshold (m).
    pub eps_sync: f64,
    /// Tracking threshold (m).
    pub eps_track: f64,
    /// How the run was stepped (to write sample times as step multiples).
    pub stepping: Stepping,
    /// The samples, every `every`-th of the run's metric samples.
    pub points: Vec<TracePoint>,
}

impl Trace {
    /// An empty trace for `net`.
    pub fn new(net: &Network) -> Self {
        Self {
            robots: net.robots(),
            robot: net.robot,
            circle: (
                [net.trajectory.center.x, net.trajectory.center.y],
                net.trajectory.radius,
            ),
            eps_sync: net.metrics.eps_sync,
            eps_track: net.metrics.eps_track,
            stepping: net.stepping,
            points: Vec::new(),
        }
    }
}
