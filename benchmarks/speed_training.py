"""``armgym speed training``: env steps per second of PPO training on Reach (the demo's agent, its
``configs/training/ppo.yaml`` settings, two-link arm) and where the time goes: the vector env's
steps, the rest of the rollout (policy forward passes, the rollout buffer, VecNormalize), and the
gradient updates. Measured inside ``armgym.agents.training.train`` with one SB3 callback; each
round is a fresh run of the same seed, rounds interleaved with nothing else.
"""

from __future__ import annotations

import tempfile
import time
from typing import Any

from armgym.benchmarks.rounds import format_spread, spread
from armgym.benchmarks.tables import markdown_table


def _timer_callback(record: dict[str, float]) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class Timer(BaseCallback):
        """Rollout time from SB3's rollout hooks; env time by timing the training VecEnv's
        ``step`` (SB3 calls it once per rollout step)."""

        def _on_training_start(self) -> None:
            env = self.training_env
            step = env.step

            def timed_step(actions):
                t0 = time.perf_counter()
                out = step(actions)
                record["env"] += time.perf_counter() - t0
                return out

            env.step = timed_step  # an instance attribute: SB3's collect_rollouts calls env.step
            record["start"] = time.perf_counter()

        def _on_rollout_start(self) -> None:
            self._t0 = time.perf_counter()

        def _on_rollout_end(self) -> None:
            record["rollout"] += time.perf_counter() - self._t0

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            record["total"] = time.perf_counter() - record["start"]
            del self.training_env.step  # the class's own again: the run saves (pickles) the env
            record["steps"] = float(self.num_timesteps)

    return Timer()


def one_run(timesteps: int, seed: int = 0) -> dict[str, float]:
    """Seconds in all, in env steps, in the rest of the rollouts and in the updates, and the steps."""
    from armgym.agents.training import TrainArgs, train

    record = {"env": 0.0, "rollout": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        args = TrainArgs(timesteps=timesteps, seed=seed, out=tmp, force=True, eval_freq=0, progress_bar=False)
        train(args, callbacks=[_timer_callback(record)])
    record["policy and buffer"] = record["rollout"] - record["env"]
    record["updates"] = record["total"] - record["rollout"]
    return record


def run(timesteps: int = 200_000, rounds: int = 3) -> list[dict[str, float]]:
    from tqdm import tqdm

    return [one_run(timesteps) for _ in tqdm(range(rounds), desc="speed training", unit="round")]


def format_table(rows: list[dict[str, float]]) -> str:
    rate = [r["steps"] / r["total"] for r in rows]
    cells = [["env steps/s of training", format_spread([x / 1e3 for x in rate], fmt="{:.1f}", suffix=" k")]]
    for part in ("env", "policy and buffer", "updates"):
        share = [100 * r[part] / r["total"] for r in rows]
        cells.append([f"share of time: {part}", format_spread(share, fmt="{:.0f}", suffix=" %")])
    env_rate = [r["steps"] / r["env"] for r in rows]
    cells.append(["env steps/s inside training (env time only)", f"{spread(env_rate)[0] / 1e3:,.0f} k"])
    return markdown_table(["PPO on armgym/Reach-v0 (two-link, ppo.yaml)", "median [min, max]"], cells, left=1)


def target_report(rows: list[dict[str, float]]) -> str:
    return "(no target: the speed issue asks for the rate and its breakdown)"
