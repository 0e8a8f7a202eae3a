"""JAX peer: jit(vmap(simulate)) with lax.scan over the 400 steps, on the CPU.

`simulate` integrates one network (state (N, 2)); vmap batches it over networks and jit
compiles the whole run into one XLA program. The desired trajectory depends on t only, which is
not batched, so vmap leaves it unbatched: it is computed once per stage time for the batch (as
in the NumPy peer). f64 needs jax_enable_x64 (set here, before any array is made); f32 runs with
every array in float32 (Python constants are weakly typed and do not promote).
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


def _mv(m, x):
    """m @ x for (N, N) @ (N, 2), written as a broadcast sum that XLA fuses with its
    neighbours. (jnp.matmul here becomes a batched dot_general under vmap, which XLA:CPU runs
    as thousands of tiny GEMMs: 1.3x slower in f64 and 5x slower in f32 on W(10000).)"""
    return jnp.sum(m[:, :, None] * x[None, :, :], axis=1)


def _rhs(t, m, m_inv, q, qd):
    """Closed loop of one network at time t (a scalar of the run's dtype)."""
    (pdx, pdy), (qd1, qd2), (qdd1, qdd2), (qddd1, qddd2) = cm.desired(jnp, t)
    q_des = jnp.stack([qd1, qd2])
    q_des_dot = jnp.stack([qdd1, qdd2])
    q_des_ddot = jnp.stack([qddd1, qddd2])
    e = _mv(m, q) - q_des
    e_dot = _mv(m, qd) - q_des_dot
    e_ddot = -cm.KP * e - cm.KD * e_dot
    acc = _mv(m_inv, e_ddot + q_des_ddot)
    (d11, d12, d22), (c11, c12, c21, c22), (g1, g2), (px, py) = cm.robot_dynamics(
        jnp, q[:, 0], q[:, 1], qd[:, 0], qd[:, 1]
    )
    a1, a2 = acc[:, 0], acc[:, 1]
    v1, v2 = qd[:, 0], qd[:, 1]
    tau = jnp.stack(
        [d11 * a1 + d12 * a2 + c11 * v1 + c12 * v2 + g1, d12 * a1 + d22 * a2 + c21 * v1 + c22 * v2 + g2],
        axis=-1,
    )
    return acc, tau, jnp.stack([px, py], axis=-1), jnp.stack([pdx, pdy])


_PAIRS_I = np.array([i for i in range(cm.N_ROBOTS) for j in range(i + 1, cm.N_ROBOTS)])
_PAIRS_J = np.array([j for i in range(cm.N_ROBOTS) for j in range(i + 1, cm.N_ROBOTS)])


def _sample(metrics, dt, p, p_des, tau):
    sync_max, _, peak, tau_sq, effort = metrics
    diff = p[_PAIRS_I] - p[_PAIRS_J]
    sync = jnp.sqrt(jnp.sum(diff * diff, axis=-1)).max()
    dev = p - p_des
    track = jnp.sqrt(jnp.sum(dev * dev, axis=-1)).max()
    sq = jnp.sum(tau * tau)
    return (
        jnp.maximum(sync_max, sync),
        track,
        jnp.maximum(peak, jnp.abs(tau).max()),
        tau_sq + sq,
        effort + dt * sq,
    )


def _make(dtype, trace):
    dtype = jnp.dtype(dtype)
    h = jnp.asarray(cm.DT, dtype)

    def simulate(m, m_inv, q0, qd0):
        zero = jnp.zeros((), dtype)
        acc0, tau0, p0, pdes0 = _rhs(zero, m, m_inv, q0, qd0)
        met0 = _sample((zero, zero, zero, zero, zero), zero, p0, pdes0, tau0)

        def step(carry, k):
            q, qd, acc, met = carry
            t = (k * cm.DT).astype(dtype)
            q2, v2 = q + (0.5 * qd) * h, qd + (0.5 * acc) * h
            a2, _, _, _ = _rhs(t + 0.5 * h, m, m_inv, q2, v2)
            q3, v3 = q + (0.5 * v2) * h, qd + (0.5 * a2) * h
            a3, _, _, _ = _rhs(t + 0.5 * h, m, m_inv, q3, v3)
            q4, v4 = q + v3 * h, qd + a3 * h
            a4, _, _, _ = _rhs(t + h, m, m_inv, q4, v4)
            qn = q + (qd / 6.0 + v2 / 3.0 + v3 / 3.0 + v4 / 6.0) * h
            qdn = qd + (acc / 6.0 + a2 / 3.0 + a3 / 3.0 + a4 / 6.0) * h
            t_new = jnp.where(k + 1 == cm.STEPS, cm.DURATION, (k + 1) * cm.DT).astype(dtype)
            accn, taun, pn, pdesn = _rhs(t_new, m, m_inv, qn, qdn)
            metn = _sample(met, h, pn, pdesn, taun)
            return (qn, qdn, accn, metn), (qn if trace else None)

        # k as f64 when enabled so that k * dt is formed as in syncsweep, then rounded.
        ks = jnp.arange(cm.STEPS, dtype=jnp.float64)
        (q, qd, _, met), traj = lax.scan(step, (q0, qd0, acc0, met0), ks)
        sync_max, track, peak, tau_sq, effort = met
        count = 2 * cm.N_ROBOTS * cm.SAMPLES
        ok = jnp.all(jnp.isfinite(q)) & jnp.all(jnp.isfinite(qd)) & jnp.all(jnp.abs(qd) <= 1e3)
        out = {
            "sync_err_max": sync_max,
            "track_err_final": track,
            "tau_peak": peak,
            "tau_rms": jnp.sqrt(tau_sq / count),
            "effort": effort,
            "q_final": q,
            "ok": ok,
        }
        if trace:
            out["q_trace"] = jnp.concatenate([q0[None], traj])
        return out

    return jax.jit(jax.vmap(simulate))


_CACHE: dict = {}


def _compiled(wl, trace):
    dtype = np.dtype(wl["dtype"])
    args = [jnp.asarray(wl[k]) for k in ("m", "m_inv", "q0", "qd0")]
    key = (dtype, trace, wl["batch"])
    if key not in _CACHE:
        # Ahead-of-time compile for this batch shape (jit specialises on shapes), so that the
        # timed calls never include tracing or XLA compilation.
        _CACHE[key] = _make(dtype, trace).lower(*args).compile()
    return _CACHE[key], args


def _unpack(res, trace):
    out = {k: np.asarray(res[k]) for k in cm.METRICS + ("q_final",)}
    out["status"] = np.where(np.asarray(res["ok"]), "ok", "diverged")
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
