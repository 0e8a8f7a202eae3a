"""NumPy peer: W(B) vectorised over the batch.

State arrays have shape (B, N, 2) (network, robot, joint); every robot's dynamics are computed
elementwise on (B, N) arrays, the coupled solve q_ddot = M^-1 (e_ddot + q_des_ddot) is one
batched matmul with M^-1 of shape (B, N, N). The only Python loop is the one over the 400 steps
(and RK4's stages inside it). The desired trajectory depends on t only, so it is evaluated once
per stage time for the whole batch. dtype: float64 or float32 throughout.
"""

from __future__ import annotations

import numpy as np

import common as cm

RK4_A = ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0))
RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)
RK4_C = (0.0, 0.5, 0.5, 1.0)


def _rhs(wl, t, q, qd):
    """The closed loop at time t: q_ddot, tau (B, N, 2) and P (B, N, 2), P_des (2,)."""
    dtype = q.dtype
    (pdx, pdy), (qd1, qd2), (qdd1, qdd2), (qddd1, qddd2) = cm.desired(np, np.asarray(t, dtype))
    q_des = np.stack([qd1, qd2]).astype(dtype)
    q_des_dot = np.stack([qdd1, qdd2]).astype(dtype)
    q_des_ddot = np.stack([qddd1, qddd2]).astype(dtype)
    m, m_inv = wl["m"], wl["m_inv"]
    e = m @ q - q_des
    e_dot = m @ qd - q_des_dot
    e_ddot = -cm.KP * e - cm.KD * e_dot
    q_ddot = m_inv @ (e_ddot + q_des_ddot)
    (d11, d12, d22), (c11, c12, c21, c22), (g1, g2), (px, py) = cm.robot_dynamics(
        np, q[..., 0], q[..., 1], qd[..., 0], qd[..., 1]
    )
    a1, a2 = q_ddot[..., 0], q_ddot[..., 1]
    v1, v2 = qd[..., 0], qd[..., 1]
    tau = np.stack(
        [d11 * a1 + d12 * a2 + c11 * v1 + c12 * v2 + g1, d12 * a1 + d22 * a2 + c21 * v1 + c22 * v2 + g2],
        axis=-1,
    )
    p = np.stack([px, py], axis=-1)
    p_des = np.stack([pdx, pdy]).astype(dtype)
    return q_ddot, tau, p, p_des


class _Metrics:
    def __init__(self, batch, dtype):
        self.sync_max = np.zeros(batch, dtype)
        self.track_last = np.zeros(batch, dtype)
        self.tau_peak = np.zeros(batch, dtype)
        self.tau_sq = np.zeros(batch, dtype)
        self.effort = np.zeros(batch, dtype)
        self.count = 0
        pairs = [(i, j) for i in range(cm.N_ROBOTS) for j in range(i + 1, cm.N_ROBOTS)]
        self.pi = np.array([i for i, _ in pairs])
        self.pj = np.array([j for _, j in pairs])

    def sample(self, dt, p, p_des, tau):
        diff = p[:, self.pi, :] - p[:, self.pj, :]
        sync = np.sqrt((diff * diff).sum(-1)).max(-1)
        dev = p - p_des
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
    q = wl["q0"].copy()
    qd = wl["qd0"].copy()
    h = dtype.type(cm.DT)
    t = 0.0
    met = _Metrics(wl["batch"], dtype)
    q_ddot, tau, p, p_des = _rhs(wl, t, q, qd)
    met.sample(0.0, p, p_des, tau)
    traj = [q.copy()] if trace else None
    for k in range(cm.STEPS):
        kq = [qd]
        kv = [q_ddot]
        for s in range(1, 4):
            dq = sum(a * kq[j] for j, a in enumerate(RK4_A[s]) if a != 0.0)
            dv = sum(a * kv[j] for j, a in enumerate(RK4_A[s]) if a != 0.0)
            qs = q + dq * h
            qds = qd + dv * h
            acc, _, _, _ = _rhs(wl, t + RK4_C[s] * cm.DT, qs, qds)
            kq.append(qds)
            kv.append(acc)
        q = q + sum(b * kq[s] for s, b in enumerate(RK4_B)) * h
        qd = qd + sum(b * kv[s] for s, b in enumerate(RK4_B)) * h
        t = cm.DURATION if k + 1 == cm.STEPS else (k + 1) * cm.DT
        q_ddot, tau, p, p_des = _rhs(wl, t, q, qd)
        met.sample(cm.DT, p, p_des, tau)
        if trace:
            traj.append(q.copy())
    ok = np.isfinite(q).all(axis=(1, 2)) & np.isfinite(qd).all(axis=(1, 2))
    ok &= (np.abs(qd) <= 1e3).all(axis=(1, 2))
    out = {
        "sync_err_max": met.sync_max,
        "track_err_final": met.track_last,
        "tau_peak": met.tau_peak,
        "tau_rms": np.sqrt(met.tau_sq / dtype.type(met.count)),
        "effort": met.effort,
        "q_final": q,
        "status": np.where(ok, "ok", "diverged"),
    }
    if trace:
        out["q_trace"] = np.stack(traj)
    return out


def prepare(wl, trace=False):
    """Nothing to compile; returns a callable that runs W(B) for `wl`."""
    return lambda: simulate(wl, trace)
