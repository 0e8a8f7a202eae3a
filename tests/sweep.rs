//! Sweep files: row order, designs, zip, replicates, and rows that reproduce alone.

use syncsweep::sweep::{Sweep, Value};

fn sweep(text: &str) -> Sweep {
    Sweep::from_toml_str(text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn num(s: &Sweep, row: u64, key: &str) -> f64 {
    s.assignment(row)[s.param_index(key).unwrap()]
        .as_f64()
        .unwrap()
}

#[test]
fn grid_rows_cross_axes_with_the_last_fastest() {
    let s = sweep("[control]\nkp = [1.0, 2.0]\nkd = [10.0, 20.0, 30.0]\n");
    assert_eq!(s.rows(), 6);
    let got: Vec<(f64, f64)> = (0..6)
        .map(|r| (num(&s, r, "control.kp"), num(&s, r, "control.kd")))
        .collect();
    assert_eq!(
        got,
        [
            (1.0, 10.0),
            (1.0, 20.0),
            (1.0, 30.0),
            (2.0, 10.0),
            (2.0, 20.0),
            (2.0, 30.0)
        ]
    );
}

#[test]
fn ranges_hit_their_ends_exactly() {
    let s = sweep("[network]\ncoupling = { from = 0.0, to = 2.0, steps = 5 }\n[integrator]\ndt = { from = 1e-4, to = 1e-2, steps = 3, log = true }\n");
    assert_eq!(s.rows(), 15);
    let c: Vec<f64> = (0..5).map(|k| num(&s, 3 * k, "network.coupling")).collect();
    assert_eq!(c, [0.0, 0.5, 1.0, 1.5, 2.0]);
    let dt: Vec<f64> = (0..3).map(|k| num(&s, k, "integrator.dt")).collect();
    assert_eq!(dt[0], 1e-4);
    assert!((dt[1] - 1e-3).abs() < 1e-15);
    assert_eq!(dt[2], 1e-2);
}

#[test]
fn zipped_lists_move_together() {
    let s = sweep("[sweep]\nzip = [[\"control.kp\", \"control.kd\"]]\n[control]\nkp = [100.0, 400.0]\nkd = [20.0, 40.0]\n[network]\ncoupling = [0.0, 1.0]\n");
    assert_eq!(s.rows(), 4);
    let got: Vec<(f64, f64, f64)> = (0..4)
        .map(|r| {
            (
                num(&s, r, "control.kp"),
                num(&s, r, "control.kd"),
                num(&s, r, "network.coupling"),
            )
        })
        .collect();
    // [network] comes before [control] in the catalogue: the coupling axis is the slower one.
    assert_eq!(
        got,
        [
            (100.0, 20.0, 0.0),
            (400.0, 40.0, 0.0),
            (100.0, 20.0, 1.0),
            (400.0, 40.0, 1.0)
        ]
    );
}

#[test]
fn replicates_repeat_a_point_with_new_initial_conditions() {
    let s = sweep(
        "[sweep]\nreplicates = 3\n[control]\nkp = [50.0, 100.0]\n[initial]\nkind = \"random\"\n",
    );
    assert_eq!(s.rows(), 6);
    let seed_col = s.param_index("initial.seed").unwrap();
    let seeds: Vec<Value> = (0..6).map(|r| s.assignment(r)[seed_col].clone()).collect();
    for r in 0..3 {
        assert_eq!(num(&s, r, "control.kp"), 50.0);
        assert_eq!(s.assignment(r).last().unwrap(), &Value::Int(r as i64));
    }
    for i in 0..6 {
        for j in 0..i {
            assert_ne!(
                seeds[i], seeds[j],
                "rows {i} and {j} share initial conditions"
            );
        }
    }
    assert_eq!(s.columns().last().unwrap(), "sweep.replicate");
    let n0 = s.network(0).unwrap();
    let n1 = s.network(1).unwrap();
    assert_ne!(n0.q0, n1.q0);
    // A row is reproducible alone, from another parse of the same file.
    let again = sweep(
        "[sweep]\nreplicates = 3\n[control]\nkp = [50.0, 100.0]\n[initial]\nkind = \"random\"\n",
    );
    assert_eq!(again.network(4).unwrap().q0, s.network(4).unwrap().q0);
}

#[test]
fn seed_by_replicate_gives_every_grid_point_of_a_replicate_the_same_start() {
    let text = |by: &str| {
        format!(
            "[sweep]\nreplicates = 3\n[network]\ntopology = [\"ring\", \"complete\"]\ncoupling = [0.5, 2.0]\n[initial]\nkind = \"random\"\nseed_by = \"{by}\"\n"
        )
    };
    let crn = sweep(&text("replicate"));
    let own = sweep(&text("row"));
    assert_eq!(crn.rows(), 12);
    let rep = |s: &Sweep, r: u64| s.assignment(r).last().cloned().unwrap();
    for a in 0..12 {
        for b in 0..a {
            let (na, nb) = (crn.network(a).unwrap(), crn.network(b).unwrap());
            if rep(&crn, a) == rep(&crn, b) {
                // Bit for bit: the same stream, the same draws.
                assert_eq!(na.q0, nb.q0, "rows {a} and {b}, one replicate");
                assert_eq!(na.qd0, nb.qd0);
            } else {
                assert_ne!(na.q0, nb.q0, "rows {a} and {b}, two replicates");
            }
            assert_ne!(own.network(a).unwrap().q0, own.network(b).unwrap().q0);
        }
    }
    // The default is the row, as before the key existed.
    let default = sweep(&text("row").replace("seed_by = \"row\"\n", ""));
    for r in 0..12 {
        assert_eq!(default.network(r).unwrap().q0, own.network(r).unwrap().q0);
    }
    // The CSV shows each row's seed, and the row pasted back alone reproduces it.
    let seed = crn.assignment(7)[crn.param_index("initial.seed").unwrap()].clone();
    let Value::Int(seed) = seed else {
        panic!("a drawn seed")
    };
    let alone = sweep(&format!(
        "[network]\ntopology = \"complete\"\ncoupling = 2.0\n[initial]\nkind = \"random\"\nseed = {seed}\n"
    ));
    assert_eq!(alone.network(0).unwrap().q0, crn.network(7).unwrap().q0);
}

#[test]
fn a_sharded_crn_sweep_gives_the_rows_of_the_whole() {
    use syncsweep::runner::{run_sweep, RunOptions, Shard};
    let s = sweep(
        "[sweep]\nreplicates = 2\n[network]\ncoupling = [0.5, 1.0, 2.0]\n[integrator]\nduration = 0.05\n[initial]\nkind = \"random\"\nseed_by = \"replicate\"\n",
    );
    let dir = tempfile::tempdir().unwrap();
    let engine = syncsweep::Engine::cpu(1).unwrap();
    let rows = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .skip(1)
            .map(String::from)
            .collect()
    };
    let whole = dir.path().join("whole.csv");
    let opts = |out: &std::path::Path, shard| RunOptions {
        target: syncsweep::output::sink::Target::File(out.to_path_buf()),
        shard,
        quiet: true,
        ..RunOptions::default()
    };
    run_sweep(&s, &engine, &opts(&whole, None)).unwrap();
    let mut parts = Vec::new();
    for index in 0..3 {
        let p = dir.path().join(format!("s{index}.csv"));
        run_sweep(&s, &engine, &opts(&p, Some(Shard { index, count: 3 }))).unwrap();
        parts.extend(rows(&p));
    }
    assert_eq!(parts, rows(&whole));
}

fn sampled(design: &str, n: u64) -> Sweep {
    sweep(&format!(
        "[sweep]\ndesign = \"{design}\"\nsamples = {n}\nseed = 3\n[control]\nkp = {{ from = 10.0, to = 1000.0, log = true }}\n[network]\ncoupling = {{ from = 0.0, to = 2.0 }}\nscheme = [\"none\", \"laplacian\"]\n"
    ))
}

#[test]
fn sampling_designs_stay_in_range_and_fill_it() {
    for design in ["random", "lhs", "sobol"] {
        let s = sampled(design, 200);
        assert_eq!(s.rows(), 400, "{design}: 2 grid points x 200 samples");
        let kp: Vec<f64> = (0..200).map(|r| num(&s, r, "control.kp")).collect();
        let c: Vec<f64> = (0..200).map(|r| num(&s, r, "network.coupling")).collect();
        assert!(kp.iter().all(|&x| (10.0..=1000.0).contains(&x)), "{design}");
        assert!(c.iter().all(|&x| (0.0..=2.0).contains(&x)), "{design}");
        // Log-uniform: about half the points below the geometric middle, 100.
        let below = kp.iter().filter(|&&x| x < 100.0).count();
        assert!(
            (70..=130).contains(&below),
            "{design}: {below} of 200 below 100"
        );
        // The grid axis is slowest: the same samples again for the second scheme.
        assert_eq!(num(&s, 7, "control.kp"), num(&s, 207, "control.kp"));
    }
    // Latin hypercube: every one of the 200 strata of each parameter used exactly once.
    let s = sampled("lhs", 200);
    for (key, lo, hi, log) in [
        ("control.kp", 10.0f64, 1000.0f64, true),
        ("network.coupling", 0.0, 2.0, false),
    ] {
        let mut strata: Vec<usize> = (0..200)
            .map(|r| {
                let x = num(&s, r, key);
                let u = if log {
                    (x.ln() - lo.ln()) / (hi.ln() - lo.ln())
                } else {
                    (x - lo) / (hi - lo)
                };
                (u * 200.0).floor() as usize
            })
            .collect();
        strata.sort();
        assert_eq!(strata, (0..200).collect::<Vec<_>>(), "{key}");
    }
    // Sobol: a low-discrepancy set leaves no 1/16 x 1/16 cell of 256 points empty by much.
    let s = sampled("sobol", 256);
    let mut cells = [0usize; 16 * 16];
    for r in 0..256 {
        let u = ((num(&s, r, "control.kp").ln() - 10f64.ln()) / (1000f64.ln() - 10f64.ln()) * 16.0)
            as usize;
        let v = (num(&s, r, "network.coupling") / 2.0 * 16.0) as usize;
        cells[u.min(15) * 16 + v.min(15)] += 1;
    }
    let empty = cells.iter().filter(|&&c| c == 0).count();
    assert!(empty < 256 / 4, "sobol left {empty} of 256 cells empty");
}

#[test]
fn a_row_pasted_back_into_a_sweep_file_reproduces_it() {
    let s = sampled("sobol", 64);
    let row = 77;
    let vals = s.assignment(row);
    let mut text = String::new();
    for (name, v) in s.columns().iter().zip(&vals) {
        if *v != Value::Unset {
            let cell = match v {
                Value::Str(x) => format!("\"{x}\""),
                other => other.to_string(),
            };
            text.push_str(&format!("{name} = {cell}\n"));
        }
    }
    let one = Sweep::from_toml_str(&text, "pasted.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(one.rows(), 1);
    let a = syncsweep::engine::cpu::simulate(&s.network(row).unwrap());
    let b = syncsweep::engine::cpu::simulate(&one.network(0).unwrap());
    assert_eq!(a, b);
}
