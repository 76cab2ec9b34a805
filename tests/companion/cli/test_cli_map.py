"""``floorbot map``: explore the simulated home and save a map that loads back (and that a
clean can use), with clear errors for bad arguments."""

from __future__ import annotations

from pathlib import Path

import pytest

from floorbot.cli.main import main
from floorbot.mapping.map_file import plan_from_ros_map


def test_mapping_the_simulated_room_writes_a_ros_map(tmp_path: Path) -> None:
    out = tmp_path / "room.yaml"
    status = main(["map", "--sim", "--world", "empty_room", "--duration", "40", "--out", str(out),
                   "--no-progress"])  # fmt: skip
    assert status == 0
    plan = plan_from_ros_map(out)
    # a 4 m x 3 m room: most of its floor seen free in 40 s, its walls occupied
    free_m2 = float((plan.occupancy == 0).sum()) * plan.resolution_m**2
    assert free_m2 > 5.0
    assert (plan.occupancy == 100).any()
    assert out.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--out", "map.txt"], "expected a .yaml file name"),
        (["--out", "no/such/folder/map.yaml"], "does not exist"),
        (["--duration", "0"], "--duration must be positive"),
    ],
)
def test_bad_arguments_give_a_clear_error(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["map", "--sim", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
