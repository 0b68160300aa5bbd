"""Task YAML files (``configs/tasks/NAME.yaml``): an env id and the constructor kwargs that differ
from its defaults. Read with a safe loader; unknown keys are errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml

from armgym.configs import names, read


def library_tasks() -> list[str]:
    """Names of the task files shipped in ``armgym.configs/tasks``."""
    return names("tasks")


def load_task(name_or_path: str | Path) -> tuple[str, dict[str, Any]]:
    """(env id, kwargs) of a library task name or a path to a task YAML file."""
    raw, label = read("tasks", name_or_path)
    data = yaml.safe_load(raw)
    if not isinstance(data, dict) or set(data) - {"id", "kwargs"} or "id" not in data:
        raise ValueError(f"{label}: a task file has exactly the keys 'id' and 'kwargs'")
    kwargs = data.get("kwargs") or {}
    if not isinstance(kwargs, dict):
        raise ValueError(f"{label}: field 'kwargs' must be a mapping")
    import armgym.envs as envs

    if data["id"] not in envs.ENV_IDS:
        raise ValueError(f"{label}: field 'id': unknown env {data['id']!r}; ids: {sorted(envs.ENV_IDS)}")
    return data["id"], kwargs


def make_task(name_or_path: str | Path, **overrides: Any) -> gym.Env:
    """``gym.make`` of a task file, with keyword overrides."""
    env_id, kwargs = load_task(name_or_path)
    return gym.make(env_id, **{**kwargs, **overrides})
