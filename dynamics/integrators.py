"""Time integration of the state (q, qd) under constant torques over a step, batched and compiled.

``semi_implicit_euler`` (symplectic Euler: qd += dt qdd(q, qd); q += dt qd, first order, bounded
energy error for conservative systems) and ``rk4`` (classic fourth-order Runge-Kutta). Each call
takes ``substeps`` steps of ``dt``. Coulomb friction: a joint whose velocity would reverse within a
step is stopped at 0 and the stick-slip test of forward dynamics decides the next step.

Numerical failure is detected per batch element: the element's ``ok`` is False and its
``status`` says why (``kernels.STATUS_NOT_PD`` or ``kernels.STATUS_NONFINITE``); other elements go on.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import kernels
from armgym.dynamics import layout as L
from armgym.dynamics._validate import positive
from armgym.dynamics.equations_of_motion import _batch, packed_with, raise_for_status
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]

METHODS = {"semi_implicit_euler": 0, "rk4": 1}


def _free_control(n: int) -> Array:
    """The actuation-and-bounds record for plain torque input: no gains, no bounds on the state."""
    ctrl = np.zeros((L.CTRL_ROWS, n))
    ctrl[L.CTRL_QD_BOUND], ctrl[L.CTRL_Q_LOW], ctrl[L.CTRL_Q_HIGH] = np.inf, -np.inf, np.inf
    return ctrl


_NO_CONTACT = np.zeros((1, L.PLANE_SIZE))
_NO_HOUT = np.zeros((0, 6))


class StepResult(NamedTuple):
    """State after the step: q, qd (..., n); ok (...) bool; status (...) int (0 = ok)."""

    q: Array
    qd: Array
    ok: NDArray[np.bool_]
    status: NDArray[np.int64]


def check_step_arguments(dt: float, substeps: int, method: str) -> float:
    """dt as a float, after ``ValueError`` naming a bad ``dt`` (> 0), ``substeps`` (an integer
    >= 1) or ``method`` (one of :data:`METHODS`)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    dt = positive("dt", dt)
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    return dt


def step(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    dt: float,
    substeps: int = 1,
    method: str = "semi_implicit_euler",
    h: ArrayLike | None = None,
    params: ArrayLike | None = None,
) -> StepResult:
    """Advance (q, qd) by ``substeps * dt`` seconds under torques tau (..., n) and wrench h (..., 6).

    dt [s] > 0; substeps >= 1; method in :data:`METHODS`; ``params`` (13 n,) replaces the model's
    dynamic parameters (:func:`~armgym.dynamics.dynamic_parameters` order). Inputs are not modified.
    """
    dt = check_step_arguments(dt, substeps, method)
    n = model.n
    names = ("q", "qd", "tau", "h")
    batch, (Q, QD, TAU, H) = _batch(
        model, *zip((q, qd, tau, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    Q, QD = Q.copy(), QD.copy()
    status = np.empty(len(Q), dtype=np.int64)
    N = len(Q)
    P2 = packed_with(model, params)[None]
    args = (
        float(dt),
        int(substeps),
        METHODS[method],
        L.CONTROL_TORQUE,
        _free_control(n),
        _NO_CONTACT,
        _NO_HOUT,
    )
    drivers = kernels.simulate_drivers(h is not None, METHODS[method], False, False)
    if drivers.pick(N)(0, N, n, P2, Q, QD, TAU, H, h is not None, *args, status):
        bad_input = status >= kernels.STATUS_BAD_INPUT
        if bad_input.any():  # bad arguments are the caller's error; numerical failures are reported
            raise_for_status(np.where(bad_input, status, 0), batch, names)
    return StepResult(
        Q.reshape(batch + (n,)), QD.reshape(batch + (n,)), (status == 0).reshape(batch), status.reshape(batch)
    )


def total_energy(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic plus potential energy (...) [J], rotors included."""
    from armgym.dynamics.lagrangian import kinetic_energy, potential_energy

    return kinetic_energy(model, q, qd) + potential_energy(model, q)
