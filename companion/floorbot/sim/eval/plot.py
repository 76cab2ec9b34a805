"""coverage.png: the map, what was cleaned, what was missed, and the path.

Drawn with matplotlib's object API on an Agg canvas (no pyplot, no display, no global
state). World frame: x right, y up, metres on the axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from floorbot.planning.zones import ZoneSet
from floorbot.session.plots import FLOOR_RGB, LOW_OBSTACLE_RGB, draw_zones, points_xy
from floorbot.sim.eval.coverage import CleanableArea
from floorbot.sim.world.raster import FREE_ID, WorldRaster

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
    path_xy = points_xy(trajectory_xy)
    hits_xy = points_xy(collisions_xy)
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
    believed = points_xy(believed_xy) if believed_xy is not None else np.zeros((0, 2))
    if len(believed):
        ax.plot(believed[:, 0], believed[:, 1], color="#d08000", linewidth=0.7,
                linestyle="--", label="believed path")  # fmt: skip
    if zones is not None:
        draw_zones(ax, zones)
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
