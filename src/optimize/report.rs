//! What a finished search says on stderr: each search's best, or each search's front.

use super::{dimensions, Best, Held, OptimizeReport};
use crate::sweep::Sweep;

/// The lines on stderr at the end: each search's best (grid point, values, objective), or,
/// with several objectives, each search's front (its size, hypervolume and knee, and with
/// `--validate` every point on the held-out draws).
pub fn best_lines(sweep: &Sweep, report: &OptimizeReport) -> Vec<String> {
    let (spec, best) = (&report.spec, &report.best);
    let dims = dimensions(sweep);
    let axes: Vec<usize> = (0..sweep.params.len())
        .filter(|&i| sweep.params[i].values.is_axis())
        .collect();
    let grid_point = |b: &Best| {
        let point: Vec<String> = axes
            .iter()
            .map(|&i| format!("{} = {}", sweep.params[i].def.name, b.params[i]))
            .collect();
        if point.is_empty() {
            String::new()
        } else {
            format!(" ({})", point.join(", "))
        }
    };
    let values = |b: &Best| {
        dims.iter()
            .zip(&b.values)
            .map(|(d, v)| format!("{} = {v:.6e}", d.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let number = |o: Option<f64>| o.map_or("(none)".to_string(), |o| format!("{o:.6e}"));
    let objectives = |o: &[Option<f64>]| {
        spec.objectives
            .iter()
            .zip(o)
            .map(|(s, v)| format!("{} {}", s.metric, number(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let shown = |h: &Held| {
        let held: Vec<String> = spec
            .subject_to
            .iter()
            .zip(&h.held)
            .zip(h.shares())
            .map(|((c, k), (share, (lo, hi)))| {
                format!(
                    "{} on {k} of {} ({:.1} %, Wilson 95 % {:.1} to {:.1} %)",
                    c.text,
                    h.draws,
                    100.0 * share,
                    100.0 * lo,
                    100.0 * hi
                )
            })
            .collect();
        let values = if spec.several() {
            objectives(&h.objectives)
        } else {
            number(h.objectives[0])
        };
        format!(
            "{values}{}{}",
            if h.feasible { "" } else { " (infeasible)" },
            if held.is_empty() {
                String::new()
            } else {
                format!(" [{}]", held.join("; "))
            }
        )
    };
    let held_out = |b: &Best| {
        let mut line = String::new();
        if let Some(v) = &b.validated {
            line.push_str(&format!("; on the held-out draws {}", shown(v)));
        }
        if let Some(v) = &b.reference {
            line.push_str(&format!(", the reference there {}", shown(v)));
        }
        line
    };
    if !spec.several() {
        return best
            .iter()
            .map(|b| {
                format!(
                    "best of search {}{}: {} -> {} {} over {} draws{}{}",
                    b.search,
                    grid_point(b),
                    values(b),
                    spec.objectives[0].metric,
                    number(b.objective()),
                    spec.draws,
                    if b.rank.feasible { "" } else { " (infeasible)" },
                    held_out(b)
                )
            })
            .collect();
    }
    let mut lines = Vec::new();
    for v in &report.volumes {
        let front: Vec<&Best> = best.iter().filter(|b| b.search == v.search).collect();
        let hv = v.per_generation.last().copied().unwrap_or(0.0);
        let corner = match &v.reference {
            Some(r) => format!(
                "from ({}){}",
                r.iter()
                    .map(|x| format!("{x:.6e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                if spec.reference_point.is_none() {
                    ", 1.1x the first generation's nadir"
                } else {
                    ", reference_point"
                }
            ),
            None => "no corner: no candidate had every objective".into(),
        };
        let name = |b: &Best| grid_point(b);
        let Some(first) = front.first() else {
            lines.push(format!(
                "front of search {}: no feasible candidate over {} draws",
                v.search, spec.draws
            ));
            continue;
        };
        let knee = super::knee(&front, spec).map(|k| front[k]);
        lines.push(format!(
            "front of search {}{}: {} points over {} draws, hypervolume {hv:.6e} {corner}{}",
            v.search,
            name(first),
            front.len(),
            spec.draws,
            knee.map_or(String::new(), |k| format!(
                "; knee {} -> {}",
                values(k),
                objectives(&k.objectives)
            ))
        ));
        if first.validated.is_some() {
            for (i, b) in front.iter().enumerate() {
                lines.push(format!(
                    "  point {i}: {} -> {}{}",
                    values(b),
                    objectives(&b.objectives),
                    held_out(b)
                ));
            }
        }
    }
    lines
}
