"""Forward dynamics in SIMD lanes (`kernels.lanes`): the batch drivers give what the per-state
kernel gives, to round-off, for every state of any batch (whole blocks, the tail, stick-slip, bad
inputs, failures), and the same statuses; on one thread and on several, bit for bit the same."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import dynamic_parameters, forward_dynamics, kernels, library_robots, load_robot
from armgym.dynamics.equations_of_motion import packed
from armgym.dynamics.kernels import drivers
from armgym.dynamics.kernels.lanes import LANES
from armgym.dynamics.lagrangian import lagrangian_terms
from armgym.dynamics.parameters import pack
from tests.conftest import random_arm, random_state

NO_WRENCH = np.zeros((1, 6))


def _run(driver, m, P, q, qd, tau, lo=0, hi=None):
    N = len(q)
    hi = N if hi is None else hi
    out = np.full((N, m.n), 7.0)
    status = np.full(N, -1, dtype=np.int64)
    bad = driver(lo, hi, m.n, P, q, qd, tau, NO_WRENCH, False, out, status)
    return bad, out, status


def _statewise(m, P, q, qd, tau):
    return _run(drivers.FORWARD_DYNAMICS_STATEWISE.serial, m, P, q, qd, tau)


def _models():
    rng = np.random.default_rng(11)
    arms = [random_arm(rng, convention) for convention in ("standard", "modified") for _ in range(3)]
    return [load_robot(name) for name in library_robots()] + arms


@pytest.mark.parametrize("m", _models(), ids=lambda m: f"{m.name}-{m.convention}-{m.n}")
def test_lanes_equal_the_per_state_kernel(m):
    """Every library robot and random arms of both DH conventions with prismatic joints, rotors
    and friction; a batch of 5 blocks and a tail, with joints at rest (stick-slip) in two states
    and inputs that are not finite in two others: those take the per-state path, inside a block.
    Equal to round-off: the same operations in the same order, but LLVM fuses multiply-adds of
    the vector code in places of its own (on arms without rotors the results came out bit for
    bit equal; with rotors up to 5e-14 relative)."""
    rng = np.random.default_rng(5)
    N = 5 * LANES + 7
    q, qd, tau = random_state(m, rng, (N,))
    tau *= 10.0
    qd[3, -1] = 0.0  # Coulomb friction at rest: stick-slip (where the joint has it)
    qd[LANES + 2] = 0.0  # every joint at rest
    tau[2 * LANES + 5, 0] = np.nan
    qd[N - 2, 0] = np.inf  # in the tail
    P = packed(m)
    bad_ref, ref, status_ref = _statewise(m, P, q, qd, tau)
    assert bad_ref == 2
    results = [_run(driver, m, P, q, qd, tau) for driver in kernels.FORWARD_DYNAMICS]
    for bad, out, status in results:
        assert bad == bad_ref
        np.testing.assert_array_equal(status, status_ref)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(ref)))
        failed = status_ref != 0  # the per-state kernel's own output for these
        np.testing.assert_array_equal(out[failed], ref[failed])
    np.testing.assert_array_equal(results[0][1], results[1][1])


def test_the_lanes_agree_with_the_lagrangian_reference():
    """The public call (4 blocks in lanes, 3 states after them) against the numpy Lagrangian
    model, B(q) qdd + C(q, qd) qd + F_v qd + F_s sgn(qd) + g(q) = tau, on a random arm with rotors
    and friction."""
    m = random_arm(np.random.default_rng(2))
    q, qd, tau = random_state(m, np.random.default_rng(3), (4 * LANES + 3,))
    qdd = forward_dynamics(m, q, qd, tau)
    B, C, g = lagrangian_terms(m, q, qd)
    friction = m.viscous * qd + m.coulomb * np.sign(qd)
    lhs = np.einsum("bij,bj->bi", B, qdd) + np.einsum("bij,bj->bi", C, qd) + friction + g
    np.testing.assert_allclose(lhs, tau, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("N", [1, LANES - 1, LANES, LANES + 1, 64 * LANES + 5, 70 * LANES])
def test_every_batch_size_and_range_takes_the_same_path_on_threads(N):
    """Chunks of whole blocks from lo: the threaded driver equals the one-thread driver bit for
    bit, on the whole batch and on a range that starts mid-block, and writes nothing outside it."""
    m = load_robot("puma560")
    rng = np.random.default_rng(N)
    q, qd, tau = random_state(m, rng, (N,))
    P = packed(m)
    for lo, hi in ((0, N), (N // 3, N - N // 4)):
        runs = [_run(d, m, P, q, qd, tau, lo, hi) for d in kernels.FORWARD_DYNAMICS]
        (bad_s, out_s, status_s), (bad_p, out_p, status_p) = runs
        assert bad_s == bad_p == 0
        np.testing.assert_array_equal(out_s, out_p)
        np.testing.assert_array_equal(status_s, status_p)
        assert np.all(status_s[lo:hi] == kernels.STATUS_OK) and np.all(status_s[:lo] == -1)
        assert np.all(out_s[:lo] == 7.0) and np.all(out_s[hi:] == 7.0) and np.all(status_s[hi:] == -1)
        ref = _statewise(m, P, q[lo:hi], qd[lo:hi], tau[lo:hi])[1]
        np.testing.assert_allclose(out_s[lo:hi], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_a_state_whose_inertia_matrix_is_not_positive_definite_fails_alone():
    """A negative mass on the last link (given as dynamic parameters) makes B(q) indefinite where
    that link dominates: those states fail with STATUS_NOT_PD, as in the per-state kernel, and
    the other lanes of their blocks stand."""
    m = load_robot("two_link_planar")
    params = dynamic_parameters(m).reshape(m.n, -1)
    params[-1, :10] *= -1.0  # the last body: mass, first and second moments negated
    P = pack(m, params=params.reshape(-1))
    rng = np.random.default_rng(0)
    q, qd, tau = random_state(m, rng, (3 * LANES,))
    bad_ref, ref, status_ref = _statewise(m, P, q, qd, tau)
    assert 0 < bad_ref < 3 * LANES and set(status_ref[status_ref != 0]) == {kernels.STATUS_NOT_PD}
    for driver in kernels.FORWARD_DYNAMICS:
        bad, out, status = _run(driver, m, P, q, qd, tau)
        assert bad == bad_ref
        np.testing.assert_array_equal(status, status_ref)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.nanmax(np.abs(ref)))


def test_a_wrench_takes_the_per_state_kernel():
    m = load_robot("panda")
    rng = np.random.default_rng(1)
    N = 3 * LANES
    q, qd, tau = random_state(m, rng, (N,))
    H = rng.normal(size=(N, 6))
    P = packed(m)
    outs = []
    for driver in (drivers.FORWARD_DYNAMICS_STATEWISE.serial, *kernels.FORWARD_DYNAMICS):
        out, status = np.empty((N, m.n)), np.empty(N, dtype=np.int64)
        assert driver(0, N, m.n, P, q, qd, tau, H, True, out, status) == 0
        outs.append(out)
    np.testing.assert_array_equal(outs[1], outs[0])
    np.testing.assert_array_equal(outs[2], outs[0])
