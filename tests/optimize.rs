//! `syncsweep optimize`, driven as a user drives it: a search is a function of its file and
//! seed, every search of a grid advances, the reported best respects the constraints, the
//! pinned file reproduces the best rows, a killed search resumes to the uninterrupted file,
//! and bad searches are refused before any work.

mod common;
// Searches of several objectives (fronts), in a file of their own.
#[path = "optimize/front.rs"]
mod front;
// A grid of searches in shards, merged.
#[path = "optimize/shard.rs"]
mod shard;
use common::cli::{bin, read_rows as rows, results};
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Two searches (ring, path) over Kp, Kd and the coupling on three draws of mismatched robots
/// from random starts, a torque limit that binds.
const SEARCH: &str = "[sweep]\nname = \"small_search\"\n\
    [optimize]\nminimize = \"sync_iae\"\nsubject_to = [\"tau_sat_frac <= 0.05\"]\n\
    population = 6\ngenerations = 5\ndraws = 3\nseed = 11\n\
    [network]\ntopology = [\"ring\", \"path\"]\ncoupling = { from = 0.1, to = 4.0, log = true }\n\
    [control]\nkp = { from = 20.0, to = 400.0, log = true }\nkd = { from = 4.0, to = 60.0 }\n\
    [integrator]\nmethod = \"rk4\"\ndt = 0.01\nduration = 1.5\n\
    [initial]\nkind = \"random\"\nq_min = 0.0\nq_max = 6.283185307179586\n\
    [metrics]\nt_from = 0.5\n\
    [plant]\npayload = 0.1\npayload_spread = 1.0\nmass_spread = 0.1\n\
    [actuator]\ntau_max = 1.2\n";

fn optimize(sweep: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .args(["optimize", "--engine", "cpu", "--quiet", "-o"])
        .arg(out)
        .arg(sweep)
        .args(extra)
        .output()
        .unwrap()
}

fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// `syncsweep run` of a pinned `--best` file into `out`: its header and rows.
fn run_pinned(best: &Path, out: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let o = bin()
        .args(["run", "--engine", "cpu", "--quiet", "-o"])
        .arg(out)
        .arg(best)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    rows(out)
}

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_search_is_deterministic_advances_every_search_and_pins_its_best() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write(dir.path(), "s.toml", SEARCH);
    let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.csv"));
    let best = dir.path().join("best.toml");
    let o = optimize(&sweep, &a, &["--best", best.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("best of search 0 (network.topology = ring)"),
        "{err}"
    );
    assert!(
        err.contains("best of search 1 (network.topology = path)"),
        "{err}"
    );
    assert!(optimize(&sweep, &b, &[]).status.success());
    assert_eq!(results(&a), results(&b), "the same seed, the same search");
    // Its figures: the convergence of each search, a heatmap over the evaluations.
    for (args, png) in [
        (vec!["--convergence", "--color", "sync_iae"], "conv.png"),
        (
            vec![
                "--x",
                "control.kp",
                "--y",
                "control.kd",
                "--color",
                "sync_iae",
            ],
            "heat.png",
        ),
    ] {
        let out = dir.path().join(png);
        let o = bin()
            .arg("plot")
            .arg(&a)
            .args(&args)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{png}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.metadata().unwrap().len() > 10_000, "{png} is drawn");
    }

    let (h, r) = rows(&a);
    let (search, gen, cand, draw) = (
        col(&h, "opt.search"),
        col(&h, "opt.generation"),
        col(&h, "opt.candidate"),
        col(&h, "opt.draw"),
    );
    // 2 searches x 5 generations x 6 candidates x 3 draws, in that order.
    assert_eq!(r.len(), 2 * 5 * 6 * 3);
    for (i, row) in r.iter().enumerate() {
        assert_eq!(row[0], i.to_string());
        let want = [(i % 36) / 18, i / 36, (i % 18) / 3, i % 3];
        let have: Vec<usize> = [search, gen, cand, draw]
            .iter()
            .map(|&c| row[c].parse().unwrap())
            .collect();
        assert_eq!(have, want, "row {i}");
    }
    // Every candidate meets the same draws: the seeds of draw j do not depend on the candidate.
    let seed = col(&h, "plant.seed");
    for row in &r {
        let j: usize = row[draw].parse().unwrap();
        assert_eq!(row[seed], r[j][seed]);
    }

    // The best of each search: feasible, every draw within the constraint, and the pinned
    // file's rows equal its rows metric for metric.
    let (obj, feasible, sat) = (
        col(&h, "opt.objective"),
        col(&h, "opt.feasible"),
        col(&h, "tau_sat_frac"),
    );
    let best_rows = |s: usize| -> Vec<&Vec<String>> {
        let cands = r
            .iter()
            .filter(|x| x[search] == s.to_string() && x[feasible] == "true");
        let top = cands
            .min_by(|x, y| {
                let (p, q): (f64, f64) = (x[obj].parse().unwrap(), y[obj].parse().unwrap());
                p.total_cmp(&q)
            })
            .expect("a feasible candidate");
        r.iter()
            .filter(|x| x[search] == top[search] && x[gen] == top[gen] && x[cand] == top[cand])
            .collect()
    };
    let out = dir.path().join("best.csv");
    let (bh, br) = run_pinned(&best, &out);
    assert_eq!(br.len(), 2 * 3);
    let metrics = [
        "sync_err_max",
        "sync_iae",
        "tau_peak",
        "tau_rms",
        "tau_sat_frac",
        "steps",
        "status",
    ];
    for s in 0..2 {
        let mine = best_rows(s);
        assert_eq!(mine.len(), 3);
        for (j, row) in mine.iter().enumerate() {
            assert!(row[sat].parse::<f64>().unwrap() <= 0.05);
            let pinned = &br[s * 3 + j];
            for m in metrics.iter().chain(&[
                "control.kp",
                "control.kd",
                "network.coupling",
                "plant.seed",
                "initial.seed",
            ]) {
                assert_eq!(
                    row[col(&h, m)],
                    pinned[col(&bh, m)],
                    "search {s} draw {j}: {m}"
                );
            }
        }
    }
}

#[cfg(unix)]
#[test]
fn a_killed_search_resumes_to_the_uninterrupted_file() {
    let dir = tempfile::tempdir().unwrap();
    // Long enough to be killed part-way: 12 generations of 2 x 8 candidates x 4 draws.
    let text = SEARCH
        .replace(
            "population = 6\ngenerations = 5\ndraws = 3",
            "population = 8\ngenerations = 12\ndraws = 4",
        )
        .replace("duration = 1.5", "duration = 3.0");
    let sweep = write(dir.path(), "s.toml", &text);
    let whole = dir.path().join("whole.csv");
    assert!(optimize(&sweep, &whole, &["--threads", "1"])
        .status
        .success());
    let total = rows(&whole).1.len();
    let cut = dir.path().join("cut.csv");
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
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once two generations (128 rows) are on disk.
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(60) {
        let n = std::fs::read_to_string(&cut)
            .map(|t| t.lines().filter(|l| !l.starts_with('#')).count())
            .unwrap_or(0);
        if n > 128 {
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
    let o = optimize(&sweep, &cut, &["--resume", "--threads", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("replayed="));
    assert_eq!(results(&cut), results(&whole), "resumed = uninterrupted");
}

#[test]
fn baselines_and_a_budget_run_and_stay_within_it() {
    let dir = tempfile::tempdir().unwrap();
    for method in ["random", "sobol", "cmaes"] {
        let text = SEARCH.replace("generations = 5", "budget = 100").replace(
            "population = 6",
            &format!("population = 6\nmethod = \"{method}\""),
        );
        let sweep = write(dir.path(), &format!("{method}.toml"), &text);
        let out = dir.path().join(format!("{method}.parquet"));
        let o = optimize(&sweep, &out, &[]);
        assert!(
            o.status.success(),
            "{method}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // Parquet, its journal gone once the search ends; 100 evaluations per search at
        // most: 5 generations of 6 candidates x 3 draws = 90.
        let journal = dir.path().join(format!("{method}.parquet.partial.rows"));
        assert!(out.exists() && !journal.exists());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("evaluations=180 "), "{method}: {err}");
    }
}

#[test]
fn bad_searches_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    for (text, parts) in [
        (
            SEARCH.replace("minimize = \"sync_iae\"", "minimize = \"sync_iea\""),
            &[
                "s.toml",
                "optimize.minimize",
                "unknown metric",
                "did you mean sync_iae?",
            ][..],
        ),
        (
            SEARCH.replace("\"tau_sat_frac <= 0.05\"", "\"tau_sat_frac == 0.05\""),
            &["optimize.subject_to", "operator `==`", "<="],
        ),
        (
            SEARCH.replace("\"tau_sat_frac <= 0.05\"", "\"tau_sat_frac =< 0.05\""),
            &["optimize.subject_to", "operator `=<`", "write `<=`"],
        ),
        (
            SEARCH.replace("\"tau_sat_frac <= 0.05\"", "\"tau_sat_fac <= 0.05\""),
            &["optimize.subject_to", "did you mean tau_sat_frac?"],
        ),
        (
            SEARCH.replace("minimize = \"sync_iae\"", "minimise = \"sync_iae\""),
            &["optimize.minimise", "did you mean minimize?"],
        ),
        (
            SEARCH.replace("generations = 5", "budget = 0"),
            &["optimize.budget", ">= 1"],
        ),
        (
            SEARCH.replace(
                "minimize = \"sync_iae\"",
                "minimize = \"sync_iae\"\nmaximize = \"tau_rms\"",
            ),
            &["optimize.maximize", "not both"],
        ),
        (
            SEARCH
                .replace(
                    "coupling = { from = 0.1, to = 4.0, log = true }",
                    "coupling = 1.0",
                )
                .replace("kp = { from = 20.0, to = 400.0, log = true }", "kp = 100.0")
                .replace("kd = { from = 4.0, to = 60.0 }", "kd = 20.0"),
            &["optimize", "nothing to search", "range without steps"],
        ),
        (
            SEARCH.replace(
                "name = \"small_search\"",
                "name = \"small_search\"\nreplicates = 2",
            ),
            &["sweep.replicates", "optimize.draws"],
        ),
    ] {
        let sweep = write(dir.path(), "s.toml", &text);
        let o = optimize(&sweep, &out, &[]);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        for p in parts {
            assert!(err.contains(p), "{err:?} lacks {p:?}");
        }
        assert!(!out.exists(), "refused before any work: {err}");
    }
    // A search file is not a sweep, and a sweep is not a search.
    let sweep = write(dir.path(), "s.toml", SEARCH);
    let o = bin()
        .args(["run", "--quiet", "-o"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("syncsweep optimize"));
    let plain = write(dir.path(), "p.toml", "[control]\nkp = [50.0, 100.0]\n");
    let o = optimize(&plain, &out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no [optimize]"));
    // An existing file is refused without --force or --resume.
    std::fs::write(&out, "precious\n").unwrap();
    let o = optimize(&sweep, &out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "precious\n");
}

#[test]
fn validate_writes_the_held_out_rows_that_the_pinned_file_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let text = SEARCH.replace(
        "seed = 11\n",
        "seed = 11\nreference = { \"control.kp\" = 100.0, \"control.kd\" = 20.0, \"network.coupling\" = 1.0 }\n",
    );
    let sweep = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("e.csv");
    let best = dir.path().join("best.toml");
    let b = best.to_str().unwrap();
    let args = ["--validate", "4", "--best", b, "--best-draws", "validate"];
    let o = optimize(&sweep, &out, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let file = dir.path().join("e.validate.csv");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("e.validate.csv"), "{err}");
    let (vh, v) = rows(&file);
    // Two searches, each its best then (after every best) its reference, 4 draws each.
    assert_eq!(v.len(), 2 * 2 * 4);
    let role = col(&vh, "opt.role");
    assert_eq!(v[0][role], "best");
    assert_eq!(v[15][role], "reference");
    let draw = col(&vh, "opt.draw");
    assert_eq!(v[0][draw], "3", "the held-out draws follow the search's 3");
    // The pinned file gives the same rows again.
    let again = dir.path().join("again.csv");
    let (ah, a) = run_pinned(&best, &again);
    for m in ["sync_iae", "tau_sat_frac", "tau_rms", "status"] {
        let (x, y) = (col(&vh, m), col(&ah, m));
        let vm: Vec<&String> = v.iter().map(|r| &r[x]).collect();
        let am: Vec<&String> = a.iter().map(|r| &r[y]).collect();
        assert_eq!(vm, am, "{m}");
    }
    // A second search into the same file refuses the validation file before any work.
    let o = optimize(&sweep, &dir.path().join("other.csv"), &["--validate", "4"]);
    assert!(o.status.success());
    let o = optimize(&sweep, &dir.path().join("other.csv"), &["--validate", "4"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("already exists"), "{err}");
}

#[test]
fn summary_of_an_evaluations_file_ranks_candidates_not_rows() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write(dir.path(), "s.toml", SEARCH);
    let out = dir.path().join("e.csv");
    let o = optimize(&sweep, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bin()
        .args(["summary", "--top", "2"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("a search's evaluations: 2 searches, 5 generations, 60 candidates on 3 draws each (180 evaluations)"),
        "{s}"
    );
    assert!(s.contains("objective sync_iae (m s), minimised"), "{s}");
    assert!(s.contains("network.topology = ring: 30 candidates"), "{s}");
    assert!(s.contains("network.topology = path: 30 candidates"), "{s}");
    assert!(!s.contains("rows 0..0 of 0"), "{s}");
    // Each search's first line is its best: feasible, with the smallest objective of them.
    let (h, r) = rows(&out);
    let (search, objective, feasible) = (
        col(&h, "opt.search"),
        col(&h, "opt.objective"),
        col(&h, "opt.feasible"),
    );
    let best = r
        .iter()
        .filter(|x| x[search] == "0" && x[feasible] == "true")
        .filter_map(|x| x[objective].parse::<f64>().ok())
        .fold(f64::INFINITY, f64::min);
    let first = s
        .lines()
        .skip_while(|l| !l.starts_with("network.topology = ring"))
        .nth(2)
        .unwrap();
    let shown = syncsweep::output::summary::number(best);
    assert!(
        first.contains(&format!("{shown} m s")) && first.contains(" yes "),
        "{first} vs {best}"
    );
}

#[test]
fn figures_of_an_evaluations_file_draw_candidates_per_search_named_by_their_grid_point() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = write(dir.path(), "s.toml", SEARCH);
    let out = dir.path().join("e.csv");
    assert!(optimize(&sweep, &out, &[]).status.success());
    let conv = dir.path().join("conv.svg");
    let o = bin()
        .args([
            "plot",
            "--convergence",
            "--color",
            "sync_iae",
            "--color-scale",
            "log",
            "-o",
        ])
        .arg(&conv)
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&conv).unwrap();
    assert!(svg.contains("log scale"), "the log scale asked for");
    assert!(svg.contains("network.topology = ring") && svg.contains("network.topology = path"));
    let scatter = dir.path().join("kp_kd.svg");
    let o = bin()
        .args([
            "plot",
            "--x",
            "control.kp",
            "--y",
            "control.kd",
            "--color",
            "sync_iae",
            "-o",
        ])
        .arg(&scatter)
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&scatter).unwrap();
    // One panel per search, one point per candidate (30 each, not 90 rows of draws).
    // (The titles wrap: their words are looked for, not a whole line.)
    assert!(svg.contains("network.topology = ring: candidates"), "ring");
    assert!(svg.contains("network.topology = path: candidates"), "path");
    assert_eq!(
        svg.matches("(30 rows of e.csv").count(),
        2,
        "30 candidates each"
    );
    assert!(!svg.contains("90 rows"), "draws are not points");
}

#[test]
fn wilson_intervals_equal_scipys() {
    // tests/fixtures/wilson.csv: scipy.stats.binomtest(k, n).proportion_ci(method="wilson").
    let text = include_str!("fixtures/wilson.csv");
    let mut cases = 0;
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (k, n) = (v[0] as usize, v[1] as usize);
        let (lo, hi) = syncsweep::stats::wilson(k, n);
        assert!(
            (lo - v[2]).abs() < 1e-12,
            "{k} of {n}: low {lo} vs SciPy's {}",
            v[2]
        );
        assert!(
            (hi - v[3]).abs() < 1e-12,
            "{k} of {n}: high {hi} vs SciPy's {}",
            v[3]
        );
        // Its closed form: the interval's ends solve (k/n - p)^2 = z^2 p (1 - p) / n.
        let (p, z) = (k as f64 / n as f64, 1.959_963_984_540_054_f64);
        for e in [lo, hi] {
            if e > 0.0 && e < 1.0 {
                let gap = (p - e).powi(2) - z * z * e * (1.0 - e) / n as f64;
                assert!(gap.abs() < 1e-12, "{k} of {n}: {e} leaves {gap}");
            }
        }
        cases += 1;
    }
    assert_eq!(cases, 104);
}

/// The CVaR of `x` at level `a` when minimising, by Rockafellar and Uryasev's minimum over the
/// draws: `min_c c + sum (x - c)+ / ((1 - a) n)`.
fn cvar_ru(x: &[f64], a: f64) -> f64 {
    let m = (1.0 - a) * x.len() as f64;
    x.iter()
        .map(|&c| c + x.iter().map(|&v| (v - c).max(0.0)).sum::<f64>() / m)
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_risk_aware_search_scores_cvar_and_a_chance_constraint_from_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    // Four draws, cvar:0.5 (the mean of the worse two), the constraint on 3 of 4 draws, motors
    // weak enough that it binds on some draws of some candidates.
    let text = SEARCH
        .replace(
            "draws = 3\n",
            "draws = 4\naggregate = \"cvar:0.5\"\nchance = 0.75\n",
        )
        .replace("generations = 5\n", "generations = 4\n")
        .replace("tau_max = 1.2\n", "tau_max = 0.7\n");
    let sweep = write(dir.path(), "s.toml", &text);
    let out = dir.path().join("e.csv");
    let o = optimize(&sweep, &out, &["--validate", "8"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, r) = rows(&out);
    let c = |n: &str| col(&h, n);
    let (obj, viol, feas, iae, sat, status) = (
        c("opt.objective"),
        c("opt.violation"),
        c("opt.feasible"),
        c("sync_iae"),
        c("tau_sat_frac"),
        c("status"),
    );
    let mut saved_by_chance = 0;
    for cand in r.chunks(4) {
        let ok = cand.iter().all(|row| row[status] == "ok");
        let x: Vec<f64> = cand.iter().map(|row| row[iae].parse().unwrap()).collect();
        let want = cvar_ru(&x, 0.5);
        let have: f64 = cand[0][obj].parse().unwrap();
        assert!(
            (have - want).abs() <= 1e-12 * want,
            "objective {have} vs CVaR {want}"
        );
        let short: Vec<f64> = cand
            .iter()
            .map(|row| (row[sat].parse::<f64>().unwrap() - 0.05).max(0.0))
            .collect();
        let broken = short.iter().filter(|&&s| s > 0.0).count();
        let worst = short.iter().cloned().fold(0.0, f64::max);
        let want_violation = short.iter().sum::<f64>() - worst;
        let have_violation: f64 = cand[0][viol].parse().unwrap();
        if ok {
            assert!(
                (have_violation - want_violation).abs() < 1e-12,
                "{have_violation} vs {want_violation}"
            );
            assert_eq!(
                cand[0][feas] == "true",
                broken <= 1,
                "one draw in four may break it"
            );
            saved_by_chance += (broken == 1) as usize;
        }
    }
    assert!(
        saved_by_chance > 0,
        "some candidate breaks the constraint on one draw only"
    );
    // --validate: per best, the share of the 8 held-out draws that kept the constraint, counted
    // from the validation file, and its Wilson interval.
    let err = String::from_utf8_lossy(&o.stderr);
    let (vh, v) = rows(&dir.path().join("e.validate.csv"));
    for s in 0..2 {
        let kept = v
            .iter()
            .filter(|row| row[col(&vh, "opt.search")] == s.to_string())
            .filter(|row| {
                row[col(&vh, "status")] == "ok"
                    && row[col(&vh, "tau_sat_frac")].parse::<f64>().unwrap() <= 0.05
            })
            .count();
        let (lo, hi) = syncsweep::stats::wilson(kept, 8);
        let line = err
            .lines()
            .find(|l| l.starts_with(&format!("best of search {s}")))
            .unwrap();
        let want = format!(
            "tau_sat_frac <= 0.05 on {kept} of 8 ({:.1} %, Wilson 95 % {:.1} to {:.1} %)",
            100.0 * kept as f64 / 8.0,
            100.0 * lo,
            100.0 * hi
        );
        assert!(line.contains(&want), "{line}\nlacks {want}");
    }
}
