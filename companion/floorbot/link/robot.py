"""The typed Robot API: the companion's only handle on the firmware.

SI units in, SI units out; firmware units are converted by :mod:`floorbot.link.units` and
:class:`~floorbot.link.firmware_settings.FirmwareSettings`, called from here. The Robot is
single-threaded and looks at the link only inside its methods, so a strategy calls
:meth:`Robot.wait` (or :meth:`Robot.service` from its loop) instead of sleeping.

Sessions: :meth:`Robot.connect` opens the transport, handshakes (HELLO), sends the
configuration and stops the motors. When the port is lost the Robot marks itself
disconnected; :meth:`Robot.service` and the commands reopen it at the reconnect period and
start a new session the same way, so the robot comes back stopped and configured. A
command issued while disconnected raises LinkError.

E-stop: the firmware's latch lives in RAM, so any reset of the Uno (the DTR pulse of a
reconnect, a brown-out, its hardware watchdog) clears it. The Robot remembers the user's
:meth:`Robot.estop` until :meth:`Robot.clear_estop` succeeds, and every new session latches
it again (ESTOP instead of the closing STOP of the handshake) before any motion command.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections import deque
from collections.abc import Callable
from typing import Literal, TypeVar

from floorbot.clock import Clock
from floorbot.errors import FirmwareMismatchError, LinkError
from floorbot.link.channel import REFLASH_HINT, Channel, LinkCounters, LinkSettings
from floorbot.link.codes import (
    MOTOR_PORTS,
    PROTOCOL_VERSION,
    TELEMETRY_PERIOD_MAX_MS,
    TELEMETRY_PERIOD_MIN_MS,
    Capability,
    ConfigKey,
    ErrorCode,
    EventCode,
    LookPreset,
)
from floorbot.link.errors import CommandRejected
from floorbot.link.firmware_settings import FirmwareSettings
from floorbot.link.protocol import (
    Ack,
    Bye,
    ConfigGet,
    ConfigReset,
    ConfigSet,
    ConfigValue,
    Drive,
    EStop,
    EStopClear,
    Event,
    Hello,
    HelloInfo,
    Look,
    Message,
    MotorTest,
    Pan,
    Ping,
    SetTelemetry,
    StatusBlock,
    StatusInfo,
    StatusRequest,
    Stop,
    TelemetryReport,
)
from floorbot.link.status import RobotEvent, Status, TelemetrySample
from floorbot.link.transport import PortGone, Transport
from floorbot.link.units import duty_to_output, round_half_away

_PAN_POLL_MARGIN_S = 0.05  # [s] past the settle time, ask STATUS if no PAN_SETTLED came
_PAN_POLL_PERIOD_S = 0.1  # [s] between those STATUS polls

_R = TypeVar("_R", bound=Message)


class Robot:
    """The firmware behind a byte transport, with SI units.

    Args:
        transport_factory: opens a fresh Transport; called by :meth:`connect` and again
            to reconnect. It raises a LinkError (e.g. PortGone) when it cannot open.
        clock: the only source of time and of waiting.
        settings: link timing.
        firmware: the configuration sent after every handshake (default: the firmware's
            own defaults); :meth:`configure` replaces it.
        on_telemetry: called with each TelemetrySample as it is decoded.
        on_event: called with each RobotEvent as it is decoded.

    The callbacks run inside whichever Robot method is reading the link; they must not
    call the Robot themselves (queue the work instead).
    """

    def __init__(
        self,
        transport_factory: Callable[[], Transport],
        clock: Clock,
        settings: LinkSettings | None = None,
        firmware: FirmwareSettings | None = None,
        on_telemetry: Callable[[TelemetrySample], None] | None = None,
        on_event: Callable[[RobotEvent], None] | None = None,
    ) -> None:
        self._factory = transport_factory
        self._clock = clock
        self._settings = settings or LinkSettings()
        self._firmware = firmware or FirmwareSettings()
        self._check_watchdog(self._firmware)
        self._on_telemetry = on_telemetry
        self._on_event = on_event
        self.telemetry_queue: deque[TelemetrySample] = deque(maxlen=self._settings.queue_length)
        self.event_queue: deque[RobotEvent] = deque(maxlen=self._settings.queue_length)
        self._event_counts = dict.fromkeys(EventCode, 0)
        self._counters = LinkCounters()
        self._channel = Channel(clock, self._settings, self._counters, self._unsolicited)
        self._hello: HelloInfo | None = None  # the current session's HELLO_INFO
        self._want_connection = False  # connect() succeeded and close() was not called
        self._next_reconnect_s = -math.inf
        self._lost_at_s = -math.inf
        self._unsolicited_seq: int | None = None  # last TELEMETRY/EVENT seq seen
        self._resync_needed = False  # the firmware rebooted mid-session
        self._pan_target_deg: int | None = None
        self._pan_sent_s = -math.inf
        self._pan_settled = False
        self._estop_requested = False  # the user's e-stop, latched again in every session
        self._telemetry_period_ms = 0  # re-sent after every handshake

    # --- connection -------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """True while the transport is open and its session's handshake has completed."""
        return self._channel.is_open and self._hello is not None

    @property
    def hello(self) -> HelloInfo | None:
        """The firmware's HELLO_INFO of the current session (None when disconnected)."""
        return self._hello if self._channel.is_open else None

    @property
    def firmware_settings(self) -> FirmwareSettings:
        """The configuration last sent (re-sent after every handshake)."""
        return self._firmware

    @property
    def counters(self) -> LinkCounters:
        """A snapshot of the link counters."""
        return dataclasses.replace(self._counters)

    @property
    def event_counts(self) -> dict[EventCode, int]:
        """Events received since construction, by code."""
        return dict(self._event_counts)

    @property
    def servo_deg(self) -> int:
        """The servo position [deg] last commanded (PAN or LOOK), or the centre preset,
        where the firmware puts it at every boot and handshake."""
        if self._pan_target_deg is None:
            return self._firmware.pan_centre_deg
        return self._pan_target_deg

    @property
    def link_age_s(self) -> float:
        """[s] since the last valid frame from the firmware (inf before the first)."""
        return self._clock.now() - self._channel.last_rx_s

    def connect(self) -> HelloInfo:
        """Open the transport, handshake, send the configuration, and stop the motors.

        Raises:
            PortGone: the transport cannot be opened.
            FirmwareMismatchError: the firmware speaks another protocol version.
            LinkError: no HELLO_INFO within the handshake window, or a command failed.
        """
        self._want_connection = False
        self._channel.close()
        hello = self._open()
        self._want_connection = True
        return hello

    def close(self) -> None:
        """Stop the motors and say goodbye (best effort), release the transport; no
        reconnection.

        A firmware with the GOODBYE capability gets BYE: it stops, and the silence that
        follows is a normal end, not a link loss (its watchdog counts no trip, ``floorbot
        status`` shows no "stopped by link watchdog"). An older one gets STOP, and its
        watchdog trips once the heartbeats stop.
        """
        self._want_connection = False
        if self.connected:
            hello = self._hello
            goodbye = hello is not None and bool(hello.capabilities & Capability.GOODBYE)
            with contextlib.suppress(LinkError):
                self._channel.transact(Bye() if goodbye else Stop(), Ack)
        self._channel.close()

    def __enter__(self) -> Robot:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- motion -----------------------------------------------------------------------

    def drive(self, left_duty: float, right_duty: float) -> None:
        """Set the side targets, each a fraction of full PWM in [−1, 1] (+ = forward).

        The firmware ramps towards them. Duty is rounded half away from zero to
        −255..255: 1.0 → 255, 0.5 → 128, −0.5 → −128.

        Raises:
            ValueError: a duty outside [−1, 1].
            CommandRejected: e.g. the e-stop is latched.
            LinkError: no reply, or not connected.
        """
        left = duty_to_output(left_duty, "left_duty")
        right = duty_to_output(right_duty, "right_duty")
        self._command(Drive(left, right), Ack)

    def stop(self) -> None:
        """Every output to 0 at once, without ramp."""
        self._command(Stop(), Ack)

    def estop(self) -> None:
        """Stop and latch: drive() and motor_test() are refused until clear_estop().

        The request stands across reconnections and firmware resets, even when this call
        raises LinkError because the link is down: the next session latches it.
        """
        self._estop_requested = True
        self._command(EStop(), Ack)

    def clear_estop(self) -> None:
        """Release the e-stop latch; the motors stay stopped. Until it succeeds the e-stop
        stays requested."""
        self._command(EStopClear(), Ack)
        self._estop_requested = False

    @property
    def estop_requested(self) -> bool:
        """True from estop() until a successful clear_estop(): every session latches it."""
        return self._estop_requested

    def motor_test(self, port: int, duty: float) -> None:
        """Drive port ``port`` (0..3 = M1..M4) at ``duty`` [−1, 1], bypassing mapping and trim.

        Raises:
            ValueError: port outside 0..3 or duty outside [−1, 1].
        """
        if port not in range(MOTOR_PORTS):
            raise ValueError(f"port must be 0..{MOTOR_PORTS - 1} (M1..M{MOTOR_PORTS}), got {port}")
        self._command(MotorTest(port, duty_to_output(duty)), Ack)

    # --- camera pan -------------------------------------------------------------------

    def pan(self, angle_rad: float) -> None:
        """Turn the camera to ``angle_rad`` [rad] from the centre preset, + = left (CCW).

        Converted to a servo position with the configured presets
        (:meth:`FirmwareSettings.servo_deg_for_pan`). Call :meth:`wait_pan_settled` before
        grabbing a frame.

        Raises:
            ValueError: the angle falls outside the servo limits.
        """
        deg = self._firmware.servo_deg_for_pan(angle_rad)
        self._pan_command(Pan(deg), deg)

    def look(self, preset: Literal["left", "centre", "right"]) -> None:
        """Turn the camera to a preset."""
        try:
            look = LookPreset[preset.upper()]
        except KeyError:
            raise ValueError(
                f"preset must be 'left', 'centre' or 'right', got {preset!r}"
            ) from None
        self._pan_command(Look(look), self._firmware.preset_deg(look))

    def wait_pan_settled(self, timeout_s: float) -> bool:
        """Service the link until the last pan has settled; False after ``timeout_s`` [s].

        Settled means the firmware's PAN_SETTLED event for the commanded angle arrived. If
        it has not come by the configured settle time plus 50 ms, the status flag is polled
        every 100 ms instead, so a lost event costs a STATUS round trip, not the timeout.
        """
        deadline = self._clock.now() + timeout_s
        next_poll = self._pan_sent_s + self._firmware.pan_settle_s + _PAN_POLL_MARGIN_S
        while not self._pan_settled:
            now = self._clock.now()
            if now >= deadline:
                return False
            if now >= next_poll:
                self.status()
                next_poll = self._clock.now() + _PAN_POLL_PERIOD_S
            else:
                self.wait(min(self._settings.wait_step_s, deadline - now, next_poll - now))
        return True

    def _pan_command(self, message: Pan | Look, target_deg: int) -> None:
        previous = (self._pan_target_deg, self._pan_settled, self._pan_sent_s)
        # Set before sending: PAN_SETTLED may arrive right behind the ACK, in the same read.
        self._pan_target_deg, self._pan_settled = target_deg, False
        self._pan_sent_s = self._clock.now()
        try:
            self._command(message, Ack)
        except CommandRejected:
            self._pan_target_deg, self._pan_settled, self._pan_sent_s = previous
            raise

    # --- configuration, status, telemetry ---------------------------------------------

    def configure(self, firmware: FirmwareSettings) -> None:
        """Send every setting and read each back; it is re-sent after every handshake.

        Raises:
            ValueError: a watchdog timeout shorter than two heartbeat periods.
            LinkError: a setting was refused or did not read back as sent.
        """
        self._check_watchdog(firmware)
        self._ensure_ready()
        self._firmware = firmware
        self._send_configuration()

    def reset_config(self) -> None:
        """Every firmware setting back to its default (CONFIG_RESET)."""
        self._command(ConfigReset(), Ack)
        self._firmware = FirmwareSettings()

    def config_get(self, key: ConfigKey) -> int:
        """The firmware's value of ``key`` in the key's wire unit (``key.unit``)."""
        self._ensure_ready()
        return self._config_get(key)

    def status(self) -> Status:
        """Ask for the status block (STATUS) and return it in SI."""
        return self._status(self._command(StatusRequest(), StatusInfo).block)

    def telemetry(self, period_s: float) -> None:
        """Have the firmware send its status every ``period_s`` [s] (0.02..5), 0 = off.

        Samples land in :attr:`telemetry_queue` (and go to ``on_telemetry``) whenever the
        link is serviced. The period is sent again after every new handshake (a reconnect
        or a reboot of the firmware starts with telemetry off).
        """
        period_ms = 0 if period_s == 0 else round_half_away(period_s * 1000.0)
        if period_ms != 0 and not TELEMETRY_PERIOD_MIN_MS <= period_ms <= TELEMETRY_PERIOD_MAX_MS:
            raise ValueError(
                f"telemetry period must be 0 (off) or {TELEMETRY_PERIOD_MIN_MS / 1000}.."
                f"{TELEMETRY_PERIOD_MAX_MS / 1000} s, got {period_s}"
            )
        self._command(SetTelemetry(period_ms), Ack)
        self._telemetry_period_ms = period_ms

    def ping(self) -> float:
        """Round trip of one PING [s]."""
        start = self._clock.now()
        self._command(Ping(), Ack)
        return self._clock.now() - start

    # --- servicing --------------------------------------------------------------------

    def service(self) -> None:
        """Process received bytes, keep the link alive, and reconnect if it was lost.

        Link trouble does not raise here (watch :attr:`connected` and :attr:`counters`),
        except FirmwareMismatchError when a new session finds another protocol version.
        """
        if not self._channel.is_open:
            if self._want_connection:
                self._try_reconnect()
            return
        try:
            self._channel.pump()
            if self._resync_needed:
                self._resync()
            else:
                self._channel.heartbeat_if_idle()
        except FirmwareMismatchError:
            raise
        except PortGone:
            self._lost()
        except LinkError:
            pass

    def wait(self, seconds: float) -> None:
        """Let ``seconds`` [s] pass on the clock, servicing the link every ≤ 10 ms."""
        end = self._clock.now() + seconds
        while True:
            self.service()
            remaining = end - self._clock.now()
            if remaining <= 0:
                return
            self._clock.sleep(min(self._settings.wait_step_s, remaining))

    # --- internals: sessions ----------------------------------------------------------

    def _check_watchdog(self, firmware: FirmwareSettings) -> None:
        if firmware.watchdog_s < 2 * self._settings.heartbeat_period_s:
            raise ValueError(
                f"watchdog_s {firmware.watchdog_s} s must be at least two heartbeat periods "
                f"({2 * self._settings.heartbeat_period_s} s), or a healthy link would trip it"
            )

    def _open(self) -> HelloInfo:
        """Open a transport and start a session on it; on failure leave it closed."""
        self._channel.attach(self._factory())
        try:
            return self._start_session()
        except LinkError:
            self._channel.close()
            raise

    def _start_session(self) -> HelloInfo:
        """Handshake, configure, stop: the robot is left stopped and configured, and
        e-stopped again if the user's e-stop stands (a reset cleared the firmware's latch)."""
        self._hello = None
        self._resync_needed = False
        self._unsolicited_seq = None
        self._pan_target_deg, self._pan_settled = None, False  # a reboot re-centres it
        try:
            hello = self._channel.transact(
                Hello(PROTOCOL_VERSION),
                HelloInfo,
                timeout_s=self._settings.hello_retry_s,
                tries=self._settings.hello_tries,
            )
        except FirmwareMismatchError:
            self._want_connection = False
            raise
        except (PortGone, CommandRejected):
            raise
        except LinkError as exc:
            raise LinkError(
                f"no answer to HELLO within {self._settings.handshake_timeout_s} s: is the Uno "
                f"running the floorbot firmware? ({REFLASH_HINT})"
            ) from exc
        self._hello = hello
        self._send_configuration()
        self._channel.transact(EStop() if self._estop_requested else Stop(), Ack)
        if self._telemetry_period_ms:
            # a new session starts with telemetry off; dead reckoning needs it back
            self._channel.transact(SetTelemetry(self._telemetry_period_ms), Ack)
        return hello

    def _resync(self) -> None:
        """The firmware rebooted under a live session: its configuration is back to defaults."""
        self._counters.firmware_resets += 1
        try:
            self._start_session()
        except FirmwareMismatchError:
            self._channel.close()
            raise
        except LinkError:
            self._lost()

    def _try_reconnect(self) -> None:
        now = self._clock.now()
        if now < self._next_reconnect_s:
            return
        self._next_reconnect_s = now + self._settings.reconnect_period_s
        try:
            self._open()
        except FirmwareMismatchError:
            raise
        except LinkError:
            self._counters.reconnect_failures += 1
            return
        self._counters.reconnects += 1

    def _lost(self) -> None:
        """The session ended under us: close and schedule the first reconnection."""
        if self._channel.is_open:  # else the channel saw PortGone and counted it
            self._counters.disconnects += 1
        self._channel.close()
        self._lost_at_s = self._clock.now()
        self._next_reconnect_s = self._lost_at_s + self._settings.reconnect_period_s

    def _ensure_ready(self) -> None:
        """Raise LinkError unless a session is up (reconnecting first, if that is due)."""
        if not self._channel.is_open and self._want_connection:
            self._try_reconnect()
        if self._resync_needed and self._channel.is_open:
            self._resync()
        if self.connected:
            return
        if not self._want_connection:
            raise LinkError("not connected to the firmware: call Robot.connect() first")
        raise LinkError(
            f"not connected to the firmware: the link was lost "
            f"{self._clock.now() - self._lost_at_s:.1f} s ago; reconnecting every "
            f"{self._settings.reconnect_period_s} s"
        )

    def _command(self, message: Message, reply_type: type[_R]) -> _R:
        self._ensure_ready()
        try:
            try:
                return self._channel.transact(message, reply_type)
            except CommandRejected as rejected:
                if rejected.nak.error != ErrorCode.NO_SESSION:
                    raise
                # The firmware rebooted and its BOOT event was lost: it refuses motion
                # until a new handshake. Configure it again, then send the command once more.
                self._resync_needed = True
                self._ensure_ready()
                return self._channel.transact(message, reply_type)
        except PortGone:
            self._lost()
            raise

    def _send_configuration(self) -> None:
        """CONFIG_SET every key, in an order no servo rule can refuse, then verify.

        The servo limits are opened to 0..180 first (valid whatever the presets), then
        every other key, presets included, is set, and the real limits last.
        """
        values = self._firmware.to_config_values()
        limits = {
            ConfigKey.SERVO_MIN_DEG: ConfigKey.SERVO_MIN_DEG.minimum,
            ConfigKey.SERVO_MAX_DEG: ConfigKey.SERVO_MAX_DEG.maximum,
        }
        order = [*limits.items()]
        order += [(key, value) for key, value in values.items() if key not in limits]
        order += [(key, values[key]) for key in limits]
        for key, value in order:
            self._channel.transact(ConfigSet(key, value), Ack)
        for key, value in values.items():
            held = self._config_get(key)
            if held != value:
                raise LinkError(
                    f"the firmware holds {key.name}={held} after CONFIG_SET {value}: does it "
                    f"implement another protocol table? ({REFLASH_HINT})"
                )

    def _config_get(self, key: ConfigKey) -> int:
        reply = self._channel.transact(ConfigGet(key), ConfigValue)
        if reply.key != key:
            raise LinkError(f"CONFIG_GET {key.name} was answered for key {reply.key}")
        return reply.value

    # --- internals: unsolicited frames ------------------------------------------------

    def _status(self, block: StatusBlock) -> Status:
        status = Status.from_block(block, self._firmware)
        if status.pan_settled and self._pan_target_deg in (None, status.servo_deg):
            self._pan_settled = True
        return status

    def _unsolicited(self, seq: int, message: Message) -> None:
        if isinstance(message, Event) and message.event == EventCode.BOOT:
            # The counter restarted with the firmware. A BOOT before this session's
            # HELLO_INFO is the boot the handshake waited for; a later one is a reboot.
            self._resync_needed = self._hello is not None
        elif self._unsolicited_seq is not None:
            self._counters.unsolicited_missed += (seq - self._unsolicited_seq - 1) % 256
        self._unsolicited_seq = seq
        if isinstance(message, TelemetryReport):
            self._handle_telemetry(seq, message.block)
        elif isinstance(message, Event):
            self._handle_event(seq, message)

    def _handle_telemetry(self, seq: int, block: StatusBlock) -> None:
        sample = TelemetrySample(self._clock.now(), seq, self._status(block))
        self.telemetry_queue.append(sample)
        if self._on_telemetry is not None:
            self._on_telemetry(sample)

    def _handle_event(self, seq: int, message: Event) -> None:
        try:
            code = EventCode(message.event)
        except ValueError:
            self._counters.malformed += 1
            return
        if code is EventCode.PAN_SETTLED and self._pan_target_deg in (None, message.arg8):
            self._pan_settled = True
        elif code is EventCode.REPLIES_DROPPED:
            self._counters.firmware_replies_dropped += message.arg16
        event = RobotEvent(self._clock.now(), seq, code, message.arg8, message.arg16)
        self.event_queue.append(event)
        self._event_counts[code] += 1
        if self._on_event is not None:
            self._on_event(event)
