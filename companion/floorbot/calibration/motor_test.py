"""From what a person saw during ``floorbot motor-test`` to the robot's motor map.

The motor test spins one shield port M1..M4 at a time with a *positive* duty while the
wheels are off the ground, and asks which wheel turned and which way it rolled (forward =
the way the robot would move forward). This module is the pure part: the questions, the
answers, and the map they give (side of each port, inverted when a positive duty rolls its
wheel backward, unused when no wheel turned), with the checks that make a map drivable.
The dialogue with the robot is :mod:`floorbot.cli.motor_test`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import Literal

from floorbot.errors import FloorbotError
from floorbot.link.codes import MOTOR_PORTS, PortMapping
from floorbot.robot_profile import PORT_NAMES, MotorMap


class MotorTestError(FloorbotError):
    """The motor test's answers do not give a drivable motor map (or could not be had)."""


class Wheel(str, Enum):
    """A wheel of the four-wheel skid-steer chassis, named as the user sees it."""

    FRONT_LEFT = "front-left"
    REAR_LEFT = "rear-left"
    FRONT_RIGHT = "front-right"
    REAR_RIGHT = "rear-right"

    @property
    def is_left(self) -> bool:
        """True for the two wheels on the robot's left (robot frame: y > 0)."""
        return self in (Wheel.FRONT_LEFT, Wheel.REAR_LEFT)


class Roll(str, Enum):
    """Which way a wheel rolled, relative to the robot's forward direction (robot x)."""

    FORWARD = "forward"
    BACKWARD = "backward"


NO_WHEEL = "none"  # the answer when no wheel turned
AGAIN = "again"  # the answer that spins the same port once more
WHEEL_CHOICES: tuple[str, ...] = (*(w.value for w in Wheel), NO_WHEEL)
ROLL_CHOICES: tuple[str, ...] = tuple(r.value for r in Roll)


@dataclass(frozen=True)
class Question:
    """One question of the motor test, as an ``ask`` callable receives it.

    Attributes:
        port: the port just spun, 0..3 = M1..M4; None for the "ready" question.
        kind: "ready" (are the wheels off the ground?), "wheel" (which wheel turned) or
            "roll" (which way it rolled).
        text: the question as printed for a person.
        choices: the accepted answers, exactly as they must be spelled.
    """

    port: int | None
    kind: Literal["ready", "wheel", "roll"]
    text: str
    choices: tuple[str, ...]


Ask = Callable[[Question], str]
"""Answers a :class:`Question` with one of its choices (a prompt, or a test's oracle)."""


READY = "yes"
READY_QUESTION = Question(
    None,
    "ready",
    "Are all four wheels off the ground (robot on a box) and clear of hands and cables?",
    (READY, "no"),
)


def wheel_question(port: int) -> Question:
    """Which wheel did port ``port`` (0..3) turn? Also offers "again" to spin it again."""
    name = PORT_NAMES[port]
    return Question(port, "wheel", f"{name}: which wheel turned?", (*WHEEL_CHOICES, AGAIN))


def roll_question(port: int, wheel: Wheel) -> Question:
    """Which way did ``wheel`` roll when port ``port`` (0..3) was driven forward?"""
    name = PORT_NAMES[port]
    return Question(
        port,
        "roll",
        f"{name}: did the {wheel.value} wheel roll forward or backward (as the robot would move)?",
        ROLL_CHOICES,
    )


@dataclass(frozen=True)
class PortObservation:
    """What the person saw while one port was driven with a positive duty.

    Attributes:
        wheel: the wheel that turned, None when none did.
        roll: which way it rolled; None exactly when ``wheel`` is None.
    """

    wheel: Wheel | None
    roll: Roll | None

    def __post_init__(self) -> None:
        if (self.wheel is None) != (self.roll is None):
            raise ValueError(
                f"a roll direction goes with a wheel and only then: got wheel={self.wheel}, "
                f"roll={self.roll}"
            )

    @property
    def mapping(self) -> PortMapping:
        """The port's mapping: its wheel's side, inverted if it rolled backward."""
        if self.wheel is None:
            return PortMapping.UNUSED
        backward = self.roll is Roll.BACKWARD
        if self.wheel.is_left:
            return PortMapping.LEFT_INVERTED if backward else PortMapping.LEFT
        return PortMapping.RIGHT_INVERTED if backward else PortMapping.RIGHT

    def describe(self) -> str:
        """Short text for tables: "front-left, forward" or "no wheel"."""
        if self.wheel is None or self.roll is None:
            return "no wheel"
        return f"{self.wheel.value}, {self.roll.value}"


NOTHING_SEEN = PortObservation(None, None)


def claimed_by(observations: Sequence[PortObservation], wheel: Wheel | None) -> int | None:
    """The first port (0..3) among ``observations`` that already turned ``wheel``, if any."""
    if wheel is None:
        return None
    for port, seen in enumerate(observations):
        if seen.wheel is wheel:
            return port
    return None


def problems(observations: Sequence[PortObservation]) -> list[str]:
    """Why these observations (one per port M1..M4) do not give a drivable map; [] if they do.

    Checked: one observation per port, no wheel claimed by two ports, and at least one
    port on each side (a skid-steer robot cannot drive straight with one side dead).
    """
    if len(observations) != MOTOR_PORTS:
        return [f"expected an answer for each of the {MOTOR_PORTS} ports, got {len(observations)}"]
    found: list[str] = []
    for port, seen in enumerate(observations):
        first = claimed_by(observations[:port], seen.wheel)
        if first is not None and seen.wheel is not None:
            found.append(
                f"the {seen.wheel.value} wheel was given for both {PORT_NAMES[first]} and "
                f"{PORT_NAMES[port]}"
            )
    mappings = [seen.mapping for seen in observations]
    for side, on_side in (("left", True), ("right", False)):
        if not any(m is not PortMapping.UNUSED and m.is_left == on_side for m in mappings):
            found.append(f"no port turns a {side} wheel")
    return found


def derive_motor_map(observations: Sequence[PortObservation]) -> MotorMap:
    """The motor map of ports M1..M4 the observations give.

    Raises:
        MotorTestError: :func:`problems` found something; the message lists each problem,
            what was answered, and what to do.
    """
    found = problems(observations)
    if found:
        answered = ", ".join(
            f"{name}: {seen.describe()}"
            for name, seen in zip(PORT_NAMES, observations, strict=False)
        )
        hint = (
            "a wheel that never turned may need a higher --duty; check the wiring and run "
            "`floorbot motor-test` again"
        )
        raise MotorTestError(
            f"motor test: {'; '.join(found)} (answers: {answered or 'none'}); expected each "
            f"side turned by at least one port and no wheel twice: {hint}"
        )
    m1, m2, m3, m4 = (seen.mapping for seen in observations)
    return (m1, m2, m3, m4)


def parse_wheel(answer: str) -> Wheel | None:
    """The wheel an answer names, None for "none"; ValueError for anything else."""
    text = answer.strip().lower()
    if text == NO_WHEEL:
        return None
    return Wheel(text)


def parse_roll(answer: str) -> Roll:
    """The roll direction an answer names; ValueError for anything else."""
    return Roll(answer.strip().lower())
