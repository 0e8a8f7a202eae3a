//! Explicit Runge-Kutta steppers (MODEL.md 6): `euler`, `ode3` (Bogacki-Shampine), `rk4`, and
//! the Dormand-Prince 5(4) pair with its error estimate, all as Butcher tableaux over the
//! second-order state `(q, q_dot)` of a whole network.
//!
//! The first stage of every tableau is `f(t_n, y_n)`, which the engine has already evaluated to
//! take the metric sample at `t_n`, so a step costs `stages - 1` new evaluations. Stages with
//! `c = 1` see force pulses from the left ([`Side::Left`], MODEL.md 8).

use crate::disturbance::Side;
use crate::model::Method;
use crate::robot::Singularity;
use nalgebra::Vector2;

/// A Butcher tableau: nodes `c`, lower-triangular `a` (row `i` has `i` entries), weights `b`,
/// and for embedded pairs the error weights `e = b - b_hat`.
pub struct Tableau {
    /// Nodes.
    pub c: &'static [f64],
    /// Coupling coefficients, row by row.
    pub a: &'static [&'static [f64]],
    /// Solution weights.
    pub b: &'static [f64],
    /// Error weights (empty for fixed-step methods).
    pub e: &'static [f64],
}

/// Forward Euler.
pub const EULER: Tableau = Tableau {
    c: &[0.0],
    a: &[&[]],
    b: &[1.0],
    e: &[],
};

/// Bogacki-Shampine, the third-order solution MATLAB's fixed-step `ode3` advances with.
pub const ODE3: Tableau = Tableau {
    c: &[0.0, 0.5, 0.75],
    a: &[&[], &[0.5], &[0.0, 0.75]],
    b: &[2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
    e: &[],
};

/// Classic fourth-order Runge-Kutta.
pub const RK4: Tableau = Tableau {
    c: &[0.0, 0.5, 0.5, 1.0],
    a: &[&[], &[0.5], &[0.0, 0.5], &[0.0, 0.0, 1.0]],
    b: &[1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
    e: &[],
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
};

/// The tableau of a method.
pub fn tableau(method: Method) -> &'static Tableau {
    match method {
        Method::Euler => &EULER,
        Method::Ode3 => &ODE3,
        Method::Rk4 => &RK4,
        Method::Dopri5 => &DOPRI5,
    }
}

/// Which side of a pulse edge a stage at node `c` sees.
pub fn stage_side(c: f64) -> Side {
    if c >= 1.0 {
        Side::Left
    } else {
        Side::Right
    }
}

/// Stage derivatives and the proposed new state, allocated once per network.
#[derive(Clone, Debug)]
pub struct StepWork {
    /// `k_s` for `q`: the velocities at stage `s`.
    pub kq: Vec<Vec<Vector2<f64>>>,
    /// `k_s` for `q_dot`: the accelerations at stage `s`.
    pub kv: Vec<Vec<Vector2<f64>>>,
    /// Stage state (angles).
    q_stage: Vec<Vector2<f64>>,
    /// Stage state (velocities).
    qd_stage: Vec<Vector2<f64>>,
    /// The state at the end of the step (angles, rad).
    pub q_new: Vec<Vector2<f64>>,
    /// The state at the end of the step (velocities, rad/s).
    pub qd_new: Vec<Vector2<f64>>,
}

impl StepWork {
    /// Work space for `n` robots and up to 7 stages.
    pub fn new(n: usize) -> Self {
        let z = vec![Vector2::zeros(); n];
        Self {
            kq: vec![z.clone(); 7],
            kv: vec![z.clone(); 7],
            q_stage: z.clone(),
            qd_stage: z.clone(),
            q_new: z.clone(),
            qd_new: z,
        }
    }
}

/// One step of size `h` (s) from `(t, q, q_dot)`: fills `work.q_new`, `work.qd_new`.
///
/// `q_ddot0` is `f(t, y)`'s acceleration, already evaluated. `f(t, side, q, q_dot, q_ddot)`
/// evaluates the network. Stages at index `>= skip_from` are not evaluated: `dopri5` leaves its
/// seventh (FSAL) stage to the caller, who evaluates the end state anyway.
pub fn rk_step<F>(
    tab: &Tableau,
    t: f64,
    h: f64,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    q_ddot0: &[Vector2<f64>],
    work: &mut StepWork,
    f: &mut F,
) -> Result<(), Singularity>
where
    F: FnMut(
        f64,
        Side,
        &[Vector2<f64>],
        &[Vector2<f64>],
        &mut [Vector2<f64>],
    ) -> Result<(), Singularity>,
{
    let n = q.len();
    let stages = tab.b.len();
    work.kq[0].copy_from_slice(q_dot);
    work.kv[0].copy_from_slice(q_ddot0);
    // The last dopri5 stage is the end state itself (FSAL): it needs no stage of its own.
    let evaluated = if tab.e.is_empty() { stages } else { stages - 1 };
    for s in 1..evaluated {
        for i in 0..n {
            let mut dq = Vector2::zeros();
            let mut dv = Vector2::zeros();
            for (j, &a) in tab.a[s].iter().enumerate() {
                if a != 0.0 {
                    dq += work.kq[j][i] * a;
                    dv += work.kv[j][i] * a;
                }
            }
            work.q_stage[i] = q[i] + dq * h;
            work.qd_stage[i] = q_dot[i] + dv * h;
        }
        let side = stage_side(tab.c[s]);
        f(
            t + tab.c[s] * h,
            side,
            &work.q_stage,
            &work.qd_stage,
            &mut work.kv[s],
        )?;
        work.kq[s].copy_from_slice(&work.qd_stage);
    }
    for i in 0..n {
        let mut dq = Vector2::zeros();
        let mut dv = Vector2::zeros();
        for s in 0..evaluated {
            let b = tab.b[s];
            if b != 0.0 {
                dq += work.kq[s][i] * b;
                dv += work.kv[s][i] * b;
            }
        }
        work.q_new[i] = q[i] + dq * h;
        work.qd_new[i] = q_dot[i] + dv * h;
    }
    Ok(())
}

/// Hairer's scaled RMS error norm of a `dopri5` step, given the seventh stage's acceleration
/// `q_ddot_end = f(t + h, y_new)`. A step is acceptable when the result is `<= 1`.
pub fn dopri5_error(
    h: f64,
    q: &[Vector2<f64>],
    q_dot: &[Vector2<f64>],
    q_ddot_end: &[Vector2<f64>],
    work: &StepWork,
    rtol: f64,
    atol: f64,
) -> f64 {
    let tab = &DOPRI5;
    let n = q.len();
    let mut sum = 0.0;
    for i in 0..n {
        let mut eq = Vector2::zeros();
        let mut ev = Vector2::zeros();
        for s in 0..7 {
            let e = tab.e[s];
            if e == 0.0 {
                continue;
            }
            let (kq, kv) = if s == 6 {
                (work.qd_new[i], q_ddot_end[i])
            } else {
                (work.kq[s][i], work.kv[s][i])
            };
            eq += kq * e;
            ev += kv * e;
        }
        for c in 0..2 {
            let sq = atol + rtol * q[i][c].abs().max(work.q_new[i][c].abs());
            let sv = atol + rtol * q_dot[i][c].abs().max(work.qd_new[i][c].abs());
            sum += (eq[c] * h / sq).powi(2) + (ev[c] * h / sv).powi(2);
        }
    }
    (sum / (4 * n) as f64).sqrt()
}

/// Step-size update for an embedded pair of order `order` (5 for `dopri5`): the standard
/// controller with safety 0.9, shrinking at most 5x and growing at most 10x.
pub fn next_step(h: f64, err: f64, order: u32) -> f64 {
    let fac = if err == 0.0 {
        10.0
    } else {
        (0.9 * err.powf(-1.0 / order as f64)).clamp(0.2, 10.0)
    };
    h * fac
}
