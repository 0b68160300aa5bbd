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

import re
import xml.etree.ElementTree as ET

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.parameters import augmented_bodies
from armgym.dynamics.robot import RobotModel
from armgym.dynamics.rotations import matrix_to_rpy

Array = NDArray[np.float64]


def _num(v: float) -> str:
    return f"{v:.17g}"


def _origin(parent: ET.Element, T: Array) -> None:
    xyz = " ".join(_num(v) for v in T[:3, 3])
    rpy = " ".join(_num(v) for v in matrix_to_rpy(T[:3, :3]))
    ET.SubElement(parent, "origin", xyz=xyz, rpy=rpy)


def _joint_motion_at_zero(theta: float, d: float) -> Array:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, d], [0, 0, 0, 1.0]])


def _inertial(link: ET.Element, mass: float, com: Array, Ic: Array, frame: Array) -> None:
    """<inertial> of a body of ``mass`` with centre of mass ``com`` and inertia ``Ic`` about it
    (both in ``frame`` axes), written in the URDF link whose frame ``frame`` is expressed in. A
    massless body gets an explicit zero inertial: without one, URDF readers such as pybullet
    assume a 1 kg body."""
    T = frame.copy()
    T[:3, 3] = frame[:3, :3] @ com + frame[:3, 3]
    inertial = ET.SubElement(link, "inertial")
    _origin(inertial, T)
    ET.SubElement(inertial, "mass", value=_num(mass))
    values = {
        "ixx": Ic[0, 0],
        "iyy": Ic[1, 1],
        "izz": Ic[2, 2],
        "ixy": Ic[0, 1],
        "ixz": Ic[0, 2],
        "iyz": Ic[1, 2],
    }
    ET.SubElement(inertial, "inertia", {k: _num(v) for k, v in values.items()})


def to_urdf(model: RobotModel) -> str:
    """URDF text of ``model``: links ``base``, ``link1``..``linkN``, ``tool``; joints ``joint1``..``jointN``
    (revolute or prismatic, with position, velocity and effort limits) and ``tool_joint`` (fixed).
    Built with :mod:`xml.etree.ElementTree` (attribute values escaped by it; "--" runs in the
    comments, which XML forbids, collapsed)."""
    n = model.n
    mass, com, inertia = augmented_bodies(model)
    robot = ET.Element("robot", name=model.name)

    def comment(text: str) -> ET.Comment:  # ElementTree writes comments as given; "--" is invalid
        return ET.Comment(re.sub(r"-{2,}", "-", text))

    robot.append(comment(f" armgym export of {model.name}; source: {model.source} "))
    if np.any(model.motor_inertia > 0):
        robot.append(comment(" rotor spin inertias (I_m k_r) are not expressible in URDF and are omitted "))
    zero = np.zeros(3)
    _inertial(ET.SubElement(robot, "link", name="base"), 0.0, zero, np.zeros((3, 3)), np.eye(4))
    prev_post = model.base
    for i, link in enumerate(model.links):
        origin = prev_post @ model.pre[i] @ _joint_motion_at_zero(link.theta, link.d)
        kind = "revolute" if model.revolute[i] else "prismatic"
        lo, hi = model.position_limits[i]
        joint = ET.SubElement(robot, "joint", name=f"joint{i + 1}", type=kind)
        ET.SubElement(joint, "parent", link="base" if i == 0 else f"link{i}")
        ET.SubElement(joint, "child", link=f"link{i + 1}")
        _origin(joint, origin)
        ET.SubElement(joint, "axis", xyz="0 0 1")
        limits = {
            "lower": lo,
            "upper": hi,
            "effort": model.torque_limits[i],
            "velocity": model.velocity_limits[i],
        }
        ET.SubElement(joint, "limit", {k: _num(v) for k, v in limits.items()})
        ET.SubElement(joint, "dynamics", damping="0", friction="0")
        body = ET.SubElement(robot, "link", name=f"link{i + 1}")
        _inertial(body, mass[i], com[i], inertia[i], model.post[i])
        prev_post = model.post[i]
    joint = ET.SubElement(robot, "joint", name="tool_joint", type="fixed")
    ET.SubElement(joint, "parent", link=f"link{n}")
    ET.SubElement(joint, "child", link="tool")
    _origin(joint, prev_post @ model.tool)
    _inertial(ET.SubElement(robot, "link", name="tool"), 0.0, zero, np.zeros((3, 3)), np.eye(4))
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"
