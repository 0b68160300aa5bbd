"""Forward dynamics of :data:`LANES` states at once, one state per SIMD lane.

The per-state kernel (:func:`~armgym.dynamics.kernels.forward.forward_dynamics`) runs one state's
frames, Newton-Euler bias, composite-rigid-body B(q) and LDL^T solve in scalar instructions. Here
the same operations, in the same order, run over a block of ``LANES`` states: every quantity of
the per-state code becomes a row of ``LANES`` values in one flat scratch array ``V``, and every
operation a loop over the lanes, which LLVM's loop vectorizer compiles to vector instructions.
Measured on this project's 2-core AVX-512 VM, 4096 states on 2 threads: PUMA 560 329 -> 182 ns
per state, Panda 393 -> 225, two-link 144 -> 53.

What lets LLVM vectorize: every lane row lives in the one array ``V`` at an offset that is
affine in the lane index, so it can prove that a loop's stores and loads do not overlap; and each
index is cast to ``uint64`` (``V[u64(...)]``), which drops numba's negative-index wraparound, a
select per access that hides the affine address from LLVM (without it, the loops stayed scalar
and the block ran no faster than the per-state kernel). The joints' cos and sin are
:func:`~armgym.dynamics.kernels.trig.sincos_reduced`, branch-free, in a loop of their own. What
does not vectorise: a loop with a small body (the triangular solve's multiply-adds, a copy of
rows) is unrolled in full over its constant 16 lanes before the loop vectorizer sees it, and the
SLP vectorizer cannot prove rows at runtime offsets apart, so it runs as 16 scalar operations
(checked in the assembly; a runtime trip count lets the loop vectorizer take it, with overlap
checks, and made forward dynamics 1 % to 5 % faster, not steadily enough to keep).

The lanes give the per-state kernel's results bit for bit (tested on every library robot and
random arms), so the simulation's Euler substeps can take them too
(:func:`~armgym.dynamics.kernels.simulation.simulate_block`) without changing any trajectory.

A lane's result stands (:func:`lane_stands`) where the per-state kernel would take its common
path: no joint with Coulomb friction at rest, every pivot of B positive and finite, a finite
result, and finite inputs. In the simulation's lanes a lane with a joint at rest takes the
per-state kernel's stick-slip on its own factors of B and solve from the lanes
(:func:`lane_stick_slip`: scalar, one lane at a time; under random commands a third of the PUMA
560's states have such a joint). The forward-dynamics driver
(:mod:`~armgym.dynamics.kernels.drivers`) does the same for a block where a lane does not stand
(``drivers.lanes_left``), and computes a state again with the per-state kernel only where its
input is not finite or the stick-slip fails, which also gives its status code.

``V`` layout (:func:`scratch_size`): block 0 holds the base frame; block ``j + 1`` the rows of
joint j (fields ``F_*``, ``FIELDS`` rows of ``LANES`` values each); then the carried sums of the
recursions (``SUMS`` rows), B(q) and its factors (n x n rows each, lower triangles used), and
the simulation's per-lane flags (:data:`FLAGS` rows).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import uint64 as u64

from armgym.dynamics.kernels.common import (
    JIT,
    all_finite,
    crm,
    cross,
    inertial_force,
    spatial_inertia_times,
)
from armgym.dynamics.kernels.forward import stick_slip_solve
from armgym.dynamics.kernels.kinematics import body_inertia, dh_link, general_link
from armgym.dynamics.kernels.trig import REDUCED, sincos_reduced
from armgym.dynamics.layout import (
    G_BASE,
    G_GRAV,
    G_SIZE,
    J_A,
    J_CA,
    J_D,
    J_FS,
    J_FV,
    J_H,
    J_I,
    J_IM,
    J_KIND,
    J_KR,
    J_M,
    J_ORIGIN,
    J_REV,
    J_SA,
    J_SIZE,
    J_THETA,
    KIND_GENERAL,
)

#: states per block; 16 ran faster than 8 or 32 (PUMA 560, 4096 states: 193, 182, 205 ns/state)
LANES = 16
W = LANES
# the rows of one joint's block: rows 0-11 the link frame (rotation row-major 9, origin 3), then
# cos and sin of the DH angle, joint axis z (3), motion subspace (6), body inertia (10: m, h, IO
# xx yy zz xy xz yz), angular acceleration (3), body force (6), q, qd, the right-hand side /
# solution x, and for the simulation's lanes the command u and the velocity before a substep
F_COS, F_SIN, F_Z, F_S = 12, 13, 14, 17
F_IB, F_AW, F_FRC, F_Q, F_QD, F_X, F_U, F_QB = 23, 33, 36, 42, 43, 44, 45, 46
FIELDS = 47
BLOCK = FIELDS * W
#: rows of the recursions' carried sums: velocity and acceleration (12), composite inertia (10)
SUMS = 12


#: rows of per-lane flags after B's factors (the simulation's lanes: a lane failed, a lane's
#: joint reversed)
FLAGS = 2


@njit(**JIT)
def scratch_size(n):
    """The length of the scratch array ``V`` of an n-joint block (module docstring)."""
    return (n + 1) * BLOCK + SUMS * W + 2 * n * n * W + FLAGS * W


@njit(inline="always", **JIT)
def _offsets(n):
    """Where the carried sums, B and its factors start in ``V``."""
    sums = (n + 1) * BLOCK
    Bo = sums + SUMS * W
    return sums, Bo, Bo + n * n * W


@njit(inline="always", **JIT)
def flag_rows(n):
    """Where the :data:`FLAGS` rows start in ``V``: (failed, reversed)."""
    f = (n + 1) * BLOCK + SUMS * W + 2 * n * n * W
    return f, f + W


@njit(inline="always", **JIT)
def load_block(n, Q, QD, X, field, i0, V):
    """q, qd and a third (N, n) array (tau into the x rows, or the simulation's command) of the
    states i0 .. i0 + LANES - 1 into their rows (``field``: the third one's)."""
    for j in range(n):
        bj = (j + 1) * BLOCK
        for l in range(W):
            V[u64(bj + F_Q * W + l)] = Q[i0 + l, j]
            V[u64(bj + F_QD * W + l)] = QD[i0 + l, j]
            V[u64(bj + field * W + l)] = X[i0 + l, j]


@njit(inline="always", **JIT)
def lane_frames(P, n, V):
    """:func:`~armgym.dynamics.kernels.kinematics.frames` in lanes: link frames, joint axes and
    motion subspaces, in the base frame (joint j's link frame in block j + 1, the base in 0)."""
    for k in range(12):
        v = P[G_BASE + (k // 3) * 4 + k % 3] if k < 9 else P[G_BASE + (k - 9) * 4 + 3]
        for l in range(W):
            V[u64(k * W + l)] = v
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        pj = j * BLOCK  # the frame before joint j: the base, then link j - 1
        bj = pj + BLOCK
        revolute = P[b + J_REV] > 0.5
        th0, d0 = P[b + J_THETA], P[b + J_D]
        for l in range(W):  # trig.sincos in two loops: the first vectorises
            th = th0 + V[u64(bj + F_Q * W + l)] if revolute else th0
            V[u64(bj + F_COS * W + l)], V[u64(bj + F_SIN * W + l)] = sincos_reduced(th)
        for l in range(W):
            th = th0 + V[u64(bj + F_Q * W + l)] if revolute else th0
            if not abs(th) <= REDUCED:
                V[u64(bj + F_COS * W + l)], V[u64(bj + F_SIN * W + l)] = np.cos(th), np.sin(th)
        a, ca, sa = P[b + J_A], P[b + J_CA], P[b + J_SA]
        g = b + J_ORIGIN
        t0, t1, t2 = P[g + 3], P[g + 7], P[g + 11]
        g00, g10, g20 = P[g], P[g + 4], P[g + 8]
        g01, g11, g21 = P[g + 1], P[g + 5], P[g + 9]
        g02, g12, g22 = P[g + 2], P[g + 6], P[g + 10]
        # q moves d of a prismatic joint; the motion subspace is (z, p x z) or (0, z)
        dq, sp = (0.0, 1.0) if revolute else (1.0, 0.0)
        general = P[b + J_KIND] == KIND_GENERAL
        for l in range(W):
            d = d0 + dq * V[u64(bj + F_Q * W + l)]
            ct, st = V[u64(bj + F_COS * W + l)], V[u64(bj + F_SIN * W + l)]
            r00, r01, r02 = V[u64(pj + l)], V[u64(pj + W + l)], V[u64(pj + 2 * W + l)]
            r10, r11, r12 = V[u64(pj + 3 * W + l)], V[u64(pj + 4 * W + l)], V[u64(pj + 5 * W + l)]
            r20, r21, r22 = V[u64(pj + 6 * W + l)], V[u64(pj + 7 * W + l)], V[u64(pj + 8 * W + l)]
            o0, o1, o2 = V[u64(pj + 9 * W + l)], V[u64(pj + 10 * W + l)], V[u64(pj + 11 * W + l)]
            # fmt: off
            link = (
                general_link(
                    r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d,
                    t0, t1, t2, g00, g01, g02, g10, g11, g12, g20, g21, g22,
                )
                if general
                else dh_link(r00, r01, r02, r10, r11, r12, r20, r21, r22, o0, o1, o2, ct, st, d, a, ca, sa)
            )
            # fmt: on
            p0, p1, p2, z0, z1, z2, n00, n01, n02, n10, n11, n12, n20, n21, n22, e0, e1, e2 = link
            V[u64(bj + l)], V[u64(bj + W + l)], V[u64(bj + 2 * W + l)] = n00, n01, n02
            V[u64(bj + 3 * W + l)], V[u64(bj + 4 * W + l)], V[u64(bj + 5 * W + l)] = n10, n11, n12
            V[u64(bj + 6 * W + l)], V[u64(bj + 7 * W + l)], V[u64(bj + 8 * W + l)] = n20, n21, n22
            V[u64(bj + 9 * W + l)], V[u64(bj + 10 * W + l)], V[u64(bj + 11 * W + l)] = e0, e1, e2
            s = bj + F_Z * W + l
            V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)] = z0, z1, z2
            s = bj + F_S * W + l
            V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)] = sp * z0, sp * z1, sp * z2
            v0, v1, v2 = cross(p0, p1, p2, z0, z1, z2)
            V[u64(s + 3 * W)] = sp * v0 + dq * z0
            V[u64(s + 4 * W)] = sp * v1 + dq * z1
            V[u64(s + 5 * W)] = sp * v2 + dq * z2


@njit(inline="always", **JIT)
def lane_body_inertias(P, n, V):
    """:func:`~armgym.dynamics.kernels.kinematics.body_inertias` in lanes (rotor j + 1 on body j)."""
    for j in range(n):
        b = G_SIZE + J_SIZE * j
        bj = (j + 1) * BLOCK
        m = P[b + J_M]
        hx, hy, hz = P[b + J_H], P[b + J_H + 1], P[b + J_H + 2]
        i00, i01, i02 = P[b + J_I], P[b + J_I + 1], P[b + J_I + 2]
        i10, i11, i12 = P[b + J_I + 3], P[b + J_I + 4], P[b + J_I + 5]
        i20, i21, i22 = P[b + J_I + 6], P[b + J_I + 7], P[b + J_I + 8]
        rotor = j + 1 < n
        Im = P[G_SIZE + J_SIZE * (j + 1) + J_IM] if rotor else 0.0
        zn = (bj + BLOCK if rotor else bj) + F_Z * W
        for l in range(W):
            a00, a01, a02 = V[u64(bj + l)], V[u64(bj + W + l)], V[u64(bj + 2 * W + l)]
            a10, a11, a12 = V[u64(bj + 3 * W + l)], V[u64(bj + 4 * W + l)], V[u64(bj + 5 * W + l)]
            a20, a21, a22 = V[u64(bj + 6 * W + l)], V[u64(bj + 7 * W + l)], V[u64(bj + 8 * W + l)]
            o0, o1, o2 = V[u64(bj + 9 * W + l)], V[u64(bj + 10 * W + l)], V[u64(bj + 11 * W + l)]
            # fmt: off
            m_, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = body_inertia(
                m, hx, hy, hz, i00, i01, i02, i10, i11, i12, i20, i21, i22,
                a00, a01, a02, a10, a11, a12, a20, a21, a22, o0, o1, o2,
            )
            # fmt: on
            z0, z1, z2 = V[u64(zn + l)], V[u64(zn + W + l)], V[u64(zn + 2 * W + l)]
            ib = bj + F_IB * W + l
            V[u64(ib)], V[u64(ib + W)], V[u64(ib + 2 * W)], V[u64(ib + 3 * W)] = m_, h0, h1, h2
            V[u64(ib + 4 * W)] = Ixx + Im * z0 * z0
            V[u64(ib + 5 * W)] = Iyy + Im * z1 * z1
            V[u64(ib + 6 * W)] = Izz + Im * z2 * z2
            V[u64(ib + 7 * W)] = Ixy + Im * z0 * z1
            V[u64(ib + 8 * W)] = Ixz + Im * z0 * z2
            V[u64(ib + 9 * W)] = Iyz + Im * z1 * z2


@njit(inline="always", **JIT)
def lane_rhs(P, n, V):
    """tau - C qd - g - F_v qd - F_s sgn(qd) into the x rows (tau arrives there): the Newton-Euler
    bias of :func:`~armgym.dynamics.kernels.newton_euler.rnea` with qdd = 0, in lanes."""
    sums = (n + 1) * BLOCK
    g0, g1, g2 = -P[G_GRAV], -P[G_GRAV + 1], -P[G_GRAV + 2]
    for k in range(12):  # body velocity (w, v) and acceleration (w, v): the base's is -gravity
        v = g0 if k == 9 else (g1 if k == 10 else (g2 if k == 11 else 0.0))
        for l in range(W):
            V[u64(sums + k * W + l)] = v
    for j in range(n):
        bj = (j + 1) * BLOCK
        rotor = j + 1 < n
        kk = 0.0  # spin couple of rotor j + 1, carried by body j
        if rotor:
            bn = G_SIZE + J_SIZE * (j + 1)
            kk = P[bn + J_IM] * P[bn + J_KR]
        zn = bj + BLOCK if rotor else bj
        for l in range(W):
            s = bj + F_S * W + l
            sw0, sw1, sw2 = V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)]
            sv0, sv1, sv2 = V[u64(s + 3 * W)], V[u64(s + 4 * W)], V[u64(s + 5 * W)]
            qdj = V[u64(bj + F_QD * W + l)]
            c = sums + l
            vw0 = V[u64(c)] + sw0 * qdj
            vw1 = V[u64(c + W)] + sw1 * qdj
            vw2 = V[u64(c + 2 * W)] + sw2 * qdj
            vv0 = V[u64(c + 3 * W)] + sv0 * qdj
            vv1 = V[u64(c + 4 * W)] + sv1 * qdj
            vv2 = V[u64(c + 5 * W)] + sv2 * qdj
            a0, a1, a2, a3, a4, a5 = crm(
                vw0, vw1, vw2, vv0, vv1, vv2, sw0 * qdj, sw1 * qdj, sw2 * qdj, sv0 * qdj, sv1 * qdj, sv2 * qdj
            )
            aw0, aw1, aw2 = V[u64(c + 6 * W)] + a0, V[u64(c + 7 * W)] + a1, V[u64(c + 8 * W)] + a2
            av0, av1, av2 = V[u64(c + 9 * W)] + a3, V[u64(c + 10 * W)] + a4, V[u64(c + 11 * W)] + a5
            V[u64(c)], V[u64(c + W)], V[u64(c + 2 * W)] = vw0, vw1, vw2
            V[u64(c + 3 * W)], V[u64(c + 4 * W)], V[u64(c + 5 * W)] = vv0, vv1, vv2
            V[u64(c + 6 * W)], V[u64(c + 7 * W)], V[u64(c + 8 * W)] = aw0, aw1, aw2
            V[u64(c + 9 * W)], V[u64(c + 10 * W)], V[u64(c + 11 * W)] = av0, av1, av2
            s = bj + F_AW * W + l
            V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)] = aw0, aw1, aw2
            ib = bj + F_IB * W + l
            m, h0, h1, h2 = V[u64(ib)], V[u64(ib + W)], V[u64(ib + 2 * W)], V[u64(ib + 3 * W)]
            Ixx, Iyy, Izz = V[u64(ib + 4 * W)], V[u64(ib + 5 * W)], V[u64(ib + 6 * W)]
            Ixy, Ixz, Iyz = V[u64(ib + 7 * W)], V[u64(ib + 8 * W)], V[u64(ib + 9 * W)]
            fn0, fn1, fn2, ff0, ff1, ff2 = inertial_force(
                m,
                h0,
                h1,
                h2,
                Ixx,
                Iyy,
                Izz,
                Ixy,
                Ixz,
                Iyz,
                vw0,
                vw1,
                vw2,
                vv0,
                vv1,
                vv2,
                aw0,
                aw1,
                aw2,
                av0,
                av1,
                av2,
            )
            s = zn + F_Z * W + l
            zz0, zz1, zz2 = V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)]
            qn = V[u64(zn + F_QD * W + l)]
            x0, x1, x2 = cross(vw0, vw1, vw2, zz0, zz1, zz2)
            fn0 += kk * (qn * x0)
            fn1 += kk * (qn * x1)
            fn2 += kk * (qn * x2)
            f = bj + F_FRC * W + l
            V[u64(f)], V[u64(f + W)], V[u64(f + 2 * W)] = fn0, fn1, fn2
            V[u64(f + 3 * W)], V[u64(f + 4 * W)], V[u64(f + 5 * W)] = ff0, ff1, ff2
    for j in range(n - 1, -1, -1):
        b = G_SIZE + J_SIZE * j
        bj = (j + 1) * BLOCK
        kI = P[b + J_KR] * P[b + J_IM] if j > 0 else 0.0
        fv, fs = P[b + J_FV], P[b + J_FS]
        for l in range(W):
            s = bj + F_S * W + l
            f = bj + F_FRC * W + l
            t = (
                V[u64(s)] * V[u64(f)]
                + V[u64(s + W)] * V[u64(f + W)]
                + V[u64(s + 2 * W)] * V[u64(f + 2 * W)]
                + V[u64(s + 3 * W)] * V[u64(f + 3 * W)]
                + V[u64(s + 4 * W)] * V[u64(f + 4 * W)]
                + V[u64(s + 5 * W)] * V[u64(f + 5 * W)]
            )
            z = bj + F_Z * W + l
            a = bj - BLOCK + F_AW * W + l  # body j - 1's angular acceleration (block 0: zeros)
            zwd = V[u64(z)] * V[u64(a)] + V[u64(z + W)] * V[u64(a + W)]
            zwd += V[u64(z + 2 * W)] * V[u64(a + 2 * W)]
            t += kI * zwd
            qdj = V[u64(bj + F_QD * W + l)]
            sg = (1.0 if qdj > 0.0 else 0.0) - (1.0 if qdj < 0.0 else 0.0)
            x = bj + F_X * W + l
            V[u64(x)] = V[u64(x)] - t - fv * qdj - fs * sg
        if j > 0:
            f, fp = bj + F_FRC * W, bj - BLOCK + F_FRC * W
            for l in range(6 * W):
                V[u64(fp + l)] += V[u64(f + l)]


@njit(inline="always", **JIT)
def lane_crba(P, n, V):
    """The lower triangle of B(q) by composite rigid bodies (rotors included), in lanes: as
    :func:`~armgym.dynamics.kernels.newton_euler.crba`."""
    sums, Bo, _ = _offsets(n)
    for l in range(10 * W):
        V[u64(sums + l)] = 0.0
    for j in range(n - 1, -1, -1):
        b = G_SIZE + J_SIZE * j
        bj = (j + 1) * BLOCK
        cr = P[b + J_IM] * P[b + J_KR]
        for l in range(W):
            c = sums + l
            ib = bj + F_IB * W + l
            m = V[u64(c)] + V[u64(ib)]
            h0 = V[u64(c + W)] + V[u64(ib + W)]
            h1 = V[u64(c + 2 * W)] + V[u64(ib + 2 * W)]
            h2 = V[u64(c + 3 * W)] + V[u64(ib + 3 * W)]
            Ixx = V[u64(c + 4 * W)] + V[u64(ib + 4 * W)]
            Iyy = V[u64(c + 5 * W)] + V[u64(ib + 5 * W)]
            Izz = V[u64(c + 6 * W)] + V[u64(ib + 6 * W)]
            Ixy = V[u64(c + 7 * W)] + V[u64(ib + 7 * W)]
            Ixz = V[u64(c + 8 * W)] + V[u64(ib + 8 * W)]
            Iyz = V[u64(c + 9 * W)] + V[u64(ib + 9 * W)]
            V[u64(c)], V[u64(c + W)], V[u64(c + 2 * W)], V[u64(c + 3 * W)] = m, h0, h1, h2
            V[u64(c + 4 * W)], V[u64(c + 5 * W)], V[u64(c + 6 * W)] = Ixx, Iyy, Izz
            V[u64(c + 7 * W)], V[u64(c + 8 * W)], V[u64(c + 9 * W)] = Ixy, Ixz, Iyz
            s = bj + F_S * W + l
            sw0, sw1, sw2 = V[u64(s)], V[u64(s + W)], V[u64(s + 2 * W)]
            sv0, sv1, sv2 = V[u64(s + 3 * W)], V[u64(s + 4 * W)], V[u64(s + 5 * W)]
            Fn0, Fn1, Fn2, Ff0, Ff1, Ff2 = spatial_inertia_times(
                m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, sw0, sw1, sw2, sv0, sv1, sv2
            )
            # the composite force of joint j's axis, plus rotor j's Im kr z_j (its row of B); the
            # force rows of block j + 1 are free once the bias is done
            z = bj + F_Z * W + l
            zc0, zc1, zc2 = cr * V[u64(z)], cr * V[u64(z + W)], cr * V[u64(z + 2 * W)]
            f = bj + F_FRC * W + l
            V[u64(f)], V[u64(f + W)], V[u64(f + 2 * W)] = Fn0 + zc0, Fn1 + zc1, Fn2 + zc2
            V[u64(f + 3 * W)], V[u64(f + 4 * W)], V[u64(f + 5 * W)] = Ff0, Ff1, Ff2
            # kr^2 Im as a product added here, as in the per-state code, so that LLVM fuses the
            # same multiply-add (added as one product made before the loop, it left 74 % of the
            # PUMA's states an ulp away from the per-state kernel's)
            V[u64(Bo + (j * n + j) * W + l)] = (
                sw0 * Fn0 + sw1 * Fn1 + sw2 * Fn2 + sv0 * Ff0 + sv1 * Ff1 + sv2 * Ff2 + cr * P[b + J_KR]
            )
        for k in range(j):
            bk = (k + 1) * BLOCK
            o = Bo + (j * n + k) * W
            for l in range(W):
                s = bk + F_S * W + l
                f = bj + F_FRC * W + l
                V[u64(o + l)] = (
                    V[u64(s)] * V[u64(f)]
                    + V[u64(s + W)] * V[u64(f + W)]
                    + V[u64(s + 2 * W)] * V[u64(f + 2 * W)]
                    + V[u64(s + 3 * W)] * V[u64(f + 3 * W)]
                    + V[u64(s + 4 * W)] * V[u64(f + 4 * W)]
                    + V[u64(s + 5 * W)] * V[u64(f + 5 * W)]
                )


@njit(inline="always", **JIT)
def lane_solve(n, V):
    """B x = rhs in the x rows, by the square-root-free Cholesky factorisation of
    :func:`~armgym.dynamics.kernels.forward.ldl_factor` (1 / D on the diagonal of the factors;
    a pivot that is not positive is left for :func:`lane_stands` to find)."""
    _, Bo, Lo = _offsets(n)
    for r in range(n):
        for c in range(r):
            o = Lo + (c * n + r) * W  # (L D)[r, c]
            for l in range(W):
                V[u64(o + l)] = V[u64(Bo + (r * n + c) * W + l)]
            for t in range(c):
                a, e = Lo + (t * n + r) * W, Lo + (c * n + t) * W
                for l in range(W):
                    V[u64(o + l)] -= V[u64(a + l)] * V[u64(e + l)]
            u, dc = Lo + (r * n + c) * W, Lo + (c * n + c) * W
            for l in range(W):
                V[u64(u + l)] = V[u64(o + l)] * V[u64(dc + l)]
        o = Lo + (r * n + r) * W
        for l in range(W):
            V[u64(o + l)] = V[u64(Bo + (r * n + r) * W + l)]
        for t in range(r):
            a, e = Lo + (t * n + r) * W, Lo + (r * n + t) * W
            for l in range(W):
                V[u64(o + l)] -= V[u64(a + l)] * V[u64(e + l)]
        for l in range(W):
            V[u64(o + l)] = 1.0 / V[u64(o + l)]
    for r in range(n):  # L y = b
        x = (r + 1) * BLOCK + F_X * W
        for t in range(r):
            a, y = Lo + (r * n + t) * W, (t + 1) * BLOCK + F_X * W
            for l in range(W):
                V[u64(x + l)] -= V[u64(a + l)] * V[u64(y + l)]
    for r in range(n - 1, -1, -1):  # L^T x = D^-1 y
        x = (r + 1) * BLOCK + F_X * W
        d = Lo + (r * n + r) * W
        for l in range(W):
            V[u64(x + l)] *= V[u64(d + l)]
        for t in range(r + 1, n):
            a, y = Lo + (t * n + r) * W, (t + 1) * BLOCK + F_X * W
            for l in range(W):
                V[u64(x + l)] -= V[u64(a + l)] * V[u64(y + l)]


@njit(inline="always", **JIT)
def forward_dynamics_lanes(P, n, Q, QD, TAU, i0, V):
    """qdd of the states i0 .. i0 + LANES - 1 (no wrench) into the x rows of ``V``, by the
    per-state kernel's common path in lanes, the factors of B(q) kept for the lanes with a joint
    held by stick-slip; :func:`lane_result` or :func:`lane_stick_slip` gives one lane's result.
    ``V``: :func:`scratch_size` values, reused block after block; only the base block's ``F_AW``
    rows must be zeros (read as the angular acceleration before the first joint), every other row
    is written before read."""
    load_block(n, Q, QD, TAU, F_X, i0, V)
    forward_dynamics_loaded(P, n, V)


@njit(inline="always", **JIT)
def forward_dynamics_loaded(P, n, V):
    """:func:`forward_dynamics_lanes` of the block whose q, qd and tau are in their rows."""
    lane_frames(P, n, V)
    lane_body_inertias(P, n, V)
    lane_rhs(P, n, V)
    lane_crba(P, n, V)
    lane_solve(n, V)


@njit(inline="always", **JIT)
def lane_result(n, V, l, qdd):
    """Lane l's qdd (n,) out of ``V``, where it stands (:func:`lane_stands`; else
    :func:`lane_stick_slip`)."""
    for j in range(n):
        qdd[j] = V[u64((j + 1) * BLOCK + F_X * W + l)]


@njit(inline="always", **JIT)
def lane_at_rest(P, n, V, l):
    """Whether lane l has a joint with Coulomb friction exactly at rest (the per-state kernel
    then holds it: :func:`lane_stick_slip`)."""
    for j in range(n):
        if _held(P, V, j, l):
            return True
    return False


@njit(inline="always", **JIT)
def _held(P, V, j, l):
    """Whether joint j of lane l starts held: it has Coulomb friction and is exactly at rest."""
    return V[u64((j + 1) * BLOCK + F_QD * W + l)] == 0.0 and P[G_SIZE + J_SIZE * j + J_FS] > 0.0


@njit(inline="always", **JIT)
def lane_solved(n, V, l):
    """Whether lane l's solve of B is the per-state kernel's: every pivot of B positive and
    finite, a finite result. (The driver checks the inputs.)"""
    _, _, Lo = _offsets(n)
    for j in range(n):
        inv = V[u64(Lo + (j * n + j) * W + l)]  # 1 / pivot
        if not (inv > 0.0 and inv < np.inf):
            return False
        if not np.isfinite(V[u64((j + 1) * BLOCK + F_X * W + l)]):
            return False
    return True


@njit(inline="always", **JIT)
def lane_stands(P, n, V, l):
    """Whether lane l of the block just computed is what the per-state kernel gives without
    stick-slip: no joint with Coulomb friction at rest (:func:`lane_at_rest`) and
    :func:`lane_solved`."""
    return not lane_at_rest(P, n, V, l) and lane_solved(n, V, l)


@njit(inline="always", **JIT)
def lane_stick_slip(P, n, V, l, ws, qdd):
    """Lane l's qdd where it has a Coulomb joint at rest and :func:`lane_solved`, as the per-state
    kernel gives it: :func:`~armgym.dynamics.kernels.forward.stick_slip_solve` on the lane's
    factors of B and its solve, copied into ``ws.L`` and ``qdd``, then the finiteness test;
    whether it stands. ``ws`` is then as the per-state kernel leaves it: ``ws.stuck`` and the
    factors of B in ``ws.L``.

    Inlined into the simulation's lanes (``simulation.simulate_block``), as all their code: called
    out of line, each call passed ``ws`` with numba's reference counts of its 22 arrays (about
    0.3 us), which cost more than the lanes saved on the PUMA 560's states at rest. Out of line
    in the forward-dynamics driver (``drivers.lanes_left``, once per block that needs it):
    inlined there, LLVM left the lanes' loops scalar (PUMA 560 at 4096 states on 2 threads,
    210 -> 340 ns per state)."""
    stuck = ws.stuck
    for j in range(n):
        stuck[j] = _held(P, V, j, l)
    lane_factors(n, V, l, ws.L)
    lane_result(n, V, l, qdd)
    ok = stick_slip_solve(P, n, ws.L, stuck, ws.X, ws.A, ws.e, ws.x, ws.idx, ws.idx2, ws.rhs, qdd)
    return ok and all_finite(qdd)


@njit(inline="always", **JIT)
def lane_factors(n, V, l, L):
    """Lane l's factors of B (:func:`lane_solve`) into ``L`` (n, n): the lower triangle and the
    diagonal, all :func:`~armgym.dynamics.kernels.forward.ldl_solve` reads."""
    _, _, Lo = _offsets(n)
    for r in range(n):
        for c in range(r + 1):
            L[r, c] = V[u64(Lo + (r * n + c) * W + l)]
