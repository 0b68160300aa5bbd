"""Residual RL on top of the textbook laws: the learned policy's action is added, scaled and
bounded, to the action of an analytic baseline (which may run on a wrong model),

    a = a_baseline(obs) + scale * clip(a_policy, -1, 1),

so a zero policy is exactly the baseline (bit for bit) and the policy can move each joint's
torque at most ``scale`` (a fraction of its limit) away from it. The env then saturates the sum to
[-1, 1] as it does any action (counted in ``info["saturated"]``). The observation is the env's
own, so a residual run's model has the same spaces as any other.

- :class:`ResidualVectorEnv` wraps a native vector env for training (``armgym train --residual
  osc_ct:0.3``);
- :class:`ResidualEnv` does the same for a single env;
- :class:`ResidualPolicy` composes a baseline and a learned policy for evaluation on the plain
  env, with the same arithmetic (:func:`residual_action`).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from armgym.agents.baselines import baseline_class
from armgym.envs import checks

Array = NDArray[np.floating]
DEFAULT_SCALE = 0.25


def parse_residual(spec: str) -> tuple[str, float]:
    """``BASELINE[:MODEL_ERROR]`` -> (baseline name, model error); ``ValueError`` names the part."""
    name, _, err = str(spec).partition(":")
    baseline_class(name)  # an unknown baseline raises with the list of names
    if not err:
        return name, 0.0
    try:
        value = float(err)
    except ValueError:
        raise ValueError(f"residual {spec!r}: MODEL_ERROR must be a number, got {err!r}") from None
    return name, checks.number("residual model error", value, -0.9, 10.0)


def residual_action(base: Array, residual: Array, scale: float) -> NDArray[np.float32]:
    """a_base + scale * clip(residual, -1, 1), float32 like an env action."""
    r = np.clip(np.asarray(residual, dtype=np.float64), -1.0, 1.0).astype(np.float32)
    return (np.asarray(base, dtype=np.float32) + np.float32(scale) * r).astype(np.float32)


class ResidualPolicy:
    """``predict`` of baseline + scaled learned residual, SB3's signature; the policy state is
    (baseline state, learned policy state)."""

    def __init__(self, baseline: Any, learned: Any, scale: float = DEFAULT_SCALE) -> None:
        self.baseline, self.learned = baseline, learned
        self.scale = checks.positive("residual scale", scale, high=2.0)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        base_state, learned_state = (None, None) if state is None else state
        base, base_state = self.baseline.predict(observation, base_state, episode_start, deterministic)
        res, learned_state = self.learned.predict(observation, learned_state, episode_start, deterministic)
        return residual_action(base, res, self.scale), (base_state, learned_state)


class ResidualVectorEnv(gym.vector.VectorWrapper):
    """A native armgym vector env whose actions are residuals on ``baseline`` (a
    :data:`~armgym.agents.baselines.BASELINES` name or ``module:attribute``) with
    ``model_error``; ``info["baseline_action"]`` holds what the baseline commanded."""

    def __init__(self, env: Any, baseline: str, model_error: float = 0.0, scale: float = DEFAULT_SCALE):
        super().__init__(env)
        self.baseline = baseline_class(baseline)(env, model_error=model_error)
        self.scale = checks.positive("residual scale", scale, high=2.0)
        self._obs: np.ndarray | None = None
        self._state: Any = None
        self._start = np.ones(env.num_envs, dtype=bool)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs, self._state, self._start = obs, None, np.ones(self.num_envs, dtype=bool)
        return obs, info

    def step(self, actions):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        base, self._state = self.baseline.predict(self._obs, self._state, self._start)
        obs, reward, terminated, truncated, info = self.env.step(residual_action(base, actions, self.scale))
        info = {**info, "baseline_action": base, "_baseline_action": np.ones(self.num_envs, dtype=bool)}
        self._obs, self._start = obs, terminated | truncated
        return obs, reward, terminated, truncated, info


class ResidualEnv(gym.Wrapper):
    """:class:`ResidualVectorEnv` for a single armgym env."""

    def __init__(self, env: gym.Env, baseline: str, model_error: float = 0.0, scale: float = DEFAULT_SCALE):
        super().__init__(env)
        self.baseline = baseline_class(baseline)(env, model_error=model_error)
        self.scale = checks.positive("residual scale", scale, high=2.0)
        self._obs: np.ndarray | None = None
        self._state: Any = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs, self._state, self._start = obs, None, True
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        base, self._state = self.baseline.predict(self._obs, self._state, np.array([self._start]))
        obs, reward, terminated, truncated, info = self.env.step(residual_action(base, action, self.scale))
        self._obs, self._start = obs, terminated or truncated
        return obs, reward, terminated, truncated, {**info, "baseline_action": base}
