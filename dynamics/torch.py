"""The torch bridge: forward dynamics, inverse dynamics and one integrator step as
``torch.autograd.Function``s, differentiable with respect to the state, the torques and the dynamic
parameters pi. The forward pass is the compiled kernel, the backward pass the analytic
derivatives of :mod:`armgym.dynamics.derivatives` (no finite differences, no tracing).

    import torch
    from armgym import dynamics as D
    from armgym.dynamics import torch as DT

    m = D.load_robot("two_link_planar")
    q = torch.zeros(2, dtype=torch.float64, requires_grad=True)
    qdd = DT.forward_dynamics(m, q, torch.zeros(2, dtype=torch.float64), torch.ones(2, dtype=torch.float64))
    qdd.sum().backward()  # q.grad = sum_i d qdd_i / d q

The backward passes are first-order (``once_differentiable``: a second derivative through them
raises). Tensors are float64 on the CPU, of shape (..., n) with the same batch shape (``params``: (13 n,),
shared by the batch, or None for the model's own). The kernels run on the CPU only and this machine
has no GPU: a CUDA (or any non-CPU) tensor is refused with a ``ValueError`` rather than copied
behind your back; move it with ``.cpu()`` yourself. Needs torch (``pip install armgym[rl]``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from torch.autograd.function import once_differentiable

from armgym.dynamics._validate import DynamicsError
from armgym.dynamics.derivatives import _forward, inverse_dynamics_derivatives, step_derivatives
from armgym.dynamics.equations_of_motion import (
    _batch,
    inertia_matrix_flat,
    inverse_dynamics_flat,
    packed_with,
)
from armgym.dynamics.integrators import step as _step
from armgym.dynamics.parameters import PARAMETERS_PER_JOINT
from armgym.dynamics.regressor import regressor
from armgym.dynamics.robot import RobotModel

__all__ = ["forward_dynamics", "inverse_dynamics", "step"]


def _check_tensor(name: str, t: Any) -> None:
    """``TypeError``/``ValueError`` naming ``t`` unless it is a float64 CPU tensor."""
    if not isinstance(t, torch.Tensor):
        raise TypeError(f"{name} must be a torch.Tensor, got {type(t).__name__}")
    if t.device.type != "cpu":
        raise ValueError(
            f"{name} is on {t.device}: armgym's kernels run on the CPU only (there is no GPU path),"
            f" and tensors are not copied behind your back; pass {name}.cpu()"
        )
    if t.dtype != torch.float64:
        raise TypeError(f"{name} must be float64 (the kernels' precision), got {t.dtype}")


def _check(model: RobotModel, named: dict[str, torch.Tensor]) -> None:
    """Each state tensor float64, on the CPU, of shape (..., n), all with one batch shape."""
    batch = None
    for name, t in named.items():
        _check_tensor(name, t)
        if t.ndim < 1 or t.shape[-1] != model.n:
            raise ValueError(f"{name} must have shape (..., {model.n}), got {tuple(t.shape)}")
        if batch is None:
            batch = tuple(t.shape[:-1])
        elif tuple(t.shape[:-1]) != batch:
            raise ValueError(f"{name} has batch shape {tuple(t.shape[:-1])}, the others {batch}")


def _params(model: RobotModel, params: torch.Tensor | None) -> torch.Tensor | None:
    if params is None:
        return None
    _check_tensor("params", params)
    size = PARAMETERS_PER_JOINT * model.n
    if tuple(params.shape) != (size,):
        raise ValueError(f"params must have shape ({size},), got {tuple(params.shape)}")
    return params


def _np(t: torch.Tensor | None) -> np.ndarray | None:
    return None if t is None else t.detach().numpy()


def _flat(model: RobotModel, *arrays: np.ndarray) -> list[np.ndarray]:
    names = [f"x{i}" for i in range(len(arrays))]
    n = model.n
    return _batch(model, *((a, nm, n) for a, nm in zip(arrays, names, strict=True)), check_finite=False)[1]


def _param_grad(g: torch.Tensor, J: np.ndarray) -> torch.Tensor:
    """sum over the batch of g (..., m) . J (..., m, p): the gradient of a batch-shared pi."""
    m, p = J.shape[-2:]
    return torch.from_numpy(np.einsum("bi,bip->p", g.numpy().reshape(-1, m), J.reshape(-1, m, p)))


def _vjp(g: torch.Tensor, J: np.ndarray) -> torch.Tensor:
    """g (..., m) J (..., m, k) -> (..., k)."""
    return torch.from_numpy(np.einsum("...i,...ik->...k", g.numpy(), J))


class _ForwardDynamics(torch.autograd.Function):
    @staticmethod
    def forward(ctx, q, qd, tau, params, model):
        n, batch = model.n, tuple(q.shape[:-1])
        P = packed_with(model, _np(params))
        Q, QD, TAU = _flat(model, _np(q), _np(qd), _np(tau))
        qdd, dq, dqd, dtau = _forward(P, n, batch, Q, QD, TAU, np.zeros((1, 6)), False)
        shape = batch + (n, n)
        ctx.model, ctx.params = model, _np(params)
        # copies: the inputs' own memory may change before backward (torch's version check does
        # not see numpy views)
        ctx.saved = (Q.copy(), QD.copy(), qdd, dq.reshape(shape), dqd.reshape(shape), dtau.reshape(shape))
        return torch.from_numpy(qdd.reshape(batch + (n,)))

    @staticmethod
    @once_differentiable
    def backward(ctx, g):
        Q, QD, qdd, dq, dqd, dtau = ctx.saved
        g = g.contiguous()
        out = [None] * 5
        for i, J in enumerate((dq, dqd, dtau)):
            if ctx.needs_input_grad[i]:
                out[i] = _vjp(g, J)
        if ctx.needs_input_grad[3]:
            Y = regressor(ctx.model, Q, QD, qdd).reshape(dq.shape[:-1] + (-1,))
            out[3] = _param_grad(g, -(dtau @ Y))
        return tuple(out)


class _InverseDynamics(torch.autograd.Function):
    @staticmethod
    def forward(ctx, q, qd, qdd, params, model):
        n, batch = model.n, tuple(q.shape[:-1])
        p = _np(params)
        P = packed_with(model, p)
        Q, QD, QDD = _flat(model, _np(q), _np(qd), _np(qdd))
        out = inverse_dynamics_flat(P, n, batch, Q, QD, QDD, np.zeros((1, 6)), False)
        ctx.model, ctx.params, ctx.batch = model, p, batch
        ctx.saved = (Q.copy(), QD.copy(), QDD.copy())  # copies, as in _ForwardDynamics
        return torch.from_numpy(out)

    @staticmethod
    @once_differentiable
    def backward(ctx, g):
        Q, QD, QDD = ctx.saved
        model, batch, n = ctx.model, ctx.batch, ctx.model.n
        g = g.contiguous()
        out = [None] * 5
        if ctx.needs_input_grad[0] or ctx.needs_input_grad[1]:
            dq, dqd = inverse_dynamics_derivatives(model, Q, QD, QDD, params=ctx.params)
            for i, J in enumerate((dq, dqd)):
                if ctx.needs_input_grad[i]:
                    out[i] = _vjp(g, J.reshape(batch + (n, n)))
        if ctx.needs_input_grad[2]:
            B = inertia_matrix_flat(packed_with(model, ctx.params), n, batch, Q)
            out[2] = _vjp(g, B)
        if ctx.needs_input_grad[3]:
            out[3] = _param_grad(g, regressor(model, Q, QD, QDD).reshape(batch + (n, -1)))
        return tuple(out)


class _Step(torch.autograd.Function):
    @staticmethod
    def forward(ctx, q, qd, tau, params, model, dt, substeps, method):
        p = _np(params)
        r = _step(model, _np(q), _np(qd), _np(tau), dt, substeps, method, params=p)
        if not r.ok.all():
            bad = np.flatnonzero(~r.ok.reshape(-1))
            raise DynamicsError(
                f"the step failed for {bad.size} state(s) (first at flat index {bad[0]}, status"
                f" {int(r.status.reshape(-1)[bad[0]])}): the state did not advance"
            )
        copies = tuple(np.array(_np(t)) for t in (q, qd, tau))  # as in _ForwardDynamics
        ctx.args = (model, *copies, dt, substeps, method, None if p is None else p.copy())
        return torch.from_numpy(r.q), torch.from_numpy(r.qd)

    @staticmethod
    @once_differentiable
    def backward(ctx, gq, gqd):
        model, q, qd, tau, dt, substeps, method, p = ctx.args
        n = model.n
        d = step_derivatives(
            model, q, qd, tau, dt, substeps, method, params=p, wrt_params=ctx.needs_input_grad[3]
        )
        g = torch.cat([gq, gqd], dim=-1).contiguous()
        out = [None] * 8
        if ctx.needs_input_grad[0] or ctx.needs_input_grad[1]:
            gx = _vjp(g, d.dx)
            out[0], out[1] = gx[..., :n], gx[..., n:]
        if ctx.needs_input_grad[2]:
            out[2] = _vjp(g, d.dtau)
        if ctx.needs_input_grad[3]:
            out[3] = _param_grad(g, d.dparams)
        return tuple(out)


def forward_dynamics(
    model: RobotModel,
    q: torch.Tensor,
    qd: torch.Tensor,
    tau: torch.Tensor,
    params: torch.Tensor | None = None,
) -> torch.Tensor:
    """qdd (..., n) of :func:`armgym.dynamics.forward_dynamics`, differentiable in q, qd, tau and
    ``params`` (13 n,) (d qdd / d pi = -B^-1 Y)."""
    _check(model, {"q": q, "qd": qd, "tau": tau})
    return _ForwardDynamics.apply(q, qd, tau, _params(model, params), model)


def inverse_dynamics(
    model: RobotModel,
    q: torch.Tensor,
    qd: torch.Tensor,
    qdd: torch.Tensor,
    params: torch.Tensor | None = None,
) -> torch.Tensor:
    """tau (..., n) of :func:`armgym.dynamics.inverse_dynamics` (friction included), differentiable
    in q, qd, qdd (d tau / d qdd = B) and ``params`` (d tau / d pi = Y, the regressor)."""
    _check(model, {"q": q, "qd": qd, "qdd": qdd})
    return _InverseDynamics.apply(q, qd, qdd, _params(model, params), model)


def step(
    model: RobotModel,
    q: torch.Tensor,
    qd: torch.Tensor,
    tau: torch.Tensor,
    dt: float,
    substeps: int = 1,
    method: str = "semi_implicit_euler",
    params: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """(q, qd) after :func:`armgym.dynamics.step` (the compiled simulation kernel), differentiable
    in q, qd, tau and ``params`` through :func:`~armgym.dynamics.derivatives.step_derivatives`.
    A failed step (non-finite state, B not positive definite) raises ``DynamicsError``."""
    _check(model, {"q": q, "qd": qd, "tau": tau})
    return _Step.apply(q, qd, tau, _params(model, params), model, dt, substeps, method)
