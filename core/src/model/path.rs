//! The shapes of the desired path (MODEL.md 10.1), each written as the Fourier series that
//! [`crate::model::trajectory::Trajectory`] runs, or (waypoints) as the knots and tangents of
//! a closed cubic spline.

use crate::model::InvalidParameter;
use crate::real::Vec2;

/// Terms a path may have (harmonics of a Fourier series, or a spline's waypoints). The terms
/// live out of line (a pack's lanes pad theirs to the longest; the GPU reads them from a
/// table of the batch's distinct paths), so the bound only keeps a path's evaluation cost
/// (one pass over its terms per evaluation) within reason.
pub const MAX_TERMS: usize = 256;

/// Harmonic `k` of a path: `a cos(2 pi k u) + b sin(2 pi k u)`, per coordinate (m). A
/// waypoints path keeps its knots in the same terms: `a` the point about the centre (m), `b`
/// the tangent `dP/du` there (m per turn).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Harmonic<R = f64> {
    /// Cosine coefficients `(a_x,k, a_y,k)` (m).
    pub a: Vec2<R>,
    /// Sine coefficients `(b_x,k, b_y,k)` (m).
    pub b: Vec2<R>,
}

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
        /// The closed periodic cubic spline through the user's points (m, where the path
        /// passes), knots at chord lengths.
        Waypoints = "waypoints",
    }
}

/// The terms [`Trajectory`](crate::model::trajectory::Trajectory) runs for one path: its
/// harmonics, or a spline's knots (`a` the point, `b` the tangent `dP/du`) with their path
/// parameters `u_k` in `[0, 1)`, `u_0 = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct PathTerms {
    /// Harmonics `1 ..`, or the spline's knots.
    pub terms: Vec<Harmonic>,
    /// The spline's knot parameters (`None`: a Fourier series).
    pub knots: Option<Vec<f64>>,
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
            Shape::Waypoints => format!(", {} waypoints", h.len()),
        }
    }
}

/// A path's value out of range: which shape parameter (`radius_x`, the name of its
/// `trajectory.` key; `None` for the timing or the centre) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{error}")]
pub struct PathParamError {
    /// The shape parameter, as its key names it under `[trajectory]`.
    pub param: Option<&'static str>,
    /// What is wrong with it.
    pub error: InvalidParameter,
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
    /// The user's points, in the order the path visits them (the first is `u = 0`).
    Waypoints {
        /// m, rows `[x, y]` where the path passes
        points: Vec<[f64; 2]>,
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
            PathSpec::Waypoints { .. } => Shape::Waypoints,
        }
    }

    /// What the trajectory runs: the harmonics of `P(u) - c`, or a spline's knots; the error
    /// names the parameter that is out of range.
    pub fn terms(&self) -> Result<PathTerms, PathParamError> {
        let series = |terms| Ok(PathTerms { terms, knots: None });
        match self {
            PathSpec::Waypoints { points } => periodic_spline(points),
            _ => series(self.series()?),
        }
    }

    /// The harmonics of `P(u) - c` of a Fourier shape (a spline has none: `terms` takes it);
    /// the error names the parameter that is out of range.
    fn series(&self) -> Result<Vec<Harmonic>, PathParamError> {
        let bad = |param: &'static str, message: String| PathParamError {
            param: Some(param),
            error: InvalidParameter::new(message),
        };
        let non_neg = |param: &'static str, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                Err(bad(
                    param,
                    format!("{param} must be a non-negative length in m, got {x}"),
                ))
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
                    return Err(bad(
                        "angle",
                        format!("angle must be finite (rad), got {angle}"),
                    ));
                }
                let (s, c) = angle.sin_cos();
                vec![h(rx * c, -(ry * s), rx * s, ry * c)]
            }
            PathSpec::Lemniscate { width, height } => {
                let (w, ht) = (non_neg("width", *width)?, non_neg("height", *height)?);
                vec![h(w / 2.0, 0.0, 0.0, 0.0), h(0.0, 0.0, 0.0, ht / 2.0)]
            }
            PathSpec::Fourier { harmonics } => {
                if harmonics.is_empty() || harmonics.len() > MAX_TERMS {
                    return Err(bad(
                        "harmonics",
                        format!(
                            "harmonics takes 1 to {MAX_TERMS} rows [a_x, b_x, a_y, b_y], \
                             got {}",
                            harmonics.len()
                        ),
                    ));
                }
                harmonics
                    .iter()
                    .map(|&[ax, bx, ay, by]| h(ax, bx, ay, by))
                    .collect()
            }
            PathSpec::Waypoints { .. } => unreachable!("PathSpec::terms solves the spline"),
        })
    }
}

/// The closed cubic spline through `points` (m) with knots at cumulative
/// chord lengths, `u_k = s_k / L`: the tangents `m_k = dP/du` that make it twice continuously
/// differentiable all round, from the cyclic system
/// `h_k m_{k-1} + 2 (h_{k-1} + h_k) m_k + h_{k-1} m_{k+1} = 3 (h_k d_{k-1} + h_{k-1} d_k)`,
/// `h_k = u_{k+1} - u_k`, `d_k = (p_{k+1} - p_k) / h_k` (de Boor, A Practical Guide to
/// Splines, ch. IV, the periodic end condition).
fn periodic_spline(points: &[[f64; 2]]) -> Result<PathTerms, PathParamError> {
    let bad = |message: String| PathParamError {
        param: Some("points"),
        error: InvalidParameter::new(message),
    };
    let n = points.len();
    if !(3..=MAX_TERMS).contains(&n) {
        return Err(bad(format!(
            "points takes 3 to {MAX_TERMS} rows [x, y] (m), got {n}"
        )));
    }
    if let Some(k) = points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(bad(format!("point {} is not a finite [x, y] in m", k + 1)));
    }
    let p: Vec<Vec2<f64>> = points.iter().map(|&[x, y]| Vec2::new(x, y)).collect();
    let chord: Vec<f64> = (0..n).map(|k| (p[(k + 1) % n] - p[k]).norm()).collect();
    if let Some(k) = chord.iter().position(|&c| c <= 1e-9) {
        return Err(bad(format!(
            "points {} and {} coincide; a spline's knots need distinct neighbours",
            k + 1,
            (k + 1) % n + 1
        )));
    }
    let length: f64 = chord.iter().sum();
    let h: Vec<f64> = chord.iter().map(|c| c / length).collect();
    let mut knots = vec![0.0; n];
    for k in 1..n {
        knots[k] = knots[k - 1] + h[k - 1];
    }
    let d: Vec<Vec2<f64>> = (0..n)
        .map(|k| (p[(k + 1) % n] - p[k]) * (1.0 / h[k]))
        .collect();
    let prev = |k: usize| (k + n - 1) % n;
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        let (hp, hk) = (h[prev(i)], h[i]);
        if j == i {
            2.0 * (hp + hk)
        } else if j == prev(i) {
            hk
        } else if j == (i + 1) % n {
            hp
        } else {
            0.0
        }
    });
    let lu = a.lu();
    let solve = |f: &dyn Fn(&Vec2<f64>) -> f64| {
        let rhs = nalgebra::DVector::from_fn(n, |i, _| {
            3.0 * (h[i] * f(&d[prev(i)]) + h[prev(i)] * f(&d[i]))
        });
        lu.solve(&rhs).expect("diagonally dominant")
    };
    let (mx, my) = (solve(&|v| v.x), solve(&|v| v.y));
    Ok(PathTerms {
        terms: (0..n)
            .map(|k| Harmonic {
                a: p[k],
                b: Vec2::new(mx[k], my[k]),
            })
            .collect(),
        knots: Some(knots),
    })
}
