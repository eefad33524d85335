"""Shared timing helpers of the benchmarks: medians and percentiles of repeated calls."""

import statistics
import time
from collections.abc import Callable


def sample_us(call: Callable[[], object], repeats: int, inner: int = 1) -> list[float]:
    """Run ``call`` ``inner`` times per sample, ``repeats`` samples; microseconds per call."""
    samples = []
    for _ in range(repeats):
        start = time.perf_counter_ns()
        for _ in range(inner):
            call()
        samples.append((time.perf_counter_ns() - start) / 1000.0 / inner)
    return samples


def percentile(samples: list[float], q: float) -> float:
    """The q-th percentile (0..100) of ``samples``."""
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, round(q / 100.0 * (len(ordered) - 1)))]


def summary(samples: list[float]) -> str:
    """``median X µs, p99 Y µs`` of samples in microseconds."""
    return f"median {statistics.median(samples):8.2f} µs, p99 {percentile(samples, 99):8.2f} µs"
