"""Robot description: the frozen :class:`RobotModel` and its YAML loader.

The YAML format is documented in ARCHITECTURE.md and in ``configs/robots/README.md``. Every
error raised while loading names the file, the link (when there is one) and the field.

Frames (standard DH, the textbook's convention): frame i is fixed to link i at its distal joint;
joint i moves about (revolute) or along (prismatic) z_{i-1}. Modified DH (Craig): frame i sits on
joint i, ``a``/``alpha`` of link i are Craig's a_{i-1}/alpha_{i-1}, and joint i acts about z_i.
General (URDF joints, :func:`armgym.dynamics.urdf.load_urdf`): each link carries ``origin``, the
pose in frame i-1 of joint i's frame, whose z axis is the joint axis; frame i is that frame moved by
the joint. All three are handled by writing each link transform as ``pre_i @ joint_i(q_i) @ post_i``
with joint_i = Rot_z(theta_i + q_i) Trans_z(d_i) (or d_i + q_i) and
standard: pre = I, post = Trans_x(a) Rot_x(alpha); modified: pre = Rot_x(alpha) Trans_x(a), post = I;
general: pre = origin, post = I (modified DH is the special case origin = Rot_x(alpha) Trans_x(a)).
The frame ``T_{i-1} @ pre_i`` is joint i's frame: its z axis is the joint axis and it is fixed to
link i-1, which carries rotor i at its origin.

"Base frame" below is the reference frame the robot is mounted in (the world of the envs);
``base`` is the pose of DH frame 0 in it, ``tool`` the pose of the tool frame in frame n.
Gravity, Jacobians and wrenches are all expressed in the base frame.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

Array = NDArray[np.float64]

TASK_ROWS = ("x", "y", "z", "rx", "ry", "rz")
_TOP_KEYS = {
    "name",
    "source",
    "convention",
    "gravity",
    "base",
    "tool",
    "links",
    "notes",
    "task_space",
    "singularities",
}
_TOP_REQUIRED = {"name", "source", "links"}
_LINK_KEYS = {
    "joint",
    "a",
    "alpha",
    "d",
    "theta",
    "mass",
    "com",
    "inertia",
    "motor",
    "friction",
    "limits",
    "name",
}
_LINK_REQUIRED = {"joint", "a", "alpha", "d", "theta", "mass", "com", "inertia", "limits"}
_MOTOR_KEYS = {"mass", "inertia", "gear_ratio"}
_FRICTION_KEYS = {"viscous", "coulomb"}
_LIMIT_KEYS = {"position", "velocity", "torque"}
_POSE_KEYS = {"xyz", "rpy"}
_SINGULARITY_KINDS = {"collinear": 3, "point_on_axis": 2, "parallel_axes": 2}
_MAX_ABS = 1e6  # larger numbers in a robot file are taken as a unit mistake


class RobotFileError(ValueError):
    """A robot YAML file is malformed; the message names file, link and field."""


@dataclass(frozen=True, eq=False)
class Link:
    """One link with its joint (the joint that moves it), rotor and limits. SI units.

    ``com`` [m] and ``inertia`` [kg m^2, about the com] are in frame i (the link's own frame).
    The rotor (``motor_*``) drives this link's joint; it sits on the joint axis and is carried by
    the previous link. Friction is on the joint side.
    """

    joint: str  # "revolute" | "prismatic"
    a: float
    alpha: float
    d: float
    theta: float
    mass: float
    com: Array
    inertia: Array  # (3, 3)
    motor_mass: float = 0.0
    motor_inertia: float = 0.0
    gear_ratio: float = 1.0
    viscous: float = 0.0
    coulomb: float = 0.0
    position_limits: Array = field(default_factory=lambda: np.array([-np.pi, np.pi]))
    velocity_limit: float = np.inf
    torque_limit: float = np.inf
    name: str = ""
    origin: Array | None = None  # (4, 4), convention "general" only: joint i's frame in frame i-1


def _readonly(x: Any) -> Array:
    arr = np.array(x, dtype=np.float64)
    arr.setflags(write=False)
    return arr


CONVENTIONS = ("standard", "modified", "general")


def _rigid_transform(T: Any, label: str) -> Array:
    """``T`` as a (4, 4) float array, checked to be a finite rigid transform (rotation block
    orthonormal with determinant +1 to 1e-9, last row 0 0 0 1); ``ValueError`` naming ``label``."""
    A = np.asarray(T, dtype=np.float64)
    if A.shape != (4, 4) or not np.all(np.isfinite(A)):
        raise ValueError(f"{label}: must be a finite (4, 4) transform, got shape {A.shape}")
    R = A[:3, :3]
    if (
        np.abs(R.T @ R - np.eye(3)).max() > 1e-9
        or abs(np.linalg.det(R) - 1.0) > 1e-9
        or np.abs(A[3] - [0, 0, 0, 1]).max() > 0
    ):
        raise ValueError(
            f"{label}: not a rigid transform (rotation block orthonormal, det +1; last row 0 0 0 1)"
        )
    return A


def _link_pre_post(convention: str, link: Link, i: int) -> tuple[Array, Array]:
    if convention == "general":
        if link.origin is None:
            raise ValueError(f"link {i + 1}: convention 'general' needs its 'origin' transform")
        return _rigid_transform(link.origin, f"link {i + 1} origin"), np.eye(4)
    if link.origin is not None:
        raise ValueError(f"link {i + 1}: 'origin' is for convention 'general', not {convention!r}")
    ca, sa = math.cos(link.alpha), math.sin(link.alpha)
    a = link.a
    rot_trans = np.array([[1, 0, 0, a], [0, ca, -sa, 0], [0, sa, ca, 0], [0, 0, 0, 1.0]])
    if convention == "standard":
        return np.eye(4), rot_trans  # Trans_x(a) Rot_x(alpha) == Rot_x(alpha) Trans_x(a)
    return rot_trans, np.eye(4)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """Immutable description of a serial manipulator; the first argument of every dynamics function.

    Attributes beyond the constructor's are derived arrays (read-only) used by the algorithms:
    ``revolute (n,) bool``, ``pre``/``post (n, 4, 4)``, ``mass (n,)``, ``com (n, 3)``,
    ``inertia (n, 3, 3)``, ``motor_mass``, ``motor_inertia``, ``gear_ratio``, ``viscous``,
    ``coulomb``, ``position_limits (n, 2)``, ``velocity_limits (n,)``, ``torque_limits (n,)``.
    """

    name: str
    links: tuple[Link, ...]
    gravity: Array = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    base: Array = field(default_factory=lambda: np.eye(4))
    tool: Array = field(default_factory=lambda: np.eye(4))
    convention: str = "standard"
    source: str = ""
    task_space: tuple[str, ...] = TASK_ROWS
    singularities: tuple[tuple[str, str, tuple[int, ...]], ...] = ()
    notes: tuple[str, ...] = ()  # what an import left out or assumed (URDF: locked joints, no rotors)

    def __post_init__(self) -> None:
        if self.convention not in CONVENTIONS:
            raise ValueError(f"convention must be one of {CONVENTIONS}, got {self.convention!r}")
        if not self.links:
            raise ValueError("a robot needs at least one link")
        set_ = object.__setattr__
        set_(self, "links", tuple(self.links))
        set_(self, "notes", tuple(self.notes))
        set_(self, "gravity", _readonly(self.gravity))
        set_(self, "base", _readonly(self.base))
        set_(self, "tool", _readonly(self.tool))
        L = self.links
        pre_post = [_link_pre_post(self.convention, lk, i) for i, lk in enumerate(L)]
        derived = {
            "revolute": np.array([lk.joint == "revolute" for lk in L]),
            "pre": np.stack([p for p, _ in pre_post]),
            "post": np.stack([p for _, p in pre_post]),
            "theta0": [lk.theta for lk in L],
            "d0": [lk.d for lk in L],
            "mass": [lk.mass for lk in L],
            "com": np.stack([np.asarray(lk.com, float) for lk in L]),
            "inertia": np.stack([np.asarray(lk.inertia, float) for lk in L]),
            "motor_mass": [lk.motor_mass for lk in L],
            "motor_inertia": [lk.motor_inertia for lk in L],
            "gear_ratio": [lk.gear_ratio for lk in L],
            "viscous": [lk.viscous for lk in L],
            "coulomb": [lk.coulomb for lk in L],
            "position_limits": np.stack([np.asarray(lk.position_limits, float) for lk in L]),
            "velocity_limits": [lk.velocity_limit for lk in L],
            "torque_limits": [lk.torque_limit for lk in L],
        }
        for key, value in derived.items():
            arr = np.array(value)
            arr.setflags(write=False)
            set_(self, key, arr)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.links)

    @property
    def task_rows(self) -> Array:
        """Indices into the 6 Jacobian rows (x, y, z, rx, ry, rz) of the robot's task space."""
        return np.array([TASK_ROWS.index(r) for r in self.task_space])

    @property
    def planar(self) -> bool:
        """True when the task space lies in the base x-y plane (rows among x, y, rz)."""
        return set(self.task_space) <= {"x", "y", "rz"}

    def replace(self, **changes: Any) -> RobotModel:
        """A copy with fields replaced (``dataclasses.replace``); derived arrays are recomputed."""
        return dataclasses.replace(self, **changes)

    def scaled(self, mass: Any = 1.0, friction: Any = 1.0) -> RobotModel:
        """A copy with each link's mass and inertia (rotor mass and inertia included) scaled by
        ``mass`` and its friction by ``friction``: numbers, or one factor per link (n,)."""
        m = np.broadcast_to(np.asarray(mass, float), (self.n,))
        f = np.broadcast_to(np.asarray(friction, float), (self.n,))
        links = tuple(
            dataclasses.replace(
                lk,
                mass=lk.mass * m[i],
                inertia=lk.inertia * m[i],
                motor_mass=lk.motor_mass * m[i],
                motor_inertia=lk.motor_inertia * m[i],
                viscous=lk.viscous * f[i],
                coulomb=lk.coulomb * f[i],
            )
            for i, lk in enumerate(self.links)
        )
        return self.replace(links=links)

    def without_rotor_inertia(self) -> RobotModel:
        """The same robot with the rotors' spin inertia set to zero (pybullet and URDF cannot
        express it); rotor masses stay, as part of the links that carry them."""
        links = tuple(dataclasses.replace(lk, motor_inertia=0.0) for lk in self.links)
        return self.replace(links=links)

    def without_friction(self) -> RobotModel:
        """The same robot with viscous and Coulomb friction set to zero."""
        links = tuple(dataclasses.replace(lk, viscous=0.0, coulomb=0.0) for lk in self.links)
        return self.replace(links=links)

    def __repr__(self) -> str:
        joints = "".join("R" if r else "P" for r in self.revolute)
        return f"RobotModel(name={self.name!r}, n={self.n}, joints={joints}, convention={self.convention!r})"


# --------------------------------------------------------------------------- loading


def library_robots() -> list[str]:
    """Names of the robots shipped in ``armgym.configs/robots``."""
    from armgym.configs import names

    return names("robots")


def load_robot(
    name_or_path: str | Path,
    tip: str | None = None,
    extras: str | Path | dict | None = None,
    check_inertia: bool = True,
) -> RobotModel:
    """Load a robot: a library name (see :func:`library_robots`), a path to a YAML robot file, or
    a path to a URDF (``.urdf``): its serial chain from the root to ``tip``, with ``extras`` (motors,
    friction, limits by joint name) and ``check_inertia`` as in
    :func:`armgym.dynamics.urdf_import.load_urdf`.

    Raises :class:`RobotFileError` (a ``ValueError``) naming file, link and field for a bad file,
    ``FileNotFoundError`` for an unknown name.
    """
    from armgym.configs import read

    if str(name_or_path).lower().endswith(".urdf"):
        from armgym.dynamics.urdf_import import load_urdf

        return load_urdf(name_or_path, tip=tip, extras=extras, check_inertia=check_inertia)
    if tip is not None or extras is not None or not check_inertia:
        raise ValueError("tip, extras and check_inertia apply to URDF files (.urdf) only")

    text, label = read("robots", name_or_path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise RobotFileError(f"{label}: not valid YAML: {err}") from err
    return robot_from_dict(data, label)


def robot_from_dict(data: Any, label: str = "<dict>") -> RobotModel:
    """Build a :class:`RobotModel` from the parsed YAML mapping, validating every field."""
    p = _Parser(label)
    p.mapping(data, "", _TOP_KEYS, _TOP_REQUIRED)
    convention = data.get("convention", "standard")
    if convention not in ("standard", "modified"):
        p.fail("", "convention", f"must be 'standard' or 'modified', got {convention!r}")
    links_raw = data["links"]
    if not isinstance(links_raw, list) or not links_raw:
        p.fail("", "links", "must be a non-empty list")
    links = tuple(p.link(raw, i) for i, raw in enumerate(links_raw))
    task_space = data.get("task_space", list(TASK_ROWS))
    if (
        not isinstance(task_space, list)
        or not task_space
        or any(r not in TASK_ROWS for r in task_space)
        or len(set(task_space)) != len(task_space)
    ):
        p.fail("", "task_space", f"must be a list of distinct names from {list(TASK_ROWS)}")
    singularities = p.singularities(data.get("singularities", {}), len(links))
    name = data["name"]
    if not isinstance(name, str) or not name.isidentifier():
        p.fail("", "name", f"must be an identifier-like string, got {name!r}")
    if not isinstance(data["source"], str) or not data["source"].strip():
        p.fail("", "source", "must be a non-empty string citing where the parameters come from")
    return RobotModel(
        name=name,
        links=links,
        gravity=p.vector(data.get("gravity", [0.0, 0.0, -9.81]), "", "gravity", 3),
        base=p.pose(data.get("base", {}), "base"),
        tool=p.pose(data.get("tool", {}), "tool"),
        convention=convention,
        source=data["source"].strip(),
        task_space=tuple(task_space),
        singularities=singularities,
    )


class _Parser:
    def __init__(self, label: str) -> None:
        self.label = label

    def fail(self, where: str, fld: str, msg: str) -> None:
        loc = f"{where}, " if where else ""
        raise RobotFileError(f"{self.label}: {loc}field '{fld}': {msg}")

    def mapping(self, d: Any, where: str, keys: set[str], required: set[str], fld: str = "") -> None:
        if not isinstance(d, dict):
            if fld:
                self.fail(where, fld, f"must be a mapping, got {type(d).__name__}")
            raise RobotFileError(f"{self.label}: {where or 'top level'} must be a mapping")
        for k in d:
            if k not in keys:
                self.fail(where, f"{fld}.{k}" if fld else str(k), f"unknown key (allowed: {sorted(keys)})")
        for k in sorted(required):
            if k not in d:
                self.fail(where, f"{fld}.{k}" if fld else k, "missing required key")

    def number(
        self, x: Any, where: str, fld: str, lo: float = -_MAX_ABS, hi: float = _MAX_ABS, lo_open: bool = False
    ) -> float:
        if isinstance(x, bool) or not isinstance(x, int | float):
            self.fail(where, fld, f"must be a number, got {type(x).__name__} {x!r}")
        v = float(x)
        if not math.isfinite(v):
            self.fail(where, fld, f"must be finite, got {v}")
        if v < lo or v > hi or (lo_open and v == lo):
            bracket = "(" if lo_open else "["
            self.fail(where, fld, f"must be in {bracket}{lo:g}, {hi:g}], got {v:g}")
        return v

    def vector(self, x: Any, where: str, fld: str, length: int, **kw: Any) -> Array:
        if not isinstance(x, list | tuple) or len(x) != length:
            got = f"length {len(x)}" if isinstance(x, list | tuple) else type(x).__name__
            self.fail(where, fld, f"must be a list of {length} numbers, got {got}")
        return np.array([self.number(v, where, f"{fld}[{i}]", **kw) for i, v in enumerate(x)])

    def pose(self, d: Any, fld: str) -> Array:
        from armgym.dynamics.transforms import transform_from_xyz_rpy

        self.mapping(d, "", _POSE_KEYS, set(), fld)
        xyz = self.vector(d.get("xyz", [0, 0, 0]), "", f"{fld}.xyz", 3)
        rpy = self.vector(d.get("rpy", [0, 0, 0]), "", f"{fld}.rpy", 3)
        return transform_from_xyz_rpy(xyz, rpy)

    def link(self, d: Any, i: int) -> Link:
        where = f"link {i + 1}"
        self.mapping(d, where, _LINK_KEYS, _LINK_REQUIRED)
        joint = d["joint"]
        if joint not in ("revolute", "prismatic"):
            self.fail(where, "joint", f"must be 'revolute' or 'prismatic', got {joint!r}")
        mass = self.number(d["mass"], where, "mass", lo=0.0)
        inertia = self.inertia(d["inertia"], where)
        motor = d.get("motor", {})
        self.mapping(motor, where, _MOTOR_KEYS, set(), "motor")
        friction = d.get("friction", {})
        self.mapping(friction, where, _FRICTION_KEYS, set(), "friction")
        limits = d["limits"]
        self.mapping(limits, where, _LIMIT_KEYS, _LIMIT_KEYS, "limits")
        pos = self.vector(limits["position"], where, "limits.position", 2)
        if not pos[0] < pos[1]:
            self.fail(where, "limits.position", f"needs lower < upper, got {pos.tolist()}")
        return Link(
            joint=joint,
            a=self.number(d["a"], where, "a"),
            alpha=self.number(d["alpha"], where, "alpha"),
            d=self.number(d["d"], where, "d"),
            theta=self.number(d["theta"], where, "theta"),
            mass=mass,
            com=self.vector(d["com"], where, "com", 3),
            inertia=inertia,
            motor_mass=self.number(motor.get("mass", 0.0), where, "motor.mass", lo=0.0),
            motor_inertia=self.number(motor.get("inertia", 0.0), where, "motor.inertia", lo=0.0),
            gear_ratio=self.number(
                motor.get("gear_ratio", 1.0), where, "motor.gear_ratio", lo=0.0, lo_open=True
            ),
            viscous=self.number(friction.get("viscous", 0.0), where, "friction.viscous", lo=0.0),
            coulomb=self.number(friction.get("coulomb", 0.0), where, "friction.coulomb", lo=0.0),
            position_limits=pos,
            velocity_limit=self.number(limits["velocity"], where, "limits.velocity", lo=0.0, lo_open=True),
            torque_limit=self.number(limits["torque"], where, "limits.torque", lo=0.0, lo_open=True),
            name=str(d.get("name", f"link{i + 1}")),
        )

    def inertia(self, x: Any, where: str) -> Array:
        ixx, iyy, izz, ixy, ixz, iyz = self.vector(x, where, "inertia", 6)
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        eig = np.linalg.eigvalsh(I)
        tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
        if eig[0] < -tol:
            self.fail(where, "inertia", f"must be positive semi-definite, eigenvalues {eig.tolist()}")
        if eig[0] + eig[1] < eig[2] - tol:
            self.fail(
                where,
                "inertia",
                f"principal moments {eig.tolist()} violate the triangle inequality I1 + I2 >= I3",
            )
        return I

    def singularities(self, d: Any, n: int) -> tuple[tuple[str, str, tuple[int, ...]], ...]:
        if not isinstance(d, dict):
            self.fail("", "singularities", "must be a mapping name -> {kind: [frame indices]}")
        out = []
        for name, rule in d.items():
            fld = f"singularities.{name}"
            if not isinstance(rule, dict) or len(rule) != 1:
                self.fail("", fld, f"must be one of {sorted(_SINGULARITY_KINDS)} with frame indices")
            ((kind, idx),) = rule.items()
            if kind not in _SINGULARITY_KINDS:
                self.fail("", fld, f"unknown kind {kind!r} (allowed: {sorted(_SINGULARITY_KINDS)})")
            k = _SINGULARITY_KINDS[kind]
            if not (
                isinstance(idx, list)
                and len(idx) == k
                and all(isinstance(j, int) and 0 <= j <= n for j in idx)
            ):
                self.fail("", fld, f"{kind} takes {k} frame indices in [0, {n}], got {idx!r}")
            out.append((str(name), kind, tuple(idx)))
        return tuple(out)
