"""What Ray Tune costs and what it buys, on this machine: ``python -m armgym.benchmarks.sweep_overhead``.

- **Engine overhead per trial**: N small trainings (PPO on two-link Reach, then the held-out
  evaluation) through :func:`armgym.agents.sweep.run_sweep`, one 2-CPU trial at a time, against
  the same trainings and evaluations in a plain loop in this process.
- **Scaling**: trials per hour with 2 concurrent 1-CPU trials against one 2-CPU trial at a time.

Rounds are interleaved (loop, sweep 1 x 2 CPUs, sweep 2 x 1 CPU, repeated) and the median and
the spread (min-max) over rounds are printed; Ray's start-up is timed once, apart.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import tempfile
import time
from pathlib import Path


def grid(n: int, timesteps: int) -> dict:
    return {
        "name": "overhead",
        "envs": {"armgym/Reach-v0": {}},
        "robots": ["two_link_planar"],
        "agents": ["ppo"],
        "seeds": list(range(n)),
        "budget": {"timesteps": timesteps, "eval_every": 0},
        "evaluation": {"seeds": [1_000_000], "episodes": 16},
        "retries": {"max_failures": 0},
        "report": {"reps": 200},
    }


def plain_loop(spec: dict, folder: Path) -> float:
    """The same trainings and held-out evaluations, one after the other, in this process."""
    import numba
    import torch

    from armgym.agents.evaluation import evaluate_blocks
    from armgym.agents.sweep_config import parse_sweep
    from armgym.agents.training import TrainArgs, load_run, train

    numba.set_num_threads(2)
    torch.set_num_threads(2)
    start = time.perf_counter()
    for t in parse_sweep(spec).trials():
        run = train(
            TrainArgs(
                algo=t["algo"],
                env=t["env"],
                robot=t["robot"],
                timesteps=t["timesteps"],
                seed=t["seed"],
                out=str(folder / t["id"]),
                force=True,
                eval_freq=0,
                progress_bar=False,
            )
        )
        policy, _ = load_run(run)
        evaluate_blocks(policy.for_env, t["env"], {"robot": t["robot"]}, 16, [1_000_000])
    return time.perf_counter() - start


def swept(spec: dict, folder: Path, cpus: float, concurrent: int) -> float:
    from armgym.agents.sweep import run_sweep
    from armgym.agents.sweep_config import parse_sweep

    spec = {**spec, "resources": {"cpus_per_trial": cpus, "max_concurrent": concurrent}}
    start = time.perf_counter()
    result = run_sweep(parse_sweep(spec), folder, force=True, verbose=0, report=False)
    elapsed = time.perf_counter() - start
    if result.failed:
        raise RuntimeError(f"trials failed: {result.failed}")
    return elapsed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=4)
    parser.add_argument("--timesteps", type=int, default=200_000)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    from armgym.agents.sweep import init_ray

    start = time.perf_counter()
    init_ray(num_cpus=2)
    ray_start = time.perf_counter() - start
    spec = grid(args.trials, args.timesteps)
    tmp = Path(tempfile.mkdtemp(prefix="armgym-overhead-"))
    times: dict[str, list[float]] = {"loop": [], "sweep 1 x 2 CPUs": [], "sweep 2 x 1 CPU": []}
    try:
        plain_loop(grid(1, 2048), tmp / "warm")  # compile the kernels once, outside the timing
        for r in range(args.rounds):
            times["loop"].append(plain_loop(spec, tmp / "loop"))
            times["sweep 1 x 2 CPUs"].append(swept(spec, tmp / "a", 2, 1))
            times["sweep 2 x 1 CPU"].append(swept(spec, tmp / "b", 1, 2))
            print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1]:.1f} s" for k, v in times.items()), flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n = args.trials
    print(f"\n{n} trials of {args.timesteps:,} PPO env steps on two-link Reach (+ 16 held-out episodes),")
    print(f"{args.rounds} interleaved rounds; Ray start-up {ray_start:.1f} s (once, not in the rows)\n")
    print("| how | wall per sweep [s] median (min-max) | per trial [s] | trials per hour |")
    print("|---|---:|---:|---:|")
    for k, v in times.items():
        med = statistics.median(v)
        print(f"| {k} | {med:.1f} ({min(v):.1f}-{max(v):.1f}) | {med / n:.2f} | {3600 * n / med:,.0f} |")
    loop, one, two = (statistics.median(v) for v in times.values())
    print(f"\nengine overhead per trial (sweep 1 x 2 CPUs - loop) / N: {(one - loop) / n:+.2f} s")
    per_round = [(a - b) / n for a, b in zip(times["sweep 1 x 2 CPUs"], times["loop"], strict=True)]
    print(f"  per round: {', '.join(f'{x:+.2f}' for x in per_round)} s")
    ratio = [a / b for a, b in zip(times["sweep 1 x 2 CPUs"], times["sweep 2 x 1 CPU"], strict=True)]
    print(
        f"scaling: 2 x 1 CPU runs {one / two:.2f}x the trials per hour of 1 x 2 CPUs "
        f"(rounds: {', '.join(f'{x:.2f}' for x in ratio)})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
