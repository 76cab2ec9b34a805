"""The session loop: a Robot, a Perception, a Strategy and a Clock, the same with and
without a robot (on hardware: pyserial, the camera and the wall clock; in simulation: the
simulated cable, the oracle or the rendered camera, and the virtual clock).

Strategies are written as plain sequential code that waits through ``ctx.wait`` (which
keeps the link alive); the session runs a strategy again after the link came back, and
always leaves the robot stopped.

Between the strategy's steps (each ``ctx.wait``, ``ctx.scan`` and ``ctx.done``, at least
every ``TICK_STEP_S`` of session time) the session looks at the user's requests (the
emergency stop of the live page or the terminal, :class:`SessionControl`) and runs its
monitors (``on_tick``: the run record, the progress line, the live page). A monitor
reads the session's state and writes files; it never commands the robot.

How a session ends (:class:`SessionOutcome`, ``end``): its time is up ("duration"), the
strategy finished the floor ("finished") or gave up (it cannot go on: "gave_up", e.g. lost
for good), the link stayed lost ("link_lost"), a
hardware fault such as a camera that stopped delivering ("fault"), the user's emergency
stop ("estop"), or Ctrl-C / SIGTERM ("interrupted"); the wiring adds "crashed" (a bug
ended the process: the record is closed all the same) and "running" (a provisional
report). Only the first two are completed.
Every way out stops the robot and says goodbye to the firmware (:meth:`Robot.close`).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Literal, Protocol

from floorbot.clock import Clock
from floorbot.errors import FirmwareMismatchError, HardwareFaultError, LinkError
from floorbot.link.robot import Robot
from floorbot.link.status import Status
from floorbot.perception import Perception, VirtualScan

RECONNECT_PATIENCE_S = 30.0  # [s] a link lost longer than this ends the session
TICK_STEP_S = 0.05  # [s] the longest the session goes without looking at requests
RECONNECT_STEP_S = 0.1  # [s] how often a lost link is looked at while waiting for it

EndKind = Literal[
    "duration",
    "finished",
    "gave_up",
    "link_lost",
    "fault",
    "estop",
    "interrupted",
    "crashed",
    "running",
]


@dataclass(frozen=True)
class SessionEvent:
    """One line of the event log: session time [s] (since the session's start), a kind,
    free text."""

    t_s: float
    kind: str
    detail: str


@dataclass
class EventLog:
    """Events of a session, in order (written to the run folder as events.csv).

    Attributes:
        clock: the session's clock.
        events: every event so far.
        start_s: [s] clock time of the session's start (a resumed session's start lies
            before the process began: its elapsed time goes on).
        listeners: called with each new event (the run record writes it at once).
    """

    clock: Clock
    events: list[SessionEvent] = field(default_factory=list)
    start_s: float = 0.0
    listeners: list[Callable[[SessionEvent], None]] = field(default_factory=list)

    def __call__(self, kind: str, detail: str = "") -> None:
        event = SessionEvent(self.clock.now() - self.start_s, kind, detail)
        self.events.append(event)
        for listener in self.listeners:
            listener(event)

    def count(self, kind: str) -> int:
        """Events of one kind."""
        return sum(1 for e in self.events if e.kind == kind)

    def count_detail(self, kind: str, starting: str) -> int:
        """Events of one kind whose detail starts so."""
        return sum(1 for e in self.events if e.kind == kind and e.detail.startswith(starting))

    def counts(self) -> dict[str, int]:
        """Events by kind, kinds sorted."""
        return {kind: self.count(kind) for kind in sorted({e.kind for e in self.events})}

    def elapsed_s(self) -> float:
        """[s] session time now."""
        return self.clock.now() - self.start_s


class SessionControl:
    """What the user asks of a running session from outside its thread (the live page's
    button, a key in the terminal): thread-safe; the session acts on it within
    ``TICK_STEP_S`` of session time."""

    def __init__(self) -> None:
        self._estop = threading.Event()
        self._lock = threading.Lock()
        self._source = ""

    def request_estop(self, source: str) -> None:
        """Ask for an emergency stop; ``source`` says who asked ("the live page")."""
        with self._lock:
            if not self._estop.is_set():
                self._source = source
                self._estop.set()

    @property
    def estop_requested(self) -> bool:
        """True once an emergency stop was asked for."""
        return self._estop.is_set()

    @property
    def estop_source(self) -> str:
        """Who asked for the emergency stop ("" if nobody did)."""
        with self._lock:
            return self._source


class EmergencyStop(Exception):  # noqa: N818 (an event, not an error)
    """The user's emergency stop: raised in the strategy to end the session at once."""


@dataclass
class SessionContext:
    """What a strategy works with. Times [s] are the session clock's.

    Attributes:
        robot, perception, clock: the session's.
        deadline_s: [s] clock time the session's time is up.
        log: the event log.
        finished: why the strategy ended the session early, None while it goes on.
        finished_completed: whether that early end completed the session.
        control: the user's requests, or None.
        on_tick: the monitors, called between the strategy's steps, or None.
    """

    robot: Robot
    perception: Perception
    clock: Clock
    deadline_s: float
    log: EventLog
    finished: str | None = None
    control: SessionControl | None = None
    on_tick: Callable[[], None] | None = None
    finished_completed: bool = True
    interrupts: list[int] | None = None

    def done(self) -> bool:
        """True once the session's time is up, or the strategy said it has finished."""
        self.check()
        return self.finished is not None or self.clock.now() >= self.deadline_s

    def finish(self, reason: str, completed: bool = True) -> None:
        """End the session early: the strategy has done its work (the floor is clean), or
        (``completed`` False) it cannot go on (lost for good)."""
        self.finished = reason
        self.finished_completed = completed

    def wait(self, seconds: float) -> None:
        """Let time pass while the link is kept alive (never sleep any other way)."""
        end = self.clock.now() + seconds
        while True:
            self.check()
            remaining = end - self.clock.now()
            if remaining <= 0:
                return
            self.robot.wait(min(TICK_STEP_S, remaining))

    def scan(self) -> VirtualScan:
        """What perception sees now."""
        self.check()
        return self.perception.scan()

    def check(self) -> None:
        """Act on the user's requests and run the monitors.

        Raises:
            EmergencyStop: the user asked for it (the robot is e-stopped already).
            KeyboardInterrupt: Ctrl-C came, and its own KeyboardInterrupt was lost (see
                :func:`interrupt_latch`).
        """
        if self.interrupts:
            raise KeyboardInterrupt
        control = self.control
        if control is not None and control.estop_requested:
            with contextlib.suppress(LinkError):  # unreachable: its watchdog stops it
                self.robot.estop()
            raise EmergencyStop(control.estop_source)
        if self.on_tick is not None:
            self.on_tick()


class Strategy(Protocol):
    """How the robot cleans: runs until ``ctx.done()``, may raise LinkError."""

    name: str

    def run(self, ctx: SessionContext) -> None:
        """Drive the robot until the session is over."""
        ...


@dataclass(frozen=True)
class SessionOutcome:
    """How a session ended: ``completed`` or not, why (``reason``, for people; ``end``,
    for programs: see the module docstring), and the firmware's last status block (its
    own error counters), None if it could not be read."""

    completed: bool
    reason: str
    final_status: Status | None = None
    end: EndKind = "duration"


@dataclass(frozen=True)
class SessionHooks:
    """What the wiring adds to a session.

    Attributes:
        connected: called once the first handshake is done (the run record starts).
        on_tick: the monitors (see :class:`SessionContext`).
        control: the user's requests from other threads.
        start_s: the session's start on its clock [s] (a resumed session's, from before
            this process); None: when the first handshake is done. Its time is up at
            ``start_s + duration_s``.
    """

    connected: Callable[[], None] | None = None
    on_tick: Callable[[], None] | None = None
    control: SessionControl | None = None
    start_s: float | None = None


def run_session(
    robot: Robot,
    perception: Perception,
    strategy: Strategy,
    clock: Clock,
    duration_s: float,
    log: EventLog,
    connected: Callable[[], None] | None = None,
    hooks: SessionHooks | None = None,
) -> SessionOutcome:
    """Connect, run ``strategy`` for ``duration_s`` [s], stop the robot, say goodbye.

    Link loss mid-session: the firmware's watchdog has stopped the robot; the session
    waits (servicing the Robot, which reconnects) up to RECONNECT_PATIENCE_S, then runs
    the strategy again, which goes on from where it was. A link that does not come back
    in that time (or before the session's time is up) ends the session, not completed. A
    hardware fault (camera gone), the user's emergency stop and Ctrl-C end it with the
    robot stopped. ``connected`` (or ``hooks.connected``) is called once the first
    handshake is done.

    Raises:
        LinkError: the first connection failed (nothing ran).
        FirmwareMismatchError: the firmware speaks another protocol version.
    """
    hooks = hooks or SessionHooks()
    robot.connect()
    log.start_s = clock.now() if hooks.start_s is None else hooks.start_s
    log("session", f"connected; strategy {strategy.name}, perception {perception.name}")
    for started in (connected, hooks.connected):
        if started is not None:
            started()
    ctx = SessionContext(robot, perception, clock, log.start_s + duration_s, log,
                         control=hooks.control, on_tick=hooks.on_tick)  # fmt: skip
    outcome = SessionOutcome(True, "duration reached")
    try:
        with interrupt_latch() as ctx.interrupts:
            outcome = _run_strategy(robot, strategy, ctx) or outcome
    except HardwareFaultError as exc:
        log("fault", str(exc))
        outcome = SessionOutcome(False, str(exc), end="fault")
    except EmergencyStop as exc:
        source = f" ({exc})" if str(exc) else ""
        log("estop", f"emergency stop{source}: the robot is stopped")
        outcome = SessionOutcome(False, f"emergency stop{source}", end="estop")
    except KeyboardInterrupt:
        log("session", "interrupted (Ctrl-C or SIGTERM)")
        outcome = SessionOutcome(False, "interrupted", end="interrupted")
    finally:
        with sigint_deferred() as caught:
            final = _stop_quietly(robot, log)
    if caught and outcome.end != "interrupted":
        outcome = SessionOutcome(False, "interrupted", end="interrupted")
    if outcome.completed and ctx.finished is not None:
        done = ctx.finished_completed
        outcome = SessionOutcome(done, ctx.finished, end="finished" if done else "gave_up")
    log("session", f"ended: {outcome.reason}")
    return SessionOutcome(outcome.completed, outcome.reason, final, outcome.end)


def _run_strategy(robot: Robot, strategy: Strategy, ctx: SessionContext) -> SessionOutcome | None:
    """The strategy until the session is over; an outcome when the link stayed lost."""
    log, clock = ctx.log, ctx.clock
    while not ctx.done():
        try:
            strategy.run(ctx)
        except FirmwareMismatchError:
            raise
        except LinkError as exc:
            lost_at = clock.now()
            log("link", f"lost: {exc}")
            why = _await_reconnect(robot, ctx)
            if why is not None:
                log("link", f"not back: {why}")
                return SessionOutcome(False, f"the link to the robot was lost: {why}",
                                      end="link_lost")  # fmt: skip
            log("link", f"reconnected after {clock.now() - lost_at:.1f} s (handshake done); "
                "the strategy goes on")  # fmt: skip
    return None


def _await_reconnect(robot: Robot, ctx: SessionContext) -> str | None:
    """Wait for the Robot's reconnection (a new handshake); None once it is back, else
    why it is not."""
    clock = ctx.clock
    start = clock.now()
    give_up = min(ctx.deadline_s, start + RECONNECT_PATIENCE_S)
    while not robot.connected:
        now = clock.now()
        if now >= give_up:
            if ctx.deadline_s < start + RECONNECT_PATIENCE_S:
                return f"not back when the session's time was up ({now - start:.0f} s later)"
            return f"not back within {RECONNECT_PATIENCE_S:.0f} s"
        ctx.check()
        robot.wait(RECONNECT_STEP_S)
    return None


def _stop_quietly(robot: Robot, log: EventLog) -> Status | None:
    """STOP, read the firmware's counters, say goodbye; never raises a link error."""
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


def interrupt_latch() -> contextlib.AbstractContextManager[list[int]]:
    """Ctrl-C during the block raises KeyboardInterrupt, as Python's own handler does, and
    is also kept in the list it yields, which :meth:`SessionContext.check` reads: a
    KeyboardInterrupt raised while the main thread runs a finalizer (a garbage-collected
    object's ``__del__``) is printed as "Exception ignored" and lost. (Suspected, not
    shown: run beside two simulated sessions, the suite's two Ctrl-C tests once each saw
    a clean end as if no Ctrl-C had come; alone they never did.) Outside the main thread
    (where no signal arrives) the block simply runs."""
    return _sigint_kept(interrupt=True)


def sigint_deferred() -> contextlib.AbstractContextManager[list[int]]:
    """Ctrl-C does not break into the block (stopping the robot, closing the record): the
    signals that came meanwhile are in the list it yields. Outside the main thread (where
    no signal arrives) the block simply runs."""
    return _sigint_kept(interrupt=False)


@contextlib.contextmanager
def _sigint_kept(interrupt: bool) -> Iterator[list[int]]:
    """SIGINT during the block is kept in the list it yields, and raises KeyboardInterrupt
    when ``interrupt``; the handler before is put back after it."""
    caught: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum: int, frame: object) -> None:
        caught.append(signum)
        if interrupt:
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield caught
    finally:
        signal.signal(signal.SIGINT, previous)
