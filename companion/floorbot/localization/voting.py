"""Seed 002's voting: which roto-translation brings the local map's corners onto the
global map's.

"Each detected angle in the local map is compared to angles in the global map. A
rototranslation matrix is computed for position estimation. A Gaussian distribution is
used to assign weights to each match." (seed 002, Self-localization.)

Every pair (local corner, global corner) whose openings differ by less than
``max_difference_rad`` (and whose free sides do not contradict each other) proposes the
rotation that turns the local corner's first wall onto the global one's, and the
translation that then puts apex on apex. Its vote weighs ``exp(-Δ² / 2σ²)``, Δ the
difference of the openings (the Gaussian weight). Votes are accumulated in bins of
``bin_m`` × ``bin_m`` × ``bin_rad``; a bin's support is the sum of the votes in it and its
26 neighbours, so a pose that falls on a bin edge is not split. The best-supported bins,
at least ``separation_m`` or ``separation_rad`` apart, are the hypotheses; each is the
vote-weighted mean of the votes around it.

Poses are those of the local map's frame in the global map's frame (when the local map is
in the robot's frame, the robot's pose in the map).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from floorbot.geometry import Pose2D
from floorbot.localization.corners import Corner


@dataclass(frozen=True)
class Hypothesis:
    """A pose the votes support: the pose, the summed weight of its votes, how many."""

    pose: Pose2D
    support: float
    votes: int


@dataclass(frozen=True)
class VotingParams:
    """Attributes:
    sigma_rad: [rad] σ of the Gaussian weight on the difference of openings.
    max_difference_rad: [rad] pairs whose openings differ more do not vote.
    bin_m, bin_rad: [m], [rad] the accumulator's bins.
    separation_m, separation_rad: hypotheses closer than both of these are one.
    max_hypotheses: how many hypotheses are returned, best first.
    """

    sigma_rad: float = math.radians(5.0)
    max_difference_rad: float = math.radians(15.0)
    bin_m: float = 0.1
    bin_rad: float = math.radians(5.0)
    separation_m: float = 0.3
    separation_rad: float = math.radians(10.0)
    max_hypotheses: int = 24


def _wrap(angle: float) -> float:
    return math.remainder(angle, math.tau)


def vote(
    local: Sequence[Corner], global_: Sequence[Corner], params: VotingParams | None = None
) -> list[Hypothesis]:
    """The hypotheses, best-supported first (module docstring)."""
    p = params or VotingParams()
    n_theta = round(math.tau / p.bin_rad)
    bins: dict[tuple[int, int, int], list[tuple[float, float, float, float]]] = defaultdict(list)
    for lc in local:
        for gc in global_:
            diff = abs(lc.opening_rad - gc.opening_rad)
            if diff > p.max_difference_rad:
                continue
            known = lc.free_inside is not None and gc.free_inside is not None
            if known and lc.free_inside != gc.free_inside:
                continue
            weight = math.exp(-0.5 * (diff / p.sigma_rad) ** 2)
            # the rotation of each wall; their circular mean
            rot_a = _wrap(gc.ray_a_rad - lc.ray_a_rad)
            rot_b = _wrap(gc.ray_b_rad - lc.ray_b_rad)
            theta = _wrap(rot_a + 0.5 * _wrap(rot_b - rot_a))
            c, s = math.cos(theta), math.sin(theta)
            x = gc.apex[0] - (c * lc.apex[0] - s * lc.apex[1])
            y = gc.apex[1] - (s * lc.apex[0] + c * lc.apex[1])
            key = (round(x / p.bin_m), round(y / p.bin_m), round(theta / p.bin_rad) % n_theta)
            bins[key].append((x, y, theta, weight))
    if not bins:
        return []

    def around(key: tuple[int, int, int]) -> list[tuple[float, float, float, float]]:
        kx, ky, kt = key
        return [
            v
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
            for dt in (-1, 0, 1)
            for v in bins.get((kx + dx, ky + dy, (kt + dt) % n_theta), [])
        ]

    support = {key: sum(v[3] for v in around(key)) for key in bins}
    chosen: list[Hypothesis] = []
    for key in sorted(support, key=lambda k: -support[k]):
        votes = around(key)
        w = np.array([v[3] for v in votes])
        x = float(np.average([v[0] for v in votes], weights=w))
        y = float(np.average([v[1] for v in votes], weights=w))
        ref = votes[0][2]
        theta = ref + float(np.average([_wrap(v[2] - ref) for v in votes], weights=w))
        pose = Pose2D(x, y, _wrap(theta))
        if any(
            math.hypot(h.pose.x_m - x, h.pose.y_m - y) < p.separation_m
            and abs(_wrap(h.pose.theta_rad - pose.theta_rad)) < p.separation_rad
            for h in chosen
        ):
            continue
        chosen.append(Hypothesis(pose, support[key], len(votes)))
        if len(chosen) >= p.max_hypotheses:
            break
    return chosen
