"""Env inputs are checked like actions: every constructor argument and reset option is either
accepted, with every observation inside ``observation_space`` (Gymnasium's passive checker, its
warnings as errors), or rejected with an error that names it. A bad option of one env in a vector
env raises before any env changes.

Hypothesis explores in ``make fuzz``; ``make test`` (CI) runs the derandomised examples."""

from __future__ import annotations

import math
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.passive_env_checker import env_reset_passive_checker, env_step_passive_checker
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armgym.envs  # noqa: F401
from armgym.dynamics import forward_kinematics, library_robots, load_robot
from armgym.envs import ENV_IDS
from armgym.envs.contact import ContactEnv, ContactTask
from armgym.envs.reach import ReachEnv, ReachTask, ReachVectorEnv
from armgym.envs.track import TrackEnv, TrackTask

ROBOTS = library_robots()
TASKS = {"armgym/Reach-v0": ReachTask, "armgym/Track-v0": TrackTask, "armgym/Contact-v0": ContactTask}
ENVS = {"armgym/Reach-v0": ReachEnv, "armgym/Track-v0": TrackEnv, "armgym/Contact-v0": ContactEnv}
# examples: the profile's (100 in `make test`, 1000 in `make fuzz`; tests/conftest.py)
FUZZ = settings(deadline=None, suppress_health_check=[HealthCheck.too_slow])

# -- constructor arguments ---------------------------------------------------------------------


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_an_unknown_argument_names_the_env_and_lists_its_arguments(env_id):
    with pytest.raises(TypeError, match=re.escape(env_id)) as err:
        gym.make(env_id, robt="panda")
    message = str(err.value)
    assert "'robt'" in message
    for name in ("robot", "control", "sim_dt", "max_episode_steps", "reward_weights"):
        assert name in message
    with pytest.raises(TypeError, match="'robt'"):
        gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", robt="panda")


def test_every_documented_argument_is_accepted_and_every_accepted_one_documented():
    for env_id, task in TASKS.items():
        doc = ENVS[env_id].__doc__
        documented = set(re.findall(r"^\s*- ``(\w+)``", doc, flags=re.M))
        assert set(task.arguments()) | {"render_mode"} == documented, env_id


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_reward_weights_are_fixed_once_the_env_is_made_and_survive_copies(env_id):
    """The step reads the weights when the env is made (Reach's compiled outcome keeps them), so
    changing them on a live env would be ignored: it raises instead, naming the argument."""
    import copy
    import pickle

    env = gym.make(env_id, reward_weights={"success": 1.5})
    weights = env.unwrapped.task.reward_weights
    before = dict(weights)
    assert weights["success"] == 1.5
    key = next(iter(weights))
    for change in (
        lambda: weights.__setitem__(key, 2.0),
        lambda: weights.update({key: 2.0}),
        lambda: weights.pop(key),
        lambda: weights.setdefault("new", 1.0),
        lambda: weights.clear(),
    ):
        with pytest.raises(TypeError, match="reward_weights"):
            change()
    assert dict(weights) == before
    env.reset(seed=3)
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        assert dict(twin.unwrapped.task.reward_weights) == before
        a = np.full(env.action_space.shape, 0.3, dtype=np.float32)
        assert twin.step(a)[1] == copy.deepcopy(env).step(a)[1]


#: every numeric argument of the three envs (each env checks those it takes)
NUMERIC = (
    "sim_dt",
    "frame_skip",
    "max_episode_steps",
    "success_tolerance",
    "disturbance_std",
    "kp",
    "kd",
    "pd_bandwidth",
    "orientation_tolerance",
    "path_size",
    "path_period",
    "preview_steps",
    "desired_force",
    "stiffness",
    "damping",
    "friction",
)


@pytest.mark.parametrize(
    "value", [math.nan, -1.0, 1e15, "1.0", True], ids=["nan", "negative", "absurd", "str", "bool"]
)
@pytest.mark.parametrize("name", NUMERIC)
def test_every_numeric_argument_rejects_nan_negative_absurd_and_wrong_types_by_name(name, value):
    for env_id, task in TASKS.items():
        if name not in task.arguments():
            continue
        v = [value] if name == "preview_steps" else value
        with pytest.raises((ValueError, TypeError), match=re.escape(name)):
            ENVS[env_id](**{name: v})


BAD_VALUES = st.sampled_from(
    [
        math.nan,
        math.inf,
        -math.inf,
        -1.0,
        0.0,
        -1,
        0,
        1e9,
        -1e9,
        10**12,
        "abc",
        None,
        True,
        [1.0, 2.0],
        {},
        [[1], [2, 3]],
    ]
)


def _good_value(name: str, env_id: str):
    """A valid value for an argument (to mix with the bad ones)."""
    good = {
        "robot": "puma560",
        "control": "velocity",
        "sim_dt": 0.002,
        "frame_skip": 2,
        "integrator": "rk4",
        "max_episode_steps": 5,
        "reward_type": "sparse",
        "reward_weights": {"control": 0.1},
        "success_tolerance": 0.1,
        "terminate_on_success": True,
        "gravity_compensation": True,
        "pd_bandwidth": 20.0,
        "disturbance_std": [1.0, 0.1],
        "randomize": {"mass": 0.2},
        "kp": None,
        "kd": None,
        "goal": "pose",
        "orientation_tolerance": 0.2,
        "paths": ["line"],
        "path_size": 0.3,
        "path_period": 2.0,
        "preview_steps": [1, 3],
        "desired_force": 5.0,
        "stiffness": 1e4,
        "damping": 10.0,
        "friction": 0.3,
    }
    return good[name]


@st.composite
def constructor_arguments(draw):
    env_id = draw(st.sampled_from(sorted(TASKS)))
    names = TASKS[env_id].arguments()
    chosen = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    kwargs = {}
    for name in chosen:
        kwargs[name] = draw(st.one_of(BAD_VALUES, st.just(_good_value(name, env_id))))
    return env_id, kwargs


def _check_episode(env, options=None, steps: int = 3, seed: int = 0) -> None:
    """Reset and step through Gymnasium's passive checkers with warnings as errors, and every
    observation inside the space."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obs, _ = env_reset_passive_checker(env, seed=seed, options=options)
        assert env.observation_space.contains(obs), obs
        env.action_space.seed(seed)
        for k in range(steps):  # in-range actions and saturating ones (finite actions beyond the bounds)
            action = env.action_space.sample() * (1.0 if k % 2 == 0 else 1e6)
            obs, *_ = env_step_passive_checker(env, action)
            assert env.observation_space.contains(obs), obs


@FUZZ
@given(constructor_arguments())
def test_constructor_arguments_are_accepted_or_rejected_by_name(case):
    env_id, kwargs = case
    try:
        env = ENVS[env_id](**kwargs)
    except (ValueError, TypeError, FileNotFoundError) as err:
        assert any(name in str(err) for name in kwargs), f"{kwargs}: {err}"
        return
    _check_episode(env)


# -- reset options ------------------------------------------------------------------------------


def _plane_point(model, rng) -> list[float]:
    return forward_kinematics(model, rng.uniform(-1, 1, model.n))[:3, 3].tolist()


@st.composite
def reset_options(draw):
    env_id = draw(st.sampled_from(sorted(TASKS)))
    robot = draw(st.sampled_from(ROBOTS))
    model = load_robot(robot)
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    n = model.n
    lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
    vmax = model.velocity_limits
    keys = {"armgym/Reach-v0": "goal", "armgym/Track-v0": "path", "armgym/Contact-v0": "surface"}
    extra = ["plane"] if env_id == "armgym/Track-v0" else []
    chosen = draw(
        st.lists(st.sampled_from(["q0", "qd0", keys[env_id], *extra, "bogus"]), max_size=3, unique=True)
    )
    scale = draw(st.sampled_from([0.5, 0.999, 1.001, 3.0, 1e6]))  # inside and outside the limits
    bad = draw(st.sampled_from([None, None, None, math.nan, "x", [1.0]]))
    options = {}
    for key in chosen:
        if key == "q0":
            mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            v = (mid + scale * half * rng.uniform(-1, 1, n)).tolist()
        elif key == "qd0":
            v = (scale * vmax * rng.uniform(-1, 1, n)).tolist()
        elif key == "goal":
            v = (scale * np.array(_plane_point(model, rng))).tolist()
        elif key == "path":
            v = [float(rng.integers(0, 4)), scale * 0.2, 4.0 * scale, 1.0]
        elif key == "plane":  # orthonormal rows (scaled: not any more unless scale is 1)
            u, v = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
            if model.planar:
                u, v = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
            v = (scale * np.stack([u, v])).tolist()
        elif key == "surface":
            v = [0.0, 1.0, 0.0, *(scale * np.array(_plane_point(model, rng)))]
        else:
            v = 1.0
        options[key] = bad if bad is not None and draw(st.booleans()) else v
    return env_id, robot, options


@FUZZ
@given(reset_options())
def test_reset_options_are_accepted_with_observations_in_space_or_rejected_by_name(case):
    env_id, robot, options = case
    env = ENVS[env_id](robot=robot)
    try:
        env.task.option_rows([0], options)
    except ValueError as err:
        assert any(f"'{k}'" in str(err) for k in options), f"{options}: {err}"
        with pytest.raises(ValueError):
            env.reset(seed=0, options=options)
        return
    _check_episode(env, options=options, steps=5)


def test_reset_option_messages_name_the_value_and_the_limit():
    env = gym.make("armgym/Reach-v0")  # two-link arm, reach 2 m, joint limits +-pi
    with pytest.raises(ValueError, match=r"'goal'.*100.*reach of 2 m"):
        env.reset(options={"goal": [100.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match=r"'goal'.*off the plane"):
        env.reset(options={"goal": [1.0, 0.0, 0.5]})
    with pytest.raises(ValueError, match=r"'q0': joint 1 = 100 lies outside its position limits \[-3.14"):
        env.reset(options={"q0": [100.0, 0.0]})
    with pytest.raises(ValueError, match=r"'qd0': joint 2 = -50 exceeds its velocity limit"):
        env.reset(options={"qd0": [0.0, -50.0]})
    with pytest.raises(
        ValueError, match=r"unknown reset options \['gaol'\]; allowed: \['goal', 'q0', 'qd0'\]"
    ):
        env.reset(options={"gaol": [1.0, 0.0, 0.0]})
    obs, _ = env.reset(options={"goal": [1.0, 1.0, 0.0], "q0": [3.0, -3.0], "qd0": [3.0, -3.0]})
    assert env.observation_space.contains(obs)
    pose = gym.make("armgym/Reach-v0", robot="puma560", goal="pose")
    T = forward_kinematics(load_robot("puma560"), np.full(6, 0.2))
    T[:3, :3] *= 1.1  # not a rotation
    with pytest.raises(ValueError, match="'goal' must be a homogeneous transform with a rotation"):
        pose.reset(options={"goal": T})


def test_a_bad_option_of_one_vector_env_changes_no_env():
    N = 3
    venv = ReachVectorEnv(num_envs=N, robot="puma560")
    venv.reset(seed=0)
    rng = np.random.default_rng(1)
    for _ in range(5):
        venv.step(rng.uniform(-1, 1, (N, 6)))
    task = venv.task
    before = (
        task.physics.q.copy(),
        task.physics.qd.copy(),
        task.t.copy(),
        task.goal_pos.copy(),
        [g.bit_generator.state for g in task.rngs],
    )
    q0 = np.zeros((N, 6))
    q0[2, 1] = 10.0  # env 2's row is outside joint 2's limits
    with pytest.raises(ValueError, match="'q0': joint 2 = 10"):
        venv.reset(seed=5, options={"q0": q0})
    after = (
        task.physics.q,
        task.physics.qd,
        task.t,
        task.goal_pos,
        [g.bit_generator.state for g in task.rngs],
    )
    for b, a in zip(before[:4], after[:4], strict=True):
        np.testing.assert_array_equal(b, a)
    assert before[4] == after[4]
    q0[2, 1] = 0.0  # the same rows, all valid: accepted, each env at its own row
    obs, _ = venv.reset(seed=5, options={"q0": q0})
    np.testing.assert_array_equal(task.physics.q, q0)
    assert venv.observation_space.contains(obs)


def test_track_plane_option_fixes_the_path_plane_and_is_checked():
    env = gym.make("armgym/Track-v0", robot="puma560")
    plane = np.array([[0.0, 0.6, 0.8], [1.0, 0.0, 0.0]])
    env.reset(seed=0, options={"plane": plane})
    paths = env.unwrapped.task.paths
    np.testing.assert_array_equal(np.stack([paths.u[0], paths.v[0]]), plane)
    with pytest.raises(ValueError, match=r"'plane'.*orthonormal"):
        env.reset(options={"plane": 2 * plane})
    with pytest.raises(ValueError, match=r"'plane'.*x-y plane"):
        gym.make("armgym/Track-v0").reset(options={"plane": plane})
