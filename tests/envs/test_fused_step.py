"""The Reach, Track and Contact tasks' compiled step outcomes (``armgym.dynamics.kernels.tasks``:
``reach_position``, ``track_outcome``, ``contact_outcome``) equal their numpy methods
(``_measure``, ``_observe``, ``_success``, ``_reward_terms``, run by ``ArmTask._outcome``), and
the compiled bookkeeping (saturation, clocks) the numpy it replaced."""

from __future__ import annotations

import numpy as np
import pytest

import armgym.envs  # noqa: F401
from armgym.dynamics import library_robots
from armgym.dynamics.kernels import tasks
from armgym.envs.base import ArmTask
from armgym.envs.contact import ContactTask, ContactVectorEnv
from armgym.envs.physics import ArmPhysics
from armgym.envs.reach import ReachTask, ReachVectorEnv
from armgym.envs.track import TrackTask, TrackVectorEnv
from tests.conftest import random_arm

SETTINGS = {
    "dense": {},
    "dense, every term": {
        "reward_weights": {"velocity": 0.3, "success": 2.0, "control": 0.5, "precision": 1.5},
        "precision_scale": 0.03,
    },
    "sparse, position control": {
        "reward_type": "sparse",
        "control": "position",
        "gravity_compensation": True,
    },
    "terminate on success, disturbed, randomised": {
        "terminate_on_success": True,  # with a tolerance of half the reach: some envs succeed
        "disturbance_std": (2.0, 0.1),
        "randomize": {"mass": 0.2, "friction": 0.2},
    },
}


def _numpy_twin(venv):
    """``venv`` made to run the numpy methods instead of the compiled outcome."""
    venv.task._outcome = ArmTask._outcome.__get__(venv.task)
    return venv


def _assert_steps_equal(a, b):
    for x, y in zip(a[:4], b[:4], strict=True):  # obs, reward, terminated, truncated
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-15)
    assert a[1].dtype == b[1].dtype and a[2].dtype == b[2].dtype == np.bool_
    assert a[4].keys() == b[4].keys()
    for key in a[4]:
        if key == "final_info":
            for k in a[4][key]:
                np.testing.assert_allclose(a[4][key][k], b[4][key][k], rtol=1e-13, atol=1e-15, err_msg=k)
        else:
            np.testing.assert_allclose(a[4][key], b[4][key], rtol=1e-13, atol=1e-15, err_msg=key)


def _compare_steps(env_class, N: int, kwargs: dict) -> tuple[tuple, int]:
    """Step an env of ``env_class`` with its compiled outcome and its numpy twin under the same
    actions, 30 steps past two time limits (the autoresets are compared too), asserting each step
    equal; returns the last step's results and the number of successes."""
    fused, numpy = env_class(num_envs=N, **kwargs), _numpy_twin(env_class(num_envs=N, **kwargs))
    assert type(fused.task)._outcome is not ArmTask._outcome  # the compiled one runs
    np.testing.assert_array_equal(fused.reset(seed=5)[0], numpy.reset(seed=5)[0])
    rng = np.random.default_rng(0)
    successes = 0
    for _ in range(30):
        a = rng.uniform(-1.3, 1.3, (N, fused.task.n)).astype(np.float32)
        out_fused, out_numpy = fused.step(a), numpy.step(a)
        _assert_steps_equal(out_fused, out_numpy)
        successes += int(out_fused[4]["is_success"].sum())
    return out_fused, successes


@pytest.mark.parametrize("setting", list(SETTINGS))
@pytest.mark.parametrize("robot", [*library_robots(), "random"])
def test_the_compiled_reach_outcome_equals_the_numpy_methods(robot, setting):
    model = random_arm(np.random.default_rng(3)) if robot == "random" else robot
    kwargs = {"robot": model, "max_episode_steps": 12, **SETTINGS[setting]}
    if setting.startswith("terminate"):
        kwargs["success_tolerance"] = 0.5 * ArmPhysics(model).reach(within_limits=True)
    N = 70 if robot in ("puma560", "random") else 3  # 70 >= 64: the threaded physics
    out_fused, successes = _compare_steps(ReachVectorEnv, N, kwargs)
    expected_terms = (
        {"reward_sparse"} if setting.startswith("sparse") else {"reward_distance", "reward_control"}
    )
    assert expected_terms <= set(out_fused[4])
    if setting == "dense, every term":
        assert {"reward_velocity", "reward_success"} <= set(out_fused[4])
        assert np.any(out_fused[4]["reward_velocity"] < 0)
    if setting.startswith("terminate"):
        assert 0 < successes < 30 * N  # the success path was compared, and the other


TRACK_SETTINGS = {
    "dense": {},
    "dense, every term": {
        "reward_weights": {"success": 2.0, "control": 0.5, "precision": 1.5},
        "precision_scale": 0.03,
        "preview_steps": (1, 7),
    },
    "sparse, position control": {"reward_type": "sparse", "control": "position", "paths": ("line",)},
    "terminate on success, disturbed, randomised": {
        # with a tolerance of 1 % of the reach: under these random torques 1 of 90 (Stanford) to
        # 78 of 90 (two-link) steps track that closely (a success ends the episode, the path
        # starts again at the tool)
        "terminate_on_success": True,
        "disturbance_std": (2.0, 0.1),
        "randomize": {"mass": 0.2, "friction": 0.2},
    },
}


@pytest.mark.parametrize("setting", list(TRACK_SETTINGS))
@pytest.mark.parametrize("robot", ["two_link_planar", "puma560", "stanford", "random"])
def test_the_compiled_track_outcome_equals_the_numpy_methods(robot, setting):
    model = random_arm(np.random.default_rng(4)) if robot == "random" else robot
    kwargs = {"robot": model, "max_episode_steps": 12, **TRACK_SETTINGS[setting]}
    if setting.startswith("terminate"):
        kwargs["success_tolerance"] = 0.01 * ArmPhysics(model).reach(within_limits=True)
    N = 70 if robot in ("puma560", "random") else 3  # 70 >= 64: the threaded physics and paths
    out_fused, successes = _compare_steps(TrackVectorEnv, N, kwargs)
    weights = {**TrackTask.reward_weights_default, "success": 0.0, **kwargs.get("reward_weights", {})}
    names = {f"reward_{k}" for k, w in weights.items() if w}
    expected_terms = {"reward_sparse"} if setting.startswith("sparse") else names
    assert expected_terms <= set(out_fused[4])
    assert {"tracking_error", "rms_error"} <= set(out_fused[4])
    if setting.startswith("terminate"):
        assert 0 < successes < 30 * N  # the success path was compared, and the other


CONTACT_SETTINGS = {
    "dense": {},
    "dense, every term": {
        "reward_weights": {"success": 2.0, "approach": 0.5, "force": 1.5},
        "preview_steps": (1, 7, 9),
        "desired_force": 5.0,
    },
    "sparse, position control": {"reward_type": "sparse", "control": "position"},
    "terminate on success, disturbed, randomised": {
        "terminate_on_success": True,
        "success_tolerance": 0.5,
        "disturbance_std": (2.0, 0.1),
        "randomize": {"mass": 0.2, "friction": 0.2},
    },
}


@pytest.mark.parametrize("setting", list(CONTACT_SETTINGS))
@pytest.mark.parametrize("robot", ["two_link_planar", "puma560", "random"])
def test_the_compiled_contact_outcome_equals_the_numpy_methods(robot, setting):
    model = random_arm(np.random.default_rng(5)) if robot == "random" else robot
    kwargs = {"robot": model, "max_episode_steps": 12, **CONTACT_SETTINGS[setting]}
    N = 70 if robot in ("puma560", "random") else 3  # 70 >= 64: the threaded physics and paths
    out_fused, _ = _compare_steps(ContactVectorEnv, N, kwargs)
    weights = {**ContactTask.reward_weights_default, "success": 0.0, **kwargs.get("reward_weights", {})}
    names = {f"reward_{k}" for k, w in weights.items() if w}
    assert ({"reward_sparse"} if setting.startswith("sparse") else names) <= set(out_fused[4])
    assert {"tracking_error", "normal_force"} <= set(out_fused[4])
    assert np.any(out_fused[4]["normal_force"] > 0)  # some tools press on their surface


@pytest.mark.parametrize("sparse", [False, True])
def test_the_compiled_contact_outcome_on_states_that_succeed_and_fail(sparse):
    """Random torques seldom press with the desired force: here the tools are placed on their
    reference points or off them and the wrenches set, so both outcomes of each test occur."""
    N = 40
    weights = {"success": 1.0, "approach": 0.3}
    task = ContactTask(N, reward_type="sparse" if sparse else "dense", reward_weights=weights)
    task.reset_envs(range(N))
    rng = np.random.default_rng(2)
    pos, _ = task.paths.evaluate(task.physics.dt * task.t[:, None].astype(float))
    normal, _ = task.surface()
    tool = np.tile(np.eye(4), (N, 1, 1))
    off = np.where(np.arange(N) % 2 == 0, 0.0, 0.2 * task.success_tolerance * rng.uniform(1, 20, N))
    tool[:, :3, 3] = pos[:, 0] + off[:, None] * rng.normal(size=(N, 3)) - 0.001 * normal
    f_n = task.desired_force * rng.uniform(0.6, 1.4, N)  # within 20 % of f_d, and beyond it
    task.physics.wrench[:] = 0.0
    task.physics.wrench[:, :3] = -f_n[:, None] * normal
    action = rng.uniform(-1, 1, (N, task.n))
    fused = task._outcome(tool, action)
    numpy = ArmTask._outcome(task, tool, action)
    for x, y in zip(fused[:3], numpy[:3], strict=True):  # obs, reward, success
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-15)
    assert fused[3].keys() == numpy[3].keys()
    for name in fused[3]:
        np.testing.assert_allclose(fused[3][name], numpy[3][name], rtol=1e-13, atol=1e-15, err_msg=name)
    for name in ("tracking_error", "normal_force"):
        np.testing.assert_allclose(fused[4][name], numpy[4][name], rtol=1e-13, atol=1e-15, err_msg=name)
    assert 0 < fused[2].sum() < N  # some succeed, some do not


def test_pose_goals_keep_the_numpy_methods():
    task = ReachTask(2, goal="pose")
    assert type(task)._outcome is ReachTask._outcome
    task.reset_envs(range(2))
    obs, *_ = task.step(np.zeros((2, task.n)))
    assert obs.shape == (2, task.obs_size)


def test_a_numerical_failure_keeps_the_last_observation_with_the_compiled_outcome():
    venv = ReachVectorEnv(num_envs=2)
    obs0, _ = venv.reset(seed=0)
    venv.task.physics.qd[1] = 1e12  # env 1 explodes on the next step
    obs, reward, terminated, truncated, info = venv.step(np.zeros((2, 2), np.float32))
    assert terminated.tolist() == [False, True] and not truncated.any()
    assert info["numerical_error"].tolist() == [False, True]
    np.testing.assert_array_equal(info["final_obs"][1], obs0[1])  # the last finite observation
    assert reward[1] == 0.0 and info["reward_distance"][1] == 0.0 and np.isfinite(reward[0])


def test_the_compiled_bookkeeping_equals_numpy():
    rng = np.random.default_rng(1)
    a = rng.uniform(-1.5, 1.5, (50, 4))
    count = np.empty(50, dtype=np.int64)
    assert tasks.saturation(a, count) == np.count_nonzero(np.abs(a) > 1.0) > 0
    np.testing.assert_array_equal(count, (np.minimum(np.maximum(a, -1.0), 1.0) != a).sum(-1))
    assert tasks.saturation(np.clip(a, -1, 1), count) == 0 and not count.any()
    t, truncated = rng.integers(0, 10, 50), np.empty(50, dtype=np.bool_)
    before = t.copy()
    tasks.tick(t, 5, truncated)
    np.testing.assert_array_equal(t, before + 1)
    np.testing.assert_array_equal(truncated, before + 1 >= 5)
