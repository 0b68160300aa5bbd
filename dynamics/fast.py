"""Compiled (numba) kernels: recursive Newton-Euler, composite-rigid-body inertia matrix,
forward dynamics with Coulomb stick-slip, and the integrator loop.

These are the fast path behind :mod:`armgym.dynamics.lagrangian`'s public functions. The readable
reference is the Lagrangian code in that module (eq. 7.32, Christoffel symbols); tests check that
both agree for every robot in the library.

All quantities are in the base frame, as spatial vectors about its origin: motion (omega, v_O),
force (moment about O, force). A body's spatial inertia about O is built from its parameters
(m, first moment h and inertia Ibar about its own frame origin, see :mod:`parameters`). Rotor j,
carried by body j-1, adds its axial inertia Im z_j z_j^T to that body, the spin couple
d/dt(Im kr qd_j z_j) to its force, and kr Im (z_j . omegadot_{j-1} + kr qdd_j) to tau_j
(Siciliano et al. 2009, eq. 7.107-7.111).

Model parameters arrive as one flat array (``parameters.pack``) to keep the call overhead small;
its layout and those of the simulation's records are named in :mod:`armgym.dynamics.layout`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armgym.dynamics.layout import (
    CONTROL_POSITION,
    CONTROL_TORQUE,
    CTRL_KD,
    CTRL_KP,
    CTRL_Q_HIGH,
    CTRL_Q_LOW,
    CTRL_QD_BOUND,
    CTRL_TAU_MAX,
    G_BASE,
    G_GRAV,
    G_SIZE,
    G_TOOL,
    J_A,
    J_CA,
    J_D,
    J_FS,
    J_FV,
    J_H,
    J_I,
    J_IM,
    J_KR,
    J_M,
    J_MOD,
    J_REV,
    J_SA,
    J_SIZE,
    J_THETA,
    PLANE_ACTIVE,
    PLANE_DAMPING,
    PLANE_FRICTION,
    PLANE_NORMAL,
    PLANE_POINT,
    PLANE_STIFFNESS,
)

STATUS_OK = 0
STATUS_NOT_PD = 1  # inertia matrix not positive definite
STATUS_NONFINITE = 2  # state or result not finite
STATUS_EXPLODED = 3  # |qd| beyond the bound given to the simulation kernel
STATUS_OUT_OF_RANGE = 4  # q outside the bounds given to the simulation kernel
STATUS_BAD_INPUT = 10  # + index of the first non-finite argument (q, qd, tau/qdd, h)

PARALLEL_MIN_BATCH = 64

#: numba options of every kernel: cached, numpy's float semantics, and fused multiply-add (each
#: a * b + c rounded once; no other fast-math liberty, so NaN and inf stay detectable). FMA made
#: the batched forward dynamics about 9 % faster.
_JIT = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}}


def pick(parallel, serial, N: int):
    """The parallel driver for batches of at least PARALLEL_MIN_BATCH states, else the serial one."""
    return parallel if N >= PARALLEL_MIN_BATCH else serial


@njit(inline="always", **_JIT)
def all_finite(a):
    """True if every entry of the 1-D array ``a`` is finite (cheaper than numpy for small arrays)."""
    for x in a:
        if not np.isfinite(x):
            return False
    return True


@njit(inline="always", **_JIT)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(**_JIT)
def _workspace(n):
    return (
        np.empty((n, 3, 3)),  # R: link rotations
        np.empty((n, 3)),  # o: link origins
        np.empty((n, 3)),  # z: joint axes
        np.empty((n, 3)),  # p: joint origins
        np.empty(3),  # pe: tool point
        np.empty((n, 6)),  # vel
        np.empty((n, 6)),  # acc
        np.empty((n, 6)),  # frc
        np.empty((n, 10)),  # spatial inertia of each body: m, h(3), IO(6 sym)
        np.empty((n, n)),  # B
        np.empty((n, n)),  # L (Cholesky) / scratch
        np.empty(n),  # rhs
        np.empty(n),  # scratch vector
        np.empty(n, dtype=np.int64),  # index list
        np.empty((n, n)),  # X: columns of B^-1 (impulsive stops)
        np.empty((n, n)),  # A: reduced matrix
        np.empty(n),  # scratch vector 2
        np.empty(n, dtype=np.int64),  # index list 2
        np.empty(n, dtype=np.bool_),  # stuck flags
        np.empty((n, 6)),  # S: joint motion subspaces (s_w, s_v) about the base origin
    )


@njit(inline="always", **_JIT)
def _kinematics(P, n, q, R, o, z, p, pe, S):
    """Link rotations/origins, joint axes/origins, joint motion subspaces and the tool point,
    all in the base frame. The frame before joint j (the base, then link j-1) is carried in
    scalars (r<row><col>, o<row>) and each result is stored once, never read back."""
    r00, r01, r02, o0 = P[G_BASE], P[G_BASE + 1], P[G_BASE + 2], P[G_BASE + 3]
    r10, r11, r12, o1 = P[G_BASE + 4], P[G_BASE + 5], P[G_BASE + 6], P[G_BASE + 7]
    r20, r21, r22, o2 = P[G_BASE + 8], P[G_BASE + 9], P[G_BASE + 10], P[G_BASE + 11]
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        a, ca, sa = P[b + J_A], P[b + J_CA], P[b + J_SA]
        revolute = P[b + J_REV] > 0.5
        if revolute:
            th = P[b + J_THETA] + q[j]
            d = P[b + J_D]
        else:
            th = P[b + J_THETA]
            d = P[b + J_D] + q[j]
        ct, st = np.cos(th), np.sin(th)
        if P[b + J_MOD] > 0.5:
            # joint frame = C Rot_x(alpha) Trans_x(a); link frame = joint frame Rot_z(th) Trans_z(d)
            p0, p1, p2 = o0 + a * r00, o1 + a * r10, o2 + a * r20
            y0, y1, y2 = ca * r01 + sa * r02, ca * r11 + sa * r12, ca * r21 + sa * r22
            z0, z1, z2 = ca * r02 - sa * r01, ca * r12 - sa * r11, ca * r22 - sa * r21
            r00, r01, r02 = ct * r00 + st * y0, ct * y0 - st * r00, z0
            r10, r11, r12 = ct * r10 + st * y1, ct * y1 - st * r10, z1
            r20, r21, r22 = ct * r20 + st * y2, ct * y2 - st * r20, z2
            o0, o1, o2 = p0 + d * z0, p1 + d * z1, p2 + d * z2
        else:
            # joint frame = C; link frame = C Rot_z(th) Trans_z(d) Trans_x(a) Rot_x(alpha)
            p0, p1, p2 = o0, o1, o2
            z0, z1, z2 = r02, r12, r22
            x0, x1, x2 = ct * r00 + st * r01, ct * r10 + st * r11, ct * r20 + st * r21
            y0, y1, y2 = ct * r01 - st * r00, ct * r11 - st * r10, ct * r21 - st * r20
            r00, r01, r02 = x0, ca * y0 + sa * z0, ca * z0 - sa * y0
            r10, r11, r12 = x1, ca * y1 + sa * z1, ca * z1 - sa * y1
            r20, r21, r22 = x2, ca * y2 + sa * z2, ca * z2 - sa * y2
            o0, o1, o2 = o0 + d * z0 + a * x0, o1 + d * z1 + a * x1, o2 + d * z2 + a * x2
        p[j, 0], p[j, 1], p[j, 2] = p0, p1, p2
        z[j, 0], z[j, 1], z[j, 2] = z0, z1, z2
        R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = r00, r01, r02
        R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = r10, r11, r12
        R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = r20, r21, r22
        o[j, 0], o[j, 1], o[j, 2] = o0, o1, o2
        if revolute:
            v0, v1, v2 = _cross(p0, p1, p2, z0, z1, z2)
            S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5] = z0, z1, z2, v0, v1, v2
        else:
            S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5] = 0.0, 0.0, 0.0, z0, z1, z2
    tx, ty, tz = P[G_TOOL + 3], P[G_TOOL + 7], P[G_TOOL + 11]
    pe[0] = r00 * tx + r01 * ty + r02 * tz + o0
    pe[1] = r10 * tx + r11 * ty + r12 * tz + o1
    pe[2] = r20 * tx + r21 * ty + r22 * tz + o2


@njit(inline="always", **_JIT)
def _dot3(a0, a1, a2, b0, b1, b2):
    return a0 * b0 + a1 * b1 + a2 * b2


@njit(inline="always", **_JIT)
def _body_inertias(P, n, R, o, z, Ib):
    """Spatial inertia about the base origin of every augmented body: m, h, IO (xx yy zz xy xz yz)."""
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        m = P[b + J_M]
        a00, a01, a02 = R[j, 0, 0], R[j, 0, 1], R[j, 0, 2]
        a10, a11, a12 = R[j, 1, 0], R[j, 1, 1], R[j, 1, 2]
        a20, a21, a22 = R[j, 2, 0], R[j, 2, 1], R[j, 2, 2]
        # h' = R h_local (first moment about the link origin)
        hx, hy, hz = P[b + J_H], P[b + J_H + 1], P[b + J_H + 2]
        hp0, hp1, hp2 = (
            _dot3(a00, a01, a02, hx, hy, hz),
            _dot3(a10, a11, a12, hx, hy, hz),
            _dot3(a20, a21, a22, hx, hy, hz),
        )
        # W = R Ibar R^T, row by row: t = (row r of R) Ibar, W[r, c] = t . (row c of R)
        i00, i01, i02 = P[b + J_I], P[b + J_I + 1], P[b + J_I + 2]
        i10, i11, i12 = P[b + J_I + 3], P[b + J_I + 4], P[b + J_I + 5]
        i20, i21, i22 = P[b + J_I + 6], P[b + J_I + 7], P[b + J_I + 8]
        t0, t1, t2 = (
            _dot3(a00, a01, a02, i00, i10, i20),
            _dot3(a00, a01, a02, i01, i11, i21),
            _dot3(a00, a01, a02, i02, i12, i22),
        )
        W00, W01, W02 = (
            _dot3(t0, t1, t2, a00, a01, a02),
            _dot3(t0, t1, t2, a10, a11, a12),
            _dot3(t0, t1, t2, a20, a21, a22),
        )
        t0, t1, t2 = (
            _dot3(a10, a11, a12, i00, i10, i20),
            _dot3(a10, a11, a12, i01, i11, i21),
            _dot3(a10, a11, a12, i02, i12, i22),
        )
        W11, W12 = _dot3(t0, t1, t2, a10, a11, a12), _dot3(t0, t1, t2, a20, a21, a22)
        t0, t1, t2 = (
            _dot3(a20, a21, a22, i00, i10, i20),
            _dot3(a20, a21, a22, i01, i11, i21),
            _dot3(a20, a21, a22, i02, i12, i22),
        )
        W22 = _dot3(t0, t1, t2, a20, a21, a22)
        o0, o1, o2 = o[j, 0], o[j, 1], o[j, 2]
        # IO = Ibar_w - (S(h')S(o) + S(o)S(h')) - m S(o)^2, with S(a)S(b) = b a^T - (a.b) I
        ho = hp0 * o0 + hp1 * o1 + hp2 * o2
        oo = o0 * o0 + o1 * o1 + o2 * o2
        Ixx = W00 + 2 * ho - 2 * hp0 * o0 + m * (oo - o0 * o0)
        Iyy = W11 + 2 * ho - 2 * hp1 * o1 + m * (oo - o1 * o1)
        Izz = W22 + 2 * ho - 2 * hp2 * o2 + m * (oo - o2 * o2)
        Ixy = W01 - (hp0 * o1 + o0 * hp1) - m * o0 * o1
        Ixz = W02 - (hp0 * o2 + o0 * hp2) - m * o0 * o2
        Iyz = W12 - (hp1 * o2 + o1 * hp2) - m * o1 * o2
        if j + 1 < n:  # rotor j+1 rides on body j: axial inertia Im z z^T
            bn = G_SIZE + J_SIZE * (j + 1)
            Im = P[bn + J_IM]
            z0, z1, z2 = z[j + 1, 0], z[j + 1, 1], z[j + 1, 2]
            Ixx += Im * z0 * z0
            Iyy += Im * z1 * z1
            Izz += Im * z2 * z2
            Ixy += Im * z0 * z1
            Ixz += Im * z0 * z2
            Iyz += Im * z1 * z2
        Ib[j, 0] = m
        Ib[j, 1] = hp0 + m * o0
        Ib[j, 2] = hp1 + m * o1
        Ib[j, 3] = hp2 + m * o2
        Ib[j, 4], Ib[j, 5], Ib[j, 6] = Ixx, Iyy, Izz
        Ib[j, 7], Ib[j, 8], Ib[j, 9] = Ixy, Ixz, Iyz


@njit(inline="always", **_JIT)
def _motion_subspace(S, j):
    """Joint j's spatial axis s = (s_w, s_v) about the base origin, from ``_kinematics``."""
    return S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5]


@njit(inline="always", **_JIT)
def _rnea(P, n, q, qd, qdd, gravity_scale, ws, tau, has_qdd=True):
    """tau = B qdd + C qd + g (gravity scaled by ``gravity_scale``), friction excluded; with
    ``has_qdd`` False, qdd = 0 and ``qdd`` is not read (the bias C qd + g, with fewer operations:
    the flag is a constant where this is inlined).

    Expects ``_kinematics`` and ``_body_inertias`` to have filled the workspace for this q.
    """
    z, vel, acc, frc, Ib, S = ws[2], ws[5], ws[6], ws[7], ws[8], ws[19]
    vw0 = vw1 = vw2 = vv0 = vv1 = vv2 = 0.0
    aw0 = aw1 = aw2 = 0.0
    av0 = -gravity_scale * P[G_GRAV]
    av1 = -gravity_scale * P[G_GRAV + 1]
    av2 = -gravity_scale * P[G_GRAV + 2]
    for j in range(n):
        sw0, sw1, sw2, sv0, sv1, sv2 = _motion_subspace(S, j)
        qdj, qddj = qd[j], qdd[j] if has_qdd else 0.0
        vw0 += sw0 * qdj
        vw1 += sw1 * qdj
        vw2 += sw2 * qdj
        vv0 += sv0 * qdj
        vv1 += sv1 * qdj
        vv2 += sv2 * qdj
        c0, c1, c2 = _cross(vw0, vw1, vw2, sw0 * qdj, sw1 * qdj, sw2 * qdj)
        aw0 += sw0 * qddj + c0
        aw1 += sw1 * qddj + c1
        aw2 += sw2 * qddj + c2
        d0, d1, d2 = _cross(vw0, vw1, vw2, sv0 * qdj, sv1 * qdj, sv2 * qdj)
        e0, e1, e2 = _cross(vv0, vv1, vv2, sw0 * qdj, sw1 * qdj, sw2 * qdj)
        av0 += sv0 * qddj + d0 + e0
        av1 += sv1 * qddj + d1 + e1
        av2 += sv2 * qddj + d2 + e2
        vel[j, 0], vel[j, 1], vel[j, 2] = vw0, vw1, vw2
        acc[j, 0], acc[j, 1], acc[j, 2] = aw0, aw1, aw2
        m, h0, h1, h2 = Ib[j, 0], Ib[j, 1], Ib[j, 2], Ib[j, 3]
        Ixx, Iyy, Izz, Ixy, Ixz, Iyz = Ib[j, 4], Ib[j, 5], Ib[j, 6], Ib[j, 7], Ib[j, 8], Ib[j, 9]
        # momentum I v = (IO w + h x v, m v - h x w)
        x0, x1, x2 = _cross(h0, h1, h2, vv0, vv1, vv2)
        Ln0 = Ixx * vw0 + Ixy * vw1 + Ixz * vw2 + x0
        Ln1 = Ixy * vw0 + Iyy * vw1 + Iyz * vw2 + x1
        Ln2 = Ixz * vw0 + Iyz * vw1 + Izz * vw2 + x2
        y0, y1, y2 = _cross(h0, h1, h2, vw0, vw1, vw2)
        Lf0, Lf1, Lf2 = m * vv0 - y0, m * vv1 - y1, m * vv2 - y2
        # I a
        x0, x1, x2 = _cross(h0, h1, h2, av0, av1, av2)
        y0, y1, y2 = _cross(h0, h1, h2, aw0, aw1, aw2)
        fn0 = Ixx * aw0 + Ixy * aw1 + Ixz * aw2 + x0
        fn1 = Ixy * aw0 + Iyy * aw1 + Iyz * aw2 + x1
        fn2 = Ixz * aw0 + Iyz * aw1 + Izz * aw2 + x2
        ff0, ff1, ff2 = m * av0 - y0, m * av1 - y1, m * av2 - y2
        # + v x* (I v) = (w x Ln + v x Lf, w x Lf)
        x0, x1, x2 = _cross(vw0, vw1, vw2, Ln0, Ln1, Ln2)
        y0, y1, y2 = _cross(vv0, vv1, vv2, Lf0, Lf1, Lf2)
        fn0 += x0 + y0
        fn1 += x1 + y1
        fn2 += x2 + y2
        x0, x1, x2 = _cross(vw0, vw1, vw2, Lf0, Lf1, Lf2)
        ff0 += x0
        ff1 += x1
        ff2 += x2
        if j + 1 < n:  # spin couple of rotor j+1 carried by body j
            bn = G_SIZE + J_SIZE * (j + 1)
            k = P[bn + J_IM] * P[bn + J_KR]
            zz0, zz1, zz2 = z[j + 1, 0], z[j + 1, 1], z[j + 1, 2]
            x0, x1, x2 = _cross(vw0, vw1, vw2, zz0, zz1, zz2)
            qn, qddn = qd[j + 1], qdd[j + 1] if has_qdd else 0.0
            fn0 += k * (qddn * zz0 + qn * x0)
            fn1 += k * (qddn * zz1 + qn * x1)
            fn2 += k * (qddn * zz2 + qn * x2)
        frc[j, 0], frc[j, 1], frc[j, 2] = fn0, fn1, fn2
        frc[j, 3], frc[j, 4], frc[j, 5] = ff0, ff1, ff2
    for j in range(n - 1, -1, -1):
        sw0, sw1, sw2, sv0, sv1, sv2 = _motion_subspace(S, j)
        t = (
            sw0 * frc[j, 0]
            + sw1 * frc[j, 1]
            + sw2 * frc[j, 2]
            + sv0 * frc[j, 3]
            + sv1 * frc[j, 4]
            + sv2 * frc[j, 5]
        )
        b = G_SIZE + J_SIZE * j
        kr, Im = P[b + J_KR], P[b + J_IM]
        if Im != 0.0:
            zwd = 0.0
            if j > 0:
                zwd = z[j, 0] * acc[j - 1, 0] + z[j, 1] * acc[j - 1, 1] + z[j, 2] * acc[j - 1, 2]
            t += kr * Im * (zwd + kr * qdd[j]) if has_qdd else kr * Im * zwd
        tau[j] = t
        if j > 0:
            for c in range(6):
                frc[j - 1, c] += frc[j, c]


@njit(inline="always", **_JIT)
def _crba(P, n, ws, B, full=True):
    """Inertia matrix B(q) by composite rigid bodies, rotor terms included; only its lower
    triangle unless ``full`` (a constant where this is inlined)."""
    z, Ib, S = ws[2], ws[8], ws[19]
    m = h0 = h1 = h2 = Ixx = Iyy = Izz = Ixy = Ixz = Iyz = 0.0
    for j in range(n - 1, -1, -1):
        m += Ib[j, 0]
        h0 += Ib[j, 1]
        h1 += Ib[j, 2]
        h2 += Ib[j, 3]
        Ixx += Ib[j, 4]
        Iyy += Ib[j, 5]
        Izz += Ib[j, 6]
        Ixy += Ib[j, 7]
        Ixz += Ib[j, 8]
        Iyz += Ib[j, 9]
        sw0, sw1, sw2, sv0, sv1, sv2 = _motion_subspace(S, j)
        x0, x1, x2 = _cross(h0, h1, h2, sv0, sv1, sv2)
        Fn0 = Ixx * sw0 + Ixy * sw1 + Ixz * sw2 + x0
        Fn1 = Ixy * sw0 + Iyy * sw1 + Iyz * sw2 + x1
        Fn2 = Ixz * sw0 + Iyz * sw1 + Izz * sw2 + x2
        y0, y1, y2 = _cross(h0, h1, h2, sw0, sw1, sw2)
        Ff0, Ff1, Ff2 = m * sv0 - y0, m * sv1 - y1, m * sv2 - y2
        # rotor j (on joint j's axis, carried by body j-1): Im kr^2 on the diagonal and
        # Im kr z_j . s_w,k to the left of it
        b = G_SIZE + J_SIZE * j
        c = P[b + J_IM] * P[b + J_KR]
        zc0, zc1, zc2 = c * z[j, 0], c * z[j, 1], c * z[j, 2]
        for k in range(j):
            tw0, tw1, tw2, tv0, tv1, tv2 = _motion_subspace(S, k)
            v = tw0 * (Fn0 + zc0) + tw1 * (Fn1 + zc1) + tw2 * (Fn2 + zc2) + tv0 * Ff0 + tv1 * Ff1 + tv2 * Ff2
            B[j, k] = v
            if full:
                B[k, j] = v
        B[j, j] = sw0 * Fn0 + sw1 * Fn1 + sw2 * Fn2 + sv0 * Ff0 + sv1 * Ff1 + sv2 * Ff2 + c * P[b + J_KR]


@njit(inline="always", **_JIT)
def _contact(P, n, ws, h, out):
    """out += J^T h at the tool point (h = [f; mu] in the base frame)."""
    z, p, pe = ws[2], ws[3], ws[4]
    for j in range(n):
        if P[G_SIZE + J_SIZE * j + J_REV] > 0.5:
            c0, c1, c2 = _cross(z[j, 0], z[j, 1], z[j, 2], pe[0] - p[j, 0], pe[1] - p[j, 1], pe[2] - p[j, 2])
            out[j] += c0 * h[0] + c1 * h[1] + c2 * h[2] + z[j, 0] * h[3] + z[j, 1] * h[4] + z[j, 2] * h[5]
        else:
            out[j] += z[j, 0] * h[0] + z[j, 1] * h[1] + z[j, 2] * h[2]


@njit(inline="always", **_JIT)
def _cholesky_solve(A, k, b, L, x):
    """Solve A[:k, :k] x = b[:k] by the square-root-free Cholesky factorisation A = L D L^T;
    returns False if A[:k, :k] is not positive definite.

    ``L`` (k x k scratch) ends with the unit factor below its diagonal, 1 / D on it (no square
    roots, and multiplications instead of divisions) and L D above it.
    """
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
    return True


@njit(**_JIT)
def _stick_slip(P, n, B, rhs, stuck, nstuck, ws, qdd):
    """qdd with the ``stuck`` joints held (qdd_j = 0) while their holding torque stays within
    F_s; the joint that needs the most beyond its level breaks away (friction F_s opposing its
    tendency; ``rhs`` updated) and the rest are solved again. False if B is not positive definite.

    Out of line (not inlined): it runs only when a joint with Coulomb friction is exactly at rest,
    and keeps the common path of :func:`_forward_dynamics` small.
    """
    L, x, idx, A, e = ws[10], ws[12], ws[13], ws[15], ws[16]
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
        if not _cholesky_solve(A, k, e, L, x):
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
    return _cholesky_solve(B, n, rhs, L, qdd)  # every joint broke away


@njit(inline="always", **_JIT)
def _forward_dynamics(P, n, q, qd, tau, h, has_h, ws, qdd):
    """qdd = B^-1 (tau - C qd - g - F_v qd - F_s sgn(qd) - J^T h), Coulomb stick-slip resolved.

    Joints at rest (qd == 0) with Coulomb friction start stuck (:func:`_stick_slip`). Returns a
    status code.
    """
    R, o, z, p, pe = ws[0], ws[1], ws[2], ws[3], ws[4]
    Ib, B, L, rhs, x = ws[8], ws[9], ws[10], ws[11], ws[12]
    _kinematics(P, n, q, R, o, z, p, pe, ws[19])
    _body_inertias(P, n, R, o, z, Ib)
    _rnea(P, n, q, qd, x, 1.0, ws, rhs, False)  # rhs = bias C qd + g for now
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        rhs[j] = tau[j] - rhs[j] - P[b + J_FV] * qd[j]
    if has_h:
        for j in range(n):
            x[j] = 0.0
        _contact(P, n, ws, h, x)
        for j in range(n):
            rhs[j] -= x[j]
    _crba(P, n, ws, B, False)  # the lower triangle is all the solve reads
    # Coulomb: sliding joints get -F_s sgn(qd); resting joints start stuck
    stuck = ws[18]
    nstuck = 0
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
        if not _cholesky_solve(B, n, rhs, L, qdd):
            return STATUS_NOT_PD
    elif not _stick_slip(P, n, B, rhs, stuck, nstuck, ws, qdd):
        return STATUS_NOT_PD
    for j in range(n):
        if not np.isfinite(qdd[j]):
            return STATUS_NONFINITE
    return STATUS_OK


# ----------------------------------------------------------------------------- batch drivers
# Each driver checks its inputs per state (status BAD_INPUT + argument index for a non-finite
# one), writes a status per state and returns how many states failed, so that the caller scans
# nothing in the common case. When has_h is False, H is a (1, 6) dummy.


@njit(inline="always", **_JIT)
def _input_status(q, qd, x, h, has_h):
    if not all_finite(q):
        return STATUS_BAD_INPUT
    if not all_finite(qd):
        return STATUS_BAD_INPUT + 1
    if not all_finite(x):
        return STATUS_BAD_INPUT + 2
    if has_h and not all_finite(h):
        return STATUS_BAD_INPUT + 3
    return STATUS_OK


@njit(**_JIT)
def _chunks(N, nchunk):
    return (N + nchunk - 1) // nchunk


@njit(inline="always", **_JIT)
def _fd_one(P, n, Q, QD, TAU, H, has_h, out, status, i, ws):
    h = H[i] if has_h else H[0]
    q, qd, tau = Q[i], QD[i], TAU[i]
    st = _input_status(q, qd, tau, h, has_h)
    if st == STATUS_OK:
        st = _forward_dynamics(P, n, q, qd, tau, h, has_h, ws, out[i])
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(parallel=True, **_JIT)
def forward_dynamics_batch(P, n, Q, QD, TAU, H, has_h, out, status):
    """out[i] = forward dynamics of state i for a (N, n) batch; status[i] as STATUS_*; returns
    the number of failed states."""
    N = Q.shape[0]
    nchunk = min(N, 64)
    size = _chunks(N, nchunk)
    bad = 0
    for c in prange(nchunk):
        ws = _workspace(n)
        for i in range(c * size, min(N, (c + 1) * size)):
            bad += _fd_one(P, n, Q, QD, TAU, H, has_h, out, status, i, ws)
    return bad


@njit(**_JIT)
def forward_dynamics_serial(P, n, Q, QD, TAU, H, has_h, out, status):
    """Same as :func:`forward_dynamics_batch` on one thread (small batches)."""
    ws = _workspace(n)
    bad = 0
    for i in range(Q.shape[0]):
        bad += _fd_one(P, n, Q, QD, TAU, H, has_h, out, status, i, ws)
    return bad


@njit(inline="always", **_JIT)
def _inverse_dynamics(P, n, q, qd, qdd, h, has_h, with_friction, gravity_scale, ws, tau):
    _kinematics(P, n, q, ws[0], ws[1], ws[2], ws[3], ws[4], ws[19])
    _body_inertias(P, n, ws[0], ws[1], ws[2], ws[8])
    _rnea(P, n, q, qd, qdd, gravity_scale, ws, tau)
    if with_friction:
        for j in range(n):
            b = G_SIZE + J_SIZE * j
            s = 1.0 if qd[j] > 0 else (-1.0 if qd[j] < 0 else 0.0)
            tau[j] += P[b + J_FV] * qd[j] + P[b + J_FS] * s
    if has_h:
        _contact(P, n, ws, h, tau)


@njit(inline="always", **_JIT)
def _id_one(P, n, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status, i, ws):
    h = H[i] if has_h else H[0]
    st = _input_status(Q[i], QD[i], QDD[i], h, has_h)
    if st == STATUS_OK:
        _inverse_dynamics(P, n, Q[i], QD[i], QDD[i], h, has_h, with_friction, gravity_scale, ws, out[i])
        if not all_finite(out[i]):
            st = STATUS_NONFINITE
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(parallel=True, **_JIT)
def inverse_dynamics_batch(P, n, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status):
    """Recursive Newton-Euler inverse dynamics for a (N, n) batch; returns the failure count."""
    N = Q.shape[0]
    nchunk = min(N, 64)
    size = _chunks(N, nchunk)
    bad = 0
    for c in prange(nchunk):
        ws = _workspace(n)
        for i in range(c * size, min(N, (c + 1) * size)):
            bad += _id_one(P, n, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status, i, ws)
    return bad


@njit(**_JIT)
def inverse_dynamics_serial(P, n, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status):
    """Same as :func:`inverse_dynamics_batch` on one thread."""
    ws = _workspace(n)
    bad = 0
    for i in range(Q.shape[0]):
        bad += _id_one(P, n, Q, QD, QDD, H, has_h, with_friction, gravity_scale, out, status, i, ws)
    return bad


@njit(inline="always", **_JIT)
def _crba_one(P, n, Q, out, status, i, ws):
    if not all_finite(Q[i]):
        status[i] = STATUS_BAD_INPUT
        return 1
    _kinematics(P, n, Q[i], ws[0], ws[1], ws[2], ws[3], ws[4], ws[19])
    _body_inertias(P, n, ws[0], ws[1], ws[2], ws[8])
    _crba(P, n, ws, out[i])
    status[i] = STATUS_OK
    return 0


@njit(parallel=True, **_JIT)
def inertia_matrix_batch(P, n, Q, out, status):
    """B(q) by CRBA for a (N, n) batch -> (N, n, n); returns the failure count."""
    N = Q.shape[0]
    nchunk = min(N, 64)
    size = _chunks(N, nchunk)
    bad = 0
    for c in prange(nchunk):
        ws = _workspace(n)
        for i in range(c * size, min(N, (c + 1) * size)):
            bad += _crba_one(P, n, Q, out, status, i, ws)
    return bad


@njit(**_JIT)
def inertia_matrix_serial(P, n, Q, out, status):
    """Same as :func:`inertia_matrix_batch` on one thread."""
    ws = _workspace(n)
    bad = 0
    for i in range(Q.shape[0]):
        bad += _crba_one(P, n, Q, out, status, i, ws)
    return bad


@njit(inline="always", **_JIT)
def _actuate(n, q, qd, u, mode, ctrl, tau):
    """Joint torques from the command u: the torque itself, or a PD law at the simulation rate
    towards a position (mode 1) or velocity (mode 2) target, saturated at the torque limit
    (``ctrl`` rows CTRL_KP, CTRL_KD, CTRL_TAU_MAX)."""
    for j in range(n):
        if mode == CONTROL_TORQUE:
            tau[j] = u[j]
        else:
            if mode == CONTROL_POSITION:
                t = ctrl[CTRL_KP, j] * (u[j] - q[j]) - ctrl[CTRL_KD, j] * qd[j]
            else:
                t = ctrl[CTRL_KD, j] * (u[j] - qd[j])
            tau[j] = min(max(t, -ctrl[CTRL_TAU_MAX, j]), ctrl[CTRL_TAU_MAX, j])


@njit(inline="always", **_JIT)
def _contact_wrench(P, n, q, qd, contact, ws, h):
    """Wrench h (6,) the tool exerts on a compliant plane (what enters as -J^T h).

    ``contact``: the plane record (PLANE_* columns). Penetration delta = (point - p_e) . n;
    normal force f_n = max(0, k delta + d (-v_e . n)) while delta > 0; tangential friction
    mu f_n against the sliding velocity (smoothed below 1 mm/s)."""
    for c in range(6):
        h[c] = 0.0
    _kinematics(P, n, q, ws[0], ws[1], ws[2], ws[3], ws[4], ws[19])
    pe, S = ws[4], ws[19]
    n0, n1, n2 = contact[PLANE_NORMAL], contact[PLANE_NORMAL + 1], contact[PLANE_NORMAL + 2]
    x0, x1, x2 = contact[PLANE_POINT], contact[PLANE_POINT + 1], contact[PLANE_POINT + 2]
    delta = (x0 - pe[0]) * n0 + (x1 - pe[1]) * n1 + (x2 - pe[2]) * n2
    if delta <= 0.0:
        return
    v0 = v1 = v2 = 0.0
    for j in range(n):
        c0, c1, c2 = _cross(S[j, 0], S[j, 1], S[j, 2], pe[0], pe[1], pe[2])
        v0 += (S[j, 3] + c0) * qd[j]
        v1 += (S[j, 4] + c1) * qd[j]
        v2 += (S[j, 5] + c2) * qd[j]
    vn = v0 * n0 + v1 * n1 + v2 * n2
    fn = contact[PLANE_STIFFNESS] * delta - contact[PLANE_DAMPING] * vn
    if fn <= 0.0:
        return
    t0, t1, t2 = v0 - vn * n0, v1 - vn * n1, v2 - vn * n2
    speed = np.sqrt(t0 * t0 + t1 * t1 + t2 * t2 + 1e-6)
    mu = contact[PLANE_FRICTION]
    # force of the surface on the tool, then h = -that
    h[0] = -(fn * n0 - mu * fn * t0 / speed)
    h[1] = -(fn * n1 - mu * fn * t1 / speed)
    h[2] = -(fn * n2 - mu * fn * t2 / speed)


@njit(inline="always", **_JIT)
def _acceleration(P, n, q, qd, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd):
    """qdd at (q, qd) under the command u, the external wrench and the contact plane."""
    tau, h = k[10], k[11, :6]
    _actuate(n, q, qd, u, mode, ctrl, tau)
    use_h = has_h
    if contact[PLANE_ACTIVE] > 0.5:
        _contact_wrench(P, n, q, qd, contact, ws, h)
        if has_h:
            for c in range(6):
                h[c] += h_ext[c]
        use_h = True
    elif has_h:
        for c in range(6):
            h[c] = h_ext[c]
    return _forward_dynamics(P, n, q, qd, tau, h, use_h, ws, qdd)


@njit(**_JIT)
def _step_state(P, n, q, qd, u, h_ext, has_h, dt, substeps, method, mode, ctrl, contact, ws, k):
    """Advance one state by ``substeps`` steps of ``dt``; returns a status code.

    method 0: semi-implicit Euler (qd += dt qdd; q += dt qd); method 1: classic RK4. The command
    is held over the step; torques, PD feedback and contact forces are evaluated at every stage.
    A joint with Coulomb friction whose velocity would reverse within a step is stopped at 0
    instead; the stick-slip test of the next step decides whether it stays.
    """
    qdd = k[0]
    for _ in range(substeps):
        for j in range(n):
            k[5, j] = qd[j]  # velocity before the step
        if method == 0:
            st = _acceleration(P, n, q, qd, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd)
            if st != STATUS_OK:
                return st
            for j in range(n):
                qd[j] += dt * qdd[j]
            if _any_reversal(P, n, qd, k[5]) and not _stop_reversals(P, n, q, qd, k[5], ws):
                return STATUS_NOT_PD
            for j in range(n):
                q[j] += dt * qd[j]
        else:
            q0, qd0 = k[6], k[7]
            for j in range(n):
                q0[j], qd0[j] = q[j], qd[j]
            dq_acc, dqd_acc = k[8], k[9]
            for j in range(n):
                dq_acc[j] = 0.0
                dqd_acc[j] = 0.0
            qs, qds = k[1], k[2]
            for stage in range(4):
                c = 0.0 if stage == 0 else (0.5 if stage < 3 else 1.0)
                if stage == 0:
                    for j in range(n):
                        qs[j], qds[j] = q0[j], qd0[j]
                else:
                    for j in range(n):
                        qs[j] = q0[j] + c * dt * k[3, j]
                        qds[j] = qd0[j] + c * dt * k[4, j]
                st = _acceleration(P, n, qs, qds, u, mode, ctrl, h_ext, has_h, contact, ws, k, qdd)
                if st != STATUS_OK:
                    return st
                w = 1.0 if stage in (0, 3) else 2.0
                for j in range(n):
                    k[3, j] = qds[j]  # derivative of q at this stage
                    k[4, j] = qdd[j]  # derivative of qd at this stage
                    dq_acc[j] += w * qds[j]
                    dqd_acc[j] += w * qdd[j]
            for j in range(n):
                q[j] = q0[j] + dt / 6.0 * dq_acc[j]
                qd[j] = qd0[j] + dt / 6.0 * dqd_acc[j]
            if _any_reversal(P, n, qd, k[5]) and not _stop_reversals(P, n, q, qd, k[5], ws):
                return STATUS_NOT_PD
        for j in range(n):
            if not (np.isfinite(q[j]) and np.isfinite(qd[j])):
                return STATUS_NONFINITE
    return STATUS_OK


@njit(inline="always", **_JIT)
def _any_reversal(P, n, qd, qd_before):
    for j in range(n):
        if P[G_SIZE + J_SIZE * j + J_FS] > 0.0 and qd[j] * qd_before[j] < 0.0:
            return True
    return False


@njit(**_JIT)
def _stop_reversals(P, n, q, qd, qd_before, ws):
    """Stop the Coulomb joints whose velocity reversed during the step, by the joint-space impulse
    that zeroes exactly their velocities: qd+ = qd - B^-1 E (E^T B^-1 E)^-1 E^T qd. It removes
    1/2 qd_S^T (E^T B^-1 E)^-1 qd_S >= 0 of kinetic energy and no other joint is jerked more
    than the inertial coupling requires."""
    idx2 = ws[17]
    k = 0
    for j in range(n):
        if P[G_SIZE + J_SIZE * j + J_FS] > 0.0 and qd[j] * qd_before[j] < 0.0:
            idx2[k] = j
            k += 1
    if k == 0:
        return True
    R, o, z, p, pe, Ib, B, L = ws[0], ws[1], ws[2], ws[3], ws[4], ws[8], ws[9], ws[10]
    X, A, e, y = ws[14], ws[15], ws[16], ws[12]
    _kinematics(P, n, q, R, o, z, p, pe, ws[19])
    _body_inertias(P, n, R, o, z, Ib)
    _crba(P, n, ws, B)
    for c in range(k):
        for j in range(n):
            e[j] = 0.0
        e[idx2[c]] = 1.0
        if not _cholesky_solve(B, n, e, L, y):
            return False
        for j in range(n):
            X[j, c] = y[j]
    for r in range(k):
        for c in range(k):
            A[r, c] = X[idx2[r], c]
        e[r] = qd[idx2[r]]
    if not _cholesky_solve(A, k, e, L, y):
        return False
    for j in range(n):
        for c in range(k):
            qd[j] -= X[j, c] * y[c]
    for r in range(k):
        qd[idx2[r]] = 0.0
    return True


@njit(inline="always", **_JIT)
def _sim_one(P2, n, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, C2, Hout, status, i, ws, k):
    P = P2[i] if P2.shape[0] > 1 else P2[0]
    contact = C2[i] if C2.shape[0] > 1 else C2[0]
    h = H[i] if has_h else H[0]
    q, qd = Q[i], QD[i]
    st = _input_status(q, qd, U[i], h, has_h)
    if st != STATUS_OK:
        status[i] = st
        return 1
    for j in range(n):
        k[12, j], k[13, j] = q[j], qd[j]
    st = _step_state(P, n, q, qd, U[i], h, has_h, dt, substeps, method, mode, ctrl, contact, ws, k)
    if st == STATUS_OK:
        for j in range(n):
            if abs(qd[j]) > ctrl[CTRL_QD_BOUND, j]:
                st = STATUS_EXPLODED
            elif q[j] < ctrl[CTRL_Q_LOW, j] or q[j] > ctrl[CTRL_Q_HIGH, j]:
                st = STATUS_OUT_OF_RANGE
    if st != STATUS_OK:  # the state before the step is kept: nothing non-finite leaves the kernel
        for j in range(n):
            q[j], qd[j] = k[12, j], k[13, j]
    if Hout.shape[0] == Q.shape[0]:  # the contact wrench at the end state
        for c in range(6):
            Hout[i, c] = 0.0
        if contact[PLANE_ACTIVE] > 0.5 and st == STATUS_OK:
            _contact_wrench(P, n, q, qd, contact, ws, Hout[i])
    status[i] = st
    return 1 if st != STATUS_OK else 0


@njit(parallel=True, **_JIT)
def simulate_batch(P2, n, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, contact, Hout, status):
    """Integrate a (N, n) batch in place (Q, QD) under commands U (N, n) for substeps * dt.

    P2: (1, L) one model for all, or (N, L) one per state (domain randomisation). H: external
    wrenches (N, 6), or a (1, 6) dummy when has_h is False. mode: see ``_actuate``; ctrl
    (CTRL_ROWS, n): the actuation-and-bounds record (CTRL_* rows). contact (1, PLANE_SIZE) or
    (N, PLANE_SIZE): plane records (PLANE_* columns). Hout (N, 6) receives the contact wrench at
    the end (pass a (0, 6) array to skip). A failed state keeps its
    value from before the step. Returns the number of failed states (status != 0).
    """
    N = Q.shape[0]
    nchunk = min(N, 64)
    size = _chunks(N, nchunk)
    bad = 0
    for c in prange(nchunk):
        ws = _workspace(n)
        k = np.empty((14, max(n, 6)))
        for i in range(c * size, min(N, (c + 1) * size)):
            bad += _sim_one(
                P2, n, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, contact, Hout, status, i, ws, k
            )
    return bad


@njit(**_JIT)
def simulate_serial(P2, n, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, contact, Hout, status):
    """Same as :func:`simulate_batch` on one thread."""
    ws = _workspace(n)
    k = np.empty((14, max(n, 6)))
    bad = 0
    for i in range(Q.shape[0]):
        bad += _sim_one(
            P2, n, Q, QD, U, H, has_h, dt, substeps, method, mode, ctrl, contact, Hout, status, i, ws, k
        )
    return bad


@njit(**_JIT)
def tool_poses(P2, n, Q, out):
    """Tool poses (N, 4, 4) in the base frame for a (N, n) batch (P2 as in ``simulate_batch``)."""
    ws = _workspace(n)
    for i in range(Q.shape[0]):
        P = P2[i] if P2.shape[0] > 1 else P2[0]
        _kinematics(P, n, Q[i], ws[0], ws[1], ws[2], ws[3], ws[4], ws[19])
        R = ws[0]
        for r in range(3):
            for c in range(3):
                out[i, r, c] = (
                    R[n - 1, r, 0] * P[G_TOOL + c]
                    + R[n - 1, r, 1] * P[G_TOOL + 4 + c]
                    + R[n - 1, r, 2] * P[G_TOOL + 8 + c]
                )
            out[i, r, 3] = ws[4][r]
        out[i, 3, 0] = out[i, 3, 1] = out[i, 3, 2] = 0.0
        out[i, 3, 3] = 1.0
