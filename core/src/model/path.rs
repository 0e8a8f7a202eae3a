//! The shapes of the desired path (MODEL.md 10.1), each written as the Fourier series
//! [`Trajectory`] runs, and the check that a path stays in the workspace and away from both
//! chains' singular configurations.

use crate::model::robot::kinematics::{
    forward_kinematics, inverse_kinematics, parallel_singular_margin, reach_margins,
};
use crate::model::robot::RobotParams;
use crate::model::trajectory::{Harmonic, Trajectory, MAX_HARMONICS};
use crate::model::InvalidParameter;
use crate::real::Vec2;

named_enum! {
    /// The shape of the desired path (`trajectory.shape`, MODEL.md 10.1).
    #[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
    pub enum Shape {
        /// `c + r (cos 2 pi u, sin 2 pi u)`: the paper's.
        Circle = "circle",
        /// `c + R(angle) (radius_x cos 2 pi u, radius_y sin 2 pi u)`.
        Ellipse = "ellipse",
        /// Gerono's: `c + (width / 2 cos 2 pi u, height / 2 sin 4 pi u)`.
        Lemniscate = "lemniscate",
        /// `c + sum_k (a_k cos 2 pi k u + b_k sin 2 pi k u)` from the user's coefficients.
        Fourier = "fourier",
    }
}

impl Shape {
    /// The shape's own parameters read back from its harmonics `h`, for a caption (lengths
    /// in m and angles in rad written by `g`): `, radius 0.053 m`.
    pub fn describe(&self, h: &[Harmonic], g: impl Fn(f64) -> String) -> String {
        match self {
            Shape::Circle => format!(", radius {} m", g(h[0].a.x)),
            Shape::Ellipse => format!(
                ", radii {} x {} m, angle {} rad",
                g(h[0].a.x.hypot(h[0].a.y)),
                g(h[0].b.x.hypot(h[0].b.y)),
                g(h[0].a.y.atan2(h[0].a.x))
            ),
            Shape::Lemniscate => format!(", {} x {} m", g(2.0 * h[0].a.x), g(2.0 * h[1].b.y)),
            Shape::Fourier => format!(", {} harmonics", h.len()),
        }
    }
}

/// One row's path: its shape and the shape's own parameters (m, rad).
#[derive(Clone, Debug, PartialEq)]
pub enum PathSpec {
    /// The paper's shape.
    Circle {
        /// m
        radius: f64,
    },
    /// An ellipse, its x semi-axis turned by `angle`.
    Ellipse {
        /// m, the semi-axis along x before the turn
        radius_x: f64,
        /// m, the semi-axis along y before the turn
        radius_y: f64,
        /// rad, counter-clockwise
        angle: f64,
    },
    /// Gerono's lemniscate (a figure eight).
    Lemniscate {
        /// m, overall along x
        width: f64,
        /// m, overall along y
        height: f64,
    },
    /// The user's series.
    Fourier {
        /// m, rows `[a_x, b_x, a_y, b_y]`, row `k - 1` harmonic `k`
        harmonics: Vec<[f64; 4]>,
    },
}

impl PathSpec {
    /// The shape it is.
    pub fn shape(&self) -> Shape {
        match self {
            PathSpec::Circle { .. } => Shape::Circle,
            PathSpec::Ellipse { .. } => Shape::Ellipse,
            PathSpec::Lemniscate { .. } => Shape::Lemniscate,
            PathSpec::Fourier { .. } => Shape::Fourier,
        }
    }

    /// The harmonics of `P(u) - c`; the error names the parameter that is out of range.
    pub fn series(&self) -> Result<Vec<Harmonic>, InvalidParameter> {
        let non_neg = |name: &str, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                Err(InvalidParameter::new(format!(
                    "{name} must be a non-negative length in m, got {x}"
                )))
            }
        };
        let h = |ax: f64, bx: f64, ay: f64, by: f64| Harmonic {
            a: Vec2::new(ax, ay),
            b: Vec2::new(bx, by),
        };
        Ok(match self {
            PathSpec::Circle { radius } => {
                let r = non_neg("radius", *radius)?;
                vec![h(r, 0.0, 0.0, r)]
            }
            PathSpec::Ellipse {
                radius_x,
                radius_y,
                angle,
            } => {
                let (rx, ry) = (
                    non_neg("radius_x", *radius_x)?,
                    non_neg("radius_y", *radius_y)?,
                );
                if !angle.is_finite() {
                    return Err(InvalidParameter::new(format!(
                        "angle must be finite (rad), got {angle}"
                    )));
                }
                let (s, c) = angle.sin_cos();
                vec![h(rx * c, -(ry * s), rx * s, ry * c)]
            }
            PathSpec::Lemniscate { width, height } => {
                let (w, ht) = (non_neg("width", *width)?, non_neg("height", *height)?);
                vec![h(w / 2.0, 0.0, 0.0, 0.0), h(0.0, 0.0, 0.0, ht / 2.0)]
            }
            PathSpec::Fourier { harmonics } => {
                if harmonics.is_empty() || harmonics.len() > MAX_HARMONICS {
                    return Err(InvalidParameter::new(format!(
                        "harmonics takes 1 to {MAX_HARMONICS} rows [a_x, b_x, a_y, b_y], got {}",
                        harmonics.len()
                    )));
                }
                harmonics
                    .iter()
                    .map(|&[ax, bx, ay, by]| h(ax, bx, ay, by))
                    .collect()
            }
        })
    }

    /// The trajectory about `center` (m), `laps` turns in `t_final` (s), not yet checked
    /// against a robot ([`check_path`]).
    pub fn trajectory(
        &self,
        center: Vec2<f64>,
        t_final: f64,
        laps: f64,
    ) -> Result<Trajectory, InvalidParameter> {
        let mut t = Trajectory::from_series(center, &self.series()?, t_final).with_laps(laps);
        t.shape = self.shape();
        t.validate()?;
        Ok(t)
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
    for k in 0..CHECK_POINTS {
        let u = k as f64 / CHECK_POINTS as f64;
        let p = trajectory.at(u);
        let at = || format!("at u = {u:.3}, P = ({:.4}, {:.4}) m", p.x, p.y);
        let [left, right] = reach_margins(robot, &p);
        for (chain, margin) in [("left (joint 1)", left), ("right (joint 2)", right)] {
            if !(margin >= REACH_MARGIN) {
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
        if !(det >= PARALLEL_MARGIN) {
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
