//! The adaptive law (MODEL.md 10.3, `law = "adaptive"`), held by the plant mode's sampled
//! controller, tested from physics: its regressor is exactly what a point mass at `P` adds to
//! the dynamics (against the parallel-axis payload of MODEL.md 9), its estimate finds the
//! plant's payload on a moving path and then tracks where computed torque sags, it stays in
//! its bounds, and at `gamma = 0` it is computed torque, row for row.

mod common;
#[path = "common/seed.rs"]
mod seed_of_the_run;
use common::*;
use rand::{Rng, SeedableRng};
use seed_of_the_run::run_seed;
use syncsweep::engine::cpu::simulate;
use syncsweep::model::plant::with_payload;
use syncsweep::model::robot::dynamics::Dynamics;
use syncsweep::physics::estimate::payload_regressor;

/// The payload case at gamma = 0.01 (kg^2 s^2).
fn payload_case(law: &str, coupling: f64) -> String {
    common::payload_case(law, coupling, "gamma = 0.01")
}

/// `D a + C q_dot + G` of `robot` at `(q, q_dot)` (N m).
fn inverse_dynamics(robot: &syncsweep::model::robot::RobotParams, q: &V2, qd: &V2, a: &V2) -> V2 {
    let dy = Dynamics::checked(robot, &(*q).into(), &(*qd).into(), 1e-6).expect("assembles");
    let (d, c): (nalgebra::Matrix2<f64>, nalgebra::Matrix2<f64>) = (dy.d.into(), dy.c.into());
    d * a + c * qd + V2::from(dy.g)
}

/// The payload's terms are linear in its mass: `Y` for a unit mass is the difference of the
/// dynamics with and without 1 kg folded into link 3 by the parallel-axis theorem, a code path
/// that never forms `J_P`.
#[test]
fn the_regressor_is_what_a_unit_payload_adds_to_the_dynamics() {
    let robot = table1();
    let loaded = with_payload(&robot, 1.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(run_seed());
    let mut checked = 0;
    while checked < 200 {
        let q = V2::new(rng.random_range(-1.0..4.0), rng.random_range(-1.0..4.0));
        let qd = V2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let a = V2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0));
        let Ok(dy) = Dynamics::checked(&robot, &q.into(), &qd.into(), 1e-3) else {
            continue;
        };
        let y = V2::from(payload_regressor(&dy, &a.into(), robot.g));
        let want = inverse_dynamics(&loaded, &q, &qd, &a) - inverse_dynamics(&robot, &q, &qd, &a);
        assert!(
            (y - want).norm() <= 1e-9 * (1.0 + want.norm()),
            "seed {}: q {q:?} q_dot {qd:?} a {a:?}: Y {y:?}, difference of dynamics {want:?}",
            run_seed()
        );
        checked += 1;
    }
}

/// `J_P_dot q_dot` is the end effector's acceleration at zero actuated acceleration: the
/// second central difference of the forward kinematics along a uniform motion.
#[test]
fn jp_dot_q_dot_is_the_end_effectors_acceleration_along_a_uniform_motion() {
    let robot = table1();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(run_seed() ^ 1);
    let mut checked = 0;
    while checked < 100 {
        let q = V2::new(rng.random_range(-1.0..4.0), rng.random_range(-1.0..4.0));
        let qd = V2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
        let h = 1e-4;
        let (Some(p0), Some(pp), Some(pm)) = (
            my_fk(&robot, &q),
            my_fk(&robot, &(q + qd * h)),
            my_fk(&robot, &(q - qd * h)),
        ) else {
            continue;
        };
        let Ok(dy) = Dynamics::checked(&robot, &q.into(), &qd.into(), 1e-2) else {
            continue;
        };
        let fd = (pp.p + pm.p - p0.p * 2.0) / (h * h);
        let got = V2::from(dy.jp_dot_q_dot);
        assert!(
            (got - fd).norm() <= 1e-4 * (1.0 + fd.norm()),
            "seed {}: q {q:?} q_dot {qd:?}: J_P_dot q_dot {got:?}, finite differences {fd:?}",
            run_seed()
        );
        checked += 1;
    }
}

/// A path that never stops (three laps over the whole run) keeps the regressor exciting: the
/// estimate of every robot, each carrying its own payload, converges to it.
#[test]
fn the_estimate_converges_to_each_robots_payload_on_a_moving_path() {
    let text = "[network]\nrobots = 4\nscheme = \"none\"\n\
                [control]\nlaw = \"adaptive\"\ngamma = 0.01\n\
                [trajectory]\nt_final = 12.0\nlaps = 3\n\
                [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 12.0\n\
                [plant]\npayload = 0.2\npayload_spread = 0.5\n";
    let n = net(text, 0);
    let payloads = n.plant.as_ref().unwrap().payload.clone();
    assert!(
        payloads.iter().any(|&m| (m - 0.2).abs() > 0.02),
        "the robots carry different payloads: {payloads:?}"
    );
    let m = simulate(&n);
    let err = m
        .payload_est_final
        .expect("an adaptive row scores its estimate");
    assert!(
        err < 1e-3,
        "largest estimate error {err} kg of {payloads:?}"
    );
}

/// The trace carries the estimate over time: within its bounds, its last sample is the estimate
/// the row scores (`payload_est_final`, the largest error against each robot's payload), and
/// the trace file writes it per robot in kg; a law that does not adapt writes no estimate.
#[test]
fn the_trace_holds_the_estimate_over_time_and_ends_on_the_rows() {
    use syncsweep::output::trace::TraceCsv;
    let text = "[network]\nrobots = 4\ncoupling = 1.0\n\
                [control]\nlaw = \"adaptive\"\ngamma = 0.01\n\
                [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 3.0\n\
                [plant]\npayload = 0.2\npayload_spread = 0.5\n";
    let n = net(text, 0);
    let engine = syncsweep::engine::Engine::cpu(1).unwrap();
    let (trace, m) = engine.trace(&n, 1).unwrap();
    let payload = n.plant.as_ref().unwrap().payload.clone();
    assert_eq!(trace.payload, payload);
    // Each sample holds the estimate after the control instant at or before it (the first at
    // t = 0 moves it from 0), within the projection's bounds.
    assert!(trace
        .points
        .iter()
        .all(|p| p.m_hat.iter().all(|&m| (0.0..=0.5).contains(&m))));
    let last = trace.points.last().unwrap();
    let worst = last
        .m_hat
        .iter()
        .zip(&payload)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert_eq!(Some(worst), m.payload_est_final);
    // It moved: somewhere in the run each robot's estimate is more than half its payload.
    for (i, m) in payload.iter().enumerate() {
        let top = trace.points.iter().map(|p| p.m_hat[i]).fold(0.0, f64::max);
        assert!(top > 0.5 * m, "robot {i}: {top} of {m}");
    }
    let header = trace.header();
    assert_eq!(
        &header[header.len() - 4..],
        ["m_hat_1", "m_hat_2", "m_hat_3", "m_hat_4"]
    );
    let ct = net(&text.replace("\"adaptive\"", "\"computed_torque\""), 0);
    let (plain, _) = engine.trace(&ct, 1).unwrap();
    assert!(plain.points.iter().all(|p| p.m_hat.is_empty()));
    assert!(!plain.header().iter().any(|h| h.starts_with("m_hat")));
}

#[test]
fn the_estimate_then_tracks_where_computed_torque_sags() {
    for c in [0.0, 1.0] {
        let ct = simulate(&net(&payload_case("computed_torque", c), 0));
        let ad = simulate(&net(&payload_case("adaptive", c), 0));
        let (e_ct, e_ad) = (ct.track_err_final.unwrap(), ad.track_err_final.unwrap());
        eprintln!("c = {c}: computed torque {e_ct} m, adaptive {e_ad} m");
        assert!(
            e_ct > 0.02,
            "c = {c}: computed torque's final error {e_ct} m"
        );
        assert!(
            e_ad < 0.2 * e_ct,
            "c = {c}: the adaptive law's final error {e_ad} m against computed torque's {e_ct} m"
        );
        assert_eq!(
            ct.payload_est_final, None,
            "only the adaptive law estimates"
        );
        assert!(
            ad.payload_est_final.unwrap() < 1e-3,
            "{:?}",
            ad.payload_est_final
        );
    }
}

/// The projection (MODEL.md 10.3): with a bound below the true payload the estimate ends on
/// the bound, never past it; with no payload to find it never goes below zero.
#[test]
fn the_projection_keeps_the_estimate_within_its_bounds() {
    let capped =
        payload_case("adaptive", 1.0).replace("gamma = 0.01", "gamma = 0.01\npayload_max = 0.1");
    let m = simulate(&net(&capped, 0));
    let err = m.payload_est_final.unwrap();
    assert!(
        (err - 0.1).abs() < 1e-12,
        "estimate error {err} kg: the estimate sits on 0.1 kg"
    );
    // No payload: the estimate, pushed up by the paper's large start errors, comes back to 0
    // and never below it.
    let none =
        payload_case("adaptive", 1.0).replace("payload = 0.2", "payload = 0.0\nmode = \"plant\"");
    let m = simulate(&net(&none, 0));
    assert!(
        m.payload_est_final.unwrap() < 1e-3,
        "{:?}",
        m.payload_est_final
    );
}

#[test]
fn the_adaptive_law_at_gamma_zero_gives_computed_torques_rows() {
    let rows = assert_computed_torques_rows("adaptive", |law, method| {
        payload_case(law, 1.0)
            .replace("gamma = 0.01", "gamma = 0.0")
            .replace("method = \"rk4\"", &format!("method = \"{method}\""))
    });
    // Its estimate stayed at 0: the error is the whole payload.
    for m in rows {
        assert_eq!(m.payload_est_final, Some(0.2));
    }
}

#[test]
fn the_adaptive_law_refuses_the_exact_mode_naming_why() {
    let text = payload_case("adaptive", 1.0).replace("payload = 0.2", "mode = \"exact\"");
    let err = build_error(&text);
    assert!(
        err.contains("plant.mode") && err.contains("its payload estimate is held"),
        "{err}"
    );
}
