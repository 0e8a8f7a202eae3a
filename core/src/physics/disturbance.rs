//! External force pulses and the rule that makes their edges independent of step placement
//! (MODEL.md 8).

use crate::model::{Disturbance, Pulse, Stepping};
use crate::real::{Real, Vec2};

/// Stage times within this distance of a pulse edge count as on it (s).
pub const EDGE_TOL: f64 = 1e-9;

/// Which one-sided value of a pulse a stage sees at an edge.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The value just after `t` (right limit). Stages with `c < 1`, metric samples, and the
    /// half-open rule "on at `t0`, off at `t0 + T`".
    Right,
    /// The value just before `t` (left limit). Stages at the end of a step (`c = 1`).
    Left,
}

impl From<&Disturbance> for Pulse<f64> {
    fn from(d: &Disturbance) -> Self {
        Pulse {
            robot: d.robot,
            force: d.force,
            t0: d.t0,
            t1: d.t0 + d.duration,
        }
    }
}

/// The lanes where pulse `p` acts at `t` (s), seen from `side`.
#[inline(always)]
pub fn pulse_on<R: Real>(p: &Pulse<R>, t: R, side: Side) -> R::Mask {
    match side {
        Side::Right => t.ge(p.t0 - EDGE_TOL) & t.lt(p.t1 - EDGE_TOL),
        Side::Left => t.gt(p.t0 + EDGE_TOL) & t.le(p.t1 + EDGE_TOL),
    }
}

/// Whether disturbance `d` acts at `t` (s), seen from `side`.
pub fn pulse_active(d: &Disturbance, t: f64, side: Side) -> bool {
    pulse_on(&Pulse::from(d), t, side)
}

/// Sum of the forces on robot `robot`'s end effector at time `t` (N), and the lanes where it
/// is pushed (a non-zero force).
#[inline(always)]
pub fn disturbance_force<R: Real>(
    pulses: &[Pulse<R>],
    robot: usize,
    t: R,
    side: Side,
) -> (Vec2<R>, R::Mask) {
    let mut f = Vec2::zeros();
    for p in pulses.iter().filter(|p| p.robot == robot) {
        f += Vec2::select(pulse_on(p, t, side), p.force, Vec2::zeros());
    }
    let pushed = !(f.x.eq(R::zero()) & f.y.eq(R::zero()));
    (f, pushed)
}

/// Every pulse edge (s), sorted, for adaptive steppers that must stop on them.
pub fn pulse_edges(disturbances: &[Disturbance]) -> Vec<f64> {
    let mut e: Vec<f64> = disturbances
        .iter()
        .flat_map(|d| [d.t0, d.t0 + d.duration])
        .collect();
    e.sort_by(|a, b| a.total_cmp(b));
    e.dedup_by(|a, b| (*a - *b).abs() < EDGE_TOL);
    e
}

/// `d` as a fixed-step run with `stepping` and stage nodes `nodes` sees it, with each edge moved
/// to where a clock that errs by a few f32 ulps cannot misplace it (s).
///
/// Only the stage times `t_k + c h_k` ever look at a pulse, so every edge strictly between two
/// neighbouring stage times acts the same anywhere in that gap: such an edge goes to the gap's
/// middle, at least `h / 8` from both stages (`h` the step there). An edge on a stage (within [`EDGE_TOL`]) goes
/// exactly onto it, where the one-sided rule decides. Then the GPU's f32 stage times, whose
/// on-edge tolerance is wider than [`EDGE_TOL`], take every decision the CPU takes.
pub fn on_step_grid(d: &Disturbance, stepping: &Stepping, nodes: &[f64]) -> Disturbance {
    let on = edge_on_grid(d.t0, stepping, nodes);
    let off = edge_on_grid(d.t0 + d.duration, stepping, nodes);
    Disturbance {
        t0: on,
        duration: off - on,
        ..*d
    }
}

fn edge_on_grid(e: f64, st: &Stepping, nodes: &[f64]) -> f64 {
    let n = st.fixed_steps() as i64;
    let k = (e / st.dt).floor();
    if !k.is_finite() {
        return e;
    }
    let k = k as i64;
    let (mut below, mut above) = (f64::NEG_INFINITY, f64::INFINITY);
    for j in (k - 1).max(0)..=(k + 1).min(n - 1) {
        let t = j as f64 * st.dt;
        let h = st.fixed_dt(j as usize);
        for &c in nodes {
            // Formed exactly as rk_step forms a stage time.
            let s = t + c * h;
            if (s - e).abs() <= EDGE_TOL {
                return s;
            }
            if s < e {
                below = below.max(s);
            } else {
                above = above.min(s);
            }
        }
    }
    let margin = st.dt / 4.0;
    match (below.is_finite(), above.is_finite()) {
        (true, true) => 0.5 * (below + above),
        (true, false) => e.max(below + margin),
        (false, true) => e.min(above - margin),
        (false, false) => e,
    }
}
