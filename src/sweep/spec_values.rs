//! Reading one parameter's TOML value against its catalogue entry: a scalar, a list of
//! scalars, or a range table. The catalogue itself is in [`super::spec`].

use super::spec::{range_value, Bound, Key, Kind, ParamDef, Values};
use super::value::Value;
use std::fmt;

/// Checks a scalar TOML value against `kind`; the message is a [`SpecError`]'s, which the
/// caller completes with the file and the key.
///
/// [`SpecError`]: super::SpecError
pub(crate) fn scalar(kind: &Kind, v: &toml::Value, name: &str) -> Result<Value, String> {
    let bad = |got: &dyn fmt::Display| format!("expected {}, got {got}", kind.expected());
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
            toml::Value::String(s) => Err(format!(
                "unknown value \"{s}\"; expected {}",
                kind.expected()
            )),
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
pub(crate) fn values(def: &ParamDef, v: &toml::Value) -> Result<Values, String> {
    if def.kind == Kind::Matrix {
        return Ok(Values::Fixed(scalar(&def.kind, v, &def.name)?));
    }
    match v {
        toml::Value::Array(items) => {
            if items.is_empty() {
                return Err(format!(
                    "an empty list gives no rows; expected {} or a list of them",
                    def.kind.expected()
                ));
            }
            let list = items
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    scalar(&def.kind, x, &def.name).map_err(|e| format!("item {}: {e}", i + 1))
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

fn range(def: &ParamDef, t: &toml::Table) -> Result<Values, String> {
    if !matches!(def.kind, Kind::Real(_) | Kind::Int(..)) {
        return Err(format!(
            "a range needs a numeric parameter; expected {}",
            def.kind.expected()
        ));
    }
    for k in t.keys() {
        if !["from", "to", "steps", "log"].contains(&k.as_str()) {
            return Err(format!(
                "unknown range key `{k}`; a range is {{ from, to, steps, log }}"
            ));
        }
    }
    let num = |k: &str| -> Result<f64, String> {
        let v = t.get(k).ok_or_else(|| format!("a range needs `{k}`"))?;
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
        Some(other) => return Err(format!("range `log` expected true or false, got {other}")),
    };
    if from > to {
        return Err(format!("range bounds reversed: from = {from} > to = {to}"));
    }
    // Negated on purpose: NaN must be refused too.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if log && !(from > 0.0) {
        return Err(format!("a log range needs from > 0, got from = {from}"));
    }
    let Some(steps) = t.get("steps") else {
        if !matches!(def.kind, Kind::Real(_)) {
            return Err("a sampled range needs a real-valued parameter; give `steps` for a whole-number one".into());
        }
        return Ok(Values::Sampled { from, to, log });
    };
    let steps = match steps {
        toml::Value::Integer(n) if (1..=MAX_RANGE_STEPS).contains(n) => *n as usize,
        other => {
            return Err(format!(
                "range `steps` expected a whole number in [1, {MAX_RANGE_STEPS}], got {other}"
            ))
        }
    };
    if steps > 1 && from == to {
        return Err(format!(
            "a range of {steps} steps needs from < to, got {from} to {to}"
        ));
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
