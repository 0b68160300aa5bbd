"""Interleaved rounds: how every ``armgym speed`` benchmark summarises repeated measurements.

A benchmark times armgym and its peer once per round, the rounds one after the other in the same
process, so that a slow spell of the machine hits both. Each quantity is then reported as the
median over the rounds with its spread (min, max), and a target counts as met only when every round
meets it: a ratio that passes in one round and fails in the next is not met.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def spread(values: Sequence[float]) -> tuple[float, float, float]:
    """(median, min, max) of the per-round values."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        raise ValueError("spread needs at least one round")
    return float(np.median(v)), float(v.min()), float(v.max())


def format_spread(values: Sequence[float], fmt: str = "{:.2f}", suffix: str = "x") -> str:
    """'median [min, max]' with ``fmt`` and ``suffix`` after the median, e.g. '2.30x [2.22, 2.40]'."""
    med, lo, hi = spread(values)
    return f"{fmt.format(med)}{suffix} [{fmt.format(lo)}, {fmt.format(hi)}]"


def verdict(values: Sequence[float], need: float, at_most: bool = False) -> str:
    """'met' when every round's value is >= ``need`` (``at_most``: <= ``need``), else 'NOT met'
    with how many rounds missed."""
    v = np.asarray(values, dtype=float)
    miss = int(np.sum(v > need if at_most else v < need))
    return "met" if miss == 0 else f"NOT met ({miss} of {v.size} rounds miss)"
