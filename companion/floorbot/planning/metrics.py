"""Plan metrics, as ipa_coverage_planning's evaluation reports them, plus what we add.

Every metric is computed from the plan's legs alone (driven straight, turning in place at
their starts), on the fine grid of the map (``[row, col]``, row 0 = lowest y):

- **covered %**: share of the reachable free area the cleaning strip sweeps. The strip is
  ``cleaning_width_m`` wide, perpendicular to the heading and centred on the axle: along a
  leg it sweeps a rectangle, turning in place a disc of half its width. The **reachable
  free area** (:func:`reachable_free_area`) is every free fine cell within half the width
  of a centre the robot could reach, the centres being the cells with a clearance of at
  least ``centre_clearance_m`` connected to the start: the inscribed radius for our robot
  (the simulator's definition: every pose of the real rectangle keeps that disc free, so it
  is an upper bound of what any driving can clean), the robot radius for a round robot.
- **path length** L [m] and its **lower bound**, reachable free area / cleaning width: no
  path sweeps more than its length times the width.
- **turns**: heading changes of more than 30° (ipa_coverage_planning's count);
  **rotation** Σ|Δθ| [rad], including the first turn from the start heading.
- **execution time** = L / v + Σ|Δθ| / ω (ipa_coverage_planning's formula).
- **revisits**: entries of the axle centre into a coverage cell it had already been in,
  per distinct cell visited [%] (the path sampled every quarter cell).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from floorbot.geometry import Pose2D, wrap_angle
from floorbot.planning.coverage_grid import clearance_field
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.plan import CoveragePlan

TURN_COUNT_MIN_RAD = math.radians(30.0)
"""Heading changes above this count as turns [rad] (ipa_coverage_planning)."""
_SHIFT = 4
_SCALE = float(1 << _SHIFT)


@dataclass(frozen=True)
class Motion:
    """Speeds of the execution-time formula: v [m/s] driving, ω [rad/s] turning in place."""

    speed_m_s: float
    turn_rate_rad_s: float


@dataclass(frozen=True)
class PlanMetrics:
    """The figures of one plan (see the module doc)."""

    covered_pct: float
    reachable_m2: float
    path_m: float
    lower_bound_m: float
    turns: int
    rotation_rad: float
    execution_s: float
    revisit_pct: float

    @property
    def path_ratio(self) -> float:
        """Path length / its lower bound."""
        return self.path_m / self.lower_bound_m if self.lower_bound_m > 0 else math.inf


def reachable_free_area(
    blocked: NDArray[np.bool_],
    frame: GridFrame,
    start: Pose2D,
    centre_clearance_m: float,
    cleaning_width_m: float,
) -> NDArray[np.bool_]:
    """Fine cells ``[row, col]`` the strip could sweep from some reachable centre.

    Centres: fine cells with clearance ≥ ``centre_clearance_m`` [m], 4-connected to the
    one nearest the start. Swept: free cells whose centre is within half the width of a
    centre's centre.
    """
    res = frame.resolution_m
    centres = clearance_field(blocked, res) >= centre_clearance_m
    labels, count = ndimage.label(centres)
    if count == 0:
        return np.zeros(blocked.shape, dtype=np.bool_)
    uv = frame.to_grid(np.array([start.x_m, start.y_m]))
    row, col = frame.fine_cell(uv)
    rows, cols = blocked.shape
    r, c = int(np.clip(row, 0, rows - 1)), int(np.clip(col, 0, cols - 1))
    label = labels[r, c]
    if label == 0:
        distance, (ir, ic) = ndimage.distance_transform_edt(labels == 0, return_indices=True)
        label = labels[ir[r, c], ic[r, c]]
        del distance
    reach = labels == label
    to_centre: NDArray[np.float64] = ndimage.distance_transform_edt(~reach) * res
    swept: NDArray[np.bool_] = (to_centre <= 0.5 * cleaning_width_m + 1e-9) & ~blocked
    return swept


def swept_area(
    plan: CoveragePlan, frame: GridFrame, shape: tuple[int, int], cleaning_width_m: float
) -> NDArray[np.bool_]:
    """Fine cells ``[row, col]`` whose centre the plan's cleaning strip passes over."""
    mask = np.zeros(shape, dtype=np.uint8)
    # OpenCV fills every pixel the outline touches: half a pixel in keeps it to the centres
    half = 0.5 * cleaning_width_m / frame.resolution_m - 0.5
    points = frame.to_grid(plan.waypoints()) / frame.resolution_m - 0.5
    for a, b in itertools.pairwise(points):
        d = b - a
        length = math.hypot(*d)
        if length <= 0.0:
            continue
        n = np.array([-d[1], d[0]]) / length * half
        ahead = d / length * 0.5
        quad = np.array([a + n + ahead, b + n - ahead, b - n - ahead, a - n + ahead])
        cv2.fillConvexPoly(mask, np.round(quad * _SCALE).astype(np.int32), 1, cv2.LINE_8, _SHIFT)
    for p in points:
        centre = tuple(int(v) for v in np.round(p * _SCALE))
        cv2.circle(mask, centre, round(half * _SCALE), 1, -1, cv2.LINE_8, _SHIFT)
    return mask.astype(np.bool_)


def rotation_profile(plan: CoveragePlan) -> NDArray[np.float64]:
    """|Δθ| [rad] of every turn in place: from the start heading, then between legs."""
    heading = plan.start.theta_rad
    turns = []
    for leg in plan.legs:
        if leg.length_m <= 1e-9:
            continue
        turns.append(abs(wrap_angle(leg.body_heading_rad - heading)))
        heading = leg.body_heading_rad
    if plan.final_heading_rad is not None:
        turns.append(abs(wrap_angle(plan.final_heading_rad - heading)))
    return np.array(turns, dtype=np.float64)


def revisit_pct(plan: CoveragePlan, frame: GridFrame, cell_m: float) -> float:
    """Re-entries into already visited coverage cells, per distinct cell [%]."""
    points = frame.to_grid(plan.waypoints())
    samples = [points[:1]]
    for a, b in itertools.pairwise(points):
        n = max(1, math.ceil(math.dist(a, b) / (0.25 * cell_m)))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        samples.append(a + t * (b - a))
    pts = np.vstack(samples)
    cells = np.floor(pts / cell_m).astype(np.int64)
    key = cells[:, 0] * 1_000_003 + cells[:, 1]
    change = np.concatenate([[True], key[1:] != key[:-1]])
    visits = key[change]
    distinct = len(np.unique(visits))
    return 100.0 * (len(visits) - distinct) / max(distinct, 1)


def plan_metrics(
    plan: CoveragePlan,
    frame: GridFrame,
    reachable: NDArray[np.bool_],
    cleaning_width_m: float,
    motion: Motion,
) -> PlanMetrics:
    """The metrics of ``plan`` against the reachable free area ``reachable`` ``[row, col]``."""
    res = frame.resolution_m
    swept = swept_area(plan, frame, reachable.shape, cleaning_width_m)
    area_cells = int(reachable.sum())
    covered = 100.0 * float((swept & reachable).sum()) / max(area_cells, 1)
    area_m2 = area_cells * res * res
    turns = rotation_profile(plan)
    rotation = float(turns.sum())
    length = plan.length_m
    return PlanMetrics(
        covered_pct=covered,
        reachable_m2=area_m2,
        path_m=length,
        lower_bound_m=area_m2 / cleaning_width_m,
        turns=int((turns > TURN_COUNT_MIN_RAD).sum()),
        rotation_rad=rotation,
        execution_s=length / motion.speed_m_s + rotation / motion.turn_rate_rad_s,
        revisit_pct=revisit_pct(plan, frame, cleaning_width_m),
    )
