"""Dijkstra coverage, seed 002's "Path planning (Dijkstra)": the robot covers every
reachable cell, each time going to the nearest uncleaned area by the shortest path.

The seed: "the robot assigns a cost to each grid cell; it runs Dijkstra's algorithm to find
the shortest path; it moves toward the target while avoiding obstacles", with
d(v) = min(d(u) + w(u, v)), and the costs "discourage turns and hugging obstacles so the
path comes out as long straight lanes". The seed leaves out what the costs are and how
the targets are chosen; here:

- The costs are :class:`~floorbot.planning.search.DijkstraCosts` over the grid's states
  (cell, heading): driving costs its length, more next to obstacles; a 45° turn in place
  costs as much as 0.23 m of driving.
- The uncleaned area is laid out in **rows** (:mod:`floorbot.planning.rows`): pieces of
  straight rows back and forth, each piece along the axis that needs fewer rows. A row is
  the longest straight lane there is through its cells, so turning only at its ends is
  what the costs ask for.
- From where the robot is, Dijkstra over the states finds the nearest way into an
  uncleaned piece (one of its four corners, heading into its first row): the robot goes
  there by the shortest path and sweeps the piece row by row, stepping over to the next
  row at each row's end (by Dijkstra again where the rows are not side by side).
- What is left after the pieces (cells no row holds) is taken the same way, cell by
  cell: Dijkstra to the nearest uncleaned cell, then straight on while the cell ahead is
  uncleaned.
- Cells are cleaned by axis-aligned moves only (a diagonal move sweeps a strip one cell
  wide across cells √2 wide, leaving gaps). The plan ends where the robot may turn.

After the lanes come the edge runs along walls and furniture (:mod:`floorbot.planning.edge_pass`):
lanes first because they clean most of the floor soonest (time to 95 %), the edge strips
are a few per cent of it, and by then the map (and the localizer) has seen the room. The
cells the edge runs will clean anyway (90 % of their floor in the runs' strip) are left
out of the rows.

Frames: poses and waypoints in the map frame [m, rad]; internal points in the grid frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D
from floorbot.planning.coverage_grid import HEADINGS, CoverageGrid
from floorbot.planning.graph import Entry, component_targets, enter_grid
from floorbot.planning.plan import (
    BOXED_IN,
    CoveragePlan,
    LegKind,
    PathBuilder,
    cells_from_swept,
)
from floorbot.planning.rows import AXIS_HEADING, Piece, pieces
from floorbot.planning.search import CellSearch, DijkstraCosts, StateSearch, can_turn, turn_states

__all__ = [
    "DijkstraCosts",
    "initial_todo",
    "lanes",
    "lanes_to_first_target",
    "plan_coverage",
    "replan_coverage",
]


class _Driver:
    """Moves the robot over the grid's states, cleaning as it goes (see the module doc)."""

    def __init__(
        self, grid: CoverageGrid, costs: DijkstraCosts, todo: bytearray, builder: PathBuilder
    ) -> None:
        self.grid = grid
        self.search = StateSearch(grid, costs)
        self.cells = CellSearch(self.search)
        self.nbr = self.search.graph.nbr
        self.rot = self.search.graph.rot
        self.todo = todo
        self.builder = builder
        self.anchors = grid.anchors_flat()
        self.turn_cells = grid.turn_cell.reshape(-1) & grid.traversable.reshape(-1)
        self.v = -1
        self.h = 0

    def start(self, entry: Entry) -> None:
        """Drive onto the grid at the entry cell (cleaning it)."""
        v = entry.cell
        fresh = bool(self.todo[v])
        self.builder.move(self.anchors[v], "lane" if fresh else "transit", v if fresh else -1)
        self.todo[v] = 0
        self.v, self.h = v, entry.heading

    def follow(self, path: list[int]) -> None:
        """Drive a path of states (as :class:`StateSearch` returns it), cleaning every cell
        entered along an axis."""
        todo, anchors = self.todo, self.anchors
        for s in path:
            u, h = s >> 3, s & 7
            if u != self.v:
                fresh = bool(todo[u]) and not h & 1
                kind: LegKind = "lane" if fresh else "transit"
                self.builder.move(anchors[u], kind, u if fresh else -1)
                if fresh:
                    todo[u] = 0
                self.v = u
            self.h = h

    def step(self, u: int, h: int) -> None:
        """Turn to heading h and drive to the joined neighbour u."""
        self.follow([*turn_states(self.v, self.h, h), u * HEADINGS + h])

    def go_to(self, cell: int, heading: int) -> bool:
        """The shortest path to the state (cell, heading), driven; False when there is
        none. The cheap cell search first, the exact state search where it fails."""
        target = bytearray(len(self.todo))
        target[cell] = 1
        path = self.cells.nearest(self.v, self.h, target)
        if path is not None:
            v, h = (path[-1] >> 3, path[-1] & 7) if path else (self.v, self.h)
            path = path + turn_states(v, h, heading) if can_turn(self.rot, v, h, heading) else None
        if path is None:
            states = bytearray(len(self.todo) * HEADINGS)
            states[cell * HEADINGS + heading] = 1
            path = self.search.nearest(self.v, self.h, states)
            if path is None:
                return False
        self.follow(path)
        return True

    def lane_on(self) -> None:
        """Straight on while the cell ahead is uncleaned (on an axis heading)."""
        nbr, todo = self.nbr, self.todo
        while not self.h & 1:
            u = nbr[self.v * HEADINGS + self.h]
            if u < 0 or not todo[u]:
                return
            self.step(u, self.h)

    def to_turn_cell(self) -> None:
        """End where the robot may turn: drive on out of lane cells."""
        if self.turn_cells[self.v]:
            return
        target = np.repeat(self.turn_cells, HEADINGS)
        path = self.search.nearest(self.v, self.h, target)
        if path is not None:
            self.follow(path)


def _corner_states(piece: Piece) -> list[tuple[int, int, bool]]:
    """The ways into a piece: (state, first row index 0 or last, reversed along the row)."""
    h = AXIS_HEADING[piece.axis]
    first, last = piece.rows[0], piece.rows[-1]
    out = []
    for index, row in ((0, first), (len(piece.rows) - 1, last)):
        out.append((row[0] * HEADINGS + h, index, False))
        out.append((row[-1] * HEADINGS + h + 4, index, True))
    return out


def _sweep_piece(drive: _Driver, piece: Piece, first: int, backwards: bool, limit: int) -> int:
    """Drive the rows of ``piece`` from row ``first`` (0 or the last), the first one
    ``backwards`` along the axis or not, alternating; at most ``limit`` rows. Returns the
    rows driven."""
    order = list(piece.rows) if first == 0 else list(piece.rows[::-1])
    h_up = AXIS_HEADING[piece.axis]
    todo, nbr = drive.todo, drive.nbr
    driven = 0
    for row in order:
        cells = [c for c in row if todo[c]]
        if not cells:
            continue
        if driven >= limit:
            break
        lo, hi = row.index(cells[0]), row.index(cells[-1])
        span = list(row[lo : hi + 1])
        if backwards:
            span = span[::-1]
        heading = h_up + 4 if backwards else h_up
        start = span[0]
        arrived = drive.v == start and drive.h == heading
        if (
            not arrived
            and not _side_step(drive, start, heading)
            and not drive.go_to(start, heading)
        ):
            continue
        if todo[start]:
            todo[start] = 0
            drive.builder.move(drive.builder.position, "lane", start)
        for c in span[1:]:
            if nbr[drive.v * HEADINGS + heading] != c:
                break  # cleaned by now on the way, or no longer joined: left to the leftovers
            drive.step(c, heading)
        driven += 1
        backwards = not backwards
    return driven


def _side_step(drive: _Driver, start: int, heading: int) -> bool:
    """From the end of a row to the start of the next one beside it: turn, step across,
    turn into the row, where the grid joins them and allows the turns."""
    v, h = drive.v, drive.h
    for side in ((h + 2) & 7, (h + 6) & 7):
        if drive.nbr[v * HEADINGS + side] != start:
            continue
        if can_turn(drive.rot, v, h, side) and can_turn(drive.rot, start, side, heading):
            drive.follow(
                [
                    *turn_states(v, h, side),
                    start * HEADINGS + side,
                    *turn_states(start, side, heading),
                ]
            )
            return True
    return False


def lanes(
    grid: CoverageGrid,
    entry: Entry,
    todo: bytearray,
    builder: PathBuilder,
    costs: DijkstraCosts,
    max_targets: int | None = None,
) -> tuple[int, int]:
    """Drive the Dijkstra coverage from ``entry`` until nothing in ``todo`` is connected
    (or, with ``max_targets``, until that many rows are driven).

    Appends the moves to ``builder``, clears ``todo``; returns the final (cell, heading).
    """
    drive = _Driver(grid, costs, todo, builder)
    drive.start(entry)
    limit = max_targets if max_targets is not None else 1 << 62
    mask = np.frombuffer(todo, dtype=np.uint8).astype(np.bool_)
    found = pieces(grid, mask)
    n_states = len(todo) * HEADINGS
    target = bytearray(n_states)
    target_cells = bytearray(len(todo))
    ways: dict[int, list[tuple[int, int, bool]]] = {}
    valid = grid.state_ok.reshape(-1)
    for k, piece in enumerate(found):
        for state, first, backwards in _corner_states(piece):
            if not valid[state]:
                continue  # a lone cell that cannot stand along the axis: a leftover
            target[state] = 1
            target_cells[state >> 3] = 1
            ways.setdefault(state, []).append((k, first, backwards))
    done = [False] * len(found)
    cells = drive.cells
    corner_ok = np.frombuffer(target, dtype=np.bool_).reshape(-1, HEADINGS)
    rows_driven = 0
    while rows_driven < limit:
        path = cells.nearest(drive.v, drive.h, target_cells, corner_ok)
        if path is None:
            path = drive.search.nearest(drive.v, drive.h, target)
            if path is None:
                break
        drive.follow(path)
        state = drive.v * HEADINGS + drive.h
        k, first, backwards = next(w for w in ways[state] if not done[w[0]])
        done[k] = True
        for s, _, _ in _corner_states(found[k]):
            if s in ways and all(done[w[0]] for w in ways[s]):
                target[s] = 0
                if not any(target[s & ~7 : (s & ~7) + HEADINGS]):
                    target_cells[s >> 3] = 0
        rows_driven += _sweep_piece(drive, found[k], first, backwards, limit - rows_driven)
    # the leftovers, one by one: the nearest uncleaned cell, and straight on from it
    lane_heads = grid.state_ok & (np.arange(HEADINGS) % 2 == 0)[None, :]
    while rows_driven < limit and any(todo):
        path = drive.cells.nearest(drive.v, drive.h, todo, lane_heads)
        if path is None:
            states = np.zeros(n_states, dtype=np.bool_)
            states.reshape(-1, HEADINGS)[:] = (
                lane_heads & (np.frombuffer(todo, dtype=np.uint8) == 1)[:, None]
            )
            path = drive.search.nearest(drive.v, drive.h, states)
            if path is None:
                break
        drive.follow(path)
        if todo[drive.v]:  # reached across a diagonal: the lane that leaves it cleans it
            todo[drive.v] = 0
            drive.builder.move(drive.builder.position, "lane", drive.v)
        drive.lane_on()
        rows_driven += 1
    drive.to_turn_cell()
    return drive.v, drive.h


def lanes_to_first_target(
    grid: CoverageGrid, entry: Entry, todo: bytearray, builder: PathBuilder, costs: DijkstraCosts
) -> tuple[int, int]:
    """The path to the nearest uncleaned area and its first row (one step of :func:`lanes`)."""
    return lanes(grid, entry, todo, builder, costs, max_targets=1)


def initial_todo(
    grid: CoverageGrid,
    entry: Entry,
    covered: NDArray[np.bool_] | None,
    swept: NDArray[np.bool_] | None,
) -> bytearray:
    """Flat 0/1 of the target cells connected to the entry cell and not yet cleaned."""
    todo = component_targets(grid, entry.cell)
    if covered is not None:
        todo &= ~np.asarray(covered, dtype=np.bool_).reshape(-1)
    if swept is not None:
        todo &= ~cells_from_swept(grid, swept).reshape(-1)
    return bytearray(todo.astype(np.uint8).tobytes())


# fewer target cells than this left in parts of the grid the start cannot reach are specks
# of the map (between a table's legs), not floor the robot is boxed away from
BOXED_IN_MIN_CELLS = 5


def plan_coverage(
    grid: CoverageGrid,
    start: Pose2D,
    *,
    covered: NDArray[np.bool_] | None = None,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    edge_pass: bool = True,
) -> CoveragePlan:
    """The whole coverage plan from ``start`` (map frame): lanes, then the edge runs.

    ``covered`` (coverage cells ``[i, j]``) and ``swept`` (fine ``[row, col]``: the area
    cleaned so far) leave out what is clean already (``swept`` also finished edge runs).
    """
    from floorbot.planning.edge_tour import append_edge_runs, edge_tour

    costs = costs or DijkstraCosts()
    entry = enter_grid(grid, start)
    if entry is None:
        return CoveragePlan(start, purpose="stuck", unreached=int(grid.target.sum()))
    todo = initial_todo(grid, entry, covered, swept)
    reachable = int(sum(todo))
    tour = edge_tour(grid, entry.cell, swept) if edge_pass else None
    if tour is not None:
        for v in tour.covered.tolist():
            todo[v] = 0  # the edge runs clean it
    builder = PathBuilder(grid, entry.start_uv)
    cell, heading = lanes(grid, entry, todo, builder, costs)
    if tour is not None:
        append_edge_runs(grid, builder, cell, heading, costs=costs, tour=tour)
    legs = builder.legs()
    remaining = grid.target.reshape(-1).copy()
    if covered is not None:
        remaining &= ~np.asarray(covered, dtype=np.bool_).reshape(-1)
    unreached = max(int(remaining.sum()) - reachable, 0)
    plan = CoveragePlan(start, legs, "clean", unreached)
    if not plan.cleans:
        # only the way onto the grid: nothing is left (done), or what is left cannot be
        # reached from this pose (a session that followed such a plan would arrive at once
        # and plan it again, for ever): in the start's part of the grid but not by any
        # path from its heading, or in other parts of the grid only (the robot's map drew
        # a wall across a gap, or the robot stands in a pocket of it)
        elsewhere = remaining & ~component_targets(grid, entry.cell)
        if swept is not None:
            elsewhere &= ~cells_from_swept(grid, swept).reshape(-1)
        left = reachable + int(elsewhere.sum())
        if reachable or left >= BOXED_IN_MIN_CELLS:
            return CoveragePlan(start, purpose="stuck", unreached=left, notes=(BOXED_IN,))
        return CoveragePlan(start, purpose="done", unreached=unreached)
    return plan


def replan_coverage(
    grid: CoverageGrid,
    pose: Pose2D,
    covered: NDArray[np.bool_],
    *,
    swept: NDArray[np.bool_] | None = None,
    costs: DijkstraCosts | None = None,
    edge_pass: bool = True,
) -> CoveragePlan:
    """The plan for what is left, from where the robot is (map frame), on an updated grid
    (new obstacles in its map, cells made untraversable with ``CoverageGrid.without_cells``)."""
    return plan_coverage(grid, pose, covered=covered, swept=swept, costs=costs, edge_pass=edge_pass)
