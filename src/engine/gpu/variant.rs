//! Which pipeline variant a network runs in: the private-array capacities, and the
//! specialisation ([`Spec`]) fixed into a pipeline as override constants. The prelude declares
//! what this module names; the pipelines compile by it.

use super::packing::net_params;
use crate::model::{Law, Method, Network};
use std::fmt;

/// The private-array capacities compiled: a network runs in the smallest that holds it.
pub(crate) const CAPACITIES: [u32; 3] = [4, 16, 64];

/// The largest network the kernels take.
pub(crate) const MAX_ROBOTS: usize = 64;

/// WGSL `SPEC_ANY`: the setting is read from each network.
pub(crate) const ANY: u32 = 255;

/// What every network of one step dispatch shares, fixed into its pipeline as the override
/// constants `SPEC_*` of the prelude so that the compiler drops the code of every other case
/// (lavapipe runs both sides of each branch, masked, so dead code there costs in full). The
/// host groups a batch's networks by it; a sweep usually has one or a few.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Spec {
    /// Robots of every network (`ANY`: read from each).
    pub robots: u32,
    /// `LAW_*` of the networks.
    pub law: u32,
    /// 1: errors are wrapped.
    pub wrap: u32,
    /// `METHOD_*` of the networks.
    pub method: u32,
    /// 0: no network has a pulse; 1: some may.
    pub pulses: u32,
    /// 1: the plant mode (MODEL.md 9); 0: the exact mode.
    pub plant: u32,
}

/// For the user: `4 robots, computed_torque, rk4, no pulses, exact mode` (`any` where the
/// setting is read from each network).
impl fmt::Display for Spec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let name = |code: u32, names: &[&str]| -> String {
            match code {
                ANY => "any".to_string(),
                c => names
                    .get(c as usize)
                    .map_or(format!("code {c}"), |n| n.to_string()),
            }
        };
        let robots = match self.robots {
            ANY => "any robots".to_string(),
            n => format!("{n} robots"),
        };
        let flag = |code: u32, off: &str, on: &str| match code {
            0 => off.to_string(),
            1 => on.to_string(),
            _ => format!("{on} or {off}"),
        };
        write!(
            f,
            "{robots}, {}, {}, {}, {}, {}",
            name(self.law, &Law::NAMES),
            name(self.method, &Method::NAMES),
            flag(self.wrap, "unwrapped errors", "wrapped errors"),
            flag(self.pulses, "no pulses", "pulses"),
            flag(self.plant, "exact mode", "plant mode"),
        )
    }
}

impl Spec {
    /// The specialisation `net` runs under in the variant of `capacity` robots. The robot
    /// count is fixed only at capacity 4: unrolled loops of up to 16 robots took lavapipe 20 to
    /// 40 s to compile (BENCHMARKS.md).
    pub fn of(net: &Network, capacity: u32) -> Spec {
        let p = net_params(net);
        Spec {
            robots: if capacity <= 4 { p.n_robots } else { ANY },
            law: p.law,
            wrap: p.wrap_errors,
            method: p.method,
            pulses: u32::from(!net.disturbances.is_empty()),
            plant: p.plant,
        }
    }

    /// The WGSL override constants, and what each fixes.
    pub(crate) const OVERRIDES: [(&'static str, &'static str); 7] = [
        (
            "SPEC_ROBOTS",
            "The robots of every network: loops over robots get a constant trip count, which \
             lets the compiler unroll them and index the private arrays by constants.",
        ),
        ("SPEC_LAW", "LAW_* of every network."),
        ("SPEC_WRAP", "1: every network wraps its errors."),
        ("SPEC_METHOD", "METHOD_* of every network."),
        ("SPEC_PULSES", "0: no network of the dispatch has a pulse."),
        ("SPEC_TRACE", "0: the dispatch traces nothing."),
        (
            "SPEC_PLANT",
            "1: every network is in the plant mode; 0: none is.",
        ),
    ];

    /// The override constants' values, by name.
    pub(super) fn constants(&self) -> [(&'static str, f64); 7] {
        let v = [
            self.robots,
            self.law,
            self.wrap,
            self.method,
            self.pulses,
            // Traces run in the generic pipeline (one network never pays for a compile).
            0,
            self.plant,
        ];
        std::array::from_fn(|i| (Self::OVERRIDES[i].0, v[i] as f64))
    }
}

/// The most robots of a network under the adaptive law in the exact mode that the kernels take
/// ([`MAX_LOOP_ROBOTS`]), within a variant of `capacity`.
pub(crate) fn loop_robots(capacity: u32) -> u32 {
    capacity.min(MAX_LOOP_ROBOTS as u32)
}

/// Floats of the adaptive law's exact-mode loop in a variant of `capacity`: `2n` rows of
/// `2n + 1` for [`loop_robots`] robots.
pub(crate) fn loop_cache(capacity: u32) -> u32 {
    let n = loop_robots(capacity);
    2 * n * (2 * n + 1)
}

/// The largest network the kernels take under the adaptive law in the exact mode: its loop is
/// a dense system of `2n` unknowns per evaluation, whose `O(n^3)` elimination at 8 robots
/// already takes a tenth of llvmpipe's loop budget per step (`LOOP_BUDGET`), and whose
/// `4n^2` floats are private to each invocation.
pub(crate) const MAX_LOOP_ROBOTS: usize = 8;

/// Floats of each private copy of `M` and `M^{-1}` in the variant of `capacity` robots: the
/// whole matrix up to 4 robots, none (storage reads) beyond, to keep private memory and
/// lavapipe's compile time small (the speed of a copy at capacity 16 was not measured).
pub(crate) fn mat_cache(capacity: u32) -> u32 {
    if capacity <= 4 {
        capacity * capacity
    } else {
        1
    }
}
