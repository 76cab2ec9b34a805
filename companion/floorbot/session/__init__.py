"""A cleaning session, the same with and without a robot.

* :mod:`floorbot.session.loop`: the session loop (``run_session``, the strategy's
  ``SessionContext``, the event log, how a session ends);
* :mod:`floorbot.session.wiring`: one wiring for hardware and simulation (the robot's
  belief, the strategy, the run record, resume);
* :mod:`floorbot.session.report`: the typed run report (``report.json``);
* :mod:`floorbot.session.recorder`: the run folder, written as the session goes;
* :mod:`floorbot.session.state`: the session's state, saved for ``--resume``;
* :mod:`floorbot.session.hardware`: the robot's own parts (serial port, camera, wall
  clock).

Nothing here imports :mod:`floorbot.sim`: the simulator hands in its robot, camera and
clock, and adds its ground-truth section to the report through the report's interface.
The loop's names are re-exported here (strategies import them from ``floorbot.session``).
"""

from floorbot.session.loop import (
    RECONNECT_PATIENCE_S,
    EmergencyStop,
    EndKind,
    EventLog,
    SessionContext,
    SessionControl,
    SessionEvent,
    SessionHooks,
    SessionOutcome,
    Strategy,
    run_session,
)

__all__ = [
    "RECONNECT_PATIENCE_S",
    "EmergencyStop",
    "EndKind",
    "EventLog",
    "SessionContext",
    "SessionControl",
    "SessionEvent",
    "SessionHooks",
    "SessionOutcome",
    "Strategy",
    "run_session",
]
