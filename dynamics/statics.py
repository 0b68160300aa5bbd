"""Statics and the kineto-statics duality (Siciliano et al. 2009, sec. 3.8), batched.

The wrench h = [f; mu] (..., 6) is what the end effector exerts on the environment, in the base
frame, applied at the tool point. At equilibrium the joints must supply tau = g(q) + J^T(q) h.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array
from armgym.dynamics.jacobians import geometric_jacobian
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


def contact_torque(model: RobotModel, q: ArrayLike, h: ArrayLike) -> Array:
    """Joint torques J^T(q) h (..., n) [N m or N] balancing the end-effector wrench h (..., 6)
    [N; N m] (eq. 3.111). See also: RTB ``pay``."""
    h = as_float_array(h, "h", (6,))
    J = geometric_jacobian(model, q)
    return np.einsum("...ji,...j->...i", J, h)


@dataclass(frozen=True)
class JacobianSubspaces:
    """Orthonormal bases (columns) of the four fundamental subspaces of J (6 x n) at one q.

    range_J: end-effector velocities the joints can produce; null_J: joint velocities that do
    not move the end effector; range_JT: joint torques that balance some wrench; null_JT:
    wrenches the structure bears with zero joint torque.
    """

    rank: int
    range_J: Array
    null_J: Array
    range_JT: Array
    null_JT: Array


def jacobian_subspaces(model: RobotModel, q: ArrayLike, tol: float = 1e-9) -> JacobianSubspaces:
    """SVD bases of R(J), N(J), R(J^T), N(J^T) at a single configuration q (n,)."""
    q = as_float_array(q, "q", (model.n,))
    if q.ndim != 1:
        raise ValueError(f"jacobian_subspaces takes one configuration q (n,), got {q.shape}")
    J = geometric_jacobian(model, q)
    U, s, Vt = np.linalg.svd(J)
    r = int(np.sum(s > tol * max(1.0, s[0])))
    return JacobianSubspaces(rank=r, range_J=U[:, :r], null_J=Vt[r:].T, range_JT=Vt[:r].T, null_JT=U[:, r:])


def unbalanced_wrenches(model: RobotModel, q: ArrayLike, tol: float = 1e-9) -> Array:
    """Basis (6, k) of the wrenches h with J^T h = 0: borne by the structure, no joint torque."""
    return jacobian_subspaces(model, q, tol).null_JT
