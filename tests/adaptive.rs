//! The adaptive law (MODEL.md 10.3, `law = "adaptive"`), held by the plant mode's sampled
//! controller, tested from physics: its regressor is exactly what a point mass at `P` adds to
//! the dynamics (against the parallel-axis payload of MODEL.md 9), its estimate finds the
//! plant's payload on a moving path and then tracks where computed torque sags, it stays in
//! its bounds, and at `gamma = 0` it is computed torque, row for row. In the exact mode (the
//! estimate a state of the integrator) its coupled loop is checked against the law's own
//! torque, and its estimate returns to the model's payload.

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

/// The payload case in the exact mode (the plant is the model: no payload), coupled by `c`,
/// under `law` with the `[control]` lines `gains` and the integrator `method`.
fn exact_case(law: &str, c: f64, gains: &str, method: &str) -> String {
    common::payload_case(law, c, gains)
        .replace("payload = 0.2", "mode = \"exact\"")
        .replace("method = \"rk4\"", &format!("method = \"{method}\""))
}

/// The exact mode's loop (MODEL.md 10.3, "Exact mode") against the law's own definition: at
/// random states and estimates of a coupled ring, the accelerations the engine solves for are
/// those under which the plant (the model) given the law's certainty-equivalence torque
/// `D^^ q_ddot* + (C + m^ C_L) q_dot + G + m^ G_L`, with `q_ddot*` built from the neighbours'
/// solved accelerations, moves; and the estimate's rate is `-gamma Y^T D^^^-1 s` at them,
/// stopped at a bound. Written here with nalgebra from the dynamics' fields.
#[test]
fn the_exact_modes_loop_solves_the_law_on_the_model() {
    use nalgebra::Matrix2;
    use syncsweep::engine::cpu::Reference;
    use syncsweep::physics::control::Evaluation;
    use syncsweep::physics::disturbance::Side;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(run_seed());
    let mut checked = 0;
    let mut estimated = 0;
    while checked < 60 {
        let c = rng.random_range(0.2..4.0);
        let topology = ["ring", "complete", "star"][rng.random_range(0..3)];
        let text = exact_case("adaptive", c, "gamma = 0.01\npayload_max = 0.5", "rk4")
            .replace("\"ring\"", &format!("\"{topology}\""));
        let network = net(&text, 0);
        let n = network.robots();
        let t = rng.random_range(0.0..4.0);
        let des = network
            .trajectory
            .desired_checked(&network.robot, t)
            .unwrap();
        let q: Vec<V2> = (0..n)
            .map(|_| {
                V2::from(des.q) + V2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3))
            })
            .collect();
        let qd: Vec<V2> = (0..n)
            .map(|_| V2::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)))
            .collect();
        let m_hat: Vec<f64> = (0..n)
            .map(|_| match rng.random_range(0..4) {
                0 => 0.0,
                1 => 0.5,
                _ => rng.random_range(0.0..0.5),
            })
            .collect();
        let mut reference = Reference::new(&network);
        let z: Vec<_> = m_hat
            .iter()
            .map(|&m| syncsweep::real::Vec2::new(m, 0.0))
            .collect();
        reference.set_integrals(&z);
        let qs: Vec<_> = q.iter().map(|&x| x.into()).collect();
        let qds: Vec<_> = qd.iter().map(|&x| x.into()).collect();
        let Some(out) = reference.evaluate(t, Side::Right, &qs, &qds, Evaluation::Sample) else {
            continue;
        };
        let a: Vec<V2> = out.q_ddot.iter().map(|&x| x.into()).collect();
        let tau: Vec<V2> = out.tau.iter().map(|&x| x.into()).collect();
        let rates: Vec<f64> = reference.integral_rates().iter().map(|z| z.x).collect();
        let cp = &network.coupling;
        let e = errors(&cp.m, &cp.b, &q, &des.q.into());
        let e_dot = errors(&cp.m, &cp.b, &qd, &des.q_dot.into());
        let m_a = errors(&cp.m, &cp.b, &a, &V2::zeros());
        for i in 0..n {
            let dy = Dynamics::checked(&network.robot, &qs[i], &qds[i], 1e-6).unwrap();
            let (d, jp): (Matrix2<f64>, Matrix2<f64>) = (dy.d.into(), dy.jp.into());
            let (c_q_dot, g) = (V2::from(dy.c_q_dot), V2::from(dy.g));
            let jpdq = V2::from(dy.jp_dot_q_dot);
            let gains = &network.gains[i];
            let (kp, kd) = (V2::from(gains.kp), V2::from(gains.kd));
            // q_r_ddot = (W q_ddot)_i + b_i q_des_ddot, W q_ddot = q_ddot - M q_ddot.
            let a_star = a[i] - m_a[i] + V2::from(des.q_ddot) * cp.b[i]
                - kp.component_mul(&e[i])
                - kd.component_mul(&e_dot[i]);
            let d_hat = d + jp.transpose() * jp * m_hat[i];
            let load = jp.transpose() * (jpdq + V2::new(0.0, network.robot.g));
            let law = d_hat * a_star + c_q_dot + g + load * m_hat[i];
            let plant = d * a[i] + c_q_dot + g;
            assert!(
                (law - plant).norm() <= 1e-9 * (1.0 + plant.norm()),
                "seed {}: robot {i} of a {topology} at c = {c}: the law's torque {law:?}, \
                 what the model needs to move so {plant:?}",
                run_seed()
            );
            assert!((tau[i] - plant).norm() <= 1e-9 * (1.0 + plant.norm()));
            let psi = V2::new((kp.x / kd.x).min(kd.x / 2.0), (kp.y / kd.y).min(kd.y / 2.0));
            let s_i = e_dot[i] + psi.component_mul(&e[i]);
            let y = jp.transpose() * (jp * a[i] + jpdq + V2::new(0.0, network.robot.g));
            let free = -gains.gamma * y.dot(&(d_hat.try_inverse().unwrap() * s_i));
            let want = if (m_hat[i] <= 0.0 && free < 0.0) || (m_hat[i] >= 0.5 && free > 0.0) {
                0.0
            } else {
                free
            };
            assert!(
                (rates[i] - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "seed {}: robot {i}: m^_dot {} against {want}",
                run_seed(),
                rates[i]
            );
        }
        estimated += usize::from(m_hat.iter().any(|&m| m > 0.0));
        checked += 1;
    }
    assert!(estimated > 30, "{estimated} of the cases held an estimate");
}

/// `gamma = 0` with the estimate at 0 is computed torque in the exact mode too, bit for bit:
/// coupled, pushed, fixed-step and dopri5.
#[test]
fn the_adaptive_law_at_gamma_zero_gives_computed_torques_exact_rows() {
    let push = "[[disturbance]]\nrobot = 2\nfx = 1.0\nt0 = 2.0\nduration = 0.1\n";
    for method in ["rk4", "dopri5"] {
        let run = |law: &str| {
            simulate(&net(
                &(exact_case(law, 1.0, "gamma = 0.0", method) + push),
                0,
            ))
        };
        let (ct, ad) = (run("computed_torque"), run("adaptive"));
        assert_eq!(metric_values(&ct), metric_values(&ad), "{method}");
        assert_eq!(ct.status, ad.status, "{method}");
        assert_eq!(ad.payload_est_final, Some(0.0), "{method}");
    }
}

/// With no payload to find (the exact mode's plant is the model), the estimate that the
/// paper's large start errors push up comes back to the truth, 0, and the tracking error with
/// it; it never leaves its bounds, and the trace holds it per robot.
#[test]
fn the_exact_modes_estimate_returns_to_the_models_payload() {
    for c in [0.0, 1.0] {
        let text = exact_case("adaptive", c, "gamma = 0.01\npayload_max = 0.5", "rk4");
        let n = net(&text, 0);
        let engine = syncsweep::engine::Engine::cpu(1).unwrap();
        let (trace, m) = engine.trace(&n, 1).unwrap();
        assert_eq!(m.status, syncsweep::physics::metrics::Status::Ok);
        assert_eq!(trace.payload, vec![0.0; 4]);
        let top = trace
            .points
            .iter()
            .flat_map(|p| p.m_hat.iter().copied())
            .fold(0.0, f64::max);
        assert!(
            top > 0.05 && top <= 0.5,
            "c = {c}: the estimate's peak {top} kg"
        );
        assert!(trace
            .points
            .iter()
            .all(|p| p.m_hat.iter().all(|&m| (0.0..=0.5).contains(&m))));
        let last = trace
            .points
            .last()
            .unwrap()
            .m_hat
            .iter()
            .copied()
            .fold(0.0, f64::max);
        assert_eq!(Some(last), m.payload_est_final);
        assert!(last < 1e-3, "c = {c}: final estimate {last} kg");
        assert!(m.track_err_final.unwrap() < 1e-6, "{:?}", m.track_err_final);
    }
}

/// Where the estimate's rate is stiff (gamma = 0.01 at the paper's start, MODEL.md 10.3) an
/// error-controlled method that cannot follow it gives up in its row, reported, never NaN.
#[test]
fn a_stiff_exact_estimate_is_reported_in_its_row() {
    let m = simulate(&net(
        &exact_case("adaptive", 1.0, "gamma = 0.01\npayload_max = 0.5", "dopri5"),
        0,
    ));
    assert_ne!(m.status, syncsweep::physics::metrics::Status::Ok);
    assert!(m.track_err_final.unwrap().is_finite());
}

/// At rest a lasting downward force `F` at `P` is the weight of a payload `F / g` there
/// (`J_P^T (0, -F)` is `G_L F / g`), so the exact mode's estimate, with no payload in the model,
/// weighs the push: on the held point the pushed robot's estimate converges to `F / g` and the
/// tracking error to 0, while its neighbours' return to 0. (A sideways force has no payload to
/// stand for it: it leaves an offset.)
#[test]
fn the_exact_modes_estimate_weighs_a_downward_push() {
    let engine = syncsweep::engine::Engine::cpu(1).unwrap();
    for c in [0.0, 1.0] {
        let text = exact_case("adaptive", c, "gamma = 0.01\npayload_max = 0.5", "rk4")
            .replace("duration = 8.0", "duration = 12.0")
            + "[[disturbance]]\nrobot = 1\nfy = -1.0\nt0 = 0.5\nduration = 20.0\n";
        let n = net(&text, 0);
        let (trace, m) = engine.trace(&n, 1).unwrap();
        let last = &trace.points.last().unwrap().m_hat;
        let weight = 1.0 / n.robot.g;
        assert!(
            (last[0] - weight).abs() < 1e-6 * weight,
            "c = {c}: the pushed robot's estimate {} kg, the push's weight {weight} kg",
            last[0]
        );
        assert!(last[1..].iter().all(|&m| m < 1e-6), "c = {c}: {last:?}");
        assert!(m.track_err_final.unwrap() < 1e-9, "{:?}", m.track_err_final);
    }
}
