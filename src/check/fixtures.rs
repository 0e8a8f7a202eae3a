//! Fixtures: random robots, states and networks, the paper's network, and the batches of
//! whole runs the checks and tests compare.

use super::harness::r32;
use super::tolerance::kappa;
use crate::engine::gpu::{ADAPTIVE_MIN_ATOL, ADAPTIVE_MIN_RTOL};
use crate::model::network::{Coupling, Scheme, Topology, TopologyKind};
use crate::model::path::{PathSpec, Shape};
use crate::model::robot::kinematics::inverse_kinematics_checked;
use crate::model::robot::RobotParams;
use crate::model::trajectory::{check_path, Trajectory};
use crate::model::{Disturbance, Gains, Law, Method, MetricSettings, Network, Stepping};
use crate::real::Vec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Random inputs.

/// A robot within +-10 % of Table I in every parameter.
pub(crate) fn random_robot(rng: &mut impl Rng) -> RobotParams {
    let mut r = RobotParams::default();
    let mut j = |x: &mut f64| *x *= rng.random_range(0.9..1.1);
    r.m.iter_mut().for_each(&mut j);
    r.l.iter_mut().for_each(&mut j);
    r.lc.iter_mut().for_each(&mut j);
    r.inertia.iter_mut().for_each(&mut j);
    r
}

/// Joint angles anywhere on the torus where the robot assembles with `kappa <= 10`.
pub(crate) fn random_q(rng: &mut impl Rng, robot: &RobotParams) -> Vec2<f64> {
    loop {
        let q = Vec2::new(
            rng.random_range(-PI..3.0 * PI),
            rng.random_range(-PI..3.0 * PI),
        );
        if kappa(robot, &q).is_some_and(|k| k <= 10.0) {
            return q;
        }
    }
}

/// A path of every shape in turn at random, near the paper's circle, once or twice round at
/// 3 to 4.5 s a lap: a new shape is a compile error here until it is drawn.
pub(crate) fn random_path(rng: &mut impl Rng) -> Trajectory {
    let shape = Shape::ALL[rng.random_range(0..Shape::ALL.len())];
    let r = rng.random_range(0.03..0.06);
    let center = Vec2::new(
        0.14 + rng.random_range(-0.01..0.01),
        0.21 + rng.random_range(-0.01..0.01),
    );
    let spec = match shape {
        Shape::Circle => PathSpec::Circle { radius: r },
        Shape::Ellipse => PathSpec::Ellipse {
            radius_x: r,
            radius_y: r * rng.random_range(0.4..1.2),
            angle: rng.random_range(-PI..PI),
        },
        Shape::Lemniscate => PathSpec::Lemniscate {
            width: 2.0 * r,
            height: r * rng.random_range(0.5..1.5),
        },
        Shape::Fourier => PathSpec::Fourier {
            harmonics: (1..=rng.random_range(1..=12))
                .map(|k| {
                    let a = if k == 1 { r } else { r / (2 * k) as f64 };
                    [(); 4].map(|_| a * rng.random_range(-1.0..1.0))
                })
                .collect(),
        },
        // A polygon round the centre: 3 to 20 points at increasing angles, radii within 40 %.
        Shape::Waypoints => {
            let n = rng.random_range(3..=20);
            let turn = rng.random_range(0.0..2.0 * PI);
            PathSpec::Waypoints {
                points: (0..n)
                    .map(|k| {
                        let a =
                            turn + 2.0 * PI * (k as f64 + rng.random_range(-0.2..0.2)) / n as f64;
                        let rk = r * rng.random_range(0.6..1.0);
                        [center.x + rk * a.cos(), center.y + rk * a.sin()]
                    })
                    .collect(),
            }
        }
    };
    // About the paper's speed per lap (4 s), so the runs stress the shapes, not the step.
    let laps = rng.random_range(1..=2) as f64;
    Trajectory::from_spec(&spec, center, laps * rng.random_range(3.0..4.5), laps)
        .expect("the drawn values are in range")
}

/// A topology of every kind in turn at random, with random parameters: a new kind is a
/// compile error here until it is drawn.
fn random_topology(rng: &mut impl Rng, n: usize) -> Topology {
    let kind = TopologyKind::ALL[rng.random_range(0..TopologyKind::ALL.len())];
    match kind {
        TopologyKind::Ring => Topology::Ring,
        TopologyKind::Path => Topology::Path,
        TopologyKind::Star => Topology::Star,
        TopologyKind::Complete => Topology::Complete,
        // An even k below n (none below 3 robots).
        TopologyKind::SmallWorld => Topology::SmallWorld {
            k: 2 * rng.random_range(0..=(n.saturating_sub(1) / 2).min(3)),
            p: rng.random_range(0.0..0.5),
            seed: rng.random(),
        },
        TopologyKind::Random => Topology::Random {
            p: rng.random_range(0.2..0.8),
            seed: rng.random(),
        },
        // A symmetric 0/1 matrix, as a user writes one.
        TopologyKind::Custom => {
            let mut a = nalgebra::DMatrix::zeros(n, n);
            for i in 0..n {
                for j in 0..i {
                    if rng.random_bool(0.5) {
                        a[(i, j)] = 1.0;
                        a[(j, i)] = 1.0;
                    }
                }
            }
            Topology::Custom(a)
        }
    }
}

/// Settings of [`random_network`].
#[derive(Clone, Copy, Debug)]
pub struct RandomNet {
    /// Robots per network, drawn from 1 up to this.
    pub max_robots: usize,
    /// Run length (s).
    pub duration: f64,
    /// Initial angles within this of `q_des(0)` (rad); states are near the path, as in sweeps.
    pub spread: f64,
    /// Draw every path shape ([`random_path`]); else the paper's circle.
    pub shapes: bool,
}

/// A random network: size, scheme, topology, coupling strength, law, per-robot gains, wrap,
/// pulses, method and step, all drawn; always a stable step for its law (computed_torque with
/// `dt <= 0.01`, pd_plus with `Kd <= 2`, `dt = 2e-3`) so that it runs to the end.
pub fn random_network(rng: &mut impl Rng, o: &RandomNet) -> Network {
    // A robot and a path it can follow all round (a few +-10 % robots cannot).
    let (robot, traj) = loop {
        let r = random_robot(rng);
        let traj = if o.shapes {
            random_path(rng)
        } else {
            Trajectory::default()
        };
        if check_path(&r, &traj).is_ok() {
            break (r, traj);
        }
    };
    let law = draw_law(rng);
    let n = rng.random_range(1..=o.max_robots);
    // The kernels take the adaptive law's exact-mode loop for up to MAX_LOOP_ROBOTS robots.
    let n = match law {
        Law::Adaptive => n.min(crate::engine::gpu::MAX_LOOP_ROBOTS),
        _ => n,
    };
    let scheme = [
        Scheme::None,
        Scheme::Laplacian,
        Scheme::Laplacian,
        Scheme::Cascade,
    ][rng.random_range(0..4)];
    let strength = rng.random_range(0.0..3.0);
    let coupling = Coupling::new(scheme, &random_topology(rng, n), strength, n)
        .expect("c >= 0 couplings invert");
    let shared = rng.random_bool(0.5);
    let draw_gains = |rng: &mut ChaCha8Rng| match law {
        Law::ComputedTorque | Law::Pid | Law::Adaptive => {
            let kp = rng.random_range(30.0..200.0);
            let kd = rng.random_range(8.0..30.0);
            Gains {
                kp: Vec2::new(kp, kp * rng.random_range(0.8..1.25)),
                kd: Vec2::new(kd, kd),
                // Within the Routh bound Ki < Kp Kd of each joint's cubic (MODEL.md 10.2).
                ki: match law {
                    Law::Pid => Vec2::new(kp * kd, kp * kd) * rng.random_range(0.05..0.5),
                    _ => Vec2::zeros(),
                },
                // Below the stiff start of MODEL.md 10.3's exact mode (gamma = 0.01).
                gamma: match law {
                    Law::Adaptive => rng.random_range(1e-4..3e-3) as f32 as f64,
                    _ => 0.0,
                },
                payload_max: match law {
                    Law::Adaptive => rng.random_range(0.1..0.5) as f32 as f64,
                    _ => 0.0,
                },
            }
        }
        Law::PdPlus => Gains {
            kp: Vec2::new(rng.random_range(2.0..20.0), rng.random_range(2.0..20.0)),
            kd: Vec2::new(rng.random_range(0.3..2.0), rng.random_range(0.3..2.0)),
            ki: Vec2::zeros(),
            gamma: 0.0,
            payload_max: 0.0,
        },
    };
    let mut r2 = ChaCha8Rng::seed_from_u64(rng.random());
    let g0 = draw_gains(&mut r2);
    let gains = (0..n)
        .map(|_| if shared { g0 } else { draw_gains(&mut r2) })
        .collect();
    let q_des0 =
        inverse_kinematics_checked(&robot, &traj.point(0.0).0).expect("the path was checked");
    let q0: Vec<Vec2<f64>> = (0..n)
        .map(|_| {
            q_des0
                + Vec2::new(
                    rng.random_range(-o.spread..o.spread),
                    rng.random_range(-o.spread..o.spread),
                )
        })
        .collect();
    let qd0 = (0..n)
        .map(|_| Vec2::new(rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)))
        .collect();
    let nd = rng.random_range(0..3);
    let disturbances = (0..nd)
        .map(|_| Disturbance {
            robot: rng.random_range(0..n),
            force: Vec2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0)),
            // On step edges half the time: the edge rule is what this exercises.
            t0: if rng.random_bool(0.5) {
                0.1 * rng.random_range(1..5) as f64
            } else {
                rng.random_range(0.0..o.duration)
            },
            duration: rng.random_range(0.05..0.3),
        })
        .collect();
    let (method, dt) = match law {
        Law::ComputedTorque | Law::Pid | Law::Adaptive => (
            [Method::Euler, Method::Ode3, Method::Rk4][rng.random_range(0..3)],
            [0.01, 0.005, 0.002][rng.random_range(0..3)],
        ),
        Law::PdPlus => ([Method::Ode3, Method::Rk4][rng.random_range(0..2)], 2e-3),
    };
    let method = if method == Method::Euler && dt > 0.002 {
        Method::Ode3
    } else {
        method
    };
    let mut metrics = MetricSettings::default();
    if rng.random_bool(0.2) {
        metrics.t_from = 0.1 * rng.random_range(0..3) as f64;
        metrics.t_to = metrics.t_from + 0.1 * rng.random_range(1..8) as f64;
    }
    Network {
        robot,
        trajectory: traj,
        coupling: std::sync::Arc::new(coupling),
        law,
        gains,
        wrap_errors: rng.random_bool(0.3),
        disturbances,
        stepping: Stepping {
            method,
            dt,
            duration: o.duration,
            rtol: 1e-8,
            atol: 1e-10,
        },
        metrics,
        q0,
        qd0,
        lambda2: None,
        plant: None,
    }
}

/// The paper's experiment (MODEL.md 5) with `method` and `dt`: four Table I robots, Table II
/// initial angles, laplacian ring `c = 1`, computed torque `Kp = 100`, `Kd = 20`, 4 s.
pub fn paper_network(method: Method, dt: f64) -> Network {
    let n = 4;
    let q0 = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(1.5 * PI, 1.2 * PI),
        Vec2::new(PI, PI),
        Vec2::new(PI / 4.0, PI / 4.0),
    ];
    Network {
        robot: RobotParams::default(),
        trajectory: Trajectory::default(),
        coupling: std::sync::Arc::new(
            Coupling::new(Scheme::Laplacian, &Topology::Ring, 1.0, n).expect("ring couples"),
        ),
        law: Law::ComputedTorque,
        gains: vec![
            Gains {
                kp: Vec2::new(100.0, 100.0),
                kd: Vec2::new(20.0, 20.0),
                ki: Vec2::zeros(),
                gamma: 0.0,
                payload_max: 0.0,
            };
            n
        ],
        wrap_errors: false,
        disturbances: vec![],
        stepping: Stepping {
            method,
            dt,
            duration: 4.0,
            rtol: 1e-8,
            atol: 1e-10,
        },
        metrics: MetricSettings::default(),
        q0,
        qd0: vec![Vec2::zeros(); n],
        lambda2: None,
        plant: None,
    }
}

/// A one-robot network around `robot`, for the per-robot kernels.
pub(super) fn single(robot: RobotParams) -> Network {
    let mut n = paper_network(Method::Rk4, 0.01);
    n.robot = robot;
    n.coupling = std::sync::Arc::new(Coupling::new(Scheme::None, &Topology::Ring, 0.0, 1).unwrap());
    n.gains.truncate(1);
    n.q0.truncate(1);
    n.qd0.truncate(1);
    n
}

/// A random network for the per-network kernels, states near the path, and its f32-rounded twin
/// that the CPU reference runs on.
pub(super) fn random_case(rng: &mut ChaCha8Rng) -> Network {
    let mut net = random_network(
        rng,
        // The per-stage kernels take the desired state as an input: the circle's, whose f32
        // error their bounds hold; the shapes are the `desired` check's and the whole runs'.
        &RandomNet {
            max_robots: 12,
            duration: 1.0,
            spread: 0.6,
            shapes: false,
        },
    );
    // Exactly the parameters the GPU sees.
    let r = &mut net.robot;
    for x in
        r.m.iter_mut()
            .chain(r.l.iter_mut())
            .chain(r.lc.iter_mut())
            .chain(r.inertia.iter_mut())
    {
        *x = *x as f32 as f64;
    }
    r.g = r.g as f32 as f64;
    for g in net.gains.iter_mut() {
        g.kp = r32(g.kp);
        g.kd = r32(g.kd);
    }
    // Pulse edges on multiples of 2^-10 s: then t0 + T is exact in f32 and f64 alike, and a
    // stage placed on an edge is on it for both engines (the CPU's 1e-9 s tolerance cannot
    // absorb an f32 rounding of the edge time; real runs never round it).
    for d in net.disturbances.iter_mut() {
        d.force = r32(d.force);
        d.t0 = (d.t0 * 1024.0).round() / 1024.0;
        d.duration = ((d.duration * 1024.0).round() / 1024.0).max(1.0 / 1024.0);
    }
    net
}

/// Random f32-representable angles (assemblable, away from singularities) and velocities in
/// (-5, 5) rad/s for every robot of `net`.
pub(super) fn random_state(
    rng: &mut ChaCha8Rng,
    net: &Network,
) -> (Vec<Vec2<f64>>, Vec<Vec2<f64>>) {
    let n = net.robots();
    let q = (0..n).map(|_| r32(random_q(rng, &net.robot))).collect();
    let qd = (0..n)
        .map(|_| {
            r32(Vec2::new(
                rng.random_range(-5.0..5.0),
                rng.random_range(-5.0..5.0),
            ))
        })
        .collect();
    (q, qd)
}

// ---------------------------------------------------------------------------------------------
// Whole runs.

/// Random `pid` integrals for the exact mode's networks that carry them (rad s, f32-exact),
/// zeros for the others: of the size a run's integrals reach (`|e|` of a tenth of a radian
/// over a second).
///
/// Under the adaptive law's exact mode, `z.x` is the payload estimate (kg): 0 (computed
/// torque's loop) or its bound a fifth of the time each, else within `[0, payload_max]`.
pub(super) fn random_integrals(rng: &mut ChaCha8Rng, net: &Network) -> Vec<Vec2<f64>> {
    let integrates = net.law == crate::model::Law::Pid && net.plant.is_none();
    let estimates = net.law == crate::model::Law::Adaptive && net.plant.is_none();
    (0..net.robots())
        .map(|i| {
            if estimates {
                let max = net.gains[i].payload_max;
                let m = match rng.random_range(0..5) {
                    0 => 0.0,
                    1 => max,
                    _ => rng.random_range(0.0..max),
                };
                Vec2::new(m as f32 as f64, 0.0)
            } else if integrates {
                r32(Vec2::new(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.1..0.1),
                ))
            } else {
                Vec2::zeros()
            }
        })
        .collect()
}

/// Rows of [`check_batch`] before the random networks.
pub(crate) const PAPER_ROWS: usize = 7;

/// `net` under the adaptive `method` at tolerances `rtol`, `atol` (f32-representable, as the
/// GPU sees them).
pub fn with_adaptive(mut net: Network, method: Method, rtol: f64, atol: f64) -> Network {
    net.stepping.method = method;
    net.stepping.rtol = rtol as f32 as f64;
    net.stepping.atol = atol as f32 as f64;
    net
}

/// `net` under `dopri5` at tolerances `rtol`, `atol` ([`with_adaptive`]).
pub fn with_dopri5(net: Network, rtol: f64, atol: f64) -> Network {
    with_adaptive(net, Method::Dopri5, rtol, atol)
}

/// The `k`-th adaptive method, round the adaptive ones of `Method::ALL`: the random networks
/// take each in turn, so that `syncsweep check` and the GPU tests cover a new one.
pub(super) fn adaptive_method(k: usize) -> Method {
    let adaptive: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| m.is_adaptive())
        .collect();
    adaptive[k % adaptive.len()]
}

/// How often the random networks have each law: computed torque (the paper's) most. Every law
/// has its weight here, so that `syncsweep check` and the GPU tests cover a new one.
fn law_weight(law: Law) -> f64 {
    match law {
        Law::ComputedTorque => 0.55,
        Law::PdPlus => 0.3,
        // The exact mode's integral, a state of the integrator (MODEL.md 10.2).
        Law::Pid => 0.15,
        // Its exact mode, the estimate a state of the integrator (MODEL.md 10.3); the plant
        // mode's sampled estimate is [`with_random_plant`]'s.
        Law::Adaptive => 0.1,
    }
}

/// A law drawn with the weights of [`law_weight`].
fn draw_law(rng: &mut impl Rng) -> Law {
    let total: f64 = Law::ALL.iter().map(|&l| law_weight(l)).sum();
    let mut u = rng.random_range(0.0..total);
    for law in Law::ALL {
        if u < law_weight(law) {
            return law;
        }
        u -= law_weight(law);
    }
    Law::ALL[Law::ALL.len() - 1]
}

/// The paper's network under `dopri5` made to give up at its first step: a stiff loop
/// (Kp = 1e6, Kd = 2e3, about 1000 rad/s) needs steps far below 4 ms, and a duration of
/// 4096 s puts the smallest step either engine takes (2^-20 of it) at 3.9 ms.
pub fn dopri5_giving_up() -> Network {
    let mut net = with_dopri5(paper_network(Method::Rk4, 0.01), 1e-5, 1e-7);
    for g in net.gains.iter_mut() {
        g.kp = Vec2::new(1e6, 1e6);
        g.kd = Vec2::new(2e3, 2e3);
    }
    net.stepping.duration = 4096.0;
    net
}

/// `net` under computed torque, on its own integrator, in the plant mode (MODEL.md 9) with every
/// quantity drawn: mass, COM and inertia factors with per-robot spreads, a payload, friction,
/// a torque limit half the time, a control period of 1 to 3 steps, a delay of 0 to 2 periods,
/// sensor noise half the time, one robot with its own limit, payload and friction half the
/// time; never an encoder, whose rounding would step the f32 and f64 states a whole
/// resolution apart (the cross-engine comparisons are encoder-free).
pub fn with_random_plant<R: Rng>(rng: &mut R, mut net: Network) -> Network {
    use crate::model::plant::{PlantSpec, RobotPlantSpec, Spread};
    // Computed torque, PID (MODEL.md 10.2) at a Ki below the Routh bound, or the adaptive law
    // (MODEL.md 10.3), a third of the time each.
    net.law = [Law::ComputedTorque, Law::Pid, Law::Adaptive][rng.random_range(0..3)];
    for g in net.gains.iter_mut() {
        g.ki = match net.law {
            Law::Pid => Vec2::new(g.kp.x * g.kd.x, g.kp.y * g.kd.y) * rng.random_range(0.05..0.5),
            _ => Vec2::zeros(),
        };
    }
    let spread = |rng: &mut R, lo: f64, hi: f64| Spread {
        nominal: rng.random_range(lo..hi),
        spread: rng.random_range(0.0..0.2),
    };
    let robot = RobotPlantSpec {
        mass_scale: std::array::from_fn(|_| spread(rng, 0.8, 1.2)),
        lc_scale: std::array::from_fn(|_| spread(rng, 0.9, 1.1)),
        inertia_scale: std::array::from_fn(|_| spread(rng, 0.8, 1.2)),
        payload: spread(rng, 0.0, 0.3),
        viscous: spread(rng, 0.0, 0.02),
        coulomb: spread(rng, 0.0, 0.01),
        ..RobotPlantSpec::default()
    };
    let mut spec = PlantSpec {
        forced: true,
        robot,
        ..PlantSpec::default()
    };
    if rng.random_bool(0.5) {
        spec.robot.tau_max = rng.random_range(0.3..2.0);
    }
    spec.control_steps = rng.random_range(1..=3);
    spec.delay = rng.random_range(0..=2);
    if rng.random_bool(0.5) {
        // Large enough to move a row by more than the tolerances when an engine draws other
        // numbers (a counter off by one is caught).
        spec.sigma_q = 1e-3;
        spec.sigma_qd = 1e-2;
    }
    spec.seed = rng.random();
    // Half the time one robot has a plant of its own (a `[[robot_plant]]` table): its own
    // limit, payload and friction over the network's.
    let mut robots = vec![spec.robot; net.robots()];
    if rng.random_bool(0.5) {
        let own = &mut robots[rng.random_range(0..net.robots())];
        own.tau_max = rng.random_range(0.3..2.0);
        own.payload = spread(rng, 0.0, 0.3);
        own.viscous = spread(rng, 0.0, 0.02);
    }
    net.plant = spec.plant_of(&net.robot, &robots).map(std::sync::Arc::new);
    // The adaptive law at gains where its estimate moves smoothly, each robot's bound above its
    // payload: where a bound binds, the f32 and f64 estimates leave it at instants apart and
    // the runs part by more than the drift bounds (the projection is tested on the CPU,
    // tests/adaptive.rs).
    let payloads = net.plant.as_ref().expect("forced").payload.clone();
    for (g, m_l) in net.gains.iter_mut().zip(payloads) {
        (g.gamma, g.payload_max) = match net.law {
            Law::Adaptive => (
                rng.random_range(0.0..0.02),
                m_l * rng.random_range(1.2..2.0) + 0.05,
            ),
            _ => (0.0, 0.0),
        };
    }
    net
}

/// A batch for whole-run comparisons: the paper's experiment (ode3 and rk4), a diverging
/// pd_plus at the paper's step (MODEL.md 4), an unassemblable robot (L5 = 0.6), the paper's
/// network under dopri5 at the GPU's tightest tolerances, at loose ones with a pulse whose edges
/// are breakpoints, and giving up; then `random` random networks of `duration` s, every third
/// under an adaptive method ([`adaptive_method`]) at tolerances drawn from the tightest to
/// loose ones (every other of them in the plant mode), every third in the plant mode on a
/// fixed step ([`with_random_plant`]).
pub fn check_batch(seed: u64, random: usize, duration: f64) -> Vec<Network> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut nets = vec![
        paper_network(Method::Ode3, 0.01),
        paper_network(Method::Rk4, 0.01),
    ];
    let mut pd = paper_network(Method::Ode3, 0.01);
    pd.law = Law::PdPlus;
    nets.push(pd);
    let mut sing = paper_network(Method::Rk4, 0.01);
    sing.robot.l[4] = 0.6;
    nets.push(sing);
    let tightest = (ADAPTIVE_MIN_RTOL, ADAPTIVE_MIN_ATOL);
    let mut short = paper_network(Method::Rk4, 0.01);
    short.stepping.duration = duration.max(0.5);
    nets.push(with_dopri5(short.clone(), tightest.0, tightest.1));
    let mut pushed = with_dopri5(short, 1e-3, 1e-5);
    pushed.disturbances.push(Disturbance {
        robot: 1,
        force: Vec2::new(2.0, -1.0),
        t0: 0.123,
        duration: 0.2,
    });
    nets.push(pushed);
    nets.push(dopri5_giving_up());
    let o = RandomNet {
        max_robots: 16,
        duration,
        spread: 0.5,
        shapes: true,
    };
    for k in 0..random {
        let net = random_network(&mut rng, &o);
        nets.push(if k % 3 == 2 {
            let (rtol, atol) = [tightest, (1e-4, 1e-6), (1e-3, 1e-5)][rng.random_range(0..3)];
            // Every adaptive method, and each both in the plant mode and out of it.
            let method = adaptive_method(k / 6);
            // Not wrapped: a loop chattering on the +-pi switch is ill-posed under an adaptive
            // step.
            let mut net = with_adaptive(net, method, rtol, atol);
            net.wrap_errors = false;
            net.metrics.t_from = 0.0;
            net.metrics.t_to = f64::INFINITY;
            // Every other one in the plant mode (control instants as breakpoints), at the
            // tightest tolerances: a sampled loop with a delay at loose ones is too sensitive
            // to the step sequence for f32 and f64 rows to be held to one bound.
            if k % 6 == 5 {
                net =
                    with_random_plant(&mut rng, with_adaptive(net, method, tightest.0, tightest.1));
            }
            net
        } else if k % 3 == 1 {
            let mut net = net;
            if net.stepping.method.is_adaptive() {
                net.stepping.method = Method::Rk4;
            }
            with_random_plant(&mut rng, net)
        } else {
            net
        });
    }
    nets
}
