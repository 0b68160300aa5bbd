"""`armgym sweep` on a local Ray: tiny trials complete with one CSV row each and the metrics an
in-process evaluation gives; failures are retried, then recorded while the others go on; Ctrl-C
and --resume rerun nothing finished; the report's intervals are rliable's; bad files name the key.

Every test keeps Ray on 127.0.0.1 (RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 before Ray starts)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
ray = pytest.importorskip("ray")
#: the tests that start Ray: one xdist worker runs every one of them (here and in
#: test_sweep_cluster.py), one after another (`make test` runs two workers); this module's other
#: tests, which never reach `init_ray`, go to either worker
RAY = pytest.mark.xdist_group("ray")

from armgym.agents.evaluation import evaluate_blocks  # noqa: E402
from armgym.agents.sweep import init_ray, read_trials_csv, run_sweep  # noqa: E402
from armgym.agents.sweep_config import SweepError, load_sweep, parse_sweep  # noqa: E402
from armgym.agents.training import load_run  # noqa: E402

HERE = Path(__file__).parent
#: PPO small enough for a trial of seconds: what is tested is the engine, not learning
TINY_PPO = {"n_envs": 8, "n_steps": 16, "batch_size": 64, "n_epochs": 1}
ENV = {"armgym/Reach-v0": {"max_episode_steps": 20}}
#: the grid a search needs: one agent, one seed
ONE = {"agents": [{"name": "ppo", "algo": "ppo", "hyperparameters": TINY_PPO}], "seeds": [0]}


def tiny(**overrides) -> dict:
    spec = {
        "name": "tiny",
        "envs": ENV,
        "agents": [{"name": "ppo", "algo": "ppo", "hyperparameters": TINY_PPO}, "pd_gravity"],
        "model_errors": [0.0, 0.3],
        "seeds": [0, 1],
        "budget": {"timesteps": 512, "eval_every": 256},
        "evaluation": {"seeds": [1_000_000], "episodes": 4},
        "resources": {"cpus_per_trial": 1},
        "retries": {"max_failures": 1},
        "report": {"reps": 500},
    }
    spec.update(overrides)
    return spec


@pytest.fixture(scope="module")
def local_ray():
    # workers import the fault-injecting baselines of this folder by module name
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")]))
    init_ray(num_cpus=2)
    yield
    ray.shutdown()


@RAY
def test_local_sweep_has_a_row_per_trial_with_the_metrics_of_an_in_process_evaluation(local_ray, tmp_path):
    assert {n["NodeManagerAddress"] for n in ray.nodes()} == {"127.0.0.1"}
    _assert_nothing_listens_beyond_loopback()
    sweep = parse_sweep(tiny())
    result = run_sweep(sweep, tmp_path / "s", verbose=0)
    rows = read_trials_csv(result.folder / "trials.csv")
    assert len(rows) == 4 == len(sweep.trials())
    assert [r["status"] for r in rows] == ["done"] * 4, rows
    assert {(r["agent"], r["seed"], r["model_error"] if r["baseline"] else None) for r in rows} == {
        ("ppo", 0, None),
        ("ppo", 1, None),
        ("pd_gravity", None, 0.0),
        ("pd_gravity", None, 0.3),
    }
    kwargs = ENV["armgym/Reach-v0"]
    for r in rows:
        run = result.folder / "runs" / r["id"]
        data = json.loads((run / "metrics.json").read_text())
        if r["baseline"]:
            from armgym.agents.baselines import PDGravity

            factory = lambda venv, e=r["model_error"]: PDGravity(venv, model_error=e)  # noqa: E731
        else:
            assert (run / "model.zip").exists() and (run / "config.yaml").exists()
            assert (run / "progress.csv").exists()  # the ordinary run folder of `armgym train`
            assert [c["timesteps"] for c in data["curve"]] == [256, 512]  # held-out learning curve
            policy, config = load_run(run)
            assert config["seed"] == r["seed"] and config["hyperparameters"]["n_steps"] == 16
            factory = lambda venv, p=policy: p  # noqa: E731
        expected = evaluate_blocks(factory, "armgym/Reach-v0", kwargs, 4, [1_000_000])
        for k in ("success", "final_error", "rms_error", "effort"):
            assert r[k] == pytest.approx(expected[k], rel=1e-12), (r["id"], k)
    assert (result.folder / "report.md").exists()
    # the two seeds trained different agents (the seed reached the training)
    ppo = [r for r in rows if r["agent"] == "ppo"]
    assert ppo[0]["final_error"] != ppo[1]["final_error"]


@RAY
def test_a_residual_agent_trains_on_its_baseline_and_is_evaluated_as_baseline_plus_residual(
    local_ray, tmp_path
):
    """A sweep agent with ``residual:`` is `armgym train --residual`: its run's config holds the
    residual, its held-out curve and final row evaluate baseline + residual (equal to an
    in-process evaluation of the loaded run), and the other agents' trial ids do not change."""
    agent = {"name": "ppo_res", "algo": "ppo", "hyperparameters": TINY_PPO, "residual": "pd_gravity:0.3"}
    spec = tiny(agents=[agent, "pd_gravity"], seeds=[0], model_errors=[0.3])
    sweep = parse_sweep(spec)
    plain = {t["id"] for t in parse_sweep(tiny(agents=["pd_gravity"], model_errors=[0.3])).trials()}
    assert plain <= {t["id"] for t in sweep.trials()}
    result = run_sweep(sweep, tmp_path / "s", verbose=0)
    rows = {r["agent"]: r for r in read_trials_csv(result.folder / "trials.csv")}
    assert rows["ppo_res"]["status"] == "done", rows
    run = result.folder / "runs" / rows["ppo_res"]["id"]
    policy, config = load_run(run)
    assert config["residual"] == {"baseline": "pd_gravity:0.3", "scale": 0.25}
    assert [c["timesteps"] for c in json.loads((run / "metrics.json").read_text())["curve"]] == [256, 512]
    expected = evaluate_blocks(policy.for_env, "armgym/Reach-v0", ENV["armgym/Reach-v0"], 4, [1_000_000])
    for k in ("success", "final_error", "rms_error", "effort"):
        assert rows["ppo_res"][k] == pytest.approx(expected[k], rel=1e-12), k


@RAY
def test_a_policy_trained_with_position_control_is_evaluated_with_it_beside_torque_baselines(
    local_ray, tmp_path
):
    """A training section that changes what an action means (gravity-compensated position
    control) travels with the run: the sweep evaluates the policy on an env with that actuation
    and the task kwargs of the sweep, and the baseline beside it on the sweep's torque env."""
    config = tmp_path / "ppo.yaml"
    section = {**TINY_PPO, "env_kwargs": {"control": "position", "gravity_compensation": True}}
    config.write_text(yaml.safe_dump({"default": {"normalize": False}, "armgym/Reach-v0@puma560": section}))
    agent = {"name": "ppo_pos", "algo": "ppo", "config": str(config)}
    sweep = parse_sweep(tiny(agents=[agent, "pd_gravity"], robots=["puma560"], seeds=[0], model_errors=[0.0]))
    result = run_sweep(sweep, tmp_path / "s", verbose=0)
    rows = {r["agent"]: r for r in read_trials_csv(result.folder / "trials.csv")}
    assert [rows[a]["status"] for a in ("ppo_pos", "pd_gravity")] == ["done", "done"], rows
    policy, _ = load_run(result.folder / "runs" / rows["ppo_pos"]["id"])
    assert policy.actuation == {"control": "position", "gravity_compensation": True, "pd_bandwidth": 10.0}
    task = {**ENV["armgym/Reach-v0"], "robot": "puma560"}
    expected = evaluate_blocks(
        policy.for_env, "armgym/Reach-v0", {**task, **policy.actuation}, 4, [1_000_000]
    )
    from armgym.agents.baselines import PDGravity

    baseline = evaluate_blocks(lambda venv: PDGravity(venv), "armgym/Reach-v0", task, 4, [1_000_000])
    for k in ("success", "final_error", "rms_error", "effort"):
        assert rows["ppo_pos"][k] == pytest.approx(expected[k], rel=1e-12), k
        assert rows["pd_gravity"][k] == pytest.approx(baseline[k], rel=1e-12), k


def _assert_nothing_listens_beyond_loopback() -> None:
    """No socket of this process or of Ray's processes (its children) listens beyond 127.0.0.1."""
    import ipaddress

    import psutil

    me = psutil.Process()
    pids = {me.pid} | {c.pid for c in me.children(recursive=True)}
    listening = [
        c for c in psutil.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN and c.pid in pids
    ]
    assert listening, "Ray listens somewhere; none found means the check looked in the wrong place"
    for c in listening:
        ip = ipaddress.ip_address(c.laddr.ip)
        ip = getattr(ip, "ipv4_mapped", None) or ip
        assert ip.is_loopback, f"{psutil.Process(c.pid).name()} listens on {c.laddr}"


@RAY
def test_a_failing_trial_is_retried_and_one_that_always_fails_is_reported(local_ray, tmp_path):
    marker = tmp_path / "marker"
    spec = tiny(
        agents=[
            {"name": "flaky", "baseline": "sweep_faults:FailOnce", "kwargs": {"marker": str(marker)}},
            {"name": "broken", "baseline": "sweep_faults:AlwaysFails"},
            "pd_gravity",
        ],
        model_errors=[0.0],
    )
    result = run_sweep(parse_sweep(spec), tmp_path / "s", verbose=0)
    status = {r["agent"]: r for r in result.rows}
    assert marker.exists()  # the first attempt of `flaky` did raise
    assert status["flaky"]["status"] == "done" and status["pd_gravity"]["status"] == "done"
    assert status["broken"]["status"] == "failed"
    assert "injected failure (every attempt)" in status["broken"]["error"]
    assert [r["agent"] for r in result.failed] == ["broken"]
    assert np.isfinite(status["flaky"]["success"])


@RAY
def test_sigint_then_resume_reruns_no_finished_trial(tmp_path):
    spec = tiny(
        agents=["pd_gravity", "osc_ct", "clik_pd"],
        model_errors=[0.0, 0.1, 0.3],
        evaluation={"seeds": [1_000_000], "episodes": 16},
        resources={"cpus_per_trial": 1, "max_concurrent": 1},
    )
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "s"
    cmd = [sys.executable, "-m", "armgym.agents.cli", "sweep", str(path), "--out", str(out)]
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "PYTHONFAULTHANDLER": "1"}
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as a terminal's Ctrl-C finds it
    )
    deadline = time.time() + 300
    while len(list(out.glob("runs/*/metrics.json"))) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    if len(list(out.glob("runs/*/metrics.json"))) < 2:
        proc.kill()
        pytest.fail(f"no trial finished in time: {proc.communicate()[1].decode()[-3000:]}")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()[-3000:]
    rows = read_trials_csv(out / "trials.csv")
    finished = {r["id"] for r in rows if r["status"] == "done"}
    assert 2 <= len(finished) < 9, "Ctrl-C came after the last trial: nothing left to resume"
    before = {p.parent.name: (p.stat().st_mtime_ns, p.read_text()) for p in out.glob("runs/*/metrics.json")}

    done = subprocess.run(cmd + ["--resume"], capture_output=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr.decode()[-3000:]
    rows = read_trials_csv(out / "trials.csv")
    assert len(rows) == 9 and all(r["status"] == "done" for r in rows)
    after = {p.parent.name: (p.stat().st_mtime_ns, p.read_text()) for p in out.glob("runs/*/metrics.json")}
    for name, value in before.items():
        assert after[name] == value, f"{name} was rerun"
    # and an existing sweep folder is never overwritten without --force
    again = subprocess.run(cmd, capture_output=True, env=env, timeout=300)
    assert again.returncode != 0 and b"--force" in again.stderr


@RAY
def test_search_samples_hyperparameters_in_their_ranges(local_ray, tmp_path):
    spec = tiny(
        agents=[{"name": "ppo", "algo": "ppo", "hyperparameters": TINY_PPO}],
        seeds=[0],
        search={
            "agent": "ppo",
            "num_samples": 3,
            "space": {"learning_rate": {"loguniform": [1e-4, 1e-3]}, "n_epochs": {"choice": [1, 2]}},
            "asha": {"grace_period": 256, "reduction_factor": 2},
        },
    )
    result = run_sweep(parse_sweep(spec), tmp_path / "s", verbose=0, report=False)
    assert len(result.rows) == 3
    assert {r["status"] for r in result.rows} <= {"done", "stopped"}  # ASHA may stop some at 256 steps
    assert any(r["status"] == "done" for r in result.rows)
    sampled = [json.loads(r["hyperparameters"]) for r in result.rows]
    for h in sampled:
        assert 1e-4 <= h["learning_rate"] <= 1e-3 and h["n_epochs"] in (1, 2)
        assert h["n_steps"] == 16  # the agent's own hyperparameters stay
    assert len({h["learning_rate"] for h in sampled}) == 3
    for r, h in zip(result.rows, sampled, strict=True):  # what was sampled is what was trained
        config = yaml.safe_load((result.folder / "runs" / r["id"] / "config.yaml").read_text())
        assert config["hyperparameters"]["learning_rate"] == h["learning_rate"]
        assert np.isfinite(r["success"])


def test_report_intervals_are_rliables_and_the_estimates_are_right(tmp_path):
    from rliable import library as rly
    from rliable import metrics
    from scipy import stats

    from armgym.agents.sweep import write_trials_csv
    from armgym.agents.sweep_report import policy_label, sweep_statistics, write_sweep_report

    spec = tiny()
    sweep = parse_sweep(spec)
    rng = np.random.default_rng(3)
    rows = []
    for t in sweep.trials():
        rows.append(
            {
                **{
                    k: t[k]
                    for k in ("id", "env", "robot", "agent", "algo", "baseline", "seed", "model_error")
                },
                "status": "done",
                "timesteps": t["timesteps"],
                "success": rng.uniform(0, 1),
                "final_error": rng.uniform(0, 0.1),
                "rms_error": rng.uniform(0, 1),
                "final_error_median": rng.uniform(0, 0.1),
                "rms_error_median": rng.uniform(0, 1),
                "effort": rng.uniform(0, 1),
                "time_to_goal": rng.uniform(0, 2),
                "never": 0.0,
                "error": "",
            }
        )
    extra = [dict(rows[0], id=f"extra{s}", seed=s, success=rng.uniform(0, 1)) for s in range(2, 7)]
    rows = rows[:2] + extra + rows[2:]  # 7 seeds of ppo
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "sweep.yaml").write_text(yaml.safe_dump({"sweep": spec, "name": "tiny", "trials": []}))
    write_trials_csv(folder / "trials.csv", rows)
    st = sweep_statistics(folder)
    ppo = st.group("armgym/Reach-v0", "default", "ppo")
    success = np.array([r["success"] for r in rows if r["agent"] == "ppo"])
    assert ppo.n == 7
    np.random.seed(0)  # noqa: NPY002 - rliable resamples with numpy's global generator
    point, interval = rly.get_interval_estimates(
        {"x": success.reshape(-1, 1)},
        lambda s: np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)]),
        reps=500,
        random_state=np.random.RandomState(0),
    )
    assert (ppo.iqm["success"].low, ppo.iqm["success"].high) == tuple(interval["x"][:, 0])
    assert (ppo.mean["success"].low, ppo.mean["success"].high) == tuple(interval["x"][:, 1])
    # independent of rliable: the IQM is the 25 %-trimmed mean, the mean is the mean
    assert ppo.iqm["success"].value == pytest.approx(stats.trim_mean(success, 0.25))
    assert ppo.mean["success"].value == pytest.approx(success.mean())
    assert ppo.iqm["success"].low <= ppo.iqm["success"].value <= ppo.iqm["success"].high
    # P(ppo > baseline): the fraction of (run, run) pairs it wins, by counting
    for imp in st.improvements:
        base = [r["success"] for r in st.rows if r["baseline"] and policy_label(r) == imp.baseline]
        wins = np.mean([(x > y) + 0.5 * (x == y) for x in success for y in base])
        assert imp.probability.value == pytest.approx(wins)
    assert {i.baseline for i in st.improvements} == {"pd_gravity", "pd_gravity (model +30%)"}
    path, _ = write_sweep_report(folder)
    assert (folder / "profile_Reach-v0.png").exists()
    assert str(ppo.iqm["success"]) in path.read_text()


def test_a_contact_sweep_reports_the_force_error_and_ranks_by_its_median(tmp_path):
    from armgym.agents.sweep import write_trials_csv
    from armgym.agents.sweep_report import sweep_statistics, write_sweep_report

    spec = tiny(
        envs={"armgym/Contact-v0": {}, "armgym/Reach-v0": {}},
        agents=[{"name": "ppo", "algo": "ppo", "hyperparameters": TINY_PPO}, "pd_gravity"],
    )
    sweep = parse_sweep(spec)
    assert sweep.metric_of("armgym/Contact-v0") == "force_error_median"
    rows = []
    for t in sweep.trials():
        contact = t["env"] == "armgym/Contact-v0"
        # the learned agent's median force error below every baseline run's: P(learned > baseline) = 1
        force = (1.0 + t["model_error"] if t["baseline"] else 0.5 + 0.1 * t["seed"]) if contact else math.nan
        rows.append(
            {
                **{
                    k: t[k]
                    for k in ("id", "env", "robot", "agent", "algo", "baseline", "seed", "model_error")
                },
                "status": "done",
                "timesteps": t["timesteps"],
                **dict.fromkeys(("success", "final_error", "rms_error", "final_error_median"), 0.5),
                "rms_error_median": 0.5,
                "force_error": 2 * force,
                "force_error_median": force,
                "effort": 0.1,
                "time_to_goal": 1.0,
                "never": 0.0,
                "error": "",
            }
        )
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "sweep.yaml").write_text(yaml.safe_dump({"sweep": spec, "name": "tiny", "trials": []}))
    write_trials_csv(folder / "trials.csv", rows)
    assert read_trials_csv(folder / "trials.csv")[0]["force_error_median"] == rows[0]["force_error_median"]
    st = sweep_statistics(folder)
    ppo = st.group("armgym/Contact-v0", "default", "ppo")
    assert ppo.iqm["force_error_median"].value == pytest.approx(0.55)  # seeds 0, 1: 0.5, 0.6
    contact = [i for i in st.improvements if i.env == "armgym/Contact-v0"]
    assert {i.metric for i in contact} == {"force_error_median"} and len(contact) == 2
    assert all(i.probability.value == 1.0 for i in contact)  # lower is better
    text = write_sweep_report(folder)[0].read_text()
    contact_part, reach_part = text.split("## armgym/Reach-v0")
    assert "force_error_median IQM" in contact_part and "force_error" not in reach_part


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"budgte": {}}, "budgte"),
        ({"budget": {"timestep": 5}}, "budget.timestep"),
        ({"budget": {"timesteps": -5}}, "budget.timesteps"),
        # a robot budget for a robot the sweep does not run, and one robot of two left without one
        ({"budget": {"timesteps": {"armgym/Reach-v0@panda": 5}}}, "budget.timesteps"),
        (
            {
                "robots": ["two_link_planar", "puma560"],
                "budget": {"timesteps": {"armgym/Reach-v0@puma560": 5}},
            },
            "budget.timesteps",
        ),
        ({"agents": ["ppo", "no_such_controller"]}, "agents[1].baseline"),
        ({"agents": ["ppo", "force_ct"]}, "agents[1].baseline"),  # a Contact law on Reach
        ({"agents": [{"algo": "ppo", "residual": "osc_ct:much"}]}, "agents[0].residual"),
        (
            {"agents": [{"algo": "ppo", "residual": "osc_ct", "residual_scale": 0}]},
            "agents[0].residual_scale",
        ),
        ({"agents": [{"baseline": "osc_ct", "residual": "clik_ct"}]}, "agents[0].residual"),
        (
            {"agents": [{"algo": "ppo", "hyperparameters": {"learning_rat": 1e-3}}]},
            "agents[0].hyperparameters",
        ),
        ({"seeds": ["zero"]}, "seeds[0]"),
        ({"seeds": [0, 0]}, "seeds"),
        ({"evaluation": {"episodes": 0}}, "evaluation.episodes"),
        ({"evaluation": {"seeds": [5]}}, "evaluation.seeds"),
        ({"evaluation": {"metric": "happiness"}}, "evaluation.metric"),
        ({"envs": {"CartPole-v1": {}}}, "envs.CartPole-v1"),
        ({"resources": {"cpus_per_trial": 0}}, "resources.cpus_per_trial"),
        ({**ONE, "search": {"agent": "ppo", "space": {"lr": {"uniform": [0, 1]}}}}, "search.space.lr"),
        (
            {**ONE, "search": {"agent": "ppo", "space": {"gamma": {"uniform": [1, 0]}}}},
            "search.space.gamma.uniform",
        ),
        ({"search": {"agent": "ppo", "space": {"gamma": {"uniform": [0.9, 1]}}}}, "search"),  # 2 agents
        (
            {
                **ONE,
                "budget": {"timesteps": 512},
                "search": {"agent": "ppo", "space": {"gamma": {"uniform": [0.9, 1]}}},
            },
            "budget.eval_every",
        ),
        (
            {
                **ONE,
                "search": {
                    "agent": "ppo",
                    "space": {"gamma": {"uniform": [0.9, 1]}},
                    "asha": {"grace_period": 10**6},
                },
            },
            "search.asha.grace_period",
        ),
        (
            {"agents": [{"algo": "ppo", "hyperparameters": {"env_kwargs": {}}}]},
            "agents[0].hyperparameters.env_kwargs",
        ),
    ],
)
def test_a_bad_sweep_file_names_the_key(change, key, tmp_path):
    spec = tiny(**change)
    with pytest.raises(SweepError, match=rf"bad\.yaml: {__import__('re').escape(key)}"):
        path = tmp_path / "bad.yaml"
        path.write_text(yaml.safe_dump(spec))
        load_sweep(str(path))


def test_a_robot_budget_overrides_the_envs_for_that_robots_training_trials_only():
    spec = tiny(
        robots=["two_link_planar", "puma560"],
        budget={"timesteps": {"armgym/Reach-v0": 512, "armgym/Reach-v0@puma560": 1024}},
    )
    trials = parse_sweep(spec).trials()
    budgets = {(t["robot"], t["agent"], t["seed"], t["model_error"]): t["timesteps"] for t in trials}
    assert len(budgets) == len(trials) == 2 * (2 + 2)
    for (robot, agent, _, _), steps in budgets.items():
        assert steps == (0 if agent == "pd_gravity" else 1024 if robot == "puma560" else 512)
    # the ids of the trials without a robot budget are those of the env budget alone
    plain = parse_sweep(tiny(robots=["two_link_planar", "puma560"])).trials()
    assert {t["id"] for t in plain if t["robot"] == "two_link_planar"} == {
        t["id"] for t in trials if t["robot"] == "two_link_planar"
    }


def test_the_cli_reports_a_bad_sweep_file_by_key_without_a_traceback(tmp_path, capsys):
    from armgym.agents.cli import main

    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(tiny(budget={"timestep": 5})))
    assert main(["sweep", str(path), "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml: budget.timestep: unknown key" in err and "Traceback" not in err
    assert main(["sweep", "no_such_sweep"]) == 2
    from armgym.configs import names

    shipped = sorted(p.stem for p in (Path(__file__).parents[2] / "configs" / "sweeps").glob("*.yaml"))
    assert list(names("sweeps")) == shipped and "benchmark" in shipped
    assert f"unknown sweep 'no_such_sweep'; library sweeps: {', '.join(shipped)}" in capsys.readouterr().err


def test_shipped_sweeps_are_valid_and_benchmark_has_five_seeds():
    sweep = load_sweep("benchmark")
    assert len(sweep.seeds) >= 5
    assert {a.name for a in sweep.agents} >= {"ppo", "osc_ct", "clik_ct", "pd_gravity"}
    assert len({t["id"] for t in sweep.trials()}) == len(sweep.trials())
    load_sweep("smoke")
    residual = load_sweep("residual")
    assert len(residual.seeds) >= 5 and residual.agents[0].residual == "clik_pd:0.3"
    track = load_sweep("track")
    assert len(track.seeds) >= 5 and track.metric_of("armgym/Track-v0") == "rms_error_median"
    residual_track = load_sweep("residual_track")
    assert len(residual_track.seeds) >= 5 and residual_track.agents[0].residual == "clik_ct:0.3"
    # its scale is the training config's Track+residual section's, not set in the sweep file
    assert residual_track.agents[0].residual_scale is None
    arms = load_sweep("arms")
    assert len(arms.seeds) >= 5 and set(arms.robots) == {"puma560", "panda"}
    contact = load_sweep("residual_contact")
    assert len(contact.seeds) >= 5 and contact.agents[0].residual == "force_ct:0.3"
    assert contact.metric_of("armgym/Contact-v0") == "force_error_median"


def test_resume_refuses_another_sweep_file_and_resource_overrides(tmp_path):
    folder = tmp_path / "s"
    (folder / "tune").mkdir(parents=True)
    (folder / "sweep.yaml").write_text(yaml.safe_dump({"sweep": tiny(), "name": "tiny", "trials": []}))
    with pytest.raises(SweepError, match="trials differ"):
        run_sweep(parse_sweep(tiny()), folder, resume=True)
    with pytest.raises(SweepError, match="--resume continues with the sweep's own resources"):
        run_sweep(parse_sweep(tiny()), folder, resume=True, max_concurrent=2)
    with pytest.raises(FileNotFoundError, match="holds no sweep"):
        run_sweep(parse_sweep(tiny()), tmp_path / "nothing", resume=True)
