"""Fuzzing the orientation functions and the envs' action handling."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import armgym.envs  # noqa: F401
from armgym.dynamics import (
    axis_angle_to_matrix,
    euler_zyz_to_matrix,
    matrix_to_axis_angle,
    matrix_to_euler_zyz,
    matrix_to_quaternion,
    matrix_to_rpy,
    quaternion_to_matrix,
    rpy_to_matrix,
)
from armgym.envs import ENV_IDS

values = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([np.nan, np.inf, -np.inf, 1e300]))


@settings(max_examples=100, deadline=None)
@given(hnp.arrays(np.float64, st.sampled_from([(3,), (2, 3), (4,), (3, 3), (2, 3, 3)]), elements=values))
def test_orientation_functions_fuzz(x):
    for fn in (
        euler_zyz_to_matrix,
        rpy_to_matrix,
        matrix_to_euler_zyz,
        matrix_to_rpy,
        matrix_to_quaternion,
        matrix_to_axis_angle,
        quaternion_to_matrix,
    ):
        try:
            out = fn(x)
        except (ValueError, TypeError) as err:
            assert any(name in str(err) for name in ("phi", "rpy", "R", "Q", "must have shape")), str(err)
            continue
        outs = out if isinstance(out, tuple) else (out,)
        assert all(np.isfinite(o).all() for o in outs)
    try:
        axis_angle_to_matrix(x[..., :3] if x.shape[-1] >= 3 else x, 0.3)
    except (ValueError, TypeError) as err:
        assert "axis" in str(err)


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_env_actions_fuzz(env_id, data):
    env = gym.make(env_id, robot="puma560").unwrapped
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        shape = data.draw(st.sampled_from([(6,), (6,), (6,), (5,), (1, 6), ()]))
        action = data.draw(hnp.arrays(np.float64, shape, elements=values))
        valid = shape == (6,) and np.isfinite(action).all()
        if not valid:
            with pytest.raises(ValueError, match="action"):
                env.step(action)
            continue
        obs, r, te, tr, info = env.step(action)
        assert np.isfinite(obs).all() and np.isfinite(r) and env.observation_space.contains(obs)
        assert info["saturated"] == int(np.sum(np.abs(action) > 1.0))
        if te or tr:
            env.reset()
