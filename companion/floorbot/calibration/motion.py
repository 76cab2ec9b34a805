"""The motion constants of the robot profile (``motion:``), from driving known duties while
the camera follows the fixed square.

Seed 002's robot has no encoders, so how far it goes for a duty is measured once, here,
and dead reckoning integrates it afterwards. The robot drives timed runs: a duty d on
both sides (forward, backward) or opposed (spin left, spin right) for t seconds, then an
immediate stop; the square, seen before and after from standstill, gives the distance or
the turn. The firmware ramps each side's output linearly from 0 at 1/ramp_time per second
and :class:`~floorbot.robot_profile.MotionConstants` makes a side roll at
``rate × (|d| − deadband) / (1 − deadband)``, so a run covers

    D(d, t) = rate / (1 − db) × (d − db) × (t − ramp_time × (d + db) / 2)      (d > db)

(the ramp's area plus the hold; the wheels' lag delays the motion but does not change
where it ends, so D does not depend on it). Runs at several duties give each kind's rate
at full duty and the shared dead band ``db``, by least squares on the relative errors.
The straight runs' turn per metre is the curvature. The wheels' response time is what
the lag changes: the position while moving. It is fitted to the square's position during
straight runs, frame by frame, against the same chain (ramp, dead band, first-order lag)
simulated in 1 ms steps, with a free time offset that takes the camera's and the link's
latency (so latency does not pass for lag).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from floorbot.calibration.floor import CalibrationError
from floorbot.robot_profile import MotionConstants

F64 = NDArray[np.float64]
RunKind = Literal["forward", "backward", "spin_left", "spin_right"]
KINDS: tuple[RunKind, ...] = ("forward", "backward", "spin_left", "spin_right")


@dataclass(frozen=True)
class TimedRun:
    """One timed run and what the square showed of it.

    Attributes:
        kind: forward, backward, spin_left or spin_right.
        duty: the sides' output duty magnitude, as the firmware drives it (0..1].
        duration_s: [s] from the drive command to the stop command.
        distance: how far it went: [m] along its path (straight), or [rad] it turned
            (spins), positive.
        turn_rad: the heading change of a straight run [rad] (+ = left).
    """

    kind: RunKind
    duty: float
    duration_s: float
    distance: float
    turn_rad: float = 0.0


@dataclass(frozen=True)
class TrackedRun:
    """A straight run followed frame by frame: ``samples`` of (t [s] after the drive
    command, distance [m] along the run) while moving and after the stop."""

    kind: RunKind
    duty: float
    duration_s: float
    samples: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class MotionFit:
    """The constants and how well the runs fit them.

    Attributes:
        constants: the profile's ``motion:`` section (measured = True).
        residual_pct: RMS relative error of the runs' distances [%] per kind.
        runs: how many runs were used.
        response_rms_m: RMS of the tracked positions about the lag model [m] (NaN if
            no run was tracked).
        curvature_std_rad_per_m: [rad/m] the standard error of the curvature, from the
            straight runs' scatter about it (NaN with fewer than three): each run's turn
            carries the wheels' slip as well as the curvature, a random walk whose
            variance grows with the distance driven, so the error of the curvature
            falls only as 1/√(distance driven). On the simulated robots it is
            0.001–0.003 rad/m with the wizard's runs: a near-zero quantity (−0.03 to
            −0.25 rad/m) known to a few per cent at best.
    """

    constants: MotionConstants
    residual_pct: dict[str, float]
    runs: int
    response_rms_m: float
    curvature_std_rad_per_m: float = math.nan


def run_distance(
    rate: float, deadband: float, duty: float, duration_s: float, ramp_time_s: float
) -> float:
    """D(d, t) of the module docstring (0 at or below the dead band)."""
    if duty <= deadband:
        return 0.0
    hold = duration_s - ramp_time_s * (duty + deadband) / 2.0
    return rate / (1.0 - deadband) * (duty - deadband) * max(0.0, hold)


def fit_motion(
    runs: Sequence[TimedRun],
    ramp_time_s: float,
    tracked: Sequence[TrackedRun] = (),
    guess: MotionConstants | None = None,
    partial: bool = False,
) -> MotionFit:
    """Fit the motion constants (module docstring).

    ``partial``: kinds without a run keep ``guess``'s rate (planning the next runs from
    the first ones); otherwise every kind must have been measured.

    Raises:
        CalibrationError: a kind of run is missing, or no kind has two duties (the dead
            band needs a duty's effect).
    """
    for kind in KINDS:
        if not partial and not any(r.kind == kind for r in runs):
            raise CalibrationError(
                f"no {kind.replace('_', ' ')} run was measured: the square "
                "must be in view before and after each run"
            )
    if all(len({round(r.duty, 3) for r in runs if r.kind == k}) < 2 for k in KINDS):
        raise CalibrationError("the dead band needs runs at two duties at least")
    g = guess or MotionConstants.ideal(0.3, 0.15)
    x0 = np.array(
        [
            g.forward_m_s_at_full,
            g.backward_m_s_at_full,
            g.spin_left_rad_s_at_full,
            g.spin_right_rad_s_at_full,
            max(0.02, g.deadband_duty),
        ]
    )

    def residuals(x: F64) -> F64:
        out = []
        for r in runs:
            rate = float(x[KINDS.index(r.kind)])
            predicted = run_distance(rate, float(x[4]), r.duty, r.duration_s, ramp_time_s)
            out.append((predicted - r.distance) / max(r.distance, 1e-3))
        return np.asarray(out)

    free = [k for k in range(4) if any(r.kind == KINDS[k] for r in runs)] + [4]

    def free_residuals(y: F64) -> F64:
        x = x0.copy()
        x[free] = y
        return residuals(x)

    lower = [1e-3 if k < 4 else 0.0 for k in free]
    upper = [10.0 if k < 4 else 0.9 for k in free]
    fit = least_squares(free_residuals, x0[free], bounds=(lower, upper))
    solved = x0.copy()
    solved[free] = fit.x
    forward, backward, left, right, deadband = (float(v) for v in solved)
    per_kind: dict[str, float] = {}
    for kind in KINDS:
        chosen = [i for i, r in enumerate(runs) if r.kind == kind]
        if chosen:
            per_kind[kind] = 100.0 * float(np.sqrt(np.mean(fit.fun[chosen] ** 2)))
    straight = [r for r in runs if r.kind in ("forward", "backward") and r.distance > 0.02]
    # curvature: turn per metre, signed by the direction driven (the same for both ways)
    signed = [(r.turn_rad, r.distance if r.kind == "forward" else -r.distance) for r in straight]
    driven = sum(abs(d) for _, d in signed)
    curvature = sum(t * math.copysign(1.0, d) for t, d in signed) / driven if signed else 0.0
    curvature_std = _curvature_std(signed, curvature)
    rates = dict(zip(KINDS, (forward, backward, left, right), strict=True))
    response, response_rms = _fit_response(tracked, rates, deadband, ramp_time_s)
    constants = MotionConstants(
        forward_m_s_at_full=forward,
        backward_m_s_at_full=backward,
        spin_left_rad_s_at_full=left,
        spin_right_rad_s_at_full=right,
        deadband_duty=min(0.9, deadband),
        straight_curvature_rad_per_m=float(np.clip(curvature, -2.0, 2.0)),
        response_s=float(np.clip(response, 0.0, 2.0)),
        measured=True,
    )
    return MotionFit(constants, per_kind, len(runs), response_rms, curvature_std)


def _curvature_std(signed: list[tuple[float, float]], curvature: float) -> float:
    """[rad/m] standard error of ``curvature`` = Σ turn / Σ distance over the straight
    runs' (turn [rad], signed distance [m]): each turn is the curvature times the distance
    plus a random walk of variance σ²·|distance| (the slip), so σ² is estimated from the
    residuals weighted by 1/|distance| and the curvature's variance is σ² / Σ|distance|."""
    if len(signed) < 3:
        return math.nan
    driven = sum(abs(d) for _, d in signed)
    sigma2 = sum(
        (t * math.copysign(1.0, d) - curvature * abs(d)) ** 2 / abs(d) for t, d in signed
    ) / (len(signed) - 1)
    return math.sqrt(sigma2 / driven)


def simulate_run(
    duty: float,
    rate: float,
    deadband: float,
    ramp_time_s: float,
    duration_s: float,
    response_s: float,
    times_s: F64,
    step_s: float = 0.001,
) -> F64:
    """Distance [m] along a straight run at ``times_s`` [s] after the drive command: the
    output ramps to ``duty``, holds until ``duration_s``, stops; the speed follows
    ``rate × e(output)`` through a first-order lag of ``response_s`` [s]."""
    end = float(np.max(times_s)) if len(times_s) else 0.0
    t = np.arange(0.0, max(end, duration_s) + 2 * step_s, step_s)
    output = np.where(t < duration_s, np.minimum(duty, t / ramp_time_s), 0.0)
    effective = np.clip((output - deadband) / (1.0 - deadband), 0.0, 1.0)
    target = rate * effective
    speed = np.empty_like(target)
    blend = 1.0 if response_s <= 0 else -math.expm1(-step_s / response_s)
    w = 0.0
    for i, v in enumerate(target):
        w += (v - w) * blend
        speed[i] = w
    position = np.concatenate([[0.0], np.cumsum(speed[:-1]) * step_s])
    return np.asarray(np.interp(times_s, t, position), dtype=np.float64)


def _fit_response(
    tracked: Sequence[TrackedRun], rates: dict[RunKind, float], deadband: float, ramp_time_s: float
) -> tuple[float, float]:
    """(response time [s], RMS [m]) fitted to the tracked runs; (0, NaN) without them."""
    usable = [r for r in tracked if len(r.samples) >= 6]
    if not usable:
        return 0.0, float("nan")
    # per run: a time offset (latency) and a position offset; one response time for all
    x0 = np.concatenate([[0.08], np.zeros(2 * len(usable))])

    def residuals(x: F64) -> F64:
        out = []
        for i, run in enumerate(usable):
            times = np.array([s[0] for s in run.samples]) - x[1 + 2 * i]
            predicted = simulate_run(
                run.duty, rates[run.kind], deadband, ramp_time_s, run.duration_s, float(x[0]), times
            )
            out.append(predicted + x[2 + 2 * i] - np.array([s[1] for s in run.samples]))
        return np.concatenate(out)

    lower = [0.0] + [-0.3, -0.05] * len(usable)
    upper = [1.0] + [0.3, 0.05] * len(usable)
    fit = least_squares(residuals, x0, bounds=(lower, upper), diff_step=1e-3)
    return float(fit.x[0]), float(np.sqrt(np.mean(fit.fun**2)))
