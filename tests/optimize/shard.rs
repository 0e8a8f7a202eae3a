//! A grid of searches in shards (`optimize --shard K/N`), as a cluster runs it: each shard's
//! evaluations, validation and front files merge (`syncsweep merge`, inputs in any order, CSV
//! and Parquet mixed) into the unsharded run's byte for byte; a shard cut short resumes to
//! the uninterrupted shard; overlapping, missing, foreign and unfinished shards are refused.

use super::{optimize, write, SEARCH};
use crate::common::cli::{bin, results};
use std::path::{Path, PathBuf};

/// Three searches (ring, complete, star) of two objectives, validated against the paper's
/// gains.
fn three_searches() -> String {
    super::front::SEARCH
        .replace(
            "topology = [\"ring\", \"complete\"]",
            "topology = [\"ring\", \"complete\", \"star\"]",
        )
        .replace(
            "population = 12\ngenerations = 6",
            "population = 8\ngenerations = 4",
        )
        .replace(
            "seed = 4\n",
            "seed = 4\nreference = { \"control.kp\" = 100.0, \"control.kd\" = 20.0, \
             \"network.coupling\" = 1.0 }\n",
        )
}

fn merge(inputs: &[&Path], out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .arg("merge")
        .args(inputs)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn ok(o: &std::process::Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn refused(o: &std::process::Output) -> String {
    assert!(!o.status.success(), "not refused");
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// A run's evaluations, validation and front files, named from `stem`, `ext` their format.
fn run_files(dir: &Path, stem: &str, ext: &str) -> [PathBuf; 3] {
    [
        dir.join(format!("{stem}.{ext}")),
        dir.join(format!("{stem}.validate.{ext}")),
        dir.join(format!("{stem}-front.{ext}")),
    ]
}

#[test]
fn shards_of_a_grid_of_searches_merge_to_the_unsharded_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = write(d, "s.toml", &three_searches());
    let [whole, whole_v, whole_f] = run_files(d, "whole", "csv");
    let args = |front: &Path| -> Vec<String> {
        ["--validate", "2", "--front"]
            .iter()
            .map(|s| s.to_string())
            .chain([front.display().to_string()])
            .collect()
    };
    let a = args(&whole_f);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    ok(&optimize(&sweep, &whole, &a));
    // Two shards (searches 0..1 and 1..3), the first in CSV, the second in Parquet.
    let mut files = Vec::new();
    for (k, ext) in [(0, "csv"), (1, "parquet")] {
        let [e, v, f] = run_files(d, &format!("shard-{k}"), ext);
        let shard = format!("{k}/2");
        let a = args(&f);
        let mut a: Vec<&str> = a.iter().map(String::as_str).collect();
        a.extend(["--shard", &shard]);
        ok(&optimize(&sweep, &e, &a));
        files.push([e, v, f]);
    }
    let identity = std::fs::read_to_string(&files[0][0]).unwrap();
    assert!(
        identity
            .lines()
            .next()
            .unwrap()
            .ends_with(" searches=0..1/3"),
        "a shard says which searches it holds: {}",
        identity.lines().next().unwrap()
    );
    for (i, want) in [&whole, &whole_v, &whole_f].iter().enumerate() {
        let out = d.join(format!("merged-{i}.csv"));
        // The later shard first: the merge orders them.
        ok(&merge(&[&files[1][i], &files[0][i]], &out, &[]));
        assert_eq!(
            String::from_utf8(results(&out)).unwrap(),
            String::from_utf8(results(want)).unwrap(),
            "merged file {i} = the unsharded run's, run records aside"
        );
    }
    // Three shards of one objective (two searches: a shard of none is refused), through a
    // Parquet merge and back.
    let sweep = write(d, "one.toml", SEARCH);
    let one = d.join("one.csv");
    ok(&optimize(&sweep, &one, &[]));
    let err = refused(&optimize(&sweep, &d.join("x.csv"), &["--shard", "0/3"]));
    assert!(
        err.contains("has 2 searches") && err.contains("at most 2 shards"),
        "{err}"
    );
    let parts: Vec<PathBuf> = (0..2).map(|k| d.join(format!("one-{k}.csv"))).collect();
    for (k, p) in parts.iter().enumerate() {
        ok(&optimize(&sweep, p, &["--shard", &format!("{k}/2")]));
    }
    let pq = d.join("one.parquet");
    ok(&merge(&[&parts[0], &parts[1]], &pq, &[]));
    let back = d.join("one-back.csv");
    ok(&merge(&[&pq], &back, &[]));
    assert_eq!(
        results(&back),
        results(&one),
        "via Parquet = the unsharded run"
    );
}

#[test]
fn a_cut_shard_resumes_and_bad_shards_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = write(d, "s.toml", &three_searches());
    let shards: Vec<PathBuf> = (0..3).map(|k| d.join(format!("shard-{k}.csv"))).collect();
    for (k, p) in shards.iter().enumerate() {
        ok(&optimize(&sweep, p, &["--shard", &format!("{k}/3")]));
    }
    // What a kill leaves: the rows of some generations, the last line cut.
    let text = std::fs::read_to_string(&shards[1]).unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let cut = d.join("cut.csv");
    let half = lines.len() / 2;
    let torn = &lines[half][..lines[half].len() / 2];
    std::fs::write(&cut, format!("{}{torn}", lines[..half].concat())).unwrap();
    // Whole lines of some generations, as an interrupt leaves them: the merge refuses it
    // (nothing in its rows shows that generations are missing), or with gaps allowed merges
    // it into a file that is not finished either.
    let stopped = d.join("stopped.csv");
    std::fs::write(&stopped, lines[..half].concat()).unwrap();
    let out = d.join("m.csv");
    let err = refused(&merge(&[&shards[0], &stopped, &shards[2]], &out, &[]));
    assert!(
        err.contains("stopped.csv")
            && err.contains("interrupted search")
            && err.contains("--resume"),
        "{err}"
    );
    ok(&merge(
        &[&shards[0], &stopped, &shards[2]],
        &out,
        &["--allow-gaps"],
    ));
    let err = refused(&merge(&[&out], &d.join("again.csv"), &[]));
    assert!(err.contains("interrupted search"), "{err}");
    std::fs::remove_file(&out).unwrap();
    // A finished search's file ends with the record that says so, and resuming it changes
    // nothing.
    let finished = std::fs::read_to_string(&shards[0]).unwrap();
    assert!(
        finished
            .lines()
            .last()
            .unwrap()
            .starts_with("# run finished="),
        "{}",
        finished.lines().last().unwrap()
    );
    ok(&optimize(
        &sweep,
        &shards[0],
        &["--resume", "--shard", "0/3"],
    ));
    assert_eq!(std::fs::read_to_string(&shards[0]).unwrap(), finished);
    let err = refused(&optimize(&sweep, &cut, &["--resume", "--shard", "2/3"]));
    assert!(
        err.contains("searches=1..2/3") && err.contains("searches=2..3/3"),
        "another shard's file is not resumed: {err}"
    );
    ok(&optimize(&sweep, &cut, &["--resume", "--shard", "1/3"]));
    assert_eq!(
        results(&cut),
        results(&shards[1]),
        "resumed = uninterrupted"
    );

    let err = refused(&merge(&[&shards[0], &shards[2]], &out, &[]));
    assert!(err.contains("searches 1..2 of 3 are in none"), "{err}");
    let err = refused(&merge(&[&shards[0], &shards[1], &cut], &out, &[]));
    assert!(err.contains("searches 1..2 are in both"), "{err}");
    let whole = d.join("whole.csv");
    ok(&optimize(&sweep, &whole, &[]));
    let err = refused(&merge(&[&whole, &shards[1]], &out, &[]));
    assert!(err.contains("holds every search of its grid"), "{err}");
    // With gaps allowed, the output says which searches it holds, and is itself a shard's.
    ok(&merge(&[&shards[2], &shards[0]], &out, &["--allow-gaps"]));
    let first = std::fs::read_to_string(&out).unwrap();
    assert!(
        first
            .lines()
            .next()
            .unwrap()
            .ends_with(" searches=0..1,2..3/3"),
        "{}",
        first.lines().next().unwrap()
    );
    let all = d.join("all.csv");
    ok(&merge(&[&out, &shards[1]], &all, &[]));
    assert_eq!(
        results(&all),
        results(&whole),
        "gapped merge + its gap = whole"
    );
    let merged = std::fs::read_to_string(&all).unwrap();
    let records: Vec<&str> = merged
        .lines()
        .filter(|l| l.starts_with("# run finished="))
        .collect();
    assert!(
        records.len() == 1 && merged.lines().last() == records.first().copied(),
        "one record of a finished search, at the end: {records:?}"
    );
    // A row its shard does not hold (an edited file) is refused, naming the line.
    let text = std::fs::read_to_string(&shards[0]).unwrap();
    let edited = d.join("edited.csv");
    let h: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let s = h.iter().position(|c| *c == "opt.search").unwrap();
    let mut out_lines: Vec<String> = text.lines().map(String::from).collect();
    let row = out_lines
        .iter()
        .position(|l| !l.starts_with('#') && l.starts_with('0'))
        .unwrap();
    let mut cells: Vec<String> = out_lines[row].split(',').map(String::from).collect();
    cells[s] = "2".into();
    out_lines[row] = cells.join(",");
    std::fs::write(&edited, out_lines.join("\n") + "\n").unwrap();
    let err = refused(&merge(
        &[&edited, &shards[1], &shards[2]],
        &out,
        &["--force"],
    ));
    assert!(
        err.contains("a row of search 2") && err.contains("line"),
        "{err}"
    );
}
