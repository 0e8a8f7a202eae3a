//! Time series of one network, sampled as the metrics are (MODEL.md 7): the in-memory form that
//! both the trace CSV and the figures are made from, so that a plot shows what the CSV says.

use crate::engine::cpu::Sample;
use crate::metrics::{sync_error, track_error};
use crate::model::{Network, Stepping};
use crate::output::csv::{sample_time, shortest};
use crate::real::Vec2;
use crate::robot::RobotParams;
use std::io::Write;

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

    /// Records an engine sample.
    pub fn push(&mut self, s: &Sample) {
        let v = |x: &Vec2<f64>| [x.x, x.y];
        self.points.push(TracePoint {
            t: s.t,
            p_des: v(&s.out.p_des),
            q: s.q.iter().map(v).collect(),
            q_dot: s.q_dot.iter().map(v).collect(),
            p: s.out.p.iter().map(v).collect(),
            tau: s.out.tau.iter().map(v).collect(),
            sync_err: sync_error(&s.out.p),
            track_err: track_error(&s.out.p, &s.out.p_des),
        });
    }

    /// The CSV header: `t, xd, yd`, per robot `q1_i, q2_i, dq1_i, dq2_i, x_i, y_i, tau1_i,
    /// tau2_i` (robots numbered from 1), then `sync_err, track_err`.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["t".to_string(), "xd".into(), "yd".into()];
        for i in 1..=self.robots {
            for name in ["q1", "q2", "dq1", "dq2", "x", "y", "tau1", "tau2"] {
                h.push(format!("{name}_{i}"));
            }
        }
        h.push("sync_err".into());
        h.push("track_err".into());
        h
    }

    /// Writes the trace as CSV after the comment lines `prelude` (what made it, each line
    /// starting with `#`). Values are the shortest decimals that read back to them in the
    /// precision that computed them (`single`: `f32`); times of fixed-step runs are `k dt`
    /// from the step index.
    pub fn write_csv<W: Write>(&self, mut w: W, prelude: &str, single: bool) -> csv::Result<()> {
        w.write_all(prelude.as_bytes())?;
        let mut out = csv::Writer::from_writer(w);
        out.write_record(self.header())?;
        let fmt = |x: f64| {
            let mut s = String::new();
            shortest(x, single, &mut s);
            s
        };
        let mut rec: Vec<String> = Vec::new();
        for p in &self.points {
            rec.clear();
            let mut t = String::new();
            sample_time(p.t, &self.stepping, single, &mut t);
            rec.push(t);
            rec.push(fmt(p.p_des[0]));
            rec.push(fmt(p.p_des[1]));
            for i in 0..self.robots {
                for x in [p.q[i], p.q_dot[i], p.p[i], p.tau[i]] {
                    rec.push(fmt(x[0]));
                    rec.push(fmt(x[1]));
                }
            }
            rec.push(fmt(p.sync_err));
            rec.push(fmt(p.track_err));
            out.write_record(&rec)?;
        }
        out.flush()?;
        Ok(())
    }
}
