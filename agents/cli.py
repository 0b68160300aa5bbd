"""The ``armgym`` command line. Each subcommand imports its heavy dependencies only when run."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import typing
from collections.abc import Sequence


def _speed(args: argparse.Namespace) -> int:
    if args.what == "growth":
        from pathlib import Path

        from armgym.benchmarks import speed_growth

        print(speed_growth.main(Path(args.out), seconds=args.seconds, rounds=args.rounds))
        return 0
    if args.what in ("envs", "urdf", "training", "derivatives"):
        from pathlib import Path

        from armgym.benchmarks import speed_derivatives, speed_envs, speed_training, speed_urdf

        if args.what == "envs":
            module, rows = speed_envs, speed_envs.run(seconds=max(args.seconds, 0.5), rounds=args.rounds)
        elif args.what == "urdf":
            module, rows = speed_urdf, speed_urdf.run(args.robots, rounds=args.rounds, seconds=args.seconds)
        elif args.what == "derivatives":
            batches = tuple(b for b in args.batches if b in (1, 4096)) or (1, 4096)
            module = speed_derivatives
            rows = module.run(args.robots, batches, rounds=args.rounds, seconds=args.seconds)
        else:
            module, rows = speed_training, speed_training.run(rounds=args.rounds)
        text = module.format_table(rows) + "\n\n" + module.target_report(rows)
        print(text)
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / f"{args.what}.md").write_text(text + "\n")
        return 0
    from armgym.benchmarks.speed import main as speed_main

    return speed_main(args)


def _crosscheck(args: argparse.Namespace) -> int:
    from armgym.benchmarks.crosscheck import main as crosscheck_main

    return crosscheck_main(args)


def _baselines(args: argparse.Namespace) -> int:
    from armgym.benchmarks.baselines import main as baselines_main

    return baselines_main(args)


def _render(args: argparse.Namespace) -> int:
    from armgym.agents.render import main as render_main

    return render_main(args)


def _train(args: argparse.Namespace) -> int:
    from dataclasses import fields

    from armgym.agents.training import TrainArgs, train

    if args.residual:
        from armgym.agents.residual import parse_residual

        try:
            parse_residual(args.residual)
        except ValueError as err:
            raise SystemExit(f"armgym train --residual: {err}") from None
    run = train(TrainArgs(**{f.name: getattr(args, f.name) for f in fields(TrainArgs) if f.metadata}))
    print(f"run written: {run}")
    return 0


def _policies(args: argparse.Namespace) -> tuple[dict, dict]:
    """The policies of ``--baselines`` and ``--runs``, and each run's actuation (a run is evaluated
    with the one it was trained with, unless the env flags say otherwise: then it refuses)."""
    from armgym.agents.baselines import baseline_class
    from armgym.agents.training import load_run

    policies, actuations = {}, {}
    for name in args.baselines or []:
        try:
            cls = baseline_class(name)
        except ValueError as err:
            raise SystemExit(str(err)) from None
        for err in args.model_error:
            label = name if err == 0 else f"{name} (model error {err:+.0%})"
            policies[label] = lambda venv, cls=cls, err=err: cls(venv, model_error=err)
    for run in args.runs or []:
        policy, config = load_run(run)
        name = f"{config['algo']} ({run})"
        policies[name] = lambda venv, policy=policy: policy.for_env(venv)
        actuations[name] = policy.actuation
    if not policies:
        raise SystemExit("give --baselines and/or --runs")
    return policies, actuations


def _evaluate(args: argparse.Namespace) -> int:
    from armgym.agents.evaluation import benchmark, format_benchmark

    kwargs = {"robot": args.robot} if args.robot else {}
    if args.control:
        kwargs["control"] = args.control
    if args.gravity_compensation:
        kwargs["gravity_compensation"] = True
    if args.pd_bandwidth is not None:
        kwargs["pd_bandwidth"] = args.pd_bandwidth
    if args.command == "benchmark":
        from armgym.agents.report import write_report

        policies, actuations = _policies(args)
        report, table = write_report(
            policies,
            {args.env: kwargs},
            args.out,
            seeds=tuple(args.seeds),
            episodes=args.episodes,
            runs={r: r for r in args.runs or []},
            gifs=not args.no_gifs,
            actuations=actuations,
        )
        print(table)
        print(f"report: {report}")
        return 0
    policies, actuations = _policies(args)
    rows = benchmark(
        policies, {args.env: kwargs}, seeds=args.seeds, episodes=args.episodes, actuations=actuations
    )
    print(format_benchmark(rows))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from armgym.agents.sweep import run_sweep
    from armgym.agents.sweep_config import SweepError

    try:
        result = run_sweep(
            args.config,
            out=args.out,
            address=args.address,
            resume=args.resume,
            max_concurrent=args.max_concurrent,
            cpus_per_trial=args.cpus_per_trial,
            force=args.force,
        )
    except (SweepError, FileExistsError, FileNotFoundError) as err:  # the user's to fix: no traceback
        print(f"armgym sweep: {err}", file=sys.stderr)
        return 2
    done = sum(r["status"] == "done" for r in result.rows)
    print(f"{done} of {len(result.rows)} trials done; results: {result.folder / 'trials.csv'}")
    for r in result.failed:
        print(f"  {r['id']}: failed: {r['error']}", file=sys.stderr)
    if result.interrupted:
        print(
            f"interrupted: `armgym sweep {args.config} --out {result.folder} --resume` continues",
            file=sys.stderr,
        )
        return 130
    print(f"report: {result.folder / 'report.md'}")
    return 1 if result.failed else 0


def _sweep_report(args: argparse.Namespace) -> int:
    from armgym.agents.sweep_config import SweepError
    from armgym.agents.sweep_report import write_sweep_report

    try:
        path, _ = write_sweep_report(args.folder)
    except (SweepError, FileNotFoundError) as err:
        print(f"armgym sweep-report: {err}", file=sys.stderr)
        return 2
    print(path.read_text())
    print(f"report: {path}")
    return 0


def _demo(args: argparse.Namespace) -> int:
    from armgym.agents.demo import main as demo_main

    return demo_main(args)


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls: type) -> None:
    """One flag per field of the dataclass ``cls`` that has help metadata: ``--field-name`` (or
    the metadata's ``flag``), typed from the annotation, the field's default; a bool field gets a
    switch that flips its default."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.metadata:
            continue
        extra = dict(f.metadata)
        flag = extra.pop("flag", "--" + f.name.replace("_", "-"))
        kind = hints[f.name]
        if kind is bool:
            action = "store_false" if f.default else "store_true"
            parser.add_argument(flag, dest=f.name, action=action, **extra)
            continue
        args = [a for a in typing.get_args(kind) if a is not type(None)]
        kind = args[0] if args else kind
        parser.add_argument(flag, dest=f.name, type=kind, default=f.default, **extra)


def build_parser() -> argparse.ArgumentParser:
    from armgym.agents.training import TrainArgs

    parser = argparse.ArgumentParser(
        prog="armgym",
        description="Robot-arm RL environments with exact textbook dynamics (Siciliano et al. 2009).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "speed",
        help="time the dynamics (vs Pinocchio, pybullet), the envs (vs Reacher-v5), URDF imports (vs DH), "
        "the growth with n and batch size (plot), PPO training (where its time goes) or the dynamics'"
        " derivatives (vs Pinocchio's)",
    )
    p.add_argument(
        "what",
        nargs="?",
        default="dynamics",
        choices=["dynamics", "envs", "urdf", "growth", "training", "derivatives"],
        help="what to time (default: dynamics)",
    )
    p.add_argument("--robots", nargs="+", default=["puma560", "panda"], help="library robots")
    p.add_argument("--batches", nargs="+", type=int, default=[1, 64, 4096], help="batch sizes")
    p.add_argument("--seconds", type=float, default=0.3, help="time budget per measurement")
    p.add_argument(
        "--rounds",
        type=int,
        default=5,
        help="interleaved rounds (median and spread; a target must hold in each)",
    )
    p.add_argument("--out", default="runs/speed", help="folder for the CSV/markdown tables")
    p.set_defaults(func=_speed)

    p = sub.add_parser("crosscheck", help="compare the model with pybullet on the same URDF")
    p.add_argument("--robot", default="all", help="library robot name or 'all'")
    p.add_argument("--states", type=int, default=20, help="seeded random states per robot")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_crosscheck)

    p = sub.add_parser(
        "baselines", help="every analytic controller on every library robot and task, exact and wrong model"
    )
    p.add_argument("--robots", nargs="+", default=None, help="library robots (default: all)")
    p.add_argument("--tasks", nargs="+", default=["armgym/Reach-v0", "armgym/Track-v0", "armgym/Contact-v0"])
    p.add_argument("--model-error", nargs="+", type=float, default=[0.0, 0.3], help="relative model errors")
    p.add_argument("--episodes", type=int, default=64, help="seeded episodes per cell")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/baselines.md", help="markdown file for the tables")
    p.set_defaults(func=_baselines)

    p = sub.add_parser("render", help="roll out a policy and write a GIF or MP4 clip")
    p.add_argument("--env", default="armgym/Reach-v0", help="env id or task file name (configs/tasks)")
    p.add_argument("--robot", default=None, help="override the robot")
    p.add_argument("--policy", default="random", help="random | zero")
    p.add_argument("--steps", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/render/clip.gif", help="output .gif or .mp4")
    p.set_defaults(func=_render)

    p = sub.add_parser("train", help="train an SB3 agent on a native batched env")
    add_dataclass_arguments(p, TrainArgs)
    p.set_defaults(func=_train)

    for cmd, helptext in (
        ("evaluate", "evaluate policies on seeded episodes"),
        ("benchmark", "baselines and trained runs side by side on the same episodes"),
    ):
        p = sub.add_parser(cmd, help=helptext)
        p.add_argument("--env", default="armgym/Reach-v0")
        p.add_argument("--robot", default=None)
        p.add_argument(
            "--control",
            default=None,
            help="the env's control mode for every policy (default: baselines torque, each run its own)",
        )
        p.add_argument(
            "--gravity-compensation",
            action="store_true",
            help="position/velocity control with g(q) added to the PD law (default: each run its own)",
        )
        p.add_argument(
            "--pd-bandwidth",
            type=float,
            default=None,
            help="rad/s of the position/velocity PD gains (default 10, each run its own)",
        )
        p.add_argument(
            "--baselines",
            nargs="*",
            default=None,
            help="pd_gravity clik_pd clik_ct osc_ct mpc force_ct (Contact) or module:attribute",
        )
        p.add_argument("--model-error", nargs="*", type=float, default=[0.0], help="relative model errors")
        p.add_argument("--runs", nargs="*", default=None, help="run folders of `armgym train`")
        p.add_argument("--seeds", nargs="*", type=int, default=[0, 1, 2])
        p.add_argument("--episodes", type=int, default=16)
        if cmd == "benchmark":
            p.add_argument("--out", default="runs/benchmark", help="folder for report.md, plots and GIFs")
            p.add_argument("--no-gifs", action="store_true")
        p.set_defaults(func=_evaluate)

    p = sub.add_parser(
        "sweep",
        help="a grid of trainings and baselines (envs x robots x agents x seeds) as Ray Tune trials",
        description="Run a sweep file (configs/sweeps/NAME.yaml or a path; keys in "
        "armgym.agents.sweep_config) on this machine, or on a Ray cluster with --address. "
        "Ctrl-C stops cleanly; --resume continues without rerunning finished trials.",
    )
    p.add_argument("config", help="sweep file: a name in configs/sweeps/ (e.g. benchmark) or a path")
    p.add_argument("--address", default=None, help="Ray cluster: auto, HOST:PORT or ray://HOST:10001")
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out")
    p.add_argument("--max-concurrent", type=int, default=None, help="trials at once (default: as CPUs allow)")
    p.add_argument(
        "--cpus-per-trial", type=float, default=None, help="CPUs per trial (numba and torch threads)"
    )
    p.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/NAME)")
    p.add_argument("--force", action="store_true", help="overwrite an existing sweep folder")
    p.set_defaults(func=_sweep)

    p = sub.add_parser("sweep-report", help="IQM, confidence intervals and plots of a sweep folder (rliable)")
    p.add_argument("folder", help="a sweep folder (holds trials.csv and sweep.yaml)")
    p.set_defaults(func=_sweep_report)

    p = sub.add_parser(
        "demo", help="the main job: cross-check, speed, PPO training, benchmark against the baselines"
    )
    p.add_argument("--out", default="runs/demo", help="output folder")
    p.set_defaults(func=_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted (a training run leaves checkpoint.zip in its folder)", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
