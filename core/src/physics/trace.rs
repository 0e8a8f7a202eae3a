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
    /// Per robot, the adaptive law's payload estimate `m^` (kg, MODEL.md 10.3) after the
    /// control instant at or before `t` (at `t = 0`, after the first update from 0); empty
    /// under the other laws.
    pub m_hat: Vec<f64>,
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
            m_hat: Vec::new(),
        }
    }

    /// The sample with the payload estimate per robot (kg) it held.
    pub fn with_estimate(mut self, m_hat: Vec<f64>) -> TracePoint {
        self.m_hat = m_hat;
        self
    }
}

/// The time series of one network, with what a figure needs to draw it.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Number of robots.
    pub robots: usize,
    /// The robot's parameters (to draw links and the workspace).
    pub robot: RobotParams,
    /// The desired path (m), closed: its first point repeated at the end.
    pub path: Vec<[f64; 2]>,
    /// What the path is, for captions (`circle centre (0.14, 0.21) m, radius 0.053 m`).
    pub path_label: String,
    /// Synchronisation threshold (m).
    pub eps_sync: f64,
    /// Tracking threshold (m).
    pub eps_track: f64,
    /// How the run was stepped (to write sample times as step multiples).
    pub stepping: Stepping,
    /// The samples, every `every`-th of the run's metric samples.
    pub points: Vec<TracePoint>,
    /// Under the adaptive law, each robot's true payload (kg), which its estimate (each
    /// sample's `m_hat`) is after; empty under the other laws.
    pub payload: Vec<f64>,
}

/// Points of a trace's desired path (a figure draws it as a polyline).
const PATH_SAMPLES: usize = 240;

impl Trace {
    /// Whether its samples carry the adaptive law's estimate.
    pub fn estimates(&self) -> bool {
        !self.payload.is_empty()
    }

    /// An empty trace for `net`.
    pub fn new(net: &Network) -> Self {
        Self {
            robots: net.robots(),
            robot: net.robot,
            path: (0..=PATH_SAMPLES)
                .map(|k| {
                    let p = net.trajectory.at(k as f64 / PATH_SAMPLES as f64);
                    [p.x, p.y]
                })
                .collect(),
            path_label: net.trajectory.label(),
            eps_sync: net.metrics.eps_sync,
            eps_track: net.metrics.eps_track,
            stepping: net.stepping,
            points: Vec::new(),
            payload: match (&net.plant, net.law) {
                (Some(p), crate::model::Law::Adaptive) => p.payload.clone(),
                // The exact mode: the plant is the model, without a payload.
                (None, crate::model::Law::Adaptive) => vec![0.0; net.robots()],
                _ => Vec::new(),
            },
        }
    }
}
