"""The envs' per-step bookkeeping, the Reach and Track tasks' step outcomes and the Track and
Contact tasks' paths, compiled: the parts of an env step around the physics that numpy spends
most of a small env's time on (dozens of calls on arrays of one or a few elements), and, for the
paths, a large vector env's too (numpy evaluated every kind of path for every env, then chose).

Their readable twins are the numpy methods of :class:`armgym.envs.base.ArmTask`,
:class:`armgym.envs.reach.ReachTask` and :class:`armgym.envs.track.TrackTask` (``_measure``,
``_observe``, ``_reward_terms``, ``_success``), which the envs use where these do not apply
(pose goals, the Contact task), and :meth:`armgym.envs.trajectories.Paths.evaluate_numpy`; the
tests compare these kernels with them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armgym.dynamics.kernels.common import JIT, PARALLEL_PIPELINE

#: rows of the reward-term array :func:`reach_position` fills: dense terms, or the sparse one (row 0)
REACH_DISTANCE, REACH_CONTROL, REACH_VELOCITY, REACH_SUCCESS, REACH_PRECISION = 0, 1, 2, 3, 4
REACH_SPARSE = 0
REACH_TERMS = 5
#: those rows by the name the numpy methods give each term
REACH_ROWS = {
    "distance": REACH_DISTANCE,
    "control": REACH_CONTROL,
    "velocity": REACH_VELOCITY,
    "success": REACH_SUCCESS,
    "precision": REACH_PRECISION,
    "sparse": REACH_SPARSE,
}


@njit(**JIT)
def saturation(action, count):
    """``count[i]``: the entries of row i of ``action`` (N, n) outside [-1, 1]; returns their total
    (0 in the common case: the action needs no clipping)."""
    total = 0
    for i in range(action.shape[0]):
        c = 0
        for v in action[i]:
            if v > 1.0 or v < -1.0:
                c += 1
        count[i] = c
        total += c
    return total


@njit(**JIT)
def tick(t, max_steps, truncated):
    """One env step of the clocks ``t`` (N,) (in place), and ``truncated[i]``: t[i] has reached
    ``max_steps``."""
    for i in range(t.shape[0]):
        t[i] += 1
        truncated[i] = t[i] >= max_steps


@njit(**JIT)
def reach_position(
    tools, features, goal, action, weights, tolerance, sparse, obs, reward, distance, success, terms
):
    """One Reach step's outcome for N envs with position goals: ``obs`` (N, F + 6) = (joint
    features (N, F), tool position p, goal - p), ``distance`` |goal - p| [m], ``success`` (distance
    < ``tolerance``), the reward terms ``terms`` (REACH_TERMS, N) (dense: -w_d |goal - p|,
    -w_u |a|^2, -w_v |qd / qd_max|^2 from the features' last n entries, w_s success,
    w_p exp(-|goal - p| / s), with ``weights`` = (w_d, w_u, w_v, w_s, w_p, s); ``sparse``: success
    - 1 in row REACH_SPARSE); ``reward`` (N,): the sum of the terms (in that order, the
    zero-weight velocity, precision and success terms left out). Every result is an output (a
    returned array costs numba's boxing, about half a microsecond of a single env's step)."""
    N, F = features.shape
    n = action.shape[1]
    w_d, w_u, w_v, w_s = weights[0], weights[1], weights[2], weights[3]
    w_p, scale = weights[4], weights[5]
    for i in range(N):
        for k in range(F):
            obs[i, k] = features[i, k]
        d2 = 0.0
        for c in range(3):
            p = tools[i, c, 3]
            e = goal[i, c] - p
            obs[i, F + c] = p
            obs[i, F + 3 + c] = e
            d2 += e * e
        d = np.sqrt(d2)
        distance[i] = d
        ok = d < tolerance
        success[i] = ok
        if sparse:
            terms[REACH_SPARSE, i] = (1.0 if ok else 0.0) - 1.0
            reward[i] = terms[REACH_SPARSE, i]
            continue
        u2 = 0.0
        for j in range(n):
            u2 += action[i, j] * action[i, j]
        v2 = 0.0
        for j in range(F - n, F):
            v2 += features[i, j] * features[i, j]
        terms[REACH_DISTANCE, i] = d * -w_d
        terms[REACH_CONTROL, i] = u2 * -w_u
        terms[REACH_VELOCITY, i] = -w_v * v2
        terms[REACH_SUCCESS, i] = w_s * (1.0 if ok else 0.0)
        terms[REACH_PRECISION, i] = w_p * np.exp(-d / scale) if w_p != 0.0 else 0.0
        reward[i] = terms[REACH_DISTANCE, i] + terms[REACH_CONTROL, i]
        if w_v != 0.0:
            reward[i] += terms[REACH_VELOCITY, i]
        if w_p != 0.0:
            reward[i] += terms[REACH_PRECISION, i]
        if w_s != 0.0:
            reward[i] += terms[REACH_SUCCESS, i]


#: path kinds of :func:`path_references` (``armgym.envs.trajectories.KINDS`` order)
PATH_CIRCLE, PATH_FIGURE_EIGHT, PATH_LINE = 0, 1, 2


@njit(inline="always", **JIT)
def path_point(i, k, kind, start, u, v, size, period, phase, t, pos, vel, acc):
    """Path i at its time t[i, k] [s]: position [m], velocity [m/s] and acceleration [m/s^2]
    into row (i, k) of ``pos``, ``vel``, ``acc``. The in-plane coordinates (a, b) along (u, v)
    are those of the circle through ``start`` (phase ph), the figure-eight (r sin th,
    r sin th cos th) or the line r s(tau) along u with the quintic timing law s(tau) = 10 tau^3 -
    15 tau^4 + 6 tau^5, tau = t / period (at rest outside the move). Indexed, never viewed: a
    view of a row costs numba tens of nanoseconds, as much as the point's arithmetic."""
    r, T, ph, tk = size[i], period[i], phase[i], t[i, k]
    w = 2 * np.pi / T
    th = w * tk
    if kind[i] == PATH_CIRCLE:
        c, s = np.cos(th + ph), np.sin(th + ph)
        a, b = r * (c - np.cos(ph)), r * (s - np.sin(ph))
        da, db = -r * w * s, r * w * c
        dda, ddb = -r * w**2 * c, -r * w**2 * s
    elif kind[i] == PATH_FIGURE_EIGHT:
        s1, c1, s2, c2 = np.sin(th), np.cos(th), np.sin(2 * th), np.cos(2 * th)
        a, b = r * s1, r * s1 * c1
        da, db = r * w * c1, r * w * c2
        dda, ddb = -r * w**2 * s1, -2 * r * w**2 * s2
    else:
        tau = min(max(tk / T, 0.0), 1.0)
        inside = tk > 0 and tk < T
        s = tau**3.0 * (10 - 15 * tau + 6 * tau**2)
        ds = (30 * tau**2 * (1 - tau) ** 2 if inside else 0.0) / T
        dds = (60 * tau * (1 - tau) * (1 - 2 * tau) if inside else 0.0) / T**2
        a, b, da, db, dda, ddb = r * s, 0.0, r * ds, 0.0, r * dds, 0.0
    for c in range(3):
        pos[i, k, c] = start[i, c] + a * u[i, c] + b * v[i, c]
        vel[i, k, c] = da * u[i, c] + db * v[i, c]
        acc[i, k, c] = dda * u[i, c] + ddb * v[i, c]


@njit(**JIT)
def path_references(kind, start, u, v, size, period, phase, t, pos, vel, acc):
    """N paths (the arrays of ``armgym.envs.trajectories.Paths``) at times t (N, K) [s]: their
    positions, velocities and accelerations into ``pos``, ``vel``, ``acc`` (N, K, 3), each path
    evaluated as its own kind only (:func:`path_point`), on one thread."""
    for i in range(t.shape[0]):
        for k in range(t.shape[1]):
            path_point(i, k, kind, start, u, v, size, period, phase, t, pos, vel, acc)


@njit(**PARALLEL_PIPELINE)
def path_references_parallel(kind, start, u, v, size, period, phase, t, pos, vel, acc):
    """:func:`path_references` on numba's threads (for a large vector env)."""
    for i in prange(t.shape[0]):
        for k in range(t.shape[1]):
            path_point(i, k, kind, start, u, v, size, period, phase, t, pos, vel, acc)


#: rows of the reward-term array :func:`track_outcome` fills: dense terms, or the sparse one (row 0)
TRACK_TRACKING, TRACK_CONTROL, TRACK_PRECISION, TRACK_SUCCESS = 0, 1, 2, 3
TRACK_SPARSE = 0
TRACK_TERMS = 4
#: those rows by the name the numpy methods give each term
TRACK_ROWS = {
    "tracking": TRACK_TRACKING,
    "control": TRACK_CONTROL,
    "precision": TRACK_PRECISION,
    "success": TRACK_SUCCESS,
    "sparse": TRACK_SPARSE,
}


@njit(**JIT)
def track_outcome(
    tools, features, pos, vel, action, weights, tolerance, sparse, obs, reward, error, success, terms
):
    """One Track step's outcome for N envs from the paths' points now and previewed, ``pos`` and
    ``vel`` (N, 1 + K, 3) (:func:`path_references`): ``obs`` (N, F + 9 + 3 K) = (joint features,
    tool position p, r - p, the reference velocity, the previewed r_k - p), ``error`` |r - p| [m],
    ``success`` (error < ``tolerance``) and the reward terms ``terms`` (TRACK_TERMS, N) (dense:
    -w_t |r - p|, -w_u |a|^2, w_p exp(-|r - p| / s), w_s success, with ``weights`` = (w_t, w_u,
    w_p, w_s, s); ``sparse``: success - 1 in row TRACK_SPARSE); ``reward`` (N,): the sum of the
    terms in that order (the zero-weight precision and success terms left out)."""
    N, F = features.shape
    K1 = pos.shape[1]
    n = action.shape[1]
    w_t, w_u, w_p, w_s, scale = weights[0], weights[1], weights[2], weights[3], weights[4]
    for i in range(N):
        for k in range(F):
            obs[i, k] = features[i, k]
        e2 = 0.0
        for c in range(3):
            p = tools[i, c, 3]
            d = pos[i, 0, c] - p
            obs[i, F + c] = p
            obs[i, F + 3 + c] = d
            obs[i, F + 6 + c] = vel[i, 0, c]
            e2 += d * d
            for k in range(1, K1):
                obs[i, F + 9 + 3 * (k - 1) + c] = pos[i, k, c] - p
        e = np.sqrt(e2)
        error[i] = e
        ok = e < tolerance
        success[i] = ok
        if sparse:
            terms[TRACK_SPARSE, i] = (1.0 if ok else 0.0) - 1.0
            reward[i] = terms[TRACK_SPARSE, i]
            continue
        u2 = 0.0
        for j in range(n):
            u2 += action[i, j] * action[i, j]
        terms[TRACK_TRACKING, i] = -w_t * e
        terms[TRACK_CONTROL, i] = -w_u * u2
        terms[TRACK_PRECISION, i] = w_p * np.exp(-e / scale) if w_p != 0.0 else 0.0
        terms[TRACK_SUCCESS, i] = w_s * (1.0 if ok else 0.0)
        reward[i] = terms[TRACK_TRACKING, i] + terms[TRACK_CONTROL, i]
        if w_p != 0.0:
            reward[i] += terms[TRACK_PRECISION, i]
        if w_s != 0.0:
            reward[i] += terms[TRACK_SUCCESS, i]


#: rows of the reward-term array :func:`contact_outcome` fills: dense terms, or the sparse one (row 0)
CONTACT_TRACKING, CONTACT_FORCE, CONTACT_CONTROL, CONTACT_APPROACH, CONTACT_SUCCESS = 0, 1, 2, 3, 4
CONTACT_SPARSE = 0
CONTACT_TERMS = 5
#: those rows by the name the numpy methods give each term
CONTACT_ROWS = {
    "tracking": CONTACT_TRACKING,
    "force": CONTACT_FORCE,
    "control": CONTACT_CONTROL,
    "approach": CONTACT_APPROACH,
    "success": CONTACT_SUCCESS,
    "sparse": CONTACT_SPARSE,
}


@njit(**JIT)
def contact_outcome(
    tools,
    features,
    pos,
    wrench,
    normal,
    point,
    action,
    weights,
    sparse,
    obs,
    reward,
    tracking,
    force,
    success,
    terms,
):
    """One Contact step's outcome for N envs from the paths' points now and previewed ``pos``
    (N, 1 + K, 3) (:func:`path_references`), the wrenches h (N, 6) the tools exert and the
    surfaces (unit ``normal``, a ``point`` on each, (N, 3)): ``obs`` (N, F + 14 + 3 K) = (joint
    features, tool position p, r - p, the previewed r_k - p, depth (point - p) . n, h, f_d),
    ``tracking`` the error along the surface |(r - p) - ((r - p) . n) n| [m], ``force`` the normal
    force f_n = -h[:3] . n [N], ``success`` (tracking error < tol and |f_n - f_d| < 0.2 f_d) and the
    reward terms ``terms`` (CONTACT_TERMS, N) (dense: -w_t tracking error, -w_f |f_n - f_d| / f_d,
    -w_u |a|^2, -w_a max(-depth, 0) k / f_d, w_s success, with ``weights`` = (w_t, w_f, w_u, w_a,
    w_s, f_d, k, tol); ``sparse``: success - 1 in row CONTACT_SPARSE); ``reward`` (N,): the sum
    of the terms in that order (the zero-weight approach and success terms left out)."""
    N, F = features.shape
    K1 = pos.shape[1]
    n = action.shape[1]
    w_t, w_f, w_u, w_a, w_s = weights[0], weights[1], weights[2], weights[3], weights[4]
    f_d, k_s, tolerance = weights[5], weights[6], weights[7]
    for i in range(N):
        for k in range(F):
            obs[i, k] = features[i, k]
        n0, n1, n2 = normal[i, 0], normal[i, 1], normal[i, 2]
        p0, p1, p2 = tools[i, 0, 3], tools[i, 1, 3], tools[i, 2, 3]
        d0, d1, d2 = pos[i, 0, 0] - p0, pos[i, 0, 1] - p1, pos[i, 0, 2] - p2
        obs[i, F], obs[i, F + 1], obs[i, F + 2] = p0, p1, p2
        obs[i, F + 3], obs[i, F + 4], obs[i, F + 5] = d0, d1, d2
        for k in range(1, K1):
            b = F + 6 + 3 * (k - 1)
            obs[i, b], obs[i, b + 1], obs[i, b + 2] = pos[i, k, 0] - p0, pos[i, k, 1] - p1, pos[i, k, 2] - p2
        b = F + 6 + 3 * (K1 - 1)
        depth = (point[i, 0] - p0) * n0 + (point[i, 1] - p1) * n1 + (point[i, 2] - p2) * n2
        obs[i, b] = depth
        for c in range(6):
            obs[i, b + 1 + c] = wrench[i, c]
        obs[i, b + 7] = f_d
        f_n = -(wrench[i, 0] * n0 + wrench[i, 1] * n1 + wrench[i, 2] * n2)
        dn = d0 * n0 + d1 * n1 + d2 * n2
        t0, t1, t2 = d0 - dn * n0, d1 - dn * n1, d2 - dn * n2
        e = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
        force_error = abs(f_n - f_d)
        tracking[i], force[i] = e, f_n
        ok = e < tolerance and force_error < 0.2 * f_d
        success[i] = ok
        if sparse:
            terms[CONTACT_SPARSE, i] = (1.0 if ok else 0.0) - 1.0
            reward[i] = terms[CONTACT_SPARSE, i]
            continue
        u2 = 0.0
        for j in range(n):
            u2 += action[i, j] * action[i, j]
        terms[CONTACT_TRACKING, i] = -w_t * e
        terms[CONTACT_FORCE, i] = -w_f * force_error / f_d
        terms[CONTACT_CONTROL, i] = -w_u * u2
        terms[CONTACT_APPROACH, i] = -w_a * max(-depth, 0.0) * (k_s / f_d) if w_a != 0.0 else 0.0
        terms[CONTACT_SUCCESS, i] = w_s * (1.0 if ok else 0.0)
        reward[i] = terms[CONTACT_TRACKING, i] + terms[CONTACT_FORCE, i] + terms[CONTACT_CONTROL, i]
        if w_a != 0.0:
            reward[i] += terms[CONTACT_APPROACH, i]
        if w_s != 0.0:
            reward[i] += terms[CONTACT_SUCCESS, i]
