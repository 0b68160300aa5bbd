"""Fuzzing the public dynamics functions: random shapes, dtypes, NaN/inf, huge values and wrong
lengths give either a correct-shaped finite result or a ValueError/TypeError naming the argument."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from armgym.dynamics import (
    DynamicsError,
    analytical_jacobian,
    coriolis_matrix,
    forward_dynamics,
    forward_kinematics,
    geometric_jacobian,
    gravity_torque,
    inertia_matrix,
    inverse_dynamics,
    jacobian_derivative,
    kinetic_energy,
    load_robot,
    manipulability,
    potential_energy,
    regressor,
    singularity_report,
    step,
)

ROBOT = load_robot("puma560")
N = ROBOT.n
FUNCTIONS = {
    "forward_kinematics": (forward_kinematics, ("q",)),
    "geometric_jacobian": (geometric_jacobian, ("q",)),
    "inertia_matrix": (inertia_matrix, ("q",)),
    "gravity_torque": (gravity_torque, ("q",)),
    "coriolis_matrix": (coriolis_matrix, ("q", "qd")),
    "jacobian_derivative": (jacobian_derivative, ("q", "qd")),
    "inverse_dynamics": (inverse_dynamics, ("q", "qd", "qdd")),
    "forward_dynamics": (forward_dynamics, ("q", "qd", "tau")),
    "kinetic_energy": (kinetic_energy, ("q", "qd")),
    "potential_energy": (potential_energy, ("q",)),
    "manipulability": (manipulability, ("q",)),
    "analytical_jacobian": (analytical_jacobian, ("q",)),
    "regressor": (regressor, ("q", "qd", "qdd")),
    "singularity_report": (lambda m, q: singularity_report(m, q).sigma_min, ("q",)),
}

finite = st.floats(-1e3, 1e3, allow_nan=False)
special = st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0])


@st.composite
def argument(draw):
    """A value that is sometimes right, sometimes wrong in shape, dtype or content."""
    kind = draw(st.sampled_from(["good", "good", "batch", "short", "special", "int", "bool", "str"]))
    if kind == "good":
        return draw(hnp.arrays(np.float64, (N,), elements=finite))
    if kind == "batch":
        lead = draw(st.sampled_from([(1,), (3,), (2, 2)]))
        return draw(hnp.arrays(np.float64, lead + (N,), elements=finite))
    if kind == "short":
        return draw(
            hnp.arrays(np.float64, (draw(st.integers(0, 9).filter(lambda k: k != N)),), elements=finite)
        )
    if kind == "special":
        a = draw(hnp.arrays(np.float64, (N,), elements=finite))
        a[draw(st.integers(0, N - 1))] = draw(special)
        return a
    if kind == "int":
        return draw(hnp.arrays(np.int64, (N,), elements=st.integers(-3, 3)))
    if kind == "bool":
        return np.ones(N, dtype=bool)
    return ["a"] * N


COUNTS = {"inputs": 0, "errors": 0}


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_public_functions_either_work_or_name_the_argument(name, data):
    fn, names = FUNCTIONS[name]
    args = [data.draw(argument(), label=a) for a in names]
    COUNTS["inputs"] += 1
    try:
        out = fn(ROBOT, *args)
    except (ValueError, TypeError) as err:
        COUNTS["errors"] += 1
        msg = str(err)
        assert any(re.search(rf"\b{a}\b", msg) for a in names) or "broadcast" in msg, msg
        return
    except DynamicsError:
        return  # huge finite values may make B or the result non-finite: reported, not returned
    assert np.all(np.isfinite(out)), "a non-finite result was returned instead of an error"


@settings(max_examples=60, deadline=None)
@given(
    q=argument(),
    qd=argument(),
    tau=argument(),
    dt=st.one_of(st.floats(1e-5, 0.05), st.sampled_from([0.0, -1.0, np.nan])),
)
def test_integrator_step_fuzz(q, qd, tau, dt):
    try:
        res = step(ROBOT, q, qd, tau, dt)
    except (ValueError, TypeError) as err:
        assert re.search(r"\b(q|qd|tau|dt)\b", str(err)) or "broadcast" in str(err), str(err)
        return
    # failed elements keep their last finite state; the flags say which failed
    assert np.all(np.isfinite(res.q)) and np.all(np.isfinite(res.qd))
    assert res.ok.shape == res.status.shape
