"""Tracking: the robot's pose kept in the map from dead reckoning and each scan.

Per new scan (:meth:`Tracker.on_scan`):

1. **Predict** the pose filter (:mod:`floorbot.localization.filter`) with the dead-reckoned
   motion since the last scan.
2. **Track**: refine the prediction by matching the scan's obstacle points against the
   reference map (:func:`~floorbot.localization.likelihood.match_points`). The result is
   taken when enough points lie on walls (``min_inliers``) and it agrees with the
   prediction (``max_jump_sigma``).
3. **Search**: after ``search_after`` scans in a row that could not be taken (the wheels
   slipped against a chair, the robot spun while blocked), the points of the last scans
   (placed by dead reckoning) are matched over a window around the prediction
   (correlative scan matching, Olson 2009): a coarse grid of poses, the best refined by
   Gauss-Newton.
The tracker does not decide whether its pose can be trusted, nor relocalize: that is
:class:`floorbot.localization.localizer.Localizer`'s business.

Frames: map frame [m, rad] for poses; scans in the robot frame.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, compose, relative, transform_points
from floorbot.localization.filter import FilterState, MotionNoise, PoseFilter
from floorbot.localization.heading import (
    AXIS_GATE_RAD,
    DominantAxis,
    axis_residual,
    dominant_axis,
    heading_fix,
)
from floorbot.localization.likelihood import MatchParams, match_points
from floorbot.localization.segments import (
    Segment,
    SegmentParams,
    segments_from_grid,
    split_and_merge,
)
from floorbot.localization.walls import WallField
from floorbot.mapping.grid import OccupancyGrid, surface_of
from floorbot.perception import KeyView, VirtualScan

FixSource = Literal["dead reckoning", "tracking", "search", "relocalized"]

RELOCK_MIN_WALL_M = 0.6  # [m] the shortest wall the relock counts
KEY_FRAMES_KEPT = 256  # [frames] poses kept for the key frame's check (~20 s at 12/s)


@dataclass(frozen=True)
class TrackingParams:
    """Attributes:
    hit_range_m: [m] obstacle points farther than this from the camera are not matched.
    min_inliers: a match is taken when this share of its points lies on walls.
    max_jump_sigma: a match further than this from the prediction (Mahalanobis) is not
        taken by tracking (the search may take it).
    search_after: scans in a row without a fix before the window search runs.
    search_xy_m: [m] half-size of the search window in x and y.
    search_theta_rad: [rad] half-size of the search window in heading.
    search_scans: how many recent scans' points the search matches together.
    search_every_s: [s] the search runs at most this often (it costs tens of ms).
    search_gate_sigma: while the robot builds its map (no map file), a search's answer is
        taken only within this many stds (Mahalanobis, the filter's covariance and the
        fix floor) of the prediction: the map it searches in was drawn from these very
        poses, so a far answer is the map's own drift or a repeated pattern (two similar
        walls) far more often than a slip dead reckoning did not see. Against a map
        file the search is free within its window (that is what it is for).
    field_window_m: [m] side of the square around the robot whose distance field is
        recomputed from the reference map.
    field_refresh_m: [m] the field is recomputed when the robot moved this far from its
        centre (or the map changed and ``field_refresh_scans`` scans passed).
    field_refresh_scans: see above.
    fix_floor_m, fix_floor_rad: [m], [rad] the least std a scan's fix is given, however
        many points it has: what one frame's calibration and segmentation errors share
        (range bias, docs/vision.md) does not average out over its points.
    stand_still_m_per_s, stand_still_rad_per_s: [m/√s], [rad/√s] the filter's uncertainty
        grows this much per √s even standing still, so repeated fixes of a still robot
        never make it more certain than those shared errors allow.
    match_prior_m, match_prior_rad: [m], [rad] stds added to the filter's covariance for
        the matcher's prior: the matcher is regularised by the prediction (along what the
        scan cannot observe), not pulled to it.
    field_log_odds: only cells with more evidence than this are walls to match against:
        a wall seen from a slightly wrong pose grows a thin layer of cells with a hit or
        two on its near face, which would pull the next poses after it.
    use_wall_axes: measure the heading from the walls' directions when the reference map's
        walls share a dominant axis (:mod:`floorbot.localization.heading`).
    axes_refresh_s: [s] how often the reference map's dominant axis is recomputed.
    axes_min_share, axes_min_length_m: the axis is used when at least this share of the
        map's wall length, and this length [m], lies within 5° of it.
    axes_lock_length_m: [m] while the robot builds its map, the axis is fixed for good
        from the map of the first look-around (drawn at dead reckoning's poses, within
        about 2° of the truth; ``axes_min_length_m`` of walls suffice then), else once
        this much wall agrees on it: recomputed from a map drawn at the very headings it corrects,
        it would follow their drift (the map turned 3–5° in a few minutes in the
        apartment) instead of holding it.
    building_warmup_rad: [rad] while the robot builds its map, scans are not matched (dead
        reckoning alone places them) until it has turned this much: the first look-around
        draws the map's first walls, and matched against a map of the last few frames
        of the same turn, the heading ran away (−17° in 8 s on one seed, dead reckoning
        +1°), and the walls' axis was fixed 20° off.
    building_match: while the robot builds its map, match its scans against that map.
        Off: dead reckoning and the walls' axis (the heading from every straight wall
        seen) alone place the scans. Replayed on recorded apartment sessions (300 s, two
        seeds, bench/localization_replay.py) the matcher, against a map drawn from the
        very poses it corrects, made the position worse than the heading fixes alone
        (RMS 24 / 26 cm against 15 / 10 cm; dead reckoning alone 26 / 230 cm): its
        errors go into the map and come back as fixes. Against a map file it matches.
    still_view_levels, still_frames: a zero-velocity update: when the camera's view has
        changed less than ``still_view_levels`` [grey levels] (``VirtualScan.
        view_change_levels``, the stuck rule's evidence) for ``still_frames`` frames in a
        row, the robot is not moving whatever its wheels are told (a body wedged against
        furniture, wheels spinning): dead reckoning's motion is not applied. The seed's
        robot has no encoders: without this a wedged robot's belief spun with its
        commands (5 m RMS within two minutes in the apartment). The view change compares
        a frame with the one ``still_lookback_frames`` before (the camera perception's
        ``change_frames``): when the update starts, the filter goes back to where it was
        at that frame.
    visual_yaw_gate_rad, visual_yaw_gate_fraction: the visual gyro's check on dead
        reckoning's turn (``VirtualScan.view_yaw_rad``, :mod:`floorbot.vision.
        visual_yaw`): between two frames, when the wheels were driven to turn at least
        ``visual_yaw_gate_rad`` [rad] and the image shows less than
        ``visual_yaw_gate_fraction`` of that turn (or none, or the other way), the body
        did not turn as its wheels did (a corner pinned against a chair leg while the
        wheels skid: a turn in place gives 4-5° per frame at the session's duties) and the
        image's turn is predicted instead. Otherwise dead reckoning's stands: the image
        reads turns 11-17 % long, and driving straight on it reads up to 0.8° per 2 cm
        (95th percentile) from the parallax of things passed (``bench/visual_yaw.py``);
        used whenever the two differed by a degree, it ran one session's heading away by
        0.3°/s. So a slide the wheels do not know of (the body turned, the wheels not)
        is not caught.
    floor_advance_gate_m, floor_advance_gate_fraction: the visual speedometer's check on
        dead reckoning's distance (``VirtualScan.view_advance_m``, :mod:`floorbot.vision.
        floor_motion`): between two frames, when the wheels were driven at least
        ``floor_advance_gate_m`` [m] and the floor in front of the camera moved less than
        ``floor_advance_gate_fraction`` of that (or the other way), the body did not go
        where its wheels did (pushing against a leg the camera takes for floor, a body
        scraping a corner: it jitters, so the view changes and the zero-velocity update
        above does not start) and the floor's distance is predicted instead. Rendered
        apartment pairs (``bench/floor_motion.py``): drives of 0.5-3 cm read within
        0.17 cm (95 %) and never trip it; a still robot's pairs trip it every time.
        Otherwise dead reckoning's distance stands (the floor reads ~2 % short).
    pinned_hold_frames: after a frame pair found the body pinned (the gyro's or the
        speedometer's check), the next this many frames for which the camera cannot tell
        (no angle, no distance: a weak peak, a blank patch) keep it pinned rather than
        believe the wheels: pinned against the apartment's sofa, every other frame gave no
        angle, and the wheels' 6° of those frames ran the heading 30° off in three seconds.
    still_turn_gate_rad, still_turn_levels: the view change's check on dead reckoning's
        turn where the camera sees nothing it knows (a scan with no known ray: the lens
        against a face, the frame all unknown; or with every known ray free as far as the
        camera reaches: the face taken for floor in some columns), and the visual gyro
        without an angle:
        when the wheels turned at least ``still_turn_gate_rad`` since the last frame and
        the view changed less than ``still_turn_levels`` [grey levels] (``VirtualScan.
        view_change_levels``), the body did not turn. The zero-velocity update above
        needs three frames under 0.5 in a row: pinned against a wall at 510 s of a
        recorded apartment clean (seed 0), the view changed 0.7-0.8 levels a frame and
        the wheels' 6° a frame ran the heading 75° off in 1.7 s; the walls' axis then held
        it 96° off for the rest of the recording. On the camera scans of two 900 s
        apartment cleans (bench/localization_replay.py's recordings, seeds 0 and 1), of
        the 2178 blank frames whose wheels turned 1° or more, the 124 whose body turned at
        least half that changed the view by 9.1 levels or more in 95 % (by less than 2
        in one), and the 2042 whose body turned under a fifth of it by 0.6 or less in 95 %
        (by less than 2 in 2010). Frames whose every known ray was free to the camera's
        reach came in too after the doorways opened (:mod:`floorbot.vision.parallax`,
        step 5): pinned against the hallway's plain wall (seed 3, 386 s), 20 of 80 rays
        took the wall for floor, and the wheels' 3° a frame ran the heading 56° off in
        2 s. Of the frames either way blank with the wheels turning 1° or more in two
        closed-loop recordings (seeds 3 and 0, 400 s each: ``bench/still_turn.py
        --driven-by localizer --seeds 3 0 --seconds 400``), the 108 whose body turned at
        least half that changed the view by less than 2 levels in 4, and 103 of the 115
        whose body turned under a fifth of it by less than 2. A frame that sees the
        room is not checked so: turning in the empty room's plain walls changes the
        view little, and the check made its sessions' heading wrong. Nor is driving
        straight: that is ``still_advance_levels``' business.
    still_advance_levels: the same check on dead reckoning's distance (None, the default:
        off; 2.0 is the threshold measured below): when
        the wheels drove at least ``floor_advance_gate_m`` since the last frame, the
        frame is blank (as above) and its view changed less than this [grey levels], the
        body did not move, and dead reckoning's distance is not applied (the visual
        speedometer has no floor to read there). Pushing into the hallway's plain wall
        taken for floor (apartment, seed 2, 823-826 s) the belief drove 45 cm on through
        it while the body stood, then turned 74° in place that the body did not. On the
        camera scans of three recorded cleans (``bench/still_turn.py --driven-by
        localizer``: seeds 0 and 3, 400 s, and seed 1, 600 s), of the straight drives
        (wheels ≥ 6 mm, under 2°) in blank frames, 17 of the 21 whose body moved under a
        fifth of the wheels' distance changed the view by less than 2 levels, and 1 of
        the 43 whose body moved at least half of it. Replayed on those recordings
        (``bench/localization_replay.py --driven-by localizer --variant "no advance
        check"``), position RMS without → with: seed 3 (400 s) 27.1 → 23.7 cm (max 78.8 →
        40.3 cm), seed 1 (600 s) 26.1 → 23.9 cm, seed 0 (620 s) 76.9 → 77.0 cm. Off by
        default: five 30-minute apartment cleans with it (seeds 0-4) cleaned 45.7 / 46.0 /
        33.0 / 31.8 / 29.4 %, mean 37.2 %, against 41.3 / 40.5 / 33.7 / 35.5 / 38.0 %,
        mean 37.8 %, without (aligned RMS 107 against 151 cm, ``bench/run_table.py``); with
        the virtual bumper (``CoverageParams.contact_depth_m``) as well, 36.1 %.
    key_view_gate_rad, key_view_gate_fraction, key_view_max_move_m, key_view_std_rad: the
        key frame's check on the heading (``VirtualScan.view_key``, :mod:`floorbot.vision.
        visual_yaw`): the checks above look at one frame pair at a time, and a turn in
        place pinned at a corner, the view wobbling, goes through in the frames they
        cannot judge (no angle, a view that changes): each of five apartment cleans had
        2-14 such breakdowns of 30° or more within 5 s (``bench/heading_events.py``),
        and the walls' axis then held the heading there (or 90° off). When the believed
        heading has turned since the key frame by ``key_view_gate_rad`` or more, and by
        more than ``key_view_gate_rad`` + ``key_view_gate_fraction`` × the image's turn
        away from what the image shows
        (a turn the belief did not make is not looked for: driving 4-9 cm straight on,
        the parallax of things passed read as 8-13° in 5 of 4562 frames of a recorded
        clean), and the robot is believed within
        ``key_view_max_move_m`` [m] of where it stood then (farther, the parallax of
        things passed reads as a turn), the heading is measured as the key frame's plus
        the image's turn, to ``key_view_std_rad`` (set, not fused: the learnt spin scale
        is left alone), and the body is held pinned for ``pinned_hold_frames``. The image
        reads turns 11-17 % long, so the gate is relative as well: a check of gross
        errors, not a gyro.
    relock_window_s, relock_min_frames, relock_min_length_m, relock_spread_rad,
        relock_min_share: the walls' axis takes back a heading gone wrong by more than
        its gate (8°, :func:`floorbot.localization.heading.heading_fix`): a turn no check
        caught leaves every wall seen off the axes by the same angle, and the gate then
        ignores them all (apartment, seed 1, 1195-1221 s: 25-30° off for 26 s, until the
        next pin took it to 100°). When, over the last ``relock_window_s`` [s], at least
        ``relock_min_frames`` frames saw straight walls (0.6 m or longer) of at least
        ``relock_min_length_m`` [m] in all, none within the gate, and
        ``relock_min_share`` of that length lies within ``relock_spread_rad`` of one
        angle off the axes, the heading is set back by that angle (an error beyond 45°
        reads as its complement: what the axes cannot tell). Furniture set at an angle
        alone in view for that long does the same: over 4 s (8 frames, 3 m), 4 of 9
        relocks on two replayed recordings were the dining chairs' or the rotated box's
        angle, one of them held for 150 s; over 10 s (20 frames, 8 m) the 3 left were
        right (20° and 35° set back to 3-5°), but one: 57°, beyond what the axes tell,
        taken to 87°. Replayed (``bench/localization_replay.py --variant "with relock"``;
        seed 0, 620 s; seed 1, 600 s), heading RMS 29.3° → 20.0° and 5.3° → 4.9°,
        position 76.9 → 65.0 cm and 26.1 → 40.9 cm.
    key_view_drops_still, relock: off by default. With both on (and
        ``CoverageParams.look_after_crossing``), five 30-minute apartment cleans (seeds
        0-4) cleaned 33.3 / 40.9 / 33.2 / 27.5 / 26.9 %, mean 32.4 %, against 41.3 /
        40.5 / 33.7 / 35.1 / 33.2 %, mean 36.8 %, with the key frame check alone: lower on
        four seeds of five, by 6-8 points on three. The three were not measured apart.
        Of the 23 relocks in those five runs, 11 set the heading right, 3 set it wrong
        and 9 came when it was already more than 45° off (``bench/heading_events.py``).
    """

    hit_range_m: float = 1.8
    min_inliers: float = 0.45
    max_jump_sigma: float = 6.0
    search_after: int = 5
    search_xy_m: float = 0.3
    search_theta_rad: float = math.radians(35.0)
    search_scans: int = 6
    search_every_s: float = 2.0
    search_gate_sigma: float = 4.0
    field_window_m: float = 6.0
    field_refresh_m: float = 1.0
    field_refresh_scans: int = 5
    fix_floor_m: float = 0.02
    fix_floor_rad: float = math.radians(0.5)
    stand_still_m_per_s: float = 0.005
    stand_still_rad_per_s: float = math.radians(0.2)
    match_prior_m: float = 0.1
    match_prior_rad: float = math.radians(5.0)
    field_log_odds: float = 2.5
    use_wall_axes: bool = True
    axes_refresh_s: float = 2.0
    axes_min_share: float = 0.6
    axes_min_length_m: float = 1.0
    axes_lock_length_m: float = 3.0
    building_warmup_rad: float = math.radians(320.0)
    building_match: bool = False
    still_view_levels: float = 0.5
    still_frames: int = 3
    still_lookback_frames: int = 5
    visual_yaw_gate_rad: float = math.radians(2.0)
    visual_yaw_gate_fraction: float = 0.5
    floor_advance_gate_m: float = 0.006
    floor_advance_gate_fraction: float = 0.3
    pinned_hold_frames: int = 2
    still_turn_gate_rad: float = math.radians(1.0)
    still_turn_levels: float = 2.0
    still_advance_levels: float | None = None
    key_view_gate_rad: float = math.radians(6.0)
    key_view_gate_fraction: float = 0.25
    key_view_max_move_m: float = 0.15
    key_view_std_rad: float = math.radians(1.5)
    relock_window_s: float = 10.0
    relock_min_frames: int = 20
    relock_min_length_m: float = 8.0
    relock_spread_rad: float = math.radians(4.0)
    relock_min_share: float = 0.8
    key_view_drops_still: bool = False
    relock: bool = False
    match: MatchParams = field(default_factory=MatchParams)


def scan_points(scan: VirtualScan, max_range_m: float) -> NDArray[np.float64]:
    """The scan's obstacle feet within ``max_range_m`` of the camera, robot frame (N, 2) [m]."""
    hit = scan.known & (scan.ranges_m < scan.max_range_m) & (scan.ranges_m <= max_range_m)
    ox, oy = scan.origin_xy_m
    r, b = scan.ranges_m[hit], scan.bearings_rad[hit]
    return np.stack([ox + r * np.cos(b), oy + r * np.sin(b)], axis=1)


@dataclass(frozen=True)
class SeenPoints:
    """One scan's obstacle points, kept for the local map.

    Attributes:
        pose: the robot's pose when the scan was taken (the odometry frame, or relative to
            the latest scan in a relocalizer's history).
        origin_xy_m: [m] the camera's position in the robot frame then (where the rays
            start).
        points: (N, 2) obstacle feet in the robot frame then [m].
    """

    pose: Pose2D
    origin_xy_m: tuple[float, float]
    points: NDArray[np.float64]


def key_view_disagrees(believed_rad: float, image_rad: float, params: TrackingParams) -> bool:
    """True when the belief's turn since the key frame [rad] is one the image's turn since
    it [rad] does not show (``TrackingParams.key_view_gate_rad``): the belief turned
    ``key_view_gate_rad`` or more (a turn it did not make is not looked for: parallax),
    and more than that plus ``key_view_gate_fraction`` of the image's turn away from it."""
    p = params
    gate = p.key_view_gate_rad + p.key_view_gate_fraction * abs(image_rad)
    return abs(believed_rad) >= p.key_view_gate_rad and abs(believed_rad - image_rad) > gate


def sees_nothing(scan: VirtualScan) -> bool:
    """True when ``scan`` sees nothing where something is: no known ray, or every known ray
    free as far as the camera reaches (the lens against a plain face, taken for floor in
    some columns) — the frames ``TrackingParams.still_turn_levels`` checks."""
    return not bool((scan.known & (scan.ranges_m < scan.max_range_m)).any())


@dataclass(frozen=True)
class TrackerState:
    """What a :class:`Tracker` carries from scan to scan, to save and restore it (a
    resumed session); the recent scans and the distance field are not kept (the first
    scans after a restore refill them).

    Attributes:
        filter: the pose filter's estimate.
        last_odometry: dead reckoning's pose at the last scan (odometry frame), or None.
        last_t_s, last_fix_s, misfit_since_s, searched_at_s: [s] session times of the last
            scan, the last fix, the first of the misfits in a row and the last window
            search (None: none yet).
        misfits, misses: informative scans in a row that did not fit; scans without a fix.
        fixes, heading_fixes, searches: counts so far.
        locked_axis_rad: [rad] the walls' axis fixed while building the map, or None.
        turned_rad: [rad] dead reckoning's rotation so far (``building_warmup_rad``).
    """

    filter: FilterState
    last_odometry: Pose2D | None
    last_t_s: float | None
    last_fix_s: float | None
    misfit_since_s: float | None
    searched_at_s: float | None
    misfits: int
    misses: int
    fixes: int
    heading_fixes: int
    searches: int
    locked_axis_rad: float | None = None
    turned_rad: float = math.inf


@dataclass(frozen=True)
class TrackResult:
    """What one scan did: where the pose's last change came from, and the share of the
    scan's points on walls at the pose (NaN: no fix)."""

    source: FixSource
    inlier_fraction: float


class Tracker:
    """See the module docstring.

    Args:
        reference: the map scans are matched against (a map file's grid, or the grid the
            robot is building; it is read, never written here).
        start: the start pose and its covariance.
        noise: dead reckoning's noise.
        params: see :class:`TrackingParams`.
        log: called with (kind, detail) for events.
        building_map: the reference is drawn from this tracker's own poses (see
            ``search_gate_sigma``).
    """

    def __init__(
        self,
        reference: OccupancyGrid,
        start: tuple[Pose2D, NDArray[np.float64]],
        noise: MotionNoise | None = None,
        params: TrackingParams | None = None,
        log: Callable[[str, str], None] | None = None,
        building_map: bool = False,
    ) -> None:
        self.reference = reference
        self.building_map = building_map
        self.params = params or TrackingParams()
        self._log = log or (lambda kind, detail: None)
        self.filter = PoseFilter(start[0], start[1], noise)
        self._last_odometry: Pose2D | None = None
        self._last_t_s: float | None = None
        self.last_fix_s: float | None = None
        self.misfit_since_s: float | None = None  # every informative scan since missed
        self.misfits = 0  # informative scans in a row that did not fit the map
        self._misses = 0
        self._recent: deque[SeenPoints] = deque(maxlen=32)
        self._field: WallField | None = None
        self._field_centre = (math.inf, math.inf)
        self._field_version = -1
        self._field_age = 0
        self._axis: DominantAxis | None = None
        self._axis_at_s = -math.inf
        self._axis_locked = False
        self._turned_rad = 0.0  # dead reckoning's rotation so far (the warm-up)
        self._first_after_warmup = True  # the map then is dead reckoning's look-around
        self._still = 0  # camera frames in a row whose view did not change
        self._before: deque[FilterState] = deque(maxlen=12)  # the filter at recent scans
        self._origin = np.zeros((1, 2))  # the camera of the scan being matched, robot frame
        self._searched_at_s = -math.inf
        self.heading_fixes = 0
        self.visual_turns = 0  # predictions whose turn was the camera's, not the wheels'
        self.still_turns = 0  # predictions without the wheels' turn: the view did not change
        self.still_advances = 0  # predictions without the wheels' distance: likewise
        # frames left during which a body found pinned stays so while the camera cannot
        # tell (``TrackingParams.pinned_hold_frames``): turn, distance
        self._pinned_turn = 0
        self._pinned_advance = 0
        self.visual_advances = 0  # predictions whose distance was the floor's, not the wheels'
        self.key_turns = 0  # headings set from the key frame's view (key_view_gate_rad)
        self.relocks = 0  # headings set back by the walls' axis (relock_window_s)
        # walls seen lately: (session time [s], residual to the axes [rad], length [m])
        self._walls_seen: deque[tuple[float, float, float]] = deque()
        # the pose at the frames the camera numbered (``KeyView.frame``), the newest last
        self._at_frame: dict[int, Pose2D] = {}
        self.fixes = 0
        self.searches = 0

    def _turn_as_seen(self, delta: Pose2D, scan: VirtualScan) -> Pose2D:
        """Dead reckoning's motion since the last scan, its turn replaced by the one the
        camera saw when the two disagree (``TrackingParams.visual_yaw_gate_rad``), or by
        none when a blank view did not change (``still_turn_levels``; a frame that sees
        the room is not checked so: a plain room's turn changes it little)."""
        p = self.params
        wheels = abs(delta.theta_rad)
        held, self._pinned_turn = self._pinned_turn, max(0, self._pinned_turn - 1)
        change, view_yaw_rad = scan.view_change_levels, scan.view_yaw_rad
        blank = sees_nothing(scan)
        still = blank and change is not None and change < p.still_turn_levels
        if still and wheels >= p.still_turn_gate_rad:
            self.still_turns += 1
            self._pinned_turn = p.pinned_hold_frames
            return Pose2D(delta.x_m, delta.y_m, 0.0)
        if view_yaw_rad is None:
            if held and wheels >= p.visual_yaw_gate_rad:
                return Pose2D(delta.x_m, delta.y_m, 0.0)  # still pinned, as far as we know
            return delta
        same_way = view_yaw_rad * delta.theta_rad > 0.0
        seen = abs(view_yaw_rad) if same_way else 0.0
        if wheels < p.visual_yaw_gate_rad or seen >= p.visual_yaw_gate_fraction * wheels:
            return delta
        self.visual_turns += 1
        self._pinned_turn = p.pinned_hold_frames
        return Pose2D(delta.x_m, delta.y_m, view_yaw_rad)

    def _advance_as_seen(self, delta: Pose2D, scan: VirtualScan) -> Pose2D:
        """Dead reckoning's motion since the last scan, its distance replaced by the one
        the floor showed when the wheels drove and the floor hardly moved
        (``TrackingParams.floor_advance_gate_m``), or by none when a blank view did not
        change (``still_advance_levels``)."""
        p = self.params
        wheels = math.hypot(delta.x_m, delta.y_m)
        held, self._pinned_advance = self._pinned_advance, max(0, self._pinned_advance - 1)
        view_advance_m = scan.view_advance_m
        if (
            p.still_advance_levels is not None
            and wheels >= p.floor_advance_gate_m
            and scan.view_change_levels is not None
            and scan.view_change_levels < p.still_advance_levels
            and sees_nothing(scan)
        ):
            self.still_advances += 1
            self._pinned_advance = p.pinned_hold_frames
            return Pose2D(0.0, 0.0, delta.theta_rad)
        if view_advance_m is None:
            if held and wheels >= p.floor_advance_gate_m:
                return Pose2D(0.0, 0.0, delta.theta_rad)  # still pinned, as far as we know
            return delta
        if wheels < p.floor_advance_gate_m:
            return delta
        along = view_advance_m if delta.x_m >= 0.0 else -view_advance_m
        if along >= p.floor_advance_gate_fraction * wheels:
            return delta
        self.visual_advances += 1
        self._pinned_advance = p.pinned_hold_frames
        scale = max(along, 0.0) / wheels
        return Pose2D(scale * delta.x_m, scale * delta.y_m, delta.theta_rad)

    def _check_key_view(self, key: KeyView) -> None:
        """The heading against the image's turn since the key frame
        (``TrackingParams.key_view_gate_rad``)."""
        p = self.params
        pose = self.filter.pose
        self._at_frame.setdefault(key.frame, pose)  # (a frame seen twice: its first pose)
        while len(self._at_frame) > KEY_FRAMES_KEPT:
            del self._at_frame[next(iter(self._at_frame))]
        then = self._at_frame.get(key.key_frame)
        if key.yaw_rad is None or key.key_frame == key.frame or then is None:
            return
        if math.hypot(pose.x_m - then.x_m, pose.y_m - then.y_m) > p.key_view_max_move_m:
            return
        believed = pose.theta_rad - then.theta_rad  # (the filter's heading is not wrapped)
        if not key_view_disagrees(believed, key.yaw_rad, p):
            return
        self.key_turns += 1
        self._pinned_turn = p.pinned_hold_frames
        self.filter.set_heading(then.theta_rad + key.yaw_rad, p.key_view_std_rad**2)
        if p.key_view_drops_still:
            # the states kept for the zero-velocity update hold the turn just found not to
            # have happened: going back to one of them would bring it back (apartment,
            # seed 0, 1258 s: 24° undone, then restored 0.5 s later)
            self._before.clear()

    def pose_now(self, odometry_now: Pose2D) -> Pose2D:
        """The pose now: the last estimate moved on by dead reckoning since its scan."""
        if self._last_odometry is None:
            return self.filter.pose
        return compose(self.filter.pose, relative(self._last_odometry, odometry_now))

    def on_scan(self, scan: VirtualScan, odometry: Pose2D, t_s: float) -> TrackResult:
        """Take a new scan, seen with the robot at ``odometry`` (dead reckoning's pose at
        the scan's time, odometry frame), at session time ``t_s`` [s]."""
        p = self.params
        change = scan.view_change_levels
        self._still = self._still + 1 if change is not None and change < p.still_view_levels else 0
        if self._still == p.still_frames and len(self._before) > p.still_lookback_frames:
            # the view is the one of ``still_lookback_frames`` frames ago: so is the pose
            # (what dead reckoning added since, the wheels spinning, is taken back)
            self.filter.restore(self._before[-1 - p.still_lookback_frames])
        if self._last_odometry is not None and self._still < p.still_frames:
            delta = relative(self._last_odometry, odometry)
            delta = self._advance_as_seen(delta, scan)
            self.filter.predict(self._turn_as_seen(delta, scan))
        if scan.view_key is not None:
            self._check_key_view(scan.view_key)
        self._before.append(self.filter.to_state())
        if self._last_t_s is not None and t_s > self._last_t_s:
            walk = p.stand_still_m_per_s**2 * (t_s - self._last_t_s)
            self.filter.inflate((walk, walk, p.stand_still_rad_per_s**2 * (t_s - self._last_t_s)))
        if self._last_odometry is not None:
            self._turned_rad += abs(
                math.remainder(odometry.theta_rad - self._last_odometry.theta_rad, math.tau)
            )
        self._last_odometry, self._last_t_s = odometry, t_s
        if self.building_map and self._turned_rad < p.building_warmup_rad:
            return TrackResult("dead reckoning", math.nan)
        points = scan_points(scan, p.hit_range_m)
        self._origin = np.array([scan.origin_xy_m])
        self._recent.append(SeenPoints(odometry, scan.origin_xy_m, points))
        if len(points) < p.match.min_points:
            return TrackResult("dead reckoning", math.nan)
        if self.building_map and not p.building_match:
            if p.use_wall_axes:
                self._heading_from_walls(points, t_s)
            return TrackResult("dead reckoning", math.nan)
        source: FixSource = "tracking"
        fix = self._track(points)
        if (
            fix is None
            and self._misses >= p.search_after
            and t_s - self._searched_at_s >= p.search_every_s
        ):
            self._searched_at_s = t_s
            fix = self._search(odometry)
            source = "search"
        if fix is None:
            return TrackResult("dead reckoning", math.nan)
        self.last_fix_s = t_s
        self.misfit_since_s = None
        self.misfits = 0
        self._misses = 0
        self.fixes += 1
        if p.use_wall_axes:
            self._heading_from_walls(points, t_s)
        return TrackResult(source, fix)

    def reset(self, pose: Pose2D, covariance: NDArray[np.float64]) -> None:
        """Put the pose elsewhere (a relocalization); the learnt odometry corrections stay."""
        self.filter.set(pose, covariance)
        self._misses = 0
        self._recent.clear()
        self._before.clear()
        self._pinned_turn = self._pinned_advance = 0
        # poses and walls kept in the frame just left: a key frame's pose from there would
        # take the heading back to where it was wrong
        self._at_frame.clear()
        self._walls_seen.clear()

    def to_state(self) -> TrackerState:
        """What the tracker carries (see :class:`TrackerState`)."""
        return TrackerState(
            self.filter.to_state(), self._last_odometry, self._last_t_s, self.last_fix_s,
            self.misfit_since_s, None if self._searched_at_s == -math.inf else self._searched_at_s,
            self.misfits, self._misses, self.fixes, self.heading_fixes, self.searches,
            self._axis.axis_rad if self._axis_locked and self._axis is not None else None,
            self._turned_rad,
        )  # fmt: skip

    def restore(self, state: TrackerState) -> None:
        """Carry ``state`` again; the recent scans start empty, the field is recomputed."""
        self.filter.restore(state.filter)
        self._last_odometry, self._last_t_s = state.last_odometry, state.last_t_s
        self.last_fix_s, self.misfit_since_s = state.last_fix_s, state.misfit_since_s
        self._searched_at_s = -math.inf if state.searched_at_s is None else state.searched_at_s
        self.misfits, self._misses = state.misfits, state.misses
        self.fixes, self.heading_fixes, self.searches = (
            state.fixes, state.heading_fixes, state.searches
        )  # fmt: skip
        self._recent.clear()
        self._before.clear()
        self._field = None
        self._axis, self._axis_at_s = None, -math.inf
        self._axis_locked = state.locked_axis_rad is not None
        self._turned_rad = state.turned_rad
        if state.locked_axis_rad is not None:
            self._axis = DominantAxis(state.locked_axis_rad, 1.0, self.params.axes_lock_length_m)

    # --- steps ------------------------------------------------------------------------

    def _distance_field(self) -> WallField:
        p = self.params
        pose = self.filter.pose
        moved = math.hypot(pose.x_m - self._field_centre[0], pose.y_m - self._field_centre[1])
        stale = self.reference.version != self._field_version
        self._field_age += 1
        if (
            self._field is None
            or moved > p.field_refresh_m
            or (stale and self._field_age >= p.field_refresh_scans)
        ):
            self._field = window_field(
                self.reference,
                (pose.x_m, pose.y_m),
                p.field_window_m,
                p.match.huber_m * 5,
                p.field_log_odds,
            )
            self._field_centre = (pose.x_m, pose.y_m)
            self._field_version = self.reference.version
            self._field_age = 0
        return self._field

    def _track(self, points: NDArray[np.float64]) -> float | None:
        """Refine the prediction; returns the inlier fraction if the fix was taken.

        The matcher's answer is fused as a measurement: its pose, with the covariance of
        what the points alone tell (their information, plus the floor of shared errors),
        so a lone wall corrects the pose across it and leaves it along it."""
        p = self.params
        prior_cov = self.filter.covariance + np.diag(
            [p.match_prior_m**2, p.match_prior_m**2, p.match_prior_rad**2]
        )
        match = match_points(
            points, self._distance_field(), self.filter.pose, prior_cov, p.match, self._origin
        )
        if match is None:  # too few points where the map knows anything: no evidence
            return None
        if match.inlier_fraction < p.min_inliers:  # they do not fit: evidence against
            self._misses += 1
            self._misfit()
            return None
        r = self._fix_covariance(match.information)
        if self.filter.mahalanobis(match.pose, r) > p.max_jump_sigma:
            self._misses += 1
            self._misfit()
            return None
        self.filter.update(match.pose, r)
        return match.inlier_fraction

    def _misfit(self) -> None:
        if self.misfit_since_s is None:
            self.misfit_since_s = self._last_t_s
        self.misfits += 1

    def _fix_covariance(self, information: NDArray[np.float64]) -> NDArray[np.float64]:
        """A fix's covariance: the inverse of its information (a direction it carries none
        about gets a huge variance) plus the floor of shared errors."""
        p = self.params
        floor = np.diag([p.fix_floor_m**2, p.fix_floor_m**2, p.fix_floor_rad**2])
        return np.asarray(np.linalg.inv(information + np.diag([1e-6] * 3)) + floor, np.float64)

    def _search(self, odometry: Pose2D) -> float | None:
        """Correlative search over a window around the prediction (module docstring)."""
        p = self.params
        self.searches += 1
        recent = list(self._recent)[-p.search_scans :]
        clouds = [
            transform_points(relative(odometry, seen.pose), seen.points)
            for seen in recent
            if len(seen.points)
        ]
        if not clouds:
            return None
        points = np.concatenate(clouds)
        field_ = self._distance_field()
        pose = self.filter.pose
        c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        wx = pose.x_m + c * points[:, 0] - s * points[:, 1]
        wy = pose.y_m + s * points[:, 0] + c * points[:, 1]
        if len(points) < p.match.min_points or field_.known_at(wx, wy).mean() < 0.5:
            return None  # the map knows too little of what the robot sees to search in
        best = correlative_search(
            points, field_, self.filter.pose, p.search_xy_m, p.search_theta_rad, p.match
        )
        if best is None:
            return None
        cov = np.diag([0.1**2, 0.1**2, math.radians(10.0) ** 2])
        match = match_points(points, field_, best, cov, p.match)
        if match is None or match.inlier_fraction < p.min_inliers:
            return None
        before = self.filter.pose
        # the clouds share one dead-reckoned chain: count them as one scan's worth
        r = self._fix_covariance(match.information / len(clouds))
        if self.building_map:
            # gated on the prediction's own uncertainty (and the fix floor), not on the
            # search's: a search along a lone wall is uninformative along it and would
            # pass any gate that counts its own covariance
            floor = np.diag([p.fix_floor_m**2, p.fix_floor_m**2, p.fix_floor_rad**2])
            if self.filter.mahalanobis(match.pose, floor) > p.search_gate_sigma:
                return None
            # fused, not set: replaced by the search's covariance, the pose would lose
            # what the prediction knew along a lone wall (the search knows nothing there)
            # and the next fixes would slide it along the wall (12 cm in the apartment)
            self.filter.update(match.pose, r)
        else:
            self.filter.set(match.pose, r)
        moved_m = math.hypot(match.pose.x_m - before.x_m, match.pose.y_m - before.y_m)
        turned = math.remainder(match.pose.theta_rad - before.theta_rad, math.tau)
        self._log(
            "localization",
            f"search: moved the pose by {moved_m * 100:.0f} cm, {math.degrees(turned):.0f}° "
            f"({match.inlier_fraction:.0%} of the points on walls)",
        )
        return match.inlier_fraction

    def _heading_from_walls(self, points: NDArray[np.float64], t_s: float) -> None:
        """Beobot's heading histogram: the walls seen against the map's axes."""
        p = self.params
        if not self._axis_locked and t_s - self._axis_at_s >= p.axes_refresh_s:
            grid = self.reference
            walls = segments_from_grid(
                grid.occupied(), grid.resolution_m, (grid.origin_x_m, grid.origin_y_m)
            )
            axis = dominant_axis(walls)
            ok = axis is not None and axis.share >= p.axes_min_share
            self._axis = (
                axis if ok and axis is not None and axis.length_m >= p.axes_min_length_m else None
            )
            self._axis_at_s = t_s
            first = self._first_after_warmup
            self._first_after_warmup = False
            if (
                self.building_map
                and self._axis is not None
                and (first or self._axis.length_m >= p.axes_lock_length_m)
            ):
                self._axis_locked = True
                self._log(
                    "localization",
                    f"walls' axis fixed at {math.degrees(self._axis.axis_rad):.1f}° "
                    f"({self._axis.length_m:.1f} m of walls agree)",
                )
        if self._axis is None:
            return
        pose = self.filter.pose
        seen = [
            s.transformed(*pose) for s in split_and_merge(points, SegmentParams(min_length_m=0.4))
        ]
        fix = heading_fix(seen, self._axis)
        if fix is not None:
            variance = fix.std_rad**2 + p.fix_floor_rad**2
            self.filter.update_heading(pose.theta_rad + fix.correction_rad, variance)
            self.heading_fixes += 1
        if p.relock:
            self._relock(seen, t_s)

    def _relock(self, seen: list[Segment], t_s: float) -> None:
        """The walls' axis takes back a heading gone wrong beyond its gate
        (``TrackingParams.relock_window_s``)."""
        p = self.params
        assert self._axis is not None
        for seg in seen:
            if seg.length_m >= RELOCK_MIN_WALL_M:
                r = axis_residual(seg.direction_rad, self._axis.axis_rad)
                self._walls_seen.append((t_s, r, seg.length_m))
        while self._walls_seen and t_s - self._walls_seen[0][0] > p.relock_window_s:
            self._walls_seen.popleft()
        walls = self._walls_seen
        if len({t for t, _, _ in walls}) < p.relock_min_frames:
            return
        residuals = np.array([w[1] for w in walls])
        lengths = np.array([w[2] for w in walls])
        if (np.abs(residuals) <= AXIS_GATE_RAD).any() or lengths.sum() < p.relock_min_length_m:
            return  # (a wall within the gate: the axis fix has it)
        order = np.argsort(residuals)
        cumulative = np.cumsum(lengths[order])
        middle = float(residuals[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])
        near = np.abs(residuals - middle) <= p.relock_spread_rad
        if lengths[near].sum() < p.relock_min_share * lengths.sum():
            return
        angle = float(np.average(residuals[near], weights=lengths[near]))
        pose = self.filter.pose
        self.filter.set_heading(pose.theta_rad - angle, (2.0 * p.fix_floor_rad) ** 2)
        self._walls_seen.clear()
        self._before.clear()  # (their headings hold the error: see _check_key_view)
        # the key frames' poses hold it too: compared with them, the next frames would
        # take the error back (seed 1, 234-238 s: set back by 20° three times in 4 s)
        self._at_frame = {
            k: Pose2D(q.x_m, q.y_m, q.theta_rad - angle) for k, q in self._at_frame.items()
        }
        self.relocks += 1
        self._log(
            "localization",
            f"heading set back by {math.degrees(angle):.0f}°: every wall seen for "
            f"{p.relock_window_s:.0f} s lay that far off the walls' axes",
        )


def window_field(
    grid: OccupancyGrid,
    centre_xy_m: tuple[float, float],
    side_m: float,
    max_distance_m: float,
    min_log_odds: float,
) -> WallField:
    """The wall field of the grid's cells above ``min_log_odds`` in a square window [m],
    with the cells the grid knows (seen free or occupied)."""
    res = grid.resolution_m
    half = 0.5 * side_m
    rows, cols = grid.shape
    c0 = max(0, math.floor((centre_xy_m[0] - half - grid.origin_x_m) / res))
    c1 = min(cols, math.ceil((centre_xy_m[0] + half - grid.origin_x_m) / res))
    r0 = max(0, math.floor((centre_xy_m[1] - half - grid.origin_y_m) / res))
    r1 = min(rows, math.ceil((centre_xy_m[1] + half - grid.origin_y_m) / res))
    if c1 <= c0 or r1 <= r0:
        return WallField.empty(res, centre_xy_m)
    evidence = grid.log_odds[r0:r1, c0:c1]
    free = evidence < grid.params.free_log_odds
    walls = surface_of(evidence > min_log_odds, free)
    known = np.abs(evidence) >= -grid.params.free_log_odds
    origin = (grid.origin_x_m + c0 * res, grid.origin_y_m + r0 * res)
    return WallField.of(walls, res, origin, known, max_distance_m, free=free, solid=grid.solid)


def correlative_search(
    points_robot_m: NDArray[np.float64],
    field_: WallField,
    centre: Pose2D,
    half_xy_m: float,
    half_theta_rad: float,
    params: MatchParams,
) -> Pose2D | None:
    """The pose in a window around ``centre`` where most points lie near walls: scores
    Σ exp(-d²/2σ²) over a grid of headings (1.5° apart) and positions (half the inlier
    distance apart)."""
    sigma = params.inlier_m
    step_xy = 0.5 * params.inlier_m
    offsets = np.arange(-half_xy_m, half_xy_m + 1e-9, step_xy)
    dx, dy = np.meshgrid(offsets, offsets)
    dx, dy = dx.reshape(-1), dy.reshape(-1)
    thetas = centre.theta_rad + np.arange(-half_theta_rad, half_theta_rad + 1e-9, math.radians(1.5))
    pts = points_robot_m
    if len(pts) > 80:  # a subsample scores as well, much faster
        pts = pts[np.linspace(0, len(pts) - 1, 80).astype(np.int64)]
    best_score, best = -1.0, None
    for theta in thetas:
        c, s = math.cos(theta), math.sin(theta)
        wx = centre.x_m + c * pts[:, 0] - s * pts[:, 1]
        wy = centre.y_m + s * pts[:, 0] + c * pts[:, 1]
        x = wx[None, :] + dx[:, None]
        y = wy[None, :] + dy[:, None]
        d = field_.distance(x.reshape(-1), y.reshape(-1))
        score = np.exp(-0.5 * (d.reshape(x.shape) / sigma) ** 2).sum(axis=1)
        k = int(np.argmax(score))
        if score[k] > best_score:
            best_score = float(score[k])
            best = Pose2D(centre.x_m + float(dx[k]), centre.y_m + float(dy[k]), float(theta))
    return best
