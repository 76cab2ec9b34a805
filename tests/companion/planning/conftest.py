"""Fixtures of the planning tests (helpers in planning_maps.py)."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from planning_maps import plan_collisions


@pytest.fixture
def collisions() -> Callable[..., list[str]]:
    """:func:`planning_maps.plan_collisions` as a fixture."""
    return plan_collisions
