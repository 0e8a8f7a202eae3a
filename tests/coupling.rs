//! What the coupling can and cannot do (MODEL.md 4 and 8).

mod common;
use common::*;
use nalgebra::DMatrix;
use syncsweep::engine::cpu::simulate;
use syncsweep::physics::metrics::Status;

fn max_traj_diff(a: &[Rec], b: &[Rec]) -> f64 {
    assert_eq!(a.len(), b.len());
    let mut w = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        assert!((x.t - y.t).abs() < 1e-12);
        for i in 0..x.q.len() {
            w = w
                .max((x.q[i] - y.q[i]).norm())
                .max((x.qd[i] - y.qd[i]).norm() * 0.01);
        }
    }
    w
}

const BASE: &str = "[integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 1.5\n";

#[test]
fn shared_gains_make_trajectories_independent_of_the_coupling() {
    // M^{-1} b = 1 makes every robot's ODE the same whatever W: only round-off differs.
    let text = format!(
        "[network]\nrobots = 4\nscheme = [\"none\", \"laplacian\", \"cascade\"]\n\
         topology = [\"ring\", \"star\", \"complete\", \"random\"]\ncoupling = [0.5, 3.0]\np = 0.5\n{BASE}"
    );
    let n = rows(&text);
    assert_eq!(n, 24);
    let (_, r0) = record(&net(&text, 0));
    for row in 1..n {
        let (m, r) = record(&net(&text, row));
        assert_eq!(m.status, Status::Ok);
        let d = max_traj_diff(&r0, &r);
        assert!(d < 1e-9, "row {row}: differs by {d}");
    }
}

fn none_vs_coupled_diff(extra: &str, base: &str) -> f64 {
    let text = format!(
        "[network]\nrobots = 4\nscheme = [\"none\", \"laplacian\"]\ncoupling = 2.0\n{base}{extra}"
    );
    let (m0, a) = record(&net(&text, 0));
    let (m1, b) = record(&net(&text, 1));
    assert_eq!((m0.status, m1.status), (Status::Ok, Status::Ok));
    max_traj_diff(&a, &b)
}

#[test]
fn coupling_matters_with_per_robot_gains_a_disturbance_or_pd_plus() {
    // Control: identical rows differ by round-off only.
    assert!(none_vs_coupled_diff("", BASE) < 1e-9);
    let d = none_vs_coupled_diff("[[robot_gains]]\nrobot = 2\nkp = 50.0\nkd = 14.0\n", BASE);
    assert!(d > 1e-3, "per-robot gains: {d}");
    let d = none_vs_coupled_diff(
        "[[disturbance]]\nrobot = 1\nfx = 2.0\nt0 = 0.5\nduration = 0.1\n",
        BASE,
    );
    assert!(d > 1e-4, "disturbance: {d}");
    let pd =
        "[control]\nlaw = \"pd_plus\"\n[integrator]\nmethod = \"rk4\"\ndt = 1e-4\nduration = 0.3\n";
    let d = none_vs_coupled_diff("", pd);
    assert!(d > 1e-3, "pd_plus: {d}");
}

/// The network with every robot on the desired path at rest (e = 0), robot `pushed` (1-based)
/// pushed by (3, -2) N during [0.3, 0.5) s.
fn push_text(scheme: &str, c: f64, pushed: usize) -> String {
    let r = table1();
    let q = my_ik(&r, &p_des(0.0)).unwrap();
    format!(
        "[network]\nrobots = 4\n{scheme}\ncoupling = {c}\n\
         [integrator]\nmethod = \"rk4\"\ndt = 0.001\nduration = 1.2\n\
         [[disturbance]]\nrobot = {pushed}\nfx = 3.0\nfy = -2.0\nt0 = 0.3\nduration = 0.2\n{}",
        explicit_initial(&[q; 4], &[V2::zeros(); 4])
    )
}

#[test]
fn pushed_robot_drags_its_neighbours_by_m_inverse() {
    let c = 1.0;
    let k = 1; // robot 2
    let net = net(
        &push_text("scheme = \"laplacian\"\ntopology = \"ring\"", c, k + 1),
        0,
    );
    // M = I + c L(ring), built here.
    let n = 4;
    let mut l = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in [(i + 1) % n, (i + n - 1) % n] {
            l[(i, j)] = -1.0;
        }
        l[(i, i)] = 2.0;
    }
    let m = DMatrix::<f64>::identity(n, n) + l * c;
    assert!((&m - &net.coupling.m).norm() < 1e-15);
    let minv = m.try_inverse().unwrap();
    assert!((&minv - &net.coupling.m_inv).norm() < 1e-12);
    let (met, recs) = record(&net);
    assert_eq!(met.status, Status::Ok);
    let r = table1();
    let mut moved = 0.0f64;
    let mut prev_tau: Option<Vec<V2>> = None;
    let mut prev_jump = 0.0f64;
    for s in &recs {
        let qdes = my_ik(&r, &p_des(s.t)).unwrap();
        let e = errors(&net.coupling.m, &net.coupling.b, &s.q, &qdes);
        let dev_k = s.q[k] - qdes;
        moved = moved.max(dev_k.norm());
        for j in 0..n {
            if j == k {
                continue;
            }
            // rk4 at dt = 1e-3 keeps e_j = 0 to ~1e-12 (its z_j = (M q)_j evolves alone).
            assert!(e[j].norm() < 1e-9, "e_{j} = {:?} at {}", e[j], s.t);
            let dev_j = s.q[j] - qdes;
            let expect = e[k] * minv[(j, k)];
            assert!(
                (dev_j - expect).norm() < 1e-9,
                "robot {j} at {}: {dev_j:?} vs {expect:?}",
                s.t
            );
            // Toward the pushed robot, by less than it moved.
            assert!(minv[(j, k)] > 0.0 && minv[(j, k)] < minv[(k, k)]);
            if dev_k.norm() > 1e-6 {
                assert!(dev_j.dot(&dev_k) > 0.0 && dev_j.norm() < dev_k.norm());
            }
        }
        // Every coupled robot's torque jumps at t0 = 0.3 (algebraic loop, MODEL.md 8).
        if let Some(p) = &prev_tau {
            let j = (k + 2) % n; // the robot opposite the pushed one
            let jump = (s.tau[j] - p[j]).norm();
            if (s.t - 0.3).abs() < 1e-9 {
                assert!(
                    jump > 100.0 * prev_jump,
                    "no jump of robot {j}'s torque at t0: {jump} vs {prev_jump}"
                );
            }
            prev_jump = jump;
        }
        prev_tau = Some(s.tau.clone());
    }
    assert!(moved > 1e-3, "the push moved robot 2 by {moved} rad only");
}

#[test]
fn sync_error_shrinks_and_tracking_error_grows_with_coupling() {
    let mut last: Option<(f64, f64)> = None;
    let k = 0;
    for c in [0.0, 0.5, 2.0, 8.0] {
        let net = net(
            &push_text("scheme = \"laplacian\"\ntopology = \"ring\"", c, k + 1),
            0,
        );
        let (m, recs) = record(&net);
        assert_eq!(m.status, Status::Ok);
        let sync = m.sync_err_max.unwrap();
        // Largest tracking error of the un-pushed robots.
        let track = recs
            .iter()
            .flat_map(|s| {
                (0..4)
                    .filter(|&j| j != k)
                    .map(move |j| (s.p[j] - s.p_des).norm())
            })
            .fold(0.0, f64::max);
        if let Some((s0, t0)) = last {
            assert!(sync < s0 * 0.95, "c = {c}: sync {sync} not below {s0}");
            assert!(
                track > t0 * 1.05 || (t0 == 0.0 && track > 1e-6),
                "c = {c}: track {track} not above {t0}"
            );
        } else {
            assert!(track < 1e-9, "uncoupled robots must not move: {track}");
        }
        last = Some((sync, track));
    }
}

#[test]
fn cascade_followers_copy_the_pushed_robot() {
    let k = 1; // robot 2: robots 3 and 4 copy it, robot 1 does not move.
    let casc = net(&push_text("scheme = \"cascade\"", 1.0, k + 1), 0);
    let none = net(&push_text("scheme = \"none\"", 1.0, k + 1), 0);
    let (mc, rc) = record(&casc);
    let (mn, _) = record(&none);
    let r = table1();
    for s in &rc {
        let qdes = my_ik(&r, &p_des(s.t)).unwrap();
        assert!((s.q[0] - qdes).norm() < 1e-9, "leader moved at {}", s.t);
        for j in [2, 3] {
            assert!(
                (s.q[j] - s.q[k]).norm() < 1e-9,
                "robot {} does not copy robot 2 at {}",
                j + 1,
                s.t
            );
        }
    }
    // The largest pairwise error does not improve over no coupling at all.
    let (a, b) = (mc.sync_err_max.unwrap(), mn.sync_err_max.unwrap());
    assert!(
        b > 1e-4 && (a - b).abs() < 1e-9 * b.max(1.0),
        "cascade {a} vs none {b}"
    );
}

#[test]
fn pd_plus_diverges_at_the_papers_step_and_runs_at_a_small_one() {
    let text = "[network]\nrobots = 4\n[control]\nlaw = \"pd_plus\"\n[integrator]\nmethod = \"ode3\"\ndt = 0.01\nduration = 4.0\n";
    let m = simulate(&net(text, 0));
    assert_eq!(m.status, Status::Diverged, "{m:?}");
    assert!(m.steps < 400);
    for x in [
        m.sync_err_max,
        m.sync_err_final,
        m.track_err_final,
        m.tau_peak,
        m.tau_rms,
    ]
    .into_iter()
    .flatten()
    {
        assert!(x.is_finite(), "{m:?}");
    }
    assert!(m.sync_iae.is_finite() && m.effort.is_finite(), "{m:?}");
    let text = "[network]\nrobots = 4\n[control]\nlaw = \"pd_plus\"\n[integrator]\nmethod = \"ode3\"\ndt = 1e-4\nduration = 0.2\n";
    let m = simulate(&net(text, 0));
    assert_eq!(m.status, Status::Ok, "{m:?}");
    assert_eq!(m.steps, 2000);
}

/// The CPU engine's batch path reads the desired trajectory from a table shared by networks
/// with the same robot, circle and steps; its rows must be bit for bit those of single runs
/// that compute it themselves (a misplaced table entry would move them).
#[test]
fn shared_desired_tables_change_no_bit() {
    use rand::SeedableRng;
    use syncsweep::check::{random_network, RandomNet};
    use syncsweep::engine::cpu::{run_batch, simulate};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(21);
    let o = RandomNet {
        max_robots: 6,
        duration: 0.3,
        spread: 0.5,
        shapes: false,
    };
    let mut nets = Vec::new();
    for k in 0..48 {
        let mut net = random_network(&mut rng, &o);
        // Pairs share robot and stepping (and so a table); every method, pulses, both laws.
        net.robot = syncsweep::model::robot::RobotParams::default();
        net.stepping.dt = [0.01, 0.005, 0.002][k % 3];
        nets.push(net);
    }
    let batch = run_batch(&nets);
    for (k, (b, net)) in batch.iter().zip(&nets).enumerate() {
        assert_eq!(
            format!("{b:?}"),
            format!("{:?}", simulate(net)),
            "row {k}: the batch differs from a single run"
        );
    }
}

// Lambda2 is written with 12 significant digits (the eigen-solver's accuracy).
#[test]
fn eigenvalues_lose_their_round_off() {
    assert_eq!(
        syncsweep::model::network::topology::significant(8.000000000000004, 12),
        8.0
    );
    assert_eq!(
        syncsweep::model::network::topology::significant(0.9999999999999998, 12),
        1.0
    );
    assert_eq!(
        syncsweep::model::network::topology::significant(0.5857864376269049, 12),
        0.585786437627
    );
    assert_eq!(
        syncsweep::model::network::topology::significant(0.0, 12),
        0.0
    );
}
