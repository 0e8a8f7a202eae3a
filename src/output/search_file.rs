//! A search's evaluations file (`syncsweep optimize -o`) read as a search rather than a sweep:
//! its searches (grid points, named by the values that tell them apart), and their candidates,
//! one per candidate of a generation with what its draws give together (the aggregate the
//! search ranked it by, its feasibility, how many draws), so that `summary` and `plot` speak
//! of candidates, not of rows of draws.

use super::error::{OutputError, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// Whether a file of these columns is a search's evaluations file (or its validation file).
pub fn is_search(header: &[String]) -> bool {
    header.iter().any(|h| h == "opt.draw")
}

/// Whether a file of these columns is a search's front (`optimize --front`).
pub fn is_front(header: &[String]) -> bool {
    header.iter().any(|h| h == super::schema::KNEE_COLUMN.0)
}

/// One candidate of one generation of one search, over its draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Its search (grid point, 0-based).
    pub search: u64,
    /// Its generation.
    pub generation: u64,
    /// Its number in the generation.
    pub candidate: u64,
    /// The aggregates of its draws the search ranked it by, one per objective column
    /// ([`SearchFile::objectives`]; none where a draw has no value).
    pub objectives: Vec<Option<f64>>,
    /// Its total constraint violation.
    pub violation: f64,
    /// Whether every constraint held.
    pub feasible: bool,
    /// Its draws.
    pub draws: usize,
    /// The values of the search keys ([`SearchFile::keys`]), in that order.
    pub keys: Vec<f64>,
    /// Per column of the file, the mean over its draws of the cells that are numbers (none
    /// where no draw has one).
    pub means: Vec<Option<f64>>,
    /// The index of its first draw's row.
    pub first: usize,
}

impl Candidate {
    /// Its first objective (the only one of a search of one).
    pub fn objective(&self) -> Option<f64> {
        self.objectives.first().copied().flatten()
    }
}

/// An evaluations file, by search and candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchFile {
    /// The objective columns: `opt.objective`, or per objective of a search of several
    /// `opt.minimize.METRIC` or `opt.maximize.METRIC`.
    pub objectives: Vec<String>,
    /// Per objective column, whether it is maximised (as its name says; `opt.objective`'s
    /// direction is the search file's, not the evaluations file's: false here).
    pub maximize: Vec<bool>,
    /// The searches, in order, each named by the values of the grid's columns at it
    /// (`network.topology = ring`; `search 0` where the grid has one point).
    pub searches: Vec<(u64, String)>,
    /// The columns of the search keys (the parameters that vary between the candidates of a
    /// search).
    pub keys: Vec<String>,
    /// The columns of the grid (the parameters that tell the searches apart).
    pub grid: Vec<String>,
    /// Every candidate, in file order.
    pub candidates: Vec<Candidate>,
    /// Generations in all (the most any search ran).
    pub generations: u64,
    /// Evaluations (rows: candidates x draws).
    pub evaluations: usize,
}

/// Columns that vary from draw to draw rather than from candidate to candidate.
const DRAW_COLUMNS: [&str; 3] = ["plant.seed", "initial.seed", "sweep.replicate"];

impl SearchFile {
    /// Reads the evaluations file `path` whose columns are `header` and rows `rows` (cells as
    /// text, as [`super::results::Table`] holds them).
    pub fn of(path: &Path, header: &[String], rows: &[Vec<String>]) -> Result<SearchFile> {
        let col = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| OutputError::NoColumn {
                    file: path.to_path_buf(),
                    name: name.to_string(),
                    columns: header.to_vec(),
                    suggestion: None,
                })
        };
        let several: Vec<usize> = (0..header.len())
            .filter(|&i| super::schema::objective_of_column(&header[i]).is_some())
            .collect();
        let objectives = if several.is_empty() {
            vec![col("opt.objective")?]
        } else {
            several
        };
        let (s, g, c, v, f) = (
            col("opt.search")?,
            col("opt.generation")?,
            col("opt.candidate")?,
            col("opt.violation")?,
            col("opt.feasible")?,
        );
        let int = |r: &[String], i: usize| r[i].parse::<u64>().unwrap_or(0);
        let num = |r: &[String], i: usize| r[i].parse::<f64>().ok().filter(|x| x.is_finite());
        // The parameters: between `row` and the search's own columns.
        let params: Vec<usize> = (1..s)
            .filter(|&i| !DRAW_COLUMNS.contains(&header[i].as_str()))
            .collect();
        let mut within: Vec<bool> = vec![false; header.len()];
        let mut first_of: BTreeMap<u64, usize> = BTreeMap::new();
        for (k, r) in rows.iter().enumerate() {
            let search = int(r, s);
            let first = *first_of.entry(search).or_insert(k);
            for &i in &params {
                within[i] |= r[i] != rows[first][i];
            }
        }
        let keys: Vec<usize> = params.iter().copied().filter(|&i| within[i]).collect();
        let firsts: Vec<usize> = first_of.values().copied().collect();
        let grid: Vec<usize> = params
            .iter()
            .copied()
            .filter(|&i| !within[i] && firsts.iter().any(|&k| rows[k][i] != rows[firsts[0]][i]))
            .collect();
        let searches = first_of
            .iter()
            .map(|(&search, &k)| {
                let name = if grid.is_empty() {
                    format!("search {search}")
                } else {
                    grid.iter()
                        .map(|&i| format!("{} = {}", header[i], rows[k][i]))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                (search, name)
            })
            .collect();
        let mut candidates: Vec<Candidate> = Vec::new();
        let mut sums: Vec<Vec<(f64, usize)>> = Vec::new();
        for (k, r) in rows.iter().enumerate() {
            let id = (int(r, s), int(r, g), int(r, c));
            let same = candidates
                .last()
                .is_some_and(|x| (x.search, x.generation, x.candidate) == id);
            if !same {
                candidates.push(Candidate {
                    search: id.0,
                    generation: id.1,
                    candidate: id.2,
                    objectives: objectives.iter().map(|&o| num(r, o)).collect(),
                    violation: num(r, v).unwrap_or(f64::INFINITY),
                    feasible: r[f] == "true",
                    draws: 0,
                    keys: keys
                        .iter()
                        .map(|&i| num(r, i).unwrap_or(f64::NAN))
                        .collect(),
                    means: Vec::new(),
                    first: k,
                });
                sums.push(vec![(0.0, 0); header.len()]);
            }
            candidates.last_mut().expect("pushed above").draws += 1;
            for (i, acc) in sums
                .last_mut()
                .expect("pushed above")
                .iter_mut()
                .enumerate()
            {
                if let Some(x) = num(r, i) {
                    acc.0 += x;
                    acc.1 += 1;
                }
            }
        }
        for (cand, acc) in candidates.iter_mut().zip(sums) {
            cand.means = acc
                .into_iter()
                .map(|(sum, n)| (n > 0).then(|| sum / n as f64))
                .collect();
        }
        Ok(SearchFile {
            objectives: objectives.iter().map(|&i| header[i].clone()).collect(),
            maximize: objectives
                .iter()
                .map(|&i| super::schema::objective_of_column(&header[i]).is_some_and(|o| o.1))
                .collect(),
            searches,
            keys: keys.iter().map(|&i| header[i].clone()).collect(),
            grid: grid.iter().map(|&i| header[i].clone()).collect(),
            generations: candidates
                .iter()
                .map(|c| c.generation + 1)
                .max()
                .unwrap_or(0),
            evaluations: rows.len(),
            candidates,
        })
    }

    /// One row per candidate of search `search`, in the file's columns (`header`; `rows` the
    /// file's): the mean over its draws where a column holds numbers (its aggregate, for
    /// `opt.objective`), its first draw's cell otherwise, and `status` `ok` for a feasible
    /// candidate, `infeasible` for the others; with each row's line in the file (`lines`).
    pub fn candidate_rows(
        &self,
        search: u64,
        header: &[String],
        rows: &[Vec<String>],
        lines: &[u64],
    ) -> (Vec<Vec<String>>, Vec<u64>) {
        let status = header.iter().position(|h| h == "status");
        self.candidates
            .iter()
            .filter(|c| c.search == search)
            .map(|c| {
                let cells = (0..header.len())
                    .map(|i| match (Some(i) == status, c.means[i]) {
                        (true, _) => if c.feasible { "ok" } else { "infeasible" }.to_string(),
                        (false, Some(m)) => format!("{m:?}"),
                        (false, None) => rows[c.first][i].clone(),
                    })
                    .collect();
                (cells, lines.get(c.first).copied().unwrap_or(0))
            })
            .unzip()
    }

    /// The name of search `search`.
    pub fn name(&self, search: u64) -> &str {
        self.searches
            .iter()
            .find(|(s, _)| *s == search)
            .map_or("", |(_, n)| n.as_str())
    }

    /// The candidates of search `search`, best first: feasible ones before the rest, then by
    /// their objective (smallest first, or largest where `maximize`), then by violation.
    pub fn ranked(&self, search: u64, maximize: bool) -> Vec<&Candidate> {
        let mut c: Vec<&Candidate> = self
            .candidates
            .iter()
            .filter(|c| c.search == search)
            .collect();
        let key = |c: &Candidate| {
            let o = c
                .objective()
                .map_or(f64::INFINITY, |o| if maximize { -o } else { o });
            (!c.feasible, if c.feasible { o } else { c.violation }, o)
        };
        c.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            ka.0.cmp(&kb.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(ka.2.total_cmp(&kb.2))
        });
        c
    }

    /// A candidate's objectives as its search minimised them (a missing one infinite).
    pub fn minimised(&self, c: &Candidate) -> Vec<f64> {
        c.objectives
            .iter()
            .zip(&self.maximize)
            .map(|(o, &max)| o.map_or(f64::INFINITY, |o| if max { -o } else { o }))
            .collect()
    }

    /// A candidate as the Pareto ranking sees it: minimised objectives, 0 violation where it
    /// is feasible.
    pub fn point(&self, c: &Candidate) -> crate::stats::pareto::Point {
        crate::stats::pareto::Point {
            objectives: self.minimised(c),
            violation: if c.feasible {
                0.0
            } else {
                c.violation.max(f64::MIN_POSITIVE)
            },
        }
    }

    /// Per generation of search `search`: the evaluations (candidates x draws) it has spent
    /// by the generation's end, and the hypervolume of the front of its candidates so far,
    /// from `reference` (the search's `reference_point`, per objective in its unit) or else
    /// from 1.1 times its first generation's nadir ([`crate::stats::pareto::nadir_corner`]),
    /// as the search measured it.
    pub fn volumes(&self, search: u64, reference: Option<&[f64]>) -> Vec<(u64, f64)> {
        use crate::stats::pareto::{admit, corner_pool, hypervolume, nadir_corner};
        let mine: Vec<&Candidate> = self
            .candidates
            .iter()
            .filter(|c| c.search == search)
            .collect();
        let first: Vec<_> = mine
            .iter()
            .filter(|c| c.generation == 0)
            .map(|c| self.point(c))
            .collect();
        let given = reference
            .filter(|r| r.len() == self.maximize.len())
            .map(|r| {
                r.iter()
                    .zip(&self.maximize)
                    .map(|(x, max)| if *max { -x } else { *x })
                    .collect::<Vec<f64>>()
            });
        let Some(corner) = given.or_else(|| nadir_corner(&corner_pool(&first))) else {
            return Vec::new();
        };
        let mut out: Vec<(u64, f64)> = Vec::new();
        let mut front: Vec<Vec<f64>> = Vec::new();
        let mut spent = 0u64;
        for (k, c) in mine.iter().enumerate() {
            spent += c.draws as u64;
            if c.feasible {
                admit(&mut front, self.minimised(c), Vec::clone);
            }
            let last = mine.get(k + 1).is_none_or(|n| n.generation != c.generation);
            if last {
                out.push((spent, hypervolume(&front, &corner)));
            }
        }
        out
    }

    /// The front of search `search`: its feasible candidates that no other feasible candidate
    /// of it dominates, by the first objective, best first.
    pub fn front(&self, search: u64) -> Vec<&Candidate> {
        let mut front: Vec<(&Candidate, Vec<f64>)> = Vec::new();
        for c in self
            .candidates
            .iter()
            .filter(|c| c.search == search && c.feasible)
        {
            crate::stats::pareto::admit(&mut front, (c, self.minimised(c)), |m| m.1.clone());
        }
        front.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]));
        front.into_iter().map(|(c, _)| c).collect()
    }
}

/// The `[optimize]` table of the search file the first run record of `comments` names, where
/// it is at hand and is the one the evaluations came from (its SHA-256 is the identity
/// line's `hash`).
fn optimize_table(comments: &[String], hash: &str) -> Option<toml::Table> {
    use sha2::{Digest, Sha256};
    let record = comments.iter().find(|c| c.starts_with("# run "))?;
    let (_, fields) = super::provenance::comment(record)?;
    let file = fields.into_iter().find(|(k, _)| k == "sweep_file")?.1;
    let text = std::fs::read_to_string(&file).ok()?;
    if format!("{:x}", Sha256::digest(text.as_bytes())) != hash {
        return None;
    }
    let table: toml::Table = toml::from_str(&text).ok()?;
    table.get("optimize")?.as_table().cloned()
}

/// What a search file's `[optimize]` asked ([`optimize_table`]): the objective's metric and
/// whether it is maximised. (A file of several objectives names each one's direction in its
/// columns: [`SearchFile::maximize`].)
pub fn objective_of(comments: &[String], hash: &str) -> Option<(String, bool)> {
    let opt = optimize_table(comments, hash)?;
    match (opt.get("minimize"), opt.get("maximize")) {
        (Some(toml::Value::String(m)), _) => Some((m.clone(), false)),
        (_, Some(toml::Value::String(m))) => Some((m.clone(), true)),
        _ => None,
    }
}

/// The corner a search of several objectives measures its fronts' hypervolume from, where its
/// search file gives `reference_point` ([`optimize_table`]): per objective, in its unit.
pub fn reference_point_of(comments: &[String], hash: &str) -> Option<Vec<f64>> {
    let opt = optimize_table(comments, hash)?;
    opt.get("reference_point")?
        .as_array()?
        .iter()
        .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
        .collect()
}

/// Where a figure or summary says its hypervolumes are measured from.
pub fn corner_words(reference: Option<&[f64]>) -> String {
    match reference {
        Some(r) => format!(
            "from reference_point [{}]",
            r.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        None => "from 1.1x the first generation's nadir".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_of_draws_are_read_as_candidates_named_by_their_grid_point() {
        let header: Vec<String> = [
            "row",
            "network.topology",
            "control.kp",
            "plant.seed",
            "opt.search",
            "opt.generation",
            "opt.candidate",
            "opt.draw",
            "opt.objective",
            "opt.violation",
            "opt.feasible",
            "sync_iae",
        ]
        .map(String::from)
        .to_vec();
        let row = |c: [&str; 12]| c.map(String::from).to_vec();
        let rows = vec![
            row([
                "0", "ring", "100", "7", "0", "0", "0", "0", "0.5", "0", "true", "0.4",
            ]),
            row([
                "1", "ring", "100", "8", "0", "0", "0", "1", "0.5", "0", "true", "0.6",
            ]),
            row([
                "2", "ring", "300", "7", "0", "0", "1", "0", "0.2", "3", "false", "0.2",
            ]),
            row([
                "3", "ring", "300", "8", "0", "0", "1", "1", "0.2", "3", "false", "0.2",
            ]),
            row([
                "4", "star", "50", "7", "1", "0", "0", "0", "0.9", "0", "true", "0.9",
            ]),
            row([
                "5", "star", "50", "8", "1", "0", "0", "1", "0.9", "0", "true", "0.9",
            ]),
        ];
        let f = SearchFile::of(Path::new("e.csv"), &header, &rows).unwrap();
        assert_eq!(f.keys, ["control.kp"]);
        assert_eq!(f.grid, ["network.topology"]);
        assert_eq!(
            f.searches,
            [
                (0, "network.topology = ring".to_string()),
                (1, "network.topology = star".to_string())
            ]
        );
        assert_eq!(
            (f.candidates.len(), f.evaluations, f.generations),
            (3, 6, 1)
        );
        assert_eq!(f.candidates[0].draws, 2);
        assert_eq!(f.candidates[0].means[11], Some(0.5));
        // The infeasible candidate's better objective does not put it first.
        let best = f.ranked(0, false);
        assert_eq!((best[0].candidate, best[1].candidate), (0, 1));
        assert_eq!(f.ranked(0, true)[0].candidate, 0);
    }
}
