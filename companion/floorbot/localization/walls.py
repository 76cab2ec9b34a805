"""The walls of a map as the scan matcher sees them: for every cell, the nearest wall cell,
and for every wall cell, the local line it lies on.

A scan point is compared with the wall nearest to it. Measuring the point's distance to
that wall *cell* (a distance field) pulls points that lie just past the end of a mapped
wall towards the end, along the wall: while exploring, every scan sees a little past the
map's edge, and those pulls drag the pose back, scan after scan (a robot turning in place
turned a few degrees too little every revolution). So, as point-to-line ICP does (Chen &
Medioni 1992; Censi's PL-ICP 2008 for range scans), the distance is measured along the
wall's normal: each wall cell carries the line fitted through the wall cells around it
(``window`` cells across, 27 cm: wide enough to see a line in a wall drawn a few cells
thick; centroid and principal direction of their coordinates, the
structure tensor of the wall mask), and a point's residual is its signed distance to the
line of its nearest wall cell. Where the wall cells around make no line (a chair leg, the
tip of a corner: ``linearity`` below ``min_linearity``), the residual is the distance to
the cell's centroid, point to point.

Faces, not cell centres: a camera sees where the floor ends, the face of a wall, and in
a map file (a *solid* map) a wall cell's centre lies half a cell behind its face. Given
the free cells, every wall cell's line passes through its own face (its centre moved
half a cell along the normal, towards the free side) instead of the window's centroid,
so matching has no bias of half a cell per wall (on a 3 cm grid, 1.5 cm towards every
wall in view), nor of half a wall's thickness where a map draws walls a few cells thick.


Frames and grids: map frame [m]; arrays ``[row, col]``, row 0 = lowest y.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage


@dataclass(frozen=True)
class WallField:
    """Nearest wall cells and their lines over a window of a map.

    Attributes:
        nearest: ``(2, rows, cols)`` row and column of each cell's nearest wall cell.
        distance_m: ``[row, col]`` [m] distance to it (capped at ``max_distance_m``).
        centroid_x_m, centroid_y_m: ``[row, col]`` [m] the centroid of the wall cells
            around each wall cell (its line passes through it).
        normal_x, normal_y: ``[row, col]`` the unit normal of each wall cell's line.
        linearity: ``[row, col]`` 0 (a blob) .. 1 (a straight line).
        known: ``[row, col]`` cells the map knows (free or occupied), or None for all.
        resolution_m, origin_x_m, origin_y_m: the window's geometry [m].
        max_distance_m: [m] farther than this from any wall is "no wall near".
        has_walls: False when the window holds no wall cell at all.
        signed: the normals point to the free side (the field was made with the free
            cells): a point well behind a face (inside the wall, or on its far side)
            cannot be what the camera saw of that face, and is not matched to it.
    """

    nearest: NDArray[np.int32]
    distance_m: NDArray[np.float32]
    centroid_x_m: NDArray[np.float32]
    centroid_y_m: NDArray[np.float32]
    normal_x: NDArray[np.float32]
    normal_y: NDArray[np.float32]
    linearity: NDArray[np.float32]
    known: NDArray[np.bool_] | None
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    max_distance_m: float
    has_walls: bool
    signed: bool = False

    @classmethod
    def of(
        cls,
        walls: NDArray[np.bool_],
        resolution_m: float,
        origin_xy_m: tuple[float, float],
        known: NDArray[np.bool_] | None = None,
        max_distance_m: float = 0.3,
        window: int = 9,
        free: NDArray[np.bool_] | None = None,
        solid: bool = True,
    ) -> WallField:
        """The field of a wall mask ``[row, col]`` (see the module docstring); with the
        ``free`` mask the normals point to the free side, and for a ``solid`` map (a map
        file, where a wall fills its cells) the lines move to the walls' faces. In a map
        the robot built, a wall cell is a cell a camera's obstacle foot fell in: the face
        lies anywhere in it, at its centre on average, and the lines stay there."""
        rows, cols = walls.shape
        has = bool(walls.any())
        if has:
            edt, idx = ndimage.distance_transform_edt(~walls, return_indices=True)
            distance = np.minimum(edt * resolution_m, max_distance_m).astype(np.float32)
            nearest = idx.astype(np.int32)
        else:
            distance = np.full(walls.shape, max_distance_m, dtype=np.float32)
            nearest = np.zeros((2, rows, cols), dtype=np.int32)
        # the structure tensor of the wall cells in a window: sums of 1, x, y, x², xy, y²
        w = walls.astype(np.float32)
        yy, xx = np.mgrid[0:rows, 0:cols].astype(np.float32)
        k = (window, window)

        def box(a: NDArray[np.float32]) -> NDArray[np.float32]:
            return np.asarray(
                cv2.boxFilter(a, -1, k, normalize=False, borderType=cv2.BORDER_CONSTANT)
            )

        n = np.maximum(box(w), 1.0)
        mx = box(w * xx) / n
        my = box(w * yy) / n
        sxx = box(w * xx * xx) / n - mx * mx
        syy = box(w * yy * yy) / n - my * my
        sxy = box(w * xx * yy) / n - mx * my
        # principal direction of the cells: the line; its normal is the other eigenvector
        half_trace = 0.5 * (sxx + syy)
        root = np.sqrt(np.maximum(0.25 * (sxx - syy) ** 2 + sxy**2, 0.0))
        lam1, lam2 = half_trace + root, half_trace - root
        angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # direction of the line
        linearity = np.where(lam1 > 1e-6, (lam1 - lam2) / np.maximum(lam1 + lam2, 1e-6), 0.0)
        nx, ny = -np.sin(angle), np.cos(angle)
        if free is not None:
            # the direction to the free cells around each cell; normals point that way
            f = free.astype(np.float32)
            k3 = (3, 3)

            def box3(a: NDArray[np.float32]) -> NDArray[np.float32]:
                return np.asarray(
                    cv2.boxFilter(a, -1, k3, normalize=False, borderType=cv2.BORDER_CONSTANT)
                )

            nf = np.maximum(box3(f), 1.0)
            fx = box3(f * xx) / nf - xx
            fy = box3(f * yy) / nf - yy
            flip = np.where(nx * fx + ny * fy < 0.0, -1.0, 1.0)
            nx, ny = nx * flip, ny * flip
            norm = np.maximum(np.hypot(fx, fy), 1e-6)
            line = linearity >= 0.6
            # the cell's own face (the window's centroid would sit inside a wall drawn two
            # or three cells thick): its centre, moved half a cell towards the free side
            # in a solid map
            shift = 0.5 if solid else 0.0
            mx = xx + shift * np.where(line, nx, fx / norm)
            my = yy + shift * np.where(line, ny, fy / norm)
        return cls(
            nearest,
            distance,
            (origin_xy_m[0] + (mx + 0.5) * resolution_m).astype(np.float32),
            (origin_xy_m[1] + (my + 0.5) * resolution_m).astype(np.float32),
            nx.astype(np.float32),
            ny.astype(np.float32),
            linearity.astype(np.float32),
            known,
            resolution_m,
            origin_xy_m[0],
            origin_xy_m[1],
            max_distance_m,
            has,
            free is not None,
        )

    def _cells(
        self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]
    ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        res = self.resolution_m
        cols = np.floor((x_m - self.origin_x_m) / res).astype(np.int64)
        rows = np.floor((y_m - self.origin_y_m) / res).astype(np.int64)
        h, w = self.distance_m.shape
        inside = (rows >= 0) & (cols >= 0) & (rows < h) & (cols < w)
        return np.where(inside, rows, 0), np.where(inside, cols, 0), inside

    def known_at(self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether the map knows the cells holding the points (outside: no)."""
        rows, cols, inside = self._cells(x_m, y_m)
        if self.known is None:
            return inside
        return np.asarray(inside & self.known[rows, cols], dtype=np.bool_)

    def distance(self, x_m: NDArray[np.float64], y_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """[m] distance from the points' cells to their nearest wall cells (the cap
        outside the window)."""
        rows, cols, inside = self._cells(x_m, y_m)
        return np.where(inside, self.distance_m[rows, cols], self.max_distance_m)

    def residuals(
        self,
        x_m: NDArray[np.float64],
        y_m: NDArray[np.float64],
        min_linearity: float = 0.6,
        behind_m: float = 0.04,
        view_x: NDArray[np.float64] | None = None,
        view_y: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """For each point: its residual to its nearest wall [m] (signed, along the
        wall's normal; point to point where the wall is no line), the residual's gradient
        (d/dx, d/dy), and the distance to the nearest wall cell [m] (for gating; the cap
        for a point more than ``behind_m`` behind a signed face, or seen along
        (``view_x``, ``view_y``: the directions of the rays that saw the points) through a
        signed face from its back: a camera sees a wall's face from the free side)."""
        rows, cols, inside = self._cells(x_m, y_m)
        distance = np.where(inside, self.distance_m[rows, cols], self.max_distance_m)
        wr = self.nearest[0][rows, cols]
        wc = self.nearest[1][rows, cols]
        cx = self.centroid_x_m[wr, wc].astype(np.float64)
        cy = self.centroid_y_m[wr, wc].astype(np.float64)
        dx, dy = x_m - cx, y_m - cy
        line = self.linearity[wr, wc] >= min_linearity
        nx = self.normal_x[wr, wc].astype(np.float64)
        ny = self.normal_y[wr, wc].astype(np.float64)
        along_normal = dx * nx + dy * ny
        euclid = np.hypot(dx, dy)
        residual = np.where(line, along_normal, euclid)
        safe = np.maximum(euclid, 1e-9)
        gx = np.where(line, nx, dx / safe)
        gy = np.where(line, ny, dy / safe)
        if self.signed:  # the far face of a wall is not the face the camera saw
            wrong = along_normal < -behind_m
            if view_x is not None and view_y is not None:
                wrong |= line & (view_x * nx + view_y * ny > 0.0)
            distance = np.where(wrong, self.max_distance_m, distance)
        return residual, gx, gy, distance

    @staticmethod
    def empty(resolution_m: float, origin_xy_m: tuple[float, float]) -> WallField:
        """A field with no walls (every point is "no wall near")."""
        return WallField.of(np.zeros((2, 2), dtype=np.bool_), resolution_m, origin_xy_m)
