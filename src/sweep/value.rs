//! Parameter values as they appear in sweep files and CSV cells.

use std::fmt;

/// One parameter's value in one row.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A real number.
    Num(f64),
    /// A whole number.
    Int(i64),
    /// A name (law, scheme, topology, method, initial-condition kind).
    Str(&'static str),
    /// A flag.
    Bool(bool),
    /// A matrix (an adjacency, explicit initial angles), written as a TOML array of arrays.
    Matrix(Vec<Vec<f64>>),
    /// Not set: the parameter inherits (e.g. a per-joint gain inherits the shared one).
    Unset,
}

impl Value {
    /// The value as f64, when numeric.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Num(x) => Some(*x),
            Value::Int(i) => Some(*i as f64),
            _ => None,
        }
    }
}

impl fmt::Display for Value {
    /// The CSV cell: a form that, pasted into a sweep file, reads back to the same value.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Num(x) if x.is_infinite() => {
                write!(f, "{}", if *x > 0.0 { "inf" } else { "-inf" })
            }
            Value::Num(x) => write!(f, "{x:?}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Str(s) => write!(f, "{s}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Matrix(m) => {
                write!(f, "[")?;
                for (i, row) in m.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "[")?;
                    for (j, x) in row.iter().enumerate() {
                        if j > 0 {
                            write!(f, ", ")?;
                        }
                        write!(f, "{x:?}")?;
                    }
                    write!(f, "]")?;
                }
                write!(f, "]")
            }
            Value::Unset => Ok(()),
        }
    }
}
