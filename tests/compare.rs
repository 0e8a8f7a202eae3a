//! `syncsweep compare`: intervals that cover a known difference, and pairing on common random
//! numbers that narrows them.

mod common;
// `syncsweep sensitivity`, from the command line.
#[path = "compare/sensitivity.rs"]
mod sensitivity;

use std::fmt::Write as _;
use syncsweep::output::compare::{compare, CompareOptions, Test};
use syncsweep::physics::metrics::METRIC_COLUMNS;

fn options(paired: bool) -> CompareOptions {
    CompareOptions {
        metric: "sync_iae".into(),
        between: "network.topology".into(),
        paired_on: paired.then(|| "sweep.replicate".into()),
        higher_is_better: false,
        level: 0.95,
        test: Test::T,
    }
}

/// A results CSV of two topologies x two gains x `reps` replicates: `ring` is `complete` plus
/// exactly `delta`, on top of a replicate's own level (spread over 0..50) and a small noise.
fn synthetic(dir: &std::path::Path, delta: f64, reps: usize) -> std::path::PathBuf {
    let mut s = String::from("row,network.topology,control.kp,sweep.replicate");
    for c in &METRIC_COLUMNS {
        let _ = write!(s, ",{}", c.name);
    }
    s.push('\n');
    let mut seed = 12345u64;
    let mut noise = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.2
    };
    let mut row = 0;
    for topo in ["ring", "complete"] {
        for kp in [50.0, 100.0] {
            for r in 0..reps {
                let level = 50.0 * ((r * 7919) % reps) as f64 / reps as f64 + kp / 100.0;
                let v = level + if topo == "ring" { delta } else { 0.0 } + noise();
                let _ = write!(s, "{row},{topo},{kp},{r}");
                for c in &METRIC_COLUMNS {
                    s.push(',');
                    match c.name {
                        "sync_iae" => {
                            let _ = write!(s, "{v}");
                        }
                        "status" => s.push_str("ok"),
                        _ => {}
                    }
                }
                s.push('\n');
                row += 1;
            }
        }
    }
    let p = dir.join("synthetic.csv");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn the_interval_covers_a_known_difference_and_pairing_narrows_it() {
    let dir = tempfile::tempdir().unwrap();
    let file = synthetic(dir.path(), 1.0, 30);
    let paired = compare(&file, &options(true)).unwrap();
    let unpaired = compare(&file, &options(false)).unwrap();
    for c in [&paired, &unpaired] {
        assert_eq!(c.pairs.len(), 1);
        let p = &c.pairs[0];
        assert_eq!(
            (p.a.as_str(), p.b.as_str(), p.cells),
            ("ring", "complete", 2)
        );
        assert!(p.ci.0 < 1.0 && 1.0 < p.ci.1, "{:?} covers 1.0", p.ci);
        assert!((p.mean - 1.0).abs() < 0.1, "{}", p.mean);
    }
    let width = |c: &syncsweep::output::compare::Comparison| c.pairs[0].ci.1 - c.pairs[0].ci.0;
    assert_eq!(paired.pairs[0].n, 60);
    assert!(
        width(&paired) * 20.0 < width(&unpaired),
        "{} vs {}",
        width(&paired),
        width(&unpaired)
    );
    // Lower is better: complete has the lower value in every pair.
    assert_eq!((paired.pairs[0].a_wins, paired.pairs[0].b_wins), (0.0, 1.0));
    assert!(paired.json().contains("\"ci\": ["));
    assert!(paired.json().contains("\"level\": 0.95") && paired.json().contains("\"p_holm\""));
}

#[test]
fn p_values_and_levels_are_the_statistics_of_the_pairs() {
    use syncsweep::stats::{ranks, student};
    let dir = tempfile::tempdir().unwrap();
    // A difference of 0.02 in noise of 0.1: not sure, so p lies inside (0, 1).
    let file = synthetic(dir.path(), 0.02, 12);
    let mut r = csv::Reader::from_path(&file).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, kp, rep, m) = (
        col("network.topology"),
        col("control.kp"),
        col("sweep.replicate"),
        col("sync_iae"),
    );
    let value = |topo: &str, k: &str, r: &str| -> f64 {
        rows.iter()
            .find(|x| x[t] == topo && x[kp] == k && x[rep] == r)
            .map(|x| x[m].parse().unwrap())
            .unwrap()
    };
    let mut d = Vec::new();
    for k in ["50", "100"] {
        for r in 0..12 {
            let r = r.to_string();
            d.push(value("ring", k, &r) - value("complete", k, &r));
        }
    }
    for (level, test) in [(0.95, Test::T), (0.8, Test::T), (0.95, Test::Wilcoxon)] {
        let c = compare(
            &file,
            &CompareOptions {
                level,
                test,
                ..options(true)
            },
        )
        .unwrap();
        let p = &c.pairs[0];
        let want = student::paired(&d);
        assert_eq!(p.ci, want.interval(level), "the interval at {level}");
        let p_want = match test {
            Test::T => want.p(),
            Test::Wilcoxon => ranks::wilcoxon(&d).p,
        };
        assert_eq!((p.p, p.p_holm), (p_want, p_want), "one pair: Holm leaves p");
        assert!(p.p > 0.0 && p.p < 1.0);
        assert!(c.text().contains(&format!("{} % interval", 100.0 * level)));
    }
    let wide = compare(
        &file,
        &CompareOptions {
            level: 0.99,
            ..options(true)
        },
    )
    .unwrap();
    let narrow = compare(
        &file,
        &CompareOptions {
            level: 0.5,
            ..options(true)
        },
    )
    .unwrap();
    assert!(wide.pairs[0].ci.0 < narrow.pairs[0].ci.0 && narrow.pairs[0].ci.1 < wide.pairs[0].ci.1);
    let err = compare(
        &file,
        &CompareOptions {
            level: 95.0,
            ..options(true)
        },
    )
    .unwrap_err();
    assert!(err.to_string().contains("--level 95"), "{err}");
}

/// `text` (a sweep file) run into a Parquet file in `dir`.
fn run(dir: &std::path::Path, text: &str) -> std::path::PathBuf {
    use syncsweep::runner::{run_sweep, RunOptions};
    let sweep = syncsweep::Sweep::from_toml_str(text, "crn.toml").unwrap();
    let out = dir.join("crn.parquet");
    let engine = syncsweep::Engine::cpu(1).unwrap();
    run_sweep(
        &sweep,
        &engine,
        &RunOptions {
            target: syncsweep::output::sink::Target::File(out.clone()),
            quiet: true,
            policy: syncsweep::output::sink::Policy {
                force: true,
                ..Default::default()
            },
            ..RunOptions::default()
        },
    )
    .unwrap();
    out
}

/// Two topologies, 6 replicates of a random start (common to a replicate), robot 2 pushed.
const CRN: &str = "[sweep]\nreplicates = 6\n[network]\ntopology = [\"ring\", \"complete\"]\ncoupling = 2.0\n[integrator]\ndt = 0.005\nduration = 1.0\n[initial]\nkind = \"random\"\nseed_by = \"replicate\"\n[[disturbance]]\nrobot = 2\nfx = 1.0\nt0 = 0.5\nduration = 0.05\n";

#[test]
fn a_crn_sweep_pairs_tighter_than_it_compares_unpaired() {
    // Robots 10 % off the model, the same in the rows of a replicate: the coupling acts on
    // them, so that each replicate's difference between the topologies is its own.
    let dir = tempfile::tempdir().unwrap();
    let plants = "[plant]\nmass_spread = 0.1\ninertia_spread = 0.1\nseed_by = \"replicate\"\n";
    let out = run(dir.path(), &format!("{CRN}{plants}"));
    let paired = compare(&out, &options(true)).unwrap();
    let unpaired = compare(&out, &options(false)).unwrap();
    let width = |c: &syncsweep::output::compare::Comparison| c.pairs[0].ci.1 - c.pairs[0].ci.0;
    assert_eq!(paired.pairs[0].n, 6);
    assert_eq!(paired.pairs[0].distinct, 6, "{:?}", paired.pairs[0]);
    assert_eq!(paired.pairs[0].note, None);
    assert!(
        width(&paired) < width(&unpaired),
        "{} vs {}",
        width(&paired),
        width(&unpaired)
    );
}

#[test]
fn pairs_of_copies_count_once_and_the_interval_is_not_given() {
    // Identical robots in the exact mode: the topology changes only the response to the push,
    // the same on every replicate, so the six pair differences are one difference six times.
    // Scored after the start has decayed (as sweeps/topology_crn.toml once was).
    let dir = tempfile::tempdir().unwrap();
    let late = CRN
        .replace("duration = 1.0", "duration = 5.0")
        .replace("t0 = 0.5", "t0 = 4.5")
        + "[metrics]\nt_from = 4.5\n";
    let out = run(dir.path(), &late);
    let paired = compare(&out, &options(true)).unwrap();
    let p = &paired.pairs[0];
    assert_eq!((p.n, p.distinct, p.cells), (6, 1, 1), "{p:?}");
    assert!(p.ci.0.is_nan() && p.ci.1.is_nan(), "{p:?}");
    let note = p.note.as_deref().unwrap();
    assert!(
        note.contains("6 pairs give 1 distinct differences") && note.contains("not meaningful"),
        "{note}"
    );
    assert!(
        paired.text().contains("not meaningful"),
        "{}",
        paired.text()
    );
    assert!(
        paired.json().contains("\"distinct\": 1"),
        "{}",
        paired.json()
    );
    // Unpaired too: the rows of a level are copies where they are scored.
    let unpaired = compare(&out, &options(false)).unwrap();
    let note = unpaired.pairs[0].note.as_deref().unwrap();
    assert!(
        note.contains("6 rows per level give 1 distinct values"),
        "{note}"
    );
}

#[test]
fn bad_columns_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let file = synthetic(dir.path(), 1.0, 4);
    let mut o = options(true);
    o.metric = "sync_tme".into();
    let e = compare(&file, &o).unwrap_err().to_string();
    assert!(e.contains("sync_tme"), "{e}");
    let mut o = options(false);
    o.between = "sync_iae".into();
    let e = compare(&file, &o).unwrap_err().to_string();
    assert!(e.contains("a metric"), "{e}");
    let mut o = options(false);
    o.between = "control.kp".into();
    assert_eq!(compare(&file, &o).unwrap().pairs[0].a, "50");
}
