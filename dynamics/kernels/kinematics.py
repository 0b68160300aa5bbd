"""Direct kinematics and body inertias in the base frame: what every other kernel starts from.

The compiled twin of :mod:`armgym.dynamics.kinematics` (DH link transforms, eq. 2.52; standard
and modified DH) and of the parallel-axis terms of :mod:`armgym.dynamics.parameters`. Rotor j,
carried by body j-1, adds its axial inertia Im z_j z_j^T to that body (eq. 7.107).
"""

from __future__ import annotations

from numba import njit

from armgym.dynamics.kernels.common import JIT, cross, dot3
from armgym.dynamics.kernels.trig import sincos
from armgym.dynamics.layout import (
    G_BASE,
    G_SIZE,
    G_TOOL,
    J_A,
    J_CA,
    J_D,
    J_H,
    J_I,
    J_IM,
    J_KIND,
    J_M,
    J_ORIGIN,
    J_REV,
    J_SA,
    J_SIZE,
    J_THETA,
    KIND_GENERAL,
)


@njit(inline="always", **JIT)
def dh_link(r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d, a, ca, sa):
    """One standard-DH joint: from the frame before it (rotation r, origin o, in the base frame),
    cos and sin of its angle theta and its offset d, the joint origin p and axis z and the link
    frame C Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) (rotation, origin): 18 values."""
    z0, z1, z2 = r02, r12, r22
    x0, x1, x2 = ct * r00 + st * r01, ct * r10 + st * r11, ct * r20 + st * r21
    y0, y1, y2 = ct * r01 - st * r00, ct * r11 - st * r10, ct * r21 - st * r20
    # fmt: off
    return (
        o0, o1, o2, z0, z1, z2,
        x0, ca * y0 + sa * z0, ca * z0 - sa * y0,
        x1, ca * y1 + sa * z1, ca * z1 - sa * y1,
        x2, ca * y2 + sa * z2, ca * z2 - sa * y2,
        o0 + d * z0 + a * x0, o1 + d * z1 + a * x1, o2 + d * z2 + a * x2,
    )
    # fmt: on


# fmt: off
@njit(inline="always", **JIT)
def general_link(
    r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d,
    t0, t1, t2, g00, g01, g02, g10, g11, g12, g20, g21, g22,
):
    # fmt: on
    """As :func:`dh_link` for a joint whose frame is a rigid origin transform (rotation g,
    translation t) after the frame before it (URDF joints, and modified DH with origin
    Rot_x(alpha) Trans_x(a)); the link frame is the joint frame Rot_z(theta) Trans_z(d)."""
    p0 = dot3(r00, r01, r02, t0, t1, t2) + o0
    p1 = dot3(r10, r11, r12, t0, t1, t2) + o1
    p2 = dot3(r20, r21, r22, t0, t1, t2) + o2
    x0, x1, x2 = (
        dot3(r00, r01, r02, g00, g10, g20),
        dot3(r10, r11, r12, g00, g10, g20),
        dot3(r20, r21, r22, g00, g10, g20),
    )
    y0, y1, y2 = (
        dot3(r00, r01, r02, g01, g11, g21),
        dot3(r10, r11, r12, g01, g11, g21),
        dot3(r20, r21, r22, g01, g11, g21),
    )
    z0, z1, z2 = (
        dot3(r00, r01, r02, g02, g12, g22),
        dot3(r10, r11, r12, g02, g12, g22),
        dot3(r20, r21, r22, g02, g12, g22),
    )
    # fmt: off
    return (
        p0, p1, p2, z0, z1, z2,
        ct * x0 + st * y0, ct * y0 - st * x0, z0,
        ct * x1 + st * y1, ct * y1 - st * x1, z1,
        ct * x2 + st * y2, ct * y2 - st * x2, z2,
        p0 + d * z0, p1 + d * z1, p2 + d * z2,
    )
    # fmt: on


@njit(inline="always", **JIT)
def frames(P, n, q, ws):
    """Link rotations/origins, joint axes/origins, joint motion subspaces and the tool point,
    all in the base frame, into ``ws`` (R, o, z, p, S, pe), and cos and sin of each joint's DH
    angle (``trig``). The frame before joint j (the base, then link j-1) is carried in scalars
    (r<row><col>, o<row>) and each result is stored once, never read back."""
    R, o, z, p, pe, S, trig = ws.R, ws.o, ws.z, ws.p, ws.pe, ws.S, ws.trig
    r00, r01, r02, o0 = P[G_BASE], P[G_BASE + 1], P[G_BASE + 2], P[G_BASE + 3]
    r10, r11, r12, o1 = P[G_BASE + 4], P[G_BASE + 5], P[G_BASE + 6], P[G_BASE + 7]
    r20, r21, r22, o2 = P[G_BASE + 8], P[G_BASE + 9], P[G_BASE + 10], P[G_BASE + 11]
    # first every joint's cos and sin, then the frames read them back, as the lanes do: computed
    # in the same loop, LLVM fused the frames' multiply-adds otherwise than in the lanes (their
    # results differed by an ulp in most states of the standard-DH robots)
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        trig[j, 0], trig[j, 1] = sincos(P[b + J_THETA] + q[j] if P[b + J_REV] > 0.5 else P[b + J_THETA])
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        a, ca, sa = P[b + J_A], P[b + J_CA], P[b + J_SA]
        revolute = P[b + J_REV] > 0.5
        d = P[b + J_D] if revolute else P[b + J_D] + q[j]
        ct, st = trig[j, 0], trig[j, 1]
        g = b + J_ORIGIN
        # fmt: off
        link = (
            general_link(
                r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d,
                P[g + 3], P[g + 7], P[g + 11],
                P[g], P[g + 1], P[g + 2], P[g + 4], P[g + 5], P[g + 6], P[g + 8], P[g + 9], P[g + 10],
            )
            if P[b + J_KIND] == KIND_GENERAL
            else dh_link(r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d, a, ca, sa)
        )
        # fmt: on
        p0, p1, p2, z0, z1, z2, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2 = link
        p[j, 0], p[j, 1], p[j, 2] = p0, p1, p2
        z[j, 0], z[j, 1], z[j, 2] = z0, z1, z2
        R[j, 0, 0], R[j, 0, 1], R[j, 0, 2] = r00, r01, r02
        R[j, 1, 0], R[j, 1, 1], R[j, 1, 2] = r10, r11, r12
        R[j, 2, 0], R[j, 2, 1], R[j, 2, 2] = r20, r21, r22
        o[j, 0], o[j, 1], o[j, 2] = o0, o1, o2
        if revolute:
            v0, v1, v2 = cross(p0, p1, p2, z0, z1, z2)
            S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5] = z0, z1, z2, v0, v1, v2
        else:
            S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5] = 0.0, 0.0, 0.0, z0, z1, z2
    tool_point(P, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, pe)


@njit(inline="always", **JIT)
def tool_point(P, r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, pe):
    """The tool point ``pe`` (3,) in the base frame from the last link's frame (rotation r,
    origin o)."""
    tx, ty, tz = P[G_TOOL + 3], P[G_TOOL + 7], P[G_TOOL + 11]
    pe[0] = r00 * tx + r01 * ty + r02 * tz + o0
    pe[1] = r10 * tx + r11 * ty + r12 * tz + o1
    pe[2] = r20 * tx + r21 * ty + r22 * tz + o2


# fmt: off
@njit(inline="always", **JIT)
def body_inertia(
    m, hx, hy, hz, i00, i01, i02, i10, i11, i12, i20, i21, i22,
    a00, a01, a02, a10, a11, a12, a20, a21, a22, o0, o1, o2,
):
    # fmt: on
    """One body's spatial inertia about the base origin, its rotor aside: m, h (3), IO (xx yy zz
    xy xz yz), from its mass, first moment h and inertia I (3 x 3) about its frame's origin in its
    own frame, and that frame's rotation a and origin o in the base frame."""
    # h' = R h_local (first moment about the link origin)
    hp0, hp1, hp2 = (
        dot3(a00, a01, a02, hx, hy, hz),
        dot3(a10, a11, a12, hx, hy, hz),
        dot3(a20, a21, a22, hx, hy, hz),
    )
    # W = R Ibar R^T, row by row: t = (row r of R) Ibar, W[r, c] = t . (row c of R)
    t0, t1, t2 = (
        dot3(a00, a01, a02, i00, i10, i20),
        dot3(a00, a01, a02, i01, i11, i21),
        dot3(a00, a01, a02, i02, i12, i22),
    )
    W00, W01, W02 = (
        dot3(t0, t1, t2, a00, a01, a02),
        dot3(t0, t1, t2, a10, a11, a12),
        dot3(t0, t1, t2, a20, a21, a22),
    )
    t0, t1, t2 = (
        dot3(a10, a11, a12, i00, i10, i20),
        dot3(a10, a11, a12, i01, i11, i21),
        dot3(a10, a11, a12, i02, i12, i22),
    )
    W11, W12 = dot3(t0, t1, t2, a10, a11, a12), dot3(t0, t1, t2, a20, a21, a22)
    t0, t1, t2 = (
        dot3(a20, a21, a22, i00, i10, i20),
        dot3(a20, a21, a22, i01, i11, i21),
        dot3(a20, a21, a22, i02, i12, i22),
    )
    W22 = dot3(t0, t1, t2, a20, a21, a22)
    # IO = Ibar_w - (S(h')S(o) + S(o)S(h')) - m S(o)^2, with S(a)S(b) = b a^T - (a.b) I
    ho = hp0 * o0 + hp1 * o1 + hp2 * o2
    oo = o0 * o0 + o1 * o1 + o2 * o2
    return (
        m,
        hp0 + m * o0,
        hp1 + m * o1,
        hp2 + m * o2,
        W00 + 2 * ho - 2 * hp0 * o0 + m * (oo - o0 * o0),
        W11 + 2 * ho - 2 * hp1 * o1 + m * (oo - o1 * o1),
        W22 + 2 * ho - 2 * hp2 * o2 + m * (oo - o2 * o2),
        W01 - (hp0 * o1 + o0 * hp1) - m * o0 * o1,
        W02 - (hp0 * o2 + o0 * hp2) - m * o0 * o2,
        W12 - (hp1 * o2 + o1 * hp2) - m * o1 * o2,
    )


@njit(inline="always", **JIT)
def body_inertias(P, n, ws):
    """Spatial inertia about the base origin of every augmented body, into ``ws.inertia``: m, h,
    IO (xx yy zz xy xz yz). Expects :func:`frames` to have filled ``ws`` for this q."""
    R, o, z, Ib = ws.R, ws.o, ws.z, ws.inertia
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        # fmt: off
        m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = body_inertia(
            P[b + J_M], P[b + J_H], P[b + J_H + 1], P[b + J_H + 2],
            P[b + J_I], P[b + J_I + 1], P[b + J_I + 2],
            P[b + J_I + 3], P[b + J_I + 4], P[b + J_I + 5],
            P[b + J_I + 6], P[b + J_I + 7], P[b + J_I + 8],
            R[j, 0, 0], R[j, 0, 1], R[j, 0, 2], R[j, 1, 0], R[j, 1, 1], R[j, 1, 2],
            R[j, 2, 0], R[j, 2, 1], R[j, 2, 2], o[j, 0], o[j, 1], o[j, 2],
        )
        # fmt: on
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
        Ib[j, 0], Ib[j, 1], Ib[j, 2], Ib[j, 3] = m, h0, h1, h2
        Ib[j, 4], Ib[j, 5], Ib[j, 6] = Ixx, Iyy, Izz
        Ib[j, 7], Ib[j, 8], Ib[j, 9] = Ixy, Ixz, Iyz


@njit(inline="always", **JIT)
def motion_subspace(S, j):
    """Joint j's spatial axis s = (s_w, s_v) about the base origin, from :func:`frames`."""
    return S[j, 0], S[j, 1], S[j, 2], S[j, 3], S[j, 4], S[j, 5]
