"""``armgym sweep``: a sweep file's grid as Ray Tune trials, on this machine or on a Ray cluster.

Each trial is the ordinary :func:`armgym.agents.training.train` (a training agent) or no
training at all (an analytic baseline), then the same held-out evaluation episodes for every
policy (:func:`armgym.agents.evaluation.evaluate_blocks`). A training trial reports its
held-out metrics to Tune every ``budget.eval_every`` env steps with a checkpoint (model and
normalisation statistics); a trial that fails (an exception, a lost node) is rerun from its last
checkpoint up to ``retries.max_failures`` times, then recorded as failed while the others go on.

The sweep folder (``--out``, default ``runs/sweeps/<name>``)::

    sweep.yaml            the sweep file as read, and the list of trials
    tune/                 Ray Tune's experiment (state for --resume, checkpoints, Tune's logs)
    runs/<trial id>/      the trial's ordinary run folder (model.zip, config.yaml, progress.csv,
                          TensorBoard events) and metrics.json (final metrics, learning curve)
    trials.csv            one row per trial: status, metrics
    report.md, *.png      armgym sweep-report (rliable statistics)

Local by default: Ray starts inside this process on 127.0.0.1 (dashboard off, nothing listening
beyond loopback). ``address`` joins a running cluster (``auto``, ``HOST:PORT`` or
``ray://HOST:10001``); the sweep folder must then be a path that every node sees. A Ray cluster
executes whatever its clients send: run one on a trusted network only.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from armgym.agents.sweep_config import Sweep, SweepError, load_sweep, parse_sweep

#: columns of trials.csv before the metrics
TRIAL_COLUMNS = (
    "id",
    "status",
    "env",
    "robot",
    "agent",
    "algo",
    "baseline",
    "seed",
    "model_error",
    "timesteps",
)
RESULT_METRICS = (
    "success",
    "final_error",
    "rms_error",
    "final_error_median",
    "rms_error_median",
    "force_error",  # Contact only: RMS normal-force error [N]
    "force_error_median",
    "effort",
    "time_to_goal",
    "never",
)


@dataclass(frozen=True)
class SweepResult:
    """What a sweep leaves: its folder, one row per trial (``trials.csv``), and whether it was
    interrupted before every trial ended."""

    folder: Path
    rows: list[dict[str, Any]]
    interrupted: bool

    @property
    def failed(self) -> list[dict[str, Any]]:
        """Trials that raised past their retries (not those a search's ASHA stopped early)."""
        return [r for r in self.rows if r["status"] == "failed"]


# -- Ray ------------------------------------------------------------------------------------------


def init_ray(address: str | None = None, num_cpus: int | None = None) -> None:
    """Start Ray on this machine (``address=None``: 127.0.0.1 only, no dashboard) or join the
    cluster at ``address``. A Ray already initialised in this process is used as it is."""
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # loopback on Linux too
    import ray

    if ray.is_initialized():
        return
    common = {"log_to_driver": False, "logging_level": "WARNING", "configure_logging": True}
    if address is None:
        ray.init(include_dashboard=False, _node_ip_address="127.0.0.1", num_cpus=num_cpus, **common)
    else:
        ray.init(address=address, **common)


# -- the trial (runs in a Ray worker) ---------------------------------------------------------------


def run_trial(config: dict[str, Any]) -> None:
    """Tune's function trainable: one trial of the grid (``config["trial"]``), reporting held-out
    metrics as it learns and writing ``metrics.json`` into its run folder at the end."""
    from ray import tune

    trial, settings = config["trial"], config["settings"]
    _worker_threads(settings["cpus_per_trial"])
    import armgym.envs  # noqa: F401 - Gymnasium registrations do not travel to workers
    from armgym.agents.evaluation import evaluate_blocks

    run = Path(config["runs"]) / Path(tune.get_context().get_trial_dir()).name
    finished = json.loads((run / "metrics.json").read_text()) if (run / "metrics.json").exists() else None
    if finished is not None and finished["trial"] == trial:
        # ended before an interruption that Tune had not recorded yet: report it, do not rerun it
        tune.report({**finished["final"], "timesteps": trial["timesteps"], "done": True})
        return
    env_kwargs = dict(trial["env_kwargs"])
    if trial["robot"]:
        env_kwargs["robot"] = trial["robot"]

    def held_out(factory, actuation: dict[str, Any] | None = None) -> dict[str, float]:
        # a trained policy is evaluated with the actuation it learned with (its config's control
        # mode, the sweep's where the sweep sets one); the task's kwargs are the sweep's
        kwargs = {**env_kwargs, **(actuation or {})}
        return evaluate_blocks(
            factory, trial["env"], kwargs, settings["eval_episodes"], settings["eval_seeds"]
        )

    if trial["baseline"]:
        run.mkdir(parents=True, exist_ok=True)
        final = held_out(baseline_factory(trial))
        _write_json(run / "metrics.json", {"trial": trial, "final": final, "curve": []})
        tune.report({**final, "timesteps": 0, "done": True})
        return

    from armgym.agents.training import TrainArgs, TrainedPolicy, load_run, train, trained_actuation

    hyper = {**trial["hyperparameters"], **config.get("hyperparameters", {})}
    checkpoint = tune.get_checkpoint()
    with checkpoint.as_directory() if checkpoint else contextlib.nullcontext() as resume:
        history = json.loads((Path(resume) / "history.json").read_text()) if resume else []

        def policy_class(model, normalizer):
            # the control mode and the residual (its scale resolved) the run trains with, from the
            # config it wrote before learning
            trained = yaml.safe_load((run / "config.yaml").read_text())
            return TrainedPolicy(model, normalizer, trained.get("residual"), **trained_actuation(trained))

        reporter = _reporter(held_out, policy_class, settings["eval_every"], history, trial["timesteps"])
        train(
            TrainArgs(
                algo=trial["algo"],
                env=trial["env"],
                robot=trial["robot"],
                config=trial["config"],
                timesteps=trial["timesteps"],
                seed=trial["seed"],
                out=str(run),
                force=True,  # a rerun after a failure starts the folder anew (from the checkpoint)
                eval_freq=0,  # the held-out evaluation below replaces SB3's
                env_kwargs=trial["env_kwargs"],
                progress_bar=False,
                hyperparameters=hyper,
                resume=resume,
                residual=trial.get("residual"),
                residual_scale=trial.get("residual_scale"),
            ),
            callbacks=[reporter],
        )
    policy, _ = load_run(run)
    final = held_out(policy.for_env, policy.actuation)
    curve = [*reporter.history, {"timesteps": trial["timesteps"], **final}]
    _write_json(run / "metrics.json", {"trial": trial, "final": final, "curve": curve})
    tune.report({**final, "timesteps": trial["timesteps"], "done": True})


def baseline_factory(trial: dict[str, Any]):
    """``venv -> policy`` for a baseline trial: a BASELINES name or ``module:attribute``."""
    from armgym.agents.baselines import baseline_class

    cls = baseline_class(trial["baseline"])
    return lambda venv: cls(venv, model_error=trial["model_error"], **trial["kwargs"])


def _reporter(held_out, policy_class, every: int, history: list[dict], total: int):
    """The SB3 callback that evaluates on the held-out episodes every ``every`` env steps and
    reports to Tune with a checkpoint (model, normalisation statistics, the replay buffer of an
    off-policy algorithm, the curve so far)."""
    from ray import tune
    from stable_baselines3.common.callbacks import BaseCallback

    from armgym.agents.training import save_run

    class TuneReporter(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.history = list(history)
            self.next = math.inf

        def _on_training_start(self) -> None:
            if every > 0:
                self.next = (self.num_timesteps // every + 1) * every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next and self.num_timesteps < total:
                self.next += every
                normalizer = self.model.get_vec_normalize_env()
                policy = policy_class(self.model, normalizer)
                metrics = {"timesteps": int(self.num_timesteps), **held_out(policy.for_env, policy.actuation)}
                self.history.append(metrics)
                with tempfile.TemporaryDirectory(prefix="armgym-ckpt-") as tmp:
                    save_run(self.model, normalizer, Path(tmp))
                    if getattr(self.model, "replay_buffer", None) is not None:  # SAC, TD3
                        self.model.save_replay_buffer(Path(tmp) / "replay_buffer.pkl")
                    (Path(tmp) / "history.json").write_text(json.dumps(self.history))
                    tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(tmp))
            return True

    return TuneReporter()


def _worker_threads(cpus: float) -> None:
    """numba and torch threads of a worker from the trial's CPUs."""
    n = max(1, int(cpus))
    os.environ["OMP_NUM_THREADS"] = str(n)
    import numba
    import torch

    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    torch.set_num_threads(n)


def _write_json(path: Path, data: Any) -> None:
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float))
    os.replace(tmp, path)


# -- the driver -----------------------------------------------------------------------------------


def run_sweep(
    sweep: Sweep | str | Path,
    out: str | Path | None = None,
    address: str | None = None,
    resume: bool = False,
    max_concurrent: int | None = None,
    cpus_per_trial: float | None = None,
    force: bool = False,
    report: bool = True,
    verbose: int = 1,
) -> SweepResult:
    """Run (or, with ``resume``, continue) a sweep; returns its folder and one row per trial.

    ``max_concurrent`` and ``cpus_per_trial`` override the sweep file's ``resources``. An
    existing folder is never overwritten without ``force``; ``resume`` continues the sweep in
    ``out`` and reruns no finished trial. ``report`` writes ``report.md`` at the end."""
    from ray import tune

    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    if resume and (cpus_per_trial is not None or max_concurrent is not None):
        raise SweepError(
            "--resume continues with the sweep's own resources; drop --max-concurrent/--cpus-per-trial"
        )
    if cpus_per_trial is not None or max_concurrent is not None:
        resources = {
            **sweep.source.get("resources", {}),
            **({"cpus_per_trial": cpus_per_trial} if cpus_per_trial is not None else {}),
            **({"max_concurrent": max_concurrent} if max_concurrent is not None else {}),
        }
        sweep = parse_sweep({**sweep.source, "resources": resources}, "command line", sweep.name)
    folder = Path(out or Path("runs") / "sweeps" / sweep.name).resolve()
    trials = sweep.trials()
    if resume:
        _check_resumable(folder, sweep, trials)
    else:
        if folder.exists() and any(folder.iterdir()):
            if not force:
                raise FileExistsError(
                    f"sweep folder {folder} exists; pass --force to overwrite it or --resume"
                )
            shutil.rmtree(folder)
        folder.mkdir(parents=True, exist_ok=True)
        record = {"sweep": sweep.source, "name": sweep.name, "trials": trials}
        (folder / "sweep.yaml").write_text(yaml.safe_dump(record, sort_keys=False))

    init_ray(address)
    trainable = tune.with_resources(run_trial, {"cpu": sweep.cpus_per_trial})
    if resume:
        tuner = tune.Tuner.restore(str(folder / "tune"), trainable, resume_errored=True)
    else:
        tuner = _tuner(sweep, trials, folder, trainable, verbose)
    grid = tuner.fit()
    rows = collect_rows(folder, trials, grid)
    write_trials_csv(folder / "trials.csv", rows)
    interrupted = any(r["status"] == "not run" for r in rows)
    if report and not interrupted:
        from armgym.agents.sweep_report import write_sweep_report

        write_sweep_report(folder)
    return SweepResult(folder, rows, interrupted)


def _tuner(sweep: Sweep, trials: list[dict], folder: Path, trainable, verbose: int):
    """The Tuner of a grid (or of a search). Actors are reused: a worker process that ended a
    trial runs the next one with its imports and compiled kernels loaded (8.3 -> 3.5 s of engine
    overhead per trial here, see benchmarks/sweep_overhead.py); each trial sets its threads and
    seeds afresh."""
    from ray import tune

    run_config = tune.RunConfig(
        name="tune",
        storage_path=str(folder),
        failure_config=tune.FailureConfig(max_failures=sweep.max_failures),
        checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
        verbose=verbose,
    )
    base = {"settings": sweep.settings(), "runs": str(folder / "runs")}
    if sweep.search is None:
        by_id = {t["id"]: t for t in trials}
        return tune.Tuner(
            trainable,
            param_space={**base, "trial": tune.grid_search(trials)},
            tune_config=tune.TuneConfig(
                max_concurrent_trials=sweep.max_concurrent,
                trial_dirname_creator=lambda t: by_id[t.config["trial"]["id"]]["id"],
                reuse_actors=True,
            ),
            run_config=run_config,
        )
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search.optuna import OptunaSearch

    s = sweep.search
    (trial,) = [t for t in trials if t["agent"] == s.agent and t["seed"] == sweep.seeds[0]]
    env_id = trial["env"]
    metric = sweep.metric_of(env_id)
    from armgym.agents.evaluation import METRIC_GOALS

    mode = METRIC_GOALS[metric]
    space = {
        k: getattr(tune, kind)(*v) if kind != "choice" else tune.choice(v)
        for k, spec in s.space.items()
        for kind, v in spec.items()
    }
    return tune.Tuner(
        trainable,
        param_space={**base, "trial": trial, "hyperparameters": space},
        tune_config=tune.TuneConfig(
            metric=metric,
            mode=mode,
            search_alg=OptunaSearch(seed=sweep.report_seed),
            scheduler=ASHAScheduler(
                time_attr="timesteps",
                max_t=trial["timesteps"],
                grace_period=s.grace_period,
                reduction_factor=s.reduction_factor,
            ),
            num_samples=s.num_samples,
            max_concurrent_trials=sweep.max_concurrent,
            trial_dirname_creator=lambda t: f"{trial['id']}__{t.trial_id}",
            reuse_actors=True,
        ),
        run_config=run_config,
    )


def _check_resumable(folder: Path, sweep: Sweep, trials: list[dict]) -> None:
    record_path = folder / "sweep.yaml"
    if not (folder / "tune").exists() or not record_path.exists():
        raise FileNotFoundError(f"--resume: {folder} holds no sweep to continue (no tune/ or sweep.yaml)")
    record = yaml.safe_load(record_path.read_text())
    if [t["id"] for t in record["trials"]] != [t["id"] for t in trials]:
        raise SweepError(
            f"--resume: the sweep file's trials differ from those of {folder}; start a new folder"
        )


def collect_rows(folder: Path, trials: list[dict], grid) -> list[dict[str, Any]]:
    """One row per trial from the run folders' ``metrics.json`` and Tune's results. Status:
    ``done``; ``failed`` (with the error, after its retries); ``stopped`` (ended early by the
    search's ASHA scheduler, with its last held-out metrics); ``not run`` (an interrupted sweep)."""
    results = {Path(r.path).name: r for r in grid if r.path}
    rows = []
    for t in trials:
        names = sorted(n for n in results if n == t["id"] or n.startswith(t["id"] + "__")) or [t["id"]]
        for name in names:
            row = {k: t.get(k) for k in TRIAL_COLUMNS if k in t}
            row.update(id=name, error="", hyperparameters=json.dumps(t["hyperparameters"]))
            result = results.get(name)
            if result is not None and result.config:
                hyper = {**t["hyperparameters"], **result.config.get("hyperparameters", {})}
                row["hyperparameters"] = json.dumps(hyper)
            metrics_file = folder / "runs" / name / "metrics.json"
            if metrics_file.exists():
                final = json.loads(metrics_file.read_text())["final"]
                row.update(status="done", **{k: final.get(k) for k in RESULT_METRICS})
            elif result is not None and result.error is not None:
                cause = getattr(result.error, "cause", None) or result.error  # a RayTaskError's own
                row.update(status="failed", error=f"{type(cause).__name__}: {cause}"[:500])
            elif (
                result is not None
                and result.metrics
                and "timesteps" in result.metrics
                and "hyperparameters" in (result.config or {})
            ):
                row.update(status="stopped", **{k: result.metrics.get(k) for k in RESULT_METRICS})
            else:
                row["status"] = "not run"
            rows.append(row)
    return rows


def write_trials_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    columns = [*TRIAL_COLUMNS, *RESULT_METRICS, "hyperparameters", "error"]
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def read_trials_csv(path: Path) -> list[dict[str, Any]]:
    """trials.csv with numbers as floats (empty cells as NaN) and seeds as ints."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in (*RESULT_METRICS, "model_error", "timesteps"):
            r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
        r["seed"] = int(r["seed"]) if r.get("seed") not in (None, "") else None
    return rows
