"""Heading from the directions of walls (Beobot 2.0's heading histogram, seed 001, for a
home whose walls meet at right angles).

Most homes are built on two perpendicular axes. When a map's wall segments agree on one
direction modulo 90° (the *dominant axis*: a length-weighted histogram of the segments'
directions modulo 90°), every straight wall the camera sees tells the robot's heading
modulo 90°, without knowing which wall it is: the difference between its direction in
the map frame (at the predicted heading) and the nearest axis is the heading error. Near
the truth (a few degrees), modulo 90° is no ambiguity; a wall further than
``gate_rad`` from the axes (furniture set at an angle) says nothing.

This constrains the one quantity that dead reckoning loses fastest and that a camera's
short, narrow view of one wall constrains least well, so the map built while exploring
does not bend. A map without a dominant axis (a round room, an old house) gives no
heading measurement: the module then does nothing.

Angles [rad], CCW; directions of lines in [0, π).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from floorbot.localization.segments import Segment

QUARTER = 0.5 * math.pi
AXIS_GATE_RAD = math.radians(8.0)  # walls further than this off the axes say nothing


@dataclass(frozen=True)
class DominantAxis:
    """Attributes:
    axis_rad: [rad] the walls' direction modulo 90°, in [0, π/2).
    share: the fraction of the segments' length within 5° of the axes.
    length_m: [m] total length of those segments.
    """

    axis_rad: float
    share: float
    length_m: float


def axis_residual(direction_rad: float, axis_rad: float) -> float:
    """[rad] the direction's difference to the nearest of the axes (axis + k·90°), in
    [-45°, 45°)."""
    return (direction_rad - axis_rad + 0.5 * QUARTER) % QUARTER - 0.5 * QUARTER


def dominant_axis(segments: Sequence[Segment], min_length_m: float = 0.3) -> DominantAxis | None:
    """The direction (mod 90°) most of the segments' length agrees on, or None when there
    are no segments. 1° bins, smoothed over ±2°, then refined by the length-weighted mean
    of the residuals within 5°."""
    used = [s for s in segments if s.length_m >= min_length_m]
    if not used:
        return None
    directions = np.array([s.direction_rad % QUARTER for s in used])
    lengths = np.array([s.length_m for s in used])
    bins = np.zeros(90)
    np.add.at(bins, (np.degrees(directions).astype(np.int64)) % 90, lengths)
    smooth = sum(np.roll(bins, k) for k in range(-2, 3))
    peak = math.radians(float(np.argmax(smooth)) + 0.5)
    residuals = np.array([axis_residual(d, peak) for d in directions])
    near = np.abs(residuals) <= math.radians(5.0)
    axis = (peak + float(np.average(residuals[near], weights=lengths[near]))) % QUARTER
    total = float(lengths.sum())
    return DominantAxis(axis, float(lengths[near].sum()) / total, float(lengths[near].sum()))


@dataclass(frozen=True)
class HeadingFix:
    """A heading measurement: the correction to add to the predicted heading [rad] and
    its std [rad], from ``walls`` segments."""

    correction_rad: float
    std_rad: float
    walls: int


def heading_fix(
    segments_in_map: Sequence[Segment],
    axis: DominantAxis,
    gate_rad: float = AXIS_GATE_RAD,
    wall_std_rad: float = math.radians(2.0),
    min_length_m: float = 0.4,
) -> HeadingFix | None:
    """What the walls seen (placed in the map frame at the predicted heading) say about the
    heading error; None when no wall lies within ``gate_rad`` of the axes. Each wall's
    direction is good to ``wall_std_rad`` / √(length in m) (a longer wall, a better line)."""
    residuals, weights = [], []
    for seg in segments_in_map:
        if seg.length_m < min_length_m:
            continue
        r = axis_residual(seg.direction_rad, axis.axis_rad)
        if abs(r) <= gate_rad:
            residuals.append(r)
            weights.append(seg.length_m / wall_std_rad**2)
    if not residuals:
        return None
    w = np.array(weights)
    correction = -float(np.average(residuals, weights=w))
    return HeadingFix(correction, float(1.0 / math.sqrt(w.sum())), len(residuals))
