"""Notebooks 13 and 14 (and their solutions) against the simulated firmware and, when
``MFMLAB_RIG`` names a serial device, against a real board.

The plain notebook test (tests/test_notebooks.py) runs them against the emulator (``mfmrig://``, their
default); here the same notebooks run with ``MFMLAB_RIG=simavr://``: the unmodified firmware in simavr.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from mfmlab.rig import simavr
from notebook_runner import assert_ran_cleanly, execute_notebook

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = [ROOT / "notebooks" / "13-gyro-rig.ipynb", ROOT / "notebooks" / "14-closing-the-loop.ipynb"]
_USER_RIG = os.environ.get("MFMLAB_RIG", "")


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_rig_notebook_runs_on_simavr(path, monkeypatch):
    """The lesson executes top to bottom with the firmware in simavr behind simavr://."""
    reason = simavr.unavailable_reason()
    if reason:
        pytest.skip(reason)
    monkeypatch.setenv("MFMLAB_RIG", "simavr://")
    nb = execute_notebook(path)
    assert_ran_cleanly(nb, path)
    info = [c for c in nb.cells if c.cell_type == "code" and c.source.endswith("rig.info()")]
    for cell in info:   # notebook 13 shows INFO: it must be the simulated firmware's build hash
        text = "".join(o.get("data", {}).get("text/plain", "") for o in cell.outputs)
        assert (simavr.BUILD_DIR / "BUILD_HASH").read_text().strip() in text, text


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_rig_notebook_runs_on_hardware(path, monkeypatch):
    """With MFMLAB_RIG=/dev/ttyACM0 (a flashed Arduino Uno) the lessons run on the board."""
    if not _USER_RIG.startswith("/dev/"):
        pytest.skip("no rig hardware: set MFMLAB_RIG=/dev/ttyACM0 (a board flashed with `mfmlab rig flash`)")
    if not Path(_USER_RIG).exists():
        pytest.skip(f"MFMLAB_RIG={_USER_RIG} does not exist")
    monkeypatch.setenv("MFMLAB_RIG", _USER_RIG)
    assert_ran_cleanly(execute_notebook(path), path)
