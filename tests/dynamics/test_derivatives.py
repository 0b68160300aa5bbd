"""Analytic derivatives of the dynamics against central finite differences (every library robot,
random arms with prismatic joints, rotors, friction and a wrench) and against Pinocchio's
``computeRNEADerivatives`` / ``computeABADerivatives``; step Jacobians; the batch contract."""

from __future__ import annotations

import numpy as np
import pytest

from armgym import dynamics as D
from armgym.dynamics import kernels
from armgym.dynamics.derivatives import (
    forward_dynamics_derivatives,
    forward_dynamics_parameter_derivatives,
    inverse_dynamics_derivatives,
    step_derivatives,
)
from armgym.dynamics.parameters import pack
from tests.conftest import ROBOTS, random_arm, random_state

EPS = 1e-6
RANDOM_ARMS = [(seed, convention) for seed in range(4) for convention in ("standard", "modified")]


def models():
    """Every library robot and eight random arms, by id."""
    out = [pytest.param(name, id=name) for name in ROBOTS]
    out += [pytest.param(arm, id=f"random{arm[0]}-{arm[1]}") for arm in RANDOM_ARMS]
    return out


def make(which) -> D.RobotModel:
    if isinstance(which, str):
        return D.load_robot(which)
    seed, convention = which
    return random_arm(np.random.default_rng(seed), convention)


def central(f, x: np.ndarray, eps=EPS) -> np.ndarray:
    """d f / d x (..., m, k) by central differences, x (..., k); eps a number or one per entry."""
    cols = []
    steps = np.broadcast_to(eps, x.shape[-1:])
    for k in range(x.shape[-1]):
        e = np.zeros(x.shape[-1])
        e[k] = steps[k]
        cols.append((f(x + e) - f(x - e)) / (2 * steps[k]))
    return np.stack(cols, axis=-1)


def close(a, b, rtol):
    a, b = np.asarray(a), np.asarray(b)
    err = np.abs(a - b).max()
    assert err <= rtol * max(1.0, np.abs(b).max()), (err, np.abs(b).max())


def state(model, seed=0, N=3):
    rng = np.random.default_rng(seed)
    q, qd, qdd = random_state(model, rng, (N,))
    tau = D.inverse_dynamics(model, q, qd, qdd) + rng.normal(size=q.shape)
    return q, qd, qdd, tau, rng.normal(size=(N, 6)) * 5


@pytest.mark.parametrize("which", models())
def test_inverse_dynamics_derivatives_equal_central_differences(which):
    model = make(which)
    q, qd, qdd, _, h = state(model)
    for hh in (None, h):
        dq, dqd = inverse_dynamics_derivatives(model, q, qd, qdd, hh)
        close(dq, central(lambda x, hh=hh: D.inverse_dynamics(model, x, qd, qdd, hh), q), 1e-6)
        close(dqd, central(lambda x, hh=hh: D.inverse_dynamics(model, q, x, qdd, hh), qd), 1e-6)


@pytest.mark.parametrize("which", models())
def test_forward_dynamics_derivatives_equal_central_differences(which):
    model = make(which)
    q, qd, _, tau, h = state(model, seed=1)
    dq, dqd, dtau = forward_dynamics_derivatives(model, q, qd, tau, h)
    close(dq, central(lambda x: D.forward_dynamics(model, x, qd, tau, h), q), 1e-6)
    close(dqd, central(lambda x: D.forward_dynamics(model, q, x, tau, h), qd), 1e-6)
    close(dtau, central(lambda x: D.forward_dynamics(model, q, qd, x, h), tau), 1e-6)
    close(dtau, np.linalg.inv(D.inertia_matrix(model, q)), 1e-12)


def forward_with(model, params, q, qd, tau):
    """Forward dynamics of the model with the dynamic parameters ``params`` (the compiled kernel)."""
    out, status = np.empty_like(q), np.empty(len(q), dtype=np.int64)
    kernels.FORWARD_DYNAMICS.serial(0, len(q), model.n, pack(model, params=params), q, qd, tau,
                                    np.zeros((1, 6)), False, out, status)  # fmt: skip
    assert not status.any()
    return out


@pytest.mark.parametrize("which", ["puma560", "panda", (0, "standard"), (1, "modified")])
def test_parameter_derivatives_equal_central_differences(which):
    """d qdd / d pi = -B^-1 Y against differences in each of the 13 n parameters."""
    model = make(which)
    q, qd, _, tau, _ = state(model, seed=2)
    pi = D.dynamic_parameters(model)
    got = forward_dynamics_parameter_derivatives(model, q, qd, tau)
    # steps relative to each parameter: qdd is far from linear in a small rotor inertia
    steps = np.where(pi != 0, 1e-4 * np.abs(pi), EPS)
    close(got, central(lambda p: forward_with(model, p, q, qd, tau), pi, steps), 1e-6)


@pytest.mark.parametrize("method", ["semi_implicit_euler", "rk4"])
@pytest.mark.parametrize("which", ["two_link_planar", "puma560", (2, "standard")])
def test_step_derivatives_equal_central_differences(which, method):
    """The state after the step equals :func:`armgym.dynamics.step`'s; its Jacobians with respect to
    (q, qd), tau and pi equal central differences of that step (two substeps)."""
    model = make(which).without_friction()  # no Coulomb reversal within the step
    q, qd, _, tau, h = state(model, seed=3)
    dt, n = 2e-3, model.n
    r = step_derivatives(model, q, qd, tau, dt, 2, method, h=h, wrt_params=True)
    ref = D.step(model, q, qd, tau, dt, 2, method, h=h)
    close(r.q, ref.q, 1e-12)
    close(r.qd, ref.qd, 1e-12)

    def x_after(x):
        s = D.step(model, x[..., :n], x[..., n:], tau, dt, 2, method, h=h)
        return np.concatenate([s.q, s.qd], axis=-1)

    close(r.dx, central(x_after, np.concatenate([q, qd], axis=-1)), 1e-6)
    close(r.dtau, central(lambda u: x_after_tau(model, q, qd, u, dt, method, h), tau), 1e-6)
    pi = D.dynamic_parameters(model)

    def x_after_params(p):
        s = step_derivatives(model, q, qd, tau, dt, 2, method, h=h, params=p)
        return np.concatenate([s.q, s.qd], axis=-1)

    close(r.dparams, central(x_after_params, pi, np.where(pi != 0, 1e-4 * np.abs(pi), EPS)), 1e-6)


def x_after_tau(model, q, qd, tau, dt, method, h):
    s = D.step(model, q, qd, tau, dt, 2, method, h=h)
    return np.concatenate([s.q, s.qd], axis=-1)


def test_coulomb_friction_has_no_derivative_where_joints_slide(rng):
    """Coulomb friction F_s sgn(qd) changes tau, not its derivatives, wherever qd != 0."""
    model = D.load_robot("puma560")
    assert model.coulomb.any()
    q, qd, qdd = random_state(model, rng, (4,))
    with_c = inverse_dynamics_derivatives(model, q, qd, qdd)
    import dataclasses

    links = tuple(dataclasses.replace(lk, coulomb=0.0) for lk in model.links)
    without = inverse_dynamics_derivatives(model.replace(links=links), q, qd, qdd)
    for a, b in zip(with_c, without, strict=True):
        np.testing.assert_array_equal(a, b)


def test_batch_contract_and_bad_input(rng):
    model = D.load_robot("panda")
    q, qd, qdd = random_state(model, rng, (2, 3))
    dq, dqd = inverse_dynamics_derivatives(model, q, qd, qdd)
    assert dq.shape == dqd.shape == (2, 3, 7, 7)
    # one state as vectors takes the one-state kernels: bit-equal to the batch path
    one = inverse_dynamics_derivatives(model, q[1, 2], qd[1, 2], qdd[1, 2])
    np.testing.assert_array_equal(one[0], dq[1, 2])
    np.testing.assert_array_equal(one[1], dqd[1, 2])
    a, b, c = forward_dynamics_derivatives(model, q, qd, qdd)
    assert a.shape == b.shape == c.shape == (2, 3, 7, 7)
    one = forward_dynamics_derivatives(model, q[0, 1], qd[0, 1], qdd[0, 1])
    for x, y in zip(one, (a, b, c), strict=True):
        np.testing.assert_array_equal(x, y[0, 1])
    with pytest.raises(ValueError, match="qdd contains NaN"):
        inverse_dynamics_derivatives(model, q[0, 0], qd[0, 0], np.full(7, np.nan))
    bad = qd.copy()
    bad[0, 1, 2] = np.nan
    with pytest.raises(ValueError, match="qd contains NaN"):
        inverse_dynamics_derivatives(model, q, bad, qdd)
    with pytest.raises(ValueError, match="qd contains NaN"):
        forward_dynamics_derivatives(model, q, bad, qdd)
    with pytest.raises(ValueError, match="params must be"):
        forward_dynamics_derivatives(model, q, qd, qdd, params=np.ones(3))
    with pytest.raises(ValueError, match="method must be"):
        step_derivatives(model, q, qd, qdd, 1e-3, method="euler")


pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("which", models())
def test_derivatives_equal_pinocchio(which):
    """Rotors and friction off (Pinocchio models neither), the same URDF: to 1e-9 relative."""
    model = make(which).without_rotor_inertia().without_friction()
    pm = pin.buildModelFromXML(D.to_urdf(model))
    pm.gravity.linear = np.asarray(model.gravity, float)
    pd = pm.createData()
    q, qd, qdd, tau, _ = state(model, seed=4)
    dq, dqd = inverse_dynamics_derivatives(model, q, qd, qdd)
    fq, fqd, ftau = forward_dynamics_derivatives(model, q, qd, tau)
    for s in range(len(q)):
        rq, rqd, _ = pin.computeRNEADerivatives(pm, pd, q[s], qd[s], qdd[s])
        close(dq[s], rq, 1e-9)
        close(dqd[s], rqd, 1e-9)
        aq, aqd, Minv = pin.computeABADerivatives(pm, pd, q[s], qd[s], tau[s])
        close(fq[s], aq, 1e-9)
        close(fqd[s], aqd, 1e-9)
        close(ftau[s], np.triu(Minv) + np.triu(Minv, 1).T, 1e-9)
