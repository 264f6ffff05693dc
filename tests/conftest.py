"""Shared test set-up: headless plots, the short-run flag, and paths to the course folders."""
from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")  # as underactuated's conftest: never open a window
os.environ.setdefault("MFMLAB_SHORT", "1")  # notebooks shorten long studies under test

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


import time  # noqa: E402

_SESSION_START = time.time()


def pytest_terminal_summary(terminalreporter):
    """Print the browser check's timing (written by tests/test_browser.py) at the end of every run."""
    timing = ROOT / "artifacts" / "browser" / "timing.txt"
    if timing.is_file() and timing.stat().st_mtime >= _SESSION_START:
        terminalreporter.section("browser timing (artifacts/browser/timing.txt)")
        terminalreporter.write(timing.read_text())
