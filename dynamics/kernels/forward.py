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


@njit(inline="always", **JIT)
def inverse_columns(L, n, cols, k, e, y, X):
    """X[:, c] = B^-1 e_cols[c] for c < k, from the factors ``L`` of B (:func:`ldl_factor`);
    ``e``, ``y`` (n,): scratch."""
    for c in range(k):
        for j in range(n):
            e[j] = 0.0
        e[cols[c]] = 1.0
        ldl_solve(L, n, e, y)
        for j in range(n):
            X[j, c] = y[j]


@njit(**PARALLEL_PIPELINE)
def stick_slip(P, n, stuck, ws, qdd):
    """:func:`stick_slip_solve` with the factors and scratch of ``ws``. Out of line (not inlined):
    it runs only when a joint with Coulomb friction is exactly at rest, and keeps the common path
    of :func:`forward_dynamics` small."""
    return stick_slip_solve(P, n, ws.L, stuck, ws.X, ws.A, ws.e, ws.x, ws.idx, ws.idx2, ws.rhs, qdd)


@njit(inline="always", **JIT)
def stick_slip_solve(P, n, L, stuck, X, A, e, y, idx, gone, q0, qdd):
    """qdd with the ``stuck`` joints held (qdd_j = 0) while their holding torque stays within
    F_s, the others broken away with friction F_s against their acceleration. False if the held
    joints' block of B^-1 is not positive definite (it is where B is).

    ``qdd`` arrives as B^-1 rhs with no friction at the held joints, ``L`` as the factors of B
    (:func:`ldl_factor`): the holding torques lambda solve (E^T B^-1 E) lambda = -E^T qdd, with
    E the held joints' columns of the identity, and qdd + B^-1 E lambda holds them (the
    Schur complement of the held block; their qdd is then set to exactly 0). The joint whose
    holding torque exceeds its level the most breaks away: qdd gains -F_s sgn(tendency) B^-1 e_j,
    and the rest are held again. So the one factorisation of B serves, and the simulation's
    impulse that stops a reversing joint reuses it.

    Those rounds end, in most states, where the textbook's conditions hold (every joint that
    broke away accelerates against its friction). Where a joint that broke away early ends up
    accelerating the other way once others broke away (a few in a hundred breakaways with two or
    more joints at rest), :func:`stick_slip_exact` solves the conditions from the start instead.

    ``X``, ``A`` (n, n), ``e``, ``y``, ``q0`` (n,), ``idx``, ``gone`` (n,) int: scratch (X ends
    with the columns of B^-1 of the joints still held). Inlined into the lanes (the per-state
    kernel calls it through :func:`stick_slip`)."""
    k = 0
    for j in range(n):
        q0[j] = qdd[j]
        if stuck[j]:
            idx[k] = j
            k += 1
    inverse_columns(L, n, idx, k, e, y, X)  # the held joints' columns of B^-1
    broke = 0  # gone[:broke]: the joints broken away, +-(j + 1) by the sign they must accelerate in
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
            break
        f = worst_sign * P[G_SIZE + J_SIZE * idx[worst] + J_FS]
        for j in range(n):
            qdd[j] -= f * X[j, worst]
        stuck[idx[worst]] = False
        gone[broke] = idx[worst] + 1 if worst_sign > 0 else -(idx[worst] + 1)
        broke += 1
        k -= 1
        for c in range(worst, k):
            idx[c] = idx[c + 1]
            for j in range(n):
                X[j, c] = X[j, c + 1]
    against = False  # a joint that broke away accelerating against the friction it was given
    for g in range(broke):
        j = abs(gone[g]) - 1
        if (qdd[j] < 0.0) if gone[g] > 0 else (qdd[j] > 0.0):
            against = True
    if not against:
        return True
    for g in range(broke):  # every joint at rest on entry, held on entry to the exact solve
        stuck[abs(gone[g]) - 1] = True
    return stick_slip_exact(P, n, L, stuck, q0, qdd)


@njit(**JIT)
def stick_slip_exact(P, n, L, stuck, q0, qdd):
    """The stick-slip of the ``stuck`` joints (S, m of them) solved exactly: the friction torques
    f (m,) at them minimise 1/2 f^T M f + c^T f over |f_j| <= F_s,j, with M = E^T B^-1 E (E the
    columns of S) and c = E^T q0, the accelerations of S without their friction (``q0`` (n,) is
    B^-1 rhs as :func:`stick_slip_solve` received it). Its optimality conditions are the
    textbook's: with w = M f + c the accelerations of S, a joint with |f_j| < F_s,j is held
    (w_j = 0), one with f_j = -F_s,j accelerates forward (w_j >= 0) and one with f_j = F_s,j
    backward (w_j <= 0). M is positive definite where B is, so the solution is unique (Gauss's
    principle of least constraint).

    A primal active-set method (Nocedal and Wright, Numerical Optimization, alg. 16.3) from f =
    0, which the bounds allow: each round solves the held joints' block for their torques with
    the others at their bounds; a torque that would leave its bound stops the step there and its
    joint breaks away, and when none does, the joint at a bound that accelerates against its
    friction the most is held again. Then qdd = q0 + B^-1 E f, exactly 0 at the held joints, and
    ``stuck`` marks them. Runs only where the rounds of :func:`stick_slip_solve` ended
    inconsistent: it allocates its scratch. False if a held block is not positive definite."""
    m = 0
    for j in range(n):
        if stuck[j]:
            m += 1
    S = np.empty(m, np.int64)
    m = 0
    for j in range(n):
        if stuck[j]:
            S[m] = j
            m += 1
    X = np.empty((n, m))  # the columns of B^-1 of S
    inverse_columns(L, n, S, m, np.empty(n), np.empty(n), X)
    fs = np.empty(m)
    for r in range(m):
        fs[r] = P[G_SIZE + J_SIZE * S[r] + J_FS]
    f = np.zeros(m)
    side = np.zeros(m, np.int64)  # 0 held, -1 at -F_s, +1 at +F_s
    free = np.empty(m, np.int64)
    A = np.empty((m, m))
    b, z = np.empty(m), np.empty(m)
    for _ in range(4 * m + 8):  # the method ends in a few rounds; the bound guards round-off cycles
        k = 0
        for r in range(m):
            if side[r] == 0:
                free[k] = r
                k += 1
        for a in range(k):  # the held joints' torques with the others at their bounds
            ra = free[a]
            s = -q0[S[ra]]
            for c in range(m):
                if side[c] != 0:
                    s -= X[S[ra], c] * f[c]
            b[a] = s
            for t in range(k):
                A[a, t] = X[S[ra], free[t]]
        if k > 0 and not cholesky_solve(A, k, b, A, z):
            return False
        step, block, block_side = 1.0, -1, 0
        for a in range(k):
            ra = free[a]
            p = z[a] - f[ra]
            if p > 0.0 and f[ra] + p > fs[ra]:
                t = (fs[ra] - f[ra]) / p
                if t < step:
                    step, block, block_side = t, ra, 1
            elif p < 0.0 and f[ra] + p < -fs[ra]:
                t = (-fs[ra] - f[ra]) / p
                if t < step:
                    step, block, block_side = t, ra, -1
        for a in range(k):
            ra = free[a]
            f[ra] += step * (z[a] - f[ra])
        if block >= 0:  # a torque reached its bound: its joint breaks away
            side[block], f[block] = block_side, block_side * fs[block]
            continue
        worst, worst_w = -1, 0.0  # the joint at a bound accelerating against its friction the most
        for r in range(m):
            if side[r] != 0:
                w = q0[S[r]]
                for c in range(m):
                    w += X[S[r], c] * f[c]
                against = w * side[r]  # f = -F_s needs w >= 0, f = +F_s needs w <= 0
                if against > worst_w:
                    worst, worst_w = r, against
        if worst < 0:
            break
        side[worst] = 0
    for j in range(n):
        s = q0[j]
        for c in range(m):
            s += X[j, c] * f[c]
        qdd[j] = s
    for r in range(m):
        stuck[S[r]] = side[r] == 0
        if side[r] == 0:
            qdd[S[r]] = 0.0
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
