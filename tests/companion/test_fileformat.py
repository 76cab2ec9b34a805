"""The shared YAML reading helpers: unknown keys, defaults, atomic writes."""

from __future__ import annotations

from pathlib import Path

import pytest

from floorbot.errors import FileFormatError
from floorbot.fileformat import Fields, write_text_atomic


def test_defaults_are_not_range_checked_and_unknown_keys_are_refused() -> None:
    fields = Fields(Path("f.yaml"), "servo", {"min_deg": 5, "typo": 1})
    assert fields.int_("min_deg", 0, lo=0, hi=180) == 5
    assert fields.float_("settle_s", 0.5, lo=1.0) == 0.5  # absent: the default as it is
    with pytest.raises(FileFormatError) as info:
        fields.finish()
    assert str(info.value) == (
        "f.yaml: servo.typo: expected a known key (one of: min_deg, settle_s)"
    )


def test_nested_keys_are_dotted_and_indexed() -> None:
    fields = Fields(Path("w.yaml"), "", {"furniture": [{"size": [1, 0]}]})
    item = fields.mappings("furniture")[0]
    with pytest.raises(FileFormatError) as info:
        item.positive_vector("size", 2)
    assert info.value.key == "furniture[0].size"


def test_atomic_write_creates_and_replaces(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    write_text_atomic(path, "one")
    write_text_atomic(path, "two")
    assert path.read_text(encoding="utf-8") == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
