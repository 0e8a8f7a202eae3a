"""Numba peer: W(B) with @njit(parallel=True, fastmath=False) and prange over networks.

Each network is integrated to the end by one task, in scalar code (its own transcription of
MODEL.md, independent of common.robot_dynamics); scratch arrays are allocated once per network,
nothing inside the step loop. Like syncsweep's CPU engine, every network evaluates the desired
trajectory itself at each stage.

The f32 variant is the same source compiled with every constant a float32 (Numba, unlike NumPy 2,
types a Python float literal as float64 and would silently promote f32 arithmetic to f64), so
`make_simulator(np.float32)` really computes in single precision throughout.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

import common as cm

_CACHE: dict = {}


def make_simulator(dtype):
    dtype = np.dtype(dtype)
    if dtype in _CACHE:
        return _CACHE[dtype]
    f = dtype.type
    # Every constant in the kernel's dtype.
    ZERO, HALF, ONE, TWO, FOUR = f(0.0), f(0.5), f(1.0), f(2.0), f(4.0)
    m1, m2, m3, m4 = f(cm.M1), f(cm.M2), f(cm.M3), f(cm.M4)
    l1, l2, l3, l4, l5 = f(cm.L1), f(cm.L2), f(cm.L3), f(cm.L4), f(cm.L5)
    lc1, lc2, lc3, lc4 = f(cm.LC1), f(cm.LC2), f(cm.LC3), f(cm.LC4)
    j1, j2, j3, j4 = f(cm.I1), f(cm.I2), f(cm.I3), f(cm.I4)
    grav = f(cm.GRAV)
    cx, cy, rad, tfin = f(cm.CENTER_X), f(cm.CENTER_Y), f(cm.RADIUS), f(cm.T_FINAL)
    two_pi = f(2.0 * math.pi)
    c10, c15, c6, c30, c60, c180, c120 = f(10), f(15), f(6), f(30), f(60), f(180), f(120)
    kp, kd = f(cm.KP), f(cm.KD)
    h = f(cm.DT)
    dt64 = cm.DT
    duration = f(cm.DURATION)
    steps = cm.STEPS
    n = cm.N_ROBOTS
    sixth, third = f(1.0 / 6.0), f(1.0 / 3.0)
    speed_limit = f(1e3)

    count = f(2 * n * (steps + 1))  # torque samples per network
    opts = dict(fastmath=False, cache=False)

    if dtype == np.float32:

        @nb.njit(inline="always", **opts)
        def to_dtype(x):
            return np.float32(x)

    else:

        @nb.njit(inline="always", **opts)
        def to_dtype(x):
            return x

    @nb.njit(inline="always", **opts)
    def half_angle_root(a, b, c, sigma):
        s = sigma * math.sqrt(b * b - FOUR * a * c)
        if -b * sigma > ZERO:
            z = (-b + s) / (TWO * a)
        else:
            z = TWO * c / (-b - s)
        return TWO * math.atan(z)

    @nb.njit(inline="always", **opts)
    def arm_rates(base_x, l, q, px, py, pdx, pdy, pddx, pddy):
        s = math.sin(q)
        c = math.cos(q)
        u = px - base_x - l * c
        v = py - l * s
        den = l * (u * s - v * c)
        qd = -(u * pdx + v * pdy) / den
        ud = pdx + l * s * qd
        vd = pdy - l * c * qd
        qdd = -(ud * ud + vd * vd + u * pddx + v * pddy + l * qd * qd * (u * c + v * s)) / den
        return qd, qdd

    @nb.njit(**opts)
    def desired(t, out):
        """out = [px, py, q1, q2, q1d, q2d, q1dd, q2dd] at time t."""
        tau = t / tfin
        if tau >= ONE:
            th, thd, thdd = two_pi, ZERO, ZERO
        else:
            if tau < ZERO:
                tau = ZERO
            t2 = tau * tau
            t3 = t2 * tau
            th = two_pi * (c10 * t3 - c15 * t3 * tau + c6 * t3 * t2)
            thd = two_pi * (c30 * t2 - c60 * t3 + c30 * t2 * t2) / tfin
            thdd = two_pi * (c60 * tau - c180 * t2 + c120 * t3) / (tfin * tfin)
        s = math.sin(th)
        c = math.cos(th)
        px = cx + rad * c
        py = cy + rad * s
        pdx = -rad * s * thd
        pdy = rad * c * thd
        pddx = -rad * c * thd * thd - rad * s * thdd
        pddy = -rad * s * thd * thd + rad * c * thdd
        r2 = px * px + py * py
        a1 = r2 + l1 * l1 - l3 * l3 + TWO * px * l1
        b1 = -FOUR * py * l1
        k1 = r2 + l1 * l1 - l3 * l3 - TWO * px * l1
        base2 = r2 + l2 * l2 - l4 * l4 + l5 * l5 - TWO * px * l5
        a2 = base2 - TWO * l2 * (l5 - px)
        b2 = -FOUR * py * l2
        k2 = base2 + TWO * l2 * (l5 - px)
        q1 = half_angle_root(a1, b1, k1, ONE)
        q2 = half_angle_root(a2, b2, k2, -ONE)
        q1d, q1dd = arm_rates(ZERO, l1, q1, px, py, pdx, pdy, pddx, pddy)
        q2d, q2dd = arm_rates(l5, l2, q2, px, py, pdx, pdy, pddx, pddy)
        out[0] = px
        out[1] = py
        out[2] = q1
        out[3] = q2
        out[4] = q1d
        out[5] = q2d
        out[6] = q1dd
        out[7] = q2dd

    @nb.njit(**opts)
    def dynamics(q1, q2, qd1, qd2, o):
        """o = [D11, D12, D22, C11, C12, C21, C22, G1, G2, px, py]."""
        s1 = math.sin(q1)
        c1 = math.cos(q1)
        s2 = math.sin(q2)
        c2 = math.cos(q2)
        bx = l1 * c1
        by = l1 * s1
        dx = l5 + l2 * c2
        dy = l2 * s2
        bdx = dx - bx
        bdy = dy - by
        dist2 = bdx * bdx + bdy * bdy
        dist = math.sqrt(dist2)
        a = (l3 * l3 - l4 * l4 + dist2) / (TWO * dist)
        hh = math.sqrt(l3 * l3 - a * a)
        ux = bdx / dist
        uy = bdy / dist
        px = bx + ux * a - uy * hh
        py = by + uy * a + ux * hh
        th3 = math.atan2(py - by, px - bx)
        th4 = math.atan2(py - dy, px - dx)
        s3 = math.sin(th3)
        c3 = math.cos(th3)
        s4 = math.sin(th4)
        c4 = math.cos(th4)
        # Phi_a, Phi_p and rho_p = -Phi_p^-1 Phi_a.
        a11 = -l1 * s1 - l3 * s3
        a12 = l2 * s2 + l4 * s4
        a21 = l1 * c1 + l3 * c3
        a22 = -l2 * c2 - l4 * c4
        p11 = -l3 * s3
        p12 = l4 * s4
        p21 = l3 * c3
        p22 = -l4 * c4
        det = p11 * p22 - p12 * p21
        i11 = p22 / det
        i12 = -p12 / det
        i21 = -p21 / det
        i22 = p11 / det
        r11 = -(i11 * a11 + i12 * a21)
        r12 = -(i11 * a12 + i12 * a22)
        r21 = -(i21 * a11 + i22 * a21)
        r22 = -(i21 * a12 + i22 * a22)
        w3 = r11 * qd1 + r12 * qd2  # passive rates q3_dot, q4_dot
        w4 = r21 * qd1 + r22 * qd2
        t3d = qd1 + w3
        t4d = qd2 + w4
        # rho_p_dot = -Phi_p^-1 (Phi_a_dot + Phi_p_dot rho_p).
        x11 = (-l1 * c1 * qd1 - l3 * c3 * t3d) + (-l3 * c3 * t3d) * r11 + (l4 * c4 * t4d) * r21
        x12 = (l2 * c2 * qd2 + l4 * c4 * t4d) + (-l3 * c3 * t3d) * r12 + (l4 * c4 * t4d) * r22
        x21 = (-l1 * s1 * qd1 - l3 * s3 * t3d) + (-l3 * s3 * t3d) * r11 + (l4 * s4 * t4d) * r21
        x22 = (l2 * s2 * qd2 + l4 * s4 * t4d) + (-l3 * s3 * t3d) * r12 + (l4 * s4 * t4d) * r22
        e11 = -(i11 * x11 + i12 * x21)
        e12 = -(i11 * x12 + i12 * x22)
        e21 = -(i21 * x11 + i22 * x21)
        e22 = -(i21 * x12 + i22 * x22)
        # Free system D', C', G' (eqs. 27-29), q3, q4 relative.
        c3r = math.cos(th3 - q1)
        s3r = math.sin(th3 - q1)
        c4r = math.cos(th4 - q2)
        s4r = math.sin(th4 - q2)
        d11 = m1 * lc1 * lc1 + m3 * (l1 * l1 + lc3 * lc3 + TWO * l1 * lc3 * c3r) + j1 + j3
        d13 = m3 * (lc3 * lc3 + l1 * lc3 * c3r) + j3
        d22 = m2 * lc2 * lc2 + m4 * (l2 * l2 + lc4 * lc4 + TWO * l2 * lc4 * c4r) + j2 + j4
        d24 = m4 * (lc4 * lc4 + l2 * lc4 * c4r) + j4
        d33 = m3 * lc3 * lc3 + j3
        d44 = m4 * lc4 * lc4 + j4
        h1 = -m3 * l1 * lc3 * s3r
        h2 = -m4 * l2 * lc4 * s4r
        # Reduced D = rho^T D' rho.
        o[0] = d11 + TWO * d13 * r11 + d33 * r11 * r11 + d44 * r21 * r21
        o[1] = d13 * r12 + d24 * r21 + d33 * r11 * r12 + d44 * r21 * r22
        o[2] = d22 + TWO * d24 * r22 + d33 * r12 * r12 + d44 * r22 * r22
        # Reduced C = rho^T C' rho + rho^T D' rho_dot.
        cap1 = h1 * t3d
        cap2 = h2 * t4d
        cpa1 = -h1 * qd1
        cpa2 = -h2 * qd2
        o[3] = h1 * w3 + cap1 * r11 + r11 * cpa1 + d13 * e11 + r11 * d33 * e11 + r21 * d44 * e21
        o[4] = cap1 * r12 + r21 * cpa2 + d13 * e12 + r11 * d33 * e12 + r21 * d44 * e22
        o[5] = cap2 * r21 + r12 * cpa1 + d24 * e21 + r12 * d33 * e11 + r22 * d44 * e21
        o[6] = h2 * w4 + cap2 * r22 + r22 * cpa2 + d24 * e22 + r12 * d33 * e12 + r22 * d44 * e22
        # Reduced G = rho^T G'.
        gf1 = grav * ((m1 * lc1 + m3 * l1) * c1 + m3 * lc3 * c3)
        gf2 = grav * ((m2 * lc2 + m4 * l2) * c2 + m4 * lc4 * c4)
        gf3 = grav * m3 * lc3 * c3
        gf4 = grav * m4 * lc4 * c4
        o[7] = gf1 + r11 * gf3 + r21 * gf4
        o[8] = gf2 + r12 * gf3 + r22 * gf4
        o[9] = px
        o[10] = py

    @nb.njit(**opts)
    def rhs(t, m, m_inv, q, qd, des, dyn, e_ddot, acc, tau, p):
        """Closed loop of one network: acc (N, 2); tau, p (N, 2) filled too; des = desired(t)."""
        desired(t, des)
        for i in range(n):
            for k in range(2):
                e = -des[2 + k]
                ed = -des[4 + k]
                for j in range(n):
                    e += m[i, j] * q[j, k]
                    ed += m[i, j] * qd[j, k]
                e_ddot[i, k] = -kp * e - kd * ed
        for i in range(n):
            for k in range(2):
                s = ZERO
                for j in range(n):
                    s += m_inv[i, j] * (e_ddot[j, k] + des[6 + k])
                acc[i, k] = s
        for i in range(n):
            o = dyn[i]
            dynamics(q[i, 0], q[i, 1], qd[i, 0], qd[i, 1], o)
            tau[i, 0] = o[0] * acc[i, 0] + o[1] * acc[i, 1] + o[3] * qd[i, 0] + o[4] * qd[i, 1] + o[7]
            tau[i, 1] = o[1] * acc[i, 0] + o[2] * acc[i, 1] + o[5] * qd[i, 0] + o[6] * qd[i, 1] + o[8]
            p[i, 0] = o[9]
            p[i, 1] = o[10]

    @nb.njit(**opts)
    def sample(dt, p, des, tau, acc_m):
        """acc_m = [sync_max, track_last, tau_peak, tau_sq, effort]."""
        sync = ZERO
        for i in range(n):
            for j in range(i + 1, n):
                dx = p[i, 0] - p[j, 0]
                dy = p[i, 1] - p[j, 1]
                d = math.sqrt(dx * dx + dy * dy)
                if d > sync:
                    sync = d
        track = ZERO
        sq = ZERO
        peak = acc_m[2]
        for i in range(n):
            dx = p[i, 0] - des[0]
            dy = p[i, 1] - des[1]
            d = math.sqrt(dx * dx + dy * dy)
            if d > track:
                track = d
            sq += tau[i, 0] * tau[i, 0] + tau[i, 1] * tau[i, 1]
            peak = max(peak, abs(tau[i, 0]), abs(tau[i, 1]))
        if sync > acc_m[0]:
            acc_m[0] = sync
        acc_m[1] = track
        acc_m[2] = peak
        acc_m[3] += sq
        acc_m[4] += dt * sq

    @nb.njit(parallel=True, **opts)
    def simulate(m_all, m_inv_all, q0, qd0, metrics, q_final, status, q_trace):
        batch = q0.shape[0]
        do_trace = q_trace.shape[0] > 0
        for b in nb.prange(batch):
            m = m_all[b]
            m_inv = m_inv_all[b]
            q = q0[b].copy()
            qd = qd0[b].copy()
            des = np.empty(8, dtype=q0.dtype)
            dyn = np.empty((n, 11), dtype=q0.dtype)
            e_ddot = np.empty((n, 2), dtype=q0.dtype)
            tau = np.empty((n, 2), dtype=q0.dtype)
            p = np.empty((n, 2), dtype=q0.dtype)
            kq = np.empty((4, n, 2), dtype=q0.dtype)
            kv = np.empty((4, n, 2), dtype=q0.dtype)
            qs = np.empty((n, 2), dtype=q0.dtype)
            qds = np.empty((n, 2), dtype=q0.dtype)
            acc_m = np.zeros(5, dtype=q0.dtype)
            t = ZERO
            rhs(t, m, m_inv, q, qd, des, dyn, e_ddot, kv[0], tau, p)
            sample(ZERO, p, des, tau, acc_m)
            if do_trace:
                q_trace[0, b] = q
            ok = True
            for k in range(steps):
                kq[0] = qd
                # Stages 2..4 of RK4 (a = 1/2, 1/2, 1 on the sub-diagonal), at t + c h.
                for s in range(1, 4):
                    a = HALF if s < 3 else ONE
                    for i in range(n):
                        for c in range(2):
                            qs[i, c] = q[i, c] + (a * kq[s - 1, i, c]) * h
                            qds[i, c] = qd[i, c] + (a * kv[s - 1, i, c]) * h
                    rhs(t + a * h, m, m_inv, qs, qds, des, dyn, e_ddot, kv[s], tau, p)
                    kq[s] = qds
                for i in range(n):
                    for c in range(2):
                        q[i, c] = q[i, c] + (sixth * kq[0, i, c] + third * kq[1, i, c]
                                             + third * kq[2, i, c] + sixth * kq[3, i, c]) * h
                        qd[i, c] = qd[i, c] + (sixth * kv[0, i, c] + third * kv[1, i, c]
                                               + third * kv[2, i, c] + sixth * kv[3, i, c]) * h
                        if not (abs(qd[i, c]) <= speed_limit):
                            ok = False
                if k + 1 == steps:
                    t = duration
                else:
                    t = to_dtype((k + 1) * dt64)  # from the step index, as syncsweep
                rhs(t, m, m_inv, q, qd, des, dyn, e_ddot, kv[0], tau, p)
                sample(h, p, des, tau, acc_m)
                if do_trace:
                    q_trace[k + 1, b] = q
                if not ok:
                    break
            metrics[b, 0] = acc_m[0]
            metrics[b, 1] = acc_m[1]
            metrics[b, 2] = acc_m[2]
            metrics[b, 3] = math.sqrt(acc_m[3] / count)
            metrics[b, 4] = acc_m[4]
            q_final[b] = q
            status[b] = 0 if ok else 1

    _CACHE[dtype] = simulate
    return simulate


def simulate(wl, trace=False):
    """Runs W(B) described by `wl` (common.workload); same outputs as model_numpy.simulate."""
    dtype = wl["dtype"]
    batch = wl["batch"]
    kernel = make_simulator(dtype)
    metrics = np.zeros((batch, 5), dtype)
    q_final = np.zeros((batch, cm.N_ROBOTS, 2), dtype)
    status = np.zeros(batch, np.int64)
    shape = (cm.SAMPLES, batch, cm.N_ROBOTS, 2) if trace else (0, batch, cm.N_ROBOTS, 2)
    q_trace = np.zeros(shape, dtype)
    kernel(wl["m"], wl["m_inv"], wl["q0"], wl["qd0"], metrics, q_final, status, q_trace)
    out = {name: metrics[:, i] for i, name in enumerate(cm.METRICS)}
    out["q_final"] = q_final
    out["status"] = np.where(status == 0, "ok", "diverged")
    if trace:
        out["q_trace"] = q_trace
    return out


def prepare(wl, trace=False):
    """Compiles the kernel for `wl`'s dtype (on a 2-network batch); returns a callable that
    runs W(B) for `wl`. Numba specialises on dtypes and ranks, not on shapes."""
    import common as _cm

    simulate(_cm.workload(2, wl["dtype"]), trace=trace)
    return lambda: simulate(wl, trace)
