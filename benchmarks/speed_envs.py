"""``armgym speed envs``: env steps per second, single and vectorised, side by side in the same run
with Gymnasium's ``Reacher-v5`` (MuJoCo; single and ``SyncVectorEnv``) and, when installed,
panda-gym's ``PandaReach-v3``: Reach on the two-link (Reacher-v5's integration settings) and the
PUMA 560 at every size, Track and Contact with their defaults single and at the largest size.

All envs are created with ``gym.make`` / ``gym.make_vec`` as a user would; actions are drawn
beforehand so that sampling is not timed; episodes are reset when they end. Every env is timed
once per round, the rounds interleaved (:mod:`armgym.benchmarks.rounds`): rates are the median with
their spread, ratios are taken within a round, and a target is met only when every round meets it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from armgym.benchmarks.rounds import format_spread, spread, verdict
from armgym.benchmarks.tables import markdown_table


@dataclass(frozen=True)
class EnvTiming:
    env: str
    setting: str
    num_envs: int
    steps_per_s: float  # env steps per second (num_envs steps per vector step)
    round: int = 0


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


def run(
    seconds: float = 2.0, vector_sizes: tuple[int, ...] = (16, 256, 4096), rounds: int = 3
) -> list[EnvTiming]:
    """Every env setting timed once per round, ``rounds`` interleaved rounds."""
    import dataclasses

    from tqdm import tqdm

    out: list[EnvTiming] = []
    for r in tqdm(range(rounds), desc="speed envs", unit="round"):
        out += [dataclasses.replace(t, round=r) for t in _one_round(seconds, vector_sizes)]
    return out


def _one_round(seconds: float, vector_sizes: tuple[int, ...]) -> list[EnvTiming]:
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
    # the tracking tasks with their defaults (the two-link), single and at the largest size: their
    # steps evaluate each env's path beside the physics
    N = max(vector_sizes)
    for env_id in ("armgym/Track-v0", "armgym/Contact-v0"):
        out.append(
            EnvTiming(
                env_id, "two_link_planar, defaults", 1, _time_single(lambda e=env_id: gym.make(e), seconds)
            )
        )

        def make_vec(env_id=env_id):
            return gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point")

        out.append(EnvTiming(env_id, "two_link_planar, defaults", N, _time_vector(make_vec, seconds)))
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


def _rounds(rows: list[EnvTiming], env: str, N: int, setting_start: str = "") -> dict[int, float]:
    """Steps/s per round of the first setting of ``env`` at ``N`` envs starting with ``setting_start``."""
    match = [r for r in rows if r.env == env and r.num_envs == N and r.setting.startswith(setting_start)]
    if not match:
        return {}
    setting = match[0].setting
    return {r.round: r.steps_per_s for r in match if r.setting == setting}


def format_table(rows: list[EnvTiming]) -> str:
    keys = list(dict.fromkeys((r.env, r.setting, r.num_envs) for r in rows))
    cells = []
    for env, setting, N in keys:
        rates = [r.steps_per_s for r in rows if (r.env, r.setting, r.num_envs) == (env, setting, N)]
        med, lo, hi = spread(rates)
        cells.append([env, setting, N, f"{med:,.0f}", f"{lo:,.0f} - {hi:,.0f}"])
    return markdown_table(["env", "setting", "envs", "env steps/s (median)", "spread"], cells, left=2)


#: The speed issue's env targets: (what, ours (env, N, setting prefix), peer (env, N) or None for
#: an absolute rate, the minimum ratio or rate in every round)
TARGETS = (
    ("single env >= 1.5x Reacher-v5 single", ("armgym/Reach-v0", 1, "two_link"), ("Reacher-v5", 1), 1.5),
    (
        "two-link 4096 >= 60x Reacher-v5 SyncVectorEnv(64)",
        ("armgym/Reach-v0", 4096, "two_link"),
        ("Reacher-v5", 64),
        60.0,
    ),
    ("two-link 4096 >= 2 M env steps/s", ("armgym/Reach-v0", 4096, "two_link"), None, 2e6),
    ("PUMA 560 4096 >= 0.5 M env steps/s", ("armgym/Reach-v0", 4096, "puma560"), None, 5e5),
)


def target_report(rows: list[EnvTiming]) -> str:
    """Each target's per-round value (ratio to the peer in the same round, or the rate), median
    and spread, met only when every round meets it."""
    lines = []
    for what, (env, N, prefix), peer, need in TARGETS:
        ours = _rounds(rows, env, N, prefix)
        if not ours:
            continue
        if peer is None:
            values = [ours[r] for r in sorted(ours)]
            shown = format_spread([v / 1e6 for v in values], fmt="{:.2f}", suffix=" M/s")
        else:
            theirs = _rounds(rows, *peer)
            if not theirs:
                lines.append(f"target {what}: (Reacher-v5 not available: install mujoco)")
                continue
            values = [ours[r] / theirs[r] for r in sorted(ours) if r in theirs]
            shown = format_spread(values)
        lines.append(f"target {what}, in every round: {shown} {verdict(values, need)}")
    return "\n".join(lines)
