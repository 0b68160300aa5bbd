"""Soak: every robot in the native vector env under random actions, no non-finite value, every
observation inside its space. The slow version runs a million env steps in total."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics import library_robots
from armgym.envs.contact import ContactVectorEnv
from armgym.envs.reach import ReachVectorEnv
from armgym.envs.track import TrackVectorEnv


def soak(total_steps: int, num_envs: int = 64) -> dict[str, int]:
    counts = {"steps": 0, "numerical_errors": 0, "episodes": 0}
    robots = library_robots()
    per = total_steps // (len(robots) * 3 * num_envs)
    for cls in (ReachVectorEnv, TrackVectorEnv, ContactVectorEnv):
        for robot in robots:
            venv = cls(num_envs=num_envs, robot=robot, disturbance_std=(1.0, 0.1), randomize={"mass": 0.1})
            obs, _ = venv.reset(seed=1)
            rng = np.random.default_rng(0)
            for _ in range(per):
                obs, r, te, tr, info = venv.step(rng.uniform(-1.2, 1.2, (num_envs, venv.task.n)))
                assert np.isfinite(obs).all() and np.isfinite(r).all()
                assert venv.observation_space.contains(obs), (cls.__name__, robot)
                counts["numerical_errors"] += int(info["numerical_error"].sum())
                counts["episodes"] += int((te | tr).sum())
            counts["steps"] += per * num_envs
    return counts


def test_soak_short():
    counts = soak(60_000)
    assert counts["steps"] >= 50_000


@pytest.mark.slow
def test_soak_million_steps():
    counts = soak(1_000_000)
    assert counts["steps"] >= 990_000
