"""Wall-time measurements shared by the benchmarks and the notebooks: repeated calls."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

__all__ = ["call_times", "best_time", "median_time"]


def call_times(fn: Callable[[], object], repeat: int) -> list[float]:
    """Seconds of ``repeat`` calls of ``fn()`` (``time.perf_counter``)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return times


def best_time(fn: Callable[[], object], repeat: int = 5) -> float:
    """The fastest of ``repeat`` calls, in seconds."""
    return min(call_times(fn, repeat))


def median_time(fn: Callable[[], object], repeat: int) -> float:
    """The median of ``repeat`` calls, in seconds."""
    return float(np.median(call_times(fn, repeat)))
