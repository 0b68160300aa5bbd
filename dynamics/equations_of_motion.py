"""The equations of motion B(q) qdd + C(q, qd) qd + F_v qd + F_s sgn(qd) + g(q) = tau - J^T(q) h,
solved both ways, batched, on the compiled path (:mod:`armgym.dynamics.fast`).

``method="lagrangian"`` selects the readable reference of :mod:`armgym.dynamics.lagrangian` where
one exists. Inputs are validated here: wrong shapes or non-finite values raise ``ValueError``
naming the argument.

Friction sign convention: sgn(0) = 0 in :func:`friction_torque` and :func:`inverse_dynamics`. In
:func:`forward_dynamics` a joint with Coulomb friction and qd exactly 0 sticks while the static
friction needed to hold it is within F_s (stick-slip, see ``fast._forward_dynamics``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import fast
from armgym.dynamics._validate import as_float_array
from armgym.dynamics.lagrangian import lagrangian_terms
from armgym.dynamics.parameters import pack
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


class DynamicsError(FloatingPointError):
    """The dynamics could not be evaluated (B not positive definite or a non-finite result)."""


@lru_cache(maxsize=64)
def _packed(model: RobotModel) -> Array:
    return pack(model)


def packed(model: RobotModel) -> Array:
    """The model's flat parameter array for the compiled kernels (cached per model object)."""
    return _packed(model)


def _batch(
    model: RobotModel, *named: tuple[ArrayLike | None, str, int]
) -> tuple[tuple[int, ...], list[Array]]:
    """Validate arrays with trailing size (``n`` or 6), broadcast their batch dims, flatten to 2-D."""
    arrays = []
    for x, name, size in named:
        arrays.append(None if x is None else as_float_array(x, name, (size,)))
    present = [a for a in arrays if a is not None]
    try:
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in present))
    except ValueError as err:
        shapes = ", ".join(
            f"{nm} {a.shape}" for a, (_, nm, _) in zip(arrays, named, strict=True) if a is not None
        )
        raise ValueError(f"batch shapes do not broadcast: {shapes}") from err
    N = int(np.prod(batch)) if batch else 1
    flat = []
    for a, (_, _, size) in zip(arrays, named, strict=True):
        if a is None:
            flat.append(np.zeros((N, size)))
        else:
            flat.append(np.ascontiguousarray(np.broadcast_to(a, batch + (size,)).reshape(N, size)))
    return batch, flat


def _raise_status(status: NDArray[np.int64], batch: tuple[int, ...]) -> None:
    bad = np.flatnonzero(status)
    if bad.size:
        idx = np.unravel_index(bad[0], batch) if batch else ()
        kind = (
            "inertia matrix not positive definite"
            if status[bad[0]] == fast.STATUS_NOT_PD
            else "non-finite result"
        )
        raise DynamicsError(
            f"forward dynamics failed for {bad.size} state(s), first at batch index {idx}: {kind}"
        )


def inverse_dynamics(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    h: ArrayLike | None = None,
    method: str = "rnea",
) -> Array:
    """Joint torques tau (..., n) [N m or N] for the motion (q, qd, qdd) and end-effector wrench h.

    tau = B qdd + C qd + F_v qd + F_s sgn(qd) + g + J^T h. q, qd, qdd: (..., n) [rad, rad/s,
    rad/s^2 or m, m/s, m/s^2]; h: (..., 6) [N; N m] in the base frame, or None.
    ``method="rnea"`` (recursive Newton-Euler, compiled) or ``"lagrangian"`` (reference).
    See also: RTB ``rne``, Pinocchio ``rnea``.
    """
    n = model.n
    batch, (Q, QD, QDD, H) = _batch(model, (q, "q", n), (qd, "qd", n), (qdd, "qdd", n), (h, "h", 6))
    if method == "lagrangian":
        from armgym.dynamics.statics import contact_torque

        B, C, g = lagrangian_terms(model, Q, QD)
        tau = (
            np.einsum("...ij,...j->...i", B, QDD)
            + np.einsum("...ij,...j->...i", C, QD)
            + g
            + friction_torque(model, QD)
        )
        if h is not None:
            tau += contact_torque(model, Q, H)
        return tau.reshape(batch + (n,))
    if method != "rnea":
        raise ValueError(f"method must be 'rnea' or 'lagrangian', got {method!r}")
    out = np.empty_like(Q)
    kernel = (
        fast.inverse_dynamics_batch if len(Q) >= fast.PARALLEL_MIN_BATCH else fast.inverse_dynamics_serial
    )
    kernel(packed(model), n, Q, QD, QDD, H, h is not None, True, 1.0, out)
    return out.reshape(batch + (n,))


def forward_dynamics(
    model: RobotModel, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, h: ArrayLike | None = None
) -> Array:
    """Joint accelerations qdd (..., n) from B qdd = tau - C qd - F_v qd - F_s sgn(qd) - g - J^T h,
    solved by Cholesky factorisation (never inverting B), Coulomb stick-slip as in the module doc.

    Raises :class:`DynamicsError` if B is not positive definite or the result is not finite.
    See also: RTB ``accel``, Pinocchio ``aba``.
    """
    n = model.n
    batch, (Q, QD, TAU, H) = _batch(model, (q, "q", n), (qd, "qd", n), (tau, "tau", n), (h, "h", 6))
    out = np.empty_like(Q)
    status = np.empty(len(Q), dtype=np.int64)
    kernel = (
        fast.forward_dynamics_batch if len(Q) >= fast.PARALLEL_MIN_BATCH else fast.forward_dynamics_serial
    )
    kernel(packed(model), n, Q, QD, TAU, H, h is not None, out, status)
    _raise_status(status, batch)
    return out.reshape(batch + (n,))


def inertia_matrix(model: RobotModel, q: ArrayLike, method: str = "crba") -> Array:
    """Inertia matrix B(q) (..., n, n) [kg m^2, kg m, kg], rotor terms included.

    ``method="crba"`` (composite rigid body, compiled) or ``"lagrangian"`` (eq. 7.32 reference).
    See also: RTB ``inertia``, Pinocchio ``crba``.
    """
    n = model.n
    if method == "lagrangian":
        from armgym.dynamics.lagrangian import inertia_matrix_and_derivative

        return inertia_matrix_and_derivative(model, q)[0]
    if method != "crba":
        raise ValueError(f"method must be 'crba' or 'lagrangian', got {method!r}")
    batch, (Q,) = _batch(model, (q, "q", n))
    out = np.empty((len(Q), n, n))
    kernel = fast.inertia_matrix_batch if len(Q) >= fast.PARALLEL_MIN_BATCH else fast.inertia_matrix_serial
    kernel(packed(model), n, Q, out)
    return out.reshape(batch + (n, n))


def gravity_torque(model: RobotModel, q: ArrayLike) -> Array:
    """Gravity torques g(q) = dU/dq (..., n) [N m or N]. See also: RTB ``gravload``."""
    n = model.n
    batch, (Q, Z) = _batch(model, (q, "q", n), (None, "qd", n))
    out = np.empty_like(Q)
    H = np.zeros((len(Q), 6))
    fast.inverse_dynamics_serial(packed(model), n, Q, Z, Z, H, False, False, 1.0, out)
    return out.reshape(batch + (n,))


def coriolis_torque(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """Velocity-product torques C(q, qd) qd (..., n), compiled (no gravity, no friction)."""
    n = model.n
    batch, (Q, QD) = _batch(model, (q, "q", n), (qd, "qd", n))
    out = np.empty_like(Q)
    H = np.zeros((len(Q), 6))
    kernel = (
        fast.inverse_dynamics_batch if len(Q) >= fast.PARALLEL_MIN_BATCH else fast.inverse_dynamics_serial
    )
    kernel(packed(model), n, Q, QD, np.zeros_like(Q), H, False, False, 0.0, out)
    return out.reshape(batch + (n,))


def friction_torque(model: RobotModel, qd: ArrayLike) -> Array:
    """Joint friction F_v qd + F_s sgn(qd) (..., n), with sgn(0) = 0 (see the module docstring
    for how forward dynamics treats joints at rest)."""
    qd = as_float_array(qd, "qd", (model.n,))
    return model.viscous * qd + model.coulomb * np.sign(qd)
