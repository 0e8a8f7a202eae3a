//! Every bad sweep file gets a clear error naming the file, the key and what was expected,
//! before any work starts.

use syncsweep::sweep::Sweep;

fn error_of(toml: &str) -> String {
    match Sweep::from_toml_str(toml, "bad.toml") {
        Ok(s) => panic!("expected an error, got a sweep of {} rows", s.rows()),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "error {msg:?} should mention {p:?}");
    }
}

#[test]
fn unknown_key_names_the_key_and_the_known_ones() {
    let m = error_of("[network]\nrobot = 4\n");
    assert_mentions(&m, &["bad.toml", "network.robot", "unknown key", "robots"]);
}

#[test]
fn unknown_section() {
    let m = error_of("[netwrok]\nrobots = 4\n");
    assert_mentions(&m, &["bad.toml", "netwrok", "unknown section"]);
}

#[test]
fn unknown_topology_lists_the_topologies() {
    let m = error_of("[network]\ntopology = \"torus\"\n");
    assert_mentions(&m, &["network.topology", "torus", "ring", "small_world"]);
}

#[test]
fn unknown_law() {
    let m = error_of("[control]\nlaw = \"lqr\"\n");
    assert_mentions(&m, &["control.law", "lqr", "computed_torque", "pd_plus"]);
}

#[test]
fn negative_gain() {
    let m = error_of("[control]\nkp = -1.0\n");
    assert_mentions(&m, &["control.kp", ">= 0", "-1"]);
    let m = error_of("[control]\nkd = [20.0, -3.0]\n");
    assert_mentions(&m, &["control.kd", "item 2", ">= 0"]);
}

#[test]
fn negative_dt() {
    let m = error_of("[integrator]\ndt = -0.01\n");
    assert_mentions(&m, &["integrator.dt", "> 0"]);
}

#[test]
fn duration_shorter_than_dt() {
    let m = error_of("[integrator]\ndt = 0.1\nduration = 0.05\n");
    assert_mentions(&m, &["integrator.duration", "dt"]);
}

#[test]
fn paper_initial_conditions_need_four_robots() {
    let m = error_of("[network]\nrobots = 3\n[initial]\nkind = \"paper\"\n");
    assert_mentions(&m, &["initial.kind", "4 robots", "network.robots = 3"]);
}

#[test]
fn singular_coupling_is_rejected() {
    // Ring of 4: Laplacian eigenvalues 0, 2, 2, 4, so M = I + cL is singular at c = -1/4.
    let m = error_of("[network]\nrobots = 4\ntopology = \"ring\"\ncoupling = -0.25\n");
    assert_mentions(&m, &["network.coupling", "singular"]);
}

#[test]
fn explicit_initial_conditions_must_match_the_network_size() {
    let m = error_of(
        "[network]\nrobots = 3\n[initial]\nkind = \"explicit\"\nq = [[0.0, 0.0], [1.0, 1.0]]\n",
    );
    assert_mentions(&m, &["initial.q", "3 pairs", "got 2"]);
}

#[test]
fn custom_adjacency_must_match_the_network_size() {
    let m =
        error_of("[network]\nrobots = 4\ntopology = \"custom\"\nadjacency = [[0, 1], [1, 0]]\n");
    assert_mentions(&m, &["network.adjacency", "4 x 4"]);
}

#[test]
fn reversed_range_and_bad_steps() {
    let m = error_of("[control]\nkp = { from = 200.0, to = 100.0, steps = 3 }\n");
    assert_mentions(&m, &["control.kp", "reversed"]);
    let m = error_of("[control]\nkp = { from = 100.0, to = 200.0, steps = 0 }\n");
    assert_mentions(&m, &["control.kp", "steps"]);
    let m = error_of("[control]\nkp = { from = 0.0, to = 200.0, steps = 3, log = true }\n");
    assert_mentions(&m, &["control.kp", "log", "from > 0"]);
}

#[test]
fn sampling_designs_are_validated() {
    let m = error_of("[sweep]\ndesign = \"halton\"\n");
    assert_mentions(&m, &["sweep.design", "halton", "sobol"]);
    let m = error_of(
        "[sweep]\ndesign = \"lhs\"\nsamples = 0\n[control]\nkp = { from = 1.0, to = 2.0 }\n",
    );
    assert_mentions(&m, &["sweep.samples", ">= 1"]);
    let m = error_of("[sweep]\ndesign = \"sobol\"\n[control]\nkp = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["sweep.samples", "count"]);
    let m = error_of("[control]\nkp = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["control.kp", "sampling design"]);
    let m = error_of("[sweep]\ndesign = \"random\"\nsamples = 4\n[network]\ntopology = { from = 1.0, to = 2.0 }\n");
    assert_mentions(&m, &["network.topology", "numeric"]);
    let m = error_of(
        "[sweep]\ndesign = \"random\"\nsamples = 4\n[network]\nrobots = { from = 2, to = 8 }\n",
    );
    assert_mentions(&m, &["network.robots", "steps"]);
}

#[test]
fn zip_needs_equal_lists() {
    let m = error_of("[sweep]\nzip = [[\"control.kp\", \"control.kd\"]]\n[control]\nkp = [1.0, 2.0]\nkd = [1.0, 2.0, 3.0]\n");
    assert_mentions(&m, &["sweep.zip", "equal length", "control.kd (3 values)"]);
}

#[test]
fn missing_file() {
    let e = Sweep::from_file(std::path::Path::new("sweeps/does-not-exist.toml"))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["sweeps/does-not-exist.toml", "cannot read"]);
}

#[test]
fn not_toml() {
    let m = error_of("[network\nrobots = 4\n");
    assert_mentions(&m, &["bad.toml", "not valid TOML"]);
}

#[test]
fn disturbance_of_a_missing_robot() {
    let m = error_of("[[disturbance]]\nrobot = 7\nfx = 1.0\n");
    assert_mentions(&m, &["disturbance1.robot", "robot 7", "4 robots"]);
}

#[test]
fn window_reversed() {
    let m = error_of("[metrics]\nt_from = 3.0\nt_to = 1.0\n");
    assert_mentions(&m, &["metrics.t_from", "reversed"]);
}

#[test]
fn unreachable_circle() {
    let m = error_of("[trajectory]\ncenter_x = 2.0\n");
    assert_mentions(&m, &["trajectory", "reach"]);
}

#[test]
fn robot_plant_names_a_robot_that_is_not_there_and_its_keys() {
    let m = error_of("[[robot_plant]]\nrobot = 0\npayload = 0.1\n");
    assert_mentions(&m, &["bad.toml", "robot_plant1.robot", "[1, 1024]", "0"]);
    let m = error_of("[[robot_plant]]\nrobot = 5\npayload = 0.1\n");
    assert_mentions(
        &m,
        &["bad.toml", "robot_plant5.robot", "robot 5", "4 robots"],
    );
    // A table must say whose it is, one robot.
    let m = error_of("[[robot_plant]]\npayload = 0.1\n");
    assert_mentions(&m, &["robot_plant1.robot", "missing", "names no robot"]);
    let m = error_of("[[robot_gains]]\nkp = 50.0\n");
    assert_mentions(&m, &["robot_gains1.robot", "missing"]);
    let m = error_of("[[robot_plant]]\nrobot = [1, 2]\npayload = 0.1\n");
    assert_mentions(
        &m,
        &["robot_plant1.robot", "one robot", "one table per robot"],
    );
    let m = error_of(
        "[[robot_plant]]\nrobot = 2\npayload = 0.1\n[[robot_plant]]\nrobot = 1\nmass = 1.2\n",
    );
    assert_mentions(
        &m,
        &[
            "bad.toml",
            "robot_plant1.mass",
            "unknown key",
            "[[robot_plant]] takes",
            "mass_scale",
            "tau_max",
        ],
    );
    // The network's stream and mode are the network's.
    let m = error_of("[[robot_plant]]\nrobot = 2\nseed = 3\n");
    assert_mentions(&m, &["robot_plant2.seed", "unknown key"]);
    let m = error_of("[[robot_plant]]\nrobot = 2\npayload = -0.1\n");
    assert_mentions(&m, &["robot_plant2.payload", ">= 0"]);
    // An exact-mode file refuses a robot's own plant as it refuses the network's.
    let m = error_of("[plant]\nmode = \"exact\"\n[[robot_plant]]\nrobot = 2\npayload = 0.1\n");
    assert_mentions(&m, &["plant.mode", "[[robot_plant]]"]);
}

#[test]
fn misspelt_and_misplaced_keys_say_what_was_meant() {
    // A slip within a section: the closest key.
    let m = error_of("[control]\nwrap_error = true\n");
    assert_mentions(&m, &["control.wrap_error", "did you mean wrap_errors?"]);
    // A key of another section: that section.
    let m = error_of("[network]\nkp = 100.0\n");
    assert_mentions(&m, &["network.kp", "[network] takes no `kp`", "[control]"]);
    // A key above every section header.
    let m = error_of("kp = 100.0\n");
    assert_mentions(&m, &["kp", "outside any section", "[control]"]);
    // A misspelt section, a [sweep] key, a [[table]] key.
    let m = error_of("[netwrok]\nrobots = 4\n");
    assert_mentions(&m, &["netwrok", "unknown section", "did you mean network?"]);
    let m = error_of("[sweep]\nreplicate = 2\n");
    assert_mentions(&m, &["sweep.replicate", "did you mean replicates?"]);
    // A robot's table is named by its robot.
    let m = error_of("[[robot_gains]]\nrobot = 2\nkpp = 50.0\n");
    assert_mentions(&m, &["robot_gains2.kpp", "did you mean kp?"]);
}

#[test]
fn a_shard_that_is_not_k_of_n_says_the_forms() {
    let e = syncsweep::Shard::parse("3-16", &|_| None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected K/N") && e.contains("3/16"), "{e}");
}

#[test]
fn a_misspelt_name_says_which_was_meant() {
    let m = error_of("[network]\ntopology = \"rnig\"\n");
    assert_mentions(
        &m,
        &[
            "network.topology",
            "unknown value \"rnig\"",
            "did you mean \"ring\"?",
            "small_world",
        ],
    );
}

// Damaged results files: every command that reads one words the same damage alike, naming the
// file, the line, what was expected and the likely fix.

mod damaged_results {
    use std::path::{Path, PathBuf};
    use syncsweep::output::compare::{compare, CompareOptions};
    use syncsweep::output::merge::{merge, MergeOptions};
    use syncsweep::output::summary::summary;
    use syncsweep::runner::{run_sweep, RunOptions};

    /// `sweeps/paper.toml` (3 rows) run into `dir/name`.
    fn results(dir: &Path, name: &str) -> PathBuf {
        let sweep = syncsweep::sweep::Sweep::from_file(Path::new("sweeps/paper.toml")).unwrap();
        let engine = syncsweep::Engine::cpu(1).unwrap();
        let out = dir.join(name);
        let opts = RunOptions {
            target: syncsweep::output::sink::Target::File(out.clone()),
            quiet: true,
            ..RunOptions::default()
        };
        run_sweep(&sweep, &engine, &opts).unwrap();
        out
    }

    /// The messages of `summary`, `compare` and `merge` for `file`.
    fn messages(file: &Path) -> [String; 3] {
        let out = file.with_extension("merged.csv");
        let s = summary(file, "sync_iae", 5).unwrap_err().to_string();
        let c = compare(
            file,
            &CompareOptions {
                metric: "sync_iae".into(),
                between: "network.scheme".into(),
                paired_on: None,
                higher_is_better: false,
                level: 0.95,
                test: Default::default(),
            },
        )
        .expect_err("compare refuses")
        .to_string();
        let m = merge(&[file.to_path_buf()], &out, MergeOptions::default())
            .unwrap_err()
            .to_string();
        assert!(!out.exists(), "a refused merge leaves no output");
        [s, c, m]
    }

    /// The three commands give one message (merge's prefixed with `merge: `), which mentions
    /// every one of `parts`.
    fn assert_one_message(file: &Path, parts: &[&str]) -> String {
        let [s, c, m] = messages(file);
        assert_eq!(s, c, "summary and compare word it alike");
        assert_eq!(m, format!("merge: {s}"), "merge words it alike");
        super::assert_mentions(&s, parts);
        s
    }

    #[test]
    fn a_truncated_results_file_says_where_it_is_cut_and_how_to_finish_it() {
        let dir = tempfile::tempdir().unwrap();
        let f = results(dir.path(), "cut.csv");
        let text = std::fs::read_to_string(&f).unwrap();
        let lines = text.lines().count();
        // Cut within the last row: fewer cells than the header, and no line end.
        let cut = text.trim_end().rfind(',').unwrap() - 30;
        std::fs::write(&f, &text[..cut]).unwrap();
        assert_one_message(
            &f,
            &[
                "cut.csv",
                &format!("line {lines}"),
                "cut off",
                "of the header's",
                "interrupted",
                "syncsweep run sweeps/paper.toml -o",
                "--resume",
            ],
        );
        // Cut at the end of its last cell: as many cells as the header, no line end.
        std::fs::write(&f, text.trim_end_matches('\n')).unwrap();
        let m = assert_one_message(&f, &["cut.csv", &format!("line {lines}"), "no line end"]);
        assert!(m.contains("--resume"), "{m}");
    }

    #[test]
    fn a_sweep_file_given_as_results_says_to_run_it_first() {
        assert_one_message(
            Path::new("sweeps/paper.toml"),
            &[
                "sweeps/paper.toml is a sweep file, not a results file",
                "`syncsweep run sweeps/paper.toml -o paper.csv` first",
            ],
        );
        // Under another name: its first line that is not a comment opens a table.
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("notes.csv");
        std::fs::write(&f, "# my sweep\n[network]\nrobots = 4\n").unwrap();
        assert_one_message(&f, &["notes.csv is a sweep file, not a results file"]);
    }

    #[test]
    fn a_results_file_without_a_header_says_so() {
        let dir = tempfile::tempdir().unwrap();
        let f = results(dir.path(), "head.csv");
        let first = std::fs::read_to_string(&f)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string();
        std::fs::write(&f, format!("{first}\n")).unwrap();
        assert_one_message(
            &f,
            &[
                "head.csv has no header line",
                "expected the column names",
                "--force",
            ],
        );
        std::fs::write(&f, "").unwrap();
        assert_one_message(&f, &["head.csv is empty", "expected a results file"]);
    }

    #[test]
    fn a_missing_results_file_names_it_and_what_was_expected() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("gone.csv");
        assert_one_message(
            &f,
            &[
                "cannot open",
                "gone.csv",
                "No such file",
                "syncsweep run -o FILE",
                "check the path",
            ],
        );
        // A Parquet run writes its file at the end; interrupted, only its journal is there.
        let f = dir.path().join("cut.parquet");
        std::fs::write(dir.path().join("cut.parquet.partial.rows"), "rows so far").unwrap();
        assert_one_message(
            &f,
            &[
                "cannot open",
                "cut.parquet",
                "was interrupted",
                "cut.parquet.partial.rows",
                "--resume",
            ],
        );
    }

    #[test]
    fn a_line_of_another_width_in_the_middle_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let f = results(dir.path(), "ragged.csv");
        let text = std::fs::read_to_string(&f).unwrap();
        let mut lines: Vec<&str> = text.lines().collect();
        let n = lines.len();
        // The first row loses its last cell.
        let short = lines[n - 3].rsplit_once(',').unwrap().0.to_string();
        lines[n - 3] = &short;
        std::fs::write(&f, lines.join("\n") + "\n").unwrap();
        assert_one_message(
            &f,
            &["ragged.csv", &format!("line {}", n - 2), "cells, expected"],
        );
    }

    #[test]
    fn a_damaged_parquet_file_says_what_it_is_and_where_its_rows_are() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("bad.parquet");
        std::fs::write(&f, "row,status\n0,ok\n").unwrap();
        let s = summary(&f, "sync_iae", 5).unwrap_err().to_string();
        super::assert_mentions(
            &s,
            &[
                "bad.parquet is not a Parquet file",
                "bad.parquet.partial.rows",
                "--resume",
            ],
        );
        let p = syncsweep::output::plots::plot_sweep(
            &f,
            "network.scheme",
            None,
            "sync_iae",
            &dir.path().join("x.png"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            p.contains(&s),
            "plot reads Parquet through the shared reader: {p}"
        );
    }

    #[test]
    fn resume_words_a_damaged_output_as_the_readers_do() {
        let sweep = syncsweep::sweep::Sweep::from_file(Path::new("sweeps/paper.toml")).unwrap();
        let engine = syncsweep::Engine::cpu(1).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let resume = |out: &Path| {
            let opts = RunOptions {
                target: syncsweep::output::sink::Target::File(out.to_path_buf()),
                quiet: true,
                policy: syncsweep::output::sink::Policy {
                    resume: true,
                    ..Default::default()
                },
                ..RunOptions::default()
            };
            run_sweep(&sweep, &engine, &opts).unwrap_err().to_string()
        };
        // A sweep file where the output should be.
        let f = dir.path().join("notes.csv");
        std::fs::write(&f, "[network]\nrobots = 4\n").unwrap();
        let e = resume(&f);
        assert_eq!(
            e,
            format!("--resume: {}", summary(&f, "sync_iae", 5).unwrap_err())
        );
        assert_eq!(
            std::fs::read_to_string(&f).unwrap(),
            "[network]\nrobots = 4\n"
        );
        // A row without its row number.
        let f = results(dir.path(), "rows.csv");
        let text = std::fs::read_to_string(&f).unwrap();
        let n = text.lines().count();
        std::fs::write(&f, text.replace("\n2,", "\nx,")).unwrap();
        super::assert_mentions(
            &resume(&f),
            &[
                "--resume: ",
                "rows.csv",
                &format!("line {n}"),
                "does not start with a row number",
            ],
        );
        // -o naming a sweep file is refused before anything is written.
        let e = run_sweep(
            &sweep,
            &engine,
            &RunOptions {
                target: syncsweep::output::sink::Target::File(dir.path().join("x.toml")),
                quiet: true,
                ..RunOptions::default()
            },
        )
        .unwrap_err()
        .to_string();
        super::assert_mentions(&e, &["x.toml", "sweep file", ".csv", ".parquet"]);
    }
}
