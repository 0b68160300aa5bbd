"""Input checks shared by the public functions: one place that turns user input into float64
arrays and says clearly which argument is wrong and why."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def number(
    name: str,
    value: Any,
    low: float = -np.inf,
    high: float = np.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """A finite real number in the interval [low, high] (open at an end where asked), as float:
    ``TypeError`` for a non-number (bools included), ``ValueError`` naming ``name`` and the
    interval otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name} must be a number, got {value!r}")
    v = float(value)
    too_low = v <= low if low_open else v < low
    too_high = v >= high if high_open else v > high
    if not np.isfinite(v) or too_low or too_high:
        interval = f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        raise ValueError(f"{name} must be a finite number in {interval}, got {value!r}")
    return v


def positive(name: str, value: Any, high: float = np.inf) -> float:
    """A finite number in (0, high]."""
    return number(name, value, 0.0, high, low_open=True)


def as_float_array(x: ArrayLike, name: str, trailing: tuple[int, ...] = ()) -> NDArray[np.float64]:
    """Return ``x`` as a float64 array whose last dims are ``trailing``.

    Raises ``TypeError`` for non-numeric input (strings, objects, complex, bool) and
    ``ValueError`` naming ``name`` for a wrong trailing shape or a non-finite entry.
    """
    arr = np.asarray(x)
    if arr.dtype == np.bool_ or not (
        np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)
    ):
        raise TypeError(f"{name} must be a real numeric array, got dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    k = len(trailing)
    if arr.ndim < k or tuple(arr.shape[arr.ndim - k :]) != tuple(trailing):
        want = "(..., " + ", ".join(map(str, trailing)) + ")" if k else "(...)"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains NaN or inf")
    return arr


def broadcast_batch(
    *arrays: NDArray[np.float64], trailing: tuple[int, ...], names: tuple[str, ...] | None = None
) -> tuple[int, ...]:
    """Common leading (batch) shape of ``arrays``, each with ``trailing[i]`` trailing dims; a
    ``ValueError`` lists the shapes (each after its name, given ``names``) when they do not broadcast."""
    shapes = [a.shape[: a.ndim - t] for a, t in zip(arrays, trailing, strict=True)]
    try:
        return np.broadcast_shapes(*shapes)
    except ValueError as err:
        if names is None:
            raise ValueError(f"batch shapes do not broadcast: {shapes}") from err
        listed = ", ".join(f"{nm} {a.shape}" for a, nm in zip(arrays, names, strict=True))
        raise ValueError(f"batch shapes do not broadcast: {listed}") from err


class DynamicsError(FloatingPointError):
    """The dynamics could not be evaluated (B not positive definite or a non-finite result)."""


def finite_result(x: NDArray[np.float64], what: str) -> NDArray[np.float64]:
    """``x`` if every entry is finite, else :class:`DynamicsError` (the inputs overflowed)."""
    if not np.isfinite(x).all():
        raise DynamicsError(f"{what}: non-finite result (the inputs are too large to evaluate)")
    return x


def finite_products(fn):
    """Decorate a function that multiplies unconstrained inputs (products of matrices or
    quaternions): numpy's overflow warnings are silenced and a non-finite result is reported as
    :class:`DynamicsError` instead of returned."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with np.errstate(over="ignore", invalid="ignore"):
            out = fn(*args, **kwargs)
        return finite_result(out, fn.__name__)

    return wrapper
