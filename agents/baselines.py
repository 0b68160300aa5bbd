"""Analytic baselines as batched policies with Stable-Baselines3's ``predict`` signature, so one
evaluation loop serves them and trained agents alike.

Each controller reads the robot state and the target from the observation (decoded by
:func:`decode` through the task's :meth:`~armgym.envs.base.ArmTask.observation_layout`), the
target's acceleration from the task's plan (:meth:`~armgym.envs.base.ArmTask.reference`), computes
joint torques from a robot model and returns the env's torque action tau / tau_max. The model is
the env's own (``model_error=0``) or a perturbed copy (link masses, inertias and friction scaled
by 1 + model_error), for honest comparisons under model mismatch: a wrong model compensates the
wrong gravity and the wrong friction, as a real controller would.

==============================  ==========================================================================
policy                          torque law (textbook)
==============================  ==========================================================================
:class:`PDGravity`              J_P^T Lambda K_P (p_d - p) - K_D B qd + g(q) + F^(v)          (sec. 8.6.1)
:class:`ClikPD`                 CLIK joint reference q_r (sec. 3.7), then
                                B_d (K_P (q_r - q) + K_D (qd_r - qd)) + g + F^
:class:`ClikComputedTorque`     CLIK references, then
                                B (qdd_r + K_D (qd_r - qd) + K_P (q_r - q)) + n               (sec. 8.5.2)
:class:`OperationalSpaceCT`     B [J^# (pdd_d + K_D e_dot + K_P e - J_dot qd) + (I - J^# J) a_0] + n
                                                                                              (sec. 8.6.2)
:class:`ForcePositionCT`        OperationalSpaceCT along the surface, force feed-forward and PI force
                                feedback on the measured wrench across it (Contact)           (sec. 9.4)
==============================  ==========================================================================

n = C(q, qd) qd + g(q) + F^(v) with the model's friction F^ (below).

**Gains from a stated bandwidth.** Every law is tuned by one closed-loop bandwidth omega [rad/s]
(``bandwidth``; default :func:`control_bandwidth`) and damping ratio zeta (``damping_ratio``, 1:
critical): K_P = omega^2 and K_D = 2 zeta omega per unit of inertia (acceleration gains of the
computed-torque laws; the PD laws scale them by the model's inertia, :class:`PDGravity` by the
operational-space inertia). The default omega is the largest that (a) a zero-order hold of one
env step allows, omega dt <= 0.3, and (b) the torque limits allow: a joint error of
``SATURATION_ERROR`` (0.05 rad or m) times B_jj,max omega^2 fits in the torque each joint has
left after the largest gravity torque and its Coulomb friction.

**Friction compensation.** F^(v) = F_v v + F_s tanh(v / v_s), the model's viscous and Coulomb
friction, smoothed at zero velocity over v_s = ``SMOOTHING`` x the joint's velocity limit. It is
evaluated at the velocity the law commands for the middle of the next env step, v = qd + (dt/2) a
(a the commanded joint acceleration), not at the measured qd: a joint at rest is held by stiction
(the simulator's Coulomb friction sticks at qd = 0), and compensation at the measured qd = 0
would leave the feedback to break it loose alone.

**Redundancy.** Where the task rows leave a null space (position goals on 6- and 7-DoF arms),
:class:`OperationalSpaceCT` and the CLIK references steer it towards the middle of the joint
ranges (the joint-limit objective of eq. 3.57) and damp the self-motion through I - J^+ J.

Baselines need torque control (``control="torque"``), the env's default.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from armgym.agents.control import (  # noqa: F401  (the shared machinery, importable from here too)
    HOLD_BANDWIDTH,
    POSTURE,
    SATURATION_ERROR,
    SINGULAR,
    SMOOTHING,
    SPEED,
    TASK_DAMPING,
    Baseline,
    batch_mv,
    control_bandwidth,
    damped_inverse,
    decode,
    joint_samples,
    perturbed,
    position_rows,
)
from armgym.agents.mpc import ILQR
from armgym.dynamics import (
    CLIK_METHODS,
    forward_kinematics,
    geometric_jacobian,
    gravity_torque,
    inertia_matrix,
    jacobian_derivative,
)
from armgym.dynamics.inverse_kinematics import clik_velocity
from armgym.envs import checks

Array = NDArray[np.float64]

#: horizon [s] over which a joint's acceleration bound must stop it short of its limits, and
#: the fraction of its range it keeps clear of them (``OperationalSpaceCT(joint_limits=True)``)
LIMIT_HORIZON, LIMIT_MARGIN = 0.1, 0.02
#: ForcePositionCT: the force integral's share is kept within +-FORCE_WINDUP x f_d (anti-windup)
FORCE_WINDUP = 10.0


class PDGravity(Baseline):
    """PD control with gravity compensation (sec. 8.6.1), its gains shaped by the inertia:
    tau = J_P^T Lambda K_P (p_d - p) - K_D B qd + g(q) + F^(v), Lambda = (J_P B^-1 J_P^T)^-1 the
    operational-space inertia, so that the tool answers its position error as a mass-spring-damper
    of bandwidth omega in every direction and the self-motion is damped. For a square J_P,
    J_P^T Lambda = B J_P^-1; the law is computed as tau = K_D B (J^# v_cmd - qd) + g + F^ with
    the singularity-robust inverse J^# (where Lambda would blow up) and v_cmd the speed-limited
    (K_P / K_D) e of :meth:`Baseline.task_velocity`. Needs g and B from the model; no Coriolis
    terms, no J_dot and no reference acceleration."""

    def torques(self, s, state, episode_start):
        q, qd = s["q"], s["qd"]
        J = geometric_jacobian(self.model, q)[:, self.rows]
        v = batch_mv(self.inverse(J), self.task_velocity(J, 0.0, (s["target"] - s["p"])[:, self.rows]))
        B = inertia_matrix(self.model, q)
        return self.kd * batch_mv(B, v - qd) + gravity_torque(self.model, q) + self.friction(v), state


class _ClikReference(Baseline):
    """Joint references q_r from CLIK (sec. 3.7) run at the env rate with any method of
    :func:`armgym.dynamics.clik` (``method``, default damped least squares): qd_r from the task
    error x_d - k(q_r) and the desired velocity, plus (``pseudo_inverse`` and
    ``damped_least_squares``) a null-space velocity towards the middle of the joint ranges;
    scaled down where needed to ``SPEED`` times the joint velocity limits (a smooth approach to
    far goals). qdd_r is the change of qd_r over the step (the reference acceleration). q_r and
    qd_r restart from the measured state at episode start. The policy state is (q_r, qd_r)."""

    k_clik = 4.0
    k_null = 1.0  # gain of the null-space velocity towards mid-range [1/s]

    def __init__(self, env: Any, model_error: float = 0.0, method: str = "damped_least_squares", **kwargs):
        if method not in CLIK_METHODS:
            raise ValueError(f"method must be one of {CLIK_METHODS}, got {method!r}")
        super().__init__(env, model_error, **kwargs)
        self.method = method
        m = len(self.rows)
        self.K = self.k_clik * np.eye(m)
        self.K_D = 2 * np.sqrt(self.k_clik) * np.eye(m)

    def reference_joints(self, s, state, episode_start):
        """(q_r, qd_r, qdd_r, next policy state)."""
        q, N = s["q"], len(s["q"])
        q_r, qd_r = (q.copy(), np.zeros_like(q)) if state is None else (state[0].copy(), state[1].copy())
        q_r[episode_start], qd_r[episode_start] = q[episode_start], 0.0
        qd_prev = qd_r
        p_r = forward_kinematics(self.model, q_r)[:, :3, 3]
        J = geometric_jacobian(self.model, q_r)[:, self.rows]
        x_d, v, _ = self.reference(s)
        e = (x_d - p_r)[:, self.rows]
        null = self.k_null * self.joint_error(np.broadcast_to(self.q_mid, q.shape), q_r)
        qd_r = clik_velocity(
            self.model,
            q_r,
            J,
            e,
            v[:, self.rows],
            self.method,
            self.K,
            K_D=self.K_D,
            rows=self.rows,
            s_min=np.linalg.svd(J, compute_uv=False)[:, -1],
            adaptive_damping=self.lam,
            singular_threshold=self.eps,
            null_velocity=null,
            qd_prev=qd_r,
            a=np.zeros((N, len(self.rows))),
            dt=self.dt,
        )
        ratio = np.max(np.abs(qd_r) / (SPEED * self.model.velocity_limits), axis=-1, keepdims=True)
        qd_r = qd_r / np.maximum(ratio, 1.0)
        qdd_r = (qd_r - qd_prev) / self.dt if self.feed_forward else np.zeros_like(qd_r)
        qdd_r[episode_start] = 0.0  # no reference before the first step
        return q_r, qd_r, qdd_r, (q_r + self.dt * qd_r, qd_r)


class ClikPD(_ClikReference):
    """CLIK joint references tracked by PD with gravity and friction compensation:
    tau = B_d (K_P (q_r - q) + K_D (qd_r - qd)) + g(q) + F^(v), v = qd_r + (K_P / K_D) (q_r - q),
    with B_d = 1 / diag(B^-1), the inertia each joint feels with the others free (the diagonal of B
    itself overstates it on coupled arms, and at the default bandwidth the three-link arm and the
    Panda oscillated: Reach success 0.38 and 0.12 with diag(B), 1.00 and 0.97 with this)."""

    def torques(self, s, state, episode_start):
        q_r, qd_r, _, next_state = self.reference_joints(s, state, episode_start)
        B_inv = np.linalg.inv(inertia_matrix(self.model, s["q"]))
        B_d = 1.0 / np.diagonal(B_inv, axis1=-2, axis2=-1)  # the inertia each joint feels alone
        e = self.joint_error(q_r, s["q"])
        a = self.kp * e + self.kd * (qd_r - s["qd"])
        v = qd_r + (self.kp / self.kd) * e  # the velocity the law asks for
        return B_d * a + gravity_torque(self.model, s["q"]) + self.friction(v), next_state


class ClikComputedTorque(_ClikReference):
    """CLIK references tracked by joint-space computed torque (inverse dynamics control, sec.
    8.5.2): tau = B (qdd_r + K_D (qd_r - qd) + K_P (q_r - q)) + n."""

    def torques(self, s, state, episode_start):
        q_r, qd_r, qdd_r, next_state = self.reference_joints(s, state, episode_start)
        e = self.joint_error(q_r, s["q"])
        a = qdd_r + self.kp * e + self.kd * (qd_r - s["qd"])
        v = qd_r + (self.kp / self.kd) * e  # the velocity the law asks for
        return self.computed_torque(s["q"], s["qd"], a, v), next_state


class OperationalSpaceCT(Baseline):
    """Operational-space computed torque on the tool position (sec. 8.6.2):
    tau = B [J^# (pdd_d + K_D (pd_d - J qd) + K_P (p_d - p) - J_dot qd) + (I - J^# J) a_0] + n,
    J^# the singularity-robust inverse of the position rows, a_0 the posture acceleration
    (:meth:`Baseline.posture`). With the exact model the task error obeys
    e'' + K_D e' + K_P e = 0 up to the zero-order hold and the integration step (the bound is
    derived and tested in ``tests/agents/test_baselines.py``).

    **Joint limits** (``joint_limits=True``; redundant arms, whose joints moving the tool point
    outnumber the position task's rank): the joint accelerations are kept inside the bounds that
    stop each joint before its limits within ``LIMIT_HORIZON`` (:meth:`acceleration_bounds`); a
    joint that would leave them is held at its bound and the task acceleration is redistributed
    over the others (the saturation in the null space of Flacco, De Luca and Khatib, 2012, at the
    acceleration level). Off by default: the envs do not stop joints at their limits, a learned
    policy is not asked to respect them either, and a local law that must route around them
    reaches fewer goals (Reach, 64 episodes: Panda 0.97, Stanford 0.91, against 1.00 without)."""

    def __init__(self, env: Any, model_error: float = 0.0, joint_limits: bool = False, **kwargs: Any) -> None:
        super().__init__(env, model_error, **kwargs)
        self.joint_limits = checks.flag("joint_limits", joint_limits)
        lo, hi = self.env_model.position_limits[:, 0], self.env_model.position_limits[:, 1]
        # a revolute joint with a full turn of range is unlimited for a controller that sees q mod 2 pi
        self.limited = ~(self.env_model.revolute & (hi - lo >= 2 * np.pi))
        self.redundant = int(self.moving.sum()) > self.task_rank

    def task_acceleration(self, s: dict[str, Array]) -> tuple[Array, Array, Array, Array]:
        """(J, J^#, commanded task acceleration minus J_dot qd, the velocity J^# v_cmd the law
        asks for) for the position rows."""
        q, qd = s["q"], s["qd"]
        J = geometric_jacobian(self.model, q)[:, self.rows]
        Jinv = self.inverse(J)
        Jd_qd = batch_mv(jacobian_derivative(self.model, q, qd)[:, self.rows], qd)
        x_d, v, a = self.reference(s)
        v_cmd = self.task_velocity(J, v[:, self.rows], (x_d - s["p"])[:, self.rows])
        a_task = a[:, self.rows] + self.kd * (v_cmd - batch_mv(J, qd)) - Jd_qd
        return J, Jinv, a_task, batch_mv(Jinv, v_cmd)

    def acceleration_bounds(self, q: Array, qd: Array) -> tuple[Array, Array]:
        """(low, high) (N, n): the joint accelerations that keep q + qd h + a h^2 / 2 inside the
        position limits, narrowed by ``LIMIT_MARGIN`` of the range, over the horizon
        h = ``LIMIT_HORIZON``; unlimited joints get +-inf."""
        lo, hi = self.env_model.position_limits[:, 0], self.env_model.position_limits[:, 1]
        lo, hi = lo + LIMIT_MARGIN * (hi - lo), hi - LIMIT_MARGIN * (hi - lo)
        h = LIMIT_HORIZON
        low = np.where(self.limited, 2 * (lo - q - qd * h) / h**2, -np.inf)
        high = np.where(self.limited, 2 * (hi - q - qd * h) / h**2, np.inf)
        return low, high

    def joint_acceleration(
        self, s: dict[str, Array], J: Array, Jinv: Array, a_task: Array
    ) -> tuple[Array, Array]:
        """(J^# a_task + (I - J^# J) a_0, the posture velocity qd_0 of :meth:`Baseline.posture`),
        with the joints that would leave :meth:`acceleration_bounds` held at their bound and the
        task redistributed over the rest (one pass per joint at most)."""
        q, qd = s["q"], s["qd"]
        a0, qd0 = self.posture(q, qd)
        a = batch_mv(Jinv, a_task) + a0 - batch_mv(Jinv, batch_mv(J, a0))
        if not (self.joint_limits and self.redundant):
            return a, qd0
        low, high = self.acceleration_bounds(q, qd)
        held = np.zeros(a.shape, dtype=bool)
        for _ in range(self.model.n):
            out = ~held & ((a < low) | (a > high))
            if not out.any():
                break
            held |= out
            a_held = np.where(held, np.clip(a, low, high), 0.0)
            J_free = J * ~held[:, None, :]
            Jinv_free = self.inverse(J_free)
            rest = a_task - batch_mv(J, a_held)
            a0_free = np.where(held, 0.0, a0)
            a_free = batch_mv(Jinv_free, rest) + a0_free - batch_mv(Jinv_free, batch_mv(J_free, a0_free))
            a = np.where(held, a_held, a_free)
        return a, qd0

    def torques(self, s, state, episode_start):
        J, Jinv, a_task, v = self.task_acceleration(s)
        a, qd0 = self.joint_acceleration(s, J, Jinv, a_task)
        v = v + qd0 - batch_mv(Jinv, batch_mv(J, qd0))  # friction at the commanded self-motion too
        return self.computed_torque(s["q"], s["qd"], a, v), state


class ForcePositionCT(OperationalSpaceCT):
    """Parallel force/position control on the Contact task (sec. 9.4.3): operational-space
    computed torque with the measured contact wrench compensated,

        tau = B [J^# (a - J_dot qd) + (I - J^# J) a_0] + n + J_P^T h_e,

    moves the tool along the surface as :class:`OperationalSpaceCT` does (P_t = I - n n^T the
    projection on the surface, n its unit normal) and, across it, drives the penetration
    delta = (point - p) . n to delta* = (f_d + K_I int (f_d - f_n) dt) / k with the same PD:
    a_n = K_P (delta - delta*) - K_D (n . pd), friction compensated at its velocity command too.
    This is the textbook's x_F = C_F (f_d - f_e) with C_F = (1 + K_I / s) / k: a feed-forward
    from the surface stiffness k (the task's) and an integral (K_I = ``force_integral`` [1/s],
    its share of the force clamped to +-``FORCE_WINDUP`` f_d against wind-up) for what a wrong
    model leaves: a +30 % model over-compensates gravity by up to a few hundred newtons at the
    tool, which the integral must take back. With the exact model the normal motion is the
    critically damped e'' + K_D e' + K_P e = 0 up to the one-step lag of the measured wrench, and
    at rest f_n = k delta* = f_d, within the band joint stiction can hold (tested). K_I = 5/s
    and the clamp at 10 f_d were chosen on 64 Contact episodes per robot (two-link, three-link,
    Panda, PUMA, Stanford): success with the exact / +30 % model 0.88-1.00 / 0.80-0.98, against
    0.77-1.00 / 0.00-0.73 with K_I = 2/s and the clamp at f_d. The policy state is the force
    integral (N,) [N s]."""

    tasks = ("armgym/Contact-v0",)

    def __init__(self, env: Any, model_error: float = 0.0, force_integral: float = 5.0, **kwargs: Any):
        super().__init__(env, model_error, **kwargs)
        if not hasattr(self.task, "surface"):
            raise ValueError(f"{type(self).__name__} presses on a surface: it needs armgym/Contact-v0")
        self.k_i = checks.number("force_integral", force_integral, 0.0, 1e3)

    def torques(self, s, state, episode_start):
        q, qd, N = s["q"], s["qd"], len(s["q"])
        normal, point = self.task.surface()
        if len(normal) != N:
            raise ValueError(
                f"{type(self).__name__} reads the surface from the task, one row per env: pass the"
                f" observations of all {len(normal)} envs (got {N})"
            )
        f_d, h = s["desired_force"][:, 0], s["wrench"][:, :3]
        f_n = -np.einsum("ij,ij->i", h, normal)
        integral = np.zeros(N) if state is None else np.array(state, dtype=np.float64)
        integral[episode_start] = 0.0
        P_t = np.eye(3) - normal[:, :, None] * normal[:, None, :]  # (N, 3, 3)
        rows = self.rows
        J3 = geometric_jacobian(self.model, q)[:, :3]
        J = J3[:, rows]
        pd = batch_mv(J3, qd)
        x_d, v, a = self.reference(s)
        v_cmd = np.zeros((N, 3))
        v_cmd[:, rows] = self.task_velocity(
            J, batch_mv(P_t, v)[:, rows], batch_mv(P_t, x_d - s["p"])[:, rows]
        )
        depth = np.einsum("ij,ij->i", point - s["p"], normal)
        target = (f_d + self.k_i * integral) / self.task.stiffness
        v_cmd = batch_mv(P_t, v_cmd) + ((self.kp / self.kd) * (depth - target))[:, None] * normal
        a_cart = a - np.einsum("ij,ij->i", normal, a)[:, None] * normal + self.kd * (v_cmd - pd)
        Jd_qd = batch_mv(jacobian_derivative(self.model, q, qd)[:, rows], qd)
        Jinv = self.inverse(J)
        acc, qd0 = self.joint_acceleration(s, J, Jinv, a_cart[:, rows] - Jd_qd)
        vel = batch_mv(Jinv, v_cmd[:, rows]) + qd0 - batch_mv(Jinv, batch_mv(J, qd0))
        tau = self.computed_torque(q, qd, acc, vel) + np.einsum("bji,bj->bi", J3, h)
        # anti-windup: the integral's force stays within +-FORCE_WINDUP f_d
        limit = FORCE_WINDUP * f_d / max(self.k_i, 1e-12)
        return tau, np.clip(integral + self.dt * (f_d - f_n), -limit, limit)


BASELINES = {
    "pd_gravity": PDGravity,
    "clik_pd": ClikPD,
    "clik_ct": ClikComputedTorque,
    "osc_ct": OperationalSpaceCT,
    "force_ct": ForcePositionCT,
    "mpc": ILQR,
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
