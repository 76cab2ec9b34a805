"""Coverage path planning over occupancy grids: the seed's Dijkstra coverage, the edge
pass, explore-and-clean targets, zones, comparison planners and plan metrics.

Everything here is pure computation over arrays (no I/O but the zones file loader, no
simulator imports). Frames: the map frame of the occupancy plan (x, y [m], θ [rad] CCW);
grids are ``[row, col]`` with row 0 the lowest y (:mod:`floorbot.planning.grid_frame`).
"""
