//! `syncsweep compare`: intervals that cover a known difference, and pairing on common random
//! numbers that narrows them.

use std::fmt::Write as _;
use syncsweep::output::compare::{compare, CompareOptions};
use syncsweep::physics::metrics::METRIC_COLUMNS;

fn options(paired: bool) -> CompareOptions {
    CompareOptions {
        metric: "sync_iae".into(),
        between: "network.topology".into(),
        paired_on: paired.then(|| "sweep.replicate".into()),
        higher_is_better: false,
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
    assert!(paired.json().contains("\"ci95\": ["));
}

#[test]
fn a_crn_sweep_pairs_tighter_than_it_compares_unpaired() {
    use syncsweep::runner::{run_sweep, RunOptions};
    let sweep = syncsweep::Sweep::from_toml_str(
        "[sweep]\nreplicates = 6\n[network]\ntopology = [\"ring\", \"complete\"]\ncoupling = 2.0\n[integrator]\nduration = 1.0\n[initial]\nkind = \"random\"\nseed_by = \"replicate\"\n[[disturbance]]\nrobot = 2\nfx = 1.0\nt0 = 0.5\nduration = 0.05\n",
        "crn.toml",
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("crn.parquet");
    let engine = syncsweep::Engine::cpu(1).unwrap();
    run_sweep(
        &sweep,
        &engine,
        &RunOptions {
            target: syncsweep::output::sink::Target::File(out.clone()),
            quiet: true,
            ..RunOptions::default()
        },
    )
    .unwrap();
    let paired = compare(&out, &options(true)).unwrap();
    let unpaired = compare(&out, &options(false)).unwrap();
    let width = |c: &syncsweep::output::compare::Comparison| c.pairs[0].ci.1 - c.pairs[0].ci.0;
    assert_eq!(paired.pairs[0].n, 6);
    assert!(
        width(&paired) < width(&unpaired),
        "{} vs {}",
        width(&paired),
        width(&unpaired)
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
