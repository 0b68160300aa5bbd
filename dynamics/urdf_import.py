"""Import a URDF serial chain as a :class:`RobotModel` (convention ``general``).

The file is parsed with yourdfpy (no meshes loaded). The chain runs from the root link to ``tip``
(by default the only leaf). Each URDF joint is a constant transform (``origin``) followed by a
rotation about, or a translation along, its ``axis``; armgym writes it as ``pre_i Rot_z(q_i)``
(or ``Trans_z(q_i)``) with ``pre_i = origin_i R_a``, where ``R_a`` turns z onto the axis. Frame i is
therefore the URDF frame of joint i's child link turned by ``R_a`` (the same frame when the axis is
+z, as in most URDFs); centres of mass and inertias are expressed in it.

Rigid parts are merged into the moving body that carries them: links on the chain between moving
joints, fixed side branches, and everything below the tip (moving joints there, such as gripper
fingers, are locked at 0 and named in ``model.notes``). Links fixed to the root before the first
moving joint belong to the world and are left out. URDF has no rotor model: the ``extras`` YAML
adds ``motor``, ``friction`` and ``limits`` entries by joint name, with the robot file's schema
(``configs/robots/README.md``); joints it does not name have no rotor, and the notes say so.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from armgym.dynamics.parameters import parallel_axis
from armgym.dynamics.robot import (
    _FRICTION_KEYS,
    _LIMIT_KEYS,
    _MOTOR_KEYS,
    Link,
    RobotFileError,
    RobotModel,
    _Parser,
)

Array = NDArray[np.float64]

_MOVING = ("revolute", "continuous", "prismatic")
_EXTRA_KEYS = {"motor", "friction", "limits"}


class URDFError(RobotFileError):
    """A URDF cannot be turned into a serial-chain model; the message names the joint or link."""


def axis_frame(axis: Array) -> Array:
    """A rotation R (3, 3) whose third column is the unit vector ``axis``: R Rot_z(q) R^T is the
    rotation by q about ``axis``. Axes along +-x, +-y, +-z give exact 0/1 entries, and +z gives
    the identity (frame i is then the URDF link frame itself)."""
    z = axis / np.linalg.norm(axis)
    e = np.eye(3)[int(np.argmin(np.abs(z)))]  # the basis vector least aligned with z, made normal to it
    x = e - np.dot(e, z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass
class _Body:
    """Mass, first moment and inertia about the origin of one frame, summed over merged links."""

    mass: float = 0.0
    moment: Array = field(default_factory=lambda: np.zeros(3))
    inertia: Array = field(default_factory=lambda: np.zeros((3, 3)))
    has_inertial: bool = False

    def add(self, mass: float, com_frame: Array, com: Array, inertia: Array) -> None:
        """Add a body of ``mass`` whose inertia about its com is ``inertia`` in the axes of
        ``com_frame`` (a rotation, (3, 3), in this body's frame) at ``com`` (3,)."""
        self.mass += mass
        self.moment = self.moment + mass * com
        self.inertia = self.inertia + com_frame @ inertia @ com_frame.T + parallel_axis(mass, com)
        self.has_inertial = True

    def com_and_inertia(self) -> tuple[Array, Array]:
        if self.mass <= 0:  # a massless body may still have inertia (the PUMA 560's link 1 has)
            return np.zeros(3), self.inertia
        com = self.moment / self.mass
        return com, self.inertia - parallel_axis(self.mass, com)


class _ExtrasParser(_Parser):
    """The robot file's field checks, raising :class:`URDFError`."""

    def fail(self, where: str, fld: str, msg: str) -> None:
        try:
            super().fail(where, fld, msg)
        except RobotFileError as err:
            raise URDFError(str(err)) from None


def _origin(joint: Any) -> Array:
    return np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)


def _float(value: Any, default: float = 0.0) -> float:
    return default if value is None else float(value)  # yourdfpy keeps <dynamics> values as text


class _Importer:
    def __init__(self, urdf: Any, label: str, check_inertia: bool) -> None:
        self.check_inertia = check_inertia
        self.robot = urdf.robot
        self.label = label
        self.links = {lk.name: lk for lk in self.robot.links}
        self.parent_joint: dict[str, Any] = {}
        self.child_joints: dict[str, list[Any]] = {name: [] for name in self.links}
        for j in self.robot.joints:
            for end in (j.parent, j.child):
                if end not in self.links:
                    self.fail(f"joint '{j.name}' names link '{end}', which the file does not define")
            if j.child in self.parent_joint:
                other = self.parent_joint[j.child].name
                self.fail(
                    f"link '{j.child}' is the child of two joints ('{other}' and '{j.name}'): not a tree"
                )
            self.parent_joint[j.child] = j
            self.child_joints[j.parent].append(j)
        roots = [name for name in self.links if name not in self.parent_joint]
        if len(roots) != 1:
            self.fail(f"the links must form one tree with one root; roots: {roots or 'none (a loop)'}")
        self.root = roots[0]
        self.notes: list[str] = []

    def fail(self, msg: str) -> None:
        raise URDFError(f"{self.label}: {msg}")

    def chain(self, tip: str | None) -> list[Any]:
        """The joints from the root to ``tip``, in order."""
        if tip is None:
            leaves = [name for name, kids in self.child_joints.items() if not kids]
            if len(leaves) != 1:
                self.fail(f"the tree has several leaves, choose one as tip=: {leaves}")
            tip = leaves[0]
        if tip not in self.links:
            self.fail(f"tip link '{tip}' is not in the file; links: {sorted(self.links)}")
        self.tip = tip
        path, link = [], tip
        while link != self.root:
            path.append(self.parent_joint[link])
            link = path[-1].parent
        return path[::-1]

    def check_joint(self, j: Any, where: str) -> None:
        if j.type in ("floating", "planar"):
            self.fail(f"joint '{j.name}' {where} is {j.type}: only revolute, continuous, prismatic, fixed")
        if j.type not in (*_MOVING, "fixed"):
            self.fail(f"joint '{j.name}' {where} has unknown type {j.type!r}")
        if j.mimic is not None and j.type != "fixed":
            self.fail(f"joint '{j.name}' {where} mimics '{j.mimic.joint}': mimic joints are not supported")
        if j.type != "fixed" and not (np.all(np.isfinite(j.axis)) and np.linalg.norm(j.axis) > 1e-12):
            self.fail(f"joint '{j.name}' has a zero or non-finite axis {list(j.axis)}")

    def add_inertial(self, body: _Body, link_name: str, T: Array) -> None:
        """Merge link ``link_name``'s inertial, the link frame being ``T`` in the body frame."""
        inertial = self.links[link_name].inertial
        if inertial is None:
            return
        mass = _float(inertial.mass)
        I = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, float)
        where = f"link '{link_name}' inertial"
        if not (np.isfinite(mass) and mass >= 0):
            self.fail(f"{where}: mass must be a finite number >= 0, got {mass}")
        if not np.all(np.isfinite(I)) or np.abs(I - I.T).max() > 1e-12 * max(1.0, np.abs(I).max()):
            self.fail(f"{where}: inertia must be finite and symmetric, got {I.tolist()}")
        eig = np.linalg.eigvalsh(I)
        tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
        if eig[0] < -tol:
            self.fail(f"{where}: not a physical inertia (principal moments {eig.tolist()} must be >= 0)")
        if eig[0] + eig[1] < eig[2] - tol:
            msg = f"{where}: principal moments {eig.tolist()} violate the triangle inequality I1 + I2 >= I3"
            if self.check_inertia:
                self.fail(f"{msg}, which no rigid body does (check_inertia=False accepts it)")
            self.notes.append(f"{msg} (accepted: check_inertia=False)")
        G = T @ (np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float))
        body.add(mass, G[:3, :3], G[:3, 3], I)

    def merge_rigid(self, body: _Body, link_name: str, T: Array, skip: Any, below_tip: bool) -> None:
        """Merge ``link_name`` (frame ``T`` in the body frame) and what hangs rigidly from it, except
        the joint ``skip`` (the chain's next joint). Below the tip moving joints are locked at 0."""
        self.add_inertial(body, link_name, T)
        for j in self.child_joints[link_name]:
            if j is skip:
                continue
            if j.type != "fixed":
                if not below_tip:
                    self.fail(
                        f"joint '{j.name}' ({j.type}) branches off the chain at link '{link_name}' before "
                        f"the tip '{self.tip}': choose a tip below it, or make it fixed"
                    )
                self.notes.append(f"joint '{j.name}' below the tip is locked at 0 and its links merged")
            else:
                self.check_joint(j, "below the tip" if below_tip else "off the chain")
            self.merge_rigid(body, j.child, T @ _origin(j), None, below_tip)

    def build(self, tip: str | None, extras: dict[str, Any]) -> RobotModel:
        path = self.chain(tip)
        for j in path:
            self.check_joint(j, "on the chain")
        moving = [k for k, j in enumerate(path) if j.type != "fixed"]
        if not moving:
            self.fail(f"the chain from '{self.root}' to '{self.tip}' has no moving joint")
        unknown = sorted(set(extras) - {path[k].name for k in moving})
        if unknown:
            self.fail(f"extras name joints that are not moving joints of the chain: {unknown}")
        world = [self.root] + [j.child for j in path[: moving[0]]]
        side = [j.name for name in world for j in self.child_joints[name] if j not in path]
        if side:
            self.notes.append(
                f"joints branching off the world side (before the first moving joint) are left out: {side}"
            )
        W = np.eye(4)  # the frame of the next moving joint's parent link, in frame i-1
        for j in path[: moving[0]]:
            W = W @ _origin(j)
        p = _ExtrasParser(self.label)
        links = []
        for idx, k in enumerate(moving):
            j = path[k]
            Ra = np.eye(4)
            Ra[:3, :3] = axis_frame(np.asarray(j.axis, float))
            pre = W @ _origin(j) @ Ra
            end = moving[idx + 1] if idx + 1 < len(moving) else len(path)
            body, T = _Body(), Ra.T.copy()  # T: the frame of link path[m].child in frame i
            for m in range(k, end):
                if m > k:
                    T = T @ _origin(path[m])
                name = path[m].child
                nxt = path[m + 1] if m + 1 < len(path) else None
                self.merge_rigid(body, name, T, nxt, below_tip=name == self.tip)
            if not body.has_inertial:
                self.fail(
                    f"link '{j.child}' (moved by joint '{j.name}') has no <inertial>, "
                    "nor has any link fixed to it"
                )
            W = T
            links.append(self.link(j, body, pre, extras.get(j.name, {}), p))
        rotorless = [path[k].name for k in moving if "motor" not in extras.get(path[k].name, {})]
        if rotorless:
            self.notes.append(f"no rotor model (URDF has none; add one with extras) for joints {rotorless}")
        name = re.sub(r"\W", "_", self.robot.name or "urdf_robot")
        return RobotModel(
            name=name if name.isidentifier() else f"urdf_{name}",
            links=tuple(links),
            tool=W,
            convention="general",
            source=f"URDF {self.label} (root '{self.root}', tip '{self.tip}')",
            notes=tuple(self.notes),
        )

    def link(self, j: Any, body: _Body, pre: Array, extra: Any, p: _Parser) -> Link:
        where = f"joint '{j.name}'"
        p.mapping(extra, f"extras {where}", _EXTRA_KEYS, set())
        motor = extra.get("motor", {})
        p.mapping(motor, where, _MOTOR_KEYS, set(), "motor")
        friction = extra.get("friction", {})
        p.mapping(friction, where, _FRICTION_KEYS, set(), "friction")
        limits = extra.get("limits", {})
        p.mapping(limits, where, _LIMIT_KEYS, set(), "limits")
        lim = j.limit
        if "position" in limits:
            pos = p.vector(limits["position"], where, "limits.position", 2)
        elif j.type == "continuous":
            pos = np.array([-np.inf, np.inf])
        else:
            pos = np.array([_float(getattr(lim, "lower", None)), _float(getattr(lim, "upper", None))])
        if not pos[0] < pos[1]:
            self.fail(f"{where}: position limits need lower < upper, got {pos.tolist()} (set them in extras)")

        def positive_limit(key: str, urdf_value: Any, what: str) -> float:
            if key in limits:
                return p.number(limits[key], where, f"limits.{key}", lo=0.0, lo_open=True)
            v = _float(urdf_value)
            if not (np.isfinite(v) and v > 0):
                self.fail(
                    f"{where}: <limit {what}> must be > 0, got {urdf_value!r} (set limits.{key} in extras)"
                )
            return v

        com, inertia = body.com_and_inertia()
        dyn = j.dynamics
        return Link(
            joint="prismatic" if j.type == "prismatic" else "revolute",
            a=0.0,
            alpha=0.0,
            d=0.0,
            theta=0.0,
            mass=body.mass,
            com=com,
            inertia=inertia,
            motor_mass=p.number(motor.get("mass", 0.0), where, "motor.mass", lo=0.0),
            motor_inertia=p.number(motor.get("inertia", 0.0), where, "motor.inertia", lo=0.0),
            gear_ratio=p.number(
                motor.get("gear_ratio", 1.0), where, "motor.gear_ratio", lo=0.0, lo_open=True
            ),
            viscous=p.number(
                friction.get("viscous", _float(getattr(dyn, "damping", None))),
                where,
                "friction.viscous",
                lo=0.0,
            ),
            coulomb=p.number(
                friction.get("coulomb", _float(getattr(dyn, "friction", None))),
                where,
                "friction.coulomb",
                lo=0.0,
            ),
            position_limits=pos,
            velocity_limit=positive_limit("velocity", getattr(lim, "velocity", None), "velocity"),
            torque_limit=positive_limit("torque", getattr(lim, "effort", None), "effort"),
            name=j.child,
            origin=pre,
        )


def load_urdf(
    path: str | Path,
    tip: str | None = None,
    extras: str | Path | dict | None = None,
    check_inertia: bool = True,
) -> RobotModel:
    """The serial chain of the URDF at ``path``, from its root link to ``tip`` (default: the only
    leaf), as a :class:`RobotModel` with convention ``general``; see the module docstring.

    ``extras``: a YAML file (or its parsed mapping) ``{joint name: {motor: ..., friction: ...,
    limits: ...}}`` with the robot file's fields; its entries override the URDF's ``<dynamics>``
    and ``<limit>``. ``check_inertia=False`` accepts inertias that break the triangle inequality
    (some published URDFs have them; they are named in ``model.notes``); negative ones never.
    Raises :class:`URDFError` (a ``ValueError``) naming the joint or link.
    """
    import yourdfpy

    label = str(path)
    if not Path(path).is_file():
        raise FileNotFoundError(f"URDF file not found: {path}")
    try:
        urdf = yourdfpy.URDF.load(
            str(path),
            load_meshes=False,
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_collision_meshes=False,
        )
    except Exception as err:  # lxml's and yourdfpy's parse errors have no common base
        raise URDFError(f"{label}: not a readable URDF: {err}") from err
    if isinstance(extras, str | Path):
        extras_label = str(extras)
        try:
            extras = yaml.safe_load(Path(extras).read_text()) or {}
        except yaml.YAMLError as err:
            raise URDFError(f"{extras_label}: not valid YAML: {err}") from err
    extras = {} if extras is None else extras
    if not isinstance(extras, dict):
        raise URDFError(f"{label}: extras must be a mapping joint name -> {{motor, friction, limits}}")
    return _Importer(urdf, label, check_inertia).build(tip, extras)
