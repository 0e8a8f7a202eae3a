//! Per-network metrics (MODEL.md 7) and their window (MODEL.md 8), accumulated sample by
//! sample so that no trajectory is ever stored.

use crate::model::{MetricSettings, Network};
use crate::real::{Mask, Real, Vec2};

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
    /// Fraction of torque components, over samples, robots and joints, commanded beyond the
    /// actuators' limit (1); 0 in the exact mode, which has none (MODEL.md 9).
    pub tau_sat_frac: Option<f64>,
    /// Largest error of the adaptive law's payload estimates at the last control instant,
    /// `max_i |m^_i - m_L,i|` (kg; in the exact mode `max_i |m^_i|` at the run's end); `None`
    /// under the other laws.
    pub payload_est_final: Option<f64>,
    /// Steps taken.
    pub steps: u64,
    /// How the run ended.
    pub status: Status,
}

/// A metric cell of a results row, by how it is written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell {
    /// A value in the engine's precision; `None` is an empty cell.
    Value(Option<f64>),
    /// A sample time, written as the step grid puts it (`k dt`); `None` is an empty cell.
    Time(Option<f64>),
    /// A count.
    Count(u64),
    /// A name.
    Name(&'static str),
}

/// What a metric column holds, known before any row: the results files type their columns
/// by it (`Value` and `Time` as 64-bit floats, `Count` as 64-bit integers, `Name` as a string).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellKind {
    /// [`Cell::Value`].
    Value,
    /// [`Cell::Time`].
    Time,
    /// [`Cell::Count`].
    Count,
    /// [`Cell::Name`].
    Name,
}

impl Cell {
    /// Which kind of cell this is.
    pub fn kind(self) -> CellKind {
        match self {
            Cell::Value(_) => CellKind::Value,
            Cell::Time(_) => CellKind::Time,
            Cell::Count(_) => CellKind::Count,
            Cell::Name(_) => CellKind::Name,
        }
    }

    /// The cell as a number: a value, a time (s) or a count; `None` for an empty cell or a
    /// name.
    pub fn number(self) -> Option<f64> {
        match self {
            Cell::Value(v) | Cell::Time(v) => v,
            Cell::Count(n) => Some(n as f64),
            Cell::Name(_) => None,
        }
    }
}

/// Which threshold a settle time watches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threshold {
    /// `eps_sync` (m), watched by the synchronisation error.
    Sync,
    /// `eps_track` (m), watched by the tracking error.
    Track,
}

impl Threshold {
    /// The threshold's value in `settings` (m).
    pub fn eps_mut(self, settings: &mut crate::model::MetricSettings) -> &mut f64 {
        match self {
            Threshold::Sync => &mut settings.eps_sync,
            Threshold::Track => &mut settings.eps_track,
        }
    }
}

/// How a metric of the GPU engine (f32) is held to the CPU engine's (f64): by the physical
/// quantity it is, each with its bound in `engine::gpu::check::tolerance::compare_rows` (a new
/// metric picks its kind here and needs no edit there).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Agreement {
    /// The steps taken, compared with the status: exact for fixed steps; for dopri5 within the
    /// CPU's step counts at nearby tolerances.
    Steps,
    /// A distance at a sample (m): absolute, the f32 state drift over a run.
    Length,
    /// The synchronisation error integrated over the run (m s): the length bound per second of
    /// the run, plus the partition of the sum where steps differ.
    SyncIntegral,
    /// A torque at a sample (N m): relative.
    Torque,
    /// The root mean square of the torque over the samples (N m): relative, plus resampling.
    TorqueMean,
    /// The squared torque integrated over the run (N^2 m^2 s): relative, plus the partition.
    TorqueIntegral,
    /// A share of samples (1): absolute 0.01, since a value within rounding of its limit may
    /// count on one engine only.
    Share,
    /// A mass the controller estimates (kg): absolute, the f32 state's drift integrated by
    /// the estimate's update.
    Mass,
    /// The time from which an error stays under a threshold (s).
    SettleTime(Threshold),
    /// A property of the network, not of its run, computed on the host for both engines: not
    /// compared.
    Network,
}

/// One metric column of the results: the CSV/Parquet header, the writer, `summary` and the
/// README's table all follow this list (a test holds the README to it).
pub struct MetricColumn {
    /// Column name.
    pub name: &'static str,
    /// Unit, as the README writes it ("1" for counts, "" for names).
    pub unit: &'static str,
    /// The cell of a row with metrics `m` of network `net`.
    pub cell: fn(m: &Metrics, net: &Network) -> Cell,
    /// The kind of cell that `cell` returns, for every row.
    pub kind: CellKind,
    /// How the GPU engine's value is held to the CPU engine's.
    pub agreement: Agreement,
    /// What it is, as README's table of columns says (Markdown).
    pub meaning: &'static str,
}

/// The metric columns of a results row, in order, after the parameters (README "Output").
pub const METRIC_COLUMNS: [MetricColumn; 14] = [
    MetricColumn {
        name: "sync_err_max",
        unit: "m",
        cell: |m, _| Cell::Value(m.sync_err_max),
        kind: CellKind::Value,
        agreement: Agreement::Length,
        meaning: "max over samples of the largest pairwise end-effector distance `max_{i<j} |P_i - P_j|`",
    },
    MetricColumn {
        name: "sync_err_final",
        unit: "m",
        cell: |m, _| Cell::Value(m.sync_err_final),
        kind: CellKind::Value,
        agreement: Agreement::Length,
        meaning: "the same at the last sample",
    },
    MetricColumn {
        name: "sync_time",
        unit: "s",
        cell: |m, _| Cell::Time(m.sync_time),
        kind: CellKind::Time,
        agreement: Agreement::SettleTime(Threshold::Sync),
        meaning: "earliest sample time from which that distance stays under `eps_sync` (empty: never)",
    },
    MetricColumn {
        name: "track_err_final",
        unit: "m",
        cell: |m, _| Cell::Value(m.track_err_final),
        kind: CellKind::Value,
        agreement: Agreement::Length,
        meaning: "`max_i |P_i - P_des|` at the last sample",
    },
    MetricColumn {
        name: "track_time",
        unit: "s",
        cell: |m, _| Cell::Time(m.track_time),
        kind: CellKind::Time,
        agreement: Agreement::SettleTime(Threshold::Track),
        meaning: "as `sync_time`, for the tracking error and `eps_track`",
    },
    MetricColumn {
        name: "sync_iae",
        unit: "m s",
        cell: |m, _| Cell::Value(Some(m.sync_iae)),
        kind: CellKind::Value,
        agreement: Agreement::SyncIntegral,
        meaning: "sum over steps of `dt_k` times the synchronisation error",
    },
    MetricColumn {
        name: "tau_peak",
        unit: "N m",
        cell: |m, _| Cell::Value(m.tau_peak),
        kind: CellKind::Value,
        agreement: Agreement::Torque,
        meaning: "largest absolute joint torque (in the plant mode: the applied, saturated and held torque, as `tau_rms` and `effort`)",
    },
    MetricColumn {
        name: "tau_rms",
        unit: "N m",
        cell: |m, _| Cell::Value(m.tau_rms),
        kind: CellKind::Value,
        agreement: Agreement::TorqueMean,
        meaning: "root mean square of every torque sample",
    },
    MetricColumn {
        name: "effort",
        unit: "N^2 m^2 s",
        cell: |m, _| Cell::Value(Some(m.effort)),
        kind: CellKind::Value,
        agreement: Agreement::TorqueIntegral,
        meaning: "sum over steps of `dt_k * sum_i |tau_i|^2`",
    },
    MetricColumn {
        name: "tau_sat_frac",
        unit: "1",
        cell: |m, _| Cell::Value(m.tau_sat_frac),
        kind: CellKind::Value,
        agreement: Agreement::Share,
        meaning: "fraction of torque components (samples x robots x joints) commanded beyond `actuator.tau_max`; 0 in the exact mode",
    },
    MetricColumn {
        name: "payload_est_final",
        unit: "kg",
        cell: |m, _| Cell::Value(m.payload_est_final),
        kind: CellKind::Value,
        agreement: Agreement::Mass,
        meaning: "`adaptive`: largest `|m^_i - m_L,i|` of the payload estimates against the plant's payloads at the last control instant (in the exact mode against 0, at the run's end; empty under the other laws)",
    },
    MetricColumn {
        name: "lambda2",
        unit: "1",
        cell: |_, net| Cell::Value(net.lambda2),
        kind: CellKind::Value,
        agreement: Agreement::Network,
        meaning: "algebraic connectivity of the coupling graph (empty for `none`, or one robot)",
    },
    MetricColumn {
        name: "steps",
        unit: "1",
        cell: |m, _| Cell::Count(m.steps),
        kind: CellKind::Count,
        agreement: Agreement::Steps,
        meaning: "integrator steps taken",
    },
    MetricColumn {
        name: "status",
        unit: "",
        cell: |m, _| Cell::Name(m.status.name()),
        kind: CellKind::Name,
        agreement: Agreement::Steps,
        meaning: "`ok`, `diverged` (non-finite, or a joint speed over `metrics.speed_limit`), `singular` (cannot assemble, or a parallel singularity)",
    },
];

/// README's table of the result columns (Markdown), written from [`METRIC_COLUMNS`]
/// (`tests/docs.rs` holds README to it; `SYNCSWEEP_BLESS=1 cargo test --release --test docs` rewrites it).
pub fn markdown_table() -> String {
    let mut s = String::from("| column | unit | meaning |\n|---|---|---|\n");
    for c in &METRIC_COLUMNS {
        let unit = if c.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", c.unit)
        };
        s.push_str(&format!("| `{}` |{unit} | {} |\n", c.name, c.meaning));
    }
    s
}

/// Largest pairwise distance `max_{i<j} |P_i - P_j|` (m); 0 for fewer than two robots.
///
/// The largest squared distance is found first and its root taken once: the square root is
/// correctly rounded and monotone, so this is exactly the largest of the distances.
#[inline(always)]
pub fn sync_error<R: Real>(p: &[Vec2<R>]) -> R {
    let mut worst = R::zero();
    for i in 0..p.len() {
        for j in (i + 1)..p.len() {
            worst = worst.max((p[i] - p[j]).norm_squared());
        }
    }
    worst.sqrt()
}

/// Largest distance to the desired point `max_i |P_i - P_des|` (m).
#[inline(always)]
pub fn track_error<R: Real>(p: &[Vec2<R>], p_des: &Vec2<R>) -> R {
    let mut worst = R::zero();
    for pi in p {
        worst = worst.max((*pi - *p_des).norm_squared());
    }
    worst.sqrt()
}

/// Running accumulators of the metrics of each lane's network.
///
/// A quantity that does not exist yet (no sample in the window, a threshold not yet held) is
/// NaN, which [`MetricAccumulator::finish`] reports as `None`.
#[derive(Clone, Debug)]
pub struct MetricAccumulator<R: Real> {
    settings: MetricSettings<R>,
    sync_max: R,
    sync_last: R,
    track_last: R,
    sync_since: R,
    track_since: R,
    sync_iae: R,
    tau_peak: R,
    tau_sq: R,
    tau_count: R,
    effort: R,
    tau_over: R,
    payload_err: R,
}

/// "Stays under the threshold from here on": the earliest sample time after the last violation,
/// NaN while there is none.
#[inline(always)]
fn settle<R: Real>(since: R, t: R, below: R::Mask) -> R {
    let unset = !since.eq(since);
    R::select(below, R::select(unset, t, since), R::splat(f64::NAN))
}

impl<R: Real> MetricAccumulator<R> {
    /// Fresh accumulators.
    pub fn new(settings: MetricSettings<R>) -> Self {
        let none = R::splat(f64::NAN);
        Self {
            settings,
            sync_max: none,
            sync_last: none,
            track_last: none,
            sync_since: none,
            track_since: none,
            sync_iae: R::zero(),
            tau_peak: none,
            tau_sq: R::zero(),
            tau_count: R::zero(),
            effort: R::zero(),
            tau_over: R::zero(),
            payload_err: none,
        }
    }

    /// Counts, in the lanes of `take` whose window holds `t` (s), `over` torque components
    /// of the sample at `t` commanded beyond the actuators' limit (MODEL.md 9).
    #[inline(always)]
    pub fn saturated(&mut self, t: R, over: R, take: R::Mask) {
        let s = &self.settings;
        let take = take & t.ge(s.t_from - TIME_TOL) & t.le(s.t_to + TIME_TOL);
        self.tau_over = R::select(take, self.tau_over + over, self.tau_over);
    }

    /// Holds, in the lanes of `take`, the largest payload estimate error `err` (kg) of the
    /// latest control instant (MODEL.md 10.3): the last one taken is the row's.
    #[inline(always)]
    pub fn payload_estimated(&mut self, err: R, take: R::Mask) {
        self.payload_err = R::select(take, err, self.payload_err);
    }

    /// Takes the sample at time `t` (s), which ends a step of length `dt` (s; 0 for the sample
    /// at `t = 0`), with end effectors `p`, the desired point and the torques `tau`, in the
    /// lanes of `take` (the others are left as they are).
    #[inline(always)]
    pub fn sample(
        &mut self,
        t: R,
        dt: R,
        p: &[Vec2<R>],
        p_des: &Vec2<R>,
        tau: &[Vec2<R>],
        take: R::Mask,
    ) {
        let s = &self.settings;
        let take = take & t.ge(s.t_from - TIME_TOL) & t.le(s.t_to + TIME_TOL);
        if !take.any() {
            return;
        }
        let sync = sync_error(p);
        let track = track_error(p, p_des);
        // The first sample in the window stands for the window's start: an error already under
        // its threshold there has settled "at t_from" (MODEL.md 8).
        let first = !self.sync_last.eq(self.sync_last);
        let t_settle = R::select(first, s.t_from, t);
        let keep = |new: R, old: R| R::select(take, new, old);
        self.sync_max = keep(
            R::select(first, sync, self.sync_max.max(sync)),
            self.sync_max,
        );
        self.sync_last = keep(sync, self.sync_last);
        self.track_last = keep(track, self.track_last);
        self.sync_since = keep(
            settle(self.sync_since, t_settle, sync.lt(s.eps_sync)),
            self.sync_since,
        );
        self.track_since = keep(
            settle(self.track_since, t_settle, track.lt(s.eps_track)),
            self.track_since,
        );
        let mut sq = R::zero();
        let mut peak = R::select(first, R::zero(), self.tau_peak);
        for ti in tau {
            sq += ti.norm_squared();
            peak = peak.max(ti.x.abs()).max(ti.y.abs());
        }
        self.tau_peak = keep(peak, self.tau_peak);
        self.tau_sq = keep(self.tau_sq + sq, self.tau_sq);
        self.tau_count = keep(self.tau_count + (2 * tau.len()) as f64, self.tau_count);
        // Sums take the samples strictly after t_from: the sample at t_from closes no step
        // inside the window.
        let sums = take & t.gt(s.t_from + TIME_TOL);
        self.sync_iae = R::select(sums, self.sync_iae + dt * sync, self.sync_iae);
        self.effort = R::select(sums, self.effort + dt * sq, self.effort);
    }

    /// Lane `lane`'s metrics after `steps` steps, ending with `status`.
    pub fn finish(&self, lane: usize, steps: u64, status: Status) -> Metrics {
        let some = |x: R| Some(x.lane(lane)).filter(|v| !v.is_nan());
        let count = self.tau_count.lane(lane);
        Metrics {
            sync_err_max: some(self.sync_max),
            sync_err_final: some(self.sync_last),
            sync_time: some(self.sync_since),
            track_err_final: some(self.track_last),
            track_time: some(self.track_since),
            sync_iae: self.sync_iae.lane(lane),
            tau_peak: some(self.tau_peak),
            tau_rms: (count > 0.0).then(|| (self.tau_sq.lane(lane) / count).sqrt()),
            effort: self.effort.lane(lane),
            tau_sat_frac: (count > 0.0).then(|| self.tau_over.lane(lane) / count),
            payload_est_final: some(self.payload_err),
            steps,
            status,
        }
    }
}
