"""armgym.configs: the YAML data shipped with armgym (robots/, tasks/, training/), read through
:func:`read` so that names and paths resolve the same way everywhere."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def names(kind: str) -> list[str]:
    """Names of the ``kind`` ("robots", "tasks", "training") files shipped with armgym."""
    folder = resources.files("armgym.configs") / kind
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))


def read(kind: str, name_or_path: str | Path) -> tuple[str, str]:
    """(text, label) of a library file ``kind/NAME.yaml`` or of a path to a YAML file.

    A string ending in .yaml/.yml, containing a slash or naming an existing file is a path.
    ``FileNotFoundError`` lists the library names for an unknown name."""
    text = str(name_or_path)
    if text.endswith((".yaml", ".yml")) or "/" in text or Path(text).is_file():
        path = Path(text)
        if not path.is_file():
            raise FileNotFoundError(f"{kind[:-1] if kind.endswith('s') else kind} file not found: {path}")
        return path.read_text(), str(path)
    res = resources.files("armgym.configs") / kind / f"{text}.yaml"
    if not res.is_file():
        raise FileNotFoundError(f"unknown {kind[:-1]} {text!r}; library {kind}: {', '.join(names(kind))}")
    return res.read_text(), f"{text}.yaml"
