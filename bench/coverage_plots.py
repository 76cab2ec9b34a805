"""Plan pictures for bench/coverage_planners.py: the map, the reachable free area, what the
plan's strip sweeps, and its legs coloured by kind."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from floorbot.planning.coverage_grid import CoverageGrid
from floorbot.planning.metrics import swept_area
from floorbot.planning.plan import CoveragePlan

LEG_COLOURS = {
    "lane": "tab:blue",
    "transit": "tab:orange",
    "edge": "tab:green",
    "approach": "tab:red",
}


def save_plan_png(
    path: Path, grid: CoverageGrid, plan: CoveragePlan, reachable: NDArray[np.bool_]
) -> None:
    """Write a picture of ``plan`` on ``grid`` to ``path`` (PNG)."""
    frame = grid.frame
    swept = swept_area(plan, frame, reachable.shape, grid.body.cleaning_width_m)
    image = np.ones((*reachable.shape, 3))
    image[grid.blocked] = (0.15, 0.15, 0.15)
    image[reachable & ~swept] = (1.0, 0.75, 0.75)
    image[reachable & swept] = (0.8, 0.92, 0.8)
    rows, cols = reachable.shape
    res = frame.resolution_m
    extent = (
        frame.origin_x_m,
        frame.origin_x_m + cols * res,
        frame.origin_y_m,
        frame.origin_y_m + rows * res,
    )
    size = max(8.0, min(30.0, cols * res * 1.5))
    fig, ax = plt.subplots(figsize=(size, size * rows / cols + 0.5))
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    for leg in plan.legs:
        ax.plot([leg.start_xy[0], leg.end_xy[0]], [leg.start_xy[1], leg.end_xy[1]],
                color=LEG_COLOURS[leg.kind], lw=0.8)  # fmt: skip
    ax.plot(plan.start.x_m, plan.start.y_m, "k*", ms=10)
    ax.set_title(path.stem)
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
