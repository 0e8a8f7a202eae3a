//! The trace CSV: one row per sample of [`Trace`], in the precision that computed it.

use crate::output::csv::{sample_time, shortest};
use crate::output::error::{IoContext, OutputError, ResultsContext};
use std::io::Write;
use std::path::Path;

pub use crate::physics::trace::{Trace, TracePoint};

/// A [`Trace`] as CSV (the trait lets the output layer add this to the physics layer's type).
pub trait TraceCsv {
    /// The CSV header: `t, xd, yd`, per robot `q1_i, ...`, then `sync_err, track_err`.
    fn header(&self) -> Vec<String>;
    /// Writes the trace as CSV after the comment lines `prelude`.
    fn write_csv<W: Write>(&self, w: W, prelude: &str, single: bool) -> csv::Result<()>;
}

impl TraceCsv for Trace {
    /// The CSV header: `t, xd, yd`, per robot `q1_i, q2_i, dq1_i, dq2_i, x_i, y_i, tau1_i,
    /// tau2_i` (robots numbered from 1), then `sync_err, track_err`, and under the adaptive
    /// law each robot's payload estimate `m_hat_i` (kg).
    fn header(&self) -> Vec<String> {
        let mut h = vec!["t".to_string(), "xd".into(), "yd".into()];
        for i in 1..=self.robots {
            for name in ["q1", "q2", "dq1", "dq2", "x", "y", "tau1", "tau2"] {
                h.push(format!("{name}_{i}"));
            }
        }
        h.push("sync_err".into());
        h.push("track_err".into());
        if self.estimates() {
            h.extend((1..=self.robots).map(|i| format!("m_hat_{i}")));
        }
        h
    }

    /// Writes the trace as CSV after the comment lines `prelude` (what made it, each line
    /// starting with `#`). Values are the shortest decimals that read back to them in the
    /// precision that computed them (`single`: `f32`); times of fixed-step runs are `k dt`
    /// from the step index.
    fn write_csv<W: Write>(&self, mut w: W, prelude: &str, single: bool) -> csv::Result<()> {
        w.write_all(prelude.as_bytes())?;
        let mut out = csv::Writer::from_writer(w);
        out.write_record(self.header())?;
        let fmt = |x: f64| {
            let mut s = String::new();
            shortest(x, single, &mut s);
            s
        };
        let mut rec: Vec<String> = Vec::new();
        for p in &self.points {
            rec.clear();
            let mut t = String::new();
            sample_time(p.t, &self.stepping, single, &mut t);
            rec.push(t);
            rec.push(fmt(p.p_des[0]));
            rec.push(fmt(p.p_des[1]));
            for i in 0..self.robots {
                for x in [p.q[i], p.q_dot[i], p.p[i], p.tau[i]] {
                    rec.push(fmt(x[0]));
                    rec.push(fmt(x[1]));
                }
            }
            rec.push(fmt(p.sync_err));
            rec.push(fmt(p.track_err));
            rec.extend(p.m_hat.iter().map(|&m| fmt(m)));
            out.write_record(&rec)?;
        }
        out.flush()?;
        Ok(())
    }
}

/// Writes `trace`'s CSV to `out` (stdout without one) after the comment lines `comments` (its
/// identity line and run record, [`crate::runner::TraceRun::comments`]); `single`: computed in
/// `f32`.
pub fn write_trace(
    trace: &Trace,
    comments: &[String],
    single: bool,
    out: Option<&Path>,
) -> Result<(), OutputError> {
    let prelude: String = comments.iter().map(|c| format!("{c}\n")).collect();
    match out {
        Some(p) => {
            let f = std::fs::File::create(p).io(|| format!("cannot create {}", p.display()))?;
            trace
                .write_csv(std::io::BufWriter::new(f), &prelude, single)
                .results(|| format!("writing {}", p.display()))
        }
        None => trace
            .write_csv(std::io::stdout().lock(), &prelude, single)
            .results(|| "writing the trace".to_string()),
    }
}

/// The subtitle of a trace's figures: the sweep file, the row, and the values of the parameters
/// that vary over the sweep (those that tell this row from the others), with their units:
/// `sweeps/gains.toml, row 7: control.kp = 100 1/s^2, control.kd = 20 1/s`.
pub fn row_caption(sweep: &crate::sweep::Sweep, row: u64) -> String {
    use crate::sweep::spec::{column_unit, Values};
    let values = sweep.assignment(row);
    let columns = sweep.columns();
    let varies = |i: usize| match sweep.params.get(i) {
        Some(p) => !matches!(p.values, Values::Fixed(_)),
        None => true, // sweep.replicate
    };
    let parts: Vec<String> = columns
        .iter()
        .zip(&values)
        .enumerate()
        .filter(|(i, _)| varies(*i))
        .map(|(_, (c, v))| match column_unit(c) {
            Some(u) if u != "1" => format!("{c} = {v} {u}"),
            _ => format!("{c} = {v}"),
        })
        .collect();
    if parts.is_empty() {
        format!("{}, row {row}", sweep.file)
    } else {
        format!("{}, row {row}: {}", sweep.file, parts.join(", "))
    }
}
