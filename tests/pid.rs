//! Integral action (MODEL.md 10.2, `law = "pid"`), held by the plant mode's sampled controller
//! and in the exact mode a state of the integrator, tested from physics: it removes the offset
//! a payload (or a lasting push) leaves computed torque, settles where the motors hold the
//! plant's own gravity (the closed form of the integral), gives computed torque's rows at
//! `ki = 0` in both modes, and under a torque limit overshoots no more than computed torque.

mod common;
use common::*;
use syncsweep::engine::cpu::simulate;
use syncsweep::model::robot::RobotParams;
use syncsweep::physics::metrics::Status;

/// The payload case at Ki = 300 (1/s^3).
fn payload_case(law: &str, coupling: f64) -> String {
    common::payload_case(law, coupling, "ki = 300.0")
}

#[test]
fn integral_action_removes_the_offset_a_payload_leaves_computed_torque() {
    for c in [0.0, 1.0] {
        let ct = simulate(&net(&payload_case("computed_torque", c), 0));
        let pid = simulate(&net(&payload_case("pid", c), 0));
        let (e_ct, e_pid) = (ct.track_err_final.unwrap(), pid.track_err_final.unwrap());
        // Computed torque sags under the payload it does not know (7.2 cm coupled).
        assert!(
            e_ct > 0.02,
            "c = {c}: computed torque's final error {e_ct} m"
        );
        assert!(
            e_pid < 0.01 * e_ct,
            "c = {c}: PID's final error {e_pid} m against computed torque's {e_ct} m"
        );
    }
}

/// Gravity of the plant's robot: Table I with `m_L` folded into link 3 as MODEL.md 9 writes it
/// (mass, centre of mass and parallel-axis inertia), by finite differences of its potential.
fn plant_gravity(q: &V2, m_l: f64) -> V2 {
    let mut r: RobotParams = table1();
    let (m3, lc3, i3, l3) = (r.m[2], r.lc[2], r.inertia[2], r.l[2]);
    let m3p = m3 + m_l;
    let lc3p = (m3 * lc3 + m_l * l3) / m3p;
    r.m[2] = m3p;
    r.lc[2] = lc3p;
    r.inertia[2] = i3 + m3 * (lc3 - lc3p).powi(2) + m_l * (l3 - lc3p).powi(2);
    gravity_fd(&r, q)
}

/// At rest on the held point (the path ends at 4 s; 8 s later the error is gone) the motors give
/// the plant's own gravity: with `e = e_dot = 0` and no acceleration the held torque is
/// `G^ - D^ Ki z / (1 - w_ii)`, so this is the integral's closed form
/// `z = -(1 - w_ii) D^^-1 (G_p - G^) / Ki` (MODEL.md 10.2).
#[test]
fn at_rest_the_integral_holds_the_payloads_gravity() {
    let text = payload_case("pid", 1.0).replace("duration = 8.0", "duration = 12.0");
    let (m, recs) = record(&net(&text, 0));
    assert!(m.track_err_final.unwrap() < 1e-7, "{:?}", m.track_err_final);
    let last = recs.last().unwrap();
    for i in 0..4 {
        let g = plant_gravity(&last.q[i], 0.2);
        let tau = last.tau[i];
        assert!(
            (tau - g).norm() < 1e-6 * g.norm(),
            "robot {i}: held torque {tau:?}, the plant's gravity {g:?}"
        );
        // And not the model's: the integral carries the payload's weight.
        let g_model = gravity_fd(&table1(), &last.q[i]);
        assert!((tau - g_model).norm() > 1e-2, "{tau:?} vs {g_model:?}");
    }
}

#[test]
fn pid_at_ki_zero_gives_computed_torques_rows() {
    assert_computed_torques_rows("pid", |law, method| {
        payload_case(law, 1.0)
            .replace("ki = 300.0", "ki = 0.0")
            .replace("method = \"rk4\"", &format!("method = \"{method}\""))
    });
}

/// The largest distance of any end effector from `P_des` after the first second (m), on the
/// payload case under a torque limit `tau_max` (N m) that binds as the robots start.
fn worst_error(law: &str, tau_max: f64) -> f64 {
    let text = payload_case(law, 1.0) + &format!("[actuator]\ntau_max = {tau_max}\n");
    let (_, recs) = record(&net(&text, 0));
    let mut worst: f64 = 0.0;
    for r in recs.iter().filter(|r| r.t >= 1.0) {
        for p in &r.p {
            worst = worst.max((p - r.p_des).norm());
        }
    }
    worst
}

/// Conditional integration (MODEL.md 10.2): while a limit binds the integral is held, so once
/// it lets go PID does not swing further from the path than computed torque, which has no
/// integral to wind up; and it still removes the payload's offset.
#[test]
fn under_a_torque_limit_pid_strays_no_further_than_computed_torque() {
    for tau_max in [1.0, 1.5, 2.5] {
        let (ct, pid) = (
            worst_error("computed_torque", tau_max),
            worst_error("pid", tau_max),
        );
        eprintln!("tau_max {tau_max}: computed torque {ct} m, pid {pid} m");
        assert!(
            pid <= ct,
            "tau_max {tau_max}: PID strays {pid} m, computed torque {ct} m"
        );
    }
}

/// The exact mode's paper network (coupled ring, Table II start) under `law` with `ki`
/// (1/s^3), `method`, 12 s (the circle ends at 4 s), the first robot pushed by `(2, -1)` N from 0.5 s
/// to the end: a constant force the model does not know, which computed torque answers with a
/// standing offset `e = D^-1 J_P^T F / Kp`.
fn pushed_exact(law: &str, ki: f64, method: &str, coupling: f64) -> String {
    format!(
        "[network]\nrobots = 4\ntopology = \"ring\"\ncoupling = {coupling}\n\
         [control]\nlaw = \"{law}\"\nki = {ki}\n\
         [integrator]\nmethod = \"{method}\"\ndt = 0.005\nduration = 12.0\n\
         [plant]\nmode = \"exact\"\n\
         [[disturbance]]\nrobot = 1\nfx = 2.0\nfy = -1.0\nt0 = 0.5\nduration = 20.0\n"
    )
}

/// In the exact mode the integral is a state of the integrator (MODEL.md 10.2): at `ki = 0` it
/// is integrated but read by nothing, and every method's rows (dopri5's, whose error norm then
/// leaves it out) are computed torque's bit for bit, pushed and coupled.
#[test]
fn pid_at_ki_zero_gives_computed_torques_rows_in_the_exact_mode() {
    for method in ["euler", "ode3", "rk4", "dopri5"] {
        for c in [0.0, 1.0] {
            let text = |law: &str| {
                pushed_exact(law, 0.0, method, c).replace("duration = 12.0", "duration = 3.0")
            };
            let ct = simulate(&net(&text("computed_torque"), 0));
            let pid = simulate(&net(&text("pid"), 0));
            assert_eq!(ct.status, Status::Ok, "{method}, c = {c}");
            assert_eq!(metric_values(&ct), metric_values(&pid), "{method}, c = {c}");
            assert_eq!(ct.steps, pid.steps, "{method}, c = {c}");
        }
    }
}

/// A push that lasts: computed torque keeps the pushed robot off the held point (and, coupled,
/// the others with it), PID removes the offset (below 1 % of computed torque's) on every
/// method, and at rest its motors give `G(q_des) - J_P^T F` (the integral's closed form
/// `Ki z = D^-1 J_P^T F` of MODEL.md 10.2 with `e = e_dot = 0`), with `G` and `J_P` here
/// from finite differences of this file's own kinematics.
#[test]
fn in_the_exact_mode_integral_action_removes_a_lasting_pushs_offset() {
    for method in ["rk4", "dopri5"] {
        for c in [0.0, 1.0] {
            let ct = simulate(&net(&pushed_exact("computed_torque", 0.0, method, c), 0));
            let text = pushed_exact("pid", 300.0, method, c);
            let (pid, recs) = record(&net(&text, 0));
            let (e_ct, e_pid) = (ct.track_err_final.unwrap(), pid.track_err_final.unwrap());
            assert!(
                e_ct > 1e-3,
                "{method}, c = {c}: computed torque's offset {e_ct} m"
            );
            assert!(
                e_pid < 0.01 * e_ct,
                "{method}, c = {c}: PID's final error {e_pid} m against computed torque's {e_ct} m"
            );
            let last = recs.last().unwrap();
            let r = table1();
            let q = last.q[0];
            let h = 1e-6;
            let p = |q: V2| my_fk(&r, &q).unwrap().p;
            let col = |k: usize| {
                let mut dq = V2::zeros();
                dq[k] = h;
                (p(q + dq) - p(q - dq)) / (2.0 * h)
            };
            let f = V2::new(2.0, -1.0);
            let jt_f = V2::new(col(0).dot(&f), col(1).dot(&f));
            let held = gravity_fd(&r, &q) - jt_f;
            let tau = last.tau[0];
            assert!(
                (tau - held).norm() < 1e-5 * held.norm(),
                "{method}, c = {c}: held torque {tau:?}, G - J_P^T F = {held:?}"
            );
        }
    }
}
