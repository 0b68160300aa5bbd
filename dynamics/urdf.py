"""Export a :class:`RobotModel` as URDF, inertials included (for pybullet, Pinocchio, viewers).

Each DH link transform pre_i Rot_z(theta_i + q_i) Trans_z(d_i) post_i becomes a URDF joint whose
origin is (post_{i-1}) pre_i Rot_z(theta_i) Trans_z(d_i) and whose axis is z; the URDF link after
joint i therefore sits at joint i's frame, and post_i is folded into its inertial origin and into
the next joint's origin. The base transform goes into the first joint, the tool transform into a
fixed joint to a massless ``tool`` link.

Link inertials are those of the augmented links (link i plus the mass of rotor i+1 it carries).
URDF cannot express the rotors' spin inertia (I_m with gear ratio k_r), so it is left out and
named in a comment: compare against ``model.without_rotor_inertia()``. Friction is not exported
(``<dynamics damping="0" friction="0">``).
"""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.parameters import PARAMETERS_PER_JOINT, dynamic_parameters
from armgym.dynamics.robot import RobotModel
from armgym.dynamics.rotations import matrix_to_rpy

Array = NDArray[np.float64]


# an explicit zero inertial: without one, URDF readers such as pybullet assume a 1 kg body
_MASSLESS = '<inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>'


def _origin(T: Array) -> str:
    xyz = " ".join(f"{v:.17g}" for v in T[:3, 3])
    rpy = " ".join(f"{v:.17g}" for v in matrix_to_rpy(T[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _joint_motion_at_zero(theta: float, d: float) -> Array:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, d], [0, 0, 0, 1.0]])


def _inertial(mass: float, h: Array, Ibar: Array, frame: Array) -> str:
    """<inertial> of a body with mass, first moment h and inertia Ibar about ``frame``'s origin
    (both in ``frame`` axes), written in the URDF link whose frame ``frame`` is expressed in."""
    com = h / mass if mass > 0 else np.zeros(3)
    Ic = Ibar - mass * (np.dot(com, com) * np.eye(3) - np.outer(com, com))
    T = frame.copy()
    T[:3, 3] = frame[:3, :3] @ com + frame[:3, 3]
    attrs = "ixx iyy izz ixy ixz iyz".split()
    vals = [Ic[0, 0], Ic[1, 1], Ic[2, 2], Ic[0, 1], Ic[0, 2], Ic[1, 2]]
    inertia = " ".join(f'{a}="{v:.17g}"' for a, v in zip(attrs, vals, strict=True))
    return f'    <inertial>{_origin(T)}<mass value="{mass:.17g}"/><inertia {inertia}/></inertial>\n'


def to_urdf(model: RobotModel) -> str:
    """URDF text of ``model``: links ``base``, ``link1``..``linkN``, ``tool``; joints ``joint1``..``jointN``
    (revolute or prismatic, with position, velocity and effort limits) and ``tool_joint`` (fixed)."""
    n = model.n
    pi = dynamic_parameters(model).reshape(n, PARAMETERS_PER_JOINT)
    name = quoteattr(model.name)
    out = ['<?xml version="1.0"?>\n', f"<robot name={name}>\n"]
    source = escape(model.source).replace("--", "-")
    out.append(f"  <!-- armgym export of {escape(model.name)}; source: {source} -->\n")
    if np.any(model.motor_inertia > 0):
        out.append("  <!-- rotor spin inertias (I_m k_r) are not expressible in URDF and are omitted -->\n")
    out.append(f'  <link name="base">{_MASSLESS}</link>\n')
    prev_post = model.base
    for i, link in enumerate(model.links):
        origin = prev_post @ model.pre[i] @ _joint_motion_at_zero(link.theta, link.d)
        kind = "revolute" if model.revolute[i] else "prismatic"
        lo, hi = model.position_limits[i]
        parent = "base" if i == 0 else f"link{i}"
        out.append(f'  <joint name="joint{i + 1}" type="{kind}">\n')
        out.append(f'    <parent link="{parent}"/><child link="link{i + 1}"/>\n')
        out.append(f'    {_origin(origin)}<axis xyz="0 0 1"/>\n')
        out.append(
            f'    <limit lower="{lo:.17g}" upper="{hi:.17g}" effort="{model.torque_limits[i]:.17g}"'
            f' velocity="{model.velocity_limits[i]:.17g}"/>\n'
        )
        out.append('    <dynamics damping="0" friction="0"/>\n  </joint>\n')
        m, h = pi[i, 0], pi[i, 1:4]
        ixx, iyy, izz, ixy, ixz, iyz = pi[i, 4:10]
        Ibar = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        out.append(f'  <link name="link{i + 1}">\n')
        out.append(_inertial(m, h, Ibar, model.post[i]))
        out.append("  </link>\n")
        prev_post = model.post[i]
    out.append('  <joint name="tool_joint" type="fixed">\n')
    out.append(f'    <parent link="link{n}"/><child link="tool"/>\n')
    out.append(f"    {_origin(prev_post @ model.tool)}\n  </joint>\n")
    out.append(f'  <link name="tool">{_MASSLESS}</link>\n</robot>\n')
    return "".join(out)
