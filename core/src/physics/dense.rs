//! The dense linear solve of the adaptive law's coupled loop in the exact mode (MODEL.md 10.3,
//! "Exact mode"): Gaussian elimination with partial pivoting, lane by lane. Every lane pivots
//! on its own largest entry (rows are exchanged by selects), so the f64 reference and each
//! SIMD lane do the same arithmetic on the same network. Its WGSL twin of the same name is in
//! `shaders/control.wgsl`.

use crate::real::{Mask, Real};

/// A pivot of magnitude at most this (the system is dimensionless, its diagonal near 1)
/// marks the loop singular: a condition number beyond ~1e6, where the GPU's f32 keeps no
/// digit of the accelerations and the CPU's would be amplified as much.
pub const LOOP_PIVOT_TOL: f64 = 1e-6;

/// Solves `A x = b` for the `n x n` system stored row by row in `a` with `b` as an extra
/// last column (`n` rows of `n + 1`); the last column then holds `x`. Returns the lanes where
/// a pivot fell to [`LOOP_PIVOT_TOL`] or below; their `x` is meaningless.
#[inline(always)]
pub fn solve_augmented<R: Real>(a: &mut [R], n: usize) -> R::Mask {
    let w = n + 1;
    let mut singular = R::Mask::splat(false);
    for k in 0..n {
        // A tournament down column k leaves its largest entry at row k, per lane.
        for r in k + 1..n {
            let swap = a[r * w + k].abs().gt(a[k * w + k].abs());
            if swap.any() {
                for c in k..w {
                    let (top, low) = (a[k * w + c], a[r * w + c]);
                    a[k * w + c] = R::select(swap, low, top);
                    a[r * w + c] = R::select(swap, top, low);
                }
            }
        }
        let pivot = a[k * w + k];
        singular |= pivot.abs().le(R::splat(LOOP_PIVOT_TOL));
        for r in k + 1..n {
            let f = a[r * w + k] / pivot;
            // A sparse topology leaves most of the column zero: nothing to eliminate.
            if f.eq(R::zero()).all() {
                continue;
            }
            for c in k + 1..w {
                a[r * w + c] -= f * a[k * w + c];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = a[k * w + n];
        for c in k + 1..n {
            s -= a[k * w + c] * a[c * w + n];
        }
        a[k * w + n] = s / a[k * w + k];
    }
    singular
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against a system with a known solution that needs a row exchange (a zero leading
    /// entry) and is far from diagonally dominant.
    #[test]
    fn solves_a_pivoting_system() {
        let a0 = [
            [0.0, 2.0, 1.0, -1.0],
            [3.0, 0.5, -2.0, 0.0],
            [1.0, 4.0, 0.0, 2.0],
            [-2.0, 1.0, 3.0, 1.0],
        ];
        let x = [1.5, -0.25, 2.0, -3.0];
        let mut a = Vec::new();
        for row in &a0 {
            a.extend_from_slice(row);
            a.push(row.iter().zip(&x).map(|(r, x)| r * x).sum::<f64>());
        }
        let singular = solve_augmented(&mut a, 4);
        assert!(!singular);
        for (k, xk) in x.iter().enumerate() {
            assert!((a[k * 5 + 4] - xk).abs() < 1e-14, "x{k} = {}", a[k * 5 + 4]);
        }
    }

    #[test]
    fn flags_a_singular_system() {
        // Row 2 = row 0 + row 1.
        let mut a = vec![1.0, 2.0, 3.0, 1.0, 0.5, -1.0, 2.0, 1.0, 1.5, 1.0, 5.0, 2.0];
        assert!(solve_augmented(&mut a, 3));
    }
}
