"""`ugv monitor PORT`: print every message on the link, one per line, with the bad-line count."""

import argparse
import sys
import time
from typing import TextIO

from pi_controller.link.transport import DEFAULT_BAUD, open_port
from protocol import BASE, WITH_SIDE_RANGERS, MessageSet, StreamDecoder
from protocol.messages import Sender
from protocol.vectors import describe


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ugv monitor", description=__doc__)
    parser.add_argument("port", help="device path or pyserial URL (loop://, a pty, /dev/ttyACM0)")
    parser.add_argument("--baud", type=int, default=DEFAULT_BAUD)
    parser.add_argument("--raw", action="store_true", help="also print each raw line")
    parser.add_argument("--count", type=int, default=0,
                        help="stop after this many lines (0: run until interrupted)")
    parser.add_argument("--duration", type=float, default=0.0,
                        help="stop after this many seconds (0: no limit)")
    parser.add_argument("--side-rangers", action="store_true",
                        help="the firmware has the side ranger pair (message set 85D8: R lines)")
    return parser


def printable(line: bytes) -> str:
    """The raw line with non-printable bytes as \\xHH, so a terminal shows it safely."""
    return "".join(chr(b) if 0x20 <= b < 0x7F else f"\\x{b:02X}" for b in line)


def monitor(port, out: TextIO, raw: bool, count: int, duration_s: float,
            messages: MessageSet = BASE) -> StreamDecoder:
    """Read ``port`` until ``count`` lines or ``duration_s`` seconds, decoding in
    ``messages``; print as it goes."""
    reader = StreamDecoder(accept=messages.types_sent_by(Sender.FIRMWARE), messages=messages)
    start = time.monotonic()
    bad = 0
    while (not count or reader.lines < count) and \
            (not duration_s or time.monotonic() - start < duration_s):
        for received in reader.feed(port.read(port.in_waiting or 1)):
            stamp = f"{time.monotonic() - start:9.3f}"
            if raw:
                print(f"{stamp} << {printable(received.line)}", file=out)
            if received.message is not None:
                print(f"{stamp} {describe(received.message)}  [bad {bad}]", file=out)
            elif received.error is not None:
                bad += 1
                print(f"{stamp} !! {received.error}  [bad {bad}]", file=out)
            out.flush()
    return reader


def summary(reader: StreamDecoder) -> str:
    """One line: lines seen, messages, bad lines by reason."""
    reasons = ", ".join(f"{key} {n}" for key, n in sorted(reader.counters.items())
                        if key not in ("ok", "empty", "crlf"))
    return (f"lines {reader.lines}, messages {reader.counters['ok']}, "
            f"bad {reader.bad_lines}" + (f" ({reasons})" if reasons else ""))


def main(argv: list[str]) -> int:
    args = build_parser().parse_args(argv)
    with open_port(args.port, args.baud) as port:
        print(f"monitoring {args.port} at {args.baud} baud", file=sys.stderr, flush=True)
        try:
            reader = monitor(port, sys.stdout, args.raw, args.count, args.duration,
                             WITH_SIDE_RANGERS if args.side_rangers else BASE)
        except KeyboardInterrupt:
            return 0
    print(summary(reader), file=sys.stderr)
    return 0
