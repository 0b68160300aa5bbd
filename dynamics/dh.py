"""Standard Denavit-Hartenberg parameters of any serial model (Siciliano et al. 2009, sec. 2.8.2).

:func:`to_dh` places the DH frames by the textbook's rules on the joint axes of the model at q = 0:
z_{i-1} along joint i's axis (in the joint's positive sense, so q keeps its sign), x_i along the
common normal of axes i and i+1 (through frame i-1's origin when they are parallel, along
+-z_{i-1} x z_i, the sign nearer x_{i-1}, when they intersect), frame n at the tool point with
z_n as near the tool's z as DH allows. The constant parts of
each joint's motion become the DH offsets theta_i and d_i; whatever is left at the ends becomes the
``base`` and ``tool`` transforms. Every link's centre of mass and inertia are re-expressed in its DH
frame, and each rotor's mass is folded into the link that carries it (a DH frame origin is not the
URDF joint origin); rotor spin inertias and gear ratios carry over unchanged.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.kinematics import link_frames
from armgym.dynamics.parameters import augmented_bodies
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]

_EPS = 1e-12  # [m] and [rad]: below this, axes count as intersecting or parallel


class NotDHError(ValueError):
    """The model's chain admits no standard DH description under the requested constraint."""


def _angle(a: Array, b: Array, about: Array) -> float:
    """Signed angle from unit vector a to unit vector b about the unit vector ``about`` (normal to both)."""
    return float(np.arctan2(np.dot(np.cross(a, b), about), np.dot(a, b)))


def _dh_frame(z: Array, x: Array, o: Array) -> Array:
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, o
    return T


def _normal(z_prev: Array, o_prev: Array, x_prev: Array, z: Array, c: Array) -> tuple[Array, Array]:
    """(x_i, O_i): the common normal of the line (o_prev, z_prev) and the line (c, z), its foot on
    the second line; for parallel lines the normal through ``o_prev``, for coincident ones
    ``x_prev`` at ``o_prev``'s foot."""
    w = o_prev - c
    n = np.cross(z_prev, z)
    if np.linalg.norm(n) > _EPS:  # skew or intersecting: the closest points of the two lines
        b, d, e = np.dot(z_prev, z), np.dot(z_prev, w), np.dot(z, w)
        den = 1.0 - b * b
        s, t = (b * e - d) / den, (e - b * d) / den
        P, Q = o_prev + s * z_prev, c + t * z
        gap = Q - P
        if np.linalg.norm(gap) > _EPS:
            return gap / np.linalg.norm(gap), Q
        x = n / np.linalg.norm(n)  # intersecting: +-z_{i-1} x z_i, the sign nearer x_{i-1}
        return (x if np.dot(x, x_prev) >= 0 else -x), Q
    Q = c + np.dot(o_prev - c, z) * z  # parallel: the foot of o_prev on the second line
    gap = Q - o_prev
    gap = gap - np.dot(gap, z_prev) * z_prev
    if np.linalg.norm(gap) > _EPS:
        return gap / np.linalg.norm(gap), Q
    return x_prev, Q


def _last_frame(z_prev: Array, o_prev: Array, x_prev: Array, tool: Array) -> tuple[Array, Array, Array]:
    """(x_n, z_n, O_n): frame n at the tool point, x_n normal to z_{n-1} towards it (the tool's x
    made normal to z_{n-1} when the point is on that axis), z_n the tool's z made normal to x_n."""
    p = tool[:3, 3] - o_prev
    radial = p - np.dot(p, z_prev) * z_prev
    if np.linalg.norm(radial) > _EPS:
        x = radial / np.linalg.norm(radial)
    else:
        x = tool[:3, 0] - np.dot(tool[:3, 0], z_prev) * z_prev
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-6 else x_prev
    z = tool[:3, 2] - np.dot(tool[:3, 2], x) * x
    z = z / np.linalg.norm(z) if np.linalg.norm(z) > 1e-6 else np.cross(x, z_prev)
    return x, z, tool[:3, 3]


def to_dh(model: RobotModel, keep_base: bool = False) -> RobotModel:
    """The same robot described by standard DH parameters (``convention="standard"``): the same
    joint coordinates, tool pose, Jacobian and dynamics to round-off.

    Every serial chain of revolute and prismatic joints has a DH description once the base and tool
    transforms are free (the textbook's construction always applies). With ``keep_base=True`` DH
    frame 0 must be the model's frame 0, which needs joint 1's axis to be its z axis; a
    :class:`NotDHError` names joint 1 otherwise.
    """
    n = model.n
    frames = link_frames(model, np.zeros(n))  # in the base (world) frame; frames[0] = model.base
    joints = frames[:-1] @ model.pre  # joint i's frame at q = 0 (z = its axis), carried by link i-1
    to0 = np.linalg.inv(model.base)
    joints = to0 @ joints  # everything in the model's frame 0
    bodies = to0 @ frames
    z1, c1 = joints[0][:3, 2], joints[0][:3, 3]
    on_axis = np.linalg.norm(z1 - [0, 0, 1]) < 1e-9 and np.linalg.norm(c1[:2]) < 1e-9
    if keep_base and not on_axis:
        name = model.links[0].name or "1"
        raise NotDHError(
            f"joint 1 ('{name}') moves about {np.round(z1, 6).tolist()} through {np.round(c1, 6).tolist()}: "
            "DH frame 0 needs it on its z axis (keep_base=False puts the difference into base)"
        )
    if on_axis:
        D = [np.eye(4)]
    else:  # frame 0 on joint 1's axis, its x the old x made normal to the axis where it can be
        x = np.array([1.0, 0, 0]) - z1[0] * z1
        if np.linalg.norm(x) < 1e-6:
            x = np.array([0, 1.0, 0]) - z1[1] * z1
        D = [_dh_frame(z1, x / np.linalg.norm(x), c1 + np.dot(-c1, z1) * z1)]
    params = []
    for i in range(n):
        z_prev, x_prev, o_prev = D[i][:3, 2], D[i][:3, 0], D[i][:3, 3]
        if i + 1 < n:
            z = joints[i + 1][:3, 2]
            x, o = _normal(z_prev, o_prev, x_prev, z, joints[i + 1][:3, 3])
        else:
            x, z, o = _last_frame(z_prev, o_prev, x_prev, bodies[n] @ model.tool)
        D.append(_dh_frame(z, x, o))
        params.append(
            {
                "theta": _angle(x_prev, x, z_prev),
                "d": float(np.dot(o - o_prev, z_prev)),
                "a": float(np.dot(o - o_prev, x)),
                "alpha": _angle(z_prev, z, x),
            }
        )
    links = []
    mass, com, inertia = augmented_bodies(model)  # each link with the rotor mass it carries
    for i, lk in enumerate(model.links):
        X = np.linalg.solve(D[i + 1], bodies[i + 1])  # model frame i in DH frame i (constant)
        links.append(
            dataclasses.replace(
                lk,
                **params[i],
                mass=mass[i],
                com=X[:3, :3] @ com[i] + X[:3, 3],
                inertia=X[:3, :3] @ inertia[i] @ X[:3, :3].T,
                motor_mass=0.0,
                origin=None,
            )
        )
    tool = np.linalg.solve(D[n], bodies[n] @ model.tool)
    return model.replace(
        links=tuple(links),
        convention="standard",
        base=model.base @ D[0],
        tool=tool,
        notes=(*model.notes, "DH parameters from to_dh: rotor masses folded into the links that carry them"),
    )
