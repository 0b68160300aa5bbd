"""Orientation representations: round trips, cross-conversions, edge cases, batch contract."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armgym.dynamics import (
    axis_angle_to_matrix,
    axis_angle_to_quaternion,
    compose_rotations,
    euler_zyz_to_matrix,
    matrix_to_axis_angle,
    matrix_to_euler_zyz,
    matrix_to_quaternion,
    matrix_to_rpy,
    quaternion_inverse,
    quaternion_multiply,
    quaternion_to_axis_angle,
    quaternion_to_matrix,
    rot_x,
    rot_y,
    rot_z,
    rotation_exp,
    rotation_log,
    rpy_to_matrix,
    skew,
    vee,
)


def random_rotations(rng, batch):
    """Uniformly distributed rotations from normalised Gaussian quaternions (independent of our code
    except the quaternion formula, which is checked against elementary rotations below)."""
    Q = rng.normal(size=batch + (4,))
    Q /= np.linalg.norm(Q, axis=-1, keepdims=True)
    return quaternion_to_matrix(Q)


def edge_rotations():
    """Rotations by 0, pi/2 and pi about axes with mixed signs, and the Euler singular cases."""
    out = [np.eye(3)]
    for axis in ([1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [1, -1, 0], [1, -1, 1], [-1, 2, -3]):
        r = np.array(axis, float) / np.linalg.norm(axis)
        for th in (1e-12, 1e-6, np.pi / 2, np.pi - 1e-6, np.pi):
            out.append(axis_angle_to_matrix(r, th))
    for ang in (0.3, -2.0, np.pi):
        out += [rot_z(ang), rot_z(ang) @ rot_y(np.pi), rot_y(np.pi / 2) @ rot_x(ang)]
    return np.stack(out)


def assert_rotation(R, atol=1e-12):
    I = np.broadcast_to(np.eye(3), R.shape)
    np.testing.assert_allclose(np.swapaxes(R, -1, -2) @ R, I, atol=atol)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=atol)


def test_elementary_rotations_match_textbook():
    a = 0.7
    c, s = np.cos(a), np.sin(a)
    np.testing.assert_allclose(rot_z(a), [[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(rot_y(a), [[c, 0, s], [0, 1, 0], [-s, 0, c]])
    np.testing.assert_allclose(rot_x(a), [[1, 0, 0], [0, c, -s], [0, s, c]])


def test_skew_is_cross_product(rng):
    w, v = rng.normal(size=(2, 10, 3))
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", skew(w), v), np.cross(w, v))
    np.testing.assert_allclose(vee(skew(w)), w)


def test_composition_current_vs_fixed(rng):
    R1, R2, R3 = random_rotations(rng, (3,))
    np.testing.assert_allclose(compose_rotations(R1, R2, R3), R1 @ R2 @ R3)
    np.testing.assert_allclose(compose_rotations(R1, R2, R3, frame="fixed"), R3 @ R2 @ R1)
    # a rotation about the current y axis equals the same rotation about the fixed y axis
    # conjugated by the first: R1 Ry = (R1 Ry R1^T) R1
    Ry = rot_y(0.4)
    np.testing.assert_allclose(
        compose_rotations(R1, Ry), compose_rotations(R1, R1 @ Ry @ R1.T, frame="fixed")
    )


def test_quaternion_formula_against_elementary_rotations():
    for axis, fn in ((0, rot_x), (1, rot_y), (2, rot_z)):
        for th in (0.3, -1.2, 3.0):
            Q = np.zeros(4)
            Q[0], Q[1 + axis] = np.cos(th / 2), np.sin(th / 2)
            np.testing.assert_allclose(quaternion_to_matrix(Q), fn(th), atol=1e-15)


@pytest.mark.parametrize("branch", [1, -1])
def test_zyz_round_trip(rng, branch):
    for R in (random_rotations(rng, (500,)), edge_rotations()):
        phi = matrix_to_euler_zyz(R, branch=branch)
        assert_rotation(euler_zyz_to_matrix(phi))
        np.testing.assert_allclose(euler_zyz_to_matrix(phi), R, atol=1e-9)
        regular = np.abs(np.sin(phi[..., 1])) > 1e-6
        th = phi[..., 1][regular]
        assert np.all(th > 0) if branch == 1 else np.all(th < 0)


def test_zyz_branches_from_angles(rng):
    phi = rng.uniform([-np.pi, 0.05, -np.pi], [np.pi, np.pi - 0.05, np.pi], (200, 3))
    np.testing.assert_allclose(matrix_to_euler_zyz(euler_zyz_to_matrix(phi)), phi, atol=1e-9)
    other = matrix_to_euler_zyz(euler_zyz_to_matrix(phi), branch=-1)
    np.testing.assert_allclose(other[:, 1], -phi[:, 1], atol=1e-9)


def test_zyz_singular_case_convention():
    R = rot_z(0.9)  # theta = 0: only phi + psi defined
    phi = matrix_to_euler_zyz(R)
    np.testing.assert_allclose(phi, [0.0, 0.0, 0.9], atol=1e-12)
    R = rot_z(0.5) @ rot_y(np.pi) @ rot_z(0.2)  # theta = pi: only phi - psi defined
    phi = matrix_to_euler_zyz(R)
    assert phi[0] == 0.0 and np.isclose(phi[1], np.pi)
    np.testing.assert_allclose(euler_zyz_to_matrix(phi), R, atol=1e-12)


@pytest.mark.parametrize("branch", [1, -1])
def test_rpy_round_trip(rng, branch):
    for R in (random_rotations(rng, (500,)), edge_rotations()):
        rpy = matrix_to_rpy(R, branch=branch)
        np.testing.assert_allclose(rpy_to_matrix(rpy), R, atol=1e-9)
        regular = np.abs(np.cos(rpy[..., 1])) > 1e-6
        c = np.cos(rpy[..., 1][regular])
        assert np.all(c > 0) if branch == 1 else np.all(c < 0)
    np.testing.assert_allclose(rpy_to_matrix([0.1, 0.2, 0.3]), rot_z(0.3) @ rot_y(0.2) @ rot_x(0.1))


def test_axis_angle_round_trip_and_range(rng):
    for R in (random_rotations(rng, (500,)), edge_rotations()):
        axis, angle = matrix_to_axis_angle(R)
        assert np.all((angle >= 0) & (angle <= np.pi))
        np.testing.assert_allclose(np.linalg.norm(axis, axis=-1), 1.0, atol=1e-12)
        np.testing.assert_allclose(axis_angle_to_matrix(axis, angle), R, atol=1e-9)


def test_axis_angle_edge_cases():
    axis, angle = matrix_to_axis_angle(np.eye(3))
    assert angle == 0.0 and np.array_equal(axis, [1.0, 0.0, 0.0])
    r = np.array([1.0, -1.0, 0.0]) / np.sqrt(2)
    axis, angle = matrix_to_axis_angle(axis_angle_to_matrix(r, np.pi))
    assert np.isclose(angle, np.pi)
    np.testing.assert_allclose(np.abs(axis), np.abs(r), atol=1e-12)
    assert axis[np.argmax(np.abs(axis))] > 0  # documented sign at theta = pi
    # near zero the axis stays accurate
    axis, angle = matrix_to_axis_angle(axis_angle_to_matrix(r, 1e-9))
    np.testing.assert_allclose(axis, r, atol=1e-6)
    np.testing.assert_allclose(angle, 1e-9, rtol=1e-6)


def test_quaternion_round_trip_sign_and_textbook_formula(rng):
    for R in (random_rotations(rng, (500,)), edge_rotations()):
        Q = matrix_to_quaternion(R)
        assert np.all(Q[..., 0] >= 0)
        np.testing.assert_allclose(np.linalg.norm(Q, axis=-1), 1.0, atol=1e-12)
        np.testing.assert_allclose(quaternion_to_matrix(Q), R, atol=1e-9)
    # eq. 2.30-2.31 with sgn, wherever eta is not small
    R = random_rotations(rng, (500,))
    eta = 0.5 * np.sqrt(np.clip(np.trace(R, axis1=-2, axis2=-1) + 1, 0, None))
    sgn = lambda x: np.where(x >= 0, 1.0, -1.0)  # noqa: E731
    eps = 0.5 * np.stack(
        [
            sgn(R[:, 2, 1] - R[:, 1, 2])
            * np.sqrt(np.clip(R[:, 0, 0] - R[:, 1, 1] - R[:, 2, 2] + 1, 0, None)),
            sgn(R[:, 0, 2] - R[:, 2, 0])
            * np.sqrt(np.clip(R[:, 1, 1] - R[:, 2, 2] - R[:, 0, 0] + 1, 0, None)),
            sgn(R[:, 1, 0] - R[:, 0, 1])
            * np.sqrt(np.clip(R[:, 2, 2] - R[:, 0, 0] - R[:, 1, 1] + 1, 0, None)),
        ],
        axis=-1,
    )
    ok = eta > 0.1
    np.testing.assert_allclose(
        matrix_to_quaternion(R)[ok], np.concatenate([eta[:, None], eps], -1)[ok], atol=1e-9
    )


def test_quaternion_at_pi_with_mixed_sign_axis():
    """The textbook's sgn formula gets eps wrong here (all differences are 0); Shepperd's doesn't."""
    r = np.array([1.0, -1.0, 0.0]) / np.sqrt(2)
    Q = matrix_to_quaternion(axis_angle_to_matrix(r, np.pi))
    np.testing.assert_allclose(Q, [0.0, r[0], r[1], 0.0], atol=1e-12)


def test_quaternion_product_composes_rotations(rng):
    R1, R2 = random_rotations(rng, (2, 100))
    Q = quaternion_multiply(matrix_to_quaternion(R1), matrix_to_quaternion(R2))
    np.testing.assert_allclose(quaternion_to_matrix(Q), R1 @ R2, atol=1e-12)
    Qi = quaternion_inverse(matrix_to_quaternion(R1))
    np.testing.assert_allclose(quaternion_to_matrix(Qi), np.swapaxes(R1, -1, -2), atol=1e-12)
    ident = quaternion_multiply(matrix_to_quaternion(R1), Qi)
    np.testing.assert_allclose(ident, np.broadcast_to([1.0, 0, 0, 0], ident.shape), atol=1e-12)


def test_cross_conversions_agree(rng):
    R = random_rotations(rng, (200,))
    axis, angle = matrix_to_axis_angle(R)
    np.testing.assert_allclose(axis_angle_to_quaternion(axis, angle), matrix_to_quaternion(R), atol=1e-9)
    a2, th2 = quaternion_to_axis_angle(matrix_to_quaternion(R))
    np.testing.assert_allclose(th2, angle, atol=1e-9)
    np.testing.assert_allclose(a2, axis, atol=1e-7)
    np.testing.assert_allclose(rotation_exp(rotation_log(R)), R, atol=1e-9)
    np.testing.assert_allclose(
        euler_zyz_to_matrix(matrix_to_euler_zyz(rpy_to_matrix(matrix_to_rpy(R)))), R, atol=1e-9
    )


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 1e-3))
def test_hypothesis_quaternion_matrix_quaternion(v):
    Q = np.array(v) / np.linalg.norm(v)
    R = quaternion_to_matrix(Q)
    assert_rotation(R, atol=1e-12)
    Q2 = matrix_to_quaternion(R)
    assert np.allclose(Q2, Q, atol=1e-9) or np.allclose(Q2, -Q, atol=1e-9)


@pytest.mark.parametrize("batch", [(), (5,), (2, 3)])
def test_batch_contract(rng, batch):
    R = random_rotations(rng, batch) if batch else random_rotations(rng, (1,))[0]
    cases = [
        (matrix_to_euler_zyz, R, batch + (3,)),
        (matrix_to_rpy, R, batch + (3,)),
        (matrix_to_quaternion, R, batch + (4,)),
        (rotation_log, R, batch + (3,)),
        (euler_zyz_to_matrix, rng.normal(size=batch + (3,)), batch + (3, 3)),
        (rpy_to_matrix, rng.normal(size=batch + (3,)), batch + (3, 3)),
        (rot_x, rng.normal(size=batch), batch + (3, 3)),
        (skew, rng.normal(size=batch + (3,)), batch + (3, 3)),
    ]
    for fn, x, shape in cases:
        out = fn(x)
        assert out.shape == shape, fn.__name__
        if batch:
            flat_in = x.reshape((-1,) + x.shape[len(batch) :])
            flat_out = out.reshape((-1,) + out.shape[len(batch) :])
            for i in range(flat_in.shape[0]):
                np.testing.assert_array_equal(fn(flat_in[i]), flat_out[i])


def test_bad_input_errors():
    with pytest.raises(ValueError, match="R must have shape"):
        matrix_to_quaternion(np.eye(4))
    with pytest.raises(ValueError, match="NaN"):
        rot_z(np.nan)
    with pytest.raises(ValueError, match="unit norm"):
        quaternion_to_matrix([1.0, 1.0, 0, 0])
    with pytest.raises(ValueError, match="axis must have unit norm"):
        axis_angle_to_matrix([0, 0, 2.0], 0.1)
    with pytest.raises(TypeError, match="numeric"):
        rot_x("a")
    with pytest.raises(ValueError, match="branch"):
        matrix_to_euler_zyz(np.eye(3), branch=0)
