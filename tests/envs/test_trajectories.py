"""The tracking tasks' paths: the compiled evaluation (``kernels.tasks.path_references``, serial
and threaded) equals its numpy twin to round-off; velocity and acceleration are the time
derivatives of the position (central differences); every path starts at its start point."""

from __future__ import annotations

import numpy as np
import pytest

from armgym.dynamics.kernels import PARALLEL_MIN_BATCH
from armgym.envs.trajectories import KINDS, Paths


def _random_paths(N: int, seed: int) -> Paths:
    rng = np.random.default_rng(seed)
    paths = Paths.empty(N)
    for i in range(N):
        q, _ = np.linalg.qr(rng.normal(size=(3, 2)))
        paths.set(
            i,
            KINDS[i % len(KINDS)],
            rng.normal(size=3),
            q[:, 0],
            q[:, 1],
            rng.uniform(0.05, 1.0),
            rng.uniform(0.5, 8.0),
            rng.uniform(-np.pi, np.pi),
        )
    return paths


@pytest.mark.parametrize("N", [1, 7, PARALLEL_MIN_BATCH + 5])  # one thread, and numba's threads
def test_the_compiled_paths_equal_the_numpy_twin(N):
    paths = _random_paths(N, seed=N)
    rng = np.random.default_rng(1)
    # before the start, inside, at the line's end and after it, and exactly 0
    t = np.concatenate([rng.uniform(-1.0, 12.0, (N, 6)), np.zeros((N, 1)), paths.period[:, None]], axis=1)
    compiled = paths.evaluate_with_acceleration(t)
    reference = paths.evaluate_numpy(t)
    for got, want, what in zip(compiled, reference, ("position", "velocity", "acceleration"), strict=True):
        assert got.shape == want.shape == (N, t.shape[1], 3)
        scale = max(1.0, float(np.abs(want).max()))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * scale, err_msg=what)
    pos, vel = paths.evaluate(t)  # the tasks' two-output form is the same evaluation
    np.testing.assert_array_equal(pos, compiled[0])
    np.testing.assert_array_equal(vel, compiled[1])


@pytest.mark.parametrize("kind", KINDS)
def test_velocity_and_acceleration_are_the_time_derivatives_of_the_position(kind):
    paths = Paths.empty(1)
    u, v = np.array([0.6, 0.8, 0.0]), np.array([0.0, 0.0, 1.0])
    paths.set(0, kind, np.array([0.3, -0.2, 0.5]), u, v, 0.4, 2.0, 0.7)
    t = np.linspace(0.05, 1.95, 39)[None]  # inside the line's move, away from its ends
    h = 1e-5
    pos, vel, acc = paths.evaluate_with_acceleration(t)
    p_plus, v_plus, _ = paths.evaluate_with_acceleration(t + h)
    p_minus, v_minus, _ = paths.evaluate_with_acceleration(t - h)
    np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * h), atol=1e-8)
    np.testing.assert_allclose(acc, (v_plus - v_minus) / (2 * h), atol=1e-6)
    assert np.abs(vel).max() > 0.1 and np.abs(acc).max() > 0.1  # the check is not vacuous


def test_every_path_starts_at_its_start_point_and_the_line_rests_after_its_move():
    paths = _random_paths(30, seed=3)
    pos, vel, acc = paths.evaluate_with_acceleration(np.zeros((30, 1)))
    np.testing.assert_allclose(pos[:, 0], paths.start, atol=1e-15)
    line = paths.kind == KINDS.index("line")
    later = paths.evaluate_with_acceleration(paths.period[:, None] * [[1.0, 1.5]])
    end = paths.start + paths.size[:, None] * paths.u  # s(1) = 1: the line's full length along u
    np.testing.assert_allclose(later[0][line, 0], end[line], atol=1e-14)
    np.testing.assert_allclose(later[0][line, 1], end[line], atol=1e-14)
    assert np.all(later[1][line] == 0.0) and np.all(later[2][line] == 0.0)
    assert np.all(vel[line] == 0.0)  # at rest at its start too


def test_times_of_the_wrong_shape_are_refused_by_name():
    with pytest.raises(ValueError, match=r"t must have shape \(3, K\)"):
        Paths.empty(3).evaluate_with_acceleration(np.zeros((2, 4)))


def test_the_kernels_path_kinds_are_the_envs():
    from armgym.dynamics.kernels import tasks

    assert [tasks.PATH_CIRCLE, tasks.PATH_FIGURE_EIGHT, tasks.PATH_LINE] == [
        KINDS.index(k) for k in ("circle", "figure_eight", "line")
    ]
