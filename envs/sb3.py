"""A native armgym vector env as a Stable-Baselines3 ``VecEnv``, for training without copies of
single envs: one batched dynamics call per step for all environments.

Semantics are SB3's (same as ``DummyVecEnv``): ``step_wait`` returns the reset observation of an
env whose episode ended, with the last one in ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` set for truncations; ``seed(s)`` seeds env i with s + i at the
next ``reset``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvObs, VecEnvStepReturn

from armgym.envs.base import ArmVectorEnv


class SB3VecEnv(VecEnv):
    """Wrap an :class:`~armgym.envs.base.ArmVectorEnv` (or ``gym.make_vec`` of an armgym id)."""

    def __init__(self, venv: ArmVectorEnv) -> None:
        inner = getattr(venv, "unwrapped", venv)
        if not isinstance(inner, ArmVectorEnv):
            raise TypeError(f"SB3VecEnv wraps an armgym native vector env, got {type(venv).__name__}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        seeds = None if self._seeds[0] is None else [int(s) for s in self._seeds]
        options = self._options[0] if self._options[0] else None
        obs, _ = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs", "final_info")]
        # one column per key, converted once (tolist: Python scalars, as .item() gives; rows of a
        # per-env array stay arrays): per env and key this cost about 1 us, 5 ms a step at 512 envs
        columns = [info[k].tolist() if np.ndim(info[k]) == 1 else list(info[k]) for k in keys]
        infos: list[dict[str, Any]] = [
            dict(zip(keys, row, strict=True)) for row in zip(*columns, strict=True)
        ]
        for i, flag in enumerate((truncated & ~terminated).tolist()):
            infos[i]["TimeLimit.truncated"] = flag
        if dones.any():
            final = info["final_obs"]
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = final[i]
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(self.venv, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    def _indices(self, indices: Any) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
