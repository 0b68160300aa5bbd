"""Dynamic parameters pi of a robot, the linear parametrisation tau = Y(q, qd, qdd) pi
(Siciliano et al. 2009, sec. 7.2.1), and the packing of a model into the flat array the compiled
kernels read.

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

from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]

PARAMETERS_PER_JOINT = 13
PARAMETER_NAMES = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz", "Im", "Fv", "Fs")

# flat layout read by armgym.dynamics.fast: global block then one block per joint
G_BASE, G_TOOL, G_GRAV, G_SIZE = 0, 12, 24, 27
# per joint: DH a, cos/sin alpha, 1 for modified DH (Rot_x Trans_x before the joint, else after it)
J_A, J_CA, J_SA, J_MOD, J_THETA, J_D, J_REV = 0, 1, 2, 3, 4, 5, 6
J_M, J_H, J_I, J_IM, J_KR, J_FV, J_FS = 7, 8, 11, 20, 21, 22, 23
J_SIZE = 24


def _inertia_about_origin(m: float, com: Array, I_com: Array) -> Array:
    """Parallel-axis theorem: inertia about the frame origin of a body with com ``com``."""
    return I_com + m * (np.dot(com, com) * np.eye(3) - np.outer(com, com))


def dynamic_parameters(model: RobotModel) -> Array:
    """Vector pi (13 n,) of the model's dynamic parameters, ordered as in the module table.

    See also: Pinocchio ``model.inertias[i].toDynamicParameters()`` (same 10 rigid-body terms).
    """
    n = model.n
    pi = np.zeros((n, PARAMETERS_PER_JOINT))
    for i, link in enumerate(model.links):
        m, c, I = link.mass, np.asarray(link.com, float), np.asarray(link.inertia, float)
        Ibar = _inertia_about_origin(m, c, I)
        h = m * c
        if i + 1 < n:  # rotor i+1 rides on link i, at joint i+1's origin (pre_{i+1} in frame i)
            mm = model.links[i + 1].motor_mass
            pm = model.pre[i + 1][:3, 3]
            m, h = m + mm, h + mm * pm
            Ibar = Ibar + mm * (np.dot(pm, pm) * np.eye(3) - np.outer(pm, pm))
        pi[i, 0] = m
        pi[i, 1:4] = h
        pi[i, 4:10] = [Ibar[0, 0], Ibar[1, 1], Ibar[2, 2], Ibar[0, 1], Ibar[0, 2], Ibar[1, 2]]
        pi[i, 10] = link.motor_inertia
        pi[i, 11] = link.viscous
        pi[i, 12] = link.coulomb
    return pi.reshape(-1)


def pack(model: RobotModel, params: Array | None = None, gravity: Array | None = None) -> Array:
    """Flat float64 array of the model for the compiled kernels (layout constants above).

    ``params`` (13 n,) overrides :func:`dynamic_parameters` (used to build regressor columns);
    ``gravity`` (3,) overrides ``model.gravity``.
    """
    n = model.n
    pi = (dynamic_parameters(model) if params is None else np.asarray(params, float)).reshape(n, -1)
    P = np.zeros(G_SIZE + J_SIZE * n)
    P[G_BASE : G_BASE + 12] = model.base[:3, :].reshape(-1)
    P[G_TOOL : G_TOOL + 12] = model.tool[:3, :].reshape(-1)
    P[G_GRAV : G_GRAV + 3] = model.gravity if gravity is None else gravity
    for i in range(n):
        o = G_SIZE + J_SIZE * i
        link = model.links[i]
        P[o + J_A], P[o + J_CA], P[o + J_SA] = link.a, np.cos(link.alpha), np.sin(link.alpha)
        P[o + J_MOD] = 1.0 if model.convention == "modified" else 0.0
        P[o + J_THETA] = model.theta0[i]
        P[o + J_D] = model.d0[i]
        P[o + J_REV] = 1.0 if model.revolute[i] else 0.0
        P[o + J_M] = pi[i, 0]
        P[o + J_H : o + J_H + 3] = pi[i, 1:4]
        ixx, iyy, izz, ixy, ixz, iyz = pi[i, 4:10]
        P[o + J_I : o + J_I + 9] = [ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz]
        P[o + J_IM] = pi[i, 10]
        P[o + J_KR] = model.gear_ratio[i]
        P[o + J_FV] = pi[i, 11]
        P[o + J_FS] = pi[i, 12]
    P.setflags(write=False)
    return P
