"""``armgym speed envs``: env steps per second, single and vectorised, side by side in the same run
with Gymnasium's ``Reacher-v5`` (MuJoCo; single and ``SyncVectorEnv``) and, when installed,
panda-gym's ``PandaReach-v3``.

All envs are created with ``gym.make`` / ``gym.make_vec`` as a user would; actions are drawn
beforehand so that sampling is not timed; episodes are reset when they end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from armgym.benchmarks.tables import markdown_table


@dataclass(frozen=True)
class EnvTiming:
    env: str
    setting: str
    num_envs: int
    steps_per_s: float  # env steps per second (num_envs steps per vector step)


def _time_single(make: Callable[[], gym.Env], seconds: float) -> float:
    env = make()
    env.reset(seed=0)
    actions = np.stack([env.action_space.sample() for _ in range(1000)])
    env.step(actions[0])  # warm up (compiled kernels load on first use)
    steps, t0 = 0, time.perf_counter()
    while True:
        for a in actions:
            _, _, te, tr, _ = env.step(a)
            if te or tr:
                env.reset()
        steps += len(actions)
        if time.perf_counter() - t0 > seconds:
            break
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def _time_vector(make: Callable[[], gym.vector.VectorEnv], seconds: float) -> float:
    venv = make()
    venv.reset(seed=0)
    actions = np.stack([venv.action_space.sample() for _ in range(50)])
    venv.step(actions[0])  # warm up
    steps, t0 = 0, time.perf_counter()
    while True:
        for a in actions:
            venv.step(a)
        steps += len(actions) * venv.num_envs
        if time.perf_counter() - t0 > seconds:
            break
    rate = steps / (time.perf_counter() - t0)
    venv.close()
    return rate


def run(seconds: float = 2.0, vector_sizes: tuple[int, ...] = (16, 256, 4096)) -> list[EnvTiming]:
    import armgym.envs  # noqa: F401

    out: list[EnvTiming] = []
    settings = {
        # Reacher-v5's integration settings: MuJoCo timestep 0.01 s, frame_skip 2
        "two_link_planar, 2 x 0.01 s (Reacher-v5's)": {
            "robot": "two_link_planar",
            "sim_dt": 0.01,
            "frame_skip": 2,
        },
        "puma560, defaults": {"robot": "puma560"},
    }
    for label, kw in settings.items():
        out.append(
            EnvTiming(
                "armgym/Reach-v0",
                label,
                1,
                _time_single(lambda kw=kw: gym.make("armgym/Reach-v0", **kw), seconds),
            )
        )
        for N in vector_sizes:

            def make(kw=kw, N=N):
                return gym.make_vec(
                    "armgym/Reach-v0", num_envs=N, vectorization_mode="vector_entry_point", **kw
                )

            out.append(EnvTiming("armgym/Reach-v0", label, N, _time_vector(make, seconds)))
    try:
        import mujoco
    except ImportError:
        mujoco = None
    if mujoco is not None:
        out.append(
            EnvTiming(
                "Reacher-v5", "MuJoCo, single", 1, _time_single(lambda: gym.make("Reacher-v5"), seconds)
            )
        )
        for N in (16, 64):
            make = lambda N=N: gym.make_vec("Reacher-v5", num_envs=N, vectorization_mode="sync")  # noqa: E731
            out.append(EnvTiming("Reacher-v5", "MuJoCo, SyncVectorEnv", N, _time_vector(make, seconds)))
    try:
        import panda_gym  # noqa: F401

        out.append(
            EnvTiming(
                "PandaReach-v3",
                "pybullet, single",
                1,
                _time_single(lambda: gym.make("PandaReach-v3"), seconds),
            )
        )
    except ImportError:
        pass
    return out


def format_table(rows: list[EnvTiming]) -> str:
    cells = [[r.env, r.setting, r.num_envs, f"{r.steps_per_s:,.0f}"] for r in rows]
    return markdown_table(["env", "setting", "envs", "env steps/s"], cells, left=2)


def target_report(rows: list[EnvTiming]) -> str:
    """The issue's two targets against Reacher-v5 measured in the same run."""

    def find(env: str, N: int, setting_start: str = "") -> float | None:
        for r in rows:
            if r.env == env and r.num_envs == N and r.setting.startswith(setting_start):
                return r.steps_per_s
        return None

    lines = []
    ours1, ours4096 = find("armgym/Reach-v0", 1, "two_link"), find("armgym/Reach-v0", 4096, "two_link")
    ref1, ref64 = find("Reacher-v5", 1), find("Reacher-v5", 64)
    if ours1 and ref1:
        ratio = ours1 / ref1
        lines.append(
            f"target single env >= Reacher-v5 single: {ratio:.2f}x {'met' if ratio >= 1 else 'NOT met'}"
        )
    if ours4096 and ref64:
        ratio = ours4096 / ref64
        lines.append(
            f"target vector 4096 >= 20x Reacher-v5 SyncVectorEnv(64): {ratio:.1f}x "
            f"{'met' if ratio >= 20 else 'NOT met'}"
        )
    return "\n".join(lines) or "(Reacher-v5 not available: install mujoco for the comparison)"
