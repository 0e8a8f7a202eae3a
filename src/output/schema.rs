//! The type of every results column, from the key catalogue and [`METRIC_COLUMNS`], never
//! from the cells: a column has the same type in every file of a sweep (a `sync_time` column
//! where no row settles is still a column of floats, all null), in CSV read back, in Parquet
//! and in the Python package's Arrow tables.

use crate::physics::metrics::{CellKind, METRIC_COLUMNS};
use crate::sweep::spec::{lookup, Kind};
use crate::sweep::Sweep;

/// What one results column holds. Every column may hold nulls (an unset parameter, a settle
/// time that never came).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// 64-bit signed integers (`row`, whole-number keys, `steps`).
    Int64,
    /// 64-bit floats (real keys, every metric but `steps` and `status`).
    Float64,
    /// Flags.
    Bool,
    /// A name from a short list (laws, topologies, `status`): dictionary-encoded strings.
    Name,
    /// Free text (a matrix written as a TOML array of arrays).
    Text,
}

impl ColumnType {
    /// The type of a parameter of catalogue kind `kind`.
    pub fn of_kind(kind: &Kind) -> ColumnType {
        match kind {
            Kind::Real(_) => ColumnType::Float64,
            Kind::Int(..) => ColumnType::Int64,
            Kind::Choice(_) => ColumnType::Name,
            Kind::Flag => ColumnType::Bool,
            Kind::Matrix => ColumnType::Text,
        }
    }

    /// The type of a metric column whose cells are of kind `kind`.
    pub(crate) fn of_cell(kind: CellKind) -> ColumnType {
        match kind {
            CellKind::Value | CellKind::Time => ColumnType::Float64,
            CellKind::Count => ColumnType::Int64,
            CellKind::Name => ColumnType::Name,
        }
    }

    /// The name the Python package and the docs use (`int64`, `float64`, `bool`,
    /// `dictionary`, `string`).
    pub fn name(self) -> &'static str {
        match self {
            ColumnType::Int64 => "int64",
            ColumnType::Float64 => "float64",
            ColumnType::Bool => "bool",
            ColumnType::Name => "dictionary",
            ColumnType::Text => "string",
        }
    }
}

/// One column of a results file: its name (the CSV header) and type.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Column {
    /// The header name (`row`, `control.kp`, `sync_time`).
    pub name: String,
    /// What it holds.
    pub ty: ColumnType,
}

/// The name of the replicate column that sweeps with `replicates > 1` write.
pub(crate) const REPLICATE: &str = "sweep.replicate";

/// The columns a search's evaluations file (`syncsweep optimize`) has between the parameters
/// and the metrics: which search (grid point, 0-based), generation, candidate and draw the row
/// is, the candidate's objective (the aggregate over its draws, in the metric's unit; empty
/// where a draw has none), its total constraint violation and whether it is feasible.
pub(crate) const SEARCH_COLUMNS: [(&str, ColumnType); 7] = [
    ("opt.search", ColumnType::Int64),
    ("opt.generation", ColumnType::Int64),
    ("opt.candidate", ColumnType::Int64),
    ("opt.draw", ColumnType::Int64),
    ("opt.objective", ColumnType::Float64),
    ("opt.violation", ColumnType::Float64),
    ("opt.feasible", ColumnType::Bool),
];

/// The columns of an evaluations file of several objectives in place of `opt.objective`: one
/// per objective, its aggregate in the metric's unit, named by its direction so that the file
/// says how it ranks: `opt.minimize.METRIC` or `opt.maximize.METRIC`.
pub(crate) const OBJECTIVE_PREFIXES: [(&str, bool); 2] =
    [("opt.minimize.", false), ("opt.maximize.", true)];

/// The column of an objective of a search of several: `opt.minimize.METRIC` or
/// `opt.maximize.METRIC`.
pub fn objective_column(metric: &str, maximize: bool) -> String {
    let (prefix, _) = OBJECTIVE_PREFIXES[maximize as usize];
    format!("{prefix}{metric}")
}

/// The metric and direction of an objective column of a search of several; `None` for any
/// other column.
pub fn objective_of_column(name: &str) -> Option<(&str, bool)> {
    OBJECTIVE_PREFIXES.iter().find_map(|(prefix, max)| {
        let m = name.strip_prefix(prefix)?;
        METRIC_COLUMNS
            .iter()
            .any(|c| c.name == m)
            .then_some((m, *max))
    })
}

/// The columns an evaluations file of several objectives has after `opt.feasible`: the
/// candidate's front among its generation's candidates (0 first) and its crowding distance
/// within that front.
pub(crate) const FRONT_COLUMNS: [(&str, ColumnType); 2] = [
    ("opt.rank", ColumnType::Int64),
    ("opt.crowding", ColumnType::Float64),
];

/// The search columns of a search of `objectives` (metric, maximised): [`SEARCH_COLUMNS`] for
/// one; for several, `opt.objective` split into one column per objective and, `fronts`,
/// [`FRONT_COLUMNS`] after `opt.feasible` (a validation file has none).
pub fn search_columns(objectives: &[(&str, bool)], fronts: bool) -> Vec<(String, ColumnType)> {
    let mut out: Vec<(String, ColumnType)> = Vec::new();
    for (name, ty) in SEARCH_COLUMNS {
        if name == "opt.objective" && objectives.len() > 1 {
            for (m, max) in objectives {
                out.push((objective_column(m, *max), ColumnType::Float64));
            }
        } else {
            out.push((name.to_string(), ty));
        }
    }
    if objectives.len() > 1 && fronts {
        out.extend(FRONT_COLUMNS.iter().map(|(n, t)| (n.to_string(), *t)));
    }
    out
}

/// The column a front file (`syncsweep optimize --front`) has last: whether the candidate is
/// its search's knee.
pub(crate) const KNEE_COLUMN: (&str, ColumnType) = ("opt.knee", ColumnType::Bool);

/// The columns of a front file: `opt.search`, the grid's axes and the search keys (`params`,
/// columns of `sweep`), `opt.generation`, `opt.candidate`, each objective's aggregate
/// (`opt.minimize.METRIC` / `opt.maximize.METRIC`) and [`KNEE_COLUMN`].
pub fn front_schema(sweep: &Sweep, params: &[usize], objectives: &[(&str, bool)]) -> Vec<Column> {
    let col = |name: &str, ty: ColumnType| Column {
        name: name.to_string(),
        ty,
    };
    let mut cols = vec![col("opt.search", ColumnType::Int64)];
    cols.extend(params.iter().map(|&i| {
        let p = &sweep.params[i];
        col(&p.def.name, ColumnType::of_kind(&p.def.kind))
    }));
    cols.push(col("opt.generation", ColumnType::Int64));
    cols.push(col("opt.candidate", ColumnType::Int64));
    cols.extend(
        objectives
            .iter()
            .map(|(m, max)| col(&objective_column(m, *max), ColumnType::Float64)),
    );
    cols.push(col(KNEE_COLUMN.0, KNEE_COLUMN.1));
    cols
}

/// The column a validation file (`syncsweep optimize --validate`) has after
/// [`SEARCH_COLUMNS`]: whose rows it are, the search's `best` or the `reference`.
pub(crate) const VALIDATION_COLUMNS: [(&str, ColumnType); 1] = [("opt.role", ColumnType::Name)];

/// The columns an indices file (`syncsweep sensitivity --indices`) has after its grid
/// point's: which metric and factor (and second factor, for a pair's index) each row is of,
/// how many base samples or trajectories it is over, then the estimator's indices (Sobol':
/// dimensionless shares of the metric's variance; Morris: the metric's unit per unit of the
/// factor's normalised range) and their intervals' half-widths.
pub const INDEX_COLUMNS: [(&str, ColumnType); 16] = [
    ("metric", ColumnType::Name),
    ("parameter", ColumnType::Name),
    ("parameter_2", ColumnType::Name),
    ("base_samples", ColumnType::Int64),
    ("trajectories", ColumnType::Int64),
    ("S1", ColumnType::Float64),
    ("S1_conf", ColumnType::Float64),
    ("ST", ColumnType::Float64),
    ("ST_conf", ColumnType::Float64),
    ("S2", ColumnType::Float64),
    ("S2_conf", ColumnType::Float64),
    ("mu", ColumnType::Float64),
    ("mu_star", ColumnType::Float64),
    ("sigma", ColumnType::Float64),
    ("mu_star_conf", ColumnType::Float64),
    ("level", ColumnType::Float64),
];

/// Whether a file's columns are an indices file's (`syncsweep sensitivity --indices`).
pub fn is_indices(header: &[String]) -> bool {
    let has = |n: &str| header.iter().any(|h| h == n);
    has("metric") && has("parameter") && (has("ST") || has("mu_star"))
}

/// The type of the column named `name` of any results file: `row`, a catalogue key, the
/// replicate, or a metric; `None` for a name that is none of these (a file of another
/// version).
pub fn column_type(name: &str) -> Option<ColumnType> {
    if name == "row" || name == REPLICATE {
        return Some(ColumnType::Int64);
    }
    if let Some(c) = METRIC_COLUMNS.iter().find(|c| c.name == name) {
        return Some(ColumnType::of_cell(c.kind));
    }
    if let Some((_, ty)) = SEARCH_COLUMNS
        .iter()
        .chain(&VALIDATION_COLUMNS)
        .chain(&FRONT_COLUMNS)
        .chain(std::iter::once(&KNEE_COLUMN))
        .chain(&INDEX_COLUMNS)
        .find(|(n, _)| *n == name)
    {
        return Some(*ty);
    }
    if objective_of_column(name).is_some() {
        return Some(ColumnType::Float64);
    }
    lookup(name).map(|d| ColumnType::of_kind(&d.kind))
}

/// The columns of `sweep`'s results, in file order: `row`, the parameters (the replicate
/// last, if any), the metrics.
pub fn sweep_schema(sweep: &Sweep) -> Vec<Column> {
    let mut cols = vec![Column {
        name: "row".into(),
        ty: ColumnType::Int64,
    }];
    cols.extend(sweep.params.iter().map(|p| Column {
        name: p.def.name.clone(),
        ty: ColumnType::of_kind(&p.def.kind),
    }));
    if sweep.columns().len() > sweep.params.len() {
        cols.push(Column {
            name: REPLICATE.into(),
            ty: ColumnType::Int64,
        });
    }
    cols.extend(METRIC_COLUMNS.iter().map(|c| Column {
        name: c.name.into(),
        ty: ColumnType::of_cell(c.kind),
    }));
    cols
}

/// The columns of a search's evaluations file: `sweep`'s, with [`search_columns`] of its
/// `objectives` between the parameters and the metrics.
pub fn search_schema(sweep: &Sweep, objectives: &[(&str, bool)]) -> Vec<Column> {
    let mut cols = sweep_schema(sweep);
    let at = cols.len() - METRIC_COLUMNS.len();
    cols.splice(
        at..at,
        search_columns(objectives, true)
            .into_iter()
            .map(|(name, ty)| Column { name, ty }),
    );
    cols
}

/// The columns of a search's validation file: `sweep`'s, with [`search_columns`] of its
/// `objectives` (no front columns: a held-out row has no generation to rank in) and
/// [`VALIDATION_COLUMNS`] before the metrics.
pub fn validation_schema(sweep: &Sweep, objectives: &[(&str, bool)]) -> Vec<Column> {
    let mut cols = sweep_schema(sweep);
    let at = cols.len() - METRIC_COLUMNS.len();
    cols.splice(
        at..at,
        search_columns(objectives, false)
            .into_iter()
            .map(|(name, ty)| Column { name, ty }),
    );
    let at = cols.len() - METRIC_COLUMNS.len();
    cols.splice(
        at..at,
        VALIDATION_COLUMNS.iter().map(|(name, ty)| Column {
            name: (*name).into(),
            ty: *ty,
        }),
    );
    cols
}

/// The columns of a file whose header is `header`, typed by name ([`column_type`]); a name
/// the catalogue does not know is read as text.
pub(crate) fn header_schema(header: &[String]) -> Vec<Column> {
    header
        .iter()
        .map(|h| Column {
            name: h.clone(),
            ty: column_type(h).unwrap_or(ColumnType::Text),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sweeps_columns_have_the_types_their_names_give() {
        let text = "[network]\nrobots = 3\ntopology = [\"ring\", \"complete\"]\n[sweep]\nreplicates = 2\n[initial]\nkind = \"random\"\n";
        let sweep = Sweep::from_toml_str(text, "t.toml").unwrap();
        let schema = sweep_schema(&sweep);
        let mut header = vec!["row".to_string()];
        header.extend(sweep.columns());
        header.extend(METRIC_COLUMNS.iter().map(|c| c.name.to_string()));
        assert_eq!(
            schema.iter().map(|c| &c.name).collect::<Vec<_>>(),
            header.iter().collect::<Vec<_>>()
        );
        assert_eq!(header_schema(&header), schema);
        let ty = |n: &str| schema.iter().find(|c| c.name == n).unwrap().ty;
        assert_eq!(ty("network.topology"), ColumnType::Name);
        assert_eq!(ty("initial.seed"), ColumnType::Int64);
        assert_eq!(ty(REPLICATE), ColumnType::Int64);
        assert_eq!(ty("sync_time"), ColumnType::Float64);
        assert_eq!(ty("steps"), ColumnType::Int64);
        assert_eq!(ty("status"), ColumnType::Name);
        assert_eq!(column_type("robot_gains2.kp"), Some(ColumnType::Float64));
        assert_eq!(
            column_type("robot_plant3.tau_max"),
            Some(ColumnType::Float64)
        );
        // Each metric column's cells are of the kind it declares, on rows that settle and
        // rows that do not.
        for row in 0..sweep.rows() {
            let net = sweep.network(row).unwrap();
            let m = crate::engine::cpu::simulate(&net);
            for c in &METRIC_COLUMNS {
                assert_eq!((c.cell)(&m, &net).kind(), c.kind, "{}", c.name);
            }
        }
        assert_eq!(column_type("no_such_column"), None);
    }
}
