//! The `[sensitivity]` table of a sweep file: which estimator, how many samples, which
//! metrics, and how the intervals are drawn.

use super::{Design, SpecError};

/// The keys `[sensitivity]` takes: name, what it accepts, its default and its meaning (the
/// `syncsweep keys` table).
pub const KEY_DOCS: &[(&str, &str, &str, &str)] = &[
    ("method", "sobol, morris", "\"sobol\"", "Sobol' indices from Saltelli's samples, or Morris's elementary effects"),
    ("samples", "a whole number >= 2", "(none; sobol)", "Saltelli base samples: N (D + 2) rows per grid point, N (2 D + 2) with second_order"),
    ("second_order", "true, false", "false", "also the second-order indices of each pair of factors (sobol)"),
    ("trajectories", "a whole number >= 2", "(none; morris)", "Morris trajectories: r (D + 1) rows per grid point"),
    ("levels", "an even whole number >= 2", "4", "levels of each factor's grid (morris)"),
    ("metrics", "a list of numeric metric columns", "(every numeric metric)", "the outputs analysed"),
    ("seed", "a whole number >= 0", "0", "stream of the samples and of the bootstrap's resamples"),
    ("bootstrap", "a whole number >= 0", "1000", "bootstrap resamples of the intervals (0: none)"),
    ("level", "a number in (0, 1)", "0.95", "the intervals' confidence level"),
    ("drop", "\"none\", \"base_sample\"", "\"none\"", "base_sample: leave out each base sample (morris: trajectory) that holds a row not ok, and say how many; none: refuse the grid point's analysis"),
];

/// The keys only the indices read, not the samples: a samples file stays this analysis's
/// when they change (left out of the sweep's hash).
pub const ANALYSIS_KEYS: [&str; 4] = ["metrics", "bootstrap", "level", "drop"];

/// The keys `[sensitivity]` takes.
const KEYS: [&str; KEY_DOCS.len()] = {
    let mut k = [""; KEY_DOCS.len()];
    let mut i = 0;
    while i < k.len() {
        k[i] = KEY_DOCS[i].0;
        i += 1;
    }
    k
};

/// The `[sensitivity]` keys as rows of the `syncsweep keys` table.
pub fn markdown_rows() -> String {
    KEY_DOCS
        .iter()
        .map(|(k, accepts, default, doc)| {
            format!("| `sensitivity.{k}` | {default} | | {accepts} | {doc} |\n")
        })
        .collect()
}

/// The `[sensitivity]` keys as docs/SWEEPS.md's table.
pub fn markdown_table() -> String {
    let mut t =
        String::from("| `[sensitivity]` key | default | accepts | meaning |\n|---|---|---|---|\n");
    for (k, accepts, default, doc) in KEY_DOCS {
        t.push_str(&format!("| `{k}` | {default} | {accepts} | {doc} |\n"));
    }
    t
}

/// The estimator and its sample size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Sobol' indices from `samples` Saltelli base samples.
    Sobol {
        /// Base samples.
        samples: u64,
        /// With second-order indices.
        second_order: bool,
    },
    /// Morris's elementary effects from `trajectories` trajectories on `levels` levels.
    Morris {
        /// Trajectories.
        trajectories: u64,
        /// Levels of each factor's grid.
        levels: u64,
    },
}

/// A parsed `[sensitivity]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivitySpec {
    /// The estimator.
    pub method: Method,
    /// The metric columns analysed, in the file's order (default: every numeric metric).
    pub metrics: Vec<&'static str>,
    /// The samples' and the resamples' stream.
    pub seed: u64,
    /// Bootstrap resamples.
    pub bootstrap: usize,
    /// The intervals' confidence level.
    pub level: f64,
    /// Leave out base samples (trajectories) that hold a row not `ok`.
    pub drop_base_samples: bool,
}

/// Most factors: the Saltelli rows take `2 D` dimensions of a Sobol' sequence of at most 256.
pub const MOST_FACTORS: usize = 128;

impl SensitivitySpec {
    /// Reads `[sensitivity]` of the sweep file `file`.
    pub fn parse(t: &toml::Table, file: &str) -> Result<SensitivitySpec, SpecError> {
        let section = super::section::Section {
            t,
            file,
            name: "sensitivity",
        };
        for k in t.keys() {
            if !KEYS.contains(&k.as_str()) {
                let near = super::suggest::did_you_mean(k, KEYS.iter().copied());
                return Err(section.err(
                    k,
                    format!("unknown key{near}; [sensitivity] takes {}", KEYS.join(", ")),
                ));
            }
        }
        let whole = |key: &str, min: i64| section.whole(key, min);
        let text = |key: &str| section.text(key);
        let not_for = |key: &str, method: &str| -> Result<(), SpecError> {
            match t.contains_key(key) {
                true => Err(section.err(
                    key,
                    format!("method = \"{method}\" does not read {key}; leave it out"),
                )),
                false => Ok(()),
            }
        };
        let method =
            match text("method")?.unwrap_or("sobol") {
                "sobol" => {
                    not_for("trajectories", "sobol")?;
                    not_for("levels", "sobol")?;
                    let samples = whole("samples", 2)?.ok_or_else(|| {
                        section.err(
                            "samples",
                            "Sobol' indices need a count of base samples: samples = N (N >= 2; \
                         N (D + 2) rows per grid point, e.g. 512)",
                        )
                    })?;
                    let second_order = match t.get("second_order") {
                        None => false,
                        Some(toml::Value::Boolean(b)) => *b,
                        Some(v) => {
                            return Err(section
                                .err("second_order", format!("expected true or false, got {v}")))
                        }
                    };
                    Method::Sobol {
                        samples,
                        second_order,
                    }
                }
                "morris" => {
                    not_for("samples", "morris")?;
                    not_for("second_order", "morris")?;
                    let trajectories = whole("trajectories", 2)?.ok_or_else(|| {
                        section.err("trajectories",
                        "Morris's screening needs a count: trajectories = r (r >= 2; r (D + 1) \
                         rows per grid point, e.g. 20)",
                    )
                    })?;
                    let levels = whole("levels", 2)?.unwrap_or(4);
                    if levels % 2 != 0 {
                        return Err(section.err(
                            "levels",
                            format!(
                            "{levels} levels: Morris's step of p / (2 (p - 1)) stays on the grid \
                             for an even p; give {} or {}",
                            levels - 1,
                            levels + 1
                        ),
                        ));
                    }
                    Method::Morris {
                        trajectories,
                        levels,
                    }
                }
                other => {
                    return Err(section.err(
                        "method",
                        format!("unknown method \"{other}\"; expected sobol or morris"),
                    ))
                }
            };
        let metrics = match t.get("metrics") {
            None => super::spec::numeric_metrics(),
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => {
                        super::spec::numeric_metric(s).map_err(|m| section.err("metrics", m))
                    }
                    other => {
                        Err(section.err("metrics", format!("expected metric names, got {other}")))
                    }
                })
                .collect::<Result<_, _>>()?,
            Some(v) => {
                return Err(section.err(
                    "metrics",
                    format!("expected a list of metric names, e.g. [\"sync_iae\"], got {v}"),
                ))
            }
        };
        let level = match t.get("level") {
            None => 0.95,
            Some(toml::Value::Float(x)) if *x > 0.0 && *x < 1.0 => *x,
            Some(v) => {
                return Err(section.err(
                    "level",
                    format!("expected a number in (0, 1), e.g. 0.95, got {v}"),
                ))
            }
        };
        let drop_base_samples = match text("drop")?.unwrap_or("none") {
            "none" => false,
            "base_sample" => true,
            other => {
                return Err(section.err(
                    "drop",
                    format!("unknown drop \"{other}\"; expected \"none\" or \"base_sample\""),
                ))
            }
        };
        Ok(SensitivitySpec {
            method,
            metrics,
            seed: whole("seed", 0)?.unwrap_or(0),
            bootstrap: whole("bootstrap", 0)?.unwrap_or(1000) as usize,
            level,
            drop_base_samples,
        })
    }

    /// The rows of one unit (a base sample, a trajectory) over `d` factors.
    pub fn unit_rows(&self, d: usize) -> u64 {
        match self.method {
            Method::Sobol { second_order, .. } => {
                crate::stats::sobol::rows_per_base(d, second_order)
            }
            Method::Morris { .. } => d as u64 + 1,
        }
    }

    /// Units per grid point: base samples or trajectories.
    pub fn units(&self) -> u64 {
        match self.method {
            Method::Sobol { samples, .. } => samples,
            Method::Morris { trajectories, .. } => trajectories,
        }
    }

    /// What a unit is called ("base sample", "trajectory").
    pub fn unit_name(&self) -> &'static str {
        match self.method {
            Method::Sobol { .. } => "base sample",
            Method::Morris { .. } => "trajectory",
        }
    }

    /// The design that places a grid point's rows over `d` factors.
    pub fn design(&self, d: usize) -> Design {
        match self.method {
            Method::Sobol { second_order, .. } => Design::Saltelli {
                dims: d,
                second_order,
                seed: (super::design::derive_seed(self.seed, 7) & 0xFFFF_FFFF) as u32,
            },
            Method::Morris { levels, .. } => Design::Morris {
                dims: d,
                levels: levels as usize,
                seed: super::design::derive_seed(self.seed, 11),
            },
        }
    }
}
