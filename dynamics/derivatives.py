"""Derivatives of the dynamics, batched and analytic: of inverse and forward dynamics with respect
to the state and the torques (compiled, :mod:`armgym.dynamics.kernels.derivatives`), of forward
dynamics with respect to the dynamic parameters (d qdd / d pi = -B^-1 Y), and of one integrator
step (semi-implicit Euler or RK4) with respect to (q, qd), tau and pi: what MPC/iLQR, gradient-based
identification and learning through the simulator need. The torch bridge is
:mod:`armgym.dynamics.torch`.

Rotors, viscous friction and the end-effector wrench (J^T h) are included. **Coulomb friction**
F_s sgn(qd) is piecewise constant: its derivative is 0 wherever qd_j != 0, and that is what is
returned. At qd_j = 0 exactly, where forward dynamics resolves stick-slip, the derivatives are those
of the same equations with the Coulomb torque held at the value forward dynamics chose (the joint
stays a sliding one to first order); so are the step derivatives, which likewise do not see the
impulse that stops a Coulomb joint whose velocity reverses within a step.

See also: Pinocchio ``computeRNEADerivatives`` / ``computeABADerivatives`` (tested equal).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import kernels
from armgym.dynamics.equations_of_motion import _NO_WRENCH, _batch, _one_state, packed_with, raise_for_status
from armgym.dynamics.integrators import check_step_arguments
from armgym.dynamics.parameters import PARAMETERS_PER_JOINT
from armgym.dynamics.regressor import regressor
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]


def inverse_dynamics_derivatives(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    h: ArrayLike | None = None,
    params: ArrayLike | None = None,
) -> tuple[Array, Array]:
    """(d tau / d q, d tau / d qd), each (..., n, n) with [..., i, k] = d tau_i / d x_k, of
    :func:`~armgym.dynamics.inverse_dynamics` at (q, qd, qdd) (..., n) [rad, rad/s, rad/s^2 or m,
    m/s, m/s^2] and wrench h (..., 6) [N; N m] or None; friction included (Coulomb's derivative as
    in the module docstring). ``params`` (13 n,) replaces the model's dynamic parameters. The
    derivative with respect to qdd is B(q) (:func:`~armgym.dynamics.inertia_matrix`) and with
    respect to the parameters the regressor Y (:func:`~armgym.dynamics.regressor`)."""
    n = model.n
    if h is None and _one_state(n, q, qd, qdd):  # one state as vectors: no batch bookkeeping
        dq, dqd = np.empty((n, n)), np.empty((n, n))
        status = kernels.inverse_dynamics_derivatives_one(
            n, packed_with(model, params), q, qd, qdd, _NO_WRENCH, dq, dqd
        )
        if status:
            raise_for_status(np.array([status]), (), ("q", "qd", "qdd"))
        return dq, dqd
    names = ("q", "qd", "qdd", "h")
    batch, (Q, QD, QDD, H) = _batch(
        model, *zip((q, qd, qdd, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    N = len(Q)
    dq, dqd = np.empty((N, n, n)), np.empty((N, n, n))
    status = np.empty(N, dtype=np.int64)
    kernel = kernels.INVERSE_DYNAMICS_DERIVATIVES.pick(N)
    if kernel(0, N, n, packed_with(model, params), Q, QD, QDD, H, h is not None, dq, dqd, status):
        raise_for_status(status, batch, names)
    shape = batch + (n, n)
    return dq.reshape(shape), dqd.reshape(shape)


def _forward(P: Array, n: int, batch: tuple[int, ...], Q, QD, TAU, H, has_h: bool) -> tuple[Array, ...]:
    """(qdd (N, n), d qdd / d q, d qd, d tau (N, n, n)) on flat arrays, for the packed model P."""
    N = len(Q)
    qdd = np.empty((N, n))
    dq, dqd, dtau = np.empty((N, n, n)), np.empty((N, n, n)), np.empty((N, n, n))
    status = np.empty(N, dtype=np.int64)
    kernel = kernels.FORWARD_DYNAMICS_DERIVATIVES.pick(N)
    if kernel(0, N, n, P, Q, QD, TAU, H, has_h, qdd, dq, dqd, dtau, status):
        raise_for_status(status, batch, ("q", "qd", "tau", "h"))
    return qdd, dq, dqd, dtau


def forward_dynamics_derivatives(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    h: ArrayLike | None = None,
    params: ArrayLike | None = None,
) -> tuple[Array, Array, Array]:
    """(d qdd / d q, d qdd / d qd, d qdd / d tau), each (..., n, n), of
    :func:`~armgym.dynamics.forward_dynamics` at (q, qd, tau) and wrench h: -B^-1 d tau_ID / d q,
    -B^-1 d tau_ID / d qd at qdd = FD(q, qd, tau), and B^-1. ``params`` (13 n,) replaces the
    model's dynamic parameters (:func:`~armgym.dynamics.dynamic_parameters` order)."""
    n = model.n
    if h is None and _one_state(n, q, qd, tau):  # one state as vectors: no batch bookkeeping
        qdd, dq, dqd, dtau = np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
        status = kernels.forward_dynamics_derivatives_one(
            n, packed_with(model, params), q, qd, tau, _NO_WRENCH, qdd, dq, dqd, dtau
        )
        if status:
            raise_for_status(np.array([status]), (), ("q", "qd", "tau"))
        return dq, dqd, dtau
    names = ("q", "qd", "tau", "h")
    batch, (Q, QD, TAU, H) = _batch(
        model, *zip((q, qd, tau, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    _, dq, dqd, dtau = _forward(packed_with(model, params), n, batch, Q, QD, TAU, H, h is not None)
    shape = batch + (n, n)
    return dq.reshape(shape), dqd.reshape(shape), dtau.reshape(shape)


def forward_dynamics_parameter_derivatives(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    h: ArrayLike | None = None,
    params: ArrayLike | None = None,
) -> Array:
    """d qdd / d pi (..., n, 13 n) = -B^-1 Y(q, qd, qdd) at qdd = FD(q, qd, tau): inverse dynamics
    is linear in pi (:func:`~armgym.dynamics.regressor`), so only B^-1 is left to apply."""
    n = model.n
    names = ("q", "qd", "tau", "h")
    batch, (Q, QD, TAU, H) = _batch(
        model, *zip((q, qd, tau, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    qdd, _, _, dtau = _forward(packed_with(model, params), n, batch, Q, QD, TAU, H, h is not None)
    Y = regressor(model, Q, QD, qdd)
    return -(dtau @ Y).reshape(batch + (n, PARAMETERS_PER_JOINT * n))


class StepDerivatives(NamedTuple):
    """One integrator step x' = f(x, tau, pi), x = (q, qd), and its Jacobians.

    q, qd (..., n): the state after the step; dx (..., 2n, 2n) = d x' / d x; dtau (..., 2n, n) =
    d x' / d tau; dparams (..., 2n, 13 n) = d x' / d pi, or None when not asked for. Rows and
    columns of x are ordered (q, qd)."""

    q: Array
    qd: Array
    dx: Array
    dtau: Array
    dparams: Array | None


def step_derivatives(
    model: RobotModel,
    q: ArrayLike,
    qd: ArrayLike,
    tau: ArrayLike,
    dt: float,
    substeps: int = 1,
    method: str = "semi_implicit_euler",
    h: ArrayLike | None = None,
    params: ArrayLike | None = None,
    wrt_params: bool = False,
) -> StepDerivatives:
    """The state after :func:`~armgym.dynamics.step` (same arguments) and its Jacobians with
    respect to the state, the torques and (``wrt_params``) the dynamic parameters, by the chain
    rule through every substep and RK4 stage of :func:`forward_dynamics_derivatives`.

    Semi-implicit Euler: qd' = qd + dt qdd(q, qd), q' = q + dt qd'. RK4: the classic four stages.
    The Coulomb reversal impulse of :func:`~armgym.dynamics.step` is not applied (module
    docstring): where no Coulomb joint's velocity changes sign within the step, the state equals
    that of :func:`~armgym.dynamics.step` to round-off.
    """
    dt = check_step_arguments(dt, substeps, method)
    n = model.n
    names = ("q", "qd", "tau", "h")
    batch, (Q, QD, TAU, H) = _batch(
        model, *zip((q, qd, tau, h), names, (n, n, n, 6), strict=True), check_finite=False
    )
    P = packed_with(model, params)
    N, p = len(Q), PARAMETERS_PER_JOINT * n if wrt_params else 0
    cols = 3 * n + p  # the inputs: x (2n), tau (n), pi (p)

    def rates(q_s: Array, qd_s: Array, D_s: Array) -> tuple[Array, Array]:
        """(qdd, d qdd / d inputs (N, n, cols)) at a stage whose state has Jacobian D_s."""
        qdd, aq, aqd, atau = _forward(P, n, batch, q_s, qd_s, TAU, H, h is not None)
        D = aq @ D_s[:, :n] + aqd @ D_s[:, n:]
        D[:, :, 2 * n : 3 * n] += atau
        if p:
            D[:, :, 3 * n :] -= atau @ regressor(model, q_s, qd_s, qdd)
        return qdd, D

    q_c, qd_c = Q.copy(), QD.copy()
    D = np.zeros((N, 2 * n, cols))
    D[:, :, : 2 * n] = np.eye(2 * n)
    for _ in range(substeps):
        if method == "semi_implicit_euler":
            qdd, Da = rates(q_c, qd_c, D)
            qd_c = qd_c + dt * qdd
            q_c = q_c + dt * qd_c
            D_qd = D[:, n:] + dt * Da
            D = np.concatenate([D[:, :n] + dt * D_qd, D_qd], axis=1)
            continue
        acc_x = np.zeros((N, 2 * n))
        acc_D = np.zeros_like(D)
        k_q, k_qd, kD = None, None, None
        for stage, (c, w) in enumerate(((0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0))):
            if stage == 0:
                q_s, qd_s, D_s = q_c, qd_c, D
            else:
                q_s, qd_s, D_s = q_c + c * dt * k_q, qd_c + c * dt * k_qd, D + c * dt * kD
            qdd, Da = rates(q_s, qd_s, D_s)
            k_q, k_qd = qd_s, qdd
            kD = np.concatenate([D_s[:, n:], Da], axis=1)  # d (qd, qdd) / d inputs
            acc_x += w * np.concatenate([k_q, k_qd], axis=1)
            acc_D += w * kD
        q_c = q_c + dt / 6.0 * acc_x[:, :n]
        qd_c = qd_c + dt / 6.0 * acc_x[:, n:]
        D = D + dt / 6.0 * acc_D
    shape = batch + (2 * n,)
    return StepDerivatives(
        q_c.reshape(batch + (n,)),
        qd_c.reshape(batch + (n,)),
        D[:, :, : 2 * n].reshape(shape + (2 * n,)),
        D[:, :, 2 * n : 3 * n].reshape(shape + (n,)),
        D[:, :, 3 * n :].reshape(shape + (p,)) if wrt_params else None,
    )
