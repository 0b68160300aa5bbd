"""The torch bridge: values equal the numpy API, torch.autograd.gradcheck on every function with
respect to the state, the torques and the dynamic parameters, clear refusals, and identification
of pi by gradient descent through simulated trajectories."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from armgym import dynamics as D  # noqa: E402
from armgym.dynamics import torch as DT  # noqa: E402
from tests.conftest import random_arm, random_state  # noqa: E402


def tensors(*arrays, grad=True):
    return tuple(torch.tensor(a, dtype=torch.float64, requires_grad=grad) for a in arrays)


def setup(which, N=2, seed=0):
    model = D.load_robot(which) if isinstance(which, str) else random_arm(np.random.default_rng(which))
    rng = np.random.default_rng(seed)
    q, qd, qdd = random_state(model, rng, (N,))
    tau = D.inverse_dynamics(model, q, qd, qdd) + rng.normal(size=q.shape)
    return model, q, qd, qdd, tau


@pytest.mark.parametrize("which", ["two_link_planar", "puma560", 3])
def test_values_equal_the_numpy_functions(which):
    model, q, qd, qdd, tau = setup(which)
    tq, tqd, tqdd, ttau = tensors(q, qd, qdd, tau, grad=False)
    np.testing.assert_array_equal(
        DT.forward_dynamics(model, tq, tqd, ttau).numpy(), D.forward_dynamics(model, q, qd, tau)
    )
    np.testing.assert_array_equal(
        DT.inverse_dynamics(model, tq, tqd, tqdd).numpy(), D.inverse_dynamics(model, q, qd, qdd)
    )
    for method in ("semi_implicit_euler", "rk4"):
        a, b = DT.step(model, tq, tqd, ttau, 1e-3, 2, method)
        ref = D.step(model, q, qd, tau, 1e-3, 2, method)
        np.testing.assert_array_equal(a.numpy(), ref.q)
        np.testing.assert_array_equal(b.numpy(), ref.qd)
    pi = torch.tensor(D.dynamic_parameters(model))
    np.testing.assert_array_equal(
        DT.forward_dynamics(model, tq, tqd, ttau, pi).numpy(), D.forward_dynamics(model, q, qd, tau)
    )


@pytest.mark.parametrize("which", ["two_link_planar", 1])
def test_gradcheck(which):
    """Analytic backward passes against torch's own finite differences, every input at once."""
    model, q, qd, qdd, tau = setup(which)
    model = model.without_friction()  # gradcheck's differences would cross sgn(qd)'s jump otherwise
    tq, tqd, tqdd, ttau = tensors(q, qd, qdd, tau)
    # pi = u * scale with u = 1: torch's fixed difference step is then relative to each parameter
    # (a small rotor inertia needs that: qdd is far from linear in it)
    truth = D.dynamic_parameters(model)
    scale = torch.tensor(np.where(truth != 0, np.abs(truth), 1.0))
    u = torch.tensor(truth, requires_grad=True) / scale
    u = u.detach().requires_grad_(True)
    kw = {"eps": 1e-6, "atol": 1e-5, "rtol": 1e-4}
    fd = lambda q, qd, tau, u: DT.forward_dynamics(model, q, qd, tau, u * scale)  # noqa: E731
    assert torch.autograd.gradcheck(fd, (tq, tqd, ttau, u), **kw)
    inv = lambda q, qd, qdd, u: DT.inverse_dynamics(model, q, qd, qdd, u * scale)  # noqa: E731
    assert torch.autograd.gradcheck(inv, (tq, tqd, tqdd, u), **kw)
    for method in ("semi_implicit_euler", "rk4"):
        assert torch.autograd.gradcheck(
            lambda q, qd, tau, u, method=method: DT.step(
                model, q, qd, tau, 2e-3, 2, method, params=u * scale
            ),
            (tq, tqd, ttau, u),
            **kw,
        )


def test_refusals():
    model = D.load_robot("two_link_planar")
    z = torch.zeros(2, dtype=torch.float64)
    with pytest.raises(ValueError, match=r"qd is on meta.*CPU only.*qd\.cpu\(\)"):
        DT.forward_dynamics(model, z, torch.zeros(2, dtype=torch.float64, device="meta"), z)
    with pytest.raises(TypeError, match="tau must be float64"):
        DT.forward_dynamics(model, z, z, torch.zeros(2))
    with pytest.raises(ValueError, match=r"qdd must have shape \(\.\.\., 2\)"):
        DT.inverse_dynamics(model, z, z, torch.zeros(3, dtype=torch.float64))
    with pytest.raises(ValueError, match="batch shape"):
        DT.step(model, z, z, torch.zeros(4, 2, dtype=torch.float64), 1e-3)
    with pytest.raises(ValueError, match=r"params must have shape \(26,\)"):
        DT.forward_dynamics(model, z, z, z, torch.zeros(5, dtype=torch.float64))
    with pytest.raises(TypeError, match=r"q must be a torch\.Tensor"):
        DT.forward_dynamics(model, np.zeros(2), z, z)


def test_identification_by_gradient_descent_through_the_simulator_agrees_with_least_squares():
    """Simulate the two-link arm (friction included) under random torques, then fit pi from a
    30 %-wrong start by L-BFGS on the error of 4-step predictions from recorded states, gradients
    through :func:`armgym.dynamics.torch.step`. Its identifiable part equals the least-squares
    identification's from the same motion (and the truth's) to 1e-4 relative."""
    model = D.load_robot("two_link_planar")
    rng = np.random.default_rng(0)
    dt, K, segments = 2e-3, 4, 48
    q, qd, _ = random_state(model, rng, (segments,))
    taus = rng.normal(size=(K, segments, 2)) * 0.3 * model.torque_limits
    states, accel = [(q, qd)], []
    for k in range(K):
        accel.append(D.forward_dynamics(model, q, qd, taus[k]))
        r = D.step(model, q, qd, taus[k], dt)
        assert r.ok.all()
        q, qd = r.q, r.qd
        states.append((q, qd))
    ls = D.identify_parameters(
        model,
        np.concatenate([s[0] for s in states[:K]]),
        np.concatenate([s[1] for s in states[:K]]),
        np.concatenate(accel),
        taus.reshape(-1, 2),
    )
    truth = D.dynamic_parameters(model)
    np.testing.assert_allclose(ls.project(ls.pi), ls.project(truth), atol=1e-8 * np.abs(truth).max())

    target = [tuple(torch.tensor(x) for x in s) for s in states]
    scale = torch.tensor(np.where(truth != 0, np.abs(truth), 1.0))
    u = torch.ones(len(truth), dtype=torch.float64) * 1.3  # pi = u * scale: a 30 % wrong start
    u = torch.where(torch.tensor(truth) != 0, u, torch.zeros_like(u)).requires_grad_(True)
    opt = torch.optim.LBFGS([u], lr=1.0, max_iter=200, tolerance_grad=1e-14, tolerance_change=1e-16,
                            line_search_fn="strong_wolfe")  # fmt: skip

    def loss_fn():
        opt.zero_grad()
        pi = u * scale
        tq, tqd = target[0]
        loss = torch.zeros((), dtype=torch.float64)
        for k in range(K):
            tq, tqd = DT.step(model, tq, tqd, torch.tensor(taus[k]), dt, params=pi)
            loss = loss + ((tqd - target[k + 1][1]) ** 2).sum() / dt**2
        loss.backward()
        return loss

    def error():
        fitted = (u * scale).detach().numpy()
        return np.abs(ls.project(fitted) - ls.project(truth)).max() / np.abs(ls.project(truth)).max()

    assert error() > 0.1  # the start is far off
    for _ in range(2):
        opt.step(loss_fn)
    # measured 1.3e-5 after the first round already (loss 2e-9 from 3e4); the last digits come
    # slowly (1.2e-5 after 12 rounds), along combinations the short predictions barely excite
    assert error() < 1e-4, error()


def test_backward_uses_the_inputs_as_they_were_at_forward():
    """An input changed in place after the forward pass does not change the gradient (the inputs
    are saved as copies), and a second derivative is refused rather than silently wrong."""
    model, q, qd, _, tau = setup("puma560")
    grads = []
    for change in (False, True):
        tq = torch.tensor(q, requires_grad=True)
        tqd, ttau = torch.tensor(qd), torch.tensor(tau)
        out = DT.forward_dynamics(model, tq, tqd, ttau)
        if change:
            tqd.add_(1.0)
            ttau.mul_(2.0)
        out.sum().backward()
        grads.append(tq.grad.numpy().copy())
    np.testing.assert_array_equal(grads[0], grads[1])
    tq = torch.tensor(q, requires_grad=True)
    (g,) = torch.autograd.grad(DT.inverse_dynamics(model, tq, tq, tq).sum(), tq, create_graph=True)
    with pytest.raises(RuntimeError):
        g.sum().backward()
