//! Shared helpers for the physics tests: an INDEPENDENT first-principles model of the five-bar
//! (geometry by circle intersection, inverse kinematics by circle intersection, link velocities
//! from the differentiated loop, energies of the four link COMs) written from MODEL.md only, so
//! that the tests check `src/` against physics and not against itself.
#![allow(dead_code)]

pub mod cli;

use nalgebra::{DMatrix, Vector2};
use syncsweep::engine::cpu::simulate_observed;
use syncsweep::model::robot::RobotParams;
use syncsweep::model::Network;
use syncsweep::physics::metrics::Metrics;
use syncsweep::sweep::Sweep;

pub type V2 = Vector2<f64>;

/// Table I, typed in from MODEL.md (not `RobotParams::default()`).
pub fn table1() -> RobotParams {
    RobotParams {
        m: [0.91, 0.28, 0.38, 0.38],
        l: [0.08, 0.10, 0.25, 0.25, 0.25],
        lc: [0.006, 0.028, 0.125, 0.125],
        inertia: [0.000847, 0.000630, 0.004002, 0.004002],
        g: 9.81,
    }
}

fn perp(u: V2) -> V2 {
    V2::new(-u[1], u[0])
}
fn unit(a: f64) -> V2 {
    V2::new(a.cos(), a.sin())
}

/// The intersection of circles (c0, r0) and (c1, r1) on the left (`left = true`) or right of the
/// directed segment c0 -> c1.
pub fn circle_intersection(c0: V2, r0: f64, c1: V2, r1: f64, left: bool) -> Option<V2> {
    let d = c1 - c0;
    let dist = d.norm();
    if dist == 0.0 || dist > r0 + r1 || dist < (r0 - r1).abs() {
        return None;
    }
    let a = (r0 * r0 - r1 * r1 + dist * dist) / (2.0 * dist);
    let h = (r0 * r0 - a * a).max(0.0).sqrt();
    let u = d / dist;
    let n = perp(u);
    Some(c0 + u * a + n * if left { h } else { -h })
}

#[derive(Clone, Copy, Debug)]
pub struct MyPose {
    pub b: V2,
    pub d: V2,
    pub p: V2,
    pub th3: f64,
    pub th4: f64,
}

/// Forward kinematics from MODEL.md 1: P is the intersection of (B, L3), (D, L4) left of B -> D.
pub fn my_fk(r: &RobotParams, q: &V2) -> Option<MyPose> {
    let [l1, l2, l3, l4, l5] = r.l;
    let b = unit(q[0]) * l1;
    let d = V2::new(l5, 0.0) + unit(q[1]) * l2;
    let p = circle_intersection(b, l3, d, l4, true)?;
    Some(MyPose {
        b,
        d,
        p,
        th3: (p[1] - b[1]).atan2(p[0] - b[0]),
        th4: (p[1] - d[1]).atan2(p[0] - d[0]),
    })
}

/// Inverse kinematics, both elbows outward (sigma1 = +1, sigma2 = -1): the left elbow B lies to
/// the left of A -> P, the right elbow D to the right of E -> P (checked against the MODEL.md
/// check value in physics.rs).
pub fn my_ik(r: &RobotParams, p: &V2) -> Option<V2> {
    let [l1, l2, l3, l4, l5] = r.l;
    let a = V2::zeros();
    let e = V2::new(l5, 0.0);
    let b = circle_intersection(a, l1, *p, l3, true)?;
    let d = circle_intersection(e, l2, *p, l4, false)?;
    Some(V2::new(b[1].atan2(b[0]), (d[1] - e[1]).atan2(d[0] - e[0])))
}

/// Absolute distal angular velocities (theta3_dot, theta4_dot) from differentiating
/// B + L3 u3 = D + L4 u4 in time.
pub fn distal_rates(r: &RobotParams, q: &V2, qd: &V2, pose: &MyPose) -> (f64, f64) {
    let [l1, l2, l3, l4, _] = r.l;
    let bd = perp(unit(q[0])) * (l1 * qd[0]);
    let dd = perp(unit(q[1])) * (l2 * qd[1]);
    let c3 = perp(unit(pose.th3)) * l3;
    let c4 = perp(unit(pose.th4)) * (-l4);
    // [c3 c4] [w3; w4] = dd - bd
    let rhs = dd - bd;
    let det = c3[0] * c4[1] - c4[0] * c3[1];
    let w3 = (rhs[0] * c4[1] - c4[0] * rhs[1]) / det;
    let w4 = (c3[0] * rhs[1] - rhs[0] * c3[1]) / det;
    (w3, w4)
}

/// End-effector velocity from first principles: P_dot = B_dot + L3 w3 perp(u3).
pub fn p_dot(r: &RobotParams, q: &V2, qd: &V2) -> V2 {
    let pose = my_fk(r, q).unwrap();
    let (w3, _) = distal_rates(r, q, qd, &pose);
    perp(unit(q[0])) * (r.l[0] * qd[0]) + perp(unit(pose.th3)) * (r.l[2] * w3)
}

/// Positions of the four link COMs.
pub fn coms(r: &RobotParams, q: &V2, pose: &MyPose) -> [V2; 4] {
    let e = V2::new(r.l[4], 0.0);
    [
        unit(q[0]) * r.lc[0],
        e + unit(q[1]) * r.lc[1],
        pose.b + unit(pose.th3) * r.lc[2],
        pose.d + unit(pose.th4) * r.lc[3],
    ]
}

/// Potential energy m g y of the four COMs (J).
pub fn potential(r: &RobotParams, q: &V2) -> f64 {
    let pose = my_fk(r, q).unwrap();
    let c = coms(r, q, &pose);
    (0..4).map(|i| r.m[i] * r.g * c[i][1]).sum()
}

/// Kinetic energy of the four links from first principles: 0.5 m |v_com|^2 + 0.5 I w^2.
pub fn kinetic(r: &RobotParams, q: &V2, qd: &V2) -> f64 {
    let pose = my_fk(r, q).unwrap();
    let (w3, w4) = distal_rates(r, q, qd, &pose);
    let [l1, l2, _, _, _] = r.l;
    let v1 = perp(unit(q[0])) * (r.lc[0] * qd[0]);
    let v2 = perp(unit(q[1])) * (r.lc[1] * qd[1]);
    let v3 = perp(unit(q[0])) * (l1 * qd[0]) + perp(unit(pose.th3)) * (r.lc[2] * w3);
    let v4 = perp(unit(q[1])) * (l2 * qd[1]) + perp(unit(pose.th4)) * (r.lc[3] * w4);
    let v = [v1, v2, v3, v4];
    let w = [qd[0], qd[1], w3, w4];
    (0..4)
        .map(|i| 0.5 * r.m[i] * v[i].norm_squared() + 0.5 * r.inertia[i] * w[i] * w[i])
        .sum()
}

pub fn energy(r: &RobotParams, q: &V2, qd: &V2) -> f64 {
    kinetic(r, q, qd) + potential(r, q)
}

/// Generalised gravity torque dV/dq by central differences of the first-principles potential
/// (truncation ~h^2 V''' ~ 1e-12 N m at h = 1e-6, round-off ~ eps V / h ~ 1e-10 N m).
pub fn gravity_fd(r: &RobotParams, q: &V2) -> V2 {
    let h = 1e-6;
    let mut g = V2::zeros();
    for k in 0..2 {
        let mut a = *q;
        let mut b = *q;
        a[k] += h;
        b[k] -= h;
        g[k] = (potential(r, &a) - potential(r, &b)) / (2.0 * h);
    }
    g
}

/// A small deterministic generator (xorshift64*), for reproducible random states.
pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545F4914F6CDD1D)
    }
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The paper's desired point P_des(t), typed in from MODEL.md 2.
pub fn p_des(t: f64) -> V2 {
    let tf = 4.0;
    let tt = (t / tf).clamp(0.0, 1.0);
    let th =
        2.0 * std::f64::consts::PI * (10.0 * tt.powi(3) - 15.0 * tt.powi(4) + 6.0 * tt.powi(5));
    V2::new(0.14 + 0.053 * th.cos(), 0.21 + 0.053 * th.sin())
}

/// The network of row `row` of a sweep given as TOML text.
pub fn net(text: &str, row: u64) -> Network {
    let s = Sweep::from_toml_str(text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    s.network(row).unwrap_or_else(|e| panic!("{e}"))
}

pub fn rows(text: &str) -> u64 {
    Sweep::from_toml_str(text, "test.toml").unwrap().rows()
}

/// One recorded sample.
#[derive(Clone, Debug)]
pub struct Rec {
    pub t: f64,
    pub q: Vec<V2>,
    pub qd: Vec<V2>,
    pub qdd: Vec<V2>,
    pub tau: Vec<V2>,
    pub p: Vec<V2>,
    pub p_des: V2,
}

/// Runs `net`, recording every sample.
pub fn record(net: &Network) -> (Metrics, Vec<Rec>) {
    let mut recs = Vec::new();
    let na = |v: &[syncsweep::real::Vec2<f64>]| v.iter().map(|&x| V2::from(x)).collect();
    let m = simulate_observed(net, &mut |s| {
        recs.push(Rec {
            t: s.t,
            q: na(s.q),
            qd: na(s.q_dot),
            qdd: na(&s.out.q_ddot),
            tau: na(&s.out.tau),
            p: na(&s.out.p),
            p_des: s.out.p_des.into(),
        })
    });
    (m, recs)
}

/// e = M q - b q_des for every robot.
pub fn errors(m: &DMatrix<f64>, b: &nalgebra::DVector<f64>, q: &[V2], qdes: &V2) -> Vec<V2> {
    let n = q.len();
    (0..n)
        .map(|i| {
            let mut e = -qdes * b[i];
            for j in 0..n {
                e += q[j] * m[(i, j)];
            }
            e
        })
        .collect()
}

/// TOML for explicit initial conditions.
pub fn explicit_initial(q: &[V2], qd: &[V2]) -> String {
    let f = |v: &[V2]| {
        v.iter()
            .map(|x| format!("[{:.17e}, {:.17e}]", x[0], x[1]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "[initial]\nkind = \"explicit\"\nq = [{}]\nqd = [{}]\n",
        f(q),
        f(qd)
    )
}

/// syncsweep's `f64` reference in the tests' own language (nalgebra types), so that the
/// physics tests read as before the physics became generic over `Real`.
pub mod reference {
    use super::V2;
    use nalgebra::Matrix2;
    use syncsweep::engine::cpu::Reference;
    use syncsweep::model::robot::{Dynamics, Pose, RobotParams, Singularity};
    use syncsweep::model::Network;
    use syncsweep::physics::control::{Evaluation, RhsOut};
    use syncsweep::physics::disturbance::Side;
    use syncsweep::real::Vec2;

    fn v(x: &V2) -> Vec2<f64> {
        Vec2::from(*x)
    }

    /// src's pose, with nalgebra points.
    #[derive(Clone, Copy, Debug)]
    pub struct NaPose {
        pub p: V2,
        pub b: V2,
        pub d: V2,
        pose: Pose,
    }
    impl NaPose {
        fn new(pose: Pose) -> Self {
            NaPose {
                p: pose.p.into(),
                b: pose.b.into(),
                d: pose.d.into(),
                pose,
            }
        }
        pub fn theta3(&self) -> f64 {
            self.pose.theta3()
        }
        pub fn theta4(&self) -> f64 {
            self.pose.theta4()
        }
        pub fn src(&self) -> &Pose {
            &self.pose
        }
    }

    /// src's dynamics, with nalgebra matrices.
    #[derive(Clone, Copy, Debug)]
    pub struct NaDynamics {
        pub pose: NaPose,
        pub d: Matrix2<f64>,
        pub c: Matrix2<f64>,
        pub g: V2,
        pub jp: Matrix2<f64>,
        pub passive_rates: V2,
    }

    pub fn forward_kinematics(r: &RobotParams, q: &V2) -> Result<NaPose, Singularity> {
        Pose::checked(r, &v(q), 0.0).map(NaPose::new)
    }

    pub fn inverse_kinematics(r: &RobotParams, p: &V2) -> Option<V2> {
        syncsweep::model::robot::kinematics::inverse_kinematics_checked(r, &v(p)).map(V2::from)
    }

    pub fn reduced_dynamics(
        r: &RobotParams,
        q: &V2,
        qd: &V2,
        tol: f64,
    ) -> Result<NaDynamics, Singularity> {
        Dynamics::checked(r, &v(q), &v(qd), tol).map(|dy| NaDynamics {
            pose: NaPose::new(dy.pose),
            d: dy.d.into(),
            c: dy.c.into(),
            g: dy.g.into(),
            jp: dy.jp.into(),
            passive_rates: dy.passive_rates.into(),
        })
    }

    pub fn loop_closure(r: &RobotParams, q: &V2, pose: &NaPose) -> V2 {
        syncsweep::model::robot::dynamics::loop_closure(r, &v(q), pose.src()).into()
    }

    /// A full evaluation (a metric sample) of `net`'s closed loop, in nalgebra types.
    pub struct NaRhs {
        pub q_ddot: Vec<V2>,
        pub tau: Vec<V2>,
        pub p: Vec<V2>,
        pub p_des: V2,
    }

    pub fn network_accelerations(
        net: &Network,
        t: f64,
        side: Side,
        q: &[V2],
        qd: &[V2],
    ) -> Option<NaRhs> {
        let q: Vec<Vec2<f64>> = q.iter().map(v).collect();
        let qd: Vec<Vec2<f64>> = qd.iter().map(v).collect();
        let mut r = Reference::new(net);
        let out: &RhsOut = r.evaluate(t, side, &q, &qd, Evaluation::Sample)?;
        let na = |x: &[Vec2<f64>]| x.iter().map(|&y| V2::from(y)).collect();
        Some(NaRhs {
            q_ddot: na(&out.q_ddot),
            tau: na(&out.tau),
            p: na(&out.p),
            p_des: out.p_des.into(),
        })
    }
}

/// The desired state of src's trajectory, in nalgebra types.
#[derive(Clone, Copy, Debug)]
pub struct NaDesired {
    pub p: V2,
    pub q: V2,
    pub q_dot: V2,
    pub q_ddot: V2,
}

/// src's `Trajectory::desired` in nalgebra types; `None` out of reach.
pub fn src_desired(
    traj: &syncsweep::model::trajectory::Trajectory,
    r: &RobotParams,
    t: f64,
) -> Option<NaDesired> {
    traj.desired_checked(r, t).map(|d| NaDesired {
        p: d.p.into(),
        q: d.q.into(),
        q_dot: d.q_dot.into(),
        q_ddot: d.q_ddot.into(),
    })
}

/// The numbers a row writes of its metrics, in a fixed order (None: no value), so that two
/// runs can be compared whole.
pub fn metric_values(m: &Metrics) -> Vec<Option<f64>> {
    vec![
        m.sync_err_max,
        m.sync_err_final,
        m.sync_time,
        m.track_err_final,
        m.track_time,
        Some(m.sync_iae),
        m.tau_peak,
        m.tau_rms,
        Some(m.effort),
        m.tau_sat_frac,
        Some(m.steps as f64),
    ]
}

/// Runs `case(law, method)` and `case("computed_torque", method)` for rk4 and dopri5, each
/// with sensor noise, a delay, a torque limit and a push (every part of the sampled
/// controller), asserts their metrics equal, and returns `law`'s rows.
pub fn assert_computed_torques_rows(
    law: &str,
    case: impl Fn(&str, &str) -> String,
) -> Vec<Metrics> {
    let rest = "[sensing]\nsigma_qd = 0.01\ndelay = 1\n[actuator]\ntau_max = 0.8\n\
                [[disturbance]]\nrobot = 2\nfx = 1.0\nt0 = 2.0\nduration = 0.1\n";
    ["rk4", "dopri5"]
        .iter()
        .map(|method| {
            let run =
                |l: &str| syncsweep::engine::cpu::simulate(&net(&(case(l, method) + rest), 0));
            let (ct, other) = (run("computed_torque"), run(law));
            assert_eq!(metric_values(&ct), metric_values(&other), "{law}, {method}");
            assert_eq!(ct.status, other.status, "{law}, {method}");
            other
        })
        .collect()
}

/// Why the network of row 0 of sweep file `text` cannot be built (panics if it can).
pub fn build_error(text: &str) -> String {
    Sweep::from_toml_str(text, "t.toml")
        .and_then(|s| s.network(0))
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

/// The payload case of MODEL.md 10.2 and 10.3: 0.2 kg on every robot of a ring coupled by
/// `coupling`, plant mode, rk4, 5 ms, 8 s, the paper's start and circle, under `law` with the
/// `[control]` lines `gains`.
pub fn payload_case(law: &str, coupling: f64, gains: &str) -> String {
    format!(
        "[network]\nrobots = 4\ntopology = \"ring\"\ncoupling = {coupling}\n\
         [control]\nlaw = \"{law}\"\n{gains}\n\
         [integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 8.0\n\
         [plant]\npayload = 0.2\n"
    )
}
