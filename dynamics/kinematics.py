"""Direct kinematics by Denavit-Hartenberg (Siciliano et al. 2009, sec. 2.8-2.9), batched.

Conventions are in :mod:`armgym.dynamics.robot`: link transform A_i = pre_i joint_i(q_i) post_i,
which is A_i = Rot_z(theta_i) Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i) for standard DH (eq. 2.52).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


def joint_positions(model: RobotModel, q: ArrayLike, name: str = "q") -> Array:
    """Validate a joint vector q (..., n) [rad or m] for ``model`` and return it as float64."""
    return as_float_array(q, name, (model.n,))


def dh_transform(a: ArrayLike, alpha: ArrayLike, d: ArrayLike, theta: ArrayLike) -> Array:
    """Standard DH A = Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha) (eq. 2.52), broadcast (..., 4, 4)."""
    a, alpha, d, theta = np.broadcast_arrays(
        *(
            as_float_array(x, nm)
            for x, nm in zip((a, alpha, d, theta), ("a", "alpha", "d", "theta"), strict=True)
        )
    )
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    A = np.zeros(a.shape + (4, 4))
    A[..., 0, :] = np.stack([ct, -st * ca, st * sa, a * ct], axis=-1)
    A[..., 1, :] = np.stack([st, ct * ca, -ct * sa, a * st], axis=-1)
    A[..., 2, 1], A[..., 2, 2], A[..., 2, 3] = sa, ca, d
    A[..., 3, 3] = 1.0
    return A


def _joint_motion(model: RobotModel, q: Array) -> Array:
    """Rot_z(theta_i) Trans_z(d_i) for every joint, (..., n, 4, 4)."""
    theta = model.theta0 + np.where(model.revolute, q, 0.0)
    d = model.d0 + np.where(model.revolute, 0.0, q)
    c, s = np.cos(theta), np.sin(theta)
    M = np.zeros(q.shape + (4, 4))
    M[..., 0, 0], M[..., 0, 1] = c, -s
    M[..., 1, 0], M[..., 1, 1] = s, c
    M[..., 2, 2], M[..., 2, 3], M[..., 3, 3] = 1.0, d, 1.0
    return M


def link_transforms(model: RobotModel, q: ArrayLike) -> Array:
    """A_i^{i-1}(q_i) for i = 1..n, (..., n, 4, 4)."""
    q = joint_positions(model, q)
    return model.pre @ _joint_motion(model, q) @ model.post


def link_frames(model: RobotModel, q: ArrayLike) -> Array:
    """Frames 0..n in the base frame, (..., n+1, 4, 4); frame 0 is ``model.base``.

    See also: RTB ``fkine_all``, Pinocchio ``framesForwardKinematics``.
    """
    A = link_transforms(model, q)
    frames = np.empty(A.shape[:-3] + (model.n + 1, 4, 4))
    frames[..., 0, :, :] = model.base
    for i in range(model.n):
        frames[..., i + 1, :, :] = frames[..., i, :, :] @ A[..., i, :, :]
    return frames


def forward_kinematics(model: RobotModel, q: ArrayLike) -> Array:
    """Tool frame in the base frame, T = base A_1 ... A_n tool, (..., 4, 4).

    q: (..., n) [rad for revolute, m for prismatic]. See also: RTB ``fkine``.
    """
    return link_frames(model, q)[..., -1, :, :] @ model.tool


def joint_axes(model: RobotModel, frames: Array) -> tuple[Array, Array]:
    """Axis z (..., n, 3) and origin p (..., n, 3) of every joint frame, from ``link_frames``.

    Standard DH: joint i acts about z_{i-1} through o_{i-1}; modified DH: about z_i through o_i
    (both are the frame ``T_{i-1} pre_i``, fixed to link i-1).
    """
    J = frames[..., :-1, :, :] @ model.pre
    return J[..., :3, 2], J[..., :3, 3]
