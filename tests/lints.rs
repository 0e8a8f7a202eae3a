//! A sweep file that is valid but most likely does not mean what it says is named before
//! anything runs (a warning on stderr, an error with `--strict`): replicates that cannot
//! differ, a push or a metrics window at or after the end of the run, a key set twice for one
//! robot. And what a row is says so: a robot's table is named by its robot, `plant.mode` by
//! the mode the row ran, and `--engine auto` weighs every row.

mod common;
use common::cli::{bin, read_rows};
use syncsweep::sweep::Sweep;

fn lints(text: &str) -> Vec<String> {
    Sweep::from_toml_str(text, "l.toml")
        .unwrap()
        .lints
        .iter()
        .map(|l| l.to_string())
        .collect()
}

#[test]
fn replicates_that_cannot_differ_are_named() {
    let l = lints("[sweep]\nreplicates = 3\n");
    assert_eq!(l.len(), 1, "{l:?}");
    assert!(
        l[0].starts_with(
            "l.toml: sweep.replicates: the 3 replicates of each grid point cannot differ"
        ),
        "{}",
        l[0]
    );
    // A start drawn per replicate, or plants drawn per replicate, make them differ.
    assert!(lints("[sweep]\nreplicates = 3\n[initial]\nkind = \"random\"\n").is_empty());
    let drawn = "[sweep]\nreplicates = 3\n[plant]\nmass_spread = 0.1\nseed_by = \"replicate\"\n";
    assert!(lints(drawn).is_empty());
    // Spreads drawn once for every replicate do not.
    assert_eq!(
        lints("[sweep]\nreplicates = 3\n[plant]\nmass_spread = 0.1\n").len(),
        1
    );
    assert!(lints("[sweep]\nreplicates = 1\n").is_empty());
}

#[test]
fn a_push_or_a_window_at_the_end_of_the_run_is_named_with_its_row() {
    let l = lints("[integrator]\nduration = [1.0, 4.0]\n[[disturbance]]\nrobot = 1\nt0 = 2.0\n");
    assert_eq!(
        l,
        [
            "l.toml: disturbance1.t0: the push starts at 2 s, when the run has ended (1 s): it \
          never acts (row 0)"
        ]
    );
    let l = lints("[integrator]\nduration = 1.0\n[metrics]\nt_from = 1.0\n");
    assert_eq!(l.len(), 1, "{l:?}");
    assert!(
        l[0].contains("metrics.t_from") && l[0].contains("one sample"),
        "{}",
        l[0]
    );
}

#[test]
fn a_key_set_twice_for_one_robot_is_named_and_the_last_holds() {
    let text = "[[robot_plant]]\nrobot = 2\npayload = 0.1\n[[robot_plant]]\nrobot = 3\nviscous = 0.01\n[[robot_plant]]\nrobot = 2\npayload = 0.2\n";
    let s = Sweep::from_toml_str(text, "l.toml").unwrap();
    let l: Vec<String> = s.lints.iter().map(|l| l.to_string()).collect();
    assert_eq!(
        l,
        ["l.toml: robot_plant2.payload: set twice for robot 2, by [[robot_plant]] tables 1 and 3 \
          of the file: the last holds"]
    );
    let net = s.network(0).unwrap();
    let plant = net.plant.as_ref().expect("a plant");
    // Link 3 carries the payload: 0.38 kg and the last table's 0.2 kg.
    assert!(
        (plant.robots[1].m[2] - 0.58).abs() < 1e-12,
        "robot 2's payload"
    );
    assert_eq!(plant.robots[0].m[2], 0.38);
    assert_eq!(plant.friction[2].viscous.x, 0.01, "robot 3's friction");
}

#[test]
fn a_robots_columns_are_named_by_its_robot_and_plant_mode_by_the_mode_run() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("r.toml");
    std::fs::write(
        &sweep,
        "[network]\nrobots = [3, 4]\n[integrator]\nduration = 0.05\n[initial]\nkind = \"random\"\n[[robot_plant]]\nrobot = 3\npayload = [0.0, 0.2]\n",
    )
    .unwrap();
    let out = dir.path().join("r.csv");
    let o = bin()
        .args(["run", "--engine", "cpu", "-q", "-o"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = read_rows(&out);
    assert!(h.iter().any(|c| c == "robot_plant3.payload"), "{h:?}");
    assert!(!h.iter().any(|c| c.starts_with("robot_plant1.")), "{h:?}");
    let mode = h.iter().position(|c| c == "plant.mode").unwrap();
    let modes: Vec<&str> = rows.iter().map(|r| r[mode].as_str()).collect();
    // Robot 3's payload of 0 is neutral: the exact mode; 0.2 kg makes it the plant mode.
    assert_eq!(modes, ["exact", "plant", "exact", "plant"]);
}

#[test]
fn auto_weighs_every_row_and_every_evaluation_of_a_search() {
    let s = Sweep::from_toml_str(
        "[network]\nrobots = [4, 64]\n[integrator]\ndt = 0.01\nduration = 1.0\n[initial]\nkind = \"random\"\n",
        "w.toml",
    )
    .unwrap();
    let w = syncsweep::runner::Work::of_sweep(&s);
    assert_eq!(w.robot_steps, (4 + 64) * 100);
    assert_eq!(w.how, "over all 2 rows");
    let search = Sweep::from_file(std::path::Path::new("sweeps/tune_robust.toml")).unwrap();
    let w = syncsweep::optimize::work(&search).unwrap();
    // 2 searches x 12 candidates x 16 draws x 25 generations, 4 robots x 600 steps each.
    assert_eq!(w.robot_steps, 2 * 12 * 16 * 25 * 4 * 600);
    assert!(
        w.how
            .contains("2 searches x 12 candidates x 16 draws x 25 generations"),
        "{}",
        w.how
    );
    // A shard chooses its engine by the whole grid's work, and says so: every shard then
    // takes the same engine, and their files merge.
    let shard = syncsweep::runner::Shard { index: 1, count: 2 };
    let s = w.clone().for_shard(Some(shard));
    assert_eq!(s.robot_steps, w.robot_steps);
    assert!(
        s.how.ends_with(
            "the whole sweep's, for shard 1/2, so that every shard takes the same engine"
        ),
        "{}",
        s.how
    );
    assert_eq!(w.clone().for_shard(None), w);
}

#[test]
fn the_cli_warns_before_it_runs_and_strict_refuses() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = dir.path().join("w.toml");
    std::fs::write(
        &sweep,
        "[sweep]\nreplicates = 2\n[integrator]\nduration = 0.05\n",
    )
    .unwrap();
    let o = bin()
        .args(["run", "--engine", "cpu", "-q"])
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("warning: "), "{err}");
    assert!(err.contains("sweep.replicates"), "{err}");
    let o = bin()
        .args(["run", "--engine", "cpu", "-q", "--strict"])
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("refused: --strict"), "{err}");
    assert!(o.stdout.is_empty(), "no row was written");
    // A refusal comes before the engine's line: nothing is said to run that does not.
    let out = dir.path().join("taken.csv");
    std::fs::write(&out, "kept\n").unwrap();
    let o = bin()
        .args(["run", "--engine", "cpu", "-q", "-o"])
        .arg(&out)
        .arg(&sweep)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("already exists"),
        "{err}"
    );
    assert!(!err.contains("engine: "), "{err}");
}

#[test]
fn an_integral_gain_no_row_uses_is_named() {
    let l = lints("[control]\nki = 300.0\n");
    assert_eq!(l.len(), 1, "{l:?}");
    assert!(
        l[0].starts_with(
            "l.toml: control.ki: an integral gain acts only under control.law = \"pid\""
        ),
        "{}",
        l[0]
    );
    let robot = lints("[[robot_gains]]\nrobot = 2\nki = 50.0\n");
    assert_eq!(robot.len(), 1, "{robot:?}");
    // Where some row runs pid, or the gain is 0, there is nothing to say.
    assert!(lints("[control]\nlaw = [\"computed_torque\", \"pid\"]\nki = 300.0\n").is_empty());
    assert!(lints("[control]\nki = 0.0\n").is_empty());
}

#[test]
fn an_adaptation_gain_no_row_uses_is_named() {
    let l = lints("[control]\ngamma = 0.02\n");
    assert_eq!(l.len(), 1, "{l:?}");
    assert!(
        l[0].starts_with(
            "l.toml: control.gamma: the payload estimate's gain or bound acts only under \
             control.law = \"adaptive\""
        ),
        "{}",
        l[0]
    );
    assert_eq!(lints("[control]\npayload_max = 0.3\n").len(), 1);
    // Where some row adapts, or the keys are left at their defaults, there is nothing to say.
    assert!(lints("[control]\nlaw = [\"pid\", \"adaptive\"]\ngamma = 0.02\n").is_empty());
    assert!(lints("[control]\nkp = 120.0\n").is_empty());
}
