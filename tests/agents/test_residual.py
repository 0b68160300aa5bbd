"""Residual RL: baseline + scaled, bounded learned residual (issue #15's tests of the wrapper)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import armgym.envs  # noqa: F401
from armgym.agents.baselines import BASELINES
from armgym.agents.cli import main
from armgym.agents.evaluation import evaluate
from armgym.agents.residual import (
    ResidualEnv,
    ResidualPolicy,
    ResidualVectorEnv,
    parse_residual,
    residual_action,
)
from armgym.agents.training import load_run


def vec(env_id="armgym/Track-v0", N=6, **kw):
    return gym.make_vec(
        env_id, num_envs=N, vectorization_mode="vector_entry_point", max_episode_steps=25, **kw
    )


@pytest.mark.parametrize("baseline", ["osc_ct:0.3", "clik_ct", "pd_gravity:0.3"])
def test_a_zero_residual_is_the_baseline_bit_for_bit_through_autoresets(baseline):
    name, err = parse_residual(baseline)
    wrapped, plain = ResidualVectorEnv(vec(), name, err), vec()
    policy = BASELINES[name](plain, model_error=err)
    obs_w, _ = wrapped.reset(seed=3)
    obs_p, _ = plain.reset(seed=3)
    state, start, ended = None, np.ones(6, bool), 0
    for _ in range(60):  # two and a bit episodes of 25 steps: the same-step autoreset included
        action, state = policy.predict(obs_p, state, start)
        obs_p, r_p, te_p, tr_p, _ = plain.step(action)
        obs_w, r_w, te_w, tr_w, info = wrapped.step(np.zeros((6, plain.unwrapped.task.n), np.float32))
        start = te_p | tr_p
        np.testing.assert_array_equal(info["baseline_action"], action)
        np.testing.assert_array_equal(obs_w, obs_p)
        np.testing.assert_array_equal(r_w, r_p)
        np.testing.assert_array_equal(te_w | tr_w, start)
        ended += int(start.any())
    assert ended >= 2  # the episodes did end and restart


def test_a_zero_residual_is_the_baseline_on_a_single_env():
    env = ResidualEnv(gym.make("armgym/Reach-v0", robot="puma560"), "osc_ct", 0.3)
    plain = gym.make("armgym/Reach-v0", robot="puma560")
    policy = BASELINES["osc_ct"](plain, model_error=0.3)
    obs_w, _ = env.reset(seed=1)
    obs_p, _ = plain.reset(seed=1)
    state = None
    for t in range(40):
        action, state = policy.predict(obs_p, state, np.array([t == 0]))
        obs_p, r_p, *_ = plain.step(action)
        obs_w, r_w, _, _, info = env.step(np.zeros(6, np.float32))
        np.testing.assert_array_equal(info["baseline_action"], action)
        np.testing.assert_array_equal(obs_w, obs_p)
        assert r_w == r_p


@given(
    base=arrays(np.float32, 7, elements=st.floats(-2, 2, width=32)),
    res=arrays(np.float64, 7, elements=st.floats(allow_nan=False, allow_infinity=True)),
    scale=st.floats(0.01, 2.0),
)
def test_the_residual_moves_each_joint_at_most_scale_from_the_baseline(base, res, scale):
    out = residual_action(base, res, scale)
    assert out.dtype == np.float32 and np.all(np.isfinite(out))
    # exact up to the float32 rounding of the sum (half an ulp of |base| + scale, float32 eps 1.2e-7)
    rounding = 1.2e-7 * (np.abs(base.astype(np.float64)) + scale)
    assert np.all(np.abs(out.astype(np.float64) - base) <= scale * (1 + 1e-6) + rounding)


def test_the_wrapper_hands_the_env_the_bounded_sum():
    wrapped = ResidualVectorEnv(vec("armgym/Reach-v0", 4), "osc_ct", scale=0.1)
    seen = []
    inner_step = wrapped.env.step
    wrapped.env.step = lambda a: (seen.append(np.array(a)), inner_step(a))[1]
    wrapped.reset(seed=0)
    big = np.random.default_rng(0).normal(scale=100.0, size=(4, 2)).astype(np.float32)
    _, _, _, _, info = wrapped.step(big)
    assert np.all(np.abs(seen[0] - info["baseline_action"]) <= 0.1 + 1e-7)
    with pytest.raises(ValueError, match="NaN"):
        wrapped.step(np.full((4, 2), np.nan, np.float32))


def test_bad_residual_specs_say_what_is_wrong():
    with pytest.raises(ValueError, match="unknown baseline 'osc'"):
        parse_residual("osc:0.3")
    with pytest.raises(ValueError, match="MODEL_ERROR must be a number"):
        parse_residual("osc_ct:lots")
    with pytest.raises(SystemExit, match="--residual"):
        main(["train", "--residual", "nope", "--timesteps", "10"])


def test_a_residual_run_trains_saves_and_loads_as_baseline_plus_residual(tmp_path):
    out = tmp_path / "res"
    args = ["train", "--env", "armgym/Track-v0", "--timesteps", "256", "--n-envs", "4", "--out", str(out)]
    args += ["--eval-freq", "0", "--no-progress", "--residual", "osc_ct:0.3", "--residual-scale", "0.2"]
    assert main(args) == 0
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["residual"] == {"baseline": "osc_ct:0.3", "scale": 0.2}
    trained, _ = load_run(out)
    venv = vec(N=4)
    composed = trained.for_env(venv)
    assert isinstance(composed, ResidualPolicy) and composed.scale == 0.2
    obs, _ = venv.reset(seed=0)
    action, _ = composed.predict(obs, None, np.ones(4, bool))
    base, _ = BASELINES["osc_ct"](venv, model_error=0.3).predict(obs, None, np.ones(4, bool))
    res, _ = trained.predict(obs, deterministic=True)
    np.testing.assert_array_equal(action, residual_action(base, res, 0.2))
    # evaluating the composed policy on the plain env = stepping the residual env with the policy
    a = evaluate(trained.for_env, "armgym/Track-v0", {"max_episode_steps": 25}, episodes=4, seed=9)
    wrapped = ResidualVectorEnv(vec(N=4), "osc_ct", 0.3, 0.2)
    obs, _ = wrapped.reset(seed=9)
    err = []
    for _ in range(25):
        res, _ = trained.predict(obs, deterministic=True)
        obs, _, _, _, info = wrapped.step(res)
        err.append(info["tracking_error"])
    np.testing.assert_allclose(a["final_error"], err[-1], rtol=0, atol=0)


@pytest.mark.slow
def test_residual_on_a_wrong_model_recovers_the_exact_model_success(tmp_path):
    """#15: PPO learning a residual on CLIK + PD with a 30 % wrong model, 0.5 M steps (the residual
    sweep's budget, about 1.5 min here), succeeds on the held-out episodes at least as often as
    the controller with the exact model, and more often than the wrong-model controller."""
    from armgym.agents.baselines import BASELINES
    from armgym.agents.evaluation import evaluate
    from armgym.agents.training import TrainArgs, load_run, train

    env = "armgym/Reach-v0"
    run = train(
        TrainArgs(
            env=env,
            timesteps=500_000,
            residual="clik_pd:0.3",
            out=str(tmp_path / "run"),
            progress_bar=False,
            eval_freq=0,
        )
    )
    policy, _ = load_run(run)
    clik_pd = BASELINES["clik_pd"]
    learned = evaluate(lambda venv: policy.for_env(venv), env, episodes=64, seed=1_000_000)
    exact = evaluate(lambda venv: clik_pd(venv), env, episodes=64, seed=1_000_000)
    wrong = evaluate(lambda venv: clik_pd(venv, model_error=0.3), env, episodes=64, seed=1_000_000)
    assert learned["success"].mean() >= exact["success"].mean()
    assert learned["success"].mean() > wrong["success"].mean()


@pytest.mark.slow
def test_residual_on_a_wrong_model_halves_its_track_error_with_fewer_steps_than_from_scratch(tmp_path):
    """#15: PPO learning a residual on CLIK + computed torque with a 30 % wrong model (ppo.yaml's
    Track+residual section), 0.75 M steps (half of what PPO from scratch gets on Track; about
    40 s here), follows the held-out paths with at most half the wrong-model controller's median
    RMS error (seed 0 measured 0.0049 m against 0.0201 m) and succeeds at least as often as the
    controller with the exact model."""
    from armgym.agents.demo import TRAINING
    from armgym.agents.training import TrainArgs, train
    from tests.conftest import held_out

    env, steps = "armgym/Track-v0", 750_000
    assert steps < TRAINING[env]
    run = train(
        TrainArgs(
            env=env,
            timesteps=steps,
            residual="clik_ct:0.3",
            out=str(tmp_path / "run"),
            progress_bar=False,
            eval_freq=0,
        )
    )
    policy, _ = load_run(run)
    assert policy.residual == {"baseline": "clik_ct:0.3", "scale": 0.35}  # the config's section

    clik_ct = BASELINES["clik_ct"]
    learned = held_out(lambda venv: policy.for_env(venv), env)
    exact = held_out(lambda venv: clik_ct(venv), env)
    wrong = held_out(lambda venv: clik_ct(venv, model_error=0.3), env)
    assert np.median(learned["rms_error"]) <= 0.5 * np.median(wrong["rms_error"])
    assert learned["success"].mean() >= exact["success"].mean()
