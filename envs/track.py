"""``armgym/Track-v0``: follow a time-parameterised end-effector path."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.simulator import TRACK_ROWS, TRACK_TERMS, track_outcome
from armgym.envs import checks
from armgym.envs.base import ArmEnv, ArmTask, ArmVectorEnv, _checked, precision
from armgym.envs.trajectories import (
    KINDS,
    Paths,
    evaluate_with_preview,
    plane_of,
    reference_now,
)

Array = NDArray[np.float64]


class TrackTask(ArmTask):
    """Batched logic of the Track task (documented on :class:`TrackEnv`)."""

    default_robot = "two_link_planar"
    env_id = "armgym/Track-v0"
    reward_weights_default: ClassVar[dict[str, float]] = {"tracking": 1.0, "control": 0.01, "precision": 0.0}

    def __init__(
        self,
        num_envs: int,
        paths: tuple[str, ...] = KINDS,
        path_size: float = 0.15,
        path_period: float = 4.0,
        preview_steps: tuple[int, ...] = (5, 10, 20),
        precision_scale: float = 0.01,
        **kwargs: Any,
    ) -> None:
        if isinstance(paths, str) or not isinstance(paths, tuple | list) or not paths:
            raise ValueError(f"paths must be a non-empty sequence of {KINDS}, got {paths!r}")
        self.path_kinds = tuple(checks.choice(f"paths[{i}]", k, KINDS) for i, k in enumerate(paths))
        self._kind_index = np.array([KINDS.index(k) for k in self.path_kinds])  # into KINDS
        # path_size: a fraction of the robot's reach with its joints inside their limits
        self.path_size = checks.number("path_size", path_size, 0.0, 1.0, low_open=True, high_open=True)
        self.path_period = checks.positive("path_period", path_period, high=1e4)
        self.preview_steps = checks.steps("preview_steps", preview_steps)
        self.precision_scale = checks.positive("precision_scale", precision_scale, high=1e3)
        kwargs.setdefault("success_tolerance", 0.05)
        super().__init__(num_envs, **kwargs)
        self.paths = Paths.empty(num_envs)
        self.planar = self.model.planar
        self.sq_error_sum = np.zeros(num_envs)
        w = self.reward_weights
        self._weights = np.array(
            [w["tracking"], w["control"], w["precision"], w["success"], self.precision_scale]
        )
        #: the reward terms the compiled step reports, named as the numpy methods name them
        self._term_rows = self._compiled_term_rows(
            ("tracking", "control"), ("precision", "success"), TRACK_ROWS
        )

    def observation_layout(self) -> list[tuple[str, int]]:
        return [
            *self.physics.joint_feature_layout(),
            ("tool", 3),
            ("target_delta", 3),
            ("reference_velocity", 3),
            ("preview", 3 * len(self.preview_steps)),
        ]

    def reference(self) -> tuple[Array, Array, Array]:
        return reference_now(self.paths, self.t, self.physics.dt)

    def option_shapes(self) -> dict[str, tuple[int, ...]]:
        return {**super().option_shapes(), "path": (4,), "plane": (2, 3)}

    def observation_bounds(self) -> tuple[Array, Array]:
        jl, jh = self.physics.joint_feature_bounds()
        r = self.physics.reach()
        # the fastest path the reset options accept (size r, period path_period / 2): the circle's
        # speed is r w; the figure eight's, r w sqrt(cos^2 wt + cos^2 2wt), reaches sqrt(2) r w,
        # all of it along one axis where the path's plane holds that axis (found by `make fuzz`)
        vmax = np.sqrt(2.0) * 2 * np.pi * r / (0.5 * self.path_period)
        k = 3 * len(self.preview_steps)
        low = np.concatenate([jl, np.full(3, -r), np.full(3, -4 * r), np.full(3, -vmax), np.full(k, -4 * r)])
        high = np.concatenate([jh, np.full(3, r), np.full(3, 4 * r), np.full(3, vmax), np.full(k, 4 * r)])
        return low, high

    def _draws(self, rng: np.random.Generator) -> tuple[Array | None, int, float, float, float]:
        """An env's random path, from its generator, in the order every reset draws it: the
        Gaussian (3, 2) its plane comes from (:func:`random_plane`'s numbers; None for a planar
        robot, whose plane is x-y), the index of its kind in ``paths``, its size [m], period [s]
        and phase [rad]."""
        G = None if self.planar else rng.normal(size=(3, 2))
        k = rng.integers(len(self.path_kinds))
        size = self.path_size * self.physics.reach(within_limits=True) * rng.uniform(0.5, 1.0)
        period = self.path_period * rng.uniform(0.75, 1.25)
        return G, k, size, period, rng.uniform(-np.pi, np.pi)

    def _reset_drawn(self, idx: list[int], units: Array) -> None:
        """:meth:`_reset_one` without options for all ``idx`` at once: each env's numbers drawn
        from its generator (:meth:`_draws`), the planes' QR in one call."""
        G, k, size, period, phase = zip(*(self._draws(self.rngs[i]) for i in idx), strict=True)
        u, v = plane_of(None if self.planar else np.array(G))
        start = self.physics.tool_poses(self.physics.q[idx])[:, :3, 3]
        self.paths.set_rows(idx, self._kind_index[list(k)], start, u, v, size, period, phase)
        self.sq_error_sum[idx] = 0.0

    def _reset_one(self, i: int, rng: np.random.Generator, options: Mapping[str, Any], start: Array) -> None:
        start = start[:3, 3]
        G, k, size, period, phase = self._draws(rng)
        u, v = plane_of(G)
        kind = self.path_kinds[k]
        path = options.get("path")
        if path is not None:  # [kind index, size, period, phase], checked
            kind, size, period, phase = KINDS[int(path[0])], float(path[1]), float(path[2]), float(path[3])
        if "plane" in options:  # rows u, v, checked orthonormal
            u, v = options["plane"]
        self.paths.set(i, kind, start, u, v, size, period, phase)
        self.sq_error_sum[i] = 0.0

    def check_options(self, options: Mapping[str, Array]) -> dict[str, Array]:
        """``path``: [kind index (0: circle, 1: figure eight, 2: line; see ``KINDS``), size [m],
        period [s], phase [rad]] with 0 < size <= the reach and period >= half ``path_period``;
        ``plane`` (2, 3): the orthonormal u, v the path is drawn in (planar robots: in x-y)."""
        out = super().check_options(options)
        if "path" in options:
            path = out["path"] = _checked(options["path"], (4,), "path")
            if path[0] not in range(len(KINDS)):
                raise ValueError(f"option 'path': kind index must be 0 to {len(KINDS) - 1}, got {path[0]:g}")
            r = self.physics.reach()
            if not (0 < path[1] <= r and path[2] >= 0.5 * self.path_period):
                raise ValueError(
                    f"option 'path' needs 0 < size <= {r:.3g} m and period >= {0.5 * self.path_period:.3g} s,"
                    f" got size {path[1]:g}, period {path[2]:g}"
                )
        if "plane" in options:
            plane = out["plane"] = _checked(options["plane"], (2, 3), "plane")
            if np.abs(plane @ plane.T - np.eye(2)).max() > 1e-9:
                raise ValueError(f"option 'plane': its rows u, v must be orthonormal, got {plane.tolist()}")
            if self.planar and np.abs(plane[:, 2]).max() > 1e-9:
                raise ValueError(
                    f"option 'plane': {self.model.name} moves in the x-y plane, got {plane.tolist()}"
                )
        return out

    def _measure(self, tool: Array) -> dict[str, Array]:
        pos, vel = evaluate_with_preview(self.paths, self.t, self.physics.dt, self.preview_steps)
        delta = pos - tool[:, None, :3, 3]
        error = np.sqrt(np.einsum("ij,ij->i", delta[:, 0], delta[:, 0]))
        return {"delta": delta, "reference_velocity": vel[:, 0], "tracking_error": error}

    def _observe(self, tool: Array, measured: Mapping[str, Array]) -> Array:
        delta = measured["delta"]
        parts = [
            self.physics.features,
            tool[:, :3, 3],
            delta[:, 0],
            measured["reference_velocity"],
            delta[:, 1:].reshape(self.num_envs, -1),
        ]
        return np.concatenate(parts, axis=-1)

    def _reward_terms(self, measured: Mapping[str, Array], action: Array) -> dict[str, Array]:
        w, error = self.reward_weights, measured["tracking_error"]
        terms = {
            "tracking": -w["tracking"] * error,
            "control": -w["control"] * np.einsum("ij,ij->i", action, action),
        }
        if w["precision"]:
            terms["precision"] = precision(error, w["precision"], self.precision_scale)
        return terms

    def _success(self, measured: Mapping[str, Array]) -> NDArray[np.bool_]:
        return measured["tracking_error"] < self.success_tolerance

    def _outcome(
        self, tool: Array, action: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], dict[str, Array], dict[str, Array]]:
        """The numpy methods' results (``_measure``, ``_observe``, ``_success``, ``_reward_terms``)
        in one compiled pass after the paths' (:func:`armgym.dynamics.kernels.tasks.track_outcome`,
        tested equal to them)."""
        pos, vel = evaluate_with_preview(self.paths, self.t, self.physics.dt, self.preview_steps)
        features = self.physics.features
        N, F = features.shape
        obs = np.empty((N, F + 9 + 3 * len(self.preview_steps)))
        reward, error = np.empty(N), np.empty(N)
        success, terms = np.empty(N, dtype=np.bool_), np.empty((TRACK_TERMS, N))
        sparse = self.reward_type == "sparse"
        track_outcome(
            tool,
            features,
            pos,
            vel,
            action,
            self._weights,
            self.success_tolerance,
            sparse,
            obs,
            reward,
            error,
            success,
            terms,
        )
        terms_by_name = self._terms_by_name(terms, self._term_rows)
        return obs, reward, success, terms_by_name, {"tracking_error": error}

    def _after_step(self, measured: Mapping[str, Array]) -> None:
        self.sq_error_sum += measured["tracking_error"] ** 2  # the episode's running RMS

    def _extra_info(self, measured: Mapping[str, Array]) -> dict[str, Array]:
        rms = np.sqrt(self.sq_error_sum / np.maximum(self.t, 1))
        return {"tracking_error": measured["tracking_error"], "rms_error": rms}

    def render_items(self, i: int) -> list[tuple[str, Any]]:
        T = self.paths.period[i]
        sub = Paths(
            self.paths.kind[i : i + 1],
            self.paths.start[i : i + 1],
            self.paths.u[i : i + 1],
            self.paths.v[i : i + 1],
            self.paths.size[i : i + 1],
            self.paths.period[i : i + 1],
            self.paths.phase[i : i + 1],
        )
        path, _ = sub.evaluate(np.linspace(0, T, 100)[None])
        now, _ = sub.evaluate(np.array([[self.physics.dt * self.t[i]]]))
        return [("path", path[0]), ("point", now[0, 0])]


class TrackEnv(ArmEnv):
    """Follow a time-parameterised end-effector path: a circle, a figure-eight or a straight line
    with a smooth (quintic) timing law, drawn per episode, starting at the tool's start position.

    ## Action space

    As :class:`armgym.envs.reach.ReachEnv`.

    ## Observation space

    ====================================  ===============  ===========
    component                             size             unit
    ====================================  ===============  ===========
    joint features (as Reach)             2 n_R + n_P + n  -, m
    tool position p                       3                m
    reference r(t) - p                    3                m
    reference velocity r_dot(t)           3                m/s
    preview r(t + k dt) - p               3 x len(preview_steps)  m
    ====================================  ===============  ===========

    ## Reward

    ``tracking = -w_t |r(t) - p|``, ``control = -w_u |a|^2`` (defaults 1.0, 0.01) and
    ``precision = w_p exp(-|r - p| / precision_scale)`` (default weight 0: off), a term that pays
    for following within millimetres, where the linear term's slope alone is small beside the
    other terms; sparse: -1 while |r - p| >= ``success_tolerance``. Terms in
    ``info["reward_<name>"]``; ``info["tracking_error"]`` and the running ``info["rms_error"]`` [m].

    ## Starting state and paths

    q uniform inside the limits, qd = 0; the path starts at the tool position, in the x-y plane for
    planar robots and a random plane otherwise; size ``path_size`` x reach x U(0.5, 1), period
    ``path_period`` x U(0.75, 1.25) [s]. The size is a fraction of an upper bound on the reach
    (prismatic joints inside their limits), so a path near the workspace boundary may be partly
    unreachable. ``reset(options={"q0": ...,
    "qd0": ..., "path": [kind index into (circle, figure_eight, line), size, period, phase],
    "plane": [u, v]})`` (the plane's orthonormal axes, (2, 3): with ``path`` a reset repeats an
    episode's reference exactly, also on a spatial arm whose plane is otherwise drawn anew).

    ## Episode end

    As Reach: truncation after ``max_episode_steps`` (200), termination on numerical failure.

    ## Arguments

    - COMMON_ARGUMENTS
    - ``paths`` (``("circle", "figure_eight", "line")``): the kinds drawn from.
    - ``path_size`` (0.15): path size as a fraction of the reach bound (joints inside their limits).
    - ``path_period`` (4.0): period of the path (line: duration of the move) [s].
    - ``preview_steps`` ((5, 10, 20)): steps ahead of the previewed reference points.
    - ``precision_scale`` (0.01): the length scale of the precision term [m].

    ## Version history

    v0: initial version.
    """

    task_class = TrackTask


class TrackVectorEnv(ArmVectorEnv):
    """Native vector version of :class:`TrackEnv` (same arguments plus ``num_envs``)."""

    task_class = TrackTask
