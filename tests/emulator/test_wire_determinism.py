"""A seed replays: the same max-speed run with the same answers gives the same trace bytes."""

FAULTS = ("drop=0.005", "flip-rx=0.002", "jitter=0.004", "ranger-noecho=right@1-1.5")


def test_a_seed_gives_a_byte_identical_trace_twice(session):
    # a generous answer wait keeps the lock-step exact even when the responder thread is late
    first = session(*FAULTS, until_s=3.0, name="first", answer_wait_s=0.25)
    second = session(*FAULTS, until_s=3.0, name="second", answer_wait_s=0.25)
    assert len(first.trace.of_type("frame")) > 100
    assert first.summary["wire_tx"]["bytes_dropped"] > 0         # the faults did draw
    assert first.trace_path.read_bytes() == second.trace_path.read_bytes()
