"""Inverse kinematics: closed forms reproduce the pose with the textbook's number of solutions;
CLIK variants converge (or stay bounded), the null-space term works, known failure modes show."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import (
    clik,
    forward_kinematics,
    ik_anthropomorphic,
    ik_decoupled,
    ik_spherical_wrist,
    ik_three_link_planar,
    load_robot,
    manipulability,
    numerical_ik,
    orientation_error,
    rot_z,
    rotation_log,
)
from tests.conftest import random_q


def distinct(Q: np.ndarray, valid: np.ndarray) -> int:
    """Number of different joint vectors (angles compared modulo 2 pi) among the valid rows."""
    rows = [q for q, v in zip(Q, valid, strict=True) if v]
    out: list[np.ndarray] = []
    for q in rows:
        if not any(np.abs(np.angle(np.exp(1j * (q - o)))).max() < 1e-6 for o in out):
            out.append(q)
    return len(out)


def test_three_link_planar(rng):
    m = load_robot("three_link_planar")
    q = random_q(m, rng, (200,))
    T = forward_kinematics(m, q)
    Q, V = ik_three_link_planar(m, T[:, :2, 3], q.sum(-1))
    assert V.all()
    np.testing.assert_allclose(
        forward_kinematics(m, Q), np.broadcast_to(T[:, None], Q.shape[:2] + (4, 4)), atol=1e-12
    )
    assert all(distinct(Q[i], V[i]) == 2 for i in range(200) if abs(np.sin(q[i, 1])) > 1e-3)


def test_anthropomorphic_four_solutions(rng):
    m = load_robot("anthropomorphic")
    q = random_q(m, rng, (200,))
    p = forward_kinematics(m, q)[:, :3, 3]
    Q, V = ik_anthropomorphic(m, p)
    assert V.all()
    np.testing.assert_allclose(
        forward_kinematics(m, Q)[..., :3, 3], np.broadcast_to(p[:, None], (200, 4, 3)), atol=1e-12
    )
    regular = (np.abs(np.sin(q[:, 2])) > 1e-3) & (np.hypot(p[:, 0], p[:, 1]) > 1e-3)
    assert all(distinct(Q[i], V[i]) == 4 for i in np.flatnonzero(regular))


def test_spherical_wrist_two_solutions(rng):
    m = load_robot("spherical_wrist")
    q = random_q(m, rng, (200,))
    T = forward_kinematics(m, q)
    Q, V = ik_spherical_wrist(m, T[:, :3, :3])
    np.testing.assert_allclose(
        forward_kinematics(m, Q), np.broadcast_to(T[:, None], (200, 2, 4, 4)), atol=1e-12
    )
    assert all(distinct(Q[i], V[i]) == 2 for i in range(200) if abs(np.sin(q[i, 1])) > 1e-3)


@pytest.mark.parametrize("name", ["anthropomorphic_spherical_wrist", "puma560"])
def test_kinematic_decoupling_eight_solutions(name, rng):
    m = load_robot(name)
    q = rng.uniform(-np.pi, np.pi, (100, 6))
    T = forward_kinematics(m, q)
    Q, V = ik_decoupled(m, T)
    assert V.all()
    np.testing.assert_allclose(
        forward_kinematics(m, Q), np.broadcast_to(T[:, None], (100, 8, 4, 4)), atol=1e-11
    )
    assert all(distinct(Q[i], V[i]) == 8 for i in range(100) if abs(np.sin(q[i, 4])) > 1e-2)


def test_unreachable_poses_give_no_solution_without_nan():
    m = load_robot("anthropomorphic")
    Q, V = ik_anthropomorphic(m, [[5.0, 0.0, 0.0], [0.3, 0.2, 0.1]])
    assert not V[0].any() and V[1].all() and np.isfinite(Q).all()
    Q, V = ik_decoupled(
        load_robot("puma560"), np.tile(np.eye(4), (1, 1, 1)) + np.pad([[0, 0, 0, 3.0]], ((0, 3), (0, 0)))
    )
    assert not V.any() and np.isfinite(Q).all()
    with pytest.raises(ValueError, match="structure"):
        ik_anthropomorphic(load_robot("puma560"), [0.1, 0.2, 0.3])


def _circle(m, q0, radius=0.05, period=2.0):
    T0 = forward_kinematics(m, q0)
    p0, R0 = T0[:3, 3], T0[:3, :3]
    w = 2 * np.pi / period

    def x_d(t):
        return p0 + radius * np.array([np.cos(w * t) - 1, np.sin(w * t), 0.0]), R0

    def xd_d(t):
        return radius * w * np.array([-np.sin(w * t), np.cos(w * t), 0.0]), np.zeros(3)

    return x_d, xd_d


@pytest.mark.parametrize(
    "method,kwargs",
    [
        ("inverse", {}),
        ("pseudo_inverse", {}),
        ("damped_least_squares", {"damping": 1e-3}),
        ("damped_least_squares", {"adaptive_damping": 0.05}),
    ],
)
@pytest.mark.parametrize("orientation", ["angle_axis", "quaternion"])
def test_clik_tracks_a_reachable_trajectory(method, kwargs, orientation):
    m = load_robot("puma560")
    q_ref = np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2])
    x_d, xd_d = _circle(m, q_ref)
    res = clik(
        m,
        q_ref + 0.02,
        x_d,
        xd_d,
        duration=2.0,
        dt=2e-3,
        method=method,
        orientation=orientation,
        K=100.0,
        **kwargs,
    )
    err = np.linalg.norm(res.error, axis=-1)
    assert err[0] > 1e-2
    assert err[-200:].max() < 2e-4  # converged onto the moving reference (first-order lag dt * |xd|)
    assert not res.stalled


def test_transpose_clik_error_stays_bounded_with_moving_reference():
    m = load_robot("puma560")
    q_ref = np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2])
    x_d, xd_d = _circle(m, q_ref)
    res = clik(m, q_ref, x_d, xd_d, duration=2.0, dt=1e-3, method="transpose", K=500.0)
    err = np.linalg.norm(res.error, axis=-1)
    assert err.max() < 0.02 and err[-500:].max() < 0.02  # bounded, not zero (sec. 3.7.2)
    assert err[-1] > 1e-5


def test_transpose_clik_fixed_target_converges():
    m = load_robot("anthropomorphic")
    q0 = np.array([0.3, 0.4, -0.8])
    p_d = forward_kinematics(m, np.array([0.5, 0.6, -1.0]))[:3, 3]
    res = clik(
        m, q0, lambda t: p_d, duration=3.0, dt=1e-3, method="transpose", orientation=None, K=200.0, tol=1e-5
    )
    assert res.converged


def test_null_space_improves_manipulability_without_changing_the_tool_motion():
    m = load_robot("three_link_planar")
    q0 = np.array([0.2, 0.3, 0.2])
    p_d = forward_kinematics(m, np.array([0.4, 0.5, 0.6]))[:3, 3]
    kw = {"duration": 2.0, "dt": 1e-3, "orientation": None, "K": 20.0}
    plain = clik(m, q0, lambda t: p_d, method="pseudo_inverse", **kw)
    with_null = clik(
        m, q0, lambda t: p_d, method="pseudo_inverse", null_space="manipulability", k0=10.0, **kw
    )
    w = lambda q: float(manipulability(m.replace(task_space=("x", "y")), q))  # noqa: E731
    assert w(with_null.q[-1]) > w(plain.q[-1]) + 5e-4
    # the null-space gradient of w, large at the plain solution, is driven towards zero
    from armgym.dynamics import geometric_jacobian

    def null_gradient(q):
        J = geometric_jacobian(m, q)[:2]
        N = np.eye(3) - np.linalg.pinv(J) @ J
        return np.linalg.norm(N @ np.array([(w(q + 1e-6 * e) - w(q - 1e-6 * e)) / 2e-6 for e in np.eye(3)]))

    assert null_gradient(with_null.q[-1]) < 0.2 * null_gradient(plain.q[-1])  # measured: 0.12
    # the tool error evolves the same way (e(t) = e0 exp(-K t)) in both runs
    e_plain, e_null = np.linalg.norm(plain.error, axis=-1), np.linalg.norm(with_null.error, axis=-1)
    big = e_plain > 1e-4
    np.testing.assert_allclose(e_null[big], e_plain[big], rtol=1e-3)
    assert plain.converged and with_null.converged


def test_joint_limit_and_obstacle_objectives():
    m = load_robot("three_link_planar")
    q0 = np.array([0.2, 0.3, 0.2])
    p_d = forward_kinematics(m, np.array([0.4, 0.5, 0.6]))[:3, 3]
    kw = {"duration": 1.0, "dt": 1e-3, "orientation": None, "K": 20.0, "method": "pseudo_inverse"}
    res = clik(m, q0, lambda t: p_d, null_space="joint_limits", k0=5.0, **kw)
    assert res.converged and np.abs(res.q[-1]).sum() < np.abs(clik(m, q0, lambda t: p_d, **kw).q[-1]).sum()
    obstacle = np.array([0.3, 0.5, 0.0])
    res_o = clik(m, q0, lambda t: p_d, null_space="obstacle", obstacle=obstacle, k0=5.0, **kw)
    from armgym.dynamics import link_frames

    dist = lambda q: np.linalg.norm(link_frames(m, q)[1:, :3, 3] - obstacle, axis=-1).min()  # noqa: E731
    assert res_o.converged and dist(res_o.q[-1]) > dist(clik(m, q0, lambda t: p_d, **kw).q[-1])


def test_transpose_clik_gets_stuck_at_the_shoulder_singularity():
    """Wrist point on z0 (a2 = a3, q2 = pi/4, q3 = pi/2): an error along y lies in N(J^T)."""
    m = load_robot("anthropomorphic")
    q0 = np.array([0.0, np.pi / 4, np.pi / 2])
    p0 = forward_kinematics(m, q0)[:3, 3]
    np.testing.assert_allclose(p0[:2], 0.0, atol=1e-12)
    p_d = p0 + np.array([0.0, 0.1, 0.0])
    res = clik(m, q0, lambda t: p_d, duration=0.5, dt=1e-3, method="transpose", orientation=None, K=100.0)
    assert res.stalled and not res.converged
    np.testing.assert_allclose(res.q[-1], q0, atol=1e-12)


def test_quaternion_clik_converges_where_euler_hits_its_representation_singularity():
    m = load_robot("puma560")
    q0 = np.array([0.1, -0.5, 0.4, 0.2, 0.6, 0.1])
    T0 = forward_kinematics(m, q0)
    R_d = rot_z(0.7)  # ZYZ theta = 0: the Euler representation is singular at the goal
    target = lambda t: (T0[:3, 3], R_d)  # noqa: E731
    euler = clik(m, q0, target, duration=2.0, dt=2e-3, orientation="euler_zyz", K=20.0)
    quat = clik(m, q0, target, duration=2.0, dt=2e-3, orientation="quaternion", K=20.0, tol=1e-6)
    assert quat.converged
    assert not euler.converged
    assert euler.representation_singularity or np.linalg.norm(euler.error[-1]) > 1e-3


def test_orientation_errors_agree_for_small_rotations(rng):
    R = rot_z(0.3)
    small = rot_z(0.3 + 1e-4)
    for kind in ("angle_axis", "quaternion"):
        e = orientation_error(small, R, kind)
        scale = 1.0 if kind == "angle_axis" else 0.5
        np.testing.assert_allclose(e, scale * rotation_log(small @ R.T), atol=1e-10)


@pytest.mark.parametrize("name", ["puma560", "panda", "stanford", "three_link_planar"])
def test_numerical_ik_for_any_robot(name, rng):
    m = load_robot(name)
    q = random_q(m, rng)
    sol = numerical_ik(m, forward_kinematics(m, q), seed=1)
    assert sol.success
    T = forward_kinematics(m, sol.q)
    np.testing.assert_allclose(T[:3, 3], forward_kinematics(m, q)[:3, 3], atol=1e-7)


def test_numerical_ik_reports_failure_truthfully():
    m = load_robot("puma560")
    T = np.eye(4)
    T[:3, 3] = [3.0, 0.0, 0.0]  # beyond the reach
    sol = numerical_ik(m, T, restarts=2)
    assert not sol.success and sol.position_error > 1.0


def test_second_order_clik_tracks_with_jacobian_derivative():
    m = load_robot("puma560")
    q_ref = np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2])
    x_d, xd_d = _circle(m, q_ref)
    w = 2 * np.pi / 2.0

    def xdd_d(t):
        return 0.05 * w**2 * np.array([-np.cos(w * t), -np.sin(w * t), 0.0]), np.zeros(3)

    res = clik(m, q_ref + 0.02, x_d, xd_d, duration=2.0, dt=1e-3, method="second_order", K=400.0, xdd_d=xdd_d)
    err = np.linalg.norm(res.error, axis=-1)
    assert err[0] > 1e-2 and err[-300:].max() < 5e-4


def test_euler_angle_clik_tracks_away_from_its_singularity():
    m = load_robot("puma560")
    q_ref = np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2])
    T0 = forward_kinematics(m, q_ref)
    res = clik(
        m,
        q_ref + 0.02,
        lambda t: (T0[:3, 3], T0[:3, :3]),
        duration=1.0,
        dt=2e-3,
        orientation="euler_zyz",
        K=50.0,
        tol=1e-6,
    )
    assert res.converged and not res.representation_singularity


@pytest.mark.parametrize("method", ["pseudo_inverse", "damped_least_squares", "transpose", "second_order"])
def test_clik_batch_equals_single_runs(method, rng):
    m = load_robot("puma560")
    q0 = np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2]) + 0.05 * rng.normal(size=(2, 3, 6))
    x_d, xd_d = _circle(m, np.array([0.2, -0.6, 0.5, 0.3, 0.7, -0.2]))
    kw = {"duration": 0.2, "dt": 2e-3, "method": method, "K": 50.0, "damping": 1e-2}
    batch = clik(m, q0, x_d, xd_d, **kw)
    assert batch.q.shape == (101, 2, 3, 6) and batch.converged.shape == (2, 3)
    one = clik(m, q0[1, 2], x_d, xd_d, **kw)
    np.testing.assert_allclose(batch.q[:, 1, 2], one.q, atol=1e-12)
    np.testing.assert_allclose(batch.error[:, 1, 2], one.error, atol=1e-12)


def test_clik_result_types_do_not_depend_on_the_batch_size():
    m = load_robot("two_link_planar")
    p_d = np.array([1.2, 0.6, 0.0])
    kw = dict(duration=0.2, dt=1e-2, orientation=None, K=20.0)
    one = clik(m, np.array([0.3, 0.9]), lambda t: p_d, **kw)
    many = clik(m, np.tile([0.3, 0.9], (2, 3, 1)), lambda t: p_d, **kw)
    for name in (
        "converged",
        "stalled",
        "joint_limit_violation",
        "singular_steps",
        "representation_singularity",
    ):
        a, b = getattr(one, name), getattr(many, name)
        assert isinstance(a, np.ndarray) and isinstance(b, np.ndarray), name
        assert a.shape == () and b.shape == (2, 3) and a.dtype == b.dtype, name
        assert np.all(b == a), name  # the same start everywhere


def test_clik_options_group_the_loop_settings_and_name_bad_ones():
    from armgym.dynamics import ClikOptions

    m = load_robot("two_link_planar")
    p_d = np.array([1.2, 0.6, 0.0])
    options = ClikOptions(method="transpose", orientation=None, K=100.0)
    a = clik(m, np.array([0.3, 0.9]), lambda t: p_d, duration=0.2, options=options)
    b = clik(
        m, np.array([0.3, 0.9]), lambda t: p_d, duration=0.2, method="transpose", orientation=None, K=100.0
    )
    np.testing.assert_array_equal(a.q, b.q)
    c = clik(m, np.array([0.3, 0.9]), lambda t: p_d, duration=0.2, options=options, K=10.0)  # override
    assert not np.array_equal(c.q, a.q)
    with pytest.raises(ValueError, match="method must be one of"):
        ClikOptions(method="newton")
    with pytest.raises(ValueError, match="null_space must be None or one of"):
        ClikOptions(null_space="energy")
    with pytest.raises(ValueError, match="obstacle point"):
        ClikOptions(null_space="obstacle")
    with pytest.raises(ValueError, match="K must be a positive"):
        ClikOptions(K=[10.0, -1.0])
    with pytest.raises(ValueError, match="tol must be"):
        ClikOptions(tol=0.0)
    with pytest.raises(ValueError, match="damping must be"):
        clik(m, np.array([0.3, 0.9]), lambda t: p_d, damping=-1e-3)
    with pytest.raises(TypeError, match="unknown option 'gain'"):
        clik(m, np.array([0.3, 0.9]), lambda t: p_d, gain=3.0)


def test_decoupled_ik_of_a_pose_far_beyond_reach_is_finite_and_not_valid():
    """Found by `make fuzz`: a translation of 1e300 overflowed the elbow's cosine."""
    from armgym.dynamics import ik_decoupled

    T = np.eye(4)
    T[0, 3] = 1e300
    for name in ("puma560", "anthropomorphic_spherical_wrist"):
        q, valid = ik_decoupled(load_robot(name), T)
        assert np.all(np.isfinite(q)) and not valid.any()
