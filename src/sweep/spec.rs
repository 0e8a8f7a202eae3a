//! The sweep file (TOML): every parameter, its default, what it accepts, and how a value, a
//! list or a range of values is written. See `docs/SWEEPS.md` for the user's view.

use super::value::Value;
use std::borrow::Cow;
use std::f64::consts::PI;
use std::fmt;

/// What a parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number within a bound.
    Real(Bound),
    /// A whole number in `[min, max]`.
    Int(i64, i64),
    /// One of a set of names.
    Choice(&'static [&'static str]),
    /// `true` or `false`.
    Flag,
    /// An array of arrays of numbers (not sweepable).
    Matrix,
}

impl Kind {
    /// What a parameter of this kind accepts, as messages and the docs say it.
    pub fn expected(&self) -> String {
        match self {
            Kind::Real(Bound::Any) => "a finite number".into(),
            Kind::Real(Bound::NonNeg) => "a number >= 0".into(),
            Kind::Real(Bound::Pos) => "a number > 0".into(),
            Kind::Real(Bound::Unit) => "a number in [0, 1]".into(),
            Kind::Int(lo, hi) => format!("a whole number in [{lo}, {hi}]"),
            Kind::Choice(names) => format!("one of {}", names.join(", ")),
            Kind::Flag => "true or false".into(),
            Kind::Matrix => "an array of arrays of numbers".into(),
        }
    }
}

/// The admissible range of a real parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Any finite number.
    Any,
    /// `>= 0` (may be `inf` where said).
    NonNeg,
    /// `> 0`.
    Pos,
    /// In `[0, 1]`.
    Unit,
}

/// One entry of the parameter catalogue.
#[derive(Clone, Debug)]
pub struct ParamDef {
    /// Dotted name: `section.key` (the CSV column; `[section] key = ...` in the file).
    pub name: String,
    /// What it accepts.
    pub kind: Kind,
    /// Its value when the file does not give one.
    pub default: Value,
    /// Unit of its values, as axes and tables write it (`1/s^2`, `N m`; `1` for a ratio; empty
    /// for names, choices, flags, indices and seeds).
    pub unit: &'static str,
    /// Meaning, for the docs and error messages.
    pub doc: &'static str,
}

/// `name (unit)`, or `name` for an empty unit.
fn with_unit(name: &str, unit: &str) -> String {
    // A ratio's "1" says nothing on an axis.
    if unit.is_empty() || unit == "1" {
        name.to_string()
    } else {
        format!("{name} ({unit})")
    }
}

/// The unit of a results column: a catalogue key's or a metric's (`METRIC_COLUMNS`); `None`
/// for any other column (`row`, `status`, `sweep.replicate`, ...) or a unitless one.
pub(crate) fn column_unit(column: &str) -> Option<&'static str> {
    let unit = match crate::physics::metrics::METRIC_COLUMNS
        .iter()
        .find(|c| c.name == column)
    {
        Some(c) => c.unit,
        None => lookup(column)?.unit,
    };
    (!unit.is_empty()).then_some(unit)
}

/// A results column's name with its unit, as figure axes and colour bars label it:
/// `sync_time (s)`, `control.kp (1/s^2)`; the bare name where there is none.
pub(crate) fn column_label(column: &str) -> String {
    with_unit(column, column_unit(column).unwrap_or(""))
}

/// The metric columns that hold numbers (values and times, not counts or names): what an
/// objective, a constraint or a sensitivity analysis can read.
pub fn numeric_metrics() -> Vec<&'static str> {
    crate::physics::metrics::METRIC_COLUMNS
        .iter()
        .filter(|c| {
            matches!(
                c.kind,
                crate::physics::metrics::CellKind::Value | crate::physics::metrics::CellKind::Time
            )
        })
        .map(|c| c.name)
        .collect()
}

/// The numeric metric column `name`, or what to say of a name that is none (with the one
/// it most likely meant).
pub(crate) fn numeric_metric(name: &str) -> Result<&'static str, String> {
    let numeric = numeric_metrics();
    numeric
        .iter()
        .find(|&&c| c == name)
        .copied()
        .ok_or_else(|| {
            let near = super::suggest::did_you_mean(name, numeric.iter().copied());
            format!(
                "unknown metric \"{name}\"{near}; expected one of {}",
                numeric.join(", ")
            )
        })
}

/// Names of the control laws.
pub(crate) const LAWS: &[&str] = &crate::model::Law::NAMES;
/// Names of the path shapes.
pub(crate) const SHAPES: &[&str] = &crate::model::path::Shape::NAMES;
/// Names of the coupling schemes.
pub const SCHEMES: &[&str] = &["none", "laplacian", "cascade"];
/// Names of the topologies.
pub(crate) const TOPOLOGIES: &[&str] = &crate::model::network::Topology::NAMES;
/// Names of the integrators.
pub(crate) const METHODS: &[&str] = &crate::model::Method::NAMES;
/// Kinds of initial conditions.
pub(crate) const INITIAL_KINDS: &[&str] = &["paper", "random", "explicit"];
/// What a random start's default stream follows.
pub(crate) const SEED_BY: &[&str] = &["row", "replicate"];
/// Where a row's `plant.seed` comes from: as given (`fixed`), or drawn from `sweep.seed` per
/// replicate or per row.
pub(crate) const PLANT_SEED_BY: &[&str] = &["fixed", "replicate", "row"];
/// Modes of the plant (MODEL.md 9).
pub(crate) const PLANT_MODES: &[&str] = &["auto", "plant", "exact"];
/// Sampling designs.
pub(crate) const DESIGNS: &[&str] = &["grid", "random", "lhs", "sobol"];

/// A key of `[sweep]`: the keys that shape a sweep rather than its networks (no column).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SweepKey {
    /// The key.
    pub name: &'static str,
    /// Its default, as the docs write it.
    pub default: &'static str,
    /// What it accepts.
    pub accepts: &'static str,
    /// What it does.
    pub doc: &'static str,
}

/// The keys of `[sweep]`.
pub(crate) const SWEEP_KEYS: [SweepKey; 6] = [
    SweepKey {
        name: "name",
        default: "(the file's stem)",
        accepts: "a string",
        doc: "the sweep's name in its outputs' identity lines",
    },
    SweepKey {
        name: "seed",
        default: "1",
        accepts: "a whole number >= 0",
        doc: "the stream of the sampling designs and of random starts",
    },
    SweepKey {
        name: "design",
        default: "\"grid\"",
        accepts: "one of grid, random, lhs, sobol",
        doc: "how ranges without steps are filled (grid: none allowed)",
    },
    SweepKey {
        name: "samples",
        default: "(none)",
        accepts: "a whole number >= 1",
        doc: "points of a sampling design",
    },
    SweepKey {
        name: "replicates",
        default: "1",
        accepts: "a whole number >= 1",
        doc: "rows per point, each with its own random start (column sweep.replicate)",
    },
    SweepKey {
        name: "zip",
        default: "[]",
        accepts: "a list of lists of keys",
        doc: "lists of equal length that move together as one grid axis",
    },
];

fn def(name: &str, kind: Kind, default: Value, unit: &'static str, doc: &'static str) -> ParamDef {
    ParamDef {
        name: name.to_string(),
        kind,
        default,
        unit,
        doc,
    }
}

/// A sweep-file key. Keys are made only by the catalogue below (constants for the fixed keys,
/// constructors for those of the `k`-th `[[table]]`), so that looking up a key that does not
/// exist is a compile error, not a panic on a sweep's first row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Key {
    /// For a key of a `[[table]]`: the table and its 1-based index.
    table: Option<(&'static str, usize)>,
    /// The dotted name; for a key of a `[[table]]`, the part after the dot.
    field: &'static str,
    /// A fixed key's place in [`Key::ALL`], so that a row's value of it is found without
    /// hashing its name (rows are built by the million); `u16::MAX` for a table's key.
    ordinal: u16,
}

impl Key {
    /// A fixed key's place in [`Key::ALL`]; `None` for a key of a `[[table]]`.
    pub fn ordinal(&self) -> Option<usize> {
        (self.ordinal != u16::MAX).then_some(self.ordinal as usize)
    }

    /// The dotted name: the CSV column, and the key that messages name.
    pub fn name(&self) -> Cow<'static, str> {
        match self.table {
            None => Cow::Borrowed(self.field),
            Some((table, k)) => Cow::Owned(format!("{table}{k}.{}", self.field)),
        }
    }
}

/// Writes, from one table of keys, both the typed keys ([`Key`]) and the catalogue entries
/// ([`ParamDef`]), so that the keys the code looks up and the keys a file may give cannot
/// drift apart.
macro_rules! catalogue {
    (
        fixed {
            $( $key:ident = $name:literal, $kind:expr, $default:expr, $unit:literal, $doc:literal; )*
        }
        $(
            $(#[$meta:meta])*
            table $table:literal => $defs:ident, $keys:ident {
                $( $tkey:ident = $field:literal, $tkind:expr, $tdefault:expr, $tunit:literal, $tdoc:literal; )*
            }
        )*
    ) => {
        /// The fixed keys, numbered in catalogue order.
        #[allow(non_camel_case_types, clippy::upper_case_acronyms, dead_code)]
        enum Ordinal { $($key),* }

        impl Key {
            $(
                #[doc = concat!("`", $name, "`: ", $doc, ".")]
                pub const $key: Key = Key { table: None, field: $name, ordinal: Ordinal::$key as u16 };
            )*

            /// Every key of the fixed catalogue, in catalogue order.
            pub const ALL: &'static [Key] = &[$(Key::$key),*];

            $($(
                #[doc = concat!(
                    "`", $field, "` of the `k`-th (1-based) `[[", $table, "]]` table: ", $tdoc, "."
                )]
                pub fn $tkey(k: usize) -> Key {
                    Key { table: Some(($table, k)), field: $field, ordinal: u16::MAX }
                }
            )*)*
        }

        /// The fixed catalogue, in the canonical order that fixes CSV columns and row order.
        pub fn catalogue() -> Vec<ParamDef> {
            use Bound::*;
            use Kind::*;
            use Value::{Bool as B, Int as I, Num as N, Str as S};
            vec![$(def($name, $kind, $default, $unit, $doc)),*]
        }

        $(
            $(#[$meta])*
            pub fn $defs(k: usize) -> Vec<ParamDef> {
                #[allow(unused_imports)] // each table uses some of them
                use {Bound::*, Kind::*, Value::{Int as I, Num as N}};
                vec![$(def(&Key::$tkey(k).name(), $tkind, $tdefault, $tunit, $tdoc)),*]
            }

            #[doc = concat!(
                "The keys of the `k`-th (1-based) `[[", $table, "]]` table, in catalogue order."
            )]
            pub fn $keys(k: usize) -> Vec<Key> {
                vec![$(Key::$tkey(k)),*]
            }
        )*

        /// The catalogue entries of the `k`-th (1-based) `[[table]]` named `table`; `None`
        /// for a name that is not a table of the catalogue.
        pub fn table_defs(table: &str, k: usize) -> Option<Vec<ParamDef>> {
            match table {
                $($table => Some($defs(k)),)*
                _ => None,
            }
        }

        /// The keys a `[[table]]` takes (the part after the dot), in catalogue order; `None`
        /// for a name that is not a table of the catalogue.
        pub fn table_fields(table: &str) -> Option<&'static [&'static str]> {
            match table {
                $($table => Some(&[$($field),*]),)*
                _ => None,
            }
        }
    };
}

// The catalogue: one line per key (typed name = dotted name, what it accepts, default, unit
// and meaning; the unit is empty for names, choices, flags, indices and seeds). The order of
// the fixed keys is the canonical order of CSV columns and rows.
catalogue! {
    fixed {
        ROBOT_M1 = "robot.m1", Real(Pos), N(0.91), "kg", "mass of link 1";
        ROBOT_M2 = "robot.m2", Real(Pos), N(0.28), "kg", "mass of link 2";
        ROBOT_M3 = "robot.m3", Real(Pos), N(0.38), "kg", "mass of link 3";
        ROBOT_M4 = "robot.m4", Real(Pos), N(0.38), "kg", "mass of link 4";
        ROBOT_L1 = "robot.l1", Real(Pos), N(0.08), "m", "length of link 1";
        ROBOT_L2 = "robot.l2", Real(Pos), N(0.10), "m", "length of link 2";
        ROBOT_L3 = "robot.l3", Real(Pos), N(0.25), "m", "length of link 3";
        ROBOT_L4 = "robot.l4", Real(Pos), N(0.25), "m", "length of link 4";
        ROBOT_L5 = "robot.l5", Real(Pos), N(0.25), "m", "base length |AE|";
        ROBOT_LC1 = "robot.lc1", Real(NonNeg), N(0.006), "m", "joint-to-COM distance of link 1";
        ROBOT_LC2 = "robot.lc2", Real(NonNeg), N(0.028), "m", "joint-to-COM distance of link 2";
        ROBOT_LC3 = "robot.lc3", Real(NonNeg), N(0.125), "m", "joint-to-COM distance of link 3";
        ROBOT_LC4 = "robot.lc4", Real(NonNeg), N(0.125), "m", "joint-to-COM distance of link 4";
        ROBOT_I1 = "robot.i1", Real(NonNeg), N(0.000847),
            "kg m^2", "inertia of link 1 about its COM";
        ROBOT_I2 = "robot.i2", Real(NonNeg), N(0.000630),
            "kg m^2", "inertia of link 2 about its COM";
        ROBOT_I3 = "robot.i3", Real(NonNeg), N(0.004002),
            "kg m^2", "inertia of link 3 about its COM";
        ROBOT_I4 = "robot.i4", Real(NonNeg), N(0.004002),
            "kg m^2", "inertia of link 4 about its COM";
        ROBOT_G = "robot.g", Real(Any), N(9.81), "m/s^2", "gravity along -y";
        TRAJECTORY_CENTER_X = "trajectory.center_x", Real(Any), N(0.14), "m", "path centre x";
        TRAJECTORY_CENTER_Y = "trajectory.center_y", Real(Any), N(0.21), "m", "path centre y";
        TRAJECTORY_RADIUS = "trajectory.radius", Real(NonNeg), N(0.053), "m", "circle radius";
        TRAJECTORY_T_FINAL = "trajectory.t_final", Real(Pos), N(4.0),
            "s", "time to go round the path laps times";
        TRAJECTORY_SHAPE = "trajectory.shape", Choice(SHAPES), S("circle"),
            "", "the path (MODEL.md 10.1); a shape's own keys are read for its rows only";
        TRAJECTORY_LAPS = "trajectory.laps", Int(1, 1000), I(1), "", "turns of the path over t_final";
        TRAJECTORY_RADIUS_X = "trajectory.radius_x", Real(NonNeg), Value::Unset,
            "m", "ellipse: semi-axis along x before the turn (default trajectory.radius)";
        TRAJECTORY_RADIUS_Y = "trajectory.radius_y", Real(NonNeg), Value::Unset,
            "m", "ellipse: semi-axis along y before the turn (default trajectory.radius)";
        TRAJECTORY_ANGLE = "trajectory.angle", Real(Any), N(0.0),
            "rad", "ellipse: turn of its x semi-axis, counter-clockwise";
        TRAJECTORY_WIDTH = "trajectory.width", Real(NonNeg), Value::Unset,
            "m", "lemniscate: overall width along x (default 2 trajectory.radius)";
        TRAJECTORY_HEIGHT = "trajectory.height", Real(NonNeg), Value::Unset,
            "m", "lemniscate: overall height along y (default trajectory.radius)";
        TRAJECTORY_POINTS = "trajectory.points", Matrix, Value::Unset,
            "m", "waypoints: rows [x, y] where the path passes, 3 to 256, the first at u = 0";
        TRAJECTORY_HARMONICS = "trajectory.harmonics", Matrix, Value::Unset,
            "m", "fourier: rows [a_x, b_x, a_y, b_y] of harmonics 1, 2, ... (at most 256)";
        NETWORK_ROBOTS = "network.robots", Int(1, 1024), I(4), "1", "number of robots N";
        NETWORK_SCHEME = "network.scheme", Choice(SCHEMES), S("laplacian"), "", "coupling scheme";
        NETWORK_TOPOLOGY = "network.topology", Choice(TOPOLOGIES), S("ring"),
            "", "graph of the laplacian scheme";
        NETWORK_COUPLING = "network.coupling", Real(Any), N(1.0), "1", "coupling strength c";
        NETWORK_K = "network.k", Int(0, 1 << 20), I(2), "1", "small_world: neighbours per node (even)";
        NETWORK_P = "network.p", Real(Unit), N(0.1),
            "1", "small_world rewiring / random link probability";
        NETWORK_GRAPH_SEED = "network.graph_seed", Int(0, i64::MAX), I(1),
            "", "random stream of small_world/random graphs";
        NETWORK_ADJACENCY = "network.adjacency", Matrix, Value::Unset,
            "", "custom: N x N adjacency, rows listen to columns";
        CONTROL_LAW = "control.law", Choice(LAWS), S("computed_torque"), "", "control law";
        CONTROL_KP = "control.kp", Real(NonNeg), N(100.0), "1/s^2", "proportional gain, both joints";
        CONTROL_KD = "control.kd", Real(NonNeg), N(20.0), "1/s", "derivative gain, both joints";
        CONTROL_KP1 = "control.kp1", Real(NonNeg), Value::Unset, "1/s^2", "joint-1 Kp (default control.kp)";
        CONTROL_KP2 = "control.kp2", Real(NonNeg), Value::Unset, "1/s^2", "joint-2 Kp (default control.kp)";
        CONTROL_KD1 = "control.kd1", Real(NonNeg), Value::Unset, "1/s", "joint-1 Kd (default control.kd)";
        CONTROL_KD2 = "control.kd2", Real(NonNeg), Value::Unset, "1/s", "joint-2 Kd (default control.kd)";
        CONTROL_KI = "control.ki", Real(NonNeg), N(0.0),
            "1/s^3", "pid: integral gain, both joints (MODEL.md 10.2; Ki < Kp Kd is stable)";
        CONTROL_KI1 = "control.ki1", Real(NonNeg), Value::Unset, "1/s^3", "joint-1 Ki (default control.ki)";
        CONTROL_KI2 = "control.ki2", Real(NonNeg), Value::Unset, "1/s^3", "joint-2 Ki (default control.ki)";
        CONTROL_GAMMA = "control.gamma", Real(NonNeg), N(0.01),
            "kg^2 s^2", "adaptive: adaptation gain of the payload estimate (MODEL.md 10.3)";
        CONTROL_PAYLOAD_MAX = "control.payload_max", Real(NonNeg), N(0.5),
            "kg", "adaptive: upper bound of the payload estimate (MODEL.md 10.3: keep it near the largest payload)";
        CONTROL_WRAP_ERRORS = "control.wrap_errors", Flag, B(false), "", "wrap errors into (-pi, pi]";
        INTEGRATOR_METHOD = "integrator.method", Choice(METHODS), S("ode3"), "", "integration method";
        INTEGRATOR_DT = "integrator.dt", Real(Pos), N(0.01),
            "s", "step; dopri5: initial and largest step";
        INTEGRATOR_DURATION = "integrator.duration", Real(Pos), N(4.0), "s", "simulated time";
        INTEGRATOR_RTOL = "integrator.rtol", Real(Pos), N(1e-9),
            "1", "dopri5 relative tolerance (the GPU engine takes >= 1e-5)";
        INTEGRATOR_ATOL = "integrator.atol", Real(Pos), N(1e-12),
            "rad, rad/s", "dopri5 absolute tolerance (the GPU engine takes >= 1e-7)";
        INITIAL_KIND = "initial.kind", Choice(INITIAL_KINDS), S("paper"),
            "", "paper (Table II), random, explicit";
        INITIAL_Q_MIN = "initial.q_min", Real(Any), N(0.0),
            "rad", "random: lower bound of each angle";
        INITIAL_Q_MAX = "initial.q_max", Real(Any), N(2.0 * PI),
            "rad", "random: upper bound of each angle";
        INITIAL_QD_MIN = "initial.qd_min", Real(Any), N(0.0),
            "rad/s", "random: lower bound of each velocity";
        INITIAL_QD_MAX = "initial.qd_max", Real(Any), N(0.0),
            "rad/s", "random: upper bound of each velocity";
        INITIAL_SEED = "initial.seed", Int(0, i64::MAX), Value::Unset,
            "", "random: stream (default: from sweep.seed and, by seed_by, the row or the replicate)";
        INITIAL_SEED_BY = "initial.seed_by", Choice(SEED_BY), S("row"),
            "", "random: what the default stream follows: row (every row its own start) or replicate (every row of a replicate the same start: common random numbers)";
        INITIAL_Q = "initial.q", Matrix, Value::Unset, "rad", "explicit: N x 2 angles";
        INITIAL_QD = "initial.qd", Matrix, Value::Unset,
            "rad/s", "explicit: N x 2 velocities, default 0";
        METRICS_EPS_SYNC = "metrics.eps_sync", Real(Pos), N(1e-3), "m", "synchronisation threshold";
        METRICS_EPS_TRACK = "metrics.eps_track", Real(Pos), N(1e-3), "m", "tracking threshold";
        METRICS_T_FROM = "metrics.t_from", Real(NonNeg), N(0.0), "s", "metric window start";
        METRICS_T_TO = "metrics.t_to", Real(NonNeg), N(f64::INFINITY),
            "s", "metric window end, inf = the end";
        METRICS_SPEED_LIMIT = "metrics.speed_limit", Real(Pos), N(1e3),
            "rad/s", "joint speed counted as diverged";
        METRICS_SINGULAR_TOL = "metrics.singular_tol", Real(NonNeg), N(1e-6),
            "1", "|sin(theta3 - theta4)| counted as singular";
        PLANT_MODE = "plant.mode", Choice(PLANT_MODES), S("auto"),
            "", "auto: the plant mode (MODEL.md 9) where a plant, actuator or sensing value is not \
             neutral; plant: always; exact: never";
        PLANT_MASS_SCALE = "plant.mass_scale", Real(Pos), N(1.0),
            "1", "plant / model mass of every link";
        PLANT_MASS_SCALE1 = "plant.mass_scale1", Real(Pos), Value::Unset,
            "1", "link-1 mass factor (default plant.mass_scale)";
        PLANT_MASS_SCALE2 = "plant.mass_scale2", Real(Pos), Value::Unset,
            "1", "link-2 mass factor (default plant.mass_scale)";
        PLANT_MASS_SCALE3 = "plant.mass_scale3", Real(Pos), Value::Unset,
            "1", "link-3 mass factor (default plant.mass_scale)";
        PLANT_MASS_SCALE4 = "plant.mass_scale4", Real(Pos), Value::Unset,
            "1", "link-4 mass factor (default plant.mass_scale)";
        PLANT_MASS_SPREAD = "plant.mass_spread", Real(Unit), N(0.0),
            "1", "per-robot, per-link relative spread of mass_scale";
        PLANT_LC_SCALE = "plant.lc_scale", Real(Pos), N(1.0),
            "1", "plant / model joint-to-COM distance of every link";
        PLANT_LC_SCALE1 = "plant.lc_scale1", Real(Pos), Value::Unset,
            "1", "link-1 COM distance factor (default plant.lc_scale)";
        PLANT_LC_SCALE2 = "plant.lc_scale2", Real(Pos), Value::Unset,
            "1", "link-2 COM distance factor (default plant.lc_scale)";
        PLANT_LC_SCALE3 = "plant.lc_scale3", Real(Pos), Value::Unset,
            "1", "link-3 COM distance factor (default plant.lc_scale)";
        PLANT_LC_SCALE4 = "plant.lc_scale4", Real(Pos), Value::Unset,
            "1", "link-4 COM distance factor (default plant.lc_scale)";
        PLANT_LC_SPREAD = "plant.lc_spread", Real(Unit), N(0.0),
            "1", "per-robot, per-link relative spread of lc_scale";
        PLANT_INERTIA_SCALE = "plant.inertia_scale", Real(Pos), N(1.0),
            "1", "plant / model inertia of every link";
        PLANT_INERTIA_SCALE1 = "plant.inertia_scale1", Real(Pos), Value::Unset,
            "1", "link-1 inertia factor (default plant.inertia_scale)";
        PLANT_INERTIA_SCALE2 = "plant.inertia_scale2", Real(Pos), Value::Unset,
            "1", "link-2 inertia factor (default plant.inertia_scale)";
        PLANT_INERTIA_SCALE3 = "plant.inertia_scale3", Real(Pos), Value::Unset,
            "1", "link-3 inertia factor (default plant.inertia_scale)";
        PLANT_INERTIA_SCALE4 = "plant.inertia_scale4", Real(Pos), Value::Unset,
            "1", "link-4 inertia factor (default plant.inertia_scale)";
        PLANT_INERTIA_SPREAD = "plant.inertia_spread", Real(Unit), N(0.0),
            "1", "per-robot, per-link relative spread of inertia_scale";
        PLANT_PAYLOAD = "plant.payload", Real(NonNeg), N(0.0), "kg", "payload at P";
        PLANT_PAYLOAD_SPREAD = "plant.payload_spread", Real(Unit), N(0.0),
            "1", "per-robot relative spread of the payload";
        PLANT_VISCOUS = "plant.viscous", Real(NonNeg), N(0.0),
            "N m s/rad", "viscous friction b_v of both actuated joints";
        PLANT_VISCOUS_SPREAD = "plant.viscous_spread", Real(Unit), N(0.0),
            "1", "per-robot, per-joint relative spread of viscous";
        PLANT_COULOMB = "plant.coulomb", Real(NonNeg), N(0.0),
            "N m", "Coulomb friction tau_c of both actuated joints";
        PLANT_COULOMB_SPREAD = "plant.coulomb_spread", Real(Unit), N(0.0),
            "1", "per-robot, per-joint relative spread of coulomb";
        PLANT_V_EPS = "plant.v_eps", Real(Pos), N(0.01),
            "rad/s", "velocity of the tanh Coulomb smoothing";
        PLANT_SEED = "plant.seed", Int(0, i64::MAX), I(0),
            "", "stream of the per-robot draws and the sensor noise";
        PLANT_SEED_BY = "plant.seed_by", Choice(PLANT_SEED_BY), S("fixed"),
            "", "fixed: plant.seed as given; replicate: drawn from sweep.seed per replicate (the rows of a replicate share their plants and noise: common random numbers); row: per row";
        ACTUATOR_TAU_MAX = "actuator.tau_max", Real(NonNeg), N(f64::INFINITY),
            "N m", "torque limit of both actuated joints, inf = none";
        CONTROL_SAMPLE_STEPS = "control.sample_steps", Int(1, 1 << 20), I(1),
            "1", "plant mode: control period Ts = sample_steps * dt, in integrator steps (dopri5: in dt)";
        SENSING_SIGMA_Q = "sensing.sigma_q", Real(NonNeg), N(0.0),
            "rad", "standard deviation of the angle noise";
        SENSING_SIGMA_QD = "sensing.sigma_qd", Real(NonNeg), N(0.0),
            "rad/s", "standard deviation of the velocity noise";
        SENSING_ENCODER = "sensing.encoder", Real(NonNeg), N(0.0),
            "rad", "encoder resolution delta_q, 0 = none";
        SENSING_DELAY = "sensing.delay", Int(0, 1 << 16), I(0),
            "1", "delay of the neighbours' states (control periods)";
    }
    /// Catalogue entries of the `k`-th (1-based) `[[robot_gains]]` table: one robot's own gains.
    table "robot_gains" => robot_gains_defs, robot_gains_keys {
        robot_gains_robot = "robot", Int(1, 1024), I(1), "", "robot (1-based)";
        robot_gains_kp = "kp", Real(NonNeg), Value::Unset, "1/s^2", "its Kp, both joints";
        robot_gains_kd = "kd", Real(NonNeg), Value::Unset, "1/s", "its Kd, both joints";
        robot_gains_ki = "ki", Real(NonNeg), Value::Unset, "1/s^3", "its Ki (pid), both joints";
    }
    /// Catalogue entries of the `k`-th (1-based) `[[robot_plant]]` table: one robot's own
    /// plant (MODEL.md 9), each key unset = the network-wide value.
    table "robot_plant" => robot_plant_defs, robot_plant_keys {
        robot_plant_robot = "robot", Int(1, 1024), I(1), "", "robot (1-based)";
        robot_plant_mass_scale = "mass_scale", Real(Pos), Value::Unset,
            "1", "its plant.mass_scale";
        robot_plant_mass_scale1 = "mass_scale1", Real(Pos), Value::Unset,
            "1", "its link-1 mass factor";
        robot_plant_mass_scale2 = "mass_scale2", Real(Pos), Value::Unset,
            "1", "its link-2 mass factor";
        robot_plant_mass_scale3 = "mass_scale3", Real(Pos), Value::Unset,
            "1", "its link-3 mass factor";
        robot_plant_mass_scale4 = "mass_scale4", Real(Pos), Value::Unset,
            "1", "its link-4 mass factor";
        robot_plant_mass_spread = "mass_spread", Real(Unit), Value::Unset,
            "1", "its plant.mass_spread";
        robot_plant_lc_scale = "lc_scale", Real(Pos), Value::Unset, "1", "its plant.lc_scale";
        robot_plant_lc_scale1 = "lc_scale1", Real(Pos), Value::Unset,
            "1", "its link-1 COM distance factor";
        robot_plant_lc_scale2 = "lc_scale2", Real(Pos), Value::Unset,
            "1", "its link-2 COM distance factor";
        robot_plant_lc_scale3 = "lc_scale3", Real(Pos), Value::Unset,
            "1", "its link-3 COM distance factor";
        robot_plant_lc_scale4 = "lc_scale4", Real(Pos), Value::Unset,
            "1", "its link-4 COM distance factor";
        robot_plant_lc_spread = "lc_spread", Real(Unit), Value::Unset,
            "1", "its plant.lc_spread";
        robot_plant_inertia_scale = "inertia_scale", Real(Pos), Value::Unset,
            "1", "its plant.inertia_scale";
        robot_plant_inertia_scale1 = "inertia_scale1", Real(Pos), Value::Unset,
            "1", "its link-1 inertia factor";
        robot_plant_inertia_scale2 = "inertia_scale2", Real(Pos), Value::Unset,
            "1", "its link-2 inertia factor";
        robot_plant_inertia_scale3 = "inertia_scale3", Real(Pos), Value::Unset,
            "1", "its link-3 inertia factor";
        robot_plant_inertia_scale4 = "inertia_scale4", Real(Pos), Value::Unset,
            "1", "its link-4 inertia factor";
        robot_plant_inertia_spread = "inertia_spread", Real(Unit), Value::Unset,
            "1", "its plant.inertia_spread";
        robot_plant_payload = "payload", Real(NonNeg), Value::Unset, "kg", "its payload at P";
        robot_plant_payload_spread = "payload_spread", Real(Unit), Value::Unset,
            "1", "its plant.payload_spread";
        robot_plant_viscous = "viscous", Real(NonNeg), Value::Unset,
            "N m s/rad", "its viscous friction, both joints";
        robot_plant_viscous_spread = "viscous_spread", Real(Unit), Value::Unset,
            "1", "its plant.viscous_spread";
        robot_plant_coulomb = "coulomb", Real(NonNeg), Value::Unset,
            "N m", "its Coulomb friction, both joints";
        robot_plant_coulomb_spread = "coulomb_spread", Real(Unit), Value::Unset,
            "1", "its plant.coulomb_spread";
        robot_plant_v_eps = "v_eps", Real(Pos), Value::Unset,
            "rad/s", "its Coulomb smoothing velocity";
        robot_plant_tau_max = "tau_max", Real(NonNeg), Value::Unset,
            "N m", "its actuator.tau_max, both joints";
    }
    /// Catalogue entries of the `k`-th (1-based) `[[disturbance]]` table.
    table "disturbance" => disturbance_defs, disturbance_keys {
        disturbance_robot = "robot", Int(1, 1024), I(1), "", "pushed robot (1-based)";
        disturbance_fx = "fx", Real(Any), N(0.0), "N", "force x";
        disturbance_fy = "fy", Real(Any), N(0.0), "N", "force y";
        disturbance_t0 = "t0", Real(NonNeg), N(0.0), "s", "start";
        disturbance_duration = "duration", Real(NonNeg), N(0.1), "s", "length";
    }
}

/// How one parameter varies over the sweep.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// One value for every row.
    Fixed(Value),
    /// A list: an axis of the grid.
    List(Vec<Value>),
    /// A stepped range of reals: an axis of the grid, computed value by value.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values.
        steps: usize,
        /// Spaced evenly in log scale.
        log: bool,
    },
    /// A range without steps, drawn by a sampling design.
    Sampled {
        /// Lower end.
        from: f64,
        /// Upper end.
        to: f64,
        /// Drawn uniformly in log scale.
        log: bool,
    },
}

/// A parameter of a parsed sweep.
#[derive(Clone, Debug)]
pub struct Param {
    /// Its catalogue entry.
    pub def: ParamDef,
    /// How it varies.
    pub values: Values,
}

/// A sweep-file problem, naming the file, the key and what was expected.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecError {
    /// The sweep file.
    pub file: String,
    /// The key (dotted), or empty for the whole file.
    pub key: String,
    /// The row whose values are at fault, where the key's value holds in others.
    pub row: Option<u64>,
    /// What is wrong and what was expected.
    pub msg: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file, self.msg)?;
        } else {
            write!(f, "{}: {}: {}", self.file, self.key, self.msg)?;
        }
        match self.row {
            Some(r) => write!(f, " (row {r})"),
            None => Ok(()),
        }
    }
}

impl std::error::Error for SpecError {}

/// Value `k` of a range of `steps` values from `from` to `to`: its ends exactly as written,
/// its interior values correctly rounded.
pub fn range_value(from: f64, to: f64, steps: usize, log: bool, k: usize) -> f64 {
    super::exact::range_value(from, to, steps, log, k)
}

#[allow(clippy::len_without_is_empty)] // a parameter always has at least one value
impl Values {
    /// How many values an axis of these values has (1 for fixed or sampled ones).
    pub fn len(&self) -> usize {
        match self {
            Values::List(l) => l.len(),
            Values::Range { steps, .. } => *steps,
            _ => 1,
        }
    }

    /// Whether these values form a grid axis.
    pub fn is_axis(&self) -> bool {
        matches!(self, Values::List(_) | Values::Range { .. })
    }

    /// Value `k` of a grid axis.
    pub fn at(&self, k: usize) -> Value {
        match self {
            Values::List(l) => l[k].clone(),
            Values::Range {
                from,
                to,
                steps,
                log,
            } => Value::Num(range_value(*from, *to, *steps, *log, k)),
            Values::Fixed(v) => v.clone(),
            Values::Sampled { .. } => Value::Unset,
        }
    }
}

/// The catalogue entry of a column name: a fixed key (`control.kp`) or a key of the `k`-th
/// `[[table]]` (`robot_gains2.kp`); `None` for a name the catalogue does not hold.
pub fn lookup(name: &str) -> Option<ParamDef> {
    if let Some(d) = catalogue().into_iter().find(|d| d.name == name) {
        return Some(d);
    }
    let (head, _) = name.split_once('.')?;
    let (table, k) = head.split_at(head.find(|c: char| c.is_ascii_digit())?);
    table_defs(table, k.parse().ok()?)?
        .into_iter()
        .find(|d| d.name == name)
}

/// The catalogue as a Markdown table (`syncsweep keys`, docs/SWEEPS.md).
pub fn markdown_table() -> String {
    let mut s =
        String::from("| key | default | unit | accepts | meaning |\n|---|---|---|---|---|\n");
    for k in SWEEP_KEYS {
        let default = if k.default.starts_with('(') {
            k.default.to_string()
        } else {
            format!("`{}`", k.default)
        };
        s.push_str(&format!(
            "| `sweep.{}` | {default} | | {} | {} |\n",
            k.name, k.accepts, k.doc
        ));
    }
    let mut rows = catalogue();
    rows.extend(robot_gains_defs(1));
    rows.extend(robot_plant_defs(1));
    rows.extend(disturbance_defs(1));
    for d in rows {
        let robot_table = ["robot_gains1.robot", "robot_plant1.robot"].contains(&d.name.as_str());
        let default = match &d.default {
            _ if robot_table => "(required)".to_string(),
            Value::Unset => "(unset)".to_string(),
            Value::Str(x) => format!("\"{x}\""),
            v => v.to_string(),
        };
        let name = d
            .name
            .replace("robot_gains1.", "[[robot_gains]] ")
            .replace("robot_plant1.", "[[robot_plant]] ")
            .replace("disturbance1.", "[[disturbance]] ");
        s.push_str(&format!(
            "| `{name}` | `{default}` | {} | {} | {} |\n",
            d.unit,
            d.kind.expected(),
            d.doc
        ));
    }
    s
}

#[cfg(test)]
mod tests;
