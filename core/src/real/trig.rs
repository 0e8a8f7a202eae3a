//! `sin` and `cos` together, without branches, so that a loop over lanes becomes vector code.
//!
//! The algorithm and coefficients are Cephes' `sin.c` / `cos.c` as Agner Fog's vector class
//! library (`vectormath_trig.h`) and the `wide` crate write them: reduce `|x|` by the nearest
//! multiple `y` of `pi/2` in three parts (Cody-Waite), evaluate the degree-13 odd and degree-14
//! even minimax polynomials on `[-pi/4, pi/4]`, then swap and negate by the quadrant. Unlike
//! `wide`, the quadrant comes from the low mantissa bits of `|x| 2/pi + 1.5 2^52` (which rounds
//! to the nearest integer, ties to even), so every step is a plain IEEE operation or a bit
//! operation on the same 64 bits: no float-to-integer conversion (AVX2 has none for 64-bit
//! lanes) and no rounding instruction (SSE2 has none). Within 1 ulp of libm (of the value, or
//! of 1 where the value is smaller) for `|x| <= 2^29` rad (`tests/real.rs`); beyond it, where
//! `y DP1` (DP1 has 24 bits) is no longer exact and the reduction loses up to 6e-8, the result
//! is NaN, which the engine reports as a diverged run (a joint angle of 5e8 rad has spun off
//! long before).

// The coefficients are written as Cephes publishes them.
#![allow(clippy::excessive_precision)]

use std::f64::consts::FRAC_2_PI;

const DP1: f64 = 7.853981554508209228515625E-1 * 2.0;
const DP2: f64 = 7.94662735614792836714E-9 * 2.0;
const DP3: f64 = 3.06161699786838294307E-17 * 2.0;
const SIN: [f64; 6] = [
    1.58962301576546568060E-10,
    -2.50507477628578072866E-8,
    2.75573136213857245213E-6,
    -1.98412698295895385996E-4,
    8.33333333332211858878E-3,
    -1.66666666666666307295E-1,
];
const COS: [f64; 6] = [
    -1.13585365213876817300E-11,
    2.08757008419747316778E-9,
    -2.75573141792967388112E-7,
    2.48015872888517045348E-5,
    -1.38888888888730564116E-3,
    4.16666666666665929218E-2,
];
/// `1.5 * 2^52`: adding it to a non-negative `v < 2^51` rounds `v` to an integer held in the
/// low mantissa bits.
const ROUND: f64 = 6755399441055744.0;
/// Largest `|x|` (rad) with an accurate reduction: `y < 2^29` keeps `y DP1` exact.
const LIMIT: f64 = 536870912.0;
const SIGN: u64 = 1 << 63;

#[inline(always)]
fn horner(x: f64, c: &[f64; 6]) -> f64 {
    let mut p = c[0];
    for &ci in &c[1..] {
        p = p * x + ci;
    }
    p
}

/// `(sin x, cos x)` for `x` in rad.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let xa = x.abs();
    let t = xa * FRAC_2_PI + ROUND;
    let quadrant = t.to_bits();
    let y = t - ROUND;
    let r = ((xa - y * DP1) - y * DP2) - y * DP3;
    let r2 = r * r;
    let s = r * r2 * horner(r2, &SIN) + r;
    let c = r2 * r2 * horner(r2, &COS) + (1.0 - r2 * 0.5);
    // Odd quadrants swap sine and cosine; bit 1 of the quadrant (and x's sign) flips the sine,
    // bit 1 of (quadrant + 1) the cosine.
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin_bits = (cb & swap) | (sb & !swap);
    let cos_bits = (sb & swap) | (cb & !swap);
    let sin_sign = ((quadrant << 62) ^ x.to_bits()) & SIGN;
    let cos_sign = (quadrant.wrapping_add(1) << 62) & SIGN;
    // NaN for non-finite x and past the reduction's range.
    let valid = 0u64.wrapping_sub((xa <= LIMIT) as u64);
    let nan = f64::NAN.to_bits();
    (
        f64::from_bits(((sin_bits ^ sin_sign) & valid) | (nan & !valid)),
        f64::from_bits(((cos_bits ^ cos_sign) & valid) | (nan & !valid)),
    )
}
