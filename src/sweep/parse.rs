//! From a sweep file's TOML tables to its parameters and its shape (axes, samples, rows).
//!
//! [`Sweep::from_toml_str`](super::Sweep::from_toml_str) calls these in the order in which a
//! file's problems are reported: a file with several gets the first of them, always the same.

use super::spec::{self, Param, SpecError, Values};
use super::{err, Axis, Design};
use rustc_hash::FxHashMap as HashMap;
use std::path::Path;

/// The sections of `key = value` parameters, in the order they are read.
const PARAM_SECTIONS: &[&str] = &[
    "robot",
    "trajectory",
    "network",
    "control",
    "integrator",
    "initial",
    "metrics",
    "plant",
    "actuator",
    "sensing",
];

/// The `[[table]]` arrays of parameters, in the order they are read (not catalogue order:
/// their problems have always been reported disturbances first).
const PARAM_TABLES: &[&str] = &["disturbance", "robot_gains", "robot_plant"];

/// The top-level tables a sweep file may have: `[sweep]`, then the parameters', then
/// `[optimize]` (a search: `crate::optimize`).
fn sections() -> impl Iterator<Item = &'static str> {
    std::iter::once("sweep")
        .chain(PARAM_SECTIONS.iter().copied())
        .chain(PARAM_TABLES.iter().copied())
        .chain(["optimize", "sensitivity"])
}

/// The keys of `[sweep]`, in [`spec::SWEEP_KEYS`] order.
fn sweep_keys() -> impl Iterator<Item = &'static str> + Clone {
    spec::SWEEP_KEYS.iter().map(|k| k.name)
}

/// The file's text as a TOML table.
pub(super) fn toml_table(text: &str, file: &str) -> Result<toml::Table, SpecError> {
    toml::from_str(text).map_err(|e| err(file, "", format!("not valid TOML: {e}")))
}

/// Refuses a top-level table the format does not have (a misspelt section would otherwise be
/// ignored, and its values with it).
pub(super) fn check_sections(table: &toml::Table, file: &str) -> Result<(), SpecError> {
    for (key, value) in table {
        if sections().any(|s| s == key) {
            continue;
        }
        // A key written above every section header (`kp = 100.0` on the first line).
        if !value.is_table() && !value.is_array() {
            let homes = sections_taking(key);
            if !homes.is_empty() {
                return Err(err(
                    file,
                    key,
                    format!(
                        "a key outside any section; it belongs under {} (e.g. [{}] {key} = ...)",
                        homes
                            .iter()
                            .map(|s| if PARAM_TABLES.contains(s) {
                                format!("[[{s}]]")
                            } else {
                                format!("[{s}]")
                            })
                            .collect::<Vec<_>>()
                            .join(" or "),
                        homes[0]
                    ),
                ));
            }
        }
        let all: Vec<&str> = sections().collect();
        return Err(err(
            file,
            key,
            format!(
                "unknown section{}; expected one of {}",
                super::suggest::did_you_mean(key, sections()),
                all.join(", ")
            ),
        ));
    }
    Ok(())
}

/// The sections (and `[[tables]]`) that take a key named `key`.
fn sections_taking(key: &str) -> Vec<&'static str> {
    let mut homes: Vec<&'static str> = PARAM_SECTIONS
        .iter()
        .copied()
        .filter(|s| spec::lookup(&format!("{s}.{key}")).is_some())
        .collect();
    homes.extend(
        PARAM_TABLES
            .iter()
            .copied()
            .filter(|t| spec::table_fields(t).is_some_and(|f| f.contains(&key))),
    );
    if sweep_keys().any(|k| k == key) {
        homes.push("sweep");
    }
    homes
}

/// The `[sweep]` table: the keys that shape the sweep rather than its networks.
pub(super) struct Head<'a> {
    t: &'a toml::Table,
    file: &'a str,
}

impl<'a> Head<'a> {
    /// The `[sweep]` table of `table` (empty when absent), its keys checked.
    pub(super) fn read(table: &'a toml::Table, file: &'a str) -> Result<Head<'a>, SpecError> {
        let t = section(table, "sweep", file)?;
        for key in t.keys() {
            if !sweep_keys().any(|k| k == key) {
                let all: Vec<&str> = sweep_keys().collect();
                return Err(err(
                    file,
                    &format!("sweep.{key}"),
                    format!(
                        "unknown key{}; [sweep] takes {}",
                        super::suggest::did_you_mean(key, sweep_keys()),
                        all.join(", ")
                    ),
                ));
            }
        }
        Ok(Head { t, file })
    }

    /// `sweep.name`, default the file's stem.
    pub(super) fn name(&self) -> Result<String, SpecError> {
        match self.t.get("name") {
            None => Ok(Path::new(self.file)
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or_default()),
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(o) => Err(err(
                self.file,
                "sweep.name",
                format!("expected a string, got {o}"),
            )),
        }
    }

    /// `sweep.<key>`, a whole number `>= min`, or `default` when absent.
    pub(super) fn uint(&self, key: &str, default: u64, min: u64) -> Result<u64, SpecError> {
        match self.t.get(key) {
            None => Ok(default),
            Some(toml::Value::Integer(i)) if *i >= min as i64 => Ok(*i as u64),
            Some(o) => Err(err(
                self.file,
                &format!("sweep.{key}"),
                format!("expected a whole number >= {min}, got {o}"),
            )),
        }
    }

    /// `sweep.design`, default a grid.
    pub(super) fn design(&self) -> Result<Design, SpecError> {
        match self.t.get("design") {
            None => Ok(Design::Grid),
            Some(toml::Value::String(s)) => Design::parse(s).ok_or_else(|| {
                err(
                    self.file,
                    "sweep.design",
                    format!(
                        "unknown design \"{s}\"; expected one of {}",
                        spec::DESIGNS.join(", ")
                    ),
                )
            }),
            Some(o) => Err(err(
                self.file,
                "sweep.design",
                format!("expected a string, got {o}"),
            )),
        }
    }

    /// `sweep.zip`, unchecked.
    pub(super) fn zip(&self) -> Option<&'a toml::Value> {
        self.t.get("zip")
    }

    /// Whether the file gives `sweep.<key>`.
    fn has(&self, key: &str) -> bool {
        self.t.get(key).is_some()
    }
}

/// The `[[tables]]` that are one robot's: their columns are named by the robot they name
/// (`robot_plant3.payload` is robot 3's), and tables naming the same robot are one.
pub(super) const ROBOT_TABLES: &[&str] = &["robot_gains", "robot_plant"];

/// Every parameter of one file, in canonical (column) order, and the position of each by name.
pub(super) struct Params {
    pub(super) params: Vec<Param>,
    pub(super) index: HashMap<String, usize>,
    /// Per [`ROBOT_TABLES`] entry, the robots its tables name, ascending (each once).
    pub(super) robots: [Vec<usize>; 2],
    /// Per [`ROBOT_TABLES`] entry, the robot each table names, in file order.
    table_robots: [Vec<usize>; 2],
    /// What the file may not mean (a key set twice for one robot): warnings, not errors.
    pub(super) lints: Vec<SpecError>,
}

/// The robot each `[[arr]]` table names, in file order: refuses a table without `robot`, or
/// whose `robot` is not one whole number (a robot's table is one robot's, and its columns are
/// named by it).
fn table_robots(table: &toml::Table, arr: &str, file: &str) -> Result<Vec<usize>, SpecError> {
    let Some(toml::Value::Array(items)) = table.get(arr) else {
        return Ok(Vec::new());
    };
    items
        .iter()
        .enumerate()
        .map(|(k, item)| {
            let name = format!("{arr}{}.robot", k + 1);
            let t = item
                .as_table()
                .ok_or_else(|| err(file, arr, "expected [[tables]]"))?;
            match t.get("robot") {
                None => Err(err(
                    file,
                    &name,
                    format!(
                        "missing: [[{arr}]] table {} of the file names no robot; each names the \
                         robot it is for (robot = 1 for the first)",
                        k + 1
                    ),
                )),
                Some(toml::Value::Integer(i)) if (1..=1024).contains(i) => Ok(*i as usize),
                Some(v @ toml::Value::Integer(_)) => Err(err(
                    file,
                    &name,
                    format!("expected a whole number in [1, 1024], got {v}"),
                )),
                Some(v) => Err(err(
                    file,
                    &name,
                    format!(
                        "expected one robot (a whole number in [1, 1024]), got {v}: a [[{arr}]] \
                         table is one robot's and its columns are named by it; write one table \
                         per robot"
                    ),
                )),
            }
        })
        .collect()
}

impl Params {
    /// The catalogue, with one block per robot the `[[robot_gains]]` and `[[robot_plant]]`
    /// tables name and one per `[[disturbance]]` table of the file, every parameter at its
    /// default.
    pub(super) fn defaults(table: &toml::Table, file: &str) -> Result<Params, SpecError> {
        let mut defs = spec::catalogue();
        let n_dist = array_len(table, "disturbance", file)?;
        let table_robots = [
            table_robots(table, ROBOT_TABLES[0], file)?,
            table_robots(table, ROBOT_TABLES[1], file)?,
        ];
        let robots = table_robots.clone().map(|mut r| {
            r.sort_unstable();
            r.dedup();
            r
        });
        for &n in &robots[0] {
            defs.extend(spec::robot_gains_defs(n));
        }
        for &n in &robots[1] {
            defs.extend(spec::robot_plant_defs(n));
        }
        for k in 1..=n_dist {
            defs.extend(spec::disturbance_defs(k));
        }
        let index = defs
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.clone(), i))
            .collect();
        let params = defs
            .into_iter()
            .map(|def| Param {
                values: Values::Fixed(def.default.clone()),
                def,
            })
            .collect();
        Ok(Params {
            params,
            index,
            robots,
            table_robots,
            lints: Vec::new(),
        })
    }

    /// Sets every parameter the file gives: its sections, then its `[[tables]]`.
    pub(super) fn read(&mut self, table: &toml::Table, file: &str) -> Result<(), SpecError> {
        for sec in PARAM_SECTIONS {
            self.read_section(section(table, sec, file)?, sec, file)?;
        }
        for arr in PARAM_TABLES {
            if let Some(toml::Value::Array(items)) = table.get(*arr) {
                // A robot's table is numbered by its robot, and the tables of one robot set
                // one block (the later of two that set a key holds, as it did when tables were
                // applied in file order, and is named as a lint).
                let by_robot = ROBOT_TABLES.iter().position(|t| t == arr);
                let mut set_by: HashMap<String, usize> = HashMap::default();
                for (k, item) in items.iter().enumerate() {
                    let n = by_robot.map_or(k + 1, |t| self.table_robots[t][k]);
                    for name in self.read_table(item, arr, n, file)? {
                        if name.ends_with(".robot") || by_robot.is_none() {
                            continue;
                        }
                        if let Some(first) = set_by.insert(name.clone(), k + 1) {
                            self.lints.push(err(
                                file,
                                &name,
                                format!(
                                    "set twice for robot {n}, by [[{arr}]] tables {first} and {} \
                                     of the file: the last holds",
                                    k + 1
                                ),
                            ));
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// The keys of section `[sec]`.
    fn read_section(&mut self, t: &toml::Table, sec: &str, file: &str) -> Result<(), SpecError> {
        for (k, v) in t {
            let name = format!("{sec}.{k}");
            if !self.index.contains_key(&name) {
                return Err(self.unknown_in_section(sec, &name, file));
            }
            self.set(&name, v, file)?;
        }
        Ok(())
    }

    /// The `unknown key` error of `[sec]`: the section that takes the key where another
    /// does, else the closest key of `[sec]` and what it takes (sorted).
    fn unknown_in_section(&self, sec: &str, name: &str, file: &str) -> SpecError {
        let known: Vec<&str> = self
            .index
            .keys()
            .filter_map(|n| n.strip_prefix(&format!("{sec}.")))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let key = name.strip_prefix(&format!("{sec}.")).unwrap_or(name);
        let near = super::suggest::did_you_mean(key, known.iter().copied());
        let homes: Vec<&str> = sections_taking(key)
            .into_iter()
            .filter(|h| *h != sec)
            .collect();
        // A key of another section wins over a near key of this one (`kp` under [network] is
        // not a slip for `k`); a field of a [[table]] does not (`robot` there is `robots`).
        let home = homes
            .iter()
            .find(|h| !PARAM_TABLES.contains(h))
            .or(homes.first().filter(|_| near.is_empty()));
        if let Some(home) = home {
            let table = PARAM_TABLES.contains(home);
            return err(
                file,
                name,
                format!(
                    "unknown key; [{sec}] takes no `{key}`: it is a key of {}{home}{} (move it \
                     there)",
                    if table { "[[" } else { "[" },
                    if table { "]]" } else { "]" },
                ),
            );
        }
        err(
            file,
            name,
            format!("unknown key{near}; [{sec}] takes {}", known.join(", ")),
        )
    }

    /// The keys of a table of the `[[arr]]` array, into block `k` (1-based: the table's place
    /// in the file, or the robot a robot's table names); returns the parameters it set.
    fn read_table(
        &mut self,
        item: &toml::Value,
        arr: &str,
        k: usize,
        file: &str,
    ) -> Result<Vec<String>, SpecError> {
        let t = item
            .as_table()
            .ok_or_else(|| err(file, arr, "expected [[tables]]"))?;
        let mut set = Vec::new();
        for (key, v) in t {
            let name = format!("{arr}{k}.{key}");
            if !self.index.contains_key(&name) {
                let fields =
                    spec::table_fields(arr).expect("PARAM_TABLES are tables of the catalogue");
                let near = super::suggest::did_you_mean(key, fields.iter().copied());
                return Err(err(
                    file,
                    &name,
                    format!("unknown key{near}; [[{arr}]] takes {}", fields.join(", ")),
                ));
            }
            self.set(&name, v, file)?;
            set.push(name);
        }
        Ok(set)
    }

    /// Sets the values of the known parameter `name` from its TOML value.
    fn set(&mut self, name: &str, v: &toml::Value, file: &str) -> Result<(), SpecError> {
        let p = &mut self.params[self.index[name]];
        p.values =
            super::spec_values::values(&p.def, v).map_err(|m| err(file, name, m.to_string()))?;
        Ok(())
    }
}

/// The groups of `sweep.zip` (equal-length lists that move together), as parameter positions.
pub(super) fn zip_groups(
    zip: Option<&toml::Value>,
    p: &Params,
    file: &str,
) -> Result<Vec<Vec<usize>>, SpecError> {
    let mut zipped: Vec<Vec<usize>> = Vec::new();
    let Some(z) = zip else {
        return Ok(zipped);
    };
    let groups = z.as_array().ok_or_else(|| not_lists(file))?;
    for g in groups {
        let group = zip_group(g, &zipped, p, file)?;
        check_zip_lengths(&group, &p.params, file)?;
        zipped.push(group);
    }
    Ok(zipped)
}

fn not_lists(file: &str) -> SpecError {
    err(
        file,
        "sweep.zip",
        "expected a list of lists of parameter names",
    )
}

/// One group of `sweep.zip`: known parameters, none of them in an earlier group or twice.
fn zip_group(
    g: &toml::Value,
    zipped: &[Vec<usize>],
    p: &Params,
    file: &str,
) -> Result<Vec<usize>, SpecError> {
    let names = g.as_array().ok_or_else(|| not_lists(file))?;
    let mut group = Vec::new();
    for n in names {
        let n = n
            .as_str()
            .ok_or_else(|| err(file, "sweep.zip", "parameter names are strings"))?;
        let &i = p
            .index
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
    Ok(group)
}

/// Refuses a zip group whose members are not all axes of one length.
fn check_zip_lengths(group: &[usize], params: &[Param], file: &str) -> Result<(), SpecError> {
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
            .map(|(&i, &l)| {
                let what = match &params[i].values {
                    Values::Fixed(_) => {
                        "1 value: a list of one, or one value, is fixed, not an axis".to_string()
                    }
                    Values::Sampled { .. } => "a range without steps: sampled, not an axis".into(),
                    _ if l == 1 => "1 value".into(),
                    _ => format!("{l} values"),
                };
                format!("{} ({what})", params[i].def.name)
            })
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
    Ok(())
}

/// The grid axes in catalogue order, and the positions of the parameters the design samples.
pub(super) fn axes(params: &[Param], zipped: &[Vec<usize>]) -> (Vec<Axis>, Vec<usize>) {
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
    (axes, sampled)
}

/// Samples of the design: 1 for a grid, `sweep.samples` for a sampling design.
pub(super) fn samples(
    head: &Head,
    design: Design,
    params: &[Param],
    sampled: &[usize],
    search: bool,
    sensitivity: Option<&super::sensitivity::SensitivitySpec>,
) -> Result<u64, SpecError> {
    let given = head.has("samples");
    if let Some(s) = sensitivity {
        return analysis_samples(head, s, params, sampled, search);
    }
    if search {
        // A search's ranges without steps are its search space, not a design's samples.
        for key in ["design", "samples", "replicates"] {
            if head.has(key) {
                return Err(err(
                    head.file,
                    &format!("sweep.{key}"),
                    "a search ([optimize]) searches its ranges without steps and evaluates each \
                     candidate on optimize.draws draws; leave sweep.design, sweep.samples and \
                     sweep.replicates out",
                ));
            }
        }
        if sampled.is_empty() {
            return Err(err(
                head.file,
                "optimize",
                "nothing to search: give at least one key as a range without steps, e.g. \
                 kp = { from = 10.0, to = 400.0, log = true }",
            ));
        }
        return Ok(1);
    }
    let samples = head.uint("samples", 0, 1)?;
    match design {
        Design::Grid => grid_samples(head.file, given, params, sampled),
        _ => design_samples(head.file, design, given, samples, sampled),
    }
}

/// A sensitivity analysis's rows per grid point: its units (base samples, trajectories)
/// times the rows of each over the ranges without steps, its factors. The analysis places
/// them itself: no design, count or replicates of `[sweep]`, and no search.
fn analysis_samples(
    head: &Head,
    spec: &super::sensitivity::SensitivitySpec,
    params: &[Param],
    sampled: &[usize],
    search: bool,
) -> Result<u64, SpecError> {
    if search {
        return Err(err(
            head.file,
            "sensitivity",
            "a file is a search ([optimize]) or a sensitivity analysis ([sensitivity]), not \
             both; keep one table",
        ));
    }
    for key in ["design", "samples", "replicates"] {
        if head.has(key) {
            return Err(err(
                head.file,
                &format!("sweep.{key}"),
                "a sensitivity analysis ([sensitivity]) places its own rows over its factors (the \
                 ranges without steps); leave sweep.design, sweep.samples and sweep.replicates \
                 out (a list or stepped range is a grid axis, one analysis per point)",
            ));
        }
    }
    if sampled.is_empty() {
        return Err(err(
            head.file,
            "sensitivity",
            "no factors: give each key to analyse as a range without steps, e.g. kp = { from = \
             50.0, to = 400.0, log = true }",
        ));
    }
    if sampled.len() > super::sensitivity::MOST_FACTORS {
        return Err(err(
            head.file,
            &params[sampled[super::sensitivity::MOST_FACTORS]].def.name,
            format!(
                "{} factors: a sensitivity analysis takes at most {}",
                sampled.len(),
                super::sensitivity::MOST_FACTORS
            ),
        ));
    }
    spec.units()
        .checked_mul(spec.unit_rows(sampled.len()))
        .filter(|&r| spec.units() <= u32::MAX as u64 && r > 0)
        .ok_or_else(|| {
            err(
                head.file,
                "sensitivity.samples",
                format!("at most {} base samples or trajectories", u32::MAX),
            )
        })
}

/// A grid has one sample, and neither a count of samples nor a range to sample.
fn grid_samples(
    file: &str,
    given: bool,
    params: &[Param],
    sampled: &[usize],
) -> Result<u64, SpecError> {
    if let Some(&i) = sampled.first() {
        return Err(err(file, &params[i].def.name, "a range without `steps` needs a sampling design (sweep.design = random, lhs or sobol), a [sensitivity] table (whose factors such ranges are) or an [optimize] table (its search space); a grid needs `steps`"));
    }
    if given {
        return Err(err(
            file,
            "sweep.samples",
            "a grid has no samples; set sweep.design = random, lhs or sobol",
        ));
    }
    Ok(1)
}

/// A sampling design needs a count and a range to sample, within what the design supports.
fn design_samples(
    file: &str,
    design: Design,
    given: bool,
    samples: u64,
    sampled: &[usize],
) -> Result<u64, SpecError> {
    if !given {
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
    Ok(samples)
}

/// `(grid points, rows)`: the product of the axes' lengths, then times the samples and the
/// replicates.
pub(super) fn row_counts(
    axes: &[Axis],
    samples: u64,
    replicates: u64,
    file: &str,
) -> Result<(u64, u64), SpecError> {
    let too_many = || err(file, "", "the sweep has more than 2^64 rows");
    let mut grid_rows: u64 = 1;
    for a in axes {
        grid_rows = grid_rows.checked_mul(a.len).ok_or_else(too_many)?;
    }
    let rows = grid_rows
        .checked_mul(samples)
        .and_then(|r| r.checked_mul(replicates))
        .ok_or_else(too_many)?;
    Ok((grid_rows, rows))
}

/// Section `[name]` of `table` (empty when absent).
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

/// How many tables the `[[name]]` array of `table` has (0 when absent).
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
