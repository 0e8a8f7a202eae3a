//! Reading one parameter's TOML value against its catalogue entry: a scalar, a list of
//! scalars, or a range table. The catalogue itself is in [`super::spec`].

use super::spec::{range_value, Bound, Key, Kind, ParamDef, Values};
use super::value::Value;
use std::fmt;

/// Why a TOML value is not one its key takes: a [`SpecError`]'s message, which the caller
/// completes with the file and the key.
///
/// [`SpecError`]: super::SpecError
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum ValueError {
    /// Not of the key's kind: what it takes, what was given.
    Expected { expected: String, got: String },
    /// A name that is not one of the key's choices (`near`: the closest of them, if any).
    UnknownName {
        got: String,
        expected: String,
        near: Option<&'static str>,
    },
    /// `[]`, which gives no rows.
    EmptyList { expected: String },
    /// Item `index` (1-based) of a list.
    Item {
        index: usize,
        inner: Box<ValueError>,
    },
    /// A range of a key that is not a number.
    NotNumeric { expected: String },
    /// A key of a range table other than `from`, `to`, `steps`, `log`.
    UnknownRangeKey {
        /// The key given.
        key: String,
    },
    /// A range table without `from` or `to`.
    MissingRangeKey(&'static str),
    /// `log` that is not a flag.
    Log {
        /// What was given.
        got: String,
    },
    /// `from > to`.
    Reversed { from: f64, to: f64 },
    /// A log range from a value <= 0.
    LogFrom { from: f64 },
    /// A range without `steps` of a whole-number key.
    SampledWholeNumber,
    /// `steps` that is not a whole number in range.
    Steps {
        /// What was given.
        got: String,
    },
    /// Several steps over an empty span.
    EmptySpan { steps: usize, from: f64, to: f64 },
}

impl fmt::Display for ValueError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ValueError::Expected { expected, got } => write!(f, "expected {expected}, got {got}"),
            ValueError::UnknownName {
                got,
                expected,
                near,
            } => {
                write!(f, "unknown value \"{got}\"")?;
                if let Some(n) = near {
                    write!(f, " (did you mean \"{n}\"?)")?;
                }
                write!(f, "; expected {expected}")
            }
            ValueError::EmptyList { expected } => write!(
                f,
                "an empty list gives no rows; expected {expected} or a list of them"
            ),
            ValueError::Item { index, inner } => write!(f, "item {index}: {inner}"),
            ValueError::NotNumeric { expected } => {
                write!(f, "a range needs a numeric parameter; expected {expected}")
            }
            ValueError::UnknownRangeKey { key: k } => write!(
                f,
                "unknown range key `{k}`; a range is {{ from, to, steps, log }}"
            ),
            ValueError::MissingRangeKey(k) => write!(f, "a range needs `{k}`"),
            ValueError::Log { got } => write!(f, "range `log` expected true or false, got {got}"),
            ValueError::Reversed { from, to } => {
                write!(f, "range bounds reversed: from = {from} > to = {to}")
            }
            ValueError::LogFrom { from } => {
                write!(f, "a log range needs from > 0, got from = {from}")
            }
            ValueError::SampledWholeNumber => write!(
                f,
                "a sampled range needs a real-valued parameter; give `steps` for a whole-number one"
            ),
            ValueError::Steps { got } => write!(
                f,
                "range `steps` expected a whole number in [1, {MAX_RANGE_STEPS}], got {got}"
            ),
            ValueError::EmptySpan { steps, from, to } => write!(
                f,
                "a range of {steps} steps needs from < to, got {from} to {to}"
            ),
        }
    }
}

/// Checks a scalar TOML value against `kind`; the message is a [`SpecError`]'s, which the
/// caller completes with the file and the key.
///
/// [`SpecError`]: super::SpecError
pub(crate) fn scalar(kind: &Kind, v: &toml::Value, name: &str) -> Result<Value, ValueError> {
    let bad = |got: &dyn fmt::Display| ValueError::Expected {
        expected: kind.expected(),
        got: got.to_string(),
    };
    match kind {
        Kind::Real(bound) => {
            let x = match v {
                toml::Value::Float(x) => *x,
                toml::Value::Integer(i) => *i as f64,
                other => return Err(bad(other)),
            };
            let inf_ok = name == Key::METRICS_T_TO.name() || name == Key::ACTUATOR_TAU_MAX.name();
            let ok = match bound {
                Bound::Any => x.is_finite(),
                Bound::NonNeg => x >= 0.0 && (x.is_finite() || inf_ok),
                Bound::Pos => x > 0.0 && x.is_finite(),
                Bound::Unit => (0.0..=1.0).contains(&x),
            };
            if ok {
                Ok(Value::Num(x))
            } else {
                Err(bad(&x))
            }
        }
        Kind::Int(lo, hi) => match v {
            toml::Value::Integer(i) if (*lo..=*hi).contains(i) => Ok(Value::Int(*i)),
            toml::Value::Float(x) if x.fract() == 0.0 && (*lo as f64..=*hi as f64).contains(x) => {
                Ok(Value::Int(*x as i64))
            }
            other => Err(bad(other)),
        },
        Kind::Choice(names) => match v {
            toml::Value::String(s) if names.contains(&s.as_str()) => Ok(Value::Str(
                names
                    .iter()
                    .find(|n| **n == s.as_str())
                    .expect("just found"),
            )),
            toml::Value::String(s) => Err(ValueError::UnknownName {
                got: s.clone(),
                expected: kind.expected(),
                near: super::suggest::closest(s, names.iter().copied()),
            }),
            other => Err(bad(other)),
        },
        Kind::Flag => match v {
            toml::Value::Boolean(b) => Ok(Value::Bool(*b)),
            other => Err(bad(other)),
        },
        Kind::Matrix => matrix(v).ok_or_else(|| bad(v)),
    }
}

fn matrix(v: &toml::Value) -> Option<Value> {
    let rows = v.as_array()?;
    let mut m = Vec::with_capacity(rows.len());
    for r in rows {
        let mut row = Vec::new();
        for x in r.as_array()? {
            row.push(match x {
                toml::Value::Float(f) if f.is_finite() => *f,
                toml::Value::Integer(i) => *i as f64,
                _ => return None,
            });
        }
        m.push(row);
    }
    Some(Value::Matrix(m))
}

/// Most values one range may expand to.
const MAX_RANGE_STEPS: i64 = 100_000_000;

/// Parses one parameter's TOML value: a scalar, a list of scalars, or a range table
/// `{ from, to, steps, log }` (`steps` omitted: sampled by the design).
pub(crate) fn values(def: &ParamDef, v: &toml::Value) -> Result<Values, ValueError> {
    if def.kind == Kind::Matrix {
        return Ok(Values::Fixed(scalar(&def.kind, v, &def.name)?));
    }
    match v {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(ValueError::EmptyList {
                    expected: def.kind.expected(),
                });
            }
            let list = items
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    scalar(&def.kind, x, &def.name).map_err(|e| ValueError::Item {
                        index: i + 1,
                        inner: Box::new(e),
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok(if list.len() == 1 {
                Values::Fixed(list.into_iter().next().unwrap())
            } else {
                Values::List(list)
            })
        }
        toml::Value::Table(t) => range(def, t),
        other => Ok(Values::Fixed(scalar(&def.kind, other, &def.name)?)),
    }
}

fn range(def: &ParamDef, t: &toml::Table) -> Result<Values, ValueError> {
    if !matches!(def.kind, Kind::Real(_) | Kind::Int(..)) {
        return Err(ValueError::NotNumeric {
            expected: def.kind.expected(),
        });
    }
    for k in t.keys() {
        if !["from", "to", "steps", "log"].contains(&k.as_str()) {
            return Err(ValueError::UnknownRangeKey { key: k.clone() });
        }
    }
    let num = |k: &'static str| -> Result<f64, ValueError> {
        let v = t.get(k).ok_or(ValueError::MissingRangeKey(k))?;
        match scalar(&def.kind, v, &def.name)? {
            Value::Num(x) => Ok(x),
            Value::Int(i) => Ok(i as f64),
            _ => unreachable!(),
        }
    };
    let from = num("from")?;
    let to = num("to")?;
    let log = match t.get("log") {
        None => false,
        Some(toml::Value::Boolean(b)) => *b,
        Some(other) => {
            return Err(ValueError::Log {
                got: other.to_string(),
            })
        }
    };
    if from > to {
        return Err(ValueError::Reversed { from, to });
    }
    // Negated on purpose: NaN must be refused too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if log && !(from > 0.0) {
        return Err(ValueError::LogFrom { from });
    }
    let Some(steps) = t.get("steps") else {
        if !matches!(def.kind, Kind::Real(_)) {
            return Err(ValueError::SampledWholeNumber);
        }
        return Ok(Values::Sampled { from, to, log });
    };
    let steps = match steps {
        toml::Value::Integer(n) if (1..=MAX_RANGE_STEPS).contains(n) => *n as usize,
        other => {
            return Err(ValueError::Steps {
                got: other.to_string(),
            })
        }
    };
    if steps > 1 && from == to {
        return Err(ValueError::EmptySpan { steps, from, to });
    }
    if steps == 1 {
        return Ok(Values::Fixed(match def.kind {
            Kind::Int(..) => Value::Int(from.round() as i64),
            _ => Value::Num(from),
        }));
    }
    if let Kind::Int(..) = def.kind {
        // Whole numbers: few distinct values, kept as a list without repeats.
        let mut list: Vec<Value> = (0..steps)
            .map(|k| Value::Int(range_value(from, to, steps, log, k).round() as i64))
            .collect();
        list.dedup();
        return Ok(if list.len() == 1 {
            Values::Fixed(list.pop().unwrap())
        } else {
            Values::List(list)
        });
    }
    // Real ranges stay lazy: a million steps cost no memory.
    Ok(Values::Range {
        from,
        to,
        steps,
        log,
    })
}
