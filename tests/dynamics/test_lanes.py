"""Forward dynamics in SIMD lanes (`kernels.lanes`): the batch drivers give what the per-state
kernel gives, bit for bit, for every state of any batch (whole blocks, the tail, stick-slip, bad
inputs, failures), and the same statuses, on one thread and on several; and the simulation's
Euler substeps in lanes (`simulation.simulate_block`) step every state as the per-state
simulation does, bit for bit, the states they hand back included."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import (
    dynamic_parameters,
    forward_dynamics,
    gravity_torque,
    kernels,
    library_robots,
    load_robot,
)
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


def _drivers_equal_statewise(m, P, q, qd, tau):
    """Both FORWARD_DYNAMICS drivers give the statewise driver's results, failure count and
    statuses bit for bit; returns the statewise (failures, results, statuses)."""
    bad_ref, ref, status_ref = _statewise(m, P, q, qd, tau)
    for driver in kernels.FORWARD_DYNAMICS:
        bad, out, status = _run(driver, m, P, q, qd, tau)
        assert bad == bad_ref
        np.testing.assert_array_equal(status, status_ref)
        np.testing.assert_array_equal(out, ref)
    return bad_ref, ref, status_ref


def _models():
    rng = np.random.default_rng(11)
    arms = [random_arm(rng, convention) for convention in ("standard", "modified") for _ in range(3)]
    return [load_robot(name) for name in library_robots()] + arms


@pytest.mark.parametrize("m", _models(), ids=lambda m: f"{m.name}-{m.convention}-{m.n}")
def test_lanes_equal_the_per_state_kernel(m):
    """Every library robot and random arms of both DH conventions with prismatic joints, rotors
    and friction; a batch of 5 blocks and a tail, with joints at rest (stick-slip) in two states
    and inputs that are not finite in two others: those take the per-state path, inside a block;
    joint angles beyond the range of the lanes' own cos and sin in one state, at its end in another.
    Bit for bit: the same operations in the same order, and the same multiply-adds fused (the
    rotor's kr^2 Im on B's diagonal is a product added in the lane loop, as in the per-state
    code: added as one precomputed product, it made 74 % of the PUMA's states differ by an ulp)."""
    rng = np.random.default_rng(5)
    N = 5 * LANES + 7
    q, qd, tau = random_state(m, rng, (N,))
    tau *= 10.0
    qd[3, -1] = 0.0  # Coulomb friction at rest: stick-slip (where the joint has it)
    qd[LANES + 2] = 0.0  # every joint at rest
    tau[2 * LANES + 5, 0] = np.nan
    qd[N - 2, 0] = np.inf  # in the tail
    q[4 * LANES + 3, m.revolute] = 2.5e5  # angles beyond trig.REDUCED: the C library's cos and sin
    q[4 * LANES + 4, m.revolute] = -1e5  # at it
    P = packed(m)
    bad_ref, ref, status_ref = _statewise(m, P, q, qd, tau)
    assert bad_ref == 2
    results = [_run(driver, m, P, q, qd, tau) for driver in kernels.FORWARD_DYNAMICS]
    for bad, out, status in results:
        assert bad == bad_ref
        np.testing.assert_array_equal(status, status_ref)
        np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(results[0][1], results[1][1])


@pytest.mark.parametrize("m", _models(), ids=lambda m: f"{m.name}-{m.convention}-{m.n}")
def test_blocks_at_rest_equal_the_per_state_kernel(m):
    """Whole blocks with Coulomb joints at rest, as a batch starting from standstill has them:
    block 0 every joint at rest under g(q) plus torques within the Coulomb levels (every joint
    with friction held), block 1 at rest under
    large ones (most break away), block 2 a fifth of the joints at rest, block 3 at rest with a
    bad input in one lane, then a tail at rest. Their lanes take the per-state stick-slip on the
    lanes' B(q) (``drivers.lanes_left``); every state equals the per-state kernel bit for bit,
    with the same statuses, on one thread and on threads. Where the arm has Coulomb friction,
    both outcomes of the stick-slip are in the batch: joints held (qdd exactly 0) and joints at
    rest that broke away."""
    rng = np.random.default_rng(8)
    N = 4 * LANES + 5
    q, qd, tau = random_state(m, rng, (N,))
    W = LANES
    qd[:W] = qd[W : 2 * W] = qd[3 * W :] = 0.0
    tau[:W] = gravity_torque(m, q[:W]) + 0.5 * m.coulomb * rng.uniform(-1.0, 1.0, (W, m.n))
    tau[W : 2 * W] *= 50.0
    qd[2 * W : 3 * W][rng.random((W, m.n)) < 0.2] = 0.0
    qd[3 * W + 4, 0] = np.nan
    P = packed(m)
    bad_ref, ref, status_ref = _drivers_equal_statewise(m, P, q, qd, tau)
    assert bad_ref == 1 and status_ref[3 * W + 4] == kernels.STATUS_BAD_INPUT + 1
    if np.any(m.coulomb > 0):
        rest = (qd == 0.0) & (m.coulomb > 0) & (status_ref == kernels.STATUS_OK)[:, None]
        assert np.any(rest & (ref == 0.0)) and np.any(rest & (ref != 0.0))


def test_a_block_at_rest_whose_inertia_matrix_is_not_positive_definite():
    """The two-link with Coulomb friction and a negative mass on its last link, every state at
    rest: a state whose B(q) is indefinite fails with STATUS_NOT_PD in the stick-slip on the lanes'
    B, as in the per-state kernel, and the others of its block give the per-state results."""
    import dataclasses

    base = load_robot("two_link_planar")
    links = tuple(dataclasses.replace(lk, coulomb=2.0) for lk in base.links)
    m = dataclasses.replace(base, links=links)
    params = dynamic_parameters(m).reshape(m.n, -1)
    params[-1, :10] *= -1.0
    P = pack(m, params=params.reshape(-1))
    rng = np.random.default_rng(0)
    q, _, tau = random_state(m, rng, (3 * LANES,))
    qd = np.zeros_like(q)
    tau *= 20.0
    bad_ref, _, status_ref = _drivers_equal_statewise(m, P, q, qd, tau)
    assert 0 < bad_ref < 3 * LANES and set(status_ref[status_ref != 0]) == {kernels.STATUS_NOT_PD}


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
        np.testing.assert_array_equal(out_s[lo:hi], ref)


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
    bad_ref, _, status_ref = _drivers_equal_statewise(m, P, q, qd, tau)
    assert 0 < bad_ref < 3 * LANES and set(status_ref[status_ref != 0]) == {kernels.STATUS_NOT_PD}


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


# ------------------------------------------------------------------ the simulation in lanes


def _simulator(m, N, control, substeps=3, **kwargs):
    from armgym.dynamics.simulator import Simulator

    kp = kd = None
    if control != "torque":
        kp, kd = 50.0 * np.ones(m.n), 5.0 * np.ones(m.n)
    return Simulator(m, N, sim_dt=2e-3, substeps=substeps, control=control, kp=kp, kd=kd, **kwargs)


def _simulate(driver, sim, u, h=None):
    status = np.full(sim.num_envs, -1, dtype=np.int64)
    bad = driver(0, sim.num_envs, sim.n, *sim._step_args(u, h), status)
    return bad, sim.q.copy(), sim.qd.copy(), status, sim.wrench.copy()


def _simulated_thrice(m, control, N, steps, seed, **kwargs):
    """Three simulators from one start stepped under the same commands by the statewise serial
    driver and by SIMULATE's two: each driver's results, step by step."""
    rng = np.random.default_rng(seed)
    sims = [_simulator(m, N, control, **kwargs) for _ in range(3)]
    q0, qd0, _ = random_state(m, rng, (N,))
    for sim in sims:
        sim.q[:], sim.qd[:] = q0, qd0
        sim.wrench[:] = 9.0  # each state that steps writes zeros (no plane)
    runs = [[], [], []]
    for t in range(steps):
        u = rng.uniform(-1.5, 1.5, (N, m.n)) * (m.torque_limits if control == "torque" else 1.0)
        if t == 2:
            u[LANES + 3, 0] = np.nan  # a bad input: its block goes state by state
        if t == 6:
            u[3 * LANES + 2] *= 1e6  # a failure mid-block
        for sim, driver, run in zip(
            sims, (drivers.SIMULATE_STATEWISE.serial, *kernels.SIMULATE), runs, strict=True
        ):
            if t == 4:
                sim.qd[2 * LANES + 1] = 0.0  # every joint at rest: stick-slip where there is friction
            run.append(_simulate(driver, sim, u.copy()))
    return runs


@pytest.mark.parametrize("control", ["torque", "position"])
@pytest.mark.parametrize("m", _models(), ids=lambda m: f"{m.name}-{m.convention}-{m.n}")
def test_the_simulation_in_lanes_equals_it_state_by_state(m, control):
    """Every library robot and random arms (prismatic joints, rotors, Coulomb friction that sticks
    and reverses), torque and PD control, 5 blocks and a tail, 12 steps of 3 substeps under
    random commands up to 1.5x the torque limits, with a bad command in one step, a state put at
    rest in another and a command a million times too large in a third: SIMULATE (one thread and
    threads) gives every step's positions, velocities, statuses, failure count and wrench rows as
    the statewise driver does, bit for bit."""
    N = 5 * LANES + 7
    ref, serial, parallel = _simulated_thrice(m, control, N, 12, seed=m.n, qd_bound=200.0 * np.ones(m.n))
    for t, (a, b, c) in enumerate(zip(ref, serial, parallel, strict=True)):
        for x, y, z in zip(a, b, c, strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"step {t}")
            np.testing.assert_array_equal(x, z, err_msg=f"step {t}")
    statuses = np.array([r[3] for r in ref])
    assert (statuses == kernels.STATUS_OK).mean() > 0.9  # most states stepped
    assert set(statuses[2][LANES : 2 * LANES]) == {kernels.STATUS_OK, kernels.STATUS_BAD_INPUT + 2}
    if np.any(m.coulomb > 0):  # reversals stopped joints, which then start steps at rest: the lanes'
        # stick-slip and stop impulse had work in the steps compared above
        at_rest = [((r[2] == 0) & (m.coulomb > 0)).any(axis=1) for r in ref]
        assert sum(a.sum() for a in at_rest[5:]) > 0


@pytest.mark.parametrize("m", _models(), ids=lambda m: f"{m.name}-{m.convention}-{m.n}")
def test_an_env_step_observes_as_the_statewise_step_then_observe(m):
    """STEP_OBSERVE, one thread and threads, against the statewise simulation driver and then
    OBSERVE state by state: every library robot and random arms, 5 blocks and a tail over 6
    steps, with a bad command in one block, a state at rest in another and a command of 1e300 in
    a third (beyond the velocity bound: the state fails and keeps its state).
    The lanes' blocks are observed in the lanes (``simulation.observe_block``); positions,
    velocities, statuses, failure counts, tool poses and joint features equal bit for bit."""
    N = 5 * LANES + 7
    rng = np.random.default_rng(m.n + 3)
    q0, qd0, _ = random_state(m, rng, (N,))
    ref, *sims = (_simulator(m, N, "torque", qd_bound=200.0 * np.ones(m.n)) for _ in range(3))
    for sim in (ref, *sims):
        sim.q[:], sim.qd[:] = q0, qd0
    scale = rng.uniform(0.1, 2.0, m.n)
    failed = 0
    for t in range(6):
        u = rng.uniform(-1.5, 1.5, (N, m.n)) * m.torque_limits
        if t == 1:
            u[LANES + 3, 0] = np.nan
        if t == 2:
            for sim in (ref, *sims):
                sim.qd[2 * LANES + 1] = 0.0
        if t == 3:
            u[3 * LANES + 2] = 1e300
        status_ref = np.full(N, -1, dtype=np.int64)
        bad_ref = drivers.SIMULATE_STATEWISE.serial(0, N, m.n, *ref._step_args(u, None), status_ref)
        tools_ref, features_ref, s = ref._observation(scale)
        drivers.OBSERVE.serial(0, N, m.n, ref._P, ref.q, ref.qd, ref._revolute, s, tools_ref, features_ref)
        failed += bad_ref
        for sim, driver in zip(sims, kernels.STEP_OBSERVE, strict=True):
            tools, features, s = sim._observation(scale)
            status = np.full(N, -1, dtype=np.int64)
            bad = driver(0, N, m.n, *sim._step_args(u, None), sim._revolute, s, tools, features, status)
            assert bad == bad_ref, f"step {t}"
            for a, b in ((status, status_ref), (sim.q, ref.q), (sim.qd, ref.qd)):
                np.testing.assert_array_equal(a, b, err_msg=f"step {t}")
            np.testing.assert_array_equal(tools, tools_ref, err_msg=f"step {t}")
            np.testing.assert_array_equal(features, features_ref, err_msg=f"step {t}")
    assert failed == 2  # the bad command and the one beyond the bound


def test_a_step_whose_velocity_passes_its_bound_within_the_step_fails():
    """The 2-joint random arm, one state under a command 10^6 times its torque limits (the
    scenario of an earlier version of the test above): within the step its velocities reversed
    under the centrifugal terms and the Coulomb impulse stopped them, so the step ended at rest
    with q 11,000 rad away, and the bound checked at the end alone passed it. Now a velocity is
    held to its bound after every substep: each state that steps moves a joint by at most
    substeps * dt * qd_bound, and that state fails (EXPLODED) and keeps its state, on the
    statewise driver and in the lanes, bit for bit alike."""
    m = next(x for x in _models() if x.name == "random_arm" and x.n == 2)
    N, bound, big = 5 * LANES + 7, 200.0, 3 * LANES + 2
    rng = np.random.default_rng(m.n + 3)
    q0, qd0, _ = random_state(m, rng, (N,))
    rng.uniform(0.1, 2.0, m.n)  # a draw of that scenario, kept so that its commands follow
    sims = [_simulator(m, N, "torque", qd_bound=bound * np.ones(m.n)) for _ in range(3)]
    for sim in sims:
        sim.q[:], sim.qd[:] = q0, qd0
    for t in range(4):
        u = rng.uniform(-1.5, 1.5, (N, m.n)) * m.torque_limits
        if t == 1:
            u[LANES + 3, 0] = np.nan
        if t == 2:
            for sim in sims:
                sim.qd[2 * LANES + 1] = 0.0
        if t == 3:
            u[big] *= 1e6
        runs = []
        for sim, driver in zip(sims, (drivers.SIMULATE_STATEWISE.serial, *kernels.SIMULATE), strict=True):
            before = sim.q.copy()
            bad, q, qd, status, _ = _simulate(driver, sim, u.copy())
            moved = np.abs(q - before)[status == kernels.STATUS_OK]
            assert np.all(moved <= 3 * 2e-3 * bound * (1.0 + 1e-12)), f"step {t}"
            runs.append((bad, q, qd, status))
        for run in runs[1:]:
            for a, b in zip(runs[0], run, strict=True):
                np.testing.assert_array_equal(a, b, err_msg=f"step {t}")
    assert status[big] == kernels.STATUS_EXPLODED
    np.testing.assert_array_equal(q[big], before[big])


def test_which_blocks_take_the_lanes():
    """A block of finite inputs takes the lanes, Coulomb joints at rest included (their lanes
    take the per-state stick-slip on the lanes' B); a command that is not finite sends its block
    state by state."""
    from armgym.dynamics.kernels.simulation import block_in_lanes

    m = load_robot("puma560")
    rng = np.random.default_rng(4)
    q, qd, u = random_state(m, rng, (2 * LANES,))
    assert block_in_lanes(0, q, qd, u) and block_in_lanes(LANES, q, qd, u)
    qd[LANES + 5, 2] = 0.0  # the PUMA's elbow has Coulomb friction
    assert m.coulomb[2] > 0 and block_in_lanes(LANES, q, qd, u)
    u[3, 1] = np.inf
    assert not block_in_lanes(0, q, qd, u)


@pytest.mark.parametrize("setting", ["wrench", "contact", "rk4", "per_env_models"])
def test_batches_the_lanes_do_not_take_equal_the_statewise_driver(setting):
    """A wrench, a contact plane (one state's), RK4 or one model per state: SIMULATE gives what
    the statewise driver does (its lanes hand every state to it), and so does Simulator.step,
    which runs the statewise drivers for such a batch."""
    m = load_robot("two_link_planar")
    N = 3 * LANES
    kwargs = {"integrator": "rk4"} if setting == "rk4" else {}
    if setting == "per_env_models":
        kwargs["per_env_models"] = True
    rng = np.random.default_rng(6)
    q0, qd0, _ = random_state(m, rng, (N,))
    u = rng.uniform(-1, 1, (N, m.n)) * m.torque_limits
    h = rng.normal(size=(N, 6)) if setting == "wrench" else None

    def public(sim):  # Simulator.step, which picks the drivers (kernels.simulate_drivers)
        sim.step(u, h)
        return sim.status.copy()

    results = []
    for driver in (drivers.SIMULATE_STATEWISE.serial, *kernels.SIMULATE, public):
        sim = _simulator(m, N, "torque", **kwargs)
        sim.q[:], sim.qd[:] = q0, qd0
        if setting == "contact":
            tool = sim.tool_poses()[LANES + 1, :3, 3]  # the plane 1 cm into the tool: pressed at once
            sim.set_surface(LANES + 1, [0.0, 1.0, 0.0], tool + [0.0, 0.01, 0.0], 1e4, 50.0, 0.3)
        if driver is public:
            results.append([(public(sim), sim.q.copy(), sim.qd.copy(), sim.wrench.copy()) for _ in range(3)])
            results[-1] = [(int((st != 0).sum()), q, qd, st, w) for st, q, qd, w in results[-1]]
        else:
            results.append([_simulate(driver, sim, u, h) for _ in range(3)])
    picked = kernels.simulate_drivers(h is not None, sim._method, sim.per_env_models, sim._contact)
    assert picked is kernels.SIMULATE_STATEWISE
    assert kernels.simulate_drivers(False, 0, False, False) is kernels.SIMULATE
    for run in results[1:]:
        for a, b in zip(results[0], run, strict=True):
            for x, y in zip(a, b, strict=True):
                np.testing.assert_array_equal(x, y)
