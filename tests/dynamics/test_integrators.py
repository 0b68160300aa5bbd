"""Integrators: order of the energy error, dissipation, Coulomb stick-slip, fault detection."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import forward_dynamics, load_robot, step, total_energy
from armgym.dynamics.kernels import STATUS_NONFINITE
from tests.conftest import ROBOTS, random_arm, random_q
from tests.dynamics.test_dynamics import pendulum


def energy_error(model, q0, qd0, dt, T, method):
    steps = round(T / dt)
    q, qd = q0, qd0
    E0 = total_energy(model, q0, qd0)
    worst = 0.0
    chunk = 50
    for _ in range(steps // chunk):
        q, qd, ok, _ = step(model, q, qd, np.zeros(model.n), dt, substeps=chunk, method=method)
        assert ok
        worst = max(worst, abs(float(total_energy(model, q, qd) - E0)))
    return worst


@pytest.mark.parametrize("method,order", [("semi_implicit_euler", 1), ("rk4", 4)])
def test_energy_error_shrinks_at_the_integrator_order(method, order):
    m = load_robot("two_link_planar").without_friction()
    q0, qd0 = np.array([0.3, 0.8]), np.array([0.0, 0.5])
    dt = 2e-3 if method == "semi_implicit_euler" else 1e-2
    e1 = energy_error(m, q0, qd0, dt, 1.0, method)
    e2 = energy_error(m, q0, qd0, dt / 2, 1.0, method)
    E_scale = abs(float(total_energy(m, q0, qd0)))
    assert e1 < 1e-2 * E_scale  # bounded
    ratio = e1 / e2
    assert 2**order * 0.7 < ratio < 2**order * 1.4, ratio


def test_semi_implicit_euler_energy_error_stays_bounded():
    """Over a 40x longer run the error grows far less than 40x: no linear secular drift.

    (Semi-implicit Euler in (q, qd) is not exactly symplectic when B depends on q, so the bound
    is on growth, measured here: about 5x from 1 s to 40 s on this arm.)
    """
    m = load_robot("two_link_planar").without_friction()
    q0, qd0 = np.array([0.3, 0.8]), np.array([0.0, 0.5])
    short = energy_error(m, q0, qd0, 2e-3, 1.0, "semi_implicit_euler")
    long = energy_error(m, q0, qd0, 2e-3, 40.0, "semi_implicit_euler")
    assert long < 10 * short


@pytest.mark.parametrize("name", ["puma560", "three_link_planar", "panda"])
def test_friction_never_adds_energy(name):
    m = load_robot(name)
    rng = np.random.default_rng(3)
    q, qd = random_q(m, rng), rng.normal(size=m.n)
    E = [float(total_energy(m, q, qd))]
    for _ in range(200):
        q, qd, ok, _ = step(m, q, qd, np.zeros(m.n), 1e-3, substeps=5, method="rk4")
        assert ok
        E.append(float(total_energy(m, q, qd)))
    rises = np.diff(E)
    assert rises.max() <= 1e-9 * (max(E) - min(E) + 1.0)
    assert E[-1] < E[0]


def test_coulomb_stick_holds_below_breakaway():
    """Horizontal pendulum, gravity torque m g l below F_s: it stays exactly at rest."""
    mass, ell = 2.0, 0.7
    held = mass * 9.81 * ell
    m = pendulum(mass=mass, ell=ell, viscous=0.1, coulomb=held * 1.2)
    q, qd = np.array([np.pi / 2]), np.array([0.0])
    np.testing.assert_array_equal(forward_dynamics(m, q, qd, [0.0]), [0.0])
    res = step(m, q, qd, np.array([0.1 * held]), 1e-3, substeps=1000)
    assert res.ok
    np.testing.assert_array_equal(res.q, q)
    np.testing.assert_array_equal(res.qd, [0.0])


def test_coulomb_breakaway_above_level():
    mass, ell, I_c, Im, kr = 2.0, 0.7, 0.3, 1e-4, 50.0
    held = mass * 9.81 * ell
    Fs = held * 1.2
    m = pendulum(I_c=I_c, mass=mass, ell=ell, Im=Im, kr=kr, viscous=0.0, coulomb=Fs)
    q, qd = np.array([np.pi / 2]), np.array([0.0])
    tau = -0.5 * held  # gravity pulls towards q = 0 with m g l; total 1.5 m g l > F_s
    I = I_c + mass * ell**2 + Im * kr**2
    expected = (tau - held + Fs) / I  # friction opposes the (negative) tendency
    np.testing.assert_allclose(forward_dynamics(m, q, qd, [tau]), [expected], rtol=1e-12)
    res = step(m, q, qd, np.array([tau]), 1e-3, substeps=10)
    assert res.qd[0] < 0 and res.q[0] < q[0]


def test_coulomb_no_chatter_when_stopping():
    """A sliding joint that friction brings to rest stops at exactly 0 and stays there."""
    m = pendulum(viscous=0.0, coulomb=5.0).replace(gravity=np.zeros(3))
    q, qd = np.array([0.0]), np.array([0.3])
    res = step(m, q, qd, np.array([0.0]), 1e-3, substeps=2000)
    assert res.qd[0] == 0.0
    q_stop = res.q.copy()
    res = step(m, res.q, res.qd, np.array([0.0]), 1e-3, substeps=500)
    np.testing.assert_array_equal(res.q, q_stop)
    assert res.qd[0] == 0.0


def test_stick_slip_in_a_chain(rng):
    """Two joints: a held joint stays at rest while the other moves, to within the static test."""
    m = load_robot("puma560")
    q = random_q(m, rng)
    qd = np.zeros(6)
    qd[0] = 0.5
    qdd = forward_dynamics(m, q, qd, np.zeros(6))
    from armgym.dynamics import inertia_matrix, inverse_dynamics

    # every joint at rest with |needed static friction| <= F_s has zero acceleration
    need = inverse_dynamics(m, q, qd, qdd) - 0.0
    stuck = (qdd == 0.0) & (qd == 0.0)
    assert stuck.any()
    assert np.all(np.abs(need[stuck]) <= m.coulomb[stuck] + 1e-9)
    moving = ~stuck
    B = inertia_matrix(m, q)
    assert np.isfinite(B).all() and moving[0]


def _rest_cases(rng):
    """(model, q, qd, tau): states of every library robot with Coulomb friction and of random arms,
    a random set of joints at rest in each (every one in some), under g(q) plus torques of 0.3,
    1 and 3 times the Coulomb levels (some held joints hold, some break away)."""
    from armgym.dynamics import gravity_torque

    models = [load_robot(r) for r in ROBOTS] + [random_arm(np.random.default_rng(s)) for s in range(8)]
    for m in models:
        if not (m.coulomb > 0).any():
            continue
        N = 60
        q = random_q(m, rng, (N,))
        qd = rng.normal(size=(N, m.n)) * 0.5
        qd[rng.random((N, m.n)) < 0.5] = 0.0
        qd[::10] = 0.0
        scale = np.repeat([0.3, 1.0, 3.0], N // 3)[:, None]
        tau = gravity_torque(m, q) + scale * m.coulomb * rng.uniform(-1.0, 1.0, (N, m.n))
        yield m, q, qd, tau


def test_joints_at_rest_hold_within_their_static_friction_or_break_away_against_it(rng):
    """The stick-slip conditions, checked with the inverse dynamics (Newton-Euler, not the
    forward solve): the friction torque f = tau - ID(q, qd, qdd) (ID takes F_s sgn(qd) of the
    sliding joints) is 0 at a sliding joint; a joint at rest with qdd exactly 0 is held, |f| <=
    F_s; one at rest that accelerates broke away, f = F_s sgn(qdd): friction against its motion,
    in states with one joint at rest and with several (where the kernels' breakaways one at a
    time can end with a joint accelerating the way its friction pushes, and the exact solve
    takes over)."""
    from armgym.dynamics import inverse_dynamics

    held = broke = held_together = broke_together = 0
    for m, q, qd, tau in _rest_cases(rng):
        qdd = forward_dynamics(m, q, qd, tau)
        f = tau - inverse_dynamics(m, q, qd, qdd)
        tol = 1e-9 * (1.0 + np.abs(tau).max())
        fs = m.coulomb * np.ones_like(f)
        rest = (qd == 0.0) & (m.coulomb > 0)
        np.testing.assert_allclose(f[~rest], 0.0, atol=tol)
        hold = rest & (qdd == 0.0)
        assert np.all(np.abs(f[hold]) <= fs[hold] + tol)
        go = rest & (qdd != 0.0)
        np.testing.assert_allclose(f[go], (fs * np.sign(qdd))[go], rtol=1e-9, atol=tol)
        held, broke = held + hold.sum(), broke + go.sum()
        held_together += (hold.sum(1) > 1).sum()
        broke_together += (go.sum(1) > 1).sum()
    assert held > 100 and broke > 100 and held_together > 20 and broke_together > 20


def _greedy_reduced_stick_slip(m, q, qd, tau):
    """The stick-slip of Siciliano et al. (sec. 7.6) as the kernels once solved it, in numpy:
    the joints at rest held, each round a solve of the sliding joints' block of the public B(q),
    and the held joint whose holding torque exceeds F_s the most (the first of equals) breaking
    away with its friction against that torque. Returns qdd (n,) and the joints still held."""
    from armgym.dynamics import inertia_matrix, inverse_dynamics

    B = inertia_matrix(m, q)
    rhs = tau - inverse_dynamics(m, q, qd, np.zeros(m.n))  # ID takes F_s sgn(qd): 0 at rest
    held = (qd == 0.0) & (m.coulomb > 0)
    while True:
        free = ~held
        qdd = np.zeros(m.n)
        qdd[free] = np.linalg.solve(B[np.ix_(free, free)], rhs[free])
        need = rhs - B @ qdd
        ratio = np.where(held, np.abs(need) / np.where(held, m.coulomb, 1.0), 0.0)
        j = int(np.argmax(ratio))
        if not ratio[j] > 1.0:
            return qdd, held
        rhs[j] -= np.sign(need[j]) * m.coulomb[j]
        held[j] = False


def _every_stick_slip(m, q, qd, tau):
    """Every (qdd (n,), held (n,) bool) that meets the stick-slip conditions, found by trying each
    of the 3^k ways the k joints at rest can go (held, or broken away with friction -F_s or +F_s)
    on the public B(q) and ID: held joints' qdd 0 with |friction| <= F_s, broken ones accelerating
    against their friction. B positive definite makes the answer unique (up to ties at a bound,
    which give the same qdd)."""
    import itertools

    from armgym.dynamics import inertia_matrix, inverse_dynamics

    B = inertia_matrix(m, q)
    rhs = tau - inverse_dynamics(m, q, qd, np.zeros(m.n))
    rest = np.flatnonzero((qd == 0.0) & (m.coulomb > 0))
    tol = 1e-10 * (1.0 + np.abs(rhs).max())
    found = []
    for ways in itertools.product((0, -1, 1), repeat=len(rest)):
        ways = np.array(ways, dtype=int)
        held = np.zeros(m.n, dtype=bool)
        held[rest[ways == 0]] = True
        f = np.zeros(m.n)
        f[rest] = ways * m.coulomb[rest]  # the friction of the broken-away joints
        free = ~held
        qdd = np.zeros(m.n)
        qdd[free] = np.linalg.solve(B[np.ix_(free, free)], (rhs + f)[free])
        hold = B @ qdd - rhs  # the holding torque at the held joints
        if np.all(np.abs(hold[held]) <= m.coulomb[held] + tol) and np.all(
            qdd[rest] * ways <= tol  # -F_s: qdd >= 0; +F_s: qdd <= 0
        ):
            found.append((qdd, held))
    return found


def test_the_stick_slip_meets_the_conditions_the_one_way_every_joint_at_rest_can_go(rng):
    """The kernels' stick-slip (``forward.stick_slip_solve``, and ``forward.stick_slip_exact``
    where its rounds end inconsistent) gives the one solution of the stick-slip conditions that
    trying every way of the joints at rest finds (:func:`_every_stick_slip`, numpy on the public
    B and ID): the same joints held, the same accelerations to 1e-9, on every library robot with
    Coulomb friction and random arms with up to every joint at rest. The textbook's greedy rounds
    (:func:`_greedy_reduced_stick_slip`) give it too, except in states where a joint they freed
    early accelerates the way its friction pushes: those states are in the cases."""
    held_after = broke = multi = greedy_wrong = 0
    for m, q, qd, tau in _rest_cases(rng):
        qdd = forward_dynamics(m, q, qd, tau)
        for i in range(len(q)):
            found = _every_stick_slip(m, q[i], qd[i], tau[i])
            assert found, "no way of the joints at rest meets the conditions"
            ref, held = found[0]
            for other, _ in found[1:]:  # ties at a bound: the same accelerations
                np.testing.assert_allclose(other, ref, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(ref).max()))
            rest = (qd[i] == 0.0) & (m.coulomb > 0)
            np.testing.assert_array_equal(qdd[i][rest] == 0.0, held[rest])
            np.testing.assert_allclose(qdd[i], ref, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(ref).max()))
            greedy, _ = _greedy_reduced_stick_slip(m, q[i], qd[i], tau[i])
            greedy_wrong += not np.allclose(greedy, ref, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(ref).max()))
            held_after += held.sum()
            broke += (rest & ~held).sum()
            multi += (rest & ~held).sum() > 1
    assert held_after > 100 and broke > 100 and multi > 20 and greedy_wrong >= 5


@pytest.mark.parametrize("held", [False, True])
def test_a_reversing_coulomb_joint_is_stopped_by_the_impulse_of_the_inertia_at_its_state(held, rng):
    """A Euler step in which the PUMA's elbow would reverse ends with the impulse
    qd+ = qd' - B^-1 E (E^T B^-1 E)^-1 E^T qd' (qd' = qd + dt qdd, E the reversed joints, B = B(q)),
    computed here from the public inertia matrix and forward dynamics. ``held``: the wrist roll
    is at rest and stays held, so forward dynamics ended on a reduced solve (the kernel reuses its
    factors of B only when it held no joint)."""
    from armgym.dynamics import inertia_matrix

    m = load_robot("puma560")
    dt = 0.005
    for _ in range(5):
        q = random_q(m, rng)
        qd = rng.choice([-1.0, 1.0], 6) * rng.uniform(0.5, 1.0, 6)
        tau = np.zeros(6)
        qd[2], tau[2] = 0.01, -m.torque_limits[2]  # the elbow turns back within the step
        if held:
            qd[5] = 0.0
        qdd = forward_dynamics(m, q, qd, tau)
        if held:
            assert qdd[5] == 0.0
        slid = qd + dt * qdd
        E = np.flatnonzero((m.coulomb > 0) & (slid * qd < 0))
        assert 2 in E
        X = np.linalg.solve(inertia_matrix(m, q), np.eye(6)[:, E])
        expected = slid - X @ np.linalg.solve(X[E], slid[E])
        res = step(m, q, qd, tau, dt)
        assert res.ok
        np.testing.assert_allclose(res.qd, expected, rtol=1e-10, atol=1e-12)
        assert np.all(res.qd[E] == 0.0)
        np.testing.assert_allclose(res.q, q + dt * res.qd, rtol=0, atol=1e-15)


def test_non_finite_state_is_detected_per_element():
    m = load_robot("two_link_planar")
    q = np.zeros((3, 2))
    qd = np.zeros((3, 2))
    tau = np.zeros((3, 2))
    tau[1] = 1e300  # overflows within a step
    res = step(m, q, qd, tau, 0.01, substeps=20)
    assert res.ok.tolist() == [True, False, True]
    assert res.status[1] == STATUS_NONFINITE
    assert np.isfinite(res.q[[0, 2]]).all()


def test_integrator_batch_equals_single(robot, rng):
    q = random_q(robot, rng, (70,))  # above the parallel threshold
    qd = rng.normal(size=q.shape)
    tau = rng.normal(size=q.shape)
    for method in ("semi_implicit_euler", "rk4"):
        res = step(robot, q, qd, tau, 1e-3, substeps=3, method=method)
        for i in (0, 33, 69):
            one = step(robot, q[i], qd[i], tau[i], 1e-3, substeps=3, method=method)
            np.testing.assert_array_equal(one.q, res.q[i])
            np.testing.assert_array_equal(one.qd, res.qd[i])


def test_step_argument_errors():
    m = load_robot("two_link_planar")
    z = np.zeros(2)
    with pytest.raises(ValueError, match="dt must be"):
        step(m, z, z, z, -0.1)
    with pytest.raises(ValueError, match="substeps"):
        step(m, z, z, z, 0.1, substeps=0)
    with pytest.raises(ValueError, match="method"):
        step(m, z, z, z, 0.1, method="euler")
