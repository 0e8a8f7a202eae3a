//! From one row's parameter values to a validated [`Network`].

use super::cache::CouplingEntry;
use super::value::Value;
use super::Sweep;
use crate::model::{Disturbance, Gains, Law, Method, MetricSettings, Network, Stepping};
use crate::network::{Scheme, Topology};
use crate::real::Vec2;
use crate::robot::RobotParams;
use crate::trajectory::Trajectory;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Table II: the paper's initial joint angles of its four robots (rad).
pub const PAPER_Q0: [[f64; 2]; 4] = [
    [0.0, 0.0],
    [1.5 * PI, 1.2 * PI],
    [PI, PI],
    [PI / 4.0, PI / 4.0],
];

/// A problem with one key of a row: `(key, message)`.
pub type BuildError = (String, String);

struct Row<'a> {
    sweep: &'a Sweep,
    vals: &'a [Value],
}

impl Row<'_> {
    fn get(&self, name: &str) -> &Value {
        &self.vals[self
            .sweep
            .param_index(name)
            .unwrap_or_else(|| panic!("no parameter {name}"))]
    }
    fn has(&self, name: &str) -> bool {
        self.sweep.param_index(name).is_some()
    }
    fn num(&self, name: &str) -> f64 {
        self.get(name)
            .as_f64()
            .unwrap_or_else(|| panic!("{name} is not numeric"))
    }
    fn opt(&self, name: &str) -> Option<f64> {
        self.get(name).as_f64()
    }
    fn int(&self, name: &str) -> i64 {
        match self.get(name) {
            Value::Int(i) => *i,
            v => panic!("{name} = {v} is not an integer"),
        }
    }
    fn str(&self, name: &str) -> &str {
        match self.get(name) {
            Value::Str(s) => s,
            v => panic!("{name} = {v} is not a name"),
        }
    }
    fn flag(&self, name: &str) -> bool {
        matches!(self.get(name), Value::Bool(true))
    }
    fn matrix(&self, name: &str) -> Option<&Vec<Vec<f64>>> {
        match self.get(name) {
            Value::Matrix(m) => Some(m),
            _ => None,
        }
    }
}

fn e(key: &str, msg: impl Into<String>) -> BuildError {
    (key.to_string(), msg.into())
}

/// Builds and validates the network of one row.
///
/// The parts are built in a fixed order (robot, circle, coupling, gains, stepping, metrics,
/// disturbances, initial conditions): a row with several problems reports the first of them.
pub fn network(sweep: &Sweep, vals: &[Value]) -> Result<Network, BuildError> {
    let r = Row { sweep, vals };
    let robot = robot(&r)?;
    let trajectory = trajectory(&r, &robot)?;
    let n = r.int("network.robots") as usize;
    let (coupling, lambda2) = coupling(&r, n)?;
    let law = Law::parse(r.str("control.law")).expect("checked by the catalogue");
    let gains = gains(&r, n)?;
    let stepping = stepping(&r)?;
    let metrics = metrics(&r, &stepping)?;
    let disturbances = disturbances(&r, n)?;
    // Initial angles that cannot be assembled are not an input error: the row runs and
    // reports `singular`.
    let (q0, qd0) = initial_conditions(&r, n)?;
    Ok(Network {
        robot,
        trajectory,
        coupling,
        law,
        gains,
        wrap_errors: r.flag("control.wrap_errors"),
        disturbances,
        stepping,
        metrics,
        q0,
        qd0,
        lambda2,
    })
}

/// The mechanism: masses, lengths, centres of mass, inertias and gravity.
fn robot(r: &Row) -> Result<RobotParams, BuildError> {
    let robot = RobotParams {
        m: [
            r.num("robot.m1"),
            r.num("robot.m2"),
            r.num("robot.m3"),
            r.num("robot.m4"),
        ],
        l: [
            r.num("robot.l1"),
            r.num("robot.l2"),
            r.num("robot.l3"),
            r.num("robot.l4"),
            r.num("robot.l5"),
        ],
        lc: [
            r.num("robot.lc1"),
            r.num("robot.lc2"),
            r.num("robot.lc3"),
            r.num("robot.lc4"),
        ],
        inertia: [
            r.num("robot.i1"),
            r.num("robot.i2"),
            r.num("robot.i3"),
            r.num("robot.i4"),
        ],
        g: r.num("robot.g"),
    };
    robot.validate().map_err(|m| e("robot", m))?;
    Ok(robot)
}

/// The desired circle, which `robot` must reach all round.
fn trajectory(r: &Row, robot: &RobotParams) -> Result<Trajectory, BuildError> {
    let trajectory = Trajectory {
        center: Vec2::new(r.num("trajectory.center_x"), r.num("trajectory.center_y")),
        radius: r.num("trajectory.radius"),
        t_final: r.num("trajectory.t_final"),
    };
    trajectory.validate().map_err(|m| e("trajectory", m))?;
    // The whole circle must be reachable in the chosen assembly mode.
    r.sweep
        .cache
        .reach(robot, &trajectory)
        .map_err(|m| e("trajectory", m))?;
    Ok(trajectory)
}

/// The coupling of `n` robots and the algebraic connectivity of its graph.
fn coupling(r: &Row, n: usize) -> Result<CouplingEntry, BuildError> {
    let scheme = Scheme::parse(r.str("network.scheme")).expect("checked by the catalogue");
    let topology = topology(r, n)?;
    let c = r.num("network.coupling");
    r.sweep
        .cache
        .coupling(scheme, &topology, c, n)
        .map_err(|m| {
            let key = if m.contains("singular") {
                "network.coupling"
            } else {
                "network.topology"
            };
            e(key, m)
        })
}

/// The graph of `n` robots.
fn topology(r: &Row, n: usize) -> Result<Topology, BuildError> {
    Ok(match r.str("network.topology") {
        "ring" => Topology::Ring,
        "path" => Topology::Path,
        "star" => Topology::Star,
        "complete" => Topology::Complete,
        "small_world" => Topology::SmallWorld {
            k: r.int("network.k") as usize,
            p: r.num("network.p"),
            seed: r.int("network.graph_seed") as u64,
        },
        "random" => Topology::Random {
            p: r.num("network.p"),
            seed: r.int("network.graph_seed") as u64,
        },
        "custom" => Topology::Custom(adjacency(r, n)?),
        other => unreachable!("topology {other} passed the catalogue"),
    })
}

/// `network.adjacency` of a custom topology: `n x n`.
fn adjacency(r: &Row, n: usize) -> Result<DMatrix<f64>, BuildError> {
    let m = r.matrix("network.adjacency").ok_or_else(|| {
        e(
            "network.adjacency",
            "topology = \"custom\" needs network.adjacency = [[...], ...] (N x N)",
        )
    })?;
    if m.len() != n || m.iter().any(|row| row.len() != n) {
        return Err(e(
            "network.adjacency",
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
    let (kp, kd) = (r.num("control.kp"), r.num("control.kd"));
    let shared = Gains {
        kp: Vec2::new(
            r.opt("control.kp1").unwrap_or(kp),
            r.opt("control.kp2").unwrap_or(kp),
        ),
        kd: Vec2::new(
            r.opt("control.kd1").unwrap_or(kd),
            r.opt("control.kd2").unwrap_or(kd),
        ),
    };
    let mut gains = vec![shared; n];
    let mut k = 1;
    while r.has(&format!("robot_gains{k}.robot")) {
        let who = robot_of(r, &format!("robot_gains{k}.robot"), n)?;
        let g = &mut gains[who];
        if let Some(x) = r.opt(&format!("robot_gains{k}.kp")) {
            g.kp = Vec2::new(x, x);
        }
        if let Some(x) = r.opt(&format!("robot_gains{k}.kd")) {
            g.kd = Vec2::new(x, x);
        }
        k += 1;
    }
    Ok(gains)
}

/// The 0-based robot that the 1-based `key` names, which must be one of `n`.
fn robot_of(r: &Row, key: &str, n: usize) -> Result<usize, BuildError> {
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
    let method = Method::parse(r.str("integrator.method")).expect("checked by the catalogue");
    let stepping = Stepping {
        method,
        dt: r.num("integrator.dt"),
        duration: r.num("integrator.duration"),
        rtol: r.num("integrator.rtol"),
        atol: r.num("integrator.atol"),
    };
    if stepping.duration < stepping.dt {
        return Err(e(
            "integrator.duration",
            format!(
                "expected a duration >= dt = {} s, got {} s",
                stepping.dt, stepping.duration
            ),
        ));
    }
    if stepping.fixed_steps() > 1 << 32 {
        return Err(e(
            "integrator.dt",
            "more than 2^32 steps: choose a larger dt or a shorter duration",
        ));
    }
    Ok(stepping)
}

/// The thresholds and the window of the metrics, which must start within the run.
fn metrics(r: &Row, stepping: &Stepping) -> Result<MetricSettings, BuildError> {
    let metrics = MetricSettings {
        eps_sync: r.num("metrics.eps_sync"),
        eps_track: r.num("metrics.eps_track"),
        t_from: r.num("metrics.t_from"),
        t_to: r.num("metrics.t_to"),
        speed_limit: r.num("metrics.speed_limit"),
        singular_tol: r.num("metrics.singular_tol"),
    };
    if metrics.t_from > metrics.t_to {
        return Err(e(
            "metrics.t_from",
            format!(
                "the window is reversed: t_from = {} > t_to = {}",
                metrics.t_from, metrics.t_to
            ),
        ));
    }
    if metrics.t_from > stepping.duration {
        return Err(e(
            "metrics.t_from",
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
    while r.has(&format!("disturbance{k}.robot")) {
        disturbances.push(Disturbance {
            robot: robot_of(r, &format!("disturbance{k}.robot"), n)?,
            force: Vec2::new(
                r.num(&format!("disturbance{k}.fx")),
                r.num(&format!("disturbance{k}.fy")),
            ),
            t0: r.num(&format!("disturbance{k}.t0")),
            duration: r.num(&format!("disturbance{k}.duration")),
        });
        k += 1;
    }
    Ok(disturbances)
}

/// Initial joint angles (rad) and velocities (rad/s), one pair per robot.
type Ics = (Vec<Vec2<f64>>, Vec<Vec2<f64>>);

fn initial_conditions(r: &Row, n: usize) -> Result<Ics, BuildError> {
    match r.str("initial.kind") {
        "paper" => paper_initial(n),
        "random" => random_initial(r, n),
        "explicit" => explicit_initial(r, n),
        other => unreachable!("initial kind {other} passed the catalogue"),
    }
}

/// Table II, at rest: only for the paper's four robots.
fn paper_initial(n: usize) -> Result<Ics, BuildError> {
    if n != 4 {
        return Err(e(
            "initial.kind",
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
    let (lo, hi) = (r.num("initial.q_min"), r.num("initial.q_max"));
    let (vlo, vhi) = (r.num("initial.qd_min"), r.num("initial.qd_max"));
    if lo > hi {
        return Err(e(
            "initial.q_min",
            format!("the box is reversed: q_min = {lo} > q_max = {hi}"),
        ));
    }
    if vlo > vhi {
        return Err(e(
            "initial.qd_min",
            format!("the box is reversed: qd_min = {vlo} > qd_max = {vhi}"),
        ));
    }
    let seed = r.int("initial.seed") as u64;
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
    let q = r.matrix("initial.q").ok_or_else(|| {
        e(
            "initial.q",
            "kind = \"explicit\" needs initial.q = [[q1, q2], ...] (rad), one pair per robot",
        )
    })?;
    let q = pairs(q, n, "initial.q")?;
    let qd = match r.matrix("initial.qd") {
        Some(m) => pairs(m, n, "initial.qd")?,
        None => vec![Vec2::zeros(); n],
    };
    Ok((q, qd))
}

fn pairs(m: &[Vec<f64>], n: usize, key: &str) -> Result<Vec<Vec2<f64>>, BuildError> {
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
