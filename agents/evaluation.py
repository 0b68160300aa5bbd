"""Evaluation of any policy with SB3's ``predict`` signature on seeded episodes, and the benchmark
table that puts baselines and trained agents side by side.

Per episode: ``success`` (the env's ``is_success`` at the last step), ``final_error`` [m] (goal
distance or tracking error at the last step), ``rms_error`` [m] over the episode, ``effort`` (mean
|a|^2 of the applied, saturated action), ``time_to_goal`` [s] (first success; episodes that never
succeed are left out of its mean and counted in ``never``); on Contact also ``force_error`` [N],
the RMS of f_n - f_d over the episode (``final_error`` and ``rms_error`` are then the tracking
error along the surface).

Over a block of held-out episodes (:func:`evaluate_blocks`) every metric is the mean over the
episodes, and the two errors are also given as the median over the episodes,
``final_error_median`` and ``rms_error_median``. The median is Track's headline: some of
Track's random paths leave the arm's reach for part of the way, and on those every policy's error
is at least the distance by which the reference is out of reach. Two-link arm, the benchmark's 64
episodes: 14 such paths, out of reach by 0.009 to 0.27 m (RMS over the episode), which makes
0.0188 m of computed torque's 0.0233 m mean.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import armgym.envs  # noqa: F401

PolicyFactory = Callable[[Any], Any]  # venv -> object with predict(obs, state, episode_start, deterministic)
METRICS = ("success", "final_error", "rms_error", "effort", "time_to_goal")
#: the errors also summarised by their median over the episodes (``final_error_median``, ...);
#: ``force_error`` on Contact only
MEDIAN_METRICS = ("final_error", "rms_error", "force_error")
#: whether a larger ("max") or a smaller ("min") value of each metric is better
METRIC_GOALS = {
    "success": "max",
    "final_error": "min",
    "rms_error": "min",
    "final_error_median": "min",
    "rms_error_median": "min",
    "force_error": "min",
    "force_error_median": "min",
    "effort": "min",
    "time_to_goal": "min",
}


def evaluate(
    factory: PolicyFactory,
    env_id: str,
    env_kwargs: dict[str, Any] | None = None,
    episodes: int = 16,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    """Run ``episodes`` episodes (one per env of a native vector env, seeds seed..seed+episodes-1)
    and return per-episode metrics, arrays (episodes,)."""
    venv = gym.make_vec(
        env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **(env_kwargs or {})
    )
    policy = factory(venv)
    obs, _ = venv.reset(seed=seed)
    dt = venv.unwrapped.dt
    state, start = None, np.ones(episodes, dtype=bool)
    active = np.ones(episodes, dtype=bool)
    sq_err = np.zeros(episodes)
    effort = np.zeros(episodes)
    steps = np.zeros(episodes, dtype=np.int64)
    first_success = np.full(episodes, -1)
    out = {k: np.zeros(episodes) for k in METRICS}
    sq_force = np.zeros(episodes)  # Contact: (f_n - f_d)^2 summed
    desired = getattr(venv.unwrapped.task, "desired_force", None)
    while active.any():
        action, state = policy.predict(obs, state, start, deterministic=True)
        obs, _, te, tr, info = venv.step(action)
        done = te | tr
        err = np.asarray(info.get("distance", info.get("tracking_error")), float)
        a = np.clip(np.asarray(action, float), -1, 1)
        sq_err[active] += err[active] ** 2
        if "normal_force" in info:
            sq_force[active] += (np.asarray(info["normal_force"], float)[active] - desired) ** 2
        effort[active] += np.sum(a[active] ** 2, axis=-1)
        steps[active] += 1
        newly = active & info["is_success"] & (first_success < 0)
        first_success[newly] = steps[newly]
        ending = active & done
        out["success"][ending] = info["is_success"][ending]
        out["final_error"][ending] = err[ending]
        active &= ~done
        start = done
    out["rms_error"] = np.sqrt(sq_err / steps)
    out["effort"] = effort / steps
    out["time_to_goal"] = np.where(first_success > 0, first_success * dt, np.nan)
    if desired is not None:
        out["force_error"] = np.sqrt(sq_force / steps)
    venv.close()
    return out


def evaluate_episodes(
    factory: PolicyFactory,
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    episodes: int,
    seeds: Sequence[int],
) -> dict[str, np.ndarray]:
    """Per-episode metrics of ``len(seeds)`` blocks of ``episodes`` seeded episodes (block s:
    seeds s .. s+episodes-1), concatenated: arrays (len(seeds) * episodes,)."""
    per = [evaluate(factory, env_id, env_kwargs, episodes, s) for s in seeds]
    return {k: np.concatenate([r[k] for r in per]) for k in per[0]}


def evaluate_blocks(
    factory: PolicyFactory,
    env_id: str,
    env_kwargs: dict[str, Any] | None,
    episodes: int,
    seeds: Sequence[int],
) -> dict[str, float]:
    """Mean of each metric over ``len(seeds)`` blocks of ``episodes`` seeded episodes (block s:
    seeds s .. s+episodes-1); ``time_to_goal`` over the episodes that reach the goal (NaN if
    none), ``never`` the fraction that never does; ``final_error_median`` and
    ``rms_error_median`` the medians of those errors over all the episodes; on Contact also
    ``force_error`` and ``force_error_median``, the RMS normal-force error [N]."""
    per_episode = evaluate_episodes(factory, env_id, env_kwargs, episodes, seeds)
    out = {k: per_episode[k] for k in (*METRICS, "force_error") if k in per_episode}
    reached = np.isfinite(out["time_to_goal"])
    summary = {k: float(np.mean(v)) for k, v in out.items() if k != "time_to_goal"}
    summary["time_to_goal"] = float(np.mean(out["time_to_goal"][reached])) if reached.any() else float("nan")
    summary["never"] = float(np.mean(~reached))
    for k in MEDIAN_METRICS:
        if k in out:
            summary[f"{k}_median"] = float(np.median(out[k]))
    return summary


@dataclass(frozen=True)
class BenchmarkRow:
    env: str
    policy: str
    values: dict[str, tuple[float, float]]  # metric -> (mean over seeds, std over seeds)
    never: int  # episodes that never reached success (all seeds)


def benchmark(
    policies: dict[str, PolicyFactory],
    envs: dict[str, dict[str, Any]],
    seeds: Sequence[int] = (0, 1, 2),
    episodes: int = 16,
    actuations: dict[str, dict[str, Any]] | None = None,
) -> list[BenchmarkRow]:
    """Every policy on the same seeded episodes of every env: mean and spread across seeds of the
    per-seed means (and of the per-seed medians over the episodes, ``final_error_median`` and
    ``rms_error_median``). ``actuations``: env kwargs of a policy's own (a trained policy's
    :attr:`~armgym.agents.training.TrainedPolicy.actuation`), under the env's kwargs."""
    rows = []
    for env_id, env_kwargs in envs.items():
        for name, factory in policies.items():
            kwargs = policy_env_kwargs(env_kwargs, actuations, name)
            per_seed = [evaluate(factory, env_id, kwargs, episodes, 1000 * s) for s in seeds]
            values = {}
            for k in [*METRICS, *(["force_error"] if "force_error" in per_seed[0] else [])]:
                means = [np.nanmean(r[k]) if np.isfinite(r[k]).any() else np.nan for r in per_seed]
                values[k] = (
                    float(np.nanmean(means)) if np.isfinite(means).any() else float("nan"),
                    float(np.nanstd(means)) if np.isfinite(means).any() else float("nan"),
                )
            for k in (k for k in MEDIAN_METRICS if k in per_seed[0]):
                medians = [np.median(r[k]) for r in per_seed]
                values[f"{k}_median"] = (float(np.mean(medians)), float(np.std(medians)))
            never = int(sum(np.sum(~np.isfinite(r["time_to_goal"])) for r in per_seed))
            rows.append(BenchmarkRow(env_id, name, values, never))
    return rows


def policy_env_kwargs(
    env_kwargs: dict[str, Any], actuations: dict[str, dict[str, Any]] | None, name: str
) -> dict[str, Any]:
    """The env kwargs policy ``name`` runs on: its own actuation, then the env's (which win, and
    which a trained policy refuses where they say another actuation)."""
    return {**(actuations or {}).get(name, {}), **env_kwargs}


#: the benchmark table's columns: metric, header, number format
COLUMNS = (
    ("success", "success", "{:.2f}"),
    ("final_error", "final error [m]", "{:.4f}"),
    ("final_error_median", "median final error [m]", "{:.4f}"),
    ("rms_error", "RMS error [m]", "{:.4f}"),
    ("rms_error_median", "median RMS error [m]", "{:.4f}"),
    ("force_error", "RMS force error [N]", "{:.2f}"),
    ("force_error_median", "median RMS force error [N]", "{:.2f}"),
    ("effort", "effort", "{:.3f}"),
    ("time_to_goal", "time to goal [s]", "{:.2f}"),
)


def format_benchmark(rows: list[BenchmarkRow]) -> str:
    """The rows as a markdown table, mean ± spread across seeds; the force error column only when
    a row has one (Contact)."""
    from armgym.benchmarks.tables import markdown_table

    columns = [c for c in COLUMNS if any(c[0] in r.values for r in rows)]
    table = []
    for r in rows:
        cells = []
        for k, _, fmt in columns:
            m, s = r.values.get(k, (np.nan, np.nan))
            cells.append("-" if not np.isfinite(m) else f"{fmt.format(m)} ± {fmt.format(s)}")
        table.append([r.env, r.policy, *cells, r.never])
    return markdown_table(["env", "policy", *(h for _, h, _ in columns), "never"], table, left=2)
