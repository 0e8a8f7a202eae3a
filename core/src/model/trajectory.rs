//! The desired path (MODEL.md 2 and 10.1): a closed curve `P(u)` as a Fourier series about its
//! centre (the circle is one harmonic, paper eqs. (33)-(34)), run `laps` times with a quintic
//! (minimum-jerk) timing law and then held, its image in joint space by inverse kinematics, and
//! the check that a robot can follow it.

pub use crate::model::path::{Harmonic, MAX_TERMS};
use crate::model::path::{PathParamError, PathSpec, PathTerms, Shape};
use crate::model::robot::kinematics::{
    forward_kinematics, inverse_kinematics, inverse_rates, parallel_singular_margin, reach_margins,
};
use crate::model::robot::RobotParams;
use crate::model::InvalidParameter;
use crate::real::{Mask, Real, Vec2};
use std::f64::consts::PI;
use std::sync::Arc;

/// The path and its timing (`R = f64`), or one per lane.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<R = f64> {
    /// What the path is (in a pack: lane 0's; for captions only, the series is the path).
    pub shape: Shape,
    /// The path's centre `c` (m).
    pub center: Vec2<R>,
    /// Harmonics `k = 1 ..` of `P(u) - c`, or a waypoints path's knots (point and tangent,
    /// [`Harmonic`]); in a pack, as many as the longest lane's, the shorter lanes' padded
    /// with zeros.
    pub series: Arc<[Harmonic<R>]>,
    /// A waypoints path's knot parameters `u_k` in `[0, 1)`, `u_0 = 0`, one per term of
    /// `series`; a padding lane's (and a series' all) are 2, past every `u`.
    pub knots: Arc<[R]>,
    /// 1 where the path is a spline through waypoints, 0 where it is a Fourier series.
    pub spline: R,
    /// Turns of the path over `t_final` (a whole number; 1 in the paper).
    pub laps: R,
    /// Time to go round `laps` times (s); after it the point holds still at `u = 0`.
    pub t_final: R,
}

impl Default for Trajectory<f64> {
    /// The paper's circle: centre `(0.14, 0.21)`, radius `0.053`, `t_final = 4 s`, once round.
    fn default() -> Self {
        Self::circle(Vec2::new(0.14, 0.21), 0.053, 4.0)
    }
}

impl Trajectory<f64> {
    /// The circle of `radius` (m) about `center` (m), once round in `t_final` (s).
    pub fn circle(center: Vec2<f64>, radius: f64, t_final: f64) -> Self {
        let circle = Self::from_series(
            center,
            &[Harmonic {
                a: Vec2::new(radius, 0.0),
                b: Vec2::new(0.0, radius),
            }],
            t_final,
        );
        Trajectory {
            shape: Shape::Circle,
            ..circle
        }
    }

    /// The path `c + sum_k series[k - 1]`, once round in `t_final` (s); at most
    /// [`MAX_TERMS`] harmonics (the caller checks).
    pub fn from_series(center: Vec2<f64>, series: &[Harmonic], t_final: f64) -> Self {
        Trajectory {
            shape: Shape::Fourier,
            center,
            series: series.into(),
            knots: vec![UNUSED_KNOT; series.len()].into(),
            spline: 0.0,
            laps: 1.0,
            t_final,
        }
    }

    /// The path `spec` about `center` (m), `laps` turns in `t_final` (s), not yet checked
    /// against a robot ([`check_path`]).
    pub fn from_spec(
        spec: &PathSpec,
        center: Vec2<f64>,
        t_final: f64,
        laps: f64,
    ) -> Result<Self, PathParamError> {
        let PathTerms { mut terms, knots } = spec.terms()?;
        if knots.is_some() {
            // The points are where the path passes (MODEL.md 10.1): stored about the centre,
            // which any value of serves.
            for h in &mut terms {
                h.a -= center;
            }
        }
        let mut t = Trajectory {
            shape: spec.shape(),
            laps,
            ..Self::from_series(center, &terms, t_final)
        };
        if let Some(knots) = knots {
            t.knots = knots.into();
            t.spline = 1.0;
        }
        t.validate()
            .map_err(|error| PathParamError { param: None, error })?;
        Ok(t)
    }

    /// What the path is, for a caption: `circle centre (0.14, 0.21) m, radius 0.053 m`.
    pub fn label(&self) -> String {
        let g = short;
        let mut s = format!(
            "{} centre ({}, {}) m",
            self.shape.name(),
            g(self.center.x),
            g(self.center.y)
        );
        s += &self.shape.describe(&self.series, short);
        if self.laps != 1.0 {
            s += &format!(", {} laps", self.laps);
        }
        s
    }

    /// `P(u)` (m) at path parameter `u` (one turn per unit), without the timing.
    pub fn at(&self, u: f64) -> Vec2<f64> {
        self.shape_at(u * 2.0 * PI).0
    }
}

/// The desired state at one instant, in task and joint space.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Desired<R = f64> {
    /// `P_des` (m).
    pub p: Vec2<R>,
    /// `q_des` (rad).
    pub q: Vec2<R>,
    /// `q_des_dot` (rad/s).
    pub q_dot: Vec2<R>,
    /// `q_des_ddot` (rad/s^2).
    pub q_ddot: Vec2<R>,
}

impl<R: Real> Desired<R> {
    /// Every lane `d`.
    #[inline(always)]
    pub fn splat(d: &Desired) -> Self {
        let v = |x: Vec2<f64>| Vec2::new(R::splat(x.x), R::splat(x.y));
        Desired {
            p: v(d.p),
            q: v(d.q),
            q_dot: v(d.q_dot),
            q_ddot: v(d.q_ddot),
        }
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> Desired) -> Self {
        Desired {
            p: Vec2::from_fn(|i| f(i).p),
            q: Vec2::from_fn(|i| f(i).q),
            q_dot: Vec2::from_fn(|i| f(i).q_dot),
            q_ddot: Vec2::from_fn(|i| f(i).q_ddot),
        }
    }
    /// Lane `i`.
    pub fn lane(&self, i: usize) -> Desired {
        Desired {
            p: self.p.lane(i),
            q: self.q.lane(i),
            q_dot: self.q_dot.lane(i),
            q_ddot: self.q_ddot.lane(i),
        }
    }
}

impl<R: Real> Trajectory<R> {
    /// Lane `i` holds the trajectory `lane(i)`.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a Trajectory) -> Self {
        let terms = (0..R::LANES)
            .map(|i| lane(i).series.len())
            .max()
            .unwrap_or(0);
        let term = |i: usize, k: usize| lane(i).series.get(k).copied().unwrap_or_default();
        let series = (0..terms)
            .map(|k| Harmonic {
                a: Vec2::from_fn(|i| term(i, k).a),
                b: Vec2::from_fn(|i| term(i, k).b),
            })
            .collect();
        let knot = |i: usize, k: usize| lane(i).knots.get(k).copied().unwrap_or(UNUSED_KNOT);
        Trajectory {
            shape: lane(0).shape,
            center: Vec2::from_fn(|i| lane(i).center),
            series,
            knots: (0..terms).map(|k| R::from_fn(|i| knot(i, k))).collect(),
            spline: R::from_fn(|i| lane(i).spline),
            laps: R::from_fn(|i| lane(i).laps),
            t_final: R::from_fn(|i| lane(i).t_final),
        }
    }

    /// The path angle `theta(t) = 2 pi u(t)` (rad, `laps` turns, not wrapped) and its first two
    /// time derivatives (rad/s, rad/s^2).
    #[inline(always)]
    pub fn angle(&self, t: R) -> (R, R, R) {
        let tau = t / self.t_final;
        let done = tau.ge(R::splat(1.0));
        let tau = tau.max(R::zero());
        let turns = self.laps * (2.0 * PI);
        let (t2, t3) = (tau * tau, tau * tau * tau);
        let theta = (t3 * 10.0 - t3 * 15.0 * tau + t3 * 6.0 * t2) * turns;
        let theta_dot = (t2 * 30.0 - t3 * 60.0 + t2 * 30.0 * t2) * turns / self.t_final;
        let theta_ddot =
            (tau * 60.0 - t2 * 180.0 + t3 * 120.0) * turns / (self.t_final * self.t_final);
        (
            R::select(done, turns, theta),
            R::select(done, R::zero(), theta_dot),
            R::select(done, R::zero(), theta_ddot),
        )
    }

    /// `P`, `dP/dtheta` and `d^2P/dtheta^2` at path angle `theta` (m, m/rad, m/rad^2).
    /// Harmonic `k`'s `(cos k theta, sin k theta)` comes from the previous one by the angle
    /// sum, so a path costs one `sin_cos` whatever its harmonics; for the circle the sums are
    /// those of `r (cos theta, sin theta)` bit for bit (the other terms add zeros).
    #[inline(always)]
    pub fn shape_at(&self, theta: R) -> (Vec2<R>, Vec2<R>, Vec2<R>) {
        let (s1, c1) = theta.sin_cos();
        let (mut s, mut c) = (s1, c1);
        let mut p = Vec2::zeros();
        let mut d1 = Vec2::zeros();
        let mut d2 = Vec2::zeros();
        for (k, h) in self.series.iter().enumerate() {
            if k > 0 {
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            }
            let kf = R::splat((k + 1) as f64);
            let value = h.a * c + h.b * s;
            p += value;
            d1 += (h.b * c - h.a * s) * kf;
            d2 -= value * (kf * kf);
        }
        let spline = self.spline.gt(R::splat(0.5));
        if !spline.any() {
            return (self.center + p, d1, d2);
        }
        let (sp, s1, s2) = self.spline_at(theta);
        let pick = |a: Vec2<R>, b: Vec2<R>| {
            Vec2::new(R::select(spline, a.x, b.x), R::select(spline, a.y, b.y))
        };
        (self.center + pick(sp, p), pick(s1, d1), pick(s2, d2))
    }

    /// A waypoints path's `P - c`, `dP/dtheta`, `d^2P/dtheta^2` at path angle `theta`: the
    /// cubic Hermite segment of the knots about `u = theta / 2 pi` (mod 1), from the knots'
    /// points and tangents. Every lane selects its own segment, so a lane's knots past its
    /// last (at [`UNUSED_KNOT`]) are never taken and its last segment closes on knot 0.
    #[inline(always)]
    fn spline_at(&self, theta: R) -> (Vec2<R>, Vec2<R>, Vec2<R>) {
        let u = theta * (0.5 / PI);
        let u = u - u.floor();
        let n = self.series.len();
        let pick = |m: R::Mask, a: Vec2<R>, b: Vec2<R>| {
            Vec2::new(R::select(m, a.x, b.x), R::select(m, a.y, b.y))
        };
        let first = &self.series[0];
        let (mut p0, mut m0, mut u0) = (first.a, first.b, R::zero());
        let (mut p1, mut m1, mut u1) = (first.a, first.b, R::splat(1.0));
        for k in 0..n {
            let take = u.ge(self.knots[k]);
            // The segment from knot k ends at knot k + 1, or closes on knot 0.
            let (next_p, next_m, next_u) = if k + 1 < n {
                let wraps = self.knots[k + 1].gt(R::splat(1.0));
                let nk = &self.series[k + 1];
                (
                    pick(wraps, first.a, nk.a),
                    pick(wraps, first.b, nk.b),
                    R::select(wraps, R::splat(1.0), self.knots[k + 1]),
                )
            } else {
                (first.a, first.b, R::splat(1.0))
            };
            p0 = pick(take, self.series[k].a, p0);
            m0 = pick(take, self.series[k].b, m0);
            u0 = R::select(take, self.knots[k], u0);
            p1 = pick(take, next_p, p1);
            m1 = pick(take, next_m, m1);
            u1 = R::select(take, next_u, u1);
        }
        let h = u1 - u0;
        let t = (u - u0) / h;
        let (t2, t3) = (t * t, t * t * t);
        let (hm0, hm1) = (m0 * h, m1 * h);
        let p = p0 * (t3 * 2.0 - t2 * 3.0 + 1.0)
            + hm0 * (t3 - t2 * 2.0 + t)
            + p1 * (t2 * 3.0 - t3 * 2.0)
            + hm1 * (t3 - t2);
        let du = p0 * (t2 * 6.0 - t * 6.0)
            + hm0 * (t2 * 3.0 - t * 4.0 + 1.0)
            + p1 * (t * 6.0 - t2 * 6.0)
            + hm1 * (t2 * 3.0 - t * 2.0);
        let du2 = p0 * (t * 12.0 - 6.0)
            + hm0 * (t * 6.0 - 4.0)
            + p1 * (R::splat(6.0) - t * 12.0)
            + hm1 * (t * 6.0 - 2.0);
        // dP/dtheta = dP/du / (2 pi), per knot interval of length h.
        let per_rad = R::splat(0.5 / PI) / h;
        (p, du * per_rad, du2 * (per_rad * per_rad))
    }

    /// `P_des(t)` and its first two derivatives (m, m/s, m/s^2).
    #[inline(always)]
    pub fn point(&self, t: R) -> (Vec2<R>, Vec2<R>, Vec2<R>) {
        let (th, thd, thdd) = self.angle(t);
        let (p, d1, d2) = self.shape_at(th);
        let p_dot = d1 * thd;
        let p_ddot = d2 * thd * thd + d1 * thdd;
        (p, p_dot, p_ddot)
    }

    /// The desired state at time `t` (s) for a robot with parameters `robot`, and the lanes
    /// where the path leaves the workspace.
    #[inline(always)]
    pub fn desired(&self, robot: &RobotParams<R>, t: R) -> (Desired<R>, R::Mask) {
        let (p, p_dot, p_ddot) = self.point(t);
        let (q, out_of_reach) = inverse_kinematics(robot, &p);
        let (q_dot, q_ddot) = inverse_rates(robot, &q, &p, &p_dot, &p_ddot);
        (
            Desired {
                p,
                q,
                q_dot,
                q_ddot,
            },
            out_of_reach,
        )
    }
}

impl Trajectory<f64> {
    /// [`Trajectory::desired`] of one robot; `None` when the circle leaves the workspace.
    pub fn desired_checked(&self, robot: &RobotParams, t: f64) -> Option<Desired> {
        let (d, out_of_reach) = self.desired(robot, t);
        (!out_of_reach.any()).then_some(d)
    }

    /// Checks the parameters; the message names the offending one.
    pub fn validate(&self) -> Result<(), crate::model::InvalidParameter> {
        let bad = |m: String| Err(crate::model::InvalidParameter(m));
        if !(self.t_final.is_finite() && self.t_final > 0.0) {
            return bad(format!(
                "t_final must be a positive time in s, got {}",
                self.t_final
            ));
        }
        if !(self.laps >= 1.0 && self.laps.fract() == 0.0 && self.laps.is_finite()) {
            return bad(format!(
                "laps must be a whole number >= 1, got {}",
                self.laps
            ));
        }
        if !(self.center.x.is_finite() && self.center.y.is_finite()) {
            return bad("center_x and center_y must be finite".into());
        }
        let finite = |h: &Harmonic| [h.a.x, h.a.y, h.b.x, h.b.y].iter().all(|x| x.is_finite());
        if self.series.is_empty() || self.series.len() > MAX_TERMS {
            return bad(format!(
                "a path has 1 to {MAX_TERMS} terms, got {}",
                self.series.len()
            ));
        }
        if self.knots.len() != self.series.len() {
            return bad(format!(
                "a path has one knot parameter per term: {} knots for {} terms",
                self.knots.len(),
                self.series.len()
            ));
        }
        if !self.series.iter().all(finite) {
            return bad("the path's coefficients must be finite lengths in m".into());
        }
        Ok(())
    }
}

/// The knot parameter of a slot no knot uses: past every `u` in `[0, 1)`.
pub const UNUSED_KNOT: f64 = 2.0;

/// `x` to 4 decimals, without trailing zeros (a caption's lengths in m and angles in rad).
pub(crate) fn short(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

/// Values of `u` at which [`check_path`] tests a path.
pub const CHECK_POINTS: usize = 1000;
/// Least discriminant of either chain's inverse kinematics, relative to its scale.
pub const REACH_MARGIN: f64 = 1e-6;
/// Least `|det Phi_p|`, relative to its value at the start of the paper's circle.
pub const PARALLEL_MARGIN: f64 = 1e-3;

/// Whether `robot` can follow `trajectory`'s path (MODEL.md 10.1): at [`CHECK_POINTS`] values
/// of `u` both chains' inverse kinematics have a real root with a margin (no point out of reach
/// or at a serial singularity) and the passive chain's Jacobian is away from zero (no parallel
/// singularity). The error names the first `u`, its point and the test that failed.
pub fn check_path(robot: &RobotParams, trajectory: &Trajectory) -> Result<(), InvalidParameter> {
    let start = Trajectory::default().at(0.0);
    let reference = parallel_at(robot, &start)
        .filter(|&d| d > 0.0)
        .unwrap_or(1.0);
    // The knots too: the points the path was asked to pass (MODEL.md 10.1).
    let knots = if trajectory.spline > 0.5 {
        trajectory.knots.to_vec()
    } else {
        Vec::new()
    };
    let us = (0..CHECK_POINTS).map(|k| k as f64 / CHECK_POINTS as f64);
    for u in us.chain(knots) {
        let p = trajectory.at(u);
        let at = || format!("at u = {u:.3}, P = ({:.4}, {:.4}) m", p.x, p.y);
        let [left, right] = reach_margins(robot, &p);
        for (chain, margin) in [("left (joint 1)", left), ("right (joint 2)", right)] {
            if margin.is_nan() || margin < REACH_MARGIN {
                let why = if margin < 0.0 {
                    "out of the robot's reach".to_string()
                } else {
                    format!("at its reach's edge (a serial singularity: margin {margin:.1e})")
                };
                return Err(InvalidParameter::new(format!(
                    "the path is {why} {}: the {chain} arm's inverse kinematics needs a \
                     discriminant above {REACH_MARGIN:.0e} of its scale",
                    at()
                )));
            }
        }
        let det = parallel_at(robot, &p).unwrap_or(0.0) / reference;
        if det.is_nan() || det < PARALLEL_MARGIN {
            return Err(InvalidParameter::new(format!(
                "the path passes near a parallel singularity {}: |det Phi_p| is {det:.1e} of \
                 its value at the paper circle's start, under {PARALLEL_MARGIN:.0e}",
                at()
            )));
        }
    }
    Ok(())
}

/// `|sin(theta3 - theta4)|` of the pose that puts `P` at `p`, or `None` out of reach.
fn parallel_at(robot: &RobotParams, p: &Vec2<f64>) -> Option<f64> {
    let (q, out) = inverse_kinematics(robot, p);
    let (pose, bad) = forward_kinematics(robot, &q);
    (!out && !bad).then(|| parallel_singular_margin(&pose))
}
