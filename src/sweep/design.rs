//! Sampling designs: where a sampled parameter's value comes from in row `i`, computed from `i`
//! alone (no state, no tables), so any row can be reproduced by itself, in any order, on any
//! shard.

/// How sampled ranges are filled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// No sampled parameters: the cartesian product of lists and stepped ranges.
    Grid,
    /// Independent uniform (or log-uniform) draws.
    Random,
    /// Latin hypercube: each parameter's range cut into `samples` strata, each used once.
    Lhs,
    /// Owen-scrambled Sobol points (sobol_burley).
    Sobol,
    /// Saltelli's rows of a Sobol' sensitivity analysis over `dims` inputs
    /// ([`crate::stats::sobol::saltelli_coordinate`]), set by `[sensitivity]`, not by
    /// `sweep.design`.
    Saltelli {
        /// Inputs (the ranges without steps).
        dims: usize,
        /// With the BA_j rows of second-order indices.
        second_order: bool,
        /// `sensitivity.seed`, the sequence's scrambling.
        seed: u32,
    },
    /// Morris's trajectories over `dims` inputs on a grid of `levels` levels
    /// ([`crate::stats::morris::trajectory`]), set by `[sensitivity]`.
    Morris {
        /// Inputs.
        dims: usize,
        /// Levels of each input's grid (even).
        levels: usize,
        /// `sensitivity.seed`.
        seed: u64,
    },
}

impl Design {
    /// Parses a design name.
    pub fn parse(s: &str) -> Option<Design> {
        match s {
            "grid" => Some(Design::Grid),
            "random" => Some(Design::Random),
            "lhs" => Some(Design::Lhs),
            "sobol" => Some(Design::Sobol),
            _ => None,
        }
    }
}

/// SplitMix64: a bijective mixer, the source of every derived seed.
pub(crate) fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed derived from a parent seed and an index, in `[0, 2^63)` so it fits a TOML integer.
pub(crate) fn derive_seed(parent: u64, index: u64) -> u64 {
    splitmix64(splitmix64(parent) ^ index) >> 1
}

/// A uniform number in `[0, 1)` from a hash of `(seed, a, b)`.
fn unit(seed: u64, a: u64, b: u64) -> f64 {
    let h = splitmix64(derive_seed(seed, a) ^ splitmix64(b));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// A keyed pseudo-random permutation of `[0, n)`: a balanced Feistel network on the next power
/// of two, with cycle-walking back into range.
fn permute(i: u64, n: u64, key: u64) -> u64 {
    if n <= 1 {
        return 0;
    }
    let bits = 64 - (n - 1).leading_zeros();
    let half = bits.div_ceil(2);
    let mask = (1u64 << half) - 1;
    let mut x = i;
    loop {
        let (mut l, mut r) = (x >> half, x & mask);
        for round in 0..4u64 {
            let f = splitmix64(key ^ splitmix64(r ^ (round << 56))) & mask;
            let nl = r;
            r = l ^ f;
            l = nl;
        }
        x = (l << half) | r;
        if x < n {
            return x;
        }
    }
}

/// The unit-cube coordinate of sample `sample` (of `samples`) in dimension `dim`.
pub(crate) fn unit_coordinate(
    design: Design,
    seed: u64,
    sample: u64,
    samples: u64,
    dim: usize,
) -> f64 {
    match design {
        Design::Grid => 0.5,
        Design::Random => unit(seed, sample, dim as u64),
        Design::Lhs => {
            let stratum = permute(sample, samples, derive_seed(seed, 1_000_003 + dim as u64));
            (stratum as f64 + unit(seed ^ 0x4C48_5300, sample, dim as u64)) / samples as f64
        }
        Design::Sobol => sobol_burley::sample(
            sample as u32,
            dim as u32,
            (derive_seed(seed, 7) & 0xFFFF_FFFF) as u32,
        ) as f64,
        Design::Saltelli {
            dims,
            second_order,
            seed,
        } => crate::stats::sobol::saltelli_coordinate(sample, dim, dims, second_order, seed),
        Design::Morris { dims, levels, seed } => {
            let per = dims as u64 + 1;
            crate::stats::morris::trajectory(sample / per, dims, levels, seed)
                [(sample % per) as usize][dim]
        }
    }
}

/// Maps a unit coordinate onto `[from, to]`, linearly or logarithmically.
pub fn scale(u: f64, from: f64, to: f64, log: bool) -> f64 {
    if log {
        (from.ln() + u * (to.ln() - from.ln())).exp()
    } else {
        from + u * (to - from)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_is_a_bijection() {
        for n in [1u64, 2, 3, 10, 257, 1000] {
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let j = permute(i, n, 42);
                assert!(!seen[j as usize], "n = {n}: {j} twice");
                seen[j as usize] = true;
            }
        }
    }

    #[test]
    fn lhs_uses_every_stratum_once() {
        let n = 64;
        for dim in 0..3 {
            let mut strata: Vec<u64> = (0..n)
                .map(|s| (unit_coordinate(Design::Lhs, 9, s, n, dim) * n as f64) as u64)
                .collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
    }
}
