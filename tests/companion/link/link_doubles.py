"""Test doubles for the link tests: a fake clock and a scripted firmware transport.

:class:`ScriptedFirmware` is a double of the firmware's side of the *protocol* only: it
decodes command frames, answers each as docs/protocol.md §3-4 say (ACK, HELLO_INFO,
CONFIG_VALUE, STATUS_INFO, duplicate ACKs for retransmissions), and lets a test script
anything else (drop replies, delay them, NAK, send raw bytes or unsolicited frames). It
does not drive, ramp, pan or watch a watchdog: that is the firmware's logic, tested in
firmware/ and exercised against the Robot through the host build.
"""

from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass, field

from floorbot.link.codes import AckFlag, ConfigKey, MsgType
from floorbot.link.framing import MAX_BODY, FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import (
    Ack,
    ConfigGet,
    ConfigSet,
    ConfigValue,
    HelloInfo,
    Message,
    StatusBlock,
    StatusInfo,
)
from floorbot.link.transport import PortGone

_QUERIES = (MsgType.HELLO, MsgType.STATUS, MsgType.CONFIG_GET)


class FakeClock:
    """A clock that moves only when slept on (or advanced by the test)."""

    def __init__(self, start_s: float = 100.0) -> None:
        self.t = start_s

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        assert seconds >= 0, f"negative sleep {seconds}"
        self.t += seconds

    def advance(self, seconds: float) -> None:
        self.t += seconds


def idle_status_block(**changes: object) -> StatusBlock:
    """A status block of a robot at rest, with ``changes`` applied."""
    fields: dict[str, object] = {
        "uptime_ms": 5000,
        "target_left": 0,
        "target_right": 0,
        "outputs": (0, 0, 0, 0),
        "servo_deg": 115,
        "flags": 0x05,  # pan settled, link ok
        "link_age_ms": 3,
        "frames_ok": 10,
        "crc_errors": 0,
        "framing_errors": 0,
        "command_errors": 0,
        "watchdog_trips": 0,
        "rx_bytes": 100,
    }
    fields.update(changes)
    return StatusBlock(**fields)  # type: ignore[arg-type]


Scripted = Message | tuple[int, Message] | bytes
"""A scripted reply: a message sent with the command's seq, (seq, message), or raw bytes."""


@dataclass
class Received:
    """One command frame as the firmware double got it."""

    time_s: float
    seq: int
    message: Message
    duplicate: bool = False  # the same packet (seq, type, body) as the last executed one


@dataclass
class ScriptedFirmware:
    """A Transport that answers like the firmware's protocol layer, plus scripted faults."""

    clock: FakeClock
    protocol_version: int = 1
    capabilities: int = 0
    latency_s: float = 0.0  # [s] from a command to its reply becoming readable
    deaf_until_s: float = -1.0  # bytes written before this time are lost (a bootloader)
    drop_replies: int = 0  # the next N replies are lost
    received: list[Received] = field(default_factory=list)
    config: dict[int, int] = field(default_factory=lambda: {k: k.default for k in ConfigKey})
    status_block: StatusBlock = field(default_factory=idle_status_block)
    closed: bool = False
    gone: bool = False
    writes: list[bytes] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._decoder = FrameDecoder()
        self._outbox: list[tuple[float, bytes]] = []
        self._scripts: defaultdict[int, deque[list[Scripted]]] = defaultdict(deque)
        self._last_executed: tuple[int, int, bytes] | None = None
        self._unsolicited_seq = 0

    # --- Transport ----------------------------------------------------------------

    def write(self, data: bytes) -> None:
        self._check()
        self.writes.append(bytes(data))
        if self.clock.now() < self.deaf_until_s:
            return
        for item in self._decoder.feed(data):
            if isinstance(item, Packet):
                self._answer(item)

    def read_available(self) -> bytes:
        self._check()
        now = self.clock.now()
        ready = [data for at, data in self._outbox if at <= now]
        self._outbox = [(at, data) for at, data in self._outbox if at > now]
        return b"".join(ready)

    def close(self) -> None:
        self.closed = True

    def _check(self) -> None:
        if self.gone:
            raise PortGone("fake port unplugged")

    # --- scripting ----------------------------------------------------------------

    @property
    def hello_info(self) -> HelloInfo:
        return HelloInfo(self.protocol_version, 0, 1, 0, self.capabilities, 0, MAX_BODY)

    def script(self, type_: MsgType, *replies: Scripted) -> None:
        """Answer the next command of ``type_`` with ``replies`` instead of the default."""
        self._scripts[type_].append(list(replies))

    def send(self, message: Message, delay_s: float = 0.0) -> int:
        """Send an unsolicited frame with the firmware's own counter; returns its seq."""
        seq = self._unsolicited_seq
        self._unsolicited_seq = (seq + 1) % 256
        self.send_raw(encode_frame(seq, message), delay_s)
        return seq

    def skip_unsolicited(self) -> None:
        """Lose one unsolicited frame (its seq is used up)."""
        self._unsolicited_seq = (self._unsolicited_seq + 1) % 256

    def send_raw(self, data: bytes, delay_s: float = 0.0) -> None:
        self._outbox.append((self.clock.now() + delay_s, data))

    def commands(self, type_: MsgType | None = None) -> list[Message]:
        """Every command received (retransmissions included), optionally of one type."""
        return [r.message for r in self.received if type_ is None or type_ == r.message.TYPE]

    def executed(self, type_: MsgType) -> list[Message]:
        """Commands of ``type_`` that were not recognised as duplicates."""
        return [r.message for r in self.received if type_ == r.message.TYPE and not r.duplicate]

    # --- protocol -----------------------------------------------------------------

    def _answer(self, packet: Packet) -> None:
        message = packet.message()
        duplicate = message.TYPE not in _QUERIES and (
            (packet.seq, packet.type, packet.body) == self._last_executed
        )
        self.received.append(Received(self.clock.now(), packet.seq, message, duplicate))
        if self._scripts[message.TYPE]:
            replies = self._scripts[message.TYPE].popleft()
        elif duplicate:
            replies = [Ack(message.TYPE, AckFlag.DUPLICATE)]
        else:
            replies = [self._execute(packet.seq, message)]
        for reply in replies:
            self._emit(packet.seq, reply)

    def _execute(self, seq: int, message: Message) -> Message:
        if message.TYPE == MsgType.HELLO:
            self._last_executed = None  # a new session
            return self.hello_info
        if message.TYPE == MsgType.STATUS:
            return StatusInfo(self.status_block)
        if isinstance(message, ConfigGet):
            return ConfigValue(message.key, self.config[message.key])
        self._last_executed = (seq, message.TYPE, message.encode_body())
        if isinstance(message, ConfigSet):
            self.config[message.key] = message.value
        elif message.TYPE == MsgType.CONFIG_RESET:
            self.config = {k: k.default for k in ConfigKey}
        return Ack(message.TYPE)

    def _emit(self, seq: int, reply: Scripted) -> None:
        if self.drop_replies > 0:
            self.drop_replies -= 1
            return
        if isinstance(reply, bytes):
            data = reply
        elif isinstance(reply, tuple):
            data = encode_frame(*reply)
        else:
            data = encode_frame(seq, reply)
        self.send_raw(data, self.latency_s)


class TransportSequence:
    """A transport factory that hands out the given transports, or raises given errors."""

    def __init__(self, *items: ScriptedFirmware | Exception) -> None:
        self._items = deque(items)
        self.calls = 0

    def __call__(self) -> ScriptedFirmware:
        self.calls += 1
        item = self._items.popleft()
        if isinstance(item, Exception):
            raise item
        return item
