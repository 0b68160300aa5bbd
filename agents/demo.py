"""``armgym demo`` (``make demo``): the main job, until trained agents join it.

It shows what armgym stands on: the physics agrees with an independent engine (pybullet
cross-check of every library robot), it is fast (dynamics against Pinocchio and pybullet, envs
against Reacher-v5), and the classical controllers work on its envs, with exact and wrong models
(table, error plots, tool paths and GIFs). Results go to ``runs/demo/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main(args: argparse.Namespace) -> int:
    from armgym.benchmarks import crosscheck, speed
    from armgym.dynamics import library_robots, load_robot

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print("== 1/4  physics: armgym vs pybullet on every library robot ==")
    rows = []
    for name in library_robots():
        rows += crosscheck.crosscheck(load_robot(name), states=10)
    table = crosscheck.format_table(rows)
    failed = sum(not r.passed for r in rows)
    print(table)
    print(f"{len(rows) - failed} passed, {failed} failed")
    print("\n== 2/4  speed: states per second against Pinocchio and pybullet ==")
    _, speed_rows = speed.run(["puma560", "panda"], [1, 64, 4096], seconds=0.2)
    speed_table = speed.format_rows(speed_rows)
    print(speed_table)
    print(speed.target_report(speed_rows))
    print("\n== 3/4  envs: steps per second against Gymnasium's Reacher-v5 ==")
    from armgym.benchmarks import speed_envs

    env_rows = speed_envs.run(seconds=1.0)
    env_table = speed_envs.format_table(env_rows) + "\n\n" + speed_envs.target_report(env_rows)
    print(env_table)
    print("\n== 4/4  controllers: analytic baselines, exact and 30 % wrong models, on Reach and Track ==")
    from armgym.agents.baselines import BASELINES
    from armgym.agents.report import write_report

    policies = {}
    for name in ("osc_ct", "clik_ct", "pd_gravity"):
        for err in (0.0, 0.3):
            label = name if err == 0 else f"{name} (model +30%)"
            policies[label] = lambda venv, cls=BASELINES[name], err=err: cls(venv, model_error=err)
    controllers = write_report(
        policies,
        {"armgym/Reach-v0": {}, "armgym/Track-v0": {}},
        out / "controllers",
        seeds=(0, 1, 2),
        episodes=16,
    )
    controller_table = controllers.read_text().split("\n\n")[1]
    print(controller_table)
    (out / "report.md").write_text(
        "# armgym demo\n\n## Cross-check against pybullet\n\n"
        + table
        + "\n\n## Dynamics throughput\n\n"
        + speed_table
        + "\n\n"
        + speed.target_report(speed_rows)
        + "\n\n## Env throughput\n\n"
        + env_table
        + "\n\n## Controllers (plots and clips in controllers/)\n\n"
        + controller_table
        + "\n"
    )
    print(f"\nreport: {out / 'report.md'}")
    return 1 if failed else 0
