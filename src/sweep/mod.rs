//! Sweep files: parsing, the row order, and the network each row stands for.
//!
//! A sweep is the cartesian product of its grid axes (lists and stepped ranges, the first in
//! catalogue order varying slowest, zipped groups moving together as one axis), times the
//! samples of its design (ranges without steps), times its replicates (fastest). Row `i` is
//! computed from `i` alone, so it means the same parameters whatever the engine, chunking,
//! shard or thread count.

pub mod build;
mod cache;
pub mod design;
mod exact;
pub mod spec;
pub mod value;

pub use design::Design;
pub use spec::{Param, ParamDef, SpecError, Values};
pub use value::Value;

use rustc_hash::FxHashMap as HashMap;
use sha2::{Digest, Sha256};
use std::path::Path;

/// One axis of the grid: the parameters that move together along it.
#[derive(Clone, Debug)]
struct Axis {
    members: Vec<usize>,
    len: u64,
}

/// A parsed, validated sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file it came from (as given).
    pub file: String,
    /// `sweep.name`, default the file stem.
    pub name: String,
    /// SHA-256 of the file's bytes (hex): identifies the sweep in outputs.
    pub hash: String,
    /// `sweep.seed`.
    pub seed: u64,
    /// `sweep.design`.
    pub design: Design,
    /// Samples of the design (1 for a grid).
    pub samples: u64,
    /// Replicates of each point.
    pub replicates: u64,
    /// Every parameter, in canonical (column) order.
    pub params: Vec<Param>,
    index: HashMap<String, usize>,
    axes: Vec<Axis>,
    sampled: Vec<usize>,
    grid_rows: u64,
    rows: u64,
    cache: std::sync::Arc<cache::BuildCache>,
}

fn err(file: &str, key: &str, msg: impl Into<String>) -> SpecError {
    SpecError {
        file: file.to_string(),
        key: key.to_string(),
        msg: msg.into(),
    }
}

const SECTIONS: &[&str] = &[
    "sweep",
    "robot",
    "trajectory",
    "network",
    "control",
    "integrator",
    "initial",
    "metrics",
    "disturbance",
    "robot_gains",
];
const SWEEP_KEYS: &[&str] = &["name", "seed", "design", "samples", "replicates", "zip"];

impl Sweep {
    /// Reads and parses a sweep file.
    pub fn from_file(path: &Path) -> Result<Sweep, SpecError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| err(&label, "", format!("cannot read the sweep file: {e}")))?;
        Sweep::from_toml_str(&text, &label)
    }

    /// Parses a sweep from TOML text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Sweep, SpecError> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| err(file, "", format!("not valid TOML: {e}")))?;
        let hash = format!("{:x}", Sha256::digest(text.as_bytes()));
        for key in table.keys() {
            if !SECTIONS.contains(&key.as_str()) {
                return Err(err(
                    file,
                    key,
                    format!("unknown section; expected one of {}", SECTIONS.join(", ")),
                ));
            }
        }
        let sweep_t = section(&table, "sweep", file)?;
        for key in sweep_t.keys() {
            if !SWEEP_KEYS.contains(&key.as_str()) {
                return Err(err(
                    file,
                    &format!("sweep.{key}"),
                    format!("unknown key; expected one of {}", SWEEP_KEYS.join(", ")),
                ));
            }
        }
        let stem = Path::new(file)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let name = match sweep_t.get("name") {
            None => stem,
            Some(toml::Value::String(s)) => s.clone(),
            Some(o) => {
                return Err(err(
                    file,
                    "sweep.name",
                    format!("expected a string, got {o}"),
                ))
            }
        };
        let uint = |key: &str, default: u64, min: u64| -> Result<u64, SpecError> {
            match sweep_t.get(key) {
                None => Ok(default),
                Some(toml::Value::Integer(i)) if *i >= min as i64 => Ok(*i as u64),
                Some(o) => Err(err(
                    file,
                    &format!("sweep.{key}"),
                    format!("expected a whole number >= {min}, got {o}"),
                )),
            }
        };
        let seed = uint("seed", 1, 0)?;
        let replicates = uint("replicates", 1, 1)?;
        let design = match sweep_t.get("design") {
            None => Design::Grid,
            Some(toml::Value::String(s)) => Design::parse(s).ok_or_else(|| {
                err(
                    file,
                    "sweep.design",
                    format!(
                        "unknown design \"{s}\"; expected one of {}",
                        spec::DESIGNS.join(", ")
                    ),
                )
            })?,
            Some(o) => {
                return Err(err(
                    file,
                    "sweep.design",
                    format!("expected a string, got {o}"),
                ))
            }
        };

        // The catalogue, with one block per [[disturbance]] and [[robot_gains]] table.
        let mut defs = spec::catalogue();
        let n_dist = array_len(&table, "disturbance", file)?;
        let n_gains = array_len(&table, "robot_gains", file)?;
        for k in 1..=n_gains {
            defs.extend(spec::robot_gains_defs(k));
        }
        for k in 1..=n_dist {
            defs.extend(spec::disturbance_defs(k));
        }
        let index: HashMap<String, usize> = defs
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.clone(), i))
            .collect();
        let mut params: Vec<Param> = defs
            .into_iter()
            .map(|def| Param {
                values: Values::Fixed(def.default.clone()),
                def,
            })
            .collect();

        let mut set = |name: &str, v: &toml::Value| -> Result<(), SpecError> {
            let i = index[name];
            params[i].values = spec::values(&params[i].def, v).map_err(|m| err(file, name, m))?;
            Ok(())
        };
        for sec in [
            "robot",
            "trajectory",
            "network",
            "control",
            "integrator",
            "initial",
            "metrics",
        ] {
            let t = section(&table, sec, file)?;
            for (k, v) in t {
                let name = format!("{sec}.{k}");
                if !index.contains_key(&name) {
                    let known: Vec<&str> = index
                        .keys()
                        .filter_map(|n| n.strip_prefix(&format!("{sec}.")))
                        .collect::<std::collections::BTreeSet<_>>()
                        .into_iter()
                        .collect();
                    return Err(err(
                        file,
                        &name,
                        format!("unknown key; [{sec}] takes {}", known.join(", ")),
                    ));
                }
                set(&name, v)?;
            }
        }
        for (arr, prefix) in [
            ("disturbance", "disturbance"),
            ("robot_gains", "robot_gains"),
        ] {
            if let Some(toml::Value::Array(items)) = table.get(arr) {
                for (k, item) in items.iter().enumerate() {
                    let t = item
                        .as_table()
                        .ok_or_else(|| err(file, arr, "expected [[tables]]"))?;
                    for (key, v) in t {
                        let name = format!("{prefix}{}.{key}", k + 1);
                        if !index.contains_key(&name) {
                            let keys = if arr == "disturbance" {
                                "robot, fx, fy, t0, duration"
                            } else {
                                "robot, kp, kd"
                            };
                            return Err(err(
                                file,
                                &name,
                                format!("unknown key; [[{arr}]] takes {keys}"),
                            ));
                        }
                        set(&name, v)?;
                    }
                }
            }
        }

        // Zipped groups: equal-length lists that move together.
        let mut zipped: Vec<Vec<usize>> = Vec::new();
        if let Some(z) = sweep_t.get("zip") {
            let groups = z.as_array().ok_or_else(|| {
                err(
                    file,
                    "sweep.zip",
                    "expected a list of lists of parameter names",
                )
            })?;
            for g in groups {
                let names = g.as_array().ok_or_else(|| {
                    err(
                        file,
                        "sweep.zip",
                        "expected a list of lists of parameter names",
                    )
                })?;
                let mut group = Vec::new();
                for n in names {
                    let n = n
                        .as_str()
                        .ok_or_else(|| err(file, "sweep.zip", "parameter names are strings"))?;
                    let &i = index
                        .get(n)
                        .ok_or_else(|| err(file, "sweep.zip", format!("no parameter \"{n}\"")))?;
                    if zipped.iter().flatten().any(|&j| j == i) || group.contains(&i) {
                        return Err(err(
                            file,
                            "sweep.zip",
                            format!("\"{n}\" is in more than one zip group"),
                        ));
                    }
                    group.push(i);
                }
                let lens: Vec<usize> = group
                    .iter()
                    .map(|&i| {
                        if params[i].values.is_axis() {
                            params[i].values.len()
                        } else {
                            0
                        }
                    })
                    .collect();
                if lens.contains(&0) || lens.windows(2).any(|w| w[0] != w[1]) {
                    let desc: Vec<String> = group
                        .iter()
                        .zip(&lens)
                        .map(|(&i, l)| format!("{} ({l} values)", params[i].def.name))
                        .collect();
                    return Err(err(
                        file,
                        "sweep.zip",
                        format!(
                            "zipped parameters need lists of equal length: {}",
                            desc.join(", ")
                        ),
                    ));
                }
                zipped.push(group);
            }
        }
        let mut axes: Vec<Axis> = Vec::new();
        let mut sampled = Vec::new();
        for (i, p) in params.iter().enumerate() {
            match &p.values {
                l if l.is_axis() => {
                    if let Some(g) = zipped.iter().find(|g| g.contains(&i)) {
                        // A zipped group is one axis, placed where its first member stands.
                        if g.iter().min() == Some(&i) {
                            axes.push(Axis {
                                members: g.clone(),
                                len: l.len() as u64,
                            });
                        }
                    } else {
                        axes.push(Axis {
                            members: vec![i],
                            len: l.len() as u64,
                        });
                    }
                }
                Values::Sampled { .. } => sampled.push(i),
                _ => {}
            }
        }
        let samples_given = sweep_t.get("samples").is_some();
        let samples = uint("samples", 0, 1)?;
        let samples = match design {
            Design::Grid => {
                if let Some(&i) = sampled.first() {
                    return Err(err(file, &params[i].def.name, "a range without `steps` needs a sampling design (sweep.design = random, lhs or sobol); a grid needs `steps`"));
                }
                if samples_given {
                    return Err(err(
                        file,
                        "sweep.samples",
                        "a grid has no samples; set sweep.design = random, lhs or sobol",
                    ));
                }
                1
            }
            _ => {
                if !samples_given {
                    return Err(err(
                        file,
                        "sweep.samples",
                        "a sampling design needs a count: sweep.samples = N (N >= 1)",
                    ));
                }
                if sampled.is_empty() {
                    return Err(err(
                        file,
                        "sweep.design",
                        "a sampling design needs at least one range without `steps` to sample",
                    ));
                }
                if design == Design::Sobol {
                    if samples > u32::MAX as u64 {
                        return Err(err(
                            file,
                            "sweep.samples",
                            format!("sobol supports at most {} samples", u32::MAX),
                        ));
                    }
                    if sampled.len() > 256 {
                        return Err(err(
                            file,
                            "sweep.design",
                            "sobol supports at most 256 sampled parameters",
                        ));
                    }
                }
                samples
            }
        };
        let mut grid_rows: u64 = 1;
        for a in &axes {
            grid_rows = grid_rows
                .checked_mul(a.len)
                .ok_or_else(|| err(file, "", "the sweep has more than 2^64 rows"))?;
        }
        let rows = grid_rows
            .checked_mul(samples)
            .and_then(|r| r.checked_mul(replicates))
            .ok_or_else(|| err(file, "", "the sweep has more than 2^64 rows"))?;
        let sweep = Sweep {
            file: file.to_string(),
            name,
            hash,
            seed,
            design,
            samples,
            replicates,
            params,
            index,
            axes,
            sampled,
            grid_rows,
            rows,
            cache: Default::default(),
        };
        sweep.cache.set_policy(
            !sweep.sampled_under(&["robot.", "trajectory."]),
            !sweep.sampled_under(&["network.coupling"]),
        );
        sweep.validate()?;
        Ok(sweep)
    }

    /// Number of rows.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Number of grid points (before samples and replicates).
    pub fn grid_rows(&self) -> u64 {
        self.grid_rows
    }

    /// The parameter columns of the output, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.params.iter().map(|p| p.def.name.clone()).collect();
        if self.replicates > 1 {
            c.push("sweep.replicate".into());
        }
        c
    }

    /// Whether any row can take `value` for parameter `name`.
    pub fn may_use(&self, name: &str, value: &Value) -> bool {
        let Some(i) = self.param_index(name) else {
            return false;
        };
        match &self.params[i].values {
            Values::Fixed(v) => v == value,
            Values::List(l) => l.contains(value),
            _ => false,
        }
    }

    /// The smallest number any row can take for parameter `name` (`None` for a parameter that
    /// is not a number).
    pub fn lowest(&self, name: &str) -> Option<f64> {
        let num = |v: &Value| match v {
            Value::Num(x) => Some(*x),
            Value::Int(k) => Some(*k as f64),
            _ => None,
        };
        match &self.params[self.param_index(name)?].values {
            Values::Fixed(v) => num(v),
            Values::List(l) => l.iter().filter_map(num).reduce(f64::min),
            Values::Range { from, to, .. } | Values::Sampled { from, to, .. } => {
                Some(from.min(*to))
            }
        }
    }

    /// Position of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// Parameter values of row `row`, in [`Sweep::columns`] order (the replicate last, if any).
    pub fn assignment(&self, row: u64) -> Vec<Value> {
        assert!(
            row < self.rows,
            "row {row} of a sweep of {} rows",
            self.rows
        );
        let replicate = row % self.replicates;
        let rest = row / self.replicates;
        let sample = rest % self.samples;
        let mut g = rest / self.samples;
        let mut pos = vec![0u64; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            pos[k] = g % a.len;
            g /= a.len;
        }
        let mut vals: Vec<Value> = self
            .params
            .iter()
            .map(|p| match &p.values {
                Values::Fixed(v) => v.clone(),
                _ => Value::Unset,
            })
            .collect();
        for (a, &k) in self.axes.iter().zip(&pos) {
            for &i in &a.members {
                vals[i] = self.params[i].values.at(k as usize);
            }
        }
        for (dim, &i) in self.sampled.iter().enumerate() {
            if let Values::Sampled { from, to, log } = self.params[i].values {
                let u = design::unit_coordinate(self.design, self.seed, sample, self.samples, dim);
                vals[i] = Value::Num(design::scale(u, from, to, log));
            }
        }
        // Each row draws its own initial conditions, reproducible from the row alone.
        let seed_i = self.index["initial.seed"];
        let kind_i = self.index["initial.kind"];
        if vals[seed_i] == Value::Unset && vals[kind_i] == Value::Str("random") {
            vals[seed_i] = Value::Int(design::derive_seed(self.seed, row) as i64);
        }
        if self.replicates > 1 {
            vals.push(Value::Int(replicate as i64));
        }
        vals
    }

    /// The network of row `row`.
    pub fn network(&self, row: u64) -> Result<crate::model::Network, SpecError> {
        self.network_of(row, &self.assignment(row))
    }

    /// Whether a parameter whose name starts with one of `prefixes` is drawn by the design
    /// (a different value on every row).
    fn sampled_under(&self, prefixes: &[&str]) -> bool {
        self.params.iter().any(|p| {
            matches!(p.values, Values::Sampled { .. })
                && prefixes.iter().any(|x| p.def.name.starts_with(x))
        })
    }

    /// The network of row `row`, whose parameter values `vals` are
    /// [`Sweep::assignment`]`(row)`.
    pub fn network_of(&self, row: u64, vals: &[Value]) -> Result<crate::model::Network, SpecError> {
        build::network(self, vals).map_err(|(key, msg)| {
            let msg = if self.rows > 1 {
                format!("{msg} (row {row})")
            } else {
                msg
            };
            err(&self.file, &key, msg)
        })
    }

    /// Checks, before any work starts, that rows can be built: every row of sweeps up to
    /// 100,000 rows; for larger ones, the first row and, along each axis with the others at
    /// their first value, up to 1,000 values spread over the axis (its ends included).
    fn validate(&self) -> Result<(), SpecError> {
        const ALL: u64 = 100_000;
        const PER_AXIS: u64 = 1_000;
        if self.rows <= ALL {
            use rayon::prelude::*;
            // The error of the first failing row, whichever thread finds it.
            return match (0..self.rows)
                .into_par_iter()
                .find_map_first(|r| self.network(r).err())
            {
                Some(e) => Err(e),
                None => Ok(()),
            };
        }
        self.network(0)?;
        let mut stride = self.samples * self.replicates;
        for a in self.axes.iter().rev() {
            let picks = a.len.min(PER_AXIS);
            for j in 1..picks {
                let k = j * (a.len - 1) / (picks - 1);
                self.network(k * stride)?;
            }
            stride *= a.len;
        }
        Ok(())
    }
}

fn section<'a>(
    table: &'a toml::Table,
    name: &str,
    file: &str,
) -> Result<&'a toml::Table, SpecError> {
    static EMPTY: std::sync::OnceLock<toml::Table> = std::sync::OnceLock::new();
    match table.get(name) {
        None => Ok(EMPTY.get_or_init(toml::Table::new)),
        Some(toml::Value::Table(t)) => Ok(t),
        Some(_) => Err(err(file, name, format!("expected a [{name}] table"))),
    }
}

fn array_len(table: &toml::Table, name: &str, file: &str) -> Result<usize, SpecError> {
    match table.get(name) {
        None => Ok(0),
        Some(toml::Value::Array(a)) => Ok(a.len()),
        Some(_) => Err(err(
            file,
            name,
            format!("expected [[{name}]] tables (an array of tables)"),
        )),
    }
}
