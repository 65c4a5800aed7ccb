"""`speed_ref_us` of every bench: a fixed reference workload (`sum(range(1000))`, as `python -m timeit`
runs it) timed in the same run, so figures from busy and quiet minutes can be compared."""

from __future__ import annotations

import timeit


def speed_ref_us(repeat: int = 5, number: int = 2000) -> float:
    """The best of `repeat` timings of `sum(range(1000))` [µs per loop]."""
    return min(timeit.repeat("sum(range(1000))", repeat=repeat, number=number)) / number * 1e6
