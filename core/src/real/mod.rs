//! The number types the physics is written for, once.
//!
//! Every physics function (kinematics, dynamics, the desired path, the control laws, the
//! integrators and the metrics) is generic over [`Real`], as rapier and nalgebra are generic over
//! `SimdRealField`. Two kinds of type implement it:
//!
//! - `f64`: one network. This instance is the CPU reference, read next to MODEL.md.
//! - [`F64x2`], [`F64x4`], [`F64x8`]: one network per lane, so that one instruction advances
//!   2, 4 or 8 networks. They are the fast engine.
//!
//! A lane type is exactly `W` copies of `f64`: every operation, `sin_cos` included, is the
//! `f64` operation applied lane by lane (see `real::lanes`), and no operation is fused or
//! reordered, so lane `i` of a result is bit for bit the `f64` result on lane `i` of the
//! inputs. That is what makes the vector engine's rows equal the reference's, not merely close.
//!
//! Per-lane decisions (a lane that turned singular, a pulse that is on for some lanes) are
//! [`Mask`]s and [`Real::select`], not branches, so that lanes never break the pack.
//!
//! ```
//! use syncsweep::real::{F64x4, Real};
//! let x = F64x4::from_fn(|i| i as f64);
//! let (s, c) = x.sin_cos();
//! assert_eq!(s.lane(3), 3f64.sin_cos().0.max(s.lane(3)).min(s.lane(3)));
//! assert_eq!((s * s + c * c - 1.0).abs().lane(1) < 1e-15, true);
//! ```

mod lanes;
mod trig;
mod vec2;

pub use lanes::{F64x2, F64x4, F64x8, Mask2, Mask4, Mask8};
pub use trig::sin_cos;
pub use vec2::{Mat2, Vec2};

use std::fmt::Debug;
use std::ops::{
    Add, AddAssign, BitAnd, BitAndAssign, BitOr, BitOrAssign, Div, Mul, MulAssign, Neg, Not, Sub,
    SubAssign,
};

/// Per-lane booleans: `bool` for `f64`, one flag per lane for the lane types.
pub trait Mask:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
    + BitAndAssign
    + BitOrAssign
{
    /// Every lane `b`.
    fn splat(b: bool) -> Self;
    /// Lane `i` is `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> bool) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> bool;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Whether every lane is set.
    fn all(self) -> bool;
}

/// A real number, or several in lanes: what the physics computes with (see the module docs).
pub trait Real:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// The lanes' booleans.
    type Mask: Mask;
    /// Number of lanes (networks advanced at once).
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane `i` is `f(i)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `i`.
    fn lane(self, i: usize) -> f64;
    /// Sets lane `i`.
    fn set_lane(&mut self, i: usize, x: f64);
    /// Square root (IEEE, correctly rounded).
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Largest whole number not above.
    fn floor(self) -> Self;
    /// The larger of the two (the other where one is NaN, as `f64::max`).
    fn max(self, other: Self) -> Self;
    /// The smaller of the two (the other where one is NaN, as `f64::min`).
    fn min(self, other: Self) -> Self;
    /// `(sin x, cos x)` (see [`sin_cos`]).
    fn sin_cos(self) -> (Self, Self);
    /// Natural logarithm, the platform's `ln`.
    fn ln(self) -> Self;
    /// Arc tangent (rad), the platform's `atan`.
    fn atan(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// `self^e`, the platform's `powf`.
    fn powf(self, e: f64) -> Self;
    /// `self < other`, per lane.
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other`, per lane.
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other`, per lane.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self >= other`, per lane.
    fn ge(self, other: Self) -> Self::Mask;
    /// `self == other`, per lane.
    fn eq(self, other: Self) -> Self::Mask;
    /// Neither infinite nor NaN, per lane.
    fn is_finite(self) -> Self::Mask;
    /// `a` where `m` is set, else `b`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn all(self) -> bool {
        self
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, x: f64) {
        *self = x;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn floor(self) -> Self {
        f64::floor(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        trig::sin_cos(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn atan(self) -> Self {
        f64::atan(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline(always)]
    fn powf(self, e: f64) -> Self {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn lt(self, other: Self) -> bool {
        self < other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn gt(self, other: Self) -> bool {
        self > other
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn eq(self, other: Self) -> bool {
        self == other
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}
