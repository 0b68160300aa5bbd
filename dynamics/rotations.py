"""Orientation representations (Siciliano et al. 2009, sec. 2.2-2.7), batched.

Every function takes arrays with any number of leading (batch) dims and returns arrays of
matching leading dims: angles ``(...)``, vectors ``(..., 3)``, matrices ``(..., 3, 3)``,
quaternions ``(..., 4)`` scalar-first ``[eta, eps_x, eps_y, eps_z]``.

Representations and their singular cases:

* ZYZ Euler ``[phi, theta, psi]``, R = Rz(phi) Ry(theta) Rz(psi). The inverse has two branches,
  theta in (0, pi) (``branch=+1``, default) and theta in (-pi, 0) (``branch=-1``). At
  sin(theta) = 0 only phi + psi (theta = 0) or phi - psi (theta = pi) is defined; we return
  phi = 0 and put the whole rotation about z into psi.
* Roll-pitch-yaw ``[roll, pitch, yaw]``, R = Rz(yaw) Ry(pitch) Rx(roll). Branches pitch in
  (-pi/2, pi/2) (``branch=+1``) and (pi/2, 3pi/2) folded to (-pi, pi] (``branch=-1``). At
  cos(pitch) = 0 only yaw -+ roll is defined; we return roll = 0.
* Angle-axis ``(r, theta)``, theta in [0, pi]. theta = 0: axis [1, 0, 0] by convention.
  theta = pi: axis and -axis give the same R; we return the one whose largest component is
  positive.
* Unit quaternion, eta >= 0 where extracted from a matrix (Shepperd's method, which equals the
  textbook's sign formula eq. 2.30-2.31 whenever eta > 0 and stays accurate as eta -> 0).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array, finite_products

Array = NDArray[np.float64]

#: Below this |sin(theta)| (ZYZ) or |cos(pitch)| (RPY) the Euler inverse is treated as singular.
EULER_SINGULAR_TOL = 1e-9
_UNIT_TOL = 1e-6


def _elementary(angle: ArrayLike, axis: int) -> Array:
    a = as_float_array(angle, "angle")
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle: ArrayLike) -> Array:
    """Elementary rotation about x. angle: (...) [rad] -> (..., 3, 3)."""
    return _elementary(angle, 0)


def rot_y(angle: ArrayLike) -> Array:
    """Elementary rotation about y. angle: (...) [rad] -> (..., 3, 3)."""
    return _elementary(angle, 1)


def rot_z(angle: ArrayLike) -> Array:
    """Elementary rotation about z. angle: (...) [rad] -> (..., 3, 3)."""
    return _elementary(angle, 2)


def skew(w: ArrayLike) -> Array:
    """Skew-symmetric operator S(w), S(w) v = w x v. w: (..., 3) -> (..., 3, 3)."""
    w = as_float_array(w, "w", (3,))
    S = np.zeros(w.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -w[..., 2], w[..., 1]
    S[..., 1, 0], S[..., 1, 2] = w[..., 2], -w[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -w[..., 1], w[..., 0]
    return S


def vee(S: ArrayLike) -> Array:
    """Inverse of :func:`skew` applied to the skew part of S: (..., 3, 3) -> (..., 3)."""
    S = as_float_array(S, "S", (3, 3))
    return 0.5 * np.stack(
        [S[..., 2, 1] - S[..., 1, 2], S[..., 0, 2] - S[..., 2, 0], S[..., 1, 0] - S[..., 0, 1]],
        axis=-1,
    )


@finite_products
def compose_rotations(*rotations: ArrayLike, frame: str = "current") -> Array:
    """Compose successive rotations (sec. 2.4).

    ``frame="current"``: each rotation is about the axes of the frame the previous ones produced,
    R = R1 R2 ... Rk. ``frame="fixed"``: each is about the fixed original axes, R = Rk ... R2 R1.
    """
    if frame not in ("current", "fixed"):
        raise ValueError(f"frame must be 'current' or 'fixed', got {frame!r}")
    if not rotations:
        raise ValueError("compose_rotations needs at least one rotation")
    mats = [as_float_array(R, f"rotations[{i}]", (3, 3)) for i, R in enumerate(rotations)]
    if frame == "fixed":
        mats = mats[::-1]
    out = mats[0]
    for R in mats[1:]:
        out = out @ R
    return out


def _check_branch(branch: int) -> None:
    if branch not in (1, -1):
        raise ValueError(f"branch must be +1 or -1, got {branch!r}")


def euler_zyz_to_matrix(phi: ArrayLike) -> Array:
    """ZYZ Euler angles [phi, theta, psi] (..., 3) [rad] -> R (..., 3, 3) (eq. 2.18)."""
    phi = as_float_array(phi, "phi", (3,))
    return rot_z(phi[..., 0]) @ rot_y(phi[..., 1]) @ rot_z(phi[..., 2])


def matrix_to_euler_zyz(R: ArrayLike, branch: int = 1) -> Array:
    """R (..., 3, 3) -> ZYZ angles (..., 3) (eq. 2.19-2.20).

    branch=+1 gives theta in (0, pi), branch=-1 theta in (-pi, 0). Where |sin theta| is below
    :data:`EULER_SINGULAR_TOL`, phi = 0 and psi carries the rotation about z (module docstring).
    """
    _check_branch(branch)
    R = as_float_array(R, "R", (3, 3))
    s = branch * np.hypot(R[..., 0, 2], R[..., 1, 2])
    theta = np.arctan2(s, R[..., 2, 2])
    phi = np.arctan2(branch * R[..., 1, 2], branch * R[..., 0, 2])
    psi = np.arctan2(branch * R[..., 2, 1], -branch * R[..., 2, 0])
    singular = np.abs(s) < EULER_SINGULAR_TOL
    phi = np.where(singular, 0.0, phi)
    psi = np.where(singular, np.arctan2(R[..., 1, 0], R[..., 1, 1]), psi)
    return np.stack([phi, theta, psi], axis=-1)


def rpy_to_matrix(rpy: ArrayLike) -> Array:
    """Roll-pitch-yaw [roll, pitch, yaw] (..., 3) [rad] -> R = Rz(yaw) Ry(pitch) Rx(roll)."""
    rpy = as_float_array(rpy, "rpy", (3,))
    return rot_z(rpy[..., 2]) @ rot_y(rpy[..., 1]) @ rot_x(rpy[..., 0])


def matrix_to_rpy(R: ArrayLike, branch: int = 1) -> Array:
    """R (..., 3, 3) -> [roll, pitch, yaw] (..., 3) (eq. 2.22-2.23).

    branch=+1: pitch in (-pi/2, pi/2); branch=-1: the other solution, |pitch| > pi/2. Where
    |cos pitch| is below :data:`EULER_SINGULAR_TOL`, roll = 0 and yaw carries the rest.
    """
    _check_branch(branch)
    R = as_float_array(R, "R", (3, 3))
    c = branch * np.hypot(R[..., 2, 1], R[..., 2, 2])
    pitch = np.arctan2(-R[..., 2, 0], c)
    roll = np.arctan2(branch * R[..., 2, 1], branch * R[..., 2, 2])
    yaw = np.arctan2(branch * R[..., 1, 0], branch * R[..., 0, 0])
    singular = np.abs(c) < EULER_SINGULAR_TOL
    roll = np.where(singular, 0.0, roll)
    yaw = np.where(singular, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), yaw)
    return np.stack([roll, pitch, yaw], axis=-1)


def _check_unit(v: Array, name: str) -> None:
    norm = np.linalg.norm(v, axis=-1)
    if np.any(np.abs(norm - 1.0) > _UNIT_TOL):
        worst = float(norm.flat[np.argmax(np.abs(norm - 1.0))])
        raise ValueError(f"{name} must have unit norm (within {_UNIT_TOL}), got norm {worst:.6g}")


def axis_angle_to_matrix(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rodrigues' formula (eq. 2.25). axis: (..., 3) unit vector, angle: (...) [rad] -> (..., 3, 3)."""
    r = as_float_array(axis, "axis", (3,))
    th = as_float_array(angle, "angle")
    _check_unit(r, "axis")
    c, s = np.cos(th)[..., None, None], np.sin(th)[..., None, None]
    rrT = r[..., :, None] * r[..., None, :]
    return c * np.eye(3) + s * skew(r) + (1.0 - c) * rrT


def matrix_to_axis_angle(R: ArrayLike) -> tuple[Array, Array]:
    """R (..., 3, 3) -> (axis (..., 3), angle (...) in [0, pi]) (eq. 2.27-2.28).

    Uses the skew part sin(theta) r for theta <= pi/2 and the symmetric part (1 - cos theta) r r^T
    beyond, so both theta -> 0 and theta -> pi stay accurate. Conventions at theta = 0 and pi are
    in the module docstring.
    """
    R = as_float_array(R, "R", (3, 3))
    v = vee(R)  # sin(theta) r
    sin_t = np.linalg.norm(v, axis=-1)
    cos_t = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(sin_t, cos_t)
    small = sin_t > 0
    axis_skew = np.where(small[..., None], v / np.where(small, sin_t, 1.0)[..., None], 0.0)
    # symmetric part: (R + R^T)/2 - cos I = (1 - cos) r r^T; take its largest column
    Bsym = 0.5 * (R + np.swapaxes(R, -1, -2)) - cos_t[..., None, None] * np.eye(3)
    k = np.argmax(np.diagonal(Bsym, axis1=-2, axis2=-1), axis=-1)
    col = np.take_along_axis(Bsym, k[..., None, None], axis=-1)[..., 0]
    col_norm = np.linalg.norm(col, axis=-1, keepdims=True)
    col = col / np.where(col_norm > 0, col_norm, 1.0)
    dot = np.sum(col * v, axis=-1)
    sign = np.where(dot < 0, -1.0, 1.0)
    at_pi = (sin_t == 0) & (cos_t < 0)
    big = np.take_along_axis(col, np.argmax(np.abs(col), axis=-1)[..., None], axis=-1)[..., 0]
    sign = np.where(at_pi, np.where(big < 0, -1.0, 1.0), sign)
    axis_sym = col * sign[..., None]
    axis = np.where((cos_t < 0)[..., None], axis_sym, axis_skew)
    zero = (sin_t == 0) & (cos_t >= 0)
    axis = np.where(zero[..., None], np.array([1.0, 0.0, 0.0]), axis)
    return axis, angle


def rotation_log(R: ArrayLike) -> Array:
    """Rotation vector r * theta (..., 3) of R (..., 3, 3), |theta| in [0, pi]."""
    axis, angle = matrix_to_axis_angle(R)
    return axis * angle[..., None]


def rotation_exp(rotvec: ArrayLike) -> Array:
    """R (..., 3, 3) of the rotation vector r * theta (..., 3); inverse of :func:`rotation_log`."""
    w = as_float_array(rotvec, "rotvec", (3,))
    with np.errstate(over="ignore"):
        th = np.linalg.norm(w, axis=-1)
    if not np.isfinite(th).all():
        raise ValueError("rotvec is too large: its norm (the angle) overflows float64")
    safe = np.where(th > 0, th, 1.0)
    axis = np.where((th > 0)[..., None], w / safe[..., None], np.array([1.0, 0.0, 0.0]))
    return axis_angle_to_matrix(axis, th)


def quaternion_to_matrix(Q: ArrayLike) -> Array:
    """Unit quaternion [eta, eps] (..., 4) -> R (..., 3, 3) (eq. 2.29)."""
    Q = as_float_array(Q, "Q", (4,))
    _check_unit(Q, "Q")
    eta, eps = Q[..., 0], Q[..., 1:]
    ex, ey, ez = eps[..., 0], eps[..., 1], eps[..., 2]
    R = np.empty(Q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 2 * (eta**2 + ex**2) - 1
    R[..., 0, 1] = 2 * (ex * ey - eta * ez)
    R[..., 0, 2] = 2 * (ex * ez + eta * ey)
    R[..., 1, 0] = 2 * (ex * ey + eta * ez)
    R[..., 1, 1] = 2 * (eta**2 + ey**2) - 1
    R[..., 1, 2] = 2 * (ey * ez - eta * ex)
    R[..., 2, 0] = 2 * (ex * ez - eta * ey)
    R[..., 2, 1] = 2 * (ey * ez + eta * ex)
    R[..., 2, 2] = 2 * (eta**2 + ez**2) - 1
    return R


def matrix_to_quaternion(R: ArrayLike) -> Array:
    """R (..., 3, 3) -> unit quaternion (..., 4) with eta >= 0 (eq. 2.30-2.31, Shepperd's method).

    The largest of eta^2, eps_x^2, eps_y^2, eps_z^2 is taken from the diagonal and the others
    from off-diagonal sums and differences, so no component is found by a sqrt of a small
    number. The result is then flipped to eta >= 0; at eta = 0 (theta = pi) the largest eps
    component is made positive.
    """
    R = as_float_array(R, "R", (3, 3))
    r = R
    t = np.stack(
        [
            1 + r[..., 0, 0] + r[..., 1, 1] + r[..., 2, 2],
            1 + r[..., 0, 0] - r[..., 1, 1] - r[..., 2, 2],
            1 - r[..., 0, 0] + r[..., 1, 1] - r[..., 2, 2],
            1 - r[..., 0, 0] - r[..., 1, 1] + r[..., 2, 2],
        ],
        axis=-1,
    )  # 4 eta^2, 4 ex^2, 4 ey^2, 4 ez^2
    k = np.argmax(t, axis=-1)
    d32, d13, d21 = r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]
    s12, s13, s23 = r[..., 0, 1] + r[..., 1, 0], r[..., 0, 2] + r[..., 2, 0], r[..., 1, 2] + r[..., 2, 1]
    tk = np.take_along_axis(t, k[..., None], axis=-1)[..., 0]
    # rows: 4 * q_k * [eta, ex, ey, ez] for each choice of k
    cand = np.stack(
        [
            np.stack([tk, d32, d13, d21], axis=-1),
            np.stack([d32, tk, s12, s13], axis=-1),
            np.stack([d13, s12, tk, s23], axis=-1),
            np.stack([d21, s13, s23, tk], axis=-1),
        ],
        axis=-2,
    )
    Q = np.take_along_axis(cand, k[..., None, None], axis=-2)[..., 0, :]
    Q = Q / (2.0 * np.sqrt(tk))[..., None]
    Q = Q / np.linalg.norm(Q, axis=-1, keepdims=True)
    flip = Q[..., 0] < 0
    at_pi = Q[..., 0] == 0
    big = np.take_along_axis(Q[..., 1:], np.argmax(np.abs(Q[..., 1:]), axis=-1)[..., None], -1)
    flip = flip | (at_pi & (big[..., 0] < 0))
    return np.where(flip[..., None], -Q, Q)


@finite_products
def quaternion_multiply(Q1: ArrayLike, Q2: ArrayLike) -> Array:
    """Quaternion product Q1 * Q2 (eq. 2.37), (..., 4) x (..., 4) -> (..., 4), broadcasting."""
    Q1 = as_float_array(Q1, "Q1", (4,))
    Q2 = as_float_array(Q2, "Q2", (4,))
    e1, v1, e2, v2 = Q1[..., :1], Q1[..., 1:], Q2[..., :1], Q2[..., 1:]
    eta = e1 * e2 - np.sum(v1 * v2, axis=-1, keepdims=True)
    eps = e1 * v2 + e2 * v1 + np.cross(v1, v2)
    return np.concatenate([eta, eps], axis=-1)


def quaternion_inverse(Q: ArrayLike) -> Array:
    """Inverse of a unit quaternion, {eta, -eps} (..., 4)."""
    Q = as_float_array(Q, "Q", (4,))
    _check_unit(Q, "Q")
    return Q * np.array([1.0, -1.0, -1.0, -1.0])


def axis_angle_to_quaternion(axis: ArrayLike, angle: ArrayLike) -> Array:
    """(axis (..., 3) unit, angle (...)) -> Q = [cos(theta/2), sin(theta/2) r] (..., 4)."""
    r = as_float_array(axis, "axis", (3,))
    th = as_float_array(angle, "angle")
    _check_unit(r, "axis")
    return np.concatenate([np.cos(th / 2)[..., None], np.sin(th / 2)[..., None] * r], axis=-1)


def quaternion_to_axis_angle(Q: ArrayLike) -> tuple[Array, Array]:
    """Unit quaternion (..., 4) -> (axis (..., 3), angle (...) in [0, pi]), same conventions as
    :func:`matrix_to_axis_angle` (Q and -Q give the same result)."""
    return matrix_to_axis_angle(quaternion_to_matrix(Q))
