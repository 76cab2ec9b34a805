"""The camera perception learns the floor it drives over, only when it knows the pose."""

from __future__ import annotations

import numpy as np

from floorbot.calibration.camera import CameraProfile
from floorbot.geometry import Pose2D
from floorbot.vision.camera_perception import CameraPerception
from floorbot.vision.camera_source import ScriptedFrames
from floorbot.vision.floor_memory import footprint_pixels

from .testframes import floor_base

CAMERA = CameraProfile().scaled(320, 240)


def frames(n: int) -> list[np.ndarray]:
    rng = np.random.default_rng(5)
    return [
        np.clip(np.rint(floor_base((240, 320)) + rng.normal(0, 2, (240, 320, 3))), 0, 255).astype(
            np.uint8
        )
        for _ in range(n)
    ]


def test_the_footprint_ahead_is_traced_into_an_earlier_frame() -> None:
    under = footprint_pixels(
        CAMERA, (60, 80), 4, 0.0, Pose2D(0.0, 0.0, 0.0), Pose2D(0.5, 0.0, 0.0),
        ((-0.13, -0.09), (0.13, -0.09), (0.13, 0.09), (-0.13, 0.09)),
    )  # fmt: skip
    rows, cols = np.nonzero(under)
    assert rows.size > 20
    assert rows.min() > 15 and rows.max() < 45  # the floor 0.4-0.6 m ahead: mid-image
    assert abs(cols.mean() - 39.5) < 3  # straight ahead
    # seen from a pose that faces away, the footprint is behind the camera: nothing
    behind = footprint_pixels(
        CAMERA, (60, 80), 4, 0.0, Pose2D(0.0, 0.0, np.pi), Pose2D(0.5, 0.0, 0.0),
        ((-0.13, -0.09), (0.13, -0.09), (0.13, 0.09), (-0.13, 0.09)),
    )  # fmt: skip
    assert not behind.any()


def test_the_floor_is_learnt_with_a_pose_source_only() -> None:
    n = 20
    poses = [Pose2D(0.05 * k, 0.0, 0.0) for k in range(n)]
    step = iter(range(n))
    index = [0]

    def pose_now() -> Pose2D:
        return poses[index[0]]

    learning = CameraPerception(ScriptedFrames(frames(n)), CAMERA, lambda: 0.0,
                                pose_source=pose_now)  # fmt: skip
    alone = CameraPerception(ScriptedFrames(frames(n)), CAMERA, lambda: 0.0)
    for k in step:
        index[0] = k
        learning.scan()
        alone.scan()
    assert learning.memory.samples > 0 and learning.memory.ready
    assert alone.memory.samples == 0
    # a pose source that does not know the pose: nothing learnt
    unknown = CameraPerception(ScriptedFrames(frames(5)), CAMERA, lambda: 0.0,
                               pose_source=lambda: None)  # fmt: skip
    for _ in range(5):
        unknown.scan()
    assert unknown.memory.samples == 0
