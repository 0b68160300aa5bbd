"""The equations of motion B(q) qdd + C(q, qd) qd + F_v qd + F_s sgn(qd) + g(q) = tau - J^T(q) h,
solved both ways, batched, on the compiled path (:mod:`armgym.dynamics.kernels`).

``method="lagrangian"`` selects the readable reference of :mod:`armgym.dynamics.lagrangian` where
one exists. Inputs are validated here: wrong shapes or non-finite values raise ``ValueError``
naming the argument.

Friction sign convention: sgn(0) = 0 in :func:`friction_torque` and :func:`inverse_dynamics`. In
:func:`forward_dynamics` a joint with Coulomb friction and qd exactly 0 sticks while the static
friction needed to hold it is within F_s, and breaks away with friction F_s against its
acceleration otherwise; with several joints at rest, which hold and which break away is the one
way that meets those conditions for all of them (stick-slip, see
``kernels.forward.stick_slip_solve``).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import kernels
from armgym.dynamics._validate import DynamicsError, as_float_array, broadcast_batch
from armgym.dynamics.lagrangian import lagrangian_terms
from armgym.dynamics.parameters import PARAMETERS_PER_JOINT, pack
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


@lru_cache(maxsize=64)
def _packed(model: RobotModel) -> Array:
    return pack(model)


def packed(model: RobotModel) -> Array:
    """The model's flat parameter array for the compiled kernels (cached per model object)."""
    return _packed(model)


def packed_with(model: RobotModel, params: ArrayLike | None) -> Array:
    """:func:`packed`, with the dynamic parameters ``params`` (13 n,) in place of the model's
    (:func:`~armgym.dynamics.dynamic_parameters` order); ``ValueError`` for a wrong shape or a
    non-finite entry."""
    if params is None:
        return packed(model)
    p = np.asarray(params, dtype=np.float64)
    size = PARAMETERS_PER_JOINT * model.n
    if p.shape != (size,) or not np.all(np.isfinite(p)):
        raise ValueError(f"params must be a finite vector of shape ({size},), got shape {p.shape}")
    return pack(model, params=p)


#: the (1, 6) dummy wrench of a call without one; writable like a caller's wrench, so that the
#: kernels meet one array type and are compiled once (the kernels never write it)
_NO_WRENCH = np.zeros((1, 6))
_FLOAT64 = np.dtype(np.float64)


def _batch(
    model: RobotModel,
    *named: tuple[ArrayLike | None, str, int],
    check_finite: bool = True,
    optional: tuple[str, ...] = ("h",),
) -> tuple[tuple[int, ...], list[Array]]:
    """Validate arrays with trailing size (``n`` or 6), broadcast their batch dims, flatten to 2-D.

    float64 arrays of the right trailing size take a fast path (no copy when contiguous and of the
    common batch shape); anything else goes through :func:`as_float_array`. With
    ``check_finite=False`` fast-path arrays are not scanned for NaN/inf: the compiled kernels
    check them per state. A missing (None) ``optional`` argument comes back as a (1, size) zero dummy. The
    returned arrays are C-contiguous and flagged writable (a read-only input is copied, so the
    kernels meet one array type); they may be views of the inputs, so do not write to them.
    """
    usual = _usual_batch(named, check_finite, optional)
    if usual is not None:
        return usual
    arrays: list[Array | None] = []
    for x, name, size in named:
        if x is None:
            if name not in optional:
                raise TypeError(f"{name} must be an array of shape (..., {size}), got None")
            arrays.append(None)
        elif type(x) is np.ndarray and x.dtype == np.float64 and x.ndim >= 1 and x.shape[-1] == size:
            if check_finite and not kernels.all_finite(x.reshape(-1)):
                raise ValueError(f"{name} contains NaN or inf")
            arrays.append(x)
        else:
            arrays.append(as_float_array(x, name, (size,)))
    given = [(a, nm) for a, (_, nm, _) in zip(arrays, named, strict=True) if a is not None]
    batch = given[0][0].shape[:-1]
    if any(a.shape[:-1] != batch for a, _ in given):
        batch = broadcast_batch(
            *(a for a, _ in given), trailing=(1,) * len(given), names=tuple(nm for _, nm in given)
        )
    N = math.prod(batch)
    flat = []
    for a, (_, _, size) in zip(arrays, named, strict=True):
        if a is None:
            flat.append(_NO_WRENCH if size == 6 else np.zeros((1, size)))
            continue
        if a.shape[:-1] == batch and a.flags.c_contiguous:
            f = a.reshape(N, size)
        else:
            f = np.ascontiguousarray(np.broadcast_to(a, (*batch, size)).reshape(N, size))
        # a read-only array would make numba compile each kernel again, for that array type
        flat.append(f if f.flags.writeable else f.copy())
    return batch, flat


def _usual_batch(
    named: tuple[tuple[ArrayLike | None, str, int], ...], check_finite: bool, optional: tuple[str, ...]
) -> tuple[tuple[int, ...], list[Array]] | None:
    """:func:`_batch`'s result where the arrays come as they usually do: each C-contiguous,
    aligned, writable float64 (..., size), all of one batch shape, a missing one optional; each
    is then only reshaped to (N, size). None otherwise (:func:`_batch` then takes its general
    path, which also gives the errors). One pass, with no broadcasting or copies to consider:
    the general path took about 6 us of an 18 us forward-dynamics call of 8 states."""
    batch = None
    for x, name, size in named:
        if x is None:
            if name not in optional:
                return None
        elif type(x) is not np.ndarray or x.dtype is not _FLOAT64 or not x.flags.carray or not x.ndim:
            return None
        elif x.shape[-1] != size or (batch is not None and x.shape[:-1] != batch):
            return None
        else:
            batch = x.shape[:-1]
    if batch is None:
        return None
    N = math.prod(batch)
    flat = []
    for x, name, size in named:
        if x is None:
            flat.append(_NO_WRENCH if size == 6 else np.zeros((1, size)))
            continue
        if check_finite and not kernels.all_finite(x.reshape(-1)):
            raise ValueError(f"{name} contains NaN or inf")
        flat.append(x.reshape(N, size))
    return batch, flat


def _one_state(n: int, *arrays: ArrayLike) -> bool:
    """True when one state comes as it usually does, each array a C-contiguous, aligned, writable
    float64 vector (n,): the fast path hands them to the one-state kernels as they are (which check
    the state for NaN and inf); else :func:`_batch` validates, broadcasts and copies what it must."""
    shape = (n,)
    for x in arrays:  # a loop, not all(...): a generator costs a third of this check's time
        if type(x) is not np.ndarray or x.shape != shape or x.dtype is not _FLOAT64 or not x.flags.carray:
            return False
    return True


def raise_for_status(status: NDArray[np.int64], batch: tuple[int, ...], names: tuple[str, ...]) -> None:
    """Raise for the first failed state: ``ValueError`` naming a non-finite argument, or
    :class:`DynamicsError` for a numerical failure."""
    bad = np.flatnonzero(status)
    if not bad.size:
        return
    code = int(status[bad[0]])
    where = f"batch index {np.unravel_index(bad[0], batch) if batch else ()}"
    if code >= kernels.STATUS_BAD_INPUT:
        raise ValueError(f"{names[code - kernels.STATUS_BAD_INPUT]} contains NaN or inf (first at {where})")
    kind = "inertia matrix not positive definite" if code == kernels.STATUS_NOT_PD else "non-finite result"
    raise DynamicsError(f"dynamics failed for {bad.size} state(s), first at {where}: {kind}")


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
    if method not in ("rnea", "lagrangian"):
        raise ValueError(f"method must be 'rnea' or 'lagrangian', got {method!r}")
    n = model.n
    if h is None and method == "rnea" and _one_state(n, q, qd, qdd):
        out = np.empty(n)
        status = kernels.inverse_dynamics_one(n, packed(model), q, qd, qdd, _NO_WRENCH, out)
        if status:
            raise_for_status(np.array([status]), (), ("q", "qd", "qdd"))
        return out
    names = ("q", "qd", "qdd", "h")
    batch, (Q, QD, QDD, H) = _batch(
        model, *zip((q, qd, qdd, h), names, (n, n, n, 6), strict=True), check_finite=method == "lagrangian"
    )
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
    return inverse_dynamics_flat(packed(model), n, batch, Q, QD, QDD, H, h is not None)


def inverse_dynamics_flat(
    P: Array, n: int, batch: tuple[int, ...], Q: Array, QD: Array, QDD: Array, H: Array, has_h: bool
) -> Array:
    """The compiled inverse dynamics (friction, full gravity) of flat (N, n) arrays from
    :func:`_batch` for the packed model ``P``, shaped ``batch + (n,)``; raises for a failed state."""
    N = len(Q)
    out = np.empty((N, n))
    status = np.empty(N, dtype=np.int64)
    if kernels.INVERSE_DYNAMICS.pick(N)(0, N, n, P, Q, QD, QDD, H, has_h, True, 1.0, out, status):
        raise_for_status(status, batch, ("q", "qd", "qdd", "h"))
    return out.reshape(batch + (n,))


def forward_dynamics(
    model: RobotModel, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, h: ArrayLike | None = None
) -> Array:
    """Joint accelerations qdd (..., n) from B qdd = tau - C qd - F_v qd - F_s sgn(qd) - g - J^T h,
    solved by Cholesky factorisation (never inverting B), Coulomb stick-slip as in the module doc.

    Raises ``ValueError`` naming a non-finite argument, :class:`DynamicsError` if B is not
    positive definite or the result is not finite. See also: RTB ``accel``, Pinocchio ``aba``.
    """
    n = model.n
    if h is None and _one_state(n, q, qd, tau):
        out = np.empty(n)
        status = kernels.forward_dynamics_one(n, packed(model), q, qd, tau, _NO_WRENCH, out)
        if status:
            raise_for_status(np.array([status]), (), ("q", "qd", "tau"))
        return out
    names = ("q", "qd", "tau", "h")
    batch, (Q, QD, TAU, H) = _batch(
        model, *zip((q, qd, tau, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    N = len(Q)
    out = np.empty((N, n))
    status = np.empty(N, dtype=np.int64)
    kernel = kernels.FORWARD_DYNAMICS.pick(N)
    if kernel(0, N, n, packed(model), Q, QD, TAU, H, h is not None, out, status):
        raise_for_status(status, batch, names)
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
    batch, (Q,) = _batch(model, (q, "q", n), check_finite=False)
    return inertia_matrix_flat(packed(model), n, batch, Q)


def inertia_matrix_flat(P: Array, n: int, batch: tuple[int, ...], Q: Array) -> Array:
    """The compiled B(q) of flat (N, n) joint positions for the packed model ``P``, shaped
    ``batch + (n, n)``; raises for a failed state."""
    N = len(Q)
    out = np.empty((N, n, n))
    status = np.empty(N, dtype=np.int64)
    if kernels.INERTIA_MATRIX.pick(N)(0, N, n, P, Q, out, status):
        raise_for_status(status, batch, ("q",))
    return out.reshape(batch + (n, n))


def _velocity_terms(model: RobotModel, q: ArrayLike, qd: ArrayLike, gravity: float) -> Array:
    n = model.n
    batch, (Q, QD) = _batch(model, (q, "q", n), (qd, "qd", n))
    out = np.empty_like(Q)
    status = np.empty(len(Q), dtype=np.int64)
    N, zeros = len(Q), np.zeros_like(Q)
    args = (Q, QD, zeros, _NO_WRENCH, False, False, gravity, out, status)
    if kernels.INVERSE_DYNAMICS.pick(N)(0, N, n, packed(model), *args):
        raise_for_status(status, batch, ("q", "qd"))
    return out.reshape(batch + (n,))


def gravity_torque(model: RobotModel, q: ArrayLike) -> Array:
    """Gravity torques g(q) = dU/dq (..., n) [N m or N]. See also: RTB ``gravload``."""
    return _velocity_terms(model, q, np.zeros(model.n), 1.0)


def coriolis_torque(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """Velocity-product torques C(q, qd) qd (..., n), compiled (no gravity, no friction)."""
    return _velocity_terms(model, q, qd, 0.0)


def friction_torque(model: RobotModel, qd: ArrayLike) -> Array:
    """Joint friction F_v qd + F_s sgn(qd) (..., n), with sgn(0) = 0 (see the module docstring
    for how forward dynamics treats joints at rest)."""
    qd = as_float_array(qd, "qd", (model.n,))
    return model.viscous * qd + model.coulomb * np.sign(qd)
