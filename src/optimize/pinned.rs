//! The sweep file pinned to a search's best candidates (`syncsweep optimize --best`): the
//! search file's own text as TOML, without `[optimize]`, its search keys and grid axes set to
//! each search's best (zipped, one value per search; with the held-out draws, each search's
//! reference after them), its draws as a zipped axis of seeds: the search's draws, or the
//! held-out ones of `--validate`. `syncsweep run` on it computes those rows again, draw for
//! draw.

use super::{draw_seeds, Dimension, OptimizeSpec};
use crate::error::{Error, Result};
use crate::sweep::{Key, Sweep, Value};

/// `v` as a TOML value (`None` for an unset value).
fn toml_value(v: &Value) -> Option<toml::Value> {
    Some(match v {
        Value::Num(x) => toml::Value::Float(*x),
        Value::Int(i) => toml::Value::Integer(*i),
        Value::Str(s) => toml::Value::String(s.to_string()),
        Value::Bool(b) => toml::Value::Boolean(*b),
        Value::Matrix(m) => toml::Value::Array(
            m.iter()
                .map(|r| toml::Value::Array(r.iter().map(|x| toml::Value::Float(*x)).collect()))
                .collect(),
        ),
        Value::Unset => return None,
    })
}

/// Sets the parameter `name` (`section.key` or `tableK.key`: the `K`-th table, or the table of
/// robot `K` for a robot's table) of the sweep file `doc`.
fn set(doc: &mut toml::Table, name: &str, value: toml::Value) -> Result<()> {
    let (head, key) = name
        .split_once('.')
        .ok_or_else(|| Error::Invalid(format!("{name} is not a sweep key")))?;
    let digits = head.find(|c: char| c.is_ascii_digit());
    let section = match digits {
        Some(at) => {
            let (arr, k) = head.split_at(at);
            let k: usize = k
                .parse()
                .map_err(|_| Error::Invalid(format!("{name} is not a sweep key")))?;
            let tables = doc
                .get_mut(arr)
                .and_then(|v| v.as_array_mut())
                .ok_or_else(|| Error::Invalid(format!("the search file has no [[{arr}]]")))?;
            // A robot's tables are numbered by their robot; the last that names it holds.
            let at = if ["robot_gains", "robot_plant"].contains(&arr) {
                tables
                    .iter()
                    .rposition(|t| t.get("robot").and_then(|r| r.as_integer()) == Some(k as i64))
            } else {
                Some(k - 1)
            };
            at.and_then(|i| tables.get_mut(i))
                .and_then(|t| t.as_table_mut())
                .ok_or_else(|| Error::Invalid(format!("the search file has no {name}")))?
        }
        None => doc
            .entry(head)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| Error::Invalid(format!("[{head}] is not a table")))?,
    };
    section.insert(key.to_string(), value);
    Ok(())
}

/// One value, or a list of them (a zipped axis) where there are several.
fn one_or_list(mut v: Vec<toml::Value>) -> toml::Value {
    if v.len() == 1 {
        v.remove(0)
    } else {
        toml::Value::Array(v)
    }
}

/// The pinned file's text: the points `best` (each a search's best or a reference: its
/// parameter values), each on the draws `draws`.
pub(super) fn best_file(
    sweep: &Sweep,
    spec: &OptimizeSpec,
    dims: &[Dimension],
    text: &str,
    (best, draws): (&[Vec<Value>], std::ops::Range<u64>),
) -> Result<String> {
    let mut doc: toml::Table = toml::from_str(text)
        .map_err(|e| Error::Invalid(format!("{}: not valid TOML: {e}", sweep.file)))?;
    doc.remove("optimize");
    let head = doc
        .entry("sweep")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| Error::Invalid("[sweep] is not a table".into()))?;
    head.remove("zip");
    head.insert(
        "name".into(),
        toml::Value::String(format!("{}_best", sweep.name)),
    );
    let mut zip: Vec<toml::Value> = Vec::new();
    // The searches: their grid axes and search keys, one value per search.
    let mut pinned: Vec<String> = Vec::new();
    let keys: Vec<usize> = (0..sweep.params.len())
        .filter(|&i| sweep.params[i].values.is_axis() || dims.iter().any(|d| d.index == i))
        .collect();
    for &i in &keys {
        let name = &sweep.params[i].def.name;
        let values: Vec<toml::Value> = best
            .iter()
            .map(|b| toml_value(&b[i]).unwrap_or(toml::Value::Float(f64::NAN)))
            .collect();
        set(&mut doc, name, one_or_list(values))?;
        pinned.push(name.clone());
    }
    if best.len() > 1 {
        zip.push(toml::Value::Array(
            pinned.into_iter().map(toml::Value::String).collect(),
        ));
    }
    // The draws.
    let n_draws = draws.end - draws.start;
    let seeds: Vec<(i64, i64)> = draws.map(|j| draw_seeds(spec, j)).collect();
    let plant = Key::PLANT_SEED.name();
    set(
        &mut doc,
        &plant,
        one_or_list(seeds.iter().map(|s| toml::Value::Integer(s.0)).collect()),
    )?;
    // The starts' seeds where a best starts at random (a row of another kind ignores them).
    let kind = sweep
        .param_index(&Key::INITIAL_KIND.name())
        .expect("a catalogue key");
    if best.iter().any(|b| b[kind] == Value::Str("random")) {
        let initial = Key::INITIAL_SEED.name();
        set(
            &mut doc,
            &initial,
            one_or_list(seeds.iter().map(|s| toml::Value::Integer(s.1)).collect()),
        )?;
        if seeds.len() > 1 {
            zip.push(toml::Value::Array(vec![
                toml::Value::String(initial.into_owned()),
                toml::Value::String(plant.into_owned()),
            ]));
        }
    }
    if !zip.is_empty() {
        doc.get_mut("sweep")
            .and_then(|v| v.as_table_mut())
            .expect("set above")
            .insert("zip".into(), toml::Value::Array(zip));
    }
    let body = toml::to_string(&doc)
        .map_err(|e| Error::Invalid(format!("cannot write the pinned sweep: {e}")))?;
    Ok(format!(
        "# The best candidates of the search {}\n# (sha256 {}), pinned on {n_draws} draws:\n\
         # `syncsweep run` on this file computes their rows again, one per draw.\n{body}",
        sweep.file, sweep.hash
    ))
}
