"""Analytic derivatives of inverse and forward dynamics, O(n^2) per state, from Newton-Euler's
quantities in the base frame (every vector a spatial vector about the base origin, as in
:mod:`~.newton_euler`; Featherstone 2008, sec. 2.9; the ground-frame view of Carpentier and
Mansard, RSS 2018).

- d tau / d q_k (:func:`tangent_q`): joint k moves every body beyond it rigidly with its motion
  s_k, so each of their quantities X changes by s_k x X, which cancels in tau_i = s_i . F_i, plus
  the part not carried along: the velocities by c = -s_k x v_k and the accelerations by
  -s_k x a_k + c x (v_j - v_k). One backward sweep per joint; J^T h through d p_e = v_k + w_k x p_e.
- d tau / d qd_k (:func:`tangent_qd`): the tangent of v_i = v_{i-1} + s_i qd_i,
  a_i = a_{i-1} + s_i qdd_i + v_i x s_i qd_i, f_i = I_i a_i + v_i x* I_i v_i (+ the rotor spin
  couples) and tau_i = s_i . sum_{j >= i} f_j (+ rotor and viscous friction torques).
- Coulomb friction contributes nothing (its derivative is 0 wherever qd_j != 0).
- Forward dynamics: d qdd = -B^-1 d tau_ID at (q, qd, qdd(q, qd, tau)) and d qdd / d tau = B^-1,
  from one factorisation of B.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from armgym.dynamics.kernels.common import (
    JIT,
    PARALLEL_PIPELINE,
    STATUS_NONFINITE,
    STATUS_NOT_PD,
    STATUS_OK,
    all_finite,
    crf,
    crm,
    cross,
    dot3,
    inertia_times,
    input_status,
)
from armgym.dynamics.kernels.forward import forward_dynamics, ldl_factor, ldl_solve
from armgym.dynamics.kernels.kinematics import body_inertias, frames
from armgym.dynamics.kernels.newton_euler import crba
from armgym.dynamics.layout import G_GRAV, G_SIZE, J_FV, J_IM, J_KR, J_SIZE

#: the rows of a state's scratch (``scratch``, (3, n, 6)): the primal pass's momenta I v, the
#: tangent forces and the tangent angular accelerations (first 3 columns) of :func:`tangent_qd`
MOM, DFRC, DACC = 0, 1, 2


@njit(inline="always", **JIT)
def primal(P, n, qd, qdd, ws, scratch):
    """Newton-Euler's forward pass with every body's full spatial velocity and acceleration
    (``ws.vel``, ``ws.acc``) and momentum I v (``scratch``), and the backward sums
    F_i = sum_{j >= i} f_j (``ws.frc``), rotor spin couples included. Expects :func:`frames` and
    :func:`body_inertias` for this q."""
    V, A, F, S, Ib, z = ws.vel, ws.acc, ws.frc, ws.S, ws.inertia, ws.z
    v0 = v1 = v2 = v3 = v4 = v5 = 0.0
    a0 = a1 = a2 = 0.0
    a3, a4, a5 = -P[G_GRAV], -P[G_GRAV + 1], -P[G_GRAV + 2]
    for i in range(n):
        s0, s1, s2, s3, s4, s5 = S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5]
        w = qd[i]
        v0, v1, v2, v3, v4, v5 = v0 + s0 * w, v1 + s1 * w, v2 + s2 * w, v3 + s3 * w, v4 + s4 * w, v5 + s5 * w
        c0, c1, c2, c3, c4, c5 = crm(v0, v1, v2, v3, v4, v5, s0, s1, s2, s3, s4, s5)
        u = qdd[i]
        a0, a1, a2 = a0 + s0 * u + c0 * w, a1 + s1 * u + c1 * w, a2 + s2 * u + c2 * w
        a3, a4, a5 = a3 + s3 * u + c3 * w, a4 + s4 * u + c4 * w, a5 + s5 * u + c5 * w
        V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4], V[i, 5] = v0, v1, v2, v3, v4, v5
        A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4], A[i, 5] = a0, a1, a2, a3, a4, a5
        M = inertia_times(Ib, i, v0, v1, v2, v3, v4, v5)
        IA = inertia_times(Ib, i, a0, a1, a2, a3, a4, a5)
        for c in range(6):
            scratch[MOM, i, c] = M[c]
        f = crf(v0, v1, v2, v3, v4, v5, M[0], M[1], M[2], M[3], M[4], M[5])
        for c in range(6):
            F[i, c] = IA[c] + f[c]
        if i + 1 < n:  # spin couple of rotor i+1 carried by body i
            bn = G_SIZE + J_SIZE * (i + 1)
            kk = P[bn + J_IM] * P[bn + J_KR]
            y0, y1, y2 = cross(v0, v1, v2, z[i + 1, 0], z[i + 1, 1], z[i + 1, 2])
            F[i, 0] += kk * (qdd[i + 1] * z[i + 1, 0] + qd[i + 1] * y0)
            F[i, 1] += kk * (qdd[i + 1] * z[i + 1, 1] + qd[i + 1] * y1)
            F[i, 2] += kk * (qdd[i + 1] * z[i + 1, 2] + qd[i + 1] * y2)
    for i in range(n - 2, -1, -1):
        for c in range(6):
            F[i, c] += F[i + 1, c]


@njit(inline="always", **JIT)
def tangent_q(P, n, qd, h, has_h, ws, scratch, k, out):
    """Column k of d tau / d q into out[:, k], by the rigid motion of the subtree of joint k.

    Joint k moves every body j >= k rigidly with s_k, so each quantity X of those bodies changes by
    s_k x X plus what is not carried along: the velocities by c = -s_k x v_k (the same for every
    j >= k) and the accelerations by e + c x (v_j - v_k), e = -s_k x a_k. The rigid parts cancel in
    tau_i = s_i . F_i, leaving d tau_i = s_i . sum_{j >= i} df_j for i >= k, with
    df_j = I_j da_j + c x* (I_j v_j) + v_j x* (I_j c) (+ the rotor couple's), and
    d tau_i = s_i . (s_k x* F_k + sum_{j >= k} df_j) for i < k. About half the work of the general
    tangent of the recursion. Expects :func:`primal` for this state."""
    V, A, F, S, Ib, z, pe = ws.vel, ws.acc, ws.frc, ws.S, ws.inertia, ws.z, ws.pe
    k0, k1, k2, k3, k4, k5 = S[k, 0], S[k, 1], S[k, 2], S[k, 3], S[k, 4], S[k, 5]
    u0, u1, u2, u3, u4, u5 = V[k, 0], V[k, 1], V[k, 2], V[k, 3], V[k, 4], V[k, 5]
    c0, c1, c2, c3, c4, c5 = crm(u0, u1, u2, u3, u4, u5, k0, k1, k2, k3, k4, k5)  # -s_k x v_k
    e0, e1, e2, e3, e4, e5 = crm(A[k, 0], A[k, 1], A[k, 2], A[k, 3], A[k, 4], A[k, 5], k0, k1, k2, k3, k4, k5)
    D0 = D1 = D2 = D3 = D4 = D5 = 0.0
    for j in range(n - 1, k - 1, -1):
        v0, v1, v2, v3, v4, v5 = V[j, 0], V[j, 1], V[j, 2], V[j, 3], V[j, 4], V[j, 5]
        t = crm(c0, c1, c2, c3, c4, c5, v0 - u0, v1 - u1, v2 - u2, v3 - u3, v4 - u4, v5 - u5)
        a0, a1, a2, a3, a4, a5 = e0 + t[0], e1 + t[1], e2 + t[2], e3 + t[3], e4 + t[4], e5 + t[5]
        f = inertia_times(Ib, j, a0, a1, a2, a3, a4, a5)
        M0, M1, M2 = scratch[MOM, j, 0], scratch[MOM, j, 1], scratch[MOM, j, 2]
        M3, M4, M5 = scratch[MOM, j, 3], scratch[MOM, j, 4], scratch[MOM, j, 5]
        g = crf(c0, c1, c2, c3, c4, c5, M0, M1, M2, M3, M4, M5)
        x0, x1, x2, x3, x4, x5 = inertia_times(Ib, j, c0, c1, c2, c3, c4, c5)
        r = crf(v0, v1, v2, v3, v4, v5, x0, x1, x2, x3, x4, x5)
        D0 += f[0] + g[0] + r[0]
        D1 += f[1] + g[1] + r[1]
        D2 += f[2] + g[2] + r[2]
        D3 += f[3] + g[3] + r[3]
        D4 += f[4] + g[4] + r[4]
        D5 += f[5] + g[5] + r[5]
        if j + 1 < n:
            bn = G_SIZE + J_SIZE * (j + 1)
            Im = P[bn + J_IM]
            if Im != 0.0:
                kk = Im * P[bn + J_KR]
                zz0, zz1, zz2 = z[j + 1, 0], z[j + 1, 1], z[j + 1, 2]
                # the couple k_r Im qd_{j+1} w_j x z_{j+1}: w_j's part that is not carried along
                y0, y1, y2 = cross(c0, c1, c2, zz0, zz1, zz2)
                w = kk * qd[j + 1]
                D0, D1, D2 = D0 + w * y0, D1 + w * y1, D2 + w * y2
                # rotor j+1's torque k_r Im z_{j+1} . wdot_j (joint j+1 > k, already written)
                out[j + 1, k] += kk * dot3(zz0, zz1, zz2, a0, a1, a2)
        out[j, k] = S[j, 0] * D0 + S[j, 1] * D1 + S[j, 2] * D2 + S[j, 3] * D3 + S[j, 4] * D4 + S[j, 5] * D5
    if k > 0:
        g = crf(k0, k1, k2, k3, k4, k5, F[k, 0], F[k, 1], F[k, 2], F[k, 3], F[k, 4], F[k, 5])
        G0, G1, G2, G3, G4, G5 = D0 + g[0], D1 + g[1], D2 + g[2], D3 + g[3], D4 + g[4], D5 + g[5]
        for i in range(k):
            s0, s1, s2, s3, s4, s5 = S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5]
            out[i, k] = s0 * G0 + s1 * G1 + s2 * G2 + s3 * G3 + s4 * G4 + s5 * G5
    if has_h:  # J^T h = s_i . W, W = (mu + p_e x f, f); dW = (dp_e x f, 0), dp_e = v_k + w_k x p_e
        fx, fy, fz = h[0], h[1], h[2]
        c0, c1, c2 = cross(pe[0], pe[1], pe[2], fx, fy, fz)
        W0, W1, W2 = h[3] + c0, h[4] + c1, h[5] + c2
        g0, g1, g2 = cross(k0, k1, k2, pe[0], pe[1], pe[2])
        dW0, dW1, dW2 = cross(k3 + g0, k4 + g1, k5 + g2, fx, fy, fz)
        for i in range(n):
            t = S[i, 0] * dW0 + S[i, 1] * dW1 + S[i, 2] * dW2
            if i > k:  # s_i turns with joint k
                d = crm(k0, k1, k2, k3, k4, k5, S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5])
                t += d[0] * W0 + d[1] * W1 + d[2] * W2 + d[3] * fx + d[4] * fy + d[5] * fz
            out[i, k] += t


@njit(inline="always", **JIT)
def tangent_qd(P, n, qd, qdd, with_friction, ws, scratch, k, out):
    """Column k of d tau / d qd into out[:, k]: the tangent of Newton-Euler's recursion with
    d qd = e_k (module docstring); the wrench does not depend on qd. Expects :func:`primal`."""
    V, S, Ib, z = ws.vel, ws.S, ws.inertia, ws.z
    dv0 = dv1 = dv2 = dv3 = dv4 = dv5 = 0.0
    da0 = da1 = da2 = da3 = da4 = da5 = 0.0
    # bodies before joint k do not depend on qd_k, but for body k-1's spin couple of rotor k
    start = k if k == 0 else k - 1
    for i in range(start, n):
        s0, s1, s2, s3, s4, s5 = S[i, 0], S[i, 1], S[i, 2], S[i, 3], S[i, 4], S[i, 5]
        v0, v1, v2, v3, v4, v5 = V[i, 0], V[i, 1], V[i, 2], V[i, 3], V[i, 4], V[i, 5]
        w = qd[i]
        e = 1.0 if i == k else 0.0  # d qd_i
        dv0, dv1, dv2 = dv0 + s0 * e, dv1 + s1 * e, dv2 + s2 * e
        dv3, dv4, dv5 = dv3 + s3 * e, dv4 + s4 * e, dv5 + s5 * e
        # d a_i = d a_{i-1} + (dv x s) qd + (v x s) d qd
        c0, c1, c2, c3, c4, c5 = crm(dv0, dv1, dv2, dv3, dv4, dv5, s0, s1, s2, s3, s4, s5)
        r0, r1, r2, r3, r4, r5 = crm(v0, v1, v2, v3, v4, v5, s0, s1, s2, s3, s4, s5)
        da0, da1, da2 = da0 + c0 * w + r0 * e, da1 + c1 * w + r1 * e, da2 + c2 * w + r2 * e
        da3, da4, da5 = da3 + c3 * w + r3 * e, da4 + c4 * w + r4 * e, da5 + c5 * w + r5 * e
        # d f_i = I da + dv x* (I v) + v x* (I dv)
        M0, M1, M2 = scratch[MOM, i, 0], scratch[MOM, i, 1], scratch[MOM, i, 2]
        M3, M4, M5 = scratch[MOM, i, 3], scratch[MOM, i, 4], scratch[MOM, i, 5]
        f0, f1, f2, f3, f4, f5 = inertia_times(Ib, i, da0, da1, da2, da3, da4, da5)
        x0, x1, x2, x3, x4, x5 = inertia_times(Ib, i, dv0, dv1, dv2, dv3, dv4, dv5)
        c0, c1, c2, c3, c4, c5 = crf(dv0, dv1, dv2, dv3, dv4, dv5, M0, M1, M2, M3, M4, M5)
        g0, g1, g2, g3, g4, g5 = crf(v0, v1, v2, v3, v4, v5, x0, x1, x2, x3, x4, x5)
        f0, f1, f2 = f0 + c0 + g0, f1 + c1 + g1, f2 + c2 + g2
        f3, f4, f5 = f3 + c3 + g3, f4 + c4 + g4, f5 + c5 + g5
        if i + 1 < n:  # the spin couple k_r Im qd_{i+1} w_i x z_{i+1} of rotor i+1 on body i
            bn = G_SIZE + J_SIZE * (i + 1)
            kk = P[bn + J_IM] * P[bn + J_KR]
            if kk != 0.0:
                zz0, zz1, zz2 = z[i + 1, 0], z[i + 1, 1], z[i + 1, 2]
                en = 1.0 if i + 1 == k else 0.0
                y0, y1, y2 = cross(dv0, dv1, dv2, zz0, zz1, zz2)
                r0, r1, r2 = cross(v0, v1, v2, zz0, zz1, zz2)
                qn = qd[i + 1]
                f0 += kk * (qn * y0 + en * r0)
                f1 += kk * (qn * y1 + en * r1)
                f2 += kk * (qn * y2 + en * r2)
        scratch[DFRC, i, 0], scratch[DFRC, i, 1], scratch[DFRC, i, 2] = f0, f1, f2
        scratch[DFRC, i, 3], scratch[DFRC, i, 4], scratch[DFRC, i, 5] = f3, f4, f5
        scratch[DACC, i, 0], scratch[DACC, i, 1], scratch[DACC, i, 2] = da0, da1, da2
    g0 = g1 = g2 = g3 = g4 = g5 = 0.0  # d F_i, summed from the tip
    for i in range(n - 1, -1, -1):
        if i >= start:
            g0, g1, g2 = g0 + scratch[DFRC, i, 0], g1 + scratch[DFRC, i, 1], g2 + scratch[DFRC, i, 2]
            g3, g4, g5 = g3 + scratch[DFRC, i, 3], g4 + scratch[DFRC, i, 4], g5 + scratch[DFRC, i, 5]
        t = S[i, 0] * g0 + S[i, 1] * g1 + S[i, 2] * g2 + S[i, 3] * g3 + S[i, 4] * g4 + S[i, 5] * g5
        b = G_SIZE + J_SIZE * i
        Im = P[b + J_IM]
        if Im != 0.0 and i - 1 >= start:  # d [kr Im z_i . wdot_{i-1}]
            r = i - 1
            w0, w1, w2 = scratch[DACC, r, 0], scratch[DACC, r, 1], scratch[DACC, r, 2]
            t += P[b + J_KR] * Im * dot3(z[i, 0], z[i, 1], z[i, 2], w0, w1, w2)
        if with_friction and i == k:
            t += P[b + J_FV]
        out[i, k] = t


@njit(**PARALLEL_PIPELINE)
def id_derivatives(P, n, q, qd, qdd, h, has_h, with_friction, ws, scratch, dq, dqd):
    """d tau / d q and d tau / d qd (n, n) of inverse dynamics at one state, into dq, dqd.

    Compiled on its own, not inlined into the drivers: inlined, the derivative drivers took over 5
    minutes to compile on two cores. A call costs well under a microsecond against the O(n^2)
    work."""
    frames(P, n, q, ws)
    body_inertias(P, n, ws)
    primal(P, n, qd, qdd, ws, scratch)
    for k in range(n):
        tangent_q(P, n, qd, h, has_h, ws, scratch, k, dq)
        tangent_qd(P, n, qd, qdd, with_friction, ws, scratch, k, dqd)


@njit(**PARALLEL_PIPELINE)
def fd_derivatives(P, n, q, qd, tau, h, has_h, ws, scratch, qdd, dq, dqd, dtau):
    """qdd and its derivatives d qdd / d q, d qd, d tau (n, n) at one state; a status code."""
    st = forward_dynamics(P, n, q, qd, tau, h, has_h, ws, qdd)
    if st != STATUS_OK:
        return st
    id_derivatives(P, n, q, qd, qdd, h, has_h, True, ws, scratch, dq, dqd)
    B, L, x = ws.B, ws.L, ws.x
    crba(P, n, ws, B, False)
    if not ldl_factor(B, n, L):
        return STATUS_NOT_PD
    e = ws.e
    for c in range(n):
        for j in range(n):
            e[j] = -dq[j, c]
        ldl_solve(L, n, e, x)
        for j in range(n):
            dq[j, c] = x[j]
        for j in range(n):
            e[j] = -dqd[j, c]
        ldl_solve(L, n, e, x)
        for j in range(n):
            dqd[j, c] = x[j]
        for j in range(n):
            e[j] = 1.0 if j == c else 0.0
        ldl_solve(L, n, e, x)
        for j in range(n):
            dtau[j, c] = x[j]
    return STATUS_OK


@njit(inline="always", **JIT)
def finite_matrix(A, n):
    """True when every entry of the (n, n) matrix A is finite."""
    for r in range(n):
        if not all_finite(A[r]):
            return False
    return True


@njit(inline="always", **JIT)
def inverse_dynamics_derivatives_state(i, ws, n, P, Q, QD, QDD, H, has_h, DQ, DQD, status):
    h = H[i] if has_h else H[0]
    st = input_status(Q[i], QD[i], QDD[i], h, has_h)
    if st == STATUS_OK:
        scratch = np.empty((3, n, 6))
        id_derivatives(P, n, Q[i], QD[i], QDD[i], h, has_h, True, ws, scratch, DQ[i], DQD[i])
        if not (finite_matrix(DQ[i], n) and finite_matrix(DQD[i], n)):
            st = STATUS_NONFINITE
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(inline="always", **JIT)
def forward_dynamics_derivatives_state(i, ws, n, P, Q, QD, TAU, H, has_h, QDD, DQ, DQD, DTAU, status):
    h = H[i] if has_h else H[0]
    st = input_status(Q[i], QD[i], TAU[i], h, has_h)
    if st == STATUS_OK:
        scratch = np.empty((3, n, 6))
        st = fd_derivatives(P, n, Q[i], QD[i], TAU[i], h, has_h, ws, scratch, QDD[i], DQ[i], DQD[i], DTAU[i])
        if st == STATUS_OK and not (finite_matrix(DQ[i], n) and finite_matrix(DQD[i], n)):
            st = STATUS_NONFINITE
    status[i] = st
    return 1 if st != STATUS_OK else 0
