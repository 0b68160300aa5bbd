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


@pytest.mark.parametrize("robot", library_robots())
def test_energy_bookkeeping_adds_up(robot):
    """Work done by the (step-constant) torques, tau . dq, equals the change of mechanical energy
    plus what friction dissipated, integral of qd . F(qd) dt (trapezoid), over a long random run."""
    from armgym.dynamics import friction_torque, total_energy

    N, steps, dt = 8, 1500, 1e-3
    venv = ReachVectorEnv(num_envs=N, robot=robot, sim_dt=dt, frame_skip=1, integrator="rk4")
    venv.reset(seed=2)
    ph = venv.task.physics
    m = ph.model
    rng = np.random.default_rng(1)
    E0 = total_energy(m, ph.q, ph.qd)
    work = np.zeros(N)
    dissipated = np.zeros(N)
    a = rng.uniform(-0.3, 0.3, (N, m.n))
    for k in range(steps):
        if k % 50 == 0:
            a = rng.uniform(-0.3, 0.3, (N, m.n))
        q0, qd0 = ph.q.copy(), ph.qd.copy()
        venv.task.step(a)  # the task step: no autoreset, so the energy account is continuous
        work += np.sum(ph.command(a) * (ph.q - q0), axis=-1)
        p0 = np.sum(qd0 * friction_torque(m, qd0), axis=-1)
        p1 = np.sum(ph.qd * friction_torque(m, ph.qd), axis=-1)
        dissipated += 0.5 * dt * (p0 + p1)
    dE = total_energy(m, ph.q, ph.qd) - E0
    scale = np.abs(work) + np.abs(dE) + dissipated + 1.0
    assert np.all(dissipated >= 0)
    # measured: below 1e-4 of the scale without Coulomb stops, 7e-4 on the PUMA's (trapezoid error)
    np.testing.assert_array_less(np.abs(work - dE - dissipated), 3e-3 * scale)
