"""The robot body as the planner sees it, and the clearances it plans with.

Robot frame: x forward, y left, origin at the axle centre (the point the waypoints are
for). The body is the footprint rectangle of the robot profile (0.26 m x 0.18 m for the
seed robot), or a disc (``round_body``, the 0.6 m robot of ipa_coverage_planning's
evaluation). The cleaning strip is ``cleaning_width_m`` wide, centred on the axle and
perpendicular to the heading.

Two clearances (distance from the axle centre to the nearest blocked cell's edge) decide
where the planner puts the robot:

- **turn clearance** = reach radius + turn margin (0.158 + 0.02 = 0.178 m for the seed
  robot). Every lane and transit waypoint, and every point of every lane and transit leg,
  has at least this clearance, so the robot may spin in place anywhere on them: the disc
  its corners sweep never touches an obstacle. Lanes along a wall therefore clean from
  0.178 − 0.08 = 0.098 m out.
- **edge clearance** = half the width + edge margin (+ a quarter fine cell): 0.09 + 0.015
  + 0.005 = 0.11 m on a 0.02 m map. The edge pass drives parallel to walls and furniture
  there, cleaning from 0.03 m out, and turns in place only where the footprint's sweep is
  clear (checked against the exact rectangle, :mod:`floorbot.planning.footprint`).

The turn margin is at least half a fine cell's diagonal (res·√2/2, the farthest a point is
from the centre of its cell), so a coarse map never lets the spinning body touch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floorbot.robot_profile import RobotProfile


@dataclass(frozen=True)
class BodyModel:
    """Footprint, cleaning strip and margins [m] of the robot being planned for.

    Attributes:
        length_m: footprint extent along robot x [m] (the diameter when ``round_body``).
        width_m: footprint extent along robot y [m] (the diameter when ``round_body``).
        cleaning_width_m: width of the cleaning strip, centred on the axle [m].
        centre_offset_x_m: robot-frame x of the footprint centre from the axle [m].
        round_body: the footprint is a disc of diameter ``width_m``.
        turn_margin_m: clearance [m] kept beyond the reach radius on lanes and transits.
        edge_margin_m: clearance [m] kept beyond the footprint on the edge pass.
        lane_overlap_m: [m] neighbouring lanes' strips overlap by this much: the lane
            spacing and the coverage cell size are ``cleaning_width_m - lane_overlap_m``.
            0 (the default, the planners' benchmarks) lays strips edge to edge, which a
            real robot never drives exactly: every wobble leaves a stripe between lanes
            (the session plans with an overlap, ``CoverageParams.lane_overlap_m``).
    """

    length_m: float = 0.26
    width_m: float = 0.18
    cleaning_width_m: float = 0.16
    centre_offset_x_m: float = 0.0
    round_body: bool = False
    turn_margin_m: float = 0.02
    edge_margin_m: float = 0.015
    lane_overlap_m: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.lane_overlap_m < 0.5 * self.cleaning_width_m:
            raise ValueError(
                f"lane_overlap_m must be in [0, half the cleaning width "
                f"{0.5 * self.cleaning_width_m} m), got {self.lane_overlap_m}"
            )

    @property
    def lane_spacing_m(self) -> float:
        """[m] between neighbouring lanes: the coverage cell size."""
        return self.cleaning_width_m - self.lane_overlap_m

    @classmethod
    def from_profile(
        cls,
        profile: RobotProfile,
        *,
        turn_margin_m: float = 0.02,
        edge_margin_m: float = 0.015,
        lane_overlap_m: float = 0.0,
    ) -> BodyModel:
        """The body of a robot profile (footprint rectangle, cleaning width)."""
        fp = profile.footprint
        return cls(
            fp.length_m,
            fp.width_m,
            profile.cleaning_width_m,
            fp.centre_offset_x_m,
            False,
            turn_margin_m,
            edge_margin_m,
            lane_overlap_m,
        )

    @classmethod
    def disc(cls, radius_m: float, cleaning_width_m: float, *, margin_m: float = 0.0) -> BodyModel:
        """A round robot of ``radius_m`` [m] (ipa_coverage_planning's evaluation robot)."""
        d = 2.0 * radius_m
        return cls(d, d, cleaning_width_m, 0.0, True, margin_m, margin_m)

    @property
    def reach_radius_m(self) -> float:
        """Distance from the axle centre to the farthest point of the footprint [m]."""
        if self.round_body:
            return 0.5 * self.width_m + abs(self.centre_offset_x_m)
        return math.hypot(abs(self.centre_offset_x_m) + 0.5 * self.length_m, 0.5 * self.width_m)

    @property
    def inscribed_radius_m(self) -> float:
        """Radius of the largest disc inside the footprint [m]."""
        return 0.5 * min(self.length_m, self.width_m)

    def margin_for(self, margin_m: float, resolution_m: float) -> float:
        """A margin [m] raised to half the diagonal of a fine cell of ``resolution_m`` [m]."""
        return max(margin_m, resolution_m * math.sqrt(0.5))

    def turn_clearance_m(self, resolution_m: float) -> float:
        """Clearance [m] of every lane/transit point on a grid of ``resolution_m`` [m]."""
        return self.reach_radius_m + self.margin_for(self.turn_margin_m, resolution_m)

    def edge_clearance_m(self, resolution_m: float) -> float:
        """Clearance [m] of the edge runs: half the width + the edge margin + a quarter cell.

        The footprint check (:mod:`floorbot.planning.footprint`) grows each blocked cell by
        half its diagonal, which puts a straight wall 0.21 cell beyond its edge: the quarter
        cell keeps a run parallel to it just clear.
        """
        return 0.5 * self.width_m + self.edge_margin_m + 0.25 * resolution_m
