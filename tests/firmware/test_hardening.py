"""The firmware of both boards under simavr, one scenario of arduino_firmware/tools/simavr/smoke.c
per fault: a watchdog reset behind a bootloader, a reset loop and the boot counter, a stuck I2C
bus, floods with and without line ends, CR-terminated commands, a stale M, rangers that hold
their echo high or are unplugged, encoders stepping fast. Each scenario's checks are asserted,
and the decisive outcomes once more here from the firmware's own lines.
"""

from pathlib import Path

import pytest
from fw_tools import BOARDS, SmokeRun, smoke_runner

from protocol import Event, Hello, Pong, SensorFrame, StreamDecoder
from protocol.messages import Sender, Status, types_sent_by

# Edge period (us per encoder, the two encoders half a period apart) at which both boards count
# exactly, and one at which they cannot: the loss must then be on the wire.
ENCODER_EXACT_PERIOD_US = 26
ENCODER_TOO_FAST_PERIOD_US = 8
ENCODER_STEPS = 2000


@pytest.fixture(scope="module")
def scenario(smoke_harness: Path, elves: dict[str, Path], tmp_path_factory: pytest.TempPathFactory):
    """Run (and remember) one scenario on one board."""
    return smoke_runner(smoke_harness, elves, tmp_path_factory)


def messages(run: SmokeRun) -> list[object]:
    """The firmware's lines, decoded by the Python codec (which must find none bad)."""
    decoder = StreamDecoder(accept=types_sent_by(Sender.FIRMWARE))
    out = [r.message for r in decoder.feed(run.uart)]
    assert decoder.bad_lines == 0
    return out


@pytest.mark.parametrize("board", BOARDS)
def test_watchdog_reset_reported_behind_a_bootloader(scenario, board: str) -> None:
    """Cold boot with r2 = 0x08 and MCUSR = 0 is no watchdog reset; a hang is, though the
    bootloader cleared MCUSR and left r2 = 0xF7."""
    run = scenario(board, "watchdog")
    run.assert_all_pass(7)
    got = messages(run)
    hellos = [i for i, m in enumerate(got) if isinstance(m, Hello)]
    assert len(hellos) == 2
    cold, after = got[:hellos[1]], got[hellos[1]:]
    assert not any(isinstance(m, Event) and m.code == "WDT" for m in cold)
    assert all(not m.flags & Status.WATCHDOG_RESET for m in cold if isinstance(m, SensorFrame))
    assert isinstance(after[1], Event) and (after[1].code, after[1].value) == ("WDT", 1)
    frames = [m for m in after if isinstance(m, SensorFrame)]
    assert frames and all(m.flags & Status.WATCHDOG_RESET for m in frames)


@pytest.mark.parametrize("board", BOARDS)
def test_stall_survived_then_button_then_hang(scenario, board: str) -> None:
    """A 90 ms stall raises the watchdog interrupt but the loop comes back before the reset:
    the mark is forgotten (a later reset button is no watchdog reset) and the interrupt is
    armed again (a later hang is one)."""
    run = scenario(board, "stall")
    run.assert_all_pass(6)
    got = messages(run)
    assert [m.boot for m in got if isinstance(m, Hello)] == [0, 0, 0]
    assert [m.code for m in got if isinstance(m, Event) and m.code == "WDT"] == ["WDT"]


@pytest.mark.parametrize("board", BOARDS)
def test_reset_loop_leaves_the_boot_counter_alone(scenario, board: str) -> None:
    run = scenario(board, "eeprom")
    run.assert_all_pass(4)
    boots = [m.boot for m in messages(run) if isinstance(m, Hello)]
    assert boots == [0, 0, 0, 0, 0, 1]  # four quick resets, a stable run, then one more


@pytest.mark.parametrize("board", BOARDS)
def test_stuck_bus_is_recovered(scenario, board: str) -> None:
    run = scenario(board, "stuckbus")
    run.assert_all_pass(8)
    frames = [m for m in messages(run) if isinstance(m, SensorFrame)]
    faulted = [m for m in frames if m.heading_decideg is None]
    assert 1 <= len(faulted) <= 2  # the frame(s) of the failed read, no more
    assert frames[-1].heading_decideg == 1234


@pytest.mark.parametrize("board", BOARDS)
def test_floods_with_and_without_line_ends(scenario, board: str) -> None:
    run = scenario(board, "flood")
    run.assert_all_pass(12)
    got = messages(run)
    rxerr = [m.value for m in got if isinstance(m, Event) and m.code == "RXERR"]
    assert rxerr == sorted(rxerr) and rxerr[-1] >= 40  # two bad lines per 20 ms for 0.5 s
    flagged = [m for m in got if isinstance(m, SensorFrame) and 740 <= m.t_ms < 1200]
    assert len(flagged) >= 20 and all(m.flags & Status.RX_ERROR for m in flagged)


@pytest.mark.parametrize("board", BOARDS)
def test_terminal_line_ends(scenario, board: str) -> None:
    run = scenario(board, "terminal")
    run.assert_all_pass(10)
    got = messages(run)
    assert [m.token for m in got if isinstance(m, Pong)] == [42, 43]


@pytest.mark.parametrize("board", BOARDS)
def test_stale_motor_command_does_not_rearm(scenario, board: str) -> None:
    scenario(board, "stale").assert_all_pass(10)


@pytest.mark.parametrize("board", BOARDS)
def test_echo_held_high_and_pulled_down_read_no_echo(scenario, board: str) -> None:
    run = scenario(board, "noecho")
    run.assert_all_pass(10)
    frames = [m for m in messages(run) if isinstance(m, SensorFrame)][3:]
    assert all(m.front_mm is None and m.right_mm is None for m in frames)
    assert all(abs(m.left_mm - 850) <= 10 for m in frames if m.left_mm is not None)


@pytest.mark.parametrize("board", BOARDS)
def test_unplugged_ranger_reads_no_echo(scenario, board: str) -> None:
    run = scenario(board, "unplugged")
    run.assert_all_pass(9)
    frames = [m for m in messages(run) if isinstance(m, SensorFrame)]
    assert all(m.right_mm is None for m in frames)
    assert not any(m.flags & Status.LOOP_OVERRUN for m in frames)  # no interrupt storm


@pytest.mark.parametrize("board", BOARDS)
def test_encoders_exact_at_the_stated_edge_rate(scenario, board: str) -> None:
    run = scenario(board, "encoders", "--enc-period-us", str(ENCODER_EXACT_PERIOD_US))
    run.assert_all_pass(4)
    assert run.values["encoder_exact"] == "1"
    frames = [m for m in messages(run) if isinstance(m, SensorFrame)]
    assert (frames[-1].enc_left, frames[-1].enc_right) == (ENCODER_STEPS, -ENCODER_STEPS)
    assert not any(m.flags & Status.ENCODER_ERROR for m in frames)


@pytest.mark.parametrize("board", BOARDS)
def test_encoder_losses_are_reported_on_the_wire(scenario, board: str) -> None:
    run = scenario(board, "encoders", "--enc-period-us", str(ENCODER_TOO_FAST_PERIOD_US))
    run.assert_all_pass(4)
    assert run.values["encoder_exact"] == "0"
    got = messages(run)
    encerr = [m.value for m in got if isinstance(m, Event) and m.code == "ENCERR"]
    assert encerr and encerr[-1] > 0
    assert any(m.flags & Status.ENCODER_ERROR for m in got if isinstance(m, SensorFrame))


@pytest.mark.parametrize("board", BOARDS)
def test_ranger_error_from_2cm_to_4m(scenario, board: str) -> None:
    """Every reading within 2 mm of the distance, 2 cm to 3.99 m (the echo timed by the ISR)."""
    run = scenario(board, "ranges")
    run.assert_all_pass(1)
    assert int(run.values["ranger_worst_error_mm"]) <= 2


@pytest.mark.parametrize("board", BOARDS)
def test_main_loop_pass_and_interrupt_latency_bounds(scenario, board: str) -> None:
    """The basic run's longest main-loop pass, and the longest time between two passes (the
    pass plus the CPU's idle before the next), stay under the 5 ms bound, and no stretch with
    interrupts off (ISRs included) is longer than 16 us (256 cycles)."""
    run = scenario(board, "basic")
    values = run.values
    print(f"{board}: longest pass {values['pass_max_us']} us, longest period "
          f"{values['period_max_us']} us, interrupts off at most "
          f"{values['irq_off_max_cycles']} cycles, {values['sim_per_wall']} x real time")
    assert float(values["pass_max_us"]) < 5000
    assert float(values["pass_max_us"]) <= float(values["period_max_us"]) < 5000
    assert int(values["irq_off_max_cycles"]) <= 256
