"""Task YAML files (``configs/tasks/NAME.yaml``): an env id and the constructor kwargs that differ
from its defaults. Read with a safe loader; unknown keys are errors."""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml


def library_tasks() -> list[str]:
    """Names of the task files shipped in ``armgym.configs/tasks``."""
    folder = resources.files("armgym.configs") / "tasks"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_task(name_or_path: str | Path) -> tuple[str, dict[str, Any]]:
    """(env id, kwargs) of a library task name or a path to a task YAML file."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")):
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"task file not found: {path}")
        raw, label = path.read_text(), str(path)
    else:
        res = resources.files("armgym.configs") / "tasks" / f"{text}.yaml"
        if not res.is_file():
            raise FileNotFoundError(f"unknown task {text!r}; library tasks: {', '.join(library_tasks())}")
        raw, label = res.read_text(), f"{text}.yaml"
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
