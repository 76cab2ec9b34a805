"""Zones: no-go areas and areas to clean, an overlay in map coordinates (``--zones FILE``).

File format ``floorbot-zones/1`` (YAML, documented in docs/zones.md)::

    format: floorbot-zones/1
    no_go:
      - {name: pet bowls, rectangle: {min: [6.8, 0.2], max: [7.4, 0.6]}}
      - {name: rug fringe, polygon: [[0.5, 3.4], [2.9, 3.4], [2.9, 3.6]]}
    clean:
      - {name: kitchen, rectangle: {min: [4.4, 0.0], max: [7.5, 3.0]}}

Coordinates are map-frame x, y [m]. A no-go zone is a virtual obstacle: no part of the
robot enters it (the planner inflates it like a wall). With clean zones, only the floor
inside them is planned for; the robot still drives through the rest to get there. Both
lists are optional; an empty file cleans everything.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorbot.errors import FileFormatError
from floorbot.fileformat import Fields, dump_yaml, open_document, write_text_atomic

if TYPE_CHECKING:
    from floorbot.planning.grid_frame import GridFrame

FORMAT = "floorbot-zones/1"
ZoneKind = Literal["no_go", "clean"]
Point = tuple[float, float]


@dataclass(frozen=True)
class Zone:
    """One zone: a polygon in the map frame.

    Attributes:
        kind: ``no_go`` or ``clean``.
        name: shown in plots and errors.
        polygon: vertices [m] in the map frame, in order (a rectangle has four).
        key: the zone's dotted key in its file (``no_go[1]``), for error messages.
        rectangle: True when the file gave it as a rectangle (it is written back so).
    """

    kind: ZoneKind
    name: str
    polygon: tuple[Point, ...]
    key: str = ""
    rectangle: bool = False

    @classmethod
    def box(cls, kind: ZoneKind, name: str, lo: Point, hi: Point) -> Zone:
        """An axis-aligned rectangle from its lower-left ``lo`` to upper-right ``hi`` [m]."""
        (x0, y0), (x1, y1) = lo, hi
        return cls(kind, name, ((x0, y0), (x1, y0), (x1, y1), (x0, y1)), rectangle=True)

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Per map-frame point [m] (..., 2): inside the polygon (even-odd rule)."""
        p = np.asarray(xy, dtype=np.float64)
        x, y = p[..., 0], p[..., 1]
        inside = np.zeros(x.shape, dtype=np.bool_)
        vertices = self.polygon
        for (xa, ya), (xb, yb) in zip(vertices, vertices[1:] + vertices[:1], strict=True):
            if ya == yb:
                continue
            crosses = (ya > y) != (yb > y)
            x_cross = xa + (y - ya) * (xb - xa) / (yb - ya)
            inside ^= crosses & (x < x_cross)
        return inside


@dataclass(frozen=True)
class ZoneSet:
    """The zones of one file.

    Attributes:
        no_go: zones the robot never enters.
        clean: zones to clean; empty = clean everywhere.
        source: the file they came from, or None.
    """

    no_go: tuple[Zone, ...] = ()
    clean: tuple[Zone, ...] = ()
    source: Path | None = None

    @classmethod
    def from_file(cls, path: str | Path) -> ZoneSet:
        """Load and validate a ``floorbot-zones/1`` file; raises FileFormatError."""
        file_path = Path(path)
        fields = open_document(file_path, FORMAT)
        no_go = tuple(_read_zone(f, "no_go", i) for i, f in enumerate(fields.mappings("no_go")))
        clean = tuple(_read_zone(f, "clean", i) for i, f in enumerate(fields.mappings("clean")))
        fields.finish()
        return cls(no_go, clean, file_path)

    def to_file(self, path: str | Path) -> None:
        """Write the zones as ``floorbot-zones/1`` (atomically)."""
        data: dict[str, object] = {"format": FORMAT}
        for kind, zones in (("no_go", self.no_go), ("clean", self.clean)):
            if zones:
                data[kind] = [_zone_data(zone) for zone in zones]
        write_text_atomic(path, dump_yaml(data))

    def zones(self) -> tuple[Zone, ...]:
        """Every zone, no-go first."""
        return self.no_go + self.clean

    def check_inside(self, corners: list[Point]) -> None:
        """Raise FileFormatError (file, zone key, the map's extent) unless every vertex of
        every zone lies in the map whose four map-frame corners [m] are ``corners``."""
        lo_x = min(c[0] for c in corners)
        hi_x = max(c[0] for c in corners)
        lo_y = min(c[1] for c in corners)
        hi_y = max(c[1] for c in corners)
        outline = Zone("clean", "map", tuple(corners))
        tolerance = 1e-6
        for zone in self.zones():
            for index, (x, y) in enumerate(zone.polygon):
                nudged = [(x, y), (x - tolerance, y - tolerance), (x + tolerance, y + tolerance)]
                if not outline.contains(np.array(nudged)).any():
                    key = zone.key if zone.rectangle else f"{zone.key}.polygon[{index}]"
                    expected = (
                        f"a zone inside the map (x {lo_x:g}..{hi_x:g} m, y {lo_y:g}..{hi_y:g} m)"
                    )
                    raise FileFormatError(self.source or "zones", key, expected, [x, y])

    def no_go_mask(self, frame: GridFrame, shape: tuple[int, ...]) -> NDArray[np.bool_]:
        """Fine cells ``[row, col]`` any part of which a no-go zone covers."""
        mask = np.zeros(shape[:2], dtype=np.uint8)
        shift = 8
        for zone in self.no_go:
            uv = frame.to_grid(np.array(zone.polygon)) / frame.resolution_m - 0.5
            pts = np.round(uv * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
            cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=shift)
            cv2.polylines(mask, [pts], True, 1, lineType=cv2.LINE_8, shift=shift)
        if self.no_go:
            # a cell touched at all counts: grow by one cell
            grown = np.asarray(cv2.dilate(mask, np.ones((3, 3), dtype=np.uint8)))
            return grown.astype(np.bool_)
        return mask.astype(np.bool_)

    def clean_contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Per map-frame point [m]: inside some clean zone (all True without clean zones)."""
        p = np.asarray(xy, dtype=np.float64)
        if not self.clean:
            return np.ones(p.shape[:-1], dtype=np.bool_)
        inside = np.zeros(p.shape[:-1], dtype=np.bool_)
        for zone in self.clean:
            inside |= zone.contains(p)
        return inside

    def no_go_contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """Per map-frame point [m]: inside some no-go zone."""
        p = np.asarray(xy, dtype=np.float64)
        inside = np.zeros(p.shape[:-1], dtype=np.bool_)
        for zone in self.no_go:
            inside |= zone.contains(p)
        return inside


def _read_zone(fields: Fields, kind: ZoneKind, index: int) -> Zone:
    key = f"{kind}[{index}]"
    name = fields.str_("name", key)
    has_rect, has_poly = fields.has("rectangle"), fields.has("polygon")
    if has_rect == has_poly:
        raise fields.error("", "exactly one of rectangle: {min: [x, y], max: [x, y]} or polygon")
    if has_rect:
        rect = fields.mapping("rectangle", required=True)
        lo = rect.vector("min", 2)
        hi = rect.vector("max", 2)
        rect.finish()
        if not (hi[0] > lo[0] and hi[1] > lo[1]):
            raise rect.error("max", f"a corner above and right of min {list(lo)}", list(hi))
        zone = Zone.box(kind, name, (lo[0], lo[1]), (hi[0], hi[1]))
        fields.finish()
        return Zone(zone.kind, name, zone.polygon, key, True)
    polygon = fields.points("polygon", 3)
    fields.finish()
    if _area(polygon) < 1e-6:
        raise fields.error(
            "polygon", "a polygon enclosing some area [m^2]", [list(p) for p in polygon]
        )
    return Zone(kind, name, polygon, key, False)


def _zone_data(zone: Zone) -> dict[str, object]:
    if zone.rectangle:
        xs = [p[0] for p in zone.polygon]
        ys = [p[1] for p in zone.polygon]
        shape: object = {"min": [min(xs), min(ys)], "max": [max(xs), max(ys)]}
        return {"name": zone.name, "rectangle": shape}
    return {"name": zone.name, "polygon": [list(p) for p in zone.polygon]}


def _area(polygon: tuple[Point, ...]) -> float:
    total = 0.0
    for (xa, ya), (xb, yb) in zip(polygon, polygon[1:] + polygon[:1], strict=True):
        total += xa * yb - xb * ya
    return abs(0.5 * total) if math.isfinite(total) else 0.0
