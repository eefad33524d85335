"""The serial link to the firmware: a :class:`~pi_controller.link.session.LinkSession` over a
port.

The session decides; this shell reads the port, writes what the session asks to send, and
puts every line received and sent into the field log with its host time. A vanished device
surfaces as PortError from every call that touches the port; the controller loop reopens it
with backoff.
"""

import contextlib
import time
from collections.abc import Callable

import serial

from pi_controller.config import LinkConfig
from pi_controller.errors import PortError
from pi_controller.link.session import Connected, Item, LineIn, LinkSession, Received, Transmit
from pi_controller.link.transport import classify, open_port
from pi_controller.logs.fieldlog import FieldLog
from protocol import BASE, Message, MessageSet

HANDSHAKE_POLL_S = 0.05
"""Longest read while waiting for the hello, s: how late a due host hello can go out."""


class Link:
    """One serial link; ``log`` (optional) receives every raw line."""

    def __init__(self, config: LinkConfig, log: FieldLog | None = None, version: str = "0",
                 clock: Callable[[], float] = time.monotonic,
                 opener: Callable[[], serial.SerialBase] | None = None,
                 messages: MessageSet = BASE) -> None:
        """``opener`` opens the port (default: ``config.port`` at ``config.baud`` through
        :func:`~pi_controller.link.transport.open_port`); ``clock`` is the host's, seconds;
        ``messages`` the message set spoken
        (:func:`~pi_controller.link.session.message_set` of the config)."""
        self.config = config
        self.opener = opener or (lambda: open_port(config.port, config.baud, timeout_s=0.0))
        self.log = log
        self.clock = clock
        self.session = LinkSession(config, version, messages)
        self.port: serial.SerialBase | None = None

    def open(self) -> None:
        """Open the port (raises PortError) and start a fresh session: sequence, handshake."""
        self.port = self.opener()
        self.port.reset_input_buffer()
        self.session.open(self.clock())

    def close(self) -> None:
        """Close the port (idempotent)."""
        if self.port is not None:
            with contextlib.suppress(OSError, serial.SerialException):
                self.port.close()
            self.port = None

    def handshake(self) -> tuple[Connected, list[Item]]:
        """Wait for the firmware's hello (the session's rules: X and V while it is missing).

        Returns the handshake and the items that arrived after the hello. Raises
        HandshakeError (no hello in time, another protocol) or PortError.
        """
        while True:
            deadline_left = self.session.handshake_left_s(self.clock())
            items = self.receive(min(HANDSHAKE_POLL_S, max(0.0, deadline_left)))
            for k, item in enumerate(items):
                if isinstance(item, Connected):
                    return item, items[k + 1:]
            self.tick()

    def receive(self, timeout_s: float) -> list[Item]:
        """What arrives within ``timeout_s`` seconds (returns at the first bytes): lines are
        logged and the session's answers sent; the events are returned in order."""
        port = self._port()
        try:
            if port.timeout != timeout_s:
                port.timeout = timeout_s
            data = port.read(max(1, port.in_waiting))
            if data and port.in_waiting:
                data += port.read(port.in_waiting)
        except (OSError, serial.SerialException) as error:
            raise self._lost(error) from error
        now = self.clock()
        return self._run(self.session.receive(data, now), now)

    def tick(self) -> list[Item]:
        """Let the session act on the time now (the stale-link X); its events in order."""
        now = self.clock()
        return self._run(self.session.tick(now), now)

    def send(self, msg: Message) -> bytes:
        """Send ``msg`` with the link's next sequence number (its own ``seq`` is replaced)."""
        line = self.session.send(msg)
        self._write(line)
        return line

    def _run(self, items: list[Item], now: float) -> list[Item]:
        """Log the lines in (arrived at ``now``), write the lines out; the rest, in order."""
        events = []
        for item in items:
            if isinstance(item, LineIn):
                if self.log is not None:
                    self.log.raw("rx", item.line, now)
            elif isinstance(item, Transmit):
                self._write(item.line)
            else:
                events.append(item)
        return events

    def _write(self, line: bytes) -> None:
        port = self._port()
        try:
            port.write(line)
        except (OSError, serial.SerialException) as error:
            raise self._lost(error) from error
        if self.log is not None:
            self.log.raw("tx", line[:-1], self.clock())

    def _port(self) -> serial.SerialBase:
        if self.port is None:
            raise PortError(f"serial port {self.config.port} is not open")
        return self.port

    def _lost(self, error: Exception) -> PortError:
        self.close()
        if isinstance(error, serial.SerialException):
            return classify(self.config.port, error)
        return PortError(f"serial port {self.config.port} failed: {error}")


def messages(items: list[Item]) -> list[Message]:
    """The firmware messages among ``items`` (for tools that only read frames and events)."""
    return [item.message for item in items if isinstance(item, Received)]
