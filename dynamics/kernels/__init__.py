"""armgym's compiled (numba) kernels, split by idea; the public functions of
:mod:`armgym.dynamics.equations_of_motion`, :mod:`~armgym.dynamics.integrators` and the
:class:`~armgym.dynamics.simulator.Simulator` are their only callers, but for ``tasks``, which the
envs' step calls.

| module | what |
|---|---|
| ``common`` | numba options, status codes, the named :data:`~common.Workspace`, vector helpers |
| ``kinematics`` | DH frames, joint axes and motion subspaces, body inertias (base frame) |
| ``newton_euler`` | recursive Newton-Euler, composite-rigid-body B(q), J^T h (rotors included) |
| ``forward`` | Cholesky solve and Coulomb stick-slip forward dynamics |
| ``lanes`` | forward dynamics of 16 states at once, one per SIMD lane (the batch drivers' common path) |
| ``derivatives`` | analytic derivatives of inverse and forward dynamics (tangent Newton-Euler) |
| ``simulation`` | actuation, contact plane, Euler (also in lanes) or RK4 substeps, reversal impulse, poses |
| ``drivers`` | the batch drivers (parallel and serial) built from per-state functions |
| ``tasks`` | the envs' step bookkeeping and the Reach task's outcome (twins of their numpy methods) |

Models arrive as one flat array (``parameters.pack``) to keep the call overhead small; its layout
and those of the simulation's records are named in :mod:`armgym.dynamics.layout`. The numba
cache is keyed by the text of every file here and of ``layout.py``
(:mod:`armgym.dynamics._numba_cache`).
"""

from armgym.dynamics.kernels.common import (
    STATUS_BAD_INPUT,
    STATUS_EXPLODED,
    STATUS_NONFINITE,
    STATUS_NOT_PD,
    STATUS_OK,
    STATUS_OUT_OF_RANGE,
    all_finite,
)
from armgym.dynamics.kernels.drivers import (
    FORWARD_DYNAMICS,
    FORWARD_DYNAMICS_DERIVATIVES,
    INERTIA_MATRIX,
    INVERSE_DYNAMICS,
    INVERSE_DYNAMICS_DERIVATIVES,
    OBSERVE,
    PARALLEL_MIN_BATCH,
    SIMULATE,
    SIMULATE_STATEWISE,
    STEP_OBSERVE,
    Drivers,
    forward_dynamics_derivatives_one,
    forward_dynamics_one,
    inverse_dynamics_derivatives_one,
    inverse_dynamics_one,
    simulate_drivers,
    threaded,
)
from armgym.dynamics.kernels.simulation import tool_poses

__all__ = [
    "FORWARD_DYNAMICS",
    "FORWARD_DYNAMICS_DERIVATIVES",
    "INERTIA_MATRIX",
    "INVERSE_DYNAMICS",
    "INVERSE_DYNAMICS_DERIVATIVES",
    "OBSERVE",
    "PARALLEL_MIN_BATCH",
    "SIMULATE",
    "SIMULATE_STATEWISE",
    "STATUS_BAD_INPUT",
    "STATUS_EXPLODED",
    "STATUS_NONFINITE",
    "STATUS_NOT_PD",
    "STATUS_OK",
    "STATUS_OUT_OF_RANGE",
    "STEP_OBSERVE",
    "Drivers",
    "all_finite",
    "simulate_drivers",
    "threaded",
    "tool_poses",
]
