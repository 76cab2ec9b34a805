"""A cleaning session: a Robot, a Perception, a Strategy and a Clock, the same with and
without a robot (on hardware: pyserial, the camera and the wall clock; in simulation: the
simulated cable, the oracle or the rendered camera, and the virtual clock).

Strategies are written as plain sequential code that waits through ``ctx.wait`` (which
keeps the link alive); the session restarts a strategy after the link came back, and
always leaves the robot stopped.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from floorbot.clock import Clock
from floorbot.errors import FirmwareMismatchError, HardwareFaultError, LinkError
from floorbot.link.robot import Robot
from floorbot.link.status import Status
from floorbot.perception import Perception, VirtualScan

RECONNECT_PATIENCE_S = 30.0  # [s] a link lost longer than this ends the session


@dataclass(frozen=True)
class SessionEvent:
    """One line of the event log: simulated or wall time [s], a kind, free text."""

    t_s: float
    kind: str
    detail: str


@dataclass
class EventLog:
    """Events of a session, in order (written to the run folder as events.csv)."""

    clock: Clock
    events: list[SessionEvent] = field(default_factory=list)
    start_s: float = 0.0

    def __call__(self, kind: str, detail: str = "") -> None:
        self.events.append(SessionEvent(self.clock.now() - self.start_s, kind, detail))

    def count(self, kind: str) -> int:
        """Events of one kind."""
        return sum(1 for e in self.events if e.kind == kind)


@dataclass
class SessionContext:
    """What a strategy works with. Times [s] are the session clock's."""

    robot: Robot
    perception: Perception
    clock: Clock
    deadline_s: float
    log: EventLog
    finished: str | None = None

    def done(self) -> bool:
        """True once the session's time is up, or the strategy said it has finished."""
        return self.finished is not None or self.clock.now() >= self.deadline_s

    def finish(self, reason: str) -> None:
        """The strategy has done its work (the floor is clean): end the session early."""
        self.finished = reason

    def wait(self, seconds: float) -> None:
        """Let time pass while the link is kept alive (never sleep any other way)."""
        self.robot.wait(seconds)

    def scan(self) -> VirtualScan:
        """What perception sees now."""
        return self.perception.scan()


class Strategy(Protocol):
    """How the robot cleans: runs until ``ctx.done()``, may raise LinkError."""

    name: str

    def run(self, ctx: SessionContext) -> None:
        """Drive the robot until the session is over."""
        ...


@dataclass(frozen=True)
class SessionOutcome:
    """How a session ended: ``completed`` or not, and why; the firmware's last status
    block (its own error counters), None if it could not be read."""

    completed: bool
    reason: str
    final_status: Status | None = None


def run_session(
    robot: Robot,
    perception: Perception,
    strategy: Strategy,
    clock: Clock,
    duration_s: float,
    log: EventLog,
    connected: Callable[[], None] | None = None,
) -> SessionOutcome:
    """Connect, run ``strategy`` for ``duration_s`` [s], stop the robot, disconnect.

    Link loss mid-session: the firmware's watchdog has stopped the robot; the session
    waits (servicing the Robot, which reconnects) up to RECONNECT_PATIENCE_S, then runs
    the strategy again from its start. A hardware fault (camera gone) ends the session
    with the robot stopped. ``connected`` is called once the first handshake is done.
    """
    robot.connect()
    log.start_s = clock.now()
    log("session", f"connected; strategy {strategy.name}, perception {perception.name}")
    if connected is not None:
        connected()
    ctx = SessionContext(robot, perception, clock, clock.now() + duration_s, log)
    outcome = SessionOutcome(True, "duration reached")
    try:
        while not ctx.done():
            try:
                strategy.run(ctx)
            except FirmwareMismatchError:
                raise
            except LinkError as exc:
                log("link", f"lost: {exc}")
                if not _await_reconnect(robot, clock, ctx.deadline_s):
                    outcome = SessionOutcome(False, "the link to the robot was lost for good")
                    break
                log("link", "reconnected; the strategy starts again")
    except HardwareFaultError as exc:
        log("fault", str(exc))
        outcome = SessionOutcome(False, str(exc))
    finally:
        final = _stop_quietly(robot, log)
    if outcome.completed and ctx.finished is not None:
        outcome = SessionOutcome(True, ctx.finished)
    log("session", f"ended: {outcome.reason}")
    return SessionOutcome(outcome.completed, outcome.reason, final)


def _await_reconnect(robot: Robot, clock: Clock, deadline_s: float) -> bool:
    give_up = min(deadline_s, clock.now() + RECONNECT_PATIENCE_S)
    while not robot.connected:
        if clock.now() >= give_up:
            return clock.now() >= deadline_s  # the session simply ran out of time
        robot.wait(0.1)
    return True


def _stop_quietly(robot: Robot, log: EventLog) -> Status | None:
    """STOP, read the firmware's counters, disconnect; never raises a link error."""
    status = None
    try:
        robot.stop()
        status = robot.status()
    except LinkError as exc:
        # Unreachable firmware stops on its own: its watchdog cuts the motors.
        log("link", f"final STOP not acknowledged ({exc}); the firmware watchdog stops it")
    finally:
        robot.close()
    return status
