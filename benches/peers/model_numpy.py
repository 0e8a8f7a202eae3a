"""NumPy peer, lean: W(B) vectorised over the batch.

State arrays have shape (B, N, 2) (network, robot, joint). The same lean algorithm as the Numba
and JAX peers (README.md, "The lean algorithm"):

* one desired table for the whole batch (common.stage_times, common.desired_table), built
  inside the run;
* RK4's inner stages are linear algebra only: e = M q - q_des, e_dot = M q_dot - q_des_dot,
  e_ddot = -Kp e - Kd e_dot, q_ddot = M^-1 (e_ddot + q_des_ddot), with M, M^-1 (B, N, N)
  batched matmuls and Kp, Kd (B,) per network;
* the robot dynamics (common.robot_dynamics, elementwise on (B, N) arrays) only at the metric
  samples, whose q_ddot is also RK4's first stage of the next step.

The only Python loop is the one over the 400 steps (and RK4's stages inside it).
dtype: float64 or float32 throughout (NumPy 2's weak Python scalars keep f32 f32).
Single-threaded, as NumPy's elementwise ufuncs are.
"""

from __future__ import annotations

import numpy as np

import common as cm


def _accelerations(wl, q, qd, des):
    """q_ddot (B, N, 2) at the state (q, qd); des is a row of the desired table."""
    q_des = des[cm.DES_Q:cm.DES_Q + 2]
    q_des_dot = des[cm.DES_QD:cm.DES_QD + 2]
    q_des_ddot = des[cm.DES_QDD:cm.DES_QDD + 2]
    e = wl["m"] @ q - q_des
    e_dot = wl["m"] @ qd - q_des_dot
    e_ddot = -(wl["kp"][:, None, None] * e + wl["kd"][:, None, None] * e_dot)
    return wl["m_inv"] @ (e_ddot + q_des_ddot)


def _robot_sample(q, qd, q_ddot):
    """tau (B, N, 2), P (B, N, 2) and the singularity measure (B, N) at a metric sample."""
    (d11, d12, d22), (c11, c12, c21, c22), (g1, g2), (px, py), sing = cm.robot_dynamics(
        np, q[..., 0], q[..., 1], qd[..., 0], qd[..., 1]
    )
    a1, a2 = q_ddot[..., 0], q_ddot[..., 1]
    v1, v2 = qd[..., 0], qd[..., 1]
    tau = np.stack(
        [d11 * a1 + d12 * a2 + c11 * v1 + c12 * v2 + g1, d12 * a1 + d22 * a2 + c21 * v1 + c22 * v2 + g2],
        axis=-1,
    )
    return tau, np.stack([px, py], axis=-1), sing


class _Metrics:
    def __init__(self, batch, dtype):
        self.sync_max = np.zeros(batch, dtype)
        self.track_last = np.zeros(batch, dtype)
        self.tau_peak = np.zeros(batch, dtype)
        self.tau_sq = np.zeros(batch, dtype)
        self.effort = np.zeros(batch, dtype)
        self.singular = np.zeros(batch, bool)
        self.count = 0
        pairs = [(i, j) for i in range(cm.N_ROBOTS) for j in range(i + 1, cm.N_ROBOTS)]
        self.pi = np.array([i for i, _ in pairs])
        self.pj = np.array([j for _, j in pairs])

    def sample(self, dt, q, qd, q_ddot, des):
        tau, p, sing = _robot_sample(q, qd, q_ddot)
        self.singular |= ~(np.abs(sing) >= cm.SINGULAR_TOL).all(axis=1)
        diff = p[:, self.pi, :] - p[:, self.pj, :]
        sync = np.sqrt((diff * diff).sum(-1)).max(-1)
        dev = p - des[cm.DES_PX:cm.DES_PX + 2]
        self.track_last = np.sqrt((dev * dev).sum(-1)).max(-1)
        self.sync_max = np.maximum(self.sync_max, sync)
        sq = (tau * tau).sum(axis=(1, 2))
        self.tau_peak = np.maximum(self.tau_peak, np.abs(tau).max(axis=(1, 2)))
        self.tau_sq += sq
        self.count += tau.shape[1] * tau.shape[2]
        if dt > 0:
            self.effort += p.dtype.type(dt) * sq


def simulate(wl, trace=False):
    """Runs W(B) described by `wl` (common.workload); returns metric arrays (B,), q_final
    (B, N, 2), status (B,) and, with `trace`, q at every sample (S, B, N, 2)."""
    dtype = wl["dtype"]
    f = dtype.type
    table = cm.desired_table(np, cm.stage_times(dtype))  # (1 + 3 steps, 8), shared
    q = wl["q0"].copy()
    qd = wl["qd0"].copy()
    h = f(cm.DT)
    half, sixth, third = f(0.5), f(1.0 / 6.0), f(1.0 / 3.0)
    met = _Metrics(wl["batch"], dtype)
    acc = _accelerations(wl, q, qd, table[0])
    met.sample(0.0, q, qd, acc, table[0])
    traj = [q.copy()] if trace else None
    for k in range(cm.STEPS):
        row = 1 + 3 * k
        # Stage 1 is the sample's; then t_k + h/2, t_k + h/2, t_k + h.
        q2, v2 = q + (qd * half) * h, qd + (acc * half) * h
        a2 = _accelerations(wl, q2, v2, table[row])
        q3, v3 = q + (v2 * half) * h, qd + (a2 * half) * h
        a3 = _accelerations(wl, q3, v3, table[row])
        q4, v4 = q + v3 * h, qd + a3 * h
        a4 = _accelerations(wl, q4, v4, table[row + 1])
        q = q + (qd * sixth + v2 * third + v3 * third + v4 * sixth) * h
        qd = qd + (acc * sixth + a2 * third + a3 * third + a4 * sixth) * h
        acc = _accelerations(wl, q, qd, table[row + 2])
        met.sample(cm.DT, q, qd, acc, table[row + 2])
        if trace:
            traj.append(q.copy())
    ok = np.isfinite(q).all(axis=(1, 2)) & np.isfinite(qd).all(axis=(1, 2))
    ok &= (np.abs(qd) <= cm.SPEED_LIMIT).all(axis=(1, 2))
    out = {
        "sync_err_max": met.sync_max,
        "track_err_final": met.track_last,
        "tau_peak": met.tau_peak,
        "tau_rms": np.sqrt(met.tau_sq / f(met.count)),
        "effort": met.effort,
        "q_final": q,
        "status": np.where(met.singular, "singular", np.where(ok, "ok", "diverged")),
    }
    if trace:
        out["q_trace"] = np.stack(traj)
    return out


def prepare(wl, trace=False):
    """Nothing to compile; returns a callable that runs W(B) for `wl`."""
    return lambda: simulate(wl, trace)


def table_seconds(dtype, repeats=20):
    """Best wall time (s) of building the desired table alone, as `simulate` does inside each
    run: its share of a timed run."""
    import time

    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        cm.desired_table(np, cm.stage_times(dtype))
        best = min(best, time.perf_counter() - t0)
    return best
