"""The firmware in the loop: the Uno firmware's portable core (firmware/lib/, C++) built
for the host by cffi (``floorbot.sim.board._firmware``), on a virtual board.

This is not a model of the firmware: it is the firmware. The simulated motors move only by
what :meth:`HostFirmware.outputs` reports after the core has parsed the companion's bytes.
Time is virtual [ms] and moves only when :meth:`run_until` is called.
"""

from __future__ import annotations

from dataclasses import dataclass

from floorbot.errors import FloorbotError

try:
    from floorbot.sim.board._firmware import ffi, lib
except ImportError as exc:  # the extension is built by `pip install` (setup.py)
    raise FloorbotError(
        "the firmware core for the simulator (floorbot.sim.board._firmware) is not built: "
        "reinstall the package with `pip install -e .` from the repository root "
        "(it needs a C++ compiler)"
    ) from exc

_TX_CHUNK = 4096  # [bytes] read out per call


@dataclass(frozen=True)
class BoardOutputs:
    """What the virtual motor shield and servo are driven with.

    Attributes:
        motors: ports M1..M4 in firmware units, -255..255, + = AFMotor FORWARD.
        servo_deg: [deg] the pan servo's commanded angle.
    """

    motors: tuple[int, int, int, int]
    servo_deg: int


class HostFirmware:
    """One virtual Uno running the firmware core.

    Args:
        capabilities: extra protocol capability bits the board reports (e.g. encoders);
            SIMULATED and MOTOR_TEST are always set.
    """

    def __init__(self, capabilities: int = 0) -> None:
        handle = lib.fb_host_new(capabilities)
        self._host = ffi.gc(handle, lib.fb_host_free)
        self._tx = ffi.new("uint8_t[]", _TX_CHUNK)
        self._motors = ffi.new("int16_t[4]")
        self._servo = ffi.new("uint8_t *")
        self._targets = ffi.new("int16_t[2]")

    @property
    def now_ms(self) -> int:
        """[ms] the board's virtual clock."""
        return int(lib.fb_host_now_ms(self._host))

    @property
    def rx_overruns(self) -> int:
        """Bytes lost because the 64-byte receive buffer was full."""
        return int(lib.fb_host_rx_overruns(self._host))

    def reset(self) -> None:
        """Reset the board, as the AVR watchdog or the reset button would."""
        lib.fb_host_reset(self._host)

    def receive(self, data: bytes) -> int:
        """Bytes arriving on the UART now; returns how many fit the receive buffer."""
        if not data:
            return 0
        return int(lib.fb_host_receive(self._host, data, len(data)))

    def run_until(self, t_ms: int) -> None:
        """Run the main loop once per virtual millisecond up to ``t_ms`` [ms]."""
        lib.fb_host_run(self._host, t_ms & 0xFFFFFFFF)

    def transmitted(self) -> bytes:
        """The bytes the firmware has sent since the last call."""
        chunks = []
        while True:
            n = int(lib.fb_host_transmitted(self._host, self._tx, _TX_CHUNK))
            if n == 0:
                break
            chunks.append(bytes(ffi.buffer(self._tx, n)))
        return b"".join(chunks)

    def outputs(self) -> BoardOutputs:
        """The current motor port and servo outputs."""
        lib.fb_host_outputs(self._host, self._motors, self._servo)
        m = self._motors
        return BoardOutputs((int(m[0]), int(m[1]), int(m[2]), int(m[3])), int(self._servo[0]))

    def motors(self) -> tuple[int, int, int, int]:
        """The current motor port outputs (``outputs().motors``, for the physics step)."""
        lib.fb_host_outputs(self._host, self._motors, self._servo)
        m = self._motors
        return int(m[0]), int(m[1]), int(m[2]), int(m[3])

    def targets(self) -> tuple[int, int]:
        """The side targets (left, right) the firmware holds now, -255..255 (the last
        DRIVE it executed, or 0 after a stop)."""
        lib.fb_host_targets(self._host, self._targets, self._targets + 1)
        return int(self._targets[0]), int(self._targets[1])

    def set_encoders(self, left: int, right: int) -> None:
        """Raw encoder edge counts the board's encoder inputs see (wrapping at 2**16)."""
        lib.fb_host_set_encoders(self._host, left & 0xFFFF, right & 0xFFFF)
