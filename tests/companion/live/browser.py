"""A headless Chromium for the page tests (Debian's chromium, driven by Playwright's Python
API; the test tool never downloads a browser of its own).

Without chromium or Playwright the tests FAIL with what to install, unless the environment
says FLOORBOT_SKIP_BROWSER_TESTS=1 (then they are skipped, visibly).
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _missing(what: str) -> None:
    if os.environ.get("FLOORBOT_SKIP_BROWSER_TESTS") == "1":
        pytest.skip(f"{what} (FLOORBOT_SKIP_BROWSER_TESTS=1)")
    pytest.fail(
        f"{what}: apt-get install chromium, and pip install the dev extras "
        "(playwright); or set FLOORBOT_SKIP_BROWSER_TESTS=1 to skip the page tests"
    )


@contextmanager
def browser_page() -> Iterator[Any]:
    """A new page of a headless Chromium."""
    if not (os.path.exists(CHROMIUM) or shutil.which("chromium")):
        _missing(f"no Chromium at {CHROMIUM}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright's Python API is not installed")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            yield browser.new_page()
        finally:
            browser.close()
