//! The desired trajectory (MODEL.md 2): analytic joint rates against finite differences of the
//! joint path, including the two points where the printed IK root degenerates (a2 = 0).

mod common;
use common::*;
use syncsweep::model::trajectory::Trajectory;

fn traj() -> Trajectory {
    Trajectory::default()
}

/// FD of q_des at t: (first derivative, second derivative) by 4th-order central differences.
/// h = 1e-3 s: truncation h^4/30 |q^(5)| with |q^(5)| <~ 1e3 gives ~3e-11; round-off
/// eps |q| / h ~ 1e-12 (first), eps |q| / h^2 ~ 1e-9 (second).
fn fd(t: f64) -> (V2, V2) {
    let r = table1();
    let h = 1e-3;
    let q = |s: f64| src_desired(&traj(), &r, t + s).unwrap().q;
    let d1 = ((q(h) - q(-h)) * 8.0 - (q(2.0 * h) - q(-2.0 * h))) / (12.0 * h);
    let d2 = ((q(h) + q(-h)) * 16.0 - (q(2.0 * h) + q(-2.0 * h)) - q(0.0) * 30.0) / (12.0 * h * h);
    (d1, d2)
}

/// Times where the desired point crosses the circle (x - 0.15)^2 + y^2 = 0.25^2 (a2 = 0).
fn a2_zero_times() -> Vec<f64> {
    let f = |t: f64| {
        let p = p_des(t);
        (p[0] - 0.15).powi(2) + p[1].powi(2) - 0.25f64.powi(2)
    };
    let mut out = Vec::new();
    let n = 4000;
    for k in 0..n {
        let (mut a, mut b) = (4.0 * k as f64 / n as f64, 4.0 * (k + 1) as f64 / n as f64);
        if f(a) * f(b) < 0.0 {
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                if f(a) * f(m) <= 0.0 {
                    b = m
                } else {
                    a = m
                }
            }
            out.push(0.5 * (a + b));
        }
    }
    out
}

#[test]
fn path_is_the_papers_circle_and_ik_is_exact_along_it() {
    // P_des from MODEL.md 2 typed in; q_des against the independent circle-intersection IK,
    // and FK(q_des) = P_des. 1e-12: both are well-conditioned here (cond ~ 10).
    let r = table1();
    for k in 0..=4000 {
        let t = 4.4 * k as f64 / 4000.0;
        let d = src_desired(&traj(), &r, t).unwrap();
        assert!(
            (d.p - p_des(t)).norm() < 1e-14,
            "P_des at {t}: {:e}",
            (d.p - p_des(t)).norm()
        );
        let q_ref = my_ik(&r, &d.p).unwrap();
        assert!(
            (d.q - q_ref).norm() < 1e-12,
            "q_des {:?} vs {q_ref:?} at t = {t}",
            d.q
        );
        let back = my_fk(&r, &d.q).unwrap().p;
        assert!((back - d.p).norm() < 1e-12, "FK(q_des) at {t}");
    }
}

#[test]
fn the_path_crosses_a2_zero_twice_and_ik_stays_exact_there() {
    let r = table1();
    let ts = a2_zero_times();
    assert_eq!(ts.len(), 2, "crossings {ts:?}");
    for t0 in ts {
        for dt in [-1e-6, -1e-9, 0.0, 1e-9, 1e-6] {
            let t = t0 + dt;
            let d = src_desired(&traj(), &r, t).unwrap();
            let q_ref = my_ik(&r, &d.p).unwrap();
            // The printed root loses ~0.07 m here (MODEL.md 1); the stable one is exact.
            assert!(
                (d.q - q_ref).norm() < 1e-12,
                "q_des {:?} vs {q_ref:?} at {t}",
                d.q
            );
            assert!((my_fk(&r, &d.q).unwrap().p - d.p).norm() < 1e-12);
        }
    }
}

fn check_rates_at(t: f64) {
    let r = table1();
    let d = src_desired(&traj(), &r, t).unwrap();
    let (d1, d2) = fd(t);
    // Tolerances from fd(): 1e-9 rad/s and 1e-6 rad/s^2 (|q_ddot| up to ~20 rad/s^2).
    assert!(
        (d.q_dot - d1).norm() < 1e-9,
        "q_dot {:?} vs FD {d1:?} at t = {t}",
        d.q_dot
    );
    assert!(
        (d.q_ddot - d2).norm() < 1e-6,
        "q_ddot {:?} vs FD {d2:?} at t = {t}",
        d.q_ddot
    );
}

#[test]
fn analytic_rates_match_finite_differences_along_the_path() {
    for k in 1..200 {
        check_rates_at(4.0 * k as f64 / 200.0 + 0.0037);
    }
}

#[test]
fn analytic_rates_match_finite_differences_near_a2_zero() {
    for t0 in a2_zero_times() {
        for dt in [-0.01, -1e-3, -1e-5, 0.0, 1e-5, 1e-3, 0.01] {
            check_rates_at(t0 + dt);
        }
    }
}

#[test]
fn rates_at_the_ends_and_hold_after_t_final() {
    let r = table1();
    // theta_dot = theta_ddot = 0 at T = 0 and T = 1 (quintic), so the rates vanish there; the
    // path is C^2 across both ends (held before 0 by clamping, after t_final by definition).
    for t in [0.0, 4.0] {
        let d = src_desired(&traj(), &r, t).unwrap();
        assert!(d.q_dot.norm() < 1e-15 && d.q_ddot.norm() < 1e-15, "{d:?}");
        let (d1, d2) = fd(t);
        // The one-sided hold makes the FD a one-sided one: |q'''| h^2 ~ 1e-5 at most.
        assert!(
            d1.norm() < 1e-6 && d2.norm() < 1e-2,
            "FD at {t}: {d1:?} {d2:?}"
        );
    }
    // Just inside the ends, analytic rates against FD (FD stencil inside the interval).
    check_rates_at(0.005);
    check_rates_at(3.995);
    let end = src_desired(&traj(), &r, 4.0).unwrap();
    for t in [4.0 + 1e-12, 4.01, 5.0, 100.0] {
        let d = src_desired(&traj(), &r, t).unwrap();
        assert_eq!(d.q_dot, V2::zeros());
        assert_eq!(d.q_ddot, V2::zeros());
        assert!((d.p - end.p).norm() < 1e-15 && (d.q - end.q).norm() < 1e-15);
        let (th, thd, thdd) = traj().angle(t);
        assert_eq!((th, thd, thdd), (std::f64::consts::TAU, 0.0, 0.0));
    }
    // theta itself: the minimum-jerk law, typed in from MODEL.md 2. The terms 10, 15, 6 T^k
    // cancel to ~1 near T = 1: evaluation-order round-off ~ 2 pi 30 eps ~ 4e-14, hence 1e-13.
    for k in 0..=100 {
        let t = 4.0 * k as f64 / 100.0;
        let tt = t / 4.0;
        let th = std::f64::consts::TAU * (10.0 * tt.powi(3) - 15.0 * tt.powi(4) + 6.0 * tt.powi(5));
        assert!(
            (traj().angle(t).0 - th).abs() < 1e-13,
            "theta at {t}: {:e}",
            traj().angle(t).0 - th
        );
    }
}
