"""Recursive Newton-Euler inverse dynamics, composite-rigid-body B(q) and the contact torque J^T h.

All quantities are in the base frame, as spatial vectors about its origin: motion (omega, v_O),
force (moment about O, force). Rotor j, carried by body j-1, adds the spin couple
d/dt(Im kr qd_j z_j) to that body's force, and kr Im (z_j . omegadot_{j-1} + kr qdd_j) to tau_j
(Siciliano et al. 2009, eq. 7.107-7.111). The readable reference is the Lagrangian model of
:mod:`armgym.dynamics.lagrangian` (eq. 7.32); tests check both agree for every library robot.
"""

from __future__ import annotations

from numba import njit

from armgym.dynamics.kernels.common import JIT, cross, inertial_force, spatial_inertia_times
from armgym.dynamics.kernels.kinematics import body_inertias, frames, motion_subspace
from armgym.dynamics.layout import G_GRAV, G_SIZE, J_FS, J_FV, J_IM, J_KR, J_REV, J_SIZE


@njit(inline="always", **JIT)
def rnea(P, n, q, qd, qdd, gravity_scale, ws, tau, has_qdd=True):
    """tau = B qdd + C qd + g (gravity scaled by ``gravity_scale``), friction excluded; with
    ``has_qdd`` False, qdd = 0 and ``qdd`` is not read (the bias C qd + g, with fewer operations:
    the flag is a constant where this is inlined).

    Expects :func:`frames` and :func:`body_inertias` to have filled the workspace for this q.
    """
    z, vel, acc, frc, Ib, S = ws.z, ws.vel, ws.acc, ws.frc, ws.inertia, ws.S
    vw0 = vw1 = vw2 = vv0 = vv1 = vv2 = 0.0
    aw0 = aw1 = aw2 = 0.0
    av0 = -gravity_scale * P[G_GRAV]
    av1 = -gravity_scale * P[G_GRAV + 1]
    av2 = -gravity_scale * P[G_GRAV + 2]
    for j in range(n):
        sw0, sw1, sw2, sv0, sv1, sv2 = motion_subspace(S, j)
        qdj, qddj = qd[j], qdd[j] if has_qdd else 0.0
        vw0 += sw0 * qdj
        vw1 += sw1 * qdj
        vw2 += sw2 * qdj
        vv0 += sv0 * qdj
        vv1 += sv1 * qdj
        vv2 += sv2 * qdj
        c0, c1, c2 = cross(vw0, vw1, vw2, sw0 * qdj, sw1 * qdj, sw2 * qdj)
        aw0 += sw0 * qddj + c0
        aw1 += sw1 * qddj + c1
        aw2 += sw2 * qddj + c2
        d0, d1, d2 = cross(vw0, vw1, vw2, sv0 * qdj, sv1 * qdj, sv2 * qdj)
        e0, e1, e2 = cross(vv0, vv1, vv2, sw0 * qdj, sw1 * qdj, sw2 * qdj)
        av0 += sv0 * qddj + d0 + e0
        av1 += sv1 * qddj + d1 + e1
        av2 += sv2 * qddj + d2 + e2
        vel[j, 0], vel[j, 1], vel[j, 2] = vw0, vw1, vw2
        acc[j, 0], acc[j, 1], acc[j, 2] = aw0, aw1, aw2
        fn0, fn1, fn2, ff0, ff1, ff2 = inertial_force(
            Ib[j, 0], Ib[j, 1], Ib[j, 2], Ib[j, 3], Ib[j, 4],
            Ib[j, 5], Ib[j, 6], Ib[j, 7], Ib[j, 8], Ib[j, 9],
            vw0, vw1, vw2, vv0, vv1, vv2,
            aw0, aw1, aw2, av0, av1, av2,
        )  # fmt: skip
        if j + 1 < n:  # spin couple of rotor j+1 carried by body j
            bn = G_SIZE + J_SIZE * (j + 1)
            k = P[bn + J_IM] * P[bn + J_KR]
            zz0, zz1, zz2 = z[j + 1, 0], z[j + 1, 1], z[j + 1, 2]
            x0, x1, x2 = cross(vw0, vw1, vw2, zz0, zz1, zz2)
            qn, qddn = qd[j + 1], qdd[j + 1] if has_qdd else 0.0
            fn0 += k * (qddn * zz0 + qn * x0)
            fn1 += k * (qddn * zz1 + qn * x1)
            fn2 += k * (qddn * zz2 + qn * x2)
        frc[j, 0], frc[j, 1], frc[j, 2] = fn0, fn1, fn2
        frc[j, 3], frc[j, 4], frc[j, 5] = ff0, ff1, ff2
    for j in range(n - 1, -1, -1):
        sw0, sw1, sw2, sv0, sv1, sv2 = motion_subspace(S, j)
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


@njit(inline="always", **JIT)
def crba(P, n, ws, B, full=True):
    """Inertia matrix B(q) by composite rigid bodies, rotor terms included; only its lower
    triangle unless ``full`` (a constant where this is inlined)."""
    z, Ib, S = ws.z, ws.inertia, ws.S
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
        sw0, sw1, sw2, sv0, sv1, sv2 = motion_subspace(S, j)
        Fn0, Fn1, Fn2, Ff0, Ff1, Ff2 = spatial_inertia_times(
            m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, sw0, sw1, sw2, sv0, sv1, sv2
        )
        # rotor j (on joint j's axis, carried by body j-1): Im kr^2 on the diagonal and
        # Im kr z_j . s_w,k to the left of it
        b = G_SIZE + J_SIZE * j
        c = P[b + J_IM] * P[b + J_KR]
        zc0, zc1, zc2 = c * z[j, 0], c * z[j, 1], c * z[j, 2]
        for k in range(j):
            tw0, tw1, tw2, tv0, tv1, tv2 = motion_subspace(S, k)
            v = tw0 * (Fn0 + zc0) + tw1 * (Fn1 + zc1) + tw2 * (Fn2 + zc2) + tv0 * Ff0 + tv1 * Ff1 + tv2 * Ff2
            B[j, k] = v
            if full:
                B[k, j] = v
        B[j, j] = sw0 * Fn0 + sw1 * Fn1 + sw2 * Fn2 + sv0 * Ff0 + sv1 * Ff1 + sv2 * Ff2 + c * P[b + J_KR]


@njit(inline="always", **JIT)
def add_contact_torque(P, n, ws, h, out):
    """out += J^T h at the tool point (h = [f; mu] in the base frame)."""
    z, p, pe = ws.z, ws.p, ws.pe
    for j in range(n):
        if P[G_SIZE + J_SIZE * j + J_REV] > 0.5:
            c0, c1, c2 = cross(z[j, 0], z[j, 1], z[j, 2], pe[0] - p[j, 0], pe[1] - p[j, 1], pe[2] - p[j, 2])
            out[j] += c0 * h[0] + c1 * h[1] + c2 * h[2] + z[j, 0] * h[3] + z[j, 1] * h[4] + z[j, 2] * h[5]
        else:
            out[j] += z[j, 0] * h[0] + z[j, 1] * h[1] + z[j, 2] * h[2]


@njit(inline="always", **JIT)
def inverse_dynamics(P, n, q, qd, qdd, h, has_h, with_friction, gravity_scale, ws, tau):
    """tau = B qdd + C qd + g (gravity scaled) [+ F_v qd + F_s sgn(qd)] [+ J^T h], into ``tau``."""
    frames(P, n, q, ws)
    body_inertias(P, n, ws)
    rnea(P, n, q, qd, qdd, gravity_scale, ws, tau)
    if with_friction:
        for j in range(n):
            b = G_SIZE + J_SIZE * j
            s = 1.0 if qd[j] > 0 else (-1.0 if qd[j] < 0 else 0.0)
            tau[j] += P[b + J_FV] * qd[j] + P[b + J_FS] * s
    if has_h:
        add_contact_torque(P, n, ws, h, tau)
