"""Shared fixtures: every library robot, seeded random states inside the joint limits."""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import settings

from armgym.dynamics import Link, RobotModel, library_robots, load_robot, rpy_to_matrix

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


def random_arm(rng: np.random.Generator, convention: str = "standard") -> RobotModel:
    """A random DH arm: 2-7 joints, a third of them prismatic, any alpha, rotated inertias,
    rotors (spin inertia and gear ratio; no rotor mass, which URDF folds into the links) and
    viscous and Coulomb friction."""
    links = []
    for _ in range(int(rng.integers(2, 8))):
        prismatic = rng.random() < 0.3
        R = rpy_to_matrix(rng.uniform(-np.pi, np.pi, 3))
        moments = np.sort(rng.uniform(0.01, 0.05, 3))
        moments[2] = min(moments[2], moments[0] + moments[1])  # the largest within the triangle
        links.append(
            Link(
                joint="prismatic" if prismatic else "revolute",
                a=float(rng.uniform(-0.3, 0.3)),
                alpha=float(rng.choice([0.0, np.pi / 2, -np.pi / 2, rng.uniform(-np.pi, np.pi)])),
                d=float(rng.uniform(-0.2, 0.3)),
                theta=float(rng.uniform(-np.pi, np.pi)),
                mass=float(rng.uniform(0.5, 3.0)),
                com=rng.uniform(-0.1, 0.1, 3),
                inertia=R @ np.diag(moments) @ R.T,
                motor_inertia=float(rng.uniform(1e-5, 1e-4)),
                gear_ratio=float(rng.uniform(10, 100)),
                viscous=float(rng.uniform(0.0, 0.5)),
                coulomb=float(rng.uniform(0.0, 0.5)),
                position_limits=np.array([-0.3, 0.3] if prismatic else [-2.0, 2.0]),
                velocity_limit=3.0,
                torque_limit=100.0,
            )
        )
    return RobotModel(name="random_arm", links=tuple(links), convention=convention, source="test")


@pytest.fixture(params=ROBOTS)
def robot(request) -> RobotModel:
    return load_robot(request.param)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


#: the benchmark's held-out episodes (sweeps, `armgym baselines`): 4 blocks of 16 seeded episodes
HELD_OUT_BLOCKS = (1_000_000, 1_001_000, 1_002_000, 1_003_000)


def held_out(factory, env_id: str, env_kwargs: dict | None = None) -> dict[str, np.ndarray]:
    """Per-episode metrics of ``factory``'s policy on the benchmark's 64 held-out episodes, the
    ones every sweep row and README number is measured on."""
    from armgym.agents.evaluation import evaluate_episodes

    return evaluate_episodes(factory, env_id, env_kwargs, 16, HELD_OUT_BLOCKS)
