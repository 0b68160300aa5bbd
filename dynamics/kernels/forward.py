"""Forward dynamics: qdd = B^-1 (tau - C qd - g - F qd - J^T h) by one Cholesky solve, with
Coulomb stick-slip resolved for joints at rest (Siciliano et al. 2009, sec. 7.6)."""

from __future__ import annotations

import numpy as np
from numba import njit

from armgym.dynamics.kernels.common import JIT, PARALLEL_PIPELINE, STATUS_NONFINITE, STATUS_NOT_PD, STATUS_OK
from armgym.dynamics.kernels.kinematics import body_inertias, frames
from armgym.dynamics.kernels.newton_euler import add_contact_torque, crba, rnea
from armgym.dynamics.layout import G_SIZE, J_FS, J_FV, J_SIZE


@njit(inline="always", **JIT)
def ldl_factor(A, k, L):
    """Factorise A[:k, :k] = L D L^T without square roots; False if it is not positive definite.

    ``L`` (k x k scratch) ends with the unit factor below its diagonal, 1 / D on it (no square
    roots, and multiplications instead of divisions) and L D above it (:func:`ldl_solve`)."""
    for r in range(k):
        for c in range(r):
            s = A[r, c]
            for t in range(c):
                s -= L[t, r] * L[c, t]
            L[c, r] = s  # (L D)[r, c]
            L[r, c] = s * L[c, c]
        s = A[r, r]
        for t in range(r):
            s -= L[t, r] * L[r, t]
        if not s > 0.0:
            return False
        L[r, r] = 1.0 / s
    return True


@njit(inline="always", **JIT)
def ldl_solve(L, k, b, x):
    """x[:k] = A^-1 b[:k] from the factors of :func:`ldl_factor` (``x`` may be ``b``)."""
    for r in range(k):  # L y = b
        s = b[r]
        for t in range(r):
            s -= L[r, t] * x[t]
        x[r] = s
    for r in range(k - 1, -1, -1):  # L^T x = D^-1 y
        s = x[r] * L[r, r]
        for t in range(r + 1, k):
            s -= L[t, r] * x[t]
        x[r] = s


@njit(inline="always", **JIT)
def cholesky_solve(A, k, b, L, x):
    """Solve A[:k, :k] x = b[:k] by the square-root-free Cholesky factorisation A = L D L^T
    (:func:`ldl_factor`, :func:`ldl_solve`); returns False if A[:k, :k] is not positive definite."""
    if not ldl_factor(A, k, L):
        return False
    ldl_solve(L, k, b, x)
    return True


@njit(**PARALLEL_PIPELINE)
def stick_slip(P, n, stuck, ws, qdd):
    """:func:`stick_slip_solve` with the factors and scratch of ``ws``. Out of line (not inlined):
    it runs only when a joint with Coulomb friction is exactly at rest, and keeps the common path
    of :func:`forward_dynamics` small."""
    return stick_slip_solve(P, n, ws.L, stuck, ws.X, ws.A, ws.e, ws.x, ws.idx, qdd)


@njit(inline="always", **JIT)
def stick_slip_solve(P, n, L, stuck, X, A, e, y, idx, qdd):
    """qdd with the ``stuck`` joints held (qdd_j = 0) while their holding torque stays within
    F_s; the joint that needs the most beyond its level breaks away (friction F_s opposing its
    tendency) and the rest are held again. False if the held joints' block of B^-1 is not
    positive definite (it is where B is).

    ``qdd`` arrives as B^-1 rhs with no friction at the held joints, ``L`` as the factors of B
    (:func:`ldl_factor`): the holding torques lambda solve (E^T B^-1 E) lambda = -E^T qdd, with
    E the held joints' columns of the identity, and qdd + B^-1 E lambda holds them (the
    Schur complement of the held block; their qdd is then set to exactly 0). A breakaway adds
    -F_s sgn(tendency) B^-1 e_j to qdd. So the one factorisation of B serves, and the
    simulation's impulse that stops a reversing joint reuses it. ``X``, ``A`` (n, n), ``e``,
    ``y`` (n,), ``idx`` (n,) int: scratch (X ends with the columns of B^-1 of the joints still
    held). Inlined into the lanes (the per-state kernel calls it through :func:`stick_slip`)."""
    k = 0
    for j in range(n):
        if stuck[j]:
            idx[k] = j
            k += 1
    for c in range(k):  # the held joints' columns of B^-1
        for j in range(n):
            e[j] = 0.0
        e[idx[c]] = 1.0
        ldl_solve(L, n, e, y)
        for j in range(n):
            X[j, c] = y[j]
    while k > 0:
        for r in range(k):
            for c in range(k):
                A[r, c] = X[idx[r], c]
            e[r] = -qdd[idx[r]]
        if not cholesky_solve(A, k, e, A, y):  # y = lambda (factorised in place)
            return False
        # the held joint whose holding torque exceeds its Coulomb level the most breaks away
        worst, worst_ratio, worst_sign = -1, 1.0, 0.0
        for r in range(k):
            ratio = abs(y[r]) / P[G_SIZE + J_SIZE * idx[r] + J_FS]
            if ratio > worst_ratio:  # its tendency is -lambda: friction opposes it
                worst, worst_ratio, worst_sign = r, ratio, -1.0 if y[r] > 0 else 1.0
        if worst < 0:
            for j in range(n):
                for c in range(k):
                    qdd[j] += X[j, c] * y[c]
            for r in range(k):
                qdd[idx[r]] = 0.0
            return True
        f = worst_sign * P[G_SIZE + J_SIZE * idx[worst] + J_FS]
        for j in range(n):
            qdd[j] -= f * X[j, worst]
        stuck[idx[worst]] = False
        k -= 1
        for c in range(worst, k):
            idx[c] = idx[c + 1]
            for j in range(n):
                X[j, c] = X[j, c + 1]
    return True


@njit(inline="always", **JIT)
def forward_dynamics(P, n, q, qd, tau, h, has_h, ws, qdd):
    """qdd = B^-1 (tau - C qd - g - F_v qd - F_s sgn(qd) - J^T h), Coulomb stick-slip resolved.

    Joints at rest (qd == 0) with Coulomb friction start stuck (:func:`stick_slip`). Returns a
    status code. On success ``ws.B`` holds B(q) (its lower triangle at least), ``ws.stuck`` the
    joints held, and ``ws.L`` the factors of B (what
    :func:`~armgym.dynamics.kernels.simulation.stop_reversals` reuses).
    """
    frames(P, n, q, ws)
    return forward_dynamics_at_frames(P, n, q, qd, tau, h, has_h, ws, qdd)


@njit(inline="always", **JIT)
def forward_dynamics_at_frames(P, n, q, qd, tau, h, has_h, ws, qdd):
    """:func:`forward_dynamics` with ``ws`` already holding :func:`frames` at q: the
    simulation's acceleration computes them once for the contact wrench and for this."""
    B, L, rhs, x = ws.B, ws.L, ws.rhs, ws.x
    body_inertias(P, n, ws)
    rnea(P, n, q, qd, x, 1.0, ws, rhs, False)  # rhs = bias C qd + g for now
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        rhs[j] = tau[j] - rhs[j] - P[b + J_FV] * qd[j]
    if has_h:
        for j in range(n):
            x[j] = 0.0
        add_contact_torque(P, n, ws, h, x)
        for j in range(n):
            rhs[j] -= x[j]
    crba(P, n, ws, B, False)  # the lower triangle is all the solve reads
    # Coulomb: sliding joints get -F_s sgn(qd); resting joints start stuck
    stuck = ws.stuck
    held = False
    for j in range(n):
        fs = P[G_SIZE + J_SIZE * j + J_FS]
        stuck[j] = False
        if qd[j] > 0.0:
            rhs[j] -= fs
        elif qd[j] < 0.0:
            rhs[j] += fs
        elif fs > 0.0:
            stuck[j] = True
            held = True
    if not cholesky_solve(B, n, rhs, L, qdd):
        return STATUS_NOT_PD
    if held and not stick_slip(P, n, stuck, ws, qdd):
        return STATUS_NOT_PD
    for j in range(n):
        if not np.isfinite(qdd[j]):
            return STATUS_NONFINITE
    return STATUS_OK
