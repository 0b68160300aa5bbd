"""The native vector env equals the single env, and its SB3 adapter behaves like DummyVecEnv."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import armgym.envs  # noqa: F401
from armgym.dynamics import library_robots
from armgym.envs import ENV_IDS
from armgym.envs.reach import ReachEnv, ReachVectorEnv
from armgym.envs.sb3 import SB3VecEnv

IDS = sorted(ENV_IDS)


@pytest.mark.parametrize(
    ("env_id", "robot", "control"),
    [
        *[(env_id, robot, "torque") for env_id in IDS for robot in ("two_link_planar", "stanford")],
        ("armgym/Reach-v0", "stanford", "position_increment"),  # the targets reset with the envs
    ],
)
def test_vector_env_equals_single_envs(env_id, robot, control):
    N, steps = 4, 40
    kwargs = {
        "robot": robot,
        "control": control,
        "max_episode_steps": 15,
        "disturbance_std": (0.5, 0.0),
        "randomize": {"mass": 0.1},
    }
    venv = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kwargs)
    envs = [gym.make(env_id, **kwargs) for _ in range(N)]
    vobs, _ = venv.reset(seed=10)
    sobs = np.stack([e.reset(seed=10 + i)[0] for i, e in enumerate(envs)])
    np.testing.assert_array_equal(vobs, sobs)
    rng = np.random.default_rng(0)
    for _ in range(steps):
        a = rng.uniform(-1.2, 1.2, (N, venv.single_action_space.shape[0])).astype(np.float32)
        vobs, vr, vte, vtr, vinfo = venv.step(a)
        for i, e in enumerate(envs):
            o, r, te, tr, info = e.step(a[i])
            assert (r, te, tr) == (vr[i], vte[i], vtr[i])
            if te or tr:
                np.testing.assert_array_equal(vinfo["final_obs"][i], o)
                o, _ = e.reset()
            np.testing.assert_array_equal(vobs[i], o)
            assert info["is_success"] == vinfo["is_success"][i]


def test_vector_env_autoresets_same_step():
    venv = ReachVectorEnv(num_envs=3, max_episode_steps=5)
    venv.reset(seed=0)
    for _ in range(5):
        obs, r, te, tr, info = venv.step(np.zeros((3, 2)))
    assert tr.all() and info["_final_obs"].all()
    assert (venv.task.t == 0).all()
    assert not np.array_equal(info["final_obs"], obs)


def test_vector_env_keeps_other_envs_running_after_a_numerical_failure():
    """Env 1 starts at the edge of the blow-up bound: it fails, ends and resets; 0 and 2 run on."""
    N = 3
    venv = ReachVectorEnv(num_envs=N, robot="puma560")
    ref = ReachVectorEnv(num_envs=N, robot="puma560")
    venv.reset(seed=0)
    # past anything a reset option accepts (the velocity limits): a fault injected into the state
    venv.task.physics.qd[1] = 0.999 * venv.task.physics.sim.qd_bound
    with pytest.raises(ValueError, match="velocity limit"):
        ReachVectorEnv(num_envs=N, robot="puma560").reset(options={"qd0": 1e200 * np.ones((N, 6))})
    ref.reset(seed=0)
    a = np.random.default_rng(0).uniform(-1, 1, (N, 6))
    obs, r, te, tr, info = venv.step(a)
    robs, rr, *_ = ref.step(a)
    assert info["numerical_error"].tolist() == [False, True, False]
    assert te.tolist() == [False, True, False]
    assert np.isfinite(obs).all() and np.isfinite(r).all() and r[1] == 0.0
    assert np.isfinite(info["final_obs"][1]).all()
    np.testing.assert_array_equal(obs[[0, 2]], robs[[0, 2]])
    np.testing.assert_array_equal(r[[0, 2]], rr[[0, 2]])
    assert venv.observation_space.contains(obs)
    obs, r, te, tr, info = venv.step(a)  # env 1 was reset and runs again
    assert not info["numerical_error"].any()


def _rollout(vec, actions):
    out = []
    obs = vec.reset()
    out.append(obs)
    for a in actions:
        obs, r, d, infos = vec.step(a)
        term = [i.get("terminal_observation") for i in infos]
        trunc = [i["TimeLimit.truncated"] for i in infos]
        out.append((obs, r, d, term, trunc))
    return out


def test_sb3_adapter_matches_dummy_vec_env():
    from stable_baselines3.common.vec_env import DummyVecEnv

    N = 3
    kwargs = {"robot": "two_link_planar", "max_episode_steps": 6}
    ours = SB3VecEnv(ReachVectorEnv(num_envs=N, **kwargs))
    ref = DummyVecEnv([lambda: ReachEnv(**kwargs) for _ in range(N)])
    ours.seed(7)
    ref.seed(7)
    actions = np.random.default_rng(1).uniform(-1, 1, (14, N, 2)).astype(np.float32)
    a, b = _rollout(ours, actions), _rollout(ref, actions)
    np.testing.assert_array_equal(a[0], b[0])
    for (o1, r1, d1, t1, tr1), (o2, r2, d2, t2, tr2) in zip(a[1:], b[1:], strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_allclose(r1, r2, rtol=1e-6)
        np.testing.assert_array_equal(d1, d2)
        assert tr1 == tr2
        for x, y in zip(t1, t2, strict=True):
            assert (x is None) == (y is None)
            if x is not None:
                np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("env_id", ["armgym/Reach-v0", "armgym/Contact-v0"])
def test_sb3_adapter_infos_equal_dummy_vec_env_infos(env_id):
    """Every info entry of every env, per step, as DummyVecEnv of single envs gives it: the same
    keys and values, as Python scalars (a per-env vector entry as an array row)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    N, kwargs = 3, {"max_episode_steps": 5, "terminate_on_success": True, "success_tolerance": 0.5}
    ours = SB3VecEnv(gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **kwargs))
    ref = DummyVecEnv([lambda: gym.make(env_id, **kwargs) for _ in range(N)])
    ours.seed(3)
    ref.seed(3)
    ours.reset(), ref.reset()
    rng = np.random.default_rng(2)
    ended = 0
    for _ in range(12):
        a = rng.uniform(-1.2, 1.2, (N, ours.action_space.shape[0])).astype(np.float32)
        (*_, d, infos), (*_, d_ref, infos_ref) = ours.step(a), ref.step(a)
        np.testing.assert_array_equal(d, d_ref)
        ended += int(d.sum())
        for mine, theirs in zip(infos, infos_ref, strict=True):
            theirs = {k: v for k, v in theirs.items() if k != "episode"}
            assert mine.keys() == theirs.keys()
            for k, v in mine.items():
                if np.ndim(v) == 0:
                    assert type(v) in (bool, int, float), (k, type(v))
                    assert v == theirs[k] or (v != v and theirs[k] != theirs[k]), k
                else:
                    np.testing.assert_array_equal(v, theirs[k], err_msg=k)
    assert ended > 0  # terminal observations and truncation flags compared


def test_sb3_adapter_trains_a_model():
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    vec = SB3VecEnv(ReachVectorEnv(num_envs=8, max_episode_steps=20))
    model = PPO("MlpPolicy", vec, n_steps=16, batch_size=64, n_epochs=1, verbose=0, seed=0)
    model.set_logger(Logger(None, []))  # SB3's default logger would make an empty SB3-* folder in /tmp
    model.learn(total_timesteps=256)
    action, _ = model.predict(vec.reset(), deterministic=True)
    assert action.shape == (8, 2)


@pytest.mark.parametrize("robot", [*library_robots(), "random"])
def test_the_fused_observation_pass_equals_the_numpy_path(robot):
    """``ArmPhysics.observe`` (tool poses and joint features in one compiled pass, what every env
    reads) against :meth:`ArmPhysics.tool_poses` and the numpy :meth:`ArmPhysics.joint_features`,
    to round-off, on random states, for every library robot and a random arm with prismatic joints;
    per-env models (domain randomisation) included."""
    from armgym.envs.physics import ArmPhysics
    from tests.conftest import random_arm, random_state

    model = random_arm(np.random.default_rng(5)) if robot == "random" else robot
    cases = (
        (70, None, "torque"),
        (70, {"mass": 0.2}, "torque"),
        (3, None, "torque"),
        (70, None, "position_increment"),
    )
    for N, randomize, control in cases:  # 70 >= 64: the threaded driver
        ph = ArmPhysics(model, num_envs=N, randomize=randomize, control=control)
        ph.randomize_models(range(N), [np.random.default_rng(i) for i in range(N)])
        rng = np.random.default_rng(0)
        ph.q[:], ph.qd[:], _ = random_state(ph.model, rng, (N,))
        if control == "position_increment":  # targets anywhere in the limits: offsets past pi too
            ph.target[:] = rng.uniform(ph.q_low, ph.q_high, (N, ph.n))
        tools = ph.observe()
        np.testing.assert_allclose(tools, ph.tool_poses(), rtol=0, atol=1e-14)
        np.testing.assert_allclose(ph.features, ph.joint_features(), rtol=0, atol=1e-15)
        sizes = [size for _, size in ph.joint_feature_layout()]
        assert ph.features.shape == (N, ph.joint_feature_size) == (N, sum(sizes))


def test_a_pickled_env_meets_the_kernels_with_the_same_array_types():
    """An unpickled env (SB3 and Ray ship envs pickled) calls the compiled kernels with the array
    types of a fresh one: numba would otherwise compile them again, for writable copies."""
    import pickle

    from armgym.dynamics import kernels

    env = gym.make("armgym/Reach-v0")
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    before = {k: len(getattr(kernels, k).serial.signatures) for k in ("OBSERVE", "SIMULATE")}
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    clone.step(np.zeros(2, np.float32))
    assert {k: len(getattr(kernels, k).serial.signatures) for k in before} == before
