//! Explicit Runge-Kutta steppers (MODEL.md 6): `euler`, `ode3` (Bogacki-Shampine), `rk4`, and
//! the Dormand-Prince 5(4) pair with its error estimate, all as Butcher tableaux over the
//! second-order state `(q, q_dot)` of a whole network, and in the exact mode of `pid` its
//! integral `z` (MODEL.md 10.2; an empty slice where the network has none). The adaptive engines read everything an
//! embedded pair needs (its error weights, order and first-same-as-last stage) from its
//! [`Tableau`], so that a new pair is a tableau, not new stepping code.
//!
//! The first stage of every tableau is `f(t_n, y_n)`, which the engine has already evaluated to
//! take the metric sample at `t_n`, so a step costs `stages - 1` new evaluations. Stages with
//! `c = 1` see force pulses from the left ([`Side::Left`], MODEL.md 8).

use crate::model::Method;
use crate::physics::disturbance::Side;
use crate::real::{Mask, Real, Vec2};

/// A Butcher tableau: nodes `c`, lower-triangular `a` (row `i` has `i` entries), weights `b`,
/// and for embedded pairs the error weights `e = b - b_hat`.
pub struct Tableau {
    /// Nodes.
    pub c: &'static [f64],
    /// Coupling coefficients, row by row.
    pub a: &'static [&'static [f64]],
    /// Solution weights.
    pub b: &'static [f64],
    /// Error weights, one per stage (empty for fixed-step methods).
    pub e: &'static [f64],
    /// The order of the solution `b`. An embedded pair advances its higher-order solution
    /// (local extrapolation), so its error estimate is `O(h^order)` and the step-size
    /// controller scales the step by `err^(-1/order)` ([`next_step`]).
    pub order: u32,
    /// First same as last: the last stage is `f(t + h, y_new)`, the end state's own
    /// evaluation, which the engine makes anyway (for the next step's first stage and the
    /// metric sample). [`rk_step`] leaves it to the caller, and [`error_norm`] reads it there.
    pub fsal: bool,
}

/// Forward Euler.
pub const EULER: Tableau = Tableau {
    c: &[0.0],
    a: &[&[]],
    b: &[1.0],
    e: &[],
    order: 1,
    fsal: false,
};

/// Bogacki-Shampine, the third-order solution MATLAB's fixed-step `ode3` advances with.
pub const ODE3: Tableau = Tableau {
    c: &[0.0, 0.5, 0.75],
    a: &[&[], &[0.5], &[0.0, 0.75]],
    b: &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
    e: &[],
    order: 3,
    fsal: false,
};

/// Classic fourth-order Runge-Kutta.
pub const RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    e: &[],
    order: 4,
    fsal: false,
};

/// Dormand-Prince 5(4): the fifth-order solution, FSAL, with the fourth-order error estimate.
pub const DOPRI5: Tableau = Tableau {
    c: &[0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
    a: &[
        &[],
        &[0.2],
        &[3.0 / 40.0, 9.0 / 40.0],
        &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
        &[
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
        ],
        &[
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
        &[
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
        ],
    ],
    b: &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
        0.0,
    ],
    e: &[
        71.0 / 57600.0,
        0.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
    order: 5,
    fsal: true,
};

/// The tableau of a method.
pub const fn tableau(method: Method) -> &'static Tableau {
    match method {
        Method::Euler => &EULER,
        Method::Ode3 => &ODE3,
        Method::Rk4 => &RK4,
        Method::Dopri5 => &DOPRI5,
    }
}

/// The most stages of any method: the work space of a step, and the length to which the
/// kernels' tableaux are padded.
pub const MAX_STAGES: usize = {
    let mut most = 0;
    let mut i = 0;
    while i < Method::ALL.len() {
        let stages = tableau(Method::ALL[i]).b.len();
        if stages > most {
            most = stages;
        }
        i += 1;
    }
    most
};

/// Which side of a pulse edge a stage at node `c` sees.
pub fn stage_side(c: f64) -> Side {
    if c >= 1.0 {
        Side::Left
    } else {
        Side::Right
    }
}

/// Stage derivatives and the proposed new state, allocated once per pack.
#[derive(Clone, Debug)]
pub struct StepWork<R> {
    /// `k_s` for `q`: the velocities at stage `s`.
    pub kq: Vec<Vec<Vec2<R>>>,
    /// `k_s` for `q_dot`: the accelerations at stage `s`.
    pub kv: Vec<Vec<Vec2<R>>>,
    /// `k_s` for the integral `z`: the errors `e` at stage `s` (rad).
    pub kz: Vec<Vec<Vec2<R>>>,
    /// Stage state (integrals, rad s).
    z_stage: Vec<Vec2<R>>,
    /// The integrals at the end of the step (rad s).
    pub z_new: Vec<Vec2<R>>,
    /// Stage state (angles).
    q_stage: Vec<Vec2<R>>,
    /// Stage state (velocities).
    qd_stage: Vec<Vec2<R>>,
    /// The state at the end of the step (angles, rad).
    pub q_new: Vec<Vec2<R>>,
    /// The state at the end of the step (velocities, rad/s).
    pub qd_new: Vec<Vec2<R>>,
}

impl<R: Real> StepWork<R> {
    /// Work space for `n` robots and every method's stages.
    pub fn new(n: usize) -> Self {
        let z = vec![Vec2::zeros(); n];
        Self {
            kq: vec![z.clone(); MAX_STAGES],
            kv: vec![z.clone(); MAX_STAGES],
            kz: vec![z.clone(); MAX_STAGES],
            z_stage: z.clone(),
            z_new: z.clone(),
            q_stage: z.clone(),
            qd_stage: z.clone(),
            q_new: z.clone(),
            qd_new: z,
        }
    }
}

/// `out_i = y_i + h sum_j coef_j k_j[i]` for every robot `i`, over the stages with non-zero
/// coefficients, each sum from zero in the order of `j`. Stage by stage rather than robot by
/// robot: a coefficient is tested and a stage's slice looked up once per stage, not once per
/// robot (a tenth of a computed-torque run went to that bookkeeping).
#[inline(always)]
fn combine<R: Real>(out: &mut [Vec2<R>], y: &[Vec2<R>], h: R, coef: &[f64], k: &[Vec<Vec2<R>>]) {
    let n = y.len();
    let out = &mut out[..n];
    out.fill(Vec2::zeros());
    for (kj, &a) in k.iter().zip(coef) {
        if a != 0.0 {
            let a = R::splat(a);
            for (dy, x) in out.iter_mut().zip(&kj[..n]) {
                *dy += *x * a;
            }
        }
    }
    for (dy, yi) in out.iter_mut().zip(y) {
        *dy = *yi + *dy * h;
    }
}

/// The accelerations of a network's inner stages: what [`rk_step`] evaluates.
///
/// A trait rather than a closure: a closure is compiled as a function of its own, which a
/// kernel compiled for AVX-512 would call compiled for the baseline (closures do not take
/// their surroundings' target features); an `#[inline(always)]` method is compiled into the
/// kernel.
pub trait Stages<R: Real> {
    /// Stage `s` at time `t` (s), pulses seen from `side`, state `(q, q_dot, z)`: writes the
    /// accelerations into `q_ddot` and the integrals' rates (the errors) into `z_dot` (both
    /// of `z`'s length, empty without an integral), and returns the singular lanes.
    #[allow(clippy::too_many_arguments)]
    fn stage(
        &mut self,
        s: usize,
        t: R,
        side: Side,
        q: &[Vec2<R>],
        q_dot: &[Vec2<R>],
        z: &[Vec2<R>],
        q_ddot: &mut [Vec2<R>],
        z_dot: &mut [Vec2<R>],
    ) -> R::Mask;
}

/// One step of size `h` (s) from `(t, q, q_dot, z)`: fills `work.q_new`, `work.qd_new` (and
/// the first `z.len()` of `work.z_new`), and returns the lanes where a stage evaluation was
/// singular.
///
/// `q_ddot0` and `z_dot0` are `f(t, y)`'s, already evaluated; `f` evaluates the later stages.
/// The last stage of a [`Tableau::fsal`] pair is left to the caller, who evaluates the end
/// state anyway.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rk_step<R: Real, F: Stages<R>>(
    tab: &Tableau,
    t: R,
    h: R,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    (z, z_dot0): (&[Vec2<R>], &[Vec2<R>]),
    q_ddot0: &[Vec2<R>],
    work: &mut StepWork<R>,
    f: &mut F,
) -> R::Mask {
    let nz = z.len();
    let stages = tab.b.len();
    work.kq[0].copy_from_slice(q_dot);
    work.kv[0].copy_from_slice(q_ddot0);
    work.kz[0][..nz].copy_from_slice(z_dot0);
    // A FSAL pair's last stage is the end state's evaluation: it needs no stage of its own.
    let evaluated = if tab.fsal { stages - 1 } else { stages };
    let mut singular = R::Mask::splat(false);
    for s in 1..evaluated {
        combine(&mut work.q_stage, q, h, tab.a[s], &work.kq);
        combine(&mut work.qd_stage, q_dot, h, tab.a[s], &work.kv);
        combine(&mut work.z_stage, z, h, tab.a[s], &work.kz);
        let side = stage_side(tab.c[s]);
        singular |= f.stage(
            s,
            t + h * tab.c[s],
            side,
            &work.q_stage,
            &work.qd_stage,
            &work.z_stage[..nz],
            &mut work.kv[s],
            &mut work.kz[s][..nz],
        );
        work.kq[s].copy_from_slice(&work.qd_stage);
    }
    combine(&mut work.q_new, q, h, &tab.b[..evaluated], &work.kq);
    combine(&mut work.qd_new, q_dot, h, &tab.b[..evaluated], &work.kv);
    combine(&mut work.z_new, z, h, &tab.b[..evaluated], &work.kz);
    singular
}

/// Hairer's scaled RMS error norm of the step of the embedded pair `tab` that [`rk_step`] just
/// took into `work`, given the end state's acceleration `q_ddot_end = f(t + h, y_new)` (the
/// last stage of a [`Tableau::fsal`] pair). A step is acceptable when the result is `<= 1`.
///
/// The integrals `z` (with `z_dot_end`, their rates at the end state) count in the lanes
/// where `z_weight` is 1, not where it is 0: a lane whose `Ki` is 0 reads no integral, and
/// its steps are then computed torque's exactly (MODEL.md 10.2, "Implementation").
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn error_norm<R: Real>(
    tab: &Tableau,
    h: R,
    q: &[Vec2<R>],
    q_dot: &[Vec2<R>],
    q_ddot_end: &[Vec2<R>],
    (z, z_dot_end, z_weight): (&[Vec2<R>], &[Vec2<R>], R),
    work: &StepWork<R>,
    rtol: R,
    atol: R,
) -> R {
    let n = q.len();
    let last = tab.e.len() - 1;
    let mut sum = R::zero();
    for i in 0..n {
        let mut eq = Vec2::zeros();
        let mut ev = Vec2::zeros();
        for (s, &e) in tab.e.iter().enumerate() {
            if e == 0.0 {
                continue;
            }
            let (kq, kv) = if tab.fsal && s == last {
                (work.qd_new[i], q_ddot_end[i])
            } else {
                (work.kq[s][i], work.kv[s][i])
            };
            eq += kq * R::splat(e);
            ev += kv * R::splat(e);
        }
        for (eqc, evc, qc, qnc, qdc, qdnc) in [
            (
                eq.x,
                ev.x,
                q[i].x,
                work.q_new[i].x,
                q_dot[i].x,
                work.qd_new[i].x,
            ),
            (
                eq.y,
                ev.y,
                q[i].y,
                work.q_new[i].y,
                q_dot[i].y,
                work.qd_new[i].y,
            ),
        ] {
            let sq = atol + rtol * qc.abs().max(qnc.abs());
            let sv = atol + rtol * qdc.abs().max(qdnc.abs());
            let (a, b) = (eqc * h / sq, evc * h / sv);
            sum += a * a + b * b;
        }
    }
    if z.is_empty() {
        return (sum / (4 * n) as f64).sqrt();
    }
    let mut sum_z = R::zero();
    for i in 0..z.len() {
        let mut ez = Vec2::zeros();
        for (s, &e) in tab.e.iter().enumerate() {
            if e == 0.0 {
                continue;
            }
            let k = if tab.fsal && s == last {
                z_dot_end[i]
            } else {
                work.kz[s][i]
            };
            ez += k * R::splat(e);
        }
        for (ezc, zc, znc) in [
            (ez.x, z[i].x, work.z_new[i].x),
            (ez.y, z[i].y, work.z_new[i].y),
        ] {
            let a = ezc * h / (atol + rtol * zc.abs().max(znc.abs()));
            sum_z += a * a;
        }
    }
    let count = R::splat((4 * n) as f64) + z_weight * (2 * z.len()) as f64;
    ((sum + sum_z * z_weight) / count).sqrt()
}

/// The step-size controller's constants (dimensionless), shared with the WGSL prelude.
#[derive(Clone, Copy, Debug)]
pub struct Controller {
    /// Factor on the optimal step `h err^(-1/order)`.
    pub safety: f64,
    /// Least ratio of the next step to this one.
    pub min_ratio: f64,
    /// Largest ratio (also the one taken at a zero error estimate).
    pub max_ratio: f64,
}

/// The standard controller: safety 0.9, shrinking at most 5x and growing at most 10x.
pub const CONTROLLER: Controller = Controller {
    safety: 0.9,
    min_ratio: 0.2,
    max_ratio: 10.0,
};

/// Step-size update for an embedded pair of order `order` ([`Tableau::order`]) by [`CONTROLLER`].
#[inline(always)]
pub fn next_step<R: Real>(h: R, err: R, order: u32) -> R {
    let c = CONTROLLER;
    let fac = (err.powf(-1.0 / order as f64) * c.safety)
        .max(R::splat(c.min_ratio))
        .min(R::splat(c.max_ratio));
    h * R::select(err.eq(R::zero()), R::splat(c.max_ratio), fac)
}
/// The adaptive controller's limits (MODEL.md 6), shared by both engines.
/// Rejections in a row after which a lane counts as diverged (the controller cannot make
/// progress: a blow-up, not a hang).
pub const MAX_REJECTED: u32 = 60;

/// The smallest step, as a fraction of `max(duration, 1)`, that a lane may shrink to before it
/// counts as diverged: 2^-20, 8 f32 ulps of the end time, the same floor as the GPU engine's f32
/// clock (`step.wgsl::h_min`), so that both engines give up on the same runs. Smooth closed loops
/// never come near it (their time scales are milliseconds, pulse edges are breakpoints); a run
/// that does is chattering on a discontinuity (a wrapped error at +-pi under `wrap_errors`),
/// which took ~1e6 steps of 1e-9 s per network with the former floor of 1e-12.
pub const H_MIN_FRACTION: f64 = 1.0 / 1048576.0;
