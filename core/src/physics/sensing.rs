//! What the plant mode's controller reads (MODEL.md 9): the measured joint values, sensor
//! noise from a counter-based generator that every engine evaluates on its own (Philox-2x32-10,
//! so the GPU draws the same numbers without a stream of state) and the encoder's rounding.
//! `shaders/plant.wgsl` has the same functions under the same names.

use crate::real::{Real, Vec2};

/// The measured value of `x` (angles or velocities) of robot `i` at instant `m`: `x` plus
/// `sigma` times the lane's normal pair where the pack is `noisy`, one seed per lane.
#[inline(always)]
pub fn measure<R: Real>(
    noisy: bool,
    seeds: &[u64],
    x: Vec2<R>,
    sigma: R,
    i: usize,
    what: Measured,
    m: u64,
) -> Vec2<R> {
    if !noisy {
        return x;
    }
    // The uniforms lane by lane (integer Philox), the transform on the lanes: the same bits
    // as `normal_pair` per lane.
    let (mut u1, mut u2) = (R::zero(), R::zero());
    for (l, &seed) in seeds.iter().enumerate().take(R::LANES) {
        let u = uniform_pair(seed, i, what, m);
        u1.set_lane(l, u.x);
        u2.set_lane(l, u.y);
    }
    let z = box_muller(u1, u2);
    x + Vec2::new(z.x * sigma, z.y * sigma)
}

/// `delta round(x / delta)` where `delta > 0` (an encoder of resolution `delta`, rad), `x`
/// elsewhere; halves round up.
#[inline(always)]
pub fn quantise<R: Real>(x: R, delta: R) -> R {
    let on = delta.gt(R::zero());
    R::select(on, delta * (x / delta + R::splat(0.5)).floor(), x)
}

/// Philox-2x32-10 (Salmon et al., SC'11; Random123): the block of counter `ctr` under `key`.
#[inline(always)]
pub fn philox2x32(ctr: [u32; 2], key: u32) -> [u32; 2] {
    const M: u64 = 0xD256_D193;
    const W: u32 = 0x9E37_79B9;
    let (mut c, mut k) = (ctr, key);
    for round in 0..10 {
        if round > 0 {
            k = k.wrapping_add(W);
        }
        let prod = M * c[0] as u64;
        c = [((prod >> 32) as u32) ^ k ^ c[1], prod as u32];
    }
    c
}

/// What a noise draw measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measured {
    /// The angles (rad).
    Angle = 0,
    /// The velocities (rad/s).
    Velocity = 1,
}

impl Measured {
    /// Both, with the names the WGSL constants take (`MEASURED_ANGLE`, ...).
    pub const ALL: [(&'static str, Measured); 2] =
        [("ANGLE", Measured::Angle), ("VELOCITY", Measured::Velocity)];
}

/// The Philox key of a row seeded `seed`: `lo32(seed) ^ hi32(seed)` (the GPU gets it as is).
pub fn noise_key(seed: u64) -> u32 {
    (seed as u32) ^ ((seed >> 32) as u32)
}

/// The standard normal pair (joint 1, joint 2) of robot `robot`'s `what` at control instant
/// `m` of the row seeded `seed`: one Philox-2x32-10 block at counter
/// `(m, 2 robot + what)` under key [`noise_key`]`(seed)`, through Box-Muller with
/// `u1 = (x0 + 1) / 2^32` (never 0) and `u2 = x1 / 2^32`.
///
/// The angle's sine and cosine are the engine's own ([`Real::sin_cos`], within 1 ulp of
/// libm's), so that [`measure`] transforms all its lanes at once: libm's `sincos` per lane
/// was half of a noisy plant-mode run's noise.
pub fn normal_pair(seed: u64, robot: usize, what: Measured, m: u64) -> Vec2<f64> {
    let u = uniform_pair(seed, robot, what, m);
    box_muller(u.x, u.y)
}

/// The uniforms `(u1, u2)` of [`normal_pair`], in `(0, 1]` and `[0, 1)`.
#[inline(always)]
pub fn uniform_pair(seed: u64, robot: usize, what: Measured, m: u64) -> Vec2<f64> {
    let [x0, x1] = philox2x32([m as u32, 2 * robot as u32 + what as u32], noise_key(seed));
    Vec2::new(
        (x0 as f64 + 1.0) / 4_294_967_296.0,
        x1 as f64 / 4_294_967_296.0,
    )
}

/// Box-Muller: the standard normal pair `r (cos a, sin a)`, `r = sqrt(-2 ln u1)`,
/// `a = 2 pi u2`.
#[inline(always)]
pub fn box_muller<R: Real>(u1: R, u2: R) -> Vec2<R> {
    let r = (u1.ln() * -2.0).sqrt();
    let (s, c) = (u2 * (2.0 * std::f64::consts::PI)).sin_cos();
    Vec2::new(r * c, r * s)
}
