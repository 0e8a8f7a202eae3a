//! External force pulses and the rule that makes their edges independent of step placement
//! (MODEL.md 8).

use crate::model::Disturbance;
use nalgebra::Vector2;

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

/// Whether pulse `d` acts at `t` (s), seen from `side`.
pub fn pulse_active(d: &Disturbance, t: f64, side: Side) -> bool {
    let (on, off) = (d.t0, d.t0 + d.duration);
    match side {
        Side::Right => t >= on - EDGE_TOL && t < off - EDGE_TOL,
        Side::Left => t > on + EDGE_TOL && t <= off + EDGE_TOL,
    }
}

/// Sum of the forces on robot `robot`'s end effector at time `t` (N).
pub fn disturbance_force(
    disturbances: &[Disturbance],
    robot: usize,
    t: f64,
    side: Side,
) -> Vector2<f64> {
    let mut f = Vector2::zeros();
    for d in disturbances {
        if d.robot == robot && pulse_active(d, t, side) {
            f += d.force;
        }
    }
    f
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
