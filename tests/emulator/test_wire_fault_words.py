"""Fault words as `ugv emulate --fault` takes them: what they mean, and clear errors."""

import math

import pytest

from hil_emulator import cli
from hil_emulator.faults import FaultError, FaultPlan, TimedFault


def test_words_build_the_plan():
    plan = FaultPlan.parse(["drop=0.01", "flip-rx=0.002", "latency-tx=0.05", "jitter=0.01",
                            "ranger-stuck=front@5-9", "compass@2", "vanish=2@10", "reset@12"])
    assert (plan.tx.drop, plan.rx.drop, plan.tx.flip, plan.rx.flip) == (0.01, 0.01, 0.0, 0.002)
    assert (plan.tx.latency_s, plan.rx.latency_s, plan.rx.jitter_s) == (0.05, 0.0, 0.01)
    assert plan.timed == (TimedFault("ranger-stuck", "front", 5.0, 9.0),
                          TimedFault("compass", None, 2.0, math.inf),
                          TimedFault("vanish", 2.0, 10.0, 12.0),
                          TimedFault("reset", None, 12.0, math.inf))


@pytest.mark.parametrize(("word", "message"), [
    ("drop", "a wire fault takes a value and no time"),
    ("drop=0.1@3", "a wire fault takes a value and no time"),
    ("drop=2", "must be a probability in 0..1"),
    ("latency=9", "must be 0..5 seconds"),
    ("flip=lots", "could not convert string to float"),
    ("smoke=1@2", "unknown fault 'smoke' (known: compass, drop,"),
    ("compass", "say when, e.g. compass@5"),
    ("ranger-stuck=middle@1", "ranger-stuck needs one of left, front, right"),
    ("encoder-stuck=front@1", "encoder-stuck needs one of left, right"),
    ("reset=3@1", "reset takes no value"),
    ("vanish=soon@1", "vanish needs a duration in seconds"),
    ("compass@5-3", "the end must come after the start"),
    ("DROP=0.1", "expected NAME[=VALUE][@T0[-T1]]"),
])
def test_bad_words_name_the_word_and_the_problem(word, message):
    with pytest.raises(FaultError) as caught:
        FaultPlan.parse(["drop=0.1", word])
    assert str(caught.value).startswith(f"fault {word!r}: ")
    assert message in str(caught.value)
    assert isinstance(caught.value, ValueError)


def test_the_command_line_reports_a_bad_fault_and_exits_1(capsys, tmp_path):
    assert cli.main(["lab", "--link", str(tmp_path / "tty"), "--fault", "vanish@3"]) == 1
    err = capsys.readouterr().err
    assert err == "ugv: error: fault 'vanish@3': vanish needs a duration in seconds\n"
    assert not (tmp_path / "tty").exists()
