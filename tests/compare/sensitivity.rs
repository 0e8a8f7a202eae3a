//! `syncsweep sensitivity`, driven as a user drives it: the samples are Saltelli's rows (and
//! Morris's trajectories) in SALib's order, read from the file alone; the indices are the
//! estimators on those rows, per grid point; shards merged and resumed give the unsharded
//! files; rows that are not ok refuse the analysis unless whole base samples are dropped.

use crate::common::cli::{bin, read_rows, results};
use std::path::Path;
use syncsweep::sweep::{Design, Sweep};

/// Two grid points (ring, star) over three factors (Kp log, Kd, the coupling), robots that
/// differ (payload spread), a short run.
const SOBOL: &str = "[sweep]\nname = \"sa\"\n\
    [sensitivity]\nmethod = \"sobol\"\nsamples = 8\nsecond_order = true\nseed = 5\n\
    metrics = [\"sync_iae\", \"track_err_final\"]\nbootstrap = 200\n\
    [network]\nrobots = 4\ntopology = [\"ring\", \"star\"]\ncoupling = { from = 0.0, to = 2.0 }\n\
    [control]\nkp = { from = 25.0, to = 400.0, log = true }\nkd = { from = 5.0, to = 30.0 }\n\
    [integrator]\nmethod = \"rk4\"\ndt = 0.01\nduration = 1.0\n\
    [plant]\nmode = \"plant\"\npayload = 0.1\npayload_spread = 0.8\nseed = 2\n";

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    bin().arg("sensitivity").args(args).output().unwrap()
}

fn ok(o: &std::process::Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn refused(o: &std::process::Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "expected a refusal, got\n{err}");
    err
}

/// Column `name` of `rows` as numbers (empty cells as NaN).
fn numbers(h: &[String], rows: &[Vec<String>], name: &str) -> Vec<f64> {
    let c = h
        .iter()
        .position(|x| x == name)
        .unwrap_or_else(|| panic!("{name}"));
    rows.iter()
        .map(|r| r[c].parse().unwrap_or(f64::NAN))
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn sobol_samples_are_saltellis_rows_and_the_indices_their_estimators() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "sa.toml", SOBOL);
    let (samples, indices) = (dir.path().join("s.csv"), dir.path().join("i.csv"));
    let err = ok(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        samples.as_os_str(),
        "--indices".as_ref(),
        indices.as_os_str(),
    ]));
    assert!(err.contains("by ST:"), "{err}");
    let (h, rows) = read_rows(&samples);
    // 2 grid points x 8 base samples x (2 x 3 + 2) rows, in row order.
    assert_eq!(rows.len(), 2 * 8 * 8);
    let factors = ["network.coupling", "control.kp", "control.kd"];
    let x: Vec<Vec<f64>> = factors.iter().map(|f| numbers(&h, &rows, f)).collect();
    // The ranges' unit coordinates (Kp in log space).
    let unit = |j: usize, v: f64| match j {
        0 => v / 2.0,
        1 => (v / 25.0).ln() / (400.0f64 / 25.0).ln(),
        _ => (v - 5.0) / 25.0,
    };
    // SALib's order, from the cells alone: per base sample A, AB_1..AB_3, BA_1..BA_3, B, where
    // AB_j is A with factor j from B and BA_j is B with factor j from A.
    for base in 0..16 {
        let r = |k: usize| base * 8 + k;
        let (a, b) = (r(0), r(7));
        for j in 0..3 {
            assert_ne!(x[j][a], x[j][b], "A and B differ in {}", factors[j]);
            for i in 0..3 {
                let (ab, ba) = (x[i][r(1 + j)], x[i][r(4 + j)]);
                let (want_ab, want_ba) = if i == j {
                    (x[i][b], x[i][a])
                } else {
                    (x[i][a], x[i][b])
                };
                assert_eq!(
                    (ab, ba),
                    (want_ab, want_ba),
                    "base {base}, AB/BA_{j}, {}",
                    factors[i]
                );
            }
        }
    }
    // Both grid points share the base samples; A and B are the sequence's halves.
    let sweep = Sweep::from_file(&file).unwrap();
    let Design::Saltelli { seed, .. } = sweep.design else {
        panic!("{:?}", sweep.design)
    };
    let want = syncsweep::stats::sobol::saltelli_rows(8, 3, true, seed);
    for (k, w) in want.iter().enumerate() {
        for g in 0..2 {
            for j in 0..3 {
                let got = unit(j, x[j][g * 64 + k]);
                assert!(
                    close(got, w[j], 1e-12),
                    "row {k}, {}: {got} vs {}",
                    factors[j],
                    w[j]
                );
            }
        }
    }
    // The indices: the estimators on the metric's column, per grid point.
    let (ih, irows) = read_rows(&indices);
    let col = |n: &str| ih.iter().position(|c| c == n).unwrap();
    assert_eq!(
        &ih[..4],
        ["network.topology", "metric", "parameter", "parameter_2"]
    );
    // 2 points x 2 metrics x (3 factors + 3 pairs).
    assert_eq!(irows.len(), 2 * 2 * 6);
    for (g, topo) in ["ring", "star"].iter().enumerate() {
        for metric in ["sync_iae", "track_err_final"] {
            let y: Vec<f64> = numbers(&h, &rows, metric)[g * 64..(g + 1) * 64].to_vec();
            let s = syncsweep::stats::sobol::analyze(&y, 3, true, (0, 0.95, 0)).unwrap();
            let mine: Vec<&Vec<String>> = irows
                .iter()
                .filter(|r| r[col("network.topology")] == *topo && r[col("metric")] == metric)
                .collect();
            for (j, f) in factors.iter().enumerate() {
                let r = mine
                    .iter()
                    .find(|r| r[col("parameter")] == *f && r[col("parameter_2")].is_empty())
                    .unwrap();
                let v = |c: &str| r[col(c)].parse::<f64>().unwrap();
                assert_eq!(
                    (v("S1"), v("ST")),
                    (s.s1[j], s.st[j]),
                    "{topo} {metric} {f}"
                );
                assert!(v("S1_conf") > 0.0 && v("ST_conf") > 0.0);
                assert_eq!(r[col("base_samples")], "8");
            }
            let pair = mine
                .iter()
                .find(|r| {
                    r[col("parameter")] == "network.coupling"
                        && r[col("parameter_2")] == "control.kd"
                })
                .unwrap();
            assert_eq!(pair[col("S2")].parse::<f64>().unwrap(), s.s2[1]);
        }
    }
    // summary ranks each analysis's factors, as the run's own lines did.
    let o = bin()
        .args(["summary".as_ref(), indices.as_os_str()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let ranked: Vec<&str> = text.lines().filter(|l| l.contains(", by ST: ")).collect();
    assert_eq!(ranked.len(), 4, "{text}");
    for line in &ranked {
        assert!(
            err.contains(line),
            "{line} is among the run's lines:\n{err}"
        );
    }
    // The figure.
    let fig = dir.path().join("i.png");
    let o = bin()
        .args([
            "plot".as_ref(),
            indices.as_os_str(),
            "--indices".as_ref(),
            "-o".as_ref(),
            fig.as_os_str(),
        ])
        .output()
        .unwrap();
    ok(&o);
    assert!(std::fs::metadata(&fig).unwrap().len() > 10_000);
}

#[test]
fn morris_trajectories_move_one_factor_a_step_and_mu_is_their_mean_effect() {
    let dir = tempfile::tempdir().unwrap();
    let text = SOBOL
        .replace(
            "method = \"sobol\"\nsamples = 8\nsecond_order = true\n",
            "method = \"morris\"\ntrajectories = 6\nlevels = 4\n",
        )
        .replace("topology = [\"ring\", \"star\"]", "topology = \"ring\"");
    let file = write(dir.path(), "m.toml", &text);
    let (samples, indices) = (dir.path().join("s.csv"), dir.path().join("i.csv"));
    ok(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        samples.as_os_str(),
        "--indices".as_ref(),
        indices.as_os_str(),
    ]));
    let (h, rows) = read_rows(&samples);
    assert_eq!(rows.len(), 6 * 4);
    let factors = ["network.coupling", "control.kp", "control.kd"];
    let x: Vec<Vec<f64>> = factors.iter().map(|f| numbers(&h, &rows, f)).collect();
    let unit = |j: usize, v: f64| match j {
        0 => v / 2.0,
        1 => (v / 25.0).ln() / (400.0f64 / 25.0).ln(),
        _ => (v - 5.0) / 25.0,
    };
    let y = numbers(&h, &rows, "sync_iae");
    // Each step moves one factor by delta = 4 / (2 x 3) = 2/3 of its range; its effect is the
    // change per unit of normalised range.
    let mut effects: Vec<Vec<f64>> = vec![Vec::new(); 3];
    for t in 0..6 {
        let mut moved = [false; 3];
        for k in 0..3 {
            let (a, b) = (t * 4 + k, t * 4 + k + 1);
            let steps: Vec<usize> = (0..3).filter(|&j| x[j][a] != x[j][b]).collect();
            assert_eq!(steps.len(), 1, "trajectory {t}, step {k}: one factor moves");
            let j = steps[0];
            assert!(!moved[j], "each factor moves once");
            moved[j] = true;
            let du = unit(j, x[j][b]) - unit(j, x[j][a]);
            assert!(close(du.abs(), 2.0 / 3.0, 1e-9), "{du}");
            effects[j].push((y[b] - y[a]) / du);
        }
    }
    let (ih, irows) = read_rows(&indices);
    let col = |n: &str| ih.iter().position(|c| c == n).unwrap();
    for (j, f) in factors.iter().enumerate() {
        let r = irows
            .iter()
            .find(|r| r[col("metric")] == "sync_iae" && r[col("parameter")] == *f)
            .unwrap();
        let v = |c: &str| r[col(c)].parse::<f64>().unwrap();
        let n = effects[j].len() as f64;
        let mu = effects[j].iter().sum::<f64>() / n;
        let mu_star = effects[j].iter().map(|e| e.abs()).sum::<f64>() / n;
        let sigma = (effects[j].iter().map(|e| (e - mu).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        assert!(close(v("mu"), mu, 1e-9), "{f}: mu {} vs {mu}", v("mu"));
        assert!(close(v("mu_star"), mu_star, 1e-9), "{f}");
        assert!(close(v("sigma"), sigma, 1e-9), "{f}");
        assert_eq!(r[col("trajectories")], "6");
    }
}

#[test]
fn shards_merged_and_resumed_give_the_unsharded_files() {
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "sa.toml", SOBOL);
    let p = |n: &str| dir.path().join(n);
    ok(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        p("whole.csv").as_os_str(),
        "--indices".as_ref(),
        p("whole_i.csv").as_os_str(),
    ]));
    // The indices need every row: a shard is refused them before it runs.
    let err = refused(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        p("s0.csv").as_os_str(),
        "--shard".as_ref(),
        "0/2".as_ref(),
        "--indices".as_ref(),
        p("x.csv").as_os_str(),
    ]));
    assert!(
        err.contains("syncsweep merge") && !p("s0.csv").exists(),
        "{err}"
    );
    for k in 0..2 {
        let out = p(&format!("s{k}.parquet"));
        let shard = format!("{k}/2");
        ok(&run(&[
            file.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
            "--shard".as_ref(),
            shard.as_ref(),
        ]));
    }
    let o = bin()
        .args([
            "merge".as_ref(),
            p("s1.parquet").as_os_str(),
            p("s0.parquet").as_os_str(),
            "-o".as_ref(),
            p("merged.csv").as_os_str(),
        ])
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(results(&p("merged.csv")), results(&p("whole.csv")));
    // A whole samples file is only analysed again: it stays as it was.
    let before = std::fs::read(p("merged.csv")).unwrap();
    ok(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        p("merged.csv").as_os_str(),
        "--resume".as_ref(),
        "--indices".as_ref(),
        p("merged_i.csv").as_os_str(),
    ]));
    assert_eq!(std::fs::read(p("merged.csv")).unwrap(), before);
    assert_eq!(results(&p("merged_i.csv")), results(&p("whole_i.csv")));
    // A samples file cut mid-line resumes to the whole one, and its indices to the same.
    let text = std::fs::read_to_string(p("whole.csv")).unwrap();
    let cut = text.len() * 3 / 5;
    std::fs::write(p("cut.csv"), &text[..cut]).unwrap();
    ok(&run(&[
        file.as_os_str(),
        "-o".as_ref(),
        p("cut.csv").as_os_str(),
        "--resume".as_ref(),
        "--indices".as_ref(),
        p("cut_i.csv").as_os_str(),
    ]));
    assert_eq!(results(&p("cut.csv")), results(&p("whole.csv")));
    assert_eq!(results(&p("cut_i.csv")), results(&p("whole_i.csv")));
}

#[test]
fn rows_not_ok_refuse_the_analysis_unless_whole_base_samples_are_dropped() {
    let dir = tempfile::tempdir().unwrap();
    // A derivative gain far past the sampled loop's margin at 100 Hz: some rows diverge.
    let text = SOBOL
        .replace(
            "kd = { from = 5.0, to = 30.0 }",
            "kd = { from = 5.0, to = 50.0 }",
        )
        .replace("topology = [\"ring\", \"star\"]", "topology = \"ring\"");
    let file = write(dir.path(), "d.toml", &text);
    let (samples, indices) = (dir.path().join("s.csv"), dir.path().join("i.csv"));
    let args = [
        file.as_os_str(),
        "-o".as_ref(),
        samples.as_os_str(),
        "--indices".as_ref(),
        indices.as_os_str(),
    ];
    let err = refused(&run(&args));
    assert!(
        err.contains("rows not ok")
            && err.contains("diverged")
            && err.contains("drop = \"base_sample\""),
        "{err}"
    );
    assert!(!indices.exists(), "no indices");
    let (h, rows) = read_rows(&samples);
    let status = h.iter().position(|c| c == "status").unwrap();
    let bad: std::collections::BTreeSet<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r[status] != "ok")
        .map(|(i, _)| i / 8)
        .collect();
    assert!(!bad.is_empty() && bad.len() < 8, "{bad:?}");
    // With drop, the same samples (a whole file: nothing runs) give indices over the rest.
    let text = text.replace("seed = 5\n", "seed = 5\ndrop = \"base_sample\"\n");
    std::fs::write(&file, text).unwrap();
    // The same samples (drop is read by the indices only): nothing runs again.
    let before = std::fs::read(&samples).unwrap();
    let err = ok(&run(&[&args[..], &["--resume".as_ref()]].concat()));
    assert_eq!(std::fs::read(&samples).unwrap(), before);
    assert!(
        err.contains(&format!("left out {} of 8 base samples", bad.len())),
        "{err}"
    );
    let (ih, irows) = read_rows(&indices);
    let n = ih.iter().position(|c| c == "base_samples").unwrap();
    assert!(irows.iter().all(|r| r[n] == (8 - bad.len()).to_string()));
}

#[test]
fn files_that_are_not_analyses_are_refused_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.csv");
    let cases: [(&str, String, &str); 6] = [
        ("run of an analysis", SOBOL.into(), "syncsweep sensitivity"),
        ("no table", SOBOL.replace("[sensitivity]\nmethod = \"sobol\"\nsamples = 8\nsecond_order = true\nseed = 5\nmetrics = [\"sync_iae\", \"track_err_final\"]\nbootstrap = 200\n", ""), "sensitivity"),
        ("replicates", SOBOL.replace("name = \"sa\"\n", "name = \"sa\"\nreplicates = 3\n"), "sweep.replicates"),
        ("a typo", SOBOL.replace("bootstrap", "boostrap"), "did you mean"),
        ("odd levels", SOBOL.replace("method = \"sobol\"\nsamples = 8\nsecond_order = true\n", "method = \"morris\"\ntrajectories = 4\nlevels = 5\n"), "sensitivity.levels"),
        ("a metric", SOBOL.replace("\"track_err_final\"]", "\"sync_iea\"]"), "sync_iae"),
    ];
    for (what, text, says) in cases {
        let file = write(dir.path(), "x.toml", &text);
        let o = if what == "run of an analysis" {
            bin()
                .args([
                    "run".as_ref(),
                    file.as_os_str(),
                    "-o".as_ref(),
                    out.as_os_str(),
                ])
                .output()
                .unwrap()
        } else {
            run(&[file.as_os_str(), "-o".as_ref(), out.as_os_str()])
        };
        let err = refused(&o);
        assert!(
            err.contains(says) && err.contains("x.toml"),
            "{what}: {err}"
        );
    }
}
