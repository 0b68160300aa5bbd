"""Shared fixtures: every library robot, seeded random states inside the joint limits."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings

from armgym.dynamics import RobotModel, library_robots, load_robot

ROBOTS = library_robots()

# `make test` and CI run the fuzz tests on a fixed example sequence (reproducible);
# `make fuzz` (HYPOTHESIS_PROFILE=fuzz) explores with random seeds and more examples
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("fuzz", derandomize=False, max_examples=1000, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def random_q(model: RobotModel, rng: np.random.Generator, batch: tuple[int, ...] = ()) -> np.ndarray:
    """Uniform joint positions inside the limits (revolute ranges capped at +-pi)."""
    lo, hi = model.position_limits[:, 0], model.position_limits[:, 1]
    lo = np.where(model.revolute, np.maximum(lo, -np.pi), lo)
    hi = np.where(model.revolute, np.minimum(hi, np.pi), hi)
    return rng.uniform(lo, hi, batch + (model.n,))


def random_state(model: RobotModel, rng: np.random.Generator, batch: tuple[int, ...] = ()):
    """(q, qd, qdd) with speeds on the scale of the velocity limits."""
    q = random_q(model, rng, batch)
    scale = np.minimum(model.velocity_limits, 3.0)
    qd = rng.normal(size=batch + (model.n,)) * scale
    qdd = rng.normal(size=batch + (model.n,)) * 2 * scale
    return q, qd, qdd


@pytest.fixture(params=ROBOTS)
def robot(request) -> RobotModel:
    return load_robot(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
