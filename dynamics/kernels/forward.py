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
def stick_slip(P, n, B, rhs, stuck, nstuck, ws, qdd):
    """:func:`stick_slip_solve` with the scratch of ``ws``. Out of line (not inlined): it runs
    only when a joint with Coulomb friction is exactly at rest, and keeps the common path of
    :func:`forward_dynamics` small."""
    return stick_slip_solve(P, n, B, rhs, stuck, nstuck, ws.L, ws.x, ws.idx, ws.A, ws.e, qdd)


@njit(inline="always", **JIT)
def stick_slip_solve(P, n, B, rhs, stuck, nstuck, L, x, idx, A, e, qdd):
    """qdd with the ``stuck`` joints held (qdd_j = 0) while their holding torque stays within
    F_s; the joint that needs the most beyond its level breaks away (friction F_s opposing its
    tendency; ``rhs`` updated) and the rest are solved again. False if B is not positive definite.
    ``B`` (n, n) arrives as its lower triangle; ``L``, ``A`` (n, n), ``x``, ``e`` (n,) and ``idx``
    (n,) int: scratch. Inlined into the simulation's lanes (the per-state kernel calls it through
    :func:`stick_slip`)."""
    for r in range(n):  # B arrives as its lower triangle
        for c in range(r):
            B[c, r] = B[r, c]
    while nstuck > 0:
        k = 0  # the sliding joints' block of B and rhs
        for j in range(n):
            if not stuck[j]:
                idx[k] = j
                k += 1
        for r in range(k):
            for c in range(k):
                A[r, c] = B[idx[r], idx[c]]
            e[r] = rhs[idx[r]]
        if not cholesky_solve(A, k, e, L, x):
            return False
        for j in range(n):
            qdd[j] = 0.0
        for r in range(k):
            qdd[idx[r]] = x[r]
        # the stuck joint whose holding torque exceeds its Coulomb level the most breaks away
        worst, worst_ratio, worst_sign = -1, 1.0, 0.0
        for j in range(n):
            if stuck[j]:
                need = rhs[j]
                for c in range(n):
                    need -= B[j, c] * qdd[c]
                ratio = abs(need) / P[G_SIZE + J_SIZE * j + J_FS]
                if ratio > worst_ratio:
                    worst, worst_ratio, worst_sign = j, ratio, 1.0 if need > 0 else -1.0
        if worst < 0:
            return True
        stuck[worst] = False
        nstuck -= 1
        rhs[worst] -= worst_sign * P[G_SIZE + J_SIZE * worst + J_FS]
    return cholesky_solve(B, n, rhs, L, qdd)  # every joint broke away


@njit(inline="always", **JIT)
def forward_dynamics(P, n, q, qd, tau, h, has_h, ws, qdd):
    """qdd = B^-1 (tau - C qd - g - F_v qd - F_s sgn(qd) - J^T h), Coulomb stick-slip resolved.

    Joints at rest (qd == 0) with Coulomb friction start stuck (:func:`stick_slip`). Returns a
    status code. On success ``ws.B`` holds B(q) (its lower triangle at least), ``ws.stuck`` the
    joints held, and, with none held, ``ws.L`` the factors of B (what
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
    nstuck = n - n  # 0, typed int64: from the literal 0 numba compiled stick_slip for Literal[int](0) too
    for j in range(n):
        fs = P[G_SIZE + J_SIZE * j + J_FS]
        stuck[j] = False
        if qd[j] > 0.0:
            rhs[j] -= fs
        elif qd[j] < 0.0:
            rhs[j] += fs
        elif fs > 0.0:
            stuck[j] = True
            nstuck += 1
    if nstuck == 0:  # the common case: one solve straight into qdd
        if not cholesky_solve(B, n, rhs, L, qdd):
            return STATUS_NOT_PD
    elif not stick_slip(P, n, B, rhs, stuck, nstuck, ws, qdd):
        return STATUS_NOT_PD
    for j in range(n):
        if not np.isfinite(qdd[j]):
            return STATUS_NONFINITE
    return STATUS_OK
