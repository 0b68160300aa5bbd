"""Benchmark report: the table, PNG plots (error vs time per controller, tool paths, learning
curves of trained runs) and a GIF of each policy, written to one folder with a ``report.md``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import armgym.envs  # noqa: F401
from armgym.agents.evaluation import PolicyFactory, benchmark, format_benchmark, policy_env_kwargs


def rollout(
    factory: PolicyFactory, env_id: str, env_kwargs: dict[str, Any], seed: int = 0, frames: bool = False
) -> dict[str, Any]:
    """One seeded episode: time (K,), error (K,), tool path (K, 3), target path (K, 3), frames."""
    mode = "rgb_array" if frames else None
    venv = gym.make_vec(
        env_id, num_envs=1, vectorization_mode="vector_entry_point", render_mode=mode, **env_kwargs
    )
    policy = factory(venv)
    obs, _ = venv.reset(seed=seed)
    task = venv.unwrapped.task
    out: dict[str, list] = {"t": [], "error": [], "tool": [], "target": [], "frames": []}
    state, start, done = None, np.ones(1, dtype=bool), False
    while not done:
        action, state = policy.predict(obs, state, start, deterministic=True)
        if frames:
            out["frames"].append(venv.render()[0])
        obs, _, te, tr, info = venv.step(action)
        done, start = bool(te[0] or tr[0]), te | tr
        err = info.get("distance", info.get("tracking_error"))
        out["t"].append(len(out["t"]) * venv.unwrapped.dt)
        out["error"].append(float(err[0]))
        out["tool"].append(task.physics.tool_poses()[0, :3, 3].copy())
        target = task.reference()[0][0]
        out["target"].append(np.array(target, float))
    venv.close()
    return {k: np.array(v) if k != "frames" else v for k, v in out.items()}


def write_report(
    policies: dict[str, PolicyFactory],
    envs: dict[str, dict[str, Any]],
    out: str | Path,
    seeds: tuple[int, ...] = (0, 1, 2),
    episodes: int = 16,
    runs: dict[str, Path] | None = None,
    gifs: bool = True,
    actuations: dict[str, dict[str, Any]] | None = None,
) -> tuple[Path, str]:
    """Run the benchmark and write ``out/report.md`` with its table, plots and clips; returns the
    report's path and its table (markdown). ``actuations``: as :func:`benchmark`'s."""
    import imageio.v2 as imageio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = benchmark(policies, envs, seeds=seeds, episodes=episodes, actuations=actuations)
    table = format_benchmark(rows)
    lines = ["# armgym benchmark", "", table, ""]
    for env_id, kwargs in envs.items():
        slug = env_id.split("/")[-1]
        fig_e, ax_e = plt.subplots(figsize=(6, 3.5), dpi=100)
        fig_p, ax_p = plt.subplots(figsize=(4.5, 4.5), dpi=100)
        for name, factory in policies.items():
            r = rollout(factory, env_id, policy_env_kwargs(kwargs, actuations, name), seed=0, frames=gifs)
            ax_e.plot(r["t"], r["error"], label=name)
            ax_p.plot(r["tool"][:, 0], r["tool"][:, 1], label=name)
            if gifs and r["frames"]:
                safe = "".join(c if c.isalnum() else "_" for c in name)
                imageio.mimsave(out / f"{slug}_{safe}.gif", r["frames"][::2], duration=40, loop=0)
                lines.append(f"![{name} on {env_id}]({slug}_{safe}.gif)")
        ax_p.plot(r["target"][:, 0], r["target"][:, 1], "k--", lw=1, label="goal / reference")
        ax_e.set(xlabel="time [s]", ylabel="error [m]", title=f"{env_id}: error vs time (seed 0)")
        ax_e.set_yscale("log")
        ax_e.legend(fontsize=7)
        ax_p.set(xlabel="x [m]", ylabel="y [m]", title="tool paths (seed 0)", aspect="equal")
        ax_p.legend(fontsize=7)
        for fig, stem in ((fig_e, "error"), (fig_p, "paths")):
            fig.tight_layout()
            fig.savefig(out / f"{slug}_{stem}.png")
            plt.close(fig)
            lines.append(f"![{stem} on {env_id}]({slug}_{stem}.png)")
    for name, run in (runs or {}).items():
        path = Path(run) / "eval" / "evaluations.npz"
        if path.exists():
            d = np.load(path)
            fig, ax = plt.subplots(figsize=(6, 3.5), dpi=100)
            ax.plot(d["timesteps"], d["results"].mean(axis=1), label="mean return")
            if "successes" in d.files:
                ax2 = ax.twinx()
                ax2.plot(d["timesteps"], d["successes"].mean(axis=1), "g:", label="success rate")
                ax2.set_ylabel("success rate")
            ax.set(xlabel="env steps", ylabel="evaluation return", title=f"learning curve: {name}")
            fig.tight_layout()
            safe = "".join(c if c.isalnum() else "_" for c in name)
            fig.savefig(out / f"learning_{safe}.png")
            plt.close(fig)
            lines.append(f"![learning curve {name}](learning_{safe}.png)")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return out / "report.md", table
