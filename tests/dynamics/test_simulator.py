"""The Simulator owns the kernels' records by name; its numpy twins of the actuation and contact
laws equal the compiled ones."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import forward_kinematics, library_robots, load_robot
from armgym.dynamics import layout as L
from armgym.dynamics.kernels import common, simulation
from armgym.dynamics.simulator import (
    CONTROLS,
    EXPLODED,
    NONFINITE,
    OK,
    OUT_OF_RANGE,
    Simulator,
    actuation_torque,
    contact_wrench,
)
from tests.conftest import random_q


@pytest.mark.parametrize("control", list(CONTROLS))
def test_actuation_twin_equals_the_kernel(control, rng):
    n = 7
    kp, kd, tau_max = rng.uniform(1, 500, n), rng.uniform(1, 50, n), rng.uniform(5, 80, n)
    ctrl = np.zeros((L.CTRL_ROWS, n))
    ctrl[L.CTRL_KP], ctrl[L.CTRL_KD], ctrl[L.CTRL_TAU_MAX] = kp, kd, tau_max
    saturated = 0
    for _ in range(50):
        q, qd, u = rng.normal(size=n), 3 * rng.normal(size=n), 2 * rng.normal(size=n)
        tau = np.zeros(n)
        simulation.actuate(n, q, qd, u, CONTROLS[control], ctrl, tau)
        # equal to round-off: the kernel fuses multiply-adds
        np.testing.assert_allclose(
            tau, actuation_torque(control, q, qd, u, kp, kd, tau_max), rtol=1e-13, atol=1e-12
        )
        saturated += int(np.sum(np.abs(tau) == tau_max))
    assert (saturated > 0) == (control != "torque")  # the PD laws saturate in these draws


@pytest.mark.parametrize("robot", library_robots())
def test_contact_twin_equals_the_kernel(robot, rng):
    m = load_robot(robot)
    ws = common.workspace(m.n)
    from armgym.dynamics.parameters import pack

    P = pack(m)
    hits = 0
    for q in random_q(m, rng, (30,)):
        qd = rng.normal(size=m.n)
        p = forward_kinematics(m, q)[:3, 3]
        normal = rng.normal(size=3)
        normal /= np.linalg.norm(normal)
        point = p + rng.uniform(-0.01, 0.02) * normal  # in contact about two times in three
        k, d, mu = rng.uniform(1e3, 1e4), rng.uniform(0, 200), rng.uniform(0, 0.5)
        plane = np.zeros(L.PLANE_SIZE)
        plane[L.PLANE_ACTIVE] = 1.0
        plane[L.PLANE_NORMAL : L.PLANE_NORMAL + 3] = normal
        plane[L.PLANE_POINT : L.PLANE_POINT + 3] = point
        plane[L.PLANE_STIFFNESS], plane[L.PLANE_DAMPING], plane[L.PLANE_FRICTION] = k, d, mu
        h = np.zeros(6)
        simulation.contact_wrench(P, m.n, q, qd, plane, ws, h)
        twin = contact_wrench(m, q, qd, normal, point, k, d, mu)
        np.testing.assert_allclose(h, twin, rtol=1e-12, atol=1e-9)
        hits += bool(np.any(twin))
    assert 5 <= hits <= 29  # both branches seen


def test_simulator_surface_and_bounds_by_name():
    m = load_robot("two_link_planar")
    sim = Simulator(
        m, 3, sim_dt=0.005, substeps=2, qd_bound=np.full(2, 5.0), q_bounds=(-np.ones(2), np.ones(2))
    )
    normals, points = sim.surfaces()
    assert not normals.any() and not points.any()  # no plane until one is set
    p = forward_kinematics(m, np.zeros(2))[:3, 3]
    sim.set_surface(1, [0.0, 1.0, 0.0], p + [0.0, 0.004, 0.0], 5000.0, 0.0, 0.0)
    normals, points = sim.surfaces()
    np.testing.assert_array_equal(normals[1], [0.0, 1.0, 0.0])
    sim.q[2, 0] = 1.5  # beyond q_bounds
    sim.qd[0] = [0.0, 0.0]
    assert not sim.step(np.zeros((3, 2)))
    assert sim.status[2] == OUT_OF_RANGE and sim.status[1] == OK
    # robot 1 presses 4 mm into a 5000 N/m plane: 20 N along -n on the surface, at the end of the step
    assert sim.wrench[1, 1] == pytest.approx(
        -5000.0 * (0.004 - (forward_kinematics(m, sim.q[1])[1, 3] - p[1]))
    )
    assert not sim.wrench[0].any()
    sim.qd[0] = [6.0, 0.0]
    sim.step(np.zeros((3, 2)))
    assert sim.status[0] == EXPLODED
    kp, kd, tau_max = sim.gains
    np.testing.assert_array_equal(tau_max, m.torque_limits)
    with pytest.raises(ValueError, match="read-only"):
        kp[0] = 1.0
    with pytest.raises(ValueError, match="per_env_models"):
        sim.set_model(0, m)
    with pytest.raises(ValueError, match="control must be one of"):
        Simulator(m, 1, sim_dt=0.01, control="force")


def test_envs_and_agents_reach_the_kernels_only_through_the_simulator():
    import ast
    from pathlib import Path

    import armgym.envs

    root = Path(armgym.envs.__file__).parent.parent
    for folder in ("envs", "agents", "benchmarks"):
        for path in (root / folder).glob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.ImportFrom) and node.module:
                    names = {a.name for a in node.names}
                    assert not node.module.startswith("armgym.dynamics.kernels"), path.name
                    assert not (node.module == "armgym.dynamics" and "kernels" in names), path.name
                    assert not (node.module == "armgym.dynamics.parameters" and "pack" in names), path.name


@pytest.mark.parametrize("integrator", ["semi_implicit_euler", "rk4"])
@pytest.mark.parametrize("num_envs", [4, 70])  # the serial and the threaded driver
def test_a_failed_step_keeps_the_state_from_before_it(integrator, num_envs):
    m = load_robot("panda")
    sim = Simulator(m, num_envs, sim_dt=0.002, substeps=5, integrator=integrator, qd_bound=np.full(m.n, 3.0))
    rng = np.random.default_rng(0)
    sim.q[:] = random_q(m, rng, (num_envs,))
    sim.qd[:] = 0.1
    q0, qd0 = sim.q.copy(), sim.qd.copy()
    u = np.zeros((num_envs, m.n))
    u[1::2, 2] = 1e6  # every other robot spins past the velocity bound within the step
    assert not sim.step(u)
    failed = sim.status != OK
    np.testing.assert_array_equal(failed, np.arange(num_envs) % 2 == 1)
    # past the bound at the end of the step, or (RK4's stages) not finite within it
    assert np.all(np.isin(sim.status[failed], [EXPLODED, NONFINITE]))
    np.testing.assert_array_equal(sim.q[failed], q0[failed])
    np.testing.assert_array_equal(sim.qd[failed], qd0[failed])
    assert np.all(np.abs(sim.q[~failed] - q0[~failed]).max(-1) > 0)  # the others moved


def test_a_pickled_simulator_steps_like_the_original_on_the_same_compiled_kernel():
    import pickle

    from armgym.dynamics import kernels

    m = load_robot("two_link_planar")
    sim = Simulator(m, 3, sim_dt=0.002, substeps=2)
    sim.q[:] = random_q(m, np.random.default_rng(1), (3,))
    copy = pickle.loads(pickle.dumps(sim))
    u = np.ones((3, m.n))
    assert sim.step(u) and copy.step(u)
    np.testing.assert_array_equal(copy.q, sim.q)
    np.testing.assert_array_equal(copy.qd, sim.qd)
    assert len(kernels.SIMULATE.serial.signatures) == 1  # its packed models stayed read-only


@pytest.mark.parametrize("robot", ["two_link_planar", "stanford", "panda", "random"])
@pytest.mark.parametrize("N", [3, 70])  # 70 >= 64: the threaded driver
def test_step_observe_equals_step_then_observe_bit_for_bit(robot, N):
    """The env step's fused kernel (STEP_OBSERVE) is SIMULATE then OBSERVE: the same states,
    contact wrenches, status, tool poses and features, also for robots whose step fails."""
    from armgym.dynamics import kernels
    from tests.conftest import random_arm, random_state

    m = random_arm(np.random.default_rng(11)) if robot == "random" else load_robot(robot)
    rng = np.random.default_rng(4)
    sims = []
    for _ in range(2):
        sim = Simulator(m, N, sim_dt=0.002, substeps=3, control="position", kp=np.full(m.n, 50.0))
        sim.set_surface(0, [0.0, 0.0, 1.0], [0.0, 0.0, 0.2], 1e4, 50.0, 0.3)
        sims.append(sim)
    q, qd, _ = random_state(m, rng, (N,))
    q[1, 0] = np.nan  # a bad input: the state is kept
    u, scale = rng.uniform(-1, 1, (N, m.n)), rng.uniform(0.1, 2.0, m.n)
    for sim in sims:
        sim.q[:], sim.qd[:] = q, qd
    ok = sims[0].step(u)
    tools, features = sims[0].observe(scale)
    ok_fused, tools_fused, features_fused = sims[1].step_observe(u, None, scale)
    assert ok == ok_fused is False
    for a, b in (
        (sims[0].q, sims[1].q),
        (sims[0].qd, sims[1].qd),
        (sims[0].wrench, sims[1].wrench),
        (sims[0].status, sims[1].status),
        (tools, tools_fused),
        (features, features_fused),
    ):
        np.testing.assert_array_equal(a, b)
    assert sims[1].status[1] == kernels.STATUS_BAD_INPUT and np.count_nonzero(sims[1].status) == 1


@pytest.mark.parametrize("robot", [*library_robots(), "random"])
def test_tool_poses_at_given_joint_positions_are_the_forward_kinematics(robot):
    """Simulator.tool_poses(q): the compiled tool poses of the model it was made with, at any
    (M, n) batch, against the numpy forward kinematics; a robot given its own model keeps it for
    its state but not for poses at given q; a q of the wrong shape is refused."""
    from tests.conftest import random_arm

    m = random_arm(np.random.default_rng(5)) if robot == "random" else load_robot(robot)
    sim = Simulator(m, 3, 1e-3, per_env_models=True)
    sim.set_model(0, m.scaled(mass=np.full(m.n, 2.0)))
    q = random_q(m, np.random.default_rng(2), (70,))
    np.testing.assert_allclose(sim.tool_poses(q), forward_kinematics(m, q), rtol=0, atol=1e-12)
    sim.q[:] = q[:3]
    np.testing.assert_array_equal(sim.tool_poses(), sim.tool_poses(q[:3]))
    with pytest.raises(ValueError, match=rf"q must have shape \(M, {m.n}\), got \(3,\)"):
        sim.tool_poses(np.zeros(3))
