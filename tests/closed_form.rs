//! Closed forms (MODEL.md 4, 7, 8): under computed torque with the exact model the network error
//! e = M q - b q_des obeys e_ddot + Kd e_dot + Kp e = 0 exactly, for every scheme; its solution is
//! compared with the simulation for every integrator, the fixed-step integrators must show
//! their order, and every tableau its order and structure. Then the metrics, on cases computed
//! by hand.

mod common;
use common::*;
use syncsweep::engine::cpu::Reference;
use syncsweep::model::{Method, Network};
use syncsweep::physics::control::Evaluation;
use syncsweep::physics::disturbance::Side;
use syncsweep::physics::integrate::tableau;
use syncsweep::physics::metrics::Status;

const PI: f64 = std::f64::consts::PI;

/// Solution of e'' + kd e' + kp e = 0 from (e0, ed0), derived by hand for each damping regime.
fn closed(kp: f64, kd: f64, e0: f64, ed0: f64, t: f64) -> f64 {
    let disc = kd * kd - 4.0 * kp;
    if disc.abs() < 1e-12 {
        // Double root -w, w = kd / 2: e = (A + B t) e^{-wt}; e(0) = A = e0,
        // e'(0) = B - w A = ed0, so B = ed0 + w e0 and e = e0 (1 + wt) e^{-wt} + ed0 t e^{-wt}.
        let w = kd / 2.0;
        e0 * (1.0 + w * t) * (-w * t).exp() + ed0 * t * (-w * t).exp()
    } else if disc > 0.0 {
        // Real roots s1, s2: A + B = e0, s1 A + s2 B = ed0.
        let s1 = (-kd + disc.sqrt()) / 2.0;
        let s2 = (-kd - disc.sqrt()) / 2.0;
        let a = (ed0 - s2 * e0) / (s1 - s2);
        let b = e0 - a;
        a * (s1 * t).exp() + b * (s2 * t).exp()
    } else {
        // Complex roots -s +- i w: e = e^{-st} (e0 cos wt + (ed0 + s e0)/w sin wt).
        let s = kd / 2.0;
        let w = (-disc).sqrt() / 2.0;
        (-s * t).exp() * (e0 * (w * t).cos() + (ed0 + s * e0) / w * (w * t).sin())
    }
}

/// MODEL.md 4 at Kp = 100, Kd = 20: e = e0 phi1 + ed0 phi2, phi1 = (1 + 10t) e^{-10t},
/// phi2 = t e^{-10t}; equivalently (e0 + (ed0 + 10 e0) t) e^{-10t}. (The form
/// "e0 (1+10t) e^{-10t} + (ed0 + 10 e0) t e^{-10t}" counts 10 e0 t twice: its e'(0) is
/// ed0 + 10 e0, not ed0; `closed_form_is_right` rejects it.)
fn closed_100_20(e0: f64, ed0: f64, t: f64) -> f64 {
    e0 * (1.0 + 10.0 * t) * (-10.0 * t).exp() + ed0 * t * (-10.0 * t).exp()
}

fn q0() -> Vec<V2> {
    vec![
        V2::new(0.0, 0.0),
        V2::new(1.5 * PI, 1.2 * PI),
        V2::new(PI, PI),
        V2::new(PI / 4.0, PI / 4.0),
    ]
}
fn qd0() -> Vec<V2> {
    vec![
        V2::new(0.5, -1.0),
        V2::new(0.0, 2.0),
        V2::new(-1.5, 0.3),
        V2::new(1.0, 1.0),
    ]
}

fn network_text(coupling: &str, method: &str, dt: f64, kp: f64, kd: f64, duration: f64) -> String {
    format!(
        "[network]\nrobots = 4\n{coupling}\n[control]\nkp = {kp}\nkd = {kd}\n\
         [integrator]\nmethod = \"{method}\"\ndt = {dt}\nduration = {duration}\nrtol = 1e-11\natol = 1e-13\n{}",
        explicit_initial(&q0(), &qd0())
    )
}

/// Max over samples, robots and joints of |e_sim - e_closed|; e_sim from q and the
/// independently computed q_des (circle-intersection IK of the typed-in path).
fn max_error_vs_closed_form(net: &Network, kp: f64, kd: f64) -> f64 {
    let (m, recs) = record(net);
    assert_eq!(m.status, Status::Ok);
    let c = &net.coupling;
    let r = table1();
    let qdes0 = my_ik(&r, &p_des(0.0)).unwrap();
    let na = |v: &[syncsweep::real::Vec2<f64>]| v.iter().map(|&x| V2::from(x)).collect::<Vec<_>>();
    let e0 = errors(&c.m, &c.b, &na(&net.q0), &qdes0);
    // q_des_dot(0) = 0 (theta_dot(0) = 0), so e_dot(0) = M q_dot(0).
    let ed0 = errors(&c.m, &c.b, &na(&net.qd0), &V2::zeros());
    let mut worst = 0.0f64;
    for s in &recs {
        let qdes = my_ik(&r, &p_des(s.t)).unwrap();
        let e = errors(&c.m, &c.b, &s.q, &qdes);
        for i in 0..e.len() {
            for k in 0..2 {
                let x = closed(kp, kd, e0[i][k], ed0[i][k], s.t);
                worst = worst.max((e[i][k] - x).abs());
            }
        }
    }
    worst
}

const SCHEMES: &[&str] = &[
    "scheme = \"none\"",
    "scheme = \"laplacian\"\ntopology = \"ring\"",
    "scheme = \"laplacian\"\ntopology = \"star\"\ncoupling = 2.5",
    "scheme = \"laplacian\"\ntopology = \"complete\"\ncoupling = 0.3",
    "scheme = \"laplacian\"\ntopology = \"random\"\np = 0.6\ngraph_seed = 4",
    "scheme = \"cascade\"",
];

#[test]
fn closed_form_is_right() {
    // Sanity of the test's own closed forms: they satisfy the ODE and the initial conditions.
    for (kp, kd) in [(100.0, 20.0), (16.0, 10.0), (100.0, 4.0)] {
        let (e0, ed0) = (0.7, -2.0);
        let h = 1e-4;
        for k in 0..50 {
            let t = 0.02 * k as f64 + 2.0 * h;
            let f = |s: f64| closed(kp, kd, e0, ed0, s);
            let d1 = (f(t + h) - f(t - h)) / (2.0 * h);
            let d2 = (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h);
            assert!((d2 + kd * d1 + kp * f(t)).abs() < 1e-4, "ODE residual");
        }
        assert!((closed(kp, kd, e0, ed0, 0.0) - e0).abs() < 1e-15);
        let d = (closed(kp, kd, e0, ed0, 1e-7) - closed(kp, kd, e0, ed0, -1e-7)) / 2e-7;
        assert!((d - ed0).abs() < 1e-6);
    }
    for k in 0..100 {
        let t = 0.013 * k as f64;
        assert!((closed(100.0, 20.0, 0.3, -1.1, t) - closed_100_20(0.3, -1.1, t)).abs() < 1e-15);
        let alt = (0.3 + (-1.1 + 10.0 * 0.3) * t) * (-10.0 * t).exp();
        assert!((alt - closed_100_20(0.3, -1.1, t)).abs() < 1e-15);
    }
}

/// The adaptive methods' names (`dopri5`, ...).
fn adaptive_methods() -> impl Iterator<Item = &'static str> {
    Method::ALL
        .into_iter()
        .filter(|m| m.is_adaptive())
        .map(|m| m.name())
}

#[test]
fn every_scheme_follows_the_closed_form_under_every_adaptive_method() {
    // dopri5 at rtol 1e-11: global error ~1e-9 rad on errors of order 1 rad; tolerance 1e-7.
    for method in adaptive_methods() {
        for scheme in SCHEMES {
            let net = net(&network_text(scheme, method, 0.01, 100.0, 20.0, 1.5), 0);
            let err = max_error_vs_closed_form(&net, 100.0, 20.0);
            assert!(
                err < 1e-7,
                "{method} {scheme}: max |e - closed form| = {err}"
            );
        }
    }
}

#[test]
fn overdamped_and_underdamped_gains_follow_their_closed_forms() {
    for method in adaptive_methods() {
        for (kp, kd) in [(16.0, 10.0), (100.0, 4.0)] {
            for scheme in [SCHEMES[1], SCHEMES[5]] {
                let net = net(&network_text(scheme, method, 0.01, kp, kd, 1.5), 0);
                let err = max_error_vs_closed_form(&net, kp, kd);
                assert!(err < 1e-7, "{method} Kp {kp} Kd {kd} {scheme}: {err}");
            }
        }
    }
}

#[test]
fn every_tableau_is_consistent_with_its_method() {
    for m in Method::ALL {
        let t = tableau(m);
        let s = t.b.len();
        assert_eq!(m.stages(), s, "{}: Method::stages", m.name());
        assert_eq!((t.c.len(), t.a.len()), (s, s), "{}: c, a", m.name());
        for (i, row) in t.a.iter().enumerate() {
            assert_eq!(row.len(), i, "{}: row {i} of a", m.name());
            let sum: f64 = row.iter().sum();
            assert!(
                (sum - t.c[i]).abs() < 1e-14,
                "{}: c[{i}] = sum of a's row",
                m.name()
            );
        }
        assert!(
            (t.b.iter().sum::<f64>() - 1.0).abs() < 1e-14,
            "{}: sum b",
            m.name()
        );
        assert_eq!(
            m.is_adaptive(),
            !t.e.is_empty(),
            "{}: error weights",
            m.name()
        );
        if m.is_adaptive() {
            assert_eq!(t.e.len(), s, "{}: one error weight per stage", m.name());
            // b and b_hat are both consistent: their difference sums to zero.
            assert!(t.e.iter().sum::<f64>().abs() < 1e-14, "{}: sum e", m.name());
        }
        if t.fsal {
            assert!(
                m.is_adaptive(),
                "{}: FSAL without an error estimate",
                m.name()
            );
            assert_eq!(t.c[s - 1], 1.0, "{}: FSAL stage at c = 1", m.name());
            assert_eq!(
                t.b[s - 1],
                0.0,
                "{}: FSAL stage out of the solution",
                m.name()
            );
            for (a, b) in t.a[s - 1].iter().zip(t.b) {
                assert!((a - b).abs() < 1e-15, "{}: FSAL row equals b", m.name());
            }
        }
    }
}

#[test]
fn every_error_estimate_has_its_tableau_order() {
    // One step of the paper's network from its start at h and h/2: the error norm (atol 1,
    // rtol 0: unscaled) shrinks by 2^order, the exponent the step-size controller uses.
    for m in Method::ALL.into_iter().filter(|m| m.is_adaptive()) {
        let order = tableau(m).order as f64;
        let mut net = net(
            &network_text(SCHEMES[1], m.name(), 0.01, 100.0, 20.0, 1.0),
            0,
        );
        net.stepping.rtol = 0.0;
        net.stepping.atol = 1.0;
        let mut reference = Reference::new(&net);
        let (q, qd) = (net.q0.clone(), net.qd0.clone());
        let qdd0 = reference
            .evaluate(0.0, Side::Right, &q, &qd, Evaluation::Sample)
            .expect("the start is regular")
            .q_ddot
            .clone();
        let e: Vec<f64> = [0.01, 0.005, 0.0025]
            .iter()
            .map(|&h| {
                reference
                    .step(0.0, h, &q, &qd, &qdd0, &[])
                    .expect("a regular step");
                reference
                    .error_norm(0.0, h, &q, &qd)
                    .expect("a regular end")
            })
            .collect();
        let p1 = (e[0] / e[1]).log2();
        let p2 = (e[1] / e[2]).log2();
        assert!(
            (p1 - order).abs() < 0.3 && (p2 - order).abs() < 0.3,
            "{}: error norms {e:?}, observed orders {p1:.3} {p2:.3}, tableau order {order}",
            m.name()
        );
    }
}

#[test]
fn fixed_step_integrators_converge_at_their_order() {
    // Max error over [0, 1] s at dt, dt/2, dt/4; the observed order log2(E(h)/E(h/2)) must be
    // within 0.3 of 1 (euler), 3 (ode3), 4 (rk4). At dt = 0.01, h * 10 rad/s = 0.1: asymptotic.
    for (method, order, dt) in [
        ("euler", 1.0, 0.004),
        ("ode3", 3.0, 0.01),
        ("rk4", 4.0, 0.01),
    ] {
        for scheme in [SCHEMES[1], SCHEMES[5]] {
            let e: Vec<f64> = [dt, dt / 2.0, dt / 4.0]
                .iter()
                .map(|&h| {
                    max_error_vs_closed_form(
                        &net(&network_text(scheme, method, h, 100.0, 20.0, 1.0), 0),
                        100.0,
                        20.0,
                    )
                })
                .collect();
            let p1 = (e[0] / e[1]).log2();
            let p2 = (e[1] / e[2]).log2();
            assert!(
                (p1 - order).abs() < 0.3 && (p2 - order).abs() < 0.3,
                "{method} {scheme}: errors {e:?}, observed orders {p1:.3} {p2:.3}"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Metrics (MODEL.md 7, 8)

#[test]
fn one_robot_has_zero_sync_columns() {
    let text = format!(
        "[network]\nrobots = 1\n[integrator]\ndt = 0.01\nduration = 1.0\n{}",
        explicit_initial(&[V2::new(0.5, 0.9)], &[V2::new(1.0, 0.0)])
    );
    let m = syncsweep::engine::cpu::simulate(&net(&text, 0));
    assert_eq!(m.status, Status::Ok);
    assert_eq!(m.sync_err_max, Some(0.0));
    assert_eq!(m.sync_err_final, Some(0.0));
    assert_eq!(m.sync_iae, 0.0);
    assert_eq!(m.sync_time, Some(0.0));
    assert!(m.track_err_final.unwrap() > 0.0);
}

/// Expected metrics by MODEL.md 7/8 from a list of (t, dt_k, sync, track, taus).
struct Expect {
    sync_max: f64,
    sync_final: f64,
    track_final: f64,
    sync_time: Option<f64>,
    track_time: Option<f64>,
    iae: f64,
    peak: f64,
    rms: f64,
    effort: f64,
}

fn by_hand(recs: &[Rec], t_from: f64, t_to: f64, eps_s: f64, eps_t: f64) -> Expect {
    let sync = |s: &Rec| {
        let mut w = 0.0f64;
        for i in 0..s.p.len() {
            for j in i + 1..s.p.len() {
                w = w.max((s.p[i] - s.p[j]).norm());
            }
        }
        w
    };
    let track = |s: &Rec| s.p.iter().map(|p| (p - s.p_des).norm()).fold(0.0, f64::max);
    let win: Vec<(usize, &Rec)> = recs
        .iter()
        .enumerate()
        .filter(|(_, s)| s.t >= t_from - 1e-12 && s.t <= t_to + 1e-12)
        .collect();
    let settle = |f: &dyn Fn(&Rec) -> f64, eps: f64| -> Option<f64> {
        // Earliest window sample from which the value stays below eps; t_from if all are.
        let mut since = None;
        for (k, (_, s)) in win.iter().enumerate() {
            if f(s) < eps {
                if since.is_none() {
                    since = Some(if k == 0 { t_from } else { s.t });
                }
            } else {
                since = None;
            }
        }
        since
    };
    let (mut iae, mut effort, mut peak, mut sq, mut cnt) = (0.0, 0.0, 0.0f64, 0.0, 0.0);
    for &(k, s) in &win {
        for t in &s.tau {
            peak = peak.max(t[0].abs()).max(t[1].abs());
            sq += t.norm_squared();
            cnt += 2.0;
        }
        if s.t > t_from + 1e-12 {
            let dt = s.t - recs[k - 1].t;
            iae += dt * sync(s);
            effort += dt * s.tau.iter().map(|t| t.norm_squared()).sum::<f64>();
        }
    }
    Expect {
        sync_max: win.iter().map(|(_, s)| sync(s)).fold(0.0, f64::max),
        sync_final: sync(win.last().unwrap().1),
        track_final: track(win.last().unwrap().1),
        sync_time: settle(&sync, eps_s),
        track_time: settle(&track, eps_t),
        iae,
        peak,
        rms: (sq / cnt).sqrt(),
        effort,
    }
}

fn window_text(t_from: f64, t_to: f64, eps_s: f64, eps_t: f64, qd2: V2) -> String {
    let r = table1();
    let qd = my_ik(&r, &V2::new(0.14, 0.21)).unwrap();
    format!(
        "[trajectory]\nradius = 0.0\n[network]\nrobots = 2\nscheme = \"none\"\n\
         [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 1.5\n\
         [metrics]\nt_from = {t_from}\nt_to = {t_to}\neps_sync = {eps_s}\neps_track = {eps_t}\n{}",
        explicit_initial(&[qd, qd + V2::new(0.05, 0.05)], &[V2::zeros(), qd2])
    )
}

fn check_window(t_from: f64, t_to: f64, eps_s: f64, eps_t: f64, qd2: V2) -> Expect {
    let net = net(&window_text(t_from, t_to, eps_s, eps_t, qd2), 0);
    let (m, recs) = record(&net);
    assert_eq!(m.status, Status::Ok);
    // The recorded positions are the closed-form ones: robot 1 stays at q_des (e = 0, a fixed
    // point), robot 2 follows q_des + e(t) with the Kp = 100, Kd = 20 closed form. rk4 at
    // dt = 0.005: ~1e-8 rad; P error < 1e-8 m.
    let r = table1();
    let qdes = my_ik(&r, &V2::new(0.14, 0.21)).unwrap();
    for s in &recs {
        let e = V2::new(
            closed_100_20(0.05, qd2[0], s.t),
            closed_100_20(0.05, qd2[1], s.t),
        );
        assert!((s.p[0] - V2::new(0.14, 0.21)).norm() < 1e-12);
        assert!(
            (s.p[1] - my_fk(&r, &(qdes + e)).unwrap().p).norm() < 1e-8,
            "P2 at {}",
            s.t
        );
    }
    let x = by_hand(&recs, t_from, t_to, eps_s, eps_t);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
    assert!(
        close(m.sync_err_max.unwrap(), x.sync_max),
        "sync_max {:?} vs {}",
        m.sync_err_max,
        x.sync_max
    );
    assert!(close(m.sync_err_final.unwrap(), x.sync_final));
    assert!(close(m.track_err_final.unwrap(), x.track_final));
    assert_eq!(m.sync_time, x.sync_time, "sync_time");
    assert_eq!(m.track_time, x.track_time, "track_time");
    assert!(close(m.sync_iae, x.iae), "iae {} vs {}", m.sync_iae, x.iae);
    assert!(close(m.tau_peak.unwrap(), x.peak));
    assert!(close(m.tau_rms.unwrap(), x.rms));
    assert!(
        close(m.effort, x.effort),
        "effort {} vs {}",
        m.effort,
        x.effort
    );
    x
}

#[test]
fn metric_window_follows_model_section_8() {
    // Whole run: section 7 exactly.
    let x = check_window(0.0, f64::INFINITY, 1e-4, 1e-4, V2::zeros());
    assert!(x.sync_time.unwrap() > 0.3);
    // Window [0.5, 1.0]: the error decays monotonically, so max at 0.5 and final at 1.0 (not at
    // the run's end 1.5). eps_track = 1e-2 holds over the whole window: track_time = t_from.
    let x = check_window(0.5, 1.0, 1e-4, 1e-2, V2::zeros());
    assert_eq!(x.track_time, Some(0.5));
    let r = table1();
    let qdes = my_ik(&r, &V2::new(0.14, 0.21)).unwrap();
    let err = |t: f64| {
        let e = closed_100_20(0.05, 0.0, t);
        (my_fk(&r, &(qdes + V2::new(e, e))).unwrap().p - V2::new(0.14, 0.21)).norm()
    };
    assert!((x.sync_max - err(0.5)).abs() < 1e-8 && (x.sync_final - err(1.0)).abs() < 1e-8);
    // sync_iae over (0.5, 1.0]: 100 samples of dt = 0.005 (the sample at 0.5 closes no step in
    // the window).
    let iae: f64 = (1..=100).map(|k| 0.005 * err(0.5 + 0.005 * k as f64)).sum();
    assert!((x.iae - iae).abs() < 1e-9, "iae {} vs {iae}", x.iae);
    // A window starting between samples (0.5025): below over the whole window -> t_from.
    let x = check_window(0.5025, 1.0, 1e-4, 1e-2, V2::zeros());
    assert_eq!(x.track_time, Some(0.5025));
    // Never below at the last sample: empty.
    let x = check_window(0.0, 1.0, 1e-12, 1e-12, V2::zeros());
    assert_eq!((x.sync_time, x.track_time), (None, None));
}

#[test]
fn settle_time_is_after_the_last_excursion() {
    // e0 = 0.05, ed0 = -3 rad/s on both joints: e = (0.05 - 2.5t) e^{-10t} crosses zero at
    // t = 0.02 (a sample), swings to -0.075 rad at 0.12 s and decays: the error is below eps
    // at t = 0.02, above later, then below for good. The settle time is the last entry.
    let qd2 = V2::new(-3.0, -3.0);
    let x = check_window(0.0, f64::INFINITY, 1e-4, 1e-4, qd2);
    assert!(x.sync_time.unwrap() > 0.3, "sync_time {:?}", x.sync_time);
    let net = net(&window_text(0.0, f64::INFINITY, 1e-4, 1e-4, qd2), 0);
    let (_, recs) = record(&net);
    let early = recs.iter().find(|s| (s.t - 0.02).abs() < 1e-12).unwrap();
    assert!(
        (early.p[1] - early.p[0]).norm() < 1e-4,
        "the dip is below eps"
    );
}
