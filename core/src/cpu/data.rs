//! The mutable state of a pack of networks during a run (the `mjData` of this crate), and what
//! an observer sees at each metric sample.

use crate::model::robot::dynamics::ChainRates;
use crate::model::robot::Pose;
use crate::model::{Law, Pack, PlantPack};
use crate::physics::control::{RhsOut, RhsWork};
use crate::physics::estimate::projected_estimate;
use crate::physics::integrate::StepWork;
use crate::physics::metrics::{MetricAccumulator, Metrics, Status};
use crate::real::{Mask, Real, Vec2};

/// The mutable state of every lane's network: allocated once before the first step, nothing
/// allocates inside the step loop.
#[derive(Clone, Debug)]
pub struct PackData<R: Real> {
    /// Time of the current state (s).
    pub t: R,
    /// Joint angles per robot (rad).
    pub q: Vec<Vec2<R>>,
    /// Joint velocities per robot (rad/s).
    pub q_dot: Vec<Vec2<R>>,
    /// The exact mode's controller state per robot (empty where the pack has none): `pid`'s
    /// integrals (rad s), or in `x` the adaptive law's payload estimates (kg).
    pub z: Vec<Vec2<R>>,
    /// Whether `z.x` holds the adaptive law's estimates (the exact mode).
    pub z_estimates: bool,
    /// The closed loop evaluated at `(t, q, q_dot)`: the current sample, and the first stage of
    /// the next step.
    pub now: RhsOut<R>,
    /// Metric accumulators.
    pub metrics: MetricAccumulator<R>,
    /// The lanes still stepping. A lane that has stopped keeps computing (its values are never
    /// read again), so that lanes never break the pack.
    pub running: R::Mask,
    /// How each lane ended (meaningful once it stopped).
    pub status: Vec<Status>,
    /// Steps each lane took.
    pub steps: Vec<u64>,
    pub(super) stage_out: RhsOut<R>,
    pub(super) end_out: RhsOut<R>,
    pub(super) work: RhsWork<R>,
    pub(super) step: StepWork<R>,
    /// The sampled controller's state, in the plant mode.
    pub(super) plant: Option<PlantData<R>>,
}

impl<R: Real> PackData<R> {
    /// Data for `pack` at its initial state (not yet evaluated); padding lanes never run.
    pub fn new(pack: &Pack<R>) -> Self {
        let n = pack.robots;
        Self {
            t: R::zero(),
            q: pack.q0.clone(),
            q_dot: pack.qd0.clone(),
            z: integrals(pack),
            z_estimates: estimates(pack),
            now: RhsOut::new(n),
            metrics: MetricAccumulator::new(pack.metrics),
            running: R::Mask::from_fn(|i| i < pack.lanes),
            status: vec![Status::Ok; R::LANES],
            steps: vec![0; R::LANES],
            stage_out: RhsOut::new(n),
            end_out: RhsOut::new(n),
            work: RhsWork::new(n),
            step: StepWork::new(n),
            plant: pack.plant.as_ref().map(|p| PlantData::new(pack, p)),
        }
    }

    /// The data of `pack` at its initial state, reusing this one's room where it fits.
    pub fn reset(&mut self, pack: &Pack<R>) {
        if self.q.len() != pack.robots {
            *self = PackData::new(pack);
            return;
        }
        self.t = R::zero();
        self.q.copy_from_slice(&pack.q0);
        self.q_dot.copy_from_slice(&pack.qd0);
        self.z = integrals(pack);
        self.z_estimates = estimates(pack);
        self.metrics = MetricAccumulator::new(pack.metrics);
        self.running = R::Mask::from_fn(|i| i < pack.lanes);
        self.status.fill(Status::Ok);
        self.steps.fill(0);
        self.plant = pack.plant.as_ref().map(|p| PlantData::new(pack, p));
    }

    /// Under the adaptive law in the exact mode: each estimate `z.x` projected onto
    /// `[0, payload_max]` (a step may overshoot a bound by its own increment; the evaluations
    /// read it projected already), and the largest estimate error, against the model's
    /// payload of 0, held for the running lanes' rows (`payload_est_final`). Nothing
    /// elsewhere.
    #[inline(always)]
    pub(super) fn commit_estimates(&mut self, pack: &Pack<R>) {
        if !self.z_estimates {
            return;
        }
        let mut worst = R::zero();
        for (z, gains) in self.z.iter_mut().zip(&pack.gains) {
            z.x = projected_estimate(gains, z.x);
            worst = worst.max(z.x);
        }
        self.metrics.payload_estimated(worst, self.running);
    }

    /// Stops the running lanes of `lanes` with `status`.
    #[inline(always)]
    pub(super) fn stop(&mut self, lanes: R::Mask, status: Status) {
        let lanes = lanes & self.running;
        if lanes.any() {
            for i in 0..R::LANES {
                if lanes.lane(i) {
                    self.status[i] = status;
                }
            }
            self.running &= !lanes;
        }
    }

    /// The rows of the pack's real lanes.
    pub fn rows(&self, pack: &Pack<R>) -> Vec<Metrics> {
        (0..pack.lanes)
            .map(|i| self.metrics.finish(i, self.steps[i], self.status[i]))
            .collect()
    }
}

/// The integrals at the start, `z(0) = 0` (MODEL.md 10.2): one per robot where the pack
/// integrates them, none elsewhere.
fn integrals<R: Real>(pack: &Pack<R>) -> Vec<Vec2<R>> {
    vec![Vec2::zeros(); if pack.integrates { pack.robots } else { 0 }]
}

/// Whether the pack's `z.x` are the adaptive law's estimates: its exact mode.
fn estimates<R: Real>(pack: &Pack<R>) -> bool {
    pack.integrates && pack.law == Law::Adaptive
}

/// The lanes where any robot's value is not finite. `x 0` is a zero for every finite `x` and
/// NaN for an infinity or a NaN, so one test of the sum of those stands for a test of each
/// value: the same lanes, without a comparison and a mask per value (the test per value was
/// 8 % of a computed-torque run).
#[inline(always)]
pub(super) fn not_finite<R: Real>(v: &[Vec2<R>]) -> R::Mask {
    let mut zeros = R::zero();
    for x in v {
        zeros = zeros + x.x * 0.0 + x.y * 0.0;
    }
    !zeros.is_finite()
}

/// The lanes where any joint speed exceeds `limit` (rad/s), or is not a number.
#[inline(always)]
pub(super) fn too_fast<R: Real>(v: &[Vec2<R>], limit: R) -> R::Mask {
    let mut bad = R::Mask::splat(false);
    for x in v {
        bad |= !(x.x.abs().le(limit) & x.y.abs().le(limit));
    }
    bad
}

/// What a trace observer sees at each metric sample of a one-network run.
pub struct Sample<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint angles (rad).
    pub q: &'a [Vec2<f64>],
    /// Joint velocities (rad/s).
    pub q_dot: &'a [Vec2<f64>],
    /// End effectors, torques and the desired point at `t`.
    pub out: &'a RhsOut<f64>,
    /// The adaptive law's payload estimate per robot (kg; the other laws leave it at 0 in the
    /// plant mode, empty in the exact mode).
    pub m_hat: &'a [f64],
}

impl From<&Sample<'_>> for crate::physics::trace::TracePoint {
    fn from(s: &Sample<'_>) -> Self {
        let v = |x: &Vec2<f64>| [x.x, x.y];
        crate::physics::trace::TracePoint::new(
            s.t,
            v(&s.out.p_des),
            s.q.iter().map(v).collect(),
            s.q_dot.iter().map(v).collect(),
            s.out.p.iter().map(v).collect(),
            s.out.tau.iter().map(v).collect(),
        )
        .with_estimate(s.m_hat.to_vec())
    }
}

/// Called at every metric sample a run takes.
pub trait Observer<R: Real> {
    /// The sample just taken (the lanes of `data.running` took it).
    fn sample(&mut self, data: &PackData<R>);
}

/// Observes nothing.
pub struct Unobserved;

impl<R: Real> Observer<R> for Unobserved {
    #[inline(always)]
    fn sample(&mut self, _: &PackData<R>) {}
}

/// A closure over each [`Sample`] of a one-network run.
pub struct Observe<'f>(pub &'f mut dyn FnMut(&Sample));

impl Observer<f64> for Observe<'_> {
    fn sample(&mut self, data: &PackData<f64>) {
        let exact: Vec<f64>;
        (self.0)(&Sample {
            t: data.t,
            q: &data.q,
            q_dot: &data.q_dot,
            out: &data.now,
            m_hat: match &data.plant {
                Some(p) => &p.m_hat[..],
                None if data.z_estimates => {
                    exact = data.z.iter().map(|z| z.x).collect();
                    &exact
                }
                None => &[],
            },
        });
    }
}

/// One control instant's measurements of every robot.
#[derive(Clone, Debug)]
pub(super) struct Measurement<R> {
    /// Measured angles (rad).
    pub(super) q: Vec<Vec2<R>>,
    /// Measured velocities (rad/s).
    pub(super) q_dot: Vec<Vec2<R>>,
    /// The estimated accelerations `a^` (rad/s^2).
    pub(super) a: Vec<Vec2<R>>,
}

/// Each robot's pose, its singular lanes and its chain rates at one state.
pub(super) type Kinematics<R> = (Pose<R>, ChainRates<R>, <R as Real>::Mask);

/// The controller's state in the plant mode: the held torques and the measurements the delay
/// still needs.
#[derive(Clone, Debug)]
pub struct PlantData<R: Real> {
    /// Commanded torque per robot, held until the next control instant (N m).
    pub tau_cmd: Vec<Vec2<R>>,
    /// Applied torque `sat(tau_cmd)` (N m).
    pub tau: Vec<Vec2<R>>,
    /// The last `d + 1` instants' measurements, instant `m` at `m % (d + 1)`.
    pub(super) history: Vec<Measurement<R>>,
    /// What the neighbours are seen at before `t = d Ts`: the initial state, `a^ = 0`.
    pub(super) initial: Measurement<R>,
    /// Control instants taken.
    pub(super) instants: u64,
    /// PID's integral of the measured network error per robot (rad s, MODEL.md 10.2).
    pub z: Vec<Vec2<R>>,
    /// The adaptive law's payload estimate per robot (kg, MODEL.md 10.3).
    pub m_hat: Vec<R>,
    /// Per robot, the pose (with its singular lanes) and chain rates of the last control
    /// instant, when `PlantPack::shares_kinematics`: the evaluation at the same state reads
    /// them (`plant::evaluate_now`).
    pub(super) kinematics: Vec<Kinematics<R>>,
}

impl<R: Real> PlantData<R> {
    /// Fresh controller state for `pack`'s plants.
    pub(super) fn new(pack: &Pack<R>, plant: &PlantPack<R>) -> Self {
        let n = pack.robots;
        let zeros = vec![Vec2::zeros(); n];
        let initial = Measurement {
            q: pack.q0.clone(),
            q_dot: pack.qd0.clone(),
            a: zeros.clone(),
        };
        PlantData {
            tau_cmd: zeros.clone(),
            tau: zeros.clone(),
            z: zeros,
            m_hat: vec![R::zero(); n],
            history: vec![initial.clone(); plant.delay + 1],
            initial,
            instants: 0,
            kinematics: Vec::with_capacity(if plant.shares_kinematics { n } else { 0 }),
        }
    }
}
