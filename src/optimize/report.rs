//! What a finished search says on stderr: each search's best.

use super::{dimensions, Held, OptimizeReport};
use crate::sweep::Sweep;

/// The lines on stderr at the end: each search's best (grid point, values, objective).
pub fn best_lines(sweep: &Sweep, report: &OptimizeReport) -> Vec<String> {
    let (spec, best) = (&report.spec, &report.best);
    let dims = dimensions(sweep);
    let axes: Vec<usize> = (0..sweep.params.len())
        .filter(|&i| sweep.params[i].values.is_axis())
        .collect();
    best.iter()
        .map(|b| {
            let point: Vec<String> = axes
                .iter()
                .map(|&i| format!("{} = {}", sweep.params[i].def.name, b.params[i]))
                .collect();
            let values: Vec<String> = dims
                .iter()
                .zip(&b.values)
                .map(|(d, v)| format!("{} = {v:.6e}", d.name))
                .collect();
            let objective = b
                .objective
                .map_or("(none)".to_string(), |o| format!("{o:.6e}"));
            let mut line = format!(
                "best of search {}{}: {} -> {} {} over {} draws{}",
                b.search,
                if point.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", point.join(", "))
                },
                values.join(", "),
                spec.metric,
                objective,
                spec.draws,
                if b.rank.feasible { "" } else { " (infeasible)" }
            );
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
                format!(
                    "{}{}{}",
                    h.objective
                        .map_or("(none)".to_string(), |o| format!("{o:.6e}")),
                    if h.feasible { "" } else { " (infeasible)" },
                    if held.is_empty() {
                        String::new()
                    } else {
                        format!(" [{}]", held.join("; "))
                    }
                )
            };
            if let Some(v) = &b.validated {
                line.push_str(&format!("; on the held-out draws {}", shown(v)));
            }
            if let Some(v) = &b.reference {
                line.push_str(&format!(", the reference there {}", shown(v)));
            }
            line
        })
        .collect()
}
