//! The checks: each test kernel against its CPU twin on random inputs.

use super::cases::Cases;
use super::fixtures::{
    adaptive_method, random_case, random_integrals, random_path, random_q, random_robot,
    random_state, single,
};
use super::harness::{
    as_floats, f32v, r32, AccelNet, AccelRobot, DesiredOut, DynamicsOut, PoseOut, StepNet,
    StepRobot, TrigOut,
};
use super::tolerance::{accel_scale, ik_kappa, kappa, z_rate_scale, Quantity, U};
use crate::engine::cpu::Reference;
use crate::engine::gpu::layout::side_code;
use crate::engine::gpu::packing::Packed;
use crate::engine::gpu::test_records::{
    GpuAccelIn, GpuDesiredIn, GpuJointStateIn, GpuPoseIn, GpuStepIn, GpuStepStateIn, GpuTrigIn,
};
use crate::engine::gpu::{GpuEngine, GpuError};
use crate::model::robot::{Dynamics, Pose, RobotParams};
use crate::model::Law;
use crate::physics::control::Evaluation;
use crate::physics::disturbance::Side;
use crate::real::Vec2;
use rand::Rng;
use std::f64::consts::PI;

/// The device's trig accuracy: largest absolute error of `sin`, `cos` (arguments in
/// [-2 pi, 2 pi]) and `atan2` (rad) over a dense set of f32 inputs, against f64. Every
/// tolerance below is a multiple of `max(U, this)`: the kernels cannot be more accurate than
/// the functions they are built from, and WGSL lets a device be as coarse as 2^-11.
pub fn check_trig(e: &GpuEngine, cases: usize) -> Result<Quantity, GpuError> {
    let mut args: Vec<GpuTrigIn> = Vec::with_capacity(cases);
    let mut packed = Packed::default();
    for k in 0..cases {
        let x = (-2.0 * PI + 4.0 * PI * (k as f64 + 0.5) / cases as f64) as f32;
        let a = 2.0 * PI * k as f64 / cases as f64 * 7.0;
        let r = 0.05 + 0.5 * ((k * 37) % 101) as f64 / 101.0;
        args.push(GpuTrigIn {
            x,
            y: (r * a.sin()) as f32,
            x_atan: (r * a.cos()) as f32,
        });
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
    let out: Vec<TrigOut> = e.run_per_case("test_trig", &packed_all, as_floats(&args))?;
    let mut q = Quantity::new("device trig", "sin,cos,atan2", "WGSL bound 2^-11 absolute");
    for (a, o) in args.iter().zip(&out) {
        let (x, y, xx) = (a.x as f64, a.y as f64, a.x_atan as f64);
        q.cmp(o.sin, x.sin(), 1.0, 1.0 / 2048.0, || format!("sin({x})"));
        q.cmp(o.cos, x.cos(), 1.0, 1.0 / 2048.0, || format!("cos({x})"));
        let d = crate::physics::control::wrap_angle(o.atan2 - y.atan2(xx));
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

/// forward_kinematics: P, theta3, theta4 at random robots and angles.
pub fn check_forward_kinematics(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, k, cs| {
        let robot = random_robot(rng);
        // One case in 8 cannot assemble (base too long): the flag must agree too.
        let mut robot_case = robot;
        if k % 8 == 7 {
            robot_case.l[4] = 0.6;
        }
        let q = r32(random_q(rng, &robot));
        let rb = RobotParams {
            l: robot_case.l.map(|x| x as f32 as f64),
            ..robot_case
        };
        cs.push(
            &single(robot_case),
            GpuPoseIn { q: f32v(&q) },
            (Pose::checked(&rb, &q, 0.0).ok(), kappa(&rb, &q)),
        );
    })
    .run_per_case::<PoseOut>(e, "test_forward_kinematics")?;
    const R: &str =
        "64 unit kappa: angle rounding 2 pi U, ~10 flops, circle intersection amplified by kappa";
    let mut p = Quantity::new("forward_kinematics", "P (m)", R);
    let mut th = Quantity::new("forward_kinematics", "theta3,4 (rad)", R);
    let mut ok = Quantity::new("forward_kinematics", "assembles", "exact");
    for (k, ((c, kap), o)) in out.iter().enumerate() {
        ok.same(o.assembles, c.is_some(), || format!("case {k}"));
        if let (Some(c), Some(kap)) = (c, kap) {
            let tol = 64.0 * unit * kap;
            let l = 0.5; // m: the scale of every length in a Table I robot
            p.cmp(o.p[0], c.p[0], l, tol, || format!("case {k} x"));
            p.cmp(o.p[1], c.p[1], l, tol, || format!("case {k} y"));
            // theta compared modulo 2 pi (atan2 branch cut at +-pi).
            let d3 = crate::physics::control::wrap_angle(o.theta3 - c.theta3());
            let d4 = crate::physics::control::wrap_angle(o.theta4 - c.theta4());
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

/// reduced_dynamics: D, C, G, J_P, passive rates, `J_P_dot q_dot`.
pub fn check_reduced_dynamics(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let robot = random_robot(rng);
        let rb32 = RobotParams {
            m: robot.m.map(|x| x as f32 as f64),
            l: robot.l.map(|x| x as f32 as f64),
            lc: robot.lc.map(|x| x as f32 as f64),
            inertia: robot.inertia.map(|x| x as f32 as f64),
            g: robot.g as f32 as f64,
        };
        let q = r32(random_q(rng, &robot));
        let qd = r32(Vec2::new(
            rng.random_range(-10.0..10.0),
            rng.random_range(-10.0..10.0),
        ));
        let input = GpuJointStateIn {
            q: f32v(&q),
            q_dot: f32v(&qd),
            z: [0.0; 2],
        };
        let dy = Dynamics::checked(&rb32, &q, &qd, 1e-6).expect("kappa <= 10");
        let cpu = (dy, kappa(&rb32, &q).unwrap(), qd.amax(), rb32);
        cs.push(&single(robot), input, cpu);
    })
    .run_per_case::<DynamicsOut>(e, "test_reduced_dynamics")?;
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
    let mut qa = Quantity::new(
        "reduced_dynamics",
        "J'q_dot (m/s^2)",
        "64 unit kappa^3 of (L1 + L3) |q_dot|^2: rho twice, rho_dot",
    );
    for (k, ((dy, kap, qdmax, rb), o)) in out.iter().enumerate() {
        let dmax = dy.d.amax();
        let gscale = rb.g
            * (rb.m[0] * rb.lc[0]
                + rb.m[2] * (rb.l[0] + rb.lc[2])
                + rb.m[1] * rb.lc[1]
                + rb.m[3] * (rb.l[1] + rb.lc[3]));
        for r in 0..2 {
            for c in 0..2 {
                qd.cmp(
                    o.d[r][c],
                    dy.d[(r, c)],
                    dmax,
                    64.0 * unit * kap * kap,
                    || format!("case {k} D{r}{c}"),
                );
                qc.cmp(
                    o.c[r][c],
                    dy.c[(r, c)],
                    dmax * qdmax.max(1e-3),
                    64.0 * unit * kap.powi(3),
                    || format!("case {k} C{r}{c}"),
                );
                qj.cmp(
                    o.jp[r][c],
                    dy.jp[(r, c)],
                    rb.l[0] + rb.l[2],
                    64.0 * unit * kap,
                    || format!("case {k} J{r}{c}"),
                );
            }
            qg.cmp(o.g[r], dy.g[r], gscale, 64.0 * unit * kap, || {
                format!("case {k} G{r}")
            });
            qp.cmp(
                o.passive_rates[r],
                dy.passive_rates[r],
                qdmax.max(1e-3),
                64.0 * unit * kap * kap,
                || format!("case {k} passive{r}"),
            );
            qa.cmp(
                o.jp_dot_q_dot[r],
                dy.jp_dot_q_dot[r],
                (rb.l[0] + rb.l[2]) * qdmax.max(1e-3).powi(2),
                64.0 * unit * kap.powi(3),
                || format!("case {k} J_P_dot q_dot {r}"),
            );
        }
    }
    Ok(vec![qd, qc, qg, qj, qp, qa])
}

/// desired: P_des, q_des and its rates at random times (before, across and after t_final).
pub fn check_desired(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let robot = random_robot(rng);
        let rb32 = RobotParams {
            l: robot.l.map(|x| x as f32 as f64),
            ..robot
        };
        // Every shape (the paper's circle among them), up to a tenth past its end.
        let traj = random_path(rng);
        let t = (rng.random_range(0.0..1.1) * traj.t_final) as f32 as f64;
        // The scale of the rates: their largest values along the whole path.
        let (pd, pdd) = (0..=64)
            .map(|k| traj.point(traj.t_final * k as f64 / 64.0))
            .fold((0.0f64, 0.0f64), |(a, b), (_, v, acc)| {
                (a.max(v.norm()), b.max(acc.norm()))
            });
        let d = traj.desired_checked(&rb32, t);
        let kap = d.map_or(1.0, |d| ik_kappa(&rb32, &d.q, &d.p));
        let mut net = single(robot);
        net.trajectory = traj;
        cs.push(
            &net,
            GpuDesiredIn { t: t as f32 },
            (d, kap, pd, pdd.max(pd * pd)),
        );
    })
    .run_per_case::<DesiredOut>(e, "test_desired")?;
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
    for (k, ((d, kap, pd, pdd), o)) in out.iter().enumerate() {
        ok.same(o.reachable, d.is_some(), || format!("case {k}"));
        let Some(d) = d else { continue };
        let l1 = 0.08;
        for c in 0..2 {
            qp.cmp(o.p[c], d.p[c], 0.25, 16.0 * unit, || {
                format!("case {k} p{c}")
            });
            qq.cmp(o.q[c], d.q[c], PI, 64.0 * unit * kap, || {
                format!("case {k} q{c}")
            });
            // A solve of condition kappa errs relative to the solution as well as to the data:
            // near the workspace edge |q_ddot| grows like kappa^3 and that term dominates.
            qv.cmp(
                o.q_dot[c],
                d.q_dot[c],
                pd / l1 + d.q_dot[c].abs(),
                64.0 * unit * kap,
                || format!("case {k} qd{c}"),
            );
            qa.cmp(
                o.q_ddot[c],
                d.q_ddot[c],
                kap * pdd / (l1 * l1) + d.q_ddot[c].abs(),
                64.0 * unit * kap,
                || format!("case {k} qdd{c}"),
            );
        }
    }
    Ok(vec![qp, qq, qv, qa, ok])
}

/// network_accelerations: q_ddot, tau, P of every robot, P_des, at random networks and states.
pub fn check_network_accelerations(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let net = random_case(rng);
        let n = net.robots();
        let (q, qd) = random_state(rng, &net);
        let z = random_integrals(rng, &net);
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
        let head = GpuAccelIn {
            t: t as f32,
            side: side_code(side) as f32,
        };
        let states: Vec<_> = (0..n)
            .map(|i| GpuJointStateIn {
                q: f32v(&q[i]),
                q_dot: f32v(&qd[i]),
                z: f32v(&z[i]),
            })
            .collect();
        let mut reference = Reference::new(&net);
        reference.set_integrals(&z);
        let out = reference
            .evaluate(t, side, &q, &qd, Evaluation::Sample)
            .cloned();
        let z_dot = reference.integral_rates().to_vec();
        let ok = out.is_some();
        let out = out.unwrap_or_else(|| crate::physics::control::RhsOut::new(n));
        let (s, kap) = accel_scale(&net, &q, &qd, &z, t);
        let cpu = (net.clone(), out, ok, s, kap, (q, qd), z_dot);
        cs.push_network(&net, head, &states, cpu);
    })
    .run_per_network::<AccelRobot, AccelNet>(e, "test_network_accelerations")?;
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
    let mut qz = Quantity::new(
        "network_accelerations",
        "z_dot: pid's e (rad), adaptive's m^_dot (kg/s)",
        "64 unit of 4 pi (pid: the angles it differences); 64 unit kappa of gamma |Y| |D^^-1| |s| (adaptive)",
    );
    for (k, ((net, o, good, s, kap, (q, qd), z_dot), g, robots)) in out.iter().enumerate() {
        ok.same(g.ok, *good, || format!("case {k}"));
        if !good {
            continue;
        }
        // One state per robot of `net`.
        for (i, qd) in qd.iter().enumerate() {
            let r = &robots[i];
            let dy = Dynamics::checked(&net.robot, &net.q0[0], &Vec2::zeros(), 1e-6).ok();
            let dscale = dy.map_or(0.07, |d| d.d.amax()).max(0.07);
            let tau_scale = dscale * s + 0.07 * 2.0 * qd.amax() * qd.amax().max(1.0) + 2.0;
            let tol = 64.0 * unit * kap;
            for c in 0..2 {
                qa.cmp(r.q_ddot[c], o.q_ddot[i][c], *s, tol, || {
                    format!("case {k} robot {i} qdd{c}")
                });
                qt.cmp(r.tau[c], o.tau[i][c], tau_scale, tol, || {
                    format!("case {k} robot {i} tau{c}")
                });
                qp.cmp(r.p[c], o.p[i][c], 0.5, 64.0 * unit * kap, || {
                    format!("case {k} robot {i} p{c}")
                });
                if let Some(zd) = z_dot.get(i) {
                    // pid's rate is the errors, which no solve amplifies.
                    let sz = z_rate_scale(net, &q[i], qd, i, *s);
                    let tz = match net.law {
                        Law::Adaptive => 64.0 * unit * kap,
                        _ => 64.0 * unit,
                    };
                    qz.cmp(r.z_dot[c], zd[c], sz, tz, || {
                        format!("case {k} robot {i} e{c}")
                    });
                }
            }
        }
        for (c, &gc) in g.p_des.iter().enumerate() {
            qp.cmp(gc, o.p_des[c], 0.5, 64.0 * unit, || {
                format!("case {k} p_des{c}")
            });
        }
    }
    Ok(vec![qa, qt, qp, qz, ok])
}

/// rk_step: one step of every method from random states, and for the adaptive ones the error
/// norm.
pub fn check_rk_step(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    let out = Cases::draw(seed, cases, |rng, case, cs| {
        let mut net = random_case(rng);
        if case % 3 == 0 {
            // Each adaptive method in turn, at tolerances from the GPU's tightest to loose ones.
            let st = &mut net.stepping;
            st.method = adaptive_method(case / 3);
            st.rtol = [1e-5, 1e-4, 1e-3][rng.random_range(0..3)] as f32 as f64;
            st.atol = (st.rtol * 1e-2) as f32 as f64;
        }
        let n = net.robots();
        let (q, qd) = random_state(rng, &net);
        let z = random_integrals(rng, &net);
        let t = (rng.random_range(0..90) as f64 * 0.01) as f32 as f64;
        let h = net.stepping.dt as f32 as f64;
        // A stage time on a pulse edge in exact arithmetic (t = k 0.01, dyadic edges) is a few
        // f32 ulps off it once t and h are rounded to f32: the CPU, given those rounded values,
        // takes them as the exact times, and its 1e-9 s edge tolerance can put the stage on the
        // other side of the edge from the GPU's (its tolerance is a few ulps of t, `edge_tol`,
        // for exactly this; seen: a c = 1 stage 4.7e-9 s past the end of a 3.2 N push, q_dot_new
        // 4.5 % apart). Whole runs hold the two sides together (`pulses_beside_a_stage_time`);
        // here such a case is not compared.
        let edge_tol = 1e-9 + 8.0 * f32::EPSILON as f64 * (t + h);
        let on_edge = crate::physics::integrate::tableau(net.stepping.method)
            .c
            .iter()
            .any(|c| {
                let ts = t + c * h;
                net.disturbances.iter().any(|d| {
                    [d.t0, d.t0 + d.duration]
                        .iter()
                        .any(|e| (ts - e).abs() <= edge_tol)
                })
            });
        if on_edge {
            return;
        }
        let mut reference = Reference::new(&net);
        reference.set_integrals(&z);
        let Some(out) = reference.evaluate(t, Side::Right, &q, &qd, Evaluation::Sample) else {
            return;
        };
        let qdd0: Vec<_> = out.q_ddot.iter().map(|x| r32(*x)).collect();
        let zd0: Vec<_> = reference.integral_rates().iter().map(|x| r32(*x)).collect();
        let (ok, q_new, qd_new) = match reference.step(t, h, &q, &qd, &qdd0, &zd0) {
            Some((q_new, qd_new)) => (true, q_new.to_vec(), qd_new.to_vec()),
            None => (false, vec![Vec2::zeros(); n], vec![Vec2::zeros(); n]),
        };
        let z_new = reference.stepped_integrals().to_vec();
        let err =
            (ok && net.stepping.method.is_adaptive()).then(|| reference.error_norm(t, h, &q, &qd));
        // Wrapped errors switch by 2 pi at +-pi: a stage within f32 reach of the switch lands
        // on either side in either engine, and there the step is not a function of its inputs
        // (README, Engines). Such a case (one whose step moves by more than 1e-3 when the
        // angles move by 1e-6 rad, a few f32 ulps) is not compared.
        if ok && net.wrap_errors {
            let jumps = [1e-6, -1e-6].into_iter().any(|eps| {
                let qp: Vec<_> = q.iter().map(|x| *x + Vec2::new(eps, eps)).collect();
                reference
                    .step(t, h, &qp, &qd, &qdd0, &zd0)
                    .is_some_and(|(_, v)| {
                        v.iter()
                            .zip(&qd_new)
                            .any(|(a, b)| (a - b).amax() > 1e-3 * (1.0 + b.amax()))
                    })
            });
            if jumps {
                return;
            }
        }
        let (s, kap) = accel_scale(&net, &q, &qd, &z, t);
        let head = GpuStepIn {
            t: t as f32,
            h: h as f32,
        };
        let states: Vec<_> = (0..n)
            .map(|i| GpuStepStateIn {
                q: f32v(&q[i]),
                q_dot: f32v(&qd[i]),
                q_ddot: f32v(&qdd0[i]),
                z: f32v(&z[i]),
                z_dot: f32v(zd0.get(i).unwrap_or(&Vec2::zeros())),
            })
            .collect();
        let zs = (z, zd0, z_new);
        let cpu = (n, q_new, qd_new, ok, s, kap, h, q, qd, err, net.clone(), zs);
        cs.push_network(&net, head, &states, cpu);
    })
    .run_per_network::<StepRobot, StepNet>(e, "test_rk_step")?;
    let mut qq = Quantity::new(
        "rk_step",
        "q_new (rad)",
        "64 unit kappa of |q| + h |q_dot| + h^2 S_acc",
    );
    let mut qv = Quantity::new("rk_step", "q_dot_new", "64 unit kappa of |q_dot| + h S_acc");
    let mut ok = Quantity::new("rk_step", "status", "exact");
    let mut qz = Quantity::new(
        "rk_step",
        "z_new: pid's (rad s), adaptive's m^ (kg)",
        "64 unit kappa of |z| + h (4 pi, or adaptive's gamma |Y| |D^^-1| |s|)",
    );
    let mut qe = Quantity::new(
        "rk_step",
        "error norm",
        "64 unit kappa of the norm of sum |e_s| (k_s scales) h / sc",
    );
    for (k, ((n, qn, vn, good, s, kap, h, q, qd, err, net, (z, zd0, zn)), net_out, robots)) in
        out.iter().enumerate()
    {
        let st = &net.stepping;
        ok.same(net_out.ok, *good, || format!("case {k}"));
        if !good {
            continue;
        }
        if let Some(err) = err {
            let g = net_out.err;
            match err {
                None => qe.same(g, -1.0, || format!("case {k} end singular")),
                Some(c) => {
                    // Each stage's velocity errs like q_dot + h S, its acceleration like S; the
                    // norm adds them up with weights |e_s| h over the component scales.
                    let e_sum: f64 = crate::physics::integrate::tableau(st.method)
                        .e
                        .iter()
                        .map(|x| x.abs())
                        .sum();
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
                    // The integrals' terms, each rate `e` erring like the angles it differences.
                    let mut count = (4 * n) as f64;
                    for (i, zi) in z.iter().enumerate().take(zn.len()) {
                        for c in 0..2 {
                            let sz = st.atol + st.rtol * zi[c].abs().max(zn[i][c].abs());
                            let rate = z_rate_scale(net, &q[i], &qd[i], i, *s);
                            let az = e_sum * (zd0[i].amax() + rate) * h / sz;
                            sum += az * az;
                            count += 1.0;
                        }
                    }
                    let scale = (sum / count).sqrt();
                    qe.cmp(g, *c, scale, 64.0 * unit * kap, || {
                        format!("case {k} err (rtol {:e})", st.rtol)
                    });
                }
            }
        }
        let tol = 64.0 * unit * kap;
        for i in 0..*n {
            let r = &robots[i];
            let sq = q[i].amax() + h * qd[i].amax() + h * h * s;
            let sv = qd[i].amax() + h * s;
            for c in 0..2 {
                qq.cmp(r.q_new[c], qn[i][c], sq, tol, || {
                    format!("case {k} robot {i} q{c}")
                });
                qv.cmp(r.q_dot_new[c], vn[i][c], sv, tol, || {
                    format!("case {k} robot {i} qd{c}")
                });
                if let Some(zc) = zn.get(i) {
                    let sz = z[i].amax() + h * z_rate_scale(net, &q[i], &qd[i], i, *s);
                    qz.cmp(r.z_new[c], zc[c], sz, tol, || {
                        format!("case {k} robot {i} z{c}")
                    });
                }
            }
        }
    }
    Ok(vec![qq, qv, qz, ok, qe])
}
