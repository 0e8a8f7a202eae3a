//! Ranking by several objectives at once (Deb, Pratap, Agarwal and Meyarivan 2002, NSGA-II):
//! constraint domination, the fast non-dominated sort into fronts, the crowding distance
//! within a front, and the hypervolume a set of points dominates. Every objective is
//! minimised here (a maximised one enters negated), as the search's ranking does.
//!
//! Each function equals pymoo 0.6's on the same points (`NonDominatedSorting`, the
//! `RankAndCrowding` survival's crowding distance, `HV`): the tests below hold them to
//! `tests/fixtures/pareto_points.csv` and `pareto_hv.csv`, written by `tests/fixtures/pareto.py`.

/// One candidate's objectives (minimised) and its total constraint violation (0: feasible).
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The aggregates of its objectives, each smallest best (a maximised one negated).
    pub objectives: Vec<f64>,
    /// Its total violation (`MISSING_PENALTY`s included); 0 where it is feasible.
    pub violation: f64,
}

impl Point {
    fn feasible(&self) -> bool {
        self.violation == 0.0
    }
}

/// Whether `a` dominates `b` in its objectives: no worse in each, better in one.
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut better = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        better |= x < y;
    }
    better
}

/// Deb's constraint domination: a feasible point dominates an infeasible one, of two
/// infeasible ones the smaller violation dominates, and of two feasible ones the one that
/// dominates in the objectives.
pub fn constraint_dominates(a: &Point, b: &Point) -> bool {
    match (a.feasible(), b.feasible()) {
        (true, false) => true,
        (false, true) => false,
        (false, false) => a.violation < b.violation,
        (true, true) => dominates(&a.objectives, &b.objectives),
    }
}

/// The fast non-dominated sort under [`constraint_dominates`]: the indices of `points` front
/// by front (the first front dominated by none), each front in index order.
pub fn fronts(points: &[Point]) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut dominated_by = vec![0usize; n];
    let mut dominating: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for j in i + 1..n {
            if constraint_dominates(&points[i], &points[j]) {
                dominating[i].push(j);
                dominated_by[j] += 1;
            } else if constraint_dominates(&points[j], &points[i]) {
                dominating[j].push(i);
                dominated_by[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut front: Vec<usize> = (0..n).filter(|&i| dominated_by[i] == 0).collect();
    while !front.is_empty() {
        let mut next = Vec::new();
        for &i in &front {
            for &j in &dominating[i] {
                dominated_by[j] -= 1;
                if dominated_by[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        out.push(std::mem::replace(&mut front, next));
    }
    out
}

/// Adds `item` to the archive `front` (its points by `key`, minimised) unless a member
/// dominates or equals it, and drops the members it dominates: kept so for every item, the
/// archive is the first of each point no item dominates.
pub fn admit<T>(front: &mut Vec<T>, item: T, key: impl Fn(&T) -> Vec<f64>) {
    let p = key(&item);
    if front.iter().any(|m| {
        let q = key(m);
        q == p || dominates(&q, &p)
    }) {
        return;
    }
    front.retain(|m| !dominates(&p, &key(m)));
    front.push(item);
}

/// Each point's front under [`fronts`] (0 first) and its [`crowding`] distance within it.
pub fn ranked(points: &[Point]) -> Vec<(usize, f64)> {
    let mut out = vec![(0, 0.0); points.len()];
    for (k, front) in fronts(points).into_iter().enumerate() {
        let objectives: Vec<Vec<f64>> = front
            .iter()
            .map(|&i| points[i].objectives.clone())
            .collect();
        for (&i, c) in front.iter().zip(crowding(&objectives)) {
            out[i] = (k, c);
        }
    }
    out
}

/// The crowding distance of each point of one front (`objectives`, one row per point): per
/// objective, the gap between its two neighbours over the objective's range, summed and
/// divided by the number of objectives; the two ends of an objective infinite. As pymoo's
/// `"cd"` computes it: a front of at most two points is all infinite, equal values keep
/// their order in the front (so of two copies, one may be an end and the other not), and an
/// objective equal on every point adds nothing (its ends included).
pub fn crowding(objectives: &[Vec<f64>]) -> Vec<f64> {
    let n = objectives.len();
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let m = objectives[0].len();
    let mut out = vec![0.0; n];
    for k in 0..m {
        let column: Vec<f64> = objectives.iter().map(|o| o[k]).collect();
        let mut order: Vec<usize> = (0..n).collect();
        // Stable, by value: pymoo's mergesort.
        order.sort_by(|&a, &b| column[a].total_cmp(&column[b]));
        let value = |r: usize| column[order[r]];
        let last = n - 1;
        let range = value(last) - value(0);
        if range == 0.0 {
            continue;
        }
        for r in 0..n {
            let gap = if r == 0 || r == last {
                f64::INFINITY
            } else {
                (value(r) - value(r - 1)) / range + (value(r + 1) - value(r)) / range
            };
            out[order[r]] += gap;
        }
    }
    out.iter().map(|c| c / m as f64).collect()
}

/// The corner a front's hypervolume is measured from when none is given: each objective's
/// worst over `points` (minimised, finite; the first generation's) moved a tenth of its size
/// further, 1.1 times it for a positive objective (or a tenth of the objective's spread where
/// the worst is 0, or 1 where every point has 0); `None` for no points.
pub fn nadir_corner(points: &[Vec<f64>]) -> Option<Vec<f64>> {
    let m = points.first()?.len();
    Some(
        (0..m)
            .map(|k| {
                let worst = points.iter().map(|p| p[k]).fold(f64::MIN, f64::max);
                let best = points.iter().map(|p| p[k]).fold(f64::MAX, f64::min);
                worst
                    + if worst != 0.0 {
                        0.1 * worst.abs()
                    } else if worst > best {
                        0.1 * (worst - best)
                    } else {
                        1.0
                    }
            })
            .collect(),
    )
}

/// The first generation's points a corner is taken from ([`nadir_corner`]): its feasible
/// candidates with every objective, or, where none is feasible, all with every objective.
pub fn corner_pool(points: &[Point]) -> Vec<Vec<f64>> {
    let whole: Vec<&Point> = points
        .iter()
        .filter(|p| p.objectives.iter().all(|x| x.is_finite()))
        .collect();
    let feasible: Vec<&Point> = whole.iter().copied().filter(|p| p.feasible()).collect();
    let pool = if feasible.is_empty() { whole } else { feasible };
    pool.into_iter().map(|p| p.objectives.clone()).collect()
}

/// The knee of a front (`points`, minimised): the point nearest the ideal once each objective
/// is scaled to `[0, 1]` over the front (its best 0, its worst 1); `None` for no points.
pub fn knee(points: &[Vec<f64>]) -> Option<usize> {
    let first = points.first()?;
    let m = first.len();
    let low: Vec<f64> = (0..m)
        .map(|k| points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let high: Vec<f64> = (0..m)
        .map(|k| {
            points
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let distance = |p: &Vec<f64>| -> f64 {
        (0..m)
            .map(|k| {
                let span = high[k] - low[k];
                if span > 0.0 {
                    ((p[k] - low[k]) / span).powi(2)
                } else {
                    0.0
                }
            })
            .sum()
    };
    (0..points.len()).min_by(|&a, &b| distance(&points[a]).total_cmp(&distance(&points[b])))
}

/// The hypervolume (the product of the objectives' units) of the region that `points`
/// dominate and that dominates `reference`: the Lebesgue measure of the union of the boxes
/// `[p, reference]`. Points that do not dominate the reference in every objective add
/// nothing. Exact, by slicing the last objective (each slice the hypervolume of one fewer
/// objective): O(n^(d - 1) log n) for n points of d objectives, which suits fronts of a few
/// thousand points in two or three.
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> f64 {
    let inside: Vec<&[f64]> = points
        .iter()
        .map(Vec::as_slice)
        .filter(|p| p.iter().zip(reference).all(|(x, r)| x < r))
        .collect();
    sliced(&inside, reference)
}

fn sliced(points: &[&[f64]], reference: &[f64]) -> f64 {
    let d = reference.len();
    if points.is_empty() {
        return 0.0;
    }
    if d == 1 {
        let best = points.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        return reference[0] - best;
    }
    if d == 2 {
        // The staircase: by the first objective, each point's step below the lowest so far.
        let mut sorted: Vec<&[f64]> = points.to_vec();
        sorted.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        let mut area = 0.0;
        let mut low = reference[1];
        for p in sorted {
            if p[1] < low {
                area += (reference[0] - p[0]) * (low - p[1]);
                low = p[1];
            }
        }
        return area;
    }
    let mut sorted: Vec<&[f64]> = points.to_vec();
    sorted.sort_by(|a, b| a[d - 1].total_cmp(&b[d - 1]));
    let mut volume = 0.0;
    for i in 0..sorted.len() {
        let top = sorted.get(i + 1).map_or(reference[d - 1], |p| p[d - 1]);
        let height = top - sorted[i][d - 1];
        if height > 0.0 {
            let slice: Vec<&[f64]> = sorted[..=i].iter().map(|p| &p[..d - 1]).collect();
            volume += height * sliced(&slice, &reference[..d - 1]);
        }
    }
    volume
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(o: &[f64], v: f64) -> Point {
        Point {
            objectives: o.to_vec(),
            violation: v,
        }
    }

    #[test]
    fn fronts_hand_sorted() {
        let p = [
            pt(&[1.0, 4.0], 0.0),
            pt(&[2.0, 2.0], 0.0),
            pt(&[4.0, 1.0], 0.0),
            pt(&[3.0, 3.0], 0.0),
            pt(&[0.0, 0.0], 2.0),
            pt(&[0.0, 0.0], 1.0),
            pt(&[5.0, 5.0], 0.0),
        ];
        assert_eq!(
            fronts(&p),
            vec![vec![0, 1, 2], vec![3], vec![6], vec![5], vec![4]]
        );
    }

    #[test]
    fn hypervolume_closed_forms() {
        // One point: a box.
        assert_eq!(hypervolume(&[vec![1.0, 2.0]], &[3.0, 5.0]), 6.0);
        assert_eq!(hypervolume(&[vec![1.0, 2.0, 0.5]], &[3.0, 5.0, 1.0]), 3.0);
        // A staircase of three points against (4, 4): 3 + 2 + 1 columns of heights 1, 2, 3.
        let stairs = [vec![1.0, 3.0], vec![2.0, 2.0], vec![3.0, 1.0]];
        assert_eq!(hypervolume(&stairs, &[4.0, 4.0]), 3.0 + 2.0 + 1.0);
        // A dominated point and one beyond the reference change nothing.
        let more = [stairs.to_vec(), vec![vec![3.0, 3.0], vec![0.0, 9.0]]].concat();
        assert_eq!(hypervolume(&more, &[4.0, 4.0]), 6.0);
        // Three boxes [e_i / 2, 1] of the unit cube (e_i the axes), by inclusion and
        // exclusion.
        let pts = [
            vec![0.5, 0.0, 0.0],
            vec![0.0, 0.5, 0.0],
            vec![0.0, 0.0, 0.5],
        ];
        // Each box 0.5, each pair's intersection 0.25, the three's 0.125.
        let want = 3.0 * 0.5 - 3.0 * 0.25 + 0.125;
        assert!((hypervolume(&pts, &[1.0, 1.0, 1.0]) - want).abs() < 1e-15);
    }

    #[test]
    fn crowding_hand_computed() {
        let f = [
            vec![0.0, 4.0],
            vec![1.0, 2.0],
            vec![3.0, 1.0],
            vec![4.0, 0.0],
        ];
        let c = crowding(&f);
        assert!(c[0].is_infinite() && c[3].is_infinite());
        // (3 - 0) / 4 + (4 - 1) / 4 over two objectives; (4 - 1) / 4 + (2 - 0) / 4.
        assert!((c[1] - (0.75 + 0.75) / 2.0).abs() < 1e-15);
        assert!((c[2] - (0.75 + 0.5) / 2.0).abs() < 1e-15);
        assert_eq!(crowding(&f[..2]), vec![f64::INFINITY; 2]);
        // A copy of an end: the end stays infinite, its copy is the next along.
        let dup = [f.to_vec(), vec![f[0].clone()]].concat();
        let c = crowding(&dup);
        assert!(c[0].is_infinite() && c[4].is_infinite(), "{c:?}");
    }
}

/// Against pymoo 0.6 on committed point sets (`tests/fixtures/pareto.py`): the fronts of the
/// non-dominated sort, each front's crowding distance and the hypervolume, on sets of 2 and 3
/// objectives with ties and copies.
#[cfg(test)]
mod against_pymoo {
    use super::*;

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
        let text = include_str!("../../tests/fixtures/pareto_points.csv");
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
        let text = include_str!("../../tests/fixtures/pareto_hv.csv");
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
}
