"""A sweep on a two-node Ray cluster (``ray.cluster_utils.Cluster``, both nodes on 127.0.0.1)
whose worker node is removed mid-sweep: every trial still completes, from its checkpoint."""

from __future__ import annotations

import csv
import json
import os
import threading
import time

import pytest

os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
ray = pytest.importorskip("ray")
#: one xdist worker runs every Ray test, one after another (`make test` runs two workers)
pytestmark = pytest.mark.xdist_group("ray")
from ray.cluster_utils import Cluster  # noqa: E402

from armgym.agents.sweep import read_trials_csv, run_sweep  # noqa: E402
from armgym.agents.sweep_config import parse_sweep  # noqa: E402


def test_a_lost_worker_node_loses_no_trial(tmp_path):
    if ray.is_initialized():
        ray.shutdown()
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "node_ip_address": "127.0.0.1"})
    worker = cluster.add_node(num_cpus=1, node_ip_address="127.0.0.1")
    cluster.wait_for_nodes()
    spec = {
        "envs": {"armgym/Reach-v0": {"max_episode_steps": 20}},
        "agents": [
            {"name": "ppo", "algo": "ppo", "hyperparameters": {"n_envs": 8, "n_steps": 16, "batch_size": 64}},
        ],
        "seeds": [0, 1, 2, 3],
        "budget": {"timesteps": 4608, "eval_every": 512},  # checkpoint_000001 at 22 % of a trial
        "evaluation": {"seeds": [1_000_000], "episodes": 4},
        "resources": {"cpus_per_trial": 1},
        "retries": {"max_failures": 3},
    }
    out = tmp_path / "s"
    removed = threading.Event()
    checkpointed: set[str] = set()  # the trials whose first checkpoint Tune held when the node went

    def registered() -> set[str]:
        # a trial's checkpoint_000001 on disk means Tune registered checkpoint_000000: a function
        # trial reports synchronously, so it goes on past a report only once the driver has
        # processed that report's save. A checkpoint folder alone may not yet be registered, and a
        # trial restarted then starts from nothing (that raced once in CI).
        return {p.parent.name for p in out.glob("tune/*/checkpoint_[0-9]*") if int(p.name.split("_")[1]) >= 1}

    def remove_worker_when_a_checkpoint_exists():
        deadline = time.time() + 600
        # two trials are running with a registered checkpoint each (a trial writes metrics.json
        # when it ends): with one CPU a node, one of them runs on the worker and resumes from its
        # checkpoint. (Waiting for checkpoints alone once removed an idle worker, the trials done;
        # waiting for any two checkpoints raced a trial just started there; waiting for two trial
        # folders without metrics.json counted pending trials, whose folders Tune may make at the
        # start, and the last two trials then did not overlap past their first checkpoints.)
        while time.time() < deadline:
            running = {t for t in registered() if not (out / "runs" / t / "metrics.json").exists()}
            if len(running) == 2:
                break
            time.sleep(0.05)
        checkpointed.update(registered())
        cluster.remove_node(worker)  # the trial running there dies with it
        removed.set()

    try:
        ray.init(address=cluster.address)
        addresses = {n["NodeManagerAddress"] for n in ray.nodes()}
        assert addresses == {"127.0.0.1"} and len(ray.nodes()) == 2
        killer = threading.Thread(target=remove_worker_when_a_checkpoint_exists, daemon=True)
        killer.start()
        run_sweep(parse_sweep(spec), out, address=cluster.address, verbose=0, report=False)
        killer.join(timeout=60)
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert removed.is_set(), "the worker node was never removed: the test tested nothing"
    rows = read_trials_csv(out / "trials.csv")
    assert len(rows) == 4 and [r["status"] for r in rows] == ["done"] * 4, rows
    assert sorted(r["seed"] for r in rows) == [0, 1, 2, 3]
    keys = {frozenset(k for k, v in r.items() if v not in ("", None)) for r in rows}
    assert len(keys) == 1  # every trial reports the same metrics
    lost = [p for p in out.glob("tune/*/error.txt") if "died" in p.read_text()]
    assert lost, "no trial ran on the removed node: the test tested nothing"
    for r in rows:
        curve = json.loads((out / "runs" / r["id"] / "metrics.json").read_text())["curve"]
        assert [c["timesteps"] for c in curve] == list(range(512, 4608 + 1, 512))
    resumed = [e for e in lost if e.parent.name in checkpointed]
    assert resumed, (lost, checkpointed)
    # the rerun continued from its checkpoint: its first PPO iteration ends past 128 steps
    for error in resumed:
        with open(out / "runs" / error.parent.name / "progress.csv") as fh:
            first = next(csv.DictReader(fh))
        assert int(first["time/total_timesteps"]) > 8 * 16, first
