//! Searches of two objectives (`syncsweep optimize`, NSGA-II), driven as a user drives them:
//! the front is feasible, mutually non-dominated, and no feasible evaluation dominates a
//! point of it; each generation's `opt.rank` and `opt.crowding` are its fronts and crowding;
//! the pinned file reproduces the front's rows; a killed search resumes to the uninterrupted
//! evaluations file and front byte for byte; the figures are drawn.

use super::{col, optimize, run_pinned};
use crate::common::cli::{bin, read_rows as rows, results};
use std::collections::BTreeMap;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Two searches (ring, complete) over Kp, Kd and the coupling: synchronisation against
/// effort, on three draws of mismatched robots from random starts, under a saturation limit.
pub(super) const SEARCH: &str = "[sweep]\nname = \"front_search\"\n\
    [optimize]\nminimize = [\"sync_iae\", \"tau_rms\"]\nsubject_to = [\"tau_sat_frac <= 0.05\"]\n\
    population = 12\ngenerations = 6\ndraws = 3\nseed = 4\n\
    [network]\ntopology = [\"ring\", \"complete\"]\ncoupling = { from = 0.1, to = 4.0, log = true }\n\
    [control]\nkp = { from = 20.0, to = 2000.0, log = true }\nkd = { from = 4.0, to = 120.0 }\n\
    [integrator]\nmethod = \"rk4\"\ndt = 0.01\nduration = 1.5\n\
    [initial]\nkind = \"random\"\nq_min = 0.0\nq_max = 6.283185307179586\n\
    [metrics]\nt_from = 0.5\n\
    [plant]\npayload = 0.1\npayload_spread = 1.0\nmass_spread = 0.1\n\
    [actuator]\ntau_max = 1.0\n";

/// `a` dominates `b` (both minimised), written here from the definition.
fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// A candidate of the evaluations file: (search, generation, candidate) -> its objectives, its
/// violation, its rank and crowding cells, and its search keys' cells.
type Cand = (Vec<f64>, f64, String, String, Vec<String>);
type Cands = BTreeMap<(u64, u64, u64), Cand>;

fn candidates(h: &[String], r: &[Vec<String>]) -> Cands {
    let c = |n: &str| col(h, n);
    let keys = [c("control.kp"), c("control.kd"), c("network.coupling")];
    let mut out = Cands::new();
    for row in r {
        let id: Vec<u64> = ["opt.search", "opt.generation", "opt.candidate"]
            .iter()
            .map(|n| row[c(n)].parse().unwrap())
            .collect();
        let objectives = ["opt.minimize.sync_iae", "opt.minimize.tau_rms"]
            .iter()
            .map(|n| row[c(n)].parse().unwrap_or(f64::INFINITY))
            .collect();
        out.entry((id[0], id[1], id[2])).or_insert((
            objectives,
            row[c("opt.violation")].parse().unwrap(),
            row[c("opt.rank")].clone(),
            row[c("opt.crowding")].clone(),
            keys.iter().map(|&k| row[k].clone()).collect(),
        ));
    }
    out
}

#[test]
fn the_front_is_feasible_non_dominated_and_reproduced_by_the_pinned_file() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("s.toml");
    std::fs::write(&sweep, SEARCH).unwrap();
    let (out, front, best) = (
        dir.path().join("e.csv"),
        dir.path().join("front.csv"),
        dir.path().join("best.toml"),
    );
    let args = [
        "--front",
        front.to_str().unwrap(),
        "--best",
        best.to_str().unwrap(),
    ];
    let o = optimize(&sweep, &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("front of search 0 (network.topology = ring)"),
        "{err}"
    );
    assert!(err.contains("1.1x the first generation's nadir"), "{err}");
    let (h, r) = rows(&out);
    assert_eq!(r.len(), 2 * 6 * 12 * 3);
    let cands = candidates(&h, &r);
    // Each generation's opt.rank: peel the generation's candidates by constraint domination
    // (feasible first by objectives, infeasible ones by violation); its crowding infinite at
    // a front's ends.
    for s in 0..2u64 {
        for g in 0..6u64 {
            let gen: Vec<(&u64, &Cand)> = cands
                .iter()
                .filter(|(k, _)| k.0 == s && k.1 == g)
                .map(|(k, v)| (&k.2, v))
                .collect();
            let beats = |a: &(Vec<f64>, f64), b: &(Vec<f64>, f64)| match (a.1 == 0.0, b.1 == 0.0) {
                (true, false) => true,
                (false, true) => false,
                (false, false) => a.1 < b.1,
                (true, true) => dominates(&a.0, &b.0),
            };
            let mut left: Vec<usize> = (0..gen.len()).collect();
            let mut level = 0;
            while !left.is_empty() {
                let now: Vec<usize> = left
                    .iter()
                    .copied()
                    .filter(|&i| {
                        !left.iter().any(|&j| {
                            beats(
                                &(gen[j].1 .0.clone(), gen[j].1 .1),
                                &(gen[i].1 .0.clone(), gen[i].1 .1),
                            )
                        })
                    })
                    .collect();
                for &i in &now {
                    assert_eq!(
                        gen[i].1 .2,
                        level.to_string(),
                        "search {s} gen {g} cand {}",
                        gen[i].0
                    );
                }
                if now.len() > 2 {
                    let ends = now.iter().filter(|&&i| gen[i].1 .3 == "inf").count();
                    assert!(ends >= 2, "a front's two ends are infinitely crowded");
                }
                left.retain(|i| !now.contains(i));
                level += 1;
            }
        }
    }
    // The front file: every feasible candidate that no feasible candidate dominates, once.
    let (fh, f) = rows(&front);
    assert_eq!(
        &fh[..2],
        ["opt.search", "network.topology"],
        "the search, then its grid point"
    );
    let fc = |n: &str| col(&fh, n);
    let mut expected: Vec<(u64, u64, u64)> = Vec::new();
    for (k, v) in &cands {
        let feasible = v.1 == 0.0;
        let beaten = cands
            .iter()
            .any(|(j, w)| j.0 == k.0 && w.1 == 0.0 && dominates(&w.0, &v.0));
        let copy = expected.iter().any(|e| e.0 == k.0 && cands[e].0 == v.0);
        if feasible && !beaten && !copy {
            expected.push(*k);
        }
    }
    let mut listed: Vec<(u64, u64, u64)> = f
        .iter()
        .map(|row| {
            (
                row[fc("opt.search")].parse().unwrap(),
                row[fc("opt.generation")].parse().unwrap(),
                row[fc("opt.candidate")].parse().unwrap(),
            )
        })
        .collect();
    listed.sort();
    expected.sort();
    assert_eq!(listed, expected);
    for row in &f {
        let id = (
            row[fc("opt.search")].parse().unwrap(),
            row[fc("opt.generation")].parse().unwrap(),
            row[fc("opt.candidate")].parse().unwrap(),
        );
        let (objectives, violation, _, _, keys) = &cands[&id];
        assert_eq!(*violation, 0.0, "a front point is feasible");
        let mine: Vec<f64> = ["opt.minimize.sync_iae", "opt.minimize.tau_rms"]
            .iter()
            .map(|n| row[fc(n)].parse().unwrap())
            .collect();
        assert_eq!(
            &mine, objectives,
            "its aggregates are the evaluations file's"
        );
        assert_eq!(
            [
                &row[fc("control.kp")],
                &row[fc("control.kd")],
                &row[fc("network.coupling")]
            ],
            [&keys[0], &keys[1], &keys[2]]
        );
    }
    for s in ["0", "1"] {
        let knees = f
            .iter()
            .filter(|row| row[fc("opt.search")] == s && row[fc("opt.knee")] == "true")
            .count();
        assert_eq!(knees, 1, "one knee per search");
    }
    // The pinned file runs the front's points on the search's draws: their rows again.
    let again = dir.path().join("again.csv");
    let (ah, a) = run_pinned(&best, &again);
    assert_eq!(a.len(), f.len() * 3);
    let key_cols = [
        "network.topology",
        "control.kp",
        "control.kd",
        "network.coupling",
    ];
    let point_of = |row: &Vec<String>, head: &[String]| -> Vec<String> {
        key_cols.iter().map(|k| row[col(head, k)].clone()).collect()
    };
    for id in &listed {
        let mine: Vec<&Vec<String>> = r
            .iter()
            .filter(|row| {
                (
                    row[col(&h, "opt.search")].parse::<u64>().unwrap(),
                    row[col(&h, "opt.generation")].parse::<u64>().unwrap(),
                    row[col(&h, "opt.candidate")].parse::<u64>().unwrap(),
                ) == *id
            })
            .collect();
        let point = point_of(mine[0], &h);
        let theirs: Vec<&Vec<String>> =
            a.iter().filter(|row| point_of(row, &ah) == point).collect();
        assert_eq!(theirs.len(), 3, "point {id:?} is pinned on its three draws");
        let m = |rows: &[&Vec<String>], head: &[String]| -> Vec<String> {
            rows.iter()
                .map(|row| row[col(head, "sync_iae")].clone())
                .collect()
        };
        assert_eq!(m(&mine, &h), m(&theirs, &ah), "point {id:?}'s rows");
    }
    // Its figures: the hypervolume against evaluations, the front in two objectives.
    for (file, args, png) in [
        (&out, vec!["--convergence"], "conv.png"),
        (
            &front,
            vec!["--x", "sync_iae", "--y", "tau_rms"],
            "front.png",
        ),
    ] {
        let png = dir.path().join(png);
        let o = bin()
            .arg("plot")
            .arg(file)
            .args(&args)
            .arg("-o")
            .arg(&png)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(png.metadata().unwrap().len() > 10_000);
    }
    // And the summary of the evaluations file names each search's front as optimize did.
    let o = bin().arg("summary").arg(&out).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    for s in 0..2 {
        let n = f
            .iter()
            .filter(|row| row[fc("opt.search")] == s.to_string())
            .count();
        assert!(text.contains(&format!("a front of {n} points")), "{text}");
    }
}

#[test]
fn a_killed_search_of_two_objectives_resumes_to_the_same_evaluations_and_front() {
    let dir = tempfile::tempdir().unwrap();
    let text = SEARCH
        .replace("generations = 6", "generations = 14")
        .replace("duration = 1.5", "duration = 3.0");
    let sweep = dir.path().join("s.toml");
    std::fs::write(&sweep, text).unwrap();
    let (whole, whole_front) = (dir.path().join("whole.csv"), dir.path().join("wf.csv"));
    let o = optimize(
        &sweep,
        &whole,
        &["--threads", "1", "--front", whole_front.to_str().unwrap()],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let total = rows(&whole).1.len();
    let (cut, cut_front) = (dir.path().join("cut.csv"), dir.path().join("cf.csv"));
    let mut child = bin()
        .args([
            "optimize",
            "--engine",
            "cpu",
            "--quiet",
            "--threads",
            "1",
            "-o",
        ])
        .arg(&cut)
        .arg(&sweep)
        .arg("--front")
        .arg(&cut_front)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Killed once three generations (216 rows) are on disk.
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        let n = std::fs::read_to_string(&cut)
            .map(|t| t.lines().filter(|l| !l.starts_with('#')).count())
            .unwrap_or(0);
        if n > 216 {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let st = std::process::Command::new("kill")
        .args(["-KILL", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    assert!(!child.wait().unwrap().success());
    let kept = rows(&cut).1.len();
    assert!(kept > 0 && kept < total, "kept {kept} of {total}");
    assert!(
        !cut_front.exists(),
        "a front is written when the search ends"
    );
    let o = optimize(
        &sweep,
        &cut,
        &[
            "--resume",
            "--threads",
            "1",
            "--front",
            cut_front.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&cut), results(&whole), "resumed = uninterrupted");
    assert_eq!(results(&cut_front), results(&whole_front), "the same front");
}

#[test]
fn searches_of_several_objectives_are_refused_where_they_cannot_mean_it() {
    let dir = tempfile::tempdir().unwrap();
    let one = SEARCH.replace(
        "minimize = [\"sync_iae\", \"tau_rms\"]",
        "minimize = \"sync_iae\"",
    );
    let sweep = dir.path().join("one.toml");
    std::fs::write(&sweep, one).unwrap();
    let front = dir.path().join("f.csv");
    let o = optimize(
        &sweep,
        &dir.path().join("e.csv"),
        &["--front", front.to_str().unwrap()],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--front") && err.contains("one objective"),
        "{err}"
    );
    assert!(
        !dir.path().join("e.csv").exists(),
        "refused before any work"
    );
    let cm = SEARCH.replace("seed = 4\n", "seed = 4\nmethod = \"cmaes\"\n");
    let sweep = dir.path().join("cm.toml");
    std::fs::write(&sweep, cm).unwrap();
    let o = optimize(&sweep, &dir.path().join("e2.csv"), &[]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("optimize.method") && err.contains("nsga2"),
        "{err}"
    );
}

#[test]
fn a_front_is_validated_point_by_point_with_one_reference_per_search() {
    let dir = tempfile::tempdir().unwrap();
    let text = SEARCH.replace(
        "seed = 4\n",
        "seed = 4\nreference = { \"control.kp\" = 100.0, \"control.kd\" = 20.0, \"network.coupling\" = 1.0 }\n",
    );
    let sweep = dir.path().join("s.toml");
    std::fs::write(&sweep, text).unwrap();
    let (out, front, best) = (
        dir.path().join("e.csv"),
        dir.path().join("front.csv"),
        dir.path().join("best.toml"),
    );
    let b = best.to_str().unwrap();
    let args = [
        "--validate",
        "3",
        "--front",
        front.to_str().unwrap(),
        "--best",
        b,
        "--best-draws",
        "validate",
    ];
    let o = optimize(&sweep, &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let points = rows(&front).1.len();
    let err = String::from_utf8_lossy(&o.stderr);
    let lines = err.lines().filter(|l| l.starts_with("  point ")).count();
    assert_eq!(lines, points, "every front point on the held-out draws");
    assert_eq!(
        err.lines()
            .filter(|l| l.contains("the reference there"))
            .count(),
        points
    );
    let (vh, v) = rows(&dir.path().join("e.validate.csv"));
    let role = col(&vh, "opt.role");
    assert_eq!(v.iter().filter(|r| r[role] == "best").count(), points * 3);
    assert_eq!(
        v.iter().filter(|r| r[role] == "reference").count(),
        2 * 3,
        "once per search"
    );
    // The pinned file gives the validation rows again, in order.
    let again = dir.path().join("again.csv");
    let (ah, a) = run_pinned(&best, &again);
    let m = |h: &[String], r: &[Vec<String>]| -> Vec<String> {
        r.iter().map(|x| x[col(h, "sync_iae")].clone()).collect()
    };
    assert_eq!(m(&vh, &v), m(&ah, &a));
}

#[test]
fn a_given_reference_point_is_the_corner_of_the_summary_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let text = SEARCH
        .replace("seed = 4\n", "seed = 4\nreference_point = [0.2, 3.0]\n")
        .replace("generations = 6", "generations = 3");
    let sweep = super::write(dir.path(), "s.toml", &text);
    let out = dir.path().join("e.csv");
    // Not quiet: the progress lines give the search's own hypervolumes.
    let o = bin()
        .args(["optimize", "--engine", "cpu", "-o"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    let last = err
        .lines()
        .rfind(|l| l.starts_with("optimize: generation 3,"))
        .unwrap_or_else(|| panic!("{err}"));
    let theirs: Vec<f64> = last
        .split('(')
        .skip(1)
        .filter_map(|p| p.split(')').next()?.parse().ok())
        .collect();
    assert_eq!(theirs.len(), 2, "{last}");
    let summary = |p: &std::path::Path| {
        let o = bin().arg("summary").arg(p).output().unwrap();
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let text = summary(&out);
    let ours: Vec<f64> = text
        .split("hypervolume ")
        .skip(1)
        .filter_map(|p| p.split(' ').next()?.parse().ok())
        .collect();
    assert_eq!(ours.len(), 2, "{text}");
    for (a, b) in ours.iter().zip(&theirs) {
        assert!(
            (a - b).abs() <= 1e-3 * b.abs(),
            "summary {a} against the search's {b}"
        );
    }
    assert!(text.contains("(from reference_point [0.2, 3])"), "{text}");
    // Away from its search file, the summary measures from the nadir, and says so.
    std::fs::rename(&sweep, dir.path().join("moved.toml")).unwrap();
    assert!(summary(&out).contains("(from 1.1x the first generation's nadir)"));
}
