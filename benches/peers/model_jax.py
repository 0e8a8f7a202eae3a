"""JAX peer, lean: jit(vmap(simulate)) with lax.scan over the 400 steps, on the CPU.

The same lean algorithm as the Numba peer (README.md, "The lean algorithm"):

* the desired table (common.desired_table at common.stage_times) is computed once per batch
  inside the compiled program, from the stage times passed in as an argument (so XLA cannot
  fold it into a compile-time constant: it is part of every timed run), and handed to every
  network unbatched;
* RK4's inner stages are linear algebra only: q_ddot = M^-1 (e_ddot + q_des_ddot),
  e_ddot = -Kp (M q - q_des) - Kd (M q_dot - q_des_dot), with M, M^-1, Kp, Kd per network;
* the robot dynamics (common.robot_dynamics) only at the metric sample after each step (and
  at t = 0), whose q_ddot is also RK4's first stage of the next step.

`simulate` integrates one network, written on scalars (see "Layout" below); vmap batches it over
networks and jit compiles the whole run, table included, into one XLA program. f64 needs jax_enable_x64 (set here, before any
array is made); f32 runs with every array in float32 (Python constants are weakly typed and do
not promote).
"""

from __future__ import annotations

import os

os.environ.setdefault("JAX_PLATFORMS", "cpu")

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from jax import lax  # noqa: E402

import common as cm  # noqa: E402


N = cm.N_ROBOTS
PAIRS = [(i, j) for i in range(N) for j in range(i + 1, N)]

# Layout. `simulate` is written on scalars: a network's state is N (joint 1, joint 2) pairs and
# its M, M^-1 are N x N nested tuples, with the loops over robots and joints unrolled at trace
# time. Under vmap every scalar becomes one contiguous (B,) vector, so the whole step is
# elementwise work on (B,) arrays that XLA fuses and vectorises over networks. (Written on
# (N, 2) and (N, N) arrays instead, vmap gives (B, N, 2) arrays whose minor dimension of 2
# XLA:CPU does not vectorise: the same lean algorithm ran 4x slower in f64 and 13x slower in f32
# on W(10000), and f32 was slower than f64.)


def _split(x):
    """(N, 2) array -> tuple of N (joint 1, joint 2) pairs of scalars."""
    return tuple((x[i, 0], x[i, 1]) for i in range(N))


def _rows(a):
    """(N, N) array -> N x N nested tuples of scalars."""
    return tuple(tuple(a[i, j] for j in range(N)) for i in range(N))


def _axpy(x, y, a, h):
    """x + (y a) h, componentwise over the pairs (RK4's stage states)."""
    return tuple((xi[0] + (yi[0] * a) * h, xi[1] + (yi[1] * a) * h) for xi, yi in zip(x, y))


def _accelerations(m, m_inv, kp, kd, q, qd, des):
    """q_ddot of one network at (q, qd), linear algebra only (MODEL.md 4, computed torque,
    exact model): e = M q - q_des, e_dot = M q_dot - q_des_dot, e_ddot = -Kp e - Kd e_dot,
    q_ddot = M^-1 (e_ddot + q_des_ddot); des is a row of the desired table."""
    e_ddot = []
    for i in range(N):
        row = []
        for c in range(2):
            e = -des[cm.DES_Q + c]
            ed = -des[cm.DES_QD + c]
            for j in range(N):
                e = e + q[j][c] * m[i][j]
                ed = ed + qd[j][c] * m[i][j]
            row.append(-(kp * e + kd * ed))
        e_ddot.append(row)
    acc = []
    for i in range(N):
        pair = []
        for c in range(2):
            s = (e_ddot[0][c] + des[cm.DES_QDD + c]) * m_inv[i][0]
            for j in range(1, N):
                s = s + (e_ddot[j][c] + des[cm.DES_QDD + c]) * m_inv[i][j]
            pair.append(s)
        acc.append(tuple(pair))
    return tuple(acc)


def _sample(metrics, dt, q, qd, acc, des):
    """The metric sample (MODEL.md 7): the robot dynamics for tau and P, then the metrics.
    metrics = (sync_max, track_last, tau_peak, tau_sq, effort, min |sin(theta3 - theta4)|)."""
    sync, _, peak, tau_sq, effort, sing_min = metrics
    p, sq = [], 0.0
    for i in range(N):
        (d11, d12, d22), (c11, c12, c21, c22), (g1, g2), (px, py), sing = cm.robot_dynamics(
            jnp, q[i][0], q[i][1], qd[i][0], qd[i][1]
        )
        (a1, a2), (v1, v2) = acc[i], qd[i]
        tau1 = d11 * a1 + d12 * a2 + c11 * v1 + c12 * v2 + g1
        tau2 = d12 * a1 + d22 * a2 + c21 * v1 + c22 * v2 + g2
        sq = sq + (tau1 * tau1 + tau2 * tau2)
        peak = jnp.maximum(peak, jnp.maximum(jnp.abs(tau1), jnp.abs(tau2)))
        # jnp.minimum propagates NaN (an unassemblable robot) into the singularity measure.
        sing_min = jnp.minimum(sing_min, jnp.abs(sing))
        p.append((px, py))
    track = 0.0
    for px, py in p:
        ex, ey = px - des[cm.DES_PX], py - des[cm.DES_PY]
        track = jnp.maximum(track, jnp.sqrt(ex * ex + ey * ey))
    for i, j in PAIRS:
        ex, ey = p[i][0] - p[j][0], p[i][1] - p[j][1]
        sync = jnp.maximum(sync, jnp.sqrt(ex * ex + ey * ey))
    return sync, track, peak, tau_sq + sq, effort + dt * sq, sing_min


def _make(dtype, trace):
    dtype = jnp.dtype(dtype)
    h = jnp.asarray(cm.DT, dtype)
    half, one, sixth, third = (jnp.asarray(x, dtype) for x in (0.5, 1.0, 1.0 / 6.0, 1.0 / 3.0))

    def simulate(table, m, m_inv, kp, kd, q0, qd0):
        """One network: (N, N) M and M^-1, scalar Kp, Kd, (N, 2) q0 and qd0; table unbatched."""
        m, m_inv = _rows(m), _rows(m_inv)
        zero = jnp.zeros((), dtype)
        q, qd = _split(q0), _split(qd0)
        acc = _accelerations(m, m_inv, kp, kd, q, qd, table[0])
        met = _sample((zero, zero, zero, zero, zero, jnp.ones((), dtype)), zero, q, qd, acc, table[0])
        per_step = table[1:].reshape(cm.STEPS, 3, 8)  # rows at t_k + h/2, t_k + h, t_{k+1}

        def step(carry, rows):
            q, qd, acc, met = carry  # acc: the sample's q_ddot = RK4's stage 1
            mid, end_stage, end = rows[0], rows[1], rows[2]
            q2, v2 = _axpy(q, qd, half, h), _axpy(qd, acc, half, h)
            a2 = _accelerations(m, m_inv, kp, kd, q2, v2, mid)
            q3, v3 = _axpy(q, v2, half, h), _axpy(qd, a2, half, h)
            a3 = _accelerations(m, m_inv, kp, kd, q3, v3, mid)
            q4, v4 = _axpy(q, v3, one, h), _axpy(qd, a3, one, h)
            a4 = _accelerations(m, m_inv, kp, kd, q4, v4, end_stage)
            rk = lambda x, k1, k2, k3, k4: tuple(  # noqa: E731
                tuple(x[i][c] + (k1[i][c] * sixth + k2[i][c] * third + k3[i][c] * third
                                 + k4[i][c] * sixth) * h for c in range(2))
                for i in range(N)
            )
            q_new, qd_new = rk(q, qd, v2, v3, v4), rk(qd, acc, a2, a3, a4)
            acc_new = _accelerations(m, m_inv, kp, kd, q_new, qd_new, end)
            met_new = _sample(met, h, q_new, qd_new, acc_new, end)
            return (q_new, qd_new, acc_new, met_new), (jnp.array(q_new) if trace else None)

        (q, qd, _, met), traj = lax.scan(step, (q, qd, acc, met), per_step)
        sync_max, track, peak, tau_sq, effort, sing_min = met
        q, qd = jnp.array(q), jnp.array(qd)
        count = 2 * N * cm.SAMPLES
        ok = jnp.all(jnp.isfinite(q)) & jnp.all(jnp.isfinite(qd)) & jnp.all(jnp.abs(qd) <= cm.SPEED_LIMIT)
        out = {
            "sync_err_max": sync_max,
            "track_err_final": track,
            "tau_peak": peak,
            "tau_rms": jnp.sqrt(tau_sq / count),
            "effort": effort,
            "q_final": q,
            "ok": ok,
            "singular": ~(sing_min >= cm.SINGULAR_TOL),
        }
        if trace:
            out["q_trace"] = jnp.concatenate([q0[None], traj])
        return out

    batched = jax.vmap(simulate, in_axes=(None, 0, 0, 0, 0, 0, 0))

    def run(times, m, m_inv, kp, kd, q0, qd0):
        table = cm.desired_table(jnp, times)  # once per batch, inside the program
        return batched(table, m, m_inv, kp, kd, q0, qd0)

    return jax.jit(run)


_CACHE: dict = {}


def _compiled(wl, trace):
    dtype = np.dtype(wl["dtype"])
    args = [jnp.asarray(cm.stage_times(dtype))]
    args += [jnp.asarray(wl[k]) for k in ("m", "m_inv", "kp", "kd", "q0", "qd0")]
    key = (dtype, trace, wl["batch"])
    if key not in _CACHE:
        # Ahead-of-time compile for this batch shape (jit specialises on shapes), so that the
        # timed calls never include tracing or XLA compilation.
        _CACHE[key] = _make(dtype, trace).lower(*args).compile()
    return _CACHE[key], args


def _unpack(res, trace):
    out = {k: np.asarray(res[k]) for k in cm.METRICS + ("q_final",)}
    ok, singular = np.asarray(res["ok"]), np.asarray(res["singular"])
    out["status"] = np.where(singular, "singular", np.where(ok, "ok", "diverged"))
    if trace:
        out["q_trace"] = np.moveaxis(np.asarray(res["q_trace"]), 1, 0)  # (S, B, N, 2)
    return out


def prepare(wl, trace=False):
    """Compiles W(B) for `wl`'s batch shape and dtype; returns a callable that runs it."""
    fn, args = _compiled(wl, trace)

    def run():
        return _unpack(jax.block_until_ready(fn(*args)), trace)

    return run


def simulate(wl, trace=False):
    """Runs W(B) described by `wl` (common.workload); same outputs as model_numpy.simulate."""
    return prepare(wl, trace)()


def table_seconds(dtype, repeats=20):
    """Best wall time (s) of the desired table compiled as a program of its own (in the timed
    runs it is the first part of the batch's program): its share of a timed run."""
    import time

    times = jnp.asarray(cm.stage_times(np.dtype(dtype)))
    fn = jax.jit(lambda t: cm.desired_table(jnp, t)).lower(times).compile()
    best = float("inf")
    for _ in range(repeats + 1):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(times))
        best = min(best, time.perf_counter() - t0)
    return best
