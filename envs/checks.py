"""Checks of env constructor arguments: one place that says which argument is wrong and what it
may be. Each returns the value converted (float, int, array) or raises ``ValueError`` (a value
out of range, NaN, inf) or ``TypeError`` (a wrong type) naming the argument."""

from __future__ import annotations

import inspect
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

# one check of a number for the whole package, shared with armgym.dynamics
from armgym.dynamics._validate import number, positive  # noqa: F401


def integer(name: str, value: Any, low: int = 1, high: int = 10**9) -> int:
    """An integer (not a bool, not a float) in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name} must be an integer, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def choice(name: str, value: Any, allowed: Iterable[str]) -> str:
    allowed = tuple(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def mapping(name: str, value: Any) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise TypeError(f"{name} must be a mapping, got {value!r}")
    return value


def vector(
    name: str, value: Any, size: int, low: float = -np.inf, high: float = np.inf
) -> NDArray[np.float64]:
    """A finite real array of shape (size,) with entries in [low, high] (a number broadcasts)."""
    try:
        arr = np.asarray(value)
    except ValueError:  # ragged nesting
        arr = np.asarray(None)
    numeric = np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    if arr.dtype == np.bool_ or not numeric:
        raise TypeError(f"{name} must be a number or {size} numbers, got {value!r}")
    if arr.ndim == 0:
        arr = np.full(size, arr)
    if arr.shape != (size,):
        raise ValueError(f"{name} must be a number or {size} numbers, got shape {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)) or np.any(arr < low) or np.any(arr > high):
        raise ValueError(f"{name} must be finite and in [{low:g}, {high:g}], got {value!r}")
    return arr


def steps(name: str, value: Any) -> NDArray[np.float64]:
    """A non-empty sequence of integer step counts >= 1 (preview offsets)."""
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        raise TypeError(f"{name} must be a sequence of integers >= 1, got {value!r}")
    items = list(value)
    if not items:
        raise ValueError(f"{name} must be a non-empty sequence of integers >= 1, got {value!r}")
    return np.array([integer(f"{name}[{i}]", k, 1, 10**6) for i, k in enumerate(items)], dtype=float)


def accepted_arguments(*functions: Any) -> list[str]:
    """The keyword names the functions take, in order (``self``, ``num_envs`` and ``**`` left out)."""
    names: list[str] = []
    for f in functions:
        for p in inspect.signature(f).parameters.values():
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in ("self", "num_envs"):
                if p.name not in names:
                    names.append(p.name)
    return names
