"""Firmware in the loop: the real ELF under the simavr harness, fed from the emulator's plant.

The harness (arduino_firmware/tools/simavr/fil.c, built by ``make -C arduino_firmware simavr``)
runs the ELF a user flashes, owns the pty the controller opens and exchanges one fixed-size
record pair per step with this world over a socketpair (arduino_firmware/tools/simavr/
CHANNEL.md). Here the Rig's firmware *model* is replaced by the firmware itself; everything
physical is the emulator's own: the :class:`~hil_emulator.plant.Plant` (vehicle, motors,
Sabertooth, world, sensors) and the sensor fault switches.

Per step (``step_s``, default 1 ms of simulated time), :class:`FirmwareWorld`:

1. writes the world record: for each HC-SR04 what it measures now (its cone, noise and maximum
   range from the scenario, :meth:`~hil_emulator.sensors.Rangers.sample`; 0 = nothing heard),
   the side pair's too when the scenario fits it (``[sensors.ranger] side``; 0 otherwise),
   the CMPS03 heading register (offset, hard iron, noise; a compass fault clears the compass
   bit, so the part NACKs), the encoder totals from the wheels' rotation;
2. reads the output record: the pulse widths the firmware commands go to the Sabertooth model,
   and the plant advances one step under them;
3. for every sensor frame the firmware sent during the step, writes a ``frame`` trace record
   with the frame's own ``seq`` and the plant's ground truth, as the Python emulator does, so
   ugv/outcome.py summarises either run.

Sensor faults (ranger-stuck, ranger-noecho, compass, encoder-stuck) switch the plant's
SensorFaults as in the Rig. Wire faults, ``vanish`` and ``reset`` act on the cable or on the
firmware model, which this mode does not have, and ``echo-stuck-high`` has no form on the
channel (0 is a clean no-echo): :func:`check_faults` refuses them.

Pacing is the harness': ``realtime`` holds each step to the wall clock; ``lockstep`` (``--speed
max``) runs each step as soon as the world has answered. The controller on the pty is not waited
for in lockstep (its bytes are invisible here); a run is faithful while it is not much faster
than real time, which on this machine it is not (bench/bench_firmware_loop.py).
"""

from __future__ import annotations

import math
import os
import socket
import struct
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

from hil_emulator.faults import FaultError, FaultPlan
from hil_emulator.plant import Plant
from hil_emulator.rig import fault_schedule
from hil_emulator.scenario import Scenario
from hil_emulator.sensors import RANGERS, SIDE_RANGERS
from hil_emulator.trace import TraceWriter
from hil_emulator.wire import WireFaults
from pi_controller.errors import UGVError
from protocol import Hello, StreamDecoder
from protocol.messages import Sender, types_sent_by

WORLD = struct.Struct("<I3HHIiiI2H")
"""World record, world → harness, 32 bytes (CHANNEL.md)."""
OUT = struct.Struct("<IHHQ2I2IHHI")
"""Output record, harness → world, 40 bytes (CHANNEL.md)."""

FIRMWARE_DIR = Path(__file__).resolve().parents[1] / "arduino_firmware"
HARNESS = FIRMWARE_DIR / "build" / "simavr" / "fil"
"""Where ``make -C arduino_firmware simavr`` puts the harness."""
BUILD_HINT = "make -C arduino_firmware simavr"
BOARDS = ("uno", "mega")
AVR_ARCH = {"uno": 5, "mega": 6}
"""Each board's AVR architecture number, as the ELF header's ``e_flags`` carry it."""
ELF_HEADER = struct.Struct("<4sBB12xH16xI")
"""The ELF header's magic, class, byte order, machine and flags (32-bit little-endian)."""
EM_AVR = 83
EF_AVR_MACH = 0x7F
PACINGS = {"realtime": "realtime", "max": "lockstep"}
"""``--speed`` → the harness' ``--pacing``."""
STEP_S = 0.001
MAX_RANGE_CHANNEL_MM = 4000
"""The channel's largest distance; the HC-SR04 hears nothing farther."""
STOPPED_LINES = 4
"""The last lines of the harness' stderr an error shows (simavr repeats a crash's line)."""
HELLO_WAIT_S = 0.2
"""How long :func:`boot_hello` runs the firmware for its hello, s simulated (both builds of
both boards say it 4-5 ms after power-on)."""
NOT_APPLICABLE = {"vanish": "the pty belongs to the harness",
                  "reset": "the firmware's watchdog is its own",
                  "echo-stuck-high": "the channel has no held-high echo line"}


class FirmwareLoopError(UGVError, RuntimeError):
    """The harness or the ELF is missing, or the harness failed."""


@dataclass
class Counters:
    """What the world saw of the firmware: frames sent, resets, steps run."""

    frames: int = 0
    resets: int = 0
    steps: int = 0
    triggers: int = 0
    uart_bytes: int = 0


def check_faults(plan: FaultPlan) -> None:
    """Raise FaultError for the faults this mode cannot apply (see the module docstring)."""
    if plan.tx != WireFaults() or plan.rx != WireFaults():
        raise FaultError("wire faults (drop, flip, garbage, latency, jitter) do not apply with "
                         "--firmware: the harness carries the bytes unchanged")
    for fault in plan.timed:
        if fault.name in NOT_APPLICABLE:
            raise FaultError(f"fault {fault.name!r} does not apply with --firmware: "
                             f"{NOT_APPLICABLE[fault.name]}")


def build_elf(board: str, side_rangers: bool) -> Path:
    """The ELF ``make -C arduino_firmware`` builds for ``board``: the three-ranger vehicle
    (target ``uno``, ``mega``) or with the side ranger pair (``uno-side``, ``mega-side``)."""
    target = f"{board}-side" if side_rangers else board
    return FIRMWARE_DIR / "build" / target / f"ugv-fw-{target}.elf"


def elf_board(elf: Path) -> str:
    """The board an AVR ELF is built for, from its header: the AVR architecture in ``e_flags``
    (avr5: the Uno's ATmega328P, avr6: the Mega's ATmega2560). Raises FirmwareLoopError for a
    file that is no 32-bit little-endian AVR ELF or is built for another AVR."""
    header = elf.read_bytes()[:ELF_HEADER.size]
    if len(header) < ELF_HEADER.size:
        raise FirmwareLoopError(f"{elf} is not an AVR ELF file (too short)")
    magic, word, order, machine, flags = ELF_HEADER.unpack(header)
    if magic != b"\x7fELF" or word != 1 or order != 1 or machine != EM_AVR:
        raise FirmwareLoopError(f"{elf} is not an AVR ELF file; build one with: {BUILD_HINT}")
    arch = flags & EF_AVR_MACH
    for board, board_arch in AVR_ARCH.items():
        if arch == board_arch:
            return board
    raise FirmwareLoopError(f"{elf} is built for AVR architecture avr{arch}, which neither "
                            f"board has ({', '.join(f'{b}: avr{a}' for b, a in AVR_ARCH.items())})")


def check_files(elf: Path, harness: Path = HARNESS, board: str | None = None) -> None:
    """Raise FirmwareLoopError naming the build command when the harness or the ELF is missing,
    and, given ``board``, naming the right board when the ELF is built for the other one."""
    if not harness.is_file() or not os.access(harness, os.X_OK):
        raise FirmwareLoopError(f"the firmware-in-the-loop harness {harness} is missing; "
                                f"build it with: {BUILD_HINT}")
    if not elf.is_file():
        raise FirmwareLoopError(f"the firmware {elf} is missing; build it with: {BUILD_HINT}")
    if board is not None and (built := elf_board(elf)) != board:
        raise FirmwareLoopError(f"{elf} is built for the {built} (avr{AVR_ARCH[built]}), not the "
                                f"{board} (avr{AVR_ARCH[board]}): run it with --board {built}")


class FirmwareWorld:
    """The physical side of one run, sans-IO: world records out, output records in."""

    def __init__(self, scenario: Scenario, *, faults: FaultPlan | None = None,
                 step_s: float = STEP_S, trace: TraceWriter | None = None) -> None:
        plan = faults or FaultPlan()
        check_faults(plan)
        self.scenario = scenario
        self.step_s = step_s
        self.plant = Plant(scenario, sensors_enabled=False)  # the firmware triggers the rangers
        self.trace = trace
        self.counters = Counters()
        self.t_s = 0.0
        """Simulated time the plant has been run to, seconds since power-on."""
        self.pulses_us = (0.0, 0.0)
        """The widths the firmware commanded at the end of the last step taken, µs (0: none)."""
        self._faults = fault_schedule(plan)
        self._sent = 0
        self._taken = 0
        self._ranges = [0] * len(self.plant.rangers.names)
        """The channel's distance of each fitted ranger in firing order (mm, 0: nothing heard);
        the side pair's last two when fitted."""

    def world_record(self, stop: bool = False) -> bytes:
        """The world now, for the next step (``stop``: the harness ends after it).

        One ranger is measured afresh per record, in the firmware's firing order (left, front,
        right, then side_left, side_right when the scenario fits the side pair): each every
        third step, 3 ms, 4 mm at the vehicle's top speed, about its noise (every fifth with
        the pair, 5 ms, 7 mm); the others keep their last distance. Without the pair its two
        distances are 0, the channel's silent pair.
        """
        plant = self.plant
        self._apply_faults()
        veh = plant.vehicle
        i = self._sent % len(self._ranges)
        self._ranges[i] = self.range_mm(plant.rangers.sample(i, self.t_s, plant.world, veh.x,
                                                             veh.y, veh.theta, plant.faults))
        forward = self._ranges[:len(RANGERS)]
        side = self._ranges[len(RANGERS):] or [0] * len(SIDE_RANGERS)
        heading = plant.heading_register()
        enc_left, enc_right = plant.encoder_totals()
        record = WORLD.pack(self._sent, *forward, heading or 0, 0 if heading is None else 1,
                            enc_left, enc_right, 1 if stop else 0, *side)
        self._sent += 1
        return record

    def advance(self) -> None:
        """Run the plant one step under the last pulses taken."""
        plant = self.plant
        if any(self.pulses_us):  # the pins carry a pulse every period once the timer runs
            plant.set_pulses(*self.pulses_us)
        plant.advance(self.step_s)
        self.t_s = plant.t_s

    @staticmethod
    def range_mm(reading: int | None) -> int:
        """A ranger reading (mm, None = no echo) as the channel's distance (0 = nothing heard)."""
        return 0 if reading is None or reading > MAX_RANGE_CHANNEL_MM else max(1, reading)

    def take_output(self, record: bytes) -> None:
        """The harness' output record of a step: the pulses for the Sabertooth, the frames sent
        during the step into the trace (with the plant's truth as it is now)."""
        (step, frame_seq, frames, t_us, s1_ns, s2_ns, _pin1, _pin2, resets, triggers,
         uart_bytes) = OUT.unpack(record)
        if step != self._taken:
            raise FirmwareLoopError(f"output record for step {step}, expected {self._taken}")
        c = self.counters
        self.pulses_us = (s1_ns / 1000.0, s2_ns / 1000.0)
        self._taken += 1
        c.steps, c.resets = self._taken, resets
        c.triggers += triggers
        c.uart_bytes += uart_bytes
        if frames:
            c.frames += frames
            if self.trace:
                self.trace.write({"type": "frame", "t": t_us * 1e-6, "seq": frame_seq,
                                  "boot": resets + 1, "truth": self.plant.truth()})

    def summary(self) -> dict:
        """Outcome and counters so far, from the ground truth (the Rig's summary keys; the
        firmware's failsafe and receive counters are its own, reported in its frames)."""
        plant = self.plant
        return {"type": "summary", "scenario": self.scenario.name, "t": self.t_s,
                "collided": plant.collided, "min_clearance_m": plant.min_clearance_m,
                "goal_reached": plant.goal_reached,
                "firmware": {"frames": self.counters.frames, "resets": self.counters.resets,
                             "failsafe_entries": None},
                "harness": {"steps": self.counters.steps, "triggers": self.counters.triggers,
                            "uart_bytes": self.counters.uart_bytes}}

    def _apply_faults(self) -> None:
        while self._faults and self._faults[0].t_s <= self.t_s + 1e-9:
            entry = self._faults.pop(0)
            fault = entry.fault
            if self.trace:
                self.trace.write({"type": "event", "t": entry.t_s,
                                  "event": "fault_start" if entry.starts else "fault_end",
                                  "fault": fault.name, "arg": fault.arg})
            (entry.effect.begin if entry.starts else entry.effect.end)(self, entry.t_s)


@dataclass
class LoopResult:
    """How a run went: the summary, wall and simulated seconds."""

    summary: dict
    wall_s: float
    sim_s: float
    harness_log: str


class FirmwareLoop:
    """One run of the harness with a :class:`FirmwareWorld` on its channel."""

    def __init__(self, scenario: Scenario, elf: Path, *, board: str = "uno",
                 speed: str = "realtime", link: str, faults: FaultPlan | None = None,
                 trace_path: str | None = None, until_s: float = math.inf,
                 harness: Path = HARNESS) -> None:
        if board not in BOARDS:
            raise ValueError(f"board {board!r} is not one of {', '.join(BOARDS)}")
        if speed not in PACINGS:
            raise ValueError(f"speed {speed!r} is not one of {', '.join(PACINGS)}")
        check_files(elf, harness, board)
        header = {"scenario": scenario.name, "seed": scenario.seed, "speed": speed,
                  "baud": 115200, "firmware": {"elf": str(elf), "board": board}}
        self._trace = TraceWriter(trace_path, header=header) if trace_path else None
        self.world = FirmwareWorld(scenario, faults=faults, trace=self._trace)
        self.elf, self.board, self.speed, self.link = elf, board, speed, link
        self.until_s = until_s
        self.harness = harness
        self.harness_log = ""
        """What the harness wrote on stderr, once the run has ended."""
        self._stop = threading.Event()

    def stop(self) -> None:
        """End the run at the next step (from a signal handler or another thread)."""
        self._stop.set()

    def _stopping(self) -> bool:
        world = self.world
        return self._stop.is_set() or world.t_s + world.step_s >= self.until_s - 1e-9

    def steps(self) -> Iterator[None]:
        """Run the harness, one iteration per step; the caller may stop() between them."""
        ours, theirs = socket.socketpair()
        command = [str(self.harness), str(self.elf), "--board", self.board, "--link", self.link,
                   "--world-fd", str(theirs.fileno()),
                   "--step-us", str(round(self.world.step_s * 1e6)),
                   "--pacing", PACINGS[self.speed]]
        proc = subprocess.Popen(command, pass_fds=[theirs.fileno()], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        theirs.close()
        world = self.world
        try:
            # Pipelined: the record of step k+1 is on its way before the output of step k is
            # read, so the world and the harness run at once (the pulses of step k reach the
            # plant one step later, 1 ms: far below the Sabertooth's own 20 ms input period).
            stop = self._stopping()
            ours.sendall(world.world_record(stop))
            while True:
                world.advance()
                if not stop:
                    next_stop = self._stopping()
                    ours.sendall(world.world_record(next_stop))
                world.take_output(_recv_exactly(ours, OUT.size, proc))
                yield
                if stop:
                    break
                stop = next_stop
        except (BrokenPipeError, ConnectionResetError):  # it hung up with records unread
            raise _stopped(proc) from None
        finally:
            ours.close()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            self.harness_log = proc.stderr.read().decode(errors="replace")
            proc.stderr.close()

    def run(self, on_start: Callable[[], None] | None = None) -> LoopResult:
        """The whole run, until stop() or ``until_s``; ``on_start`` is called once the harness
        has linked its pty (after the first step)."""
        start = time.monotonic()
        try:
            for _ in self.steps():
                if on_start is not None:
                    on_start()
                    on_start = None
        finally:
            if self._trace:
                self._trace.write(self.world.summary())
                self._trace.close()
        return LoopResult(self.world.summary(), time.monotonic() - start, self.world.t_s,
                          self.harness_log)


def boot_hello(scenario: Scenario, elf: Path, board: str, harness: Path = HARNESS) -> Hello:
    """The hello ``elf`` says at power-on on ``board``, read off the pty of a short lock-step
    run in ``scenario``'s world (at most :data:`HELLO_WAIT_S`, a pty of its own); raise
    FirmwareLoopError when the harness or the ELF is missing, the harness fails, or no hello
    comes."""
    with tempfile.TemporaryDirectory(prefix="ugv-fw-hello-") as tmp:
        link = Path(tmp) / "tty"
        loop = FirmwareLoop(scenario, elf, board=board, speed="max", link=str(link),
                            until_s=HELLO_WAIT_S, harness=harness)
        decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
        pty = None
        try:
            with closing(loop.steps()) as steps:
                for _ in steps:  # the pty is linked once the first step has run
                    if pty is None:
                        pty = os.open(link, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
                    try:
                        data = os.read(pty, 4096)
                    except BlockingIOError:
                        continue
                    for received in decoder.feed(data):
                        if isinstance(received.message, Hello):
                            return received.message
        finally:
            if pty is not None:
                os.close(pty)
    raise FirmwareLoopError(f"the firmware {elf} said no hello in its first "
                            f"{HELLO_WAIT_S * 1000:.0f} ms on the {board}: is it a ugv-fw build "
                            f"for the {board}? (build them with: {BUILD_HINT})")


def _recv_exactly(sock: socket.socket, n: int, proc: subprocess.Popen) -> bytes:
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            raise _stopped(proc)
        data += chunk
    return data


def _stopped(proc: subprocess.Popen) -> FirmwareLoopError:
    """The error for a harness that hung up: its exit status and the end of what it said."""
    proc.wait(timeout=10)
    said = proc.stderr.read().decode(errors="replace").strip().splitlines()
    cut = f"[{len(said) - STOPPED_LINES} lines before] " if len(said) > STOPPED_LINES else ""
    return FirmwareLoopError(f"the harness stopped (exit {proc.returncode}): {cut}"
                             + "\n".join(said[-STOPPED_LINES:]))
