//! `W` networks in the lanes of one value: `F64x2` (SSE2, NEON), `F64x4` (AVX2), `F64x8`
//! (AVX-512).
//!
//! Each operation applies the `f64` operation to every lane. The arithmetic is written out
//! lane by lane rather than as a loop over the lanes: thousands of such loops inlined into one
//! kernel made LLVM's loop passes (LoopRotate above all) 10 of the 11 minutes this crate took
//! to compile; written out, it compiles in about a minute. Comparisons, `select` and the mask
//! logic stay loops: written out too, they made the AVX2 kernels 5 % slower (`syncsweep
//! bench`, the two builds alternated), and there are few enough of them to cost little
//! compile time. Every operation is `#[inline(always)]`. Inside a function compiled for AVX2 or AVX-512
//! (`engine::cpu::isa`), LLVM turns the lanes of each into one vector instruction; the
//! arithmetic is the IEEE operation either way, never fused (no FMA) or reassociated, so every
//! lane equals the scalar result bit for bit. The `wide` crate was not used because it chooses
//! its instructions when it is compiled, not at run time: in a portable build its `f64x4` runs
//! as pairs of SSE2 operations whatever the CPU (its README says runtime dispatch does not work
//! with it), and its `sin_cos` measured 6.9 ns per value against 2.5 ns for the same algorithm
//! compiled at the dispatched width (BENCHMARKS.md, "SIMD").

use super::{trig, Mask, Real};
use std::ops::{
    Add, AddAssign, BitAnd, BitAndAssign, BitOr, BitOrAssign, Div, Mul, MulAssign, Neg, Not, Sub,
    SubAssign,
};

macro_rules! lane_type {
    ($name:ident, $mask:ident, $w:literal, $align:literal, [$($i:literal),*]) => {
        #[doc = concat!($w, " lanes of `f64`, one network each.")]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[repr(C, align($align))]
        pub struct $name(pub [f64; $w]);

        #[doc = concat!("One flag per lane of [`", stringify!($name), "`].")]
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct $mask(pub [bool; $w]);

        impl $name {
            #[inline(always)]
            fn map(self, f: impl Fn(f64) -> f64) -> Self {
                $name([$(f(self.0[$i])),*])
            }
            #[inline(always)]
            fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
                $name([$(f(self.0[$i], o.0[$i])),*])
            }
            #[inline(always)]
            fn test(self, o: Self, f: impl Fn(f64, f64) -> bool) -> $mask {
                let mut r = [false; $w];
                for i in 0..$w {
                    r[i] = f(self.0[i], o.0[i]);
                }
                $mask(r)
            }
        }

        impl Mask for $mask {
            #[inline(always)]
            fn splat(b: bool) -> Self {
                $mask([b; $w])
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> bool) -> Self {
                $mask([$(f($i)),*])
            }
            #[inline(always)]
            fn lane(self, i: usize) -> bool {
                self.0[i]
            }
            #[inline(always)]
            fn any(self) -> bool {
                let mut r = false;
                for i in 0..$w {
                    r |= self.0[i];
                }
                r
            }
            #[inline(always)]
            fn all(self) -> bool {
                let mut r = true;
                for i in 0..$w {
                    r &= self.0[i];
                }
                r
            }
        }

        impl BitAnd for $mask {
            type Output = Self;
            #[inline(always)]
            fn bitand(self, o: Self) -> Self {
                let mut r = self.0;
                for i in 0..$w {
                    r[i] &= o.0[i];
                }
                $mask(r)
            }
        }
        impl BitOr for $mask {
            type Output = Self;
            #[inline(always)]
            fn bitor(self, o: Self) -> Self {
                let mut r = self.0;
                for i in 0..$w {
                    r[i] |= o.0[i];
                }
                $mask(r)
            }
        }
        impl Not for $mask {
            type Output = Self;
            #[inline(always)]
            fn not(self) -> Self {
                let mut r = self.0;
                for x in r.iter_mut() {
                    *x = !*x;
                }
                $mask(r)
            }
        }
        impl BitAndAssign for $mask {
            #[inline(always)]
            fn bitand_assign(&mut self, o: Self) {
                *self = *self & o;
            }
        }
        impl BitOrAssign for $mask {
            #[inline(always)]
            fn bitor_assign(&mut self, o: Self) {
                *self = *self | o;
            }
        }

        impl Real for $name {
            type Mask = $mask;
            const LANES: usize = $w;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                $name([x; $w])
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
                $name([$(f($i)),*])
            }
            #[inline(always)]
            fn lane(self, i: usize) -> f64 {
                self.0[i]
            }
            #[inline(always)]
            fn set_lane(&mut self, i: usize, x: f64) {
                self.0[i] = x;
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                self.map(f64::sqrt)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                self.map(f64::abs)
            }
            #[inline(always)]
            fn floor(self) -> Self {
                self.map(f64::floor)
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                self.zip(o, f64::max)
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                self.zip(o, f64::min)
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                let sc = [$(trig::sin_cos(self.0[$i])),*];
                ($name([$(sc[$i].0),*]), $name([$(sc[$i].1),*]))
            }
            #[inline(always)]
            fn ln(self) -> Self {
                self.map(f64::ln)
            }
            #[inline(always)]
            fn atan(self) -> Self {
                self.map(f64::atan)
            }
            #[inline(always)]
            fn tanh(self) -> Self {
                self.map(f64::tanh)
            }
            #[inline(always)]
            fn powf(self, e: f64) -> Self {
                self.map(|a| a.powf(e))
            }
            #[inline(always)]
            fn lt(self, o: Self) -> $mask {
                self.test(o, |a, b| a < b)
            }
            #[inline(always)]
            fn le(self, o: Self) -> $mask {
                self.test(o, |a, b| a <= b)
            }
            #[inline(always)]
            fn gt(self, o: Self) -> $mask {
                self.test(o, |a, b| a > b)
            }
            #[inline(always)]
            fn ge(self, o: Self) -> $mask {
                self.test(o, |a, b| a >= b)
            }
            #[inline(always)]
            fn eq(self, o: Self) -> $mask {
                self.test(o, |a, b| a == b)
            }
            #[inline(always)]
            fn is_finite(self) -> $mask {
                self.test(self, |a, _| a.is_finite())
            }
            #[inline(always)]
            fn select(m: $mask, a: Self, b: Self) -> Self {
                let mut r = [0.0; $w];
                for i in 0..$w {
                    r[i] = if m.0[i] { a.0[i] } else { b.0[i] };
                }
                $name(r)
            }
        }

        lane_ops!($name, Add, add, AddAssign, add_assign, +);
        lane_ops!($name, Sub, sub, SubAssign, sub_assign, -);
        lane_ops!($name, Mul, mul, MulAssign, mul_assign, *);

        impl Div for $name {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: Self) -> Self {
                self.zip(o, |a, b| a / b)
            }
        }
        impl Div<f64> for $name {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: f64) -> Self {
                self.map(|a| a / o)
            }
        }
        impl Neg for $name {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                self.map(|a| -a)
            }
        }
    };
}

macro_rules! lane_ops {
    ($name:ident, $tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl $tr for $name {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl $tr<f64> for $name {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                self.map(|a| a $op o)
            }
        }
        impl $tra for $name {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}

lane_type!(F64x2, Mask2, 2, 16, [0, 1]);
lane_type!(F64x4, Mask4, 4, 32, [0, 1, 2, 3]);
lane_type!(F64x8, Mask8, 8, 64, [0, 1, 2, 3, 4, 5, 6, 7]);
