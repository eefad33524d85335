"""The link's rules apart from all I/O: bytes and times in, bytes to send and events out.

A :class:`LinkSession` is fed what arrives (:meth:`~LinkSession.receive`, with the host time
in seconds) and the passing of time (:meth:`~LinkSession.tick`), and answers with a list of
items in the order they happen: :class:`LineIn` (a line to log), :class:`Transmit` (a line to
write), and the events the controller acts on. It holds, for one serial link:

- the handshake: frames arriving before the firmware's hello mean its hello was lost on the
  line; each is answered with X (hold still; every frame gets its answer, so a lock-step
  emulator need not wait), and V (the host hello) goes out just before the X of the first of
  them and then of every :data:`ASK_EVERY_FRAMES`-th, so what is sent depends on what arrived,
  not on the host's timing. With no frames at all, V goes out every ``hello_retry_s``; no hello
  within ``handshake_timeout_s`` of :meth:`~LinkSession.open`, or a hello of another protocol,
  is a :class:`HandshakeError`;
- the host's sequence numbers, from 0 on each open, modulo 65536;
- the stale-link rule: no sensor frame for more than ``stale_limit_s`` is :class:`LinkStale`,
  and while it lasts X goes out every stale period; the next frame brings :class:`LinkFresh`;
- firmware resets: a hello with another boot count than the last one, during the session
  (:class:`FirmwareReset`) or at a reconnect (:class:`Connected` with ``reset``), means the
  firmware's totals restarted; the estimate is then carried through the blind gap since the
  last frame (``coast_s``). A reconnect without a reset coasts 0 s: the vehicle is taken to
  be at rest.

The session speaks one message set (:func:`message_set`: the base set, or the side ranger
set when ``rangers.side`` is on); with the side rangers it pairs each R with the frame it
belongs to (:mod:`~pi_controller.link.side_pairing`) and hands the frame on with it.

The serial :class:`~pi_controller.link.serial_link.Link` runs it over a port, `ugv log replay`
over a recorded log.
"""

from __future__ import annotations

from dataclasses import dataclass

from pi_controller.config import LinkConfig, RangersConfig
from pi_controller.errors import UGVError
from pi_controller.link.side_pairing import SidePairing
from protocol import (
    BASE,
    PROTOCOL_VERSION,
    WITH_SIDE_RANGERS,
    Hello,
    HostHello,
    Message,
    MessageSet,
    SensorFrame,
    SideRanges,
    Stop,
    StreamDecoder,
    codec_for,
)
from protocol.messages import MESSAGE_SETS, SEQ_MODULO, Sender

FRAME_PERIOD_S = 0.020
"""The firmware sends a sensor frame every this many seconds (protocol/SPEC.md §5)."""
HOST_NAME = "ugv-pi"
ASK_EVERY_FRAMES = 10
"""While frames arrive without a hello, a host hello goes out with every this many (0.2 s)."""


class HandshakeError(UGVError):
    """The firmware did not say hello in time, or speaks another protocol."""


@dataclass(frozen=True, slots=True)
class LineIn:
    """A line received (without its newline, valid or not), for the field log."""

    line: bytes


@dataclass(frozen=True, slots=True)
class Transmit:
    """An encoded line (with its newline) to write to the firmware."""

    line: bytes


@dataclass(frozen=True, slots=True)
class Connected:
    """The handshake succeeded. ``reset``: the firmware rebooted since the last handshake;
    ``coast_s``: seconds to carry the estimate through (None on the first handshake)."""

    hello: Hello
    first: bool
    reset: bool
    coast_s: float | None


@dataclass(frozen=True, slots=True)
class Received:
    """A message from the firmware after the handshake (a sensor frame, an event, ...);
    ``side``: a sensor frame's side ranger readings (the R paired with it), None without."""

    message: Message
    side: SideRanges | None = None


@dataclass(frozen=True, slots=True)
class FirmwareReset:
    """A hello with a new boot count while connected: the firmware rebooted ``coast_s``
    seconds after the last frame."""

    hello: Hello
    coast_s: float


@dataclass(frozen=True, slots=True)
class LinkStale:
    """No sensor frame for ``after_s`` seconds (more than ``stale_limit_s``)."""

    after_s: float


@dataclass(frozen=True, slots=True)
class LinkFresh:
    """Frames arrive again after the link was stale."""


Item = LineIn | Transmit | Connected | Received | FirmwareReset | LinkStale | LinkFresh


def message_set(rangers: RangersConfig) -> MessageSet:
    """The message set the configured vehicle's firmware speaks: with the side ranger pair
    (``rangers.side``) or the base set."""
    return WITH_SIDE_RANGERS if rangers.side else BASE


class LinkSession:
    """The rules of one serial link, fed bytes and times (seconds on the host's clock)."""

    def __init__(self, config: LinkConfig, version: str = "0",
                 messages: MessageSet = BASE) -> None:
        """``messages``: the message set spoken (:func:`message_set` of the config)."""
        self.config = config
        self.version = version
        self.messages = messages
        self._encode = codec_for(messages).encode
        self.reader = StreamDecoder(accept=messages.types_sent_by(Sender.FIRMWARE),
                                    messages=messages)
        self.pairing = SidePairing() if SideRanges in messages.by_class else None
        """The side readings' pairing with their frames (None: no side rangers)."""
        self.hello: Hello | None = None
        self.connected = False
        self._seq = 0
        self._ever_connected = False
        self._early_frames = 0
        self._deadline_s = self._next_ask_s = 0.0
        self._last_frame_s = 0.0   # the last frame, or the first handshake: coast reference
        self._stale_ref_s = 0.0    # the same, or the last stale X: the stale timer
        self._stale = False

    def open(self, t_s: float) -> None:
        """The port was (re)opened at ``t_s``: a fresh sequence, and the handshake begins."""
        self.connected = False
        self._seq = 0
        self._early_frames = 0
        if self.pairing is not None:
            self.pairing.restart()
        self._deadline_s = t_s + self.config.handshake_timeout_s
        self._next_ask_s = t_s + self.config.hello_retry_s

    def handshake_left_s(self, t_s: float) -> float:
        """Seconds from ``t_s`` until the hello is overdue."""
        return self._deadline_s - t_s

    def send(self, msg: Message) -> bytes:
        """``msg`` encoded with the link's next sequence number (its own ``seq`` is replaced)."""
        line = self._encode(type(msg)(self._seq,
                                      *(getattr(msg, name) for name in msg.__slots__[1:])))
        self._seq = (self._seq + 1) % SEQ_MODULO
        return line

    def receive(self, data: bytes, t_s: float) -> list[Item]:
        """What ``data``, arrived at ``t_s``, means. Raises HandshakeError on a foreign hello."""
        lines = self.reader.feed(data)
        items: list[Item] = [LineIn(received.line) for received in lines]
        for received in lines:
            msg = received.message
            if msg is None:
                continue
            if not self.connected:
                items.extend(self._before_hello(msg, t_s))
            elif isinstance(msg, Hello):
                reset = self._take_hello(msg)
                if reset:
                    items.append(FirmwareReset(msg, t_s - self._last_frame_s))
            elif isinstance(msg, SideRanges):
                self.pairing.side(msg)  # only the side set decodes R: pairing exists
            elif isinstance(msg, SensorFrame):
                side = None if self.pairing is None else self.pairing.frame(msg)
                items.append(Received(msg, side))
                self._last_frame_s = self._stale_ref_s = t_s
                if self._stale:
                    self._stale = False
                    items.append(LinkFresh())
            else:
                items.append(Received(msg))
        return items

    def tick(self, t_s: float) -> list[Item]:
        """What the passing of time to ``t_s`` calls for: a host hello while the firmware is
        silent, X while the link is stale. Raises HandshakeError when the hello is overdue."""
        if not self.connected:
            if t_s >= self._deadline_s:
                raise HandshakeError(
                    f"no hello from the firmware on {self.config.port} within "
                    f"{self.config.handshake_timeout_s:g} s: is the sketch flashed, and the baud "
                    f"rate {self.config.baud}? (`ugv monitor {self.config.port} --raw` shows "
                    "what arrives)")
            if not self._early_frames and t_s >= self._next_ask_s:
                self._next_ask_s = t_s + self.config.hello_retry_s
                return [self._ask()]
            return []
        silent_s = t_s - self._stale_ref_s
        if silent_s <= self.config.stale_limit_s:
            return []
        items: list[Item] = []
        if not self._stale:
            self._stale = True
            items.append(LinkStale(silent_s))
        items.append(Transmit(self.send(Stop(0))))
        self._stale_ref_s = t_s
        return items

    def _before_hello(self, msg: Message, t_s: float) -> list[Item]:
        if isinstance(msg, Hello):
            check_versions(msg, self.messages)
            if self.pairing is not None:
                self.pairing.restart()
            reset = self._take_hello(msg)
            first = not self._ever_connected
            self._ever_connected = self.connected = True
            if first:
                self._last_frame_s = self._stale_ref_s = t_s
                return [Connected(msg, True, False, None)]
            return [Connected(msg, False, reset, t_s - self._last_frame_s if reset else 0.0)]
        if not isinstance(msg, SensorFrame):
            return []
        items: list[Item] = []
        if self._early_frames % ASK_EVERY_FRAMES == 0:
            items.append(self._ask())
        items.append(Transmit(self.send(Stop(0))))  # last: a lock-step peer reads all before it
        self._early_frames += 1
        return items

    def _take_hello(self, hello: Hello) -> bool:
        """Remember ``hello``; True if its boot count shows the firmware reset."""
        reset = self.hello is not None and hello.boot != self.hello.boot
        self.hello = hello
        return reset

    def _ask(self) -> Transmit:
        return Transmit(self.send(HostHello(0, HOST_NAME, self.version, PROTOCOL_VERSION,
                                            self.messages.hash)))


def check_versions(hello: Hello, messages: MessageSet = BASE) -> None:
    """Raise HandshakeError unless ``hello`` speaks our protocol version and message set
    ``messages``; a firmware of the other known set is told apart (which side has the side
    rangers, and what to change)."""
    if hello.protocol == PROTOCOL_VERSION and hello.msgset == messages.hash:
        return
    theirs = next((s for s in MESSAGE_SETS if s.hash == hello.msgset), None)
    who = f"firmware {hello.firmware} {hello.version}"
    if hello.protocol == PROTOCOL_VERSION and theirs is WITH_SIDE_RANGERS:
        raise HandshakeError(
            f"{who} has the side rangers (message set {hello.msgset:04X}); this controller "
            f"has none ({messages.hash:04X}): set rangers.side = true in the config (and "
            "the side_left_*/side_right_* mounts), or flash the three-ranger firmware")
    if hello.protocol == PROTOCOL_VERSION and theirs is BASE:
        raise HandshakeError(
            f"{who} has no side rangers (message set {hello.msgset:04X}); this controller "
            f"has them (rangers.side = true, {messages.hash:04X}): flash the firmware built "
            "with the side rangers, or set rangers.side = false")
    raise HandshakeError(
        f"{who} speaks protocol {hello.protocol} (message set {hello.msgset:04X}); this "
        f"controller speaks {PROTOCOL_VERSION} ({messages.hash:04X}): flash the matching "
        "firmware")
