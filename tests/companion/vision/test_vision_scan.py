"""The virtual scan on floor masks rendered exactly from the camera model.

Pixel quantisation: a pixel is floor when its centre is below the obstacle's foot line, so
the first non-floor pixel of a column has its centre at or beyond the foot, and the pixel
below it short of the foot. The scan reports the boundary between them (the floor point
halfway, in range, between their centres), so the reported foot is off the true one by at
most half the floor distance between those two pixels: the row footprint. On the centre column, at
ground distance d from the camera (height h, depression β = atan(h/d), α = γ − β from the
optical axis), it is (h² + d²)/h [m/rad] × cos²α / (f·D'(tan α)) [rad/px], D'(r) the slope
of the radial distortion r·(1 + k1·r² + k2·r⁴): 3.6 cm at robot x = 1 m (d = 0.88 m) for a
320×240 image of the default camera, 1.8 cm at 640×480, growing as d². The bounds below
are that footprint, computed per column from the profile, plus 1 mm for
CameraProfile.undistort (cv2.undistortPoints' default 5 iterations leave up to 0.1 px
off-centre; at these distances and 320 px under 1 mm; see the calibration tests).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile, Mount
from floorbot.vision import FloorMask
from floorbot.vision.scan import ObstacleRules, virtual_scan

from .floor_scenes import (
    box_outline,
    foot_xy,
    lowest_rows,
    render_mask,
    row_footprint_m,
    segment_points,
)

SHAPE = (240, 320)  # (H, W) [px]
CAMERA = CameraProfile().scaled(SHAPE[1], SHAPE[0])
UNDISTORT_SLACK_M = 0.001  # [m] see the module docstring
WALL_X_M = 1.0  # [m] robot frame


def wall(x_m: float) -> list[np.ndarray]:
    """The foot of a wall across the robot's path at robot x = x_m, 10 m wide."""
    return [segment_points((x_m, -5.0), (x_m, 5.0))]


def centre_footprint_m(d_m: float, camera: CameraProfile = CAMERA) -> float:
    """[m] the row footprint on the centre column at ground distance d_m from the camera
    (module docstring)."""
    h, gamma, f = camera.mount.height_m, camera.mount.tilt_rad, camera.intrinsics.fy
    k1, k2 = camera.intrinsics.dist[:2]
    alpha = gamma - math.atan2(h, d_m)
    r = math.tan(alpha)
    slope = 1.0 + 3.0 * k1 * r**2 + 5.0 * k2 * r**4
    return (h**2 + d_m**2) / h * math.cos(alpha) ** 2 / (f * slope)


def scan_columns(width: int) -> np.ndarray:
    """The image column of each ray of a scan with column_step_px = 1."""
    return np.arange(width - 1, -1, -1, dtype=np.float64)


def test_wall_ahead_gives_its_distance_within_the_pixel_footprint() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(WALL_X_M))
    s = virtual_scan(mask, CAMERA, 0.0, column_step_px=1)
    assert s.known.all()
    assert s.origin_xy_m == pytest.approx((0.12, 0.0))  # pan axis 0.10 + 0.02 ahead
    feet = foot_xy(s.origin_xy_m, s.ranges_m, s.bearings_rad)
    # per column: the first non-floor row is floor(row of the wall's foot)
    cols = scan_columns(SHAPE[1])
    hit_rows = np.floor(lowest_rows(CAMERA, 0.0, wall(WALL_X_M), SHAPE[1]))[::-1]
    footprint = row_footprint_m(CAMERA, 0.0, cols, hit_rows)
    excess = feet[:, 0] - WALL_X_M
    assert (np.abs(excess) <= 0.5 * footprint + UNDISTORT_SLACK_M).all()
    # the centre ray: 1.0 m minus the camera's x, within the footprint there (3.6 cm)
    centre = np.argmin(np.abs(s.bearings_rad))
    assert footprint[centre] == pytest.approx(centre_footprint_m(WALL_X_M - 0.12), rel=0.1)
    assert footprint[centre] < 0.04
    assert s.ranges_m[centre] - (WALL_X_M - 0.12) == pytest.approx(0.0, abs=footprint[centre])


def test_the_bound_grows_with_distance_as_the_footprint_says() -> None:
    for x_m, bound_m in ((0.5, 0.0073), (1.0, 0.035), (2.0, 0.156)):
        assert centre_footprint_m(x_m - 0.12) == pytest.approx(bound_m, rel=0.1)
        s = virtual_scan(render_mask(CAMERA, SHAPE, obstacles=wall(x_m)), CAMERA, 0.0)
        centre = np.argmin(np.abs(s.bearings_rad))
        error = s.ranges_m[centre] * math.cos(s.bearings_rad[centre]) - (x_m - 0.12)
        assert abs(error) <= 0.55 * centre_footprint_m(x_m - 0.12) + UNDISTORT_SLACK_M


def test_default_column_step_gives_one_ray_per_4_columns_in_bearing_order() -> None:
    s = virtual_scan(render_mask(CAMERA, SHAPE, obstacles=wall(1.0)), CAMERA, 0.0)
    assert len(s.bearings_rad) == 80
    assert (np.diff(s.bearings_rad) > 0).all()
    assert s.max_range_m == 2.5


def test_a_box_is_seen_at_its_bearing_and_distance() -> None:
    centre, size = (0.9, 0.35), 0.2
    mask = render_mask(CAMERA, SHAPE, obstacles=box_outline(centre, size))
    s = virtual_scan(mask, CAMERA, 0.0)
    ox, oy = s.origin_xy_m
    hits = s.ranges_m < s.max_range_m
    assert s.known.all()
    assert (s.ranges_m[~hits] == 2.5).all()
    # every hit is on the box's near faces (x = 0.8 or y = 0.25), within a footprint
    feet = foot_xy(s.origin_xy_m, s.ranges_m[hits], s.bearings_rad[hits])
    to_front = np.abs(feet[:, 0] - (centre[0] - size / 2))
    to_side = np.abs(feet[:, 1] - (centre[1] - size / 2))
    on_box = (np.minimum(to_front, to_side) < 0.05) & (np.abs(feet[:, 1] - centre[1]) <= 0.11)
    assert on_box.all()
    # the hits span the box's bearings from the camera
    corners = np.array([[0.8, 0.25], [0.8, 0.45], [1.0, 0.25], [1.0, 0.45]])
    extent = np.arctan2(corners[:, 1] - oy, corners[:, 0] - ox)
    spacing = math.radians(1.5)  # about one ray
    assert s.bearings_rad[hits].min() <= extent.min() + spacing
    assert s.bearings_rad[hits].max() >= extent.max() - spacing
    assert s.bearings_rad[hits].min() >= extent.min() - spacing
    assert s.bearings_rad[hits].max() <= extent.max() + spacing
    # the nearest point of the box, its front-left corner at bearing atan2(0.25, 0.68)
    assert s.ranges_m.min() == pytest.approx(math.hypot(0.8 - ox, 0.25 - oy), abs=0.03)


def test_a_leg_narrower_than_the_column_step_is_not_lost() -> None:
    leg = box_outline((1.5, 0.0), 0.02)  # 2 cm at 1.5 m: ~2 px wide
    s = virtual_scan(render_mask(CAMERA, SHAPE, obstacles=leg), CAMERA, 0.0, column_step_px=16)
    assert s.ranges_m.min() == pytest.approx(1.49 - 0.12, abs=0.1)


def test_pan_shifts_the_bearings_and_moves_the_origin() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(1.0))
    ahead = virtual_scan(mask, CAMERA, 0.0)
    pan = math.radians(55.0)  # servo at 170°, seed 002's lookLeft
    left = virtual_scan(mask, CAMERA, pan)
    # the same image seen with the camera turned about the pan axis: same ranges
    np.testing.assert_allclose(left.ranges_m, ahead.ranges_m, atol=1e-9)
    np.testing.assert_allclose(left.bearings_rad, ahead.bearings_rad + pan, atol=1e-9)
    _, centre = CAMERA.pose_in_robot(pan)
    assert left.origin_xy_m == pytest.approx((centre[0], centre[1]))
    assert left.origin_xy_m == pytest.approx((0.10 + 0.02 * math.cos(pan), 0.02 * math.sin(pan)))


def test_a_panned_camera_sees_a_wall_at_its_place_in_the_robot_frame() -> None:
    pan = math.radians(30.0)
    mask = render_mask(CAMERA, SHAPE, pan, obstacles=wall(1.0))
    s = virtual_scan(mask, CAMERA, pan)
    hits = s.ranges_m < 2.5
    feet = foot_xy(s.origin_xy_m, s.ranges_m[hits], s.bearings_rad[hits])
    assert hits.sum() > 40
    assert (feet[:, 0] >= 1.0 - 0.05).all()  # the wall is seen obliquely: larger footprints
    assert (feet[:, 0] <= 1.0 + 0.05).all()
    # the scan covers the pan direction's side: far more bearings left than right
    assert s.bearings_rad.max() > math.radians(75.0)
    assert s.bearings_rad.min() > math.radians(-25.0)


def test_unknown_beyond_a_line_gives_where_knowledge_ends() -> None:
    mask = render_mask(CAMERA, SHAPE, unknown_from=wall(0.6))
    s = virtual_scan(mask, CAMERA, 0.0, column_step_px=1)
    assert not s.known.any()
    feet = foot_xy(s.origin_xy_m, s.ranges_m, s.bearings_rad)
    # the last floor pixel: short of 0.6 m by less than one footprint
    rows = np.floor(lowest_rows(CAMERA, 0.0, wall(0.6), SHAPE[1]))[::-1] + 1.0
    footprint = row_footprint_m(CAMERA, 0.0, scan_columns(SHAPE[1]), rows - 1.0)
    shortfall = 0.6 - feet[:, 0]
    assert (shortfall >= -UNDISTORT_SLACK_M).all()
    assert (shortfall <= footprint + UNDISTORT_SLACK_M).all()


def test_an_obstacle_nearer_than_the_unknown_is_known() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(0.5), unknown_from=wall(0.8))
    s = virtual_scan(mask, CAMERA, 0.0)
    assert s.known.all()
    assert (np.abs(foot_xy(s.origin_xy_m, s.ranges_m, s.bearings_rad)[:, 0] - 0.5) < 0.02).all()


def test_unknown_nearer_than_an_obstacle_wins() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(0.8), unknown_from=wall(0.5))
    s = virtual_scan(mask, CAMERA, 0.0)
    assert not s.known.any()
    assert (foot_xy(s.origin_xy_m, s.ranges_m, s.bearings_rad)[:, 0] < 0.5).all()


def test_a_ray_reports_the_unknown_column_of_its_bin_on_a_tie() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    unknown = np.zeros(SHAPE, dtype=np.bool_)
    floor[-1, 0] = False  # column 0: an obstacle at the bottom row
    floor[-1, 1], unknown[-1, 1] = False, True  # column 1: unknown at the bottom row
    s = virtual_scan(FloorMask(floor, unknown, "ok"), CAMERA, 0.0, column_step_px=4)
    # unknown at the bottom row: knowledge ends at that row's floor point, as an obstacle's
    corner = CAMERA.pixels_to_floor([[1.0, SHAPE[0] - 1.0]])[0] - np.array(s.origin_xy_m)
    assert s.ranges_m[-1] == pytest.approx(float(np.hypot(*corner)), abs=1e-6)
    assert not s.known[-1]
    assert s.known[:-1].all()


def test_all_floor_is_clear_to_the_maximum_range() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    s = virtual_scan(FloorMask(floor, ~floor, "ok"), CAMERA, 0.0, max_range_m=2.5)
    assert (s.ranges_m == 2.5).all()
    assert s.known.all()


@pytest.mark.parametrize(
    "mask",
    [
        FloorMask.all_unknown(SHAPE, "underexposed"),
        FloorMask(np.zeros(SHAPE, np.bool_), np.ones(SHAPE, np.bool_), "ok"),
    ],
    ids=["status-unknown", "every-pixel-unknown"],
)
def test_an_all_unknown_mask_gives_nothing_known(mask: FloorMask) -> None:
    s = virtual_scan(mask, CAMERA, 0.0)
    assert len(s.ranges_m) == 80
    assert not s.known.any()
    if mask.status == "unknown":  # nothing seen at all
        assert (s.ranges_m == 0.0).all()
    else:  # knowledge ends at the bottom row's floor point, 7-15 cm ahead
        assert (s.ranges_m < 0.16).all()
    assert np.isfinite(s.bearings_rad).all()
    assert s.nearest_m(0.0, 0.1) < 0.15  # a strategy reads it as "stop"


def test_bottom_rows_that_are_not_floor_give_the_bottom_rows_floor_point() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    floor[-5:, :] = False  # the robot's bumper, or an obstacle right in front
    s = virtual_scan(FloorMask(floor, ~np.ones(SHAPE, np.bool_), "ok"), CAMERA, 0.0,
                     column_step_px=1)  # fmt: skip
    cols = scan_columns(SHAPE[1])
    bottom = CAMERA.pixels_to_floor(np.column_stack([cols, np.full_like(cols, 239.0)]))
    expected = np.hypot(bottom[:, 0] - 0.12, bottom[:, 1])
    np.testing.assert_allclose(s.ranges_m, expected, atol=1e-12)
    assert s.known.all()
    assert 0.05 < s.ranges_m.min() < 0.07  # the default camera sees 6 cm ahead at the bottom


def test_a_band_of_3_rows_is_not_an_obstacle_but_4_rows_are() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    no_unknown = np.zeros(SHAPE, dtype=np.bool_)
    floor[190:193, 100:140] = False  # 3 rows, 40 px (~5 cm) wide, 12 cm ahead
    clear = virtual_scan(FloorMask(floor, no_unknown, "ok"), CAMERA, 0.0, column_step_px=1)
    assert (clear.ranges_m == 2.5).all()
    floor[190:194, 100:140] = False  # 4 rows: the default minimum at 240 rows
    blocked = virtual_scan(FloorMask(floor, no_unknown, "ok"), CAMERA, 0.0, column_step_px=1)
    cols = scan_columns(SHAPE[1])
    inside = (cols >= 100) & (cols < 140)
    # the foot: the boundary below the band's lowest row (193), between it and row 194
    feet = CAMERA.pixels_to_floor(np.column_stack([cols[inside], np.full(inside.sum(), 193.5)]))
    ox, oy = blocked.origin_xy_m
    expected = np.hypot(feet[:, 0] - ox, feet[:, 1] - oy)
    np.testing.assert_allclose(blocked.ranges_m[inside], expected, atol=1e-4)
    assert (blocked.ranges_m[~inside] == 2.5).all()


def test_a_streak_a_few_millimetres_wide_is_not_an_obstacle_but_a_leg_is() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    no_unknown = np.zeros(SHAPE, dtype=np.bool_)
    floor[150:240, 158:161] = False  # a seam seen up close: 3 px, a few mm at 10-30 cm
    s = virtual_scan(FloorMask(floor, no_unknown, "ok"), CAMERA, 0.0)
    assert (s.ranges_m == 2.5).all()
    # any width counts with the rule off
    any_width = ObstacleRules(min_width_m=0.0)
    s = virtual_scan(FloorMask(floor, no_unknown, "ok"), CAMERA, 0.0, rules=any_width)
    assert s.ranges_m.min() < 0.1
    # a 2 cm leg at 30 cm ahead (~9 px) stays an obstacle
    leg = box_outline((0.42, 0.0), 0.02)
    s = virtual_scan(render_mask(CAMERA, SHAPE, obstacles=leg), CAMERA, 0.0)
    assert s.ranges_m.min() == pytest.approx(0.41 - 0.12, abs=0.03)


def test_one_unknown_pixel_ends_the_known_floor() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    unknown = np.zeros(SHAPE, dtype=np.bool_)
    floor[190, 118], unknown[190, 118] = False, True
    s = virtual_scan(FloorMask(floor, unknown, "ok"), CAMERA, 0.0, column_step_px=1)
    col = scan_columns(SHAPE[1]) == 118
    assert not s.known[col][0]
    assert s.ranges_m[col][0] < 0.2
    assert s.known[~col].all()


def test_an_obstacle_reaching_the_top_of_the_image_counts_whatever_its_length() -> None:
    steep = CameraProfile(mount=Mount(tilt_rad=math.radians(80.0))).scaled(320, 240)
    floor = np.ones(SHAPE, dtype=np.bool_)
    floor[:2, :] = False  # two rows at the top, within the steep camera's reach
    s = virtual_scan(FloorMask(floor, ~np.ones(SHAPE, np.bool_), "ok"), steep, 0.0)
    assert s.known.all()
    assert (s.ranges_m < 2.5).all()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"min_rows": 0}, "min_rows"), ({"min_rows": -1}, "min_rows"),
     ({"min_width_m": -0.01}, "min_width_m")],
)  # fmt: skip
def test_obstacle_rules_below_one_row_or_a_negative_width_are_refused(
    kwargs: dict[str, float], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        ObstacleRules(**kwargs)  # type: ignore[arg-type]


def test_a_camera_that_cannot_see_the_maximum_range_is_known_free_only_so_far() -> None:
    steep = CameraProfile(mount=Mount(tilt_rad=math.radians(80.0))).scaled(320, 240)
    floor = np.ones(SHAPE, dtype=np.bool_)
    s = virtual_scan(FloorMask(floor, ~floor, "ok"), steep, 0.0)
    assert not s.known.any()
    assert (s.ranges_m > 0.05).all()
    assert (s.ranges_m < 0.5).all()


def test_a_camera_looking_up_sees_no_floor_and_knows_nothing() -> None:
    up = CameraProfile(mount=Mount(tilt_rad=math.radians(-60.0))).scaled(320, 240)
    floor = np.ones(SHAPE, dtype=np.bool_)
    s = virtual_scan(FloorMask(floor, ~floor, "ok"), up, 0.0)
    assert not s.known.any()
    assert (s.ranges_m == 0.0).all()


def test_the_profile_is_scaled_to_the_mask() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(1.0))
    full = CameraProfile()  # 640×480
    a = virtual_scan(mask, full, 0.0)
    b = virtual_scan(mask, CAMERA, 0.0)
    np.testing.assert_allclose(a.ranges_m, b.ranges_m, atol=1e-9)
    np.testing.assert_allclose(a.bearings_rad, b.bearings_rad, atol=1e-9)


def test_more_obstacle_never_increases_a_range() -> None:
    rng = np.random.default_rng(7)
    base = render_mask(CAMERA, SHAPE, obstacles=wall(1.5), unknown_from=wall(2.0))
    for _ in range(20):
        extra = rng.random(SHAPE) < 0.002
        more_obstacle = FloorMask(base.floor & ~extra, base.unknown.copy(), "ok")
        more_unknown = FloorMask(base.floor & ~extra, base.unknown | (extra & base.floor), "ok")
        r0 = virtual_scan(base, CAMERA, 0.0, column_step_px=1).ranges_m
        for changed in (more_obstacle, more_unknown):
            r1 = virtual_scan(changed, CAMERA, 0.0, column_step_px=1).ranges_m
            assert (r1 <= r0).all()


def test_ranges_stay_within_zero_and_the_maximum_on_random_masks() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        labels = rng.integers(0, 3, SHAPE)
        floor, unknown = labels == 0, labels == 1
        s = virtual_scan(FloorMask(floor, unknown, "ok"), CAMERA, rng.uniform(-1, 1))
        assert ((s.ranges_m >= 0) & (s.ranges_m <= 2.5)).all()
        assert np.isfinite(s.bearings_rad).all()


def test_the_mask_is_not_modified() -> None:
    mask = render_mask(CAMERA, SHAPE, obstacles=wall(1.0), unknown_from=wall(2.0))
    floor, unknown = mask.floor.copy(), mask.unknown.copy()
    virtual_scan(mask, CAMERA, 0.3)
    assert (mask.floor == floor).all()
    assert (mask.unknown == unknown).all()


@pytest.mark.parametrize(
    "kwargs",
    [{"column_step_px": 0}, {"max_range_m": 0.0}],
)
def test_bad_arguments_are_refused(kwargs: dict[str, float]) -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    with pytest.raises(ValueError):
        virtual_scan(FloorMask(floor, ~floor, "ok"), CAMERA, 0.0, **kwargs)  # type: ignore[arg-type]
