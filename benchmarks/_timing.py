"""Shared timing helpers of the benchmarks: wall and CPU time of a call, best of a few.

On a shared, noisy machine prefer CPU time (:func:`cpu_of`, :func:`best_cpu_of`): it does
not count the time other processes hold the cores. Interleave the variants (one call of
each per round) and keep each variant's best, so machine load hits all alike.
"""

from __future__ import annotations

import time


def best_of(fn, repeats: int = 3):
    """``(seconds, result)``: the fastest wall time of ``repeats`` calls and the last result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def cpu_of(fn):
    """``(seconds, result)``: the CPU time (this process, all threads) of one call of ``fn``."""
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def best_cpu_of(fn, repeats: int = 3):
    """``(seconds, result)``: the least CPU time of ``repeats`` calls and the last result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        seconds, out = cpu_of(fn)
        best = min(best, seconds)
    return best, out
