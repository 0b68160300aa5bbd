"""``armgym speed envs``: env steps per second, single and vectorised, side by side in the same run
with Gymnasium's ``Reacher-v5`` (MuJoCo; single and ``SyncVectorEnv``) and, when installed,
panda-gym's ``PandaReach-v3``: Reach on the two-link (Reacher-v5's integration settings) and the
PUMA 560 at every size, Track and Contact with their defaults single and at the largest size.

All envs are created with ``gym.make`` / ``gym.make_vec`` as a user would; actions are drawn
beforehand so that sampling is not timed; episodes are reset when they end. Every env is timed
once per round, the rounds interleaved (:mod:`armgym.benchmarks.rounds`): rates are the median with
their spread, ratios are taken within a round, and a target is met only when every round meets it.
The two envs of a ratio target take turns within the round (:func:`_time_side_by_side`), so that
a change of the machine's speed between them does not enter their ratio.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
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


class _Stepped:
    """One env under the clock: :meth:`run` steps it through actions drawn beforehand (1000 for a
    single env, 50 vector steps for a vector env), resetting a single env when its episode ends,
    and adds up the env steps and the seconds, so that it can be timed in several slices."""

    def __init__(self, make: Callable[[], gym.Env | gym.vector.VectorEnv]) -> None:
        self.env = make()
        self.vector = isinstance(self.env, gym.vector.VectorEnv)
        self.env.reset(seed=0)
        space = self.env.action_space
        self.actions = np.stack([space.sample() for _ in range(50 if self.vector else 1000)])
        self.env.step(self.actions[0])  # warm up (compiled kernels load on first use)
        self.per_action = self.env.num_envs if self.vector else 1
        self.steps, self.seconds = 0, 0.0

    def run(self, seconds: float) -> None:
        env, t0 = self.env, time.perf_counter()
        while True:
            if self.vector:
                for a in self.actions:
                    env.step(a)
            else:
                for a in self.actions:
                    _, _, te, tr, _ = env.step(a)
                    if te or tr:
                        env.reset()
            self.steps += len(self.actions) * self.per_action
            elapsed = time.perf_counter() - t0
            if elapsed > seconds:
                self.seconds += elapsed
                return

    @property
    def rate(self) -> float:
        """Env steps per second over every slice so far."""
        return self.steps / self.seconds


def _time_side_by_side(makes: Sequence[Callable[[], gym.Env]], seconds: float) -> list[float]:
    """Env steps/s of each env of ``makes``, ``seconds`` each, in :data:`SLICES` slices that take
    turns (A B A B ...), so that envs compared by a ratio meet the same spells of the machine; one
    env alone is timed in one go."""
    envs = [_Stepped(make) for make in makes]
    slices = SLICES if len(envs) > 1 else 1
    try:
        for _ in range(slices):
            for e in envs:
                e.run(seconds / slices)
        return [e.rate for e in envs]
    finally:
        for e in envs:
            e.env.close()


#: the slices in which the envs of a ratio target take turns within a round
SLICES = 4


def run(
    seconds: float = 2.0, vector_sizes: tuple[int, ...] = (16, 256, 4096), rounds: int = 3
) -> list[EnvTiming]:
    """Every env setting timed once per round, ``rounds`` interleaved rounds."""
    from tqdm import tqdm

    out: list[EnvTiming] = []
    for r in tqdm(range(rounds), desc="speed envs", unit="round"):
        out += [dataclasses.replace(t, round=r) for t in _one_round(seconds, vector_sizes)]
    return out


#: Reacher-v5's integration settings (MuJoCo timestep 0.01 s, frame_skip 2) for the two-link
TWO_LINK = (
    "two_link_planar, 2 x 0.01 s (Reacher-v5's)",
    {"robot": "two_link_planar", "sim_dt": 0.01, "frame_skip": 2},
)
PUMA = ("puma560, defaults", {"robot": "puma560"})


def _one_round(seconds: float, vector_sizes: tuple[int, ...]) -> list[EnvTiming]:
    """One round, the rows in table order. Each ratio target's two envs (the two-link's single env
    and Reacher-v5's; the two-link at the largest size and Reacher-v5's ``SyncVectorEnv(64)``)
    are timed side by side (:func:`_time_side_by_side`); the rest one after the other."""
    import armgym.envs  # noqa: F401

    try:
        import mujoco
    except ImportError:
        mujoco = None
    N = max(vector_sizes)

    def reach(kw: dict, n: int) -> Callable[[], gym.Env]:
        if n == 1:
            return lambda: gym.make("armgym/Reach-v0", **kw)
        return lambda: gym.make_vec(
            "armgym/Reach-v0", num_envs=n, vectorization_mode="vector_entry_point", **kw
        )

    def reacher(n: int) -> Callable[[], gym.Env]:
        if n == 1:
            return lambda: gym.make("Reacher-v5")
        return lambda: gym.make_vec("Reacher-v5", num_envs=n, vectorization_mode="sync")

    # (row, make) of every env, in table order; a row's peer is timed beside it where it has one
    timed: list[tuple[EnvTiming, Callable[[], gym.Env]]] = []
    peers: dict[int, int] = {}  # index in timed of an env -> index of the peer it is timed beside
    for label, kw in (TWO_LINK, PUMA):
        for n in (1, *vector_sizes):
            timed.append((EnvTiming("armgym/Reach-v0", label, n, 0.0), reach(kw, n)))
    # the tracking tasks with their defaults (the two-link), single and at the largest size: their
    # steps evaluate each env's path beside the physics
    for env_id in ("armgym/Track-v0", "armgym/Contact-v0"):
        timed.append((EnvTiming(env_id, "two_link_planar, defaults", 1, 0.0), lambda e=env_id: gym.make(e)))
        timed.append(
            (
                EnvTiming(env_id, "two_link_planar, defaults", N, 0.0),
                lambda e=env_id: gym.make_vec(e, num_envs=N, vectorization_mode="vector_entry_point"),
            )
        )
    if mujoco is not None:
        for n, setting in (
            (1, "MuJoCo, single"),
            (16, "MuJoCo, SyncVectorEnv"),
            (64, "MuJoCo, SyncVectorEnv"),
        ):
            timed.append((EnvTiming("Reacher-v5", setting, n, 0.0), reacher(n)))
        for ours, theirs in (((TWO_LINK[0], 1), 1), ((TWO_LINK[0], N), 64)):
            a = next(i for i, (t, _) in enumerate(timed) if (t.setting, t.num_envs) == ours)
            b = next(i for i, (t, _) in enumerate(timed) if t.env == "Reacher-v5" and t.num_envs == theirs)
            peers[a] = b
    try:
        import panda_gym  # noqa: F401

        timed.append(
            (EnvTiming("PandaReach-v3", "pybullet, single", 1, 0.0), lambda: gym.make("PandaReach-v3"))
        )
    except ImportError:
        pass
    rates: dict[int, float] = {}
    for i in range(len(timed)):  # a peer comes after its env in timed: it is timed beside it
        if i not in rates:
            group = [i, peers[i]] if i in peers else [i]
            rates.update(zip(group, _time_side_by_side([timed[k][1] for k in group], seconds), strict=True))
    return [dataclasses.replace(t, steps_per_s=rates[i]) for i, (t, _) in enumerate(timed)]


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
