"""Cross-check of the model against pybullet on the same robot exported to URDF.

pybullet is an independent implementation (Featherstone's algorithms in Bullet), so agreement to
round-off on the quantities below is strong evidence that kinematics and dynamics are right.
pybullet has neither rotor spin inertia nor our joint friction: both sides use
``model.without_rotor_inertia().without_friction()`` (the rotor terms are checked against the
textbook's closed forms in the test suite instead).

Compared at seeded random states: the pose of every link frame (``getLinkState``), the geometric
Jacobian at the tool (``calculateJacobian``), the mass matrix (``calculateMassMatrix``), inverse
dynamics (``calculateInverseDynamics``), the external-force path (a force applied at the tool with
``applyExternalForce`` against our -J^T h through one ``stepSimulation``), and a simulated
trajectory under the same torque sequence and time step (``stepSimulation`` against our
semi-implicit Euler integrator, the scheme Bullet's multibody uses).

pybullet crashes on numpy arrays in several calls with numpy 2: every argument is a list.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armgym.benchmarks.tables import markdown_table
from armgym.dynamics import (
    RobotModel,
    forward_dynamics,
    geometric_jacobian,
    inertia_matrix,
    inverse_dynamics,
    library_robots,
    link_frames,
    load_robot,
    quaternion_to_matrix,
    rotation_log,
    step,
    to_urdf,
)

Array = NDArray[np.float64]

#: Tolerances on max |ours - pybullet| / max(1, max |pybullet|), per quantity, and why.
TOLERANCES = {
    # getLinkState reports poses in single precision (seen: a quaternion of norm 1 + 1.6e-8,
    # positions off by float32 rounding); its mass matrix and inverse dynamics, which use the same
    # kinematics internally in double precision, agree to 1e-14
    "link poses": 1e-6,
    "jacobian": 1e-7,
    "mass matrix": 1e-8,
    "inverse dynamics": 1e-8,
    # one stepSimulation is qd += dt qdd(q, qd); the same formula on our side, so round-off only
    "external force": 1e-7,
    # same scheme and step on both sides; differences are round-off amplified along the motion
    "trajectory": 1e-6,
}


@dataclass(frozen=True)
class CheckRow:
    robot: str
    quantity: str
    max_abs: float
    max_rel: float
    tolerance: float

    @property
    def passed(self) -> bool:
        return self.max_rel <= self.tolerance


class PybulletRobot:
    """A model loaded into its own pybullet DIRECT client, with motors and damping disabled."""

    def __init__(self, model: RobotModel) -> None:
        import pybullet as p

        self.p, self.model, self.n = p, model, model.n
        self.cid = p.connect(p.DIRECT)
        fd, self.path = tempfile.mkstemp(suffix=".urdf", prefix=f"armgym_{model.name}_")
        with os.fdopen(fd, "w") as fh:
            fh.write(to_urdf(model))
        self.body = p.loadURDF(
            self.path, useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.cid
        )
        p.setGravity(*model.gravity.tolist(), physicsClientId=self.cid)
        joints = list(range(self.n))
        p.setJointMotorControlArray(
            self.body, joints, p.VELOCITY_CONTROL, forces=[0.0] * self.n, physicsClientId=self.cid
        )
        for link in range(-1, p.getNumJoints(self.body, physicsClientId=self.cid)):
            p.changeDynamics(
                self.body,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                maxJointVelocity=1e6,
                physicsClientId=self.cid,
            )

    def close(self) -> None:
        self.p.disconnect(self.cid)
        os.unlink(self.path)

    def __enter__(self) -> PybulletRobot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_state(self, q: Array, qd: Array) -> None:
        for j in range(self.n):
            self.p.resetJointState(self.body, j, float(q[j]), float(qd[j]), physicsClientId=self.cid)

    def state(self) -> tuple[Array, Array]:
        st = self.p.getJointStates(self.body, list(range(self.n)), physicsClientId=self.cid)
        return np.array([s[0] for s in st]), np.array([s[1] for s in st])

    def link_poses(self, q: Array) -> Array:
        """World poses (n+1, 4, 4) of URDF links 1..n (joint frames) and the tool."""
        self.set_state(q, np.zeros(self.n))
        out = np.zeros((self.n + 1, 4, 4))
        for link in range(self.n + 1):
            st = self.p.getLinkState(self.body, link, computeForwardKinematics=True, physicsClientId=self.cid)
            x, y, z, w = st[5]
            out[link, :3, :3] = quaternion_to_matrix(np.array([w, x, y, z]) / np.linalg.norm([w, x, y, z]))
            out[link, :3, 3] = st[4]
            out[link, 3, 3] = 1.0
        return out

    def jacobian(self, q: Array) -> Array:
        zeros = [0.0] * self.n
        lin, ang = self.p.calculateJacobian(
            self.body, self.n, [0.0, 0.0, 0.0], q.tolist(), zeros, zeros, physicsClientId=self.cid
        )
        return np.vstack([np.array(lin), np.array(ang)])

    def mass_matrix(self, q: Array) -> Array:
        return np.array(self.p.calculateMassMatrix(self.body, q.tolist(), physicsClientId=self.cid))

    def inverse_dynamics(self, q: Array, qd: Array, qdd: Array) -> Array:
        return np.array(
            self.p.calculateInverseDynamics(
                self.body, q.tolist(), qd.tolist(), qdd.tolist(), physicsClientId=self.cid
            )
        )

    def step(self, tau: Array, dt: float, force: Array | None = None, at: Array | None = None) -> None:
        p = self.p
        p.setTimeStep(dt, physicsClientId=self.cid)
        p.setJointMotorControlArray(
            self.body, list(range(self.n)), p.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=self.cid
        )
        if force is not None:
            p.applyExternalForce(
                self.body, self.n, force.tolist(), at.tolist(), p.WORLD_FRAME, physicsClientId=self.cid
            )
        p.stepSimulation(physicsClientId=self.cid)


def _our_link_poses(model: RobotModel, q: Array) -> Array:
    """Our poses of the URDF links: joint frames T_{i-1} pre_i Rz(theta_i + q_i) Tz(d_i), and the tool."""
    F = link_frames(model, q)
    out = np.zeros((model.n + 1, 4, 4))
    for i in range(model.n):
        # the URDF link after joint i sits at frame i with post_i undone
        out[i] = F[i + 1] @ np.linalg.inv(model.post[i])
    out[model.n] = F[-1] @ model.tool
    return out


def _pose_error(A: Array, B: Array) -> float:
    """Max over frames of the position error [m] and the rotation angle between them [rad]."""
    dp = np.abs(A[..., :3, 3] - B[..., :3, 3]).max()
    dR = np.linalg.norm(rotation_log(A[..., :3, :3] @ np.swapaxes(B[..., :3, :3], -1, -2)), axis=-1)
    return float(max(dp, dR.max()))


def _random_states(model: RobotModel, rng: np.random.Generator, k: int) -> tuple[Array, Array, Array]:
    lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
    lo = np.where(model.revolute, np.maximum(lo, -np.pi), lo)
    hi = np.where(model.revolute, np.minimum(hi, np.pi), hi)
    q = rng.uniform(lo, hi, (k, model.n))
    scale = np.minimum(model.velocity_limits, 2.0)
    return q, rng.normal(size=(k, model.n)) * scale, rng.normal(size=(k, model.n)) * 2 * scale


def crosscheck(
    model: RobotModel,
    states: int = 20,
    seed: int = 0,
    steps: int = 200,
    dt: float = 1e-3,
    urdf_model: RobotModel | None = None,
) -> list[CheckRow]:
    """Compare ``model`` (rotor inertia and friction removed) with pybullet; one row per quantity.

    pybullet loads the URDF of ``urdf_model`` (default: ``model`` itself); passing another model
    there is how a test shows that a wrong model fails the check.
    """
    m = model.without_rotor_inertia().without_friction()
    ref = m if urdf_model is None else urdf_model.without_rotor_inertia().without_friction()
    rng = np.random.default_rng(seed)
    Q, QD, QDD = _random_states(m, rng, states)
    errs: dict[str, list[tuple[float, float]]] = {k: [] for k in TOLERANCES}

    def record(name: str, ours: Array, theirs: Array) -> None:
        a = float(np.abs(ours - theirs).max())
        errs[name].append((a, a / max(1.0, float(np.abs(theirs).max()))))

    with PybulletRobot(ref) as pb:
        for q, qd, qdd in zip(Q, QD, QDD, strict=True):
            e = _pose_error(_our_link_poses(m, q), pb.link_poses(q))
            errs["link poses"].append((e, e))
            record("jacobian", geometric_jacobian(m, q), pb.jacobian(q))
            record("mass matrix", inertia_matrix(m, q), pb.mass_matrix(q))
            record("inverse dynamics", inverse_dynamics(m, q, qd, qdd), pb.inverse_dynamics(q, qd, qdd))
            # external force F applied on the tool: the tool exerts h = -F on the environment
            tau = inverse_dynamics(m, q, qd, np.zeros(m.n)) + rng.normal(size=m.n)
            F = rng.normal(size=3) * 10.0
            at = (link_frames(m, q)[-1] @ m.tool)[:3, 3]
            pb.set_state(q, qd)
            h = np.concatenate([-F, np.zeros(3)])
            step_dt = 1e-4
            pb.step(tau, step_dt, force=F, at=at)
            qdd_pb = (pb.state()[1] - qd) / step_dt
            record("external force", forward_dynamics(m, q, qd, tau, h), qdd_pb)
        # trajectory under a smooth torque sequence around gravity compensation, started mid-range:
        # pybullet enforces the URDF joint limits in stepSimulation, we do not
        lo, hi = m.position_limits[:, 0], m.position_limits[:, 1]
        q = np.clip(0.5 * (lo + hi) + 0.2 * rng.normal(size=m.n), lo, hi)
        qd = np.zeros(m.n)
        pb.set_state(q, qd)
        # accelerations of a few rad/s^2 (m/s^2): a mild motion that stays well conditioned
        amp = rng.normal(size=m.n) * 2.0 * np.diag(inertia_matrix(m, q))
        ours_q, ours_qd = q.copy(), qd.copy()
        traj_ours, traj_pb = [], []
        for k in range(steps):
            tau = inverse_dynamics(m, ours_q, np.zeros(m.n), np.zeros(m.n)) + amp * np.sin(2 * np.pi * k * dt)
            pb.step(tau, dt)
            ours_q, ours_qd, _, _ = step(m, ours_q, ours_qd, tau, dt)
            traj_ours.append(np.concatenate([ours_q, ours_qd]))
            traj_pb.append(np.concatenate(pb.state()))
        record("trajectory", np.array(traj_ours), np.array(traj_pb))
    rows = []
    for name, vals in errs.items():
        a = np.array(vals)
        rows.append(CheckRow(model.name, name, float(a[:, 0].max()), float(a[:, 1].max()), TOLERANCES[name]))
    return rows


def format_table(rows: list[CheckRow]) -> str:
    cells = [
        [r.robot, r.quantity, f"{r.max_abs:.2e}", f"{r.max_rel:.2e}", f"{r.tolerance:.0e}"]
        + ["yes" if r.passed else "NO"]
        for r in rows
    ]
    header = ["robot", "quantity", "max abs err", "max rel err", "tolerance", "pass"]
    return markdown_table(header, cells, left=2)


def main(args: argparse.Namespace) -> int:
    names = library_robots() if args.robot == "all" else [args.robot]
    rows: list[CheckRow] = []
    from tqdm import tqdm

    for name in tqdm(names, desc="crosscheck", unit="robot", leave=False):
        rows += crosscheck(load_robot(name), states=args.states, seed=args.seed)
    print("armgym vs pybullet (rotor spin inertia and joint friction switched off on both sides;")
    print("rotor terms are checked against the textbook's closed forms in the test suite)")
    print(format_table(rows))
    failed = [r for r in rows if not r.passed]
    print(f"{len(rows) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


__all__ = ["TOLERANCES", "CheckRow", "PybulletRobot", "crosscheck", "format_table"]
