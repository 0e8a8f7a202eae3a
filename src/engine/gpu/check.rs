//! Every kernel against the CPU reference on fresh random inputs (`syncsweep check`, and the
//! tests in tests/gpu_vs_cpu.rs).
//!
//! Tolerances are relative to a per-case scale and derived from conditioning. The unit is
//! `unit = max(U, trig)`: `U = 2^-24` is f32's unit round-off, `trig` the device's measured
//! absolute error of sin/cos/atan2 (WGSL allows up to 2^-11; lavapipe's is ~5e-6), since every
//! kinematic quantity is built from them (the metrics kernel, trig-free, uses `U`). An input angle of size up to 2 pi is already rounded by `2 pi U` on
//! upload, each mirrored function is a few dozen dependent operations, and the five-bar's
//! kinematics amplify errors by `kappa = 1 / |sin(theta3 - theta4)|` (the distance to a parallel
//! singularity; random states keep `kappa <= 10`). Dynamics use `rho = -Phi_p^{-1} Phi_a`
//! (one `kappa`) twice and its derivative (another), hence the powers of `kappa` below.

use super::layout::*;
use super::{GpuEngine, GpuError, Upload};
use crate::control::Evaluation;
use crate::disturbance::Side;
use crate::engine::cpu::{self, Reference};
use crate::metrics::{MetricAccumulator, Metrics, Status};
use crate::model::{Disturbance, Gains, Law, Method, MetricSettings, Network, Stepping};
use crate::network::{Coupling, Scheme, Topology};
use crate::real::Vec2;
use crate::robot::kinematics::inverse_kinematics_checked;
use crate::robot::{Dynamics, Pose, RobotParams};
use crate::trajectory::Trajectory;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::fmt;

/// f32 unit round-off.
pub const U: f64 = 5.960464477539063e-8;

/// One compared quantity.
#[derive(Clone, Debug)]
pub struct Quantity {
    pub kernel: &'static str,
    pub name: &'static str,
    /// Largest `|gpu - cpu|`.
    pub max_abs: f64,
    /// Largest `|gpu - cpu| / scale` (the tolerance's unit).
    pub max_rel: f64,
    /// Largest tolerance applied (per case it may be smaller).
    pub tol: f64,
    pub cases: usize,
    pub failures: usize,
    /// The first failure, for the report.
    pub worst: Option<String>,
    pub reason: &'static str,
}

impl Quantity {
    fn new(kernel: &'static str, name: &'static str, reason: &'static str) -> Self {
        Quantity {
            kernel,
            name,
            max_abs: 0.0,
            max_rel: 0.0,
            tol: 0.0,
            cases: 0,
            failures: 0,
            worst: None,
            reason,
        }
    }
    /// One comparison: passes when `|g - c| <= tol * scale` (a non-finite GPU value never does).
    fn cmp(&mut self, g: f64, c: f64, scale: f64, tol: f64, what: impl FnOnce() -> String) {
        let abs = (g - c).abs();
        let rel = abs / scale;
        self.cases += 1;
        self.tol = self.tol.max(tol);
        if abs.is_finite() {
            self.max_abs = self.max_abs.max(abs);
            self.max_rel = self.max_rel.max(rel);
        }
        // Negated on purpose: a NaN difference must fail.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let bad = !(rel <= tol);
        if bad {
            self.failures += 1;
            if self.worst.is_none() {
                self.worst = Some(format!(
                    "{}: gpu {g:e} cpu {c:e} scale {scale:e} tol {tol:e}",
                    what()
                ));
            }
        }
    }
    /// An exact agreement (flags, status, step counts).
    fn same<T: PartialEq + fmt::Debug>(&mut self, g: T, c: T, what: impl FnOnce() -> String) {
        self.cases += 1;
        if g != c {
            self.failures += 1;
            if self.worst.is_none() {
                self.worst = Some(format!("{}: gpu {g:?} cpu {c:?}", what()));
            }
        }
    }
    pub fn passed(&self) -> bool {
        self.failures == 0 && self.cases > 0
    }
}

/// What [`check`] found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    pub adapter: String,
    pub seed: u64,
    pub quantities: Vec<Quantity>,
}

impl CheckReport {
    pub fn passed(&self) -> bool {
        self.quantities.iter().all(|q| q.passed())
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "GPU kernels vs CPU reference on {} (seed {})",
            self.adapter, self.seed
        )?;
        writeln!(
            f,
            "{:<28} {:<16} {:>7} {:>10} {:>10} {:>10}  result",
            "kernel", "quantity", "cases", "max abs", "max rel", "tol"
        )?;
        for q in &self.quantities {
            writeln!(
                f,
                "{:<28} {:<16} {:>7} {:>10.2e} {:>10.2e} {:>10.2e}  {}",
                q.kernel,
                q.name,
                q.cases,
                q.max_abs,
                q.max_rel,
                q.tol,
                if q.passed() {
                    "pass".to_string()
                } else {
                    format!("FAIL ({} cases)", q.failures)
                }
            )?;
            if let Some(w) = &q.worst {
                writeln!(f, "    first failure: {w}")?;
            }
        }
        write!(
            f,
            "{}",
            if self.passed() {
                "all kernels pass"
            } else {
                "SOME KERNELS FAIL"
            }
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Random inputs.

/// A robot within +-10 % of Table I in every parameter.
pub fn random_robot(rng: &mut impl Rng) -> RobotParams {
    let mut r = RobotParams::default();
    let mut j = |x: &mut f64| *x *= rng.random_range(0.9..1.1);
    r.m.iter_mut().for_each(&mut j);
    r.l.iter_mut().for_each(&mut j);
    r.lc.iter_mut().for_each(&mut j);
    r.inertia.iter_mut().for_each(&mut j);
    r
}

/// `1 / |sin(theta3 - theta4)|` at `q`, or `None` where the robot does not assemble.
pub fn kappa(robot: &RobotParams, q: &Vec2<f64>) -> Option<f64> {
    let p = Pose::checked(robot, q, 0.0).ok()?;
    Some(1.0 / (p.theta3() - p.theta4()).sin().abs())
}

/// Joint angles anywhere on the torus where the robot assembles with `kappa <= 10`.
pub fn random_q(rng: &mut impl Rng, robot: &RobotParams) -> Vec2<f64> {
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

fn random_topology(rng: &mut impl Rng, n: usize) -> Topology {
    match rng.random_range(0..6) {
        0 => Topology::Ring,
        1 => Topology::Path,
        2 => Topology::Star,
        3 => Topology::Complete,
        4 if n >= 5 => Topology::SmallWorld {
            k: 2 * rng.random_range(1..=((n - 1) / 2).min(3)),
            p: rng.random_range(0.0..0.5),
            seed: rng.random(),
        },
        _ => Topology::Random {
            p: rng.random_range(0.2..0.8),
            seed: rng.random(),
        },
    }
}

/// Settings of [`random_network`].
#[derive(Clone, Copy, Debug)]
pub struct RandomNet {
    pub max_robots: usize,
    pub duration: f64,
    /// Initial angles within this of `q_des(0)` (rad); states are near the path, as in sweeps.
    pub spread: f64,
}

/// A random network: size, scheme, topology, coupling strength, law, per-robot gains, wrap,
/// pulses, method and step, all drawn; always a stable step for its law (computed_torque with
/// `dt <= 0.01`, pd_plus with `Kd <= 2`, `dt = 2e-3`) so that it runs to the end.
pub fn random_network(rng: &mut impl Rng, o: &RandomNet) -> Network {
    // A robot that reaches the whole circle (a few +-10 % robots do not).
    let robot = loop {
        let r = random_robot(rng);
        let traj = Trajectory::default();
        if (0..64).all(|k| {
            traj.desired_checked(&r, k as f64 / 63.0 * traj.t_final)
                .is_some()
        }) {
            break r;
        }
    };
    let n = rng.random_range(1..=o.max_robots);
    let scheme = [
        Scheme::None,
        Scheme::Laplacian,
        Scheme::Laplacian,
        Scheme::Cascade,
    ][rng.random_range(0..4)];
    let strength = rng.random_range(0.0..3.0);
    let coupling = Coupling::new(scheme, &random_topology(rng, n), strength, n)
        .expect("c >= 0 couplings invert");
    let law = if rng.random_bool(0.7) {
        Law::ComputedTorque
    } else {
        Law::PdPlus
    };
    let shared = rng.random_bool(0.5);
    let draw_gains = |rng: &mut ChaCha8Rng| match law {
        Law::ComputedTorque => {
            let kp = rng.random_range(30.0..200.0);
            let kd = rng.random_range(8.0..30.0);
            Gains {
                kp: Vec2::new(kp, kp * rng.random_range(0.8..1.25)),
                kd: Vec2::new(kd, kd),
            }
        }
        Law::PdPlus => Gains {
            kp: Vec2::new(rng.random_range(2.0..20.0), rng.random_range(2.0..20.0)),
            kd: Vec2::new(rng.random_range(0.3..2.0), rng.random_range(0.3..2.0)),
        },
    };
    let mut r2 = ChaCha8Rng::seed_from_u64(rng.random());
    let g0 = draw_gains(&mut r2);
    let gains = (0..n)
        .map(|_| if shared { g0 } else { draw_gains(&mut r2) })
        .collect();
    let traj = Trajectory::default();
    let q_des0 = inverse_kinematics_checked(&robot, &traj.point(0.0).0)
        .expect("the paper's circle is reachable");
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
        Law::ComputedTorque => (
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
                kd: Vec2::new(20.0, 20.0)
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
    }
}

// ---------------------------------------------------------------------------------------------
// Running the test kernels.

fn f32v(v: &Vec2<f64>) -> [f32; 2] {
    [v[0] as f32, v[1] as f32]
}

/// f32 round trip: the CPU reference is fed exactly the inputs the GPU sees.
fn r32(v: Vec2<f64>) -> Vec2<f64> {
    Vec2::new(v[0] as f32 as f64, v[1] as f32 as f64)
}

impl GpuEngine {
    /// Runs test entry point `entry` over `n_cases` cases; returns `test_out` (NaN-poisoned
    /// before the dispatch) and the net states.
    pub fn run_test_kernel(
        &self,
        entry: &str,
        packed: &Packed,
        test_in: &[f32],
        out_floats: usize,
        net_state: Option<&[GpuNetState]>,
    ) -> Result<(Vec<f32>, Vec<GpuNetState>), GpuError> {
        let n_cases = packed.nets.len() as u32;
        let bufs = self.upload(&Upload {
            packed,
            net_state,
            trace_floats: 0,
            test_in,
            test_out_floats: out_floats,
            dispatch: GpuDispatch {
                n_nets: 0,
                steps_per_dispatch: 0,
                n_cases,
                total_robots: packed.robots.len() as u32,
            },
        });
        let cap = packed.nets.iter().map(|n| n.n_robots).max().unwrap_or(1);
        let cap = *super::pipelines::CAPACITIES
            .iter()
            .find(|&&c| c >= cap)
            .unwrap_or(&64);
        let p = self.pipelines.get(&self.device, entry, cap, 64, None)?;
        self.dispatch(&p, &bufs, n_cases.div_ceil(64), 1)?;
        let out = self.read_back(&bufs.test_out)?;
        let st = self.read_back(&bufs.net_state)?;
        Ok((out, st))
    }
}

/// The device's trig accuracy: largest absolute error of `sin`, `cos` (arguments in
/// [-2 pi, 2 pi]) and `atan2` (rad) over a dense set of f32 inputs, against f64. Every
/// tolerance below is a multiple of `max(U, this)`: the kernels cannot be more accurate than
/// the functions they are built from, and WGSL lets a device be as coarse as 2^-11.
pub fn check_trig(e: &GpuEngine, cases: usize) -> Result<Quantity, GpuError> {
    let mut input = Vec::with_capacity(3 * cases);
    let mut packed = Packed::default();
    for k in 0..cases {
        let x = (-2.0 * PI + 4.0 * PI * (k as f64 + 0.5) / cases as f64) as f32;
        let a = 2.0 * PI * k as f64 / cases as f64 * 7.0;
        let r = 0.05 + 0.5 * ((k * 37) % 101) as f64 / 101.0;
        input.extend_from_slice(&[x, (r * a.sin()) as f32, (r * a.cos()) as f32]);
        // The test kernels size their dispatch by the number of networks.
        if packed.nets.is_empty() {
            packed.push(&single(RobotParams::default()));
        }
    }
    let mut packed_all = Packed::default();
    for _ in 0..cases {
        packed_all.nets.push(packed.nets[0]);
    }
    packed_all.robots = packed.robots.clone();
    packed_all.coupling = packed.coupling.clone();
    let (out, _) = e.run_test_kernel("test_trig", &packed_all, &input, 3 * cases, None)?;
    let mut q = Quantity::new("device trig", "sin,cos,atan2", "WGSL bound 2^-11 absolute");
    for k in 0..cases {
        let x = input[3 * k] as f64;
        let (y, xx) = (input[3 * k + 1] as f64, input[3 * k + 2] as f64);
        q.cmp(out[3 * k] as f64, x.sin(), 1.0, 1.0 / 2048.0, || {
            format!("sin({x})")
        });
        q.cmp(out[3 * k + 1] as f64, x.cos(), 1.0, 1.0 / 2048.0, || {
            format!("cos({x})")
        });
        let d = crate::control::wrap_angle(out[3 * k + 2] as f64 - y.atan2(xx));
        q.cmp(y.atan2(xx) + d, y.atan2(xx), 1.0, 1.0 / 2048.0, || {
            format!("atan2({y}, {xx})")
        });
    }
    Ok(q)
}

/// The round-off unit the tolerances scale with on this device: `max(U, trig accuracy)`.
pub fn device_unit(e: &GpuEngine) -> Result<f64, GpuError> {
    Ok(check_trig(e, 4096)?.max_abs.max(U))
}

/// A one-robot network around `robot`, for the per-robot kernels.
fn single(robot: RobotParams) -> Network {
    let mut n = paper_network(Method::Rk4, 0.01);
    n.robot = robot;
    n.coupling = std::sync::Arc::new(Coupling::new(Scheme::None, &Topology::Ring, 0.0, 1).unwrap());
    n.gains.truncate(1);
    n.q0.truncate(1);
    n.qd0.truncate(1);
    n
}

/// forward_kinematics: P, theta3, theta4 at random robots and angles.
pub fn check_forward_kinematics(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut input = Vec::new();
    let mut cpu = Vec::new();
    for k in 0..cases {
        let robot = random_robot(&mut rng);
        // One case in 8 cannot assemble (base too long): the flag must agree too.
        let mut robot_case = robot;
        if k % 8 == 7 {
            robot_case.l[4] = 0.6;
        }
        let q = r32(random_q(&mut rng, &robot));
        packed.push(&single(robot_case));
        input.extend_from_slice(&f32v(&q));
        let rb = RobotParams {
            l: robot_case.l.map(|x| x as f32 as f64),
            ..robot_case
        };
        cpu.push((Pose::checked(&rb, &q, 0.0).ok(), kappa(&rb, &q)));
    }
    let (out, _) =
        e.run_test_kernel("test_forward_kinematics", &packed, &input, 6 * cases, None)?;
    const R: &str =
        "64 unit kappa: angle rounding 2 pi U, ~10 flops, circle intersection amplified by kappa";
    let mut p = Quantity::new("forward_kinematics", "P (m)", R);
    let mut th = Quantity::new("forward_kinematics", "theta3,4 (rad)", R);
    let mut ok = Quantity::new("forward_kinematics", "assembles", "exact");
    for (k, (c, kap)) in cpu.iter().enumerate() {
        let o = &out[6 * k..6 * k + 6];
        ok.same(o[4] == 1.0, c.is_some(), || format!("case {k}"));
        if let (Some(c), Some(kap)) = (c, kap) {
            let tol = 64.0 * unit * kap;
            let l = 0.5; // m: the scale of every length in a Table I robot
            p.cmp(o[0] as f64, c.p[0], l, tol, || format!("case {k} x"));
            p.cmp(o[1] as f64, c.p[1], l, tol, || format!("case {k} y"));
            // theta compared modulo 2 pi (atan2 branch cut at +-pi).
            let d3 = crate::control::wrap_angle(o[2] as f64 - c.theta3());
            let d4 = crate::control::wrap_angle(o[3] as f64 - c.theta4());
            th.cmp(c.theta3() + d3, c.theta3(), PI, tol, || {
                format!("case {k} theta3")
            });
            th.cmp(c.theta4() + d4, c.theta4(), PI, tol, || {
                format!("case {k} theta4")
            });
        }
    }
    Ok(vec![p, th, ok])
}

/// reduced_dynamics: D, C, G, J_P, passive rates.
pub fn check_reduced_dynamics(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut input = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..cases {
        let robot = random_robot(&mut rng);
        let rb32 = RobotParams {
            m: robot.m.map(|x| x as f32 as f64),
            l: robot.l.map(|x| x as f32 as f64),
            lc: robot.lc.map(|x| x as f32 as f64),
            inertia: robot.inertia.map(|x| x as f32 as f64),
            g: robot.g as f32 as f64,
        };
        let q = r32(random_q(&mut rng, &robot));
        let qd = r32(Vec2::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
        ));
        packed.push(&single(robot));
        input.extend_from_slice(&f32v(&q));
        input.extend_from_slice(&f32v(&qd));
        let dy = Dynamics::checked(&rb32, &q, &qd, 1e-6).expect("kappa <= 10");
        cpu.push((dy, kappa(&rb32, &q).unwrap(), qd.amax(), rb32));
    }
    let (out, _) = e.run_test_kernel("test_reduced_dynamics", &packed, &input, 18 * cases, None)?;
    let mut qd = Quantity::new(
        "reduced_dynamics",
        "D (kg m^2)",
        "64 unit kappa^2 of max|D|: rho enters twice",
    );
    let mut qc = Quantity::new(
        "reduced_dynamics",
        "C (kg m^2/s)",
        "64 unit kappa^3 of max|D| |q_dot|: rho twice, rho_dot",
    );
    let mut qg = Quantity::new(
        "reduced_dynamics",
        "G (N m)",
        "64 unit kappa of g sum(m L): one rho",
    );
    let mut qj = Quantity::new(
        "reduced_dynamics",
        "J_P (m)",
        "64 unit kappa of L1 + L3: one rho",
    );
    let mut qp = Quantity::new(
        "reduced_dynamics",
        "passive (rad/s)",
        "64 unit kappa^2 of |q_dot|",
    );
    for (k, (dy, kap, qdmax, rb)) in cpu.iter().enumerate() {
        let o = &out[18 * k..18 * k + 18];
        let dmax = dy.d.amax();
        let gscale = rb.g
            * (rb.m[0] * rb.lc[0]
                + rb.m[2] * (rb.l[0] + rb.lc[2])
                + rb.m[1] * rb.lc[1]
                + rb.m[3] * (rb.l[1] + rb.lc[3]));
        for r in 0..2 {
            for c in 0..2 {
                let i = 2 * r + c;
                qd.cmp(
                    o[i] as f64,
                    dy.d[(r, c)],
                    dmax,
                    64.0 * unit * kap * kap,
                    || format!("case {k} D{r}{c}"),
                );
                qc.cmp(
                    o[4 + i] as f64,
                    dy.c[(r, c)],
                    dmax * qdmax.max(1e-3),
                    64.0 * unit * kap.powi(3),
                    || format!("case {k} C{r}{c}"),
                );
                qj.cmp(
                    o[10 + i] as f64,
                    dy.jp[(r, c)],
                    rb.l[0] + rb.l[2],
                    64.0 * unit * kap,
                    || format!("case {k} J{r}{c}"),
                );
            }
            qg.cmp(o[8 + r] as f64, dy.g[r], gscale, 64.0 * unit * kap, || {
                format!("case {k} G{r}")
            });
            qp.cmp(
                o[14 + r] as f64,
                dy.passive_rates[r],
                qdmax.max(1e-3),
                64.0 * unit * kap * kap,
                || format!("case {k} passive{r}"),
            );
        }
    }
    Ok(vec![qd, qc, qg, qj, qp])
}

/// The IK conditioning of the desired point: max over arms of `l L_distal / |den|` of
/// arm_rates, i.e. 1 / |sin| of the angle between proximal and distal link.
fn ik_kappa(robot: &RobotParams, q: &Vec2<f64>, p: &Vec2<f64>) -> f64 {
    let arm = |base_x: f64, l: f64, ld: f64, q: f64| {
        let (s, c) = q.sin_cos();
        let u = p[0] - base_x - l * c;
        let v = p[1] - l * s;
        (l * ld / (l * (u * s - v * c)).abs()).max(1.0)
    };
    arm(0.0, robot.l[0], robot.l[2], q[0]).max(arm(robot.l[4], robot.l[1], robot.l[3], q[1]))
}

/// desired: P_des, q_des and its rates at random times (before, across and after t_final).
pub fn check_desired(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut input = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..cases {
        let robot = random_robot(&mut rng);
        let rb32 = RobotParams {
            l: robot.l.map(|x| x as f32 as f64),
            ..robot
        };
        let t = rng.random_range(0.0..4.4f64) as f32 as f64;
        packed.push(&single(robot));
        input.push(t as f32);
        let traj = Trajectory::default();
        // The scale of the rates: their largest values along the whole path.
        let (_, pd, pdd) = traj.point(2.0);
        let d = traj.desired_checked(&rb32, t);
        let kap = d.map_or(1.0, |d| ik_kappa(&rb32, &d.q, &d.p));
        cpu.push((d, kap, pd.norm(), pdd.norm().max(pd.norm_squared())));
    }
    let (out, _) = e.run_test_kernel("test_desired", &packed, &input, 10 * cases, None)?;
    let mut qp = Quantity::new(
        "desired",
        "P_des (m)",
        "16 unit of the centre (0.25 m): sin/cos of theta <= 2 pi",
    );
    let mut qq = Quantity::new(
        "desired",
        "q_des (rad)",
        "64 unit kappa_ik: root of a quadratic, angle 2 atan",
    );
    let mut qv = Quantity::new(
        "desired",
        "q_des_dot",
        "64 unit kappa_ik of |P_dot|/L1 + |q_dot|: a solve of condition kappa_ik",
    );
    let mut qa = Quantity::new(
        "desired",
        "q_des_ddot",
        "64 unit kappa_ik of kappa_ik (|P_ddot| + |P_dot|^2)/L1^2 + |q_ddot|: q_dot enters squared",
    );
    let mut ok = Quantity::new("desired", "reachable", "exact");
    for (k, (d, kap, pd, pdd)) in cpu.iter().enumerate() {
        let o = &out[10 * k..10 * k + 10];
        ok.same(o[8] == 1.0, d.is_some(), || format!("case {k}"));
        let Some(d) = d else { continue };
        let l1 = 0.08;
        for c in 0..2 {
            qp.cmp(o[c] as f64, d.p[c], 0.25, 16.0 * unit, || {
                format!("case {k} p{c}")
            });
            qq.cmp(o[2 + c] as f64, d.q[c], PI, 64.0 * unit * kap, || {
                format!("case {k} q{c}")
            });
            // A solve of condition kappa errs relative to the solution as well as to the data:
            // near the workspace edge |q_ddot| grows like kappa^3 and that term dominates.
            qv.cmp(
                o[4 + c] as f64,
                d.q_dot[c],
                pd / l1 + d.q_dot[c].abs(),
                64.0 * unit * kap,
                || format!("case {k} qd{c}"),
            );
            qa.cmp(
                o[6 + c] as f64,
                d.q_ddot[c],
                kap * pdd / (l1 * l1) + d.q_ddot[c].abs(),
                64.0 * unit * kap,
                || format!("case {k} qdd{c}"),
            );
        }
    }
    Ok(vec![qp, qq, qv, qa, ok])
}

/// A random network for the per-network kernels, states near the path, and its f32-rounded twin
/// that the CPU reference runs on.
fn random_case(rng: &mut ChaCha8Rng) -> Network {
    let mut net = random_network(
        rng,
        &RandomNet {
            max_robots: 12,
            duration: 1.0,
            spread: 0.6,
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

/// Term scale of the accelerations of `net` at one state: the sum of the magnitudes of what is
/// added up (a sum's error is U times this, not U times the result).
fn accel_scale(net: &Network, q: &[Vec2<f64>], qd: &[Vec2<f64>], t: f64) -> (f64, f64) {
    let des = net.trajectory.desired_checked(&net.robot, t).unwrap();
    let n = q.len();
    let mut worst_kappa: f64 = 1.0;
    let mut s = 0.0f64;
    let mut dnorm = 0.0f64;
    for i in 0..n {
        let dy = Dynamics::checked(&net.robot, &q[i], &qd[i], 1e-6).unwrap();
        let kap = kappa(&net.robot, &q[i]).unwrap();
        worst_kappa = worst_kappa.max(kap);
        let g = &net.gains[i];
        let dinv = dy.d.try_inverse().unwrap().amax() * 2.0;
        let fmax: f64 = net.disturbances.iter().map(|d| d.force.amax()).sum();
        let terms = g.kp.amax() * 2.0 * PI + g.kd.amax() * (qd[i].amax() + des.q_dot.amax());
        let si = match net.law {
            Law::ComputedTorque => terms,
            Law::PdPlus => dinv * (terms + dy.c.amax() * 2.0 * (qd[i].amax() + des.q_dot.amax())),
        } + dinv * dy.jp.amax() * 2.0 * fmax
            + des.q_ddot.amax();
        s = s.max(si);
        dnorm = dnorm.max(dy.d.amax() + dy.c.amax() + dy.g.amax());
    }
    let minv = (0..n)
        .map(|i| {
            net.coupling
                .m_inv
                .row(i)
                .iter()
                .map(|x| x.abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    (s * minv.max(1.0), worst_kappa.max(dnorm * 0.0 + 1.0))
}

/// Random f32-representable angles (assemblable, away from singularities) and velocities in
/// (-5, 5) rad/s for every robot of `net`.
fn random_state(rng: &mut ChaCha8Rng, net: &Network) -> (Vec<Vec2<f64>>, Vec<Vec2<f64>>) {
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

/// network_accelerations: q_ddot, tau, P of every robot, P_des, at random networks and states.
pub fn check_network_accelerations(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut head = Vec::new();
    let mut states = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..cases {
        let net = random_case(&mut rng);
        let n = net.robots();
        let (q, qd) = random_state(&mut rng, &net);
        // Stage times on pulse edges half the time.
        let t = if rng.random_bool(0.5) && !net.disturbances.is_empty() {
            let d = net.disturbances[0];
            [d.t0, d.t0 + d.duration][rng.random_range(0..2)]
        } else {
            rng.random_range(0.0..1.0)
        } as f32 as f64;
        let side = if rng.random_bool(0.5) {
            Side::Right
        } else {
            Side::Left
        };
        packed.push(&net);
        head.push(t as f32);
        head.push(if side == Side::Left { 1.0 } else { 0.0 });
        for i in 0..n {
            states.extend_from_slice(&f32v(&q[i]));
            states.extend_from_slice(&f32v(&qd[i]));
        }
        let mut reference = Reference::new(&net);
        let out = reference
            .evaluate(t, side, &q, &qd, Evaluation::Sample)
            .cloned();
        let ok = out.is_some();
        let out = out.unwrap_or_else(|| crate::control::RhsOut::new(n));
        let (s, kap) = accel_scale(&net, &q, &qd, t);
        cpu.push((net, out, ok, s, kap, qd));
    }
    let mut input = head;
    input.extend_from_slice(&states);
    let total = packed.robots.len();
    let (out, _) = e.run_test_kernel(
        "test_network_accelerations",
        &packed,
        &input,
        6 * total + 3 * cases,
        None,
    )?;
    let mut qa = Quantity::new(
        "network_accelerations",
        "q_ddot (rad/s^2)",
        "64 unit kappa of the summed term magnitudes",
    );
    let mut qt = Quantity::new(
        "network_accelerations",
        "tau (N m)",
        "64 unit kappa of |D| q_ddot terms + |C| |q_dot| + |G|",
    );
    let mut qp = Quantity::new("network_accelerations", "P (m)", "64 unit kappa of 0.5 m");
    let mut ok = Quantity::new("network_accelerations", "status", "exact");
    for (k, (net, o, good, s, kap, qd)) in cpu.iter().enumerate() {
        let g = &out[6 * total + 3 * k..6 * total + 3 * k + 3];
        ok.same(g[2] == 1.0, *good, || format!("case {k}"));
        if !good {
            continue;
        }
        let off = packed.nets[k].robot_offset as usize;
        for i in 0..net.robots() {
            let r = &out[6 * (off + i)..6 * (off + i) + 6];
            let dy = Dynamics::checked(&net.robot, &net.q0[0], &Vec2::zeros(), 1e-6).ok();
            let dscale = dy.map_or(0.07, |d| d.d.amax()).max(0.07);
            let tau_scale = dscale * s + 0.07 * 2.0 * qd[i].amax() * qd[i].amax().max(1.0) + 2.0;
            let tol = 64.0 * unit * kap;
            for c in 0..2 {
                qa.cmp(r[c] as f64, o.q_ddot[i][c], *s, tol, || {
                    format!("case {k} robot {i} qdd{c}")
                });
                qt.cmp(r[2 + c] as f64, o.tau[i][c], tau_scale, tol, || {
                    format!("case {k} robot {i} tau{c}")
                });
                qp.cmp(r[4 + c] as f64, o.p[i][c], 0.5, 64.0 * unit * kap, || {
                    format!("case {k} robot {i} p{c}")
                });
            }
        }
        for (c, &gc) in g.iter().take(2).enumerate() {
            qp.cmp(gc as f64, o.p_des[c], 0.5, 64.0 * unit, || {
                format!("case {k} p_des{c}")
            });
        }
    }
    Ok(vec![qa, qt, qp, ok])
}

/// rk_step: one step of every method from random states, and for dopri5 the error norm.
pub fn check_rk_step(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut head = Vec::new();
    let mut states = Vec::new();
    let mut cpu = Vec::new();
    for case in 0..cases {
        let mut net = random_case(&mut rng);
        if case % 3 == 0 {
            // dopri5 at tolerances from the GPU's tightest to loose ones.
            let st = &mut net.stepping;
            st.method = Method::Dopri5;
            st.rtol = [1e-5, 1e-4, 1e-3][rng.random_range(0..3)] as f32 as f64;
            st.atol = (st.rtol * 1e-2) as f32 as f64;
        }
        let n = net.robots();
        let (q, qd) = random_state(&mut rng, &net);
        let t = (rng.random_range(0..90) as f64 * 0.01) as f32 as f64;
        let h = net.stepping.dt as f32 as f64;
        let mut reference = Reference::new(&net);
        let Some(out) = reference.evaluate(t, Side::Right, &q, &qd, Evaluation::Sample) else {
            continue;
        };
        let qdd0: Vec<_> = out.q_ddot.iter().map(|x| r32(*x)).collect();
        let (ok, q_new, qd_new) = match reference.step(t, h, &q, &qd, &qdd0) {
            Some((q_new, qd_new)) => (true, q_new.to_vec(), qd_new.to_vec()),
            None => (false, vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]),
        };
        let err = (ok && net.stepping.method == Method::Dopri5)
            .then(|| reference.dopri5_error(t, h, &q, &qd));
        let (s, kap) = accel_scale(&net, &q, &qd, t);
        packed.push(&net);
        head.push(t as f32);
        head.push(h as f32);
        for i in 0..n {
            states.extend_from_slice(&f32v(&q[i]));
            states.extend_from_slice(&f32v(&qd[i]));
            states.extend_from_slice(&f32v(&qdd0[i]));
        }
        cpu.push((n, q_new, qd_new, ok, s, kap, h, q, qd, err, net.stepping));
    }
    let mut input = head;
    input.extend_from_slice(&states);
    let total = packed.robots.len();
    let (out, _) = e.run_test_kernel(
        "test_rk_step",
        &packed,
        &input,
        4 * total + 2 * packed.nets.len(),
        None,
    )?;
    let mut qq = Quantity::new(
        "rk_step",
        "q_new (rad)",
        "64 unit kappa of |q| + h |q_dot| + h^2 S_acc",
    );
    let mut qv = Quantity::new("rk_step", "q_dot_new", "64 unit kappa of |q_dot| + h S_acc");
    let mut ok = Quantity::new("rk_step", "status", "exact");
    let mut qe = Quantity::new(
        "rk_step",
        "dopri5 error norm",
        "64 unit kappa of the norm of sum |e_s| (k_s scales) h / sc",
    );
    for (k, (n, qn, vn, good, s, kap, h, q, qd, err, st)) in cpu.iter().enumerate() {
        ok.same(out[4 * total + 2 * k] == 1.0, *good, || format!("case {k}"));
        if !good {
            continue;
        }
        if let Some(err) = err {
            let g = out[4 * total + 2 * k + 1] as f64;
            match err {
                None => qe.same(g, -1.0, || format!("case {k} end singular")),
                Some(c) => {
                    // Each stage's velocity errs like q_dot + h S, its acceleration like S; the
                    // norm adds them up with weights |e_s| h over the component scales.
                    let e_sum: f64 = crate::integrate::DOPRI5.e.iter().map(|x| x.abs()).sum();
                    let mut sum = 0.0;
                    for i in 0..*n {
                        for c in 0..2 {
                            let sq = st.atol + st.rtol * q[i][c].abs().max(qn[i][c].abs());
                            let sv = st.atol + st.rtol * qd[i][c].abs().max(vn[i][c].abs());
                            let aq = e_sum * (qd[i].amax() + h * s) * h / sq;
                            let av = e_sum * s * h / sv;
                            sum += aq * aq + av * av;
                        }
                    }
                    let scale = (sum / (4 * n) as f64).sqrt();
                    qe.cmp(g, *c, scale, 64.0 * unit * kap, || {
                        format!("case {k} err (rtol {:e})", st.rtol)
                    });
                }
            }
        }
        let off = packed.nets[k].robot_offset as usize;
        let tol = 64.0 * unit * kap;
        for i in 0..*n {
            let r = &out[4 * (off + i)..4 * (off + i) + 4];
            let sq = q[i].amax() + h * qd[i].amax() + h * h * s;
            let sv = qd[i].amax() + h * s;
            for c in 0..2 {
                qq.cmp(r[c] as f64, qn[i][c], sq, tol, || {
                    format!("case {k} robot {i} q{c}")
                });
                qv.cmp(r[2 + c] as f64, vn[i][c], sv, tol, || {
                    format!("case {k} robot {i} qd{c}")
                });
            }
        }
    }
    Ok(vec![qq, qv, ok, qe])
}

/// metrics sample: recorded random sample sequences through MetricAccumulator::sample.
pub fn check_metrics(
    e: &GpuEngine,
    _unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut packed = Packed::default();
    let mut input: Vec<f32> = Vec::new();
    let mut cpu = Vec::new();
    for _ in 0..cases {
        let mut net = random_case(&mut rng);
        let n = net.robots();
        let samples = rng.random_range(5..60);
        net.stepping.dt = 0.01;
        net.stepping.duration = 0.01 * samples as f64 - 0.004; // last step shortened
        let ms = &mut net.metrics;
        if rng.random_bool(0.3) {
            // Window ends on sample times, rounded to f32 as the samples fed to both sides are
            // (the CPU's 1e-9 s window tolerance cannot absorb an f32 rounding).
            let a = rng.random_range(0..samples);
            let b = a + rng.random_range(0..samples);
            ms.t_from = (a as f64 * 0.01) as f32 as f64;
            ms.t_to = (b as f64 * 0.01) as f32 as f64;
        }
        // Window ends rounded to f32, as the sample times fed to both sides are (the CPU's
        // 1e-9 s window tolerance cannot absorb an f32 rounding; real runs never round).
        ms.t_from = ms.t_from as f32 as f64;
        ms.t_to = ms.t_to as f32 as f64;
        let eps = ms.eps_sync;
        let mut p32 = packed.clone();
        let k = p32.push(&net);
        p32.nets[k].trace_offset = input.len() as u32;
        packed = p32;
        let steps = net.stepping.fixed_steps();
        let mut acc = MetricAccumulator::new(net.metrics);
        let base = Vec2::new(0.14, 0.21);
        for s in 0..=steps {
            let t = if s == 0 {
                0.0
            } else if s == steps {
                net.stepping.duration
            } else {
                s as f64 * 0.01
            };
            let dt = if s == 0 {
                0.0
            } else {
                net.stepping.fixed_dt(s - 1)
            };
            let (t, dt) = (t as f32 as f64, dt as f32 as f64);
            // Distances are either well under or well over the thresholds (0.8 eps or >= 1.5
            // eps): a value within f32 round-off of eps may legitimately fall either side.
            let off = |near: bool, rng: &mut ChaCha8Rng| {
                let r = if near {
                    rng.random_range(0.0..0.4 * eps)
                } else {
                    rng.random_range(2.0 * eps..0.05)
                };
                let a = rng.random_range(0.0..2.0 * PI);
                Vec2::new(r * a.cos(), r * a.sin())
            };
            let sync_near = rng.random_bool(0.6);
            let track_near = sync_near && rng.random_bool(0.6);
            let p: Vec<Vec2<f64>> = (0..n)
                .map(|i| {
                    r32(base
                        + if i == 0 || sync_near {
                            off(true, &mut rng)
                        } else {
                            off(false, &mut rng) * 1.0 + Vec2::new(2.0 * eps, 0.0)
                        })
                })
                .collect();
            let p_des = r32(if track_near {
                base + off(true, &mut rng)
            } else {
                base + Vec2::new(0.0, 3.0 * eps) + off(true, &mut rng)
            });
            let tau: Vec<Vec2<f64>> = (0..n)
                .map(|_| {
                    r32(Vec2::new(
                        rng.random_range(-2.0..2.0),
                        rng.random_range(-2.0..2.0),
                    ))
                })
                .collect();
            input.extend_from_slice(&[t as f32, dt as f32, p_des[0] as f32, p_des[1] as f32]);
            for i in 0..n {
                input.extend_from_slice(&f32v(&p[i]));
                input.extend_from_slice(&f32v(&tau[i]));
            }
            acc.sample(t, dt, &p, &p_des, &tau, true);
        }
        cpu.push((acc.finish(0, 0, Status::Ok), steps));
    }
    let init = vec![GpuNetState::zeroed_state(); cases];
    let (_, st) = e.run_test_kernel("test_metrics", &packed, &input, 0, Some(&init))?;
    let mut ql = Quantity::new(
        "metrics sample",
        "lengths (m)",
        "8 U of |P| (0.35 m): distances of rounded points",
    );
    let mut qs = Quantity::new(
        "metrics sample",
        "sums",
        "(S + 8) U: S-term f32 sums of positive terms",
    );
    let mut qt = Quantity::new(
        "metrics sample",
        "tau_peak, times",
        "2 U: max and time stamps are exact copies",
    );
    let mut qo = Quantity::new("metrics sample", "presence", "exact");
    for (k, (c, steps)) in cpu.iter().enumerate() {
        let g = finish(&st[k], None);
        let sum_tol = (*steps as f64 + 8.0) * U;
        let opt = |q: &mut Quantity,
                   qo: &mut Quantity,
                   g: Option<f64>,
                   c: Option<f64>,
                   scale: f64,
                   tol: f64,
                   name: &str| {
            qo.same(g.is_some(), c.is_some(), || format!("case {k} {name}"));
            if let (Some(g), Some(c)) = (g, c) {
                q.cmp(g, c, scale, tol, || format!("case {k} {name}"));
            }
        };
        opt(
            &mut ql,
            &mut qo,
            g.sync_err_max,
            c.sync_err_max,
            0.35,
            8.0 * U,
            "sync_err_max",
        );
        opt(
            &mut ql,
            &mut qo,
            g.sync_err_final,
            c.sync_err_final,
            0.35,
            8.0 * U,
            "sync_err_final",
        );
        opt(
            &mut ql,
            &mut qo,
            g.track_err_final,
            c.track_err_final,
            0.35,
            8.0 * U,
            "track_err_final",
        );
        opt(
            &mut qt,
            &mut qo,
            g.sync_time,
            c.sync_time,
            1.0,
            2.0 * U,
            "sync_time",
        );
        opt(
            &mut qt,
            &mut qo,
            g.track_time,
            c.track_time,
            1.0,
            2.0 * U,
            "track_time",
        );
        opt(
            &mut qt,
            &mut qo,
            g.tau_peak,
            c.tau_peak,
            c.tau_peak.unwrap_or(1.0),
            2.0 * U,
            "tau_peak",
        );
        opt(
            &mut qs,
            &mut qo,
            g.tau_rms,
            c.tau_rms,
            c.tau_rms.unwrap_or(1.0),
            sum_tol,
            "tau_rms",
        );
        let dur = 0.01 * *steps as f64;
        qs.cmp(g.sync_iae, c.sync_iae, dur * 0.35, sum_tol, || {
            format!("case {k} sync_iae")
        });
        qs.cmp(
            g.effort,
            c.effort,
            c.effort.max(1e-30) + dur * 8.0,
            sum_tol,
            || format!("case {k} effort"),
        );
    }
    Ok(vec![ql, qs, qt, qo])
}

impl GpuNetState {
    /// A fresh row.
    pub fn zeroed_state() -> Self {
        bytemuck::Zeroable::zeroed()
    }
}

// ---------------------------------------------------------------------------------------------
// Whole runs.

/// How closely a GPU row must match its CPU row.
#[derive(Clone, Copy, Debug)]
pub struct RowTolerance {
    /// Absolute, on lengths (m).
    pub length: f64,
    /// Relative, on the torque metrics and sums.
    pub rel: f64,
    /// Absolute, on the settle times, in steps.
    pub time_steps: f64,
    /// `dopri5` rows: relative, on the step count (f32 stages move the error estimate, and
    /// with it an accept/reject decision now and then), plus 2 steps.
    pub adaptive_steps: f64,
    /// `dopri5` rows: relative, on the torque metrics, which are sums and means over samples
    /// whose times differ with the step sequence.
    pub adaptive_rel: f64,
}

/// The defaults used by [`check`] and the tests; BENCHMARKS.md has the measured differences.
pub const ROW_TOLERANCE: RowTolerance = RowTolerance {
    length: 2e-5,
    rel: 2e-3,
    time_steps: 2.5,
    adaptive_steps: 0.08,
    adaptive_rel: 1e-2,
};

/// What a `dopri5` row's metrics may move by when only its step sequence changes, measured on
/// the CPU engine itself: `net` at rtol 1e-10 (the row's own error) and at its tolerances
/// scaled by 0.8 and 1.25 (a slightly different sequence of steps, as f32 error estimates
/// give the GPU).
fn step_sequence_references(net: &Network) -> Vec<Metrics> {
    let st = net.stepping;
    let nets: Vec<Network> = [
        (1e-10, 1e-12),
        (st.rtol * 0.8, st.atol * 0.8),
        (st.rtol * 1.25, st.atol * 1.25),
    ]
    .into_iter()
    .map(|(rtol, atol)| {
        let mut n = net.clone();
        n.stepping.rtol = rtol;
        n.stepping.atol = atol;
        n
    })
    .collect();
    cpu::run_batch(&nets)
}

/// Compares rows quantity by quantity into `qs` (created when empty).
///
/// `dopri5` rows take other steps on the GPU than on the CPU (its f32 error estimates decide
/// some rejections differently), and their metrics are maxima, sums and means over samples
/// at the step times, so each quantity may differ by what the step sequence itself changes,
/// on top of the fixed-step tolerance: twice the largest error, against a run at rtol 1e-10,
/// of the CPU row and of its runs at its tolerances scaled by 0.8 and 1.25
/// ([`step_sequence_references`]): the GPU's row must be as accurate as a CPU run at about
/// those tolerances, not equal to one sequence of steps. Sums over steps (`sync_iae`,
/// `effort`) may also differ as Riemann sums over other partitions do (`dt` times 4x the
/// integrand's peak), and `tau_rms`, a mean over samples, by half the change of a mean square
/// over other sample times and counts. Maxima and the final values are taken at shared times
/// (t = 0, pulse edges, the end) or at smooth extrema, except where a metric window starts
/// between samples: the random dopri5 rows of the tests and `check` use the whole run.
pub fn compare_rows(
    nets: &[Network],
    gpu: &[Metrics],
    cpu: &[Metrics],
    tol: RowTolerance,
    qs: &mut Vec<Quantity>,
) {
    if qs.is_empty() {
        *qs = vec![
            Quantity::new(
                "run_batch",
                "status, steps",
                "exact; dopri5 steps within 8 % + 2 (measured up to 5.3 %: pd_plus at rtol 1e-5)",
            ),
            Quantity::new(
                "run_batch",
                "sync/track err",
                "abs 2e-5 m: f32 state drift over a run (measured); dopri5 + its step-sequence spread",
            ),
            Quantity::new("run_batch", "sync_iae", "abs 2e-5 m x duration; dopri5 as above"),
            Quantity::new(
                "run_batch",
                "tau_peak/rms",
                "rel 2e-3 (measured f32 drift, x10); dopri5 rel 1e-2 + its step-sequence spread",
            ),
            Quantity::new("run_batch", "effort", "rel 2e-3; dopri5 rel 1e-2 + its step-sequence spread"),
            Quantity::new(
                "run_batch",
                "sync/track time",
                "2.5 steps, or inside the CPU's times with the threshold -+ the length tolerance",
            ),
        ];
    }
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        let net = &nets[k];
        let adaptive = net.stepping.method == Method::Dopri5;
        // What the step sequence alone moves each quantity by (0 for fixed-step rows).
        let references = if adaptive {
            step_sequence_references(net)
        } else {
            Vec::new()
        };
        // Twice the largest error (distance from the rtol 1e-10 run) of a CPU run at about
        // this tolerance: the GPU's answer must be as accurate as the CPU engine's.
        let own = |f: fn(&Metrics) -> Option<f64>| match references.split_first() {
            Some((tight, near)) if tight.status == c.status => std::iter::once(c)
                .chain(near.iter().filter(|r| r.status == c.status))
                .filter_map(|r| Some(2.0 * (f(r)? - f(tight)?).abs()))
                .fold(0.0, f64::max),
            _ => 0.0,
        };
        if adaptive {
            qs[0].same(g.status, c.status, || format!("row {k} (dopri5) status"));
            let slack = 2.0 + tol.adaptive_steps * c.steps as f64;
            qs[0].cmp(g.steps as f64, c.steps as f64, slack, 1.0, || {
                format!("row {k} (dopri5) steps")
            });
        } else {
            qs[0].same((g.status, g.steps), (c.status, c.steps), || {
                format!("row {k}")
            });
        }
        let rel = if adaptive { tol.adaptive_rel } else { tol.rel };
        let len = |q: &mut Quantity, f: fn(&Metrics) -> Option<f64>, name: &str| match (f(g), f(c))
        {
            (Some(a), Some(b)) => {
                q.cmp(a, b, 1.0, tol.length + own(f), || format!("row {k} {name}"))
            }
            (a, b) => q.same(a.is_some(), b.is_some(), || {
                format!("row {k} {name} presence")
            }),
        };
        len(&mut qs[1], |m| m.sync_err_max, "sync_err_max");
        len(&mut qs[1], |m| m.sync_err_final, "sync_err_final");
        len(&mut qs[1], |m| m.track_err_final, "track_err_final");
        let d = net.stepping.duration;
        // Sums over the steps are Riemann sums over other partitions: two with steps of at most
        // dt differ by up to dt times the integrand's total variation, taken as 4x its peak.
        let (dt, n) = (net.stepping.dt, net.robots() as f64);
        let partition = |peak: Option<f64>| {
            if adaptive {
                4.0 * dt * peak.unwrap_or(0.0)
            } else {
                0.0
            }
        };
        let tau_sq_peak = c.tau_peak.map(|p| 2.0 * n * p * p);
        qs[2].cmp(
            g.sync_iae,
            c.sync_iae,
            d,
            tol.length + (own(|m| Some(m.sync_iae)) + partition(c.sync_err_max)) / d,
            || format!("row {k} sync_iae"),
        );
        let rms_scale = c.tau_rms.unwrap_or(1.0).abs().max(1e-3);
        // A mean over samples at other times, and a few more or fewer of them: half the
        // relative change of the mean square.
        let resampled = match (c.tau_peak, c.tau_rms) {
            (Some(p), Some(r)) if adaptive && r > 0.0 => {
                let share = (g.steps as f64 - c.steps as f64).abs() / (c.steps as f64 + 1.0);
                0.5 * (4.0 * dt / d + share) * (p / r).powi(2)
            }
            _ => 0.0,
        };
        for (a, b, name, extra) in [
            (
                g.tau_peak,
                c.tau_peak,
                "tau_peak",
                own(|m| m.tau_peak) / c.tau_peak.unwrap_or(1.0).abs().max(1e-3),
            ),
            (
                g.tau_rms,
                c.tau_rms,
                "tau_rms",
                own(|m| m.tau_rms) / rms_scale + resampled,
            ),
        ] {
            match (a, b) {
                (Some(a), Some(b)) => qs[3].cmp(a, b, b.abs().max(1e-3), rel + extra, || {
                    format!("row {k} {name}")
                }),
                (a, b) => qs[3].same(a.is_some(), b.is_some(), || {
                    format!("row {k} {name} presence")
                }),
            }
        }
        let scale = c.effort.abs().max(1e-6);
        qs[4].cmp(
            g.effort,
            c.effort,
            scale,
            rel + (own(|m| Some(m.effort)) + partition(tau_sq_peak)) / scale,
            || format!("row {k} effort"),
        );
        for which in [Threshold::Sync, Threshold::Track] {
            compare_settle_time(net, which, g, c, tol, k, &mut qs[5]);
        }
    }
}

/// Which threshold a settle time watches.
#[derive(Clone, Copy)]
enum Threshold {
    Sync,
    Track,
}

impl Threshold {
    fn time(self, m: &Metrics) -> Option<f64> {
        match self {
            Threshold::Sync => m.sync_time,
            Threshold::Track => m.track_time,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Threshold::Sync => "sync_time",
            Threshold::Track => "track_time",
        }
    }
    /// `net` with this threshold moved by `delta` (m).
    fn moved(self, net: &Network, delta: f64) -> Network {
        let mut n = net.clone();
        match self {
            Threshold::Sync => n.metrics.eps_sync += delta,
            Threshold::Track => n.metrics.eps_track += delta,
        }
        n
    }
}

/// A settle time agrees when it is within `tol.time_steps` steps of the CPU's, or else within
/// the times the CPU finds with the threshold moved by the length tolerance either way: an error
/// that hovers at its threshold may cross it many steps apart under a drift the lengths allow.
fn compare_settle_time(
    net: &Network,
    which: Threshold,
    g: &Metrics,
    c: &Metrics,
    tol: RowTolerance,
    k: usize,
    q: &mut Quantity,
) {
    let dt = net.stepping.dt;
    let name = which.name();
    let (tg, tc) = (which.time(g), which.time(c));
    match (tg, tc) {
        (Some(a), Some(b)) if (a - b).abs() <= tol.time_steps * dt => {
            return q.cmp(a, b, dt, tol.time_steps, || format!("row {k} {name}"));
        }
        (None, None) => return q.same(true, true, String::new),
        _ => {}
    }
    // Never settling is settling at infinity; a looser threshold settles no later.
    let at = |delta: f64| {
        let row = cpu::run_batch(std::slice::from_ref(&which.moved(net, delta)));
        which.time(&row[0]).unwrap_or(f64::INFINITY)
    };
    let (a, b) = (at(tol.length), at(-tol.length));
    let (early, late) = (a.min(b), a.max(b));
    let what = || {
        format!(
            "row {k} {name} (cpu, threshold -+{:e} m: {early} to {late} s; never settling is inf)",
            tol.length
        )
    };
    match tg {
        None => q.same(true, late.is_infinite(), what),
        Some(t) => q.cmp(t, t.clamp(early, late), dt, tol.time_steps, what),
    }
}

/// Runs every kernel against the CPU reference on fresh random inputs drawn from `seed`, and a
/// small batch of whole runs (paper experiment, random networks, a diverging pd_plus, a
/// singular robot) against `cpu::run_batch`.
pub fn check(engine: &GpuEngine, seed: u64) -> CheckReport {
    let mut quantities = Vec::new();
    let failed = |kernel: &'static str, e: GpuError| {
        let mut q = Quantity::new(kernel, "kernel ran", "must run");
        q.cases = 1;
        q.failures = 1;
        q.worst = Some(e.0);
        q
    };
    let unit = match check_trig(engine, 4096) {
        Ok(q) => {
            let u = q.max_abs.max(U);
            quantities.push(q);
            u
        }
        Err(e) => {
            quantities.push(failed("device trig", e));
            U
        }
    };
    type KernelCheck = fn(&GpuEngine, f64, u64, usize) -> Result<Vec<Quantity>, GpuError>;
    let runs: [(&'static str, KernelCheck, usize); 6] = [
        ("forward_kinematics", check_forward_kinematics, 512),
        ("reduced_dynamics", check_reduced_dynamics, 512),
        ("desired", check_desired, 512),
        ("network_accelerations", check_network_accelerations, 128),
        ("rk_step", check_rk_step, 128),
        ("metrics sample", check_metrics, 64),
    ];
    for (i, (name, f, n)) in runs.iter().enumerate() {
        match f(engine, unit, seed.wrapping_add(i as u64), *n) {
            Ok(q) => quantities.extend(q),
            Err(e) => quantities.push(failed(name, e)),
        }
    }
    let nets = check_batch(seed, 24, 0.5);
    let cpu = cpu::run_batch(&nets);
    // The small random batch runs in the generic step pipeline; the paper's rows once more in
    // pipelines specialised to them (constant law, method, robots; no pulses, no trace).
    match engine.run_batch_with(&nets, u64::MAX) {
        Ok(gpu) => {
            let mut qs = Vec::new();
            compare_rows(&nets, &gpu, &cpu, ROW_TOLERANCE, &mut qs);
            quantities.extend(qs);
        }
        Err(e) => quantities.push(failed("run_batch", e)),
    }
    let paper = &nets[..PAPER_ROWS];
    match engine.run_batch_with(paper, 0) {
        Ok(gpu) => {
            let mut qs = Vec::new();
            compare_rows(paper, &gpu, &cpu[..PAPER_ROWS], ROW_TOLERANCE, &mut qs);
            for q in qs.iter_mut() {
                q.kernel = "run_batch specialised";
            }
            quantities.extend(qs);
        }
        Err(e) => quantities.push(failed("run_batch specialised", e)),
    }
    CheckReport {
        adapter: engine.adapter_summary(),
        seed,
        quantities,
    }
}

/// Rows of [`check_batch`] before the random networks.
pub const PAPER_ROWS: usize = 7;

/// `net` under `dopri5` at tolerances `rtol`, `atol` (f32-representable, as the GPU sees them).
pub fn with_dopri5(mut net: Network, rtol: f64, atol: f64) -> Network {
    net.stepping.method = Method::Dopri5;
    net.stepping.rtol = rtol as f32 as f64;
    net.stepping.atol = atol as f32 as f64;
    net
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

/// A batch for whole-run comparisons: the paper's experiment (ode3 and rk4), a diverging
/// pd_plus at the paper's step (MODEL.md 4), an unassemblable robot (L5 = 0.6), the paper's
/// network under dopri5 at the GPU's tightest tolerances, at loose ones with a pulse whose edges
/// are breakpoints, and giving up; then `random` random networks of `duration` s, every third
/// under dopri5 at tolerances drawn from the tightest to loose ones.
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
    let tightest = (super::DOPRI5_MIN_RTOL, super::DOPRI5_MIN_ATOL);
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
    };
    for k in 0..random {
        let net = random_network(&mut rng, &o);
        nets.push(if k % 3 == 2 {
            let (rtol, atol) = [tightest, (1e-4, 1e-6), (1e-3, 1e-5)][rng.random_range(0..3)];
            // Not wrapped: a loop chattering on the +-pi switch is ill-posed under dopri5.
            let mut net = with_dopri5(net, rtol, atol);
            net.wrap_errors = false;
            net.metrics.t_from = 0.0;
            net.metrics.t_to = f64::INFINITY;
            net
        } else {
            net
        });
    }
    nets
}
