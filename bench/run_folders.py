"""The run folders the benches read (``floorbot clean --out DIR`` writes
``DIR/<stamp>-<world>-seed<N>/``): a folder itself, or the one run folder inside it."""

from __future__ import annotations

import sys
from pathlib import Path


def run_folder(path: Path, marker: str, script: str, expected: str) -> Path:
    """``path`` itself when it holds ``marker`` (a file name), or the one folder inside it
    that does; otherwise exits with one line naming ``script`` and what was ``expected``."""
    if (path / marker).is_file():
        return path
    inside = sorted(p for p in path.glob("*/") if (p / marker).is_file())
    if len(inside) != 1:
        sys.exit(f"{script}: {path}: expected {expected}, found {len(inside)}")
    return inside[0]
