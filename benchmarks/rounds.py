"""Interleaved rounds: how every ``armgym speed`` benchmark summarises repeated measurements.

A benchmark times armgym and its peer once per round, the rounds one after the other in the same
process, so that a slow spell of the machine hits both. Each quantity is then reported as the
median over the rounds with its spread (min, max), and a target counts as met only when every round
meets it: a ratio that passes in one round and fails in the next is not met. Within a round, the
implementations a ratio compares are timed in turns (:func:`in_turns`).
"""

from __future__ import annotations

import timeit
from collections.abc import Callable, Sequence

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


def in_turns(fns: Sequence[Callable[[], object]], block_seconds: float, blocks: int) -> list[float]:
    """Seconds per call of each of ``fns``, timed in turns so that a change of the machine's speed
    hits them alike: each is warmed up and sized to blocks of about ``block_seconds`` (timeit's
    autorange: the calls doubled until a block takes that long), then ``blocks`` blocks of each
    in turns (A B A B ...); each keeps its fastest block, sizing included, which a busy spell
    cannot make look faster. :mod:`timeit` turns garbage collection off while timing, for every
    implementation alike."""
    timers, calls, best = [], [], []
    for fn in fns:
        fn()  # warm up (compilation, caches)
        timer = timeit.Timer(fn)
        n = 1
        while True:
            elapsed = timer.timeit(n)
            if elapsed > block_seconds or n > 1e6:
                break
            n *= 2
        timers.append(timer)
        calls.append(n)
        best.append(elapsed)
    for _ in range(blocks):
        for k, timer in enumerate(timers):
            best[k] = min(best[k], timer.timeit(calls[k]))
    return [b / n for b, n in zip(best, calls, strict=True)]
