//! Force pulses (MODEL.md 8): the edge rule, adaptive steps that stop on edges, and error
//! wrapping.

use syncsweep::engine::cpu::simulate_observed;
use syncsweep::model::Disturbance;
use syncsweep::physics::disturbance::{pulse_active, Side, EDGE_TOL};
use syncsweep::sweep::Sweep;

fn net(text: &str) -> syncsweep::model::Network {
    Sweep::from_toml_str(text, "t.toml")
        .unwrap_or_else(|e| panic!("{e}"))
        .network(0)
        .unwrap()
}

#[test]
fn pulse_edges_follow_the_one_sided_rule() {
    let d = Disturbance {
        robot: 0,
        force: syncsweep::real::Vec2::new(1.0, 0.0),
        t0: 1.0,
        duration: 0.5,
    };
    // Half-open [t0, t0 + T) from the right; (t0, t0 + T] from the left.
    assert!(pulse_active(&d, 1.0, Side::Right));
    assert!(!pulse_active(&d, 1.0, Side::Left));
    assert!(!pulse_active(&d, 1.5, Side::Right));
    assert!(pulse_active(&d, 1.5, Side::Left));
    // Within EDGE_TOL of an edge counts as on it.
    assert!(pulse_active(&d, 1.0 - 0.5 * EDGE_TOL, Side::Right));
    assert!(!pulse_active(&d, 1.0 + 0.5 * EDGE_TOL, Side::Left));
    assert!(!pulse_active(&d, 1.5 - 0.5 * EDGE_TOL, Side::Right));
    assert!(pulse_active(&d, 1.5 + 0.5 * EDGE_TOL, Side::Left));
    // Well inside and outside.
    assert!(pulse_active(&d, 1.25, Side::Right) && pulse_active(&d, 1.25, Side::Left));
    assert!(!pulse_active(&d, 0.9, Side::Right) && !pulse_active(&d, 1.6, Side::Left));
}

fn with_method(method: &str, dt: f64) -> String {
    format!(
        "[network]\nrobots = 4\ncoupling = 1.0\n\
         [integrator]\nmethod = \"{method}\"\ndt = {dt:?}\nduration = 1.5\nrtol = 1e-11\natol = 1e-13\n\
         [[disturbance]]\nrobot = 2\nfx = 3.0\nfy = -2.0\nt0 = 0.5\nduration = 0.1\n"
    )
}

#[test]
fn fixed_steps_see_each_pulse_for_exactly_its_duration() {
    // With the edge rule, a pulse aligned to the grid is integrated like smooth forcing: rk4's
    // error against a tight dopri5 (which stops on the edges) shrinks at fourth order.
    let final_q = |text: String| {
        let mut last = Vec::new();
        let m = simulate_observed(&net(&text), &mut |s| last = s.q.to_vec());
        assert_eq!(m.status, syncsweep::physics::metrics::Status::Ok);
        last
    };
    let reference = final_q(with_method("dopri5", 0.005));
    let err = |dt: f64| {
        let q = final_q(with_method("rk4", dt));
        q.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (err(0.01), err(0.005));
    assert!(e1 < 1e-6, "rk4 at dt = 0.01 ends {e1:e} rad off");
    let order = (e1 / e2).log2();
    assert!(
        order > 3.0,
        "observed order {order:.2} (errors {e1:e}, {e2:e}): an edge is mishandled"
    );
}

#[test]
fn dopri5_lands_on_every_pulse_edge() {
    let n = net(&with_method("dopri5", 0.05));
    let mut times = Vec::new();
    simulate_observed(&n, &mut |s| times.push(s.t));
    for edge in [0.5, 0.6] {
        assert!(
            times.iter().any(|&t| (t - edge).abs() < 1e-12),
            "no sample at the edge {edge}: {times:?}"
        );
    }
    assert_eq!(*times.last().unwrap(), 1.5);
}

#[test]
fn the_torque_sample_at_t0_sees_the_push() {
    // The sample at t0 uses F(t0) from the right: the push is on, and the coupled robots'
    // torques jump at t0 (they feel it at once, through the algebraic loop).
    let n = net(&with_method("rk4", 0.01));
    let mut before = None;
    let mut at = None;
    simulate_observed(&n, &mut |s| {
        if (s.t - 0.49).abs() < 1e-9 {
            before = Some(s.out.tau[0]);
        }
        if (s.t - 0.5).abs() < 1e-9 {
            at = Some(s.out.tau[0]);
        }
    });
    let (b, a) = (before.unwrap(), at.unwrap());
    assert!(
        (a - b).norm() > 0.05,
        "robot 1's torque moved only {} N m at t0",
        (a - b).norm()
    );
}

#[test]
fn wrapped_errors_ignore_whole_turns() {
    let base = "[network]\nrobots = 2\nscheme = \"laplacian\"\ncoupling = 1.0\n[integrator]\nmethod = \"rk4\"\nduration = 2.0\n[initial]\nkind = \"explicit\"\n";
    let start = "q = [[1.9, 0.2], [1.7, 0.1]]\n";
    let turned = "q = [[8.183185307179586, 0.2], [1.7, -6.183185307179586]]\n";
    let wrap = "[control]\nwrap_errors = true\n";
    let p = |text: String| {
        let mut pts = Vec::new();
        simulate_observed(&net(&text), &mut |s| pts.push((s.out.p[0], s.out.p[1])));
        pts
    };
    let a = p(format!("{base}{start}{wrap}"));
    let b = p(format!("{base}{turned}{wrap}"));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.0 - y.0).norm().max((x.1 - y.1).norm()))
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-9,
        "with wrap_errors a whole turn changed the motion by {worst:e} m"
    );
    // Without wrapping the turned robots unwind a full turn: a different motion.
    let c = p(format!("{base}{turned}"));
    let differ = a
        .iter()
        .zip(&c)
        .map(|(x, y)| (x.0 - y.0).norm())
        .fold(0.0, f64::max);
    assert!(
        differ > 1e-2,
        "unwrapped errors should unwind the extra turn"
    );
}

/// `on_step_grid` keeps every decision of every stage of the run, and leaves each edge either
/// exactly on a stage time or at least `h / 8` from all of them (h the step there) (what an f32 clock needs).
#[test]
fn pulses_moved_onto_the_step_grid_act_the_same_at_every_stage() {
    use rand::{Rng, SeedableRng};
    use syncsweep::model::{Method, Stepping};
    use syncsweep::physics::disturbance::on_step_grid;
    use syncsweep::physics::integrate::tableau;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
    let mut moved = 0;
    for case in 0..400 {
        let method = [Method::Euler, Method::Ode3, Method::Rk4][case % 3];
        let dt = [0.01, 0.005, 0.002, 0.003][rng.random_range(0..4)];
        let st = Stepping {
            method,
            dt,
            duration: rng.random_range(0.2..0.6),
            rtol: 1e-8,
            atol: 1e-10,
        };
        let nodes = tableau(method).c;
        let mut stages = Vec::new();
        for k in 0..st.fixed_steps() {
            for &c in nodes {
                stages.push((k as f64 * dt + c * st.fixed_dt(k), c));
            }
        }
        // Edges anywhere, on a stage, or a hair (the f32 clock's error) beside one.
        let edge = |rng: &mut rand_chacha::ChaCha8Rng| {
            let (s, _) = stages[rng.random_range(0..stages.len())];
            match rng.random_range(0..3) {
                0 => rng.random_range(-0.05..st.duration + 0.05),
                1 => s,
                _ => s + rng.random_range(-4e-7..4e-7),
            }
        };
        let (a, b) = (edge(&mut rng), edge(&mut rng));
        let d = Disturbance {
            robot: 0,
            force: syncsweep::real::Vec2::new(1.0, 0.0),
            t0: a.min(b),
            duration: (a - b).abs().max(1e-4),
        };
        let g = on_step_grid(&d, &st, nodes);
        if g != d {
            moved += 1;
        }
        for &(s, c) in &stages {
            let side = syncsweep::physics::integrate::stage_side(c);
            for side in [side, Side::Right] {
                assert_eq!(
                    pulse_active(&d, s, side),
                    pulse_active(&g, s, side),
                    "case {case}: {d:?} -> {g:?} at stage {s} ({side:?})"
                );
            }
        }
        // The last step may be short, and its stages closer together.
        let h_min = st.fixed_dt(st.fixed_steps() - 1).min(dt);
        for e in [g.t0, g.t0 + g.duration] {
            let gap = stages
                .iter()
                .map(|&(s, _)| (s - e).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(
                gap < 1e-12 || gap >= h_min / 8.0 - 1e-12 || e < 0.0 || e > st.duration,
                "case {case}: edge {e} is {gap} s from a stage"
            );
        }
    }
    assert!(moved > 200, "only {moved} of 400 pulses were moved");
}
