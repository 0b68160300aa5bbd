"""The default agent learns the default Reach task to a high success rate within the demo's
budget (``slow``: about 4 minutes of training on 2 cores)."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.agents.demo import TRAINING
from armgym.agents.evaluation import evaluate
from armgym.agents.training import TrainArgs, load_run, train


class RandomPolicy:
    def __init__(self, venv, seed=0):
        self.space = venv.action_space
        self.space.seed(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.space.sample(), state


@pytest.mark.slow
def test_default_agent_learns_reach_to_a_high_success_rate(tmp_path):
    env = "armgym/Reach-v0"
    run = train(
        TrainArgs(
            env=env,
            timesteps=TRAINING[env],
            out=str(tmp_path / "run"),
            progress_bar=False,
            eval_freq=TRAINING[env],
        )
    )
    policy, _ = load_run(run)
    trained = evaluate(lambda venv: policy, env, episodes=64, seed=123)
    random = evaluate(lambda venv: RandomPolicy(venv), env, episodes=64, seed=123)
    # before gSDE (plain Gaussian action noise) the same budget gave 25 % and 0.15 m
    assert trained["success"].mean() >= max(0.7, random["success"].mean() + 0.5)
    assert np.median(trained["final_error"]) < 0.05  # the success tolerance
