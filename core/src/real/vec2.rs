//! 2-vectors and 2x2 matrices over [`Real`]: the joint pairs `(q1, q2)`, planar points and the
//! reduced 2x2 dynamics.
//!
//! nalgebra's `Vector2` / `Matrix2` are generic too, but their products are ordinary
//! `#[inline]` functions: inside a function compiled for AVX-512, LLVM left
//! `Matrix2 * Vector2` out of line, compiled for the baseline SSE2, which loses the vector
//! width. These are small and `#[inline(always)]`. For `f64` they convert to and from
//! nalgebra's types.

use super::Real;
use nalgebra::{Matrix2, Vector2};
use std::ops::{Add, AddAssign, Index, Mul, Neg, Sub, SubAssign};

/// A 2-vector `(x, y)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Vec2<R> {
    /// First component.
    pub x: R,
    /// Second component.
    pub y: R,
}

/// A 2x2 matrix, `[[m00, m01], [m10, m11]]` (row, column).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Mat2<R> {
    /// Row 0, column 0.
    pub m00: R,
    /// Row 0, column 1.
    pub m01: R,
    /// Row 1, column 0.
    pub m10: R,
    /// Row 1, column 1.
    pub m11: R,
}

impl<R: Real> Vec2<R> {
    /// `(x, y)`.
    #[inline(always)]
    pub fn new(x: R, y: R) -> Self {
        Vec2 { x, y }
    }
    /// `(0, 0)`.
    #[inline(always)]
    pub fn zeros() -> Self {
        Vec2::new(R::zero(), R::zero())
    }
    /// Both components `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Vec2::new(R::splat(v), R::splat(v))
    }
    /// `x1 x2 + y1 y2`.
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        self.x * o.x + self.y * o.y
    }
    /// `x^2 + y^2`.
    #[inline(always)]
    pub fn norm_squared(self) -> R {
        self.x * self.x + self.y * self.y
    }
    /// Euclidean length.
    #[inline(always)]
    pub fn norm(self) -> R {
        self.norm_squared().sqrt()
    }
    /// `(x1 x2, y1 y2)`.
    #[inline(always)]
    pub fn component_mul(self, o: Self) -> Self {
        Vec2::new(self.x * o.x, self.y * o.y)
    }
    /// `f` applied to each component.
    #[inline(always)]
    pub fn map(self, f: impl Fn(R) -> R) -> Self {
        Vec2::new(f(self.x), f(self.y))
    }
    /// `a` where `m` is set, else `b`, per lane.
    #[inline(always)]
    pub fn select(m: R::Mask, a: Self, b: Self) -> Self {
        Vec2::new(R::select(m, a.x, b.x), R::select(m, a.y, b.y))
    }
    /// Lane `i` as an `f64` vector.
    #[inline(always)]
    pub fn lane(self, i: usize) -> Vec2<f64> {
        Vec2::new(self.x.lane(i), self.y.lane(i))
    }
    /// Sets lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, v: Vec2<f64>) {
        self.x.set_lane(i, v.x);
        self.y.set_lane(i, v.y);
    }
    /// Lane `i` is `f(i)`.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> Vec2<f64>) -> Self {
        let mut v = Vec2::zeros();
        for i in 0..R::LANES {
            v.set_lane(i, f(i));
        }
        v
    }
}

impl<R: Real> Mat2<R> {
    /// `[[m00, m01], [m10, m11]]`, row by row (as nalgebra's `Matrix2::new`).
    #[inline(always)]
    pub fn new(m00: R, m01: R, m10: R, m11: R) -> Self {
        Mat2 { m00, m01, m10, m11 }
    }
    /// `diag(d.x, d.y)`.
    #[inline(always)]
    pub fn from_diagonal(d: Vec2<R>) -> Self {
        Mat2::new(d.x, R::zero(), R::zero(), d.y)
    }
    /// The transpose.
    #[inline(always)]
    pub fn transpose(self) -> Self {
        Mat2::new(self.m00, self.m10, self.m01, self.m11)
    }
    /// The determinant.
    #[inline(always)]
    pub fn determinant(self) -> R {
        self.m00 * self.m11 - self.m01 * self.m10
    }
    /// `diag(v) * self`: row `i` scaled by `v_i`.
    #[inline(always)]
    pub fn scale_rows(self, v: Vec2<R>) -> Self {
        Mat2::new(
            v.x * self.m00,
            v.x * self.m01,
            v.y * self.m10,
            v.y * self.m11,
        )
    }
    /// Every entry times `s`.
    #[inline(always)]
    pub fn scale(self, s: R) -> Self {
        Mat2::new(self.m00 * s, self.m01 * s, self.m10 * s, self.m11 * s)
    }
    /// `self^{-1} x` by Cramer's rule.
    #[inline(always)]
    pub fn solve(self, x: Vec2<R>) -> Vec2<R> {
        let det = self.determinant();
        Vec2::new(
            (self.m11 * x.x - self.m01 * x.y) / det,
            (self.m00 * x.y - self.m10 * x.x) / det,
        )
    }
}

impl<R: Real> Add for Vec2<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}
impl<R: Real> Sub for Vec2<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}
impl<R: Real> Neg for Vec2<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Vec2::new(-self.x, -self.y)
    }
}
impl<R: Real> AddAssign for Vec2<R> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<R: Real> SubAssign for Vec2<R> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
/// Scaling by a number of the same kind.
impl<R: Real> Mul<R> for Vec2<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: R) -> Self {
        Vec2::new(self.x * s, self.y * s)
    }
}
impl<R: Real> Add for Mat2<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Mat2::new(
            self.m00 + o.m00,
            self.m01 + o.m01,
            self.m10 + o.m10,
            self.m11 + o.m11,
        )
    }
}
impl<R: Real> Sub for Mat2<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Mat2::new(
            self.m00 - o.m00,
            self.m01 - o.m01,
            self.m10 - o.m10,
            self.m11 - o.m11,
        )
    }
}
impl<R: Real> Neg for Mat2<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Mat2::new(-self.m00, -self.m01, -self.m10, -self.m11)
    }
}
impl<R: Real> Mul<Vec2<R>> for Mat2<R> {
    type Output = Vec2<R>;
    #[inline(always)]
    fn mul(self, v: Vec2<R>) -> Vec2<R> {
        Vec2::new(
            self.m00 * v.x + self.m01 * v.y,
            self.m10 * v.x + self.m11 * v.y,
        )
    }
}
impl<R: Real> Mul for Mat2<R> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Mat2::new(
            self.m00 * o.m00 + self.m01 * o.m10,
            self.m00 * o.m01 + self.m01 * o.m11,
            self.m10 * o.m00 + self.m11 * o.m10,
            self.m10 * o.m01 + self.m11 * o.m11,
        )
    }
}

impl<R> Index<usize> for Vec2<R> {
    type Output = R;
    #[inline(always)]
    fn index(&self, i: usize) -> &R {
        match i {
            0 => &self.x,
            1 => &self.y,
            _ => panic!("Vec2 index {i} out of range"),
        }
    }
}
impl<R> Index<(usize, usize)> for Mat2<R> {
    type Output = R;
    #[inline(always)]
    fn index(&self, (i, j): (usize, usize)) -> &R {
        match (i, j) {
            (0, 0) => &self.m00,
            (0, 1) => &self.m01,
            (1, 0) => &self.m10,
            (1, 1) => &self.m11,
            _ => panic!("Mat2 index ({i}, {j}) out of range"),
        }
    }
}

impl From<Vector2<f64>> for Vec2<f64> {
    fn from(v: Vector2<f64>) -> Self {
        Vec2::new(v[0], v[1])
    }
}
impl From<Vec2<f64>> for Vector2<f64> {
    fn from(v: Vec2<f64>) -> Self {
        Vector2::new(v.x, v.y)
    }
}
impl From<Mat2<f64>> for Matrix2<f64> {
    fn from(m: Mat2<f64>) -> Self {
        Matrix2::new(m.m00, m.m01, m.m10, m.m11)
    }
}
impl From<Matrix2<f64>> for Mat2<f64> {
    fn from(m: Matrix2<f64>) -> Self {
        Mat2::new(m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)])
    }
}

impl Vec2<f64> {
    /// The largest absolute component.
    pub fn amax(&self) -> f64 {
        self.x.abs().max(self.y.abs())
    }
}

impl Mat2<f64> {
    /// The largest absolute entry.
    pub fn amax(&self) -> f64 {
        self.m00
            .abs()
            .max(self.m01.abs())
            .max(self.m10.abs())
            .max(self.m11.abs())
    }

    /// The inverse, or `None` where the determinant is zero or not finite.
    pub fn try_inverse(&self) -> Option<Mat2<f64>> {
        let det = self.determinant();
        (det != 0.0 && det.is_finite())
            .then(|| Mat2::new(self.m11, -self.m01, -self.m10, self.m00).scale(1.0 / det))
    }
}

impl<R: Real> Sub for &Vec2<R> {
    type Output = Vec2<R>;
    #[inline(always)]
    fn sub(self, o: Self) -> Vec2<R> {
        *self - *o
    }
}
impl<R: Real> Add for &Vec2<R> {
    type Output = Vec2<R>;
    #[inline(always)]
    fn add(self, o: Self) -> Vec2<R> {
        *self + *o
    }
}
