//! Integral action (MODEL.md 10.2, `law = "pid"`), held by the plant mode's sampled controller,
//! tested from physics: it removes the offset a payload leaves computed torque, settles where
//! the motors hold the plant's own gravity (the closed form of the integral), gives computed
//! torque's rows at `ki = 0`, and under a torque limit overshoots no more than computed torque.

mod common;
use common::*;
use syncsweep::engine::cpu::simulate;
use syncsweep::model::robot::RobotParams;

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

#[test]
fn pid_refuses_the_exact_mode_naming_why() {
    let text = payload_case("pid", 1.0).replace("payload = 0.2", "mode = \"exact\"");
    let err = build_error(&text);
    assert!(
        err.contains("plant.mode")
            && err.contains("its integral is held by the sampled controller"),
        "{err}"
    );
}
