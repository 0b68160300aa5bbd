"""Dynamic parameters pi of a robot, the linear parametrisation tau = Y(q, qd, qdd) pi
(Siciliano et al. 2009, sec. 7.2.1), and the packing of a model into the flat array the compiled
kernels read (its layout: :mod:`armgym.dynamics.layout`).

Per joint i (13 parameters, in this order):

====  ==========================  ==============================================================
k     name                        meaning
====  ==========================  ==============================================================
0     ``m``                       mass of the augmented link i: link i plus rotor i+1 it carries
1-3   ``mcx, mcy, mcz``           first moment m * com in frame i [kg m]
4-9   ``Ixx Iyy Izz Ixy Ixz Iyz``  inertia of the augmented link about the origin of frame i
10    ``Im``                      rotor i's moment of inertia about its spin axis [kg m^2]
11    ``Fv``                      viscous friction coefficient, joint side [N m s/rad]
12    ``Fs``                      Coulomb friction level, joint side [N m]
====  ==========================  ==============================================================

The rotor i+1 is a point mass at joint i+1's origin plus its axial inertia Im about its spin axis
(the inertia of the rotor about axes normal to its spin is taken as lumped into the link that
carries it). Its mass enters link i's parameters; its axial inertia enters only through ``Im``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import layout as L
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]

PARAMETERS_PER_JOINT = 13
# modified DH runs on the general kernel path: its pre transform Rot_x(alpha) Trans_x(a) is the origin
_KIND = {"standard": L.KIND_STANDARD, "modified": L.KIND_GENERAL, "general": L.KIND_GENERAL}
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "Im", "Fv", "Fs")


def parallel_axis(m: float, c: Array) -> Array:
    """Parallel-axis (Steiner) term m (|c|^2 I - c c^T) (3, 3): what a mass m at c [m] adds to an
    inertia about the origin, over the inertia about its centre of mass."""
    return m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))


def dynamic_parameters(model: RobotModel) -> Array:
    """Vector pi (13 n,) of the model's dynamic parameters, ordered as in the module table.

    See also: Pinocchio ``model.inertias[i].toDynamicParameters()`` (same 10 rigid-body terms).
    """
    n = model.n
    pi = np.zeros((n, PARAMETERS_PER_JOINT))
    for i, link in enumerate(model.links):
        m, c, I = link.mass, np.asarray(link.com, float), np.asarray(link.inertia, float)
        Ibar = I + parallel_axis(m, c)  # about the frame origin
        h = m * c
        if i + 1 < n:  # rotor i+1 rides on link i, at joint i+1's origin (pre_{i+1} in frame i)
            mm = model.links[i + 1].motor_mass
            pm = model.pre[i + 1][:3, 3]
            m, h = m + mm, h + mm * pm
            Ibar = Ibar + parallel_axis(mm, pm)
        pi[i, 0] = m
        pi[i, 1:4] = h
        pi[i, 4:10] = [Ibar[0, 0], Ibar[1, 1], Ibar[2, 2], Ibar[0, 1], Ibar[0, 2], Ibar[1, 2]]
        pi[i, 10] = link.motor_inertia
        pi[i, 11] = link.viscous
        pi[i, 12] = link.coulomb
    return pi.reshape(-1)


def augmented_bodies(model: RobotModel) -> tuple[Array, Array, Array]:
    """Mass (n,), centre of mass in frame i (n, 3) and inertia about it (n, 3, 3) of each augmented
    link (link i and the mass of rotor i+1 it carries), from :func:`dynamic_parameters`. A massless
    body keeps its inertia, with its centre of mass put at the frame origin."""
    pi = dynamic_parameters(model).reshape(model.n, PARAMETERS_PER_JOINT)
    mass, com, inertia = pi[:, 0].copy(), np.zeros((model.n, 3)), np.zeros((model.n, 3, 3))
    for i, (m, h) in enumerate(zip(mass, pi[:, 1:4], strict=True)):
        ixx, iyy, izz, ixy, ixz, iyz = pi[i, 4:10]
        Ibar = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])  # about the frame origin
        com[i] = h / m if m > 0 else np.zeros(3)
        inertia[i] = Ibar - parallel_axis(m, com[i])
    return mass, com, inertia


def pack(model: RobotModel, params: Array | None = None, gravity: Array | None = None) -> Array:
    """Flat float64 array of the model for the compiled kernels (layout: :mod:`armgym.dynamics.layout`).

    ``params`` (13 n,) overrides :func:`dynamic_parameters` (used to build regressor columns);
    ``gravity`` (3,) overrides ``model.gravity``.
    """
    n = model.n
    pi = (dynamic_parameters(model) if params is None else np.asarray(params, float)).reshape(n, -1)
    P = np.zeros(L.G_SIZE + L.J_SIZE * n)
    P[L.G_BASE : L.G_BASE + 12] = model.base[:3, :].reshape(-1)
    P[L.G_TOOL : L.G_TOOL + 12] = model.tool[:3, :].reshape(-1)
    P[L.G_GRAV : L.G_GRAV + 3] = model.gravity if gravity is None else gravity
    for i in range(n):
        o = L.G_SIZE + L.J_SIZE * i
        link = model.links[i]
        P[o + L.J_A], P[o + L.J_CA], P[o + L.J_SA] = link.a, np.cos(link.alpha), np.sin(link.alpha)
        P[o + L.J_KIND] = _KIND[model.convention]
        if _KIND[model.convention] == L.KIND_GENERAL:
            P[o + L.J_ORIGIN : o + L.J_ORIGIN + 12] = model.pre[i][:3, :].reshape(-1)
        P[o + L.J_THETA] = model.theta0[i]
        P[o + L.J_D] = model.d0[i]
        P[o + L.J_REV] = 1.0 if model.revolute[i] else 0.0
        P[o + L.J_M] = pi[i, 0]
        P[o + L.J_H : o + L.J_H + 3] = pi[i, 1:4]
        ixx, iyy, izz, ixy, ixz, iyz = pi[i, 4:10]
        P[o + L.J_I : o + L.J_I + 9] = [ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz]
        P[o + L.J_IM] = pi[i, 10]
        P[o + L.J_KR] = model.gear_ratio[i]
        P[o + L.J_FV] = pi[i, 11]
        P[o + L.J_FS] = pi[i, 12]
    P.setflags(write=False)
    return P
