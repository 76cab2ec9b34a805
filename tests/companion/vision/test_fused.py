"""The fused segmenter: the moments at its core, the horizon, the floor-wall boundary, the
floor connected from the bottom, a lenient reference, and the learnt floor."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from floorbot.calibration.camera import CameraProfile
from floorbot.vision import segment_moments
from floorbot.vision.boundary import BoundaryParams, boundary_edges
from floorbot.vision.floor_memory import FloorMemory, MemoryParams, grid_colours
from floorbot.vision.frame import FloorMask
from floorbot.vision.fused import FusedParams, segment_fused
from floorbot.vision.geometry import (
    FloorGeometry,
    floor_geometry,
    plain_columns,
    unknown_where_floor_rises,
)
from floorbot.vision.scan import scan_geometry

from .conftest import SMALL
from .testframes import FLOOR_BEIGE, floor_base

SHAPE = (60, 80)
FUSED = FusedParams(moment_params=dataclasses.replace(SMALL, strict_reference=False))


def _finish(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(np.rint(image + rng.normal(0.0, 2.0, image.shape)), 0, 255).astype(np.uint8)


def wall_of_floor_colour(rng: np.random.Generator, line_row: int = 24) -> np.ndarray:
    """A wall of the floor's own colour above the floor, a dark skirting line between."""
    image = floor_base(SHAPE, gradient=0.0)
    image[line_row : line_row + 2] = 70.0
    return _finish(image, rng)


def test_a_wall_of_the_floors_colour_ends_at_its_foot(rng: np.random.Generator) -> None:
    frame = wall_of_floor_colour(rng)
    fused = segment_fused(frame, FUSED)
    assert fused.status == "ok"
    assert not fused.floor[:24].any()  # nothing above the skirting line
    assert fused.floor[30:].mean() > 0.95
    # the boundary evidence: the line, long across the image, not the plain floor
    edges = boundary_edges(frame, BoundaryParams())
    assert edges[20:30].any() and not edges[34:].any()


def test_nothing_above_the_horizon_is_floor(rng: np.random.Generator) -> None:
    # the floor's colour goes on 4 rows above the horizon (the wall's foot is that high
    # in the image: a wall of the floor's colour), then a darker wall; the floor going on
    # higher is the face up close of the next test
    base = floor_base(SHAPE, gradient=0.0)
    base[:16] = (0.5 * base[:16]).astype(base.dtype)
    frame = _finish(base, rng)
    horizon = FloorGeometry(top_row=np.full(SHAPE[1], 20, dtype=np.intp), far_m=8.0)
    assert segment_fused(frame, FUSED).floor[:20].any()  # without the calibration
    fused = segment_fused(frame, FUSED, geometry=horizon)
    assert not fused.floor[:20].any() and fused.floor[20:].all()


def test_floor_geometry_of_the_default_camera() -> None:
    camera = CameraProfile().scaled(320, 240)
    geometry = floor_geometry(camera, 320, 240, 0.0)
    # the default camera looks down: the floor within 8 m fills the lower part, the
    # horizon is above the middle and the top rows are sky
    assert geometry.top_row.shape == (320,)
    assert geometry.top_row.min() > 0 and geometry.top_row.max() < 120
    assert not geometry.below_horizon((240, 320))[0].any()


def test_the_horizon_and_the_scan_ranges_do_not_depend_on_the_pan() -> None:
    # the servo turns the whole camera about the vertical pan axis: each pixel's floor
    # point turns with it, its distance from the optical centre stays
    camera = CameraProfile().scaled(80, 60)
    pan = 0.7
    cols, rows = np.meshgrid(np.arange(80.0), np.arange(60.0))
    pixels = np.column_stack([cols.ravel(), rows.ravel()])
    centre = camera.pose_in_robot(pan)[1][:2]
    at_pan = np.hypot(*(camera.pixels_to_floor(pixels, pan) - centre).T).reshape(60, 80)
    seen = at_pan <= 8.0  # NaN above the horizon is not seen
    top = np.where(seen.any(axis=0), seen.argmax(axis=0), 60)
    np.testing.assert_array_equal(floor_geometry(camera, 80, 60, pan).top_row, top)
    geometry = scan_geometry(camera, pan, 2.5)
    np.testing.assert_allclose(geometry.range_m, at_pan[::-1], rtol=1e-9, atol=1e-9)
    bearings = np.arctan2(*(camera.pixels_to_floor(pixels, pan) - centre).T[::-1])
    below = np.isfinite(at_pan)
    np.testing.assert_allclose(geometry.bearing_rad[below[::-1]],
                               bearings.reshape(60, 80)[::-1][below[::-1]], atol=1e-9)  # fmt: skip


def test_a_patterned_reference_is_segmented_not_refused(rng: np.random.Generator) -> None:
    image = floor_base(SHAPE, gradient=0.0)
    checker = ((np.arange(SHAPE[0])[:, None] // 4 + np.arange(SHAPE[1])[None, :] // 4) % 2) == 1
    image[checker] = np.asarray(FLOOR_BEIGE) * 0.55  # a two-tone carpet, 4-px squares
    frame = _finish(image, rng)
    assert segment_moments(frame, SMALL).status == "unknown"
    fused = segment_fused(frame, FUSED)
    # not refused: the floor in front of the robot is found (the squares beyond the first
    # dark ones end the floor in their columns: step 5)
    assert fused.status == "ok" and fused.floor[-4:].mean() > 0.3


def test_badly_exposed_frames_stay_unknown() -> None:
    black = np.zeros((*SHAPE, 3), dtype=np.uint8)
    mask = segment_fused(black, FUSED)
    assert mask.status == "unknown" and mask.image_unusable


def test_the_learnt_floor_makes_a_driven_on_colour_floor(rng: np.random.Generator) -> None:
    # the lower half beige, a band of red rug in front of the robot's reference
    image = floor_base(SHAPE, gradient=0.0)
    image[20:40] = (60.0, 60.0, 150.0)
    frame = _finish(image, rng)
    alone = segment_fused(frame, FUSED)
    assert alone.floor[22:38].mean() < 0.2  # the rug is not the reference's colour
    memory = FloorMemory(MemoryParams(min_samples=10))
    a, b, lightness = grid_colours(frame, SMALL.step_px)
    memory.update(a[:30], b[:30], lightness[:30])  # the robot has driven over rug and floor
    learnt = segment_fused(frame, FUSED, memory=memory)
    assert learnt.floor[22:38].mean() > 0.9


def test_the_floor_memory_knows_what_it_saw_and_forgets_slowly() -> None:
    memory = FloorMemory(MemoryParams(decay=0.9, min_samples=5))
    beige = tuple(np.full(50, v, dtype=np.float32) for v in (0.05, 0.1, 0.6))
    red = tuple(np.full(50, v, dtype=np.float32) for v in (0.6, 0.2, 0.3))
    assert not memory.ready and not memory.floor_like(*beige).any()
    memory.update(*beige)
    assert memory.floor_like(*beige).all() and not memory.floor_like(*red).any()
    for _ in range(60):  # 0.9⁶⁰: the beige is a 1/500th of what it was
        memory.update(*red)
    assert memory.floor_like(*red).all() and not memory.floor_like(*beige).any()


def test_floor_rising_above_the_horizon_is_unknown_unless_its_foot_is_learnt_floor() -> None:
    geometry = floor_geometry(CameraProfile(), 320, 240, 0.0)
    h, w = 240, 320
    everything = np.ones((h, w), dtype=np.bool_)
    face = FloorMask(everything, np.zeros_like(everything), "ok")
    # one face of one colour from the bottom to the top: without a learnt floor, the
    # whole view rises, so all of it is unknown
    risen = unknown_where_floor_rises(face, geometry, None)
    assert risen.unknown.all() and not risen.floor.any()
    # a learnt floor: only the columns whose bottom is not a colour of the floor
    learnt = np.zeros(w, dtype=np.bool_)
    learnt[:100] = True  # the left of the view stands on learnt floor (light tiles)
    risen = unknown_where_floor_rises(face, geometry, learnt)
    assert risen.floor[:, :100].all() and risen.unknown[:, 100:].all()
    # floor ending at a wall's foot below the horizon never rises
    floor = np.arange(h)[:, np.newaxis] >= geometry.top_row[np.newaxis, :] + 20
    walls = FloorMask(np.broadcast_to(floor, (h, w)).copy(), np.zeros((h, w), np.bool_), "ok")
    assert unknown_where_floor_rises(walls, geometry, None) is walls
    assert unknown_where_floor_rises(walls, geometry, np.zeros(w, np.bool_)) is walls
    # the floor climbing only part of the view, with no learnt floor to judge it by: kept
    part = walls.floor.copy()
    part[:, :160] = True
    half = FloorMask(part, np.zeros((h, w), np.bool_), "ok")
    assert unknown_where_floor_rises(half, geometry, None) is half


def test_a_plain_face_at_the_lens_is_unknown_even_in_the_floor_colour() -> None:
    geometry = floor_geometry(CameraProfile(), 320, 240, 0.0)
    h, w = 240, 320
    everything = np.ones((h, w), dtype=np.bool_)
    face = FloorMask(everything, np.zeros_like(everything), "ok")
    learnt = np.ones(w, dtype=np.bool_)  # every column's bottom has the floor's colour
    rng = np.random.default_rng(3)

    def noisy(image: NDArray[np.float64]) -> NDArray[np.uint8]:
        return np.clip(image + rng.normal(0.0, 2.0, image.shape), 0, 255).astype(np.uint8)

    # a light wall against the lens: one grey, the sensor's noise, nothing else
    wall = noisy(np.full((h, w, 3), 220.0))
    assert plain_columns(wall).all()
    risen = unknown_where_floor_rises(face, geometry, learnt, wall)
    assert risen.unknown.all() and not risen.floor.any()
    # tiles of that grey seen up to a wall: their joints are structure, the floor stands
    tiles = np.full((h, w, 3), 220.0)
    tiles[15::30] = tiles[:, ::30] = 205.0
    tiled = noisy(tiles)
    assert not plain_columns(tiled).any()
    # ... up to the highest joint at or below the horizon (rows 53-68 here: the joint of
    # row 75); above it, a wall of their grey is not taken for floor
    assert geometry.top_row.min() > 50 and geometry.top_row.max() < 72
    cut = unknown_where_floor_rises(face, geometry, learnt, tiled, cut_at_foot=True)
    between = np.abs((np.arange(w) + 15) % 30 - 15) >= 3  # (off the vertical joints)
    assert cut.floor[77:, between].all() and not cut.floor[:71, between].any()
    assert cut.unknown[:71, between].all() and not cut.unknown[77:, between].any()
    # without the cut (the default) the floor stands all the way up
    assert unknown_where_floor_rises(face, geometry, learnt, tiled) is face
    # the foot of a wall a few grey levels off the floor's is structure too: the lens a
    # hand's width from the wall sees its foot near the image's bottom, plain wall above
    foot = np.full((h, w, 3), 220.0)
    foot[200:] = 212.0
    near = noisy(foot)
    assert not plain_columns(near).any()
    cut = unknown_where_floor_rises(face, geometry, learnt, near, cut_at_foot=True)
    assert cut.floor[202:].all() and not cut.floor[:198].any() and cut.unknown[:198].all()
    # the foot's edge is found by the vertical gradient: a corner's vertical edge in a
    # column of plain wall (no edge across it below the horizon) leaves it unknown
    corner = np.full((h, w, 3), 220.0)
    corner[:, 160:] = 200.0
    cut = unknown_where_floor_rises(face, geometry, learnt, noisy(corner), cut_at_foot=True)
    assert cut.unknown.all() and not cut.floor.any()
