"""A batch of robots stepped together by the compiled integrator: the one object that owns the
packed model(s), the actuation gains, the contact planes, the state bounds and the scratch of
:mod:`armgym.dynamics.kernels`, so that nothing above it indexes a kernel array.

Per integration step of ``sim_dt`` (``substeps`` of them per :meth:`Simulator.step`), with the
command u held:

- actuation (``control``): ``"torque"``: tau = u; ``"position"``: tau = sat(K_P (u - q) - K_D qd);
  ``"velocity"``: tau = sat(K_D (u - qd)), saturated at tau_max;
- contact: against a compliant plane (normal n, point x, stiffness k, damping d, friction mu)
  with penetration delta = (x - p) . n > 0 the surface pushes with f_n = max(0, k delta - d v . n)
  along n plus mu f_n against the sliding velocity; the wrench the tool exerts, h = -that, enters
  as -J^T h (Siciliano et al. 2009, eq. 7.42) beside the external wrench given to the step;
- direct dynamics with Coulomb stick-slip (:func:`armgym.dynamics.forward_dynamics`) and the
  integrator (:mod:`armgym.dynamics.integrators`).

:func:`actuation_torque` and :func:`contact_wrench` are the same laws written with numpy, one state
at a time, for reading and for the tests that check the kernels against them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armgym.dynamics import kernels
from armgym.dynamics import layout as L
from armgym.dynamics.integrators import METHODS
from armgym.dynamics.jacobians import geometric_jacobian
from armgym.dynamics.kernels import tasks
from armgym.dynamics.kinematics import forward_kinematics
from armgym.dynamics.parameters import pack
from armgym.dynamics.robot import RobotModel

Array = NDArray[np.float64]
CONTROLS = {
    "torque": L.CONTROL_TORQUE,
    "position": L.CONTROL_POSITION,
    "velocity": L.CONTROL_VELOCITY,
}
#: status of a state after :meth:`Simulator.step` (one per robot)
OK, NOT_PD, NONFINITE, EXPLODED, OUT_OF_RANGE = (
    kernels.STATUS_OK,
    kernels.STATUS_NOT_PD,
    kernels.STATUS_NONFINITE,
    kernels.STATUS_EXPLODED,
    kernels.STATUS_OUT_OF_RANGE,
)
#: compiled check of a 1-D float64 array: True when every entry is finite (cheaper per call than
#: ``np.isfinite(a).all()`` on the small arrays of a single env step)
all_finite = kernels.all_finite
#: the envs' compiled step (:mod:`armgym.dynamics.kernels.tasks`, twins of their numpy methods):
#: the bookkeeping every task's step does and the Reach, Track and Contact tasks' outcomes, with
#: the rows of their reward-term arrays (and :func:`path_references` below); the envs reach the
#: kernels only through this module
saturation, tick, reach_position = tasks.saturation, tasks.tick, tasks.reach_position
REACH_TERMS, REACH_ROWS = tasks.REACH_TERMS, tasks.REACH_ROWS
track_outcome, TRACK_TERMS, TRACK_ROWS = tasks.track_outcome, tasks.TRACK_TERMS, tasks.TRACK_ROWS
contact_outcome, CONTACT_TERMS, CONTACT_ROWS = tasks.contact_outcome, tasks.CONTACT_TERMS, tasks.CONTACT_ROWS


def path_references(
    kind: NDArray[np.int64],
    start: Array,
    u: Array,
    v: Array,
    size: Array,
    period: Array,
    phase: Array,
    t: Array,
) -> tuple[Array, Array, Array]:
    """The tracking tasks' N paths at times t (N, K) [s], compiled (``kernels.tasks``, threaded
    for a large batch): positions [m], velocities [m/s] and accelerations [m/s^2], each
    (N, K, 3). The paths come as :class:`armgym.envs.trajectories.Paths` holds them, every array
    C-contiguous: kind (N,) int64 (0 circle, 1 figure-eight, 2 line), start, u, v (N, 3) [m, unit,
    unit], size (N,) [m], period (N,) [s], phase (N,) [rad]; t float64."""
    pos, vel, acc = (np.empty(t.shape + (3,)) for _ in range(3))
    kernel = tasks.path_references_parallel if kernels.threaded(t.shape[0]) else tasks.path_references
    kernel(kind, start, u, v, size, period, phase, t, pos, vel, acc)
    return pos, vel, acc


#: the plane's friction acts against v / sqrt(|v|^2 + FRICTION_SMOOTHING) for a sliding velocity v:
#: smoothed below about 1 mm/s [m^2/s^2]
FRICTION_SMOOTHING = 1e-6


class Simulator:
    """``num_envs`` robots of ``model``, state ``q``, ``qd`` (N, n) stepped in place.

    Args:
        model: the robot.
        num_envs: N.
        sim_dt: integration step [s]; substeps: integration steps per :meth:`step`.
        integrator: ``"semi_implicit_euler"`` or ``"rk4"``.
        control: ``"torque"``, ``"position"`` or ``"velocity"`` (module docstring).
        kp, kd: PD gains (n,) of the position / velocity laws; tau_max (n,): the torque limit they
            saturate at (default the model's torque limits).
        qd_bound (n,): |qd| beyond it ends a step as ``EXPLODED``; q_bounds ((n,), (n,)): q beyond
            them ends it as ``OUT_OF_RANGE`` (defaults: none).
        per_env_models: one packed model per robot (:meth:`set_model`), for domain randomisation.

    Each robot has a contact plane, off until :meth:`set_surface` places it.

    A robot whose step fails keeps its state from before the step; ``status`` (N,) says why.
    """

    def __init__(
        self,
        model: RobotModel,
        num_envs: int,
        sim_dt: float,
        substeps: int = 1,
        integrator: str = "semi_implicit_euler",
        control: str = "torque",
        kp: ArrayLike | None = None,
        kd: ArrayLike | None = None,
        tau_max: ArrayLike | None = None,
        qd_bound: ArrayLike | None = None,
        q_bounds: tuple[ArrayLike, ArrayLike] | None = None,
        per_env_models: bool = False,
    ) -> None:
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {tuple(CONTROLS)}, got {control!r}")
        if integrator not in METHODS:
            raise ValueError(f"integrator must be one of {tuple(METHODS)}, got {integrator!r}")
        n = model.n
        self.model, self.n, self.num_envs = model, n, int(num_envs)
        self.sim_dt, self.substeps = float(sim_dt), int(substeps)
        self.control, self._mode = control, CONTROLS[control]
        self.integrator, self._method = integrator, METHODS[integrator]
        ctrl = np.zeros((L.CTRL_ROWS, n))
        ctrl[L.CTRL_KP] = 0.0 if kp is None else kp
        ctrl[L.CTRL_KD] = 0.0 if kd is None else kd
        ctrl[L.CTRL_TAU_MAX] = model.torque_limits if tau_max is None else tau_max
        ctrl[L.CTRL_QD_BOUND] = np.inf if qd_bound is None else qd_bound
        low, high = (-np.inf, np.inf) if q_bounds is None else q_bounds
        ctrl[L.CTRL_Q_LOW], ctrl[L.CTRL_Q_HIGH] = low, high
        self._ctrl = ctrl
        base = pack(model)
        self.per_env_models = bool(per_env_models)
        self._P = np.array(np.repeat(base[None], self.num_envs, 0) if per_env_models else base[None])
        # read-only, as every packed model is: the kernels then meet one array type and are
        # compiled once (numba compiles a kernel again for each mutability of its arguments)
        self._P.setflags(write=False)
        self._P_made = base[None]  # the model it was made with (tool_poses at given q)
        self._P_made.setflags(write=False)
        # the joint kinds for the observation pass: writable, as the empty arrays the simulation
        # driver passes where it observes nothing (one compilation of the lanes' blocks)
        self._revolute = np.array(model.revolute, dtype=np.bool_)
        #: length of the joint features :meth:`observe` gives: cos q and sin q (revolute), q
        #: (prismatic), qd
        self.feature_size = n + int(self._revolute.sum()) + n
        self._plane = np.zeros((self.num_envs, L.PLANE_SIZE))
        self._contact = False  # whether any robot has a plane (set_surface)
        self.q = np.zeros((self.num_envs, n))
        self.qd = np.zeros((self.num_envs, n))
        self.wrench = np.zeros((self.num_envs, 6))  # what each tool exerts on its plane, last step
        self.status = np.zeros(self.num_envs, dtype=np.int64)
        self._no_h = np.zeros((1, 6))

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._contact = bool(np.any(self._plane[:, L.PLANE_ACTIVE] > 0.5))  # not in older pickles
        self._P.setflags(write=False)  # an unpickled array comes back writable
        self._P_made = state.get("_P_made", pack(self.model)[None])  # not in older pickles
        self._P_made.setflags(write=False)
        self._revolute = np.array(self._revolute)  # older pickles held it read-only

    # ---------------------------------------------------------------- what it owns, by name

    @property
    def gains(self) -> tuple[Array, Array, Array]:
        """(K_P, K_D, tau_max), each (n,) (read-only views)."""
        views = tuple(self._ctrl[r] for r in (L.CTRL_KP, L.CTRL_KD, L.CTRL_TAU_MAX))
        for v in views:
            v.flags.writeable = False
        return views

    @property
    def qd_bound(self) -> Array:
        """|qd| (n,) beyond which a step ends as ``EXPLODED`` (a copy)."""
        return self._ctrl[L.CTRL_QD_BOUND].copy()

    def set_model(self, i: int, model: RobotModel) -> None:
        """Robot i's model from now on (``per_env_models`` only; same joints as ``model``)."""
        if not self.per_env_models:
            raise ValueError("set_model needs Simulator(..., per_env_models=True)")
        if model.n != self.n:
            raise ValueError(f"set_model: the model has {model.n} joints, the simulator {self.n}")
        self._P.setflags(write=True)
        self._P[i] = pack(model)
        self._P.setflags(write=False)

    def set_surface(
        self, i: int, normal: ArrayLike, point: ArrayLike, stiffness: float, damping: float, friction: float
    ) -> None:
        """Robot i's contact plane: unit ``normal`` (3,) out of the surface, a ``point`` (3,) [m]
        on it, ``stiffness`` [N/m], ``damping`` [N s/m], ``friction`` mu."""
        c = self._plane[i]
        c[L.PLANE_ACTIVE] = 1.0
        self._contact = True
        c[L.PLANE_NORMAL : L.PLANE_NORMAL + 3] = normal
        c[L.PLANE_POINT : L.PLANE_POINT + 3] = point
        c[L.PLANE_STIFFNESS], c[L.PLANE_DAMPING], c[L.PLANE_FRICTION] = stiffness, damping, friction
        self.wrench[i] = 0.0  # measured at the end of each step; none before the first

    def surfaces(self) -> tuple[Array, Array]:
        """Each robot's plane: unit normals (N, 3) and points (N, 3) [m] (copies; zeros where none)."""
        c = self._plane
        return c[:, L.PLANE_NORMAL : L.PLANE_NORMAL + 3].copy(), c[
            :, L.PLANE_POINT : L.PLANE_POINT + 3
        ].copy()

    # ---------------------------------------------------------------- stepping

    def step(self, u: Array, h: Array | None = None) -> bool:
        """Advance every robot by ``substeps`` x ``sim_dt`` under commands ``u`` (N, n) (torques
        [N m, N] or PD targets, by ``control``) and external tool wrenches ``h`` (N, 6) (what the
        tool exerts, [N, N m]; None for none). Returns True when every robot stepped (``status``
        all ``OK``)."""
        N = self.num_envs
        drivers = kernels.simulate_drivers(h is not None, self._method, self.per_env_models, self._contact)
        return not drivers.pick(N)(0, N, self.n, *self._step_args(u, h), self.status)

    def step_observe(self, u: Array, h: Array | None, qd_scale: Array) -> tuple[bool, Array, Array]:
        """:meth:`step`, then :meth:`observe` at the states it leaves (what an env step needs):
        (every robot stepped, tool poses, joint features), in one compiled call
        (``kernels.STEP_OBSERVE``, threaded for a large batch), which observes the blocks the
        simulation's lanes step in the lanes; bit for bit what the two give."""
        N = self.num_envs
        tools, features, scale = self._observation(qd_scale)
        args = self._step_args(u, h)
        driver = kernels.STEP_OBSERVE.pick(N)
        bad = driver(0, N, self.n, *args, self._revolute, scale, tools, features, self.status)
        return not bad, tools, features

    def _step_args(self, u: Array, h: Array | None) -> tuple:
        """The arguments of the ``SIMULATE`` kernel after (lo, hi, n) and before ``status``."""
        has_h = h is not None
        return (
            self._P,
            self.q,
            self.qd,
            u,
            h if has_h else self._no_h,
            has_h,
            self.sim_dt,
            self.substeps,
            self._method,
            self._mode,
            self._ctrl,
            self._plane,
            self.wrench,
        )

    def _observation(self, qd_scale: Array) -> tuple[Array, Array, Array]:
        """Fresh tool poses (N, 4, 4) and joint features (N, 2 n_R + n_P + n) to fill, and
        ``qd_scale`` as a fresh writable vector (the kernels then meet one array type)."""
        N = self.num_envs
        features = np.empty((N, self.feature_size))
        return np.empty((N, 4, 4)), features, np.array(qd_scale, dtype=np.float64)

    def tool_poses(self, q: ArrayLike | None = None) -> Array:
        """Tool poses (N, 4, 4) at the current state, or (M, 4, 4) at the joint positions ``q``
        (M, n) of the model the simulator was made with (fresh arrays; compiled, what
        ``forward_kinematics`` gives to round-off: 4096 states in 0.17 ms against 1.5 ms for the
        two-link, 0.38 against 7.2 ms for the PUMA 560)."""
        if q is None:
            P, Q = self._P, self.q
        else:
            P, Q = self._P_made, np.array(q, dtype=np.float64, order="C")  # writable, as self.q
            if Q.ndim != 2 or Q.shape[1] != self.n:
                raise ValueError(f"tool_poses: q must have shape (M, {self.n}), got {Q.shape}")
        out = np.empty((Q.shape[0], 4, 4))
        kernels.tool_poses(P, self.n, Q, out)
        return out

    def observe(self, qd_scale: Array) -> tuple[Array, Array]:
        """Tool poses (N, 4, 4) and joint features (N, 2 n_R + n_P + n) at the current state, in one
        compiled pass (threaded for a large batch; fresh arrays): cos q and sin q of the revolute
        joints, q of the prismatic ones, and qd * ``qd_scale`` (n,)."""
        N = self.num_envs
        tools, features, scale = self._observation(qd_scale)
        kernels.OBSERVE.pick(N)(
            0, N, self.n, self._P, self.q, self.qd, self._revolute, scale, tools, features
        )
        return tools, features


def actuation_torque(
    control: str, q: Array, qd: Array, u: Array, kp: Array, kd: Array, tau_max: Array
) -> Array:
    """The actuation law of the simulation, numpy, one state: joint torques (n,) from the command
    ``u`` (n,) at (q, qd) (module docstring; the kernel twin is ``kernels.simulation.actuate``)."""
    if control == "torque":
        return np.array(u, float)
    if control == "position":
        tau = kp * (u - q) - kd * qd
    elif control == "velocity":
        tau = kd * (u - qd)
    else:
        raise ValueError(f"control must be one of {tuple(CONTROLS)}, got {control!r}")
    return np.clip(tau, -tau_max, tau_max)


def contact_wrench(
    model: RobotModel,
    q: Array,
    qd: Array,
    normal: Array,
    point: Array,
    stiffness: float,
    damping: float,
    friction: float,
) -> Array:
    """The plane's contact law, numpy, one state: the wrench h (6,) the tool exerts on the plane
    [N, N m] (module docstring; the kernel twin is ``kernels.simulation.contact_wrench``). Zero off the plane
    and when the damping would pull the tool in (f_n <= 0)."""
    T = forward_kinematics(model, q)
    p = T[:3, 3]
    delta = float((point - p) @ normal)
    h = np.zeros(6)
    if delta <= 0.0:
        return h
    J = geometric_jacobian(model, q)
    v = J[:3] @ qd  # the tool point's velocity
    v_n = float(v @ normal)
    f_n = stiffness * delta - damping * v_n
    if f_n <= 0.0:
        return h
    sliding = v - v_n * normal
    speed = np.sqrt(sliding @ sliding + FRICTION_SMOOTHING)
    h[:3] = -(f_n * normal - friction * f_n * sliding / speed)
    return h
