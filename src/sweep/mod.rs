//! Sweep files: parsing, the row order, and the network each row stands for.
//!
//! A sweep is the cartesian product of its grid axes (lists and stepped ranges, the first in
//! catalogue order varying slowest, zipped groups moving together as one axis), times the
//! samples of its design (ranges without steps), times its replicates (fastest). Row `i` is
//! computed from `i` alone, so it means the same parameters whatever the engine, chunking,
//! shard or thread count.

pub(crate) mod build;
mod cache;
pub(crate) mod design;
mod exact;
mod parse;
pub(crate) mod section;
pub mod sensitivity;
pub mod spec;
mod spec_values;
pub mod suggest;
pub(crate) mod value;

pub use design::Design;
pub use spec::{Key, Param, ParamDef, SpecError, Values};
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
    /// SHA-256 of the file's bytes (hex): identifies the sweep in outputs. For a sensitivity
    /// analysis, of the file's table without the keys only its indices read
    /// ([`sensitivity::ANALYSIS_KEYS`]), so that they can change and the same
    /// samples be analysed again.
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
    /// The `[optimize]` table of a search file (`crate::optimize`), as written; `None` for a
    /// sweep. A search's ranges without steps are its search space.
    pub search: Option<toml::Table>,
    /// The `[sensitivity]` table of a sensitivity analysis's file (`crate::sensitivity`),
    /// parsed; its ranges without steps are the factors, its design places their rows.
    pub sensitivity: Option<sensitivity::SensitivitySpec>,
    /// What the file most likely does not mean, though it is valid (replicates that cannot
    /// differ, a push after the run, a key set twice for one robot): warnings naming the
    /// file, the key and the row where there is one, printed before a run (`--strict` makes
    /// them errors).
    pub lints: Vec<SpecError>,
    /// The robots the `[[robot_gains]]` tables name, ascending.
    pub(crate) gains_robots: Vec<usize>,
    /// The robots the `[[robot_plant]]` tables name, ascending.
    pub(crate) plant_robots: Vec<usize>,
    index: HashMap<String, usize>,
    /// Per fixed key ([`Key::ordinal`]), its parameter's index.
    fixed: Vec<Option<usize>>,
    axes: Vec<Axis>,
    sampled: Vec<usize>,
    grid_rows: u64,
    rows: u64,
    cache: std::sync::Arc<cache::BuildCache>,
    built: std::sync::Arc<Built>,
}

/// The networks the validation built, kept for the run to take, so that each row is built once
/// (sweeps of at most [`KEEP_ROBOTS`] robots in all; larger ones are built again by the run).
#[derive(Default)]
struct Built(std::sync::Mutex<Vec<Option<crate::model::Network>>>);

impl std::fmt::Debug for Built {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let kept = self.0.lock().map_or(0, |b| b.iter().flatten().count());
        write!(f, "Built({kept} networks kept)")
    }
}

/// Most robots, over all rows, whose networks the validation keeps for the run: about 64 MB
/// (a four-robot network holds about 1 KB), so that a sweep of up to 65,536 such rows is
/// built once.
const KEEP_ROBOTS: u64 = 262_144;

/// What `sweep.seed` is mixed with for the plant's streams (`plant.seed_by`), so that they are
/// not the random starts' streams.
const PLANT_STREAMS: u64 = 0x9A47_5EED;

fn err(file: &str, key: &str, msg: impl Into<String>) -> SpecError {
    SpecError {
        file: file.to_string(),
        key: key.to_string(),
        row: None,
        msg: msg.into(),
    }
}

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
        let table = parse::toml_table(text, file)?;
        parse::check_sections(&table, file)?;
        let hash = match table.get("sensitivity") {
            Some(toml::Value::Table(t)) => {
                let mut samples = table.clone();
                let mut t = t.clone();
                for k in sensitivity::ANALYSIS_KEYS {
                    t.remove(k);
                }
                samples.insert("sensitivity".into(), toml::Value::Table(t));
                let canonical = toml::to_string(&samples).unwrap_or_default();
                format!("{:x}", Sha256::digest(canonical.as_bytes()))
            }
            _ => format!("{:x}", Sha256::digest(text.as_bytes())),
        };
        let head = parse::Head::read(&table, file)?;
        let name = head.name()?;
        let seed = head.uint("seed", 1, 0)?;
        let replicates = head.uint("replicates", 1, 1)?;
        let search = match table.get("optimize") {
            None => None,
            Some(toml::Value::Table(t)) => Some(t.clone()),
            Some(_) => return Err(err(file, "optimize", "expected a table: [optimize]")),
        };
        let sensitivity = match table.get("sensitivity") {
            None => None,
            Some(toml::Value::Table(t)) => Some(sensitivity::SensitivitySpec::parse(t, file)?),
            Some(_) => return Err(err(file, "sensitivity", "expected a table: [sensitivity]")),
        };
        // A search draws its candidates itself; its validation builds one random point.
        let design = if search.is_some() || sensitivity.is_some() {
            Design::Random
        } else {
            head.design()?
        };
        let mut p = parse::Params::defaults(&table, file)?;
        p.read(&table, file)?;
        let zipped = parse::zip_groups(head.zip(), &p, file)?;
        let (axes, sampled) = parse::axes(&p.params, &zipped);
        let samples = parse::samples(
            &head,
            design,
            &p.params,
            &sampled,
            search.is_some(),
            sensitivity.as_ref(),
        )?;
        let design = match &sensitivity {
            Some(s) => s.design(sampled.len()),
            None => design,
        };
        let (grid_rows, rows) = parse::row_counts(&axes, samples, replicates, file)?;
        let sweep = Sweep {
            file: file.to_string(),
            name,
            hash,
            seed,
            design,
            samples,
            replicates,
            params: p.params,
            search,
            sensitivity,
            lints: p.lints,
            gains_robots: p.robots[0].clone(),
            plant_robots: p.robots[1].clone(),
            fixed: Key::ALL
                .iter()
                .map(|k| p.index.get(k.name().as_ref()).copied())
                .collect(),
            index: p.index,
            axes,
            sampled,
            grid_rows,
            rows,
            cache: Default::default(),
            built: Default::default(),
        };
        sweep.cache.set_policy(
            !sweep.sampled_under(&["robot.", "trajectory."]),
            !sweep.sampled_under(&[&Key::NETWORK_COUPLING.name()]),
        );
        let row_lints = sweep.validate()?;
        let mut sweep = sweep;
        sweep.lints.extend(row_lints);
        sweep.lints.extend(sweep.replicate_lint());
        sweep.lints.extend(sweep.law_gain_lints());
        Ok(sweep)
    }

    /// Number of rows.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Number of grid points (before samples and replicates).
    pub(crate) fn grid_rows(&self) -> u64 {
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
    pub(crate) fn may_use(&self, name: &str, value: &Value) -> bool {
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
    pub(crate) fn lowest(&self, name: &str) -> Option<f64> {
        self.bounds(name).map(|b| b.0)
    }

    /// The largest number any row can take for parameter `name` (`None` for a parameter that
    /// is not a number).
    pub(crate) fn highest(&self, name: &str) -> Option<f64> {
        self.bounds(name).map(|b| b.1)
    }

    /// The smallest and the largest number any row can take for parameter `name`.
    fn bounds(&self, name: &str) -> Option<(f64, f64)> {
        let num = |v: &Value| match v {
            Value::Num(x) => Some(*x),
            Value::Int(k) => Some(*k as f64),
            _ => None,
        };
        match &self.params[self.param_index(name)?].values {
            Values::Fixed(v) => num(v).map(|x| (x, x)),
            Values::List(l) => l
                .iter()
                .filter_map(num)
                .map(|x| (x, x))
                .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1))),
            Values::Range { from, to, .. } | Values::Sampled { from, to, .. } => {
                Some((from.min(*to), from.max(*to)))
            }
        }
    }

    /// The positions of the parameters given as ranges without steps, in column order: a
    /// design's sampled parameters, a search's search space.
    pub fn sampled(&self) -> &[usize] {
        &self.sampled
    }

    /// Position of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// The index of `key`'s parameter in [`Sweep::params`], if the sweep has it.
    #[inline]
    pub fn key_index(&self, key: Key) -> Option<usize> {
        match key.ordinal() {
            Some(o) => self.fixed[o],
            None => self.param_index(&key.name()),
        }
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
        // Random initial conditions, reproducible from the row alone: each row draws its own
        // (seed_by = "row"), or every row of a replicate draws the same (seed_by =
        // "replicate"), so that grid points compared within a replicate share their start.
        let seed_i = self.key_index(Key::INITIAL_SEED).expect("a catalogue key");
        let kind_i = self.key_index(Key::INITIAL_KIND).expect("a catalogue key");
        if vals[seed_i] == Value::Unset && vals[kind_i] == Value::Str("random") {
            let by = &vals[self
                .key_index(Key::INITIAL_SEED_BY)
                .expect("a catalogue key")];
            let stream = if *by == Value::Str("replicate") {
                replicate
            } else {
                row
            };
            vals[seed_i] = Value::Int(design::derive_seed(self.seed, stream) as i64);
        }
        // The plant's draws and noise, likewise, where plant.seed_by asks.
        let by = &vals[self.key_index(Key::PLANT_SEED_BY).expect("a catalogue key")];
        let stream = match by {
            Value::Str("replicate") => Some(replicate),
            Value::Str("row") => Some(row),
            _ => None,
        };
        if let Some(stream) = stream {
            let i = self.key_index(Key::PLANT_SEED).expect("a catalogue key");
            vals[i] = Value::Int(design::derive_seed(self.seed ^ PLANT_STREAMS, stream) as i64);
        }
        if self.replicates > 1 {
            vals.push(Value::Int(replicate as i64));
        }
        vals
    }

    /// The lint of replicates that cannot differ: every one starts from the same state and
    /// draws the same plant, so they are copies (and a comparison over them a comparison of
    /// copies).
    fn replicate_lint(&self) -> Option<SpecError> {
        if self.replicates < 2 {
            return None;
        }
        let seed = self.key_index(Key::INITIAL_SEED).expect("a catalogue key");
        let drawn_start = self.may_use(&Key::INITIAL_KIND.name(), &Value::Str("random"))
            && matches!(self.params[seed].values, Values::Fixed(Value::Unset));
        let varied_plant = ["replicate", "row"]
            .iter()
            .any(|b| self.may_use(&Key::PLANT_SEED_BY.name(), &Value::Str(b)));
        let random_plant = self.params.iter().any(|p| {
            let n = p.def.name.as_str();
            (n.ends_with("_spread") || n == "sensing.sigma_q" || n == "sensing.sigma_qd")
                && self.highest(n).is_some_and(|x| x > 0.0)
        });
        if drawn_start || (varied_plant && random_plant) {
            return None;
        }
        Some(err(
            &self.file,
            "sweep.replicates",
            format!(
                "the {} replicates of each grid point cannot differ: each starts from the same \
                 state (a fixed start, or one initial.seed) and draws the same plant (plant.seed \
                 the same for every replicate), so they are copies; give initial.kind = \
                 \"random\" (a start drawn per replicate), or plant spreads or sensor noise \
                 with plant.seed_by = \"replicate\"",
                self.replicates
            ),
        ))
    }

    /// The lints of gains that nothing reads: `control.ki` (or a joint's, or a robot's) above
    /// 0 where no row runs `law = "pid"`, and `control.gamma` or `control.payload_max` set
    /// where no row runs `law = "adaptive"`, the one law that reads each.
    fn law_gain_lints(&self) -> Vec<SpecError> {
        fn integral(n: &str) -> bool {
            n.starts_with("control.ki") || (n.starts_with("robot_gains") && n.ends_with(".ki"))
        }
        fn adaptation(n: &str) -> bool {
            n == "control.gamma" || n == "control.payload_max"
        }
        type Reads = fn(&str) -> bool;
        let rules: [(&str, &str, Reads); 2] = [
            ("pid", "an integral gain", integral),
            (
                "adaptive",
                "the payload estimate's gain or bound",
                adaptation,
            ),
        ];
        let mut out = Vec::new();
        for (law, what, reads) in rules {
            if self.may_use(&Key::CONTROL_LAW.name(), &Value::Str(law)) {
                continue;
            }
            // An integral gain acts once above 0; the estimate's keys once moved off their
            // defaults.
            let set = self.params.iter().find(|p| {
                let n = p.def.name.as_str();
                reads(n)
                    && match law {
                        "pid" => self.highest(n).is_some_and(|x| x > 0.0),
                        _ => !matches!(&p.values, Values::Fixed(v) if *v == p.def.default),
                    }
            });
            if let Some(p) = set {
                out.push(err(
                    &self.file,
                    &p.def.name,
                    format!(
                        "{what} acts only under control.law = \"{law}\", which no row runs; set \
                         law = \"{law}\" (or [\"computed_torque\", \"{law}\"] to compare), or \
                         leave {} out",
                        p.def.name
                    ),
                ));
            }
        }
        out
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

    /// Sets the cells that a row's network settles: `plant.mode = "auto"` becomes the mode the
    /// row runs in (`exact` or `plant`), so that a reader of the row knows which it ran.
    pub(crate) fn settle(&self, vals: &mut [Value], net: &crate::model::Network) {
        if let Some(i) = self.key_index(Key::PLANT_MODE) {
            if vals[i] == Value::Str("auto") {
                vals[i] = Value::Str(if net.plant.is_some() {
                    "plant"
                } else {
                    "exact"
                });
            }
        }
    }

    /// The network of row `row` for its run: the one the validation built, taken (each row of
    /// a sweep of at most `KEEP_ROBOTS` robots is built once), or else built now. `vals` are
    /// [`Sweep::assignment`]`(row)`.
    pub(crate) fn take_network(
        &self,
        row: u64,
        vals: &[Value],
    ) -> Result<crate::model::Network, SpecError> {
        let kept = self
            .built
            .0
            .lock()
            .ok()
            .and_then(|mut b| b.get_mut(row as usize).and_then(Option::take));
        match kept {
            Some(net) => Ok(net),
            None => self.network_of(row, vals),
        }
    }

    /// The network of row `row`, whose parameter values `vals` are
    /// [`Sweep::assignment`]`(row)`.
    pub(crate) fn network_of(
        &self,
        row: u64,
        vals: &[Value],
    ) -> Result<crate::model::Network, SpecError> {
        build::network(self, vals).map_err(|e| SpecError {
            file: self.file.clone(),
            key: e.key,
            row: (self.rows > 1).then_some(row),
            msg: e.msg,
        })
    }

    /// Checks, before any work starts, that rows can be built: every row of sweeps up to
    /// 100,000 rows; for larger ones, the first row and, along each axis with the others at
    /// their first value, up to 1,000 values spread over the axis (its ends included).
    fn validate(&self) -> Result<Vec<SpecError>, SpecError> {
        use rayon::prelude::*;
        const ALL: u64 = 100_000;
        const PER_AXIS: u64 = 1_000;
        // `network.robots` is always a number (the catalogue's `Int`); the bound is its
        // largest.
        let most_robots = self
            .highest(&Key::NETWORK_ROBOTS.name())
            .map_or(u64::MAX, |n| n as u64);
        let checked = |r: u64| self.network(r).map(|n| (self.row_lints(r, &n), n));
        if self.rows.saturating_mul(most_robots) <= KEEP_ROBOTS {
            let built: Vec<_> = (0..self.rows).into_par_iter().map(checked).collect();
            // The error of the first failing row, as below.
            let (lints, nets): (Vec<_>, Vec<_>) = built
                .into_iter()
                .map(|n| n.map(|(l, n)| (l, Some(n))))
                .collect::<Result<Vec<_>, _>>()?
                .into_iter()
                .unzip();
            if let Ok(mut b) = self.built.0.lock() {
                *b = nets;
            }
            return Ok(first_of_each(lints));
        }
        let rows: Vec<u64> = if self.rows <= ALL {
            (0..self.rows).collect()
        } else {
            let mut rows = vec![0];
            let mut stride = self.samples * self.replicates;
            for a in self.axes.iter().rev() {
                let picks = a.len.min(PER_AXIS);
                for j in 1..picks {
                    rows.push(j * (a.len - 1) / (picks - 1) * stride);
                }
                stride *= a.len;
            }
            rows
        };
        // The error of the first failing row, whichever thread finds it.
        let lints = rows
            .into_par_iter()
            .map(|r| checked(r).map(|(l, _)| l))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(first_of_each(lints))
    }

    /// What row `row` (of network `net`) most likely does not mean: a push that starts when
    /// the run has ended, a metric window of one sample at its end.
    fn row_lints(&self, row: u64, net: &crate::model::Network) -> Vec<SpecError> {
        let end = net.stepping.duration;
        let mut lints = Vec::new();
        let at = |key: String, msg: String| SpecError {
            file: self.file.clone(),
            key,
            row: (self.rows > 1).then_some(row),
            msg,
        };
        for (k, d) in net.disturbances.iter().enumerate() {
            if d.t0 >= end {
                lints.push(at(
                    Key::disturbance_t0(k + 1).name().into_owned(),
                    format!(
                        "the push starts at {} s, when the run has ended ({} s): it never acts",
                        d.t0, end
                    ),
                ));
            }
        }
        if net.metrics.t_from >= end {
            lints.push(at(
                Key::METRICS_T_FROM.name().into_owned(),
                format!(
                    "the metrics' window starts at {} s, where the run ends: it holds one sample",
                    net.metrics.t_from
                ),
            ));
        }
        lints
    }
}

/// The first lint of each key (the lowest row), in key order.
fn first_of_each(per_row: Vec<Vec<SpecError>>) -> Vec<SpecError> {
    let mut first: std::collections::BTreeMap<String, SpecError> = Default::default();
    for lint in per_row.into_iter().flatten() {
        first.entry(lint.key.clone()).or_insert(lint);
    }
    first.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kept(s: &Sweep) -> usize {
        s.built.0.lock().unwrap().iter().flatten().count()
    }

    #[test]
    fn validation_builds_each_row_once_and_the_run_takes_it() {
        let s = Sweep::from_toml_str(
            "[network]\nrobots = [2, 3, 4]\n[initial]\nkind = \"random\"\n",
            "t.toml",
        )
        .unwrap();
        assert_eq!(kept(&s), 3);
        let taken = s.take_network(1, &s.assignment(1)).unwrap();
        assert_eq!(kept(&s), 2);
        assert_eq!(format!("{taken:?}"), format!("{:?}", s.network(1).unwrap()));
        // Taken once: a second run of the same sweep builds the row again, to the same network.
        let again = s.take_network(1, &s.assignment(1)).unwrap();
        assert_eq!(format!("{again:?}"), format!("{taken:?}"));
        assert_eq!(kept(&s), 2);
    }

    #[test]
    fn a_sweep_of_many_robots_is_not_kept() {
        // 300 rows of 1,000 robots: over KEEP_ROBOTS, validated but not held.
        let s = Sweep::from_toml_str(
            "[network]\nrobots = 1000\n[initial]\nkind = \"random\"\n[sweep]\nreplicates = 300\n",
            "t.toml",
        );
        match s {
            Ok(s) => assert_eq!(kept(&s), 0),
            Err(e) => panic!("{e}"),
        }
    }
}
