"""``armgym baselines``: every analytic controller on every library robot and task, with the exact
model and a wrong one, on the same seeded episodes: the controllers' side of the RL-vs-control
comparison, in one table per task.

Reach: success rate and median final distance; Track: median RMS tracking error and success at
the end; Contact: success, median RMS tracking error along the surface and median RMS normal-force
error. A law that does not apply to a robot (its tool point cannot move) is marked ``n/a``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from armgym.benchmarks.tables import markdown_table

TASKS = {
    "armgym/Reach-v0": ("pd_gravity", "clik_pd", "clik_ct", "osc_ct", "mpc"),
    "armgym/Track-v0": ("pd_gravity", "clik_pd", "clik_ct", "osc_ct", "mpc"),
    "armgym/Contact-v0": ("force_ct",),
}


@dataclass(frozen=True)
class Row:
    env: str
    robot: str
    law: str
    model_error: float
    metrics: dict[str, float] | None  # None: the law does not apply to the robot


def run(
    robots: Sequence[str] | None = None,
    model_errors: Sequence[float] = (0.0, 0.3),
    episodes: int = 64,
    seed: int = 0,
    tasks: Sequence[str] = tuple(TASKS),
    progress: bool = True,
) -> list[Row]:
    """Evaluate each (task, robot, law, model error) on ``episodes`` seeded episodes."""
    from tqdm.auto import tqdm

    from armgym.agents.baselines import BASELINES
    from armgym.agents.evaluation import evaluate
    from armgym.dynamics import library_robots

    robots = list(robots or library_robots())
    jobs = [(env, r, law, e) for env in tasks for r in robots for law in TASKS[env] for e in model_errors]
    rows = []
    for env, robot, law, err in tqdm(jobs, desc="baselines", disable=not progress):
        made = []

        def factory(v, c=BASELINES[law], e=err, made=made):
            made.append(c(v, model_error=e))
            return made[-1]

        try:
            out = evaluate(factory, env, {"robot": robot}, episodes, seed)
        except ValueError as exc:
            if "does not move" not in str(exc):
                raise
            rows.append(Row(env, robot, law, err, None))
            continue
        metrics = {
            "success": float(np.mean(out["success"])),
            "final_error": float(np.median(out["final_error"])),
            "rms_error": float(np.median(out["rms_error"])),
        }
        if "force_error" in out:
            metrics["force_error"] = float(np.median(out["force_error"]))
        if getattr(made[0], "solve_times", None):  # a planner: its compute per control step [ms]
            metrics["ms_per_step"] = 1e3 * float(np.median(made[0].solve_times))
        rows.append(Row(env, robot, law, err, metrics))
    return rows


def format_tables(rows: Sequence[Row]) -> str:
    """One markdown table per task: robots down, laws x model errors across."""
    out = []
    for env in dict.fromkeys(r.env for r in rows):
        sub = [r for r in rows if r.env == env]
        cols = list(dict.fromkeys((r.law, r.model_error) for r in sub))
        if env == "armgym/Reach-v0":
            what, cell = (
                "success (median final error [m])",
                lambda m: f"{m['success']:.2f} ({m['final_error']:.3f})",
            )
        elif env == "armgym/Track-v0":
            what, cell = "median RMS tracking error [m]", lambda m: f"{m['rms_error']:.4f}"
        else:
            what = "success / median RMS tracking error [m] / median RMS normal-force error [N]"
            cell = lambda m: f"{m['success']:.2f} / {m['rms_error']:.4f} / {m['force_error']:.2f}"  # noqa: E731
        header = ["robot", *(f"{law} {'exact' if e == 0 else f'{e:+.0%} model'}" for law, e in cols)]
        table = []
        for robot in dict.fromkeys(r.robot for r in sub):
            by = {(r.law, r.model_error): r.metrics for r in sub if r.robot == robot}
            table.append([robot, *("n/a" if by[c] is None else cell(by[c]) for c in cols)])
        out.append(f"**{env}** — {what}\n\n" + markdown_table(header, table))
        timed = [r for r in sub if r.metrics and "ms_per_step" in r.metrics]
        if timed:
            times = ", ".join(
                f"{r.law} {r.robot} {r.metrics['ms_per_step']:.0f} ms" for r in timed if r.model_error == 0
            )
            out[-1] += f"\n\nCompute per control step, every env of the evaluation at once (median): {times}"
    return "\n\n".join(out)


def main(args: argparse.Namespace) -> int:
    rows = run(args.robots, args.model_error, args.episodes, args.seed, args.tasks)
    text = format_tables(rows)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
    return 0
