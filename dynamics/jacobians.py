"""Differential kinematics (Siciliano et al. 2009, sec. 3.1-3.6), batched.

Rows are (linear; angular) = (v; omega) in the base frame, at the tool point. Column i of the
geometric Jacobian (eq. 3.30): revolute [z_{i-1} x (p_e - p_{i-1}); z_{i-1}], prismatic [z_{i-1}; 0]
(for modified DH the joint axis is z_i through o_i, see :func:`kinematics.joint_axes`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array
from armgym.dynamics.kinematics import joint_axes, joint_positions, link_frames
from armgym.dynamics.robot import RobotModel
from armgym.dynamics.rotations import matrix_to_euler_zyz, matrix_to_rpy

Array = NDArray[np.float64]

#: |det T(phi)| below this is a representation singularity of the analytical Jacobian.
REPRESENTATION_SINGULAR_TOL = 1e-9


def position_columns(model: RobotModel, z: Array, p: Array, point: Array, moved_by: int) -> Array:
    """J_P (..., 3, n) of a point (..., 3) moved by joints 1..``moved_by``, from the joint axes z
    and origins p (..., n, 3) (the upper rows of eq. 3.30: z_{j-1} x (point - p_{j-1}) for a
    revolute joint, z_{j-1} for a prismatic one); the columns of later joints are zero."""
    J = np.zeros(point.shape[:-1] + (3, model.n))
    for j in range(moved_by):
        J[..., :, j] = np.cross(z[..., j, :], point - p[..., j, :]) if model.revolute[j] else z[..., j, :]
    return J


def point_jacobian(model: RobotModel, frames: Array, point: Array, body: int) -> Array:
    """Jacobian (..., 6, n) of a point (..., 3) fixed to link ``body`` (1..n), from ``frames``.

    Columns of joints beyond ``body`` are zero. Used for the tool point and link centres of mass.
    """
    z, p = joint_axes(model, frames)
    J = np.zeros(frames.shape[:-3] + (6, model.n))
    J[..., :3, :] = position_columns(model, z, p, point, body)
    for j in range(body):
        if model.revolute[j]:
            J[..., 3:, j] = z[..., j, :]
    return J


def tool_point(model: RobotModel, frames: Array) -> Array:
    """Position (..., 3) [m] of the tool point in the base frame."""
    return (frames[..., -1, :, :] @ model.tool)[..., :3, 3]


def geometric_jacobian(model: RobotModel, q: ArrayLike) -> Array:
    """Geometric Jacobian J = [J_P; J_O] (..., 6, n) at the tool point, base frame (eq. 3.30).

    See also: RTB ``jacob0``, Pinocchio ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``.
    """
    frames = link_frames(model, q)
    return point_jacobian(model, frames, tool_point(model, frames), model.n)


def euler_rate_matrix(angles: ArrayLike, representation: str = "zyz") -> Array:
    """T(phi) (..., 3, 3) with omega = T(phi) phi_dot (eq. 3.64 for ZYZ).

    ``representation="zyz"``: angles [phi, theta, psi]; ``"rpy"``: angles [roll, pitch, yaw] with
    R = Rz(yaw) Ry(pitch) Rx(roll). det T = -sin(theta) (ZYZ), cos(pitch) (RPY).
    """
    a = as_float_array(angles, "angles", (3,))
    T = np.zeros(a.shape[:-1] + (3, 3))
    if representation == "zyz":
        ph, th = a[..., 0], a[..., 1]
        T[..., 0, 1], T[..., 0, 2] = -np.sin(ph), np.cos(ph) * np.sin(th)
        T[..., 1, 1], T[..., 1, 2] = np.cos(ph), np.sin(ph) * np.sin(th)
        T[..., 2, 0], T[..., 2, 2] = 1.0, np.cos(th)
    elif representation == "rpy":
        p, y = a[..., 1], a[..., 2]
        T[..., 0, 0], T[..., 0, 1] = np.cos(y) * np.cos(p), -np.sin(y)
        T[..., 1, 0], T[..., 1, 1] = np.sin(y) * np.cos(p), np.cos(y)
        T[..., 2, 0], T[..., 2, 2] = -np.sin(p), 1.0
    else:
        raise ValueError(f"representation must be 'zyz' or 'rpy', got {representation!r}")
    return T


def tool_orientation_angles(model: RobotModel, q: ArrayLike, representation: str = "zyz") -> Array:
    """Euler angles (..., 3) of the tool orientation, the branch used by :func:`analytical_jacobian`."""
    from armgym.dynamics.kinematics import forward_kinematics

    R = forward_kinematics(model, q)[..., :3, :3]
    if representation == "zyz":
        return matrix_to_euler_zyz(R)
    if representation == "rpy":
        return matrix_to_rpy(R)
    raise ValueError(f"representation must be 'zyz' or 'rpy', got {representation!r}")


def analytical_jacobian(model: RobotModel, q: ArrayLike, representation: str = "zyz") -> Array:
    """Analytical Jacobian J_A (..., 6, n), rows (p_dot; phi_dot), with J = T_A(phi) J_A (eq. 3.66).

    phi are the tool's ZYZ or RPY angles (default branch). Raises ``ValueError`` at a
    representation singularity (sin theta = 0 for ZYZ, cos pitch = 0 for RPY), where J_A does
    not exist.
    """
    J = geometric_jacobian(model, q)
    phi = tool_orientation_angles(model, q, representation)
    T = euler_rate_matrix(phi, representation)
    det = np.linalg.det(T)
    if np.any(np.abs(det) < REPRESENTATION_SINGULAR_TOL):
        raise ValueError(
            f"analytical_jacobian: the tool orientation at q is a representation singularity of "
            f"{representation!r} angles "
            f"(|det T(phi)| < {REPRESENTATION_SINGULAR_TOL}); use the geometric Jacobian or "
            "another representation"
        )
    JA = J.copy()
    JA[..., 3:, :] = np.linalg.solve(T, J[..., 3:, :])
    return JA


def jacobian_derivative(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """Time derivative J_dot(q, qd) (..., 6, n) of the geometric Jacobian, computed analytically.

    For a revolute column, d/dt[z_j x (p_e - p_j)] = (w_j x z_j) x (p_e - p_j) + z_j x (pd_e - pd_j),
    d/dt z_j = w_j x z_j, where w_j is the angular velocity of the link carrying joint j's axis.
    """
    q = joint_positions(model, q)
    qd = as_float_array(qd, "qd", (model.n,))
    frames = link_frames(model, q)
    z, p = joint_axes(model, frames)
    pe = tool_point(model, frames)
    J = point_jacobian(model, frames, pe, model.n)
    pd_e = np.einsum("...ij,...j->...i", J[..., :3, :], qd)
    n = model.n
    Jd = np.zeros_like(J)
    omega = np.zeros(J.shape[:-2] + (3,))  # angular velocity of the link carrying axis j
    pd_j = np.zeros(J.shape[:-2] + (3,))  # velocity of joint j's origin
    for j in range(n):
        if j > 0:
            # velocity of p_j: sum over k < j of column k of the Jacobian of point p_j
            pd_j = np.zeros_like(pd_j)
            for k in range(j):
                if model.revolute[k]:
                    pd_j += np.cross(z[..., k, :], p[..., j, :] - p[..., k, :]) * qd[..., k, None]
                else:
                    pd_j += z[..., k, :] * qd[..., k, None]
        zd = np.cross(omega, z[..., j, :])
        if model.revolute[j]:
            Jd[..., :3, j] = np.cross(zd, pe - p[..., j, :]) + np.cross(z[..., j, :], pd_e - pd_j)
            Jd[..., 3:, j] = zd
            omega = omega + z[..., j, :] * qd[..., j, None]
        else:
            Jd[..., :3, j] = zd
    return Jd


def manipulability(model: RobotModel, q: ArrayLike) -> Array:
    """Manipulability w = sqrt(det(J J^T)) (...) of the task-space rows ``model.task_space``.

    For a task space with more rows than joints the measure is 0 by definition.
    """
    J = geometric_jacobian(model, q)[..., model.task_rows, :]
    if J.shape[-2] > J.shape[-1]:
        return np.zeros(J.shape[:-2])
    return np.sqrt(np.clip(np.linalg.det(J @ np.swapaxes(J, -1, -2)), 0.0, None))


@dataclass(frozen=True)
class SingularityReport:
    """Result of :func:`singularity_report` for a single configuration or a batch.

    rank (...): numerical rank of the task-space Jacobian; sigma_min (...): its smallest singular
    value; singular (...): rank below full; names: for each named singularity of the robot
    (YAML ``singularities``), a (...) bool array.
    """

    rank: NDArray[np.int64]
    sigma_min: Array
    singular: NDArray[np.bool_]
    names: dict[str, NDArray[np.bool_]]

    def active(self) -> list[str]:
        """Names of the singularities present (for a single configuration)."""
        return [k for k, v in self.names.items() if bool(np.all(v))]


def singularity_report(model: RobotModel, q: ArrayLike, tol: float = 1e-6) -> SingularityReport:
    """Rank, smallest singular value and named singularities of the task-space Jacobian.

    Named singularities are geometric tests on the frames (``tol`` in metres or unit vectors):
    ``collinear [i, j, k]`` origins o_i, o_j, o_k on one line (elbow: arm stretched or folded);
    ``point_on_axis [i, k]`` origin o_i on the z axis of frame k (shoulder: wrist point on z_0);
    ``parallel_axes [i, k]`` z_i parallel to z_k (wrist: z_3 aligned with z_5).
    """
    frames = link_frames(model, q)
    J = point_jacobian(model, frames, tool_point(model, frames), model.n)[..., model.task_rows, :]
    sv = np.linalg.svd(J, compute_uv=False)
    full = min(J.shape[-2:])
    scale = np.maximum(sv[..., :1], 1.0)
    rank = np.sum(sv > tol * scale, axis=-1)
    o, z = frames[..., :3, 3], frames[..., :3, 2]
    names: dict[str, NDArray[np.bool_]] = {}
    for name, kind, idx in model.singularities:
        if kind == "collinear":
            i, j, k = idx
            u, v = o[..., j, :] - o[..., i, :], o[..., k, :] - o[..., i, :]
            names[name] = np.linalg.norm(np.cross(u, v), axis=-1) < tol * np.maximum(
                np.linalg.norm(u, axis=-1) * np.linalg.norm(v, axis=-1), tol
            )
        elif kind == "point_on_axis":
            i, k = idx
            r = o[..., i, :] - o[..., k, :]
            names[name] = np.linalg.norm(np.cross(z[..., k, :], r), axis=-1) < tol
        else:
            i, k = idx
            names[name] = np.linalg.norm(np.cross(z[..., i, :], z[..., k, :]), axis=-1) < tol
    return SingularityReport(rank=rank, sigma_min=sv[..., -1], singular=rank < full, names=names)
