//! The mechanical parameters of one five-bar robot (paper Table I).

use crate::real::Real;

/// Standard gravity used by the paper and MODEL.md (m/s^2), acting along `-y`.
pub const GRAVITY: f64 = 9.81;

/// Mass, geometry and inertia of one planar five-bar robot (`R = f64`), or of one robot per
/// lane (see [`crate::real`]).
///
/// Index `0..4` is link 1..4 (link 1 and 3 form the left arm from `A = (0, 0)`, link 2 and 4 the
/// right arm from `E = (L5, 0)`); `l[4]` is the base length `L5`. All values SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotParams<R = f64> {
    /// Link masses (kg).
    pub m: [R; 4],
    /// Link lengths `L1..L5` (m).
    pub l: [R; 5],
    /// Distance from each link's proximal joint to its centre of mass, along the link (m).
    pub lc: [R; 4],
    /// Moment of inertia of each link about its centre of mass (kg m^2).
    pub inertia: [R; 4],
    /// Gravity (m/s^2), acting along `-y`.
    pub g: R,
}

impl<R: Real> RobotParams<R> {
    /// Lane `i` holds the robot `lane(i)`.
    pub fn gather<'a>(lane: impl Fn(usize) -> &'a RobotParams) -> Self {
        RobotParams {
            m: std::array::from_fn(|k| R::from_fn(|i| lane(i).m[k])),
            l: std::array::from_fn(|k| R::from_fn(|i| lane(i).l[k])),
            lc: std::array::from_fn(|k| R::from_fn(|i| lane(i).lc[k])),
            inertia: std::array::from_fn(|k| R::from_fn(|i| lane(i).inertia[k])),
            g: R::from_fn(|i| lane(i).g),
        }
    }
}

impl Default for RobotParams<f64> {
    /// Table I of the paper.
    fn default() -> Self {
        Self {
            m: [0.91, 0.28, 0.38, 0.38],
            l: [0.08, 0.10, 0.25, 0.25, 0.25],
            lc: [0.006, 0.028, 0.125, 0.125],
            inertia: [0.000847, 0.000630, 0.004002, 0.004002],
            g: GRAVITY,
        }
    }
}

impl RobotParams<f64> {
    /// Checks that every parameter is physically meaningful; the message names the offending one.
    pub fn validate(&self) -> Result<(), crate::model::InvalidParameter> {
        for (i, &m) in self.m.iter().enumerate() {
            if !(m.is_finite() && m > 0.0) {
                return Err(crate::model::InvalidParameter(format!(
                    "m{} must be a positive mass in kg, got {m}",
                    i + 1
                )));
            }
        }
        for (i, &l) in self.l.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(crate::model::InvalidParameter(format!(
                    "l{} must be a positive length in m, got {l}",
                    i + 1
                )));
            }
        }
        for (i, &lc) in self.lc.iter().enumerate() {
            if !(lc.is_finite() && lc >= 0.0) {
                return Err(crate::model::InvalidParameter(format!(
                    "lc{} must be a non-negative length in m, got {lc}",
                    i + 1
                )));
            }
        }
        for (i, &j) in self.inertia.iter().enumerate() {
            if !(j.is_finite() && j >= 0.0) {
                return Err(crate::model::InvalidParameter(format!(
                    "i{} must be a non-negative inertia in kg m^2, got {j}",
                    i + 1
                )));
            }
        }
        if !self.g.is_finite() {
            return Err(crate::model::InvalidParameter(format!(
                "g must be finite, got {}",
                self.g
            )));
        }
        Ok(())
    }
}
