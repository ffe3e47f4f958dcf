"""Repeated timings: every figure of the benchmark is a median over repeats, with its spread.

A single timing on a shared machine wanders by a factor of two; the median of several repeats does not, and the
minimum and maximum say how much the machine moved meanwhile. Figures compared with each other are measured
interleaved (one repeat of each, then the next), so a burst of load falls on all of them alike. Every timing is
the process's CPU time (:data:`clock`), not the wall time.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

__all__ = ["Spread", "clock", "interleaved", "ratio", "repeats_within"]

#: The benchmark's clock [s]: the process's CPU time. On a shared machine the wall time also holds the waits for a
#: core, which no change of the code moves (at load averages of 2 to 6 on 2 cores, wall-clock figures moved by 2x
#: from round to round); every timed call here runs on one thread, so on a quiet machine the two agree.
clock = time.process_time


@dataclass(frozen=True)
class Spread:
    """Median, minimum and maximum of repeated measurements of one figure (any unit).

    Attributes:
        median: the figure.
        min, max: the extremes over the repeats.
        n: how many repeats.
    """

    median: float
    min: float
    max: float
    n: int

    @classmethod
    def of(cls, values: Sequence[float]) -> Spread:
        """The spread of ``values`` (at least one)."""
        values = list(values)
        return cls(statistics.median(values), min(values), max(values), len(values))

    def scaled(self, factor: float) -> Spread:
        """The same spread in another unit (``factor`` > 0)."""
        return Spread(self.median * factor, self.min * factor, self.max * factor, self.n)

    def as_dict(self) -> dict:
        return {"median": self.median, "min": self.min, "max": self.max, "n": self.n}


def interleaved(fns: Mapping[str, Callable[[], float]], repeats: int, warmup: bool = True) -> dict[str, list[float]]:
    """Each function's own timings [s] over ``repeats`` rounds, one call of each per round, in order.

    Args:
        fns: name -> a function that runs once and returns the seconds it measured (so that set-up it does
            before its clock starts is not counted).
        repeats: rounds (>= 1).
        warmup: call each once before the first round, untimed (imports, caches, lazily built tables).
    """
    if warmup:
        for fn in fns.values():
            fn()
    out: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            out[name].append(fn())
    return out


def ratio(num: Sequence[float], den: Sequence[float]) -> Spread:
    """``num`` over ``den``, repeats measured in the same rounds: the median is the ratio of the medians, the
    extremes those of the per-round ratios (a round's two figures saw the same load)."""
    per_round = [a / b for a, b in zip(num, den, strict=True)]
    return Spread(statistics.median(num) / statistics.median(den), min(per_round), max(per_round), len(per_round))


def repeats_within(fn: Callable[[], object], budget: float, at_least: int, at_most: int) -> list[float]:
    """Times [s] (:data:`clock`) of calls of ``fn``: at least ``at_least``, then more while ``budget`` [s] of wall
    time lasts, at most ``at_most``."""
    times: list[float] = []
    start = time.perf_counter()
    while len(times) < at_most and (len(times) < at_least or time.perf_counter() - start < budget):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return times
