"""Every public function of ``armgym.dynamics`` fuzzed: each argument drawn right, of a wrong
shape, dtype or length, with NaN/inf or huge entries. The function either returns finite results
or raises ValueError/TypeError naming the argument (or the shape/broadcast problem), or
DynamicsError for a numerical failure. A coverage test keeps the table complete: a new public
function fails it until it is fuzzed here or listed with the reason it is not."""

from __future__ import annotations

import dataclasses
import inspect
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armgym.dynamics as dyn
from armgym.dynamics import DynamicsError, load_robot

PUMA = load_robot("puma560")
ROBOTS = {
    "puma560": PUMA,
    "three_link_planar": load_robot("three_link_planar"),
    "anthropomorphic": load_robot("anthropomorphic"),
    "spherical_wrist": load_robot("spherical_wrist"),
}
N = PUMA.n
T_GOAL = dyn.forward_kinematics(PUMA, np.full(N, 0.3))


def _with(robot, fn):
    return lambda *a: fn(ROBOTS[robot], *a)


# name -> (callable of the fuzzed arguments, ((argument name, shape), ...)); "n" = joints
SPEC = {
    "analytical_jacobian": (_with("puma560", dyn.analytical_jacobian), (("q", ("n",)),)),
    "axis_angle_to_matrix": (dyn.axis_angle_to_matrix, (("axis", (3,)), ("angle", ()))),
    "axis_angle_to_quaternion": (dyn.axis_angle_to_quaternion, (("axis", (3,)), ("angle", ()))),
    "christoffel_symbols": (_with("puma560", dyn.christoffel_symbols), (("q", ("n",)),)),
    "clik": (
        lambda q0: dyn.clik(PUMA, q0, lambda t: (T_GOAL[:3, 3], T_GOAL[:3, :3]), duration=0.01, dt=1e-3).q,
        (("q0", ("n",)),),
    ),
    "compose_rotations": (dyn.compose_rotations, (("rotations", (3, 3)), ("rotations", (3, 3)))),
    "compose_transforms": (dyn.compose_transforms, (("transforms", (4, 4)), ("transforms", (4, 4)))),
    "contact_torque": (_with("puma560", dyn.contact_torque), (("q", ("n",)), ("h", (6,)))),
    "coriolis_matrix": (_with("puma560", dyn.coriolis_matrix), (("q", ("n",)), ("qd", ("n",)))),
    "coriolis_torque": (_with("puma560", dyn.coriolis_torque), (("q", ("n",)), ("qd", ("n",)))),
    "dh_transform": (dyn.dh_transform, (("a", ()), ("alpha", ()), ("d", ()), ("theta", ()))),
    "euler_rate_matrix": (dyn.euler_rate_matrix, (("angles", (3,)),)),
    "euler_zyz_to_matrix": (dyn.euler_zyz_to_matrix, (("phi", (3,)),)),
    "forward_dynamics": (
        _with("puma560", dyn.forward_dynamics),
        (("q", ("n",)), ("qd", ("n",)), ("tau", ("n",)), ("h", (6,))),
    ),
    "forward_kinematics": (_with("puma560", dyn.forward_kinematics), (("q", ("n",)),)),
    "friction_torque": (_with("puma560", dyn.friction_torque), (("qd", ("n",)),)),
    "geometric_jacobian": (_with("puma560", dyn.geometric_jacobian), (("q", ("n",)),)),
    "gravity_torque": (_with("puma560", dyn.gravity_torque), (("q", ("n",)),)),
    "homogeneous": (dyn.homogeneous, (("R", (3, 3)), ("p", (3,)))),
    "identify_parameters": (
        lambda q, qd, qdd, tau: dyn.identify_parameters(PUMA, q, qd, qdd, tau),
        (("q", ("n",)), ("qd", ("n",)), ("qdd", ("n",)), ("tau", ("n",))),
    ),
    "ik_anthropomorphic": (_with("anthropomorphic", dyn.ik_anthropomorphic), (("p", (3,)),)),
    "ik_decoupled": (_with("puma560", dyn.ik_decoupled), (("T", (4, 4)),)),
    "ik_spherical_wrist": (_with("spherical_wrist", dyn.ik_spherical_wrist), (("R", (3, 3)),)),
    "ik_three_link_planar": (
        _with("three_link_planar", dyn.ik_three_link_planar),
        (("p", (2,)), ("phi", ())),
    ),
    "inertia_matrix": (_with("puma560", dyn.inertia_matrix), (("q", ("n",)),)),
    "inverse_dynamics_derivatives": (
        _with("puma560", dyn.inverse_dynamics_derivatives),
        (("q", ("n",)), ("qd", ("n",)), ("qdd", ("n",)), ("h", (6,))),
    ),
    "forward_dynamics_derivatives": (
        _with("puma560", dyn.forward_dynamics_derivatives),
        (("q", ("n",)), ("qd", ("n",)), ("tau", ("n",)), ("h", (6,))),
    ),
    "forward_dynamics_parameter_derivatives": (
        _with("puma560", dyn.forward_dynamics_parameter_derivatives),
        (("q", ("n",)), ("qd", ("n",)), ("tau", ("n",)), ("h", (6,))),
    ),
    "step_derivatives": (
        lambda q, qd, tau: dyn.step_derivatives(PUMA, q, qd, tau, 1e-3).dx,
        (("q", ("n",)), ("qd", ("n",)), ("tau", ("n",))),
    ),
    "inverse_dynamics": (
        _with("puma560", dyn.inverse_dynamics),
        (("q", ("n",)), ("qd", ("n",)), ("qdd", ("n",)), ("h", (6,))),
    ),
    "inverse_transform": (dyn.inverse_transform, (("T", (4, 4)),)),
    "jacobian_derivative": (_with("puma560", dyn.jacobian_derivative), (("q", ("n",)), ("qd", ("n",)))),
    "jacobian_subspaces": (
        lambda q: dyn.jacobian_subspaces(PUMA, q),
        (("q", ("n",)),),
    ),
    "kinetic_energy": (_with("puma560", dyn.kinetic_energy), (("q", ("n",)), ("qd", ("n",)))),
    "link_frames": (_with("puma560", dyn.link_frames), (("q", ("n",)),)),
    "manipulability": (_with("puma560", dyn.manipulability), (("q", ("n",)),)),
    "matrix_to_axis_angle": (dyn.matrix_to_axis_angle, (("R", (3, 3)),)),
    "matrix_to_euler_zyz": (dyn.matrix_to_euler_zyz, (("R", (3, 3)),)),
    "matrix_to_quaternion": (dyn.matrix_to_quaternion, (("R", (3, 3)),)),
    "matrix_to_rpy": (dyn.matrix_to_rpy, (("R", (3, 3)),)),
    "numerical_ik": (lambda T: dyn.numerical_ik(PUMA, T, restarts=1).q, (("T_d", (4, 4)),)),
    "orientation_error": (dyn.orientation_error, (("R_d", (3, 3)), ("R_e", (3, 3)))),
    "potential_energy": (_with("puma560", dyn.potential_energy), (("q", ("n",)),)),
    "quaternion_inverse": (dyn.quaternion_inverse, (("Q", (4,)),)),
    "quaternion_multiply": (dyn.quaternion_multiply, (("Q1", (4,)), ("Q2", (4,)))),
    "quaternion_to_axis_angle": (dyn.quaternion_to_axis_angle, (("Q", (4,)),)),
    "quaternion_to_matrix": (dyn.quaternion_to_matrix, (("Q", (4,)),)),
    "regressor": (_with("puma560", dyn.regressor), (("q", ("n",)), ("qd", ("n",)), ("qdd", ("n",)))),
    "rot_x": (dyn.rot_x, (("angle", ()),)),
    "rot_y": (dyn.rot_y, (("angle", ()),)),
    "rot_z": (dyn.rot_z, (("angle", ()),)),
    "rotation_exp": (dyn.rotation_exp, (("rotvec", (3,)),)),
    "rotation_log": (dyn.rotation_log, (("R", (3, 3)),)),
    "rpy_to_matrix": (dyn.rpy_to_matrix, (("rpy", (3,)),)),
    "singularity_report": (lambda q: dyn.singularity_report(PUMA, q).sigma_min, (("q", ("n",)),)),
    "skew": (dyn.skew, (("w", (3,)),)),
    "step": (
        lambda q, qd, tau: dyn.step(PUMA, q, qd, tau, 1e-3).q,
        (("q", ("n",)), ("qd", ("n",)), ("tau", ("n",))),
    ),
    "total_energy": (_with("puma560", dyn.total_energy), (("q", ("n",)), ("qd", ("n",)))),
    "transform_from_xyz_rpy": (dyn.transform_from_xyz_rpy, (("xyz", (3,)), ("rpy", (3,)))),
    "transform_point": (dyn.transform_point, (("T", (4, 4)), ("p", (3,)))),
    "unbalanced_wrenches": (_with("puma560", dyn.unbalanced_wrenches), (("q", ("n",)),)),
    "vee": (dyn.vee, (("S", (3, 3)),)),
}
# public functions without array arguments to fuzz, and why
NOT_FUZZED = {
    "library_robots": "no arguments",
    "load_robot": "takes a file: tests/reliability/test_robot_file_corruption.py corrupts every field",
    "dynamic_parameters": "takes only a RobotModel, validated when it is built",
    "to_urdf": "takes only a RobotModel; names escaped (tests/dynamics/test_urdf.py)",
    "to_dh": "takes only a RobotModel (tests/dynamics/test_urdf_import.py)",
    "load_urdf": "takes a file: tests/dynamics/test_urdf_import.py breaks it in every way the issue names",
}

finite = st.floats(-1e3, 1e3, allow_nan=False)
special = st.sampled_from([np.nan, np.inf, -np.inf, 1e300, -1e300, 0.0])


@st.composite
def argument(draw, shape):
    """A value for an argument of ``shape``: sometimes right, sometimes wrong in shape, dtype or
    content."""
    shape = tuple(N if s == "n" else s for s in shape)
    kind = draw(st.sampled_from(["good", "good", "batch", "short", "special", "int", "str", "none"]))
    if kind == "good":
        return draw(hnp.arrays(np.float64, shape, elements=finite))
    if kind == "batch":
        lead = draw(st.sampled_from([(1,), (3,), (2, 2)]))
        return draw(hnp.arrays(np.float64, lead + shape, elements=finite))
    if kind == "short":
        wrong = draw(
            st.sampled_from([(), (0,), (2,), (5,), (7,), (3, 4), (2, 2, 2)]).filter(lambda s: s != shape)
        )
        return draw(hnp.arrays(np.float64, wrong, elements=finite))
    if kind == "special":
        a = draw(hnp.arrays(np.float64, shape, elements=finite))
        a.reshape(-1)[draw(st.integers(0, max(a.size - 1, 0)))] = draw(special)
        return a
    if kind == "int":
        return draw(hnp.arrays(np.int64, shape, elements=st.integers(-3, 3)))
    if kind == "none":
        return None
    return np.full(shape, "a") if shape else "a"


def _numeric_arrays(out):
    if dataclasses.is_dataclass(out):
        out = [getattr(out, f.name) for f in dataclasses.fields(out)]
    items = out if isinstance(out, tuple | list) else [out]
    for x in items:
        a = np.asarray(x)
        if a.dtype.kind in "fc":
            yield a


COUNTS = {"inputs": 0, "errors": 0, "functions": 0}


def test_every_public_function_is_fuzzed_or_excused():
    public = {n for n in dyn.__all__ if inspect.isfunction(getattr(dyn, n))}
    missing = public - set(SPEC) - set(NOT_FUZZED)
    assert not missing, f"public functions neither fuzzed nor excused: {sorted(missing)}"
    assert not (set(SPEC) | set(NOT_FUZZED)) - public, "the table names functions that are gone"


@pytest.mark.parametrize("name", sorted(SPEC))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_public_function_returns_finite_results_or_names_the_argument(name, data):
    fn, args = SPEC[name]
    values = [data.draw(argument(shape), label=arg) for arg, shape in args]
    COUNTS["inputs"] += 1
    try:
        out = fn(*values)
    except (ValueError, TypeError) as err:
        COUNTS["errors"] += 1
        msg = str(err)
        named = any(re.search(rf"\b{re.escape(arg)}\b", msg) for arg, _ in args)
        assert named or "broadcast" in msg or "shape" in msg, f"{name}: {msg}"
        return
    except DynamicsError:
        return  # huge finite values may make the dynamics fail: reported, not returned
    for a in _numeric_arrays(out):
        assert np.all(np.isfinite(a)), f"{name} returned a non-finite result instead of an error"
