//! The tolerance model: [`Quantity`] (one compared quantity and its pass rule), the
//! conditioning measures every tolerance scales with, and the whole-run row comparison
//! ([`RowTolerance`], [`compare_rows`]).

use crate::engine::cpu;
use crate::engine::gpu::{ADAPTIVE_MIN_ATOL, ADAPTIVE_MIN_RTOL};
use crate::model::robot::{Dynamics, Pose, RobotParams};
use crate::model::{Law, Network};
use crate::physics::metrics::{Agreement, Metrics, Status, Threshold, METRIC_COLUMNS};
use crate::real::Vec2;
use nalgebra::{DMatrix, Matrix2};
use std::f64::consts::PI;
use std::fmt;

/// f32 unit round-off.
pub(crate) const U: f64 = 5.960464477539063e-8;

/// One compared quantity.
#[derive(Clone, Debug)]
pub struct Quantity {
    /// The kernel (or batch run) compared.
    pub kernel: &'static str,
    /// What of its output, with its unit.
    pub name: &'static str,
    /// Largest `|gpu - cpu|`.
    pub max_abs: f64,
    /// The worst case's error over its own bound, `|gpu - cpu| / (tol scale)`: at most 1 where
    /// the quantity passes; how close it came to failing.
    pub worst_ratio: f64,
    /// The bound `tol scale` of that worst case, in the quantity's unit.
    pub bound_at_worst: f64,
    /// Values compared.
    pub cases: usize,
    /// Values out of tolerance.
    pub failures: usize,
    /// The first failure, for the report.
    pub worst: Option<String>,
    /// The tolerance and why it is that.
    pub reason: &'static str,
}

impl Quantity {
    pub(super) fn new(kernel: &'static str, name: &'static str, reason: &'static str) -> Self {
        Quantity {
            kernel,
            name,
            max_abs: 0.0,
            worst_ratio: 0.0,
            bound_at_worst: 0.0,
            cases: 0,
            failures: 0,
            worst: None,
            reason,
        }
    }
    /// One comparison: passes when `|g - c| <= tol * scale` (a non-finite GPU value never does).
    pub(super) fn cmp(
        &mut self,
        g: f64,
        c: f64,
        scale: f64,
        tol: f64,
        what: impl FnOnce() -> String,
    ) {
        let abs = (g - c).abs();
        let rel = abs / scale;
        self.cases += 1;
        if abs.is_finite() {
            self.max_abs = self.max_abs.max(abs);
        }
        // A NaN ratio (a non-finite GPU value) is the worst there is.
        let ratio = if rel.is_nan() {
            f64::INFINITY
        } else {
            rel / tol
        };
        if ratio > self.worst_ratio || self.cases == 1 {
            self.worst_ratio = ratio;
            self.bound_at_worst = tol * scale;
        }
        // Negated on purpose: a NaN difference must fail.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let bad = !(rel <= tol);
        if bad {
            self.failures += 1;
            if self.worst.is_none() {
                self.worst = Some(format!(
                    "{}: gpu {g:e} cpu {c:e} scale {scale:e} tol {tol:e}",
                    what()
                ));
            }
        }
    }
    /// A value that must lie in `[lo, hi]` around the CPU's `c`; reported as the distance from
    /// `c` over the allowed distance on that side (tolerance 1).
    pub(super) fn within(
        &mut self,
        g: f64,
        c: f64,
        lo: f64,
        hi: f64,
        what: impl FnOnce() -> String,
    ) {
        let allowed = if g >= c { hi - c } else { c - lo };
        self.cmp(g, c, allowed.max(f64::MIN_POSITIVE), 1.0, what);
    }
    /// An exact agreement (flags, status, step counts).
    pub(super) fn same<T: PartialEq + fmt::Debug>(
        &mut self,
        g: T,
        c: T,
        what: impl FnOnce() -> String,
    ) {
        self.cases += 1;
        if g != c {
            self.worst_ratio = f64::INFINITY;
            self.failures += 1;
            if self.worst.is_none() {
                self.worst = Some(format!("{}: gpu {g:?} cpu {c:?}", what()));
            }
        }
    }
    /// Nothing failed, and something was compared.
    pub fn passed(&self) -> bool {
        self.failures == 0 && self.cases > 0
    }
}

// ---------------------------------------------------------------------------------------------
// Conditioning: what the per-kernel tolerances scale with.

/// `1 / |sin(theta3 - theta4)|` at `q`, or `None` where the robot does not assemble.
pub(crate) fn kappa(robot: &RobotParams, q: &Vec2<f64>) -> Option<f64> {
    let p = Pose::checked(robot, q, 0.0).ok()?;
    Some(1.0 / (p.theta3() - p.theta4()).sin().abs())
}

/// The IK conditioning of the desired point: max over arms of `l L_distal / |den|` of
/// arm_rates, i.e. 1 / |sin| of the angle between proximal and distal link.
pub(super) fn ik_kappa(robot: &RobotParams, q: &Vec2<f64>, p: &Vec2<f64>) -> f64 {
    let arm = |base_x: f64, l: f64, ld: f64, q: f64| {
        let (s, c) = q.sin_cos();
        let u = p[0] - base_x - l * c;
        let v = p[1] - l * s;
        (l * ld / (l * (u * s - v * c)).abs()).max(1.0)
    };
    arm(0.0, robot.l[0], robot.l[2], q[0]).max(arm(robot.l[4], robot.l[1], robot.l[3], q[1]))
}

/// Term scale of the accelerations of `net` at one state: the sum of the magnitudes of what is
/// added up (a sum's error is U times this, not U times the result).
///
/// Under the adaptive law in the exact mode (`z.x` the estimates, kg) the estimates' terms add
/// to each robot's, and the coupled solve is of the loop `K` of `control.rs::adaptive_loop`,
/// whose inverse's row sums take the place of `M^-1`'s.
pub(super) fn accel_scale(
    net: &Network,
    q: &[Vec2<f64>],
    qd: &[Vec2<f64>],
    z: &[Vec2<f64>],
    t: f64,
) -> (f64, f64) {
    let des = net.trajectory.desired_checked(&net.robot, t).unwrap();
    let n = q.len();
    let mut worst_kappa: f64 = 1.0;
    let mut s = 0.0f64;
    let mut dnorm = 0.0f64;
    for i in 0..n {
        let dy = Dynamics::checked(&net.robot, &q[i], &qd[i], 1e-6).unwrap();
        let kap = kappa(&net.robot, &q[i]).unwrap();
        worst_kappa = worst_kappa.max(kap);
        let g = &net.gains[i];
        let dinv = dy.d.try_inverse().unwrap().amax() * 2.0;
        let fmax: f64 = net.disturbances.iter().map(|d| d.force.amax()).sum();
        let terms = g.kp.amax() * 2.0 * PI + g.kd.amax() * (qd[i].amax() + des.q_dot.amax());
        // A law that does not cancel the dynamics solves D e_ddot = ... with C q_dot in it.
        let m_hat = estimate(net, z, i);
        let si = if net.law == Law::Adaptive {
            // The estimate's load m^ (C_L q_dot + G_L) through D^^^-1.
            terms + dinv * m_hat * dy.jp.amax() * 2.0 * (dy.jp_dot_q_dot.amax() + net.robot.g)
        } else if net.law.cancels_dynamics() {
            terms
        } else {
            dinv * (terms + dy.c.amax() * 2.0 * (qd[i].amax() + des.q_dot.amax()))
        } + dinv * dy.jp.amax() * 2.0 * fmax
            + des.q_ddot.amax();
        s = s.max(si);
        dnorm = dnorm.max(dy.d.amax() + dy.c.amax() + dy.g.amax());
    }
    let inverse = match adaptive_loop_matrix(net, q, qd, z) {
        Some(k) => k
            .try_inverse()
            .unwrap_or_else(|| DMatrix::from_element(1, 1, f64::INFINITY)),
        None => net.coupling.m_inv.clone(),
    };
    let minv = (0..inverse.nrows())
        .map(|i| inverse.row(i).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    (s * minv.max(1.0), worst_kappa.max(dnorm * 0.0 + 1.0))
}

/// Robot `i`'s payload estimate (kg) where `net` carries one in `z.x` (the adaptive law's
/// exact mode), held in its bounds as the engines read it; 0 elsewhere.
fn estimate(net: &Network, z: &[Vec2<f64>], i: usize) -> f64 {
    match (net.law, &net.plant, z.get(i)) {
        (Law::Adaptive, None, Some(zi)) => zi.x.max(0.0).min(net.gains[i].payload_max),
        _ => 0.0,
    }
}

/// The adaptive law's exact-mode loop `M x I2 - blockdiag(m^_i D^^_i^-1 D_L)` at the state
/// (`control.rs::adaptive_loop`, here from nalgebra), where some estimate is not 0; `None`
/// elsewhere (the loop is `M`).
fn adaptive_loop_matrix(
    net: &Network,
    q: &[Vec2<f64>],
    qd: &[Vec2<f64>],
    z: &[Vec2<f64>],
) -> Option<DMatrix<f64>> {
    let n = q.len();
    if (0..n).all(|i| estimate(net, z, i) == 0.0) {
        return None;
    }
    let mut k = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            k[(2 * i, 2 * j)] = net.coupling.m[(i, j)];
            k[(2 * i + 1, 2 * j + 1)] = net.coupling.m[(i, j)];
        }
        let dy = Dynamics::checked(&net.robot, &q[i], &qd[i], 1e-6).ok()?;
        let (d, jp): (Matrix2<f64>, Matrix2<f64>) = (dy.d.into(), dy.jp.into());
        let d_l = jp.transpose() * jp;
        let m_hat = estimate(net, z, i);
        let b = (d + d_l * m_hat).try_inverse()? * d_l * m_hat;
        for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            k[(2 * i + r, 2 * i + c)] -= b[(r, c)];
        }
    }
    Some(k)
}

/// Term scale of robot `i`'s controller-state rate `z_dot`, given the accelerations' term
/// scale `s` (rad/s^2): under `pid` its errors (rad), erring like the angles they difference
/// (4 pi); under the adaptive law's exact mode its estimate's rate (kg/s),
/// `gamma |Y| |D^^^-1| |s|` by magnitudes, with `Y`'s acceleration at the scale `s`.
pub(super) fn z_rate_scale(net: &Network, q: &Vec2<f64>, qd: &Vec2<f64>, i: usize, s: f64) -> f64 {
    if net.law != Law::Adaptive {
        return 4.0 * PI;
    }
    let Ok(dy) = Dynamics::checked(&net.robot, q, qd, 1e-6) else {
        return f64::INFINITY;
    };
    let g = &net.gains[i];
    let dinv = dy.d.try_inverse().map_or(f64::INFINITY, |d| d.amax() * 2.0);
    let rows: f64 = net.coupling.m.row(i).iter().map(|x| x.abs()).sum::<f64>() + 1.0;
    let psi = (g.kp.amax() / g.kd.amax()).min(g.kd.amax() * 0.5);
    // |s| = |e_dot + psi e| by magnitudes: errors of up to 2 pi per term, velocities of this
    // robot and, at 10 rad/s, of its neighbours and the desired point (the kernel checks draw
    // joint speeds within 5 rad/s).
    let s_err = rows * (2.0 * PI * psi + qd.amax() + 10.0);
    let jp = dy.jp.amax() * 2.0;
    let y = jp * (jp * s + dy.jp_dot_q_dot.amax() + net.robot.g);
    g.gamma * y * dinv * 2.0 * s_err
}

// ---------------------------------------------------------------------------------------------
// Whole runs.

/// How closely a GPU row must match its CPU row.
#[derive(Clone, Copy, Debug)]
pub struct RowTolerance {
    /// Absolute, on lengths (m).
    pub length: f64,
    /// Relative, on the torque metrics and sums.
    pub rel: f64,
    /// Absolute, on the settle times, in steps.
    pub time_steps: f64,
    /// Absolute, on the adaptive law's payload estimate (kg).
    pub mass: f64,
    /// `dopri5` rows: the step count must lie within what the CPU engine takes at the row's
    /// tolerances divided and multiplied by this factor (f32 rounding in the stage
    /// accelerations adds to the error estimate; at rtol 1e-5 on `pd_plus` the GPU takes the
    /// steps of a CPU run at up to 1/4 of the tolerance) ...
    pub adaptive_span: f64,
    /// ... give or take this many steps (accept/reject decisions on an error estimate near 1
    /// go the other way now and then, and move the steps after them).
    pub adaptive_steps: f64,
    /// `dopri5` rows: relative, on the torque metrics, which are sums and means over samples
    /// whose times differ with the step sequence.
    pub adaptive_rel: f64,
}

/// The defaults used by [`check`](super::check()) and the tests; BENCHMARKS.md has the measured differences.
pub const ROW_TOLERANCE: RowTolerance = RowTolerance {
    length: 2e-5,
    rel: 2e-3,
    time_steps: 2.5,
    mass: 1e-4,
    adaptive_span: 4.0,
    adaptive_steps: 8.0,
    adaptive_rel: 1e-2,
};

/// What the CPU engine itself does with a `dopri5` row at other tolerances.
struct StepReferences {
    /// At rtol 1e-10: a row's error is its distance from this.
    tight: Metrics,
    /// At the row's tolerances scaled by 0.8 and 1.25: a slightly different sequence of
    /// steps, as f32 error estimates give the GPU. What these move the metrics by is what the
    /// step sequence alone moves them by. A row that stops early, or whose rtol 1e-10 run
    /// does, adds its runs at 4x and at 1/4 (down to 1/64) of its tolerances.
    near: Vec<Metrics>,
    /// The factor on the row's tolerances of each run of `near`.
    near_scales: Vec<f64>,
    /// The steps taken at the row's tolerances scaled by `span` and `1 / span` (down to
    /// `1 / span^3` at the tightest tolerances the f32 engine takes); for a row that stops
    /// early, the fewest and most over every scale tried.
    steps: (u64, u64),
}

impl StepReferences {
    fn of(net: &Network, span: f64, stopped_early: bool) -> Self {
        let st = net.stepping;
        let mut scales = vec![0.8, 1.25, span, 1.0 / span];
        // At the tightest tolerances the f32 engine takes, the rounding of its stage
        // accelerations is as large as the error a step may make where a torque cancels
        // gravity (PD+ and the plant mode: eps_f32 |G| / |M| ~ 1e-4 rad/s^2; lavapipe's
        // sin/cos err by 5e-6; a waypoint spline adds its own): its error estimate counts that
        // rounding, and it steps as a CPU run at a tighter tolerance does (measured: an
        // 11-robot pd_plus row took 202 steps against the CPU's 157 at its tolerances, 186 at
        // 1/4, 229 at 1/16; a 14-robot one on waypoints 358 against 221, 333 at 1/16 and 425 at
        // 1/64).
        let at_floor = st.rtol <= 2.0 * ADAPTIVE_MIN_RTOL || st.atol <= 2.0 * ADAPTIVE_MIN_ATOL;
        // A run that stops early (singular or diverged) ends on the approach to a blow-up,
        // where the step size shrinks with the accelerations and the last accepted steps decide
        // the step count, the status (the CPU engine itself goes from singular to diverged
        // between 1/16 and 1/64 of a row's tolerance) and the final values. There the f32
        // rounding in the GPU's error estimate grows with the accelerations.
        // Both kinds step as the CPU does down to f32's resolution (rtol 1e-5 / 64 = 1.6e-7,
        // f32's epsilon 1.2e-7): they are also run at 1/span^2 and 1/span^3.
        let deeper = if stopped_early || at_floor { 2 } else { 0 };
        scales.extend((2..2 + deeper).map(|p| span.powi(-p)));
        let mut tight = net.clone();
        (tight.stepping.rtol, tight.stepping.atol) = (1e-10, 1e-12);
        let nets: Vec<Network> = std::iter::once(tight)
            .chain(scales.iter().map(|&f| with_tolerances_scaled(net, f)))
            .collect();
        let m = cpu::run_batch(&nets);
        // A row that runs to the end where its rtol 1e-10 run stops early sits on the edge of
        // a blow-up: its tolerance decides how near the edge its steps pass, so its maxima
        // (a torque peak on the approach) move with any change of the step sequence
        // (measured: a 15-robot PID row at the f32 floor, tau_peak 2.77 to 2.91 N m over the
        // CPU's runs from 1/2 to 4x its tolerances, diverged at 1/10). It is held to the
        // spread of every run of its span that ends as it does (`alike` in compare_rows).
        let unsettled = stopped_early || m[0].status != Status::Ok;
        // m[3] is the loosest run, m[4..] the tighter ones; a row that stops early takes the
        // fewest and most steps over all of them, and all of them as near runs.
        let near = if unsettled {
            [&m[1..3], &m[3..]].concat()
        } else {
            m[1..3].to_vec()
        };
        let near_scales = scales[..near.len()].to_vec();
        let loose = if stopped_early { &m[3..] } else { &m[3..4] };
        let tighter = if stopped_early { &m[3..] } else { &m[4..] };
        StepReferences {
            tight: m[0],
            near,
            near_scales,
            steps: (
                loose.iter().map(|r| r.steps).min().unwrap_or(0),
                tighter.iter().map(|r| r.steps).max().unwrap_or(0),
            ),
        }
    }

    /// The index in `near` of the CPU's run that ends as `g` does, nearest to it in steps.
    fn ending_as(&self, g: &Metrics) -> Option<usize> {
        (0..self.near.len())
            .filter(|&i| self.near[i].status == g.status)
            .min_by_key(|&i| self.near[i].steps.abs_diff(g.steps))
    }
}

/// `net` with its `dopri5` tolerances scaled by `f`.
fn with_tolerances_scaled(net: &Network, f: f64) -> Network {
    let mut n = net.clone();
    n.stepping.rtol *= f;
    n.stepping.atol *= f;
    n
}

/// Compares rows quantity by quantity into `qs` (created when empty).
///
/// `dopri5` rows take other steps on the GPU than on the CPU (its f32 error estimates decide
/// some rejections differently), and their metrics are maxima, sums and means over samples
/// at the step times, so each quantity may differ by what the step sequence itself changes,
/// on top of the fixed-step tolerance: twice the largest error, against a run at rtol 1e-10,
/// of the CPU row and of its runs at its tolerances scaled by 0.8 and 1.25
/// (`StepReferences`): the GPU's row must be as accurate as a CPU run at about
/// those tolerances, not equal to one sequence of steps. Its step count must lie within the
/// CPU's at tolerances from 1/4 to 4 times the row's, give or take 8 steps
/// ([`RowTolerance::adaptive_span`]); from 1/64 at the tightest tolerances the f32 engine
/// takes, where its rounding is as large as the error a step may make. A row that stops early
/// (singular or diverged) ends on the approach to a blow-up, where the last steps decide the
/// count, the status and the final values: it is held to the CPU's runs from 4x down to 1/64
/// of its tolerances, either stopping status, their step counts -+ 8 and their spread of each
/// metric; on any method, each metric of such a row may also differ by twice what starting
/// every angle the length tolerance away moves the CPU's value by, and so may a row that runs
/// to the end where the bounds without it fail (a row as sensitive to the f32 state's drift).
/// A dopri5 row that ends otherwise on the GPU than on the CPU, as the CPU's own runs do at
/// nearby tolerances (stopping early where the CPU's row runs to the end, or the reverse), has
/// its steps held to those runs' too and its metrics compared with the CPU's run that ends as
/// it does, with the drift allowance of that run's tolerances.
/// Sums over steps (`sync_iae`,
/// `effort`) may also differ as Riemann sums over other partitions do (`dt` times 4x the
/// integrand's peak), and `tau_rms`, a mean over samples, by half the change of a mean square
/// over other sample times and counts. Maxima and the final values are taken at shared times
/// (t = 0, pulse edges, the end) or at smooth extrema, except where a metric window starts
/// between samples: the random dopri5 rows of the tests and `check` use the whole run.
pub fn compare_rows(
    nets: &[Network],
    gpu: &[Metrics],
    cpu: &[Metrics],
    tol: RowTolerance,
    qs: &mut Vec<Quantity>,
) {
    if qs.is_empty() {
        *qs = vec![
            Quantity::new(
                "run_batch",
                "status, steps",
                "exact; dopri5 steps within the CPU's at 1/4 to 4x the tolerances (1/64 at the f32 \
                 engine's tightest), -+ 8 (measured: -+ 5); a dopri5 row stopping early within \
                 the CPU's at 1/64 to 4x, either stopping status; a dopri5 row ending otherwise \
                 than the CPU's as a CPU run at nearby tolerances does, within those runs; a \
                 fixed-step row stopping early within the CPU's from a start 2e-5 rad off",
            ),
            Quantity::new(
                "run_batch",
                "sync/track err",
                "abs 2e-5 m: f32 state drift over a run (measured); dopri5 + its step-sequence spread; \
                 a row stopping early, or failing this, + 2x the CPU's change under a start 2e-5 rad off",
            ),
            Quantity::new("run_batch", "sync_iae", "abs 2e-5 m x duration; dopri5 as above"),
            Quantity::new(
                "run_batch",
                "tau_peak/rms/sat",
                "rel 2e-3 (measured f32 drift, x10); dopri5 rel 1e-2 + its step-sequence spread; \
                 tau_sat_frac abs 0.01, dopri5 + its spread and the share of samples the step \
                 counts differ by",
            ),
            Quantity::new("run_batch", "effort", "rel 2e-3; dopri5 rel 1e-2 + its step-sequence spread"),
            Quantity::new(
                "run_batch",
                "sync/track time",
                "2.5 steps, or inside the CPU's times with the threshold -+ the length tolerance",
            ),
            Quantity::new(
                "run_batch",
                "payload_est_final",
                "abs 1e-4 kg: the f32 state's drift integrated by the estimate's update (measured 2e-6); dopri5 + its step-sequence spread",
            ),
        ];
    }
    for (k, (g, c)) in gpu.iter().zip(cpu).enumerate() {
        let net = &nets[k];
        let adaptive = net.stepping.method.is_adaptive();
        // What the step sequence alone moves each quantity by (0 for fixed-step rows).
        let stopped_early = c.status != Status::Ok;
        let references =
            adaptive.then(|| StepReferences::of(net, tol.adaptive_span, stopped_early));
        let row = Row {
            k,
            net,
            g,
            c,
            references: references.as_ref(),
        };
        // A row that stops early ends where its accelerations and torques grow without bound,
        // so its last samples answer the f32 state's drift (the length tolerance, in rad) many
        // times over: each metric may differ by twice what moving every starting angle by that
        // much either way moves the CPU's own value by (measured on a 6-robot Euler row going
        // singular: the GPU's tau_peak 0.7 % off, the CPU's 0.035 % per 1e-6 rad). A row that
        // runs to the end is held to the same where the fixed bounds fail it: its metrics may
        // be as sensitive to the drift (measured: an 8-robot adaptive ode3 row sampled every 3
        // steps, its sync_err_final moved 6e-5 m by 1e-6 rad at the start, 3.5e-4 m off on
        // the GPU against a 2e-5 m bound). Only such a row pays for the two extra CPU runs.
        // A dopri5 row that ends otherwise than the CPU's, as a CPU run at nearby tolerances
        // does, is held to that run, as sensitive to the drift as it is: the drifted runs are
        // that run's (measured: a 9-robot row diverged at step 40 on the GPU, ran to the end on
        // the CPU at its tolerances, 1.25x, 2x and 4x, diverged at 0.8x, 1/4, 1/16 and 1/64 at
        // steps 41 to 45, sync_err_final 4.4e-5 m off the nearest of those).
        let ending_otherwise = references
            .as_ref()
            .filter(|_| g.status != c.status)
            .and_then(|r| r.ending_as(g).map(|i| r.near_scales[i]));
        if let Some(f) = ending_otherwise {
            let at = with_tolerances_scaled(net, f);
            compare_row(&row, &drifted(&at, tol.length), tol, qs);
        } else if stopped_early {
            compare_row(&row, &drifted(net, tol.length), tol, qs);
        } else {
            let mut fixed = qs.clone();
            compare_row(&row, &[], tol, &mut fixed);
            let failures = |qs: &[Quantity]| qs.iter().map(|q| q.failures).sum::<usize>();
            if failures(&fixed) > failures(qs) {
                compare_row(&row, &drifted(net, tol.length), tol, qs);
            } else {
                *qs = fixed;
            }
        }
    }
}

/// One row to compare, and what the CPU's step sequences do with it (`dopri5` rows).
struct Row<'a> {
    k: usize,
    net: &'a Network,
    g: &'a Metrics,
    c: &'a Metrics,
    references: Option<&'a StepReferences>,
}

/// The CPU's runs of `net` with every starting angle moved by `eps` (rad) either way.
fn drifted(net: &Network, eps: f64) -> Vec<Metrics> {
    let runs: Vec<Network> = [eps, -eps]
        .into_iter()
        .map(|eps| {
            let mut n = net.clone();
            for q in &mut n.q0 {
                *q += Vec2::new(eps, eps);
            }
            n
        })
        .collect();
    cpu::run_batch(&runs)
}

/// Compares one row into `qs`, each metric also allowed twice what the `drifted` runs that end
/// as the row does move the CPU's value by.
fn compare_row(row: &Row, drifted: &[Metrics], tol: RowTolerance, qs: &mut [Quantity]) {
    let Row {
        k,
        net,
        g,
        c: cpu_row,
        references,
    } = *row;
    let adaptive = net.stepping.method.is_adaptive();
    if let Some(r) = &references {
        let (c, stopped_early) = (cpu_row, cpu_row.status != Status::Ok);
        // A run on the edge of a blow-up may end either way: the CPU's own statuses over the
        // nearby tolerances (the endgame's, for a run that stops early) are the ones allowed,
        // and the steps of those that end as the GPU's row does.
        let status = if r.near.iter().any(|m| m.status == g.status) {
            g.status
        } else {
            c.status
        };
        qs[0].same(g.status, status, || format!("row {k} (dopri5) status"));
        let ending = r
            .near
            .iter()
            .filter(|m| m.status == g.status)
            .map(|m| m.steps);
        let (mut loose, mut tight) = (r.steps.0 as f64, r.steps.1 as f64);
        if g.status != c.status {
            loose = ending.clone().min().map_or(loose, |s| loose.min(s as f64));
            tight = ending.max().map_or(tight, |s| tight.max(s as f64));
        }
        let cs = c.steps as f64;
        let span = if stopped_early {
            "x4 to x1/64 (stopped early)"
        } else {
            "x4 to x1/4 (x1/64 at the f32 floor)"
        };
        qs[0].within(
            g.steps as f64,
            cs,
            cs.min(loose) - tol.adaptive_steps,
            cs.max(tight) + tol.adaptive_steps,
            || {
                format!(
                    "row {k} (dopri5, {:?}) steps (cpu at {span} the tolerances: {loose} to {tight})",
                    c.status
                )
            },
        );
    } else {
        let c = cpu_row;
        // A row that stops early stops where its state grows without bound, at a step the f32
        // state's drift can move: the CPU's own runs from a start `tol.length` off (`drifted`)
        // that stop as it does stop anywhere in a span, and so may the GPU's (measured: a
        // 10-robot pid rk4 row diverging at step 43 on the CPU, at 42 from a start 1e-6 rad
        // off and at 45 from 2e-5 rad, 42 on the GPU).
        let steps = std::iter::once(c)
            .chain(drifted)
            .filter(|m| m.status == c.status)
            .map(|m| m.steps);
        let (lo, hi) = (steps.clone().min(), steps.max());
        match (lo, hi) {
            (Some(lo), Some(hi)) if c.status != Status::Ok && g.status == c.status => {
                qs[0].within(g.steps as f64, c.steps as f64, lo as f64, hi as f64, || {
                    format!(
                        "row {k} ({:?}) steps (the CPU's from a start {:e} rad off: {lo} to {hi})",
                        c.status, tol.length
                    )
                });
            }
            _ => qs[0].same((g.status, g.steps), (c.status, c.steps), || {
                format!("row {k}")
            }),
        }
    }
    // The metrics, against the CPU's run that ends as the GPU's row does: a dopri5 row on the
    // edge of a blow-up that stops early on one engine and runs to the end on the other, as
    // the CPU's own runs do at nearby tolerances (which the status check allows), is compared
    // with the CPU's run of that ending nearest in steps (measured: a 2-robot row diverged on
    // the CPU at its tolerances and at 0.8x, ran to the end at 1.25x and 4x and on the GPU,
    // sync_err_final 2.5625e-4 m there against 1.3024e-3 m at divergence).
    let c = references
        .filter(|_| g.status != cpu_row.status)
        .and_then(|r| r.ending_as(g).map(|i| &r.near[i]))
        .unwrap_or(cpu_row);
    let stopped_early = c.status != Status::Ok;
    let drift = |f: &dyn Fn(&Metrics) -> Option<f64>| {
        drifted
            .iter()
            .filter(|m| (m.status != Status::Ok) == stopped_early)
            .filter_map(|m| Some(2.0 * (f(m)? - f(c)?).abs()))
            .fold(0.0, f64::max)
    };
    // Twice the largest error (distance from the rtol 1e-10 run) of a CPU run at about this
    // tolerance: the GPU's answer must be as accurate as the CPU engine's. Where the rtol
    // 1e-10 run ends otherwise (it diverges on a network the row's tolerance carries through),
    // there is no error to measure, and what is left is twice what the step sequence alone
    // moves the CPU's own value by, over the row's whole span of tolerances
    // (StepReferences::near).
    let own = |f: &dyn Fn(&Metrics) -> Option<f64>| {
        drift(f).max(match references {
            Some(r) => {
                // Runs that stop early end alike, singular or diverged.
                let alike =
                    |m: &Metrics| m.status == c.status || (stopped_early && m.status != Status::Ok);
                let near = r.near.iter().filter(|m| alike(m));
                if alike(&r.tight) {
                    std::iter::once(c)
                        .chain(near)
                        .filter_map(|m| Some(2.0 * (f(m)? - f(&r.tight)?).abs()))
                        .fold(0.0, f64::max)
                } else {
                    near.filter_map(|m| Some(2.0 * (f(m)? - f(c)?).abs()))
                        .fold(0.0, f64::max)
                }
            }
            None => 0.0,
        })
    };
    let rel = if adaptive { tol.adaptive_rel } else { tol.rel };
    let d = net.stepping.duration;
    // Sums over the steps are Riemann sums over other partitions: two with steps of at most
    // dt differ by up to dt times the integrand's total variation, taken as 4x its peak.
    let (dt, n) = (net.stepping.dt, net.robots() as f64);
    let partition = |peak: Option<f64>| {
        if adaptive {
            4.0 * dt * peak.unwrap_or(0.0)
        } else {
            0.0
        }
    };
    // A mean over samples at other times, and a few more or fewer of them: half the
    // relative change of the mean square.
    let resampled = match (c.tau_peak, c.tau_rms) {
        (Some(p), Some(r)) if adaptive && r > 0.0 => {
            let share = (g.steps as f64 - c.steps as f64).abs() / (c.steps as f64 + 1.0);
            0.5 * (4.0 * dt / d + share) * (p / r).powi(2)
        }
        _ => 0.0,
    };
    // A share of the samples, whose count and times follow each engine's steps: at most
    // the share of samples one engine has and the other has not.
    let resampled_share = if adaptive {
        (g.steps as f64 - c.steps as f64).abs() / (c.steps as f64 + 1.0)
    } else {
        0.0
    };
    for col in &METRIC_COLUMNS {
        let f = |m: &Metrics| (col.cell)(m, net).number();
        let name = col.name;
        // The group the quantity is reported in, its scale and its bound in that scale.
        let (q, scale, bound) = match col.agreement {
            Agreement::Steps | Agreement::Network => continue,
            Agreement::SettleTime(which) => {
                let settle = Settle {
                    which,
                    name,
                    time: &f,
                };
                compare_settle_time(net, settle, g, c, tol, k, &mut qs[5]);
                continue;
            }
            Agreement::Length => (1, 1.0, tol.length + own(&f)),
            Agreement::SyncIntegral => {
                (2, d, tol.length + (own(&f) + partition(c.sync_err_max)) / d)
            }
            Agreement::Torque => {
                let scale = f(c).unwrap_or(1.0).abs().max(1e-3);
                (3, scale, rel + own(&f) / scale)
            }
            Agreement::TorqueMean => {
                let scale = f(c).unwrap_or(1.0).abs().max(1e-3);
                (3, scale, rel + own(&f) / scale + resampled)
            }
            Agreement::Share => (3, 1.0, 0.01 + own(&f) + resampled_share),
            Agreement::Mass => (6, 1.0, tol.mass + own(&f)),
            Agreement::TorqueIntegral => {
                let scale = f(c).unwrap_or(0.0).abs().max(1e-6);
                let tau_sq_peak = c.tau_peak.map(|p| 2.0 * n * p * p);
                (4, scale, rel + (own(&f) + partition(tau_sq_peak)) / scale)
            }
        };
        match (f(g), f(c)) {
            (Some(a), Some(b)) => qs[q].cmp(a, b, scale, bound, || format!("row {k} {name}")),
            (a, b) => qs[q].same(a.is_some(), b.is_some(), || {
                format!("row {k} {name} presence")
            }),
        }
    }
}

/// A settle-time column: its threshold, name and value.
struct Settle<'a> {
    which: Threshold,
    name: &'a str,
    time: &'a dyn Fn(&Metrics) -> Option<f64>,
}

/// A settle time agrees when it is within `tol.time_steps` steps of the CPU's, or else within
/// the times the CPU finds with the threshold moved by the length tolerance either way: an error
/// that hovers at its threshold may cross it many steps apart under a drift the lengths allow.
fn compare_settle_time(
    net: &Network,
    Settle { which, name, time }: Settle,
    g: &Metrics,
    c: &Metrics,
    tol: RowTolerance,
    k: usize,
    q: &mut Quantity,
) {
    let dt = net.stepping.dt;
    let (tg, tc) = (time(g), time(c));
    match (tg, tc) {
        (Some(a), Some(b)) if (a - b).abs() <= tol.time_steps * dt => {
            return q.cmp(a, b, dt, tol.time_steps, || format!("row {k} {name}"));
        }
        (None, None) => return q.same(true, true, String::new),
        _ => {}
    }
    // Never settling is settling at infinity; a looser threshold settles no later.
    let at = |delta: f64| {
        let mut moved = net.clone();
        *which.eps_mut(&mut moved.metrics) += delta;
        let row = cpu::run_batch(std::slice::from_ref(&moved));
        time(&row[0]).unwrap_or(f64::INFINITY)
    };
    let (a, b) = (at(tol.length), at(-tol.length));
    let (early, late) = (a.min(b), a.max(b));
    let what = || {
        format!(
            "row {k} {name} (cpu, threshold -+{:e} m: {early} to {late} s; never settling is inf)",
            tol.length
        )
    };
    match tg {
        None => q.same(true, late.is_infinite(), what),
        Some(t) => q.cmp(t, t.clamp(early, late), dt, tol.time_steps, what),
    }
}
