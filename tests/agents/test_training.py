"""Training through the CLI writes a loadable run; reloaded evaluation reproduces exactly; runs
are never overwritten without --force; an interrupted run leaves a loadable checkpoint."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

from armgym.agents.cli import main
from armgym.agents.evaluation import benchmark, evaluate
from armgym.agents.training import TrainArgs, load_run, train


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_short_training_writes_a_loadable_run_that_evaluates_reproducibly(algo, tmp_path):
    out = tmp_path / algo
    args = [
        "train",
        "--algo",
        algo,
        "--timesteps",
        "600",
        "--n-envs",
        "4",
        "--seed",
        "3",
        "--out",
        str(out),
        "--eval-freq",
        "400",
        "--eval-episodes",
        "4",
        "--no-progress",
    ]
    if algo != "ppo":
        args += ["--config", str(_small_config(tmp_path, algo))]
    assert main(args) == 0
    for name in ("model.zip", "config.yaml", "progress.csv"):
        assert (out / name).exists(), name
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["algo"] == algo and config["seed"] == 3
    policy, _ = load_run(out)
    a = evaluate(lambda venv: policy, "armgym/Reach-v0", episodes=4, seed=7)
    policy2, _ = load_run(out)
    b = evaluate(lambda venv: policy2, "armgym/Reach-v0", episodes=4, seed=7)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def _small_config(tmp_path, algo):
    path = tmp_path / f"{algo}_small.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "default": {
                    "policy": "MlpPolicy",
                    "learning_starts": 100,
                    "batch_size": 32,
                    "buffer_size": 2000,
                    "normalize": True,
                    "policy_kwargs": {"net_arch": [32, 32]},
                }
            }
        )
    )
    return path


def test_existing_run_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "model.zip").write_text("precious")
    with pytest.raises(FileExistsError, match="--force"):
        train(TrainArgs(algo="ppo", timesteps=64, n_envs=2, out=str(out), progress_bar=False))
    assert (out / "model.zip").read_text() == "precious"


def test_exception_during_training_leaves_a_loadable_checkpoint(tmp_path, monkeypatch):
    from stable_baselines3.common import callbacks

    def boom(self):
        if self.n_calls > 20:
            raise RuntimeError("injected failure")
        return True

    monkeypatch.setattr(callbacks.EvalCallback, "_on_step", boom)
    out = tmp_path / "crash"
    with pytest.raises(RuntimeError, match="injected"):
        train(TrainArgs(algo="ppo", timesteps=2000, n_envs=2, out=str(out), progress_bar=False))
    assert (out / "checkpoint.zip").exists() and not (out / "model.zip").exists()
    policy, _ = load_run(out)
    evaluate(lambda venv: policy, "armgym/Reach-v0", episodes=2)


def test_benchmark_numbers_match_an_independent_evaluation_loop():
    import gymnasium as gym

    from armgym.agents.baselines import OperationalSpaceCT

    rows = benchmark(
        {"osc": lambda venv: OperationalSpaceCT(venv)}, {"armgym/Reach-v0": {}}, seeds=(0,), episodes=4
    )
    assert len(rows) == 1 and rows[0].policy == "osc"
    # independent loop: single envs, the same seeds
    finals, successes, rms = [], [], []
    for i in range(4):
        env = gym.make("armgym/Reach-v0")
        obs, _ = env.reset(seed=i)
        vec_like = gym.make_vec("armgym/Reach-v0", num_envs=1, vectorization_mode="vector_entry_point")
        policy = OperationalSpaceCT(vec_like)
        done, first, distances = False, True, []
        while not done:
            a, _ = policy.predict(obs[None], None, np.array([first]))
            obs, _, te, tr, info = env.step(a[0])
            done, first = te or tr, False
            distances.append(info["distance"])
        finals.append(info["distance"])
        successes.append(info["is_success"])
        rms.append(np.sqrt(np.mean(np.square(distances))))
    values = rows[0].values
    assert values["final_error"][0] == pytest.approx(np.mean(finals), rel=1e-9, abs=1e-12)
    assert values["final_error_median"][0] == pytest.approx(np.median(finals), rel=1e-9, abs=1e-12)
    assert values["rms_error_median"][0] == pytest.approx(np.median(rms), rel=1e-9, abs=1e-12)
    assert values["success"][0] == pytest.approx(np.mean(successes))


def test_sigint_during_training_leaves_a_loadable_checkpoint(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "interrupted"
    hyper = tmp_path / "ppo.yaml"  # small, quick PPO iterations: what is tested is Ctrl-C, not learning
    hyper.write_text("default: {n_steps: 32, batch_size: 64, n_epochs: 1, normalize: true}\n")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "armgym.agents.cli",
            "train",
            "--algo",
            "ppo",
            "--config",
            str(hyper),
            "--timesteps",
            "10000000",
            "--n-envs",
            "4",
            "--out",
            str(out),
            "--no-progress",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**os.environ, "PYTHONFAULTHANDLER": "1"},  # SIGABRT below dumps every thread's stack
        # as a terminal's Ctrl-C finds it: a shell's background job (`make test &`, CI runners)
        # starts with SIGINT ignored, a disposition children inherit and Python then keeps
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.time() + 600  # a fresh clone compiles every numba kernel first (minutes on 2 busy cores)

    def logged_rows() -> int:  # the first CSV row is written after the first PPO iteration: learning runs
        path = out / "progress.csv"
        return len(path.read_text().splitlines()) if path.exists() else 0

    while logged_rows() < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    if logged_rows() < 2:  # never interrupt before learning runs: that would test nothing
        proc.kill()
        _, err = proc.communicate(timeout=60)
        pytest.fail(f"training did not start in time (exit {proc.returncode}): {err.decode()[-2000:]}")
    proc.send_signal(signal.SIGINT)  # one Ctrl-C must do
    try:
        _, err = proc.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        _, err = proc.communicate(timeout=60)
        pytest.fail(f"Ctrl-C was not acted on; stacks:\n{err.decode()[-6000:]}")
    assert proc.returncode == 130, err.decode()[-2000:]
    assert (out / "checkpoint.zip").exists() and (out / "config.yaml").exists()
    policy, config = load_run(out)
    assert config["algo"] == "ppo"
    evaluate(lambda venv: policy, "armgym/Reach-v0", episodes=2)


def test_benchmark_cli_writes_a_report_with_a_row_per_policy(tmp_path):
    out = tmp_path / "bench"
    assert (
        main(
            [
                "benchmark",
                "--env",
                "armgym/Reach-v0",
                "--baselines",
                "osc_ct",
                "pd_gravity",
                "--model-error",
                "0",
                "0.2",
                "--seeds",
                "0",
                "--episodes",
                "2",
                "--out",
                str(out),
                "--no-gifs",
            ]
        )
        == 0
    )
    text = (out / "report.md").read_text()
    rows = [line for line in text.splitlines() if line.startswith("| armgym/Reach-v0")]
    assert len(rows) == 4
    assert (out / "Reach-v0_error.png").exists() and (out / "Reach-v0_paths.png").exists()


def test_zoo_linear_schedules_are_parsed_not_evaluated():
    from armgym.agents.training import _schedule

    f = _schedule("learning_rate", "lin_0.001")
    assert f(1.0) == pytest.approx(0.001) and f(0.25) == pytest.approx(0.00025)
    assert _schedule("gamma", 0.99) == 0.99
    with pytest.raises(ValueError, match="learning_rate"):
        _schedule("learning_rate", "lin___import__('os')")


def test_zoo_env_kwargs_reach_the_training_env(tmp_path):
    config = tmp_path / "ppo.yaml"
    config.write_text(
        yaml.safe_dump(
            {
                "default": {"n_steps": 16, "batch_size": 32, "normalize": False},
                "armgym/Reach-v0": {
                    "env_kwargs": {"reward_weights": {"success": 3.0}, "max_episode_steps": 20}
                },
            }
        )
    )
    run = train(
        TrainArgs(
            algo="ppo",
            timesteps=64,
            n_envs=2,
            out=str(tmp_path / "r"),
            config=str(config),
            progress_bar=False,
            eval_freq=10_000,
        )
    )
    resolved = yaml.safe_load((run / "config.yaml").read_text())
    assert resolved["env_kwargs"] == {"reward_weights": {"success": 3.0}, "max_episode_steps": 20}
    import csv

    rows = list(csv.DictReader((run / "progress.csv").open()))
    lengths = {float(r["rollout/ep_len_mean"]) for r in rows if r.get("rollout/ep_len_mean")}
    assert lengths == {20.0}  # the training env had the config's 20-step episodes


def test_a_robot_section_overrides_the_env_section_and_its_control_mode_travels_with_the_run(tmp_path):
    """``ENV_ID@ROBOT`` updates the env id's section (env kwargs key by key) for that robot only;
    a run trained with gravity-compensated position control refuses a torque-controlled env and a
    position-controlled one without the compensation (same action Box)."""
    from armgym.agents.training import load_hyperparameters

    config = tmp_path / "ppo.yaml"
    config.write_text(
        yaml.safe_dump(
            {
                "default": {"n_steps": 16, "batch_size": 32, "normalize": False, "gamma": 0.9},
                "armgym/Reach-v0": {"gamma": 0.95, "env_kwargs": {"reward_weights": {"success": 3.0}}},
                "armgym/Reach-v0@three_link_planar": {
                    "n_steps": 8,
                    "env_kwargs": {"control": "position", "gravity_compensation": True, "pd_bandwidth": 20.0},
                },
            }
        )
    )
    plain = load_hyperparameters("ppo", "armgym/Reach-v0", str(config))
    assert plain["n_steps"] == 16 and plain["gamma"] == 0.95 and "control" not in plain["env_kwargs"]
    for robot in ("three_link_planar", "configs/robots/three_link_planar.yaml"):
        p = load_hyperparameters("ppo", "armgym/Reach-v0", str(config), robot)
        assert p["n_steps"] == 8 and p["gamma"] == 0.95
        assert p["env_kwargs"] == {
            "reward_weights": {"success": 3.0},
            "control": "position",
            "gravity_compensation": True,
            "pd_bandwidth": 20.0,
        }
    run = train(
        TrainArgs(
            timesteps=32,
            n_envs=2,
            robot="three_link_planar",
            out=str(tmp_path / "r"),
            config=str(config),
            progress_bar=False,
            eval_freq=0,
        )
    )
    assert yaml.safe_load((run / "config.yaml").read_text())["env_kwargs"]["control"] == "position"
    policy, _ = load_run(run)
    assert policy.actuation == {"control": "position", "gravity_compensation": True, "pd_bandwidth": 20.0}
    env = {"robot": "three_link_planar"}
    trained_env = {**env, **policy.actuation}
    a = evaluate(policy.for_env, "armgym/Reach-v0", trained_env, episodes=2, seed=0)
    assert np.isfinite(a["final_error"]).all()
    with pytest.raises(ValueError, match=r"control='position'.*not 'torque'"):
        evaluate(policy.for_env, "armgym/Reach-v0", env, episodes=2, seed=0)
    with pytest.raises(ValueError, match=r"gravity_compensation=True.*not False"):
        evaluate(policy.for_env, "armgym/Reach-v0", {**env, "control": "position"}, episodes=2, seed=0)
    position_gc = {**env, "control": "position", "gravity_compensation": True}
    with pytest.raises(ValueError, match=r"pd_bandwidth=20.0.*not 10.0"):
        evaluate(policy.for_env, "armgym/Reach-v0", position_gc, episodes=2, seed=0)
    # the CLI evaluates a run with its own actuation, beside torque baselines, unless told otherwise
    cli = ["evaluate", "--robot", "three_link_planar", "--runs", str(run), "--seeds", "0", "--episodes", "2"]
    assert main([*cli, "--baselines", "pd_gravity"]) == 0
    assert main([*cli, "--control", "position", "--gravity-compensation", "--pd-bandwidth", "20"]) == 0
    with pytest.raises(ValueError, match=r"pd_bandwidth=20.0"):
        main([*cli, "--control", "position", "--pd-bandwidth", "10"])
    with pytest.raises(ValueError, match=r"pd_bandwidth sets the PD gains.*control='torque'"):
        main([*cli, "--control", "torque"])  # the run's 20 rad/s loop on a torque env
    rows = benchmark({"run": policy.for_env}, {"armgym/Reach-v0": env}, (0,), 2, {"run": policy.actuation})
    assert rows[0].values["final_error"][0] == pytest.approx(float(np.mean(a["final_error"])), rel=1e-12)


def test_a_residual_section_applies_to_residual_runs_only_and_sets_their_default_scale(tmp_path):
    """``ENV_ID+residual`` updates the env's (and robot's) sections for a residual run; its
    ``residual_scale`` is the run's bound unless ``--residual-scale`` gives one, and is never
    passed to the algorithm."""
    from armgym.agents.training import load_hyperparameters

    config = tmp_path / "ppo.yaml"
    config.write_text(
        yaml.safe_dump(
            {
                "default": {"n_steps": 16, "batch_size": 32, "normalize": False},
                "armgym/Track-v0": {"gamma": 0.95, "env_kwargs": {"reward_weights": {"success": 2.0}}},
                "armgym/Track-v0+residual": {
                    "gamma": 0.9,
                    "residual_scale": 0.1,
                    "env_kwargs": {"reward_weights": {"success": 0.0}},
                },
            }
        )
    )
    plain = load_hyperparameters("ppo", "armgym/Track-v0", str(config))
    assert plain["gamma"] == 0.95 and "residual_scale" not in plain
    assert plain["env_kwargs"] == {"reward_weights": {"success": 2.0}}
    res = load_hyperparameters("ppo", "armgym/Track-v0", str(config), residual=True)
    assert res["gamma"] == 0.9 and res["residual_scale"] == 0.1
    assert res["env_kwargs"] == {"reward_weights": {"success": 0.0}}
    common = dict(env="armgym/Track-v0", timesteps=32, n_envs=2, config=str(config), progress_bar=False)
    for given, expected in ((None, 0.1), (0.3, 0.3)):
        run = train(
            TrainArgs(
                **common,
                eval_freq=0,
                out=str(tmp_path / f"r{given}"),
                residual="clik_ct:0.3",
                residual_scale=given,
            )
        )
        saved = yaml.safe_load((run / "config.yaml").read_text())
        assert saved["residual"] == {"baseline": "clik_ct:0.3", "scale": expected}
        assert saved["env_kwargs"] == {"reward_weights": {"success": 0.0}}
        assert (
            load_run(run)[0]
            .for_env(gym.make_vec("armgym/Track-v0", num_envs=1, vectorization_mode="vector_entry_point"))
            .scale
            == expected
        )
    plain_run = train(TrainArgs(**common, eval_freq=0, out=str(tmp_path / "plain")))
    saved = yaml.safe_load((plain_run / "config.yaml").read_text())
    assert "residual" not in saved and saved["hyperparameters"]["gamma"] == 0.95


def test_training_resumes_from_a_checkpoint_folder_with_its_replay_buffer(tmp_path):
    """What a sweep's retry does: a checkpoint (model, statistics, replay buffer) taken mid-way,
    then train(resume=...) continues from its step count and memory to the same total."""
    from stable_baselines3.common.callbacks import BaseCallback

    from armgym.agents.training import save_run

    ckpt = tmp_path / "ckpt"
    ckpt.mkdir()

    class Snapshot(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 200:
                save_run(self.model, self.model.get_vec_normalize_env(), ckpt)
                self.model.save_replay_buffer(ckpt / "replay_buffer.pkl")
            return True

    class Seen(BaseCallback):
        def _on_training_start(self) -> None:
            self.start_steps = self.model.num_timesteps
            self.start_buffer = self.model.replay_buffer.size() * self.model.n_envs

        def _on_step(self) -> bool:
            return True

    config = str(_small_config(tmp_path, "sac"))
    args = dict(algo="sac", n_envs=2, config=config, progress_bar=False, eval_freq=0)
    train(TrainArgs(timesteps=300, out=str(tmp_path / "first"), **args), callbacks=[Snapshot()])
    seen = Seen()
    run = train(
        TrainArgs(timesteps=400, out=str(tmp_path / "resumed"), resume=str(ckpt), **args), callbacks=[seen]
    )
    # SB3 calls back before it stores the step's transitions: 200 steps, 198 of them in memory
    assert seen.start_steps == 200 and seen.start_buffer == 200 - 2
    policy, _ = load_run(run)
    assert policy.model.num_timesteps == 400


def test_train_flags_come_from_train_args_with_its_defaults():
    from dataclasses import fields

    from armgym.agents.cli import build_parser

    parser = build_parser()
    defaults = parser.parse_args(["train"])
    for f in fields(TrainArgs):
        if f.metadata:
            assert getattr(defaults, f.name) == f.default, f.name
    assert not hasattr(defaults, "env_kwargs")  # Python callers only
    args = parser.parse_args(
        ["train", "--no-progress", "--force", "--n-envs", "3", "--residual-scale", "0.5"]
    )
    assert (args.progress_bar, args.force, args.n_envs, args.residual_scale) == (False, True, 3, 0.5)
    with pytest.raises(SystemExit):
        parser.parse_args(["train", "--algo", "a2c"])
