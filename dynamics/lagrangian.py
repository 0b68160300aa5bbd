"""The Lagrangian dynamic model written as in the textbook (Siciliano et al. 2009, sec. 7.1-7.3),
batched with numpy. This is the readable reference: the compiled Newton-Euler/CRBA path in
:mod:`armgym.dynamics.kernels` is tested equal to it.

Augmented link i = link i + rotor i+1 it carries. Kinetic energy (eq. 7.32):

    B(q) = sum_i  m_li J_P^(li)T J_P^(li) + J_O^(li)T R_i I_li R_i^T J_O^(li)
                + m_mi J_P^(mi)T J_P^(mi) + J_O^(mi)T R_mi I_mi R_mi^T J_O^(mi)

with rotor i on joint i's axis z_mi at joint i's origin, carried by link i-1, so that
J_O^(mi) = [z_0 .. z_{i-2} (revolute columns of link i-1), k_ri z_mi, 0 ...]. The rotor's inertia
tensor is Im z z^T (its axial moment; see :mod:`parameters`). C(q, qd) comes from the Christoffel
symbols of the first kind c_ijk = 1/2 (db_ij/dq_k + db_ik/dq_j - db_jk/dq_i) with dB/dq computed
analytically from the derivatives of the Jacobians:

    d z_j / d q_k = z_k x z_j            (k < j, revolute k; else 0)
    d p  / d q_k = J_P,k(p)              (k moves p)
    d (R I R^T) / d q_k = S(z_k) R I R^T - R I R^T S(z_k)   (k < body, revolute k)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics._validate import as_float_array, finite_result
from armgym.dynamics.jacobians import position_columns
from armgym.dynamics.kinematics import joint_axes, joint_positions, link_frames
from armgym.dynamics.robot import RobotModel
from armgym.dynamics.rotations import skew

Array = NDArray[np.float64]


@dataclass(frozen=True)
class _Body:
    """One rigid body of the chain seen by the Lagrangian: a link or a rotor, in the base frame."""

    mass: float
    com: Array  # (..., 3)
    inertia: Array  # (..., 3, 3) about the com, base-frame axes
    moved_by: int  # joints 0..moved_by-1 move it
    spin_joint: int = -1  # rotor: the joint whose rate spins it (extra J_O column k_r z)
    spin_axis: Array | None = None  # (..., 3)
    gear_ratio: float = 1.0


def _bodies(model: RobotModel, frames: Array) -> list[_Body]:
    z, p = joint_axes(model, frames)
    bodies = []
    for i, link in enumerate(model.links):
        T = frames[..., i + 1, :, :]
        R = T[..., :3, :3]
        com = np.einsum("...ij,j->...i", R, link.com) + T[..., :3, 3]
        bodies.append(_Body(link.mass, com, R @ link.inertia @ np.swapaxes(R, -1, -2), i + 1))
        zi = z[..., i, :]
        Im = link.motor_inertia * zi[..., :, None] * zi[..., None, :]
        bodies.append(_Body(link.motor_mass, p[..., i, :], Im, i, i, zi, link.gear_ratio))
    return bodies


def _body_jacobians(model: RobotModel, z: Array, p: Array, body: _Body) -> tuple[Array, Array, Array, Array]:
    """J_P, J_O (..., 3, n) of a body and their derivatives dJ_P, dJ_O (..., 3, n, n) [.., j, k]."""
    n = model.n
    batch = z.shape[:-2]
    Jp = position_columns(model, z, p, body.com, body.moved_by)
    Jo = np.zeros(batch + (3, n))
    dJp = np.zeros(batch + (3, n, n))
    dJo = np.zeros(batch + (3, n, n))
    for j in range(body.moved_by):
        if model.revolute[j]:
            Jo[..., :, j] = z[..., j, :]
    if body.spin_joint >= 0:
        Jo[..., :, body.spin_joint] = body.gear_ratio * body.spin_axis
    # derivative of joint axes and origins with respect to q_k
    for k in range(body.moved_by):
        dp_point = Jp[..., :, k]
        for j in range(body.moved_by):
            if k < j and model.revolute[k]:
                dz = np.cross(z[..., k, :], z[..., j, :])
            else:
                dz = np.zeros(batch + (3,))
            if k < j:
                dpj = (
                    np.cross(z[..., k, :], p[..., j, :] - p[..., k, :]) if model.revolute[k] else z[..., k, :]
                )
            else:
                dpj = np.zeros(batch + (3,))
            if model.revolute[j]:
                dJp[..., :, j, k] = np.cross(dz, body.com - p[..., j, :]) + np.cross(
                    z[..., j, :], dp_point - dpj
                )
                dJo[..., :, j, k] = dz
            else:
                dJp[..., :, j, k] = dz
        if body.spin_joint >= 0 and model.revolute[k]:
            # the spin axis is fixed to the carrying link, which joint k (< moved_by) rotates
            dJo[..., :, body.spin_joint, k] = body.gear_ratio * np.cross(z[..., k, :], body.spin_axis)
    return Jp, Jo, dJp, dJo


def _check_state(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array]:
    q = joint_positions(model, q)
    qd = as_float_array(qd, "qd", (model.n,))
    return np.broadcast_arrays(q, qd)


def inertia_matrix_and_derivative(model: RobotModel, q: ArrayLike) -> tuple[Array, Array]:
    """Reference B(q) (..., n, n) and dB/dq (..., n, n, n) with dB[..., i, j, k] = d b_ij / d q_k."""
    q = joint_positions(model, q)
    frames = link_frames(model, q)
    z, p = joint_axes(model, frames)
    n = model.n
    B = np.zeros(q.shape[:-1] + (n, n))
    dB = np.zeros(q.shape[:-1] + (n, n, n))
    for body in _bodies(model, frames):
        if body.moved_by == 0 and body.spin_joint < 0:
            continue
        Jp, Jo, dJp, dJo = _body_jacobians(model, z, p, body)
        Iw = body.inertia
        IJo = Iw @ Jo
        B += body.mass * np.swapaxes(Jp, -1, -2) @ Jp + np.swapaxes(Jo, -1, -2) @ IJo
        for k in range(n):
            # d(R I R^T)/dq_k for the body's orientation (revolute joints that move it)
            if k < body.moved_by and model.revolute[k]:
                S = skew(z[..., k, :])
                dIw = S @ Iw - Iw @ S
            else:
                dIw = np.zeros_like(Iw)
            dJp_k, dJo_k = dJp[..., k], dJo[..., k]
            t = body.mass * np.swapaxes(dJp_k, -1, -2) @ Jp
            u = np.swapaxes(dJo_k, -1, -2) @ IJo
            dB[..., k] += t + np.swapaxes(t, -1, -2) + u + np.swapaxes(u, -1, -2)
            dB[..., k] += np.swapaxes(Jo, -1, -2) @ dIw @ Jo
    return B, dB


def christoffel_symbols(model: RobotModel, q: ArrayLike) -> Array:
    """c_ijk (..., n, n, n) = 1/2 (db_ij/dq_k + db_ik/dq_j - db_jk/dq_i) (eq. 7.45)."""
    return _christoffel(inertia_matrix_and_derivative(model, q)[1])


def _christoffel(dB: Array) -> Array:
    # dB[i, j, k] = db_ij/dq_k; the three terms are dB[i,j,k], dB[i,k,j], dB[j,k,i]
    return 0.5 * (dB + np.swapaxes(dB, -1, -2) - np.moveaxis(dB, -1, -3))


def coriolis_matrix(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """C(q, qd) (..., n, n) with c_ij = sum_k c_ijk qd_k (eq. 7.44), so that B_dot - 2C is
    skew-symmetric. See also: RTB ``coriolis``, Pinocchio ``computeCoriolisMatrix``."""
    q, qd = _check_state(model, q, qd)
    with np.errstate(over="ignore", invalid="ignore"):
        C = np.einsum("...ijk,...k->...ij", christoffel_symbols(model, q), qd)
    return finite_result(C, "coriolis_matrix")


def _gravity_lagrangian(model: RobotModel, q: Array) -> Array:
    frames = link_frames(model, q)
    z, p = joint_axes(model, frames)
    g = np.zeros(q.shape)
    for body in _bodies(model, frames):
        if body.mass == 0.0 or body.moved_by == 0:
            continue
        Jp = position_columns(model, z, p, body.com, body.moved_by)
        g -= body.mass * np.einsum("...ij,i->...j", Jp, model.gravity)
    return g


def lagrangian_terms(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> tuple[Array, Array, Array]:
    """Reference (B, C, g) at (q, qd), all from this module's textbook formulas."""
    q, qd = _check_state(model, q, qd)
    B, dB = inertia_matrix_and_derivative(model, q)
    C = np.einsum("...ijk,...k->...ij", _christoffel(dB), qd)
    return B, C, _gravity_lagrangian(model, q)


def kinetic_energy(model: RobotModel, q: ArrayLike, qd: ArrayLike) -> Array:
    """Kinetic energy (...) [J] summed over links and rotors from their own velocities
    (1/2 m v^T v + 1/2 w^T I w, eq. 7.8), not from B: an independent check of B."""
    q, qd = _check_state(model, q, qd)
    frames = link_frames(model, q)
    z, p = joint_axes(model, frames)
    T = np.zeros(q.shape[:-1])
    for body in _bodies(model, frames):
        Jp, Jo = position_columns(model, z, p, body.com, body.moved_by), np.zeros(q.shape[:-1] + (3, model.n))
        for j in range(body.moved_by):
            if model.revolute[j]:
                Jo[..., :, j] = z[..., j, :]
        if body.spin_joint >= 0:
            Jo[..., :, body.spin_joint] = body.gear_ratio * body.spin_axis
        with np.errstate(over="ignore", invalid="ignore"):
            v = np.einsum("...ij,...j->...i", Jp, qd)
            w = np.einsum("...ij,...j->...i", Jo, qd)
            T += 0.5 * body.mass * np.sum(v * v, -1) + 0.5 * np.einsum(
                "...i,...ij,...j->...", w, body.inertia, w
            )
    return finite_result(T, "kinetic_energy")


def potential_energy(model: RobotModel, q: ArrayLike) -> Array:
    """Gravitational potential energy U = -sum m g0^T p_C (...) [J] of links and rotors (eq. 7.22),
    zero at the base-frame origin."""
    q = joint_positions(model, q)
    frames = link_frames(model, q)
    U = np.zeros(q.shape[:-1])
    for body in _bodies(model, frames):
        U -= body.mass * (body.com @ model.gravity)
    return U
