"""Statics: J^T h, virtual work, and the kineto-statics duality."""

from __future__ import annotations

import numpy as np

from armgym.dynamics import (
    contact_torque,
    geometric_jacobian,
    jacobian_subspaces,
    load_robot,
    unbalanced_wrenches,
)
from tests.conftest import random_q, random_state


def test_virtual_work(robot, rng):
    q, qd, _ = random_state(robot, rng, (20,))
    h = rng.normal(size=(20, 6))
    lhs = np.sum(qd * contact_torque(robot, q, h), -1)
    rhs = np.sum(np.einsum("...ij,...j->...i", geometric_jacobian(robot, q), qd) * h, -1)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-12, atol=1e-12)


def test_subspaces_are_orthogonal_complements(robot, rng):
    q = random_q(robot, rng)
    S = jacobian_subspaces(robot, q)
    J = geometric_jacobian(robot, q)
    assert S.range_J.shape[1] + S.null_JT.shape[1] == 6
    assert S.range_JT.shape[1] + S.null_J.shape[1] == robot.n
    np.testing.assert_allclose(J @ S.null_J, 0, atol=1e-10)
    np.testing.assert_allclose(J.T @ S.null_JT, 0, atol=1e-10)
    np.testing.assert_allclose(S.range_J.T @ S.null_JT, 0, atol=1e-10)


def test_unbalanced_wrenches_need_no_torque_anthropomorphic_at_elbow_singularity():
    """Stretched arm (q3 = 0): a force along the arm is borne by the structure (textbook 3.8)."""
    m = load_robot("anthropomorphic")
    q = np.array([0.3, 0.5, 0.0])
    W = unbalanced_wrenches(m, q)
    assert W.shape[1] == 6 - jacobian_subspaces(m, q).rank
    np.testing.assert_allclose(contact_torque(m, q, W.T), 0, atol=1e-10)
    # the radial force along the outstretched arm is one of them
    R = np.array([np.cos(0.3) * np.cos(0.5), np.sin(0.3) * np.cos(0.5), np.sin(0.5)])
    h = np.concatenate([R, np.zeros(3)])
    np.testing.assert_allclose(contact_torque(m, q, h), 0, atol=1e-12)
    assert np.linalg.norm(W @ (W.T @ h) - h) < 1e-10
