"""What every bench reports beside its figures: `speed_ref_us`, a fixed reference workload (`sum(range(1000))`, as
`python -m timeit` runs it) timed at the start and at the end of the same run, so figures from busy and quiet
minutes can be compared; and the best-of-N timing of the benches that time a fixed piece of work."""

from __future__ import annotations

import gc
import time
import timeit
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

SPEED_REF_WORK = "sum(range(1000))"
DEFAULT_BEST_OF = 3  # runs of each timed row of `bench collision` and `bench ladpp` (their --repeat)

T = TypeVar("T")


def speed_ref_us(repeat: int = 5, number: int = 2000) -> float:
    """The best of `repeat` timings of `sum(range(1000))` [µs per loop]."""
    return min(timeit.repeat(SPEED_REF_WORK, repeat=repeat, number=number)) / number * 1e6


@dataclass
class SpeedRef:
    """The speed reference measured when made (the bench's start) and by `finish` (its end)."""

    start_us: float = field(default_factory=speed_ref_us)
    end_us: float | None = None

    def finish(self) -> SpeedRef:
        self.end_us = speed_ref_us()
        return self

    def both(self) -> list[float]:
        return [self.start_us] + ([] if self.end_us is None else [self.end_us])

    def fields(self) -> dict[str, float | list[float]]:
        """The JSON keys of every bench: `speed_ref_us` (the faster of the two) and `speed_ref_us_both`."""
        return {"speed_ref_us": min(self.both()), "speed_ref_us_both": self.both()}

    def line(self) -> str:
        """The console line of every bench."""
        both = " / ".join(f"{us:.1f}" for us in self.both())
        return f"speed reference: {SPEED_REF_WORK} {min(self.both()):.1f} µs (best of 5; start / end {both})"


def best_of(fn: Callable[[], T], n: int) -> tuple[T, float]:
    """fn's last result and its fastest wall time [s] over n >= 1 runs (garbage collected before each)."""
    best, out = float("inf"), None
    for _ in range(max(1, n)):
        gc.collect()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best
