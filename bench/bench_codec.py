"""Encoding plus decoding one sensor frame (target: median under 25 µs on the development machine).

Reference measured in the same run: the same frame through json.dumps + json.loads, a cost
every Python programmer knows.

    .venv/bin/python bench/bench_codec.py
"""

import json
import statistics
import sys

from timing import sample_us, summary

from protocol import SensorFrame, decode, encode

TARGET_US = 25.0


def main() -> int:
    frame = SensorFrame(4711, 123456789, 850, 1200, None, 1234, 150000, -148000, 0x01)

    def ours() -> None:
        decode(encode(frame)[:-1])

    as_dict = {f: getattr(frame, f) for f in frame.__slots__}

    def reference() -> None:
        json.loads(json.dumps(as_dict))

    codec = sample_us(ours, repeats=2000, inner=20)
    ref = sample_us(reference, repeats=2000, inner=20)
    median = statistics.median(codec)
    print(f"codec encode+decode sensor frame: {summary(codec)}")
    print(f"json dumps+loads (reference):     {summary(ref)}")
    print(f"ratio codec / json: {median / statistics.median(ref):.2f}")
    verdict = "PASS" if median < TARGET_US else "FAIL"
    print(f"target median < {TARGET_US} µs: {verdict} ({median:.2f} µs)")
    return 0 if verdict == "PASS" else 1


if __name__ == "__main__":
    sys.exit(main())
