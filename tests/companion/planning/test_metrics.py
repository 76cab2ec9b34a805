"""Plan metrics on plans whose figures can be worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorbot.geometry import Pose2D
from floorbot.planning.grid_frame import GridFrame
from floorbot.planning.metrics import (
    Motion,
    plan_metrics,
    reachable_free_area,
    revisit_pct,
    rotation_profile,
    swept_area,
)
from floorbot.planning.plan import CoveragePlan, PlanLeg

FRAME = GridFrame(0.01)


def u_turn_plan() -> CoveragePlan:
    legs = (
        PlanLeg((0.2, 0.2), (1.2, 0.2), "lane"),
        PlanLeg((1.2, 0.2), (1.2, 0.4), "lane"),
        PlanLeg((1.2, 0.4), (0.2, 0.4), "lane"),
    )
    return CoveragePlan(Pose2D(0.2, 0.2, math.pi / 2), legs)


def test_turns_rotation_and_execution_time() -> None:
    plan = u_turn_plan()
    assert rotation_profile(plan) == pytest.approx([math.pi / 2, math.pi / 2, math.pi / 2])
    blocked = np.zeros((60, 140), dtype=bool)
    reachable = reachable_free_area(blocked, FRAME, plan.start, 0.0, 0.2)
    m = plan_metrics(plan, FRAME, reachable, 0.2, Motion(0.3, 0.52))
    assert m.turns == 3
    assert m.rotation_rad == pytest.approx(1.5 * math.pi)
    assert m.path_m == pytest.approx(2.2)
    assert m.execution_s == pytest.approx(2.2 / 0.3 + 1.5 * math.pi / 0.52)
    # the whole 1.4 x 0.6 m map is reachable; the lower bound is its area over the width
    assert m.reachable_m2 == pytest.approx(1.4 * 0.6, rel=1e-3)
    assert m.lower_bound_m == pytest.approx(1.4 * 0.6 / 0.2, rel=1e-3)


def test_a_turn_below_30_degrees_is_not_counted() -> None:
    legs = (PlanLeg((0.0, 0.0), (1.0, 0.0), "lane"), PlanLeg((1.0, 0.0), (2.0, 0.3), "lane"))
    plan = CoveragePlan(Pose2D(0.0, 0.0, 0.0), legs)
    blocked = np.zeros((60, 250), dtype=bool)
    m = plan_metrics(plan, FRAME, ~blocked, 0.2, Motion(0.3, 0.52))
    assert m.turns == 0
    assert m.rotation_rad == pytest.approx(math.atan2(0.3, 1.0))


def test_the_strip_sweeps_a_rectangle_and_half_discs_at_the_ends() -> None:
    plan = CoveragePlan(Pose2D(0.5, 0.5, 0.0), (PlanLeg((0.5, 0.5), (1.5, 0.5), "lane"),))
    swept = swept_area(plan, FRAME, (100, 200), 0.2)
    area = swept.sum() * 0.01**2
    assert area == pytest.approx(1.0 * 0.2 + math.pi * 0.1**2, rel=0.03)
    assert swept[50, 100] and not swept[50, 170] and not swept[62, 100]


def test_revisits_count_re_entries() -> None:
    there_and_back = CoveragePlan(
        Pose2D(0.1, 0.1, 0.0),
        (PlanLeg((0.1, 0.1), (0.9, 0.1), "lane"), PlanLeg((0.9, 0.1), (0.1, 0.1), "transit")),
    )
    # 5 cells of 0.2 m out, 4 of them entered again on the way back
    assert revisit_pct(there_and_back, FRAME, 0.2) == pytest.approx(100.0 * 4 / 5)
    assert revisit_pct(u_turn_plan(), FRAME, 0.2) == 0.0


def test_the_reachable_area_is_what_the_strip_can_sweep_from_reachable_centres() -> None:
    blocked = np.zeros((100, 100), dtype=bool)
    blocked[:, 50] = True  # a wall splits the map
    reach = reachable_free_area(blocked, FRAME, Pose2D(0.2, 0.5, 0.0), 0.1, 0.16)
    assert not reach[:, 51:].any()  # the far side is not reachable
    # centres keep 0.1 m from the wall (edge at x = 0.5) and from the map's edge, so they
    # are the cells 10 .. 39; the strip reaches 8 cells (0.08 m) further either way
    row = reach[50]
    assert row[2:48].all() and not row[:2].any() and not row[48:].any()
