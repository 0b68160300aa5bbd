"""Analytic baselines on the envs: the exact-model controllers do what the textbook says."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import armgym.envs  # noqa: F401
from armgym.agents.baselines import (
    BASELINES,
    ClikComputedTorque,
    ClikPD,
    OperationalSpaceCT,
    decode,
    perturbed,
)


def rollout(policy, venv, steps, seed=0, options=None):
    obs, _ = venv.reset(seed=seed, options=options)
    state, start = None, np.ones(venv.num_envs, dtype=bool)
    infos = []
    for _ in range(steps):
        action, state = policy.predict(obs, state, start)
        obs, _, te, tr, info = venv.step(action)
        start = te | tr
        infos.append(info)
    return infos


def test_decode_recovers_the_state_from_observations():
    venv = gym.make_vec(
        "armgym/Track-v0", num_envs=4, vectorization_mode="vector_entry_point", robot="stanford"
    )
    obs, _ = venv.reset(seed=0)
    venv.step(np.zeros((4, 6), np.float32))
    obs = venv.unwrapped.task.last_obs
    task = venv.unwrapped.task
    s = decode(task, obs)
    np.testing.assert_allclose(s["q"], task.physics.q, atol=1e-12)
    np.testing.assert_allclose(s["qd"], task.physics.qd, atol=1e-12)
    pos, vel = task._reference()
    np.testing.assert_allclose(s["target"], pos[:, 0], atol=1e-12)
    np.testing.assert_allclose(s["target_velocity"], vel[:, 0], atol=1e-12)


def test_operational_space_ct_reaches_every_goal_with_the_exact_model():
    N = 16
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(OperationalSpaceCT(venv), venv, 199)
    tol = venv.unwrapped.task.success_tolerance
    assert infos[-1]["is_success"].all()
    assert infos[-1]["distance"].max() < 0.1 * tol


@pytest.mark.parametrize("cls", [ClikPD, ClikComputedTorque])
@pytest.mark.parametrize("method", ["inverse", "pseudo_inverse", "damped_least_squares"])
def test_clik_based_control_reaches_every_goal_with_the_exact_model(cls, method):
    """64 seeded episodes, far goals and goals near the base (folded elbow) included."""
    N = 64
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(cls(venv, method=method), venv, 200, seed=11)
    tol = venv.unwrapped.task.success_tolerance
    assert infos[-1]["distance"].max() < tol, np.sort(infos[-1]["distance"])[-5:]


@pytest.mark.parametrize("method", ["transpose", "second_order"])
def test_slower_clik_methods_drive_the_arm_towards_the_goals(method):
    N = 16
    venv = gym.make_vec("armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point")
    infos = rollout(ClikComputedTorque(venv, method=method), venv, 200, seed=3)
    assert np.median(infos[-1]["distance"]) < 0.1 * np.median(infos[0]["distance"])


def test_clik_reference_error_wraps_revolute_joints():
    """The observation gives q modulo 2 pi; a reference that turned past pi must not make the
    controller spin the joint the long way round (seen before the wrap: a 6.2 rad 'error')."""
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
    policy = ClikPD(venv)
    e = policy.joint_error(np.array([[np.pi - 0.05, 0.3]]), np.array([[-np.pi + 0.05, 0.1]]))
    np.testing.assert_allclose(e, [[-0.1, 0.2]], atol=1e-12)


def test_clik_baselines_refuse_an_unknown_method():
    venv = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="method must be one of"):
        ClikPD(venv, method="newton")


def test_computed_torque_tracking_error_within_the_bound_of_gains_and_step():
    """Exact model: the error obeys e'' + K_D e' + K_P e = -xdd_d (the law omits xdd_d) plus the
    zero-order hold of the torque over one env step, so |e| <= 2 (r w^2 / K_P + r w dt). Circles
    start with the elbow at 90 degrees and stay inside the workspace, away from singularities."""
    N = 16
    venv = gym.make_vec(
        "armgym/Track-v0",
        num_envs=N,
        vectorization_mode="vector_entry_point",
        paths=("circle",),
        path_size=0.1,
    )
    q0 = np.stack([np.linspace(-3, 3, N), np.full(N, np.pi / 2)], axis=-1)
    policy = OperationalSpaceCT(venv, kp=100.0)
    infos = rollout(policy, venv, 199, options={"q0": q0})
    task = venv.unwrapped.task
    r, w, dt = task.paths.size, 2 * np.pi / task.paths.period, task.physics.dt
    bound = 2 * (r * w**2 / policy.kp + r * w * dt)
    err = np.array([i["tracking_error"] for i in infos])
    assert np.all(err.max(axis=0) < bound), (err.max(axis=0), bound)
    assert np.all(err.max(axis=0) > 0.1 * bound)  # the bound is not vacuous


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_every_baseline_runs_batched_and_single(name):
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=3, vectorization_mode="vector_entry_point", robot="puma560"
    )
    policy = BASELINES[name](venv, model_error=0.2)
    obs, _ = venv.reset(seed=0)
    action, state = policy.predict(obs, None, np.ones(3, bool))
    assert action.shape == (3, 6) and np.isfinite(action).all()
    one, _ = policy.predict(obs[0], None, np.ones(1, bool))
    assert one.shape == (6,)


def test_model_error_scales_masses_and_friction():
    from armgym.dynamics import load_robot

    m = load_robot("puma560")
    p = perturbed(m, 0.1)
    np.testing.assert_allclose(p.mass, 1.1 * m.mass)
    np.testing.assert_allclose(p.coulomb, 1.1 * m.coulomb)
    assert perturbed(m, 0.0) is m


def test_baselines_refuse_non_torque_control():
    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", control="position"
    )
    with pytest.raises(ValueError, match="control='torque'"):
        OperationalSpaceCT(venv)


@pytest.mark.parametrize("name", ["clik_pd", "clik_ct", "osc_ct"])
def test_a_law_that_cannot_hold_the_goal_says_why_instead_of_crashing(name):
    """The spherical wrist's task space is orientation only: the position laws refuse it by name
    (they raised an IndexError inside numpy before); PD + gravity, which needs no task space, runs."""
    import gymnasium as gym

    from armgym.agents.baselines import BASELINES

    venv = gym.make_vec(
        "armgym/Reach-v0", num_envs=2, vectorization_mode="vector_entry_point", robot="spherical_wrist"
    )
    with pytest.raises(ValueError, match=r"spherical_wrist's task space \(rx, ry, rz\) holds no position"):
        BASELINES[name](venv)
    obs, _ = venv.reset(seed=0)
    action, _ = BASELINES["pd_gravity"](venv).predict(obs)
    assert action.shape == (2, 3) and np.isfinite(action).all()
