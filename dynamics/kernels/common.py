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


@njit(inline="always", **JIT)
def crm(a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5):
    """Motion cross product a x b = (a_w x b_w, a_w x b_v + a_v x b_w)."""
    c0, c1, c2 = cross(a0, a1, a2, b0, b1, b2)
    d0, d1, d2 = cross(a0, a1, a2, b3, b4, b5)
    e0, e1, e2 = cross(a3, a4, a5, b0, b1, b2)
    return c0, c1, c2, d0 + e0, d1 + e1, d2 + e2


@njit(inline="always", **JIT)
def crf(a0, a1, a2, a3, a4, a5, f0, f1, f2, f3, f4, f5):
    """Force cross product a x* f = (a_w x f_n + a_v x f_f, a_w x f_f)."""
    c0, c1, c2 = cross(a0, a1, a2, f0, f1, f2)
    d0, d1, d2 = cross(a3, a4, a5, f3, f4, f5)
    e0, e1, e2 = cross(a0, a1, a2, f3, f4, f5)
    return c0 + d0, c1 + d1, c2 + d2, e0, e1, e2


@njit(inline="always", **JIT)
def spatial_inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, x0, x1, x2, x3, x4, x5):
    """I x for the spatial inertia (mass m, first moment h, inertia IO about the base origin) and
    the motion vector x = (x_w, x_v): (IO x_w + h x x_v, m x_v - h x x_w)."""
    c0, c1, c2 = cross(h0, h1, h2, x3, x4, x5)
    d0, d1, d2 = cross(h0, h1, h2, x0, x1, x2)
    return (
        Ixx * x0 + Ixy * x1 + Ixz * x2 + c0,
        Ixy * x0 + Iyy * x1 + Iyz * x2 + c1,
        Ixz * x0 + Iyz * x1 + Izz * x2 + c2,
        m * x3 - d0,
        m * x4 - d1,
        m * x5 - d2,
    )


@njit(inline="always", **JIT)
def inertial_force(
    m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, v0, v1, v2, v3, v4, v5, a0, a1, a2, a3, a4, a5
):
    """The force I a + v x* (I v) that gives a body of spatial inertia I (as in
    :func:`spatial_inertia_times`) moving with velocity v the acceleration a (motion vectors):
    Newton-Euler's body force, the momentum I v first."""
    L0, L1, L2, L3, L4, L5 = spatial_inertia_times(
        m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, v0, v1, v2, v3, v4, v5
    )
    f0, f1, f2, f3, f4, f5 = spatial_inertia_times(
        m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, a0, a1, a2, a3, a4, a5
    )
    x0, x1, x2, y0, y1, y2 = crf(v0, v1, v2, v3, v4, v5, L0, L1, L2, L3, L4, L5)
    return f0 + x0, f1 + x1, f2 + x2, f3 + y0, f4 + y1, f5 + y2


@njit(inline="always", **JIT)
def inertia_times(Ib, j, x0, x1, x2, x3, x4, x5):
    """:func:`spatial_inertia_times` for body j's row of ``Ib`` (m, h, IO xx yy zz xy xz yz)."""
    return spatial_inertia_times(
        Ib[j, 0],
        Ib[j, 1],
        Ib[j, 2],
        Ib[j, 3],
        Ib[j, 4],
        Ib[j, 5],
        Ib[j, 6],
        Ib[j, 7],
        Ib[j, 8],
        Ib[j, 9],
        x0,
        x1,
        x2,
        x3,
        x4,
        x5,
    )
