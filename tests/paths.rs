//! The paths of MODEL.md 10.1: each shape's point against its formula as MODEL.md writes it,
//! its joint rates against finite differences of its own inverse kinematics, `laps`, the
//! circle's other spellings (an ellipse of equal radii, one Fourier harmonic) giving the
//! circle's rows, and paths that leave the workspace refused before anything runs.

mod common;
use common::*;
use std::f64::consts::PI;
use syncsweep::engine::cpu::simulate;
use syncsweep::model::trajectory::Trajectory;

/// The trajectory of the one-row sweep with `keys` in its `[trajectory]` table.
fn path(keys: &str) -> Trajectory {
    let twelve = format!("{:?}", TWELVE.map(|h| h.to_vec()));
    let keys = keys.replace("TWELVE", &twelve);
    net(&format!("[trajectory]\n{keys}\n"), 0).trajectory
}

/// The path parameter of MODEL.md 10.1: `u = laps (10 T^3 - 15 T^4 + 6 T^5) mod 1`.
fn u_of(t: f64, t_final: f64, laps: f64) -> f64 {
    let tt = (t / t_final).clamp(0.0, 1.0);
    (laps * (10.0 * tt.powi(3) - 15.0 * tt.powi(4) + 6.0 * tt.powi(5))).rem_euclid(1.0)
}

const SHAPES: [&str; 7] = [
    "shape = \"circle\"\nradius = 0.05",
    "shape = \"ellipse\"\nradius_x = 0.06\nradius_y = 0.03\nangle = 0.5",
    "shape = \"lemniscate\"\nwidth = 0.12\nheight = 0.05",
    "shape = \"fourier\"\nharmonics = [[0.05, 0.0, 0.0, 0.04], [0.0, 0.01, -0.008, 0.0], [0.004, 0.0, 0.0, 0.003]]",
    "shape = \"ellipse\"\nradius_x = 0.05\nradius_y = 0.02\nlaps = 3\nt_final = 6.0",
    "shape = \"waypoints\"\npoints = [[0.19, 0.21], [0.15, 0.25], [0.095, 0.22], [0.12, 0.18], [0.17, 0.175]]",
    // Twelve harmonics: a series of more than eight terms.
    "shape = \"fourier\"\nharmonics = TWELVE",
];

/// `SHAPES[6]`'s harmonics, rows `[a_x, b_x, a_y, b_y]` (m): the circle of 0.05 m and eleven
/// more, harmonic `k` of size about 3 mm / k.
const TWELVE: [[f64; 4]; 12] = [
    [0.05, 0.0, 0.0, 0.05],
    [0.0015, -0.001, 0.0005, 0.0015],
    [0.001, -0.000667, 0.000333, 0.001],
    [0.00075, -0.0005, 0.00025, 0.00075],
    [0.0006, -0.0004, 0.0002, 0.0006],
    [0.0005, -0.000333, 0.000167, 0.0005],
    [0.000429, -0.000286, 0.000143, 0.000429],
    [0.000375, -0.00025, 0.000125, 0.000375],
    [0.000333, -0.000222, 0.000111, 0.000333],
    [0.0003, -0.0002, 0.0001, 0.0003],
    [0.000273, -0.000182, 9.1e-05, 0.000273],
    [0.00025, -0.000167, 8.3e-05, 0.00025],
];

/// The waypoints of `SHAPES[5]` (m) less the centre `(0.14, 0.21)` that `typed` adds back
/// (a spline through points moved is the spline moved).
const POINTS: [[f64; 2]; 5] = [
    [0.05, 0.0],
    [0.01, 0.04],
    [-0.045, 0.01],
    [-0.02, -0.03],
    [0.03, -0.035],
];

/// The closed cubic spline through `POINTS` with knots at chord lengths (MODEL.md 10.1),
/// written here in its second-derivative form (the engine solves for tangents): the moments
/// `M_i` of `h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1} = 6 (d_i - d_{i-1})`, then
/// the textbook segment formula.
fn spline_by_moments(u: f64) -> V2 {
    let p: Vec<V2> = POINTS.iter().map(|&[x, y]| V2::new(x, y)).collect();
    let n = p.len();
    let chord: Vec<f64> = (0..n).map(|i| (p[(i + 1) % n] - p[i]).norm()).collect();
    let total: f64 = chord.iter().sum();
    let h: Vec<f64> = chord.iter().map(|c| c / total).collect();
    let mut x = vec![0.0; n + 1];
    for i in 0..n {
        x[i + 1] = x[i] + h[i];
    }
    let prev = |i: usize| (i + n - 1) % n;
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        if i == j {
            2.0 * (h[prev(i)] + h[i])
        } else if j == prev(i) {
            h[prev(i)]
        } else if j == (i + 1) % n {
            h[i]
        } else {
            0.0
        }
    });
    let d = |i: usize| (p[(i + 1) % n] - p[i]) / h[i];
    let moments = |c: usize| {
        let rhs = nalgebra::DVector::from_fn(n, |i, _| 6.0 * (d(i)[c] - d(prev(i))[c]));
        a.clone().lu().solve(&rhs).unwrap()
    };
    let (mx, my) = (moments(0), moments(1));
    let m: Vec<V2> = (0..n).map(|i| V2::new(mx[i], my[i])).collect();
    let i = (0..n).rev().find(|&i| u >= x[i]).unwrap();
    let (hi, j) = (h[i], (i + 1) % n);
    let (l, r) = (x[i + 1] - u, u - x[i]);
    m[i] * (l.powi(3) / (6.0 * hi))
        + m[j] * (r.powi(3) / (6.0 * hi))
        + (p[i] / hi - m[i] * (hi / 6.0)) * l
        + (p[j] / hi - m[j] * (hi / 6.0)) * r
}

/// Each shape's `P(u)` typed in from MODEL.md 10.1 (centre `(0.14, 0.21)`).
fn typed(shape: usize, u: f64) -> V2 {
    let (c, s) = ((2.0 * PI * u).cos(), (2.0 * PI * u).sin());
    let d = match shape {
        0 => V2::new(0.05 * c, 0.05 * s),
        1 | 4 => {
            let (rx, ry, a) = if shape == 1 {
                (0.06, 0.03, 0.5f64)
            } else {
                (0.05, 0.02, 0.0)
            };
            let (x, y) = (rx * c, ry * s);
            V2::new(a.cos() * x - a.sin() * y, a.sin() * x + a.cos() * y)
        }
        2 => V2::new(0.06 * c, 0.025 * (4.0 * PI * u).sin()),
        3 | 6 => {
            let three = [
                [0.05, 0.0, 0.0, 0.04],
                [0.0, 0.01, -0.008, 0.0],
                [0.004, 0.0, 0.0, 0.003],
            ];
            let h: &[[f64; 4]] = if shape == 3 { &three } else { &TWELVE };
            let mut p = V2::zeros();
            for (k, [ax, bx, ay, by]) in h.iter().enumerate() {
                let w = 2.0 * PI * (k + 1) as f64 * u;
                p += V2::new(ax * w.cos() + bx * w.sin(), ay * w.cos() + by * w.sin());
            }
            p
        }
        5 => spline_by_moments(u),
        _ => unreachable!(),
    };
    V2::new(0.14, 0.21) + d
}

#[test]
fn every_shape_runs_the_point_its_formula_gives() {
    for (k, keys) in SHAPES.iter().enumerate() {
        let tr = path(keys);
        let laps = if k == 4 { 3.0 } else { 1.0 };
        for j in 0..=400 {
            let t = tr.t_final * 1.1 * j as f64 / 400.0;
            let p = V2::from(tr.point(t).0);
            let want = typed(k, u_of(t, tr.t_final, laps));
            // theta reaches 2 pi laps (19 rad at 3 laps), not reduced: its rounding, about
            // 4e-16 rad per turn, moves P by that times the radius and the harmonic; the
            // angle-sum recurrence rounds once more per harmonic (measured: 1e-15 m at 12).
            let terms = tr.series.len() as f64;
            assert!(
                (p - want).norm() < 1e-15 * laps * (terms / 4.0).max(1.0),
                "{keys}: P({t}) = {p:?}, MODEL.md 10.1 gives {want:?}"
            );
        }
    }
}

/// Joint rates by 4th-order central differences of `q_des` (h = 1e-3 s; see tests/trajectory.rs
/// for the error budget), against the analytic ones, along the whole of every shape.
#[test]
fn every_shapes_joint_rates_match_finite_differences_of_its_inverse_kinematics() {
    let r = table1();
    for keys in SHAPES {
        let tr = path(keys);
        let q = |t: f64| src_desired(&tr, &r, t).unwrap().q;
        let h = 1e-3;
        // A spline's third derivative jumps at its knots, where differences are not accurate.
        let knots: Vec<f64> = tr.knots.to_vec();
        let near_knot = |t: f64| {
            let (a, b) = (
                u_of(t - 2.0 * h, tr.t_final, 1.0),
                u_of(t + 2.0 * h, tr.t_final, 1.0),
            );
            tr.spline > 0.5 && knots.iter().any(|&k| (a <= k && k <= b) || b < a)
        };
        for j in 1..300 {
            let t = tr.t_final * j as f64 / 300.0 + 0.0011;
            if near_knot(t) {
                continue;
            }
            let d = src_desired(&tr, &r, t).unwrap();
            let d1 = ((q(t + h) - q(t - h)) * 8.0 - (q(t + 2.0 * h) - q(t - 2.0 * h))) / (12.0 * h);
            let d2 =
                ((q(t + h) + q(t - h)) * 16.0 - (q(t + 2.0 * h) + q(t - 2.0 * h)) - q(t) * 30.0)
                    / (12.0 * h * h);
            // Scaled by the rates' size: three laps in 6 s move about 4x faster than the paper.
            let scale = 1.0 + d.q_ddot.norm();
            assert!(
                (d.q_dot - d1).norm() < 1e-8 * scale,
                "{keys}: q_dot {:?} vs FD {d1:?} at t = {t}",
                d.q_dot
            );
            assert!(
                (d.q_ddot - d2).norm() < 1e-5 * scale,
                "{keys}: q_ddot {:?} vs FD {d2:?} at t = {t}",
                d.q_ddot
            );
        }
    }
}

#[test]
fn laps_go_round_that_many_times_and_hold_at_the_start() {
    let tr = path("laps = 2");
    let (th, thd, thdd) = tr.angle(tr.t_final);
    assert_eq!((th, thd, thdd), (4.0 * PI, 0.0, 0.0));
    // Halfway in time is one lap in, by the symmetry of the quintic.
    let half = V2::from(tr.point(tr.t_final / 2.0).0);
    assert!((half - V2::new(0.193, 0.21)).norm() < 1e-15, "{half:?}");
    let held = V2::from(tr.point(2.0 * tr.t_final).0);
    assert!((held - V2::new(0.193, 0.21)).norm() < 1e-15, "{held:?}");
}

#[test]
fn the_circle_spelt_as_an_ellipse_or_one_harmonic_gives_the_circles_rows() {
    let base = "[integrator]\nmethod = \"rk4\"\nduration = 5.0\n\
                [[disturbance]]\nrobot = 2\nfx = 1.0\nt0 = 2.0\nduration = 0.1\n";
    let run =
        |keys: &str| metric_values(&simulate(&net(&format!("{base}[trajectory]\n{keys}\n"), 0)));
    let circle = run("radius = 0.053");
    let ellipse = run("shape = \"ellipse\"\nradius_x = 0.053\nradius_y = 0.053");
    let fourier = run("shape = \"fourier\"\nharmonics = [[0.053, 0.0, 0.0, 0.053]]");
    assert_eq!(
        circle, fourier,
        "one harmonic is the circle's sums bit for bit"
    );
    for (a, b) in circle.iter().zip(&ellipse) {
        match (a, b) {
            (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-12 * a.abs().max(1e-3), "{a} vs {b}"),
            _ => assert_eq!(a, b, "a metric with a value in one run only"),
        }
    }
    // And the default is the circle.
    assert_eq!(run(""), circle);
}

#[test]
fn a_path_out_of_reach_or_through_a_singularity_is_refused_naming_where() {
    let err = |keys: &str| {
        syncsweep::Sweep::from_toml_str(&format!("[trajectory]\n{keys}\n"), "p.toml")
            .and_then(|s| s.network(0))
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let far = err("shape = \"ellipse\"\nradius_x = 0.2\nradius_y = 0.03");
    assert!(
        far.contains("trajectory: trajectory.shape = \"ellipse\": the path is out of the robot's reach at u = 0.000, P = (0.3400, 0.2100) m"),
        "{far}"
    );
    // Up towards y = 0.45 m the arms stretch out: the edge is reached before the loop breaks.
    let high = err("center_y = 0.3\nradius = 0.11");
    assert!(
        high.contains("trajectory.shape = \"circle\": the path is"),
        "{high}"
    );
    assert!(high.contains("at u = 0."), "{high}");
    let rows = err("shape = \"fourier\"\nharmonics = [[0.05, 0.0, 0.0]]");
    assert!(
        rows.contains("trajectory.harmonics") && rows.contains("row 1 has 3 numbers"),
        "{rows}"
    );
    let none = err("shape = \"fourier\"");
    assert!(none.contains("needs trajectory.harmonics"), "{none}");
    let neg = err("shape = \"lemniscate\"\nwidth = -0.1");
    assert!(neg.contains("trajectory.width"), "{neg}");
}

#[test]
fn waypoints_that_cannot_make_a_spline_are_refused_naming_the_key() {
    for (points, says) in [
        ("[[0.05, 0.0], [0.0, 0.04]]", "3 to 256 rows"),
        (
            "[[0.05, 0.0], [0.05, 0.0], [0.0, 0.04]]",
            "points 1 and 2 coincide",
        ),
        (
            "[[0.05, 0.0, 1.0], [0.0, 0.04], [-0.05, 0.0]]",
            "row 1 has 3 numbers",
        ),
    ] {
        let err = build_error(&format!(
            "[trajectory]\nshape = \"waypoints\"\npoints = {points}\n"
        ));
        assert!(
            err.contains("trajectory.points") && err.contains(says),
            "{points}: {err}"
        );
    }
    let err = build_error("[trajectory]\nshape = \"waypoints\"\n");
    assert!(err.contains("needs trajectory.points"), "{err}");
}

/// `shape = "waypoints"` against SciPy's `CubicSpline(bc_type="periodic")` on chord-length
/// knots (tests/fixtures/spline_periodic.py made the fixture): 3, 5, 8 and 30 points, the point
/// and, through the quintic timing, its velocity and acceleration along one lap.
#[test]
fn waypoints_equal_scipys_periodic_cubic_spline() {
    let path_csv = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/spline_periodic.csv"
    );
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(path_csv)
        .expect("the fixture");
    // Per set: (ours, SciPy's) of P, P_dot, P_ddot at each t.
    type Pair = ([V2; 3], [V2; 3]);
    let mut sets: std::collections::BTreeMap<String, Vec<Pair>> = Default::default();
    for rec in reader.records() {
        let rec = rec.unwrap();
        let num = |k: usize| rec[k].parse::<f64>().unwrap();
        let tr = path(&format!("shape = \"waypoints\"\npoints = {}", &rec[1]));
        let (t, tf) = (num(2), tr.t_final);
        let tt = (t / tf).clamp(0.0, 1.0);
        let u_dot = 30.0 * tt * tt * (1.0 - tt) * (1.0 - tt) / tf;
        let u_ddot = 60.0 * tt * (1.0 - tt) * (1.0 - 2.0 * tt) / (tf * tf);
        let (d1, d2) = (V2::new(num(6), num(7)), V2::new(num(8), num(9)));
        let want = [
            V2::new(num(4), num(5)),
            d1 * u_dot,
            d2 * u_dot * u_dot + d1 * u_ddot,
        ];
        let (p, pd, pdd) = tr.point(t);
        let got = [V2::from(p), V2::from(pd), V2::from(pdd)];
        sets.entry(rec[0].to_string())
            .or_default()
            .push((got, want));
    }
    assert_eq!(sets.len(), 4, "{:?}", sets.keys());
    for (name, rows) in &sets {
        for k in 0..3 {
            let peak = rows.iter().map(|(_, w)| w[k].norm()).fold(0.0, f64::max);
            let worst = rows
                .iter()
                .map(|(g, w)| (g[k] - w[k]).norm())
                .fold(0.0, f64::max);
            eprintln!("{name}: derivative {k}: worst {worst:e} of a peak {peak:e}");
            // Two solves of the same periodic system (ours for tangents, SciPy's for its
            // coefficients) agree to rounding; the timing polynomial's own rounding near the
            // end of the lap (30 T^2 - 60 T^3 + 30 T^4 cancels) is of the peak's order.
            assert!(
                worst < 1e-13 * peak,
                "{name}: derivative {k} differs from SciPy's by {worst:e} (peak {peak:e})"
            );
        }
    }
}
