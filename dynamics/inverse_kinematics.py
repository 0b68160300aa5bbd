"""Inverse kinematics (Siciliano et al. 2009, sec. 2.12 closed forms, sec. 3.7 CLIK), batched.

Closed-form solvers return *every* solution with a validity mask: an unreachable pose gives
``valid = False`` (and zeros in ``q``), never NaN and never an exception inside a batch.

=================================  ======================  ==========================================
solver                             solutions               robots
=================================  ======================  ==========================================
:func:`ik_three_link_planar`       2 (elbow up / down)     ``three_link_planar`` (position + phi)
:func:`ik_anthropomorphic`         4 (shoulder x elbow)    ``anthropomorphic``
:func:`ik_spherical_wrist`         2 (theta5 sign)         ``spherical_wrist``
                                                           ``anthropomorphic_spherical_wrist``
:func:`ik_decoupled`               8 (4 arm x 2 wrist)     and ``puma560`` (shoulder offset)
=================================  ======================  ==========================================

:func:`clik` integrates the closed-loop inverse kinematics algorithms of sec. 3.7 and
:func:`numerical_ik` uses it to solve a single pose for any robot, with restarts.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array, number, positive
from armgym.dynamics.jacobians import geometric_jacobian
from armgym.dynamics.kinematics import forward_kinematics, link_frames
from armgym.dynamics.robot import RobotModel
from armgym.dynamics.rotations import matrix_to_euler_zyz, matrix_to_quaternion, skew

Array = NDArray[np.float64]
Mask = NDArray[np.bool_]


def _expect(model: RobotModel, n: int, rows: list[tuple[float, float, float]], name: str) -> None:
    """Check that ``model`` has the DH structure (a, alpha, d) per row that a closed form assumes
    (None entries are free)."""
    ok = model.n == n and model.convention == "standard" and bool(model.revolute.all())
    for lk, (a, alpha, d) in zip(model.links, rows, strict=False):
        ok &= (
            (a is None or np.isclose(lk.a, a))
            and np.isclose(lk.alpha, alpha)
            and (d is None or np.isclose(lk.d, d))
        )
        ok &= np.isclose(lk.theta, 0.0)
    ok &= np.allclose(model.base, np.eye(4)) and np.allclose(model.tool, np.eye(4))
    if not ok:
        raise ValueError(
            f"{name} needs the textbook's {name.replace('ik_', '')} structure; {model.name!r} differs"
        )


def _clean(q: Array, valid: Mask) -> Array:
    """Zero the invalid solutions (so no NaN leaves) and wrap angles to (-pi, pi]."""
    q = np.where(valid[..., None], q, 0.0)
    return np.where(q <= -np.pi, q + 2 * np.pi, np.where(q > np.pi, q - 2 * np.pi, q))


def ik_three_link_planar(model: RobotModel, p: ArrayLike, phi: ArrayLike) -> tuple[Array, Mask]:
    """Three-link planar arm (sec. 2.12.1): tool position p (..., 2) [m] and orientation phi (...)
    [rad] -> q (..., 2, 3) for the two elbow branches (s2 >= 0, s2 <= 0), valid (..., 2)."""
    _expect(model, 3, [(None, 0.0, 0.0)] * 3, "ik_three_link_planar")
    a1, a2, a3 = (lk.a for lk in model.links)
    p = as_float_array(p, "p", (2,))
    phi = as_float_array(phi, "phi")
    pw = p - a3 * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
    with np.errstate(over="ignore", invalid="ignore"):  # far beyond reach: c2 = inf, not valid
        c2 = (np.sum(pw**2, axis=-1) - a1**2 - a2**2) / (2 * a1 * a2)
    reach = np.abs(c2) <= 1.0 + 1e-12
    c2 = np.clip(c2, -1.0, 1.0)
    qs = []
    for sign in (1.0, -1.0):
        s2 = sign * np.sqrt(1.0 - c2**2)
        t2 = np.arctan2(s2, c2)
        t1 = np.arctan2(pw[..., 1], pw[..., 0]) - np.arctan2(a2 * s2, a1 + a2 * c2)
        qs.append(np.stack([t1, t2, phi - t1 - t2], axis=-1))
    q = np.stack(qs, axis=-2)
    valid = np.stack([reach, reach], axis=-1)
    return _clean(q, valid), valid


def _anthropomorphic_position(a2: float, a3: float, p: Array) -> tuple[Array, Mask]:
    """Four (theta1, theta2, theta3) solutions (..., 4, 3) placing the tip of an anthropomorphic
    arm (eq. 2.97-2.104) at p (..., 3)."""
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    with np.errstate(over="ignore", invalid="ignore"):  # far beyond reach: c3 = inf, not valid
        c3 = (px**2 + py**2 + pz**2 - a2**2 - a3**2) / (2 * a2 * a3)
        r = np.sqrt(px**2 + py**2)
    reach = (np.abs(c3) <= 1.0 + 1e-12) & np.isfinite(r)
    c3 = np.clip(c3, -1.0, 1.0)
    r = np.where(np.isfinite(r), r, 0.0)
    sols = []
    for shoulder in (1.0, -1.0):  # theta1 = atan2(py, px) or atan2(-py, -px)
        t1 = np.arctan2(shoulder * py, shoulder * px)
        for sign in (1.0, -1.0):
            s3 = sign * np.sqrt(1.0 - c3**2)
            t3 = np.arctan2(s3, c3)
            k1, k2 = a2 + a3 * c3, a3 * s3
            t2 = np.arctan2(k1 * pz - shoulder * k2 * r, shoulder * k1 * r + k2 * pz)
            sols.append(np.stack([t1, t2, t3], axis=-1))
    q = np.stack(sols, axis=-2)
    valid = np.repeat(reach[..., None], 4, axis=-1)
    return q, valid


def ik_anthropomorphic(model: RobotModel, p: ArrayLike) -> tuple[Array, Mask]:
    """Anthropomorphic arm (sec. 2.12.4): tip position p (..., 3) -> the four solutions q (..., 4, 3)
    (shoulder right/left x elbow up/down), valid (..., 4)."""
    _expect(model, 3, [(0.0, np.pi / 2, 0.0), (None, 0.0, 0.0), (None, 0.0, 0.0)], "ik_anthropomorphic")
    q, valid = _anthropomorphic_position(model.links[1].a, model.links[2].a, as_float_array(p, "p", (3,)))
    return _clean(q, valid), valid


def ik_spherical_wrist(model: RobotModel, R: ArrayLike) -> tuple[Array, Mask]:
    """Spherical wrist (sec. 2.12.5): R_6^3 (..., 3, 3) -> ZYZ joint angles q (..., 2, 3) for
    theta5 in (0, pi) and (-pi, 0); both always valid. At the wrist singularity (sin theta5 = 0)
    only theta4 + theta6 is determined and the two rows coincide."""
    _expect(model, 3, [(0.0, -np.pi / 2, 0.0), (0.0, np.pi / 2, 0.0), (0.0, 0.0, None)], "ik_spherical_wrist")
    R = as_float_array(R, "R", (3, 3))
    q = np.stack([matrix_to_euler_zyz(R, 1), matrix_to_euler_zyz(R, -1)], axis=-2)
    valid = np.ones(q.shape[:-1], dtype=bool)
    return _clean(q, valid), valid


def _wrist_arm_structure(model: RobotModel) -> float:
    """Check the 6R-with-spherical-wrist structure :func:`ik_decoupled` solves; return sigma =
    -sin(alpha3) (+1 for the PUMA 560, -1 for the textbook's anthropomorphic arm with wrist)."""
    L = model.links
    ok = (
        model.n == 6
        and model.convention == "standard"
        and bool(model.revolute.all())
        and all(np.isclose(lk.theta, 0.0) for lk in L)
        and np.isclose(L[0].a, 0)
        and np.isclose(L[0].alpha, np.pi / 2)
        and np.isclose(L[1].alpha, 0)
        and np.isclose(abs(L[2].alpha), np.pi / 2)
        and np.isclose(L[3].alpha, -L[2].alpha)
        and np.isclose(L[4].alpha, L[2].alpha)
        and np.isclose(L[5].alpha, 0)
        and all(np.isclose(L[k].a, 0) for k in (3, 4, 5))
        and np.isclose(L[4].d, 0)
    )
    if not ok:
        raise ValueError(
            f"ik_decoupled needs a 6R arm with a spherical wrist of the textbook/PUMA type; "
            f"{model.name!r} differs"
        )
    return -float(np.sin(L[2].alpha))


def ik_decoupled(model: RobotModel, T: ArrayLike) -> tuple[Array, Mask]:
    """Kinematic decoupling (sec. 2.12.2) for 6R arms with a spherical wrist: the textbook's
    anthropomorphic arm with spherical wrist and the PUMA 560 (shoulder offset d2 + d3, elbow
    offset a3). Tool pose T (..., 4, 4) in the base frame -> eight solutions q (..., 8, 6),
    valid (..., 8).

    The wrist centre p_W = p_6 - d6 z_6 fixes q1..q3: with D = d2 + d3 the offset along z1,
    q1 = atan2(py, px) + asin(D / r) or its mirror (r = |(px, py)| >= |D|), then the planar
    problem a2 (c2, s2) + L (cos(q23 + beta), sin(q23 + beta)) = (X, Y) with L = sqrt(a3^2 + d4^2),
    beta = atan2(sigma d4, a3) has two elbow solutions. R_6^3 = R_3^T R_6 then gives q4..q6 as
    ZYZ angles (two branches; theta5's sign flipped where alpha4 = +pi/2, as on the PUMA).
    """
    sigma = _wrist_arm_structure(model)
    L = model.links
    T = as_float_array(T, "T", (4, 4))
    from armgym.dynamics.transforms import inverse_transform

    T6 = inverse_transform(model.base) @ T @ inverse_transform(model.tool)
    a2, a3, d1, D, d4, d6 = L[1].a, L[2].a, L[0].d, L[1].d + L[2].d, L[3].d, L[5].d
    pw = T6[..., :3, 3] - d6 * T6[..., :3, 2]
    px, py, pz = pw[..., 0], pw[..., 1], pw[..., 2] - d1
    r = np.hypot(px, py)
    ell = np.hypot(a3, d4)
    beta = np.arctan2(sigma * d4, a3)
    batch = T.shape[:-2]
    q = np.zeros(batch + (8, 6))
    valid = np.zeros(batch + (8,), dtype=bool)
    shoulder_ok = r >= abs(D) - 1e-12
    asin = np.arcsin(np.clip(D / np.where(r > 0, r, 1.0), -1.0, 1.0))
    phi = np.arctan2(py, px)
    k = 0
    for t1 in (phi + asin, phi + np.pi - asin):
        X = px * np.cos(t1) + py * np.sin(t1)
        with np.errstate(over="ignore"):  # a wrist centre whose squared distance overflows is
            # out of reach: c3 = inf, so not valid
            c3 = (X**2 + pz**2 - a2**2 - ell**2) / (2 * a2 * ell)
        elbow_ok = shoulder_ok & (np.abs(c3) <= 1.0 + 1e-12)
        c3 = np.clip(c3, -1.0, 1.0)
        for sign in (1.0, -1.0):
            t3p = sign * np.arccos(c3)
            t2 = np.arctan2(pz, X) - np.arctan2(ell * np.sin(t3p), a2 + ell * np.cos(t3p))
            q_arm = np.stack([t1, t2, t3p - beta], axis=-1)
            F = link_frames(
                model.replace(base=np.eye(4)), np.concatenate([q_arm, np.zeros(batch + (3,))], axis=-1)
            )
            R36 = np.swapaxes(F[..., 3, :3, :3], -1, -2) @ T6[..., :3, :3]
            for branch in (1, -1):
                wrist = matrix_to_euler_zyz(R36, branch)
                wrist[..., 1] *= -np.sign(L[3].alpha)  # Rx(a4) Rz(q5) Rx(-a4) = Ry(-sin(a4) q5)
                q[..., k, :3], q[..., k, 3:] = q_arm, wrist
                valid[..., k] = elbow_ok
                k += 1
    return _clean(q, valid), valid


# ----------------------------------------------------------------------------------- CLIK

ORIENTATION_ERRORS = ("angle_axis", "quaternion", "euler_zyz")
CLIK_METHODS = ("inverse", "pseudo_inverse", "damped_least_squares", "transpose", "second_order")


def orientation_error(R_d: ArrayLike, R_e: ArrayLike, kind: str = "angle_axis") -> Array:
    """Orientation error e_O (..., 3) between desired R_d and actual R_e (sec. 3.7.3):
    ``angle_axis``: 1/2 (n_e x n_d + s_e x s_d + a_e x a_d) = r sin(theta) of R_d R_e^T (eq. 3.85);
    ``quaternion``: eta_e eps_d - eta_d eps_e - S(eps_d) eps_e (eq. 3.91);
    ``euler_zyz``: phi_d - phi_e of the ZYZ angles (use with the analytical Jacobian)."""
    R_d = as_float_array(R_d, "R_d", (3, 3))
    R_e = as_float_array(R_e, "R_e", (3, 3))
    if kind == "angle_axis":
        return 0.5 * sum(np.cross(R_e[..., :, i], R_d[..., :, i]) for i in range(3))
    if kind == "quaternion":
        Qd, Qe = matrix_to_quaternion(R_d), matrix_to_quaternion(R_e)
        ed, ee = Qd[..., 1:], Qe[..., 1:]
        return Qe[..., :1] * ed - Qd[..., :1] * ee - np.einsum("...ij,...j->...i", skew(ed), ee)
    if kind == "euler_zyz":
        d = matrix_to_euler_zyz(R_d) - matrix_to_euler_zyz(R_e)
        return (d + np.pi) % (2 * np.pi) - np.pi
    raise ValueError(f"orientation error must be one of {ORIENTATION_ERRORS}, got {kind!r}")


@dataclass(frozen=True)
class ClikResult:
    """History of a CLIK run for a batch of robots with leading dims (...) (none for one q0):
    t (K,), q (K, ..., n), qd (K, ..., n), error (K, ..., m) [m, rad]; every flag is an array of
    shape (...) (0-d for one q0, which ``bool()`` and ``if`` read as usual), so the types do not
    change with the batch size.
    converged: final |error| below ``tol``; stalled: not converged and |J^T e| < 1e-9 |e| at the
    end (the error lies in the null space of J^T: the algorithm is stuck, sec. 3.7.2);
    joint_limit_violation: any q outside the limits; singular_steps: steps where the Jacobian
    was (numerically) singular; representation_singularity: the Euler-angle version stopped
    because the analytical Jacobian does not exist there (the whole batch stops)."""

    t: Array
    q: Array
    qd: Array
    error: Array
    converged: Mask
    stalled: Mask
    joint_limit_violation: Mask
    singular_steps: NDArray[np.int64]
    representation_singularity: Mask


NULL_SPACE_OBJECTIVES = ("manipulability", "joint_limits", "obstacle")


@dataclass(frozen=True)
class ClikOptions:
    """How :func:`clik` closes the loop (sec. 3.7); every field is checked when it is built.

    - ``method``: one of :data:`CLIK_METHODS` (see :func:`clik`).
    - ``orientation``: the orientation error (:data:`ORIENTATION_ERRORS`), or None to control the
      position rows of the robot's ``task_space`` only.
    - ``K`` (m,) or scalar [1/s]: the error gain; ``K_D`` [1/s] the velocity gain of
      ``second_order`` (None: 2 sqrt(K), critical damping).
    - ``damping``: lambda of ``damped_least_squares``; ``adaptive_damping``: lambda_max, with
      lambda^2 = lambda_max^2 (1 - (s_min / 0.1)^2) below s_min = 0.1.
    - ``null_space``: a secondary objective of ``pseudo_inverse`` (:data:`NULL_SPACE_OBJECTIVES`)
      with gain ``k0`` and, for ``"obstacle"``, the ``obstacle`` point (3,) [m].
    - ``tol``: the final |error| below which the run counts as converged.
    """

    method: str = "pseudo_inverse"
    orientation: str | None = "angle_axis"
    K: float | ArrayLike = 50.0
    K_D: float | ArrayLike | None = None
    damping: float = 0.0
    adaptive_damping: float | None = None
    null_space: str | None = None
    k0: float = 1.0
    obstacle: ArrayLike | None = None
    tol: float = 1e-6

    def __post_init__(self) -> None:
        if self.method not in CLIK_METHODS:
            raise ValueError(f"method must be one of {CLIK_METHODS}, got {self.method!r}")
        if self.orientation is not None and self.orientation not in ORIENTATION_ERRORS:
            raise ValueError(
                f"orientation must be None or one of {ORIENTATION_ERRORS}, got {self.orientation!r}"
            )
        if self.null_space is not None and self.null_space not in NULL_SPACE_OBJECTIVES:
            raise ValueError(
                f"null_space must be None or one of {NULL_SPACE_OBJECTIVES}, got {self.null_space!r}"
            )
        if self.null_space == "obstacle" and self.obstacle is None:
            raise ValueError("null_space='obstacle' needs the obstacle point (3,)")
        for name in ("K", "K_D"):
            gain = getattr(self, name)
            if gain is not None:
                g = as_float_array(gain, name)
                if g.ndim > 1 or not np.all(g > 0):
                    raise ValueError(
                        f"{name} must be a positive number or a vector (m,) of them, got {gain!r}"
                    )
        number("damping", self.damping, 0.0)
        if self.adaptive_damping is not None:
            positive("adaptive_damping", self.adaptive_damping)
        number("k0", self.k0)
        positive("tol", self.tol)
        if self.obstacle is not None:
            as_float_array(self.obstacle, "obstacle", (3,))


def clik(
    model: RobotModel,
    q0: ArrayLike,
    x_d,
    xd_d=None,
    *,
    xdd_d=None,
    duration: float = 2.0,
    dt: float = 1e-3,
    options: ClikOptions | None = None,
    **overrides,
) -> ClikResult:
    """Closed-loop inverse kinematics (sec. 3.7), integrated with Euler steps of ``dt`` [s] for
    ``duration`` [s], for one start q0 (n,) or a batch (..., n) of them (targets may then be
    (..., 3) / (..., 3, 3)).

    x_d(t) -> (p_d (3,), R_d (3, 3)) or p_d (3,) alone when ``orientation`` is None; xd_d(t) ->
    (v_d (3,), omega_d (3,)) or v_d (3,) (None: a fixed target); xdd_d(t) -> (a_d, alpha_d) or
    a_d, the task acceleration of ``second_order`` (None: zero). ``options`` (:class:`ClikOptions`)
    say how the loop is closed; keyword ``overrides`` replace its fields
    (``clik(m, q0, x_d, method="transpose", K=500.0)``). The error e = [p_d - p; e_O] drives

    - ``inverse``: qd = J^-1 (xd_d + K e) (square task Jacobian),
    - ``pseudo_inverse``: qd = J^+ (xd_d + K e) + (I - J^+ J) qd0, with the null-space velocity
      qd0 = k0 dw/dq for ``null_space`` in (``"manipulability"``, ``"joint_limits"``,
      ``"obstacle"`` with the obstacle point ``obstacle`` (3,)) (eq. 3.55-3.59),
    - ``damped_least_squares``: qd = J^T (J J^T + lambda^2 I)^-1 (xd_d + K e), lambda = ``damping``
      or, with ``adaptive_damping`` = lambda_max, lambda^2 = lambda_max^2 (1 - (s_min/eps)^2) near
      singularity (s_min < eps = 0.1),
    - ``transpose``: qd = J^T K e (eq. 3.78; bounded error for xd_d != 0),
    - ``second_order``: qdd = J^+ (xdd_d + K_D (xd_d - J qd) + K e - J_dot qd) (eq. 3.93 with
      the geometric Jacobian; K_D defaults to 2 sqrt(K), critical damping), integrated from qd = 0.

    The task rows are the robot's ``task_space`` when ``orientation`` is None, otherwise all six.
    """
    known = {f.name for f in fields(ClikOptions)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise TypeError(
            f"clik: unknown option {unknown[0]!r}; ClikOptions fields: {', '.join(sorted(known))}"
        )
    opt = replace(options or ClikOptions(), **overrides)
    method, orientation, K, K_D = opt.method, opt.orientation, opt.K, opt.K_D
    damping, adaptive_damping = opt.damping, opt.adaptive_damping
    null_space, k0, obstacle, tol = opt.null_space, opt.k0, opt.obstacle, opt.tol
    dt, duration = positive("dt", dt), positive("duration", duration)
    q0 = as_float_array(q0, "q0", (model.n,))
    batch = q0.shape[:-1]
    q = q0.reshape(-1, model.n).copy()
    B, n = q.shape
    rows = np.arange(6) if orientation is not None else np.array([r for r in model.task_rows if r < 3])
    m = len(rows)
    Kmat = np.eye(m) * np.asarray(K, float) if np.ndim(K) == 0 else np.diag(np.asarray(K, float))
    KD = 2 * np.sqrt(np.asarray(K, float)) if K_D is None else np.asarray(K_D, float)
    KDmat = np.eye(m) * KD if np.ndim(KD) == 0 else np.diag(KD)
    qd_state = np.zeros((B, n))
    steps = round(duration / dt)
    T_hist, Q, QD, E = [], [], [], []
    singular = np.zeros(B, dtype=np.int64)
    rep_singular = False
    last_JTe = np.full(B, np.inf)

    def rows_of(value, size):  # (size,) or (B, size) or (*batch, size) -> (B, size)
        return np.broadcast_to(np.asarray(value, float).reshape(-1, size), (B, size))

    for k in range(steps + 1):
        t = k * dt
        target = x_d(t)
        p_d, R_d = target if orientation is not None else (target, None)
        vel = xd_d(t) if xd_d is not None else None
        Te = forward_kinematics(model, q)
        e_p = rows_of(p_d, 3) - Te[:, :3, 3]
        if orientation is not None:
            R_d = np.broadcast_to(np.asarray(R_d, float).reshape(-1, 3, 3), (B, 3, 3))
            e = np.concatenate([e_p, orientation_error(R_d, Te[:, :3, :3], orientation)], axis=-1)
            v = (
                np.zeros((B, 6))
                if vel is None
                else np.concatenate([rows_of(vel[0], 3), rows_of(vel[1], 3)], -1)
            )
        else:
            e = e_p[:, rows]
            v = np.zeros((B, m)) if vel is None else rows_of(vel, 3)[:, rows]
        if orientation == "euler_zyz":
            from armgym.dynamics.jacobians import analytical_jacobian

            try:
                J = analytical_jacobian(model, q, "zyz")
            except ValueError:
                rep_singular = True
                break
        else:
            J = geometric_jacobian(model, q)
        J = J[:, rows]
        JT = np.swapaxes(J, -1, -2)
        last_JTe = np.linalg.norm(np.einsum("bij,bj->bi", JT, e), axis=-1)
        s_min = np.linalg.svd(J, compute_uv=False)[:, -1]
        singular += s_min < 1e-9
        a = None
        if method == "second_order":
            acc = xdd_d(t) if xdd_d is not None else None
            if acc is None:
                a = np.zeros((B, m))
            elif orientation is not None:
                a = np.concatenate([rows_of(acc[0], 3), rows_of(acc[1], 3)], -1)
            else:
                a = rows_of(acc, 3)[:, rows]
        null_velocity = None
        if method == "pseudo_inverse" and null_space is not None:
            null_velocity = k0 * _objective_gradient(model, q, null_space, obstacle, rows)
        qd = clik_velocity(
            model,
            q,
            J,
            e,
            v,
            method,
            Kmat,
            K_D=KDmat,
            rows=rows,
            s_min=s_min,
            damping=damping,
            adaptive_damping=adaptive_damping,
            null_velocity=null_velocity,
            qd_prev=qd_state,
            a=a,
            dt=dt,
        )
        if method == "second_order":
            qd_state = qd
        T_hist.append(t)
        Q.append(q.copy())
        QD.append(qd)
        E.append(e)
        q = q + dt * qd
    K_done = len(T_hist)
    E_arr = np.array(E).reshape((K_done, B, m))
    Q_arr = np.array(Q).reshape((K_done, B, n))
    lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
    final = np.linalg.norm(E_arr[-1], axis=-1) if K_done else np.full(B, np.inf)
    converged = (final < tol) & (not rep_singular)
    stalled = ~converged & (last_JTe < 1e-9 * final)
    violation = np.any((Q_arr < lo) | (Q_arr > hi), axis=(0, 2))

    return ClikResult(
        t=np.array(T_hist),
        q=Q_arr.reshape((K_done, *batch, n)),
        qd=np.array(QD).reshape((K_done, *batch, n)),
        error=E_arr.reshape((K_done, *batch, m)),
        converged=converged.reshape(batch),
        stalled=stalled.reshape(batch),
        joint_limit_violation=violation.reshape(batch),
        singular_steps=singular.reshape(batch),
        representation_singularity=np.full(batch, rep_singular),
    )


def clik_velocity(
    model: RobotModel,
    q: Array,
    J: Array,
    e: Array,
    v: Array,
    method: str,
    K: Array,
    K_D: Array | None = None,
    rows: Array | None = None,
    s_min: Array | None = None,
    damping: float = 0.0,
    adaptive_damping: float | None = None,
    null_velocity: Array | None = None,
    qd_prev: Array | None = None,
    a: Array | None = None,
    dt: float = 0.0,
    singular_threshold: float = 0.1,
) -> Array:
    """One step of a CLIK law (the methods of :func:`clik`): joint velocities qd (B, n).

    q (B, n); J (B, m, n) the task rows of the Jacobian; e, v (B, m) the task error and the desired
    task velocity; K, K_D (m, m) gains. ``s_min`` (B,): J's smallest singular value (adaptive
    damping below ``singular_threshold``). ``null_velocity`` (B, n): k0 dw/dq projected into the
    null space (pseudo-inverse and damped least squares, with I - J^# J for the damped inverse J^#).
    ``second_order`` integrates qdd over ``dt`` from ``qd_prev`` (B, n) with the task acceleration
    ``a`` (B, m) (``rows`` selects J_dot's rows).
    """
    JT = np.swapaxes(J, -1, -2)
    u = v + e @ K.T
    if method == "inverse":
        return np.einsum("bij,bj->bi", np.linalg.pinv(J, rcond=1e-12), u)
    if method == "pseudo_inverse":
        Jp = np.linalg.pinv(J, rcond=1e-10)
        qd = np.einsum("bij,bj->bi", Jp, u)
        if null_velocity is not None:
            N = np.eye(model.n) - Jp @ J
            qd = qd + np.einsum("bij,bj->bi", N, null_velocity)
        return qd
    if method == "damped_least_squares":
        m = J.shape[-2]
        lam2 = np.full(len(J), damping**2)
        if adaptive_damping is not None:
            eps = singular_threshold
            lam2 = np.where(s_min < eps, adaptive_damping**2 * (1 - (s_min / eps) ** 2), 0.0)
        A = J @ JT + lam2[:, None, None] * np.eye(m)
        if null_velocity is not None:  # (I - J^# J) qd0 with the damped inverse J^#
            u = u - np.einsum("bij,bj->bi", J, null_velocity)
            return null_velocity + np.einsum("bij,bj->bi", JT, np.linalg.solve(A, u[..., None])[..., 0])
        return np.einsum("bij,bj->bi", JT, np.linalg.solve(A, u[..., None])[..., 0])
    if method == "transpose":
        return np.einsum("bij,bj->bi", JT, e @ K.T)
    if method == "second_order":
        from armgym.dynamics.jacobians import jacobian_derivative

        Jd = jacobian_derivative(model, q, qd_prev)[:, rows]
        rhs = (
            a
            + (v - np.einsum("bij,bj->bi", J, qd_prev)) @ K_D.T
            + e @ K.T
            - np.einsum("bij,bj->bi", Jd, qd_prev)
        )
        return qd_prev + dt * np.einsum("bij,bj->bi", np.linalg.pinv(J, rcond=1e-10), rhs)
    raise ValueError(f"method must be one of {CLIK_METHODS}, got {method!r}")


def _objective_gradient(
    model: RobotModel, q: Array, kind: str, obstacle: ArrayLike | None, rows: Array
) -> Array:
    """dw/dq (B, n) by central differences of the textbook's objectives (eq. 3.56-3.58) at q
    (B, n); the manipulability is that of the task rows being controlled."""
    n = model.n
    if kind == "manipulability":

        def w(x):
            J = geometric_jacobian(model, x)[:, rows]
            return np.sqrt(np.clip(np.linalg.det(J @ np.swapaxes(J, -1, -2)), 0.0, None))
    elif kind == "joint_limits":
        lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
        mid = 0.5 * (lo + hi)

        def w(x):
            return -np.sum(((x - mid) / (hi - lo)) ** 2, axis=-1) / (2 * n)
    elif kind == "obstacle":
        if obstacle is None:
            raise ValueError("null_space='obstacle' needs obstacle=(x, y, z)")
        o = as_float_array(obstacle, "obstacle", (3,))

        def w(x):
            pts = link_frames(model, x)[:, 1:, :3, 3]
            return np.min(np.linalg.norm(pts - o, axis=-1), axis=-1)
    else:
        raise ValueError(f"null_space must be 'manipulability', 'joint_limits' or 'obstacle', got {kind!r}")
    h = 1e-6
    return np.stack([(w(q + h * e) - w(q - h * e)) / (2 * h) for e in np.eye(n)], axis=-1)


@dataclass(frozen=True)
class IKSolution:
    q: Array
    success: bool
    position_error: float
    orientation_error: float
    attempts: int


def numerical_ik(
    model: RobotModel,
    T_d: ArrayLike,
    q0: ArrayLike | None = None,
    restarts: int = 8,
    tol: float = 1e-8,
    seed: int = 0,
    orientation: bool | None = None,
) -> IKSolution:
    """Solve forward_kinematics(q) = T_d (4, 4) for any robot by damped-least-squares CLIK towards a
    fixed target, from ``q0`` and then from random seeds; ``success`` is True only if the residual
    is below ``tol`` (position [m] and angle [rad]). ``orientation`` (default: the robot has >= 6
    joints) decides whether the orientation is solved too."""
    T_d = as_float_array(T_d, "T_d", (4, 4))
    if T_d.shape != (4, 4):
        raise ValueError(
            f"T_d must be one pose of shape (4, 4), got {T_d.shape} (numerical_ik is not batched)"
        )
    if q0 is not None:
        q0 = as_float_array(q0, "q0", (model.n,))
        if q0.shape != (model.n,):
            raise ValueError(f"q0 must have shape ({model.n},), got {q0.shape}")
    if orientation is None:
        orientation = model.n >= 6
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.position_limits[:, 0], -np.pi)
    hi = np.minimum(model.position_limits[:, 1], np.pi)
    seeds = [np.asarray(q0, float)] if q0 is not None else []
    seeds += [rng.uniform(lo, hi) for _ in range(restarts)]
    best = None
    for attempt, qs in enumerate(seeds, start=1):

        def target(t, T_d=T_d):
            return (T_d[:3, 3], T_d[:3, :3]) if orientation else T_d[:3, 3]

        res = clik(
            model,
            qs,
            target,
            duration=1.0,
            dt=0.02,
            method="damped_least_squares",
            orientation="angle_axis" if orientation else None,
            K=1.0 / 0.02,
            damping=1e-3,
            tol=tol,
        )
        q = res.q[-1]
        T = forward_kinematics(model, q)
        ep = float(np.linalg.norm(T[:3, 3] - T_d[:3, 3]))
        eo = float(np.linalg.norm(orientation_error(T_d[:3, :3], T[:3, :3]))) if orientation else 0.0
        if best is None or ep + eo < best.position_error + best.orientation_error:
            best = IKSolution(q, ep < tol and eo < tol, ep, eo, attempt)
        if best.success:
            return best
    return best
