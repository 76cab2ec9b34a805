"""``--strategy dijkstra`` (the default): seed 002's Dijkstra coverage, driven.

The loop, every ``loop_s``:

1. **Sense**: a new scan goes to :class:`~floorbot.control.navigation.Navigation`, which
   localizes (dead reckoning from telemetry, scan matching, seed 002's relocalization),
   maps at the pose it trusts, and marks the floor the cleaning strip swept.
2. **Plan** (:mod:`floorbot.planning`): the coverage grid of the robot's map, then the next
   thing to do from where the robot believes it is (``next_target``): the nearest floor not
   cleaned yet and its lane, by Dijkstra's shortest paths, or, when none is left, the
   nearest place to look at a part of the home not seen yet (a frontier); when neither is
   left, the edge pass along walls and furniture (``plan_coverage``'s edge runs), then the
   session ends: the floor is clean. The plan is made again when its legs are done, when
   the camera finds an obstacle in the way, and every ``replan_every_s`` while exploring
   (the map grows; seed 002: "dynamically updates its path using real-time obstacle
   detection").
3. **Follow** (:mod:`floorbot.control.follower`): pure pursuit along the legs, turning in
   place at the corners; before a turn at the end of a lane, the camera (which sees only
   ahead) pans to the side the robot turns to when that side is not in the map yet.

Safety: an obstacle in the way (the follower's rule: closer to the robot's front than
the rest of the leg) stops the robot at once; seen so in ``blocked_frames`` consecutive
camera frames (one frame's phantom is not), the plan is made again around what the map
now holds. A robot that is not localized drives nowhere: it stops and turns in place,
slowly, so the localizer's submap sees around it and the seed's relocalization can find
it; if that fails for ``give_up_lost_s`` the session ends with the robot stopped.

Frames: the map frame of :class:`Navigation`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np
from numpy.typing import NDArray

from floorbot.control.follower import FollowerParams, PathFollower
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D, transform_points
from floorbot.mapping.map_file import OCCUPIED, OccupancyPlan, fill_small_holes
from floorbot.perception import VirtualScan
from floorbot.planning.body import BodyModel
from floorbot.planning.coverage_grid import CoverageGrid, coverage_grid_from_plan
from floorbot.planning.crossing import Crossing, CrossingParams, corridor_mask, find_crossing
from floorbot.planning.dijkstra_coverage import plan_coverage
from floorbot.planning.explore import next_target
from floorbot.planning.footprint import FootprintChecker
from floorbot.planning.plan import (
    BOXED_IN,
    CoveragePlan,
    cells_from_swept,
    straighten_transits,
    transit_legs,
)
from floorbot.planning.zones import ZoneSet
from floorbot.robot_profile import MotionConstants, RobotProfile
from floorbot.session import SessionContext

CORRIDOR_MARGIN_M = 0.01  # [m] the corridor ahead is this much wider than the robot per side
ESCAPE_MOVES = 5  # the moves of ``CoverageStrategy._escape``'s cycle
ESCAPE_MARGIN_M = 0.01  # [m] a mapped escape move keeps this clear of what the map holds
ESCAPE_CREEPS_M = (0.1, -0.1, -0.2)  # [m] the straight moves a mapped escape tries
ESCAPE_TURNS_RAD = tuple(math.radians(a) for a in (30.0, -30.0, 60.0, -60.0, 90.0, -90.0))
STALL_AGAIN_S = 10.0  # [s] a stall this soon after the last one goes on with the escapes
CROSSED = "crossed"  # the map's layer of the strips the body drove across a line
CONTACT = "contact"  # the map's layer of what the body's front stalled against


@dataclass(frozen=True)
class CoverageParams:
    """Attributes:
    loop_s: [s] the control loop's period.
    telemetry_period_s: [s] the firmware's telemetry period (dead reckoning's input).
    look_duty: duty of the slow turn in place that looks around (at the start, and when
        lost): slow enough that consecutive frames overlap for the scan matcher.
    replan_every_s: [s] while exploring, the plan is made again this often.
    blocked_frames: camera frames in a row with an obstacle in the way before the robot
        counts as blocked and plans again.
    give_up_lost_s: [s] lost this long (no relocalization), the session ends.
    emergency_gap_m: [m] a plan made around an obstacle in the way is followed until the
        gap to it falls below this.
    look_unknown_share: at a lane's end, the camera pans to the side of the turn when more
        than this share of the floor there (a 0.6 m square) is unknown to the map.
    stall_s: [s] a robot told to move for this long whose camera view did not change
        (``VirtualScan.view_change_levels`` below ``stall_change_levels`` [grey levels],
        as the reactive strategy's stuck rule) or whose believed pose did not move by
        ``stall_move_m`` [m] nor turn by ``stall_turn_rad`` [rad] is stuck (a corner of
        the body against a chair leg the camera cannot see, a wheel caught on a rug's
        edge): it stops, backs off and leaves the lane it was on. Without it, a
        robot pinned against a wall pushes until the session ends.
    edge_pass: plan the edge runs along walls and furniture with the lanes. Off in the
        session for now: on the map the robot builds in the apartment (ragged walls, 27 m²
        mapped) the edge pass's ramp search ran for over five minutes of wall time in one
        plan and froze the session at 700 s; it also doubled the apartment's planned path
        (bench/coverage_planners.py). The planner and its bench still have it.
    lane_overlap_m: [m] neighbouring lanes overlap by this much (``BodyModel``): laid edge
        to edge, the strips of lanes driven by a robot that wobbles by a centimetre leave
        a stripe of floor between them. Apartment, ground-truth ranges and pose, 900 s,
        seeds 0 / 1: overlap 0 → 40.7 / 33.7 %, 1 cm → 43.8 / 44.7 %, 3 cm → 44.0 /
        40.1 %; the empty room (no wobble to speak of) 150 s: 31.0, 27.7, 25.1 %.
    turn_margin_m: [m] the clearance lanes and transits keep beyond the body's reach
        radius (``BodyModel.turn_margin_m``).
    crossing: when nothing reachable is left, look for floor the map shows beyond a thin
        line (a floor marking the camera takes for an obstacle: :mod:`floorbot.planning.
        crossing`) and drive across it at ``cross_duty``, trusting the stall rule; None:
        never (the session ends there). A crossing that worked leaves a strip of the
        body's width and ``cross_margin_m`` [m] more either side free in the map for good.
    cross_blind_s: [s] a crossing stops, failed, when the camera's visual gyro has given
        no angle for this long (a camera with a gyro: ``VirtualScan.view_yaw_rad``): the
        lens is up against something plain. Crossing the apartment's openings, it gave
        an angle in every frame; in the main job (seed 0, 644 s) a crossing that slid
        along a wall gave none for 4 s, while the view changed (so the stall rule did
        not fire) and the believed heading turned 15° and the pose 0.45 m from the truth,
        and the session never recovered (2.5 m RMS).
    cross_retry_s: [s] a place where a crossing stopped the body is tried once more
        after this long; stopped there twice, never again. The place is where the robot
        believed it was: in the main job (seed 0, 645-651 s) two crossings "at" the
        doorway into the living room stopped against the bedroom's wall 0.9 m west of
        it, and with each place given up for good on the first stop the living room
        (506 cells of floor known) was never reached again in the 19 minutes left.
    look_after_crossing: after a crossing that got the body across, look around (a turn
        in place) before planning again: the floor beyond was mapped only as far as the
        line, and a plan made at once sees nothing there. In the main job (seed 0, 570 s)
        the robot crossed the living room's rug edge and 40 ms later, no frame taken from
        there, the exploring ended ("explored"): the rug and the room's half beyond it
        were never mapped, nor cleaned. Off by default: with it on (and the localizer's
        ``relock`` and ``key_view_drops_still``), five apartment cleans cleaned 32.4 %
        in the mean against 36.8 % without the three (not measured apart); in none of
        them did a crossing reach the rug.
    hole_max_cells: the planner takes unknown patches of at most this many map cells,
        ringed by free floor, as free (:func:`floorbot.mapping.map_file.fill_small_holes`;
        6 cells of 3 cm are 54 cm²; a patch beside an occupied cell, a leg's face, stays
        unknown). 0, the default: unknown is blocked wherever it is. With the true pose
        (seed 0, 600 s) three such cells cut the 31 coverage cells beyond the rug off the
        rest, and 6 joins them (``bench/map_holes.py``). With the localizer it cost
        coverage: five apartment cleans (seeds 0-4) with 6 ended at 35.9 / 24.0 / 38.9 /
        36.1 / 29.6 %, mean 32.9 %, against 41.3 / 40.5 / 33.7 / 35.5 / 38.0 %, mean
        37.8 %, without. On a map the drifting
        pose drew, filled holes joined floor seen through walls, and the exploring went
        on: seed 0 explored until 1789 s and believed 88.6 m² mapped (570 s and 40.0 m²
        without; the apartment is 41 m²).
    contact_depth_m: [m] a virtual bumper: when the stall rule stops the body driving
        forwards (in a lane, a transit or a crossing), the strip just ahead of its believed
        front, the body's width and this deep, is occupied for the planner from then on (the
        map's CONTACT layer; what the body's footprint is later believed to stand on is
        cleared again: it stood there). The seed robot has no bumper, and what it pushes
        against is what the camera did not see as an obstacle: a plain wall taken for floor,
        the coat stand's flat base, a door jamb; the map kept the floor the camera saw
        there, and the plans went back into it (the main job, seed 0: 15 stalls in 50 s at
        1175-1224 s in its events.csv, by the coat stand on the true path). 0, the default:
        off. Five apartment cleans with 0.04 m and the localizer's ``still_advance_levels``
        (2.0) cleaned 31.9 / 39.9 / 33.1 / 36.5 / 39.4 % (seeds 0-4, mean 36.1 %) against
        41.3 / 40.5 / 33.7 / 35.5 / 38.0 % (mean 37.8 %) without, with 40 collisions in the
        mean against 50 and the localization's aligned RMS at 91 cm against 151 cm
        (``bench/run_table.py``). Seed 0 ended at 1093 s "clean": boxed in among the dining
        chairs, it tried to cross out over their legs (1040 s), stalled and marked the place
        (1046 s); the escapes and a crossing elsewhere failed and the 524 cells left were
        given up (whether the mark closed a way out is not known). A mark is evidence the
        camera lacked, not a wall: before it is on by default, the planner should drop the
        marks near a robot boxed in before it gives floor up.
    straight_transits: the transit legs of every plan are drawn straight where the map
        allows (:func:`floorbot.planning.plan.straighten_transits`: Dijkstra's 45°
        staircases made one leg, so the robot stops and turns in place less often). Off by
        default: five apartment cleans with it (900 s, seeds 0-4) cleaned 10.5 / 17.4 /
        22.9 % by 300 / 600 / 900 s in the mean against 9.0 / 17.8 / 25.4 % without
        (``bench/run_table.py --at``), and their straight runs between turns stayed as
        short, 0.24-0.26 m in the median against 0.21-0.27 m (``bench/session_time.py``):
        the explore plans are short hops to the nearest place to look at a frontier (155
        of them in the main job's 570 s of exploring, one every 3.7 s), so there is
        little staircase to straighten.
    follower: the path follower's parameters.
    """

    loop_s: float = 0.04
    telemetry_period_s: float = 0.02
    look_duty: float = 0.42
    replan_every_s: float = 6.0
    blocked_frames: int = 3
    give_up_lost_s: float = 90.0
    emergency_gap_m: float = 0.03
    look_unknown_share: float = 0.3
    stall_s: float = 2.0
    stall_change_levels: float = 0.5
    stall_move_m: float = 0.01
    stall_turn_rad: float = math.radians(2.0)
    edge_pass: bool = False
    crossing: CrossingParams | None = field(default_factory=CrossingParams)
    cross_duty: float = 0.5
    cross_margin_m: float = 0.1
    cross_blind_s: float = 1.0
    cross_retry_s: float = 180.0
    look_after_crossing: bool = False
    lane_overlap_m: float = 0.01
    turn_margin_m: float = 0.02
    hole_max_cells: int = 0
    contact_depth_m: float = 0.0
    straight_transits: bool = False
    follower: FollowerParams = field(default_factory=FollowerParams)


@dataclass
class PlanningStats:
    """Counts and times [s] of the planning, for the report."""

    plans: int = 0
    replans_blocked: int = 0
    plan_ms: list[float] = field(default_factory=list)
    explore_plans: int = 0
    edge_plans: int = 0
    side_looks: int = 0
    blocked_stops: int = 0
    lost_turns: int = 0
    stalls: int = 0
    crossings: int = 0
    crossings_failed: int = 0


@dataclass(frozen=True)
class CoverageState:
    """What :class:`CoverageStrategy` carries from plan to plan, to save and restore it (a
    resumed session). The plan being followed is not kept: a restored strategy plans
    afresh from where the robot is.

    Attributes:
        phase: "explore" or "clean".
        looked_around: the first look around is done.
        done_xy: map-frame centres [m] of coverage cells whose plans were finished (or
            that were given up: out of reach).
        explore_targets, dead_frontiers: (x [m], y [m], heading [rad]) of the frontiers
            looked at, and of those given up.
        stats: the planning's counts and times.
        failed_crossings: map-frame middles [m] of the crossings that stopped the body
            twice (never tried again).
        retry_crossings: (x [m], y [m], clock time [s]) of those that stopped it once (a
            resumed session's clock is another: it waits ``cross_retry_s`` afresh).
    """

    phase: Literal["explore", "clean"]
    looked_around: bool
    done_xy: list[tuple[float, float]]
    explore_targets: list[tuple[float, float, float]]
    dead_frontiers: list[tuple[float, float, float]]
    stats: PlanningStats
    failed_crossings: list[tuple[float, float]] = field(default_factory=list)
    retry_crossings: list[tuple[float, float, float]] = field(default_factory=list)


class CoverageStrategy:
    """Seed 002's Dijkstra coverage (see the module docstring).

    Args:
        navigation: the robot's belief (the session's wiring made it and feeds it
            telemetry).
        profile: the robot (body for planning, motion constants for driving).
        params: see :class:`CoverageParams`.
        zones: no-go zones and zones to clean, or None.
        explore_only: map the home and stop (``floorbot map``): the session ends when no
            frontier is left.
    """

    name = "dijkstra"

    def __init__(
        self,
        navigation: Navigation,
        profile: RobotProfile,
        params: CoverageParams | None = None,
        zones: ZoneSet | None = None,
        explore_only: bool = False,
    ) -> None:
        self.nav = navigation
        self.explore_only = explore_only
        self.profile = profile
        self.params = params or CoverageParams()
        self.zones = zones
        self.body = BodyModel.from_profile(
            profile,
            lane_overlap_m=self.params.lane_overlap_m,
            turn_margin_m=self.params.turn_margin_m,
        )
        self.stats = PlanningStats()
        self.plan: CoveragePlan | None = None
        self._follower: PathFollower | None = None
        self._last_scan: VirtualScan | None = None
        self._has_gyro = False  # a scan has come with the visual gyro's angle
        self._blocked_count = 0
        self._planned_at_s = -math.inf
        self._looked_around = False
        self._lost_since_s: float | None = None
        self._last_state = ""
        # map-frame centres [m] of coverage cells whose plans the robot finished: standing
        # on a cell's anchor sweeps no strip, so a cell reached but not driven through
        # would be planned again and again
        self._done_xy: list[tuple[float, float]] = []
        self._grid: CoverageGrid | None = None
        self._trust_plan = False  # the current plan was made around an obstacle in the way
        self._explore_targets: list[tuple[float, float, float]] = []  # x, y [m], heading
        self._dead_frontiers: list[tuple[float, float, float]] = []
        self._phase: Literal["explore", "clean"] = "explore" if navigation.exploring else "clean"
        self._moving_since: tuple[float, Pose2D] | None = None  # told to move: since, pose
        self._escapes = 0  # "stuck" plans in a row
        self._stalled_at_s = -math.inf  # [s] the last stall
        # the last mapped escape's pose then and the last scan's estimate then
        self._mapped_escape_from: tuple[Pose2D, Pose2D] | None = None
        self._still_view_since: float | None = None
        self._crossing: Crossing | None = None  # the plan being followed leads to it
        self._failed_crossings: list[tuple[float, float]] = []
        self._retry_crossings: list[tuple[float, float, float]] = []  # stopped once: x, y, t
        self._announced: tuple[float, float] | None = None  # the last crossing logged
        self._strips = 0  # strips marked crossed (the key of ``_gap_scan`` with the scan)
        self._contacts = 0  # strips marked by the virtual bumper (``contact_depth_m``)
        # the last scan as ``_front_gap_m`` reads it (``_without_crossed``), with the strips
        # and pose it was worked out for: it is asked two or three times per camera frame,
        # and the strips cost 0.3 ms a time
        self._gap_scan: tuple[VirtualScan, int, Pose2D, VirtualScan] | None = None

    # --- the session's entry point ------------------------------------------------------

    def run(self, ctx: SessionContext) -> None:
        """Clean until the floor is done or the session's time is up (runs again after a
        reconnection, from where it was)."""
        p = self.params
        robot = ctx.robot
        robot.telemetry(p.telemetry_period_s)
        robot.look("centre")
        robot.wait_pan_settled(1.0)
        if not self._looked_around:
            ctx.log("coverage", "looking around before the first plan")
            self._turn_in_place(ctx, math.tau)
            self._looked_around = True
        while not ctx.done():
            self._sense(ctx)
            if not self.nav.localized:
                self._recover(ctx)
                continue
            self._lost_since_s = None
            if self._follower is None or self._replan_due(ctx):
                if not self._make_plan(ctx):
                    robot.stop()
                    ctx.finish(
                        "the home is mapped: no frontier left"
                        if self.explore_only
                        else "the floor is clean: nothing reachable left to clean or explore"
                    )
                    return
                if self._follower is None:  # it backed off to find a way onto the plan
                    continue
            self._drive_step(ctx)
            ctx.wait(p.loop_s)

    # --- state (a resumed session) -----------------------------------------------------

    def to_state(self) -> CoverageState:
        """What the strategy carries (see :class:`CoverageState`)."""
        return CoverageState(
            self._phase, self._looked_around, list(self._done_xy),
            list(self._explore_targets), list(self._dead_frontiers),
            dataclasses.replace(self.stats, plan_ms=list(self.stats.plan_ms)),
            list(self._failed_crossings),
            [(x, y, 0.0 if math.isnan(t) else t) for x, y, t in self._retry_crossings],
        )  # fmt: skip

    def restore(self, state: CoverageState) -> None:
        """Carry ``state`` again; the next step plans afresh."""
        self._phase, self._looked_around = state.phase, state.looked_around
        self._done_xy = list(state.done_xy)
        self._explore_targets = list(state.explore_targets)
        self._dead_frontiers = list(state.dead_frontiers)
        self._failed_crossings = list(state.failed_crossings)
        # another clock now: the places wait afresh from the first plan (_crossing_plan)
        self._retry_crossings = [(x, y, math.nan) for x, y, _ in state.retry_crossings]
        self._crossing = None
        self.stats = dataclasses.replace(state.stats, plan_ms=list(state.stats.plan_ms))
        self.plan, self._follower, self._grid = None, None, None
        self._trust_plan, self._blocked_count, self._lost_since_s = False, 0, None

    # --- sensing ----------------------------------------------------------------------

    def _sense(self, ctx: SessionContext) -> VirtualScan | None:
        """Hand a new scan to navigation; returns it (None when the camera has no new
        frame). Counts the frames in a row with an obstacle in the way."""
        scan = ctx.scan()
        if scan is self._last_scan:
            return None
        self._last_scan = scan
        self._has_gyro = self._has_gyro or scan.view_yaw_rad is not None
        self.nav.on_scan(scan, ctx.clock.now())
        if self._contacts:
            self._clear_contacts_under_body()
        follower = self._follower
        in_way = follower is not None and self._front_gap_m() <= (
            follower.leg_remaining_m(self.nav.pose_now()) + self.params.follower.stop_margin_m
        )
        self._blocked_count = self._blocked_count + 1 if in_way else 0
        return scan

    def _front_gap_m(self) -> float:
        """[m] from the robot's front to the nearest obstacle the camera sees in the
        corridor ahead (as wide as the robot and ``CORRIDOR_MARGIN_M`` either side: less
        than the planner keeps from obstacles, so a lane planned past a table leg is not
        "blocked" by it)."""
        scan = self._last_scan
        if scan is None:
            return math.inf
        scan = self._without_crossed(scan)
        fp = self.profile.footprint
        ahead = scan.nearest_m(0.0, 0.5 * fp.width_m + CORRIDOR_MARGIN_M)
        if ahead >= scan.max_range_m:
            return math.inf
        return ahead + scan.origin_xy_m[0] - (fp.centre_offset_x_m + 0.5 * fp.length_m)

    def _without_crossed(self, scan: VirtualScan) -> VirtualScan:
        """``scan`` with the obstacles that lie on a strip the body has crossed moved to
        where their ray leaves the strip: the line the camera sees there (a change of floor
        material) is floor, the body drove over it. Worked out again only for a new scan,
        pose or strip."""
        pose = self.nav.pose_now()
        cached = self._gap_scan
        if cached is not None and cached[0] is scan and cached[1:3] == (self._strips, pose):
            return cached[3]
        moved = self._moved_off_strips(scan, pose)
        self._gap_scan = (scan, self._strips, pose, moved)
        return moved

    def _moved_off_strips(self, scan: VirtualScan, pose: Pose2D) -> VirtualScan:
        """See ``_without_crossed`` (``pose``: the robot's, map frame)."""
        grid = self.nav.map
        layer = grid.layers.get(CROSSED)
        if layer is None or not layer.any():
            return scan
        res = grid.resolution_m
        ends = (scan.ranges_m < scan.max_range_m) | ~scan.known
        if not ends.any():
            return scan
        steps = np.arange(0.0, 1.0, res)  # [m] along each ray from its end
        t = scan.ranges_m[:, None] + steps[None, :]
        ox, oy = scan.origin_xy_m
        cos, sin = np.cos(scan.bearings_rad)[:, None], np.sin(scan.bearings_rad)[:, None]
        points = np.stack([ox + t * cos, oy + t * sin], axis=-1).reshape(-1, 2)
        xy = transform_points(pose, points)
        rows, cols = grid.cells_of(xy[:, 0], xy[:, 1])
        inside = (rows >= 0) & (cols >= 0) & (rows < layer.shape[0]) & (cols < layer.shape[1])
        on = np.zeros(len(xy), dtype=np.bool_)
        on[inside] = layer[rows[inside], cols[inside]]
        on = on.reshape(t.shape)
        moved = ends & on[:, 0]
        if not moved.any():
            return scan
        out = np.where(on.all(axis=1), len(steps), np.argmax(~on, axis=1))
        ranges = np.where(moved, scan.ranges_m + out * res, scan.ranges_m)
        return dataclasses.replace(scan, ranges_m=ranges)

    # --- planning ---------------------------------------------------------------------

    def _planning_map(self) -> OccupancyPlan:
        """The robot's map for planning: the strips the body crossed are free, and so are
        the small holes in open floor (``CoverageParams.hole_max_cells``); what the body
        stalled against is occupied (``contact_depth_m``)."""
        plan = self.nav.map.to_plan()
        occupancy = fill_small_holes(plan.occupancy, self.params.hole_max_cells)
        layer = self.nav.map.layers.get(CROSSED)
        if layer is not None and layer.any():
            occupancy = occupancy.copy()
            occupancy[layer] = 0
        contact = self.nav.map.layers.get(CONTACT)
        if contact is not None and contact.any():
            occupancy = occupancy.copy() if occupancy is plan.occupancy else occupancy
            occupancy[contact] = 100
        if occupancy is plan.occupancy:
            return plan
        occupancy.setflags(write=False)
        return dataclasses.replace(plan, occupancy=occupancy)

    def _crossing_plan(
        self, ctx: SessionContext, grid: CoverageGrid, occupancy: OccupancyPlan, pose: Pose2D
    ) -> tuple[CoveragePlan, Crossing] | None:
        """The plan to a crossing (:mod:`floorbot.planning.crossing`) on the planning map
        ``occupancy`` (``grid`` is its coverage grid), facing it, and the crossing; or
        None."""
        if self.params.crossing is None:
            return None
        occupied = occupancy.occupancy >= OCCUPIED
        now = ctx.clock.now()
        self._retry_crossings = [(x, y, now if math.isnan(t) else t)
                                 for x, y, t in self._retry_crossings]  # fmt: skip
        waiting = [(x, y) for x, y, t in self._retry_crossings
                   if now - t < self.params.cross_retry_s]  # fmt: skip
        tried = self._failed_crossings + waiting
        crossing = find_crossing(grid, occupied, pose, tried, self.params.crossing, self.nav.swept)
        if crossing is None:
            return None
        at_uv = grid.frame.to_grid(np.array([pose.x_m, pose.y_m]))
        legs = transit_legs(grid, at_uv, [crossing.entry_cell, *crossing.path])
        x, y = crossing.middle_xy
        if self._announced is None or math.dist(self._announced, (x, y)) > 0.1:
            # (a plan made again on the way, every ``replan_every_s``, finds it again)
            left = f"nothing reachable left, but the map shows {crossing.beyond} cells of floor"
            if crossing.driven:
                ctx.log("coverage", f"{left} beyond obstacles at ({x:.2f}, {y:.2f}) where the "
                        "robot has driven before: driving that way again, slowly")  # fmt: skip
            else:
                ctx.log("coverage", f"{left} beyond a thin line at ({x:.2f}, {y:.2f}): "
                        "crossing it slowly (a floor marking, or an obstacle the camera "
                        "cannot tell)")  # fmt: skip
            self._announced = (x, y)
        plan = CoveragePlan(pose, legs, "explore", final_heading_rad=crossing.heading_rad)
        return plan, crossing

    def _cross(self, ctx: SessionContext, crossing: Crossing) -> None:
        """Drive across ``crossing``'s line at ``cross_duty``, the camera's obstacles
        ignored (they are what is in doubt), until the far end or a stall (see
        ``CoverageParams.crossing``)."""
        p = self.params
        nav, robot = self.nav, ctx.robot
        pose = nav.pose_now()
        start = np.array([pose.x_m, pose.y_m])
        end = np.array(crossing.end_xy)
        length = float(np.hypot(*(end - start)))
        if length < 1e-3:
            return
        follower = PathFollower(
            np.array([start, end]),
            nav.profile.motion,
            dataclasses.replace(p.follower, max_duty=p.cross_duty),
            np.array([False]),
        )
        motion = nav.profile.motion
        speed = straight_speed_m_s(motion, p.cross_duty)
        t_end = ctx.clock.now() + 3.0 * length / speed + 2.0
        self._moving_since = self._still_view_since = None
        crossed = stalled = False
        blind_since: float | None = None
        while not ctx.done() and ctx.clock.now() < t_end and nav.localized:
            scan = self._sense(ctx)
            if scan is not None and self._has_gyro:
                blind = scan.view_yaw_rad is None
                if not blind:
                    blind_since = None
                elif blind_since is None:
                    blind_since = ctx.clock.now()
            pose = nav.pose_now()
            command = follower.command(pose, math.inf)
            if command.state == "arrived":
                crossed = True
                break
            if self._stalled(ctx, pose, command.left_duty, command.right_duty):
                stalled = True
                break
            if blind_since is not None and ctx.clock.now() - blind_since >= p.cross_blind_s:
                ctx.log("stuck", f"the camera could follow nothing for {p.cross_blind_s:.0f} s "
                        "while crossing: something plain right in front of it")  # fmt: skip
                stalled = True
                break
            robot.drive(command.left_duty, command.right_duty)
            ctx.wait(p.loop_s)
        robot.stop()
        self._moving_since = self._still_view_since = None
        x, y = crossing.middle_xy
        what = "the way" if crossing.driven else "the line"
        if crossed:
            self.stats.crossings += 1
            past = end + (end - start) / length * (0.5 * self.profile.footprint.length_m)
            self._mark_crossed((float(start[0]), float(start[1])), (float(past[0]), float(past[1])))
            ctx.log("coverage", f"crossed {what} at ({x:.2f}, {y:.2f}): floor; the strip "
                    "driven is floor in the map from now on")  # fmt: skip
            if p.look_after_crossing:
                ctx.log("coverage", "looking around from the far side")
                self._turn_in_place(ctx, math.tau)
        elif stalled or ctx.clock.now() >= t_end:
            if stalled:
                self._mark_contact(ctx, nav.pose_now())
            self._crossing_failed(ctx, crossing)
            self._creep(ctx, -0.1)

    def _crossing_failed(self, ctx: SessionContext, crossing: Crossing) -> None:
        """A crossing stopped the body: its place waits ``cross_retry_s``, or, the second
        time there, is given up."""
        self.stats.crossings_failed += 1
        x, y = crossing.middle_xy
        what = "the way" if crossing.driven else "the line"
        radius = self.params.crossing.tried_radius_m if self.params.crossing else 0.0
        again = [r for r in self._retry_crossings if math.dist(r[:2], (x, y)) < radius]
        if again:  # the second time there: an obstacle for good
            self._failed_crossings.append(crossing.middle_xy)
            for r in again:
                self._retry_crossings.remove(r)
            ctx.log("coverage", f"{what} at ({x:.2f}, {y:.2f}) stopped the body again: an "
                    "obstacle; not trying there again")  # fmt: skip
        else:
            self._retry_crossings.append((x, y, ctx.clock.now()))
            ctx.log("coverage", f"{what} at ({x:.2f}, {y:.2f}) stopped the body: an obstacle, "
                    "or the robot was not where it believed; trying there once more in "
                    f"{self.params.cross_retry_s:.0f} s at the earliest")  # fmt: skip

    def _mark_crossed(self, start_xy: tuple[float, float], end_xy: tuple[float, float]) -> None:
        """The strip the body drove from ``start_xy`` to ``end_xy`` (map frame [m]), its width
        and ``cross_margin_m`` more either side, is floor from now on (the map's CROSSED
        layer: free for the planner, and no obstacle for ``_front_gap_m``)."""
        grid = self.nav.map
        half_m = 0.5 * self.profile.footprint.width_m + self.params.cross_margin_m
        res = grid.resolution_m
        strip = corridor_mask(grid.shape, grid.cells_of, start_xy, end_xy, half_m, res)
        layer = grid.layer(CROSSED)
        layer |= strip
        grid.version += 1
        self._strips += 1

    def _mark_contact(self, ctx: SessionContext, pose: Pose2D) -> None:
        """The virtual bumper (``CoverageParams.contact_depth_m``): the cells whose centres
        lie in the strip ahead of the front of the body at ``pose`` are occupied for the
        planner from now on."""
        depth = self.params.contact_depth_m
        if depth <= 0.0:
            return
        fp = self.profile.footprint
        front = fp.centre_offset_x_m + 0.5 * fp.length_m
        rows, cols = self._cells_in_box(pose, front, front + depth, 0.5 * fp.width_m)
        if not len(rows):
            return
        grid = self.nav.map
        grid.layer(CONTACT)[rows, cols] = True
        grid.version += 1
        self._contacts += 1
        at = transform_points(pose, np.array([[front + depth, 0.0]]))[0]
        ctx.log("coverage", f"stalled against something at ({at[0]:.2f}, {at[1]:.2f}) the "
                "camera did not see: an obstacle in the map from now on")  # fmt: skip

    def _clear_contacts_under_body(self) -> None:
        """The cells whose centres lie under the body's believed footprint are no contact
        (it stands there)."""
        grid = self.nav.map
        layer = grid.layers.get(CONTACT)
        if layer is None or not layer.any():
            return
        fp = self.profile.footprint
        back = fp.centre_offset_x_m - 0.5 * fp.length_m
        front = fp.centre_offset_x_m + 0.5 * fp.length_m
        rows, cols = self._cells_in_box(self.nav.pose_now(), back, front, 0.5 * fp.width_m)
        if len(rows) and layer[rows, cols].any():
            layer[rows, cols] = False
            grid.version += 1

    def _cells_in_box(
        self, pose: Pose2D, x0_m: float, x1_m: float, half_width_m: float
    ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """(rows, cols) of the robot's map cells whose centres lie in the box x0..x1 ahead
        of the axle and within ``half_width_m`` of the body's axis, at ``pose`` [m]."""
        grid = self.nav.map
        corners = transform_points(
            pose,
            np.array([[x0_m, -half_width_m], [x0_m, half_width_m], [x1_m, -half_width_m],
                      [x1_m, half_width_m]]),
        )  # fmt: skip
        r, c = grid.cells_of(corners[:, 0], corners[:, 1])
        r0, r1 = max(int(r.min()), 0), min(int(r.max()) + 1, grid.shape[0])
        c0, c1 = max(int(c.min()), 0), min(int(c.max()) + 1, grid.shape[1])
        if r1 <= r0 or c1 <= c0:
            empty = np.zeros(0, dtype=np.int64)
            return empty, empty
        rows, cols = (a.reshape(-1) for a in np.mgrid[r0:r1, c0:c1])
        x, y = grid.cell_centres(rows, cols)
        cos, sin = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        dx, dy = x - pose.x_m, y - pose.y_m
        along, across = cos * dx + sin * dy, -sin * dx + cos * dy
        inside = (along >= x0_m) & (along <= x1_m) & (np.abs(across) <= half_width_m)
        return rows[inside], cols[inside]

    def _replan_due(self, ctx: SessionContext) -> bool:
        """While exploring, the map grows as the robot drives: plan again now and then."""
        return self._phase == "explore" and (
            ctx.clock.now() - self._planned_at_s >= self.params.replan_every_s
            and self._last_state != "turn"
        )

    def _make_plan(self, ctx: SessionContext) -> bool:
        """Plan the next legs; False when nothing is left to clean or explore.

        Exploring (no map given), the robot first explores (frontier after frontier,
        cleaning what it drives over), then cleans what it has mapped with one whole
        coverage plan: lanes laid out over a known room come out long and straight, lanes
        laid out over the strip the camera has just seen follow its edge. A plan that
        finds no floor left to clean looks for frontiers once more (a door seen late)."""
        nav = self.nav
        pose = nav.pose_now()
        t0 = time.perf_counter()
        self._crossing = None
        occupancy = self._planning_map()
        grid = coverage_grid_from_plan(occupancy, self.body, zones=self.zones)
        self._grid = grid
        covered = self._covered_cells(grid)
        plan: CoveragePlan | None = None
        crossing: Crossing | None = None
        frontier_map = self._without_dead_frontiers(occupancy.occupancy)
        if self._phase == "explore":
            everything = np.ones(grid.shape, dtype=np.bool_)  # leave cleaning for later
            plan = next_target(grid, frontier_map, pose, everything, swept=nav.swept)
            while plan.purpose == "explore" and self._looked_from_before(ctx, plan):
                frontier_map = self._without_dead_frontiers(occupancy.occupancy)
                plan = next_target(grid, frontier_map, pose, everything, swept=nav.swept)
            if plan.purpose == "done":
                # no frontier reachable: floor mapped beyond a line comes first (the map,
                # and then the one whole cleaning plan, take in the rooms beyond)
                found = self._crossing_plan(ctx, grid, occupancy, pose)
                if found is not None:
                    plan, crossing = found
            if plan.purpose == "done":
                if self.explore_only:
                    ctx.log("coverage", f"explored: {self._known_m2():.1f} m² mapped")
                    return False
                ctx.log("coverage", f"explored: {self._known_m2():.1f} m² mapped; cleaning it")
                self._phase = "clean"
                plan = None
        if plan is None:
            plan = plan_coverage(
                grid, pose, covered=covered, swept=nav.swept, edge_pass=self.params.edge_pass
            )
            if plan.purpose == "done":
                # nothing left of what is mapped: one more look for frontiers
                plan = next_target(grid, frontier_map, pose, covered, swept=nav.swept)
                while plan.purpose == "explore" and self._looked_from_before(ctx, plan):
                    frontier_map = self._without_dead_frontiers(occupancy.occupancy)
                    plan = next_target(grid, frontier_map, pose, covered, swept=nav.swept)
        self.stats.plan_ms.append(1e3 * (time.perf_counter() - t0))
        self.stats.plans += 1
        self._planned_at_s = ctx.clock.now()
        if plan.purpose == "stuck" and BOXED_IN in plan.notes and self._escapes >= 2 * ESCAPE_MOVES:
            # every escape, twice, and still no way to the floor left: a crossing out of
            # here (a line, or a way the body drove in by: legs mapped behind it close
            # a pocket among chairs), before giving that floor up
            found = self._crossing_plan(ctx, grid, occupancy, pose)
            if found is not None:
                plan, crossing = found
                self._escapes = 0
        if plan.purpose == "stuck":
            # the robot stands where its map says it cannot turn safely (too close to
            # something, or the floor around it never seen: the camera sees the floor from
            # 20 cm ahead of the axle on), or where no path reaches the floor left
            # (BOXED_IN): move off it (``_escape``) and plan again
            if BOXED_IN in plan.notes and self._escapes >= 2 * ESCAPE_MOVES:
                # every escape, twice, no crossing, and still no way to it: out of reach
                given_up = self._give_up_left(grid, covered)
                ctx.log("coverage", f"{given_up} cells left to clean that no path reaches: "
                        "giving them up")  # fmt: skip
                self._escapes = 0
                self._follower = None
                return True
            self._escape(ctx)
            self._follower = None
            return True
        if ctx.clock.now() - self._stalled_at_s >= STALL_AGAIN_S:
            self._escapes = 0  # the next escape starts the cycle again (unless just stuck)
        if crossing is None and (plan.purpose == "done" or not plan.legs):
            found = self._crossing_plan(ctx, grid, occupancy, pose)
            if found is None:
                return False
            plan, crossing = found
        if crossing is not None and not plan.legs:  # it stands where the crossing starts
            turn = math.remainder(crossing.heading_rad - pose.theta_rad, math.tau)
            self._turn_in_place(ctx, turn)
            self._cross(ctx, crossing)
            self._follower = None
            return True
        self._crossing = crossing
        if self.params.straight_transits:
            plan = dataclasses.replace(plan, legs=straighten_transits(grid, plan.legs))
        if plan.purpose == "explore":
            self.stats.explore_plans += 1
        elif any(leg.kind == "edge" for leg in plan.legs):
            self.stats.edge_plans += 1
        self.plan = plan
        waypoints = plan.waypoints()
        reverse = np.array([leg.reverse for leg in plan.legs], dtype=np.bool_)
        self._follower = PathFollower(waypoints, nav.profile.motion, self.params.follower, reverse)
        return True

    def _looked_from_before(self, ctx: SessionContext, plan: CoveragePlan) -> bool:
        """True (and the frontier given up) when the robot already stood where ``plan``
        ends, facing the same way, and looked: a frontier that looking at did not resolve
        cannot be seen from there (under furniture, beyond the camera's reach). Only
        looks that happened count: a plan made again on the way (every
        ``replan_every_s``) naturally ends where the last one did."""
        end = tuple(plan.waypoints()[-1])
        heading = plan.final_heading_rad or 0.0
        for x, y, h in self._explore_targets:
            if math.dist(end, (x, y)) < 0.15 and abs(math.remainder(heading - h, math.tau)) < 0.5:
                ctx.log("coverage", f"frontier seen from ({x:.2f}, {y:.2f}) again: giving it up")
                self._dead_frontiers.append((x, y, h))
                self._explore_targets.remove((x, y, h))
                return True
        return False

    def _looked_from(self, plan: CoveragePlan) -> None:
        """Remember where an exploring plan ended, the robot looking (see above)."""
        end = plan.waypoints()[-1]
        heading = plan.final_heading_rad or 0.0
        self._explore_targets.append((float(end[0]), float(end[1]), heading))

    def _without_dead_frontiers(self, occupancy: NDArray[np.int8]) -> NDArray[np.int8]:
        """The occupancy for the frontier search. Unknown cells next to occupied ones count
        as occupied: the camera sees a wall's face, never its inside, so the free floor
        along a wall would otherwise touch "unknown" for ever. The unknown cells of
        given-up frontiers (a 1 m square ahead of where they were looked at from) count as
        occupied too."""
        out = occupancy.copy()
        unknown = out < 0
        near_wall = cv2.dilate((out >= 65).astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
        out[unknown & near_wall] = 100
        grid = self.nav.map
        for x, y, h in self._dead_frontiers:
            cx, cy = x + 0.6 * math.cos(h), y + 0.6 * math.sin(h)
            r, c = grid.cells_of(np.array([cx - 0.5, cx + 0.5]), np.array([cy - 0.5, cy + 0.5]))
            r0, r1 = max(int(r[0]), 0), min(int(r[1]) + 1, out.shape[0])
            c0, c1 = max(int(c[0]), 0), min(int(c[1]) + 1, out.shape[1])
            window = out[r0:r1, c0:c1]
            window[window < 0] = 100
        return out

    def _known_m2(self) -> float:
        grid = self.nav.map
        known = np.abs(grid.log_odds) >= -grid.params.free_log_odds
        return float(known.sum()) * grid.resolution_m**2

    def _covered_cells(self, grid: CoverageGrid) -> NDArray[np.bool_]:
        """The coverage cells ``[i, j]`` of ``grid`` whose plans the robot finished."""
        covered = np.zeros(grid.shape, dtype=np.bool_)
        if self._done_xy:
            uv = grid.frame.to_grid(np.array(self._done_xy))
            i, j = grid.cell_of_uv(uv)
            inside = (i >= 0) & (j >= 0) & (i < grid.shape[0]) & (j < grid.shape[1])
            covered[i[inside], j[inside]] = True
        return covered

    def _give_up_left(self, grid: CoverageGrid, covered: NDArray[np.bool_]) -> int:
        """Count every target cell of ``grid`` not clean yet as done (out of reach: see
        ``_make_plan``); returns how many."""
        left = grid.target & ~covered & ~cells_from_swept(grid, self.nav.swept)
        i, j = np.nonzero(left)
        self._mark_done(grid, i, j)
        return len(i)

    def _mark_done(self, grid: CoverageGrid, i: NDArray[np.intp], j: NDArray[np.intp]) -> None:
        """Remember coverage cells ``[i, j]`` of ``grid`` as done (``_done_xy``)."""
        if len(i):
            uv = grid.cell_centre_uv(i, j)
            self._done_xy.extend(map(tuple, grid.frame.to_map(uv).tolist()))

    def _finished_plan(self, *, left: bool = False) -> None:
        """Remember the cells of the plan just driven (see ``_done_xy``). ``left``: the plan
        was left on the way (an obstacle, a stall): only the legs driven and the one it
        was left on count (that one's floor is where the robot could not go); the rest
        is planned again. (A plan is the whole rest of the floor: leaving all of it at
        the first chair leg ended sessions with the floor "clean" at 40 %.)"""
        plan, grid = self.plan, self._grid
        if plan is None or grid is None or plan.purpose != "clean":
            return
        legs = plan.legs
        if left and self._follower is not None:
            legs = legs[: self._follower.segment + 1]
        cells = [cell for leg in legs for cell in leg.cells]
        if cells:
            ij = np.array(cells)
            self._mark_done(grid, ij[:, 0], ij[:, 1])

    # --- driving ----------------------------------------------------------------------

    def _drive_step(self, ctx: SessionContext) -> None:
        follower = self._follower
        assert follower is not None
        robot = ctx.robot
        pose = self.nav.pose_now()
        gap = self._front_gap_m()
        if self._trust_plan:
            # this plan was made around what the camera saw in the way, with the planner's
            # clearances: only a gap below the emergency margin stops it now
            gap = gap if gap <= self.params.emergency_gap_m else math.inf
        command = follower.command(pose, gap)
        waiting = self._blocked_count < self.params.blocked_frames
        if command.state == "blocked" and not self._trust_plan and waiting:
            robot.stop()  # wait for the next frames: a phantom does not stay
            return
        if command.state == "turn" and self._last_state == "drive":
            robot.stop()
            self._look_at_turn_side(ctx, follower, pose)
        self._last_state = command.state
        if command.state == "arrived":
            robot.stop()
            self._finished_plan()
            plan = self.plan
            if plan is not None and plan.final_heading_rad is not None:
                # an exploring move ends facing the part of the home not seen yet
                turn = math.remainder(plan.final_heading_rad - pose.theta_rad, math.tau)
                self._turn_in_place(ctx, turn)
            crossing, self._crossing = self._crossing, None
            if crossing is not None:
                self._cross(ctx, crossing)
            elif plan is not None and plan.purpose == "explore":
                self._looked_from(plan)
            self._follower = None
            self._trust_plan = False
            return
        if command.state == "blocked":
            robot.stop()
            self.stats.blocked_stops += 1
            self._blocked_count = 0
            if self._trust_plan:
                # even the plan made around it runs into it: leave those cells
                ctx.log("obstacle", f"{gap * 100:.0f} cm ahead of a plan made around it: "
                        "leaving that lane")  # fmt: skip
                self._finished_plan(left=True)
                self._back_off(ctx, 0.05)
                self._trust_plan = False
            else:
                ctx.log("obstacle", f"{gap * 100:.0f} cm ahead: stopped, planning around it")
                self.stats.replans_blocked += 1
                ctx.wait(0.3)  # a few more frames of it: the map takes it in
                self._sense(ctx)
                self._trust_plan = True
            self._follower = None
            return
        if self._stalled(ctx, pose, command.left_duty, command.right_duty):
            robot.stop()
            self.stats.stalls += 1
            if command.state == "drive":
                self._mark_contact(ctx, pose)
            self._finished_plan(left=True)
            now = ctx.clock.now()
            if now - self._stalled_at_s < STALL_AGAIN_S:
                # stuck again soon after: the last way off did not free it; the next of
                # the escapes (ahead, back, ±30°, 20 cm back, in turn)
                self._escape(ctx)
            else:
                # away from what it pushes against: back when it was driving forwards (or
                # turning), ahead when it was reversing
                reversing = command.left_duty + command.right_duty < 0.0
                self._creep(ctx, 0.1 if reversing else -0.1)
            self._stalled_at_s = now
            self._follower = None
            self._trust_plan = False
            return
        robot.drive(command.left_duty, command.right_duty)

    def _stalled(self, ctx: SessionContext, pose: Pose2D, left: float, right: float) -> bool:
        """The stall rule (``CoverageParams.stall_s``); logs when it fires."""
        p = self.params
        now = ctx.clock.now()
        if left == 0.0 and right == 0.0:
            self._moving_since = self._still_view_since = None
            return False
        if self._moving_since is None:
            self._moving_since = (now, pose)
        since, start = self._moving_since
        moved = math.hypot(pose.x_m - start.x_m, pose.y_m - start.y_m) >= p.stall_move_m
        turned = abs(math.remainder(pose.theta_rad - start.theta_rad, math.tau))
        if moved or turned >= p.stall_turn_rad:
            self._moving_since = (now, pose)
            pose_still = False
        else:
            pose_still = now - since >= p.stall_s
        change = None if self._last_scan is None else self._last_scan.view_change_levels
        if change is None or change >= p.stall_change_levels:
            self._still_view_since = None
        elif self._still_view_since is None:
            self._still_view_since = now
        still_since = self._still_view_since
        view_still = still_since is not None and now - still_since >= p.stall_s
        if not (pose_still or view_still):
            return False
        why = "the view" if view_still else "the believed pose"
        ctx.log("stuck", f"{why} did not change for {p.stall_s:.0f} s while driving: "
                "backing off, leaving that lane")  # fmt: skip
        self._moving_since = self._still_view_since = None
        return True

    def _look_at_turn_side(self, ctx: SessionContext, follower: PathFollower, pose: Pose2D) -> None:
        """Before turning at a lane's end, pan the camera to the side of the turn when the
        map does not know that floor yet (the camera sees only ahead)."""
        target = follower.path[min(follower.progress + 1, len(follower.path) - 1)]
        bearing = math.atan2(target[1] - pose.y_m, target[0] - pose.x_m)
        side: Literal["left", "right"] = (
            "left" if math.remainder(bearing - pose.theta_rad, math.tau) > 0 else "right"
        )
        direction = pose.theta_rad + (math.pi / 2 if side == "left" else -math.pi / 2)
        x = pose.x_m + 0.5 * math.cos(direction)
        y = pose.y_m + 0.5 * math.sin(direction)
        if self._unknown_share(x, y) < self.params.look_unknown_share:
            return
        self.stats.side_looks += 1
        robot = ctx.robot
        robot.look(side)
        robot.wait_pan_settled(1.0)
        for _ in range(4):  # a few frames at the side
            ctx.wait(0.07)
            self._sense(ctx)
        robot.look("centre")
        robot.wait_pan_settled(1.0)

    def _unknown_share(self, x_m: float, y_m: float, half_m: float = 0.3) -> float:
        """The share of a square of floor (centre [m], half side [m]) the map knows
        nothing of."""
        grid = self.nav.map
        rows, cols = grid.shape
        r, c = grid.cells_of(
            np.array([x_m - half_m, x_m + half_m]), np.array([y_m - half_m, y_m + half_m])
        )
        r0, r1 = max(int(r[0]), 0), min(int(r[1]) + 1, rows)
        c0, c1 = max(int(c[0]), 0), min(int(c[1]) + 1, cols)
        if r1 <= r0 or c1 <= c0:
            return 1.0
        window = grid.log_odds[r0:r1, c0:c1]
        return float((np.abs(window) < -grid.params.free_log_odds).mean())

    def _turn_in_place(self, ctx: SessionContext, angle_rad: float) -> None:
        """Turn by ``angle_rad`` (+ = left) slowly, sensing all the way."""
        if abs(angle_rad) < math.radians(3.0):
            return
        motion = self.nav.profile.motion
        duty = self.params.look_duty
        robot = ctx.robot
        start = self.nav.dead_reckoning.pose.theta_rad
        # dead reckoning's own angle: the turn must really happen even while lost
        spin = motion.spin_left_rad_s_at_full if angle_rad > 0 else motion.spin_right_rad_s_at_full
        effective = max(motion.effective_duty(duty), 0.05)
        limit_s = 3.0 * abs(angle_rad) / (spin * effective) + 2.0
        t_end = ctx.clock.now() + limit_s
        if angle_rad > 0:
            robot.drive(-duty, duty)
        else:
            robot.drive(duty, -duty)
        still_since: float | None = None
        while not ctx.done() and ctx.clock.now() < t_end:
            ctx.wait(self.params.loop_s)
            self._sense(ctx)
            turned = self.nav.dead_reckoning.pose.theta_rad - start
            if abs(turned) >= abs(angle_rad) - math.radians(2.0):
                break
            # a turn the camera does not see happen (a corner of the body pinned): stop
            # it, rather than let dead reckoning spin on alone
            scan = self._last_scan
            change = None if scan is None else scan.view_change_levels
            now = ctx.clock.now()
            if change is None or change >= self.params.stall_change_levels:
                still_since = None
            elif still_since is None:
                still_since = now
            elif now - still_since >= self.params.stall_s:
                self.stats.stalls += 1
                ctx.log("stuck", f"the view did not change for {self.params.stall_s:.0f} s "
                        "while turning: turn stopped")  # fmt: skip
                break
        robot.stop()

    def _escape(self, ctx: SessionContext) -> None:
        """One move off a place the planner cannot leave.

        First choice, from the map (:func:`mapped_escape`): the straight move of the body that
        touches nothing the robot's map holds and ends where the floor is most open, or,
        when no straight move is clear, the turn after which one is. Blind moves (the
        camera sees only ahead: backing off, it cannot see what it backs into) scraped
        chair legs and backed into a chair's back again and again in a pocket by a plant
        (20 of a 10-minute session's 35 collisions, all in escapes). Without a clear move
        in the map, the blind cycle: 10 cm ahead when the camera sees it clear (else
        back), then the other way, then turns of +30° and −60°, then 20 cm back. The blind
        cycle also when the last move from the map left the robot where it was (the body
        pinned: the map, and so its answer, had not changed; wedged among the coffee
        table's legs, a main job backed off "10 cm (clear in the map)" 1346 times in
        1400 s without moving)."""
        k = self._escapes % ESCAPE_MOVES
        self._escapes += 1
        ahead = self._front_gap_m() > 0.3
        pose = self.nav.pose_now()
        mapped = None if self._grid is None else mapped_escape(self._grid, pose, ahead)
        # the body moved when both the pose now and the last scan's estimate say so. The
        # pose now adds the wheels' turn since that scan (4-5° a frame when the escape
        # follows a turn in place): on it alone, wedged between a chair and a wall, a main
        # job (seed 2) crept "10 cm ahead (clear in the map)" every 3 s for the last 550 s
        # of its clean. The estimate, held still while the view says the body is pinned,
        # moves with a heading fix: on it alone, seed 3 repeated a mapped escape that the
        # pose now had not seen work, and ended at 24 % with 156 collisions (37 %, 54)
        settled = self._settled_pose()
        last = self._mapped_escape_from
        if mapped is not None and last is not None:
            moved = self._moved_since(last[0], pose) and self._moved_since(last[1], settled)
            if not moved:
                mapped = None  # (until the body has moved)
        if mapped is not None:
            self._mapped_escape_from = (pose, settled)
            kind, amount = mapped
            if kind == "turn":
                ctx.log("coverage", "no safe way onto the plan from here: turning "
                        f"{math.degrees(amount):+.0f}° (clear in the map)")  # fmt: skip
                self._turn_in_place(ctx, amount)
            else:
                way = (
                    f"{100 * amount:.0f} cm ahead"
                    if amount > 0
                    else f"backing off {-100 * amount:.0f} cm"
                )
                ctx.log(
                    "coverage", f"no safe way onto the plan from here: {way} (clear in the map)"
                )
                self._creep(ctx, amount)
            return
        if k in (0, 1):
            forward = ahead if k == 0 else not ahead
            ctx.log("coverage", "no safe way onto the plan from here: "
                    + ("10 cm ahead" if forward else "backing off 10 cm"))  # fmt: skip
            self._creep(ctx, 0.1 if forward else -0.1)
        elif k in (2, 3):
            angle = math.radians(30.0 if k == 2 else -60.0)
            turn = f"turning {math.degrees(angle):+.0f}°"
            ctx.log("coverage", f"no safe way onto the plan from here: {turn}")
            self._turn_in_place(ctx, angle)
        else:
            ctx.log("coverage", "no safe way onto the plan from here: backing off 20 cm")
            self._creep(ctx, -0.2)

    def _settled_pose(self) -> Pose2D:
        """The last scan's estimate (the pose now before the first scan)."""
        estimate = self.nav.last_estimate
        return self.nav.pose_now() if estimate is None else estimate.pose

    def _moved_since(self, before: Pose2D, now: Pose2D) -> bool:
        """The believed pose moved or turned since ``before`` (the stall rule's amounts)."""
        p = self.params
        turned = abs(math.remainder(now.theta_rad - before.theta_rad, math.tau))
        moved = math.hypot(now.x_m - before.x_m, now.y_m - before.y_m)
        return moved >= p.stall_move_m or turned >= p.stall_turn_rad

    def _back_off(self, ctx: SessionContext, distance_m: float) -> None:
        """Back straight off by about ``distance_m`` [m] (over floor just driven)."""
        self._creep(ctx, -distance_m)

    def _creep(self, ctx: SessionContext, distance_m: float) -> None:
        """Drive straight by about ``distance_m`` [m] (< 0: backwards), slowly, sensing."""
        robot = ctx.robot
        motion = self.nav.profile.motion
        duty = 0.5
        sign = 1.0 if distance_m > 0 else -1.0
        speed = straight_speed_m_s(motion, sign * duty)
        robot.drive(sign * duty, sign * duty)
        t_end = ctx.clock.now() + abs(distance_m) / speed + 0.2
        while not ctx.done() and ctx.clock.now() < t_end:
            ctx.wait(self.params.loop_s)
            self._sense(ctx)
        robot.stop()

    def _recover(self, ctx: SessionContext) -> None:
        """Lost: stop, turn slowly in place so the submap sees all around and the seed's
        relocalization can find the pose; give up after ``give_up_lost_s``."""
        now = ctx.clock.now()
        if self._lost_since_s is None:
            self._lost_since_s = now
            ctx.log("coverage", "not localized: stopped, looking around to relocalize")
        if now - self._lost_since_s > self.params.give_up_lost_s:
            ctx.robot.stop()
            ctx.finish(
                f"lost: not relocalized within {self.params.give_up_lost_s:.0f} s "
                "(the robot is stopped)",
                completed=False,
            )
            return
        self._follower = None
        self.stats.lost_turns += 1
        self._turn_in_place(ctx, math.pi / 2)


def straight_speed_m_s(motion: MotionConstants, duty: float) -> float:
    """[m/s] how fast a straight drive at ``duty`` (< 0: backwards) goes, taken as at least
    5 % of full speed (so a duty in the dead band still gives its drive a time limit)."""
    full = motion.forward_m_s_at_full if duty > 0 else motion.backward_m_s_at_full
    return full * max(motion.effective_duty(abs(duty)), 0.05)


def mapped_escape(
    grid: CoverageGrid, pose: Pose2D, ahead_clear: bool
) -> tuple[Literal["creep", "turn"], float] | None:
    """The escape move off ``pose`` (map frame) that the map ``grid`` says is clear
    (:meth:`CoverageStrategy._escape`): ("creep", distance [m], < 0 backwards) when a
    straight move of :data:`ESCAPE_CREEPS_M` touches nothing (:data:`ESCAPE_MARGIN_M`
    kept) and ends with no less clearance than the pose has, the most of them; else ("turn",
    angle [rad]) of :data:`ESCAPE_TURNS_RAD`, clear, after which such a backward move is;
    else None. Forward moves only along the heading and when the camera sees
    ``ahead_clear`` (it sees only ahead)."""
    frame = grid.frame
    checker = FootprintChecker(grid.blocked, frame, grid.body, ESCAPE_MARGIN_M, grid.clearance_m)
    at = frame.to_grid(np.array([pose.x_m, pose.y_m]))
    theta = frame.heading_to_grid(pose.theta_rad)

    def open_at(uv: NDArray[np.float64]) -> float:
        return float(grid.clearance_at(uv))

    def best_creep(heading: float, forward_ok: bool) -> tuple[float, float] | None:
        best: tuple[float, float] | None = None
        for distance in ESCAPE_CREEPS_M:
            if distance > 0 and not forward_ok:
                continue
            end = at + distance * np.array([math.cos(heading), math.sin(heading)])
            if not checker.drive_clear(at, end, reverse=distance < 0):
                continue
            score = open_at(end)
            if best is None or score > best[1]:
                best = (distance, score)
        return best

    here = open_at(at)
    straight = best_creep(theta, ahead_clear)
    if straight is not None and straight[1] >= here:
        return ("creep", straight[0])
    for angle in ESCAPE_TURNS_RAD:
        if not checker.turn_clear(at, theta, theta + angle):
            continue
        after = best_creep(theta + angle, False)
        if after is not None and after[1] >= here:
            return ("turn", angle)
    return None
