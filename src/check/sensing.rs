//! The plant mode's sensing on the device (plant.wgsl against src/plant.rs and
//! engine/cpu/plant.rs): the noise generator and the measurement, noise and encoder.

use super::cases::Cases;
use super::fixtures::single;
use super::harness::{f32v, r32, MeasureOut, NoiseOut};
use super::tolerance::{Quantity, U};
use crate::engine::gpu::test_records::{GpuMeasureIn, GpuNoiseIn};
use crate::engine::gpu::{GpuEngine, GpuError};
use crate::model::robot::RobotParams;
use crate::physics::sensing::{noise_key, Measured};
use crate::real::Vec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// One sensor-noise draw: a row's seed, a robot, what it measures, a control instant.
struct NoiseDraw {
    seed: u64,
    robot: usize,
    what: Measured,
    m: u64,
}

impl NoiseDraw {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        NoiseDraw {
            seed: rng.random(),
            robot: rng.random_range(0..64usize),
            what: if rng.random_bool(0.5) {
                Measured::Angle
            } else {
                Measured::Velocity
            },
            m: rng.random_range(0..1u64 << 24),
        }
    }

    fn key(&self) -> u32 {
        noise_key(self.seed)
    }

    /// As `test_noise` reads it: the key in 16-bit halves, integers exact in f32.
    fn gpu(&self) -> GpuNoiseIn {
        GpuNoiseIn {
            key_hi: (self.key() >> 16) as f32,
            key_lo: (self.key() & 0xffff) as f32,
            robot: self.robot as f32,
            what: self.what as u32 as f32,
            m: self.m as f32,
        }
    }
}

/// How far an f32 Box-Muller normal may be from the f64 one `z`: u1 = (x0 + 1) / 2^32 rounded
/// to f32 moves r = sqrt(-2 ln u1) by up to sqrt(2 U) where u1 is near 1; elsewhere the
/// device's log, sqrt, sin, cos err by its unit.
fn normal_tol(unit: f64, z: f64) -> f64 {
    (2.0 * U).sqrt() + 16.0 * unit * (1.0 + z.abs())
}

/// The plant mode's sensor noise (plant.wgsl against src/plant.rs) at random keys, robots,
/// kinds and control instants: the Philox-2x32-10 words exactly (integer arithmetic), the
/// normals as an f32 Box-Muller can give them.
pub fn check_noise(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    use crate::physics::sensing::{normal_pair, philox2x32};
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let d = NoiseDraw::random(rng);
        let (seed, key, robot, what, m) = (d.seed, d.key(), d.robot, d.what, d.m);
        let words = philox2x32([m as u32, 2 * robot as u32 + what as u32], key);
        let cpu = (words, normal_pair(seed, robot, what, m), key);
        cs.push(&single(RobotParams::default()), d.gpu(), cpu);
    })
    .run_per_case::<NoiseOut>(e, "test_noise")?;
    let mut w = Quantity::new("noise", "philox2x32 words", "exact");
    let mut z = Quantity::new(
        "noise",
        "normal_pair",
        "abs sqrt(2 U) + 16 unit (1 + |z|) (f32 Box-Muller)",
    );
    for (k, ((words, zc, key), o)) in out.iter().enumerate() {
        w.same(o.words, *words, || format!("case {k} (key {key:#x})"));
        for j in 0..2 {
            let tol = normal_tol(unit, zc[j]);
            z.cmp(o.z[j], zc[j], 1.0, tol, || format!("case {k} z{j}"));
        }
    }
    Ok(vec![w, z])
}

/// The plant mode's measurement (plant.wgsl's `measure` and `quantise` against
/// engine/cpu/plant.rs's) at random joint values, noise levels (none in a quarter of the
/// cases), keys, robots, kinds, instants and encoder resolutions (none in a quarter).
///
/// The measured value as the f32 noise of [`check_noise`] can move it. The quantised value is
/// held to the reference's quantise of the device's own measured value, a multiple of the
/// resolution: exactly that multiple (to the product's rounding), or its neighbour where
/// `x / delta + 1/2` lies within f32 rounding of an integer, where the two precisions may
/// round a half step either way. A device that truncates, or rounds anything but halves
/// differently, fails.
pub fn check_measure(
    e: &GpuEngine,
    unit: f64,
    seed: u64,
    cases: usize,
) -> Result<Vec<Quantity>, GpuError> {
    use crate::physics::sensing::normal_pair;
    use crate::physics::sensing::{measure, quantise};
    struct Case {
        x: Vec2<f64>,
        sigma: f64,
        z: Vec2<f64>,
        measured: Vec2<f64>,
        delta: f64,
    }
    let f32_of = |x: f64| x as f32 as f64;
    let out = Cases::draw(seed, cases, |rng, _, cs| {
        let d = NoiseDraw::random(rng);
        let (seed, robot, what, m) = (d.seed, d.robot, d.what, d.m);
        let noisy = rng.random_bool(0.75);
        // A noisy network may have one of its two levels at 0.
        let sigma = if rng.random_bool(0.2) {
            0.0
        } else {
            f32_of(10f64.powf(rng.random_range(-5.0..-1.0)))
        };
        let reach = if what == Measured::Angle { PI } else { 10.0 };
        let x = r32(Vec2::new(
            rng.random_range(-reach..reach),
            rng.random_range(-reach..reach),
        ));
        // Encoders of 2^8 to 2^20 counts per turn, and resolutions between those.
        let delta = if rng.random_bool(0.25) {
            0.0
        } else {
            f32_of(2.0 * PI / 2f64.powf(rng.random_range(8.0..20.0)))
        };
        let n = d.gpu();
        let input = GpuMeasureIn {
            x: f32v(&x),
            sigma: sigma as f32,
            noisy: noisy as u32 as f32,
            key_hi: n.key_hi,
            key_lo: n.key_lo,
            robot: n.robot,
            what: n.what,
            m: n.m,
            delta: delta as f32,
        };
        let cpu = Case {
            x,
            sigma,
            z: if noisy {
                normal_pair(seed, robot, what, m)
            } else {
                Vec2::zeros()
            },
            measured: measure::<f64>(noisy, &[seed], x, sigma, robot, what, m),
            delta,
        };
        cs.push(&single(RobotParams::default()), input, cpu);
    })
    .run_per_case::<MeasureOut>(e, "test_measure")?;
    let mut meas = Quantity::new(
        "measure",
        "measured value",
        "abs sigma (sqrt(2 U) + 16 unit (1 + |z|)) + 2 U (|x| + |y|) (f32 noise, sum)",
    );
    let mut quant = Quantity::new(
        "measure",
        "quantise",
        "rel 2 U of delta k, k the reference's count or, within f32 rounding of a half step, its neighbour",
    );
    for (i, (c, o)) in out.iter().enumerate() {
        for j in 0..2 {
            let y = c.measured[j];
            let tol = c.sigma * normal_tol(unit, c.z[j]) + 2.0 * U * (c.x[j].abs() + y.abs());
            meas.cmp(o.measured[j], y, 1.0, tol, || format!("case {i} joint {j}"));
            // The device's own measured value, exact in f64, through the reference.
            let own = o.measured[j];
            let d = c.delta;
            let mut allowed = vec![quantise(own, d)];
            if d > 0.0 {
                let v = own / d + 0.5;
                let k = v.floor();
                let band = 4.0 * U * (own / d).abs() + 2.0 * U;
                if v - k < band {
                    allowed.push(d * (k - 1.0));
                }
                if k + 1.0 - v < band {
                    allowed.push(d * (k + 1.0));
                }
            }
            let g = o.quantised[j];
            let best = allowed
                .iter()
                .copied()
                .min_by(|a, b| (g - a).abs().total_cmp(&(g - b).abs()))
                .expect("one allowed value");
            let scale = best.abs().max(d).max(f64::MIN_POSITIVE);
            quant.cmp(g, best, scale, 2.0 * U, || {
                format!("case {i} joint {j}: measured {own:e}, delta {d:e}")
            });
        }
    }
    Ok(vec![meas, quant])
}
