//! Pareto ranking against pymoo 0.6 on committed point sets (`tests/fixtures/pareto.py`):
//! the fronts of the non-dominated sort, each front's crowding distance and the hypervolume,
//! on sets of 2 and 3 objectives with ties and copies.

use syncsweep::stats::pareto::{crowding, fronts, hypervolume, Point};

fn num(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| {
        if s == "inf" {
            f64::INFINITY
        } else {
            s.parse().unwrap()
        }
    })
}

/// The fixture's rows: per set, its points, pymoo's front and crowding distance of each.
#[allow(clippy::type_complexity)]
fn sets() -> Vec<(Vec<Vec<f64>>, Vec<usize>, Vec<f64>)> {
    let mut out: Vec<(Vec<Vec<f64>>, Vec<usize>, Vec<f64>)> = Vec::new();
    let text = include_str!("fixtures/pareto_points.csv");
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let set: usize = c[0].parse().unwrap();
        let d: usize = c[1].parse().unwrap();
        if out.len() == set {
            out.push(Default::default());
        }
        let f: Vec<f64> = c[3..3 + d].iter().map(|x| num(x).unwrap()).collect();
        out[set].0.push(f);
        out[set].1.push(c[6].parse().unwrap());
        out[set].2.push(num(c[7]).unwrap());
    }
    out
}

#[test]
fn fronts_and_crowding_equal_pymoos() {
    let sets = sets();
    assert_eq!(sets.len(), 24);
    for (s, (f, front_of, cd)) in sets.iter().enumerate() {
        let points: Vec<Point> = f
            .iter()
            .map(|o| Point {
                objectives: o.clone(),
                violation: 0.0,
            })
            .collect();
        let ours = fronts(&points);
        for (k, front) in ours.iter().enumerate() {
            for &i in front {
                assert_eq!(front_of[i], k, "set {s}, point {i}");
            }
            let objectives: Vec<Vec<f64>> = front.iter().map(|&i| f[i].clone()).collect();
            for (&i, c) in front.iter().zip(crowding(&objectives)) {
                let want = cd[i];
                assert!(
                    c == want || (c - want).abs() < 1e-12,
                    "set {s}, point {i}: crowding {c} vs pymoo's {want}"
                );
            }
        }
        assert_eq!(ours.iter().map(Vec::len).sum::<usize>(), f.len());
    }
}

#[test]
fn hypervolume_equals_pymoos() {
    let sets = sets();
    let text = include_str!("fixtures/pareto_hv.csv");
    for line in text.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        let s: usize = c[0].parse().unwrap();
        let d: usize = c[1].parse().unwrap();
        let reference: Vec<f64> = c[2..2 + d].iter().map(|x| num(x).unwrap()).collect();
        let want: f64 = c[5].parse().unwrap();
        let ours = hypervolume(&sets[s].0, &reference);
        assert!(
            (ours - want).abs() <= 1e-12 * want.max(1e-300),
            "set {s}: {ours} vs pymoo's {want}"
        );
    }
}

#[test]
fn infeasible_points_rank_after_every_feasible_one_by_violation() {
    // Deb's constraint domination: a feasible point, however poor, before any infeasible
    // one; infeasible ones by their violation alone, equal violations one front.
    let p = |o: [f64; 2], v: f64| Point {
        objectives: o.to_vec(),
        violation: v,
    };
    let points = [
        p([9.0, 9.0], 0.0),
        p([0.0, 0.0], 0.5),
        p([1.0, 5.0], 0.0),
        p([5.0, 0.0], 0.3),
        p([0.0, 9.0], 0.3),
    ];
    assert_eq!(fronts(&points), vec![vec![2], vec![0], vec![3, 4], vec![1]]);
}
