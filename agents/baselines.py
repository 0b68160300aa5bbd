"""Analytic baselines as batched policies with Stable-Baselines3's ``predict`` signature, so one
evaluation loop serves them and trained agents alike.

Each controller reads the robot state and the goal or reference from the observation (decoded by
:func:`decode`), computes joint torques from a robot model and returns the env's torque action
tau / tau_max. The model is the env's own (``model_error=0``) or a perturbed copy (link masses,
inertias and friction scaled by 1 + model_error), for honest comparisons under model mismatch.

==============================  =============================================================================
policy                          torque law (textbook)
==============================  =============================================================================
:class:`PDGravity`              tau = J_P^T K_P (p_d - p) - K_D qd + g(q)                 (sec. 8.6.1)
:class:`ClikPD`                 CLIK joint reference q_r (sec. 3.7), then K_P (q_r - q) - K_D qd + g(q)
:class:`ClikComputedTorque`     CLIK references, then B (qdd_r + K_D (qd_r - qd) + K_P (q_r - q)) + n
:class:`OperationalSpaceCT`     tau = B J^+ (xdd_d + K_D e_dot + K_P e - J_dot qd) + n(q, qd)   (sec. 8.6.2)
==============================  =============================================================================

Baselines need torque control (``control="torque"``), the env's default.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import (
    CLIK_METHODS,
    RobotModel,
    coriolis_torque,
    forward_kinematics,
    friction_torque,
    geometric_jacobian,
    gravity_torque,
    inertia_matrix,
    jacobian_derivative,
)
from armgym.dynamics.inverse_kinematics import clik_velocity

Array = NDArray[np.float64]


def perturbed(model: RobotModel, model_error: float) -> RobotModel:
    """The model with link masses, inertias, rotor inertias and friction scaled by 1 + model_error."""
    if model_error == 0:
        return model
    return model.scaled(mass=1.0 + model_error, friction=1.0 + model_error)


def decode(task: Any, obs: Array) -> dict[str, Array]:
    """State and goal/reference from observations (N, obs_size) of a Reach or Track task:
    q, qd (N, n), p (N, 3) tool position, target (N, 3), and for Track target_velocity (N, 3)."""
    m = task.model
    obs = np.asarray(obs, dtype=np.float64).reshape(-1, task.obs_size)
    rev = m.revolute
    n_rev = int(rev.sum())
    q = np.zeros((len(obs), m.n))
    q[:, rev] = np.arctan2(obs[:, n_rev : 2 * n_rev], obs[:, :n_rev])
    k = 2 * n_rev
    if not rev.all():
        q[:, ~rev] = obs[:, k : k + m.n - n_rev]
        k += m.n - n_rev
    qd = obs[:, k : k + m.n] * task.physics.qd_max
    k += m.n
    p = obs[:, k : k + 3]
    out = {"q": q, "qd": qd, "p": p, "target": p + obs[:, k + 3 : k + 6]}
    if task.__class__.__name__ == "TrackTask":
        out["target_velocity"] = obs[:, k + 6 : k + 9]
    return out


class Baseline:
    """Common machinery: model, gains, torque -> action. Subclasses implement ``torques``."""

    #: the law works on the position rows of the robot's task space (raises where there are none)
    needs_position_rows = True

    def __init__(
        self, env: Any, model_error: float = 0.0, kp: float = 100.0, kd: float | None = None
    ) -> None:
        self.task = env.unwrapped.task if hasattr(env, "unwrapped") else env.task
        if self.task.physics.control != "torque":
            raise ValueError(f"{type(self).__name__} outputs torques: make the env with control='torque'")
        self.env_model = self.task.model
        self.model = perturbed(self.env_model, model_error)
        self.model_error = model_error
        self.kp = float(kp)
        self.kd = 2 * np.sqrt(self.kp) if kd is None else float(kd)
        self.dt = self.task.physics.dt
        self.rows = np.array([r for r in self.env_model.task_rows if r < 3], dtype=np.int64)
        if self.needs_position_rows and len(self.rows) == 0:
            m = self.env_model
            raise ValueError(
                f"{type(self).__name__} steers the tool position, but {m.name}'s task space"
                f" ({', '.join(m.task_space)}) holds no position coordinate: it cannot hold a position goal"
            )
        mid = 0.5 * (self.task.physics.q_low + self.task.physics.q_high)
        self.inertia_mid = inertia_matrix(self.model, mid)  # B at mid-range: scales the PD gains

    def torques(self, s: dict[str, Array], state: Any, episode_start: Array) -> tuple[Array, Any]:
        raise NotImplementedError

    def joint_error(self, q_r: Array, q: Array) -> Array:
        """q_r - q (N, n), revolute components wrapped to [-pi, pi): the observation gives q
        modulo 2 pi (cos, sin) while a reference may have turned past pi."""
        e = q_r - q
        rev = self.env_model.revolute
        e[:, rev] = (e[:, rev] + np.pi) % (2 * np.pi) - np.pi
        return e

    def predict(
        self,
        observation: Array,
        state: Any = None,
        episode_start: Array | None = None,
        deterministic: bool = True,
    ) -> tuple[Array, Any]:
        """Actions (N, n) or (n,) for observations (N, obs) or (obs,) — SB3's signature."""
        single = np.ndim(observation) == 1
        s = decode(self.task, observation)
        N = len(s["q"])
        start = (
            np.ones(N, dtype=bool) if episode_start is None else np.asarray(episode_start, bool).reshape(N)
        )
        tau, state = self.torques(s, state, start)
        action = (tau / self.env_model.torque_limits).astype(np.float32)
        return (action[0] if single else action), state


class PDGravity(Baseline):
    """Operational-space PD with gravity compensation: tau = J_P^T K_P (p_d - p) - K_D qd + g(q).

    kp [N/m] is scaled by the mass of the robot so the default works across the library."""

    needs_position_rows = False  # it pulls the tool point along J_P^T whatever the task space

    def __init__(self, env: Any, model_error: float = 0.0, kp: float = 50.0, kd: float = 10.0) -> None:
        super().__init__(env, model_error, kp, kd)
        self.scale = float(np.trace(self.inertia_mid)) / self.model.n

    def torques(self, s, state, episode_start):
        J = geometric_jacobian(self.model, s["q"])[:, :3]
        f = self.kp * self.scale * (s["target"] - s["p"])
        tau = (
            np.einsum("bji,bj->bi", J, f)
            - self.kd * self.scale * s["qd"]
            + gravity_torque(self.model, s["q"])
        )
        return tau, state


class _ClikReference(Baseline):
    """Joint references q_r from CLIK (sec. 3.7) run at the env rate with any method of
    :func:`armgym.dynamics.clik` (``method``, default damped least squares): qd_r from the task
    error x_d - k(q_r) and the desired velocity, scaled down where needed to ``speed`` times the
    joint velocity limits (a smooth approach to far goals); q_r (and qd_r) restart from the
    measured state at episode start. The policy state is (q_r, qd_r)."""

    k_clik = 4.0
    speed = 0.8  # fraction of the joint velocity limits the reference may use
    damping = 1e-2

    def __init__(
        self,
        env: Any,
        model_error: float = 0.0,
        kp: float = 25.0,
        kd: float | None = None,
        method: str = "damped_least_squares",
    ) -> None:
        if method not in CLIK_METHODS:
            raise ValueError(f"method must be one of {CLIK_METHODS}, got {method!r}")
        super().__init__(env, model_error, kp, kd)
        self.method = method
        m = len(self.rows)
        self.K = self.k_clik * np.eye(m)
        self.K_D = 2 * np.sqrt(self.k_clik) * np.eye(m)

    def reference(self, s, state, episode_start):
        q, N = s["q"], len(s["q"])
        q_r, qd_r = (q.copy(), np.zeros_like(q)) if state is None else (state[0].copy(), state[1].copy())
        q_r[episode_start], qd_r[episode_start] = q[episode_start], 0.0
        p_r = forward_kinematics(self.model, q_r)[:, :3, 3]
        J = geometric_jacobian(self.model, q_r)[:, self.rows]
        v = s.get("target_velocity", np.zeros_like(s["p"]))[:, self.rows]
        e = (s["target"] - p_r)[:, self.rows]
        qd_r = clik_velocity(
            self.model,
            q_r,
            J,
            e,
            v,
            self.method,
            self.K,
            K_D=self.K_D,
            rows=self.rows,
            damping=self.damping,
            qd_prev=qd_r,
            a=np.zeros((N, len(self.rows))),
            dt=self.dt,
        )
        ratio = np.max(np.abs(qd_r) / (self.speed * self.model.velocity_limits), axis=-1, keepdims=True)
        qd_r = qd_r / np.maximum(ratio, 1.0)
        return q_r, qd_r, (q_r + self.dt * qd_r, qd_r)


class ClikPD(_ClikReference):
    """CLIK joint references tracked by PD with gravity compensation at the env rate
    (kp, kd per unit of each joint's inertia at mid-range: natural frequency sqrt(kp))."""

    def torques(self, s, state, episode_start):
        q_r, qd_r, next_state = self.reference(s, state, episode_start)
        tau = np.diag(self.inertia_mid) * (
            self.kp * self.joint_error(q_r, s["q"]) + self.kd * (qd_r - s["qd"])
        ) + gravity_torque(self.model, s["q"])
        return tau, next_state


class ClikComputedTorque(_ClikReference):
    """CLIK references tracked by joint-space computed torque (inverse dynamics control)."""

    def torques(self, s, state, episode_start):
        q_r, qd_r, next_state = self.reference(s, state, episode_start)
        a = self.kp * self.joint_error(q_r, s["q"]) + self.kd * (qd_r - s["qd"])
        B = inertia_matrix(self.model, s["q"])
        n = (
            coriolis_torque(self.model, s["q"], s["qd"])
            + gravity_torque(self.model, s["q"])
            + friction_torque(self.model, s["qd"])
        )
        return np.einsum("bij,bj->bi", B, a) + n, next_state


class OperationalSpaceCT(Baseline):
    """Operational-space computed torque on the tool position (sec. 8.6.2, position rows of the
    task space): tau = B J^+ (xdd_d + K_D (xd_d - J qd) + K_P (x_d - x) - J_dot qd) + n(q, qd).

    xdd_d is taken as zero (the Track observation carries the reference position and velocity)."""

    def torques(self, s, state, episode_start):
        q, qd = s["q"], s["qd"]
        J = geometric_jacobian(self.model, q)[:, self.rows]
        Jd = jacobian_derivative(self.model, q, qd)[:, self.rows]
        v = s.get("target_velocity", np.zeros_like(s["p"]))[:, self.rows]
        e = (s["target"] - s["p"])[:, self.rows]
        edot = v - np.einsum("bij,bj->bi", J, qd)
        y = np.einsum(
            "bij,bj->bi",
            np.linalg.pinv(J, rcond=1e-8),
            self.kd * edot + self.kp * e - np.einsum("bij,bj->bi", Jd, qd),
        )
        B = inertia_matrix(self.model, q)
        n = (
            coriolis_torque(self.model, q, qd)
            + gravity_torque(self.model, q)
            + friction_torque(self.model, qd)
        )
        return np.einsum("bij,bj->bi", B, y) + n, state


BASELINES = {
    "pd_gravity": PDGravity,
    "clik_pd": ClikPD,
    "clik_ct": ClikComputedTorque,
    "osc_ct": OperationalSpaceCT,
}


def baseline_class(name: str) -> type[Baseline]:
    """The controller class of a :data:`BASELINES` name or of ``module:attribute`` (your own
    controller, built as ``cls(venv, model_error=..., **kwargs)``); ``ValueError`` names it."""
    if ":" not in name:
        if name not in BASELINES:
            raise ValueError(f"unknown baseline {name!r}; baselines: {sorted(BASELINES)} or module:attribute")
        return BASELINES[name]
    import importlib

    module, _, attr = name.partition(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise ValueError(f"baseline {name!r} is not an importable module:attribute ({err})") from err
