"""Shared fixtures for the logbook tests: small QTM-format files written here (not by the package)
and a check of that the fixture format is what ``mfmlab.io.qtm.read_qtm`` reads."""
from __future__ import annotations

from pathlib import Path

import numpy as np

BLOCK = ["X", "Y", "Z", "Roll", "Pitch", "Yaw", "Residual"] + [f"Rot[{i}]" for i in range(9)]


def write_qtm_fixture(path: Path, *, frequency: float = 100.0, n_frames: int = 200, seed: int = 0,  # Hz
                      body: str = "barge") -> Path:
    """A one-body QTM 6D TSV file: header lines, a column header, tab-separated rows.

    Roll is a seeded random-phase sine (deg), everything else zero; the content differs per seed
    so every file has its own SHA-256.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / frequency  # s
    roll = 3.0 * np.sin(2 * np.pi * 1.17 * t + rng.uniform(0, 2 * np.pi))  # deg
    header = [
        f"NO_OF_FRAMES\t{n_frames}", "NO_OF_CAMERAS\t8", "NO_OF_BODIES\t1", f"FREQUENCY\t{frequency:g}",
        "NO_OF_ANALOG\t0", "ANALOG_FREQUENCY\t0", "DESCRIPTION\t--", "TIME_STAMP\t2017-04-20, 10:00:00\t0.000",
        "DATA_INCLUDED\t6D", f"BODY_NAMES\t{body}",
        "\t".join(["Frame", "Time", f"{body} X", *BLOCK[1:]]) + "\t",
    ]
    rows = []
    for i in range(n_frames):
        c, s = np.cos(np.radians(roll[i])), np.sin(np.radians(roll[i]))
        rot = [1, 0, 0, 0, c, s, 0, -s, c]  # column-wise R of a pure roll
        vals = [0.0, 0.0, 0.0, roll[i], 0.0, 0.0, 1.0, *rot]
        rows.append(f"{i + 1}\t{t[i]:.5f}\t" + "\t".join(f"{v:.5f}" for v in vals) + "\t")
    path.write_text("\n".join(header + rows) + "\n")
    return path


def test_fixture_format_is_read_by_read_qtm(tmp_path):
    """The fixture files are valid QTM 6D exports: read_qtm returns the written rate and frame count
    exactly and the roll to the file's 5 decimals (1e-5 deg)."""
    read_qtm = __import__("mfmlab.io.qtm", fromlist=["read_qtm"]).read_qtm
    p = write_qtm_fixture(tmp_path / "a.tsv", frequency=50.0, n_frames=120, seed=3)
    rec = read_qtm(p)
    assert rec.frequency == 50.0
    assert rec.n_frames == 120
    assert rec.body_names == ["barge"]
    rng = np.random.default_rng(3)
    t = np.arange(120) / 50.0
    roll = 3.0 * np.sin(2 * np.pi * 1.17 * t + rng.uniform(0, 2 * np.pi))
    assert np.allclose(np.degrees(rec.body()["roll"].to_numpy()), roll, atol=1e-5)
