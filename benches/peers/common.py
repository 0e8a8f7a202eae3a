"""The peer workload W(B), Table I, and the physics shared by the array peers (NumPy, JAX).

Everything here follows docs/MODEL.md of syncsweep:

* one robot: Table I, forward kinematics by circle intersection ("P points up"), reduced
  dynamics D, C, G of Ghorbel et al. (MODEL.md 1);
* the desired path: circle with a quintic timing law, inverse kinematics in the
  cancellation-free form, analytic q_des_dot / q_des_ddot (MODEL.md 2);
* the network: laplacian scheme over a ring, e = M q - q_des with M = I + c L (MODEL.md 3);
* control: computed torque, e_ddot = -Kp e - Kd e_dot, q_ddot = M^-1 (e_ddot + q_des_ddot),
  tau_i = D_i q_ddot_i + C_i q_dot_i + G_i (MODEL.md 4);
* metrics (MODEL.md 7), sampled at t = 0 and after every step.

The workload W(B): B networks; network i has 4 Table I robots starting at Table II angles at
rest, coupling c_i = 2 i / (B - 1) (c = 0 when B = 1), Kp = 100, Kd = 20 on every joint, RK4
with dt = 0.01 s for 400 steps (4 s).

The elementwise functions below take an array namespace `xp` (numpy or jax.numpy) so that the
NumPy and the JAX peers share one transcription of the physics; the Numba peer has its own
scalar transcription (model_numba.py) and syncsweep its Rust one, so the agreement checks
compare three independent codings of MODEL.md.

The peers are lean (README.md, "The lean algorithm"): the desired trajectory is one table per
batch (stage_times, desired_table), and robot_dynamics runs only at the metric samples; RK4's
inner stages are linear algebra on q.
"""

from __future__ import annotations

import math

import numpy as np

# ---------------------------------------------------------------------------------------------
# Table I (MODEL.md 1), gravity along -y.
M1, M2, M3, M4 = 0.91, 0.28, 0.38, 0.38
L1, L2, L3, L4, L5 = 0.08, 0.10, 0.25, 0.25, 0.25
LC1, LC2, LC3, LC4 = 0.006, 0.028, 0.125, 0.125
I1, I2, I3, I4 = 0.000847, 0.000630, 0.004002, 0.004002
GRAV = 9.81

# The desired path (MODEL.md 2).
CENTER_X, CENTER_Y, RADIUS, T_FINAL = 0.14, 0.21, 0.053, 4.0

# The workload.
N_ROBOTS = 4
Q0 = np.array(
    [[0.0, 0.0], [1.5 * math.pi, 1.2 * math.pi], [math.pi, math.pi], [math.pi / 4, math.pi / 4]]
)
KP, KD = 100.0, 20.0
DT = 0.01
STEPS = 400
DURATION = 4.0
SAMPLES = STEPS + 1  # t = 0 and after every step
SINGULAR_TOL = 1e-6  # |det Phi_p| / (L3 L4) under this is a parallel singularity (MODEL.md 1)
SPEED_LIMIT = 1e3  # rad/s: a joint faster than this is `diverged` (MODEL.md 7)

METRICS = ("sync_err_max", "track_err_final", "tau_peak", "tau_rms", "effort")


def robot_steps(batch: int) -> int:
    """Robot-steps of W(B): B networks x 4 robots x 400 steps."""
    return batch * N_ROBOTS * STEPS


def couplings(batch: int) -> np.ndarray:
    """c_i = 2 i / (B - 1); c = 0 when B = 1 (f64)."""
    if batch == 1:
        return np.zeros(1)
    return 2.0 * np.arange(batch) / (batch - 1)


def ring_laplacian(n: int = N_ROBOTS) -> np.ndarray:
    a = np.zeros((n, n))
    for i in range(n):
        j = (i + 1) % n
        if i != j:
            a[i, j] = a[j, i] = 1.0
    return np.diag(a.sum(axis=1)) - a


def workload(batch: int, dtype=np.float64) -> dict:
    """The arrays of W(B) in `dtype`: coupling c (B,), M and M^-1 (B, N, N), the gains Kp and
    Kd (B,), q0 and qd0 (B, N, 2). They are per-network runtime data for every peer (a sweep
    varies them), never compile-time constants.

    M^-1 is formed in f64 (as syncsweep does on the host) and then rounded to `dtype`.
    """
    c = couplings(batch)
    lap = ring_laplacian()
    m = np.eye(N_ROBOTS)[None, :, :] + c[:, None, None] * lap[None, :, :]
    m_inv = np.linalg.inv(m)
    q0 = np.broadcast_to(Q0, (batch, N_ROBOTS, 2)).copy()
    return {
        "batch": batch,
        "dtype": np.dtype(dtype),
        "c": c.astype(dtype),
        "m": m.astype(dtype),
        "m_inv": m_inv.astype(dtype),
        "kp": np.full(batch, KP, dtype=dtype),
        "kd": np.full(batch, KD, dtype=dtype),
        "q0": q0.astype(dtype),
        "qd0": np.zeros_like(q0, dtype=dtype),
    }


def sample_times() -> np.ndarray:
    """The 401 sample times (s): k * dt, the last one exactly the duration (as syncsweep)."""
    t = np.arange(SAMPLES) * DT
    t[-1] = DURATION
    return t


def stage_times(dtype=np.float64) -> np.ndarray:
    """Every time RK4 evaluates the closed loop, in `dtype`, each formed as syncsweep forms it:
    t = 0, then per step k its inner stage times t_k + h/2 (stages 2 and 3) and t_k + h (stage
    4), and its end t_{k+1} = (k + 1) dt (the metric sample, which is also stage 1 of step
    k + 1); t_k = k dt is the f64 product rounded to `dtype`, the stage sums are in `dtype`, and
    the last end is the duration. Shape (1 + 3 * STEPS,); step k's entries are 1 + 3k .. 3 + 3k.
    """
    f = np.dtype(dtype).type
    h = f(DT)
    t_k = (np.arange(STEPS) * DT).astype(dtype)
    t_end = (np.arange(1, STEPS + 1) * DT).astype(dtype)
    t_end[-1] = DURATION
    per_step = np.stack([t_k + f(0.5) * h, t_k + h, t_end], axis=1)
    return np.concatenate([np.zeros(1, dtype), per_step.reshape(-1)])


# Columns of a desired table (desired_table, and the Numba peer's own).
DES_PX, DES_PY, DES_Q, DES_QD, DES_QDD = 0, 1, 2, 4, 6


def desired_table(xp, t):
    """The desired state at every time of `t` (shape (T,)) as one (T, 8) array with columns
    px, py, q1, q2, q1_dot, q2_dot, q1_ddot, q2_ddot. The desired trajectory depends on t only,
    so one table serves a whole batch."""
    (px, py), (q1, q2), (q1d, q2d), (q1dd, q2dd) = desired(xp, t)
    return xp.stack([px, py, q1, q2, q1d, q2d, q1dd, q2dd], axis=-1)


# ---------------------------------------------------------------------------------------------
# The desired path and inverse kinematics, elementwise in namespace xp.


def path_angle(xp, t):
    """theta(t), theta_dot, theta_ddot of the quintic timing law; held at 2 pi after t_final."""
    two_pi = 2.0 * math.pi
    tau = t / T_FINAL
    done = tau >= 1.0
    tau = xp.clip(tau, 0.0, 1.0)
    t2 = tau * tau
    t3 = t2 * tau
    theta = two_pi * (10.0 * t3 - 15.0 * t3 * tau + 6.0 * t3 * t2)
    theta_dot = two_pi * (30.0 * t2 - 60.0 * t3 + 30.0 * t2 * t2) / T_FINAL
    theta_ddot = two_pi * (60.0 * tau - 180.0 * t2 + 120.0 * t3) / (T_FINAL * T_FINAL)
    theta = xp.where(done, two_pi + 0.0 * theta, theta)
    theta_dot = xp.where(done, 0.0 * theta_dot, theta_dot)
    theta_ddot = xp.where(done, 0.0 * theta_ddot, theta_ddot)
    return theta, theta_dot, theta_ddot


def half_angle_root(xp, a, b, c, sigma):
    """2 atan(z) for the root z = (-b + sigma sqrt(b^2 - 4ac)) / (2a), cancellation-free."""
    s = sigma * xp.sqrt(b * b - 4.0 * a * c)
    printed = -b * sigma > 0.0
    # Each branch's denominator is safe where it is selected; the other one is not evaluated
    # into the result (where() picks), so guard it against 0/0 warnings only.
    den_p = xp.where(printed, 2.0 * a, 1.0 + 0.0 * a)
    den_c = xp.where(printed, 1.0 + 0.0 * b, -b - s)
    z = xp.where(printed, (-b + s) / den_p, 2.0 * c / den_c)
    return 2.0 * xp.arctan(z)


def arm_rates(xp, base_x, l, q, px, py, pdx, pdy, pddx, pddy):
    """q_dot, q_ddot of one arm from differentiating |P - elbow| = L_distal once and twice."""
    s, c = xp.sin(q), xp.cos(q)
    u = px - base_x - l * c
    v = py - l * s
    den = l * (u * s - v * c)
    qd = -(u * pdx + v * pdy) / den
    ud = pdx + l * s * qd
    vd = pdy - l * c * qd
    qdd = -(ud * ud + vd * vd + u * pddx + v * pddy + l * qd * qd * (u * c + v * s)) / den
    return qd, qdd


def desired(xp, t):
    """The desired state at time t: (px, py), (q1, q2), (q1_dot, q2_dot), (q1_ddot, q2_ddot)."""
    th, thd, thdd = path_angle(xp, t)
    s, c = xp.sin(th), xp.cos(th)
    r = RADIUS
    px = CENTER_X + r * c
    py = CENTER_Y + r * s
    pdx = -r * s * thd
    pdy = r * c * thd
    pddx = -r * c * thd * thd - r * s * thdd
    pddy = -r * s * thd * thd + r * c * thdd
    r2 = px * px + py * py
    a1 = r2 + L1 * L1 - L3 * L3 + 2.0 * px * L1
    b1 = -4.0 * py * L1
    c1 = r2 + L1 * L1 - L3 * L3 - 2.0 * px * L1
    base2 = r2 + L2 * L2 - L4 * L4 + L5 * L5 - 2.0 * px * L5
    a2 = base2 - 2.0 * L2 * (L5 - px)
    b2 = -4.0 * py * L2
    c2 = base2 + 2.0 * L2 * (L5 - px)
    q1 = half_angle_root(xp, a1, b1, c1, 1.0)
    q2 = half_angle_root(xp, a2, b2, c2, -1.0)
    q1d, q1dd = arm_rates(xp, 0.0, L1, q1, px, py, pdx, pdy, pddx, pddy)
    q2d, q2dd = arm_rates(xp, L5, L2, q2, px, py, pdx, pdy, pddx, pddy)
    return (px, py), (q1, q2), (q1d, q2d), (q1dd, q2dd)


# ---------------------------------------------------------------------------------------------
# Forward kinematics and reduced dynamics of one robot, elementwise in namespace xp.


def forward_kinematics(xp, q1, q2):
    """P by circle intersection (left of B -> D), the distal links' unit vectors
    (cos theta3, sin theta3) = (P - B) / L3 and (cos theta4, sin theta4) = (P - D) / L4 (no
    atan2: the angles themselves are never needed), and sin/cos of q1, q2.
    NaN where the loop cannot close (never with Table I)."""
    s1, c1 = xp.sin(q1), xp.cos(q1)
    s2, c2 = xp.sin(q2), xp.cos(q2)
    bx, by = L1 * c1, L1 * s1
    dx, dy = L5 + L2 * c2, L2 * s2
    bdx, bdy = dx - bx, dy - by
    dist2 = bdx * bdx + bdy * bdy
    dist = xp.sqrt(dist2)
    a = (L3 * L3 - L4 * L4 + dist2) / (2.0 * dist)
    h = xp.sqrt(L3 * L3 - a * a)  # NaN if unassemblable
    ux, uy = bdx / dist, bdy / dist
    px = bx + ux * a - uy * h
    py = by + uy * a + ux * h
    c3, s3 = (px - bx) / L3, (py - by) / L3
    c4, s4 = (px - dx) / L4, (py - dy) / L4
    return px, py, c3, s3, c4, s4, s1, c1, s2, c2


def robot_dynamics(xp, q1, q2, qd1, qd2):
    """Reduced D (symmetric: D11, D12, D22), C (C11, C12, C21, C22), G (G1, G2), P (px, py)
    and sin(theta3 - theta4) = det Phi_p / (L3 L4) (the singularity measure of MODEL.md 1).

    rho = [I; R] with R = -Phi_p^-1 Phi_a, R_dot = -Phi_p^-1 (Phi_a_dot + Phi_p_dot R);
    D = rho^T D' rho, C = rho^T C' rho + rho^T D' rho_dot, G = rho^T G' (MODEL.md 1).
    Four transcendental calls per robot (sin, cos of q1, q2): the distal angles enter only
    through their unit vectors, and q3 = theta3 - q1 only through cos, sin of the difference.
    """
    px, py, c3, s3, c4, s4, s1, c1, s2, c2 = forward_kinematics(xp, q1, q2)
    # Constraint Jacobian blocks.
    a11, a12 = -L1 * s1 - L3 * s3, L2 * s2 + L4 * s4
    a21, a22 = L1 * c1 + L3 * c3, -L2 * c2 - L4 * c4
    p11, p12 = -L3 * s3, L4 * s4
    p21, p22 = L3 * c3, -L4 * c4
    det = p11 * p22 - p12 * p21
    i11, i12, i21, i22 = p22 / det, -p12 / det, -p21 / det, p11 / det
    r11 = -(i11 * a11 + i12 * a21)
    r12 = -(i11 * a12 + i12 * a22)
    r21 = -(i21 * a11 + i22 * a21)
    r22 = -(i21 * a12 + i22 * a22)
    q3d = r11 * qd1 + r12 * qd2
    q4d = r21 * qd1 + r22 * qd2
    th3d = qd1 + q3d
    th4d = qd2 + q4d
    ad11 = -L1 * c1 * qd1 - L3 * c3 * th3d
    ad12 = L2 * c2 * qd2 + L4 * c4 * th4d
    ad21 = -L1 * s1 * qd1 - L3 * s3 * th3d
    ad22 = L2 * s2 * qd2 + L4 * s4 * th4d
    pd11, pd12 = -L3 * c3 * th3d, L4 * c4 * th4d
    pd21, pd22 = -L3 * s3 * th3d, L4 * s4 * th4d
    x11 = ad11 + pd11 * r11 + pd12 * r21
    x12 = ad12 + pd11 * r12 + pd12 * r22
    x21 = ad21 + pd21 * r11 + pd22 * r21
    x22 = ad22 + pd21 * r12 + pd22 * r22
    rd11 = -(i11 * x11 + i12 * x21)
    rd12 = -(i11 * x12 + i12 * x22)
    rd21 = -(i21 * x11 + i22 * x21)
    rd22 = -(i21 * x12 + i22 * x22)
    # Free system (two serial 2R arms), q3 = theta3 - q1, q4 = theta4 - q2 relative.
    c3r, s3r = c3 * c1 + s3 * s1, s3 * c1 - c3 * s1
    c4r, s4r = c4 * c2 + s4 * s2, s4 * c2 - c4 * s2
    d11 = M1 * LC1 * LC1 + M3 * (L1 * L1 + LC3 * LC3 + 2.0 * L1 * LC3 * c3r) + I1 + I3
    d13 = M3 * (LC3 * LC3 + L1 * LC3 * c3r) + I3
    d22 = M2 * LC2 * LC2 + M4 * (L2 * L2 + LC4 * LC4 + 2.0 * L2 * LC4 * c4r) + I2 + I4
    d24 = M4 * (LC4 * LC4 + L2 * LC4 * c4r) + I4
    d33 = M3 * LC3 * LC3 + I3
    d44 = M4 * LC4 * LC4 + I4
    h1 = -M3 * L1 * LC3 * s3r
    h2 = -M4 * L2 * LC4 * s4r
    # D = Da + Dap R + R^T Dap + R^T Dp R.
    dd11 = d11 + 2.0 * d13 * r11 + d33 * r11 * r11 + d44 * r21 * r21
    dd12 = d13 * r12 + d24 * r21 + d33 * r11 * r12 + d44 * r21 * r22
    dd22 = d22 + 2.0 * d24 * r22 + d33 * r12 * r12 + d44 * r22 * r22
    # C = Ca + Cap R + R^T Cpa + (Dap + R^T Dp) R_dot.
    cap1, cap2 = h1 * th3d, h2 * th4d
    cpa1, cpa2 = -h1 * qd1, -h2 * qd2
    cc11 = h1 * q3d + cap1 * r11 + r11 * cpa1 + d13 * rd11 + r11 * d33 * rd11 + r21 * d44 * rd21
    cc12 = cap1 * r12 + r21 * cpa2 + d13 * rd12 + r11 * d33 * rd12 + r21 * d44 * rd22
    cc21 = cap2 * r21 + r12 * cpa1 + d24 * rd21 + r12 * d33 * rd11 + r22 * d44 * rd21
    cc22 = h2 * q4d + cap2 * r22 + r22 * cpa2 + d24 * rd22 + r12 * d33 * rd12 + r22 * d44 * rd22
    # G = Ga + R^T Gp.
    g3 = GRAV * M3 * LC3 * c3
    g4 = GRAV * M4 * LC4 * c4
    g1 = GRAV * ((M1 * LC1 + M3 * L1) * c1) + g3 + r11 * g3 + r21 * g4
    g2 = GRAV * ((M2 * LC2 + M4 * L2) * c2) + g4 + r12 * g3 + r22 * g4
    sing = s3 * c4 - c3 * s4  # = det / (L3 L4)
    return (dd11, dd12, dd22), (cc11, cc12, cc21, cc22), (g1, g2), (px, py), sing


# ---------------------------------------------------------------------------------------------
# Checks.


def closed_form_error(e0, ed0, t):
    """MODEL.md 4 at Kp = 100, Kd = 20: e(t) = e0 phi1(t) + ed0 phi2(t),
    phi1 = (1 + 10 t) e^{-10 t}, phi2 = t e^{-10 t}.  e0, ed0: (..., N, 2); t: (S,) -> (S, ..., N, 2)."""
    t = np.asarray(t, dtype=np.float64).reshape((-1,) + (1,) * np.ndim(e0))
    decay = np.exp(-10.0 * t)
    return e0 * (1.0 + 10.0 * t) * decay + ed0 * t * decay


def rk4_linear_error(e0, ed0, steps=STEPS, h=DT):
    """What RK4 gives for e_ddot = -Kp e - Kd e_dot from (e0, ed0) at every sample: the closed
    form above as RK4 sees it (its discretisation error, not the model's)."""
    a = np.array([[0.0, 1.0], [-KP, -KD]])
    ha = h * a
    eye = np.eye(2)
    step = eye + ha + ha @ ha / 2.0 + ha @ ha @ ha / 6.0 + ha @ ha @ ha @ ha / 24.0
    x = np.stack([np.asarray(e0, float), np.asarray(ed0, float)], axis=-1)  # (..., 2[e, ed])
    out = [x[..., 0]]
    for _ in range(steps):
        x = x @ step.T
        out.append(x[..., 0])
    return np.stack(out)
