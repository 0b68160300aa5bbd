"""Direct kinematics against the textbook's closed forms; frames and transforms."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import (
    dh_transform,
    forward_kinematics,
    homogeneous,
    inverse_transform,
    link_frames,
    load_robot,
    rot_x,
    rot_z,
)
from armgym.dynamics.transforms import transform_point
from tests.conftest import random_q


def test_dh_transform_is_the_product_of_elementary_moves(rng):
    a, alpha, d, theta = rng.normal(size=4)
    Tz = homogeneous(rot_z(theta), [0, 0, d])
    Tx = homogeneous(rot_x(alpha), [a, 0, 0])
    np.testing.assert_allclose(dh_transform(a, alpha, d, theta), Tz @ Tx, atol=1e-15)


def test_inverse_transform(rng):
    T = dh_transform(*rng.normal(size=(4, 10)))
    np.testing.assert_allclose(inverse_transform(T) @ T, np.broadcast_to(np.eye(4), T.shape), atol=1e-14)
    p = rng.normal(size=(10, 3))
    np.testing.assert_allclose(transform_point(inverse_transform(T), transform_point(T, p)), p, atol=1e-14)


def test_two_link_planar_closed_form(rng):
    m = load_robot("two_link_planar")
    q = random_q(m, rng, (50,))
    T = forward_kinematics(m, q)
    q1, q12 = q[:, 0], q[:, 0] + q[:, 1]
    np.testing.assert_allclose(T[:, 0, 3], np.cos(q1) + np.cos(q12), atol=1e-14)
    np.testing.assert_allclose(T[:, 1, 3], np.sin(q1) + np.sin(q12), atol=1e-14)
    np.testing.assert_allclose(T[:, :3, :3], rot_z(q12), atol=1e-14)


def test_three_link_planar_closed_form(rng):
    m = load_robot("three_link_planar")
    a1, a2, a3 = (lk.a for lk in m.links)
    q = random_q(m, rng, (50,))
    c = lambda *i: np.cos(sum(q[:, k] for k in i))  # noqa: E731
    s = lambda *i: np.sin(sum(q[:, k] for k in i))  # noqa: E731
    T = forward_kinematics(m, q)
    np.testing.assert_allclose(T[:, 0, 3], a1 * c(0) + a2 * c(0, 1) + a3 * c(0, 1, 2), atol=1e-14)
    np.testing.assert_allclose(T[:, 1, 3], a1 * s(0) + a2 * s(0, 1) + a3 * s(0, 1, 2), atol=1e-14)
    np.testing.assert_allclose(T[:, :3, :3], rot_z(q.sum(-1)), atol=1e-14)


def test_anthropomorphic_closed_form(rng):
    """Eq. 2.70: T_3^0 of the anthropomorphic arm."""
    m = load_robot("anthropomorphic")
    a2, a3 = m.links[1].a, m.links[2].a
    q = random_q(m, rng, (50,))
    c1, s1 = np.cos(q[:, 0]), np.sin(q[:, 0])
    c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
    c23, s23 = np.cos(q[:, 1] + q[:, 2]), np.sin(q[:, 1] + q[:, 2])
    T = np.zeros((50, 4, 4))
    T[:, 0] = np.stack([c1 * c23, -c1 * s23, s1, c1 * (a2 * c2 + a3 * c23)], -1)
    T[:, 1] = np.stack([s1 * c23, -s1 * s23, -c1, s1 * (a2 * c2 + a3 * c23)], -1)
    T[:, 2] = np.stack([s23, c23, 0 * c1, a2 * s2 + a3 * s23], -1)
    T[:, 3, 3] = 1
    np.testing.assert_allclose(forward_kinematics(m, q), T, atol=1e-14)


def test_spherical_wrist_closed_form(rng):
    """Eq. 2.73: T_6^3 of the spherical wrist."""
    m = load_robot("spherical_wrist")
    d6 = m.links[2].d
    q = random_q(m, rng, (50,))
    c4, s4, c5, s5, c6, s6 = (f(q[:, i]) for i in range(3) for f in (np.cos, np.sin))
    T = np.zeros((50, 4, 4))
    T[:, 0] = np.stack([c4 * c5 * c6 - s4 * s6, -c4 * c5 * s6 - s4 * c6, c4 * s5, c4 * s5 * d6], -1)
    T[:, 1] = np.stack([s4 * c5 * c6 + c4 * s6, -s4 * c5 * s6 + c4 * c6, s4 * s5, s4 * s5 * d6], -1)
    T[:, 2] = np.stack([-s5 * c6, s5 * s6, c5, c5 * d6], -1)
    T[:, 3, 3] = 1
    np.testing.assert_allclose(forward_kinematics(m, q), T, atol=1e-14)


def test_anthropomorphic_with_wrist_decouples(rng):
    """T_6^3 of the arm with wrist is Trans_z(d4) times the standalone wrist's T (eq. 2.73)."""
    m = load_robot("anthropomorphic_spherical_wrist")
    q = random_q(m, rng, (20,))
    F = link_frames(m, q)
    wrist = load_robot("spherical_wrist")
    shift = homogeneous(np.eye(3), [0, 0, m.links[3].d])
    np.testing.assert_allclose(
        np.linalg.inv(F[:, 3]) @ F[:, 6], shift @ forward_kinematics(wrist, q[:, 3:]), atol=1e-13
    )


def test_modified_dh_panda_matches_franka_frames():
    """At q = 0 the Panda's flange sits at x = 0.088, z = 0.333 + 0.316 + 0.384 - 0.107, pointing down."""
    m = load_robot("panda")
    T = forward_kinematics(m, np.zeros(7))
    np.testing.assert_allclose(T[:3, 3], [0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107], atol=1e-12)
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)


def test_base_and_tool_applied(rng):
    m = load_robot("puma560")
    base = homogeneous(rot_z(0.3), [0.1, -0.2, 0.5])
    tool = homogeneous(rot_x(0.2), [0, 0, 0.15])
    mt = m.replace(base=base, tool=tool)
    q = random_q(m, rng, (10,))
    np.testing.assert_allclose(forward_kinematics(mt, q), base @ forward_kinematics(m, q) @ tool, atol=1e-13)
    assert link_frames(mt, q).shape == (10, 7, 4, 4)
    np.testing.assert_allclose(link_frames(mt, q)[:, 0], np.broadcast_to(base, (10, 4, 4)))


def test_prismatic_joint_adds_to_d(rng):
    m = load_robot("stanford")
    q = random_q(m, rng)
    F0 = link_frames(m, q)
    q2 = q.copy()
    q2[2] += 0.1
    F1 = link_frames(m, q2)
    np.testing.assert_allclose(F1[3, :3, 3] - F0[3, :3, 3], 0.1 * F0[2, :3, 2], atol=1e-14)


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_batch_contract(robot, rng, batch):
    q = random_q(robot, rng, batch)
    T, F = forward_kinematics(robot, q), link_frames(robot, q)
    assert T.shape == batch + (4, 4) and F.shape == batch + (robot.n + 1, 4, 4)
    flat = q.reshape(-1, robot.n)
    for i in range(flat.shape[0]):
        np.testing.assert_array_equal(forward_kinematics(robot, flat[i]), T.reshape(-1, 4, 4)[i])


def test_wrong_q_length_is_an_error():
    m = load_robot("puma560")
    with pytest.raises(ValueError, match=r"q must have shape \(\.\.\., 6\)"):
        forward_kinematics(m, np.zeros(5))
