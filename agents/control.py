"""The machinery every analytic baseline shares: the observation decoder, the wrong model, the
gains from a stated bandwidth, friction compensation, the singularity-robust inverse and the
:class:`Baseline` base class (SB3's ``predict`` signature, torques to actions).

The laws, and the rules their gains and compensation follow, are documented in
:mod:`armgym.agents.baselines`; the iLQR baseline is :mod:`armgym.agents.mpc`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import RobotModel, geometric_jacobian, gravity_torque, inertia_matrix, inverse_dynamics
from armgym.envs import checks

Array = NDArray[np.float64]

#: omega * env dt allowed by a zero-order hold of the torque over one env step
HOLD_BANDWIDTH = 0.3
#: joint error [rad or m] whose feedback torque B_jj omega^2 e may use all of a joint's headroom
SATURATION_ERROR = 0.05
#: Coulomb compensation smoothing velocity, a fraction of each joint's velocity limit
SMOOTHING = 0.001
#: singular values of J_P below this fraction of the robot's reach are damped
#: (:func:`damped_inverse`) ...
SINGULAR = 0.05
#: ... with lambda up to this fraction of the reach [m]
TASK_DAMPING = 0.05
#: fraction of the joint velocity limits a law may command
SPEED = 0.8
#: bandwidth of the null-space posture loop, a fraction of the task bandwidth
POSTURE = 0.2


def perturbed(model: RobotModel, model_error: float) -> RobotModel:
    """The model with link masses, inertias, rotor inertias and friction scaled by 1 + model_error."""
    if model_error == 0:
        return model
    return model.scaled(mass=1.0 + model_error, friction=1.0 + model_error)


def decode(task: Any, obs: Array) -> dict[str, Array]:
    """State and target from observations (N, obs_size) of any armgym task, read through its
    :meth:`~armgym.envs.base.ArmTask.observation_slices`: q, qd (N, n) (a revolute joint with
    less than a turn of range read within pi of its mid-range, else in [-pi, pi)), p (N, 3) tool
    position,
    target (N, 3) (goal or reference point), and the other components by their layout names
    (``reference_velocity``, ``wrench``, ``desired_force``, ...) where the task has them."""
    m = task.model
    sl = task.observation_slices()
    obs = np.asarray(obs, dtype=np.float64).reshape(-1, task.obs_size)
    rev = m.revolute
    q = np.zeros((len(obs), m.n))
    q[:, rev] = np.arctan2(obs[:, sl["sin_q"]], obs[:, sl["cos_q"]])
    q[:, ~rev] = obs[:, sl["q_prismatic"]]
    # a revolute joint with less than a turn of range is read within pi of its mid-range
    lo, hi = m.position_limits[:, 0], m.position_limits[:, 1]
    mid, inside = 0.5 * (lo + hi), rev & (hi - lo < 2 * np.pi)
    q[:, inside] = mid[inside] + (q[:, inside] - mid[inside] + np.pi) % (2 * np.pi) - np.pi
    p = obs[:, sl["tool"]]
    out = {"q": q, "qd": obs[:, sl["qd_scaled"]] * task.physics.qd_max, "p": p}
    out["target"] = p + obs[:, sl["target_delta"]]
    for name in sl.keys() - {"cos_q", "sin_q", "q_prismatic", "qd_scaled", "tool", "target_delta"}:
        out[name] = obs[:, sl[name]]
    return out


def joint_samples(model: RobotModel, count: int) -> Array:
    """``count`` joint positions (count, n) drawn (seed 0) uniformly inside the limits, revolute
    ranges capped at [-pi, pi] (the envs' start-state ranges): the configurations a law's
    per-robot constants are taken over."""
    lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
    lo = np.where(model.revolute, np.maximum(lo, -np.pi), lo)
    hi = np.where(model.revolute, np.minimum(hi, np.pi), hi)
    return np.random.default_rng(0).uniform(lo, hi, (count, model.n))


def position_rows(model: RobotModel) -> Array:
    """The rows of J_P the tool point moves in: a planar arm's in-plane task rows, x, y, z
    otherwise (the spherical wrist's tool point moves on a sphere: three rows of rank two).
    ``ValueError`` when the tool point does not move at all."""
    rows = [r for r in model.task_rows if r < 3] if model.planar else [0, 1, 2]
    J = geometric_jacobian(model, joint_samples(model, 16))[:, rows]
    if not rows or np.abs(J).max() < 1e-9:
        raise ValueError(
            f"the tool point of {model.name} does not move (task space {', '.join(model.task_space)}):"
            " a law that steers the tool position cannot hold a position goal on it"
        )
    return np.array(rows, dtype=np.int64)


def control_bandwidth(model: RobotModel, dt: float) -> float:
    """The default closed-loop bandwidth omega [rad/s] of the module docstring: min(0.3 / dt,
    min_j sqrt((tau_max,j - max|g_j| - F_s,j) / (B_jj,max e_sat))), with max|g_j| and B_jj,max
    over 256 :func:`joint_samples`."""
    Q = joint_samples(model, 256)
    B = np.diagonal(inertia_matrix(model, Q), axis1=-2, axis2=-1).max(axis=0)
    g = np.abs(gravity_torque(model, Q)).max(axis=0)
    headroom = model.torque_limits - g - model.coulomb
    if np.any(headroom <= 0):
        j = int(np.argmin(headroom))
        raise ValueError(
            f"joint {j + 1} of {model.name} cannot hold itself: gravity up to {g[j]:.3g} and Coulomb"
            f" friction {model.coulomb[j]:.3g} exceed its torque limit {model.torque_limits[j]:.3g}"
        )
    return float(min(HOLD_BANDWIDTH / dt, np.sqrt(headroom / (B * SATURATION_ERROR)).min()))


def batch_mv(A: Array, x: Array) -> Array:
    """A x for stacks (N, m, k) and (N, k)."""
    return np.einsum("bij,bj->bi", A, x)


def damped_inverse(J: Array, eps: float, damping: float) -> Array:
    """Singularity-robust inverse of J (N, m, n): V diag(s / (s^2 + lambda^2)) U^T, (N, n, m),
    each singular value s damped by lambda^2 = damping^2 (1 - (s / eps)^2) below ``eps`` and not
    at all above it (the adaptive damping of sec. 3.7 applied per singular value): the exact
    pseudo-inverse away from singularities, a bounded gain of at most 1 / (2 lambda) near them."""
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    lam2 = np.where(S < eps, damping**2 * (1 - (S / eps) ** 2), 0.0)
    gain = np.divide(S, S**2 + lam2, out=np.zeros_like(S), where=S**2 + lam2 > 0)
    return np.swapaxes(Vt, -1, -2) @ (gain[..., None] * np.swapaxes(U, -1, -2))


class Baseline:
    """Common machinery: model, gains, friction compensation, computed torque, torque -> action.
    Subclasses implement ``torques``.

    Args:
        env: the (vector) env to control; its task is read for the model and the plan.
        model_error: relative error of the controller's model (masses, inertias, friction).
        bandwidth: closed-loop bandwidth omega [rad/s]; None: :func:`control_bandwidth`.
        damping_ratio: zeta of K_D = 2 zeta omega.
        friction_compensation: add the model's friction F^ (module docstring).
        feed_forward: use the reference acceleration (laws that track a reference).
    """

    #: the law steers the tool position (``ValueError`` for a robot whose tool point is fixed)
    needs_position_rows = True
    #: the env ids the law is made for (None: any armgym task)
    tasks: tuple[str, ...] | None = None

    def __init__(
        self,
        env: Any,
        model_error: float = 0.0,
        bandwidth: float | None = None,
        damping_ratio: float = 1.0,
        friction_compensation: bool = True,
        feed_forward: bool = True,
    ) -> None:
        self.task = env.unwrapped.task if hasattr(env, "unwrapped") else env.task
        if self.task.physics.control != "torque":
            raise ValueError(f"{type(self).__name__} outputs torques: make the env with control='torque'")
        self.model_error = checks.number("model_error", model_error, -0.9, 10.0)
        self.env_model = self.task.model
        self.model = perturbed(self.env_model, self.model_error)
        self.rigid = self.model.without_friction()
        self.dt = self.task.physics.dt
        ph = self.task.physics
        if bandwidth is None:
            bandwidth = control_bandwidth(self.model, self.dt)
        self.omega = checks.positive("bandwidth", bandwidth, high=1e4)
        self.zeta = checks.positive("damping_ratio", damping_ratio, high=100.0)
        self.kp, self.kd = self.omega**2, 2 * self.zeta * self.omega
        self.friction_compensation = checks.flag("friction_compensation", friction_compensation)
        self.feed_forward = checks.flag("feed_forward", feed_forward)
        self.v_smooth = SMOOTHING * self.model.velocity_limits
        self.rows = position_rows(self.env_model) if self.needs_position_rows else np.arange(3)
        J = geometric_jacobian(self.env_model, joint_samples(self.env_model, 32))[:, self.rows]
        #: the joints that move the tool point, and the rank of the position task
        self.moving = np.abs(J).max(axis=(0, 1)) > 1e-9
        self.task_rank = int(np.linalg.matrix_rank(J, tol=1e-9).max())
        reach = ph.reach(within_limits=True)
        self.eps, self.lam = SINGULAR * reach, TASK_DAMPING * reach
        self.q_mid = 0.5 * (ph.q_low + ph.q_high)

    def torques(self, s: dict[str, Array], state: Any, episode_start: Array) -> tuple[Array, Any]:
        raise NotImplementedError

    # -- pieces the laws share ------------------------------------------------------------------

    def friction(self, v: Array) -> Array:
        """The model's friction F^(v) = F_v v + F_s tanh(v / v_s) (N, n) at joint velocities v."""
        if not self.friction_compensation:
            return np.zeros_like(v)
        return self.model.viscous * v + self.model.coulomb * np.tanh(v / self.v_smooth)

    def computed_torque(self, q: Array, qd: Array, a: Array, v: Array) -> Array:
        """tau = B(q) a + C(q, qd) qd + g(q) + F^(v) (N, n): the model's inverse dynamics for the
        commanded joint acceleration a (one RNEA call) and its friction at the velocity v the law
        asks for (module docstring)."""
        return inverse_dynamics(self.rigid, q, qd, a) + self.friction(v)

    def inverse(self, J: Array) -> Array:
        """:func:`damped_inverse` of the task Jacobian, thresholds scaled by the robot's reach."""
        return damped_inverse(J, self.eps, self.lam)

    def joint_error(self, q_r: Array, q: Array) -> Array:
        """q_r - q (N, n), revolute components wrapped to [-pi, pi): the observation gives q
        modulo 2 pi (cos, sin) while a reference may have turned past pi."""
        e = q_r - q
        rev = self.env_model.revolute
        e[:, rev] = (e[:, rev] + np.pi) % (2 * np.pi) - np.pi
        return e

    def posture(self, q: Array, qd: Array) -> tuple[Array, Array]:
        """The self-motion the law asks for, (a_0, qd_0) (N, n): a pull towards the middle of
        the joint ranges (the joint-limit objective, eq. 3.57) at ``POSTURE`` x the task
        bandwidth w_0, critically damped: qd_0 = (w_0 / 2) (q_mid - q), a_0 = 2 w_0 (qd_0 - qd);
        projected into the null space by the law. Kept slow on purpose: within one held env step a
        fast self-motion turns J and leaks into the task."""
        w = POSTURE * self.omega
        qd0 = 0.5 * w * self.joint_error(np.broadcast_to(self.q_mid, q.shape), q)
        return 2 * w * (qd0 - qd), qd0

    def task_velocity(self, J: Array, v: Array, e: Array) -> Array:
        """The tool velocity the PD terms ask for, v + (K_P / K_D) e (N, m), scaled down where
        its joint velocities would pass ``SPEED`` x the limits: far from the goal the laws then
        move at a bounded speed instead of saturating the torques (velocity-saturated PD). The
        joint velocities are counted along J's well-conditioned directions (singular values
        above eps) only: a near-singular direction, which needs large joint motion for little
        tool motion, would otherwise slow every direction down to a stall."""
        v_cmd = v + (self.kp / self.kd) * e
        U, S, Vt = np.linalg.svd(J, full_matrices=False)
        gain = np.where(S >= self.eps, 1.0 / np.maximum(S, self.eps), 0.0)
        qd = np.einsum("bji,bj,bjk,bk->bi", Vt, gain, U, v_cmd)  # V diag(gain) U^T v_cmd
        ratio = np.max(np.abs(qd) / (SPEED * self.model.velocity_limits), axis=-1)
        return v_cmd / np.maximum(ratio, 1.0)[:, None]

    def reference(self, s: dict[str, Array]) -> tuple[Array, Array, Array]:
        """Target position, velocity and acceleration (N, 3): the position (and, on Track, the
        velocity) from the observation, the rest from the task's plan, whose rows are the task's
        envs; zero acceleration when ``feed_forward`` is off. ``ValueError`` when the plan is
        needed but the observations are not one row per env of the task."""
        N = len(s["p"])
        _, v, a = self.task.reference()
        if N != len(a):
            if (a.any() and self.feed_forward) or ("reference_velocity" not in s and v.any()):
                raise ValueError(
                    f"{type(self).__name__} reads the reference's acceleration from the task, one row per"
                    f" env: pass the observations of all {len(a)} envs (got {N}), or feed_forward=False"
                )
            v, a = np.zeros((N, 3)), np.zeros((N, 3))
        v = s.get("reference_velocity", v)
        return s["target"], v, (a if self.feed_forward else np.zeros_like(a))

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
