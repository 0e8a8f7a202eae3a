//! The `[optimize]` table of a search file: what to minimise or maximise, under which
//! constraints, by which method, with how many candidates, generations or evaluations, and on
//! how many draws of the plant and the start each candidate is scored.

use crate::sweep::SpecError;

/// The keys `[optimize]` takes: name, what it accepts, its default and its meaning (the
/// `syncsweep keys` table).
pub const KEY_DOCS: &[(&str, &str, &str, &str)] = &[
    ("minimize", "a numeric metric column, or a list of them", "(none)", "the objective, smallest best (this, maximize or objectives); several: a Pareto front"),
    ("maximize", "a numeric metric column, or a list of them", "(none)", "the objective, largest best"),
    ("objectives", "a list of { minimize = \"M\" } or { maximize = \"M\" }", "(none)", "several objectives, some minimised and some maximised, in this order"),
    ("subject_to", "a list of \"METRIC <= NUMBER\" or \">=\"", "[]", "constraints a candidate must hold on each draw (on the share `chance` of them); a candidate that breaks one is infeasible"),
    ("method", "cmaes, nsga2, random, sobol", "\"cmaes\" (one objective), \"nsga2\" (several)", "how candidates are proposed: CMA-ES with IPOP restarts, NSGA-II, or the random and Sobol baselines"),
    ("population", "a whole number >= 2", "(4 + 3 ln D; nsga2: 40)", "candidates per generation"),
    ("generations", "a whole number >= 1", "(none)", "generations of each search (this or budget)"),
    ("budget", "a whole number >= 1", "(none)", "evaluations (candidates x draws) of each search"),
    ("draws", "a whole number >= 1", "1", "draws of the plant and the start each candidate is scored on, the same for every candidate"),
    ("aggregate", "mean, max, min, quantile:Q, cvar:A", "\"mean\"", "how a candidate's draws fold into its objective (cvar:A: the mean of its worst 1 - A share of draws)"),
    ("chance", "a number in (0, 1]", "1.0", "the share of a candidate's draws on which each constraint must hold (1: every draw)"),
    ("seed", "a whole number >= 0", "0", "stream of the methods' draws and of the draws' seeds"),
    ("restarts", "a whole number >= 0", "4", "CMA-ES's IPOP restarts at most"),
    ("reference", "a table of search keys", "{}", "a candidate held against each best on --validate's held-out draws"),
    ("reference_point", "a list of numbers, one per objective", "(1.1x the first generation's nadir)", "the corner the hypervolume of a front is measured from, in the objectives' units"),
];

/// The keys `[optimize]` takes.
pub(crate) const KEYS: [&str; KEY_DOCS.len()] = {
    let mut k = [""; KEY_DOCS.len()];
    let mut i = 0;
    while i < k.len() {
        k[i] = KEY_DOCS[i].0;
        i += 1;
    }
    k
};

/// The `[optimize]` keys as rows of the `syncsweep keys` table.
pub fn markdown_rows() -> String {
    KEY_DOCS
        .iter()
        .map(|(k, accepts, default, doc)| {
            format!("| `optimize.{k}` | {default} | | {accepts} | {doc} |\n")
        })
        .collect()
}

/// The search methods: CMA-ES, NSGA-II, and two baselines that draw every generation afresh.
pub(crate) const METHODS: &[&str] = &["cmaes", "nsga2", "random", "sobol"];

/// How a search proposes candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// CMA-ES with IPOP restarts ([`super::cmaes`]); one objective.
    Cmaes,
    /// NSGA-II ([`super::nsga2`]): a front of several objectives (or one).
    Nsga2,
    /// Independent uniform points of the box.
    Random,
    /// Owen-scrambled Sobol points of the box, in sequence.
    Sobol,
}

impl Method {
    /// Its name in `optimize.method`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Cmaes => METHODS[0],
            Method::Nsga2 => METHODS[1],
            Method::Random => METHODS[2],
            Method::Sobol => METHODS[3],
        }
    }
}

/// How the draws of one candidate are folded into its objective.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Aggregate {
    /// The mean.
    Mean,
    /// The largest value.
    Max,
    /// The smallest value.
    Min,
    /// The `q`-quantile (linear interpolation between order statistics), `q` in `[0, 1]`.
    Quantile(f64),
    /// The conditional value at risk at level `a` in `[0, 1)`: the mean of the worst `1 - a`
    /// share of the draws (the largest values when minimising, the smallest when maximising),
    /// the draw at the share's edge weighted by the part of it inside (Rockafellar and
    /// Uryasev's CVaR of the draws' empirical distribution; `a = 0` is the mean).
    Cvar(f64),
}

impl Aggregate {
    /// The aggregate of `v` (not empty); `maximize` says which end of the draws is the worst
    /// (read by `Cvar` alone).
    pub fn of(&self, v: &[f64], maximize: bool) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        match *self {
            Aggregate::Cvar(a) => {
                if !maximize {
                    s.reverse();
                }
                cvar(&s, a)
            }
            Aggregate::Mean => s.iter().sum::<f64>() / s.len() as f64,
            Aggregate::Max => s[s.len() - 1],
            Aggregate::Min => s[0],
            Aggregate::Quantile(q) => {
                let pos = q * (s.len() - 1) as f64;
                let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
                s[lo] + (s[hi] - s[lo]) * (pos - lo as f64)
            }
        }
    }
}

/// The CVaR at level `a` of `worst_first` (the draws sorted worst first): the mean of the
/// first `m = (1 - a) n` of them, the last one counted by its fraction of a draw.
fn cvar(worst_first: &[f64], a: f64) -> f64 {
    let n = worst_first.len() as f64;
    let mut m = (1.0 - a) * n;
    // (1 - 0.9) 20 is 1.9999999999999996: a share meant to be whole draws is whole draws.
    if (m - m.round()).abs() < 1e-9 * n {
        m = m.round();
    }
    let whole = m.ceil() as usize - 1;
    let sum: f64 = worst_first[..whole].iter().sum();
    (sum + (m - whole as f64) * worst_first[whole]) / m
}

/// A comparison of a constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Relation {
    /// `<=` (or `<`: the same for continuous metrics).
    AtMost,
    /// `>=` (or `>`).
    AtLeast,
}

/// One constraint `metric <= bound` or `metric >= bound`, which must hold on every draw.
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    /// A metric column.
    pub metric: &'static str,
    /// Its relation to the bound.
    pub relation: Relation,
    /// The bound, in the metric's unit.
    pub bound: f64,
    /// As written.
    pub text: String,
}

impl OptimizeSpec {
    /// How many of `draws` draws may break each constraint without counting:
    /// `floor((1 - chance) draws)`.
    pub fn forgiven(&self, draws: usize) -> usize {
        // (1 - 0.9) 10 is 0.9999999999999998: a share meant to be one draw is one draw.
        ((1.0 - self.chance) * draws as f64 + 1e-9).floor() as usize
    }
}

impl Constraint {
    /// How far `value` is on the wrong side of the bound (0 where it holds).
    pub fn violation(&self, value: f64) -> f64 {
        match self.relation {
            Relation::AtMost => (value - self.bound).max(0.0),
            Relation::AtLeast => (self.bound - value).max(0.0),
        }
    }
}

/// One objective: a metric column and its direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Objective {
    /// The metric column scored.
    pub metric: &'static str,
    /// Larger is better (`maximize`).
    pub maximize: bool,
}

impl Objective {
    /// `value` as the search minimises it: negated where larger is better.
    pub fn minimised(&self, value: f64) -> f64 {
        if self.maximize {
            -value
        } else {
            value
        }
    }
}

/// What `[optimize]` says.
#[derive(Clone, Debug, PartialEq)]
pub struct OptimizeSpec {
    /// The objectives, in order (one: a best per search; several: a Pareto front).
    pub objectives: Vec<Objective>,
    /// Constraints on metric columns.
    pub subject_to: Vec<Constraint>,
    /// How candidates are proposed.
    pub method: Method,
    /// Candidates per generation (CMA-ES: of its first run; restarts double it); `None`: the
    /// default of the dimension.
    pub population: Option<usize>,
    /// Generations of each search, if given.
    pub generations: Option<usize>,
    /// Evaluations of each search (candidates, each over its draws counted once), if given.
    pub budget: Option<usize>,
    /// Draws (plants and starts) every candidate is scored on.
    pub draws: usize,
    /// How the draws are folded.
    pub aggregate: Aggregate,
    /// The share of a candidate's draws on which each constraint must hold, in `(0, 1]`:
    /// the `floor((1 - chance) draws)` draws that break a constraint worst are not counted
    /// in its violation.
    pub chance: f64,
    /// The stream of the methods' draws and of the draws' seeds.
    pub seed: u64,
    /// CMA-ES's IPOP restarts at most.
    pub restarts: usize,
    /// A candidate to hold the best against on `--validate`'s held-out draws (the paper's
    /// gains, say): a value for every search key, by column name.
    pub reference: Vec<(String, f64)>,
    /// The corner a front's hypervolume is measured from, one value per objective in its
    /// unit; `None`: 1.1 times the first generation's nadir.
    pub reference_point: Option<Vec<f64>>,
}

fn err(file: &str, key: &str, msg: impl Into<String>) -> SpecError {
    SpecError {
        file: file.into(),
        key: format!("optimize.{key}"),
        row: None,
        msg: msg.into(),
    }
}

/// A metric column that holds numbers, by name.
fn metric(file: &str, key: &str, name: &str) -> Result<&'static str, SpecError> {
    crate::sweep::spec::numeric_metric(name).map_err(|m| err(file, key, m))
}

impl OptimizeSpec {
    /// Reads `[optimize]` of the sweep file `file`.
    pub fn parse(t: &toml::Table, file: &str) -> Result<OptimizeSpec, SpecError> {
        for k in t.keys() {
            if !KEYS.contains(&k.as_str()) {
                let near = crate::sweep::suggest::did_you_mean(k, KEYS.iter().copied());
                return Err(err(
                    file,
                    k,
                    format!("unknown key{near}; [optimize] takes {}", KEYS.join(", ")),
                ));
            }
        }
        let section = crate::sweep::section::Section {
            t,
            file,
            name: "optimize",
        };
        let text = |key: &str| section.text(key);
        let whole = |key: &str, min: i64| section.whole(key, min).map(|n| n.map(|n| n as usize));
        let objectives = objectives(t, file)?;
        let method = match text("method")? {
            None if objectives.len() > 1 => Method::Nsga2,
            None | Some("cmaes") => Method::Cmaes,
            Some("nsga2") => Method::Nsga2,
            Some("random") => Method::Random,
            Some("sobol") => Method::Sobol,
            Some(m) => {
                let near = crate::sweep::suggest::did_you_mean(m, METHODS.iter().copied());
                return Err(err(
                    file,
                    "method",
                    format!(
                        "unknown method \"{m}\"{near}; expected one of {}",
                        METHODS.join(", ")
                    ),
                ));
            }
        };
        if method == Method::Cmaes && objectives.len() > 1 {
            return Err(err(
                file,
                "method",
                format!(
                    "CMA-ES ranks by one objective and this search has {}; use method = \"nsga2\" \
                     (the default for several) for their Pareto front",
                    objectives.len()
                ),
            ));
        }
        let aggregate = match text("aggregate")?.unwrap_or("mean") {
            "mean" => Aggregate::Mean,
            "max" => Aggregate::Max,
            "min" => Aggregate::Min,
            a => {
                let level = |prefix: &str| a.strip_prefix(prefix).map(str::parse::<f64>);
                match (level("quantile:"), level("cvar:")) {
                    (Some(Ok(q)), _) if (0.0..=1.0).contains(&q) => Aggregate::Quantile(q),
                    (_, Some(Ok(l))) if (0.0..1.0).contains(&l) => Aggregate::Cvar(l),
                    _ => {
                        return Err(err(
                            file,
                            "aggregate",
                            format!(
                                "unknown aggregate \"{a}\"; expected mean, max, min, quantile:Q \
                                 with Q in [0, 1], or cvar:A with A in [0, 1) (cvar:0.9: the \
                                 mean of the worst 10 % of the draws)"
                            ),
                        ))
                    }
                }
            }
        };
        let chance = match t.get("chance") {
            None => 1.0,
            Some(v) => match v.as_float().or(v.as_integer().map(|i| i as f64)) {
                Some(c) if c > 0.0 && c <= 1.0 => c,
                _ => {
                    return Err(err(
                        file,
                        "chance",
                        format!(
                            "expected a share of draws in (0, 1], e.g. chance = 0.9 (each \
                             constraint holds on at least 90 % of a candidate's draws), got {v}"
                        ),
                    ))
                }
            },
        };
        let generations = whole("generations", 1)?;
        let budget = whole("budget", 1)?;
        if generations.is_none() && budget.is_none() {
            return Err(err(
                file,
                "generations",
                "a search needs a length: generations = N or budget = N evaluations (>= 1)",
            ));
        }
        if generations.is_some() && budget.is_some() {
            return Err(err(file, "budget", "give generations or budget, not both"));
        }
        let subject_to = match t.get("subject_to") {
            None => Vec::new(),
            Some(toml::Value::Array(items)) => items
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => constraint(file, s),
                    v => Err(err(
                        file,
                        "subject_to",
                        format!("expected strings like \"tau_peak <= 2.0\", got {v}"),
                    )),
                })
                .collect::<Result<_, _>>()?,
            Some(v) => {
                return Err(err(
                    file,
                    "subject_to",
                    format!("expected a list of strings like [\"tau_peak <= 2.0\"], got {v}"),
                ))
            }
        };
        let seed = match t.get("seed") {
            None => 0,
            Some(toml::Value::Integer(i)) if *i >= 0 => *i as u64,
            Some(v) => {
                return Err(err(
                    file,
                    "seed",
                    format!("expected a whole number >= 0, got {v}"),
                ))
            }
        };
        let mut reference = Vec::new();
        match t.get("reference") {
            None => {}
            Some(toml::Value::Table(r)) => flatten(file, "", r, &mut reference)?,
            Some(v) => {
                return Err(err(
                    file,
                    "reference",
                    format!(
                        "expected a table of search keys, e.g. reference = {{ \"control.kp\" = \
                         100.0, \"control.kd\" = 20.0 }}, got {v}"
                    ),
                ))
            }
        }
        let reference_point = match t.get("reference_point") {
            None => None,
            // One objective has a best, not a front whose hypervolume needs a corner.
            Some(_) if objectives.len() == 1 => {
                return Err(err(
                    file,
                    "reference_point",
                    format!(
                        "is the corner of a front's hypervolume, and this search has one \
                         objective ({}), so a best and no front; give several objectives or \
                         leave reference_point out",
                        objectives[0].metric
                    ),
                ))
            }
            Some(toml::Value::Array(a)) => {
                let v: Option<Vec<f64>> = a
                    .iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect();
                match v {
                    Some(v) if v.len() == objectives.len() && v.iter().all(|x| x.is_finite()) => {
                        Some(v)
                    }
                    _ => {
                        return Err(err(
                            file,
                            "reference_point",
                            format!(
                                "expected {} numbers, one per objective in its unit ({}), got {}",
                                objectives.len(),
                                objectives
                                    .iter()
                                    .map(|o| o.metric)
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                toml::Value::Array(a.clone())
                            ),
                        ))
                    }
                }
            }
            Some(v) => {
                return Err(err(
                    file,
                    "reference_point",
                    format!("expected a list of numbers, one per objective, got {v}"),
                ))
            }
        };
        Ok(OptimizeSpec {
            objectives,
            subject_to,
            method,
            population: whole("population", 2)?,
            generations,
            budget,
            draws: whole("draws", 1)?.unwrap_or(1),
            aggregate,
            chance,
            seed,
            restarts: whole("restarts", 0)?.unwrap_or(4),
            reference,
            reference_point,
        })
    }

    /// Candidates per generation: `population`, or the method's default over `dims`
    /// dimensions (CMA-ES's `4 + floor(3 ln n)`; NSGA-II's 40).
    pub fn population_of(&self, dims: usize) -> usize {
        self.population.unwrap_or(match self.method {
            Method::Nsga2 => 40,
            _ => super::cmaes::default_population(dims),
        })
    }

    /// Whether the search has several objectives (a front, not a best).
    pub fn several(&self) -> bool {
        self.objectives.len() > 1
    }
}

/// The objectives of `[optimize]`: `minimize` or `maximize` (a metric or a list of them), or
/// `objectives = [{ minimize = "M" }, { maximize = "N" }]`.
fn objectives(t: &toml::Table, file: &str) -> Result<Vec<Objective>, SpecError> {
    let names = |key: &str| -> Result<Option<Vec<String>>, SpecError> {
        let bad = |v: &toml::Value| {
            err(
                file,
                key,
                format!("expected a metric column or a list of them, e.g. [\"sync_iae\", \"tau_rms\"], got {v}"),
            )
        };
        match t.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(vec![s.clone()])),
            Some(v @ toml::Value::Array(a)) => a
                .iter()
                .map(|x| x.as_str().map(str::to_string).ok_or_else(|| bad(v)))
                .collect::<Result<Vec<_>, _>>()
                .and_then(|l| {
                    if l.is_empty() {
                        Err(bad(v))
                    } else {
                        Ok(Some(l))
                    }
                }),
            Some(v) => Err(bad(v)),
        }
    };
    let listed: Vec<(String, bool, &str)> =
        match (names("minimize")?, names("maximize")?, t.get("objectives")) {
            (Some(m), None, None) => m.into_iter().map(|n| (n, false, "minimize")).collect(),
            (None, Some(m), None) => m.into_iter().map(|n| (n, true, "maximize")).collect(),
            (None, None, Some(toml::Value::Array(items))) if !items.is_empty() => items
                .iter()
                .map(|item| {
                    let table = item.as_table().filter(|t| t.len() == 1);
                    match table.and_then(|t| t.iter().next()) {
                        Some((k, toml::Value::String(n))) if k == "minimize" || k == "maximize" => {
                            Ok((n.clone(), k == "maximize", "objectives"))
                        }
                        _ => Err(err(
                            file,
                            "objectives",
                            format!(
                                "expected tables like {{ minimize = \"sync_iae\" }} or {{ maximize \
                                 = \"...\" }}, got {item}"
                            ),
                        )),
                    }
                })
                .collect::<Result<_, _>>()?,
            (None, None, Some(v)) => {
                return Err(err(
                    file,
                    "objectives",
                    format!(
                        "expected a list like [{{ minimize = \"sync_iae\" }}, {{ maximize = \
                         \"...\" }}], got {v}"
                    ),
                ))
            }
            (None, None, None) => return Err(err(
                file,
                "minimize",
                "a search needs an objective: minimize = \"sync_iae\" (or maximize = ..., or a \
                     list of them), any numeric metric column",
            )),
            (_, Some(_), _) if t.contains_key("minimize") => {
                return Err(err(
                    file,
                    "maximize",
                    "give minimize or maximize, not both; to minimise some objectives and \
                     maximise others write objectives = [{ minimize = \"...\" }, { maximize = \
                     \"...\" }]",
                ))
            }
            _ => {
                return Err(err(
                    file,
                    "objectives",
                    "give objectives or minimize/maximize, not both",
                ))
            }
        };
    let mut out: Vec<Objective> = Vec::new();
    for (name, maximize, key) in listed {
        let metric = metric(file, key, &name)?;
        if out.iter().any(|o| o.metric == metric) {
            return Err(err(
                file,
                key,
                format!("{metric} is an objective twice; give each metric once"),
            ));
        }
        out.push(Objective { metric, maximize });
    }
    Ok(out)
}

/// The numbers of `t` by dotted name (`{ "control.kp" = 100.0 }` or `{ control = { kp = 100.0 } }`).
fn flatten(
    file: &str,
    prefix: &str,
    t: &toml::Table,
    out: &mut Vec<(String, f64)>,
) -> Result<(), SpecError> {
    for (k, v) in t {
        let name = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(file, &name, inner, out)?,
            toml::Value::Float(x) => out.push((name, *x)),
            toml::Value::Integer(i) => out.push((name, *i as f64)),
            v => {
                return Err(err(
                    file,
                    "reference",
                    format!("{name}: expected a number, got {v}"),
                ))
            }
        }
    }
    Ok(())
}

/// `"metric <= bound"` (or `>=`, `<`, `>`).
fn constraint(file: &str, s: &str) -> Result<Constraint, SpecError> {
    let bad = || {
        err(
            file,
            "subject_to",
            format!(
                "cannot read \"{s}\"; expected \"METRIC <= NUMBER\" or \"METRIC >= NUMBER\", \
                 e.g. \"tau_peak <= 2.0\""
            ),
        )
    };
    // A comparison written the other way round, or as an equality, is a slip of the operator,
    // not of the metric's name.
    for (slip, meant) in [
        ("=<", "<="),
        ("=>", ">="),
        ("==", "<= or >="),
        ("!=", "<= or >="),
    ] {
        if s.contains(slip) {
            return Err(err(
                file,
                "subject_to",
                format!(
                    "\"{s}\": the comparison operator `{slip}` is not one; write `{meant}`, e.g. \
                     \"tau_peak <= 2.0\""
                ),
            ));
        }
    }
    let (op, relation) = [
        ("<=", Relation::AtMost),
        (">=", Relation::AtLeast),
        ("<", Relation::AtMost),
        (">", Relation::AtLeast),
    ]
    .into_iter()
    .find(|(op, _)| s.contains(op))
    .ok_or_else(bad)?;
    let (lhs, rhs) = s.split_once(op).ok_or_else(bad)?;
    let bound: f64 = rhs.trim().parse().map_err(|_| bad())?;
    if !bound.is_finite() {
        return Err(bad());
    }
    Ok(Constraint {
        metric: metric(file, "subject_to", lhs.trim())?,
        relation,
        bound,
        text: s.trim().to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<OptimizeSpec, String> {
        let t: toml::Table = toml::from_str(text).unwrap();
        OptimizeSpec::parse(&t, "s.toml").map_err(|e| e.to_string())
    }

    #[test]
    fn a_full_table_reads_back() {
        let s = parse(
            "maximize = \"tau_rms\"\nsubject_to = [\"tau_peak <= 2.0\", \"sync_err_final > 1e-3\"]\n\
             method = \"sobol\"\npopulation = 12\nbudget = 100\ndraws = 4\n\
             aggregate = \"quantile:0.9\"\nseed = 3\nrestarts = 0\n",
        )
        .unwrap();
        assert_eq!(
            s.objectives,
            [Objective {
                metric: "tau_rms",
                maximize: true
            }]
        );
        assert_eq!(s.subject_to[0].relation, Relation::AtMost);
        assert_eq!(s.subject_to[1].bound, 1e-3);
        assert_eq!(s.subject_to[1].relation, Relation::AtLeast);
        assert_eq!(
            (s.population, s.budget, s.draws, s.seed),
            (Some(12), Some(100), 4, 3)
        );
        assert_eq!(s.aggregate, Aggregate::Quantile(0.9));
    }

    #[test]
    fn several_objectives_read_back_and_pick_nsga2() {
        let s = parse("minimize = [\"sync_iae\", \"tau_rms\"]\ngenerations = 3\n").unwrap();
        assert_eq!(s.method, Method::Nsga2);
        assert_eq!(s.population_of(3), 40);
        assert!(s.several());
        let s = parse(
            "objectives = [{ minimize = \"sync_iae\" }, { maximize = \"tau_rms\" }]\n\
             generations = 3\nreference_point = [0.1, 0.0]\n",
        )
        .unwrap();
        assert_eq!(
            s.objectives
                .iter()
                .map(|o| (o.metric, o.maximize))
                .collect::<Vec<_>>(),
            [("sync_iae", false), ("tau_rms", true)]
        );
        assert_eq!(s.reference_point, Some(vec![0.1, 0.0]));
        assert_eq!(
            parse("minimize = \"sync_iae\"\ngenerations = 3\n")
                .unwrap()
                .method,
            Method::Cmaes
        );
        for (text, parts) in [
            (
                "minimize = [\"sync_iae\", \"tau_rms\"]\nmethod = \"cmaes\"\ngenerations = 3\n",
                &["optimize.method", "nsga2"][..],
            ),
            (
                "minimize = [\"sync_iae\", \"sync_iae\"]\ngenerations = 3\n",
                &["optimize.minimize", "twice"],
            ),
            (
                "minimize = \"sync_iae\"\nmaximize = \"tau_rms\"\ngenerations = 3\n",
                &["optimize.maximize", "objectives = ["],
            ),
            (
                "objectives = [{ lower = \"sync_iae\" }]\ngenerations = 3\n",
                &["optimize.objectives", "minimize"],
            ),
            (
                "minimize = [\"sync_iae\", \"tau_rms\"]\ngenerations = 3\nreference_point = [1.0]\n",
                &["optimize.reference_point", "2 numbers", "sync_iae, tau_rms"],
            ),
            (
                "minimize = []\ngenerations = 3\n",
                &["optimize.minimize", "list"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 3\nreference_point = [1.0]\n",
                &["optimize.reference_point", "one objective (sync_iae)", "no front"],
            ),
        ] {
            let e = parse(text).expect_err(text);
            for p in parts {
                assert!(e.contains(p), "{text:?}: {e:?} lacks {p:?}");
            }
        }
    }

    #[test]
    fn aggregates() {
        let v = [3.0, 1.0, 2.0, 10.0];
        assert_eq!(Aggregate::Mean.of(&v, false), 4.0);
        assert_eq!(Aggregate::Max.of(&v, false), 10.0);
        assert_eq!(Aggregate::Min.of(&v, false), 1.0);
        assert_eq!(Aggregate::Quantile(0.5).of(&v, false), 2.5);
        assert_eq!(Aggregate::Quantile(1.0).of(&v, false), 10.0);
    }

    #[test]
    fn cvar_is_the_mean_of_the_worst_share_hand_computed() {
        let v = [3.0, 1.0, 2.0, 10.0];
        // Minimising, the worst draws are the largest.
        assert_eq!(Aggregate::Cvar(0.0).of(&v, false), 4.0);
        assert_eq!(Aggregate::Cvar(0.5).of(&v, false), (10.0 + 3.0) / 2.0);
        assert_eq!(Aggregate::Cvar(0.75).of(&v, false), 10.0);
        assert_eq!(Aggregate::Cvar(0.9).of(&v, false), 10.0);
        // 1.6 draws: all of the worst and 0.6 of the next.
        assert!((Aggregate::Cvar(0.6).of(&v, false) - (10.0 + 0.6 * 3.0) / 1.6).abs() < 1e-15);
        // Maximising, the smallest.
        assert_eq!(Aggregate::Cvar(0.5).of(&v, true), (1.0 + 2.0) / 2.0);
        // 20 draws at 0.9: exactly the worst two, though (1 - 0.9) 20 is not 2 in binary.
        let w: Vec<f64> = (1..=20).map(f64::from).collect();
        assert_eq!(Aggregate::Cvar(0.9).of(&w, false), 19.5);
        // The other aggregates do not read the direction.
        assert_eq!(Aggregate::Quantile(0.5).of(&v, true), 2.5);
    }

    #[test]
    fn cvar_equals_rockafellar_and_uryasevs_minimum() {
        // CVaR_a = min_c c + sum (x - c)+ / ((1 - a) n), the minimum at a draw (the VaR):
        // a formula of its own, held against the sorted sum on random draws.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..200 {
            let n = 1 + case % 37;
            let x: Vec<f64> = (0..n).map(|_| next() * 10.0 - 3.0).collect();
            let a = (next() * 0.99).min(0.989);
            let m = (1.0 - a) * n as f64;
            let ru = x
                .iter()
                .map(|&c| c + x.iter().map(|&v| (v - c).max(0.0)).sum::<f64>() / m)
                .fold(f64::INFINITY, f64::min);
            let ours = Aggregate::Cvar(a).of(&x, false);
            assert!(
                (ours - ru).abs() <= 1e-12 * ru.abs().max(1.0),
                "{x:?} a={a}: {ours} vs {ru}"
            );
            // Maximising is minimising the negated draws.
            let neg: Vec<f64> = x.iter().map(|v| -v).collect();
            let low = Aggregate::Cvar(a).of(&x, true);
            assert!((low + Aggregate::Cvar(a).of(&neg, false)).abs() <= 1e-12 * ru.abs().max(1.0));
        }
    }

    #[test]
    fn chance_forgives_the_share_of_draws_it_names() {
        let with =
            |c: &str| parse(&format!("minimize = \"sync_iae\"\ngenerations = 1\n{c}")).unwrap();
        assert_eq!(with("").chance, 1.0);
        for (chance, draws, forgiven) in [
            ("1.0", 16, 0),
            ("0.9", 10, 1),
            ("0.9", 16, 1),
            ("0.9", 20, 2),
            ("0.9", 9, 0),
            ("0.5", 3, 1),
            ("0.25", 4, 3),
        ] {
            let s = with(&format!("chance = {chance}\n"));
            assert_eq!(s.forgiven(draws), forgiven, "chance {chance} of {draws}");
        }
        for bad in ["0", "1.5", "-0.1", "\"most\""] {
            let e = parse(&format!(
                "minimize = \"sync_iae\"\ngenerations = 1\nchance = {bad}\n"
            ))
            .expect_err(bad);
            assert!(e.contains("optimize.chance") && e.contains("(0, 1]"), "{e}");
        }
        let e = parse("minimize = \"sync_iae\"\ngenerations = 1\naggregate = \"cvar:1\"\n")
            .unwrap_err();
        assert!(e.contains("cvar:A with A in [0, 1)"), "{e}");
        assert_eq!(
            parse("minimize = \"sync_iae\"\ngenerations = 1\naggregate = \"cvar:0.9\"\n")
                .unwrap()
                .aggregate,
            Aggregate::Cvar(0.9)
        );
    }

    #[test]
    fn bad_tables_name_the_key() {
        for (text, parts) in [
            ("generations = 3\n", &["optimize.minimize", "objective"][..]),
            (
                "minimize = \"sync_iea\"\ngenerations = 3\n",
                &["optimize.minimize", "sync_iea", "sync_iae"],
            ),
            (
                "minimize = \"status\"\ngenerations = 3\n",
                &["unknown metric \"status\""],
            ),
            (
                "minimize = \"sync_iae\"\nmaximize = \"tau_rms\"\ngenerations = 3\n",
                &["not both"],
            ),
            (
                "minimize = \"sync_iae\"\n",
                &["optimize.generations", "budget"],
            ),
            (
                "minimize = \"sync_iae\"\nbudget = 0\n",
                &["optimize.budget", ">= 1"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\nbudget = 9\n",
                &["not both"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\nsubject_to = [\"tau_peak = 2\"]\n",
                &["optimize.subject_to", "tau_peak = 2", "<="],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\nsubject_to = [\"tau_pk <= 2\"]\n",
                &["tau_pk", "tau_peak"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\nmethod = \"nelder\"\n",
                &["optimize.method", "cmaes"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\naggregate = \"quantile:2\"\n",
                &["optimize.aggregate"],
            ),
            (
                "minimize = \"sync_iae\"\ngenerations = 2\npopsize = 3\n",
                &["optimize.popsize", "unknown key", "population"],
            ),
        ] {
            let e = parse(text).expect_err(text);
            for p in parts {
                assert!(e.contains(p), "{text:?}: {e:?} lacks {p:?}");
            }
        }
    }
}
