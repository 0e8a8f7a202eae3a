//! The engine's own `sin_cos` (branch-free, so that lanes vectorise) against libm's, in ulp of
//! the result, on random arguments over its range and past it: the bound that
//! core/src/real/trig.rs states.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use syncsweep::real::{F64x4, Real};

#[path = "common/seed.rs"]
mod seed;

/// `|got - want|` in ulp of `want` (of its binade: the spacing of the doubles there).
fn ulps(got: f64, want: f64) -> f64 {
    if got == want {
        return 0.0;
    }
    let spacing = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
    (got - want).abs() / spacing
}

#[test]
fn sin_cos_is_within_one_ulp_of_libm_up_to_two_to_the_twenty_nine_rad() {
    let s = seed::run_seed();
    eprintln!("SYNCSWEEP_TEST_SEED={s} repeats it");
    let mut rng = ChaCha8Rng::seed_from_u64(s);
    // In ulp of the value, or of 1 where that is less (a value near a zero of sin or cos has
    // no relative precision after any reduction of a large argument); |x| < 2^29.
    let mut worst: (f64, f64) = (0.0, 0.0);
    for _ in 0..200_000 {
        let x = rng.random_range(-1.0..1.0) * 2f64.powi(rng.random_range(-20..=28));
        let (s, c) = <f64 as Real>::sin_cos(x);
        let (ws, wc) = x.sin_cos();
        for (got, want) in [(s, ws), (c, wc)] {
            let u = ulps(got, want).min((got - want).abs() / f64::EPSILON);
            if u > worst.0 {
                worst = (u, x);
            }
        }
    }
    assert!(worst.0 <= 1.0, "{} ulp at x = {:e}", worst.0, worst.1);
    // The lanes are the reference lane by lane.
    let x = F64x4::from_fn(|i| 0.7 + 1e3 * i as f64);
    let (ls, lc) = x.sin_cos();
    for i in 0..4 {
        let (s, c) = <f64 as Real>::sin_cos(x.lane(i));
        assert_eq!(
            (ls.lane(i).to_bits(), lc.lane(i).to_bits()),
            (s.to_bits(), c.to_bits())
        );
    }
    for x in [6e8, -6e8, 2e9, f64::INFINITY, f64::NAN] {
        let (s, c) = <f64 as Real>::sin_cos(x);
        assert!(s.is_nan() && c.is_nan(), "beyond 2^29 rad: NaN at {x:e}");
    }
}
