"""Conversions between the companion's SI units and the firmware's wire units.

This module (with the Robot that calls it) is the only place where firmware units appear
on the companion side: drive values −255..255, milliseconds, degrees of servo position.
Rounding is half away from zero everywhere, so conversions are symmetric about 0:
duty 0.5 → 128 and −0.5 → −128 (127.5 rounds away from 0).
"""

from __future__ import annotations

import math

from floorbot.link.codes import DRIVE_LIMIT


def round_half_away(x: float) -> int:
    """Nearest integer, halves away from zero (2.5 → 3, −2.5 → −3).

    Raises:
        ValueError: ``x`` is NaN or infinite.
    """
    if not math.isfinite(x):
        raise ValueError(f"cannot round {x}")
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def duty_to_output(duty: float, name: str = "duty") -> int:
    """PWM output [units, −255..255] for ``duty``, a fraction of full PWM in [−1, 1].

    Raises:
        ValueError: ``duty`` outside [−1, 1] or NaN (``name`` is used in the message).
    """
    if not -1.0 <= duty <= 1.0:  # also refuses NaN
        raise ValueError(f"{name} must be within [-1, 1], got {duty}")
    return round_half_away(duty * DRIVE_LIMIT)


def output_to_duty(output: int) -> float:
    """Duty fraction [−1, 1] of a PWM output [units, −255..255]."""
    return output / DRIVE_LIMIT


def seconds_to_ms(seconds: float) -> int:
    """Whole milliseconds in ``seconds`` [s], rounded half away from zero."""
    return round_half_away(seconds * 1000.0)


def ms_to_seconds(ms: int) -> float:
    """Seconds [s] in ``ms`` milliseconds."""
    return ms / 1000.0
