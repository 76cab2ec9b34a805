"""The run record's pictures of what the robot believes: ``map.png`` (its map, the floor
it believes it cleaned, its believed path, the zones) and the map files beside it.

Drawn with matplotlib's object API on an Agg canvas (no pyplot, no display, no global
state). Map frame: x right, y up, metres on the axes. The simulator's own picture of the
truth (``coverage.png``) shares the colours and helpers defined here.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from floorbot.control.navigation import Navigation
from floorbot.mapping.map_file import OccupancyPlan, write_ros_map
from floorbot.planning.zones import ZoneSet

FLOOR_RGB = (1.0, 1.0, 1.0)
LOW_OBSTACLE_RGB = (0.15, 0.15, 0.17)
"""Objects that block the robot (walls, legs, a sofa)."""
SWEPT_RGB = (0.55, 0.85, 0.6)
UNKNOWN_GREY = 0.6


def points_xy(values: ArrayLike) -> NDArray[np.float64]:
    """(N, 2) map points from (N, 2) or (N, 3) values; (0, 2) when empty."""
    array = np.asarray(values, dtype=np.float64)
    if array.size == 0:
        return np.zeros((0, 2), dtype=np.float64)
    if array.ndim != 2 or array.shape[1] < 2:
        raise ValueError(f"expected (N, 2) or (N, 3) points, got shape {array.shape}")
    return array[:, :2]


def draw_zones(ax: Any, zones: ZoneSet) -> None:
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
    zones: ZoneSet | None = None,
    size_px: tuple[int, int] = (1000, 800),
    dpi: int = 100,
) -> Path:
    """map.png: the map the robot built (free white, occupied black, unknown grey), the
    floor it believes it cleaned (green), its believed path, the zones; map frame [m]."""
    occ = plan.occupancy
    image = np.full((*occ.shape, 3), UNKNOWN_GREY)
    image[occ == 0] = FLOOR_RGB
    image[occ >= 65] = LOW_OBSTACLE_RGB
    if swept.shape == occ.shape:
        image[swept & (occ == 0)] = SWEPT_RGB
    rows, cols = occ.shape
    extent = (plan.origin_x_m, plan.origin_x_m + cols * plan.resolution_m,
              plan.origin_y_m, plan.origin_y_m + rows * plan.resolution_m)  # fmt: skip
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    path = points_xy(believed_xy)
    if len(path):
        ax.plot(path[:, 0], path[:, 1], color="#1f3b99", linewidth=0.6, label="believed path")
        ax.plot(path[-1, 0], path[-1, 1], "o", color="#1f3b99", markersize=4)
        ax.legend(loc="upper right", fontsize="small")
    if zones is not None:
        draw_zones(ax, zones)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("the robot's map: free, occupied, unknown (grey), cleaned (green)")
    out = Path(out_path)
    fig.savefig(out, dpi=dpi, format="png")
    return out


def robot_map_job(
    folder: Path, navigation: Navigation, zones: ZoneSet | None = None
) -> Callable[[], None]:
    """A job writing map.yaml + map.pgm (ROS map_server: the map the robot built, in its
    map frame) and map.png (the same, with the floor it believes it cleaned and its
    believed path), each replaced atomically; it holds copies taken now, so it may run in
    another thread."""
    plan = navigation.map.to_plan()
    swept = navigation.swept.copy()
    believed = [(b.pose.x_m, b.pose.y_m) for b in navigation.trajectory]

    def write() -> None:
        write_ros_map(plan.occupancy, plan.resolution_m, (plan.origin_x_m, plan.origin_y_m),
                      folder / "map.yaml")  # fmt: skip
        write_plot_atomic(
            folder / "map.png",
            lambda temp: plot_robot_map(plan, swept, believed, temp, zones=zones),
        )

    return write


def write_robot_map(folder: Path, navigation: Navigation, zones: ZoneSet | None = None) -> None:
    """map.yaml + map.pgm + map.png now (see :func:`robot_map_job`)."""
    robot_map_job(folder, navigation, zones)()


def write_plot_atomic(path: Path, draw: Any) -> None:
    """Call ``draw(temporary_path)`` and rename its file to ``path`` (a reader never sees a
    half-drawn PNG)."""
    fd, temp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".png", dir=path.parent)
    os.close(fd)
    try:
        draw(temp)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise
