//! The plant apart from the controller's model (MODEL.md 9): each robot's own inertial
//! parameters and friction, the actuators' limit, a sampled controller with zero-order hold,
//! sensor noise, encoder quantisation and a communication delay.
//!
//! A [`Plant`] is part of the immutable model of a network (`Network::plant`); `None` is the
//! exact mode of MODEL.md 1-8. The per-robot draws are made here, on the host, from the row's
//! seed, so that every engine steps the same plant; the sensor noise comes from a
//! counter-based generator ([`philox2x32`](crate::physics::sensing::philox2x32)) that any engine can evaluate on its own.

use crate::model::robot::RobotParams;
use crate::real::{Mask, Real, Vec2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Viscous and Coulomb friction on the two actuated joints of one robot:
/// `tau_f,k = b_v,k q_dot_k + tau_c,k tanh(q_dot_k / v_eps)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction<R = f64> {
    /// Viscous coefficient per joint (N m s/rad).
    pub viscous: Vec2<R>,
    /// Coulomb torque per joint (N m).
    pub coulomb: Vec2<R>,
    /// Velocity over which the Coulomb term rises, smoothed by `tanh` (rad/s).
    pub v_eps: R,
}

impl<R: Real> Friction<R> {
    /// The friction torque at joint velocities `q_dot` (rad/s) (N m).
    #[inline(always)]
    pub fn torque(&self, q_dot: &Vec2<R>) -> Vec2<R> {
        // Without Coulomb friction in any lane the tanh is skipped: `0 tanh(v / v_eps)` is a
        // zero of `v`'s sign (NaN for NaN), which leaves `b v` (`b >= 0`) bit for bit as it is.
        let k = |b: R, c: R, v: R| {
            if c.eq(R::zero()).all() {
                b * v
            } else {
                b * v + c * (v / self.v_eps).tanh()
            }
        };
        Vec2::new(
            k(self.viscous.x, self.coulomb.x, q_dot.x),
            k(self.viscous.y, self.coulomb.y, q_dot.y),
        )
    }
}

/// The plant of one network: what differs from the controller's model, robot by robot.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// Each robot's true parameters (the model's lengths; scaled masses, centres of mass and
    /// inertias, and the payload folded into link 3).
    pub robots: Vec<RobotParams>,
    /// Each robot's friction.
    pub friction: Vec<Friction>,
    /// Each robot's actuator limit per joint (N m); `inf` for none.
    pub tau_max: Vec<Vec2<f64>>,
    /// Each robot's payload at `P` (kg), already folded into `robots`: what the adaptive
    /// law's estimate is scored against.
    pub payload: Vec<f64>,
    /// Control period in integrator steps `n`: `Ts = n dt`.
    pub control_steps: u64,
    /// Standard deviation of the angle noise (rad).
    pub sigma_q: f64,
    /// Standard deviation of the velocity noise (rad/s).
    pub sigma_qd: f64,
    /// Encoder resolution `delta_q` (rad); 0 for none.
    pub delta_q: f64,
    /// Delay of the neighbours' states, in control periods `d`.
    pub delay: usize,
    /// The row's seed: the per-robot draws and the sensor noise.
    pub seed: u64,
}

/// A plant parameter as a sweep gives it: a nominal value and a relative spread, robot `i`
/// getting `nominal * (1 + spread * u_i)` with `u_i` uniform in `[-1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Nominal value (the parameter's unit).
    pub nominal: f64,
    /// Relative half-width of the per-robot range (1).
    pub spread: f64,
}

impl Spread {
    /// No spread.
    pub fn fixed(nominal: f64) -> Self {
        Spread {
            nominal,
            spread: 0.0,
        }
    }
    fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        // Drawn even without a spread, so that one parameter's spread does not move the
        // others' draws.
        let u: f64 = rng.random_range(-1.0..=1.0);
        self.nominal * (1.0 + self.spread * u)
    }
    fn neutral(&self, value: f64) -> bool {
        self.nominal == value && self.spread == 0.0
    }
}

/// What a sweep row says of one robot's plant, before its draws: the network-wide `[plant]`
/// and `actuator.tau_max` values, or a `[[robot_plant]]` table's over them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotPlantSpec {
    /// Scale factors of the links' masses `s_m,j`, links 1-4 (1).
    pub mass_scale: [Spread; 4],
    /// Scale factors of the links' joint-to-COM distances `s_lc,j` (1).
    pub lc_scale: [Spread; 4],
    /// Scale factors of the links' inertias `s_I,j` (1).
    pub inertia_scale: [Spread; 4],
    /// Payload at `P` (kg).
    pub payload: Spread,
    /// Viscous friction, both joints (N m s/rad).
    pub viscous: Spread,
    /// Coulomb friction, both joints (N m).
    pub coulomb: Spread,
    /// Coulomb smoothing velocity (rad/s).
    pub v_eps: f64,
    /// Actuator limit, both joints (N m); `inf` for none.
    pub tau_max: f64,
}

impl Default for RobotPlantSpec {
    fn default() -> Self {
        RobotPlantSpec {
            mass_scale: [Spread::fixed(1.0); 4],
            lc_scale: [Spread::fixed(1.0); 4],
            inertia_scale: [Spread::fixed(1.0); 4],
            payload: Spread::fixed(0.0),
            viscous: Spread::fixed(0.0),
            coulomb: Spread::fixed(0.0),
            v_eps: 0.01,
            tau_max: f64::INFINITY,
        }
    }
}

impl RobotPlantSpec {
    /// Whether this robot's plant is the model, its actuators unlimited (`v_eps` alone does
    /// not count: it smooths a friction that is then zero).
    pub fn neutral(&self) -> bool {
        let unit = |s: &[Spread; 4]| s.iter().all(|x| x.neutral(1.0));
        unit(&self.mass_scale)
            && unit(&self.lc_scale)
            && unit(&self.inertia_scale)
            && self.payload.neutral(0.0)
            && self.viscous.neutral(0.0)
            && self.coulomb.neutral(0.0)
            && self.tau_max == f64::INFINITY
    }

    /// One robot drawn from `rng`: its four mass, four COM and four inertia factors, its
    /// payload, then its viscous and Coulomb coefficients of joints 1 and 2, in that order.
    fn draw(&self, model: &RobotParams, rng: &mut ChaCha8Rng) -> (RobotParams, Friction, f64) {
        let s_m: [f64; 4] = std::array::from_fn(|j| self.mass_scale[j].draw(rng));
        let s_lc: [f64; 4] = std::array::from_fn(|j| self.lc_scale[j].draw(rng));
        let s_i: [f64; 4] = std::array::from_fn(|j| self.inertia_scale[j].draw(rng));
        let payload = self.payload.draw(rng);
        let mut p = *model;
        for j in 0..4 {
            p.m[j] *= s_m[j];
            p.lc[j] *= s_lc[j];
            p.inertia[j] *= s_i[j];
        }
        let v: [f64; 2] = std::array::from_fn(|_| self.viscous.draw(rng));
        let c: [f64; 2] = std::array::from_fn(|_| self.coulomb.draw(rng));
        let friction = Friction {
            viscous: Vec2::new(v[0], v[1]),
            coulomb: Vec2::new(c[0], c[1]),
            v_eps: self.v_eps,
        };
        (with_payload(&p, payload), friction, payload)
    }
}

/// What a sweep row says of the plant, before the per-robot draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantSpec {
    /// Ask for the plant mode even when every quantity is neutral.
    pub forced: bool,
    /// Every robot's plant, unless [`PlantSpec::plant_of`] is given one per robot.
    pub robot: RobotPlantSpec,
    /// Control period in integrator steps.
    pub control_steps: u64,
    /// Angle noise (rad).
    pub sigma_q: f64,
    /// Velocity noise (rad/s).
    pub sigma_qd: f64,
    /// Encoder resolution (rad), 0 for none.
    pub delta_q: f64,
    /// Delay in control periods.
    pub delay: usize,
    /// Seed of the draws and the noise.
    pub seed: u64,
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec {
            forced: false,
            robot: RobotPlantSpec::default(),
            control_steps: 1,
            sigma_q: 0.0,
            sigma_qd: 0.0,
            delta_q: 0.0,
            delay: 0,
            seed: 0,
        }
    }
}

impl PlantSpec {
    /// Whether every quantity is neutral: the plant is the model, control continuous.
    pub fn neutral(&self) -> bool {
        self.robot.neutral() && self.loop_neutral()
    }

    /// Whether the loop's own quantities (control period, sensing, delay) are neutral.
    pub fn loop_neutral(&self) -> bool {
        self.control_steps == 1
            && self.sigma_q == 0.0
            && self.sigma_qd == 0.0
            && self.delta_q == 0.0
            && self.delay == 0
    }

    /// The plant of a network of `n` robots that all follow [`PlantSpec::robot`]
    /// ([`PlantSpec::plant_of`] with `n` copies of it).
    pub fn plant(&self, model: &RobotParams, n: usize) -> Option<Plant> {
        self.plant_of(model, &vec![self.robot; n])
    }

    /// The plant of a network of copies of `model`, robot `i` following `robots[i]`: `None`
    /// (the exact mode) unless some quantity is not neutral or the mode was asked for. Robot
    /// `i`'s draws follow robot `i - 1`'s in one stream, `ChaCha8Rng::seed_from_u64(seed)`,
    /// and every robot draws the same count of numbers whatever its spec, so that changing
    /// one robot's spec leaves every other robot as it was.
    pub fn plant_of(&self, model: &RobotParams, robots: &[RobotPlantSpec]) -> Option<Plant> {
        if !self.forced && self.loop_neutral() && robots.iter().all(RobotPlantSpec::neutral) {
            return None;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut drawn = (Vec::new(), Vec::new(), Vec::new());
        for r in robots {
            let (p, f, m_l) = r.draw(model, &mut rng);
            drawn.0.push(p);
            drawn.1.push(f);
            drawn.2.push(m_l);
        }
        let (robots_p, friction, payload) = drawn;
        Some(Plant {
            robots: robots_p,
            friction,
            payload,
            tau_max: robots
                .iter()
                .map(|r| Vec2::new(r.tau_max, r.tau_max))
                .collect(),
            control_steps: self.control_steps,
            sigma_q: self.sigma_q,
            sigma_qd: self.sigma_qd,
            delta_q: self.delta_q,
            delay: self.delay,
            seed: self.seed,
        })
    }
}

/// `robot` carrying a point mass `m_l` (kg) at `P`, on link 3 at distance `L3` from `B`:
/// link 3's mass, centre of mass and inertia about it by the parallel-axis theorem
/// (MODEL.md 9), so that the dynamics of MODEL.md 1 hold with the new values.
pub fn with_payload(robot: &RobotParams, m_l: f64) -> RobotParams {
    let mut r = *robot;
    if m_l == 0.0 {
        return r;
    }
    let (m3, lc3, i3, l3) = (robot.m[2], robot.lc[2], robot.inertia[2], robot.l[2]);
    let m = m3 + m_l;
    let lc = (m3 * lc3 + m_l * l3) / m;
    r.m[2] = m;
    r.lc[2] = lc;
    r.inertia[2] = i3 + m3 * (lc3 - lc).powi(2) + m_l * (l3 - lc).powi(2);
    r
}
