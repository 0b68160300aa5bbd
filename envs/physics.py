"""The physics every armgym env steps: the in-house dynamics of :mod:`armgym.dynamics`, batched.

One :class:`ArmPhysics` serves a single env (N = 1) and a native vector env (N = num_envs) alike,
so both run the same code. Actions in [-1, 1] are mapped to commands:

======================  ================================================  ===================================
control                 command                                           applied torque (every sim step)
======================  ================================================  ===================================
``torque``              tau = a * tau_max                                 tau
``position``            q* = mid + a * half range of the limits           sat(K_P (q* - q) - K_D qd, tau_max)
``position_increment``  q*_k = clip(q*_(k-1) + a * qd_max * dt, limits)   as ``position``
``velocity``            qd* = a * qd_max                                  sat(K_D (qd* - qd), tau_max)
======================  ================================================  ===================================

``position_increment`` moves the position target by at most the velocity   limit times the env
step per step, inside the (capped) joint limits; a reset sets it to the start q, so a zero action
holds the start pose. The target is part of the state: the joint features then include
``target_offset`` = q* - q (wrapped to [-pi, pi) for revolute joints), and the policy can nudge the
target until the PD torque beats a joint's Coulomb friction, which an absolute target cannot do
near the goal without knowing the dead band.

With ``gravity_compensation`` (position, position increment and velocity control) the PD law
gets the feed-forward g(q_k) of the nominal model, evaluated at the state q_k at the start of
each env step (the control rate, as a robot's controller would) and held over its ``frame_skip``
integration steps:
sat(K_P (q* - q) - K_D qd + g(q_k), tau_max), or sat(K_D (qd* - qd) + g(q_k), tau_max). The arm
then holds a commanded pose without sagging under gravity, as the position interfaces of real arms
(the Panda's among them) do. It is applied as a shift of the PD target by g(q_k) / K_P (or / K_D),
which is the same torque, saturation included.

Default PD gains give each joint, with the inertia B_jj it sees at the middle of its range, a
critically damped response at the bandwidth w = ``pd_bandwidth`` (10 rad/s by default):
K_P = B_jj w^2 and K_D = 2 B_jj w, for position control, and a velocity loop K_D = 2 B_jj w. At
rest a joint with Coulomb friction F_c does not move while |K_P (q* - q)| <= F_c, so position
control stops short of its target by up to F_c / K_P. On the PUMA 560 that is 0.024 to 0.068 rad
per joint at 10 rad/s: commanding a Reach goal's own joint positions then leaves the tool a median
4 cm from it (27 % of goals beyond the 5 cm criterion); at 20 rad/s (0.006 to 0.017 rad) 9 mm.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from armgym.dynamics import RobotModel, gravity_torque, inertia_matrix, load_robot
from armgym.dynamics.integrators import METHODS
from armgym.dynamics.simulator import CONTROLS as SIM_CONTROLS
from armgym.dynamics.simulator import OK, OUT_OF_RANGE, Simulator
from armgym.envs import checks
from armgym.envs.checks import choice

Array = NDArray[np.float64]
RANDOMIZABLE = ("mass", "friction")
#: |qd| beyond this many times the joint's velocity limit counts as a numerical blow-up.
EXPLOSION_FACTOR = 1e3
#: the default bandwidth [rad/s] of the PD gains of position and velocity control
PD_BANDWIDTH = 10.0
#: the envs' control modes (module table): the simulator's, and position control of a target
#: that the action moves (the simulator runs it as ``position``)
CONTROLS = (*SIM_CONTROLS, "position_increment")
#: the control modes whose PD law tracks a position target (gains K_P, K_D)
POSITION_CONTROLS = ("position", "position_increment")


class Stepped(NamedTuple):
    """What :meth:`ArmPhysics.step` returns."""

    tools: Array  #: tool poses (N, 4, 4) at the new states
    numerical: NDArray[np.bool_]  #: (N,) the step failed numerically (state kept)
    out_of_range: NDArray[np.bool_]  #: (N,) a prismatic joint far beyond its limits (state kept)
    all_ok: bool  #: every robot stepped (both flags all False)


class ArmPhysics:
    """Batched robot state (q, qd) and its time stepping, for ``num_envs`` robots.

    Args:
        robot: library name, path to a YAML robot file or a URDF (with one leaf), or a
            :class:`RobotModel` (a URDF loaded with ``load_robot(path, tip=..., extras=...)``).
        num_envs: number of robots stepped together.
        control: ``"torque"``, ``"position"``, ``"position_increment"`` or ``"velocity"``
            (module table).
        sim_dt: integration step [s]; frame_skip: integration steps per env step.
        integrator: ``"semi_implicit_euler"`` or ``"rk4"``.
        disturbance_std: std of a random wrench on the tool, (force [N], moment [N m]), drawn
            every env step, or 0 for none.
        randomize: per-episode relative spread of model parameters, e.g. ``{"mass": 0.1,
            "friction": 0.2}``: each link's mass and inertia (its rotor's included) and its friction are
            scaled by a factor uniform in [1 - s, 1 + s].
        kp, kd: PD gains (n,) overriding the defaults.
        pd_bandwidth: w [rad/s] of the default gains (module docstring), position and velocity
            control only.
        gravity_compensation: add g(q) to the PD law of the position and velocity controls
            (module docstring); needs positive gains.
    """

    def __init__(
        self,
        robot: str | Path | RobotModel,
        num_envs: int = 1,
        control: str = "torque",
        sim_dt: float = 0.005,
        frame_skip: int = 4,
        integrator: str = "semi_implicit_euler",
        disturbance_std: float | Sequence[float] = 0.0,
        randomize: Mapping[str, float] | None = None,
        kp: Sequence[float] | None = None,
        kd: Sequence[float] | None = None,
        gravity_compensation: bool = False,
        pd_bandwidth: float = PD_BANDWIDTH,
    ) -> None:
        choice("control", control, CONTROLS)
        self.pd_bandwidth = checks.positive("pd_bandwidth", pd_bandwidth, high=1e4)
        if control == "torque" and self.pd_bandwidth != PD_BANDWIDTH:
            raise ValueError(
                "pd_bandwidth sets the PD gains of control='position', 'position_increment' or 'velocity';"
                " with control='torque' there is no PD loop"
            )
        self.gravity_compensation = checks.flag("gravity_compensation", gravity_compensation)
        if self.gravity_compensation and control == "torque":
            raise ValueError(
                "gravity_compensation applies to control='position', 'position_increment' or 'velocity'"
                " (their PD law gets g(q)); with control='torque' the action is the whole joint torque"
            )
        choice("integrator", integrator, METHODS)
        frame_skip = checks.integer("frame_skip", frame_skip, 1, 10_000)
        num_envs = checks.integer("num_envs", num_envs, 1)
        if not isinstance(robot, str | Path | RobotModel):
            raise TypeError(
                f"robot must be a library name, a path to a robot file or a RobotModel, got {robot!r}"
            )
        self.model: RobotModel = robot if isinstance(robot, RobotModel) else load_robot(robot)
        m = self.model
        self.n, self.num_envs = m.n, int(num_envs)
        self.control = control
        self.sim_dt, self.frame_skip = checks.positive("sim_dt", sim_dt, high=1.0), frame_skip
        self.integrator = integrator
        self.dt = self.sim_dt * self.frame_skip
        std = checks.vector("disturbance_std", disturbance_std, 2, low=0.0, high=1e6)
        self.disturbance_std = std
        self._disturbed = bool(np.any(std > 0))
        self.randomize = {}
        for key, spread in checks.mapping("randomize", randomize).items():
            choice("randomize keys", key, RANDOMIZABLE)
            self.randomize[key] = checks.number(f"randomize[{key!r}]", spread, 0.0, 1.0, high_open=True)
        lo, hi = m.position_limits[:, 0], m.position_limits[:, 1]
        self.q_low = np.where(m.revolute, np.maximum(lo, -np.pi), lo)
        self.q_high = np.where(m.revolute, np.minimum(hi, np.pi), hi)
        self._q_span = self.q_high - self.q_low
        self._check_step_resolves_friction()
        self.tau_max = m.torque_limits.copy()
        self.qd_max = m.velocity_limits.copy()
        self._inv_qd_max = 1.0 / self.qd_max
        B_mid = np.diag(inertia_matrix(m, 0.5 * (self.q_low + self.q_high)))
        w = self.pd_bandwidth
        kp = B_mid * w**2 if kp is None else checks.vector("kp", kp, self.n, low=0.0, high=1e12)
        kd = B_mid * 2 * w if kd is None else checks.vector("kd", kd, self.n, low=0.0, high=1e12)
        if self.gravity_compensation:
            gain, gain_name = (kp, "kp") if control in POSITION_CONTROLS else (kd, "kd")
            if np.any(gain <= 0):
                raise ValueError(
                    f"gravity_compensation needs every {gain_name} > 0 (it shifts the PD target by"
                    f" g(q) / {gain_name}), got {gain_name}={np.round(gain, 6).tolist()}"
                )
            self._inv_gc_gain = 1.0 / gain
        # prismatic joints are not stopped by their limits in the model; far beyond them the
        # episode ends (``out_of_range``) so that observations stay inside their declared bounds
        span = self.q_high - self.q_low
        self.q_bound_low = np.where(m.revolute, -np.inf, self.q_low - 10 * span)
        self.q_bound_high = np.where(m.revolute, np.inf, self.q_high + 10 * span)
        self.sim = Simulator(
            m,
            self.num_envs,
            self.sim_dt,
            frame_skip,
            integrator,
            "position" if control == "position_increment" else control,
            kp=kp,
            kd=kd,
            tau_max=self.tau_max,
            qd_bound=EXPLOSION_FACTOR * self.qd_max,
            q_bounds=(self.q_bound_low, self.q_bound_high),
            per_env_models=bool(self.randomize),
        )
        self.q, self.qd = self.sim.q, self.sim.qd  # the simulator's state arrays (not copies)
        self.incremental = control == "position_increment"
        #: the position targets q* (N, n) of ``position_increment`` control (reset to the start q)
        self.target = np.zeros((self.num_envs, self.n)) if self.incremental else None
        self._target_step = self.qd_max * self.dt
        #: the joint features at the state of the last :meth:`observe`
        self.features = np.zeros((self.num_envs, self.joint_feature_size))
        self.wrench = self.sim.wrench  # contact wrench at the end of the last step
        self._all_ok = np.zeros(self.num_envs, dtype=bool)
        self._all_ok.setflags(write=False)

    def _check_step_resolves_friction(self) -> None:
        """``ValueError`` when ``sim_dt`` is too long for the robot's viscous friction: a joint
        velocity decays under F_v at the rates lambda of B^-1 F_v (up to 1/s), and the integrator
        must resolve the fastest, sim_dt * lambda_max < 1 for semi-implicit Euler (beyond it the
        velocity flips sign every step and Coulomb joints are stopped dead) and < 2.7 for RK4 (its
        stability limit is 2.78). lambda_max over 64 seeded joint positions inside the limits,
        with the ``randomize`` spreads at their worst (friction up, mass down)."""
        m = self.model
        if not np.any(m.viscous > 0):
            return
        Q = np.random.default_rng(0).uniform(self.q_low, self.q_high, (64, self.n))
        B = inertia_matrix(m, Q)
        spread = (1 + self.randomize.get("friction", 0.0)) / (1 - self.randomize.get("mass", 0.0))
        L = np.linalg.cholesky(B)  # eigenvalues of B^-1 D = those of L^-1 D L^-T (symmetric)
        Linv = np.linalg.inv(L)
        rate = np.linalg.eigvalsh(Linv @ ((m.viscous * spread)[:, None] * np.swapaxes(Linv, -1, -2))).max()
        limit = 1.0 if self.integrator == "semi_implicit_euler" else 2.7
        if self.sim_dt * rate >= limit:
            raise ValueError(
                f"sim_dt={self.sim_dt:g} s is too long for {m.name}'s viscous friction: a joint velocity"
                f" decays in 1/lambda = {1e3 / rate:.3g} ms (lambda the largest eigenvalue of B^-1 F_v),"
                f" and {self.integrator} needs sim_dt * lambda < {limit:g}: use sim_dt <"
                f" {limit / rate:.3g} s (and frame_skip to keep the env step)"
            )

    # ------------------------------------------------------------------ commands and models

    def command(self, action: Array) -> Array:
        """Commands (N, n) from actions (N, n) already clipped to [-1, 1], at the current state
        (which gravity compensation reads). With ``position_increment`` this moves
        :attr:`target` (once per env step: the env calls it before each physics step)."""
        if self.control == "torque":
            return action * self.tau_max
        if self.control == "position":
            u = 0.5 * (self.q_low + self.q_high) + action * 0.5 * (self.q_high - self.q_low)
        elif self.incremental:
            np.clip(self.target + action * self._target_step, self.q_low, self.q_high, out=self.target)
            u = self.target.copy()
        else:
            u = action * self.qd_max
        if self.gravity_compensation:
            u = u + gravity_torque(self.model, self.q) * self._inv_gc_gain
        return u

    def randomize_models(self, idx: Sequence[int], rngs: Sequence[np.random.Generator]) -> None:
        """Draw new masses and friction for the envs in ``idx`` (one generator each)."""
        if not self.randomize:
            return
        for i, rng in zip(idx, rngs, strict=True):
            draws = rng.uniform(-1, 1, (self.n, 2))  # per link: mass, friction
            s_m = 1.0 + draws[:, 0] * self.randomize.get("mass", 0.0)
            s_f = 1.0 + draws[:, 1] * self.randomize.get("friction", 0.0)
            self.sim.set_model(i, self.model.scaled(mass=s_m, friction=s_f))

    # ------------------------------------------------------------------ stepping

    def step(self, command: Array, rngs: Sequence[np.random.Generator] | None = None) -> Stepped:
        """Advance every robot by one env step under ``command`` (N, n) and observe the states it
        leaves (as :meth:`observe`, in the same compiled pass).

        ``numerical`` flags a non-finite or exploding state or a B not positive definite,
        ``out_of_range`` a prismatic joint far beyond its limits; robots with either keep their
        state from before the step."""
        H = None
        if self._disturbed:
            H = np.zeros((self.num_envs, 6))
            for i, rng in enumerate(rngs):
                H[i, :3] = -rng.normal(size=3) * self.disturbance_std[0]
                H[i, 3:] = -rng.normal(size=3) * self.disturbance_std[1]
        ok, tools, features = self.sim.step_observe(command, H, self._inv_qd_max)
        self.features = self._with_target_offset(features)
        if ok:
            return Stepped(tools, self._all_ok, self._all_ok, True)
        st = self.sim.status
        out_of_range = st == OUT_OF_RANGE
        return Stepped(tools, (st != OK) & ~out_of_range, out_of_range, False)

    def reach(self, within_limits: bool = False) -> float:
        """An upper bound [m] on the distance of the tool point from the base-frame origin: over
        every state the simulation allows (prismatic joints up to their out-of-range bounds, the
        bound observations are declared with), or, ``within_limits``, with the prismatic joints
        inside their position limits (the workspace tasks draw paths in). The two agree for
        revolute arms. Computed once per argument (the tasks' resets ask for it per env)."""
        cache = self.__dict__.setdefault("_reaches", {})
        if within_limits not in cache:
            cache[within_limits] = self._reach_bound(within_limits)
        return cache[within_limits]

    def _reach_bound(self, within_limits: bool) -> float:
        """:meth:`reach`, computed from the model's link offsets."""
        m = self.model
        r = float(np.linalg.norm(m.base[:3, 3]) + np.linalg.norm(m.tool[:3, 3]))
        low, high = (self.q_low, self.q_high) if within_limits else (self.q_bound_low, self.q_bound_high)
        for i, lk in enumerate(m.links):  # the constant offsets of each link transform
            r += float(np.linalg.norm(m.pre[i][:3, 3]) + np.linalg.norm(m.post[i][:3, 3])) + abs(lk.d)
            if not m.revolute[i]:
                r += max(abs(low[i]), abs(high[i]))
        return r

    def reset_targets(self, idx: Sequence[int]) -> None:
        """``position_increment``: the targets of the envs ``idx`` set to their (new) q."""
        if self.incremental:
            self.target[idx] = self.q[idx]

    @property
    def joint_feature_size(self) -> int:
        """Length of :meth:`joint_features`: 2 per revolute joint, 1 per prismatic, plus n (and n
        more with ``position_increment``)."""
        return self.sim.feature_size + (self.n if self.incremental else 0)

    def joint_feature_layout(self) -> list[tuple[str, int]]:
        """The components of :meth:`joint_features` in order, (name, size): ``cos_q`` and ``sin_q``
        of the revolute joints, ``q_prismatic`` [m], with ``position_increment`` ``target_offset``
        (q* - q [rad or m], revolute joints wrapped to [-pi, pi)), and ``qd_scaled`` (qd / qd_max,
        every joint)."""
        n_rev = int(self.model.revolute.sum())
        target = [("target_offset", self.n)] if self.incremental else []
        return [
            ("cos_q", n_rev),
            ("sin_q", n_rev),
            ("q_prismatic", self.n - n_rev),
            *target,
            ("qd_scaled", self.n),
        ]

    def joint_feature_bounds(self) -> tuple[Array, Array]:
        """Bounds of :meth:`joint_features`: [-1, 1] for cos/sin, the out-of-range bounds for
        prismatic q, [-pi, pi] (revolute) or the target range less the out-of-range bounds
        (prismatic) for the target offset, +-EXPLOSION_FACTOR for qd / qd_max."""
        rev = self.model.revolute
        n_rev = int(rev.sum())
        low = [-np.ones(2 * n_rev), self.q_bound_low[~rev]]
        high = [np.ones(2 * n_rev), self.q_bound_high[~rev]]
        if self.incremental:
            low.append(np.where(rev, -np.pi, self.q_low - self.q_bound_high))
            high.append(np.where(rev, np.pi, self.q_high - self.q_bound_low))
        low.append(-EXPLOSION_FACTOR * np.ones(self.n))
        high.append(EXPLOSION_FACTOR * np.ones(self.n))
        return np.concatenate(low), np.concatenate(high)

    def _target_offset(self) -> Array:
        """q* - q (N, n) of ``position_increment``, revolute joints wrapped to [-pi, pi)."""
        offset = self.target - self.q
        rev = self.model.revolute
        offset[:, rev] = np.remainder(offset[:, rev] + np.pi, 2 * np.pi) - np.pi
        return offset

    def _with_target_offset(self, features: Array) -> Array:
        """The simulator's joint features (N, 2 n_R + n_P + n) with ``position_increment``'s
        target offset inserted before qd / qd_max (a new array), else ``features`` itself."""
        if not self.incremental:
            return features
        k = features.shape[1] - self.n
        return np.concatenate((features[:, :k], self._target_offset(), features[:, k:]), axis=1)

    def tool_poses(self, q: Array | None = None) -> Array:
        """Tool poses (N, 4, 4) at the current state, or (M, 4, 4) of the nominal model at joint
        positions ``q`` (M, n) (fresh arrays, compiled: :meth:`Simulator.tool_poses`)."""
        return self.sim.tool_poses(q)

    def observe(self) -> Array:
        """Tool poses (N, 4, 4) at the current state, and :attr:`features` (the
        :meth:`joint_features`) computed with them in one compiled pass: what the envs read after
        every step and reset (the numpy path took two thirds of a two-link env's non-physics time
        at 4096 envs)."""
        tools, features = self.sim.observe(self._inv_qd_max)
        self.features = self._with_target_offset(features)
        return tools

    def joint_features(self) -> Array:
        """(cos q, sin q) for revolute joints, q for prismatic ones, and qd / qd_max: (N, 2 n_R + n_P + n)
        (numpy; the envs read the same from :attr:`features`, filled by :meth:`observe`)."""
        rev = self.model.revolute
        target = [self._target_offset()] if self.incremental else []
        parts = (np.cos(self.q[:, rev]), np.sin(self.q[:, rev]), self.q[:, ~rev], *target)
        return np.concatenate((*parts, self.qd * self._inv_qd_max), axis=1)

    def sample_q(self, rng: np.random.Generator) -> Array:
        """Uniform joint positions inside the (capped) limits, (n,): ``rng.uniform(q_low, q_high)``,
        the same numbers from the same stream, written out (``uniform`` with array bounds costs
        6x as much, a few microseconds per reset)."""
        return self.q_from_unit(rng.random(self.n))

    def q_from_unit(self, unit: Array) -> Array:
        """Joint positions (..., n) at the fractions ``unit`` (..., n) in [0, 1) of the (capped)
        limits: what :meth:`sample_q` makes of ``rng.random(n)``, for many envs in one pass (the
        resets draw each env's numbers from its own generator and transform them together)."""
        return self.q_low + self._q_span * unit
