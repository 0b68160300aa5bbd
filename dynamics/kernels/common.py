"""What every kernel shares: numba options, status codes, the workspace, small vector helpers."""

from __future__ import annotations

import warnings
from collections import namedtuple

import numpy as np
from numba import njit
from numba.core.errors import NumbaPerformanceWarning

#: numba options of every kernel: cached, numpy's float semantics, and fused multiply-add (each
#: a * b + c rounded once; no other fast-math liberty, so NaN and inf stay detectable). FMA made
#: the batched forward dynamics about 9 % faster.
JIT = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}
#: options of the kernels compiled out of line that inline the per-state code (the batch drivers,
#: the simulation's slow paths, the derivatives): numba's parallel pipeline, even without a
#: parallel loop. Its passes over the inlined code made them run 1.5x to 2.5x faster on one
#: thread than numba's default pipeline (measured while another job shared the CPUs: the serial
#: forward-dynamics driver, two-link 725 -> 352 ns per state, PUMA 560 1075 -> 731 ns; the
#: threaded drivers were already compiled so). Numba's warning that such a kernel has no parallel
#: loop is silenced for these files.
PARALLEL_PIPELINE = {**JIT, "parallel": True}
warnings.filterwarnings(
    "ignore",
    message=r"(?s)\s*The keyword argument 'parallel=True' was specified but no transformation.*"
    r"File \"[^\"]*dynamics[/\\]kernels[/\\]\w+\.py\"",
    category=NumbaPerformanceWarning,
)
STATUS_OK = 0
STATUS_NOT_PD = 1  # inertia matrix not positive definite
STATUS_NONFINITE = 2  # state or result not finite
STATUS_EXPLODED = 3  # |qd| beyond the bound given to the simulation kernel
STATUS_OUT_OF_RANGE = 4  # q outside the bounds given to the simulation kernel
STATUS_BAD_INPUT = 10  # + index of the first non-finite argument (q, qd, tau/qdd, h)

#: the scratch arrays of one state's computation (n joints); a driver allocates one per thread
Workspace = namedtuple(
    "Workspace",
    [
        "R",  # (n, 3, 3) link rotations in the base frame
        "o",  # (n, 3) link origins
        "z",  # (n, 3) joint axes
        "p",  # (n, 3) joint origins
        "pe",  # (3,) tool point
        "trig",  # (n, 2) cos and sin of each joint's DH angle theta (theta0 + q_j if revolute)
        "S",  # (n, 6) joint motion subspaces (s_w, s_v) about the base origin
        "inertia",  # (n, 10) spatial inertia of each body about the base origin: m, h(3), IO(6 sym)
        "vel",  # (n, 6) body velocities (Newton-Euler forward pass)
        "acc",  # (n, 6) body accelerations
        "frc",  # (n, 6) body forces (backward pass)
        "B",  # (n, n) inertia matrix
        "L",  # (n, n) Cholesky factors
        "rhs",  # (n,) right-hand side of B qdd = rhs
        "x",  # (n,) solution / scratch vector
        "e",  # (n,) scratch vector
        "A",  # (n, n) a reduced matrix (stick-slip, impulsive stops)
        "X",  # (n, n) columns of B^-1 (impulsive stops)
        "idx",  # (n,) index list (stick-slip: the sliding joints)
        "idx2",  # (n,) index list (impulsive stops: the stopped joints)
        "stuck",  # (n,) bool: joint held by static friction
        "steps",  # (14, max(n, 6)) the integrator's scratch rows (named in ``simulation``)
    ],
)


@njit(**JIT)
def workspace(n):
    """A fresh :data:`Workspace` for an n-joint model."""
    return Workspace(
        np.empty((n, 3, 3)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty((n, 3)),
        np.empty(3),
        np.empty((n, 2)),
        np.empty((n, 6)),
        np.empty((n, 10)),
        np.empty((n, 6)),
        np.empty((n, 6)),
        np.empty((n, 6)),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n),
        np.empty(n),
        np.empty(n),
        np.empty((n, n)),
        np.empty((n, n)),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.int64),
        np.empty(n, dtype=np.bool_),
        np.empty((14, max(n, 6))),
    )


@njit(inline="always", **JIT)
def all_finite(a):
    """True when every element of the 1-D array ``a`` is finite."""
    for v in a:
        if not np.isfinite(v):
            return False
    return True


@njit(inline="always", **JIT)
def input_status(q, qd, x, h, has_h):
    """STATUS_OK, or STATUS_BAD_INPUT + the index of the first non-finite argument."""
    if not all_finite(q):
        return STATUS_BAD_INPUT
    if not all_finite(qd):
        return STATUS_BAD_INPUT + 1
    if not all_finite(x):
        return STATUS_BAD_INPUT + 2
    if has_h and not all_finite(h):
        return STATUS_BAD_INPUT + 3
    return STATUS_OK


@njit(inline="always", **JIT)
def cross(a0, a1, a2, b0, b1, b2):
    """a x b, component by component."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(inline="always", **JIT)
def dot3(a0, a1, a2, b0, b1, b2):
    """a . b, component by component."""
    return a0 * b0 + a1 * b1 + a2 * b2
