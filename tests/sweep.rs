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
