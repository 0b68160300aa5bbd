"""Baselines that fail on purpose, for the sweep tests (imported by Ray workers by module name:
the tests put this folder on the workers' PYTHONPATH)."""

from __future__ import annotations

from pathlib import Path

from armgym.agents.baselines import PDGravity


class FailOnce(PDGravity):
    """PD + gravity that raises the first time it is built (the marker file remembers)."""

    def __init__(self, env, model_error: float = 0.0, marker: str = "") -> None:
        if not Path(marker).exists():
            Path(marker).write_text("failed once")
            raise RuntimeError("injected failure (first attempt)")
        super().__init__(env, model_error)


class AlwaysFails(PDGravity):
    def __init__(self, env, model_error: float = 0.0) -> None:
        raise RuntimeError("injected failure (every attempt)")
