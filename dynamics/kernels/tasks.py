"""The envs' per-step bookkeeping and the Reach task's step, compiled: the parts of an env step
around the physics that numpy spends most of a small env's time on (dozens of calls on arrays of
one or a few elements).

Their readable twins are the numpy methods of :class:`armgym.envs.base.ArmTask` and
:class:`armgym.envs.reach.ReachTask` (``_measure``, ``_observe``, ``_reward_terms``, ``_success``),
which the envs use where these do not apply (pose goals, the other tasks) and which the tests
compare these kernels with.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from armgym.dynamics.kernels.common import JIT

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
def reach_position(tools, features, goal, action, weights, tolerance, sparse, obs, distance, success, terms):
    """One Reach step's outcome for N envs with position goals: ``obs`` (N, F + 6) = (joint
    features (N, F), tool position p, goal - p), ``distance`` |goal - p| [m], ``success`` (distance
    < ``tolerance``), the reward terms ``terms`` (REACH_TERMS, N) (dense: -w_d |goal - p|,
    -w_u |a|^2, -w_v |qd / qd_max|^2 from the features' last n entries, w_s success,
    w_p exp(-|goal - p| / s), with ``weights`` = (w_d, w_u, w_v, w_s, w_p, s); ``sparse``: success
    - 1 in row REACH_SPARSE); returns the reward (N,), the sum of the terms (in that order, the
    zero-weight velocity, precision and success terms left out)."""
    N, F = features.shape
    n = action.shape[1]
    w_d, w_u, w_v, w_s = weights[0], weights[1], weights[2], weights[3]
    w_p, scale = weights[4], weights[5]
    reward = np.empty(N)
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
    return reward
