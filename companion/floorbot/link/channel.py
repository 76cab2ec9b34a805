"""The request/reply layer over one open transport (docs/protocol.md §4-5).

A :class:`Channel` numbers commands, retransmits them, matches replies by seq and type,
sends heartbeats and hands unsolicited frames (TELEMETRY, EVENT) to its owner. It knows
nothing of what the commands mean; :class:`floorbot.link.robot.Robot` does. It never
sleeps on its own: time comes from the injected clock.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from floorbot.clock import Clock
from floorbot.errors import FirmwareMismatchError, LinkError
from floorbot.link.codes import PROTOCOL_VERSION, ErrorCode, MsgType
from floorbot.link.errors import CommandRejected
from floorbot.link.framing import FrameDecoder, Packet, encode_frame
from floorbot.link.protocol import (
    REPLY_TO,
    UNSOLICITED,
    Ack,
    Message,
    MessageError,
    Nak,
    Ping,
    is_command,
)
from floorbot.link.transport import PortGone, Transport

REFLASH_HINT = "reflash the Uno with `pio run -e uno -t upload`"

_R = TypeVar("_R", bound=Message)


@dataclass(frozen=True)
class LinkSettings:
    """Link timing. The defaults suit the Uno at 115200 baud with its 250 ms watchdog.

    Attributes:
        reply_timeout_s: [s] wait for a reply before retransmitting.
        tries: transmissions of one command before giving up (first + retries).
        heartbeat_period_s: [s] send a PING when nothing was sent for this long; well
            below the firmware's WATCHDOG_MS.
        reconnect_period_s: [s] between attempts to reopen a lost port.
        handshake_timeout_s: [s] keep sending HELLO this long: opening the port resets
            an Uno, whose bootloader holds the firmware back for up to ~2 s.
        hello_retry_s: [s] between HELLOs during the handshake.
        poll_step_s: [s] clock sleep between reads while a reply is awaited.
        wait_step_s: [s] clock sleep between services in Robot.wait() (≤ 10 ms).
        queue_length: telemetry samples and events kept (older ones are dropped).
    """

    reply_timeout_s: float = 0.030
    tries: int = 5
    heartbeat_period_s: float = 0.080
    reconnect_period_s: float = 1.0
    handshake_timeout_s: float = 2.5
    hello_retry_s: float = 0.1
    poll_step_s: float = 0.002
    wait_step_s: float = 0.010
    queue_length: int = 256

    def __post_init__(self) -> None:
        if self.tries < 1:
            raise ValueError(f"tries must be at least 1, got {self.tries}")
        if not 0 < self.wait_step_s <= 0.010:
            raise ValueError(f"wait_step_s must be in (0, 0.010] s, got {self.wait_step_s}")
        for name in ("reply_timeout_s", "heartbeat_period_s", "hello_retry_s", "poll_step_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")

    @property
    def hello_tries(self) -> int:
        """HELLO transmissions that fill the handshake window."""
        return max(1, math.ceil(self.handshake_timeout_s / self.hello_retry_s))


@dataclass
class LinkCounters:
    """What the companion saw on the link, for the session report.

    Attributes:
        frames_received: CRC-valid frames decoded.
        crc_errors: frames with a bad CRC.
        framing_errors: BAD_COBS, FRAME_TOO_SHORT and FRAME_TOO_LONG frames.
        malformed: CRC-valid frames with an unknown type, a body that does not fit it, or
            a type the firmware never sends.
        retries: retransmissions of a command (timeouts and frame-level NAKs), the
            handshake's included.
        timeouts: commands that got no reply after every try (LinkError raised).
        naks: commands the firmware refused (CommandRejected raised).
        frame_naks: frame-level NAKs (seq 0): the firmware got a corrupt frame.
        stray_replies: replies that answer no pending command (late or duplicate ones).
        duplicate_acks: ACKs flagged duplicate that answered a retransmission.
        heartbeats: PINGs sent because the link was idle.
        heartbeats_unanswered: heartbeats whose ACK had not come by the next heartbeat.
        unsolicited_missed: TELEMETRY/EVENT frames missed, by gaps in their counter.
        disconnects: times the port was lost (PortGone).
        reconnects: successful reconnections after a loss.
        reconnect_failures: failed attempts to reconnect.
        firmware_resets: EVENT BOOTs mid-session (the firmware rebooted; resynchronised).
        firmware_replies_dropped: replies the firmware could not send because its outbox
            was full (EVENT REPLIES_DROPPED): commands sent faster than their replies fit
            the line (docs/protocol.md §6). The commands were executed; their retries get
            a duplicate ACK.
    """

    frames_received: int = 0
    crc_errors: int = 0
    framing_errors: int = 0
    malformed: int = 0
    retries: int = 0
    timeouts: int = 0
    naks: int = 0
    frame_naks: int = 0
    stray_replies: int = 0
    duplicate_acks: int = 0
    heartbeats: int = 0
    heartbeats_unanswered: int = 0
    unsolicited_missed: int = 0
    disconnects: int = 0
    reconnects: int = 0
    reconnect_failures: int = 0
    firmware_resets: int = 0
    firmware_replies_dropped: int = 0


class Channel:
    """Commands and replies over one transport at a time.

    Args:
        clock: the only source of time and waiting.
        settings: link timing.
        counters: updated in place.
        on_unsolicited: called with (seq, message) for each TELEMETRY and EVENT frame.
    """

    def __init__(
        self,
        clock: Clock,
        settings: LinkSettings,
        counters: LinkCounters,
        on_unsolicited: Callable[[int, Message], None],
    ) -> None:
        self._clock = clock
        self._settings = settings
        self._counters = counters
        self._on_unsolicited = on_unsolicited
        self._decoder = FrameDecoder()
        self._transport: Transport | None = None
        self._seq = 0  # last seq used; commands use 1..255, never 0
        self._last_tx_s = -math.inf
        self.last_rx_s = -math.inf  # [s] clock time of the last CRC-valid frame
        self._pending: tuple[int, MsgType] | None = None  # (seq, type) awaiting a reply
        self._reply: Message | None = None
        self._frame_nak = False  # a seq-0 NAK arrived while a reply was awaited
        self._heartbeat_seq: int | None = None  # seq of the last unanswered PING

    @property
    def is_open(self) -> bool:
        """True while a transport is attached."""
        return self._transport is not None

    def attach(self, transport: Transport) -> None:
        """Start using ``transport`` (closing any previous one); partial frames are dropped."""
        self.close()
        self._transport = transport
        self._decoder.reset()
        self._heartbeat_seq = None

    def close(self) -> None:
        """Release the transport, if any."""
        transport, self._transport = self._transport, None
        if transport is not None:
            with contextlib.suppress(LinkError):
                transport.close()

    def transact(
        self,
        message: Message,
        reply_type: type[_R],
        timeout_s: float | None = None,
        tries: int | None = None,
    ) -> _R:
        """Send ``message`` and return its reply of ``reply_type``.

        Sent with the next seq; the *same* packet is retransmitted when no reply comes
        within ``timeout_s`` or a frame-level NAK arrives, up to ``tries`` transmissions.

        Raises:
            CommandRejected: the firmware answered NAK.
            FirmwareMismatchError: a HELLO was answered with another protocol version.
            PortGone: the transport failed (the channel is closed).
            LinkError: no reply after every try.
        """
        timeout_s = self._settings.reply_timeout_s if timeout_s is None else timeout_s
        tries = self._settings.tries if tries is None else tries
        seq = self._next_seq()
        wire = encode_frame(seq, message)
        self._pending = (seq, message.TYPE)
        try:
            for attempt in range(tries):
                if attempt:
                    self._counters.retries += 1
                reply = self._await_reply(wire, timeout_s)
                if reply is not None:
                    return self._accept(message, reply, reply_type)
        finally:
            self._pending = None
        self._counters.timeouts += 1
        raise LinkError(
            f"no reply from the firmware to {message.TYPE.name} after {tries} tries "
            f"({round(tries * timeout_s * 1000)} ms): check the USB cable and that the "
            "firmware is running"
        )

    def _await_reply(self, wire: bytes, timeout_s: float) -> Message | None:
        """Send once; the reply, or None after a timeout or a frame-level NAK."""
        self._frame_nak = False
        self._reply = None
        self._write(wire)
        deadline = self._clock.now() + timeout_s
        while True:
            self.pump()
            reply = self._take_reply()
            if reply is not None:
                return reply
            now = self._clock.now()
            if self._frame_nak or now >= deadline:
                return None
            self._clock.sleep(min(self._settings.poll_step_s, deadline - now))

    def _take_reply(self) -> Message | None:
        # A method, not an inline read, so type checkers see that pump() may set it.
        reply, self._reply = self._reply, None
        return reply

    def heartbeat_if_idle(self) -> None:
        """Send a PING (not awaited) if nothing was sent for the heartbeat period."""
        if self._clock.now() - self._last_tx_s < self._settings.heartbeat_period_s:
            return
        if self._heartbeat_seq is not None:
            self._counters.heartbeats_unanswered += 1
        self._heartbeat_seq = self._next_seq()
        self._counters.heartbeats += 1
        self._write(encode_frame(self._heartbeat_seq, Ping()))

    def pump(self) -> None:
        """Read what arrived and dispatch every frame in it.

        Raises:
            PortGone: the transport failed (the channel is closed).
        """
        if self._transport is None:
            raise LinkError("not connected to the firmware")
        try:
            data = self._transport.read_available()
        except PortGone:
            self._lose()
            raise
        for item in self._decoder.feed(data):
            if isinstance(item, Packet):
                self._dispatch(item)
            elif item is ErrorCode.BAD_CRC:
                self._counters.crc_errors += 1
            else:
                self._counters.framing_errors += 1

    def _next_seq(self) -> int:
        self._seq = self._seq % 255 + 1
        return self._seq

    def _write(self, data: bytes) -> None:
        if self._transport is None:
            raise LinkError("not connected to the firmware")
        try:
            self._transport.write(data)
        except PortGone:
            self._lose()
            raise
        self._last_tx_s = self._clock.now()

    def _lose(self) -> None:
        self._counters.disconnects += 1
        self.close()

    def _accept(self, message: Message, reply: Message, reply_type: type[_R]) -> _R:
        if isinstance(reply, Nak):
            self._counters.naks += 1
            raise CommandRejected(reply, message)
        if isinstance(reply, Ack) and reply.duplicate:
            self._counters.duplicate_acks += 1
        if not isinstance(reply, reply_type):  # the caller asked for the wrong reply type
            raise LinkError(f"{message.TYPE.name} was answered with {reply.TYPE.name}")
        return reply

    def _dispatch(self, packet: Packet) -> None:
        self._counters.frames_received += 1
        self.last_rx_s = self._clock.now()
        if self._answers_hello(packet) and packet.body and packet.body[0] != PROTOCOL_VERSION:
            # Checked before decoding: another version may lay HELLO_INFO out differently,
            # but its first byte stays the protocol version.
            raise FirmwareMismatchError(
                f"firmware speaks protocol v{packet.body[0]}, this companion speaks "
                f"v{PROTOCOL_VERSION}: {REFLASH_HINT}"
            )
        try:
            message = packet.message()
        except MessageError:
            self._counters.malformed += 1
            return
        if message.TYPE in UNSOLICITED:
            self._on_unsolicited(packet.seq, message)
        elif is_command(message.TYPE):
            self._counters.malformed += 1  # the firmware never sends commands
        elif packet.seq == 0 and isinstance(message, Nak):
            self._counters.frame_naks += 1  # frame-level: seq 0, rejected_type 0
            self._frame_nak = self._pending is not None
        elif self._matches(packet.seq, message):
            self._reply = message
        elif isinstance(message, Ack | Nak) and packet.seq == self._heartbeat_seq:
            self._heartbeat_seq = None
        else:
            self._counters.stray_replies += 1

    def _answers_hello(self, packet: Packet) -> bool:
        return packet.type == MsgType.HELLO_INFO and self._pending == (packet.seq, MsgType.HELLO)

    def _matches(self, seq: int, reply: Message) -> bool:
        """Does ``reply`` answer the pending command: same seq, and its type?"""
        if self._pending is None or seq != self._pending[0]:
            return False
        command = self._pending[1]
        if isinstance(reply, Nak):
            return reply.rejected_type == command
        if isinstance(reply, Ack):
            return reply.acked_type == command and REPLY_TO[command] is MsgType.ACK
        return REPLY_TO[command] is reply.TYPE
