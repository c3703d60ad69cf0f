"""Small timing helpers shared by the benchmarks: medians of repeats, ratios."""

from __future__ import annotations

import statistics
import time


def median_and_best(fn, repeat: int = 5, number: int = 1) -> tuple[float, float]:
    """(median, best) wall time of ``fn()`` in seconds over ``repeat`` runs of ``number`` calls each."""
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - t0) / number)
    return statistics.median(samples), min(samples)


def median_time(fn, repeat: int = 5, number: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeat`` runs of ``number`` calls each."""
    return median_and_best(fn, repeat, number)[0]


def row(label: str, seconds_per_point: float, baseline: float | None = None) -> str:
    """One line of a benchmark table: time per point and the ratio to the baseline."""
    us = seconds_per_point * 1e6
    ratio = f"{baseline / seconds_per_point:10.1f}x" if baseline else " " * 11
    return f"  {label:<48} {us:12.4f} us/point {ratio}"
