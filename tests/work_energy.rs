//! Work and energy along controlled runs: the work of the controller torques plus that of the
//! end-effector force equals the change of the first-principles mechanical energy, robot by robot.
//! This checks the reported torques against the dynamics. Also: the torques are those of the
//! control laws of MODEL.md 4 as written.

mod common;
use common::reference::{network_accelerations, reduced_dynamics};
use common::*;
use syncsweep::model::{Law, Network};
use syncsweep::physics::disturbance::Side;
use syncsweep::physics::metrics::Status;

const T0: f64 = 0.2;
const TP: f64 = 0.05;
const F: [f64; 2] = [4.0, -3.0];
const PUSHED: usize = 2; // 0-based

fn text(law: &str, dt: f64, duration: f64, initial: &str) -> String {
    format!(
        "[network]\nrobots = 4\nscheme = \"laplacian\"\ntopology = \"ring\"\ncoupling = 1.5\n\
         [control]\nlaw = \"{law}\"\n[integrator]\nmethod = \"rk4\"\ndt = {dt}\nduration = {duration}\n\
         [[disturbance]]\nrobot = {}\nfx = {}\nfy = {}\nt0 = {T0}\nduration = {TP}\n{initial}",
        PUSHED + 1, F[0], F[1]
    )
}

fn force(robot: usize, t: f64, side: Side) -> V2 {
    let on = match side {
        Side::Right => (T0 - 1e-9..T0 + TP - 1e-9).contains(&t),
        Side::Left => t > T0 + 1e-9 && t <= T0 + TP + 1e-9,
    };
    if robot == PUSHED && on {
        V2::new(F[0], F[1])
    } else {
        V2::zeros()
    }
}

/// Power into robot i at a sample: tau . qd + F . P_dot (P_dot from first principles).
fn power(r: &syncsweep::model::robot::RobotParams, q: &V2, qd: &V2, tau: &V2, f: &V2) -> f64 {
    tau.dot(qd) + f.dot(&p_dot(r, q, qd))
}

/// Checks work = energy change per robot. Simpson's rule on each smooth segment between pulse
/// edges (power jumps there; the left limit at an edge is re-evaluated with Side::Left).
fn check(net: &Network, rel_tol: f64) {
    let (m, recs) = record(net);
    assert_eq!(m.status, Status::Ok);
    let r = table1();
    let n = net.robots();
    let edges = [T0, T0 + TP];
    // Segment boundaries (sample indices).
    let mut cuts = vec![0usize];
    for (k, s) in recs.iter().enumerate() {
        if edges.iter().any(|e| (s.t - e).abs() < 1e-9) {
            cuts.push(k);
        }
    }
    cuts.push(recs.len() - 1);
    let mut work = vec![0.0; n];
    let mut abs_work = vec![0.0; n];
    for seg in cuts.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        assert!(
            (b - a) % 2 == 0,
            "Simpson needs an even number of steps per segment"
        );
        let h = recs[a + 1].t - recs[a].t;
        // Left limit at the segment end if it is an edge.
        let end_is_edge = b + 1 < recs.len();
        let left_tau = if end_is_edge {
            let s = &recs[b];
            let out = network_accelerations(net, s.t, Side::Left, &s.q, &s.qd).unwrap();
            Some(out.tau)
        } else {
            None
        };
        for i in 0..n {
            let p = |k: usize| {
                let s = &recs[k];
                if k == b {
                    if let Some(lt) = &left_tau {
                        return power(&r, &s.q[i], &s.qd[i], &lt[i], &force(i, s.t, Side::Left));
                    }
                }
                power(
                    &r,
                    &s.q[i],
                    &s.qd[i],
                    &s.tau[i],
                    &force(i, s.t, Side::Right),
                )
            };
            let mut sum = 0.0;
            let mut sabs = 0.0;
            for k in a..=b {
                let w = if k == a || k == b {
                    1.0
                } else if (k - a) % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let v = p(k);
                sum += w * v;
                sabs += w * v.abs();
            }
            work[i] += sum * h / 3.0;
            abs_work[i] += sabs * h / 3.0;
        }
    }
    let first = &recs[0];
    let last = recs.last().unwrap();
    for i in 0..n {
        let de = energy(&r, &last.q[i], &last.qd[i]) - energy(&r, &first.q[i], &first.qd[i]);
        let err = (de - work[i]).abs();
        assert!(
            err <= rel_tol * abs_work[i],
            "robot {i}: dE = {de}, work = {}, |err| = {err}, int|P| = {}",
            work[i],
            abs_work[i]
        );
    }
}

#[test]
fn work_equals_energy_change_computed_torque() {
    // rk4 at dt = 5e-4: state error ~(h * 30 rad/s)^4 ~ 1e-8 relative at worst; Simpson error
    // ~h^4 |P''''| ~ 1e-9 relative. Tolerance 1e-6 of the integral of |power|; a torque wrong by
    // its gravity part (~0.5 N m) misses by ~1e-2.
    let net = net(&text("computed_torque", 5e-4, 1.0, ""), 0); // Table II initial angles
    check(&net, 1e-6);
    let r = table1();
    let q = my_ik(&r, &p_des(0.0)).unwrap();
    let init = explicit_initial(
        &[q, q + V2::new(0.2, -0.1), q, q],
        &[
            V2::new(1.0, 0.0),
            V2::zeros(),
            V2::zeros(),
            V2::new(0.0, -1.0),
        ],
    );
    check(&net_from(&text("computed_torque", 5e-4, 1.0, &init)), 1e-6);
}

#[test]
fn work_equals_energy_change_pd_plus() {
    // pd_plus is stiff (pole ~Kd/lambda_min(D) ~ 1e4 1/s) and the initial velocity errors excite
    // that mode: Simpson over a transient of time constant 1e-4 s needs h << 1e-4 (at dt = 5e-5
    // the quadrature alone missed by 6e-5 relative). rk4 at dt = 1e-5 (h * 1e4 = 0.1); 0.3 s.
    let r = table1();
    let q = my_ik(&r, &p_des(0.0)).unwrap();
    let init = explicit_initial(
        &[q, q + V2::new(0.2, -0.1), q, q],
        &[
            V2::new(1.0, 0.0),
            V2::zeros(),
            V2::zeros(),
            V2::new(0.0, -1.0),
        ],
    );
    check(&net_from(&text("pd_plus", 1e-5, 0.3, &init)), 1e-6);
}

fn net_from(t: &str) -> Network {
    net(t, 0)
}

#[test]
fn torques_are_the_control_laws_as_written() {
    // tau_i recomputed here from MODEL.md 4 with q_r_ddot = W q_ddot + b q_des_ddot from the
    // sample's accelerations, and the plant D q_ddot + C q_dot + G = tau + J_P^T F.
    for law in ["computed_torque", "pd_plus"] {
        let dt = if law == "pd_plus" { 5e-5 } else { 1e-3 };
        let net = net(&text(law, dt, 0.3, ""), 0);
        let (m, recs) = record(&net);
        assert_eq!(m.status, Status::Ok);
        let c = &net.coupling;
        let n = net.robots();
        for s in recs.iter().step_by(10) {
            let des = net.trajectory.desired_checked(&net.robot, s.t).unwrap();
            let (dq, dqd, dqdd) = (V2::from(des.q), V2::from(des.q_dot), V2::from(des.q_ddot));
            let e = errors(&c.m, &c.b, &s.q, &dq);
            let ed = errors(&c.m, &c.b, &s.qd, &dqd);
            for i in 0..n {
                let mut qr_dd = dqdd * c.b[i];
                let mut qr_d = dqd * c.b[i];
                for j in 0..n {
                    qr_dd += s.qdd[j] * c.w[(i, j)];
                    qr_d += s.qd[j] * c.w[(i, j)];
                }
                let dy = reduced_dynamics(&net.robot, &s.q[i], &s.qd[i], 1e-6).unwrap();
                let g = &net.gains[i];
                let pd = V2::from(g.kp).component_mul(&e[i]) + V2::from(g.kd).component_mul(&ed[i]);
                let tau = match net.law {
                    Law::ComputedTorque => dy.d * (qr_dd - pd) + dy.c * s.qd[i] + dy.g,
                    Law::PdPlus => dy.d * qr_dd + dy.c * qr_d + dy.g - pd,
                    Law::Pid | Law::Adaptive => unreachable!("{law} rows run in the plant mode"),
                };
                let scale = 1.0 + tau.norm();
                assert!(
                    (tau - s.tau[i]).norm() < 1e-9 * scale,
                    "{law} robot {i} t {}: {tau:?} vs {:?}",
                    s.t,
                    s.tau[i]
                );
                // The plant: D q_ddot + C q_dot + G = tau + J^T F.
                let f = force(i, s.t, Side::Right);
                let lhs = dy.d * s.qdd[i] + dy.c * s.qd[i] + dy.g;
                assert!((lhs - s.tau[i] - dy.jp.transpose() * f).norm() < 1e-9 * scale);
            }
        }
    }
}
