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

/// The column a validation file (`syncsweep optimize --validate`) has after
/// [`SEARCH_COLUMNS`]: whose rows it are, the search's `best` or the `reference`.
pub(crate) const VALIDATION_COLUMNS: [(&str, ColumnType); 1] = [("opt.role", ColumnType::Name)];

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
        .find(|(n, _)| *n == name)
    {
        return Some(*ty);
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

/// The columns of a search's evaluations file: `sweep`'s, with [`SEARCH_COLUMNS`] between
/// the parameters and the metrics.
pub fn search_schema(sweep: &Sweep) -> Vec<Column> {
    let mut cols = sweep_schema(sweep);
    let at = cols.len() - METRIC_COLUMNS.len();
    cols.splice(
        at..at,
        SEARCH_COLUMNS.iter().map(|(name, ty)| Column {
            name: (*name).into(),
            ty: *ty,
        }),
    );
    cols
}

/// The columns of a search's validation file: [`search_schema`]'s, with
/// [`VALIDATION_COLUMNS`] before the metrics.
pub fn validation_schema(sweep: &Sweep) -> Vec<Column> {
    let mut cols = search_schema(sweep);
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
