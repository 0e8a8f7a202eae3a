//! From one row's parameter values to a validated [`Network`].

use super::cache::CouplingEntry;
use super::spec::Key;
use super::value::Value;
use super::Sweep;
use crate::model::network::{CouplingError, Scheme, Topology, TopologyKind};
use crate::model::path::{PathSpec, Shape};
use crate::model::plant::{Plant, PlantSpec, RobotPlantSpec, Spread};
use crate::model::robot::RobotParams;
use crate::model::trajectory::Trajectory;
use crate::model::{Disturbance, Gains, Law, Method, MetricSettings, Network, Stepping};
use crate::real::Vec2;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Table II: the paper's initial joint angles of its four robots (rad).
pub(crate) const PAPER_Q0: [[f64; 2]; 4] = [
    [0.0, 0.0],
    [1.5 * PI, 1.2 * PI],
    [PI, PI],
    [PI / 4.0, PI / 4.0],
];

/// A problem with one key of a row (or a whole section): the key, and what is wrong with its
/// value in this row and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct BuildError {
    /// The key (dotted), or the section.
    pub key: String,
    /// What is wrong and what was expected.
    pub msg: String,
}

struct Row<'a> {
    sweep: &'a Sweep,
    vals: &'a [Value],
}

impl Row<'_> {
    fn get(&self, key: Key) -> &Value {
        &self.vals[self
            .sweep
            .key_index(key)
            .unwrap_or_else(|| panic!("no parameter {}", key.name()))]
    }
    /// Whether the sweep has `key`: a `[[table]]`'s keys exist only for the tables the file has.
    fn has(&self, key: Key) -> bool {
        self.sweep.key_index(key).is_some()
    }
    fn num(&self, key: Key) -> f64 {
        self.get(key)
            .as_f64()
            .unwrap_or_else(|| panic!("{} is not numeric", key.name()))
    }
    fn opt(&self, key: Key) -> Option<f64> {
        self.get(key).as_f64()
    }
    fn int(&self, key: Key) -> i64 {
        match self.get(key) {
            Value::Int(i) => *i,
            v => panic!("{} = {v} is not an integer", key.name()),
        }
    }
    fn str(&self, key: Key) -> &str {
        match self.get(key) {
            Value::Str(s) => s,
            v => panic!("{} = {v} is not a name", key.name()),
        }
    }
    fn flag(&self, key: Key) -> bool {
        matches!(self.get(key), Value::Bool(true))
    }
    fn matrix(&self, key: Key) -> Option<&Vec<Vec<f64>>> {
        match self.get(key) {
            Value::Matrix(m) => Some(m),
            _ => None,
        }
    }
}

fn e(key: Key, msg: impl Into<String>) -> BuildError {
    BuildError {
        key: key.name().into_owned(),
        msg: msg.into(),
    }
}

/// A problem with a whole section (`robot`, `trajectory`) rather than one of its keys.
fn e_section(section: &str, msg: impl Into<String>) -> BuildError {
    BuildError {
        key: section.to_string(),
        msg: msg.into(),
    }
}

/// Builds and validates the network of one row.
///
/// The parts are built in a fixed order (robot, circle, coupling, gains, stepping, metrics,
/// disturbances, initial conditions): a row with several problems reports the first of them.
pub fn network(sweep: &Sweep, vals: &[Value]) -> Result<Network, BuildError> {
    let r = Row { sweep, vals };
    let robot = robot(&r)?;
    let trajectory = trajectory(&r, &robot)?;
    let n = r.int(Key::NETWORK_ROBOTS) as usize;
    let (coupling, lambda2) = coupling(&r, n)?;
    let law = Law::parse(r.str(Key::CONTROL_LAW)).expect("checked by the catalogue");
    let gains = gains(&r, n)?;
    let stepping = stepping(&r)?;
    let metrics = metrics(&r, &stepping)?;
    let disturbances = disturbances(&r, n)?;
    // Initial angles that cannot be assembled are not an input error: the row runs and
    // reports `singular`.
    let (q0, qd0) = initial_conditions(&r, n)?;
    let plant = plant(&r, &robot, n, law)?;
    Ok(Network {
        robot,
        trajectory,
        coupling,
        law,
        gains,
        wrap_errors: r.flag(Key::CONTROL_WRAP_ERRORS),
        disturbances,
        stepping,
        metrics,
        q0,
        qd0,
        lambda2,
        plant,
    })
}

/// The mechanism: masses, lengths, centres of mass, inertias and gravity.
fn robot(r: &Row) -> Result<RobotParams, BuildError> {
    let robot = RobotParams {
        m: [
            r.num(Key::ROBOT_M1),
            r.num(Key::ROBOT_M2),
            r.num(Key::ROBOT_M3),
            r.num(Key::ROBOT_M4),
        ],
        l: [
            r.num(Key::ROBOT_L1),
            r.num(Key::ROBOT_L2),
            r.num(Key::ROBOT_L3),
            r.num(Key::ROBOT_L4),
            r.num(Key::ROBOT_L5),
        ],
        lc: [
            r.num(Key::ROBOT_LC1),
            r.num(Key::ROBOT_LC2),
            r.num(Key::ROBOT_LC3),
            r.num(Key::ROBOT_LC4),
        ],
        inertia: [
            r.num(Key::ROBOT_I1),
            r.num(Key::ROBOT_I2),
            r.num(Key::ROBOT_I3),
            r.num(Key::ROBOT_I4),
        ],
        g: r.num(Key::ROBOT_G),
    };
    robot
        .validate()
        .map_err(|e| e_section("robot", e.to_string()))?;
    Ok(robot)
}

/// The desired path, which `robot` must follow all round (MODEL.md 10.1).
fn trajectory(r: &Row, robot: &RobotParams) -> Result<Trajectory, BuildError> {
    let shape = Shape::parse(r.str(Key::TRAJECTORY_SHAPE)).expect("checked by the catalogue");
    let radius = r.num(Key::TRAJECTORY_RADIUS);
    let or = |key: Key, default: f64| r.opt(key).unwrap_or(default);
    // Each key the shape reads, so that an error names the one the user typed.
    let (spec, keys): (PathSpec, &[Key]) = match shape {
        Shape::Circle => (PathSpec::Circle { radius }, &[Key::TRAJECTORY_RADIUS]),
        Shape::Ellipse => (
            PathSpec::Ellipse {
                radius_x: or(Key::TRAJECTORY_RADIUS_X, radius),
                radius_y: or(Key::TRAJECTORY_RADIUS_Y, radius),
                angle: r.num(Key::TRAJECTORY_ANGLE),
            },
            &[
                Key::TRAJECTORY_RADIUS_X,
                Key::TRAJECTORY_RADIUS_Y,
                Key::TRAJECTORY_ANGLE,
            ],
        ),
        Shape::Lemniscate => (
            PathSpec::Lemniscate {
                width: or(Key::TRAJECTORY_WIDTH, 2.0 * radius),
                height: or(Key::TRAJECTORY_HEIGHT, radius),
            },
            &[Key::TRAJECTORY_WIDTH, Key::TRAJECTORY_HEIGHT],
        ),
        Shape::Fourier => (fourier(r)?, &[Key::TRAJECTORY_HARMONICS]),
        Shape::Waypoints => (waypoints(r)?, &[Key::TRAJECTORY_POINTS]),
    };
    let center = Vec2::new(
        r.num(Key::TRAJECTORY_CENTER_X),
        r.num(Key::TRAJECTORY_CENTER_Y),
    );
    let laps = r.int(Key::TRAJECTORY_LAPS) as f64;
    let trajectory = Trajectory::from_spec(&spec, center, r.num(Key::TRAJECTORY_T_FINAL), laps)
        .map_err(|err| {
            let key = keys
                .iter()
                .find(|k| k.name().strip_prefix("trajectory.") == err.param);
            match key {
                Some(k) => e(*k, err.to_string()),
                None => e_section("trajectory", err.to_string()),
            }
        })?;
    // The whole path must be followable in the chosen assembly mode, away from singularities.
    r.sweep.cache.reach(robot, &trajectory).map_err(|err| {
        e_section(
            "trajectory",
            format!(
                "{} = \"{}\": {err}",
                Key::TRAJECTORY_SHAPE.name(),
                shape.name()
            ),
        )
    })?;
    Ok(trajectory)
}

/// `trajectory.harmonics` of a `fourier` path: rows of 4 numbers.
fn fourier(r: &Row) -> Result<PathSpec, BuildError> {
    let key = Key::TRAJECTORY_HARMONICS;
    let m = r.matrix(key).ok_or_else(|| {
        e(
            key,
            "shape = \"fourier\" needs trajectory.harmonics = [[a_x, b_x, a_y, b_y], ...] (m), \
             one row per harmonic 1, 2, ...; [[0.053, 0.0, 0.0, 0.053]] is the paper's circle",
        )
    })?;
    let harmonics = m
        .iter()
        .enumerate()
        .map(|(k, row)| {
            <[f64; 4]>::try_from(row.as_slice()).map_err(|_| {
                e(
                    key,
                    format!(
                        "row {} has {} numbers; each row is [a_x, b_x, a_y, b_y] (m)",
                        k + 1,
                        row.len()
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PathSpec::Fourier { harmonics })
}

/// `trajectory.points` of a `waypoints` path: rows of 2 numbers.
fn waypoints(r: &Row) -> Result<PathSpec, BuildError> {
    let key = Key::TRAJECTORY_POINTS;
    let m = r.matrix(key).ok_or_else(|| {
        e(
            key,
            "shape = \"waypoints\" needs trajectory.points = [[x, y], ...] (m, where the path \
             passes), 3 to 256 points in the order it visits them; [[0.19, 0.21], [0.14, 0.25], \
             [0.09, 0.21], [0.14, 0.17]] is near the paper's circle",
        )
    })?;
    let points = m
        .iter()
        .enumerate()
        .map(|(k, row)| {
            <[f64; 2]>::try_from(row.as_slice()).map_err(|_| {
                e(
                    key,
                    format!(
                        "row {} has {} numbers; each row is a point [x, y] (m)",
                        k + 1,
                        row.len()
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PathSpec::Waypoints { points })
}

/// The coupling of `n` robots and the algebraic connectivity of its graph.
fn coupling(r: &Row, n: usize) -> Result<CouplingEntry, BuildError> {
    let scheme = Scheme::parse(r.str(Key::NETWORK_SCHEME)).expect("checked by the catalogue");
    let topology = topology(r, n)?;
    let c = r.num(Key::NETWORK_COUPLING);
    r.sweep
        .cache
        .coupling(scheme, &topology, c, n)
        .map_err(|err| {
            let key = match err {
                CouplingError::Singular { .. } => Key::NETWORK_COUPLING,
                CouplingError::Topology(_) => Key::NETWORK_TOPOLOGY,
            };
            e(key, err.to_string())
        })
}

/// The graph of `n` robots.
fn topology(r: &Row, n: usize) -> Result<Topology, BuildError> {
    let name = r.str(Key::NETWORK_TOPOLOGY);
    let kind = TopologyKind::parse(name)
        .unwrap_or_else(|| unreachable!("topology {name} passed the catalogue"));
    Ok(match kind {
        TopologyKind::Ring => Topology::Ring,
        TopologyKind::Path => Topology::Path,
        TopologyKind::Star => Topology::Star,
        TopologyKind::Complete => Topology::Complete,
        TopologyKind::SmallWorld => Topology::SmallWorld {
            k: r.int(Key::NETWORK_K) as usize,
            p: r.num(Key::NETWORK_P),
            seed: r.int(Key::NETWORK_GRAPH_SEED) as u64,
        },
        TopologyKind::Random => Topology::Random {
            p: r.num(Key::NETWORK_P),
            seed: r.int(Key::NETWORK_GRAPH_SEED) as u64,
        },
        TopologyKind::Custom => Topology::Custom(adjacency(r, n)?),
    })
}

/// `network.adjacency` of a custom topology: `n x n`.
fn adjacency(r: &Row, n: usize) -> Result<DMatrix<f64>, BuildError> {
    let m = r.matrix(Key::NETWORK_ADJACENCY).ok_or_else(|| {
        e(
            Key::NETWORK_ADJACENCY,
            "topology = \"custom\" needs network.adjacency = [[...], ...] (N x N)",
        )
    })?;
    if m.len() != n || m.iter().any(|row| row.len() != n) {
        return Err(e(
            Key::NETWORK_ADJACENCY,
            format!(
                "expected a {n} x {n} matrix for network.robots = {n}, got {} rows",
                m.len()
            ),
        ));
    }
    Ok(DMatrix::from_fn(n, n, |i, j| m[i][j]))
}

/// The gains of each of `n` robots: the shared ones (per joint where given), then each
/// `[[robot_gains]]` table's, in file order.
fn gains(r: &Row, n: usize) -> Result<Vec<Gains>, BuildError> {
    let (kp, kd, ki) = (
        r.num(Key::CONTROL_KP),
        r.num(Key::CONTROL_KD),
        r.num(Key::CONTROL_KI),
    );
    let shared = Gains {
        kp: Vec2::new(
            r.opt(Key::CONTROL_KP1).unwrap_or(kp),
            r.opt(Key::CONTROL_KP2).unwrap_or(kp),
        ),
        kd: Vec2::new(
            r.opt(Key::CONTROL_KD1).unwrap_or(kd),
            r.opt(Key::CONTROL_KD2).unwrap_or(kd),
        ),
        ki: Vec2::new(
            r.opt(Key::CONTROL_KI1).unwrap_or(ki),
            r.opt(Key::CONTROL_KI2).unwrap_or(ki),
        ),
        gamma: r.num(Key::CONTROL_GAMMA),
        payload_max: r.num(Key::CONTROL_PAYLOAD_MAX),
    };
    let mut gains = vec![shared; n];
    for &k in &r.sweep.gains_robots {
        let who = robot_of(r, Key::robot_gains_robot(k), n)?;
        let g = &mut gains[who];
        if let Some(x) = r.opt(Key::robot_gains_kp(k)) {
            g.kp = Vec2::new(x, x);
        }
        if let Some(x) = r.opt(Key::robot_gains_kd(k)) {
            g.kd = Vec2::new(x, x);
        }
        if let Some(x) = r.opt(Key::robot_gains_ki(k)) {
            g.ki = Vec2::new(x, x);
        }
    }
    Ok(gains)
}

/// The 0-based robot that the 1-based `key` names, which must be one of `n`.
fn robot_of(r: &Row, key: Key, n: usize) -> Result<usize, BuildError> {
    let who = r.int(key) as usize;
    if who > n {
        return Err(e(
            key,
            format!("robot {who} does not exist in a network of {n} robots"),
        ));
    }
    Ok(who - 1)
}

/// The integrator, its step and tolerances, and how long it runs.
fn stepping(r: &Row) -> Result<Stepping, BuildError> {
    let method = Method::parse(r.str(Key::INTEGRATOR_METHOD)).expect("checked by the catalogue");
    let stepping = Stepping {
        method,
        dt: r.num(Key::INTEGRATOR_DT),
        duration: r.num(Key::INTEGRATOR_DURATION),
        rtol: r.num(Key::INTEGRATOR_RTOL),
        atol: r.num(Key::INTEGRATOR_ATOL),
    };
    if stepping.duration < stepping.dt {
        return Err(e(
            Key::INTEGRATOR_DURATION,
            format!(
                "expected a duration >= dt = {} s, got {} s",
                stepping.dt, stepping.duration
            ),
        ));
    }
    if stepping.fixed_steps() > 1 << 32 {
        return Err(e(
            Key::INTEGRATOR_DT,
            "more than 2^32 steps: choose a larger dt or a shorter duration",
        ));
    }
    Ok(stepping)
}

/// The plant of MODEL.md 9, where the row has one: `None` is the exact mode.
fn plant(
    r: &Row,
    model: &RobotParams,
    n: usize,
    law: Law,
) -> Result<Option<std::sync::Arc<Plant>>, BuildError> {
    let spread = |nominal: Key, spread: Key| Spread {
        nominal: r.num(nominal),
        spread: r.num(spread),
    };
    // A link's own factor where the row gives one, else the factor of every link.
    let per_link = |links: [Key; 4], all: Key, spread: Key| {
        links.map(|k| Spread {
            nominal: r.opt(k).unwrap_or(r.num(all)),
            spread: r.num(spread),
        })
    };
    let mode = r.str(Key::PLANT_MODE);
    let network_robot = RobotPlantSpec {
        mass_scale: per_link(
            [
                Key::PLANT_MASS_SCALE1,
                Key::PLANT_MASS_SCALE2,
                Key::PLANT_MASS_SCALE3,
                Key::PLANT_MASS_SCALE4,
            ],
            Key::PLANT_MASS_SCALE,
            Key::PLANT_MASS_SPREAD,
        ),
        lc_scale: per_link(
            [
                Key::PLANT_LC_SCALE1,
                Key::PLANT_LC_SCALE2,
                Key::PLANT_LC_SCALE3,
                Key::PLANT_LC_SCALE4,
            ],
            Key::PLANT_LC_SCALE,
            Key::PLANT_LC_SPREAD,
        ),
        inertia_scale: per_link(
            [
                Key::PLANT_INERTIA_SCALE1,
                Key::PLANT_INERTIA_SCALE2,
                Key::PLANT_INERTIA_SCALE3,
                Key::PLANT_INERTIA_SCALE4,
            ],
            Key::PLANT_INERTIA_SCALE,
            Key::PLANT_INERTIA_SPREAD,
        ),
        payload: spread(Key::PLANT_PAYLOAD, Key::PLANT_PAYLOAD_SPREAD),
        viscous: spread(Key::PLANT_VISCOUS, Key::PLANT_VISCOUS_SPREAD),
        coulomb: spread(Key::PLANT_COULOMB, Key::PLANT_COULOMB_SPREAD),
        v_eps: r.num(Key::PLANT_V_EPS),
        tau_max: r.num(Key::ACTUATOR_TAU_MAX),
    };
    let spec = PlantSpec {
        forced: mode == "plant" || (mode == "auto" && law.auto_plant_mode()),
        robot: network_robot,
        control_steps: r.int(Key::CONTROL_SAMPLE_STEPS) as u64,
        sigma_q: r.num(Key::SENSING_SIGMA_Q),
        sigma_qd: r.num(Key::SENSING_SIGMA_QD),
        delta_q: r.num(Key::SENSING_ENCODER),
        delay: r.int(Key::SENSING_DELAY) as usize,
        seed: r.int(Key::PLANT_SEED) as u64,
    };
    let robots = robot_plants(r, network_robot, n)?;
    let neutral = spec.loop_neutral() && robots.iter().all(RobotPlantSpec::neutral);
    if mode == "exact" && !neutral {
        return Err(e(
            Key::PLANT_MODE,
            "\"exact\" asks for the controller's model as the plant, but a [plant], [actuator], \
             [sensing] or [[robot_plant]] value (or control.sample_steps) is not neutral; use \
             \"auto\" or \"plant\"",
        ));
    }
    let Some(plant) = spec.plant_of(model, &robots) else {
        return Ok(None);
    };
    if !law.has_plant_controller() {
        return Err(e(
            Key::CONTROL_LAW,
            format!(
                "the plant mode (MODEL.md 9) is defined for computed_torque and pid, got {}; \
                 set plant.mode = \"exact\" and leave [plant], [actuator], [sensing] neutral, \
                 or use computed_torque",
                law.name()
            ),
        ));
    }
    Ok(Some(std::sync::Arc::new(plant)))
}

/// Each of `n` robots' plant: `network` (the `[plant]` and `actuator.tau_max` values), with
/// each `[[robot_plant]]` table's keys over its robot's, in file order. A robot's own value
/// wins over the network's, a link's own factor over every link's: robot `k`'s link `j` mass
/// factor is its `mass_scaleJ`, else its `mass_scale`, else `plant.mass_scaleJ`, else
/// `plant.mass_scale`.
fn robot_plants(
    r: &Row,
    network: RobotPlantSpec,
    n: usize,
) -> Result<Vec<RobotPlantSpec>, BuildError> {
    let mut robots = vec![network; n];
    for &k in &r.sweep.plant_robots {
        let who = robot_of(r, Key::robot_plant_robot(k), n)?;
        let s = &mut robots[who];
        let set = |x: &mut f64, key: Key| {
            if let Some(v) = r.opt(key) {
                *x = v;
            }
        };
        type Links = (fn(usize) -> Key, [fn(usize) -> Key; 4], fn(usize) -> Key);
        let factors: [(&mut [Spread; 4], Links); 3] = [
            (
                &mut s.mass_scale,
                (
                    Key::robot_plant_mass_scale,
                    [
                        Key::robot_plant_mass_scale1,
                        Key::robot_plant_mass_scale2,
                        Key::robot_plant_mass_scale3,
                        Key::robot_plant_mass_scale4,
                    ],
                    Key::robot_plant_mass_spread,
                ),
            ),
            (
                &mut s.lc_scale,
                (
                    Key::robot_plant_lc_scale,
                    [
                        Key::robot_plant_lc_scale1,
                        Key::robot_plant_lc_scale2,
                        Key::robot_plant_lc_scale3,
                        Key::robot_plant_lc_scale4,
                    ],
                    Key::robot_plant_lc_spread,
                ),
            ),
            (
                &mut s.inertia_scale,
                (
                    Key::robot_plant_inertia_scale,
                    [
                        Key::robot_plant_inertia_scale1,
                        Key::robot_plant_inertia_scale2,
                        Key::robot_plant_inertia_scale3,
                        Key::robot_plant_inertia_scale4,
                    ],
                    Key::robot_plant_inertia_spread,
                ),
            ),
        ];
        for (links, (all, each, spread)) in factors {
            for (j, link) in links.iter_mut().enumerate() {
                set(&mut link.nominal, all(k));
                set(&mut link.nominal, each[j](k));
                set(&mut link.spread, spread(k));
            }
        }
        for (x, nominal, spread) in [
            (
                &mut s.payload,
                Key::robot_plant_payload(k),
                Key::robot_plant_payload_spread(k),
            ),
            (
                &mut s.viscous,
                Key::robot_plant_viscous(k),
                Key::robot_plant_viscous_spread(k),
            ),
            (
                &mut s.coulomb,
                Key::robot_plant_coulomb(k),
                Key::robot_plant_coulomb_spread(k),
            ),
        ] {
            set(&mut x.nominal, nominal);
            set(&mut x.spread, spread);
        }
        set(&mut s.v_eps, Key::robot_plant_v_eps(k));
        set(&mut s.tau_max, Key::robot_plant_tau_max(k));
    }
    Ok(robots)
}

/// The thresholds and the window of the metrics, which must start within the run.
fn metrics(r: &Row, stepping: &Stepping) -> Result<MetricSettings, BuildError> {
    let metrics = MetricSettings {
        eps_sync: r.num(Key::METRICS_EPS_SYNC),
        eps_track: r.num(Key::METRICS_EPS_TRACK),
        t_from: r.num(Key::METRICS_T_FROM),
        t_to: r.num(Key::METRICS_T_TO),
        speed_limit: r.num(Key::METRICS_SPEED_LIMIT),
        singular_tol: r.num(Key::METRICS_SINGULAR_TOL),
    };
    if metrics.t_from > metrics.t_to {
        return Err(e(
            Key::METRICS_T_FROM,
            format!(
                "the window is reversed: t_from = {} > t_to = {}",
                metrics.t_from, metrics.t_to
            ),
        ));
    }
    if metrics.t_from > stepping.duration {
        return Err(e(
            Key::METRICS_T_FROM,
            format!(
                "the window starts at {} s, after the run ends ({} s)",
                metrics.t_from, stepping.duration
            ),
        ));
    }
    Ok(metrics)
}

/// The pushes of the `[[disturbance]]` tables, in file order.
fn disturbances(r: &Row, n: usize) -> Result<Vec<Disturbance>, BuildError> {
    let mut disturbances = Vec::new();
    let mut k = 1;
    while r.has(Key::disturbance_robot(k)) {
        disturbances.push(Disturbance {
            robot: robot_of(r, Key::disturbance_robot(k), n)?,
            force: Vec2::new(r.num(Key::disturbance_fx(k)), r.num(Key::disturbance_fy(k))),
            t0: r.num(Key::disturbance_t0(k)),
            duration: r.num(Key::disturbance_duration(k)),
        });
        k += 1;
    }
    Ok(disturbances)
}

/// Initial joint angles (rad) and velocities (rad/s), one pair per robot.
type Ics = (Vec<Vec2<f64>>, Vec<Vec2<f64>>);

fn initial_conditions(r: &Row, n: usize) -> Result<Ics, BuildError> {
    match r.str(Key::INITIAL_KIND) {
        "paper" => paper_initial(n),
        "random" => random_initial(r, n),
        "explicit" => explicit_initial(r, n),
        other => unreachable!("initial kind {other} passed the catalogue"),
    }
}

/// Table II, at rest: only for the paper's four robots.
fn paper_initial(n: usize) -> Result<Ics, BuildError> {
    if n != 4 {
        return Err(e(Key::INITIAL_KIND,
            format!("\"paper\" initial conditions (Table II) are for 4 robots, but network.robots = {n}; use kind = \"random\" or \"explicit\""),
        ));
    }
    Ok((
        PAPER_Q0.iter().map(|q| Vec2::new(q[0], q[1])).collect(),
        vec![Vec2::zeros(); n],
    ))
}

/// Angles and velocities drawn uniformly from their boxes, from the row's own stream.
fn random_initial(r: &Row, n: usize) -> Result<Ics, BuildError> {
    let (lo, hi) = (r.num(Key::INITIAL_Q_MIN), r.num(Key::INITIAL_Q_MAX));
    let (vlo, vhi) = (r.num(Key::INITIAL_QD_MIN), r.num(Key::INITIAL_QD_MAX));
    if lo > hi {
        return Err(e(
            Key::INITIAL_Q_MIN,
            format!("the box is reversed: q_min = {lo} > q_max = {hi}"),
        ));
    }
    if vlo > vhi {
        return Err(e(
            Key::INITIAL_QD_MIN,
            format!("the box is reversed: qd_min = {vlo} > qd_max = {vhi}"),
        ));
    }
    let seed = r.int(Key::INITIAL_SEED) as u64;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut draw = |a: f64, b: f64| {
        if a == b {
            a
        } else {
            a + (b - a) * rng.random::<f64>()
        }
    };
    // All angles first, then all velocities: the order of the draws fixes the values.
    let q: Vec<_> = (0..n)
        .map(|_| Vec2::new(draw(lo, hi), draw(lo, hi)))
        .collect();
    let qd: Vec<_> = (0..n)
        .map(|_| Vec2::new(draw(vlo, vhi), draw(vlo, vhi)))
        .collect();
    Ok((q, qd))
}

/// `initial.q` as given, and `initial.qd` (at rest without it).
fn explicit_initial(r: &Row, n: usize) -> Result<Ics, BuildError> {
    let q = r.matrix(Key::INITIAL_Q).ok_or_else(|| {
        e(
            Key::INITIAL_Q,
            "kind = \"explicit\" needs initial.q = [[q1, q2], ...] (rad), one pair per robot",
        )
    })?;
    let q = pairs(q, n, Key::INITIAL_Q)?;
    let qd = match r.matrix(Key::INITIAL_QD) {
        Some(m) => pairs(m, n, Key::INITIAL_QD)?,
        None => vec![Vec2::zeros(); n],
    };
    Ok((q, qd))
}

fn pairs(m: &[Vec<f64>], n: usize, key: Key) -> Result<Vec<Vec2<f64>>, BuildError> {
    if m.len() != n {
        return Err(e(
            key,
            format!(
                "expected {n} pairs for network.robots = {n}, got {}",
                m.len()
            ),
        ));
    }
    m.iter()
        .enumerate()
        .map(|(i, p)| {
            if p.len() == 2 {
                Ok(Vec2::new(p[0], p[1]))
            } else {
                Err(e(
                    key,
                    format!(
                        "robot {}: expected a pair [q1, q2], got {} numbers",
                        i + 1,
                        p.len()
                    ),
                ))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::spec;
    use super::*;

    /// `Row::get` panics on a key the sweep lacks: every typed key must be a parameter of every
    /// sweep (and each `[[table]]`'s keys, of a sweep with that table).
    #[test]
    fn every_typed_key_is_a_parameter_of_a_sweep() {
        let s = Sweep::from_toml_str(
            "[[robot_gains]]\nrobot = 1\n[[robot_plant]]\nrobot = 1\n[[disturbance]]\n",
            "keys.toml",
        )
        .unwrap();
        let mut keys = Key::ALL.to_vec();
        keys.extend(spec::robot_gains_keys(1));
        keys.extend(spec::robot_plant_keys(1));
        keys.extend(spec::disturbance_keys(1));
        for k in keys {
            assert!(s.param_index(&k.name()).is_some(), "{}", k.name());
            // Found by its ordinal (a fixed key) or its name (a table's), the same parameter.
            assert_eq!(s.key_index(k), s.param_index(&k.name()), "{}", k.name());
        }
        for (i, k) in Key::ALL.iter().enumerate() {
            assert_eq!(k.ordinal(), Some(i), "{}", k.name());
        }
        assert_eq!(s.param_index(&Key::disturbance_robot(2).name()), None);
        assert_eq!(s.key_index(Key::disturbance_robot(2)), None);
    }
}
