"""cos and sin of a joint angle, written so that LLVM can compute them for 16 states at once.

The lanes (:mod:`~armgym.dynamics.kernels.lanes`) compute each joint's cos and sin for a block
of states. A call of the C library's ``sincos`` per state cannot be vectorised: on the PUMA 560's
Reach env at 4096 envs it was 16 % of the kernels' time (``perf``, one thread). :func:`sincos`
is branch-free for |x| <= :data:`REDUCED` (one select aside): the reduction x = k pi/2 + r by
pi/2 in four parts (Cody and Waite; the first three have 33 significant bits, so k * part is
exact for |k| < 2^20), then the minimax polynomials of fdlibm's ``__kernel_sin`` and
``__kernel_cos`` on [-pi/4, pi/4] (Sun Microsystems, 1993, as in FreeBSD's msun: "Permission to
use, copy, modify, and distribute this software is freely granted, provided that this notice is
preserved"), and the quadrant of k. Beyond :data:`REDUCED`, and for inf and NaN, it is the C
library's. Measured against 120-bit references (``tests/dynamics/test_trig.py``) on random
angles in +-4, +-1000 and +-1e5 and on the doubles nearest the multiples of pi/2: at most 1.6 ulp
(the C library 0.56), an absolute error of at most 1.2e-16, cos 0 = 1 and sin 0 = 0 exactly.

Every kernel takes its joints' cos and sin from here, the per-state code and the lanes alike, and
both store them before the link frames read them (``kinematics.frames``, ``lanes.lane_frames``), so
the lanes' results stay the per-state kernels' bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from armgym.dynamics.kernels.common import JIT

#: |x| up to which :func:`sincos_reduced` holds (|k| <= 2^16, far inside the 2^20 the split needs)
REDUCED = 1e5
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00  # the first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11  # the next 33
_PIO2_3 = 2.02226624871116645580e-21  # the next 33
_PIO2_3T = 8.47842766036889956997e-32  # pi/2 - (_PIO2_1 + _PIO2_2 + _PIO2_3)
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(inline="always", **JIT)
def sincos_reduced(x0):
    """(cos x0, sin x0) for |x0| <= :data:`REDUCED`; any other x0 (inf and NaN included) gives
    (1, 0), for the caller to replace (:func:`sincos`). No branch: a loop over lanes of it
    vectorises."""
    x = x0 if abs(x0) <= REDUCED else 0.0
    k = np.rint(x * _INV_PIO2)
    r = x - k * _PIO2_1
    r = r - k * _PIO2_2
    r = r - k * _PIO2_3
    r = r - k * _PIO2_3T
    z = r * r
    s = r + z * r * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6))))))
    q = np.int64(k)
    odd = (q & 1) != 0
    sn = c if odd else s
    cs = s if odd else c
    sn = -sn if (q & 2) != 0 else sn
    cs = -cs if ((q + 1) & 2) != 0 else cs
    return cs, sn


@njit(inline="always", **JIT)
def sincos(x):
    """(cos x, sin x): :func:`sincos_reduced` where it holds, else the C library's."""
    if abs(x) <= REDUCED:
        return sincos_reduced(x)
    return np.cos(x), np.sin(x)
