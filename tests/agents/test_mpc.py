"""The iLQR baseline: its prediction is the env's own step, it reaches every seeded Reach goal with
the exact model, its torques stay within the limits, and it refuses bad arguments by name."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import armgym.envs  # noqa: F401
from armgym.agents.baselines import BASELINES, baseline_class
from armgym.agents.evaluation import evaluate
from armgym.agents.mpc import ILQR
from armgym.dynamics import library_robots, step


def venv(n=4, env="armgym/Reach-v0", **kwargs):
    return gym.make_vec(env, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def test_registered_as_a_baseline():
    assert BASELINES["mpc"] is ILQR and baseline_class("mpc") is ILQR


@pytest.mark.parametrize("integrator", ["semi_implicit_euler", "rk4"])
def test_its_prediction_is_the_envs_own_step(integrator):
    """One env step of the env equals the plan's model of it (frame_skip substeps of sim_dt with the
    env's integrator) to round-off, with the exact model: MPC plans on the env's dynamics."""
    v = venv(4, robot="puma560", integrator=integrator)
    policy = ILQR(v, horizon=3, iterations=1)
    obs, _ = v.reset(seed=3)
    ph = v.unwrapped.task.physics
    q0, qd0 = ph.q.copy(), ph.qd.copy()
    action, _ = policy.predict(obs, None, np.ones(4, bool))
    v.step(action)
    tau = np.clip(action, -1, 1) * policy.tau_max
    r = step(policy.model, q0, qd0, tau, policy.sim_dt, policy.substeps, policy.method)
    np.testing.assert_allclose(ph.q, r.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ph.qd, r.qd, rtol=0, atol=1e-9)


def test_reaches_every_seeded_goal_with_the_exact_model():
    """Two-link Reach, 16 seeded episodes: every one succeeds (measured: 64 of 64, final error
    below 1 mm)."""
    out = evaluate(ILQR, "armgym/Reach-v0", {}, episodes=16, seed=0)
    assert out["success"].all(), np.sort(out["final_error"])
    assert np.median(out["final_error"]) < 1e-3


def test_actions_stay_within_the_torque_limits_and_the_plan_is_warm_started():
    v = venv(4)
    policy = ILQR(v, horizon=5)
    obs, _ = v.reset(seed=1)
    action, plan = policy.predict(obs, None, np.ones(4, bool))
    assert np.abs(action).max() <= 1.0 and plan.shape == (4, 5, 2)
    assert np.abs(plan).max() <= policy.tau_max.max()
    np.testing.assert_array_equal(plan[:, -1], plan[:, -2])  # shifted, the last torque held
    assert len(policy.solve_times) == 1 and policy.solve_times[0] > 0


def test_bad_arguments_are_named():
    v = venv(2)
    with pytest.raises(ValueError, match="horizon"):
        ILQR(v, horizon=0)
    with pytest.raises(ValueError, match="position_weight"):
        ILQR(v, position_weight=-1.0)
    with pytest.raises(ValueError, match="control='torque'"):
        ILQR(venv(2, control="position"))


@pytest.mark.slow
@pytest.mark.parametrize("robot", library_robots())
def test_reaches_the_goals_on_every_library_robot(robot):
    """The other laws' bar (``test_every_baseline_reaches_the_goals_on_every_library_robot``):
    64 seeded Reach episodes, exact model, success >= 0.95 (slow: about a minute a robot)."""
    out = evaluate(ILQR, "armgym/Reach-v0", {"robot": robot}, episodes=64, seed=0)
    assert out["success"].mean() >= 0.95, (out["success"].mean(), np.sort(out["final_error"])[-5:])
