//! `sobol` and `morris` against SALib 1.6's `analyze` on the committed samples of
//! `tests/fixtures/sensitivity.csv` (written by `tests/fixtures/sensitivity.py`: SALib's own
//! samples of Ishigami's function and of a function of four inputs, with and without second
//! order): the indices to 1e-9, the bootstrap intervals within a fifth of SALib's (theirs and
//! ours resample from different random streams; 1,000 resamples each).

use super::{morris, sobol};

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|x| x.parse().unwrap()).collect()
}

fn equal(ours: &[f64], salib: &[f64], what: &str) {
    assert_eq!(ours.len(), salib.len(), "{what}");
    for (a, b) in ours.iter().zip(salib) {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs() + 1e-12,
            "{what}: ours {ours:?}, SALib {salib:?}"
        );
    }
}

fn same_size(ours: &[f64], salib: &[f64], what: &str) {
    assert_eq!(ours.len(), salib.len(), "{what}");
    for (a, b) in ours.iter().zip(salib) {
        assert!(
            (a - b).abs() <= 0.2 * b.abs() + 1e-9,
            "{what}: ours {ours:?}, SALib {salib:?}"
        );
    }
}

#[test]
fn sensitivity_indices_equal_salibs() {
    let text = include_str!("../../tests/fixtures/sensitivity.csv");
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let mut cases = (0, 0);
    for row in r.records() {
        let row = row.unwrap();
        let int = |k: usize| row[k].parse::<usize>().unwrap();
        let (d, n, resamples) = (int(1), int(2), int(5));
        let y = numbers(&row[7]);
        let what = |w: &str| format!("{} d {d} n {n}: {w}", &row[0]);
        match &row[0] {
            "sobol" => {
                let second = &row[3] == "1";
                let s = sobol::analyze(&y, d, second, (resamples, 0.95, 1)).unwrap();
                equal(&s.s1, &numbers(&row[8]), &what("S1"));
                equal(&s.st, &numbers(&row[10]), &what("ST"));
                equal(&s.s2, &numbers(&row[12]), &what("S2"));
                same_size(&s.s1_conf, &numbers(&row[9]), &what("S1_conf"));
                same_size(&s.st_conf, &numbers(&row[11]), &what("ST_conf"));
                same_size(&s.s2_conf, &numbers(&row[13]), &what("S2_conf"));
                cases.0 += 1;
            }
            "morris" => {
                let x: Vec<Vec<f64>> = numbers(&row[6]).chunks(d).map(<[f64]>::to_vec).collect();
                let m = morris::analyze(&x, &y, int(4), (resamples, 0.95, 1)).unwrap();
                equal(&m.mu, &numbers(&row[8]), &what("mu"));
                equal(&m.mu_star, &numbers(&row[9]), &what("mu_star"));
                equal(&m.sigma, &numbers(&row[10]), &what("sigma"));
                same_size(&m.mu_star_conf, &numbers(&row[11]), &what("mu_star_conf"));
                cases.1 += 1;
            }
            other => panic!("unknown kind {other}"),
        }
    }
    assert_eq!(cases, (4, 3));
}
