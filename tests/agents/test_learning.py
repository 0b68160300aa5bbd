"""#15's thresholds, one fixed training seed each, measured on the benchmark's held-out episodes
(``slow``: minutes of training on 2 cores each), at the budget the README states for each: the
demo's for Reach and Contact (the demo's Contact residual regulates the force better than the
controller it corrects), the Track sweep's for Track (within 1.5x the median RMS error of
computed torque), the arms sweep's for the PUMA 560 and the Panda (success >= 0.8), and the
env steps of ten minutes for SAC and TD3 (success >= 0.8). Each threshold is #15's own; seed 0
clears it (the measurement in each docstring)."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.agents.demo import TRAINING
from armgym.agents.evaluation import evaluate
from armgym.agents.training import TrainArgs, load_run, train
from tests.conftest import held_out


class RandomPolicy:
    def __init__(self, venv, seed=0):
        self.space = venv.action_space
        self.space.seed(seed)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return self.space.sample(), state


@pytest.mark.slow
def test_default_agent_learns_reach_to_a_high_success_rate(tmp_path):
    """#15's Reach threshold at the demo's budget (6 M steps, about 2.5 min), on the benchmark's
    held-out episodes: success >= 0.95 and a median final error <= 0.02 m. Seed 0 measured 1.000
    and 0.0135 m (the 5-seed sweep: IQM 0.979 and 0.0134 m)."""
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
    trained = held_out(lambda venv: policy, env)
    random = held_out(lambda venv: RandomPolicy(venv), env)
    # before gSDE (plain Gaussian action noise) the same budget gave 25 % and 0.15 m
    assert trained["success"].mean() >= max(0.95, random["success"].mean() + 0.5)
    assert np.median(trained["final_error"]) <= 0.02


def _trained(tmp_path, env, steps, **kwargs):
    run = train(
        TrainArgs(
            env=env, timesteps=steps, out=str(tmp_path / "run"), progress_bar=False, eval_freq=0, **kwargs
        )
    )
    return load_run(run)[0]


@pytest.mark.slow
def test_default_agent_follows_track_paths_within_1_5x_of_computed_torque(tmp_path):
    """#15's Track thresholds, on the benchmark's held-out episodes: after the Track sweep's 10 M
    steps (about 4.5 min) PPO from scratch follows with a median RMS error at most 1.5x that of
    CLIK + computed torque with the exact model, and below that controller's with a 30 % wrong
    model (both measured here on the same episodes). Seed 0 measured 0.0022 m against 0.0035 and
    0.0201 m (the Track sweep's seed 0, the same run; with the precision weight 1 and the control
    penalty 0.0038 m, and this test passed with it; at 1.5 M, before the precision term, 0.0225 m)."""
    from armgym.agents.baselines import BASELINES

    env = "armgym/Track-v0"
    policy = _trained(tmp_path, env, 10_000_000)
    trained = held_out(policy.for_env, env)
    exact = held_out(lambda venv: BASELINES["clik_ct"](venv), env)
    wrong = held_out(lambda venv: BASELINES["clik_ct"](venv, model_error=0.3), env)
    assert np.median(trained["rms_error"]) <= 1.5 * np.median(exact["rms_error"])
    assert np.median(trained["rms_error"]) < np.median(wrong["rms_error"])
    assert trained["success"].mean() >= 0.75


@pytest.mark.slow
def test_the_demo_contact_agent_regulates_the_force_better_than_the_controller_it_corrects(tmp_path):
    """The demo's Contact agent, PPO learning a residual on ``force_ct`` with a 30 % wrong model
    for 1.5 M steps (about 1.5 min): measured (seed 0) a median RMS normal-force error of 2.8 N
    against 9.5 N for that controller and 3.8 N with the exact model."""
    from armgym.agents.baselines import BASELINES
    from armgym.agents.demo import RESIDUAL

    env = "armgym/Contact-v0"
    policy = _trained(tmp_path, env, TRAINING[env], residual=RESIDUAL[env])
    learned = evaluate(policy.for_env, env, episodes=64, seed=1_000_000)
    wrong = evaluate(
        lambda venv: BASELINES["force_ct"](venv, model_error=0.3), env, episodes=64, seed=1_000_000
    )
    assert np.median(learned["force_error"]) < 0.5 * np.median(wrong["force_error"])


@pytest.mark.slow
def test_the_panda_learns_reach_with_gravity_compensated_position_control(tmp_path):
    """#15's 0.8 on the Panda at the arms sweep's budget, 20 M steps (about 13 min) of the default
    agent with its Panda section (gravity-compensated joint position control), on the benchmark's
    held-out episodes. Seed 0 trained in one go measured 0.859 (55 of 64 goals; 16.5 min beside
    another job); the sweep's 5 seeds resumed from 15 M to 20 M gave 0.906 IQM [0.833, 0.943],
    every seed above 0.8 (configs/sweeps/arms.yaml)."""
    env = "armgym/Reach-v0"
    policy = _trained(tmp_path, env, 20_000_000, robot="panda")
    assert policy.actuation == {"control": "position", "gravity_compensation": True, "pd_bandwidth": 10.0}
    trained = held_out(policy.for_env, env, {"robot": "panda", **policy.actuation})
    print(f"panda 20 M steps: held-out success {trained['success'].mean():.3f}")
    assert trained["success"].mean() >= 0.8


@pytest.mark.slow
def test_the_puma_learns_reach_with_gravity_compensated_position_control(tmp_path):
    """#15's 0.8 on the PUMA 560 at the arms sweep's budget, 15 M steps (about 10 min) of its
    section of the default agent (256 x 256 networks, the precision term), on the benchmark's
    held-out episodes. Seed 0 measured 0.859 (55 of 64 goals) in the sweep, and again in this
    test after the simulation's lanes took the Coulomb stick-slip (10.8 min); the sweep's 5 seeds
    0.865 IQM [0.818, 0.875] (configs/sweeps/arms.yaml)."""
    env = "armgym/Reach-v0"
    policy = _trained(tmp_path, env, 15_000_000, robot="puma560")
    assert policy.actuation == {"control": "position", "gravity_compensation": True, "pd_bandwidth": 10.0}
    trained = held_out(policy.for_env, env, {"robot": "puma560", **policy.actuation})
    print(f"puma560 15 M steps: held-out success {trained['success'].mean():.3f}")
    assert trained["success"].mean() >= 0.8


@pytest.mark.slow
@pytest.mark.parametrize(("algo", "steps"), [("sac", 672_000), ("td3", 1_130_000)])
def test_the_off_policy_agents_learn_reach_in_about_ten_minutes_of_steps(tmp_path, algo, steps):
    """#15's SAC and TD3 point: two-link Reach past 0.8 within 10 minutes on this machine. Their
    gradient steps bound them, so the 5-seed runs had the wall clock as their budget (README,
    "What learns": SAC 0.875 IQM [0.818, 0.911], TD3 0.917 [0.875, 0.948]). This test trains
    seed 0 for the env steps its 10-minute run made (SAC 672 k, TD3 1.13 M; configs/training/
    sac.yaml, td3.yaml), which reached 0.92 and 0.875 there. Measured in this test: SAC 0.938 (60
    of 64 goals, 12.9 min with the evaluation in a slow spell), TD3 0.859 (55 of 64, 9.9 min). At
    600 k and 900 k steps seed 0 had reached 0.734 with either: a fixed budget's number moves with
    where the run stops."""
    env = "armgym/Reach-v0"
    policy = _trained(tmp_path, env, steps, algo=algo)
    trained = held_out(policy.for_env, env)
    print(f"{algo} {steps} steps: held-out success {trained['success'].mean():.3f}")
    assert trained["success"].mean() >= 0.8
