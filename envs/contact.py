"""``armgym/Contact-v0``: slide the tool along a compliant surface while regulating the normal force."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics.simulator import CONTACT_ROWS, CONTACT_TERMS, contact_outcome
from armgym.envs import checks
from armgym.envs.base import ArmEnv, ArmTask, ArmVectorEnv, _checked
from armgym.envs.trajectories import Paths, evaluate_with_preview, random_plane, reference_now

Array = NDArray[np.float64]


class ContactTask(ArmTask):
    """Batched logic of the Contact task (documented on :class:`ContactEnv`)."""

    default_robot = "two_link_planar"
    env_id = "armgym/Contact-v0"
    reward_weights_default: ClassVar[dict[str, float]] = {
        "tracking": 1.0,
        "force": 0.5,
        "control": 0.01,
        "approach": 0.0,
    }

    def __init__(
        self,
        num_envs: int,
        desired_force: float = 20.0,
        stiffness: float = 5000.0,
        damping: float = 100.0,
        friction: float = 0.1,
        path_size: float = 0.1,
        path_period: float = 3.0,
        preview_steps: tuple[int, ...] = (5, 10),
        **kwargs: Any,
    ) -> None:
        self.desired_force = checks.positive("desired_force", desired_force, 1e6)
        self.stiffness = checks.positive("stiffness", stiffness, 1e9)
        self.damping = checks.number("damping", damping, 0.0, 1e9)
        self.friction = checks.number("friction", friction, 0.0, 10.0)
        # path_size: a fraction of the robot's reach with its joints inside their limits
        self.path_size = checks.number("path_size", path_size, 0.0, 1.0, low_open=True, high_open=True)
        self.path_period = checks.positive("path_period", path_period, high=1e4)
        self.preview_steps = checks.steps("preview_steps", preview_steps)
        super().__init__(num_envs, **kwargs)
        self.planar = self.model.planar
        self.paths = Paths.empty(num_envs)
        w = self.reward_weights
        self._weights = np.array(
            [
                *(w[name] for name in ("tracking", "force", "control", "approach", "success")),
                self.desired_force,
                self.stiffness,
                self.success_tolerance,
            ]
        )
        #: the reward terms the compiled step reports, named as the numpy methods name them
        self._term_rows = self._compiled_term_rows(
            ("tracking", "force", "control"), ("approach", "success"), CONTACT_ROWS
        )

    def observation_layout(self) -> list[tuple[str, int]]:
        return [
            *self.physics.joint_feature_layout(),
            ("tool", 3),
            ("target_delta", 3),
            ("preview", 3 * len(self.preview_steps)),
            ("depth", 1),
            ("wrench", 6),
            ("desired_force", 1),
        ]

    def reference(self) -> tuple[Array, Array, Array]:
        return reference_now(self.paths, self.t, self.physics.dt)

    def surface(self) -> tuple[Array, Array]:
        """The surface of each env: unit normal (N, 3) (pointing out of it, towards the free
        space) and a point on it (N, 3) [m], base frame."""
        return self.physics.sim.surfaces()

    def option_shapes(self) -> dict[str, tuple[int, ...]]:
        return {**super().option_shapes(), "surface": (6,)}

    def check_options(self, options: Mapping[str, Array]) -> dict[str, Array]:
        """``surface``: [normal (3, non-zero), point (3) [m]], the point within the reach."""
        out = super().check_options(options)
        if "surface" in options:
            surface = out["surface"] = _checked(options["surface"], (6,), "surface")
            if np.linalg.norm(surface[:3]) < 1e-9:
                raise ValueError("option 'surface' must be [normal (3, non-zero), point (3)]")
            r = self.physics.reach()
            if np.linalg.norm(surface[3:]) > r:
                raise ValueError(
                    f"option 'surface' point {surface[3:].tolist()} lies beyond the robot's reach"
                    f" of {r:.3g} m"
                )
        return out

    def observation_bounds(self) -> tuple[Array, Array]:
        jl, jh = self.physics.joint_feature_bounds()
        r = self.physics.reach()
        k = 3 * len(self.preview_steps)
        # f_n <= k delta + d |v|, delta <= 2 r (tool and surface point within r of the origin),
        # |v| <= sum_j |qd_j| 2 r with |qd_j| below the blow-up bound; friction adds mu f_n
        from armgym.envs.physics import EXPLOSION_FACTOR

        v_max = EXPLOSION_FACTOR * float(np.sum(self.physics.qd_max)) * 2 * r
        f_max = (self.stiffness * 2 * r + self.damping * v_max) * (1 + self.friction)
        low = np.concatenate(
            [jl, np.full(3, -r), np.full(3, -4 * r), np.full(k, -4 * r), [-2 * r], np.full(6, -f_max), [0.0]]
        )
        high = np.concatenate(
            [
                jh,
                np.full(3, r),
                np.full(3, 4 * r),
                np.full(k, 4 * r),
                [2 * r],
                np.full(6, f_max),
                [self.desired_force],
            ]
        )
        return low, high

    def _reset_one(self, i: int, rng: np.random.Generator, options: Mapping[str, Any], start: Array) -> None:
        start = start[:3, 3]
        if self.planar:  # surface normal against gravity (in the robot's plane), path along it
            g = -np.array(self.model.gravity, float)
            g[2] = 0.0  # the in-plane part; +y when gravity is normal to the plane (arm laid flat)
            normal = g / np.linalg.norm(g) if np.linalg.norm(g) > 1e-9 else np.array([0.0, 1.0, 0.0])
            u = np.array([-normal[1], normal[0], 0.0])
        else:
            normal = np.array([0.0, 0.0, 1.0])
            u, _ = random_plane(rng, False)
            u = u - (u @ normal) * normal
            u /= np.linalg.norm(u)
        surface = options.get("surface")
        if surface is not None:  # [normal (3), point (3)], checked
            normal, point = surface[:3] / np.linalg.norm(surface[:3]), surface[3:]
            u = np.cross(normal, [0.0, 0.0, 1.0]) if self.planar else np.cross(normal, [1.0, 0.0, 0.0])
            if np.linalg.norm(u) < 1e-9:
                u = np.cross(normal, [0.0, 1.0, 0.0])
            u /= np.linalg.norm(u)
        else:
            point = start  # the tool starts on the surface
        self.physics.sim.set_surface(i, normal, point, self.stiffness, self.damping, self.friction)
        on_surface = start - ((start - point) @ normal) * normal
        size = self.path_size * self.physics.reach(within_limits=True) * rng.uniform(0.5, 1.0)
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        self.paths.set(i, "line", on_surface, sign * u, _cross(normal, u), size, self.path_period)

    def _measure(self, tool: Array) -> dict[str, Array]:
        p = tool[:, :3, 3]
        pos, _ = evaluate_with_preview(self.paths, self.t, self.physics.dt, self.preview_steps)
        delta = pos - p[:, None, :]
        normal, point = self.surface()
        # f_n: the tool presses along -n; the wrench h is what the tool exerts on the surface
        normal_force = -np.einsum("ij,ij->i", self.physics.wrench[:, :3], normal)
        tangential = delta[:, 0] - np.einsum("ij,ij->i", delta[:, 0], normal)[:, None] * normal
        return {
            "delta": delta,
            "depth": np.einsum("ij,ij->i", point - p, normal),
            "normal_force": normal_force,
            "force_error": np.abs(normal_force - self.desired_force),  # |f_n - f_d| [N]
            "tracking_error": np.sqrt(np.einsum("ij,ij->i", tangential, tangential)),
        }

    def _observe(self, tool: Array, measured: Mapping[str, Array]) -> Array:
        delta = measured["delta"]
        parts = [
            self.physics.features,
            tool[:, :3, 3],
            delta[:, 0],
            delta[:, 1:].reshape(self.num_envs, -1),
            measured["depth"][:, None],
            self.physics.wrench,
            np.full((self.num_envs, 1), self.desired_force),
        ]
        return np.concatenate(parts, axis=-1)

    def _reward_terms(self, measured: Mapping[str, Array], action: Array) -> dict[str, Array]:
        w = self.reward_weights
        terms = {
            "tracking": -w["tracking"] * measured["tracking_error"],
            "force": -w["force"] * measured["force_error"] / self.desired_force,
            "control": -w["control"] * np.einsum("ij,ij->i", action, action),
        }
        if w["approach"]:  # the height above the surface in units of the desired depth f_d / k
            height = np.maximum(-measured["depth"], 0.0)
            terms["approach"] = -w["approach"] * height * (self.stiffness / self.desired_force)
        return terms

    def _success(self, measured: Mapping[str, Array]) -> NDArray[np.bool_]:
        force_ok = measured["force_error"] < 0.2 * self.desired_force
        return (measured["tracking_error"] < self.success_tolerance) & force_ok

    def _outcome(
        self, tool: Array, action: Array
    ) -> tuple[Array, Array, NDArray[np.bool_], dict[str, Array], dict[str, Array]]:
        """The numpy methods' results (``_measure``, ``_observe``, ``_success``, ``_reward_terms``)
        in one compiled pass after the paths' (:func:`armgym.dynamics.kernels.tasks.contact_outcome`,
        tested equal to them)."""
        pos, _ = evaluate_with_preview(self.paths, self.t, self.physics.dt, self.preview_steps)
        normal, point = self.surface()
        features = self.physics.features
        N, F = features.shape
        obs = np.empty((N, F + 14 + 3 * len(self.preview_steps)))
        reward, tracking, force = np.empty(N), np.empty(N), np.empty(N)
        success = np.empty(N, dtype=np.bool_)
        terms = np.empty((CONTACT_TERMS, N))
        wrench = np.ascontiguousarray(self.physics.wrench)
        sparse = self.reward_type == "sparse"
        args = (tool, features, pos, wrench, normal, point, action, self._weights, sparse)
        contact_outcome(*args, obs, reward, tracking, force, success, terms)
        terms_by_name = self._terms_by_name(terms, self._term_rows)
        return obs, reward, success, terms_by_name, {"tracking_error": tracking, "normal_force": force}

    def _extra_info(self, measured: Mapping[str, Array]) -> dict[str, Array]:
        return {"tracking_error": measured["tracking_error"], "normal_force": measured["normal_force"]}

    def render_items(self, i: int) -> list[tuple[str, Any]]:
        point = self.surface()[1][i]
        along = self.paths.u[i] * self.physics.reach() * 0.6
        surface = np.stack([point - along, point + along])
        p = (self.physics.tool_poses()[i])[:3, 3]
        scale = 0.2 * self.physics.reach() / max(self.desired_force, 1e-9)
        force_on_tool = -self.physics.wrench[i, :3]
        return [("segment", surface), ("arrow", (p, scale * force_on_tool))]


class ContactEnv(ArmEnv):
    """Slide the tool along a straight path on a compliant surface while pressing on it with a
    desired normal force. The surface is a plane with a spring-damper normal force and Coulomb
    friction (smoothed at low speed): with penetration delta = (point - p) . n > 0 the surface
    pushes on the tool with f_n = max(0, k delta - d (v . n)) along n plus friction mu f_n against
    the sliding velocity; the wrench the tool exerts, h = -that, enters the dynamics as -J^T h at
    every simulation step.

    ## Observation space

    ====================================  ===============  ==========
    component                             size             unit
    ====================================  ===============  ==========
    joint features (as Reach)             2 n_R + n_P + n  -, m
    tool position p                       3                m
    path reference r(t) - p               3                m
    preview r(t + k dt) - p               3 x len(preview_steps)  m
    penetration depth delta               1                m
    measured wrench h (tool on surface)   6                N, N m
    desired normal force                  1                N
    ====================================  ===============  ==========

    ## Reward

    ``tracking = -w_t |tangential part of r - p|``, ``force = -w_f |f_n - f_d| / f_d``,
    ``control = -w_u |a|^2`` (defaults 1.0, 0.5, 0.01), and ``approach = -w_a max(0, -delta) k /
    f_d`` (off by default: the height above the surface in units of the desired depth, a shaping
    term that leads a tool that has left the surface back to it, where the force term is flat
    at f_n = 0). Success: tracking error below
    ``success_tolerance`` and |f_n - f_d| < 0.2 f_d. ``info["normal_force"]`` is f_n [N].

    ## Starting state

    q uniform inside the limits, qd = 0, the surface through the start tool position: normal
    against gravity in the robot's plane for planar robots (+y if gravity is normal to that
    plane), +z for spatial ones (a table);
    ``reset(options={"surface": [n (3), point (3)]})`` places it exactly.

    ## Arguments

    - COMMON_ARGUMENTS
    - ``desired_force`` (20.0): normal force to regulate [N].
    - ``stiffness`` (5000.0): surface stiffness k [N/m].
    - ``damping`` (100.0): surface damping d [N s/m].
    - ``friction`` (0.1): friction coefficient mu.
    - ``path_size`` (0.1): length of the path as a fraction of the reach bound (joints inside
      their limits).
    - ``path_period`` (3.0): duration of the move along the path [s].
    - ``preview_steps`` ((5, 10)): steps ahead of the previewed reference points.

    ## Version history

    v0: initial version.
    """

    task_class = ContactTask


class ContactVectorEnv(ArmVectorEnv):
    """Native vector version of :class:`ContactEnv` (same arguments plus ``num_envs``)."""

    task_class = ContactTask


def _cross(a: Array, b: Array) -> Array:
    """a x b of two 3-vectors: ``np.cross``'s products and differences, bit for bit, without its
    axis handling (which took most of a reset: 4096 Contact resets spent 0.36 s in it)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
