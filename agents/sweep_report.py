"""``armgym sweep-report DIR``: a sweep's results with the statistics of Agarwal et al. (2021),
computed by rliable.

Per (env, robot, policy), over the training seeds of a learned agent (a baseline is one
deterministic run: its interval is that of the evaluation episodes' mean, a point):

- the interquartile mean (IQM) and the mean of every metric, each with a 95 % stratified-bootstrap
  confidence interval (``rliable.library.get_interval_estimates``, percentile method);
- the probability that each learned agent beats each baseline on the env's headline metric
  (``success``; ``rms_error_median`` on Track and ``force_error_median`` on Contact, lower is
  better), with its 95 % interval;
- performance profiles (fraction of runs past each threshold, with bands) and learning curves
  (IQM of the held-out headline metric against env steps, with bands).

Every interval is drawn afresh from ``report.seed`` (see :func:`bootstrap`), so a report is
reproducible and one group's interval does not depend on which other groups the sweep holds.
Writes ``report.md``, ``profile_<env>.png``, ``curve_<env>_<robot>.png`` and returns the tables.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from armgym.agents.evaluation import METRIC_GOALS
from armgym.agents.sweep import RESULT_METRICS, read_trials_csv
from armgym.agents.sweep_config import Sweep, parse_sweep
from armgym.benchmarks.tables import markdown_table

REPORT_METRICS = tuple(m for m in RESULT_METRICS if m != "never")  # never: a fraction, not aggregated


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its 95 % confidence interval."""

    value: float
    low: float
    high: float

    def __str__(self) -> str:
        fmt = "{:.3f}" if max(abs(self.value), abs(self.high)) >= 0.1 else "{:.4f}"
        if self.low == self.high == self.value:
            return fmt.format(self.value)
        return f"{fmt.format(self.value)} [{fmt.format(self.low)}, {fmt.format(self.high)}]"


def bootstrap(scores: dict[str, Any], func, reps: int, seed: int):
    """rliable's ``get_interval_estimates`` (95 %, percentile), reproducible from ``seed``.

    rliable's stratified resampling draws from numpy's global generator (its ``update_indices``
    calls ``np.random.choice``; the ``random_state`` it takes goes unused there), so the global
    generator is seeded for the call and put back as it was afterwards."""
    import warnings

    from rliable import library as rly

    saved = np.random.get_state()  # noqa: NPY002 - rliable draws from the global generator
    np.random.seed(seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():  # arch deprecates the RandomState that rliable passes on
            warnings.filterwarnings("ignore", category=FutureWarning, module="arch")
            return rly.get_interval_estimates(
                scores, func, reps=reps, random_state=np.random.RandomState(seed)
            )
    finally:
        np.random.set_state(saved)  # noqa: NPY002


def iqm_and_mean(scores: np.ndarray, reps: int, seed: int) -> tuple[Estimate, Estimate]:
    """IQM and mean of ``scores`` (runs,) with 95 % stratified-bootstrap intervals (rliable)."""
    from rliable import metrics

    x = np.asarray(scores, float).reshape(-1, 1)
    if len(x) == 1:  # every resample of one run is that run: the interval is the point
        point = Estimate(float(x[0, 0]), float(x[0, 0]), float(x[0, 0]))
        return point, point

    def func(s):
        return np.array([metrics.aggregate_iqm(s), metrics.aggregate_mean(s)])

    point, interval = bootstrap({"x": x}, func, reps, seed)
    (iqm, mean), ci = point["x"], interval["x"]
    return Estimate(iqm, ci[0, 0], ci[1, 0]), Estimate(mean, ci[0, 1], ci[1, 1])


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int, seed: int) -> Estimate:
    """P(X > Y) for runs x (n,) and y (m,) (higher is better), with its 95 % interval (rliable)."""
    from rliable import metrics

    pair = [np.asarray(x, float).reshape(-1, 1), np.asarray(y, float).reshape(-1, 1)]
    point, interval = bootstrap({"p": pair}, metrics.probability_of_improvement, reps, seed)
    low, high = np.ravel(interval["p"])
    return Estimate(float(point["p"]), float(low), float(high))


def policy_label(row: dict[str, Any]) -> str:
    """A training agent's name; a baseline's with its model error when there is one."""
    err = row["model_error"]
    if row["baseline"] and isinstance(err, float) and math.isfinite(err) and err != 0:
        return f"{row['agent']} (model {err:+.0%})"
    return row["agent"]


@dataclass(frozen=True)
class GroupStatistics:
    """One (env, robot, policy) of a sweep: n runs, IQM and mean of each metric with 95 % CIs
    (None where no run has a finite value)."""

    env: str
    robot: str
    policy: str
    n: int
    iqm: dict[str, Estimate | None]
    mean: dict[str, Estimate | None]


@dataclass(frozen=True)
class Improvement:
    """P(learned > baseline) on the env's headline metric, with its 95 % CI."""

    env: str
    robot: str
    learned: str
    baseline: str
    metric: str
    probability: Estimate


@dataclass(frozen=True)
class SweepStatistics:
    sweep: Sweep
    rows: list[dict[str, Any]]  # trials.csv
    groups: list[GroupStatistics]
    improvements: list[Improvement]

    def group(self, env: str, robot: str, policy: str) -> GroupStatistics:
        (g,) = [g for g in self.groups if (g.env, g.robot, g.policy) == (env, robot, policy)]
        return g


def _grouped(rows: list[dict[str, Any]], search: bool = False) -> dict[tuple[str, str, str], list[dict]]:
    """Done trials by (env, robot, policy); in a search each sample is its own policy (its
    hyperparameters in the label), never pooled with the others as if they were seeds."""
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for r in rows:
        if r["status"] == "done":
            label = policy_label(r) + (f" {r['hyperparameters']}" if search else "")
            groups[(r["env"], r["robot"] or "default", label)].append(r)
    return groups


def sweep_statistics(folder: str | Path) -> SweepStatistics:
    """The report's numbers from ``folder/trials.csv`` (see the module docstring)."""
    folder = Path(folder)
    record = yaml.safe_load((folder / "sweep.yaml").read_text())
    sweep = parse_sweep(record["sweep"], str(folder / "sweep.yaml"), record["name"])
    rows = read_trials_csv(folder / "trials.csv")
    groups = _grouped(rows, sweep.search is not None)
    stats = []
    for (env, robot, policy), members in groups.items():
        iqm, mean = {}, {}
        for m in REPORT_METRICS:
            v = np.array([r[m] for r in members], float)
            v = v[np.isfinite(v)]
            iqm[m], mean[m] = iqm_and_mean(v, sweep.reps, sweep.report_seed) if len(v) else (None, None)
        stats.append(GroupStatistics(env, robot, policy, len(members), iqm, mean))
    improvements = []
    for (env, robot, policy), members in groups.items():
        if members[0]["baseline"]:
            continue
        metric = sweep.metric_of(env)
        sign = 1.0 if METRIC_GOALS[metric] == "max" else -1.0
        x = sign * np.array([r[metric] for r in members], float)
        for (env2, robot2, other), others in groups.items():
            if (env2, robot2) == (env, robot) and others[0]["baseline"]:
                y = sign * np.array([r[metric] for r in others], float)
                p = probability_of_improvement(x, y, sweep.reps, sweep.report_seed)
                improvements.append(Improvement(env, robot, policy, other, metric, p))
    return SweepStatistics(sweep, rows, stats, improvements)


def write_sweep_report(folder: str | Path) -> tuple[Path, SweepStatistics]:
    """Write ``folder/report.md`` (and its PNGs) from ``trials.csv``; returns its path and the
    statistics it shows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    st = sweep_statistics(folder)
    sweep, rows = st.sweep, st.rows
    done = [r for r in rows if r["status"] == "done"]
    groups = _grouped(rows, sweep.search is not None)
    lines = [f"# Sweep `{sweep.name}`", ""]
    not_done = [f"{r['id']} ({r['status']})" for r in rows if r["status"] != "done"]
    lines.append(
        f"{len(done)} of {len(rows)} trials done"
        + (f"; not done: {', '.join(not_done)}" if not_done else "")
        + f". Evaluation: {len(sweep.eval_seeds)} x {sweep.eval_episodes} held-out episodes per trial,"
        " the same for every policy. Intervals: 95 % stratified bootstrap over training seeds"
        f" (rliable, {sweep.reps} replications); n = runs (training seeds; 1 for a deterministic"
        " baseline)."
    )
    for env_id in sweep.envs:
        headline = sweep.metric_of(env_id)
        better = "higher" if METRIC_GOALS[headline] == "max" else "lower"
        lines += ["", f"## {env_id}", "", f"Headline metric: `{headline}` ({better} is better)."]
        env_groups = [g for g in st.groups if g.env == env_id]
        # a metric no run of this env has (the force error off Contact) gets no column
        metrics = [m for m in REPORT_METRICS if any(g.iqm[m] for g in env_groups)]
        header = (
            ["robot", "policy", "n"] + [f"{m} IQM [95% CI]" for m in metrics] + [f"{headline} mean [95% CI]"]
        )
        table = [
            [g.robot, g.policy, str(g.n)]
            + [str(g.iqm[m]) if g.iqm[m] else "-" for m in metrics]
            + [str(g.mean[headline]) if g.mean[headline] else "-"]
            for g in env_groups
        ]
        lines += ["", markdown_table(header, table, left=2)]
        improvements = [
            [i.robot, i.learned, i.baseline, str(i.probability)] for i in st.improvements if i.env == env_id
        ]
        if improvements:
            lines += ["", f"Probability that the learned agent beats the baseline on `{headline}`:", ""]
            lines.append(
                markdown_table(
                    ["robot", "learned", "baseline", "P(learned > baseline) [95% CI]"], improvements, left=2
                )
            )
        png = _profile_plot(plt, groups, env_id, headline, sweep, folder)
        if png:
            lines += ["", f"![performance profile]({png.name})"]
        for robot in dict.fromkeys(k[1] for k in groups if k[0] == env_id):
            png = _curve_plot(plt, folder, done, env_id, robot, headline, sweep)
            if png:
                lines += ["", f"![learning curve, {robot}]({png.name})"]
    path = folder / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path, st


def _profile_plot(plt, groups, env_id: str, headline: str, sweep, folder: Path) -> Path | None:
    """Fraction of runs with the headline metric past each threshold (above it where higher is
    better, below it where lower is), with 95 % bands, across the env's robots."""
    from rliable import plot_utils

    scores: dict[str, list[float]] = defaultdict(list)
    for (env, _robot, policy), members in groups.items():
        if env == env_id:
            scores[policy] += [r[headline] for r in members if math.isfinite(r[headline])]
    if not scores:
        return None
    top = max(max(v) for v in scores.values() if v) or 1.0
    taus = np.linspace(0.0, max(top, 1.0) if headline == "success" else 1.05 * top, 43)
    better = (lambda s, t: s > t) if METRIC_GOALS[headline] == "max" else (lambda s, t: s < t)
    profiles, bands = {}, {}
    for policy, v in scores.items():
        point, interval = bootstrap(
            {policy: np.array(v).reshape(-1, 1)},
            lambda s: np.array([np.mean(better(s, t)) for t in taus]),
            min(sweep.reps, 2000),
            sweep.report_seed,
        )
        profiles[policy], bands[policy] = point[policy], interval[policy]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_utils.plot_performance_profiles(
        profiles,
        taus,
        performance_profile_cis=bands,
        ax=ax,
        xlabel=f"{headline} threshold τ",
        ylabel=f"fraction of runs with {headline} {'>' if METRIC_GOALS[headline] == 'max' else '<'} τ",
        labelsize="medium",
        ticklabelsize="small",
    )
    return _save(
        plt, fig, ax, f"{env_id}: performance profile", folder / f"profile_{env_id.split('/')[-1]}.png"
    )


def _curve_plot(plt, folder: Path, done, env_id: str, robot: str, headline: str, sweep) -> Path | None:
    """IQM of the held-out headline metric against env steps, per learned agent, with bands;
    the baselines as dashed level lines."""
    from rliable import metrics, plot_utils

    curves: dict[str, list[list[dict]]] = defaultdict(list)
    for r in done:
        path = folder / "runs" / r["id"] / "metrics.json"
        if r["env"] == env_id and (r["robot"] or "default") == robot and not r["baseline"] and path.exists():
            data = json.loads(path.read_text())
            if len(data["curve"]) >= 2:
                curves[policy_label(r)].append(data["curve"])
    if not curves:
        return None
    points, bands, frames = {}, {}, {}
    for policy, runs in curves.items():
        steps = np.array(sorted({c["timesteps"] for c in runs[0]}), float)
        scores = np.array(
            [np.interp(steps, [c["timesteps"] for c in run], [c[headline] for c in run]) for run in runs]
        )
        s = scores[:, None, :]  # (runs, tasks=1, points)
        point, interval = bootstrap(
            {policy: s},
            lambda x: np.array([metrics.aggregate_iqm(x[..., j]) for j in range(x.shape[-1])]),
            min(sweep.reps, 2000),
            sweep.report_seed,
        )
        points[policy], bands[policy], frames[policy] = point[policy], interval[policy], steps
    import seaborn as sns

    baselines: dict[str, list[float]] = defaultdict(list)
    for r in done:
        if r["env"] == env_id and (r["robot"] or "default") == robot and r["baseline"]:
            baselines[policy_label(r)].append(r[headline])
    palette = sns.color_palette("colorblind", len(points) + len(baselines))
    colors = dict(zip([*points, *baselines], palette, strict=True))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, values in baselines.items():  # the controllers learn nothing: a level line each
        ax.axhline(float(np.mean(values)), color=colors[label], linestyle="--", linewidth=1.2, label=label)
    for policy in points:  # each agent on its own evaluation steps
        plot_utils.plot_sample_efficiency_curve(
            frames[policy] / 1e6,
            {policy: points[policy]},
            {policy: bands[policy]},
            algorithms=[policy],
            colors=colors,
            xlabel="env steps (millions)",
            ylabel=f"{headline} (IQM over seeds)",
            ax=ax,
            labelsize="medium",
            ticklabelsize="small",
        )
    if METRIC_GOALS[headline] == "min":  # errors fall by orders of magnitude while learning
        ax.set_yscale("log")
    title = f"{env_id}, {robot}: held-out {headline}"
    return _save(plt, fig, ax, title, folder / f"curve_{env_id.split('/')[-1]}_{Path(robot).stem}.png")


def _save(plt, fig, ax, title: str, path: Path) -> Path:
    ax.legend(fontsize="small")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
