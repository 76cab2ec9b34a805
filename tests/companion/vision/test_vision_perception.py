"""CameraPerception on scripted frames: good frames, bad frames, a camera that stops."""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence

import numpy as np
import pytest

from floorbot.calibration.camera import CameraProfile
from floorbot.errors import HardwareFaultError
from floorbot.perception import Perception
from floorbot.vision import FloorMask, ParamsError
from floorbot.vision.camera_perception import CameraPerception, CameraPerceptionParams
from floorbot.vision.camera_source import ScriptedFrames
from floorbot.vision.scan import virtual_scan

from .floor_scenes import foot_xy, paint_frame, render_mask, segment_points

SHAPE = (240, 320)
PROFILE = CameraProfile()  # 640×480: the perception scales it to the frames
CAMERA = PROFILE.scaled(320, 240)


def wall_mask(x_m: float = 1.0, pan_rad: float = 0.0) -> FloorMask:
    """The 320×240 floor mask of a wall whose foot is at robot x = x_m."""
    return render_mask(CAMERA, SHAPE, pan_rad, obstacles=[segment_points((x_m, -5), (x_m, 5))])


def wall_frame(rng: np.random.Generator, x_m: float = 1.0, pan_rad: float = 0.0) -> np.ndarray:
    """A 320×240 frame of a plain floor and a brown wall whose foot is at robot x = x_m."""
    return paint_frame(wall_mask(x_m, pan_rad), rng)


def black_frame() -> np.ndarray:
    return np.zeros((*SHAPE, 3), dtype=np.uint8)


def fake_timer(step_s: float = 0.001) -> Iterator[float]:
    t = 0.0
    while True:
        yield t
        t += step_s


def perception(
    script: Sequence[np.ndarray | None],
    pan_rad: float = 0.0,
    max_failures: int = 3,
    **params: object,
) -> CameraPerception:
    ticks = fake_timer()
    return CameraPerception(
        ScriptedFrames(script, max_failures=max_failures),
        PROFILE,
        lambda: pan_rad,
        CameraPerceptionParams(**params),  # type: ignore[arg-type]
        timer=lambda: next(ticks),
    )


def assert_all_unknown(scan_known: np.ndarray, scan_ranges: np.ndarray) -> None:
    assert not scan_known.any()
    assert (scan_ranges == 0.0).all()


def test_it_is_a_perception_named_camera(rng: np.random.Generator) -> None:
    p: Perception = perception([wall_frame(rng)])
    assert p.name == "camera"


@pytest.mark.parametrize("segmenter", ["moments", "edges"])
def test_a_wall_ahead_is_seen_at_its_distance(rng: np.random.Generator, segmenter: str) -> None:
    p = perception([wall_frame(rng)], segmenter=segmenter)
    s = p.scan()
    assert s.known.all()
    feet_x = foot_xy(s.origin_xy_m, s.ranges_m, s.bearings_rad)[:, 0]
    # never farther than the scan of the painted mask itself (the boundary between its
    # pixels) by more than half a row footprint (the feet are refined to a fraction of a
    # row: 3.5 cm at 1 m in the middle of a 320×240 frame, ~4.3 cm at its sides); the edge
    # segmenter may call the floor next to the wall obstacle, up to ~8 cm nearer
    exact = virtual_scan(wall_mask(), PROFILE, 0.0)
    exact_x = foot_xy(exact.origin_xy_m, exact.ranges_m, exact.bearings_rad)[:, 0]
    assert (feet_x >= 0.9).all()
    assert (feet_x <= exact_x + 0.022).all()
    assert np.median(feet_x) == pytest.approx(1.0, abs=0.06)
    assert p.last_mask is not None
    assert p.last_mask.status == "ok"
    assert p.last_mask.floor.shape == SHAPE
    assert p.bad_frames == 0


def test_step_timings_are_kept(rng: np.random.Generator) -> None:
    p = perception([wall_frame(rng)])
    assert p.last_timing is None
    p.scan()
    t = p.last_timing
    assert t is not None
    # the fake timer advances 1 ms per call: grab, segment, the temporal checks (none
    # here: no pose source) and scan each took 1 "ms"
    assert (t.grab_ms, t.segment_ms, t.parallax_ms, t.scan_ms) == pytest.approx(
        (1.0, 1.0, 1.0, 1.0)
    )
    assert t.total_ms == pytest.approx(3.0)


def test_the_pan_is_asked_for_each_scan(rng: np.random.Generator) -> None:
    pan = math.radians(55.0)
    calls: list[int] = []

    def pan_now() -> float:
        calls.append(1)
        return pan

    p = CameraPerception(ScriptedFrames([wall_frame(rng, pan_rad=pan)] * 2), PROFILE, pan_now)
    s = p.scan()
    p.scan()
    assert len(calls) == 2
    assert s.bearings_rad.min() > pan - math.radians(55.0)
    assert s.bearings_rad.max() > pan + math.radians(45.0)
    _, centre = PROFILE.pose_in_robot(pan)
    assert s.origin_xy_m == pytest.approx((centre[0], centre[1]))


@pytest.mark.parametrize(
    "bad",
    [
        black_frame(),
        np.full((*SHAPE, 3), 255, dtype=np.uint8),
        np.zeros(SHAPE, dtype=np.uint8),  # grey, H×W
        np.zeros((*SHAPE, 3), dtype=np.float32),
        np.zeros((0, 0, 3), dtype=np.uint8),
    ],
    ids=["black", "white", "grey-2d", "float32", "empty"],
)
def test_a_single_bad_frame_gives_an_all_unknown_scan(
    rng: np.random.Generator, bad: np.ndarray
) -> None:
    p = perception([bad, wall_frame(rng)])
    s = p.scan()
    assert_all_unknown(s.known, s.ranges_m)
    assert s.nearest_m(0.0, 0.1) == 0.0  # the strategy stops
    assert p.bad_frames == 1
    assert p.last_mask is not None
    assert p.last_mask.status == "unknown"
    assert p.last_mask.reason
    # a good frame ends the streak
    assert p.scan().known.all()
    assert p.bad_frames == 0


def test_a_malformed_frame_says_why_and_keeps_the_expected_size() -> None:
    p = perception([np.zeros((10, 10, 4), dtype=np.uint8)])
    s = p.scan()
    assert p.last_mask is not None
    assert "unusable frame" in p.last_mask.reason
    assert "H×W×3 uint8" in p.last_mask.reason
    assert p.last_mask.floor.shape == (480, 640)  # the profile's size before any good frame
    assert len(s.ranges_m) == 160


def test_n_bad_frames_in_a_row_are_a_hardware_fault(rng: np.random.Generator) -> None:
    p = perception([black_frame()] * 2 + [wall_frame(rng)] + [black_frame()] * 3,
                   max_bad_frames=3)  # fmt: skip
    for _ in range(3):  # 2 bad, then a good one resets the count
        p.scan()
    p.scan()
    p.scan()
    with pytest.raises(HardwareFaultError, match=r"camera: 3 unusable frames in a row"):
        p.scan()


def test_a_camera_that_stops_delivering_is_a_hardware_fault(rng: np.random.Generator) -> None:
    p = perception([wall_frame(rng), None, wall_frame(rng), None, None, None], max_failures=3)
    p.scan()
    p.scan()  # one failed read is retried inside the grab
    with pytest.raises(HardwareFaultError, match="camera 0 stopped delivering frames"):
        p.scan()


def test_close_releases_the_camera(rng: np.random.Generator) -> None:
    source = ScriptedFrames([wall_frame(rng)])
    p = CameraPerception(source, PROFILE, lambda: 0.0)
    p.close()
    assert source.closed


@pytest.mark.parametrize(
    "params", [{"segmenter": "hough"}, {"max_bad_frames": 0}], ids=["segmenter", "bad-frames"]
)
def test_bad_params_are_refused(params: dict[str, object]) -> None:
    with pytest.raises(ParamsError):
        CameraPerceptionParams(**params)  # type: ignore[arg-type]


def test_the_view_change_is_the_sensor_noise_for_a_still_view_and_large_for_a_moving_one(
    rng: np.random.Generator,
) -> None:
    still = [wall_frame(rng) for _ in range(8)]  # the same wall, fresh sensor noise
    p = perception(still, change_frames=5)
    changes = [p.scan().view_change_levels for _ in still]
    assert changes[:5] == [None] * 5  # fewer frames than the baseline yet
    assert all(c is not None and c < 0.5 for c in changes[5:])
    moving = [wall_frame(rng, x_m=1.0 - 0.05 * k) for k in range(8)]  # 5 cm per frame
    p = perception(moving, change_frames=5)
    changes = [p.scan().view_change_levels for _ in moving]
    assert all(c is not None and c > 2.0 for c in changes[5:])


def test_an_unusable_frame_restarts_the_view_change(rng: np.random.Generator) -> None:
    script = [wall_frame(rng) for _ in range(3)] + [black_frame()]
    script += [wall_frame(rng) for _ in range(3)]
    p = perception(script, change_frames=2)
    changes = [p.scan().view_change_levels for _ in script]
    assert changes[2] is not None
    assert changes[3:6] == [None, None, None]  # the black frame, then 2 to fill again
    assert changes[6] is not None


def test_a_view_change_baseline_below_one_frame_is_refused() -> None:
    with pytest.raises(ParamsError, match="change_frames"):
        CameraPerceptionParams(change_frames=0)


def test_frames_the_floor_model_cannot_take_are_not_a_camera_fault(
    rng: np.random.Generator,
) -> None:
    # a striped rug right in front of the robot: the camera works, seed 002's floor model
    # (strict about its reference) cannot take the view; the robot is blind there but the
    # camera has not failed (the fused segmenter takes such a view: test_fused.py)
    rug = wall_frame(rng)
    rug[180:, :, :] = np.where((np.arange(320) // 4 % 2 == 0)[None, :, None], 40, 220)
    p = perception([rug] * 30 + [black_frame()] * 3, max_bad_frames=3, segmenter="moments")
    for _ in range(30):
        s = p.scan()
        assert not s.known.any()
        assert p.last_mask is not None and not p.last_mask.image_unusable
    assert p.bad_frames == 0
    p.scan()
    p.scan()
    with pytest.raises(HardwareFaultError, match="unusable frames in a row"):
        p.scan()  # black frames still are


def test_image_unusable_is_for_unknown_frames_only() -> None:
    floor = np.ones(SHAPE, dtype=np.bool_)
    with pytest.raises(ValueError, match="image_unusable"):
        FloorMask(floor, ~floor, "ok", image_unusable=True)
