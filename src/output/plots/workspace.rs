//! The workspace of one five-bar in the crate's working mode ("P points up", MODEL.md 1): the
//! points `P` that forward kinematics reaches for some `(q1, q2)`.
//!
//! `P` is reached exactly when there are elbows `B` on the circles `(A, L1)` and `(P, L3)` and
//! `D` on `(E, L2)` and `(P, L4)` with `P` on the left of `B -> D`: forward kinematics at the
//! corresponding angles then returns that `P`. The outline is traced by marching squares over
//! that exact test, each crossing refined by bisection.

use crate::model::robot::RobotParams;

fn circle_meet(c1: [f64; 2], r1: f64, c2: [f64; 2], r2: f64) -> Option<[[f64; 2]; 2]> {
    let (dx, dy) = (c2[0] - c1[0], c2[1] - c1[1]);
    let d2 = dx * dx + dy * dy;
    let d = d2.sqrt();
    if d.is_nan() || d <= 0.0 {
        return None;
    }
    let a = (r1 * r1 - r2 * r2 + d2) / (2.0 * d);
    let h2 = r1 * r1 - a * a;
    if h2.is_nan() || h2 < 0.0 {
        return None;
    }
    let h = h2.sqrt();
    let (ux, uy) = (dx / d, dy / d);
    let (mx, my) = (c1[0] + a * ux, c1[1] + a * uy);
    Some([[mx - h * uy, my + h * ux], [mx + h * uy, my - h * ux]])
}

/// Whether forward kinematics reaches `p` for some actuated angles.
pub fn workspace_contains(robot: &RobotParams, p: [f64; 2]) -> bool {
    let [l1, l2, l3, l4, l5] = robot.l;
    let Some(bs) = circle_meet([0.0, 0.0], l1, p, l3) else {
        return false;
    };
    let Some(ds) = circle_meet([l5, 0.0], l2, p, l4) else {
        return false;
    };
    bs.iter().any(|b| {
        ds.iter().any(|d| {
            let (ux, uy) = (d[0] - b[0], d[1] - b[1]);
            let (vx, vy) = (p[0] - b[0], p[1] - b[1]);
            ux * vy - uy * vx > 0.0
        })
    })
}

/// The outline of the workspace as polylines (m), from a grid of about `cells` cells along the
/// longer side of the bounding box; a closed curve repeats its first point at its end.
pub fn workspace_outline(robot: &RobotParams, cells: usize) -> Vec<Vec<[f64; 2]>> {
    chain(&outline_segments(robot, cells))
}

/// Joins segments that share end points (bit for bit) into polylines.
fn chain(segs: &[[[f64; 2]; 2]]) -> Vec<Vec<[f64; 2]>> {
    use std::collections::HashMap;
    let key = |p: [f64; 2]| (p[0].to_bits(), p[1].to_bits());
    let mut at: HashMap<(u64, u64), Vec<usize>> = HashMap::new();
    for (k, s) in segs.iter().enumerate() {
        at.entry(key(s[0])).or_default().push(k);
        at.entry(key(s[1])).or_default().push(k);
    }
    let mut used = vec![false; segs.len()];
    let mut out = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let mut line = std::collections::VecDeque::from(vec![segs[start][0], segs[start][1]]);
        // Grow at the back, then at the front.
        for front in [false, true] {
            loop {
                let end = if front { line[0] } else { line[line.len() - 1] };
                let next = at[&key(end)].iter().copied().find(|&k| !used[k]);
                let Some(k) = next else { break };
                used[k] = true;
                let s = segs[k];
                let other = if key(s[0]) == key(end) { s[1] } else { s[0] };
                if front {
                    line.push_front(other);
                } else {
                    line.push_back(other);
                }
            }
        }
        out.push(line.into_iter().collect());
    }
    out
}

fn outline_segments(robot: &RobotParams, cells: usize) -> Vec<[[f64; 2]; 2]> {
    let [l1, l2, l3, l4, l5] = robot.l;
    let r = (l1 + l3).max(l2 + l4);
    let (x0, x1) = (-(l1 + l3), l5 + l2 + l4);
    let (y0, y1) = (-r, r);
    let side = (x1 - x0).max(y1 - y0);
    let h = side / cells.max(4) as f64;
    let nx = ((x1 - x0) / h).ceil() as usize + 2;
    let ny = ((y1 - y0) / h).ceil() as usize + 2;
    let gx = |i: usize| x0 - h + i as f64 * h;
    let gy = |j: usize| y0 - h + j as f64 * h;
    let inside: Vec<bool> = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| workspace_contains(robot, [gx(i), gy(j)]))
        .collect();
    let at = |i: usize, j: usize| inside[j * nx + i];
    // Crossing on the edge from grid point a (inside == ia) to b.
    let refine = |a: [f64; 2], b: [f64; 2], ia: bool| {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..30 {
            let m = 0.5 * (lo + hi);
            let p = [a[0] + m * (b[0] - a[0]), a[1] + m * (b[1] - a[1])];
            if workspace_contains(robot, p) == ia {
                lo = m;
            } else {
                hi = m;
            }
        }
        let m = 0.5 * (lo + hi);
        [a[0] + m * (b[0] - a[0]), a[1] + m * (b[1] - a[1])]
    };
    let mut segs = Vec::new();
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            // Corners counter-clockwise: (i,j), (i+1,j), (i+1,j+1), (i,j+1).
            let c = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v: Vec<bool> = c.iter().map(|&(a, b)| at(a, b)).collect();
            let mut pts = Vec::with_capacity(4);
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                if v[k] != v[(k + 1) % 4] {
                    // The same edge of two cells gives the same point, bit for bit.
                    let (a, b, va) = if (a.1, a.0) < (b.1, b.0) {
                        (a, b, v[k])
                    } else {
                        (b, a, v[(k + 1) % 4])
                    };
                    pts.push(refine([gx(a.0), gy(a.1)], [gx(b.0), gy(b.1)], va));
                }
            }
            match pts.len() {
                2 => segs.push([pts[0], pts[1]]),
                4 => {
                    segs.push([pts[0], pts[1]]);
                    segs.push([pts[2], pts[3]]);
                }
                _ => {}
            }
        }
    }
    segs
}
