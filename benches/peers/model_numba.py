"""Numba peer, lean: W(B) with @njit(parallel=True, fastmath=False) and prange over networks.

What it computes, and what it skips because the control law allows it (README.md, "The lean
algorithm"):

* The desired trajectory depends on t only. It is computed once per batch, serially, into a
  table with a row per time the integrator evaluates (t = 0, then per step t_k + h/2, t_k + h
  and t_{k+1}); every network reads the same rows. The table is part of every timed run.
* Under computed torque with the exact model and no disturbance, the closed loop's
  accelerations need no robot dynamics: e = M q - q_des, e_dot = M q_dot - q_des_dot,
  e_ddot = -Kp e - Kd e_dot, q_ddot = M^-1 (e_ddot + q_des_ddot) is linear algebra on the state.
  RK4's inner stages are exactly that (no sin/cos, no kinematics).
* The robot dynamics (forward kinematics, D, C, G) run once per metric sample (t = 0 and after
  every step), for tau_i = D_i q_ddot_i + C_i q_dot_i + G_i and the end-effector positions; the
  sample's q_ddot is also RK4's first stage of the next step (as in syncsweep), so a step costs
  the sample plus three linear-algebra stages.
* Kp, Kd, M and M^-1 are per-network runtime arrays (nothing about the gains or the coupling
  is folded in at compile time).

Each network is integrated to the end by one task, in scalar code (its own transcription of
MODEL.md, independent of common.py's); its scratch is allocated once, before its step loop.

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

STATUS = np.array(["ok", "diverged", "singular"])
OK, DIVERGED, SINGULAR = 0, 1, 2


def make_simulator(dtype):
    """(table_kernel, simulate_kernel) compiled for `dtype`."""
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
    h = f(cm.DT)
    dt64 = cm.DT
    duration = f(cm.DURATION)
    steps = cm.STEPS
    n = cm.N_ROBOTS
    sixth, third = f(1.0 / 6.0), f(1.0 / 3.0)
    speed_limit = f(cm.SPEED_LIMIT)
    singular_tol = f(cm.SINGULAR_TOL)
    # Robot constants that only depend on Table I (the robot is not swept in W(B)).
    d33 = m3 * lc3 * lc3 + j3
    d44 = m4 * lc4 * lc4 + j4
    inv_l3, inv_l4 = ONE / l3, ONE / l4
    opts = dict(fastmath=False, cache=False)

    if dtype == np.float32:

        @nb.njit(inline="always", **opts)
        def to_dtype(x):
            return np.float32(x)

    else:

        @nb.njit(inline="always", **opts)
        def to_dtype(x):
            return x

    # ---------------------------------------------------------------------------------------
    # The desired trajectory (MODEL.md 2): once per batch.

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
    def desired_table(table):
        """table (1 + 3 steps, 8): row 0 at t = 0; step k's rows 1 + 3k, 2 + 3k, 3 + 3k at
        t_k + h/2 (RK4 stages 2 and 3), t_k + h (stage 4) and t_{k+1} (the sample, which is
        stage 1 of step k + 1). Times formed as syncsweep forms them: t_k from the step index."""
        desired(ZERO, table[0])
        for k in range(steps):
            t_k = to_dtype(k * dt64)
            t_end = duration if k + 1 == steps else to_dtype((k + 1) * dt64)
            desired(t_k + HALF * h, table[1 + 3 * k])
            desired(t_k + h, table[2 + 3 * k])
            desired(t_end, table[3 + 3 * k])

    # ---------------------------------------------------------------------------------------
    # The closed loop's accelerations: linear algebra only.

    @nb.njit(inline="always", **opts)
    def accelerations(m, m_inv, kp, kd, q, qd, des, e_ddot, acc):
        """acc = M^-1 (e_ddot + q_des_ddot), e_ddot = -Kp (M q - q_des) - Kd (M q_dot - q_des_dot)
        (MODEL.md 4, computed torque, exact model); des is a row of the desired table."""
        for i in range(n):
            for c in range(2):
                e = -des[2 + c]
                ed = -des[4 + c]
                for j in range(n):
                    e += q[j, c] * m[i, j]
                    ed += qd[j, c] * m[i, j]
                e_ddot[i, c] = -(kp * e + kd * ed)
        for i in range(n):
            for c in range(2):
                s = ZERO
                for j in range(n):
                    s += (e_ddot[j, c] + des[6 + c]) * m_inv[i, j]
                acc[i, c] = s

    # ---------------------------------------------------------------------------------------
    # One robot at a metric sample: forward kinematics, reduced D, C, G, the applied torque.

    @nb.njit(inline="always", **opts)
    def robot_sample(q1, q2, qd1, qd2, qdd1, qdd2):
        """(tau1, tau2, px, py, sin(theta3 - theta4)) of one robot (MODEL.md 1, 4)."""
        s1 = math.sin(q1)
        c1 = math.cos(q1)
        s2 = math.sin(q2)
        c2 = math.cos(q2)
        # P by circle intersection, left of B -> D.
        bx = l1 * c1
        by = l1 * s1
        dx = l5 + l2 * c2
        dy = l2 * s2
        bdx = dx - bx
        bdy = dy - by
        dist2 = bdx * bdx + bdy * bdy
        dist = math.sqrt(dist2)
        a = (l3 * l3 - l4 * l4 + dist2) / (TWO * dist)
        hh2 = l3 * l3 - a * a
        if not (hh2 >= ZERO):  # the loop cannot close: report it as singular
            nan = ZERO / ZERO
            return nan, nan, nan, nan, nan
        hh = math.sqrt(hh2)
        ux = bdx / dist
        uy = bdy / dist
        px = bx + ux * a - uy * hh
        py = by + uy * a + ux * hh
        # The distal links' directions theta3, theta4 enter only through these unit vectors.
        c3 = (px - bx) * inv_l3
        s3 = (py - by) * inv_l3
        c4 = (px - dx) * inv_l4
        s4 = (py - dy) * inv_l4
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
        # Free system D', C', G' (eqs. 27-29); q3 = theta3 - q1, q4 = theta4 - q2 relative.
        c3r = c3 * c1 + s3 * s1
        s3r = s3 * c1 - c3 * s1
        c4r = c4 * c2 + s4 * s2
        s4r = s4 * c2 - c4 * s2
        d11 = m1 * lc1 * lc1 + m3 * (l1 * l1 + lc3 * lc3 + TWO * l1 * lc3 * c3r) + j1 + j3
        d13 = m3 * (lc3 * lc3 + l1 * lc3 * c3r) + j3
        d22 = m2 * lc2 * lc2 + m4 * (l2 * l2 + lc4 * lc4 + TWO * l2 * lc4 * c4r) + j2 + j4
        d24 = m4 * (lc4 * lc4 + l2 * lc4 * c4r) + j4
        h1 = -m3 * l1 * lc3 * s3r
        h2 = -m4 * l2 * lc4 * s4r
        # Reduced D = rho^T D' rho.
        dd11 = d11 + TWO * d13 * r11 + d33 * r11 * r11 + d44 * r21 * r21
        dd12 = d13 * r12 + d24 * r21 + d33 * r11 * r12 + d44 * r21 * r22
        dd22 = d22 + TWO * d24 * r22 + d33 * r12 * r12 + d44 * r22 * r22
        # Reduced C = rho^T C' rho + rho^T D' rho_dot.
        cap1 = h1 * t3d
        cap2 = h2 * t4d
        cpa1 = -h1 * qd1
        cpa2 = -h2 * qd2
        cc11 = h1 * w3 + cap1 * r11 + r11 * cpa1 + d13 * e11 + r11 * d33 * e11 + r21 * d44 * e21
        cc12 = cap1 * r12 + r21 * cpa2 + d13 * e12 + r11 * d33 * e12 + r21 * d44 * e22
        cc21 = cap2 * r21 + r12 * cpa1 + d24 * e21 + r12 * d33 * e11 + r22 * d44 * e21
        cc22 = h2 * w4 + cap2 * r22 + r22 * cpa2 + d24 * e22 + r12 * d33 * e12 + r22 * d44 * e22
        # Reduced G = rho^T G'.
        gf3 = grav * m3 * lc3 * c3
        gf4 = grav * m4 * lc4 * c4
        g1 = grav * ((m1 * lc1 + m3 * l1) * c1) + gf3 + r11 * gf3 + r21 * gf4
        g2 = grav * ((m2 * lc2 + m4 * l2) * c2) + gf4 + r12 * gf3 + r22 * gf4
        tau1 = dd11 * qdd1 + dd12 * qdd2 + cc11 * qd1 + cc12 * qd2 + g1
        tau2 = dd12 * qdd1 + dd22 * qdd2 + cc21 * qd1 + cc22 * qd2 + g2
        return tau1, tau2, px, py, s3 * c4 - c3 * s4

    @nb.njit(inline="always", **opts)
    def sample(dt, q, qd, acc, des, p, acc_m):
        """The metric sample (MODEL.md 7) into acc_m = [sync_max, track_last, tau_peak, tau_sq,
        effort]; False where a robot is at a parallel singularity or cannot be assembled."""
        track = ZERO
        sq = ZERO
        peak = acc_m[2]
        ok = True
        for i in range(n):
            tau1, tau2, px, py, sing = robot_sample(
                q[i, 0], q[i, 1], qd[i, 0], qd[i, 1], acc[i, 0], acc[i, 1]
            )
            if not (abs(sing) >= singular_tol):
                ok = False
            p[i, 0] = px
            p[i, 1] = py
            ex = px - des[0]
            ey = py - des[1]
            d = math.sqrt(ex * ex + ey * ey)
            if d > track:
                track = d
            sq += tau1 * tau1 + tau2 * tau2
            peak = max(peak, abs(tau1), abs(tau2))
        sync = ZERO
        for i in range(n):
            for j in range(i + 1, n):
                ex = p[i, 0] - p[j, 0]
                ey = p[i, 1] - p[j, 1]
                d = math.sqrt(ex * ex + ey * ey)
                if d > sync:
                    sync = d
        if sync > acc_m[0]:
            acc_m[0] = sync
        acc_m[1] = track
        acc_m[2] = peak
        acc_m[3] += sq
        acc_m[4] += dt * sq
        return ok

    # ---------------------------------------------------------------------------------------
    # The batch: one prange task per network.

    @nb.njit(parallel=True, **opts)
    def simulate(table, m_all, m_inv_all, kp_all, kd_all, q0, qd0, metrics, q_final, status,
                 q_trace):
        batch = q0.shape[0]
        do_trace = q_trace.shape[0] > 0
        for b in nb.prange(batch):
            m = m_all[b]
            m_inv = m_inv_all[b]
            kp = kp_all[b]
            kd = kd_all[b]
            # Scratch, once per network.
            q = q0[b].copy()
            qd = qd0[b].copy()
            acc = np.empty((n, 2), dtype=q0.dtype)  # q_ddot at the sample = RK4 stage 1
            qs = np.empty((n, 2), dtype=q0.dtype)  # stage state
            vs = np.empty((n, 2), dtype=q0.dtype)
            accs = np.empty((n, 2), dtype=q0.dtype)  # stage acceleration
            sum_v = np.empty((n, 2), dtype=q0.dtype)  # sum_s b_s k_s of q and of q_dot
            sum_a = np.empty((n, 2), dtype=q0.dtype)
            e_ddot = np.empty((n, 2), dtype=q0.dtype)
            p = np.empty((n, 2), dtype=q0.dtype)
            acc_m = np.zeros(5, dtype=q0.dtype)

            accelerations(m, m_inv, kp, kd, q, qd, table[0], e_ddot, acc)
            st = OK if sample(ZERO, q, qd, acc, table[0], p, acc_m) else SINGULAR
            samples = 1
            if do_trace:
                q_trace[0, b] = q
            for k in range(steps):
                if st != OK:
                    break
                row = 1 + 3 * k
                # Stage 1 is the sample's; stages 2, 3, 4 at t_k + h/2, t_k + h/2, t_k + h
                # (RK4's a = 1/2, 1/2, 1 on the sub-diagonal, b = 1/6, 1/3, 1/3, 1/6).
                for i in range(n):
                    for c in range(2):
                        vs[i, c] = qd[i, c]
                        accs[i, c] = acc[i, c]
                        sum_v[i, c] = qd[i, c] * sixth
                        sum_a[i, c] = acc[i, c] * sixth
                for s in range(1, 4):
                    a = HALF if s < 3 else ONE
                    w = third if s < 3 else sixth
                    for i in range(n):
                        for c in range(2):
                            qs[i, c] = q[i, c] + (vs[i, c] * a) * h
                            vs[i, c] = qd[i, c] + (accs[i, c] * a) * h
                    des = table[row] if s < 3 else table[row + 1]
                    accelerations(m, m_inv, kp, kd, qs, vs, des, e_ddot, accs)
                    for i in range(n):
                        for c in range(2):
                            sum_v[i, c] += vs[i, c] * w
                            sum_a[i, c] += accs[i, c] * w
                for i in range(n):
                    for c in range(2):
                        q[i, c] = q[i, c] + sum_v[i, c] * h
                        qd[i, c] = qd[i, c] + sum_a[i, c] * h
                        if not (abs(qd[i, c]) <= speed_limit):  # also catches NaN
                            st = DIVERGED
                if st != OK:
                    break
                # The sample at t_{k+1}: its q_ddot is stage 1 of the next step.
                accelerations(m, m_inv, kp, kd, q, qd, table[row + 2], e_ddot, acc)
                if not sample(h, q, qd, acc, table[row + 2], p, acc_m):
                    st = SINGULAR
                samples += 1
                if do_trace:
                    q_trace[k + 1, b] = q
            metrics[b, 0] = acc_m[0]
            metrics[b, 1] = acc_m[1]
            metrics[b, 2] = acc_m[2]
            metrics[b, 3] = math.sqrt(acc_m[3] / to_dtype(2 * n * samples))
            metrics[b, 4] = acc_m[4]
            q_final[b] = q
            status[b] = st

    _CACHE[dtype] = (desired_table, simulate)
    return _CACHE[dtype]


def simulate(wl, trace=False, timings=None):
    """Runs W(B) described by `wl` (common.workload); same outputs as model_numpy.simulate.
    The desired table is built here, inside the run. `timings`, a dict, gets the seconds of
    the table and of the batch kernel."""
    import time

    dtype = wl["dtype"]
    batch = wl["batch"]
    table_kernel, kernel = make_simulator(dtype)
    t0 = time.perf_counter()
    table = np.empty((1 + 3 * cm.STEPS, 8), dtype)
    table_kernel(table)
    t1 = time.perf_counter()
    metrics = np.zeros((batch, 5), dtype)
    q_final = np.zeros((batch, cm.N_ROBOTS, 2), dtype)
    status = np.zeros(batch, np.int64)
    shape = (cm.SAMPLES, batch, cm.N_ROBOTS, 2) if trace else (0, batch, cm.N_ROBOTS, 2)
    q_trace = np.zeros(shape, dtype)
    kernel(table, wl["m"], wl["m_inv"], wl["kp"], wl["kd"], wl["q0"], wl["qd0"],
           metrics, q_final, status, q_trace)
    if timings is not None:
        timings["table_s"] = t1 - t0
        timings["kernel_s"] = time.perf_counter() - t1
    out = {name: metrics[:, i] for i, name in enumerate(cm.METRICS)}
    out["q_final"] = q_final
    out["status"] = STATUS[status]
    if trace:
        out["q_trace"] = q_trace
    return out


def prepare(wl, trace=False):
    """Compiles the kernels for `wl`'s dtype (on a 2-network batch); returns a callable that
    runs W(B) for `wl`, table included. Numba specialises on dtypes and ranks, not on shapes."""
    simulate(cm.workload(2, wl["dtype"]), trace=trace)
    return lambda: simulate(wl, trace)


def table_seconds(dtype, repeats=20):
    """Best wall time (s) of building the desired table alone, as `simulate` does inside each
    run (allocation included): its share of a timed run."""
    import time

    table_kernel, _ = make_simulator(dtype)
    best = float("inf")
    for _ in range(repeats + 1):  # the first call compiles
        t0 = time.perf_counter()
        table = np.empty((1 + 3 * cm.STEPS, 8), np.dtype(dtype))
        table_kernel(table)
        best = min(best, time.perf_counter() - t0)
    return best
