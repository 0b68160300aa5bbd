"""Differential kinematics against finite differences and the textbook's closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import (
    analytical_jacobian,
    euler_rate_matrix,
    forward_kinematics,
    geometric_jacobian,
    jacobian_derivative,
    load_robot,
    manipulability,
    matrix_to_euler_zyz,
    matrix_to_rpy,
    rotation_log,
    singularity_report,
)
from tests.conftest import random_q, random_state

EPS = 1e-6


def fd_jacobian(model, q):
    """Central differences of forward_kinematics; angular rows via the rotation log."""
    J = np.zeros((6, model.n))
    for k in range(model.n):
        e = np.zeros(model.n)
        e[k] = EPS
        Tp, Tm = forward_kinematics(model, q + e), forward_kinematics(model, q - e)
        J[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * EPS)
        J[3:, k] = rotation_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * EPS)
    return J


def test_geometric_jacobian_against_finite_differences(robot, rng):
    for _ in range(5):
        q = random_q(robot, rng)
        np.testing.assert_allclose(geometric_jacobian(robot, q), fd_jacobian(robot, q), atol=1e-8)


def test_jacobian_derivative_against_finite_differences(robot, rng):
    for _ in range(5):
        q, qd, _ = random_state(robot, rng)
        fd = (geometric_jacobian(robot, q + EPS * qd) - geometric_jacobian(robot, q - EPS * qd)) / (2 * EPS)
        np.testing.assert_allclose(jacobian_derivative(robot, q, qd), fd, atol=1e-7)


@pytest.mark.parametrize("rep,to_angles", [("zyz", matrix_to_euler_zyz), ("rpy", matrix_to_rpy)])
def test_analytical_jacobian(rep, to_angles, rng):
    m = load_robot("puma560")
    for _ in range(5):
        q = random_q(m, rng)
        JA = analytical_jacobian(m, q, rep)
        phi = to_angles(forward_kinematics(m, q)[:3, :3])
        TA = np.eye(6)
        TA[3:, 3:] = euler_rate_matrix(phi, rep)
        np.testing.assert_allclose(TA @ JA, geometric_jacobian(m, q), atol=1e-12)  # J = T_A J_A
        fd = np.zeros((3, m.n))
        for k in range(m.n):
            e = np.zeros(m.n)
            e[k] = EPS
            d = to_angles(forward_kinematics(m, q + e)[:3, :3]) - to_angles(
                forward_kinematics(m, q - e)[:3, :3]
            )
            fd[:, k] = (np.mod(d + np.pi, 2 * np.pi) - np.pi) / (2 * EPS)
        np.testing.assert_allclose(JA[3:], fd, atol=1e-6)


def test_analytical_jacobian_representation_singularity():
    m = load_robot("spherical_wrist")
    with pytest.raises(ValueError, match="representation singularity"):
        analytical_jacobian(m, np.zeros(3), "zyz")  # theta = q5 = 0


def test_anthropomorphic_det_JP_closed_form(rng):
    m = load_robot("anthropomorphic")
    a2, a3 = m.links[1].a, m.links[2].a
    q = random_q(m, rng, (100,))
    det = np.linalg.det(geometric_jacobian(m, q)[:, :3, :])
    c2, s3, c23 = np.cos(q[:, 1]), np.sin(q[:, 2]), np.cos(q[:, 1] + q[:, 2])
    np.testing.assert_allclose(det, -a2 * a3 * s3 * (a2 * c2 + a3 * c23), atol=1e-13)


def test_two_link_manipulability_closed_form(rng):
    m = load_robot("two_link_planar")
    q = random_q(m, rng, (100,))
    np.testing.assert_allclose(manipulability(m, q), np.abs(np.sin(q[:, 1])), atol=1e-13)  # a1 a2 |s2|


SINGULAR = [
    ("two_link_planar", [0.4, 0.0], {"elbow"}),
    ("two_link_planar", [0.4, np.pi], {"elbow"}),
    ("three_link_planar", [0.3, 0.0, 0.5], {"elbow"}),
    ("anthropomorphic", [0.2, 0.5, 0.0], {"elbow"}),
    ("anthropomorphic", [0.2, np.pi / 4, np.pi / 2], {"shoulder"}),
    ("spherical_wrist", [0.3, 0.0, -0.4], {"wrist"}),
    ("anthropomorphic_spherical_wrist", [0.1, 0.4, np.pi / 2, 0.3, 0.0, 0.2], {"elbow", "wrist"}),
    ("anthropomorphic_spherical_wrist", [0.1, np.pi / 4, np.pi, 0.3, 0.7, 0.2], {"shoulder"}),
    ("puma560", [0.1, 0.4, -0.3, 0.3, 0.0, 0.2], {"wrist"}),
]


@pytest.mark.parametrize("name,q,expected", SINGULAR)
def test_named_singularities(name, q, expected):
    m = load_robot(name)
    rep = singularity_report(m, np.array(q))
    assert bool(rep.singular)
    assert set(rep.active()) == expected
    assert rep.sigma_min < 1e-9


def test_regular_configurations_report_none(rng):
    for name in ("two_link_planar", "anthropomorphic", "anthropomorphic_spherical_wrist", "puma560"):
        m = load_robot(name)
        q = random_q(m, rng)
        rep = singularity_report(m, q)
        assert not bool(rep.singular) and rep.active() == []
        assert rep.rank == len(m.task_space)


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_batch_contract(robot, rng, batch):
    q, qd, _ = random_state(robot, rng, batch)
    for fn, args, shape in [
        (geometric_jacobian, (q,), (6, robot.n)),
        (jacobian_derivative, (q, qd), (6, robot.n)),
        (manipulability, (q,), ()),
    ]:
        out = fn(robot, *args)
        assert out.shape == batch + shape
        flat = [a.reshape(-1, robot.n) for a in args]
        for i in range(flat[0].shape[0]):
            np.testing.assert_array_equal(fn(robot, *(a[i] for a in flat)), out.reshape((-1,) + shape)[i])
