//! The real binary, driven as a user drives it.

mod common;
use common::cli::{bin, read_rows, results};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn paper_sweep_gives_three_finite_ok_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper.csv");
    let o = bin()
        .args(["run", "sweeps/paper.toml", "--engine", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("summary: rows=3 ok=3 diverged=0 singular=0"),
        "{stderr}"
    );
    let (h, rows) = read_rows(&out);
    assert_eq!(rows.len(), 3);
    let col = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("no column {n}"))
    };
    let schemes: Vec<&str> = rows
        .iter()
        .map(|r| r[col("network.scheme")].as_str())
        .collect();
    assert_eq!(schemes, ["none", "laplacian", "cascade"]);
    for r in &rows {
        assert_eq!(r[col("status")], "ok");
        assert_eq!(r[col("steps")], "400");
        for m in [
            "sync_err_max",
            "sync_err_final",
            "sync_time",
            "track_err_final",
            "track_time",
            "sync_iae",
            "tau_peak",
            "tau_rms",
            "effort",
        ] {
            let x: f64 = r[col(m)]
                .parse()
                .unwrap_or_else(|_| panic!("{m} = {:?}", r[col(m)]));
            assert!(x.is_finite(), "{m}");
        }
        // The network synchronises and converges well within the 4 s.
        assert!(r[col("sync_time")].parse::<f64>().unwrap() < 2.0);
    }
    // Coupling invariance (MODEL.md 4): the three schemes give the same metrics.
    for m in ["sync_err_max", "sync_time", "tau_peak", "effort"] {
        let v: Vec<f64> = rows.iter().map(|r| r[col(m)].parse().unwrap()).collect();
        assert!(
            (v[0] - v[1]).abs() <= 1e-9 * v[0].abs().max(1e-12)
                && (v[0] - v[2]).abs() <= 1e-9 * v[0].abs().max(1e-12),
            "{m}: {v:?}"
        );
    }
}

#[test]
fn stdout_output_has_the_tag_and_header() {
    let o = bin()
        .args(["run", "sweeps/paper.toml", "--engine", "cpu"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = String::from_utf8(o.stdout).unwrap();
    let mut lines = s.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("# syncsweep sweep=paper sha256="));
    assert!(lines.next().unwrap().starts_with("row,robot.m1,"));
    let run = lines.next().unwrap();
    assert!(run.starts_with("# run started="), "{run}");
    for field in [
        "engine=cpu",
        "precision=f64",
        "threads=",
        "vectors=",
        "command=",
    ] {
        assert!(run.contains(field), "{field} in {run}");
    }
    assert_eq!(lines.count(), 3);
}

#[test]
fn trace_has_the_documented_columns_and_every_sample() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.csv");
    let o = bin()
        .args([
            "trace",
            "sweeps/paper.toml",
            "--row",
            "1",
            "--engine",
            "cpu",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_rows(&out);
    assert_eq!(&h[..3], ["t", "xd", "yd"]);
    assert_eq!(
        &h[3..11],
        ["q1_1", "q2_1", "dq1_1", "dq2_1", "x_1", "y_1", "tau1_1", "tau2_1"]
    );
    assert_eq!(h[h.len() - 2..], ["sync_err", "track_err"]);
    assert_eq!(h.len(), 3 + 4 * 8 + 2);
    assert_eq!(rows.len(), 401, "t = 0 and after each of the 400 steps");
    assert_eq!(rows[0][0], "0.0");
    assert_eq!(rows[400][0], "4.0");
    let o = bin()
        .args([
            "trace",
            "sweeps/paper.toml",
            "--row",
            "0",
            "--every",
            "10",
            "--engine",
            "cpu",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with("# syncsweep trace sweep=paper"), "{text}");
    assert_eq!(text.lines().filter(|l| !l.starts_with('#')).count(), 1 + 41);
}

#[test]
fn bad_input_fails_without_leaving_an_output() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[network]\ntopology = \"torus\"\n").unwrap();
    let out = dir.path().join("out.csv");
    let o = bin()
        .args(["run", "--engine", "cpu", "-o"])
        .arg(&out)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("bad.toml") && e.contains("network.topology") && e.contains("torus"),
        "{e}"
    );
    assert!(
        !out.exists(),
        "a failed run must not leave a file that looks like a result"
    );
    let o = bin().args(["run", "no/such/file.toml"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/file.toml"));
    let o = bin()
        .args(["trace", "sweeps/paper.toml", "--row", "3"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("rows 0..3"));
}

/// A sweep long enough to interrupt: 1200 rows of about a millisecond each.
const LONG: &str = "[sweep]\nname = \"long\"\n[control]\nkp = { from = 50.0, to = 200.0, steps = 200 }\nkd = [10.0, 15.0, 20.0, 25.0, 30.0, 40.0]\n[integrator]\nmethod = \"rk4\"\ndt = 0.005\nduration = 4.0\n";

/// Long enough (1,200 rows of 4,000 steps) that a run on one thread is still going when it is
/// killed after its first rows.
/// 12,000 rows: more than the first chunks (16 rows, then at most 4,096 each on the CPU,
/// `Engine::chunking`) can finish between the 20th row appearing and a signal landing, so the
/// run is cut short however fast the machine is (with 1,200 rows an AVX-512 release build
/// finished before the signal).
const LONGER: &str = "[sweep]\nname = \"longer\"\n[control]\nkp = { from = 50.0, to = 200.0, steps = 2000 }\nkd = [10.0, 15.0, 20.0, 25.0, 30.0, 40.0]\n[integrator]\nmethod = \"rk4\"\ndt = 0.001\nduration = 1.0\n";

fn run_to(sweep: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    bin()
        .args(["run", "--engine", "cpu", "--quiet", "-o"])
        .arg(out)
        .arg(sweep)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn shards_merge_to_the_unsharded_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("long.toml");
    std::fs::write(&sweep, LONG).unwrap();
    let whole = dir.path().join("whole.csv");
    assert!(run_to(&sweep, &whole, &[]).status.success());
    let mut children = Vec::new();
    let mut parts = Vec::new();
    for k in 0..3 {
        let p = dir.path().join(format!("part{k}.csv"));
        children.push(
            bin()
                .args([
                    "run",
                    "--engine",
                    "cpu",
                    "--quiet",
                    "--threads",
                    "1",
                    "--shard",
                    &format!("{k}/3"),
                    "-o",
                ])
                .arg(&p)
                .arg(&sweep)
                .spawn()
                .unwrap(),
        );
        parts.push(p);
    }
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    // The shard number can also come from the environment, as under Slurm.
    let env_part = dir.path().join("env.csv");
    let o = bin()
        .args(["run", "--engine", "cpu", "--quiet", "--shard", "auto", "-o"])
        .arg(&env_part)
        .arg(&sweep)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(results(&env_part), results(&parts[2]));

    let merged = dir.path().join("merged.csv");
    // Given in the wrong order on purpose.
    let o = bin()
        .arg("merge")
        .arg(&parts[2])
        .arg(&parts[0])
        .arg(&parts[1])
        .arg("-o")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&merged), results(&whole));

    // Refusals: a missing shard, an overlap, another sweep.
    let o = bin()
        .arg("merge")
        .arg(&parts[0])
        .arg(&parts[2])
        .arg("-o")
        .arg(dir.path().join("m2.csv"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    let o = bin()
        .arg("merge")
        .arg(&parts[0])
        .arg(&parts[1])
        .arg(&parts[1])
        .arg(&parts[2])
        .arg("-o")
        .arg(dir.path().join("m3.csv"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("twice"));
    let paper = dir.path().join("paper.csv");
    assert!(bin()
        .args(["run", "sweeps/paper.toml", "--engine", "cpu", "-o"])
        .arg(&paper)
        .output()
        .unwrap()
        .status
        .success());
    let o = bin()
        .arg("merge")
        .arg(&parts[0])
        .arg(&paper)
        .arg("-o")
        .arg(dir.path().join("m4.csv"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("different sweeps"));
}

fn wait_for_rows(path: &Path, rows: usize, timeout: Duration) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < timeout {
        if let Ok(f) = std::fs::File::open(path) {
            if BufReader::new(f).lines().count() >= rows + 2 {
                return true;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn assert_complete_lines(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "no partial last line");
    let (h, rows) = read_rows(path);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), h.len(), "row {i} is complete");
        assert_eq!(r[0], i.to_string(), "rows in order");
    }
    rows.len()
}

#[cfg(unix)]
#[test]
fn killed_and_interrupted_runs_resume_to_the_uninterrupted_result() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("long.toml");
    std::fs::write(&sweep, LONGER).unwrap();
    let whole = dir.path().join("whole.csv");
    assert!(run_to(&sweep, &whole, &[]).status.success());
    let total = read_rows(&whole).1.len();

    for signal in ["KILL", "INT", "TERM"] {
        let out = dir.path().join(format!("cut-{signal}.csv"));
        let mut child = bin()
            .args(["run", "--engine", "cpu", "--quiet", "--threads", "1", "-o"])
            .arg(&out)
            .arg(&sweep)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        assert!(
            wait_for_rows(&out, 20, Duration::from_secs(60)),
            "rows appear as chunks finish"
        );
        let st = Command::new("kill")
            .arg(format!("-{signal}"))
            .arg(child.id().to_string())
            .status()
            .unwrap();
        assert!(st.success());
        let status = child.wait().unwrap();
        assert!(!status.success(), "{signal}: the run was cut short");
        if signal != "KILL" {
            assert_eq!(
                status.code(),
                Some(130),
                "{signal}: interrupted runs exit with 130"
            );
        }
        let kept = assert_complete_lines(&out);
        assert!(
            kept >= 20 && kept < total,
            "{signal}: kept {kept} of {total}"
        );
        let o = run_to(&sweep, &out, &["--resume"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("skipped={kept}")));
        assert_eq!(
            results(&out),
            results(&whole),
            "{signal}: resumed = uninterrupted"
        );
    }

    // A torn last line (as a crash mid-write could leave) is dropped and recomputed.
    let torn = dir.path().join("torn.csv");
    let text = std::fs::read_to_string(&whole).unwrap();
    let cut = text.match_indices('\n').nth(50).unwrap().0 + 30;
    std::fs::write(&torn, &text[..cut]).unwrap();
    assert!(run_to(&sweep, &torn, &["--resume"]).status.success());
    assert_eq!(results(&torn), results(&whole));

    // Resuming into another sweep's output is refused.
    let o = bin()
        .args([
            "run",
            "sweeps/paper.toml",
            "--engine",
            "cpu",
            "--resume",
            "-o",
        ])
        .arg(&whole)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not an output of this sweep"));
}

#[test]
fn summary_reports_counts_best_rows_and_marginals() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pd.csv");
    assert!(bin()
        .args(["run", "sweeps/pd_plus.toml", "--engine", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap()
        .status
        .success());
    let o = bin()
        .arg("summary")
        .arg(&out)
        .args(["--by", "sync_err_max"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("8 rows") && s.contains("diverged  4") && s.contains("ok        4"),
        "{s}"
    );
    assert!(
        s.contains("marginals of sync_err_max") && s.contains("integrator.dt"),
        "{s}"
    );
    let o = bin()
        .arg("summary")
        .arg(&out)
        .args(["--by", "nonsense"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no column 'nonsense'"));
}

fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn trace_plot_and_sweep_plot_commands_write_pngs() {
    let dir = tempfile::tempdir().unwrap();
    let figs = dir.path().join("figs");
    let gif = dir.path().join("robots.gif");
    let o = bin()
        .args([
            "trace",
            "sweeps/paper.toml",
            "--row",
            "0",
            "--engine",
            "cpu",
            "--frames",
            "3",
            "-o",
        ])
        .arg(dir.path().join("t.csv"))
        .arg("--plot")
        .arg(&figs)
        .arg("--gif")
        .arg(&gif)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["paths.png", "xy_time.png", "errors.png", "torques.png"] {
        assert_eq!(
            png_size(&figs.join(f)),
            syncsweep::output::plots::FIG_SIZE,
            "{f}"
        );
    }
    assert!(std::fs::read(&gif).unwrap().starts_with(b"GIF89a"));
    // The figures and the animation are not overwritten silently either: the second trace
    // refuses before simulating, and leaves them; --force redraws them.
    let before = std::fs::metadata(figs.join("errors.png"))
        .unwrap()
        .modified()
        .unwrap();
    let trace_again = |extra: &[&str]| {
        bin()
            .args([
                "trace",
                "sweeps/paper.toml",
                "--row",
                "0",
                "--engine",
                "cpu",
                "--frames",
                "3",
            ])
            .args(["-o"])
            .arg(dir.path().join("t2.csv"))
            .arg("--plot")
            .arg(&figs)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = trace_again(&[]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("paths.png") && e.contains("--force"), "{e}");
    assert!(
        !dir.path().join("t2.csv").exists(),
        "the refused trace wrote its CSV"
    );
    assert_eq!(
        std::fs::metadata(figs.join("errors.png"))
            .unwrap()
            .modified()
            .unwrap(),
        before
    );
    let o = trace_again(&["--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let out = dir.path().join("pd.csv");
    assert!(bin()
        .args(["run", "sweeps/pd_plus.toml", "--engine", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap()
        .status
        .success());
    // `syncsweep plot pd.csv ARGS -o FIG`.
    let plot = |args: &[&str], fig: &Path| {
        bin()
            .arg("plot")
            .arg(&out)
            .args(args)
            .arg("-o")
            .arg(fig)
            .output()
            .unwrap()
    };
    let heat = [
        "--x",
        "network.coupling",
        "--y",
        "integrator.dt",
        "--color",
        "sync_err_max",
    ];
    let fig = dir.path().join("heat.png");
    let o = plot(&heat, &fig);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(png_size(&fig), syncsweep::output::plots::FIG_SIZE);
    // A figure is not overwritten silently.
    let line = ["--x", "network.coupling", "--color", "sync_err_max"];
    let again = plot(&line, &fig);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let plot_error = |args: &[&str]| {
        let o = plot(&[args, &["--force"]].concat(), &fig);
        assert_eq!(o.status.code(), Some(2), "plot {args:?} should fail");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    assert!(
        plot_error(&["--x", "network.scheme", "--color", "nonsense"])
            .contains("no column 'nonsense'")
    );
    assert!(plot_error(&["--x", "network.coupling", "--color", "status"]).contains("not numeric"));
    // SVG by the extension, with the colour scale and the spread asked for.
    let svg = dir.path().join("heat.svg");
    let styled = [&heat[..], &["--color-scale", "log", "--spread", "iqr"]].concat();
    let o = plot(&styled, &svg);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("log scale"));
    assert!(
        text.contains("pd.csv: made by syncsweep") && text.contains("engine cpu, precision f64"),
        "the foot does not say what made the rows"
    );
    let o = plot(
        &[&line[..], &["--spread", "sd"]].concat(),
        &dir.path().join("x.png"),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("minmax"));
}

#[test]
fn outputs_are_never_overwritten_or_mixed_silently() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("paper.csv");
    let run = |extra: &[&str]| {
        bin()
            .args(["run", "sweeps/paper.toml", "--engine", "cpu", "-q", "-o"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    assert!(run(&[]).status.success());
    let first = std::fs::read(&out).unwrap();
    // The identity line says what made the rows.
    let tag = String::from_utf8_lossy(&first)
        .lines()
        .next()
        .unwrap()
        .to_string();
    for field in ["version=", "commit=", "engine=cpu", "precision=f64"] {
        assert!(tag.contains(field), "{field} in {tag}");
    }
    // Running onto it again refuses and leaves it as it was.
    let o = run(&[]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("paper.csv") && e.contains("--resume") && e.contains("--force"),
        "{e}"
    );
    assert_eq!(std::fs::read(&out).unwrap(), first, "left untouched");
    // --force overwrites: the same rows.
    assert!(run(&["--force"]).status.success());
    assert_eq!(results(&out), {
        let t = String::from_utf8(first.clone()).unwrap();
        t.split_inclusive('\n')
            .filter(|l| !l.starts_with("# run "))
            .collect::<String>()
            .into_bytes()
    });

    // A file that another engine made: --resume refuses, naming the field ...
    let text = std::fs::read_to_string(&out).unwrap();
    let (head, rest) = text.split_once('\n').unwrap();
    let cut: Vec<&str> = rest.split_inclusive('\n').collect();
    let gpu_made = format!(
        "{}\n{}",
        head.replace("engine=cpu", "engine=gpu")
            .replace("precision=f64", "precision=f32"),
        cut[..3].concat()
    );
    std::fs::write(&out, &gpu_made).unwrap();
    let o = run(&["--resume"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("engine (gpu vs cpu)") && e.contains("precision (f32 vs f64)"),
        "{e}"
    );
    assert!(e.contains("--allow-mixed"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        gpu_made,
        "left untouched"
    );
    // ... and with --allow-mixed continues it and records the mix.
    let o = run(&["--resume", "--allow-mixed"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let line1 = text.lines().next().unwrap();
    assert!(
        line1.contains("mixed=engine:gpu+cpu,precision:f32+f64"),
        "{line1}"
    );
    assert_eq!(read_rows(&out).1.len(), 3);
    assert_eq!(
        text.lines().filter(|l| l.starts_with("# run ")).count(),
        2,
        "one run record per session"
    );
    let o = bin().arg("summary").arg(&out).output().unwrap();
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(
        s.contains("MIXED") && s.contains("made by") && s.contains("run "),
        "{s}"
    );

    // merge refuses makers that differ, and with --allow-mixed records them.
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    for (p, shard) in [(&a, "0/2"), (&b, "1/2")] {
        assert!(bin()
            .args([
                "run",
                "sweeps/paper.toml",
                "--engine",
                "cpu",
                "-q",
                "--shard",
                shard,
                "-o"
            ])
            .arg(p)
            .status()
            .unwrap()
            .success());
    }
    let t = std::fs::read_to_string(&b)
        .unwrap()
        .replacen("engine=cpu", "engine=gpu", 1);
    std::fs::write(&b, t).unwrap();
    let merged = dir.path().join("m.csv");
    let merge = |extra: &[&str]| {
        bin()
            .arg("merge")
            .arg(&a)
            .arg(&b)
            .arg("-o")
            .arg(&merged)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = merge(&[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("engine (cpu vs gpu)"));
    assert!(!merged.exists());
    let o = merge(&["--allow-mixed"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let m = std::fs::read_to_string(&merged).unwrap();
    assert!(m.lines().next().unwrap().contains("mixed=engine:cpu+gpu"));
    assert_eq!(
        m.lines().filter(|l| l.starts_with("# run ")).count(),
        2,
        "each shard's record kept"
    );
    // Onto an existing output: refused without --force.
    let o = merge(&["--allow-mixed"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    // With gaps: the first line says which rows the file holds.
    let gaps = dir.path().join("gaps.csv");
    let o = bin()
        .arg("merge")
        .arg(&a)
        .arg("--allow-gaps")
        .arg("-o")
        .arg(&gaps)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let g = std::fs::read_to_string(&gaps).unwrap();
    let rows_a = read_rows(&a).1.len();
    assert!(
        g.lines()
            .next()
            .unwrap()
            .ends_with(&format!("holds=0..{rows_a}")),
        "{g}"
    );
}

#[test]
fn numbers_are_clean() {
    // The paper's track_time is step 82: 0.82, not 82 * 0.01 = 0.8200000000000001.
    let o = bin()
        .args(["run", "sweeps/paper.toml", "--engine", "cpu", "-q"])
        .output()
        .unwrap();
    let text = String::from_utf8(o.stdout).unwrap();
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    for row in &rows {
        for c in ["sync_time", "track_time"] {
            let v = &row[col(c)];
            assert!(v.is_empty() || v.len() <= 6, "{c} = {v}");
        }
    }
    assert!(rows.iter().any(|r| &r[col("track_time")] == "0.82"));
    // Log ranges hit their interior values exactly.
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("log.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nname = \"log\"\n[control]\nkp = { from = 50.0, to = 400.0, steps = 4, log = true }\n[integrator]\nmethod = \"euler\"\ndt = 0.01\nduration = 0.02\n",
    )
    .unwrap();
    let o = bin()
        .args(["run", "--engine", "cpu", "-q"])
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let kp = h.iter().position(|x| x == "control.kp").unwrap();
    let kps: Vec<String> = r.records().map(|x| x.unwrap()[kp].to_string()).collect();
    assert_eq!(kps, ["50.0", "100.0", "200.0", "400.0"]);
}

#[test]
fn bench_refuses_a_bad_gpu_tuning_naming_the_setting() {
    let o = bin()
        .args(["bench", "--batches", "10", "--engines", "cpu,gpu:wg=0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        err.contains("--engines gpu:wg=0") && err.contains("wg = 0: expected 1 to 1024"),
        "{err}"
    );
}

/// `sweep` (TOML text) written as `dir/name.toml` and run on the CPU into `dir/name.csv`;
/// returns the CSV's path and the run's stderr.
fn run_toml(dir: &Path, name: &str, sweep: &str) -> (std::path::PathBuf, String) {
    let toml = dir.join(format!("{name}.toml"));
    std::fs::write(&toml, sweep).unwrap();
    let out = dir.join(format!("{name}.csv"));
    let o = bin()
        .arg("run")
        .arg(&toml)
        .args(["--engine", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{stderr}");
    (out, stderr)
}

fn summary_of(file: &Path, by: &str) -> String {
    let o = bin()
        .arg("summary")
        .arg(file)
        .args(["--by", by])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

#[test]
fn summary_gives_values_in_their_units_and_counts_the_empty_cells() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _) = run_toml(
        dir.path(),
        "gains",
        &std::fs::read_to_string("sweeps/gains.toml").unwrap(),
    );
    let (h, rows) = read_rows(&out);
    let c = h.iter().position(|x| x == "sync_time").unwrap();
    let with = rows.iter().filter(|r| !r[c].is_empty()).count();
    assert!(
        with > 0 && with < rows.len(),
        "the gains sweep has rows that never synchronise"
    );
    let s = summary_of(&out, "sync_time");
    assert!(
        s.contains(&format!(
            "sync_time (s): {with} of {} ok rows have a value; {} never synchronised (empty",
            rows.len(),
            rows.len() - with
        )),
        "{s}"
    );
    // Every statistic says how many rows it is over; values are in seconds, 4 digits, plain.
    assert!(s.contains(&format!("over those {with}: min ")), "{s}");
    assert!(
        s.contains(&format!("best 5 of those {with} by sync_time")),
        "{s}"
    );
    assert!(
        s.contains("ok rows with a value (the statistics' count)"),
        "{s}"
    );
    let best = s.lines().find(|l| l.contains("sync_time = ")).unwrap();
    let value = best.split("sync_time = ").nth(1).unwrap();
    let (num, rest) = value.split_once(' ').unwrap();
    assert!(rest.starts_with("s "), "{best}");
    assert!(!num.contains('e') && num.len() <= 6, "{best}");
    assert!(
        !s.contains("e0 ") && !s.contains("e-1 "),
        "no e-notation for plain values: {s}"
    );
    // A metric in m s, with values below 1e-3: short e-notation.
    let s = summary_of(&out, "sync_iae");
    assert!(
        s.contains("sync_iae (m s): 30 of 30 ok rows have a value"),
        "{s}"
    );
    assert!(s.contains(" m s"), "{s}");
}

#[test]
fn summary_of_a_file_without_an_ok_row_says_why_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _) = run_toml(
        dir.path(),
        "fast",
        "[network]\ncoupling = [0.5, 1.0, 2.0]\n[integrator]\nduration = 0.5\n[metrics]\nspeed_limit = 1e-3\n",
    );
    let s = summary_of(&out, "sync_time");
    assert!(
        s.contains("\nno ok row: 3 diverged; nothing to rank by sync_time\n"),
        "{s}"
    );
    assert!(!s.contains(" - "), "no column of dashes: {s}");
    assert!(!s.contains("marginals"), "{s}");
}

#[test]
fn summary_counts_rows_not_ok_by_status_beside_the_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pd.csv");
    assert!(bin()
        .args(["run", "sweeps/pd_plus.toml", "--engine", "cpu", "-o"])
        .arg(&out)
        .output()
        .unwrap()
        .status
        .success());
    let s = summary_of(&out, "sync_err_max");
    assert!(
        s.contains(
            "sync_err_max (m): 4 of 4 ok rows have a value; rows not ok, left out: 4 diverged"
        ),
        "{s}"
    );
}

#[test]
fn summary_notes_replicates_that_a_deterministic_start_makes_identical() {
    let dir = tempfile::tempdir().unwrap();
    let base =
        "[sweep]\nreplicates = 3\n[network]\ncoupling = [0.5, 1.0]\n[integrator]\nduration = 0.5\n";
    let (out, _) = run_toml(dir.path(), "paper", base);
    let s = summary_of(&out, "sync_iae");
    assert!(
        s.contains("note: replicates 0..2 of each point are identical (initial.kind = paper is deterministic); use initial.kind = \"random\""),
        "{s}"
    );
    let (out, _) = run_toml(
        dir.path(),
        "random",
        &format!("{base}[initial]\nkind = \"random\"\n"),
    );
    let s = summary_of(&out, "sync_iae");
    assert!(!s.contains("identical"), "random starts differ: {s}");
}

#[test]
fn summary_of_a_damaged_file_explains_it_instead_of_a_reader_error() {
    let dir = tempfile::tempdir().unwrap();
    let (out, _) = run_toml(
        dir.path(),
        "p",
        &std::fs::read_to_string("sweeps/paper.toml").unwrap(),
    );
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::write(&out, &text[..text.len() - 40]).unwrap();
    for (file, says) in [
        (out.as_path(), "is cut off"),
        (
            Path::new("sweeps/paper.toml"),
            "is a sweep file, not a results file",
        ),
    ] {
        let o = bin().arg("summary").arg(file).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(e.contains(says), "{e}");
        assert!(
            !e.contains("CSV error") && !e.contains("found record with"),
            "{e}"
        );
    }
}

#[test]
fn run_summary_line_times_the_whole_run_with_setup_and_stepping_apart() {
    let dir = tempfile::tempdir().unwrap();
    let (_, stderr) = run_toml(
        dir.path(),
        "g",
        &std::fs::read_to_string("sweeps/gains.toml").unwrap(),
    );
    let line = stderr.lines().find(|l| l.starts_with("summary: ")).unwrap();
    let field = |k: &str| -> f64 {
        line.split(' ')
            .find_map(|f| f.strip_prefix(&format!("{k}=")))
            .unwrap_or_else(|| panic!("no {k}= in {line}"))
            .parse()
            .unwrap()
    };
    let (wall, setup, step) = (field("wall_s"), field("setup_s"), field("step_s"));
    assert!(setup >= 0.0 && step > 0.0, "{line}");
    assert!(wall >= setup && wall >= step, "{line}");
    assert!(
        wall + 2e-3 >= setup + step,
        "set-up and stepping are parts of the whole: {line}"
    );
    // The rate is over the stepping time.
    let rate = field("robot_steps_per_s");
    let robot_steps = 30.0 * 4.0 * 800.0;
    assert!(
        (rate * step / robot_steps - 1.0).abs() < 0.05 || step < 0.01,
        "{line}"
    );
}
