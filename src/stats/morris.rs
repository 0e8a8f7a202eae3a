//! Morris's elementary effects: a screening of which inputs matter, from trajectories that
//! move one input at a time by `delta = p / (2 (p - 1))` of its range on a grid of `p` levels,
//! as SALib 1.6's `morris.sample` builds them and `morris.analyze` reads them: per input the
//! mean effect `mu`, the mean absolute effect `mu_star`, their spread `sigma` (n - 1) and a
//! bootstrap interval of `mu_star` of SALib's size (another random stream). An effect is the
//! output's change per unit of the normalised range (SALib's convention): `(y(x + delta e_j)
//! - y(x)) / delta`, whichever way the trajectory stepped.

use super::student::{mean, variance};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use statrs::distribution::{ContinuousCDF, Normal};

/// The screening of one output over its inputs (the output's unit per unit of normalised
/// range).
#[derive(Clone, Debug, PartialEq)]
pub struct MorrisIndices {
    /// The mean elementary effect, per input.
    pub mu: Vec<f64>,
    /// The mean absolute elementary effect.
    pub mu_star: Vec<f64>,
    /// The effects' standard deviation (n - 1): nonlinearity or interactions.
    pub sigma: Vec<f64>,
    /// Half-width of `mu_star`'s bootstrap interval at the level asked.
    pub mu_star_conf: Vec<f64>,
}

/// The step of a grid of `levels` levels, in units of the range.
pub fn delta(levels: usize) -> f64 {
    levels as f64 / (2.0 * (levels as f64 - 1.0))
}

/// `trajectories` Morris trajectories of `d` inputs on a grid of `levels` (even) levels in
/// the unit cube, `d + 1` rows each (Morris 1991), trajectory by trajectory ([`trajectory`]).
pub fn trajectory_rows(trajectories: usize, d: usize, levels: usize, seed: u64) -> Vec<Vec<f64>> {
    (0..trajectories as u64)
        .flat_map(|t| trajectory(t, d, levels, seed))
        .collect()
}

/// Trajectory `t`'s `d + 1` rows: a base point of the levels from 0 to `1 - delta`, each
/// input stepped once by `+delta` or `-delta` (directions and order drawn from stream `t` of
/// `seed`, so that a trajectory is computed from its number alone).
pub fn trajectory(t: u64, d: usize, levels: usize, seed: u64) -> Vec<Vec<f64>> {
    let step = delta(levels);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(t);
    let below = levels / 2; // the levels 0 .. 1 - delta: x + delta stays on the grid
    let base: Vec<f64> = (0..d)
        .map(|_| rng.random_range(0..below) as f64 / (levels as f64 - 1.0))
        .collect();
    let up: Vec<bool> = (0..d).map(|_| rng.random_bool(0.5)).collect();
    let mut order: Vec<usize> = (0..d).collect();
    order.shuffle(&mut rng);
    // Start each input at its base, or a step above it where it will step down.
    let mut x: Vec<f64> = (0..d)
        .map(|j| if up[j] { base[j] } else { base[j] + step })
        .collect();
    let mut rows = Vec::with_capacity(d + 1);
    rows.push(x.clone());
    for &j in &order {
        x[j] = if up[j] { base[j] + step } else { base[j] };
        rows.push(x.clone());
    }
    rows
}

/// The elementary effects of the rows `x` (trajectory by trajectory, `d + 1` rows each, in
/// any units: only which input moved and which way is read) with outputs `y`, on a grid of
/// `levels` levels: per input, one effect per trajectory. Refuses rows that are not whole
/// trajectories and a step that moves other than one input.
pub fn effects(x: &[Vec<f64>], y: &[f64], levels: usize) -> Result<Vec<Vec<f64>>, String> {
    let d = x.first().map_or(0, Vec::len);
    if d == 0 || x.len() != y.len() || !x.len().is_multiple_of(d + 1) {
        return Err(format!(
            "{} rows of {d} inputs are not whole Morris trajectories ({} rows each)",
            x.len(),
            d + 1
        ));
    }
    let step = delta(levels);
    let mut ee = vec![Vec::with_capacity(x.len() / (d + 1)); d];
    for t in 0..x.len() / (d + 1) {
        for k in 0..d {
            let (a, b) = (t * (d + 1) + k, t * (d + 1) + k + 1);
            let moved: Vec<usize> = (0..d).filter(|&j| x[b][j] != x[a][j]).collect();
            let [j] = moved[..] else {
                return Err(format!(
                    "row {b} differs from row {a} in {} inputs; a Morris trajectory moves one \
                     input a step",
                    moved.len()
                ));
            };
            let sign = if x[b][j] > x[a][j] { 1.0 } else { -1.0 };
            ee[j].push(sign * (y[b] - y[a]) / step);
        }
    }
    Ok(ee)
}

/// `mu`, `mu_star`, `sigma` and `mu_star`'s bootstrap interval (`resamples` resamples at
/// `level`, seeded) of the rows `x` with outputs `y` ([`effects`]).
pub fn analyze(
    x: &[Vec<f64>],
    y: &[f64],
    levels: usize,
    (resamples, level, seed): (usize, f64, u64),
) -> Result<MorrisIndices, String> {
    let ee = effects(x, y, levels)?;
    let sd = |v: &[f64]| variance(v).sqrt();
    let z = Normal::standard().inverse_cdf(0.5 + level / 2.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let abs: Vec<Vec<f64>> = ee
        .iter()
        .map(|e| e.iter().map(|v| v.abs()).collect())
        .collect();
    let mu_star_conf = abs
        .iter()
        .map(|a| {
            let means: Vec<f64> = (0..resamples)
                .map(|_| {
                    (0..a.len())
                        .map(|_| a[rng.random_range(0..a.len())])
                        .sum::<f64>()
                })
                .map(|s| s / a.len() as f64)
                .collect();
            if resamples < 2 {
                0.0
            } else {
                z * sd(&means)
            }
        })
        .collect();
    Ok(MorrisIndices {
        mu: ee.iter().map(|e| mean(e)).collect(),
        mu_star: abs.iter().map(|a| mean(a)).collect(),
        sigma: ee.iter().map(|e| sd(e)).collect(),
        mu_star_conf,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_output_has_its_slopes_as_effects_and_no_spread() {
        // y = 3 u0 - 2 u1 + 0 u2 in normalised units: every effect is the slope.
        let rows = trajectory_rows(25, 3, 4, 9);
        assert_eq!(rows.len(), 25 * 4);
        assert!(rows.iter().flatten().all(|&u| (0.0..=1.0).contains(&u)));
        let y: Vec<f64> = rows.iter().map(|u| 3.0 * u[0] - 2.0 * u[1]).collect();
        let m = analyze(&rows, &y, 4, (200, 0.95, 1)).unwrap();
        for (j, slope) in [3.0, -2.0, 0.0].iter().enumerate() {
            assert!((m.mu[j] - slope).abs() < 1e-12, "{:?}", m.mu);
            assert!((m.mu_star[j] - slope.abs()).abs() < 1e-12);
            assert!(m.sigma[j].abs() < 1e-12 && m.mu_star_conf[j].abs() < 1e-12);
        }
        // y = u0 u1: the effect of u0 is u1 at its row, so it spreads.
        let y: Vec<f64> = rows.iter().map(|u| u[0] * u[1]).collect();
        let m = analyze(&rows, &y, 4, (200, 0.95, 1)).unwrap();
        assert!(m.sigma[0] > 0.1 && m.sigma[2] == 0.0, "{:?}", m.sigma);
        let mut bad = rows.clone();
        bad[1] = bad[0].clone();
        let e = analyze(&bad, &y, 4, (10, 0.95, 1)).unwrap_err();
        assert!(e.contains("row 1 differs from row 0 in 0 inputs"), "{e}");
    }
}
