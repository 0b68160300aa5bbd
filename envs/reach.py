"""``armgym/Reach-v0``: move the end effector to a goal inside the reachable workspace."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import forward_kinematics, matrix_to_quaternion, rotation_log
from armgym.dynamics.simulator import REACH_ROWS, REACH_TERMS, reach_position
from armgym.envs import checks
from armgym.envs.base import ArmEnv, ArmTask, ArmVectorEnv, _checked, precision

Array = NDArray[np.float64]
GOALS = ("position", "pose")


class ReachTask(ArmTask):
    """Batched logic of the Reach task (documented on :class:`ReachEnv`)."""

    default_robot = "two_link_planar"
    env_id = "armgym/Reach-v0"
    reward_weights_default: ClassVar[dict[str, float]] = {
        "distance": 1.0,
        "orientation": 0.3,
        "control": 0.01,
        "velocity": 0.0,
        "precision": 0.0,
    }

    def __init__(
        self,
        num_envs: int,
        goal: str = "position",
        orientation_tolerance: float = 0.1,
        precision_scale: float = 0.01,
        **kwargs: Any,
    ) -> None:
        self.goal_kind = checks.choice("goal", goal, GOALS)
        self.orientation_tolerance = checks.positive("orientation_tolerance", orientation_tolerance, np.pi)
        self.precision_scale = checks.positive("precision_scale", precision_scale, high=1e3)
        super().__init__(num_envs, **kwargs)
        self.goal_pos = np.zeros((num_envs, 3))
        self.goal_rot = np.tile(np.eye(3), (num_envs, 1, 1))
        # the joint positions each random goal is drawn at (the unit draws until _finish_resets)
        self._goal_q = np.zeros((num_envs, self.n))
        self._drawn: list[int] = []  # envs whose goal is drawn but not yet computed
        self.reset_units = self.n  # a reset without options draws the goal's q with the start's
        w = self.reward_weights
        self._weights = np.array(
            [w["distance"], w["control"], w["velocity"], w["success"], w["precision"], self.precision_scale]
        )
        #: the reward terms the compiled step reports, named as the numpy methods name them
        self._term_rows = self._compiled_term_rows(
            ("distance", "control"), ("velocity", "precision", "success"), REACH_ROWS
        )

    def observation_layout(self) -> list[tuple[str, int]]:
        parts = [*self.physics.joint_feature_layout(), ("tool", 3), ("target_delta", 3)]
        if self.goal_kind == "pose":
            parts += [("tool_quaternion", 4), ("goal_quaternion", 4), ("orientation_error", 3)]
        return parts

    def reference(self) -> tuple[Array, Array, Array]:
        zero = np.zeros_like(self.goal_pos)
        return self.goal_pos.copy(), zero, zero.copy()

    def option_shapes(self) -> dict[str, tuple[int, ...]]:
        return {**super().option_shapes(), "goal": (3,) if self.goal_kind == "position" else (4, 4)}

    def observation_bounds(self) -> tuple[Array, Array]:
        jl, jh = self.physics.joint_feature_bounds()
        r = self.physics.reach()
        low = [jl, np.full(3, -r), np.full(3, -2 * r)]
        high = [jh, np.full(3, r), np.full(3, 2 * r)]
        if self.goal_kind == "pose":
            low += [-np.ones(8), np.full(3, -np.pi)]
            high += [np.ones(8), np.full(3, np.pi)]
        return np.concatenate(low), np.concatenate(high)

    def render_items(self, i: int) -> list[tuple[str, Any]]:
        return [("point", self.goal_pos[i])]

    def _reset_one(
        self, i: int, rng: np.random.Generator, options: Mapping[str, Array], start: Array
    ) -> None:
        goal = options.get("goal")
        if goal is None:  # a pose the arm reaches: forward kinematics of random joint positions
            # (sample_q's numbers), all resetting envs' at once (:meth:`_finish_resets`)
            self._goal_q[i] = rng.random(self.n)
            self._drawn.append(i)
        elif self.goal_kind == "position":
            self.goal_pos[i] = goal
        else:
            self.goal_pos[i], self.goal_rot[i] = goal[:3, 3], goal[:3, :3]

    def _reset_drawn(self, idx: list[int], units: Array) -> None:
        self._goal_q[idx] = units
        self._drawn = list(idx)

    def _finish_resets(self, idx: Sequence[int]) -> None:
        if self._drawn:
            self._goal_q[self._drawn] = self.physics.q_from_unit(self._goal_q[self._drawn])
            T = self.physics.tool_poses(self._goal_q[self._drawn])
            self.goal_pos[self._drawn], self.goal_rot[self._drawn] = T[:, :3, 3], T[:, :3, :3]
            self._drawn = []

    def check_options(self, options: Mapping[str, Array]) -> dict[str, Array]:
        """``goal``: a position (3,) [m] (``goal="position"``) or a pose (4, 4) with a rotation
        matrix (``goal="pose"``), within the robot's reach of the origin and, for a planar arm,
        in its plane."""
        out = super().check_options(options)
        if "goal" not in options:
            return out
        if self.goal_kind == "position":
            goal = _checked(options["goal"], (3,), "goal")
            p = goal
        else:
            goal = _checked(options["goal"], (4, 4), "goal")
            R, p = goal[:3, :3], goal[:3, 3]
            rigid = np.allclose(R.T @ R, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0
            if not rigid or not np.array_equal(goal[3], [0.0, 0.0, 0.0, 1.0]):
                raise ValueError("option 'goal' must be a homogeneous transform with a rotation matrix")
        r = self.physics.reach()
        if np.linalg.norm(p) > r:
            raise ValueError(
                f"option 'goal' {p.tolist()} lies {np.linalg.norm(p):.3g} m from the origin, beyond"
                f" the robot's reach of {r:.3g} m"
            )
        if self.model.planar:
            normal, offset = self._plane()
            if abs(normal @ p - offset) > 1e-6:
                raise ValueError(
                    f"option 'goal' {p.tolist()} lies off the plane of the planar arm {self.robot!r}"
                    f" (normal {normal.tolist()}, offset {offset:.3g} m)"
                )
        out["goal"] = goal
        return out

    def _plane(self) -> tuple[Array, float]:
        """Unit normal and offset of the plane a planar arm's tool moves in, world frame."""
        normal = self.model.base[:3, 2]
        return normal, float(normal @ forward_kinematics(self.model, np.zeros(self.n))[:3, 3])

    def _orientation_error(self, tool: Array) -> Array:
        return rotation_log(self.goal_rot @ np.swapaxes(tool[:, :3, :3], -1, -2))

    def _measure(self, tool: Array) -> dict[str, Array]:
        delta = self.goal_pos - tool[:, :3, 3]
        out = {"delta": delta, "distance": np.sqrt(np.einsum("ij,ij->i", delta, delta))}
        if self.goal_kind == "pose":
            out["orientation_error"] = self._orientation_error(tool)
        return out

    def _observe(self, tool: Array, measured: Mapping[str, Array]) -> Array:
        parts = [self.physics.features, tool[:, :3, 3], measured["delta"]]
        if self.goal_kind == "pose":
            parts += [
                matrix_to_quaternion(tool[:, :3, :3]),
                matrix_to_quaternion(self.goal_rot),
                measured["orientation_error"],
            ]
        return np.concatenate(parts, axis=-1)

    def _reward_terms(self, measured: Mapping[str, Array], action: Array) -> dict[str, Array]:
        w = self.reward_weights
        terms = {
            "distance": measured["distance"] * -w["distance"],
            "control": np.einsum("ij,ij->i", action, action) * -w["control"],
        }
        if w["velocity"]:
            terms["velocity"] = -w["velocity"] * np.sum((self.physics.qd / self.physics.qd_max) ** 2, axis=-1)
        if w["precision"]:
            terms["precision"] = precision(measured["distance"], w["precision"], self.precision_scale)
        if self.goal_kind == "pose":
            terms["orientation"] = -w["orientation"] * np.linalg.norm(measured["orientation_error"], axis=-1)
        return terms

    def _success(self, measured: Mapping[str, Array]) -> NDArray[np.bool_]:
        ok = measured["distance"] < self.success_tolerance
        if self.goal_kind == "pose":
            ok &= np.linalg.norm(measured["orientation_error"], axis=-1) < self.orientation_tolerance
        return ok

    def _extra_info(self, measured: Mapping[str, Array]) -> dict[str, Array]:
        return {"distance": measured["distance"]}

    def _outcome(
        self, tool: Array, action: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], dict[str, Array], dict[str, Array]]:
        """Position goals: the numpy methods' results in one compiled pass
        (:func:`armgym.dynamics.kernels.tasks.reach_position`, tested equal to them); pose goals:
        those methods."""
        if self.goal_kind != "position":
            return super()._outcome(tool, action)
        N, F = self.physics.features.shape
        obs, reward, distance = np.empty((N, F + 6)), np.empty(N), np.empty(N)
        success, terms = np.empty(N, dtype=np.bool_), np.empty((REACH_TERMS, N))
        sparse = self.reward_type == "sparse"
        reach_position(
            tool,
            self.physics.features,
            self.goal_pos,
            action,
            self._weights,
            self.success_tolerance,
            sparse,
            obs,
            reward,
            distance,
            success,
            terms,
        )
        measured = {"delta": obs[:, F + 3 :], "distance": distance}
        return obs, reward, success, self._terms_by_name(terms, self._term_rows), measured


class ReachEnv(ArmEnv):
    """Move the tool of a library robot to a goal drawn inside its reachable workspace.

    The goal is the tool pose at joint positions drawn uniformly inside the joint limits, so it is
    always reachable. The physics is the textbook model (:mod:`armgym.dynamics`) with the robot's
    friction always on, stepped ``frame_skip`` times at ``sim_dt`` per env step
    (``env.dt = sim_dt * frame_skip``).

    ## Action space

    ``Box(-1, 1, (n,), float32)``, scaled per joint by ``control`` (see
    :mod:`armgym.envs.physics`): torques ``a * tau_max`` [N m or N], or position / velocity
    targets for an inner PD loop at the simulation rate. Finite actions outside [-1, 1]
    saturate like an actuator and are counted in ``info["saturated"]``; NaN, inf or a wrong shape
    raise ``ValueError``.

    ## Observation space

    ``Box(float32)``; for ``goal="position"``:

    ====================  =================================  ==========
    component             size                               unit
    ====================  =================================  ==========
    cos q, sin q          2 x (revolute joints)              -
    q (prismatic)         prismatic joints                   m
    qd / qd_max           n                                  -
    tool position p       3                                  m (base frame)
    goal - p              3                                  m
    ====================  =================================  ==========

    ``goal="pose"`` appends the tool quaternion (4), the goal quaternion (4) and the orientation
    error as a rotation vector of R_goal R^T (3, rad).

    ## Reward

    Dense: ``distance = -w_d |goal - p|``, ``control = -w_u |a|^2``, ``orientation = -w_o |e_O|``
    (pose goals), ``velocity = -w_v |qd / qd_max|^2`` (off by default), ``precision = w_p
    exp(-|goal - p| / precision_scale)`` (off by default; as Track's, it pays for the last
    millimetres, where the linear term's slope is small); weights ``reward_weights`` (defaults
    ``{"distance": 1.0, "orientation": 0.3, "control": 0.01, "velocity": 0.0, "precision":
    0.0}``). Sparse: ``sparse = -1`` until success, 0 then. Each term is in
    ``info["reward_<name>"]`` and the reward is their sum.

    ## Starting state

    q uniform inside the joint limits (revolute ranges capped at [-pi, pi]), qd = 0.
    ``reset(options={"q0": ..., "qd0": ..., "goal": ...})`` sets them exactly (``goal``: a
    position (3,) or, for pose goals, a 4x4 pose), each checked first: ``q0`` inside the joint
    position limits, ``qd0`` inside the velocity limits, ``goal`` within the reach (and in the
    plane of a planar arm); a bad one raises ``ValueError`` naming it.

    ## Episode end

    Truncated after ``max_episode_steps`` (default 200, 4 s at the default dt = 0.02 s).
    Terminated on a numerical failure (``info["numerical_error"]``; the observation is the last
    finite one and the reward 0), or on success if ``terminate_on_success``.
    ``info["is_success"]``: |goal - p| < ``success_tolerance`` (default 0.05 m), and for pose goals
    the orientation error below ``orientation_tolerance`` (default 0.1 rad).

    ## Arguments

    - COMMON_ARGUMENTS
    - ``goal`` (``"position"``): ``"position"`` or ``"pose"`` (position and orientation).
    - ``orientation_tolerance`` (0.1): [rad], pose goals.
    - ``precision_scale`` (0.01): the length scale of the precision term [m].

    ## Version history

    v0: initial version.
    """

    task_class = ReachTask


class ReachVectorEnv(ArmVectorEnv):
    """Native vector version of :class:`ReachEnv` (same arguments plus ``num_envs``)."""

    task_class = ReachTask
