"""``armgym demo`` (``make demo``): the main job.

It shows what armgym stands on: the physics agrees with an independent engine (pybullet
cross-check of every library robot), it is fast (dynamics against Pinocchio and pybullet, envs
against Reacher-v5), an agent learns on it in minutes (the default agent, PPO on the native
vector env, trained on Reach and briefly on Track, and as a residual on the force controller
on Contact), and learned and classical control compare on the same seeded episodes, the
controllers with exact and 30 % wrong models (tables, error plots, tool paths, learning curves
and GIFs). Results go to ``runs/demo/``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: the demo's training runs: env id -> env steps of the default agent (PPO, configs/training/ppo.yaml)
TRAINING = {"armgym/Reach-v0": 6_000_000, "armgym/Track-v0": 1_500_000, "armgym/Contact-v0": 1_500_000}
#: env id -> the baseline the demo's agent learns a residual on (``BASELINE:MODEL_ERROR``): on
#: Contact no agent learns from scratch in the demo's budget (README, "What learns"), a residual on
#: the force controller with a 30 % wrong model does
RESIDUAL = {"armgym/Contact-v0": "force_ct:0.3"}
#: the controllers benchmarked beside the trained agent on each env, each with the exact model and
#: a 30 % wrong one (Contact: the force controller, and a motion controller that ignores the force)
CONTROLLERS = {
    "armgym/Reach-v0": ("osc_ct", "clik_ct", "pd_gravity"),
    "armgym/Track-v0": ("osc_ct", "clik_ct", "pd_gravity"),
    "armgym/Contact-v0": ("force_ct", "osc_ct"),
}


def main(args: argparse.Namespace) -> int:
    from armgym.benchmarks import crosscheck, speed
    from armgym.dynamics import library_robots, load_robot
    from armgym.dynamics.warmup import warm_up

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    print(f"(armgym's kernels compiled or loaded from the cache in {warm_up():.0f} s, every core at once)")
    print("== 1/5  physics: armgym vs pybullet on every library robot ==")
    rows = []
    for name in library_robots():
        rows += crosscheck.crosscheck(load_robot(name), states=10)
    table = crosscheck.format_table(rows)
    failed = sum(not r.passed for r in rows)
    print(table)
    print(f"{len(rows) - failed} passed, {failed} failed")
    print("\n== 2/5  speed: states per second against Pinocchio and pybullet ==")
    _, speed_rows = speed.run(["puma560", "panda"], [1, 64, 4096], seconds=0.1, rounds=3)
    speed_table = speed.format_rows(speed_rows)
    print(speed_table)
    print(speed.target_report(speed_rows))
    print("\n== 3/5  envs: steps per second against Gymnasium's Reacher-v5 ==")
    from armgym.benchmarks import speed_envs

    env_rows = speed_envs.run(seconds=0.4, rounds=3)
    env_table = speed_envs.format_table(env_rows) + "\n\n" + speed_envs.target_report(env_rows)
    print(env_table)
    print("\n== 4/5  training: the default agent (PPO, native vector env) ==")
    from armgym.agents.training import TrainArgs, load_run, train

    runs = {}
    for env_id, steps in TRAINING.items():
        residual = RESIDUAL.get(env_id)
        print(f"{env_id}: {steps:,} env steps" + (f", a residual on {residual}" if residual else ""))
        runs[env_id] = train(
            TrainArgs(
                algo="ppo",
                env=env_id,
                timesteps=steps,
                out=str(out / "training" / env_id.split("/")[-1]),
                force=True,
                eval_freq=max(steps // 20, 1),
                residual=residual,
            )
        )
    print("\n== 5/5  benchmark: trained agents vs analytic baselines (exact and 30 % wrong models) ==")
    from armgym.agents.baselines import BASELINES
    from armgym.agents.report import write_report

    tables = []
    for env_id, run in runs.items():
        policy, _ = load_run(run)
        agent = f"ppo residual on {RESIDUAL[env_id]}" if env_id in RESIDUAL else "ppo"
        policies = {f"{agent} (trained here)": lambda venv, policy=policy: policy.for_env(venv)}
        for name in CONTROLLERS[env_id]:
            for err in (0.0, 0.3):
                label = name if err == 0 else f"{name} (model +30%)"
                policies[label] = lambda venv, cls=BASELINES[name], err=err: cls(venv, model_error=err)
        _, bench_table = write_report(
            policies,
            {env_id: {}},
            out / "benchmark" / env_id.split("/")[-1],
            seeds=(0, 1, 2),
            episodes=16,
            runs={"ppo": run},
        )
        tables.append(bench_table)
    benchmark_table = "\n\n".join(tables)  # Contact's table has a force column
    print(benchmark_table)
    (out / "report.md").write_text(
        "# armgym demo\n\n## Cross-check against pybullet\n\n"
        + table
        + "\n\n## Dynamics throughput\n\n"
        + speed_table
        + "\n\n"
        + speed.target_report(speed_rows)
        + "\n\n## Env throughput\n\n"
        + env_table
        + "\n\n## Trained agent and controllers (plots, learning curves and clips in benchmark/)\n\n"
        + benchmark_table
        + "\n"
    )
    print(f"\nreport: {out / 'report.md'}")
    return 1 if failed else 0
