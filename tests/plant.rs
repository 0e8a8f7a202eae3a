//! The plant mode (MODEL.md 9) against physics and against the exact mode: convergence as the
//! control period shrinks, payload statics, friction's energy balance, saturation, delay,
//! mismatch and the coupling, and the SIMD engine against the reference.

mod common;
use common::*;
use syncsweep::engine::cpu::{run_batch_with, simulate, Isa};
use syncsweep::model::plant::{with_payload, PlantSpec, Spread};
use syncsweep::model::robot::RobotParams;
use syncsweep::model::Network;
use syncsweep::physics::metrics::{Metrics, Status};
use syncsweep::physics::sensing::{noise_key, normal_pair, philox2x32, Measured};
use syncsweep::sweep::Sweep;

/// The paper's network (ring, c = 1, rk4) over `duration` s with `dt`, plus `extra` TOML.
fn paper(dt: f64, duration: f64, extra: &str) -> String {
    format!("[integrator]\nmethod = \"rk4\"\ndt = {dt}\nduration = {duration}\n{extra}")
}

/// The largest joint-angle difference between two runs at the sample nearest `t` (rad).
fn q_gap_at(a: &[Rec], b: &[Rec], t: f64) -> f64 {
    let at = |r: &[Rec]| {
        r.iter()
            .min_by(|x, y| (x.t - t).abs().total_cmp(&(y.t - t).abs()))
            .expect("samples")
            .q
            .clone()
    };
    at(a)
        .iter()
        .zip(at(b))
        .map(|(x, y)| (x - y).abs().max())
        .fold(0.0, f64::max)
}

#[test]
fn neutral_plant_converges_to_the_exact_mode_at_first_order() {
    // MODEL.md 9: an independent implementation found 4.9e-3, 2.4e-3, 1.2e-3 rad at t = 1 s.
    let independent = [4.9e-3, 2.4e-3, 1.2e-3];
    let mut gaps = Vec::new();
    for dt in [0.01, 0.005, 0.0025] {
        let (_, exact) = record(&net(&paper(dt, 1.0, ""), 0));
        let forced = paper(dt, 1.0, "[plant]\nmode = \"plant\"\n");
        let (m, plant) = record(&net(&forced, 0));
        assert_eq!(m.status, Status::Ok);
        gaps.push(q_gap_at(&exact, &plant, 1.0));
    }
    eprintln!("|q_plant - q_exact| at t = 1 s: {gaps:?}");
    for (g, want) in gaps.iter().zip(independent) {
        assert!((g / want - 1.0).abs() < 0.1, "{g} vs {want}");
    }
    // Halving Ts halves the gap.
    for w in gaps.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 1.0).abs() < 0.1, "order {order}");
    }
}

/// The error a sweep file gets, from parsing or from building its first row.
fn refusal(text: &str, file: &str) -> String {
    match Sweep::from_toml_str(text, file) {
        Err(e) => e.to_string(),
        Ok(s) => s.network(0).expect_err("refused").to_string(),
    }
}

#[test]
fn plant_mode_under_pd_plus_is_refused_naming_the_key() {
    let err = refusal(
        "[control]\nlaw = \"pd_plus\"\n[plant]\npayload = 0.1\n",
        "pd.toml",
    );
    for part in ["pd.toml", "control.law", "computed_torque", "pd_plus"] {
        assert!(err.contains(part), "{err}");
    }
    // "exact" with a non-neutral value is refused too.
    let err = refusal("[plant]\nmode = \"exact\"\npayload = 0.1\n", "ex.toml");
    assert!(
        err.contains("ex.toml") && err.contains("plant.mode"),
        "{err}"
    );
}

#[test]
fn payload_static_torque_is_gravity_of_the_links_plus_the_point_mass() {
    let r = table1();
    let m_l = 0.3;
    let plant = with_payload(&r, m_l);
    let mut rng = Rng(7);
    for _ in 0..50 {
        let q = V2::new(rng.uniform(0.5, 2.5), rng.uniform(0.5, 2.5));
        let (dy, singular) = syncsweep::model::robot::reduced_dynamics(
            &plant,
            &syncsweep::real::Vec2::new(q[0], q[1]),
            &syncsweep::real::Vec2::zeros(),
            1e-6,
        );
        if singular || my_fk(&r, &q).is_none() {
            continue;
        }
        // By hand: the links' gravity torque plus m_L g dy_P/dq, both by central differences
        // of the first-principles potential and kinematics (tests/common).
        let h = 1e-6;
        let mut expect = gravity_fd(&r, &q);
        for k in 0..2 {
            let (mut a, mut b) = (q, q);
            a[k] += h;
            b[k] -= h;
            let y = |x: &V2| my_fk(&r, x).expect("assembles").p[1];
            expect[k] += m_l * r.g * (y(&a) - y(&b)) / (2.0 * h);
        }
        let got = V2::new(dy.g.x, dy.g.y);
        assert!((got - expect).norm() < 1e-8, "{got} vs {expect} at {q}");
    }
    // Total mass and the COM of link 3 with its load (MODEL.md 9).
    let total = |p: &RobotParams| p.m.iter().sum::<f64>();
    assert!((total(&plant) - total(&r) - m_l).abs() < 1e-15);
    let lc3 = (r.m[2] * r.lc[2] + m_l * r.l[2]) / (r.m[2] + m_l);
    assert!((plant.lc[2] - lc3).abs() < 1e-15);
}

#[test]
fn friction_alone_dissipates_energy_at_its_power() {
    // No torque (tau_max = 0): the robot falls and swings under gravity, friction takes the
    // energy at the rate -sum (b_v q_dot^2 + tau_c q_dot tanh(q_dot / v_eps)).
    let (bv, tc, eps) = (0.02, 0.005, 0.01);
    let text = format!(
        "[network]\nrobots = 1\n[integrator]\nmethod = \"rk4\"\ndt = 0.0005\nduration = 1.0\n\
         [initial]\nkind = \"explicit\"\nq = [[1.2, 1.6]]\nqd = [[2.0, -1.0]]\n\
         [plant]\nviscous = {bv}\ncoulomb = {tc}\nv_eps = {eps}\n[actuator]\ntau_max = 0.0\n"
    );
    let n = net(&text, 0);
    let robot = n.plant.as_ref().expect("plant mode").robots[0];
    let (m, recs) = record(&n);
    assert_eq!(m.status, Status::Ok, "{m:?}");
    let power = |qd: &V2| {
        (0..2)
            .map(|k| bv * qd[k] * qd[k] + tc * qd[k] * (qd[k] / eps).tanh())
            .sum::<f64>()
    };
    let (mut lost, mut dissipated) = (0.0, 0.0);
    for w in recs.windows(2) {
        assert_eq!(w[1].tau[0], V2::zeros());
        let e0 = energy(&robot, &w[0].q[0], &w[0].qd[0]);
        let e1 = energy(&robot, &w[1].q[0], &w[1].qd[0]);
        assert!(
            e1 <= e0 + 1e-12,
            "energy rose at t = {}: {e0} -> {e1}",
            w[1].t
        );
        lost += e0 - e1;
        // Trapezoidal rule on the power, O(dt^2).
        dissipated += 0.5 * (w[1].t - w[0].t) * (power(&w[0].qd[0]) + power(&w[1].qd[0]));
    }
    let rel = (lost - dissipated).abs() / dissipated;
    eprintln!("energy lost {lost:e} J, friction's work {dissipated:e} J, relative gap {rel:e}");
    assert!(
        lost > 0.1
            * energy(&robot, &recs[0].q[0], &recs[0].qd[0])
                .abs()
                .max(1e-3)
    );
    assert!(rel < 1e-3, "{rel}");
}

#[test]
fn saturated_torques_stay_within_the_limit_and_are_counted() {
    let base = paper(0.01, 1.0, "");
    let with = |tau_max: &str| net(&format!("{base}[actuator]\ntau_max = {tau_max}\n"), 0);
    // The exact mode has no limit.
    assert_eq!(simulate(&net(&base, 0)).tau_sat_frac, Some(0.0));
    // A limit no torque reaches: the plant mode, nothing counted.
    assert_eq!(simulate(&with("1e6")).tau_sat_frac, Some(0.0));
    // A zero limit: every commanded component exceeds it.
    assert_eq!(simulate(&with("0.0")).tau_sat_frac, Some(1.0));
    // In between: applied components sit on the limit exactly where they were cut.
    let lim = 0.3;
    let (m, recs) = record(&with(&lim.to_string()));
    let mut on = 0usize;
    let mut all = 0usize;
    for r in &recs {
        for t in &r.tau {
            for k in 0..2 {
                assert!(t[k].abs() <= lim, "|tau| = {} at t = {}", t[k].abs(), r.t);
                on += (t[k].abs() == lim) as usize;
                all += 1;
            }
        }
    }
    let frac = m.tau_sat_frac.expect("samples");
    assert!(on > 0 && on < all, "{on} of {all}");
    assert_eq!(frac, on as f64 / all as f64);
}

#[test]
fn a_delay_changes_only_coupled_rows() {
    let row = |scheme: &str, delay: usize| {
        simulate(&net(
            &paper(
                0.01,
                2.0,
                &format!(
                    "[network]\nscheme = \"{scheme}\"\n[sensing]\ndelay = {delay}\n\
                     [plant]\nmode = \"plant\"\npayload = 0.2\n"
                ),
            ),
            0,
        ))
    };
    // d = 0 is the undelayed controller.
    let none = simulate(&net(
        &paper(0.01, 2.0, "[plant]\nmode = \"plant\"\npayload = 0.2\n"),
        0,
    ));
    assert_eq!(row("laplacian", 0), none);
    // Uncoupled robots never look at their neighbours.
    assert_eq!(row("none", 3), row("none", 0));
    assert_ne!(row("laplacian", 3), row("laplacian", 0));
}

#[test]
fn mismatch_makes_the_coupling_trade_tracking_for_synchronisation() {
    // Two robots carrying payloads the controller does not know, drawn per robot in
    // [0, 0.6] kg (0.25 and 0.34 kg with seed 3). Uncoupled, each lags the circle by its own
    // load and they drift apart; coupled, each is pulled toward its neighbour's measured
    // state: the pair stays closer together.
    let run = |c: f64| {
        let text = format!(
            "[network]\nrobots = 2\ntopology = \"complete\"\ncoupling = {c}\n\
             [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 4.0\n\
             [initial]\nkind = \"explicit\"\nq = [[0.0, 0.0], [0.0, 0.0]]\n\
             [plant]\npayload = 0.3\npayload_spread = 1.0\nseed = 3\n"
        );
        let n = net(&text, 0);
        let loads: Vec<f64> = n
            .plant
            .as_ref()
            .unwrap()
            .robots
            .iter()
            .map(|r| r.m[2] - table1().m[2])
            .collect();
        (simulate(&n), loads)
    };
    let (m0, loads) = run(0.0);
    let (m1, _) = run(2.0);
    eprintln!(
        "payloads {loads:?}; sync_iae uncoupled {} coupled {}",
        m0.sync_iae, m1.sync_iae
    );
    assert!(
        (loads[0] - loads[1]).abs() > 0.05,
        "the draw must make the robots differ: {loads:?}"
    );
    assert_eq!((m0.status, m1.status), (Status::Ok, Status::Ok));
    // The exact mode's invariance (MODEL.md 4) is broken: the rows differ ...
    assert_ne!(m0.sync_iae, m1.sync_iae);
    // ... in the direction of synchronisation.
    assert!(
        m1.sync_iae < m0.sync_iae,
        "{} vs {}",
        m1.sync_iae,
        m0.sync_iae
    );
    assert!(m1.sync_err_max.unwrap() < m0.sync_err_max.unwrap());
}

#[test]
fn noise_is_reproducible_from_the_seed_and_moves_with_it() {
    let text = |seed: u64| {
        paper(
            0.01,
            1.0,
            &format!("[sensing]\nsigma_q = 1e-3\nsigma_qd = 1e-2\nencoder = 1e-4\n[plant]\nseed = {seed}\n"),
        )
    };
    let a = simulate(&net(&text(1), 0));
    assert_eq!(a.status, Status::Ok);
    assert_eq!(a, simulate(&net(&text(1), 0)));
    assert_ne!(a, simulate(&net(&text(2), 0)));
}

#[test]
fn every_instruction_set_steps_the_plant_mode_like_the_reference() {
    // Spreads, friction, limits, noise, a delay, control periods of 1 and 2 steps; six rows
    // per pack shape, so that no lane width of 4 or 8 divides them.
    let text = "[network]\ncoupling = [0.0, 1.0, 2.0]\n\
                [integrator]\nmethod = [\"euler\", \"rk4\"]\ndt = 0.01\nduration = 0.5\n\
                [plant]\nmass_spread = 0.2\npayload = 0.1\npayload_spread = 0.5\n\
                viscous = 0.01\ncoulomb = 0.002\nseed = [1, 2]\n\
                [actuator]\ntau_max = 0.8\n[sensing]\nsigma_qd = 0.01\ndelay = 1\n\
                [control]\nsample_steps = [1, 2]\n\
                [[robot_plant]]\nrobot = 3\npayload = 0.3\ntau_max = 0.5\ncoulomb = 0.004\n";
    every_isa_is_the_reference(text);
}

#[test]
fn sharing_a_control_instants_kinematics_changes_no_bit() {
    // Rows without noise share the instant's pose and chain rates with the plant's evaluation
    // when they run alone (the reference) or in a pack of their own kind; packed with a noisy
    // row in the lanes of one vector, the pack shares nothing. Every instruction set's rows
    // equal the reference's, so the two ways give the same bits.
    let text = "[network]\ncoupling = [0.0, 1.5]\n\
                [integrator]\nmethod = [\"rk4\", \"dopri5\"]\ndt = 0.01\nduration = 0.5\n\
                [plant]\nmass_spread = 0.2\npayload = 0.2\nviscous = 0.01\nseed = [1, 2, 3]\n\
                [actuator]\ntau_max = 0.8\n[sensing]\nsigma_qd = [0.0, 0.01, 0.0]\n\
                [control]\nlaw = [\"computed_torque\", \"pid\"]\nki = 50.0\n";
    let rows = every_isa_is_the_reference(text);
    assert!(rows.iter().all(|m| m.status == Status::Ok));
}

/// Every instruction set's rows of the sweep `text` equal the scalar reference's; those rows.
fn every_isa_is_the_reference(text: &str) -> Vec<Metrics> {
    let s = Sweep::from_toml_str(text, "simd.toml").unwrap();
    let nets: Vec<_> = (0..s.rows()).map(|k| s.network(k).unwrap()).collect();
    let reference: Vec<_> = nets.iter().map(simulate).collect();
    for isa in Isa::ALL.into_iter().filter(|i| i.is_available()) {
        assert_eq!(run_batch_with(&nets, isa), reference, "{isa}");
    }
    reference
}

#[test]
fn a_sampled_loop_that_runs_away_is_reported_diverged_and_the_others_run_on() {
    // Stiff gains held for 10 steps (Ts = 0.1 s): the sampled loop is unstable (Kp Ts^2 = 100
    // is far beyond the ~4 that zero-order hold tolerates), so the run must stop as diverged,
    // never as NaN metrics; the continuous controller beside it in the same batch is fine.
    // Under dopri5 too, whose steps land on every instant.
    for method in ["rk4", "dopri5"] {
        let text = format!(
            "[control]\nkp = 10000.0\nkd = 200.0\nsample_steps = [1, 10]\n\
             [integrator]\nmethod = \"{method}\"\ndt = 0.001\nduration = 2.0\n\
             [plant]\nmode = \"plant\"\n"
        );
        let s = Sweep::from_toml_str(&text, "runaway.toml").unwrap();
        let nets: Vec<_> = (0..s.rows()).map(|k| s.network(k).unwrap()).collect();
        let rows = syncsweep::engine::cpu::run_batch(&nets);
        assert_eq!(rows[0].status, Status::Ok, "{method}: {:?}", rows[0]);
        assert_eq!(rows[1].status, Status::Diverged, "{method}: {:?}", rows[1]);
        assert!(
            rows[1].steps < 2000,
            "{method}: stopped part-way: {}",
            rows[1].steps
        );
        assert!(rows[1].sync_iae.is_finite() && rows[1].effort.is_finite());
    }
}

#[test]
fn payload_moves_link_3_by_the_parallel_axis_formulas() {
    let r = RobotParams::default();
    let p = with_payload(&r, 0.2);
    let (m3, lc3, i3, l3) = (r.m[2], r.lc[2], r.inertia[2], r.l[2]);
    assert!((p.m[2] - (m3 + 0.2)).abs() < 1e-15);
    // The COM of the pair, and its inertia about that COM.
    let com = (m3 * lc3 + 0.2 * l3) / (m3 + 0.2);
    assert!((p.lc[2] - com).abs() < 1e-15);
    let i = i3 + m3 * (lc3 - com).powi(2) + 0.2 * (l3 - com).powi(2);
    assert!((p.inertia[2] - i).abs() < 1e-15);
    // The inertia about B is unchanged by where the COM is taken: I3 + m3 lc3^2 + mL L3^2.
    let about_b = i3 + m3 * lc3 * lc3 + 0.2 * l3 * l3;
    assert!((p.inertia[2] + p.m[2] * p.lc[2].powi(2) - about_b).abs() < 1e-14);
    assert_eq!(with_payload(&r, 0.0), r);
}

#[test]
fn per_link_factors_scale_their_own_link() {
    let r = RobotParams::default();
    let mut s = PlantSpec::default();
    s.robot.mass_scale[2] = Spread::fixed(1.5);
    s.robot.inertia_scale[0] = Spread::fixed(0.5);
    let p = s.plant(&r, 2).expect("not neutral");
    for x in &p.robots {
        assert_eq!(x.m[2], r.m[2] * 1.5);
        assert_eq!([x.m[0], x.m[1], x.m[3]], [r.m[0], r.m[1], r.m[3]]);
        assert_eq!(x.inertia[0], r.inertia[0] * 0.5);
        assert_eq!(x.lc, r.lc);
    }
}

#[test]
fn neutral_spec_is_the_exact_mode_unless_forced() {
    let r = RobotParams::default();
    let mut s = PlantSpec::default();
    assert!(s.plant(&r, 4).is_none());
    s.forced = true;
    let p = s.plant(&r, 4).expect("forced");
    assert!(p.robots.iter().all(|x| *x == r));
    s.forced = false;
    for x in &mut s.robot.mass_scale {
        x.spread = 0.1;
    }
    let p = s.plant(&r, 4).expect("a spread is not neutral");
    assert!(p.robots[0].m != p.robots[1].m);
    for x in &p.robots {
        for j in 0..4 {
            assert!((x.m[j] / r.m[j] - 1.0).abs() <= 0.1 + 1e-15);
        }
    }
}

#[test]
fn philox_matches_the_random123_answers() {
    // Random123's tests/kat_vectors, philox2x32 with 10 rounds.
    assert_eq!(philox2x32([0, 0], 0), [0xff1d_ae59, 0x6cd1_0df2]);
    assert_eq!(
        philox2x32([0xffff_ffff, 0xffff_ffff], 0xffff_ffff),
        [0x2c3f_628b, 0xab4f_d7ad]
    );
    assert_eq!(
        philox2x32([0x243f_6a88, 0x85a3_08d3], 0x1319_8a2e),
        [0xdd7c_e038, 0xf62a_4c12]
    );
}

/// Box-Muller through the engine's own sine and cosine stays within 2 ulp of the same pair
/// through libm's (the stated bound on the noise; the Philox words are exact).
#[test]
fn normal_pairs_are_libms_box_muller_to_two_ulp() {
    let mut worst: f64 = 0.0;
    for m in 0..20_000u64 {
        let (seed, robot) = (m.wrapping_mul(0x9E37_79B9_7F4A_7C15), (m % 7) as usize);
        let what = [Measured::Angle, Measured::Velocity][(m % 2) as usize];
        let z = normal_pair(seed, robot, what, m);
        let [x0, x1] = philox2x32([m as u32, 2 * robot as u32 + what as u32], noise_key(seed));
        let u1 = (x0 as f64 + 1.0) / 4_294_967_296.0;
        let u2 = x1 as f64 / 4_294_967_296.0;
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        for (got, want) in [(z.x, r * c), (z.y, r * s)] {
            // In units of the pair's scale r: a cosine near 0 has no relative precision.
            worst = worst.max((got - want).abs() / (r * f64::EPSILON));
        }
    }
    assert!(worst <= 2.0, "{worst} ulp of r");
}

#[test]
fn normal_pairs_have_unit_variance_and_no_correlation() {
    let n = 20_000;
    let (mut s, mut ss, mut sxy) = (0.0, 0.0, 0.0);
    for m in 0..n {
        let z = normal_pair(42, 3, Measured::Velocity, m);
        s += z.x + z.y;
        ss += z.x * z.x + z.y * z.y;
        sxy += z.x * z.y;
    }
    let k = 2.0 * n as f64;
    let mean = s / k;
    // Standard errors: 1/sqrt(k) for the mean, sqrt(2/k) for the variance.
    assert!(mean.abs() < 4.0 / k.sqrt(), "mean {mean}");
    assert!(
        (ss / k - 1.0).abs() < 4.0 * (2.0 / k).sqrt(),
        "var {}",
        ss / k
    );
    assert!((sxy / n as f64).abs() < 4.0 / (n as f64).sqrt());
}

/// Every metric of `a` within `tol` (relative to the larger, or absolute below 1) of `b`'s,
/// the same cells empty, the same status and step count.
fn assert_rows_close(a: &Metrics, b: &Metrics, net: &Network, tol: f64) {
    use syncsweep::physics::metrics::{Cell, METRIC_COLUMNS};
    for c in METRIC_COLUMNS {
        match ((c.cell)(a, net), (c.cell)(b, net)) {
            (Cell::Value(Some(x)), Cell::Value(Some(y)))
            | (Cell::Time(Some(x)), Cell::Time(Some(y))) => {
                let scale = x.abs().max(y.abs()).max(1.0);
                assert!((x - y).abs() <= tol * scale, "{}: {x} vs {y}", c.name);
            }
            (x, y) => assert_eq!(x, y, "{}", c.name),
        }
    }
}

/// A payload that one `[[robot_plant]]` table gives robot 2, on top of a network-wide mass
/// spread.
const ONE_ROBOT: &str =
    "[plant]\nmass_spread = 0.1\nseed = 7\n[[robot_plant]]\nrobot = 2\npayload = 0.2\n";

#[test]
fn a_robot_plant_table_changes_only_its_robot() {
    let base = paper(0.01, 1.0, "[plant]\nmass_spread = 0.1\nseed = 7\n");
    let own = paper(0.01, 1.0, ONE_ROBOT);
    let (without, with) = (net(&base, 0), net(&own, 0));
    let (p0, p1) = (without.plant.clone().unwrap(), with.plant.clone().unwrap());
    for i in [0, 2, 3] {
        assert_eq!(p1.robots[i], p0.robots[i], "robot {}", i + 1);
    }
    // Its spread draws are the network's (every robot draws the same numbers whatever its
    // table), the payload folded in on top.
    assert_eq!(p1.robots[1], with_payload(&p0.robots[1], 0.2));
    assert_ne!(p1.robots[1], p0.robots[1]);
    assert_eq!(p1.friction, p0.friction);
    assert_eq!(p1.tau_max, p0.tau_max);
    // And the row moves.
    assert_ne!(simulate(&with), simulate(&without));
}

#[test]
fn a_robot_plant_table_equals_the_network_written_robot_by_robot() {
    let short = net(&paper(0.01, 1.0, ONE_ROBOT), 0);
    let mut every = String::from("[plant]\nseed = 7\n");
    for k in 1..=4 {
        let payload = if k == 2 { 0.2 } else { 0.0 };
        every.push_str(&format!(
            "[[robot_plant]]\nrobot = {k}\nmass_spread = 0.1\npayload = {payload}\n"
        ));
    }
    let long = net(&paper(0.01, 1.0, &every), 0);
    assert_eq!(short.plant, long.plant);
    assert_rows_close(&simulate(&short), &simulate(&long), &short, 1e-12);
}

#[test]
fn one_robots_torque_limit_saturates_only_its_own_torques() {
    // A zero limit on robot 3 of 4: its two components of every sample exceed it, no other.
    let text = paper(0.01, 1.0, "[[robot_plant]]\nrobot = 3\ntau_max = 0.0\n");
    let (m, recs) = record(&net(&text, 0));
    assert_eq!(m.tau_sat_frac, Some(0.25));
    for r in &recs {
        assert_eq!([r.tau[2][0], r.tau[2][1]], [0.0, 0.0], "t = {}", r.t);
        assert!(r.tau[0][0] != 0.0 || r.tau[0][1] != 0.0);
    }
}

#[test]
fn robot_plant_keys_sweep_and_set_per_link_factors_over_the_networks() {
    // Robot 1's link 3 is its own; its other links take its all-links factor over the
    // network's link-2 factor; robot 2 keeps the network's.
    let text = paper(
        0.01,
        0.1,
        "[plant]\nmass_scale2 = 0.9\n\
         [[robot_plant]]\nrobot = 1\nmass_scale = 1.2\nmass_scale3 = 1.5\n\
         viscous = [0.0, 0.01]\n",
    );
    assert_eq!(rows(&text), 2);
    let model = RobotParams::default();
    let n = net(&text, 1);
    let p = n.plant.as_ref().unwrap();
    let masses = |factors: [f64; 4]| std::array::from_fn(|j| model.m[j] * factors[j]);
    assert_eq!(p.robots[0].m, masses([1.2, 1.2, 1.5, 1.2]));
    assert_eq!(p.robots[1].m, masses([1.0, 0.9, 1.0, 1.0]));
    assert_eq!(p.friction[0].viscous.x, 0.01);
    assert_eq!(p.friction[1].viscous.x, 0.0);
    assert_eq!(net(&text, 0).plant.unwrap().friction[0].viscous.x, 0.0);
}

#[test]
fn dopri5_lands_on_every_control_instant_and_holds_the_torque_between() {
    // Ts = 3 dt = 0.03 s with a payload, friction and a limit: dopri5's steps never cross an
    // instant, the applied torque changes only there, and the step count is bounded.
    let text = "[integrator]\nmethod = \"dopri5\"\ndt = 0.01\nduration = 1.0\n\
                rtol = 1e-8\natol = 1e-10\n[control]\nsample_steps = 3\n\
                [plant]\npayload = 0.2\nviscous = 0.01\n[actuator]\ntau_max = 1.5\n";
    let (m, recs) = record(&net(text, 0));
    assert_eq!(m.status, Status::Ok);
    let ts = 0.03;
    let instants = (1.0_f64 / ts).floor() as usize;
    assert!(
        m.steps as usize >= instants && m.steps < 2_000,
        "{} steps for {instants} instants",
        m.steps
    );
    let at = |t: f64| (t / ts).round() as usize;
    let on = |t: f64| (t - at(t) as f64 * ts).abs() < 1e-12;
    for k in 0..=instants {
        assert!(
            recs.iter().any(|r| (r.t - k as f64 * ts).abs() < 1e-12),
            "no sample at instant {k}"
        );
    }
    let mut held = None;
    for r in &recs {
        if on(r.t) {
            held = Some(r.tau.clone());
        } else {
            assert_eq!(Some(&r.tau), held.as_ref(), "torque moved at t = {}", r.t);
        }
    }
    assert!(m.tau_sat_frac.unwrap() > 0.0 && m.tau_sat_frac.unwrap() < 1.0);
}

#[test]
fn dopri5_in_the_plant_mode_agrees_with_a_fine_fixed_step_run() {
    // The same sampled loop (Ts = 0.01 s, noise and a delay included): dopri5 at tight
    // tolerances against rk4 at a tenth of the period. Between instants both integrate the
    // same smooth plant, so the end state and the peak torque (sampled at every instant by
    // both) agree to rk4's accuracy.
    let common = "[plant]\nmass_spread = 0.2\npayload = 0.1\ncoulomb = 0.002\nseed = 4\n\
                  [sensing]\nsigma_qd = 0.005\ndelay = 1\n[network]\ncoupling = 2.0\n";
    let fine = net(
        &format!(
            "{common}[integrator]\nmethod = \"rk4\"\ndt = 0.001\nduration = 2.0\n\
             [control]\nsample_steps = 10\n"
        ),
        0,
    );
    let adaptive = net(
        &format!(
            "{common}[integrator]\nmethod = \"dopri5\"\ndt = 0.01\nduration = 2.0\n\
             rtol = 1e-10\natol = 1e-12\n"
        ),
        0,
    );
    let (a, b) = (simulate(&fine), simulate(&adaptive));
    assert_eq!((a.status, b.status), (Status::Ok, Status::Ok));
    let close = |x: Option<f64>, y: Option<f64>, tol: f64, what: &str| {
        let (x, y) = (x.unwrap(), y.unwrap());
        assert!((x - y).abs() <= tol, "{what}: {x} vs {y}");
    };
    close(a.sync_err_final, b.sync_err_final, 1e-9, "sync_err_final");
    close(
        a.track_err_final,
        b.track_err_final,
        1e-9,
        "track_err_final",
    );
    close(a.tau_peak, b.tau_peak, 1e-7, "tau_peak");
    assert!(
        b.steps < a.steps,
        "dopri5 {} steps vs rk4 {}",
        b.steps,
        a.steps
    );
}

#[test]
fn every_instruction_set_steps_dopri5_in_the_plant_mode_like_the_reference() {
    // Lanes with other step sizes (so other instant times) and other tolerances in one pack:
    // each waits at its instant for the others; six rows per pack shape.
    let text = "[network]\ncoupling = [0.0, 2.0]\n\
                [integrator]\nmethod = \"dopri5\"\ndt = [0.01, 0.007, 0.013]\nduration = 0.6\n\
                rtol = 1e-7\natol = 1e-9\n\
                [plant]\nmass_spread = 0.2\npayload = 0.1\nviscous = 0.01\nseed = 5\n\
                [actuator]\ntau_max = 0.8\n[sensing]\nsigma_qd = 0.01\ndelay = [0, 2]\n\
                [control]\nsample_steps = [1, 3]\n\
                [[disturbance]]\nrobot = 2\nfx = 2.0\nt0 = 0.2\nduration = 0.05\n";
    let reference = every_isa_is_the_reference(text);
    assert!(
        reference.iter().all(|m| m.status == Status::Ok),
        "{reference:?}"
    );
}
