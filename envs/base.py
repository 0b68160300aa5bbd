"""Task-independent machinery shared by every armgym env, single and native vector.

A task (:class:`ArmTask` subclass) holds the batched logic for N robots: start states and goals,
observations, named reward terms, success. :class:`ArmEnv` runs it with N = 1 as a
``gymnasium.Env``; :class:`ArmVectorEnv` runs it with N = num_envs as a
``gymnasium.vector.VectorEnv`` with its own time limit and same-step autoreset. Both execute the
same code on the same per-env random generators, so they give the same results from the same
seeds and actions (tested).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from numpy.typing import NDArray

from armgym.dynamics.robot import RobotModel
from armgym.dynamics.simulator import all_finite, saturation, tick
from armgym.envs import checks
from armgym.envs.physics import ArmPhysics

Array = NDArray[np.float64]
REWARD_TYPES = ("dense", "sparse")


class RewardWeights(dict):
    """A task's reward weights, fixed when the env is made: the compiled step of a task reads them
    once, so changing them afterwards would be ignored. Assigning raises ``TypeError`` instead;
    make an env with ``reward_weights={...}`` for other weights. Pickles and copies as a dict."""

    def _fixed(self, *args: Any, **kwargs: Any) -> None:
        raise TypeError(
            "reward_weights are fixed when the env is made (its step reads them then);"
            " make a new env with reward_weights={...} instead"
        )

    __setitem__ = __delitem__ = __ior__ = _fixed  # type: ignore[assignment]
    update = pop = popitem = clear = setdefault = _fixed  # type: ignore[assignment]

    def __reduce__(self) -> tuple[type, tuple[dict[str, float]]]:
        return type(self), (dict(self),)


class ArmTask:
    """Batched task logic. Subclasses define ``observation_layout``, ``reference``,
    ``_reset_one``, ``_measure``, ``_observe``, ``_reward_terms`` and ``_success``; kwargs not
    consumed by the task go to :class:`ArmPhysics`.

    Data flow of a step, explicit: the tool poses give the task's measurements
    (``_measure(tool)``: a dict of named arrays, e.g. the goal distance), and observation,
    reward terms, success and the extra info are each computed from them, with no state kept
    between those calls."""

    default_robot: ClassVar[str] = "two_link_planar"
    env_id: ClassVar[str] = ""  # the registered id, for error messages
    reward_weights_default: ClassVar[dict[str, float]] = {}

    def __init__(
        self,
        num_envs: int,
        robot: str | RobotModel | None = None,
        max_episode_steps: int = 200,
        reward_type: str = "dense",
        reward_weights: Mapping[str, float] | None = None,
        success_tolerance: float = 0.05,
        terminate_on_success: bool = False,
        **physics_kwargs: Any,
    ) -> None:
        checks.choice("reward_type", reward_type, REWARD_TYPES)
        max_episode_steps = checks.integer("max_episode_steps", max_episode_steps, 1)
        success_tolerance = checks.positive("success_tolerance", success_tolerance, high=100.0)
        terminate_on_success = checks.flag("terminate_on_success", terminate_on_success)
        weights = {**self.reward_weights_default, "success": 0.0}
        for key, w in checks.mapping("reward_weights", reward_weights).items():
            if key not in weights:
                raise ValueError(f"reward_weights: unknown reward term {key!r}; terms: {sorted(weights)}")
            weights[key] = checks.number(f"reward_weights[{key!r}]", w, -1e6, 1e6)
        self.reward_weights = RewardWeights(weights)
        self.robot = self.default_robot if robot is None else robot
        self.physics = ArmPhysics(self.robot, num_envs=num_envs, **physics_kwargs)
        self.model = self.physics.model
        self.num_envs, self.n = num_envs, self.model.n
        self.max_episode_steps = max_episode_steps
        self.reward_type = reward_type
        self.success_tolerance = float(success_tolerance)
        self.terminate_on_success = bool(terminate_on_success)
        self.t = np.zeros(num_envs, dtype=np.int64)
        self.rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(num_envs)]
        self.last_obs = np.zeros((num_envs, self.obs_size))

    # -- to be provided by each task ------------------------------------------------------

    def observation_layout(self) -> list[tuple[str, int]]:
        """The observation's components in order, (name, size): the joint features of
        :meth:`ArmPhysics.joint_feature_layout`, then the task's own (``tool``, ``target_delta``,
        ...). Controllers read observations through it (:meth:`observation_slices`)."""
        raise NotImplementedError

    def reference(self) -> tuple[Array, Array, Array]:
        """What the tool should do now: position [m], velocity [m/s] and acceleration [m/s^2] of
        the target, each (N, 3) in the base frame (a fixed goal has zero velocity and
        acceleration). A controller that plans with the reference reads it here; the observation
        carries the position and, for Track, the velocity."""
        raise NotImplementedError

    def _reset_one(self, i: int, rng: np.random.Generator, options: Mapping[str, Any], start: Array) -> None:
        """Draw env i's task (goal, path, surface) from its generator ``rng`` and its checked
        ``options``; ``start`` (4, 4) is its tool pose at the start state, which
        :meth:`_set_starts` has drawn (the poses of all resetting envs are computed at once)."""
        raise NotImplementedError

    def _finish_resets(self, idx: Sequence[int]) -> None:
        """What the resets of the envs ``idx`` leave to compute for all of them at once (after
        every :meth:`_reset_one`): nothing by default."""

    def _measure(self, tool: Array) -> dict[str, Array]:
        """What the task measures at the tool poses ``tool`` (N, 4, 4): named arrays (N, ...)."""
        raise NotImplementedError

    def _observe(self, tool: Array, measured: Mapping[str, Array]) -> Array:
        raise NotImplementedError

    def _reward_terms(self, measured: Mapping[str, Array], action: Array) -> dict[str, Array]:
        raise NotImplementedError

    def _success(self, measured: Mapping[str, Array]) -> NDArray[np.bool_]:
        raise NotImplementedError

    def _before_step(self) -> None:
        """Hook run before the physics step (e.g. to move a reference)."""

    def _after_step(self, measured: Mapping[str, Array]) -> None:
        """Hook run once per step with its measurements, before ``_extra_info`` (e.g. to
        accumulate an episode statistic)."""

    # -- shared -------------------------------------------------------------------------------

    @property
    def obs_size(self) -> int:
        """Length of one observation: the sum of :meth:`observation_layout`'s sizes."""
        return sum(size for _, size in self.observation_layout())

    def observation_slices(self) -> dict[str, slice]:
        """Each component of :meth:`observation_layout` by name: its slice of an observation."""
        out, k = {}, 0
        for name, size in self.observation_layout():
            out[name] = slice(k, k + size)
            k += size
        return out

    def observation_space(self) -> spaces.Box:
        low, high = self.observation_bounds()
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

    def observation_bounds(self) -> tuple[Array, Array]:
        """Per-component bounds (finite: each holds by construction, nothing is clipped)."""
        raise NotImplementedError

    def render_items(self, i: int) -> list[tuple[str, Any]]:
        """What the renderer draws beside the arm for env i: ("point", p), ("path", P), ..."""
        return []

    @classmethod
    def arguments(cls) -> list[str]:
        """Every keyword argument the env accepts (the task's, the shared ones, the physics')."""
        return checks.accepted_arguments(cls.__init__, ArmTask.__init__, ArmPhysics.__init__)

    @classmethod
    def check_arguments(cls, kwargs: Mapping[str, Any]) -> None:
        """``TypeError`` naming the env id and listing the arguments for an unknown keyword."""
        known = [*cls.arguments(), "render_mode"]
        unknown = [k for k in kwargs if k not in known]
        if unknown:
            raise TypeError(
                f"{cls.env_id}: unknown argument {unknown[0]!r}; its arguments: {', '.join(known)}"
            )

    def option_rows(self, idx: Sequence[int], options: Mapping[str, Any] | None) -> list[dict[str, Array]]:
        """The reset options of each env in ``idx``, checked (:meth:`check_options`) before any env
        is touched: a value (shared) or one row per env. ``ValueError`` names the option."""
        if not options:  # nothing to check
            return [{} for _ in idx]
        options = dict(options)
        shapes = self.option_shapes()
        unknown = set(options) - set(shapes)
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; allowed: {sorted(shapes)}")
        arrays = {key: _option_array(v, key) for key, v in options.items()}
        return [
            self.check_options({key: _row(v, k, len(idx), key, shapes[key]) for key, v in arrays.items()})
            for k in range(len(idx))
        ]

    def check_options(self, options: Mapping[str, Array]) -> dict[str, Array]:
        """One env's reset options, checked: ``q0`` inside the position limits and ``qd0`` inside
        the velocity limits, joint by joint. Tasks check their own keys after ``super()``."""
        m = self.model
        out = dict(options)
        if "q0" in options:
            q0 = out["q0"] = _checked(options["q0"], (self.n,), "q0")
            for j in range(self.n):
                lo, hi = m.position_limits[j]
                if not lo <= q0[j] <= hi:
                    raise ValueError(
                        f"option 'q0': joint {j + 1} = {q0[j]:g} lies outside its position limits"
                        f" [{lo:g}, {hi:g}]"
                    )
        if "qd0" in options:
            qd0 = out["qd0"] = _checked(options["qd0"], (self.n,), "qd0")
            for j in range(self.n):
                if abs(qd0[j]) > m.velocity_limits[j]:
                    raise ValueError(
                        f"option 'qd0': joint {j + 1} = {qd0[j]:g} exceeds its velocity limit"
                        f" {m.velocity_limits[j]:g}"
                    )
        return out

    def reset_envs(self, idx: Sequence[int], options: Mapping[str, Any] | None = None) -> Array:
        """Reset the envs in ``idx`` (their generators in ``self.rngs``); returns all observations.
        Every option is checked first: a bad one raises with no env changed.

        Each env draws from its own generator: its model's spreads (``randomize``), its start q
        (unless ``q0``), then its task (goal, path, surface). Without options (every automatic
        reset) the start q and the task's first :attr:`reset_units` numbers come from one call,
        the same numbers as two calls give, and the task takes them for all envs at once
        (:meth:`_reset_drawn`). 4096 two-link resets: 9.3 ms, against 24 to 38 ms with a call
        per env (about 30 env steps' time; the README's "Environments")."""
        idx = list(idx)
        rows = self.option_rows(idx, options)
        self.physics.randomize_models(idx, [self.rngs[i] for i in idx])
        if any(rows):
            self._set_starts(idx, rows)
            self._reset_each(idx, rows)
        else:
            self._reset_drawn(idx, self._set_starts(idx, rows, self.reset_units))
        self.t[idx] = 0
        self._finish_resets(idx)
        tool = self.physics.observe()
        obs = self._observe(tool, self._measure(tool))
        self.last_obs[idx] = obs[idx]
        return obs

    #: how many numbers ``rng.random`` gives a task's reset without options first (0: the task
    #: draws from the generators itself, in :meth:`_reset_one`)
    reset_units: int = 0

    def _reset_drawn(self, idx: list[int], units: Array) -> None:
        """The task's resets of the envs ``idx`` without options, ``units`` (len(idx),
        :attr:`reset_units`) their first numbers from their generators: by default
        :meth:`_reset_each`."""
        self._reset_each(idx, [{} for _ in idx])

    def _reset_each(self, idx: list[int], rows: list[dict[str, Array]]) -> None:
        """:meth:`_reset_one` of every env of ``idx`` with its checked options, at its start pose
        (all computed at once)."""
        starts = self.physics.tool_poses(self.physics.q[idx])
        for k, i in enumerate(idx):
            self._reset_one(i, self.rngs[i], rows[k], starts[k])

    def option_shapes(self) -> dict[str, tuple[int, ...]]:
        """The reset options and the shape of one env's value (a vector env takes that shape,
        shared, or one row per env)."""
        return {"q0": (self.n,), "qd0": (self.n,)}

    def _set_starts(self, idx: list[int], rows: list[dict[str, Array]], units: int = 0) -> Array:
        """Start states of the envs ``idx``: the checked ``q0``/``qd0`` options, else q drawn
        inside the limits (:meth:`ArmPhysics.sample_q`'s numbers from each env's generator,
        transformed in one pass) and qd = 0. An env that draws its q draws ``units`` numbers more
        in the same call; returns them, (envs drawn, ``units``)."""
        ph, n = self.physics, self.n
        drawn = [k for k, row in enumerate(rows) if "q0" not in row]
        unit = np.array([self.rngs[idx[k]].random(n + units) for k in drawn]).reshape(len(drawn), n + units)
        if drawn:
            ph.q[[idx[k] for k in drawn]] = ph.q_from_unit(unit[:, :n])
        ph.qd[idx] = 0.0
        for k, row in enumerate(rows):
            if "q0" in row:
                ph.q[idx[k]] = row["q0"]
            if "qd0" in row:
                ph.qd[idx[k]] = row["qd0"]
        ph.reset_targets(idx)
        return unit[:, n:]

    def step(
        self, action: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], NDArray[np.bool_], dict[str, Array]]:
        """One env step for all N envs; ``action`` (N, n) finite. Returns batched results."""
        N = self.num_envs
        saturated = np.empty(N, dtype=np.int64)
        a = action if not saturation(action, saturated) else np.minimum(np.maximum(action, -1.0), 1.0)
        self._before_step()
        stepped = self.physics.step(self.physics.command(a), self.rngs)
        truncated = np.empty(N, dtype=np.bool_)
        tick(self.t, self.max_episode_steps, truncated)
        obs, reward, success, terms, measured = self._outcome(stepped.tools, a)
        if stepped.all_ok:
            terminated = np.zeros(N, dtype=np.bool_)
        else:  # never hand out a state the integrator could not produce
            terminated = stepped.numerical | stepped.out_of_range
            obs[terminated] = self.last_obs[terminated]
            reward[terminated] = 0.0
            for v in terms.values():
                v[terminated] = 0.0
        if self.terminate_on_success:
            terminated = terminated | success
        if self.terminate_on_success or not stepped.all_ok:
            truncated &= ~terminated
        self.last_obs = obs
        info: dict[str, Array] = {f"reward_{k}": v for k, v in terms.items()}
        info["is_success"] = success
        info["saturated"] = saturated
        info["numerical_error"] = stepped.numerical
        info["out_of_range"] = stepped.out_of_range
        self._after_step(measured)
        info.update(self._extra_info(measured))
        return obs, reward, terminated, truncated, info

    def _outcome(
        self, tool: Array, action: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], dict[str, Array], dict[str, Array]]:
        """What a step at the tool poses ``tool`` (N, 4, 4) under the clipped ``action`` yields:
        (observations, rewards (N,), success (N,), the named reward terms, the measurements), from
        the task's ``_measure``, ``_observe``, ``_success`` and ``_reward_terms`` (a task may
        compute the same in one compiled pass)."""
        measured = self._measure(tool)
        obs = self._observe(tool, measured)
        success = self._success(measured)
        if self.reward_type == "sparse":
            terms = {"sparse": success - 1.0}
        else:
            terms = self._reward_terms(measured, action)
            if self.reward_weights["success"]:
                terms["success"] = self.reward_weights["success"] * success
        values = list(terms.values())
        reward = values[0] + values[1] if len(values) == 2 else np.sum(values, axis=0)
        return obs, reward, success, terms, measured

    def _extra_info(self, measured: Mapping[str, Array]) -> dict[str, Array]:
        """The step's task-specific ``info`` entries (N,), from its measurements."""
        return {}

    def _compiled_term_rows(
        self, always: Sequence[str], optional: Sequence[str], rows: Mapping[str, int]
    ) -> tuple[tuple[str, int], ...]:
        """(name, row) of each reward term a compiled outcome reports in its term array (rows
        ``rows``), named and ordered as the numpy methods give them: ``sparse`` alone, or the
        dense terms ``always`` and those of ``optional`` whose weight is not zero."""
        if self.reward_type == "sparse":
            return (("sparse", rows["sparse"]),)
        names = [*always, *(name for name in optional if self.reward_weights[name])]
        return tuple((name, rows[name]) for name in names)

    @staticmethod
    def _terms_by_name(terms: Array, term_rows: tuple[tuple[str, int], ...]) -> dict[str, Array]:
        """The rows of a compiled outcome's term array (terms, N) by their names."""
        return {name: terms[row] for name, row in term_rows}


def precision(error: Array, weight: float, scale: float) -> Array:
    """The precision reward term of Reach and Track, ``weight * exp(-error / scale)`` (N,), from
    the goal distance or tracking error ``error`` (N,) [m] and the length scale ``scale`` [m]."""
    return weight * np.exp(-error / scale)


def _row(v: Array, k: int, count: int, key: str, shape: tuple[int, ...]) -> Array:
    """Env k's value of an option: ``v`` itself when it has one env's ``shape``, row k when it
    has one row per env (count, *shape)."""
    if v.shape == (count, *shape) and v.shape != shape:
        return v[k]
    if v.shape != shape:
        rows = f" or ({count}, {', '.join(map(str, shape))}) for {count} envs" if count > 1 else ""
        raise ValueError(f"option {key!r} must have shape {shape}{rows}, got {v.shape}")
    return v


def _option_array(v: Any, key: str) -> Array:
    try:
        return np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"option {key!r} must be numeric: {err}") from err


def _checked(v: Array, shape: tuple[int, ...], name: str) -> Array:
    if v.shape != shape:
        raise ValueError(f"option {name!r} must have shape {shape}, got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"option {name!r} contains NaN or inf")
    return v


def check_action(action: Any, shape: tuple[int, ...]) -> Array:
    """The action as float64 of ``shape``; ``ValueError`` for a wrong shape or NaN/inf."""
    try:
        a = np.asarray(action, dtype=np.float64, order="C")  # the kernels' one array layout
    except (TypeError, ValueError) as err:
        raise ValueError(f"action must be a numeric array of shape {shape}: {err}") from err
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    if not all_finite(a.reshape(-1)):
        raise ValueError("action contains NaN or inf")
    return a


# The arguments every env shares, spliced into each env's docstring at the "- COMMON_ARGUMENTS" line
COMMON_ARGUMENTS = """\
    - ``robot`` (``"two_link_planar"``): library robot name, path to a robot YAML file or a URDF,
      or a :class:`~armgym.dynamics.RobotModel`.
    - ``control`` (``"torque"``): ``"torque"``, ``"position"``, ``"position_increment"`` (a
      position target the action moves, by up to qd_max * dt a step) or ``"velocity"`` (inner PD
      loop; :mod:`armgym.envs.physics`).
    - ``sim_dt`` (0.005): integration step [s].
    - ``frame_skip`` (4): integration steps per env step; ``env.dt = sim_dt * frame_skip``.
    - ``integrator`` (``"semi_implicit_euler"``): or ``"rk4"``.
    - ``max_episode_steps`` (200): time limit of the env itself (``gym.make``'s argument of the
      same name adds Gymnasium's TimeLimit wrapper instead).
    - ``reward_type`` (``"dense"``): or ``"sparse"``.
    - ``reward_weights`` (None): overrides of the term weights listed under Reward, and
      ``"success"`` (0.0): a dense-reward bonus ``w_s`` while ``info["is_success"]`` (a shaping
      term for training; the success criterion itself is unchanged).
    - ``success_tolerance`` (0.05): [m].
    - ``terminate_on_success`` (False): end the episode at the first success.
    - ``disturbance_std`` (0.0): std of a random tool wrench drawn every step, a number or
      (force [N], moment [N m]).
    - ``randomize`` (None): per-episode relative spread of parameters, e.g. ``{"mass": 0.1,
      "friction": 0.2}`` (seeded).
    - ``kp`` (None): PD position gains (n,), default from the inertia at mid-range.
    - ``kd`` (None): PD damping / velocity gains (n,).
    - ``gravity_compensation`` (False): with a position or velocity control, add the model's g(q)
      (at each env step's start) to the PD law, so the arm holds a commanded pose without sagging.
    - ``pd_bandwidth`` (10.0): [rad/s] of the default PD gains of position and velocity control,
      K_P = B_jj w^2, K_D = 2 B_jj w (B_jj the joint's inertia at mid-range); a stiffer loop stops
      closer to its target against Coulomb friction (:mod:`armgym.envs.physics`).
    - ``render_mode`` (None): ``"rgb_array"`` or ``"human"``.
"""


class ArmEnv(gym.Env):
    """A single robot. Subclasses set ``task_class``; kwargs go to the task (see its docstring)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.__doc__:
            cls.__doc__ = cls.__doc__.replace("    - COMMON_ARGUMENTS\n", COMMON_ARGUMENTS)

    task_class: ClassVar[type[ArmTask]]
    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"], "render_fps": 50}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self._kwargs = dict(kwargs)
        self.task_class.check_arguments(kwargs)
        self.task = self.task_class(num_envs=1, **kwargs)
        n = self.task.n
        self.action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        self.observation_space = self.task.observation_space()
        self.dt = self.task.physics.dt
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        self._renderer = None

    @property
    def model(self):
        return self.task.model

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self.task.option_rows([0], options)  # a bad option changes nothing
        super().reset(seed=seed)
        self.task.rngs[0] = self.np_random
        obs = self.task.reset_envs([0], options)
        return obs[0].astype(np.float32), {}

    def step(self, action):
        a = check_action(action, (self.task.n,))
        obs, reward, terminated, truncated, info = self.task.step(a.reshape(1, -1))
        info = {k: v[0] for k, v in info.items()}  # numpy scalars (np.float64 is a float)
        return obs[0].astype(np.float32), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        from armgym.envs.rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.task, human=self.render_mode == "human")
        frame = self._renderer.draw(0)
        return None if self.render_mode == "human" else frame

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state


class ArmVectorEnv(VectorEnv):
    """``num_envs`` robots stepped by one batched dynamics call, with their own time limit and
    same-step autoreset: an env that ends is reset inside ``step``; its last observation and info
    are in ``info["final_obs"]`` / ``info["final_info"]`` (masks ``_final_obs``, ``_final_info``)."""

    task_class: ClassVar[type[ArmTask]]
    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": 50,
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None")
        self.task_class.check_arguments(kwargs)
        self.num_envs = num_envs
        self.render_mode = render_mode
        self._kwargs = dict(kwargs)
        self.task = self.task_class(num_envs=num_envs, **kwargs)
        n = self.task.n
        self.single_action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.single_observation_space = self.task.observation_space()
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.dt = self.task.physics.dt
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.dt)}
        self._renderer = None

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} ints, got {len(seeds)}")
        self.task.option_rows(range(self.num_envs), options)  # a bad option changes nothing
        if seed is not None or not hasattr(self, "_seeded"):
            self.task.rngs = [seeding.np_random(s)[0] for s in seeds]
            self._seeded = True
        obs = self.task.reset_envs(range(self.num_envs), options)
        return obs.astype(np.float32), {}

    def step(self, actions):
        a = check_action(actions, (self.num_envs, self.task.n))
        obs, reward, terminated, truncated, info = self.task.step(a)
        done = terminated | truncated
        mask = np.ones(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {}
        for k, v in info.items():
            infos[k], infos[f"_{k}"] = v, mask
        if done.any():
            idx = np.flatnonzero(done)
            final_obs = np.zeros_like(obs, dtype=np.float32)
            final_obs[idx] = obs[idx]
            infos["final_obs"], infos["_final_obs"] = final_obs, done.copy()
            infos["final_info"] = {k: v for k, v in infos.items() if k not in ("final_obs", "_final_obs")}
            infos["_final_info"] = done.copy()
            obs = self.task.reset_envs(idx)
        return obs.astype(np.float32), reward, terminated, truncated, infos

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from armgym.envs.rendering import Renderer

        if self._renderer is None:
            self._renderer = Renderer(self.task, human=False)
        return tuple(self._renderer.draw(i) for i in range(self.num_envs))

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
