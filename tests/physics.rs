//! One robot against physics (MODEL.md 1): inertia, Coriolis, gravity, energy, kinematics,
//! singularities. Every expected value comes from the first-principles model in `common`.

mod common;
use common::reference::{
    forward_kinematics, inverse_kinematics, loop_closure, reduced_dynamics, NaDynamics,
};
use common::*;
use nalgebra::{Matrix2, SymmetricEigen, Vector2};
use syncsweep::engine::cpu::simulate;
use syncsweep::model::robot::{RobotParams, Singularity};
use syncsweep::physics::metrics::Status;

const TAU: f64 = std::f64::consts::TAU;
const TOL_SING: f64 = 1e-6;

fn dyn_(r: &RobotParams, q: &V2, qd: &V2) -> NaDynamics {
    reduced_dynamics(r, q, qd, TOL_SING).expect("Table I never singular")
}

#[test]
fn inertia_spd_over_torus_with_table1_eigenvalue_range() {
    let r = table1();
    let n = 96;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..n {
        for j in 0..n {
            let q = V2::new(TAU * i as f64 / n as f64, TAU * j as f64 / n as f64);
            let d = dyn_(&r, &q, &V2::zeros()).d;
            // Symmetry: rho^T D' rho is symmetric up to round-off (~eps |D|).
            assert!(
                (d[(0, 1)] - d[(1, 0)]).abs() <= 1e-14 * d.norm(),
                "asym at {q:?}"
            );
            let ev = SymmetricEigen::new(d).eigenvalues;
            lo = lo.min(ev.min());
            hi = hi.max(ev.max());
            assert!(ev.min() > 0.0, "not PD at {q:?}");
        }
    }
    // MODEL.md 1: eigenvalues in about [1.88e-3, 6.81e-2]; a 96x96 grid gets within ~0.5 %.
    assert!((1.87e-3..=1.90e-3).contains(&lo), "lambda_min {lo}");
    assert!((6.75e-2..=6.82e-2).contains(&hi), "lambda_max {hi}");
}

#[test]
fn kinetic_energy_of_d_matches_first_principles() {
    // 0.5 qd^T D qd must equal the sum of link kinetic energies computed from COM velocities
    // (common::kinetic, independent of D' and rho). Both are exact formulas: round-off 1e-13.
    let r = table1();
    let mut rng = Rng(7);
    for _ in 0..500 {
        let q = V2::new(rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
        let qd = V2::new(rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        let d = dyn_(&r, &q, &qd).d;
        let ke = 0.5 * qd.dot(&(d * qd));
        let ke_ref = kinetic(&r, &q, &qd);
        assert!(
            (ke - ke_ref).abs() <= 1e-12 * ke_ref.max(1e-12),
            "{ke} vs {ke_ref}"
        );
    }
}

#[test]
fn gravity_is_gradient_of_com_potential() {
    // G = dV/dq, V = sum m g y_com: central FD error ~1e-10 N m (see gravity_fd); |G| ~ 0.1-1.
    let r = table1();
    let mut rng = Rng(11);
    for _ in 0..300 {
        let q = V2::new(rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
        let g = dyn_(&r, &q, &V2::zeros()).g;
        let g_ref = gravity_fd(&r, &q);
        assert!((g - g_ref).norm() <= 1e-8, "{g:?} vs {g_ref:?}");
    }
}

/// D_dot along q + s qd by the fourth-order central difference with step h.
fn d_dot_fd(r: &RobotParams, q: &V2, qd: &V2, h: f64) -> Matrix2<f64> {
    let d = |s: f64| dyn_(r, &(q + qd * s), &V2::zeros()).d;
    ((d(h) - d(-h)) * 8.0 - (d(2.0 * h) - d(-2.0 * h))) / (12.0 * h)
}

#[test]
fn d_dot_minus_2c_is_skew_and_c_is_the_lagrangian_coriolis() {
    // Fourth-order central FD at h = 1e-4: truncation h^4/30 |D^(5)| ~ 3e-18 |D^(5)| (a plain
    // central difference at h = 1e-5 left ~1e-9 here, from |d^3 D/ds^3| ~ 50 at fast passive
    // motion), round-off ~ eps |D| / h ~ 1e-13. Tolerance 1e-9 * (|D| |qd| + |C|); a wrong term
    // in C (of order |C|) fails by orders of magnitude.
    let r = table1();
    let mut rng = Rng(3);
    let h = 1e-4;
    for _ in 0..300 {
        let q = V2::new(rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
        let qd = V2::new(rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0));
        let dy = dyn_(&r, &q, &qd);
        let dd = d_dot_fd(&r, &q, &qd, h);
        let n = dd - dy.c * 2.0;
        let scale = dy.d.norm() * qd.norm() + dy.c.norm();
        let sym = (n + n.transpose()).norm();
        assert!(
            sym <= 1e-9 * scale,
            "not skew: {n} sym part {sym} scale {scale} q {q:?} qd {qd:?}"
        );
        // Lagrange: C qd = D_dot qd - 0.5 d/dq (qd^T D qd).
        let mut grad = V2::zeros();
        for k in 0..2 {
            let ke = |s: f64| {
                let mut x = q;
                x[k] += s;
                qd.dot(&(dyn_(&r, &x, &V2::zeros()).d * qd))
            };
            grad[k] = ((ke(h) - ke(-h)) * 8.0 - (ke(2.0 * h) - ke(-2.0 * h))) / (12.0 * h);
        }
        let cq = dd * qd - grad * 0.5;
        assert!(
            (dy.c * qd - cq).norm() <= 1e-9 * scale * qd.norm(),
            "C qd {:?} vs {cq:?}",
            dy.c * qd
        );
    }
}

/// Free motion D q_ddot = -C q_dot - G by classic RK4 with step h, returning the max relative
/// energy deviation (first-principles energy) divided by the largest kinetic energy seen.
fn free_motion_energy_drift(q0: V2, qd0: V2, t_end: f64, h: f64) -> f64 {
    let r = table1();
    let acc = |q: &V2, qd: &V2| -> V2 {
        let dy = dyn_(&r, q, qd);
        dy.d.lu().solve(&(-(dy.c * qd) - dy.g)).unwrap()
    };
    let (mut q, mut qd) = (q0, qd0);
    let e0 = energy(&r, &q, &qd);
    let mut worst = 0.0f64;
    let mut ke_max = kinetic(&r, &q, &qd);
    let steps = (t_end / h).round() as usize;
    for _ in 0..steps {
        let k1v = acc(&q, &qd);
        let k1q = qd;
        let k2q = qd + k1v * (h / 2.0);
        let k2v = acc(&(q + k1q * (h / 2.0)), &k2q);
        let k3q = qd + k2v * (h / 2.0);
        let k3v = acc(&(q + k2q * (h / 2.0)), &k3q);
        let k4q = qd + k3v * h;
        let k4v = acc(&(q + k3q * h), &k4q);
        q += (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0);
        qd += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        worst = worst.max((energy(&r, &q, &qd) - e0).abs());
        ke_max = ke_max.max(kinetic(&r, &q, &qd));
    }
    worst / ke_max
}

#[test]
fn free_motion_conserves_first_principles_energy() {
    // RK4 at h = 2e-4 s over 2 s: global error ~ (h omega)^4 with omega <~ 30 rad/s gives
    // ~1e-9 relative; we require 1e-8 of the largest kinetic energy. A 1 % error in any inertia
    // or in G gives drifts of order 1e-2.
    let states = [
        (V2::new(1.8, 0.15), V2::zeros()),
        (V2::new(0.0, 0.0), V2::new(2.0, -1.0)),
        (V2::new(3.0, 4.0), V2::new(-3.0, 5.0)),
        (
            V2::new(1.5 * std::f64::consts::PI, 1.2 * std::f64::consts::PI),
            V2::new(0.5, 0.5),
        ),
    ];
    for (q0, qd0) in states {
        let drift = free_motion_energy_drift(q0, qd0, 2.0, 2e-4);
        assert!(drift <= 1e-8, "energy drift {drift} from {q0:?} {qd0:?}");
    }
}

#[test]
fn loop_closure_holds_for_random_q() {
    let r = table1();
    let mut rng = Rng(5);
    for _ in 0..1000 {
        let q = V2::new(rng.uniform(-TAU, TAU), rng.uniform(-TAU, TAU));
        let pose = forward_kinematics(&r, &q).unwrap();
        let phi = loop_closure(&r, &q, &pose);
        assert!(phi.norm() <= 1e-15 * 4.0, "phi {phi:?}");
        // Eq. (20) evaluated here, with the distal angles of src's pose.
        let [l1, l2, l3, l4, l5] = r.l;
        let px = l1 * q[0].cos() + l3 * pose.theta3().cos();
        let py = l1 * q[0].sin() + l3 * pose.theta3().sin();
        let dx = l5 + l2 * q[1].cos() + l4 * pose.theta4().cos();
        let dy = l2 * q[1].sin() + l4 * pose.theta4().sin();
        assert!((px - dx).abs() < 1e-15 * 4.0 && (py - dy).abs() < 1e-15 * 4.0);
        // And the pose is the first-principles one (P left of B -> D).
        let mine = my_fk(&r, &q).unwrap();
        assert!(
            (pose.p - mine.p).norm() < 1e-15 * 4.0,
            "{:?} vs {:?}",
            pose.p,
            mine.p
        );
        assert!((pose.b - mine.b).norm() < 1e-16 && (pose.d - mine.d).norm() < 1e-16);
    }
}

#[test]
fn fk_of_ik_is_identity_on_reachable_points() {
    let r = table1();
    let mut rng = Rng(9);
    let mut tested = 0;
    for _ in 0..4000 {
        let p = V2::new(rng.uniform(-0.05, 0.30), rng.uniform(0.10, 0.32));
        let (Some(q), Some(q_ref)) = (inverse_kinematics(&r, &p), my_ik(&r, &p)) else {
            assert!(inverse_kinematics(&r, &p).is_none() == my_ik(&r, &p).is_none());
            continue;
        };
        // The assembly mode of FK (P left of B->D) must be the one IK lands in.
        let b = V2::new(r.l[0] * q[0].cos(), r.l[0] * q[0].sin());
        let d = V2::new(r.l[4] + r.l[1] * q[1].cos(), r.l[1] * q[1].sin());
        let bd = d - b;
        let bp = p - b;
        if bd[0] * bp[1] - bd[1] * bp[0] <= 1e-6 {
            continue;
        }
        tested += 1;
        let w = |x: f64| syncsweep::physics::control::wrap_angle(x);
        assert!(
            w(q[0] - q_ref[0]).abs() < 1e-11 && w(q[1] - q_ref[1]).abs() < 1e-11,
            "IK {q:?} vs {q_ref:?} at {p:?}"
        );
        let back = forward_kinematics(&r, &q).unwrap().p;
        // cond(IK) ~ 1/|sin| near the workspace boundary; 1e-11 m is ~1e5 eps.
        assert!((back - p).norm() < 1e-11, "FK(IK({p:?})) = {back:?}");
    }
    assert!(tested > 1000, "only {tested} points tested");
}

#[test]
fn ik_check_value() {
    // MODEL.md 1: P = (0.193, 0.21) -> q1 = 1.812052, q2 = 0.146404 (6 decimals given).
    let r = table1();
    let q = inverse_kinematics(&r, &Vector2::new(0.193, 0.21)).unwrap();
    assert!((q[0] - 1.812052).abs() < 6e-7, "q1 = {}", q[0]);
    assert!((q[1] - 0.146404).abs() < 6e-7, "q2 = {}", q[1]);
    let mine = my_ik(&r, &Vector2::new(0.193, 0.21)).unwrap();
    assert!((mine - q).norm() < 1e-12, "independent IK {mine:?}");
}

#[test]
fn passive_rates_and_jacobian_match_finite_differences() {
    // Central FD with h = 1e-6 along q + s qd: truncation ~h^2 |q'''| ~ 1e-11, round-off
    // eps/h ~ 2e-10 (angles ~ 1 rad, P ~ 0.3 m); tolerance 2e-8 * (1 + |qd|).
    let r = table1();
    let mut rng = Rng(13);
    let h = 1e-6;
    for _ in 0..500 {
        let q = V2::new(rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
        let qd = V2::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let dy = dyn_(&r, &q, &qd);
        let fp = forward_kinematics(&r, &(q + qd * h)).unwrap();
        let fm = forward_kinematics(&r, &(q - qd * h)).unwrap();
        let w = |x: f64| syncsweep::physics::control::wrap_angle(x);
        let th3d = w(fp.theta3() - fm.theta3()) / (2.0 * h);
        let th4d = w(fp.theta4() - fm.theta4()) / (2.0 * h);
        let tol = 2e-8 * (1.0 + qd.norm());
        assert!(
            (dy.passive_rates[0] - (th3d - qd[0])).abs() < tol,
            "q3_dot {} vs {}",
            dy.passive_rates[0],
            th3d - qd[0]
        );
        assert!((dy.passive_rates[1] - (th4d - qd[1])).abs() < tol, "q4_dot");
        // P_dot = J_P qd, by FD and by first principles.
        let pd_fd = (fp.p - fm.p) / (2.0 * h);
        assert!(
            (dy.jp * qd - pd_fd).norm() < tol,
            "J_P qd {:?} vs {pd_fd:?}",
            dy.jp * qd
        );
        assert!((dy.jp * qd - p_dot(&r, &q, &qd)).norm() < 1e-12 * (1.0 + qd.norm()));
    }
}

fn wide_base() -> RobotParams {
    let mut r = table1();
    r.l[4] = 0.6;
    r
}

#[test]
fn unassemblable_and_parallel_singular_configurations_are_detected() {
    let r = wide_base();
    // q = (0, 0): B = (0.08, 0), D = (0.7, 0), |BD| = 0.62 > L3 + L4 = 0.5.
    let q = V2::new(0.0, 0.0);
    assert_eq!(
        forward_kinematics(&r, &q).unwrap_err(),
        Singularity::Unassemblable
    );
    assert!(reduced_dynamics(&r, &q, &V2::zeros(), TOL_SING).is_err());
    // q1 = 0, find q2 with |BD| = 0.5 - 1e-12 (fully stretched): |sin(th3 - th4)| ~ 4e-6 * ...
    let bd = |q2: f64| {
        let b = V2::new(r.l[0], 0.0);
        let d = V2::new(r.l[4] + r.l[1] * q2.cos(), r.l[1] * q2.sin());
        (d - b).norm()
    };
    let target = 0.5 - 1e-14;
    let (mut lo, mut hi) = (1.0f64, std::f64::consts::PI); // bd(1) > 0.5 > bd(pi) = 0.42
    assert!(bd(lo) > target && bd(hi) < target);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if bd(mid) > target {
            lo = mid
        } else {
            hi = mid
        }
    }
    let q = V2::new(0.0, hi);
    // Assemblable (just) but at a parallel singularity: sin(th3 - th4) ~ 4e-7 < 1e-6.
    let pose = forward_kinematics(&r, &q).expect("just inside the workspace");
    assert!((pose.theta3() - pose.theta4()).sin().abs() < 1e-6);
    assert_eq!(
        reduced_dynamics(&r, &q, &V2::zeros(), TOL_SING).unwrap_err(),
        Singularity::Parallel
    );
    // Well inside, the same robot is fine.
    assert!(reduced_dynamics(&r, &V2::new(0.0, 2.5), &V2::zeros(), TOL_SING).is_ok());
}

#[test]
fn simulated_network_reports_singular_with_partial_steps_and_finite_metrics() {
    // Base 0.6 m; a small circle near (0.3, 0.1) is reachable. Robot 2 starts on the path with a
    // large joint-1 velocity that drives |BD| beyond L3 + L4: the run must stop `singular`.
    let text = r#"
[robot]
l5 = 0.6
[trajectory]
center_x = 0.3
center_y = 0.1
radius = 0.005
[network]
robots = 2
[integrator]
method = "rk4"
dt = 0.001
duration = 1.0
"#;
    let r = wide_base();
    let p0 = V2::new(0.305, 0.1);
    let q0 = my_ik(&r, &p0).unwrap();
    // Push q1 in the direction that stretches |BD| (found by a difference quotient here).
    let bd = |q1: f64| (my_fk_points(&r, q1, q0[1]).1 - my_fk_points(&r, q1, q0[1]).0).norm();
    let sign = (bd(q0[0] + 1e-6) - bd(q0[0] - 1e-6)).signum();
    let full = format!(
        "{text}{}",
        explicit_initial(&[q0, q0], &[V2::zeros(), V2::new(20.0 * sign, 0.0)])
    );
    let net = net(&full, 0);
    let m = simulate(&net);
    assert_eq!(m.status, Status::Singular, "{m:?}");
    assert!(m.steps > 0 && m.steps < 1000, "steps {}", m.steps);
    for x in [
        m.sync_err_max,
        m.sync_err_final,
        m.track_err_final,
        m.tau_peak,
        m.tau_rms,
    ] {
        assert!(x.unwrap().is_finite());
    }
    assert!(m.sync_iae.is_finite() && m.effort.is_finite());
    // Starting unassemblable: singular at once, no step.
    let bad = format!(
        "{text}{}",
        explicit_initial(&[q0, V2::new(0.0, 0.0)], &[V2::zeros(), V2::zeros()])
    );
    let m = simulate(&net_from(&bad));
    assert_eq!(m.status, Status::Singular);
    assert_eq!(m.steps, 0);
}

fn net_from(text: &str) -> syncsweep::model::Network {
    net(text, 0)
}

/// Elbows B and D.
fn my_fk_points(r: &RobotParams, q1: f64, q2: f64) -> (V2, V2) {
    (
        V2::new(r.l[0] * q1.cos(), r.l[0] * q1.sin()),
        V2::new(r.l[4] + r.l[1] * q2.cos(), r.l[1] * q2.sin()),
    )
}
