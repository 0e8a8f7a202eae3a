//! Several networks of one shape, one per lane of a [`Real`] type: the model the CPU engine
//! steps. With `R = f64` a pack is one network, and the engine over it is the reference.
//!
//! The networks of a pack share what changes the code path (robot count, law, integrator,
//! error wrapping); everything else (robot and trajectory parameters, gains, coupling
//! matrices, pulses, steps, metric settings, initial states) may differ from lane to lane.

use super::{Gains, Law, Method, MetricSettings, Network};
use crate::model::plant::Friction;
use crate::model::robot::dynamics::InertiaTerms;
use crate::model::robot::RobotParams;
use crate::model::trajectory::Trajectory;
use crate::real::{Real, Vec2};

/// `W`, `b`, `M = I - W` and `M^{-1}` of every lane, row-major `N x N` (dimensionless).
#[derive(Clone, Debug)]
pub struct LaneCoupling<R> {
    /// Robots `N`.
    pub n: usize,
    /// Reference weights `W`, entry `(i, j)` at `i * n + j`.
    pub w: Vec<R>,
    /// `M = I - W`.
    pub m: Vec<R>,
    /// `M^{-1}`.
    pub m_inv: Vec<R>,
    /// Weight of `q_des` in each reference (`N`).
    pub b: Vec<R>,
    /// `1 / M(i, i)` (`N`): the plant mode's sampled controller solves its own row with it at
    /// every instant, a division formed once instead.
    pub m_own_inv: Vec<R>,
}

impl<R: Real> LaneCoupling<R> {
    /// `M(i, j)`.
    #[inline(always)]
    pub fn m(&self, i: usize, j: usize) -> R {
        self.m[i * self.n + j]
    }
    /// Row `i` of `M`: a loop over a row reads it as a slice, without an index computed and
    /// checked per entry.
    #[inline(always)]
    pub fn m_row(&self, i: usize) -> &[R] {
        &self.m[i * self.n..(i + 1) * self.n]
    }
    /// Row `i` of `M^{-1}`, as [`Self::m_row`].
    #[inline(always)]
    pub fn m_inv_row(&self, i: usize) -> &[R] {
        &self.m_inv[i * self.n..(i + 1) * self.n]
    }
    /// `W(i, j)`.
    #[inline(always)]
    pub fn w(&self, i: usize, j: usize) -> R {
        self.w[i * self.n + j]
    }
}

/// A force pulse on one robot, lane by lane (MODEL.md 8): lanes without it have zero force
/// and start at infinity, so it is never on for them.
#[derive(Clone, Copy, Debug)]
pub struct Pulse<R> {
    /// The pushed robot (0-based), the same in every lane.
    pub robot: usize,
    /// Force `(Fx, Fy)` (N).
    pub force: Vec2<R>,
    /// On from `t0` (s).
    pub t0: R,
    /// Off from `t0 + duration` (s).
    pub t1: R,
}

/// The plants of a pack's lanes (MODEL.md 9), which share the control period and the delay.
#[derive(Clone, Debug)]
pub struct PlantPack<R: Real> {
    /// Each robot's true parameters.
    pub robots: Vec<RobotParams<R>>,
    /// Each robot's products of masses and lengths, formed once for the pack.
    pub inertia: Vec<InertiaTerms<R>>,
    /// Each robot's friction.
    pub friction: Vec<Friction<R>>,
    /// Each robot's actuator limit per joint (N m; `inf` for none).
    pub tau_max: Vec<Vec2<R>>,
    /// Each robot's true payload at `P` (kg), what the adaptive law's estimate is scored by.
    pub payload: Vec<R>,
    /// Control period `Ts = n dt` (s).
    pub ts: R,
    /// Control period in steps `n`, the same in every lane.
    pub control_steps: u64,
    /// Delay in control periods `d`, the same in every lane.
    pub delay: usize,
    /// Angle noise (rad).
    pub sigma_q: R,
    /// Velocity noise (rad/s).
    pub sigma_qd: R,
    /// Whether any lane has sensor noise.
    pub noisy: bool,
    /// Encoder resolution (rad; 0 for none).
    pub delta_q: R,
    /// Each lane's seed (the noise).
    pub seeds: Vec<u64>,
    /// Whether a control instant measures every robot's state exactly (no noise, no
    /// encoder) and the plants have the model's link lengths, in every lane: then the
    /// model's pose and chain rates at the instant are the plant's at the same state, and
    /// the evaluation after the instant takes them instead of computing them again.
    pub shares_kinematics: bool,
}

impl<R: Real> PlantPack<R> {
    fn new<'a>(net: &dyn Fn(usize) -> &'a Network, n: usize) -> Option<Self> {
        let plant = |i: usize| net(i).plant.as_deref();
        let first = plant(0)?;
        for i in 0..R::LANES {
            let p = plant(i).expect("a pack is all exact or all plant");
            assert!(
                p.control_steps == first.control_steps && p.delay == first.delay,
                "the plants of a pack share the control period and the delay"
            );
        }
        let p = |i: usize| plant(i).expect("checked above");
        let robots: Vec<RobotParams<R>> = (0..n)
            .map(|r| RobotParams::gather(|i| &p(i).robots[r]))
            .collect();
        Some(PlantPack {
            inertia: robots.iter().map(InertiaTerms::of).collect(),
            robots,
            friction: (0..n)
                .map(|r| Friction {
                    viscous: Vec2::from_fn(|i| p(i).friction[r].viscous),
                    coulomb: Vec2::from_fn(|i| p(i).friction[r].coulomb),
                    v_eps: R::from_fn(|i| p(i).friction[r].v_eps),
                })
                .collect(),
            tau_max: (0..n).map(|r| Vec2::from_fn(|i| p(i).tau_max[r])).collect(),
            payload: (0..n).map(|r| R::from_fn(|i| p(i).payload[r])).collect(),
            ts: R::from_fn(|i| p(i).control_steps as f64 * net(i).stepping.dt),
            control_steps: first.control_steps,
            delay: first.delay,
            sigma_q: R::from_fn(|i| p(i).sigma_q),
            sigma_qd: R::from_fn(|i| p(i).sigma_qd),
            noisy: (0..R::LANES).any(|i| p(i).sigma_q > 0.0 || p(i).sigma_qd > 0.0),
            delta_q: R::from_fn(|i| p(i).delta_q),
            seeds: (0..R::LANES).map(|i| p(i).seed).collect(),
            shares_kinematics: (0..R::LANES).all(|i| {
                let (p, model) = (p(i), &net(i).robot);
                p.sigma_q == 0.0
                    && p.sigma_qd == 0.0
                    && p.delta_q == 0.0
                    && p.robots.iter().all(|r| r.l == model.l)
            }),
        })
    }
}

/// Networks of one shape in the lanes of `R` (see the module docs).
#[derive(Clone, Debug)]
pub struct Pack<R: Real> {
    /// Networks in the pack (`<= R::LANES`); the lanes past them repeat lane 0 and are never
    /// reported.
    pub lanes: usize,
    /// Robots per network `N`.
    pub robots: usize,
    /// Control law.
    pub law: Law,
    /// Wrap errors into `(-pi, pi]`.
    pub wrap_errors: bool,
    /// Integrator.
    pub method: Method,
    /// The robot of each lane.
    pub robot: RobotParams<R>,
    /// The robot's products of masses and lengths, formed once for the pack.
    pub inertia: InertiaTerms<R>,
    /// The desired circle of each lane.
    pub trajectory: Trajectory<R>,
    /// The coupling of each lane.
    pub coupling: LaneCoupling<R>,
    /// Gains per robot.
    pub gains: Vec<Gains<R>>,
    /// Force pulses, grouped by robot in the order each network lists them.
    pub pulses: Vec<Pulse<R>>,
    /// Step (s); for `dopri5`, the initial and largest step.
    pub dt: R,
    /// Simulated time (s).
    pub duration: R,
    /// Length of the last fixed step (s), which ends on `duration`.
    pub last_dt: R,
    /// Fixed steps of each lane.
    pub steps: Vec<u64>,
    /// `dopri5` relative tolerance.
    pub rtol: R,
    /// `dopri5` absolute tolerance (rad, rad/s).
    pub atol: R,
    /// Metric thresholds and window.
    pub metrics: MetricSettings<R>,
    /// Initial joint angles per robot (rad).
    pub q0: Vec<Vec2<R>>,
    /// Initial joint velocities per robot (rad/s).
    pub qd0: Vec<Vec2<R>>,
    /// The lanes' plants, in the plant mode (MODEL.md 9).
    pub plant: Option<PlantPack<R>>,
    /// Whether the integrator carries a controller state `z` per robot, in the exact mode:
    /// `pid`'s integral (rad s), or in `z.x` the adaptive law's payload estimate (kg, `z.y`
    /// held at 0). In the plant mode the sampled controller holds them (MODEL.md 10.2, 10.3).
    pub integrates: bool,
    /// 1 in the lanes whose `Ki` (under `pid`) or `gamma` (under `adaptive`) is not 0
    /// anywhere, 0 elsewhere: where an embedded pair's error norm counts `z`
    /// (`integrate::error_norm`); elsewhere `z` stays 0.
    pub integral_weight: R,
}

impl<R: Real> Pack<R> {
    /// Packs `nets` (at most `R::LANES`, at least one), which must agree on robot count, law,
    /// integrator and error wrapping.
    pub fn new(nets: &[&Network]) -> Self {
        assert!(
            !nets.is_empty() && nets.len() <= R::LANES,
            "a pack holds 1..=LANES networks"
        );
        let first = nets[0];
        for net in nets {
            assert!(
                net.robots() == first.robots()
                    && net.law == first.law
                    && net.stepping.method == first.stepping.method
                    && net.wrap_errors == first.wrap_errors
                    && net.plant.is_some() == first.plant.is_some(),
                "the networks of a pack must share robot count, law, integrator, wrapping and mode"
            );
        }
        let net = |i: usize| nets.get(i).copied().unwrap_or(first);
        let n = first.robots();
        let matrix = |get: &dyn Fn(&Network, usize, usize) -> f64| -> Vec<R> {
            (0..n * n)
                .map(|k| R::from_fn(|i| get(net(i), k / n, k % n)))
                .collect()
        };
        let coupling = LaneCoupling {
            n,
            w: matrix(&|nw, i, j| nw.coupling.w[(i, j)]),
            m: matrix(&|nw, i, j| nw.coupling.m[(i, j)]),
            m_inv: matrix(&|nw, i, j| nw.coupling.m_inv[(i, j)]),
            b: (0..n)
                .map(|j| R::from_fn(|i| net(i).coupling.b[j]))
                .collect(),
            m_own_inv: (0..n)
                .map(|j| R::from_fn(|i| 1.0 / net(i).coupling.m[(j, j)]))
                .collect(),
        };
        let gains = (0..n)
            .map(|r| Gains {
                kp: Vec2::from_fn(|i| net(i).gains[r].kp),
                kd: Vec2::from_fn(|i| net(i).gains[r].kd),
                ki: Vec2::from_fn(|i| net(i).gains[r].ki),
                gamma: R::from_fn(|i| net(i).gains[r].gamma),
                payload_max: R::from_fn(|i| net(i).gains[r].payload_max),
            })
            .collect();
        let per_robot = |nw: &Network, r: usize| -> Vec<usize> {
            (0..nw.disturbances.len())
                .filter(|&k| nw.disturbances[k].robot == r)
                .collect()
        };
        let mut pulses = Vec::new();
        for r in 0..n {
            let slots = (0..R::LANES)
                .map(|i| per_robot(net(i), r).len())
                .max()
                .unwrap_or(0);
            for slot in 0..slots {
                let d = |i: usize| {
                    per_robot(net(i), r)
                        .get(slot)
                        .map(|&k| net(i).disturbances[k])
                };
                pulses.push(Pulse {
                    robot: r,
                    force: Vec2::from_fn(|i| d(i).map_or(Vec2::new(0.0, 0.0), |d| d.force)),
                    t0: R::from_fn(|i| d(i).map_or(f64::INFINITY, |d| d.t0)),
                    t1: R::from_fn(|i| d(i).map_or(f64::INFINITY, |d| d.t0 + d.duration)),
                });
            }
        }
        let robot = RobotParams::gather(|i| &net(i).robot);
        Pack {
            lanes: nets.len(),
            robots: n,
            law: first.law,
            wrap_errors: first.wrap_errors,
            method: first.stepping.method,
            robot,
            inertia: InertiaTerms::of(&robot),
            trajectory: Trajectory::gather(|i| &net(i).trajectory),
            coupling,
            gains,
            pulses,
            dt: R::from_fn(|i| net(i).stepping.dt),
            duration: R::from_fn(|i| net(i).stepping.duration),
            last_dt: R::from_fn(|i| {
                let st = &net(i).stepping;
                st.fixed_dt(st.fixed_steps() - 1)
            }),
            steps: (0..R::LANES)
                .map(|i| net(i).stepping.fixed_steps() as u64)
                .collect(),
            rtol: R::from_fn(|i| net(i).stepping.rtol),
            atol: R::from_fn(|i| net(i).stepping.atol),
            metrics: MetricSettings::gather(|i| &net(i).metrics),
            q0: (0..n).map(|r| Vec2::from_fn(|i| net(i).q0[r])).collect(),
            qd0: (0..n).map(|r| Vec2::from_fn(|i| net(i).qd0[r])).collect(),
            plant: PlantPack::new(&net, n),
            integrates: matches!(first.law, Law::Pid | Law::Adaptive) && first.plant.is_none(),
            integral_weight: R::from_fn(|i| {
                let any = net(i).gains.iter().any(|g| match first.law {
                    Law::Adaptive => g.gamma != 0.0,
                    _ => g.ki != Vec2::new(0.0, 0.0),
                });
                if any {
                    1.0
                } else {
                    0.0
                }
            }),
        }
    }
}
