"""Success rates and their Wilson intervals, tallies and the worst-run order."""

import pytest

from lab.sweep.stats import tally, wilson_interval, worst


@pytest.mark.parametrize(("successes", "trials", "low", "high"), [
    (8, 10, 0.4902, 0.9433),     # Wilson score interval, z = 1.96: textbook values
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    (50, 100, 0.4038, 0.5962),
    (1, 1000, 0.000177, 0.005643),
])
def test_wilson_interval_known_values(successes: int, trials: int, low: float,
                                      high: float) -> None:
    lo, hi = wilson_interval(successes, trials)
    assert lo == pytest.approx(low, abs=6e-5) and hi == pytest.approx(high, abs=6e-5)


def test_wilson_interval_without_trials_and_bad_counts() -> None:
    assert wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="successes <= trials"):
        wilson_interval(3, 2)


def row(case: str, outcome: str, at_fault=None, clearance=0.2, ratio=1.1,
        kind="static") -> dict:
    contact = None if at_fault is None else {"kind": kind, "at_fault": at_fault}
    return {"case": case, "family": "room", "navigator": "switch", "outcome": outcome,
            "at_fault": at_fault, "contact": contact, "min_clearance_m": clearance,
            "path_ratio": ratio}


ROWS = [row("a", "success", clearance=0.30, ratio=1.05), row("b", "success", ratio=1.25),
        row("c", "collision", True, 0.0), row("d", "collision", False, 0.0),
        row("e", "collision", True, 0.0, kind="mover"), row("f", "timeout", clearance=0.05),
        row("g", "gave_up", clearance=0.1), row("h", "error", clearance=None, ratio=None)]


def test_tally_splits_collisions_by_fault() -> None:
    t = tally(ROWS)
    assert (t.runs, t.successes, t.collisions_at_fault, t.collisions_not_at_fault) == (8, 2, 2, 1)
    assert t.collisions_at_fault_movers == 1
    assert (t.timeouts, t.gave_up, t.errors) == (1, 1, 1)
    assert t.success_rate == 0.25 and t.interval == wilson_interval(2, 8)
    assert t.median_path_ratio == pytest.approx(1.15)
    assert t.median_clearance_m == pytest.approx(0.05)  # of 0.3 0.2 0 0 0 0.05 0.1


def test_worst_runs_are_at_fault_contacts_first() -> None:
    assert [r["case"] for r in worst(ROWS, 5)] == ["c", "e", "d", "h", "f"]
