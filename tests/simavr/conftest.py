"""The real Uno firmware ELF in simavr, for the tests of this folder.

These tests need simavr, libsimavr-dev and the uno_sim ELF (tools/test builds it first).
They fail, rather than skip, when those are missing: a CI run that silently skipped them
would have tested nothing of the Uno build. Set FLOORBOT_SKIP_SIMAVR=1 to deselect them
on a machine without simavr.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from floorbot.clock import WallClock
from floorbot.link.robot import Robot
from floorbot.link.transport import SerialTransport
from floorbot.sim.board.simavr import SimavrUno


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if os.environ.get("FLOORBOT_SKIP_SIMAVR") == "1":
        skip = pytest.mark.skip(reason="FLOORBOT_SKIP_SIMAVR=1")
        for item in items:
            if "simavr" in item.keywords:
                item.add_marker(skip)


@pytest.fixture
def board() -> Iterator[SimavrUno]:
    with SimavrUno() as uno:
        yield uno


@pytest.fixture
def robot(board: SimavrUno) -> Iterator[Robot]:
    r = Robot(lambda: SerialTransport(board.port), WallClock())
    r.connect()
    yield r
    r.close()
