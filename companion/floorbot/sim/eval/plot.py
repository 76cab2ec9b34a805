"""coverage.png: the map, what was cleaned, what was missed, and the path.

Drawn with matplotlib's object API on an Agg canvas (no pyplot, no display, no global
state). World frame: x right, y up, metres on the axes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from floorbot.mapping.map_file import OccupancyPlan
from floorbot.planning.zones import ZoneSet
from floorbot.sim.eval.coverage import CleanableArea
from floorbot.sim.world.raster import FREE_ID, WorldRaster

FLOOR_RGB = (1.0, 1.0, 1.0)
LOW_OBSTACLE_RGB = (0.15, 0.15, 0.17)
"""Objects that block the robot (walls, legs, a sofa)."""
HIGH_OBJECT_RGB = (0.78, 0.78, 0.80)
"""Objects the robot passes under (table tops, seats)."""
COVERED_RGBA = (0.15, 0.70, 0.25, 0.65)
MISSED_RGBA = (0.95, 0.40, 0.10, 0.65)


def map_image(raster: WorldRaster, robot_height_m: float) -> NDArray[np.float64]:
    """RGB image ``[row, col, 3]`` (row = y) of the raster: floor, high and low objects."""
    image = np.empty((*raster.shape, 3), dtype=np.float64)
    image[:] = FLOOR_RGB
    image[raster.grid != FREE_ID] = HIGH_OBJECT_RGB
    image[raster.blocking_mask(robot_height_m)] = LOW_OBSTACLE_RGB
    return image


def coverage_overlay(area: CleanableArea, covered: NDArray[np.bool_]) -> NDArray[np.float64]:
    """RGBA image ``[row, col, 4]`` of the coverage grid: covered green, missed orange."""
    overlay = np.zeros((*area.shape, 4), dtype=np.float64)
    overlay[area.cleanable & covered] = COVERED_RGBA
    overlay[area.cleanable & ~covered] = MISSED_RGBA
    return overlay


def _points(values: ArrayLike) -> NDArray[np.float64]:
    """(N, 2) world points from (N, 2) or (N, 3) values; (0, 2) when empty."""
    array = np.asarray(values, dtype=np.float64)
    if array.size == 0:
        return np.zeros((0, 2), dtype=np.float64)
    if array.ndim != 2 or array.shape[1] < 2:
        raise ValueError(f"expected (N, 2) or (N, 3) points, got shape {array.shape}")
    return array[:, :2]


def plot_coverage(
    raster: WorldRaster,
    area: CleanableArea,
    covered: NDArray[np.bool_],
    trajectory_xy: ArrayLike,
    collisions_xy: ArrayLike,
    out_path: str | Path,
    *,
    robot_height_m: float,
    title: str = "coverage",
    size_px: tuple[int, int] = (1000, 800),
    dpi: int = 100,
    believed_xy: ArrayLike | None = None,
    zones: ZoneSet | None = None,
) -> Path:
    """Write the coverage plot as a PNG of exactly ``size_px`` (width, height) [px].

    Args:
        raster: the world raster (map layer).
        area: the cleanable area; ``covered`` is a mask of the same grid (tracker.covered).
        trajectory_xy: (N, 2) or (N, 3) world poses [m] (a third column is ignored).
        collisions_xy: (M, 2) world points [m] where contacts began, drawn as x markers.
        out_path: the PNG to write.
        robot_height_m: height that decides which objects are drawn as blocking [m].
        title: text before the coverage percentage in the title.
        believed_xy: (K, 2) where the robot believed it was [m] (map frame = world frame),
            drawn dashed beside the true path.
        zones: no-go and clean zones, drawn as outlines.
    """
    if covered.shape != area.shape:
        raise ValueError(f"covered mask {covered.shape} does not match the area {area.shape}")
    path_xy = _points(trajectory_xy)
    hits_xy = _points(collisions_xy)
    cleanable_cells = int(np.count_nonzero(area.cleanable))
    fraction = (
        int(np.count_nonzero(area.cleanable & covered)) / cleanable_cells
        if cleanable_cells
        else 0.0
    )

    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    fig.subplots_adjust(left=0.07, right=0.8, bottom=0.08, top=0.93)
    ax.imshow(
        map_image(raster, robot_height_m),
        origin="lower",
        extent=raster.extent_m,
        interpolation="nearest",
    )
    rows, cols = area.shape
    ax.imshow(
        coverage_overlay(area, covered),
        origin="lower",
        extent=(
            area.origin_x_m,
            area.origin_x_m + cols * area.resolution_m,
            area.origin_y_m,
            area.origin_y_m + rows * area.resolution_m,
        ),
        interpolation="nearest",
    )
    if len(path_xy):
        ax.plot(path_xy[:, 0], path_xy[:, 1], color="#1f3b99", linewidth=0.8, label="path")
        ax.plot(
            *path_xy[0, :2],
            marker="o",
            color="#1a9e1a",
            markersize=8,
            label="start",
            linestyle="none",
        )
        ax.plot(
            *path_xy[-1, :2],
            marker="s",
            color="#b01010",
            markersize=8,
            label="end",
            linestyle="none",
        )
    believed = _points(believed_xy) if believed_xy is not None else np.zeros((0, 2))
    if len(believed):
        ax.plot(believed[:, 0], believed[:, 1], color="#d08000", linewidth=0.7,
                linestyle="--", label="believed path")  # fmt: skip
    if zones is not None:
        _draw_zones(ax, zones)
    if len(hits_xy):
        ax.plot(
            hits_xy[:, 0],
            hits_xy[:, 1],
            marker="x",
            color="#d00000",
            markersize=7,
            linestyle="none",
            label=f"collisions ({len(hits_xy)})",
        )
    x0, x1, y0, y1 = raster.extent_m
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title}: {100.0 * fraction:.1f} % of {area.cleanable_area_m2:.2f} m² cleaned")
    if len(path_xy) or len(hits_xy) or len(believed):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    out = Path(out_path)
    fig.savefig(out, dpi=dpi, format="png")
    return out


def _draw_zones(ax: Any, zones: ZoneSet) -> None:
    """No-go zones red, clean zones blue, as closed outlines with their names."""
    for zone in zones.zones():
        xy = np.array((*zone.polygon, zone.polygon[0]))
        colour = "#c00000" if zone.kind == "no_go" else "#0050c0"
        ax.plot(xy[:, 0], xy[:, 1], color=colour, linewidth=1.2)
        ax.text(float(xy[:-1, 0].mean()), float(xy[:-1, 1].mean()), zone.name, color=colour,
                fontsize="x-small", ha="center", va="center")  # fmt: skip


def plot_robot_map(
    plan: OccupancyPlan,
    swept: NDArray[np.bool_],
    believed_xy: ArrayLike,
    out_path: str | Path,
    *,
    size_px: tuple[int, int] = (1000, 800),
    dpi: int = 100,
) -> Path:
    """map.png: the map the robot built (free white, occupied black, unknown grey), the
    floor it believes it cleaned (green), its believed path; map frame [m]."""
    occ = plan.occupancy
    image = np.full((*occ.shape, 3), 0.6)
    image[occ == 0] = FLOOR_RGB
    image[occ >= 65] = LOW_OBSTACLE_RGB
    if swept.shape == occ.shape:
        image[swept & (occ == 0)] = (0.55, 0.85, 0.6)
    rows, cols = occ.shape
    extent = (plan.origin_x_m, plan.origin_x_m + cols * plan.resolution_m,
              plan.origin_y_m, plan.origin_y_m + rows * plan.resolution_m)  # fmt: skip
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    path = _points(believed_xy)
    if len(path):
        ax.plot(path[:, 0], path[:, 1], color="#1f3b99", linewidth=0.6, label="believed path")
        ax.legend(loc="upper right", fontsize="small")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("the robot's map: free, occupied, unknown (grey), cleaned (green)")
    out = Path(out_path)
    fig.savefig(out, dpi=dpi, format="png")
    return out
