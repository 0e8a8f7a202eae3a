//! Per-network metrics (MODEL.md 7) and their window (MODEL.md 8), accumulated sample by
//! sample so that no trajectory is ever stored.

use crate::model::MetricSettings;
use nalgebra::Vector2;

/// Window comparisons tolerate this much round-off in sample times (s).
const TIME_TOL: f64 = 1e-9;

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Reached the end.
    Ok,
    /// A non-finite value, or a joint speed over the limit.
    Diverged,
    /// A robot could not be assembled or reached a parallel singularity.
    Singular,
}

impl Status {
    /// The name written in the `status` column.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Singular => "singular",
        }
    }
    /// Parses a `status` column value.
    pub fn parse(s: &str) -> Option<Status> {
        match s {
            "ok" => Some(Status::Ok),
            "diverged" => Some(Status::Diverged),
            "singular" => Some(Status::Singular),
            _ => None,
        }
    }
}

/// The metric columns of one row. `None` where a value does not exist (a time never reached,
/// an empty window).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Max over samples of the largest pairwise end-effector distance (m).
    pub sync_err_max: Option<f64>,
    /// The same at the last sample (m).
    pub sync_err_final: Option<f64>,
    /// Time from which the pairwise distance stays under `eps_sync` (s).
    pub sync_time: Option<f64>,
    /// Largest distance to the desired point at the last sample (m).
    pub track_err_final: Option<f64>,
    /// Time from which the tracking error stays under `eps_track` (s).
    pub track_time: Option<f64>,
    /// Integral of the synchronisation error (m s).
    pub sync_iae: f64,
    /// Largest absolute joint torque (N m).
    pub tau_peak: Option<f64>,
    /// RMS of every torque sample (N m).
    pub tau_rms: Option<f64>,
    /// Integral of the summed squared torque norms (N^2 m^2 s).
    pub effort: f64,
    /// Steps taken.
    pub steps: u64,
    /// How the run ended.
    pub status: Status,
}

/// Largest pairwise distance `max_{i<j} |P_i - P_j|` (m); 0 for fewer than two robots.
pub fn sync_error(p: &[Vector2<f64>]) -> f64 {
    let mut worst = 0.0f64;
    for i in 0..p.len() {
        for j in (i + 1)..p.len() {
            worst = worst.max((p[i] - p[j]).norm());
        }
    }
    worst
}

/// Largest distance to the desired point `max_i |P_i - P_des|` (m).
pub fn track_error(p: &[Vector2<f64>], p_des: &Vector2<f64>) -> f64 {
    p.iter().map(|pi| (pi - p_des).norm()).fold(0.0, f64::max)
}

/// "Stays under the threshold from here on": the earliest sample time after the last violation.
#[derive(Clone, Copy, Debug, Default)]
struct SettleTime {
    since: Option<f64>,
}

impl SettleTime {
    fn sample(&mut self, t: f64, below: bool) {
        if !below {
            self.since = None;
        } else if self.since.is_none() {
            self.since = Some(t);
        }
    }
}

/// Running accumulators of one network's metrics.
#[derive(Clone, Debug)]
pub struct MetricAccumulator {
    settings: MetricSettings,
    sync_max: Option<f64>,
    sync_last: Option<f64>,
    track_last: Option<f64>,
    sync_settle: SettleTime,
    track_settle: SettleTime,
    sync_iae: f64,
    tau_peak: Option<f64>,
    tau_sq: f64,
    tau_count: u64,
    effort: f64,
}

impl MetricAccumulator {
    /// Fresh accumulators.
    pub fn new(settings: MetricSettings) -> Self {
        Self {
            settings,
            sync_max: None,
            sync_last: None,
            track_last: None,
            sync_settle: SettleTime::default(),
            track_settle: SettleTime::default(),
            sync_iae: 0.0,
            tau_peak: None,
            tau_sq: 0.0,
            tau_count: 0,
            effort: 0.0,
        }
    }

    /// Takes the sample at time `t` (s), which ends a step of length `dt` (s; 0 for the sample
    /// at `t = 0`), with end effectors `p`, the desired point and the torques `tau`.
    pub fn sample(
        &mut self,
        t: f64,
        dt: f64,
        p: &[Vector2<f64>],
        p_des: &Vector2<f64>,
        tau: &[Vector2<f64>],
    ) {
        let s = &self.settings;
        let in_window = t >= s.t_from - TIME_TOL && t <= s.t_to + TIME_TOL;
        if !in_window {
            return;
        }
        let sync = sync_error(p);
        let track = track_error(p, p_des);
        // The first sample in the window stands for the window's start: an error already under
        // its threshold there has settled "at t_from" (MODEL.md 8).
        let t_settle = if self.sync_last.is_none() {
            s.t_from
        } else {
            t
        };
        self.sync_max = Some(self.sync_max.map_or(sync, |m| m.max(sync)));
        self.sync_last = Some(sync);
        self.track_last = Some(track);
        self.sync_settle.sample(t_settle, sync < s.eps_sync);
        self.track_settle.sample(t_settle, track < s.eps_track);
        let mut sq = 0.0;
        let mut peak = self.tau_peak.unwrap_or(0.0);
        for ti in tau {
            sq += ti.norm_squared();
            peak = peak.max(ti[0].abs()).max(ti[1].abs());
        }
        self.tau_peak = Some(peak);
        self.tau_sq += sq;
        self.tau_count += 2 * tau.len() as u64;
        // Sums take the samples strictly after t_from: the sample at t_from closes no step
        // inside the window.
        if t > s.t_from + TIME_TOL {
            self.sync_iae += dt * sync;
            self.effort += dt * sq;
        }
    }

    /// The row's metrics after `steps` steps, ending with `status`.
    pub fn finish(&self, steps: u64, status: Status) -> Metrics {
        Metrics {
            sync_err_max: self.sync_max,
            sync_err_final: self.sync_last,
            sync_time: self.sync_settle.since,
            track_err_final: self.track_last,
            track_time: self.track_settle.since,
            sync_iae: self.sync_iae,
            tau_peak: self.tau_peak,
            tau_rms: (self.tau_count > 0).then(|| (self.tau_sq / self.tau_count as f64).sqrt()),
            effort: self.effort,
            steps,
            status,
        }
    }
}
