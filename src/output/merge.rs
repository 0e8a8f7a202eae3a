//! Joining shard outputs back into one file in row order.

use super::csv::FileTag;
use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

/// Merges shard files into `out`. Refuses files of different sweeps, different columns,
/// overlapping rows, and missing rows unless `allow_gaps`. Returns the number of rows written.
pub fn merge(inputs: &[PathBuf], out: &Path, allow_gaps: bool) -> Result<u64, String> {
    if inputs.is_empty() {
        return Err("merge: no input files".into());
    }
    struct Part {
        path: PathBuf,
        tag: FileTag,
        header: String,
        first_row: Option<u64>,
    }
    let mut parts = Vec::new();
    for p in inputs {
        let label = p.display();
        let f = File::open(p).map_err(|e| format!("merge: cannot open {label}: {e}"))?;
        let mut r = BufReader::new(f);
        let mut tag_line = String::new();
        let mut header = String::new();
        r.read_line(&mut tag_line)
            .map_err(|e| format!("merge: {label}: {e}"))?;
        r.read_line(&mut header)
            .map_err(|e| format!("merge: {label}: {e}"))?;
        let tag = FileTag::parse(&tag_line).ok_or_else(|| {
            format!(
                "merge: {label} does not start with a '# syncsweep' line: not a syncsweep output"
            )
        })?;
        let mut first = String::new();
        r.read_line(&mut first)
            .map_err(|e| format!("merge: {label}: {e}"))?;
        let first_row = first.split(',').next().and_then(|s| s.trim().parse().ok());
        parts.push(Part {
            path: p.clone(),
            tag,
            header,
            first_row,
        });
    }
    let base = &parts[0];
    for p in &parts[1..] {
        if p.tag.hash != base.tag.hash || p.tag.total != base.tag.total {
            return Err(format!(
                "merge: {} and {} come from different sweeps (sha256 {} vs {})",
                base.path.display(),
                p.path.display(),
                &base.tag.hash[..12.min(base.tag.hash.len())],
                &p.tag.hash[..12.min(p.tag.hash.len())]
            ));
        }
        if p.header != base.header {
            return Err(format!(
                "merge: {} and {} have different columns",
                base.path.display(),
                p.path.display()
            ));
        }
    }
    let (name, hash, total, header) = (
        base.tag.name.clone(),
        base.tag.hash.clone(),
        base.tag.total,
        base.header.clone(),
    );
    parts.sort_by_key(|p| (p.first_row.unwrap_or(p.tag.start), p.tag.start));
    let tmp = out.with_extension("csv.partial");
    let mut w = std::io::BufWriter::new(
        File::create(&tmp).map_err(|e| format!("merge: cannot create {}: {e}", tmp.display()))?,
    );
    let tag = FileTag {
        name,
        hash,
        total,
        start: 0,
        end: total,
    };
    w.write_all(tag.line().as_bytes())
        .map_err(|e| e.to_string())?;
    w.write_all(header.as_bytes()).map_err(|e| e.to_string())?;
    let mut expect: u64 = 0;
    let mut written = 0u64;
    let mut line = String::new();
    let fail = |msg: String| -> Result<u64, String> {
        let _ = std::fs::remove_file(&tmp);
        Err(msg)
    };
    for p in &parts {
        let mut r = BufReader::new(File::open(&p.path).map_err(|e| e.to_string())?);
        let mut n_line = 0;
        loop {
            line.clear();
            if r.read_line(&mut line).map_err(|e| e.to_string())? == 0 {
                break;
            }
            n_line += 1;
            if n_line <= 2 {
                continue;
            }
            if !line.ends_with('\n') {
                return fail(format!("merge: {}: the last line is incomplete (an interrupted run? finish it with --resume)", p.path.display()));
            }
            let row: u64 = match line.split(',').next().and_then(|s| s.parse().ok()) {
                Some(r) => r,
                None => {
                    return fail(format!(
                        "merge: {}: line {n_line} has no row number",
                        p.path.display()
                    ))
                }
            };
            if row < expect {
                return fail(format!(
                    "merge: row {row} appears twice (again in {})",
                    p.path.display()
                ));
            }
            if row > expect && !allow_gaps {
                return fail(format!(
                    "merge: rows {expect}..{row} are missing (before {}); pass --allow-gaps to merge anyway",
                    p.path.display()
                ));
            }
            expect = row + 1;
            w.write_all(line.as_bytes()).map_err(|e| e.to_string())?;
            written += 1;
        }
    }
    if expect < total && !allow_gaps {
        return fail(format!(
            "merge: rows {expect}..{total} are missing; pass --allow-gaps to merge anyway"
        ));
    }
    w.flush().map_err(|e| e.to_string())?;
    drop(w);
    std::fs::rename(&tmp, out).map_err(|e| format!("merge: {}: {e}", out.display()))?;
    Ok(written)
}
