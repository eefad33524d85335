"""Statistics of sweep results: success rates with Wilson score intervals, per-group tallies."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass

Z_95 = 1.959963984540054
"""Standard normal quantile for a two-sided 95 % interval."""


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval (low, high) of a binomial proportion; (0, 1) without trials.

    centre = (p + z²/2n) / (1 + z²/n), half-width = z/(1 + z²/n) · √(p(1 − p)/n + z²/4n²),
    with p = successes / trials (Wilson 1927). Unlike p ± z√(p(1 − p)/n) it stays inside
    [0, 1] and does not collapse to a point at 0 or n successes.
    """
    if not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials, got {successes} of {trials}")
    if trials == 0:
        return 0.0, 1.0
    n, p, z2 = trials, successes / trials, z * z
    denominator = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class Tally:
    """Outcomes of one group of runs (a family under one navigator)."""

    runs: int
    successes: int
    collisions_at_fault: int
    collisions_at_fault_movers: int  # of the at-fault ones, those with a mover
    collisions_not_at_fault: int
    timeouts: int
    gave_up: int
    errors: int
    median_clearance_m: float
    median_path_ratio: float

    @property
    def success_rate(self) -> float:
        """Share of runs that reached the goal without contact (nan without runs)."""
        return self.successes / self.runs if self.runs else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        """95 % Wilson interval of the success rate."""
        return wilson_interval(self.successes, self.runs)


def _median(values: list[float]) -> float:
    values = sorted(values)
    if not values:
        return math.nan
    mid = len(values) // 2
    return values[mid] if len(values) % 2 else 0.5 * (values[mid - 1] + values[mid])


def tally(rows: Iterable[dict]) -> Tally:
    """Count the outcomes of ``rows``; the path-ratio median is over successful runs."""
    rows = list(rows)
    outcomes = Counter(r["outcome"] for r in rows)
    collisions = [r for r in rows if r["outcome"] == "collision"]
    at_fault = [r for r in collisions if r["at_fault"]]
    return Tally(
        runs=len(rows), successes=outcomes["success"], collisions_at_fault=len(at_fault),
        collisions_at_fault_movers=sum(1 for r in at_fault if r["contact"]["kind"] == "mover"),
        collisions_not_at_fault=len(collisions) - len(at_fault), timeouts=outcomes["timeout"],
        gave_up=outcomes["gave_up"], errors=outcomes["error"],
        median_clearance_m=_median([r["min_clearance_m"] for r in rows
                                    if r["min_clearance_m"] is not None]),
        median_path_ratio=_median([r["path_ratio"] for r in rows
                                   if r["outcome"] == "success"]),
    )


def by_navigator(rows: Iterable[dict]) -> dict[str, list[dict]]:
    """Rows by navigator over all families, in order of first appearance."""
    out: dict[str, list[dict]] = {}
    for row in rows:
        out.setdefault(row["navigator"], []).append(row)
    return out


def groups(rows: Iterable[dict]) -> dict[tuple[str, str], list[dict]]:
    """Rows by (family, navigator), in order of first appearance."""
    out: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        out.setdefault((row["family"], row["navigator"]), []).append(row)
    return out


SEVERITY = {"collision": 0, "error": 1, "timeout": 2, "gave_up": 3, "success": 4}


def worst(rows: Iterable[dict], count: int) -> list[dict]:
    """The ``count`` worst runs: at-fault contacts, other contacts, errors, timeouts,
    give-ups, then successes; within each, the smallest clearance first."""

    def badness(row: dict) -> tuple:
        return (SEVERITY[row["outcome"]], not row["at_fault"],
                row["min_clearance_m"] if row["min_clearance_m"] is not None else math.inf,
                row["case"], row["navigator"])

    return sorted(rows, key=badness)[:count]
