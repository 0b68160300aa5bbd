"""The Lagrangian model: textbook closed forms, structural identities, two algorithms agreeing."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import (
    DynamicsError,
    RobotModel,
    contact_torque,
    coriolis_matrix,
    dynamic_parameters,
    forward_dynamics,
    friction_torque,
    gravity_torque,
    identify_parameters,
    inertia_matrix,
    inverse_dynamics,
    kinetic_energy,
    load_robot,
    potential_energy,
    regressor,
)
from armgym.dynamics.equations_of_motion import coriolis_torque
from armgym.dynamics.robot import Link
from tests.conftest import random_q, random_state

EPS = 1e-6


def test_two_link_planar_closed_forms(rng):
    """Sec. 7.3.2, with the textbook's parameters and its rotor terms (k_r2 I_m2 in b12)."""
    m = load_robot("two_link_planar")
    a1, l1, l2 = 1.0, 0.5, 0.5
    ml1 = ml2 = 50.0
    Il1 = Il2 = 10.0
    kr1 = kr2 = 100.0
    mm2, Im1, Im2 = 5.0, 0.01, 0.01
    g = 9.81
    for _ in range(10):
        q, qd, _ = random_state(m, rng)
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        b11 = (
            Il1
            + ml1 * l1**2
            + kr1**2 * Im1
            + Il2
            + ml2 * (a1**2 + l2**2 + 2 * a1 * l2 * c2)
            + Im2
            + mm2 * a1**2
        )
        b12 = Il2 + ml2 * (l2**2 + a1 * l2 * c2) + kr2 * Im2
        b22 = Il2 + ml2 * l2**2 + kr2**2 * Im2
        h = -ml2 * a1 * l2 * s2
        C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
        gv = np.array(
            [
                (ml1 * l1 + mm2 * a1 + ml2 * a1) * g * np.cos(q[0]) + ml2 * l2 * g * np.cos(q.sum()),
                ml2 * l2 * g * np.cos(q.sum()),
            ]
        )
        B = np.array([[b11, b12], [b12, b22]])
        for method in ("crba", "lagrangian"):
            np.testing.assert_allclose(inertia_matrix(m, q, method=method), B, rtol=1e-13)
        np.testing.assert_allclose(coriolis_matrix(m, q, qd), C, atol=1e-11)
        np.testing.assert_allclose(gravity_torque(m, q), gv, rtol=1e-12, atol=1e-10)


def pendulum(I_c=0.3, mass=2.0, ell=0.7, Im=1e-4, kr=50.0, viscous=0.4, coulomb=0.0) -> RobotModel:
    """One revolute joint, point-like link at distance ell, hanging down along x0 at q = 0."""
    link = Link(
        joint="revolute",
        a=ell,
        alpha=0.0,
        d=0.0,
        theta=0.0,
        mass=mass,
        com=np.zeros(3),
        inertia=np.diag([0.0, I_c, I_c]),
        motor_inertia=Im,
        gear_ratio=kr,
        viscous=viscous,
        coulomb=coulomb,
        position_limits=np.array([-np.pi, np.pi]),
        velocity_limit=10.0,
        torque_limit=100.0,
    )
    return RobotModel(name="pendulum", links=(link,), gravity=np.array([9.81, 0.0, 0.0]))


def test_pendulum_with_motor(rng):
    """(I + I_m k_r^2) thdd + F thd + m g l sin th = tau, I about the joint axis."""
    I_c, mass, ell, Im, kr, F = 0.3, 2.0, 0.7, 1e-4, 50.0, 0.4
    m = pendulum(I_c, mass, ell, Im, kr, F)
    q, qd, qdd = rng.normal(size=(3, 20, 1))
    tau = (I_c + mass * ell**2 + Im * kr**2) * qdd + F * qd + mass * 9.81 * ell * np.sin(q)
    np.testing.assert_allclose(inverse_dynamics(m, q, qd, qdd), tau, rtol=1e-12)
    np.testing.assert_allclose(inverse_dynamics(m, q, qd, qdd, method="lagrangian"), tau, rtol=1e-12)
    np.testing.assert_allclose(forward_dynamics(m, q, qd, tau), qdd, rtol=1e-10, atol=1e-12)


def test_inertia_matrix_symmetric_positive_definite(robot, rng):
    B = inertia_matrix(robot, random_q(robot, rng, (30,)))
    np.testing.assert_allclose(B, np.swapaxes(B, -1, -2), atol=1e-14)
    assert np.all(np.linalg.eigvalsh(B) > 0)


def test_skew_symmetry_and_Bdot_equals_C_plus_CT(robot, rng):
    for _ in range(5):
        q, qd, _ = random_state(robot, rng)
        Bdot = (inertia_matrix(robot, q + EPS * qd) - inertia_matrix(robot, q - EPS * qd)) / (2 * EPS)
        C = coriolis_matrix(robot, q, qd)
        N = Bdot - 2 * C
        scale = max(1.0, np.abs(Bdot).max())
        np.testing.assert_allclose(N + N.T, 0, atol=1e-7 * scale)
        np.testing.assert_allclose(Bdot, C + C.T, atol=1e-7 * scale)
        x = rng.normal(size=robot.n)
        assert abs(x @ N @ x) < 1e-7 * scale * (x @ x)


def test_newton_euler_equals_lagrangian(robot, rng):
    q, qd, qdd = random_state(robot, rng, (20,))
    h = rng.normal(size=(20, 6))
    ne = inverse_dynamics(robot, q, qd, qdd, h)
    la = inverse_dynamics(robot, q, qd, qdd, h, method="lagrangian")
    np.testing.assert_allclose(ne, la, rtol=1e-10, atol=1e-10 * np.abs(la).max())
    # and the pieces: B qdd + C qd + F + g + J^T h
    parts = (
        np.einsum("...ij,...j->...i", inertia_matrix(robot, q), qdd)
        + np.einsum("...ij,...j->...i", coriolis_matrix(robot, q, qd), qd)
        + friction_torque(robot, qd)
        + gravity_torque(robot, q)
        + contact_torque(robot, q, h)
    )
    np.testing.assert_allclose(ne, parts, rtol=1e-10, atol=1e-10 * np.abs(la).max())
    np.testing.assert_allclose(
        coriolis_torque(robot, q, qd),
        np.einsum("...ij,...j->...i", coriolis_matrix(robot, q, qd), qd),
        atol=1e-10 * np.abs(la).max(),
    )


def test_forward_inverts_inverse(robot, rng):
    q, qd, qdd = random_state(robot, rng, (20,))
    h = rng.normal(size=(20, 6))
    tau = inverse_dynamics(robot, q, qd, qdd, h)
    np.testing.assert_allclose(forward_dynamics(robot, q, qd, tau, h), qdd, rtol=1e-8, atol=1e-8)


def test_regressor_linearity(robot, rng):
    q, qd, qdd = random_state(robot, rng, (10,))
    Y = regressor(robot, q, qd, qdd)
    tau = inverse_dynamics(robot, q, qd, qdd, method="lagrangian")
    np.testing.assert_allclose(Y @ dynamic_parameters(robot), tau, rtol=1e-10, atol=1e-10 * np.abs(tau).max())


def test_gravity_is_gradient_of_potential(robot, rng):
    q = random_q(robot, rng)
    g_fd = np.array(
        [
            (potential_energy(robot, q + e) - potential_energy(robot, q - e)) / (2 * EPS)
            for e in EPS * np.eye(robot.n)
        ]
    )
    np.testing.assert_allclose(gravity_torque(robot, q), g_fd, atol=1e-6)


def test_kinetic_energy_from_velocities_equals_half_qd_B_qd(robot, rng):
    q, qd, _ = random_state(robot, rng, (10,))
    T = kinetic_energy(robot, q, qd)
    np.testing.assert_allclose(
        T, 0.5 * np.einsum("...i,...ij,...j->...", qd, inertia_matrix(robot, q), qd), rtol=1e-12
    )


def test_power_balance(robot, rng):
    """dE/dt = qd^T (tau - friction - J^T h) along the motion forward dynamics gives."""
    q, qd, _ = random_state(robot, rng)
    tau, h = rng.normal(size=robot.n) * 5, rng.normal(size=6)
    qdd = forward_dynamics(robot, q, qd, tau, h)
    E = lambda q_, qd_: kinetic_energy(robot, q_, qd_) + potential_energy(robot, q_)  # noqa: E731
    dE = (E(q + EPS * qd, qd + EPS * qdd) - E(q - EPS * qd, qd - EPS * qdd)) / (2 * EPS)
    power = qd @ (tau - friction_torque(robot, qd) - contact_torque(robot, q, h))
    assert abs(dE - power) < 1e-5 * max(1.0, abs(power))


def test_identification_recovers_identifiable_parameters():
    m = load_robot("puma560")
    rng = np.random.default_rng(7)
    q, qd, qdd = random_state(m, rng, (400,))
    qd[::7, 3] = 0.0  # some samples at rest: sgn(0) = 0 in the regressor
    tau = inverse_dynamics(m, q, qd, qdd)
    noise = 1e-3
    ident = identify_parameters(m, q, qd, qdd, tau + noise * rng.normal(size=tau.shape))
    pi = dynamic_parameters(m)
    assert ident.rank < pi.size  # some parameters are not identifiable (e.g. link 1's mass)
    assert ident.residual_rms < 2 * noise
    err = ident.project(pi) - ident.pi
    assert np.linalg.norm(err) < 0.05 * np.linalg.norm(ident.project(pi))
    Y = regressor(m, q, qd, qdd).reshape(-1, pi.size)
    np.testing.assert_allclose(Y @ ident.pi, tau.reshape(-1), atol=10 * noise)


def test_not_positive_definite_is_reported():
    link = Link(
        joint="revolute",
        a=0.0,
        alpha=0.0,
        d=0.0,
        theta=0.0,
        mass=1.0,
        com=np.zeros(3),
        inertia=np.zeros((3, 3)),
    )
    m = RobotModel(name="massless_axis", links=(link,))
    with pytest.raises(DynamicsError, match="not positive definite"):
        forward_dynamics(m, [0.0], [0.0], [1.0])


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_batch_contract(robot, rng, batch):
    q, qd, qdd = random_state(robot, rng, batch)
    n = robot.n
    cases = [
        (inertia_matrix, (q,), (n, n)),
        (coriolis_matrix, (q, qd), (n, n)),
        (gravity_torque, (q,), (n,)),
        (inverse_dynamics, (q, qd, qdd), (n,)),
        (forward_dynamics, (q, qd, qdd), (n,)),
        (kinetic_energy, (q, qd), ()),
        (potential_energy, (q,), ()),
        (regressor, (q, qd, qdd), (n, 13 * n)),
    ]
    for fn, args, shape in cases:
        out = fn(robot, *args)
        assert out.shape == batch + shape, fn.__name__
        flat = [a.reshape(-1, n) for a in args]
        outs = out.reshape((-1,) + shape)
        for i in range(flat[0].shape[0]):
            np.testing.assert_allclose(fn(robot, *(a[i] for a in flat)), outs[i], rtol=1e-13, atol=1e-13)


def test_one_state_takes_the_fast_path_or_the_general_one_with_the_same_result(robot, rng):
    """A single state as C-contiguous writable float64 vectors goes to the one-state kernels as it
    is (no copies); every other form of the same state (a list, a read-only or strided
    array, a (1, n) batch, a wrench) goes the general way; all give the same bits, and a
    bad value is still named."""
    from armgym.dynamics import equations_of_motion as eom

    n = robot.n
    q, qd, tau = random_state(robot, rng, ())
    h = rng.standard_normal(6)
    assert eom._one_state(n, q, qd)
    ref = forward_dynamics(robot, q[None], qd[None], tau[None])[0]
    readonly = tau.copy()
    readonly.setflags(write=False)
    strided = np.repeat(tau, 2)[::2]
    forms = [tau, tau.tolist(), readonly, strided]
    for other in (readonly, strided, tau.tolist(), tau[None], tau.astype(np.float32)):
        assert not eom._one_state(n, q, other)
    for t in forms:
        np.testing.assert_array_equal(forward_dynamics(robot, q, qd, t), ref)
    np.testing.assert_array_equal(
        inverse_dynamics(robot, q, qd, tau, h),
        inverse_dynamics(robot, q[None], qd[None], tau[None], h[None])[0],
    )
    np.testing.assert_array_equal(
        inverse_dynamics(robot, q, qd, tau), inverse_dynamics(robot, q[None], qd[None], tau[None])[0]
    )
    np.testing.assert_array_equal(inertia_matrix(robot, q), inertia_matrix(robot, q[None])[0])
    bad = qd.copy()
    bad[-1] = np.nan
    with pytest.raises(ValueError, match="qd contains NaN"):
        forward_dynamics(robot, q, bad, tau)
    with pytest.raises(TypeError, match="qd must be an array"):
        forward_dynamics(robot, q, None, tau)


@pytest.mark.parametrize("batch", [(5,), (2, 3)])
def test_a_batch_as_it_usually_comes_takes_the_fast_path_with_the_general_paths_result(robot, rng, batch):
    """Arrays of one batch shape, each C-contiguous, aligned, writable float64, go to the kernels
    only reshaped (views of the inputs, no copies); every other form (a read-only, strided,
    float32 or broadcast array, a list) goes the general way. Both give the general path's
    arrays and the same bits from the public calls, and a bad value is still named on either."""
    from armgym.dynamics import equations_of_motion as eom

    n = robot.n
    q, qd, tau = random_state(robot, rng, batch)
    named = ((q, "q", n), (qd, "qd", n), (tau, "tau", n), (None, "h", 6))
    usual = eom._usual_batch(named, False, ("h",))
    assert usual is not None and usual[0] == batch
    for flat, x in zip(usual[1][:3], (q, qd, tau), strict=True):
        assert flat.shape == (int(np.prod(batch)), n) and np.shares_memory(flat, x)
    assert usual[1][3] is eom._NO_WRENCH
    readonly = tau.copy()
    readonly.setflags(write=False)
    strided = np.repeat(tau, 2, axis=-1)[..., ::2]
    forms = [readonly, strided, tau.astype(np.float32), tau.reshape(-1, n)[0], tau.tolist()]
    for other in forms:
        assert eom._usual_batch(((q, "q", n), (qd, "qd", n), (other, "tau", n)), False, ("h",)) is None
    assert eom._usual_batch(((q, "q", n), (None, "qd", n)), False, ("h",)) is None  # not optional
    ref_fd, ref_id = forward_dynamics(robot, q, qd, tau), inverse_dynamics(robot, q, qd, tau)
    saved = eom._usual_batch
    try:
        eom._usual_batch = lambda *args: None  # the general path for every call
        general = eom._batch(robot, *named, check_finite=False)
        np.testing.assert_array_equal(forward_dynamics(robot, q, qd, tau), ref_fd)
        np.testing.assert_array_equal(inverse_dynamics(robot, q, qd, tau), ref_id)
    finally:
        eom._usual_batch = saved
    assert general[0] == usual[0]
    for a, b in zip(general[1], usual[1], strict=True):
        np.testing.assert_array_equal(a, b)
    for other in (readonly, strided):  # the same values, the general path
        np.testing.assert_array_equal(forward_dynamics(robot, q, qd, other), ref_fd)
    bad = qd.copy()
    bad.reshape(-1)[-1] = np.nan
    with pytest.raises(ValueError, match="qd contains NaN"):
        eom._usual_batch(((q, "q", n), (bad, "qd", n)), True, ("h",))
    with pytest.raises(ValueError, match="qd contains NaN"):
        forward_dynamics(robot, q, bad, tau)


def test_bad_dynamics_input(robot):
    n = robot.n
    with pytest.raises(ValueError, match="qd must have shape"):
        inverse_dynamics(robot, np.zeros(n), np.zeros(n + 1), np.zeros(n))
    with pytest.raises(ValueError, match="tau contains NaN"):
        forward_dynamics(robot, np.zeros(n), np.zeros(n), np.full(n, np.nan))
    with pytest.raises(ValueError, match="h must have shape"):
        forward_dynamics(robot, np.zeros(n), np.zeros(n), np.zeros(n), h=np.zeros(3))
    with pytest.raises(ValueError, match=rf"do not broadcast: q \(2, {n}\), qd \(3, {n}\), tau \({n},\)"):
        forward_dynamics(robot, np.zeros((2, n)), np.zeros((3, n)), np.zeros(n))
    with pytest.raises(ValueError, match="method"):
        inertia_matrix(robot, np.zeros(n), method="magic")
